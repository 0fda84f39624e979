//! The CPU reference SPH solver: the paper's Algorithm 1 over [`glam`], with no Bevy or
//! render types.
//!
//! It is the ground truth the GPU path is tested against and the backend that runs when an
//! app has no renderer. [`FireSolver`] owns one volume's particles and steps them;
//! [`SphParams`] is everything a step reads; [`equations`] holds one function per equation
//! of the paper, [`kernel`] the smoothing kernels, [`grid`] the neighbour search,
//! [`boundary`] the rigid solids the air flows around and [`combustion`] the fuel, oxygen and
//! smoke each particle carries and the reaction that burns them.

pub mod boundary;
pub mod combustion;
pub mod equations;
pub mod grid;
pub mod kernel;
mod solver;

pub use solver::FireSolver;
pub(crate) use solver::{chunk_size, share_out};

use boundary::SolidBoundary;
use combustion::{Combustion, Composition};
use glam::{Affine3A, Vec3};
use grid::{Domain, NeighborList, UniformGrid};
use kernel::SmoothingKernel;
use std::sync::Arc;

/// The constants one step of the solver reads, in the volume's local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphParams {
    /// Particle mass `m`.
    pub mass: f32,
    /// Reference density `ρ_0` of eq. (9).
    pub rest_density: f32,
    /// Pressure stiffness `k` of eq. (9).
    pub stiffness: f32,
    /// Kinematic viscosity `ν` of eq. (5).
    pub viscosity: f32,
    /// Thermal diffusivity `κ`, m²/s: `dT/dt = κ ∇²T` (eq. 12 as a rate).
    pub thermal_diffusivity: f32,
    /// Ambient temperature `T_0`, °C.
    pub ambient_temperature: f32,
    /// Gravity `g` of eq. (13).
    pub gravity: Vec3,
    /// Multiplier on the buoyancy `g (T_0 − T)/T`: 1 is physical; the paper's presets use
    /// `1/m`, its eq. (13)'s division by the particle mass.
    pub buoyancy_scale: f32,
    /// External acceleration `a_ext` of eq. (14): the settings' constant plus the wind.
    pub external_acceleration: Vec3,
    /// Length of one solver step: at most the settings' `Δt` divided into
    /// [`FireSettings::solver_steps_per_step`](crate::FireSettings::solver_steps_per_step) (the plugin fits it to the
    /// frame, see [`FireClock`](crate::FireClock)).
    pub time_step: f32,
    /// Speed limit `u_max`, eq. (15), on the speed through the air around a particle.
    pub max_speed: f32,
    /// Pressure added to eq. (9) everywhere, so the air is never under tension (see
    /// [`FireSettings::background_pressure`](crate::FireSettings::background_pressure)).
    pub background_pressure: f32,
    /// Rate (1/s) at which temperature relaxes to ambient, the heat the air loses to its
    /// surroundings. Not in the paper; 0 turns it off.
    pub cooling_rate: f32,
    /// Planck-mean absorption coefficient `a`, 1/m, of the hot gas's radiative loss
    /// ([`radiative_cooling_rate`](equations::radiative_cooling_rate)); 0 turns it off.
    pub radiative_absorption: f32,
    /// How far hot gas expands, from 0 (not at all, as in the paper) to 1 (an ideal gas): the
    /// rest density of eq. (9) at each particle's temperature
    /// ([`expanded_rest_density`](equations::expanded_rest_density)).
    pub thermal_expansion: f32,
    /// Rate (1/s) at which velocity relaxes to [`air_velocity`](Self::air_velocity), the drag
    /// of the air around the volume: in a box with open faces only in the sponge along them
    /// ([`Domain::sponge_weight`](grid::Domain::sponge_weight), a kernel support deep). Not in
    /// the paper; 0 turns it off.
    pub air_drag: f32,
    /// Velocity of the air around the volume, in its frame: the wind, less the volume's own
    /// motion. Zero in still air around a volume at rest.
    pub air_velocity: Vec3,
    /// Vorticity confinement strength `ε`, 1/s
    /// ([`vorticity_confinement`](equations::vorticity_confinement)); 0 turns it off.
    pub vorticity_confinement: f32,
    /// The fuel the volume burns ([`combustion::burn`]).
    pub combustion: Combustion,
}

