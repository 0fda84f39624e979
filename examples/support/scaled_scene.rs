//! Bench 2's scene at any particle count, for the benchmark examples.

// Each includer uses only some of these helpers.
#![allow(dead_code)]

use bevy::prelude::*;
use bevy_sph_fire::prelude::*;

/// Bench 2's scene scaled to about `target` particles: a box about twice as tall as wide,
/// a whole number of rest spacings on every axis and filled at rest density (so its count is
/// within half a layer of `target`), with a three-spacing heat source a fifth of the way up.
pub struct ScaledScene {
    pub size: Vec3,
    pub budget: usize,
    pub wick: Vec3,
    pub wick_size: Vec3,
}

impl ScaledScene {
    pub fn new(settings: &FireSettings, target: usize) -> Self {
        let spacing = settings.rest_spacing();
        let across = (target as f32 / 2.0).cbrt().round().max(1.0);
        let up = (target as f32 / (across * across)).round().max(1.0);
        let size = Vec3::new(across, up, across) * spacing;
        Self {
            size,
            budget: (across * across * up) as usize,
            wick: Vec3::new(0.0, -0.3 * size.y, 0.0),
            wick_size: Vec3::splat(3.0) * spacing,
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
