//! [`FireVolume`], the simulated air domain, and [`FireStats`], what the simulation reports
//! back about the flame in it.

use crate::settings::{ConfigError, FireSettings, Rule, TestBench, check};
use bevy::prelude::*;

/// A box of air simulated with SPH. Spawn it on an entity; its [`Transform`] places the box,
/// whose [`size`](FireVolume::size) is given in the entity's local space.
///
/// When spawned (or changed) the box is filled with particles at rest at the
/// [rest density](FireSettings::rest_density) and ambient temperature. Any number of volumes
/// may exist; each is simulated on its own and they do not interact. Despawning the entity, or
/// removing this component, frees its particles.
#[derive(Component, Reflect, Clone, Debug, PartialEq)]
#[reflect(Component, Debug, PartialEq)]
#[require(Transform, FireStats)]
pub struct FireVolume {
    /// Full extents of the box, centred on the entity, in its local space.
    pub size: Vec3,
    /// Most particles this volume may hold. If filling [`size`](FireVolume::size) at the rest
    /// spacing needs more, the plugin warns and fills it more coarsely (below rest density).
    pub particle_budget: u32,
    /// What happens at the faces of the box.
    pub boundary: VolumeBoundary,
}

/// How particles behave at the faces of a [`FireVolume`].
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[reflect(Debug, PartialEq, Default)]
pub enum VolumeBoundary {
    /// A particle that leaves through a face comes back through the opposite one with the same
    /// velocity, and particles near a face are supported by those across it (paper §3.2.2).
    #[default]
    Periodic,
}

impl FireVolume {
    /// A periodic volume of the given full extents holding at most `particle_budget` particles.
    pub fn new(size: Vec3, particle_budget: u32) -> Self {
        Self {
            size,
            particle_budget,
            boundary: VolumeBoundary::Periodic,
        }
    }

    /// The largest cube, a whole number of rest spacings wide, that holds at most
    /// [`FireSettings::particle_count`] particles at rest density.
    pub fn for_settings(settings: &FireSettings) -> Self {
        let across = (settings.particle_count as f32).cbrt().floor().max(1.0);
        Self::new(
            Vec3::splat(across * settings.rest_spacing()),
            settings.particle_count,
        )
    }

    /// The domain of one of the paper's test benches (see [`TestBench::volume_size`]).
    pub fn for_bench(bench: TestBench) -> Self {
        Self::new(bench.volume_size(), bench.settings().particle_count)
    }

    /// Sets the boundary behaviour.
    pub fn with_boundary(mut self, boundary: VolumeBoundary) -> Self {
        self.boundary = boundary;
        self
    }

    /// Checks the volume against the settings it will run with: a finite, positive size at
    /// least two kernel supports wide on every axis (so that a particle never meets two
    /// periodic images of one neighbour), and a non-zero budget.
    pub fn validate(&self, settings: &FireSettings) -> Result<(), ConfigError> {
        const OWNER: &str = "FireVolume";
        let min = 2.0 * settings.kernel_support();
        for (field, v) in ["size.x", "size.y", "size.z"]
            .into_iter()
            .zip(self.size.to_array())
        {
            check(OWNER, field, v, Rule::Positive)?;
            check(OWNER, field, v, Rule::Range(min, f32::MAX))?;
        }
        check(
            OWNER,
            "particle_budget",
            self.particle_budget as f32,
            Rule::Positive,
        )
    }
}

/// What the simulation reports about the flame in a [`FireVolume`]: the particles hotter than
/// [`FireSettings::flame_threshold`]. Positions are in world space.
///
/// Added with every volume and updated in [`FireSystems::Stats`](crate::FireSystems::Stats)
/// each frame; gameplay reads it (is the candle lit, where is the flame's tip) and so do tests.
#[derive(Component, Reflect, Clone, Copy, Debug, Default, PartialEq)]
#[reflect(Component, Debug, PartialEq, Default)]
pub struct FireStats {
    /// Particles the volume simulates.
    pub particles: u32,
    /// Particles above the flame threshold.
    pub flame_particles: u32,
    /// Mean position of the flame particles (zero when there are none).
    pub centroid: Vec3,
    /// World-space bounding box of the flame particles, lower corner (zero when unlit).
    pub min: Vec3,
    /// World-space bounding box of the flame particles, upper corner (zero when unlit).
    pub max: Vec3,
    /// Highest particle temperature in the volume, °C.
    pub max_temperature: f32,
}

impl FireStats {
    /// Whether any particle is flame.
    pub fn is_lit(&self) -> bool {
        self.flame_particles > 0
    }

    /// Extents of the flame's bounding box.
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }
}

impl FireStats {
    /// World-space statistics from a volume-local [`FlameSummary`](crate::sim::FlameSummary) of
    /// a volume with `particles` particles placed at `transform`.
    pub fn from_summary(
        summary: &crate::sim::FlameSummary,
        particles: u32,
        transform: &GlobalTransform,
    ) -> Self {
        let (min, max) = if summary.count == 0 {
            (Vec3::ZERO, Vec3::ZERO)
        } else {
            (0..8).fold(
                (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
                |(lo, hi), corner| {
                    let pick = |bit: u32, a: f32, b: f32| if corner & bit == 0 { a } else { b };
                    let local = Vec3::new(
                        pick(1, summary.min.x, summary.max.x),
                        pick(2, summary.min.y, summary.max.y),
                        pick(4, summary.min.z, summary.max.z),
                    );
                    let world = transform.transform_point(local);
                    (lo.min(world), hi.max(world))
                },
            )
        };
        Self {
            particles,
            flame_particles: summary.count,
            centroid: if summary.count == 0 {
                Vec3::ZERO
            } else {
                transform.transform_point(summary.centroid)
            },
            min,
            max,
            max_temperature: summary.max_temperature,
        }
    }
}