/// A repeatable value in `[0, 1)` from an integer hash of `seed`: random-looking scenes
/// (a stirred lattice, a random cloud) that are the same on every run and machine.
pub fn unit_hash(seed: u32) -> f32 {
    let mut x = seed.wrapping_mul(0x9e37_79b9).wrapping_add(0x7f4a_7c15);
    x ^= x >> 16;
    x = x.wrapping_mul(0x85eb_ca6b);
    x ^= x >> 13;
    x = x.wrapping_mul(0xc2b2_ae35);
    x ^= x >> 16;
    x as f32 / 4_294_967_296.0
}

/// The wind where a particle is: the wind zones' pushes, and the velocity of the air around
/// it, the surrounding air's ([`SphParams::air_velocity`]) and the zones' together.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindAt {
    /// The zones' push, m/s².
    pub push: Vec3,
    /// The air's velocity, m/s, which drag relaxes the particle to.
    pub air: Vec3,
}

impl WindAt {
    /// The wind at the volume-local position `p`.
    pub fn new(params: &SphParams, zones: &[VolumeWindZone], p: Vec3) -> Self {
        zones.iter().fold(
            Self {
                push: Vec3::ZERO,
                air: params.air_velocity,
            },
            |wind, zone| {
                let weight = zone.weight_at(p);
                Self {
                    push: wind.push + zone.acceleration * weight,
                    air: wind.air + zone.velocity * weight,
                }
            },
        )
    }
}

/// A box source in the volume's frame: a heat source (paper §3.3), whose particles take its
/// temperature at the start of every step, a fuel source, which mixes fuel vapour into them,
/// or both.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SourceBox {
    /// Maps volume-local positions into the box's frame, where the box is centred on the
    /// origin and axis-aligned.
    pub volume_to_box: Affine3A,
    /// Half the box's extents in its own frame.
    pub half_extents: Vec3,
    /// The temperature it brings the air inside to, °C; `None` for a source that heats none.
    pub temperature: Option<f32>,
    /// How fast the air inside takes that temperature, 1/s, as `1 − e^(−rate·dt)` of the way a
    /// step (the hot solid of a wick heating the gas that touches it); `None` at once (a heat
    /// source holds it).
    pub heating_rate: Option<f32>,
    /// The fuel vapour it releases into each particle inside it, kg/s: the source's release
    /// shared among the particles its box held when last measured; 0 releases none.
    pub fuel_release: f32,
    /// The temperature of the vapour it releases, °C.
    pub vapour_temperature: f32,
}

impl SourceBox {
    /// A heat source that holds the air inside at `temperature` and releases nothing.
    pub fn holding(volume_to_box: Affine3A, half_extents: Vec3, temperature: f32) -> Self {
        Self {
            volume_to_box,
            half_extents,
            temperature: Some(temperature),
            heating_rate: None,
            fuel_release: 0.0,
            vapour_temperature: temperature,
        }
    }

    /// Whether a volume-local position lies inside the box.
    pub fn contains(&self, p: Vec3) -> bool {
        self.reaches(p, 0.0)
    }

    /// Whether a volume-local position lies inside the box grown by `margin` on every side.
    pub fn reaches(&self, p: Vec3, margin: f32) -> bool {
        self.volume_to_box
            .transform_point3(p)
            .abs()
            .cmple(self.half_extents + margin)
            .all()
    }

    /// The temperature the air inside the box at `temperature` °C has after a step of `dt`.
    pub fn heat(&self, temperature: f32, dt: f32) -> f32 {
        match (self.temperature, self.heating_rate) {
            (None, _) => temperature,
            (Some(held), None) => held,
            (Some(target), Some(rate)) => {
                temperature + (1.0 - (-rate * dt).exp()) * (target - temperature)
            }
        }
    }

    /// The share of a particle of mass `mass` inside the box that the fuel released into it
    /// over `dt` replaces.
    pub fn fuel_share(&self, mass: f32, dt: f32) -> f32 {
        (self.fuel_release * dt / mass).clamp(0.0, 1.0)
    }
}

