//! Bench 2's scene at any particle count, for the benchmark examples.

// Each includer uses only some of these helpers.
#![allow(dead_code)]

use bevy::prelude::*;
use bevy_sph_fire::prelude::*;

/// Bench 2's scene scaled to about `target` particles: a 1:2:1 box at rest spacing with a
/// three-spacing heat source low in it.
pub struct ScaledScene {
    pub size: Vec3,
    pub budget: usize,
    pub wick: Vec3,
    pub wick_size: Vec3,
}

impl ScaledScene {
    pub fn new(settings: &FireSettings, target: usize) -> Self {
        let spacing = settings.rest_spacing();
        let width = (target as f32 / 2.0).cbrt().round().max(1.0) * spacing;
        Self {
            size: Vec3::new(width, 2.0 * width, width),
            budget: target,
            wick: Vec3::new(0.0, -0.6 * width, 0.0),
            wick_size: Vec3::splat(3.0 * spacing),
        }
    }

    /// Spawns the volume, and the heat source if `heated`; returns the volume and the source.
    pub fn spawn(&self, world: &mut World, heated: bool) -> (Entity, Option<Entity>) {
        let volume = world
            .spawn(FireVolume::new(self.size, self.budget as u32))
            .id();
        let source = heated.then(|| {
            world
                .spawn((
                    HeatSource::new(self.wick_size),
                    Transform::from_translation(self.wick),
                ))
                .id()
        });
        (volume, source)
    }
}