/// A local draught in the volume's frame (see [`WindZone`](crate::WindZone)): `acceleration`
/// and an air `velocity` inside a box of `half_extents` rounded by `radius` (a box when the radius is 0, a sphere
/// when the extents are), fading as `(1 − d/falloff)²` over the distance `d` beyond its
/// surface. The zone is a place in the world, so it is measured from a particle's own
/// position, not from a periodic image: air that wraps around a periodic face leaves it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumeWindZone {
    /// Maps volume-local positions into the zone's frame, where its shape is centred on the
    /// origin and axis-aligned. Rotation and translation only.
    pub volume_to_zone: Affine3A,
    /// Half the extents of the shape's box, in its own frame.
    pub half_extents: Vec3,
    /// How far the box is rounded out.
    pub radius: f32,
    /// Distance beyond the surface over which the push fades to nothing; 0 stops it there.
    pub falloff: f32,
    /// The push inside, in the volume's frame, m/s².
    pub acceleration: Vec3,
    /// The air's velocity inside, in the volume's frame, m/s, on top of the surrounding air's
    /// ([`SphParams::air_velocity`]): what drag relaxes the air to there.
    pub velocity: Vec3,
}

impl VolumeWindZone {
    /// How far the volume-local position `p` lies outside the shape (0 inside).
    pub fn distance_outside(&self, p: Vec3) -> f32 {
        let local = self.volume_to_zone.transform_point3(p);
        ((local.abs() - self.half_extents).max(Vec3::ZERO).length() - self.radius).max(0.0)
    }

    /// How much of its push and velocity air at `p` gets: all of them inside, fading as
    /// `(1 − d/falloff)²` beyond.
    pub fn weight_at(&self, p: Vec3) -> f32 {
        let d = self.distance_outside(p);
        if d <= 0.0 {
            1.0
        } else if self.falloff > 0.0 {
            (1.0 - d / self.falloff).max(0.0).powi(2)
        } else {
            0.0
        }
    }
}

/// How the solver finds neighbours.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NeighborSearch {
    /// Uniform grid with cell edge = kernel support, O(n).
    #[default]
    Grid,
    /// The paper's all-pairs loop, O(n²).
    AllPairs,
}

/// The state of every particle of one volume, one array per field.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Positions `x`, volume-local, inside the domain.
    pub positions: Vec<Vec3>,
    /// Velocities `u`.
    pub velocities: Vec<Vec3>,
    /// Temperatures `T`, °C.
    pub temperatures: Vec<f32>,
    /// Densities `ρ` of the last step, eq. (8).
    pub densities: Vec<f32>,
    /// Pressures `p` of the last step, eq. (9).
    pub pressures: Vec<f32>,
    /// Accelerations `du/dt` of the last step, eq. (14) (viscosity included).
    pub accelerations: Vec<Vec3>,
    /// What each particle is made of: fuel, oxygen and smoke ([`combustion`]).
    pub compositions: Vec<Composition>,
    /// Heat each particle's burning released, W per kg of it: the mean over the last
    /// [`HEAT_RELEASE_TIME`](combustion::HEAT_RELEASE_TIME) of its steps' releases
    /// ([`combustion::mean_heat_release`]); nothing in air just come in through an open face.
    pub heat_releases: Vec<f32>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Whether every position, velocity and temperature is finite.
    pub fn is_finite(&self) -> bool {
        self.positions.iter().all(|x| x.is_finite())
            && self.velocities.iter().all(|u| u.is_finite())
            && self.temperatures.iter().all(|t| t.is_finite())
            && self.compositions.iter().all(|c| c.is_finite())
    }

    /// Particles of fresh air at rest at the given positions and temperature.
    pub fn at_rest(positions: Vec<Vec3>, temperature: f32) -> Self {
        let n = positions.len();
        Self {
            positions,
            velocities: vec![Vec3::ZERO; n],
            temperatures: vec![temperature; n],
            densities: vec![0.0; n],
            pressures: vec![0.0; n],
            accelerations: vec![Vec3::ZERO; n],
            compositions: vec![Composition::AIR; n],
            heat_releases: vec![0.0; n],
        }
    }

    /// Total heat release, W, over the last
    /// [`HEAT_RELEASE_TIME`](combustion::HEAT_RELEASE_TIME): `Σ m q_i` for particles of mass
    /// `mass`.
    pub fn heat_release_rate(&self, mass: f32) -> f32 {
        mass * self.heat_releases.iter().sum::<f32>()
    }

    /// Total fuel vapour and smoke, kg, for particles of mass `mass`.
    pub fn fuel_and_smoke(&self, mass: f32) -> (f32, f32) {
        self.compositions.iter().fold((0.0, 0.0), |(f, s), c| {
            (f + mass * c.fuel, s + mass * c.smoke)
        })
    }
}

/// [`lattice_fill`] of `domain`, less the positions inside `solids`: what both backends start
/// a volume from.
pub fn fill_around_solids(
    domain: &Domain,
    spacing: f32,
    budget: u32,
    solids: Option<&SolidBoundary>,
) -> (Vec<Vec3>, Vec3) {
    let (mut positions, used) = lattice_fill(domain, spacing, budget as usize);
    if let Some(boundary) = solids {
        positions.retain(|&p| !boundary.covers(p));
    }
    (positions, used)
}

/// Positions on a cubic lattice filling `domain`, as close to `spacing` apart as whole cells
/// allow (so periodic faces tile without a seam), with at most `budget` particles.
///
/// Returns the positions and the spacing actually used per axis; where the budget is too small
/// for `spacing`, the lattice is coarsened uniformly until it fits. A tiny deterministic
/// jitter (1 % of the spacing) breaks the lattice's perfect symmetry, as real air has none.
pub fn lattice_fill(domain: &Domain, spacing: f32, budget: usize) -> (Vec<Vec3>, Vec3) {
    let budget = budget.max(1) as f64;
    let cells = |target: f32| (domain.size / target).round().max(Vec3::ONE);
    // Counted in f64: a huge box at a fine spacing has more cells than any integer holds.
    let count = |c: Vec3| c.x as f64 * c.y as f64 * c.z as f64;
    // Start from the coarsest of the wanted spacing and the one the budget allows, so a
    // tiny budget does not take thousands of tries.
    let volume = domain.size.x as f64 * domain.size.y as f64 * domain.size.z as f64;
    let mut target = spacing.max((volume / budget).cbrt() as f32 * 0.9);
    while count(cells(target)) > budget {
        target *= 1.01;
    }
    let counts = cells(target).as_uvec3();
    let step = domain.size / counts.as_vec3();
    let origin = -domain.size * 0.5 + step * 0.5;
    let mut positions = Vec::with_capacity(count(cells(target)) as usize);
    for z in 0..counts.z {
        for y in 0..counts.y {
            for x in 0..counts.x {
                let index = positions.len() as u32;
                let cell = glam::UVec3::new(x, y, z).as_vec3();
                let p = origin + cell * step + jitter(index) * (0.01 * step);
                positions.push(domain.wrap_position(p));
            }
        }
    }
    (positions, step)
}

/// A repeatable pseudo-random vector in `[-1, 1]³` (integer hash, no RNG state).
fn jitter(index: u32) -> Vec3 {
    let hash = |mut x: u32| {
        x ^= x >> 16;
        x = x.wrapping_mul(0x7feb_352d);
        x ^= x >> 15;
        x = x.wrapping_mul(0x846c_a68b);
        x ^= x >> 16;
        x as f32 / u32::MAX as f32 * 2.0 - 1.0
    };
    Vec3::new(
        hash(index.wrapping_mul(3)),
        hash(index.wrapping_mul(3) + 1),
        hash(index.wrapping_mul(3) + 2),
    )
}

/// The flame particles of a volume, summarised: what [`FireStats`](crate::FireStats) reports,
/// in the volume's local frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlameSummary {
    /// Particles hotter than the threshold.
    pub count: u32,
    /// Their mean position (zero when there are none).
    pub centroid: Vec3,
    /// Lower corner of their bounding box (zero when there are none).
    pub min: Vec3,
    /// Upper corner of their bounding box (zero when there are none).
    pub max: Vec3,
    /// Highest temperature of any particle, flame or not.
    pub max_temperature: f32,
    /// Heat the volume's burning released, W: its particles' means over the last
    /// [`HEAT_RELEASE_TIME`](combustion::HEAT_RELEASE_TIME).
    pub heat_release: f32,
    /// Fuel vapour in the volume, kg.
    pub fuel_mass: f32,
    /// Smoke in the volume, kg.
    pub smoke_mass: f32,
    /// The gas inside each of the first [`MEASURED_SOURCES`] source boxes: what a wick
    /// feels of its flame.
    pub sources: [SourceGas; MEASURED_SOURCES],
    /// The fastest two neighbours close on each other, m/s ([`flow_extremes`]).
    pub max_closing_speed: f32,
    /// The largest acceleration of any particle, m/s² ([`flow_extremes`]).
    pub max_acceleration: f32,
}

/// How many of a volume's source boxes (the first listed) its stats measure the gas of.
pub const MEASURED_SOURCES: usize = 4;

/// The gas inside a source box, summed over the particles there.
#[derive(Clone, Copy, Debug, Default, PartialEq, bevy::reflect::Reflect)]
pub struct SourceGas {
    /// Sum of their temperatures, °C.
    pub temperature_sum: f32,
    /// How many there are.
    pub particles: u32,
    /// The hottest of them, °C (meaningless where there are none).
    pub max_temperature: f32,
    /// Heat released by the burning of the particles within a kernel support of the box (those
    /// that touch its gas), W, over the last
    /// [`HEAT_RELEASE_TIME`](combustion::HEAT_RELEASE_TIME): whether there is a flame there.
    pub heat_release: f32,
}

impl SourceGas {
    /// Their mean temperature, °C; `None` where the box holds no particle.
    pub fn mean_temperature(&self) -> Option<f32> {
        (self.particles > 0).then(|| self.temperature_sum / self.particles as f32)
    }

    /// The hottest of them, °C; `None` where the box holds no particle.
    pub fn hottest(&self) -> Option<f32> {
        (self.particles > 0).then_some(self.max_temperature)
    }
}

/// Summarises the particles hotter than `threshold`, the burning of particles of mass `mass`
/// and the gas in the first [`MEASURED_SOURCES`] of `sources` (with the burning within
/// `support`, the kernel's, of each).
///
/// A flame bent across a periodic face would otherwise be counted as two pieces on opposite
/// sides of the box, so positions are unwrapped to their periodic image nearest the hottest
/// particle (which sits in a heat source while one burns).
pub fn summarize_flame(
    particles: &Particles,
    domain: &Domain,
    threshold: f32,
    mass: f32,
    sources: &[SourceBox],
    support: f32,
) -> FlameSummary {
    let Some(hottest) = (0..particles.len())
        .max_by(|&a, &b| particles.temperatures[a].total_cmp(&particles.temperatures[b]))
    else {
        return FlameSummary::default();
    };
    let mut summary = FlameSummary {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
        max_temperature: particles.temperatures[hottest],
        ..Default::default()
    };
    let anchor = particles.positions[hottest];
    let mut sum = Vec3::ZERO;
    for (&p, &t) in particles.positions.iter().zip(&particles.temperatures) {
        if t > threshold {
            let p = domain.image_near(p, anchor);
            summary.count += 1;
            sum += p;
            summary.min = summary.min.min(p);
            summary.max = summary.max.max(p);
        }
    }
    if summary.count == 0 {
        summary.min = Vec3::ZERO;
        summary.max = Vec3::ZERO;
    } else {
        summary.centroid = sum / summary.count as f32;
    }
    summary.heat_release = particles.heat_release_rate(mass);
    (summary.fuel_mass, summary.smoke_mass) = particles.fuel_and_smoke(mass);
    for (gas, source) in summary.sources.iter_mut().zip(sources) {
        for ((&p, &t), &q) in particles
            .positions
            .iter()
            .zip(&particles.temperatures)
            .zip(&particles.heat_releases)
        {
            if source.reaches(p, support) {
                gas.heat_release += mass * q;
            }
            if source.contains(p) {
                gas.temperature_sum += t;
                gas.max_temperature = if gas.particles == 0 {
                    t
                } else {
                    gas.max_temperature.max(t)
                };
                gas.particles += 1;
            }
        }
    }
    summary
}

/// What bounds a stable step in the flow of `particles` (see
/// [`flow_step_limit`](equations::flow_step_limit)): the fastest that two neighbours of
/// `neighbors` within `support` of each other close, `max(0, −(u_i − u_j) · r̂_ij)` on their
/// positions and velocities now, pairs across an open face of `domain` not counted; and the
/// largest of the `accelerations`. Both 0 for no particles.
pub fn flow_extremes(
    particles: &Particles,
    neighbors: &NeighborList,
    domain: &Domain,
    support: f32,
) -> (f32, f32) {
    let (x, u) = (&particles.positions, &particles.velocities);
    let mut closing = 0.0f32;
    if neighbors.len() == particles.len() {
        for i in 0..particles.len() {
            for n in neighbors.of(i).iter().filter(|n| !n.across_open_face()) {
                let j = n.index();
                let d = domain.offset(x[i], x[j]);
                let r = d.length();
                if r > 0.0 && r < support {
                    closing = closing.max(-(u[i] - u[j]).dot(d) / r);
                }
            }
        }
    }
    let acceleration = particles
        .accelerations
        .iter()
        .fold(0.0f32, |most, a| most.max(a.length()));
    (closing, acceleration)
}

#[cfg(test)]
mod tests {
    use super::*;

    impl VolumeWindZone {
        /// Its push on air at `p`, as `WindAt` takes it.
        fn push_at(&self, p: Vec3) -> Vec3 {
            self.acceleration * self.weight_at(p)
        }
    }
    #[test]
    fn a_draught_pushes_inside_its_shape_and_fades_over_its_falloff() {
        let zone = |half_extents: Vec3, radius: f32, falloff: f32| VolumeWindZone {
            volume_to_zone: Affine3A::from_translation(Vec3::new(-4.0, 0.0, 0.0)),
            half_extents,
            radius,
            falloff,
            acceleration: Vec3::new(0.0, 3.0, 0.0),
            velocity: Vec3::ZERO,
        };
        // A box 2 × 2 × 2 around x = 4, fading over 2 m.
        let cube = zone(Vec3::ONE, 0.0, 2.0);
        assert_eq!(cube.push_at(Vec3::new(4.5, 0.9, -0.9)).y, 3.0);
        // 1 m beyond the +x face: (1 − 1/2)² = 1/4 of the push.
        let beyond = cube.push_at(Vec3::new(4.0, 2.0, 0.0));
        assert!((beyond.y - 0.75).abs() < 1e-6, "{beyond}");
        // Past the falloff: nothing, however a periodic box would wrap the position.
        assert_eq!(cube.push_at(Vec3::new(0.5, 0.0, 0.0)), Vec3::ZERO);
        assert_eq!(cube.push_at(Vec3::new(-4.5, 0.0, 0.0)), Vec3::ZERO);
        // Diagonally past a corner the distance is Euclidean: (1, 1, 0) beyond → √2.
        let corner = cube.distance_outside(Vec3::new(6.0, 2.0, 0.0));
        assert!((corner - 2f32.sqrt()).abs() < 1e-5, "{corner}");
        // A sphere of radius 1.5 with no falloff stops at its surface.
        let ball = zone(Vec3::ZERO, 1.5, 0.0);
        assert_eq!(ball.push_at(Vec3::new(4.0, 1.4, 0.0)).y, 3.0);
        assert_eq!(ball.push_at(Vec3::new(4.0, 1.6, 0.0)), Vec3::ZERO);
    }

    #[test]
    fn flame_summary_unwraps_a_flame_bent_across_a_periodic_face() {
        let domain = Domain::periodic(Vec3::splat(4.0));
        // The source's particle at x = 1.5 is hottest; the flame leans on through the +x face.
        let positions = vec![
            Vec3::new(1.5, 0.0, 0.0),
            Vec3::new(1.9, 0.5, 0.0),
            Vec3::new(-1.9, 1.0, 0.0), // really at x = 2.1
            Vec3::new(0.0, 0.0, 0.0),  // cold
        ];
        let mut particles = Particles::at_rest(positions, 25.0);
        particles.temperatures[..3].copy_from_slice(&[2000.0, 1500.0, 1000.0]);
        let s = summarize_flame(&particles, &domain, 800.0, 1.0, &[], 0.1);
        assert_eq!((s.count, s.max_temperature), (3, 2000.0));
        assert!(
            (s.centroid - Vec3::new(5.5 / 3.0, 0.5, 0.0)).length() < 1e-5,
            "{s:?}"
        );
        assert!((s.min.x - 1.5).abs() < 1e-5 && (s.max.x - 2.1).abs() < 1e-5);
        let empty = summarize_flame(&Particles::default(), &domain, 800.0, 1.0, &[], 0.1);
        assert_eq!(empty, FlameSummary::default());
    }
}
