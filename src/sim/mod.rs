//! The CPU reference SPH solver: the paper's Algorithm 1 over [`glam`], with no Bevy or
//! render types.
//!
//! It is the ground truth the GPU path is tested against and the backend that runs when an
//! app has no renderer. [`FireSolver`] owns one volume's particles and steps them;
//! [`SphParams`] is everything a step reads; [`equations`] holds one function per equation
//! of the paper, [`kernel`] the smoothing kernels, [`grid`] the neighbour search and
//! [`boundary`] the rigid solids the air flows around.

pub mod boundary;
pub mod equations;
pub mod grid;
pub mod kernel;

use boundary::SolidBoundary;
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
    /// [`FireSettings::substeps`](crate::FireSettings::substeps) (the plugin fits it to the
    /// frame, see [`FireClock`](crate::FireClock)).
    pub time_step: f32,
    /// Speed limit `u_max`, eq. (15).
    pub max_speed: f32,
    /// Pressure added to eq. (9) everywhere, so the air is never under tension (see
    /// [`FireSettings::background_pressure`](crate::FireSettings::background_pressure)).
    pub background_pressure: f32,
    /// Rate (1/s) at which temperature relaxes to ambient, the heat the air loses to its
    /// surroundings. Not in the paper; 0 turns it off.
    pub cooling_rate: f32,
    /// Rate (1/s) at which velocity relaxes to still air, the drag of the room around the
    /// volume. Not in the paper; 0 turns it off.
    pub air_drag: f32,
    /// Vorticity confinement strength `ε`, 1/s
    /// ([`vorticity_confinement`](equations::vorticity_confinement)); 0 turns it off.
    pub vorticity_confinement: f32,
}

/// A box heat source in the volume's frame (paper §3.3): particles inside it take its
/// temperature at the start of every step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeatBox {
    /// Maps volume-local positions into the box's frame, where the box is centred on the
    /// origin and axis-aligned.
    pub volume_to_box: Affine3A,
    /// Half the box's extents in its own frame.
    pub half_extents: Vec3,
    /// The temperature it sets, °C.
    pub temperature: f32,
}

impl HeatBox {
    /// Whether a volume-local position lies inside the box.
    pub fn contains(&self, p: Vec3) -> bool {
        self.volume_to_box
            .transform_point3(p)
            .abs()
            .cmple(self.half_extents)
            .all()
    }
}

/// A local draught in the volume's frame (see [`WindZone`](crate::WindZone)): `acceleration`
/// inside a box of `half_extents` rounded by `radius` (a box when the radius is 0, a sphere
/// when the extents are), fading as `(1 − d/falloff)²` over the distance `d` beyond its
/// surface. The zone is a place in the world, so it is measured from a particle's own
/// position, not from a periodic image: air that wraps around a periodic face leaves it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DraughtZone {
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
}

impl DraughtZone {
    /// How far the volume-local position `p` lies outside the shape (0 inside).
    pub fn distance_outside(&self, p: Vec3) -> f32 {
        let local = self.volume_to_zone.transform_point3(p);
        ((local.abs() - self.half_extents).max(Vec3::ZERO).length() - self.radius).max(0.0)
    }

    /// The acceleration it gives air at `p`.
    pub fn acceleration_at(&self, p: Vec3) -> Vec3 {
        let d = self.distance_outside(p);
        let weight = if d <= 0.0 {
            1.0
        } else if self.falloff > 0.0 {
            (1.0 - d / self.falloff).max(0.0).powi(2)
        } else {
            0.0
        };
        self.acceleration * weight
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
    }

    /// Particles at rest at the given positions and temperature.
    pub fn at_rest(positions: Vec<Vec3>, temperature: f32) -> Self {
        let n = positions.len();
        Self {
            positions,
            velocities: vec![Vec3::ZERO; n],
            temperatures: vec![temperature; n],
            densities: vec![0.0; n],
            pressures: vec![0.0; n],
            accelerations: vec![Vec3::ZERO; n],
        }
    }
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

/// One volume's particles and the scratch space to step them.
#[derive(Clone, Debug)]
pub struct FireSolver {
    domain: Domain,
    particles: Particles,
    search: NeighborSearch,
    threads: usize,
    grid: Option<UniformGrid>,
    neighbors: NeighborList,
    /// Scratch: each particle's density and pressure, then its new velocity, temperature and
    /// acceleration, written by the threads before they are copied into the particles.
    density_rows: Vec<(f32, f32)>,
    next_rows: Vec<(Vec3, f32, Vec3)>,
    /// Each particle's vorticity, where confinement is on.
    vorticities: Vec<Vec3>,
    /// The solids in the volume, if any, and each particle's boundary neighbours among them.
    boundary: Option<Arc<SolidBoundary>>,
    boundary_neighbors: NeighborList,
}

impl FireSolver {
    /// A solver over `domain` starting from `particles`.
    pub fn new(domain: Domain, particles: Particles) -> Self {
        Self {
            domain,
            particles,
            search: NeighborSearch::Grid,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            grid: None,
            neighbors: NeighborList::default(),
            density_rows: Vec::new(),
            next_rows: Vec::new(),
            vorticities: Vec::new(),
            boundary: None,
            boundary_neighbors: NeighborList::default(),
        }
    }

    /// Sets the solids the air flows around (see [`boundary`]), sampled for the kernel
    /// support the solver steps with; `None` removes them. The particles are left where they
    /// are: air that is now inside a solid is moved out by the next step.
    pub fn set_boundary(&mut self, boundary: Option<Arc<SolidBoundary>>) {
        self.boundary = boundary.filter(|b| !b.colliders.is_empty());
    }

    /// The solids in the volume, if any.
    pub fn boundary(&self) -> Option<&SolidBoundary> {
        self.boundary.as_deref()
    }

    /// Sets how many threads a step uses (every core by default). The result is the same bit
    /// for bit whatever the count: each particle's sums are taken by one thread in the same
    /// order, so a server or a replay gets the same fire every run.
    pub fn with_threads(mut self, threads: usize) -> Self {
        self.threads = threads.max(1);
        self
    }

    /// Chooses the neighbour search (the grid by default).
    pub fn with_search(mut self, search: NeighborSearch) -> Self {
        self.search = search;
        self
    }

    /// The simulated box.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// The particles, as of the end of the last step.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// Mutable access to the particles, for tools and tests that set up a state by hand.
    pub fn particles_mut(&mut self) -> &mut Particles {
        &mut self.particles
    }

    /// The neighbour list of the last step.
    pub fn neighbors(&self) -> &NeighborList {
        &self.neighbors
    }

    /// Mean neighbours per particle in the last step, the particle itself not counted.
    pub fn mean_neighbors(&self) -> f32 {
        let n = self.neighbors.len();
        if n == 0 {
            return 0.0;
        }
        (self.neighbors.total() - n) as f32 / n as f32
    }

    /// Finds every particle's neighbours within the kernel's support.
    pub fn find_neighbors(&mut self, support: f32) {
        let positions = &self.particles.positions;
        match self.search {
            NeighborSearch::AllPairs => {
                grid::all_pairs(&self.domain, positions, support, &mut self.neighbors)
            }
            NeighborSearch::Grid => {
                // The grid's shape depends only on the domain and support: keep its buffers
                // across steps unless the support changed the cell count.
                let fresh = UniformGrid::new(self.domain, support);
                let grid = match &mut self.grid {
                    Some(grid) if grid.cells() == fresh.cells() => grid,
                    slot => slot.insert(fresh),
                };
                grid.build(positions);
                grid.neighbors_parallel(
                    positions,
                    grid.sorted_indices(),
                    support,
                    self.threads,
                    &mut self.neighbors,
                );
            }
        }
        if let Some(boundary) = &self.boundary {
            boundary.grid().neighbors_parallel(
                positions,
                self.neighbors.order(),
                support,
                self.threads,
                &mut self.boundary_neighbors,
            );
        }
    }

    /// The boundary particles near particle `i` in the last step (none without solids).
    fn boundary_neighbors_of(&self, i: usize) -> &[grid::Neighbor] {
        match self.boundary {
            Some(_) => self.boundary_neighbors.of(i),
            None => &[],
        }
    }

    /// Sets the temperature of every particle inside a heat source (paper §3.3).
    pub fn apply_heat(&mut self, heat: &[HeatBox]) {
        for (p, t) in self
            .particles
            .positions
            .iter()
            .zip(&mut self.particles.temperatures)
        {
            if let Some(source) = heat.iter().rev().find(|h| h.contains(*p)) {
                *t = source.temperature;
            }
        }
    }

    /// Eqs. (8)–(9) for every particle, boundary particles included in the density sum.
    /// Needs [`FireSolver::find_neighbors`] first.
    pub fn compute_density_pressure(&mut self, params: &SphParams, kernel: &impl SmoothingKernel) {
        let mut rows = std::mem::take(&mut self.density_rows);
        rows.resize(self.particles.len(), (0.0, 0.0));
        let this = &*self;
        // In the neighbour list's order, so the rows are read in the order they were written
        // and consecutive particles share their neighbours' data; scattered back after.
        let order = this.neighbors.order();
        for_each_chunk(self.threads, &mut rows, |start, chunk| {
            for (k, row) in chunk.iter_mut().enumerate() {
                let i = order[start + k] as usize;
                let rho = equations::density(params.mass, kernel, this.neighbors.of(i))
                    + equations::density(params.mass, kernel, this.boundary_neighbors_of(i));
                let p = equations::pressure(params.stiffness, rho, params.rest_density);
                *row = (rho, p + params.background_pressure);
            }
        });
        let p = &mut self.particles;
        for (&i, &(rho, pressure)) in self.neighbors.order().iter().zip(&rows) {
            p.densities[i as usize] = rho;
            p.pressures[i as usize] = pressure;
        }
        self.density_rows = rows;
    }

    /// One step of Algorithm 1: heat, neighbours, density and pressure, then for each particle
    /// diffusion (12, as `κ∇²T`) and cooling, acceleration (14) with explicit viscosity
    /// (11, `ν∇²u`) and the local `draughts`, drag, the CFL clamp (15) and integration (1),
    /// with periodic wrap-around; air that wraps through an open face of the domain comes back
    /// in at ambient temperature. The solids of [`set_boundary`](Self::set_boundary) add to
    /// density, pressure, viscosity and heat flow through their boundary particles, and air
    /// that would end the step inside one is moved out to its surface.
    ///
    /// Viscosity and diffusion are explicit, so `params.time_step` must be within their limit
    /// (`dt·max(ν, κ)·W ≤ 1`); [`FireSettings::substeps`](crate::FireSettings::substeps) splits
    /// a settings' `Δt` into such steps.
    pub fn step(
        &mut self,
        params: &SphParams,
        kernel: &impl SmoothingKernel,
        heat: &[HeatBox],
        draughts: &[DraughtZone],
    ) {
        self.apply_heat(heat);
        self.find_neighbors(kernel.support());
        self.compute_density_pressure(params, kernel);

        let confined = params.vorticity_confinement > 0.0;
        if confined {
            let (p, neighbors) = (&self.particles, &self.neighbors);
            self.vorticities.resize(p.len(), Vec3::ZERO);
            for_each_chunk(self.threads, &mut self.vorticities, |start, chunk| {
                for (k, w) in chunk.iter_mut().enumerate() {
                    let i = start + k;
                    *w = equations::vorticity(
                        params.mass,
                        kernel,
                        i,
                        neighbors.of(i),
                        &p.densities,
                        &p.velocities,
                    );
                }
            });
        }
        let dt = params.time_step;
        let cooling = 1.0 / (1.0 + params.cooling_rate * dt);
        let drag = 1.0 / (1.0 + params.air_drag * dt);
        let mut next = std::mem::take(&mut self.next_rows);
        let this = &*self;
        let (p, vorticities) = (&this.particles, &this.vorticities);
        // Each particle's new velocity, temperature and acceleration, from the old state only,
        // in the neighbour list's order as for the density.
        let order = this.neighbors.order();
        next.resize(p.len(), (Vec3::ZERO, 0.0, Vec3::ZERO));
        for_each_chunk(self.threads, &mut next, |start, chunk| {
            for (k, out) in chunk.iter_mut().enumerate() {
                let i = order[start + k] as usize;
                let neighbors = this.neighbors.of(i);
                let solid = this.boundary_neighbors_of(i);
                let (solid_velocity, solid_temperature) = match &this.boundary {
                    Some(b) => equations::boundary_laplacians(
                        params.mass,
                        kernel,
                        p.densities[i],
                        p.velocities[i],
                        p.temperatures[i],
                        solid,
                        &b.velocities,
                        &b.temperatures,
                        &b.conducts,
                    ),
                    None => (Vec3::ZERO, 0.0),
                };
                let (velocity_laplacian, temperature_laplacian) =
                    equations::velocity_and_temperature_laplacians(
                        params.mass,
                        kernel,
                        i,
                        neighbors,
                        &p.densities,
                        &p.velocities,
                        &p.temperatures,
                        params.ambient_temperature,
                    );
                let (velocity_laplacian, temperature_laplacian) = (
                    velocity_laplacian + solid_velocity,
                    temperature_laplacian + solid_temperature,
                );
                let t_new = params.ambient_temperature
                    + (p.temperatures[i] + dt * params.thermal_diffusivity * temperature_laplacian
                        - params.ambient_temperature)
                        * cooling;
                let acceleration = params.viscosity * velocity_laplacian
                    + equations::pressure_acceleration(
                        params.mass,
                        kernel,
                        i,
                        neighbors,
                        &p.densities,
                        &p.pressures,
                    )
                    + equations::boundary_pressure_acceleration(
                        params.mass,
                        kernel,
                        p.densities[i],
                        p.pressures[i],
                        solid,
                    )
                    + equations::buoyancy_acceleration(
                        params.gravity,
                        params.buoyancy_scale,
                        params.ambient_temperature,
                        t_new,
                    )
                    + params.external_acceleration
                    + draughts
                        .iter()
                        .map(|zone| zone.acceleration_at(p.positions[i]))
                        .sum::<Vec3>()
                    + if confined {
                        equations::vorticity_confinement(
                            params.vorticity_confinement,
                            params.mass,
                            kernel,
                            i,
                            neighbors,
                            &p.densities,
                            vorticities,
                        )
                    } else {
                        Vec3::ZERO
                    };
                let u = (p.velocities[i] + acceleration * dt) * drag;
                *out = (
                    equations::clamp_speed(u, params.max_speed),
                    t_new,
                    acceleration,
                );
            }
        });
        let p = &mut self.particles;
        for (&i, &(u, t, a)) in self.neighbors.order().iter().zip(&next) {
            let i = i as usize;
            p.velocities[i] = u;
            p.temperatures[i] = t;
            p.accelerations[i] = a;
        }
        self.next_rows = next;
        let ambient = params.ambient_temperature;
        for ((x, u), t) in p
            .positions
            .iter_mut()
            .zip(&mut p.velocities)
            .zip(&mut p.temperatures)
        {
            let mut unwrapped = *x + *u * dt;
            // No air ends a step inside a solid: where it moved to, nor where it comes back
            // in if it wrapped round.
            if let Some(boundary) = &self.boundary {
                (unwrapped, *u) = boundary.resolve(unwrapped, *u);
            }
            // Air that leaves through an open face comes back in at the opposite one as fresh
            // ambient air, keeping its velocity (the flow is continuous across the faces).
            if self.domain.leaves_through_open_face(unwrapped) {
                *t = ambient;
            }
            *x = self.domain.wrap_position(unwrapped);
            if let Some(boundary) = &self.boundary {
                let (moved, v) = boundary.resolve(*x, *u);
                (*x, *u) = (self.domain.wrap_position(moved), v);
            }
        }
    }
}

/// How many of `len` items one run of work holds: with several threads, a quarter of an equal
/// share, so that a thread the machine slows down (another tenant, on a shared host) leaves
/// its later runs to the others ([`share_out`]) instead of holding up the step; but never so
/// few that taking a run costs more than the work. With one thread, all of them.
pub(crate) fn chunk_size(threads: usize, len: usize) -> usize {
    const MIN_CHUNK: usize = 256;
    const RUNS_PER_THREAD: usize = 4;
    if threads <= 1 {
        return len.max(1);
    }
    len.div_ceil(threads * RUNS_PER_THREAD).max(MIN_CHUNK)
}

/// `f(item)` for every item of `work`, on `threads` scoped threads (no more than there are
/// items) that each take the next item when they finish one.
pub(crate) fn share_out<W: Send>(
    threads: usize,
    work: impl ExactSizeIterator<Item = W> + Send,
    f: impl Fn(W) + Sync,
) {
    let threads = threads.min(work.len());
    let work = std::sync::Mutex::new(work);
    let next = || {
        work.lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .next()
    };
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                while let Some(item) = next() {
                    f(item);
                }
            });
        }
    });
}

/// `f(start, chunk)` for `items` cut into [`chunk_size`] runs (`start` is a run's first index),
/// shared out among `threads` threads; on this thread when there is one run. Every item is
/// written by exactly one call, so the result does not depend on the thread count.
fn for_each_chunk<T: Send>(threads: usize, items: &mut [T], f: impl Fn(usize, &mut [T]) + Sync) {
    let chunk = chunk_size(threads, items.len());
    if chunk >= items.len() {
        return f(0, items);
    }
    share_out(threads, items.chunks_mut(chunk).enumerate(), |(k, part)| {
        f(k * chunk, part)
    });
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
}

/// Summarises the particles hotter than `threshold`.
///
/// A flame bent across a periodic face would otherwise be counted as two pieces on opposite
/// sides of the box, so positions are unwrapped to their periodic image nearest the hottest
/// particle (which sits in a heat source while one burns).
pub fn summarize_flame(particles: &Particles, domain: &Domain, threshold: f32) -> FlameSummary {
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
    summary
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_draught_pushes_inside_its_shape_and_fades_over_its_falloff() {
        let zone = |half_extents: Vec3, radius: f32, falloff: f32| DraughtZone {
            volume_to_zone: Affine3A::from_translation(Vec3::new(-4.0, 0.0, 0.0)),
            half_extents,
            radius,
            falloff,
            acceleration: Vec3::new(0.0, 3.0, 0.0),
        };
        // A box 2 × 2 × 2 around x = 4, fading over 2 m.
        let cube = zone(Vec3::ONE, 0.0, 2.0);
        assert_eq!(cube.acceleration_at(Vec3::new(4.5, 0.9, -0.9)).y, 3.0);
        // 1 m beyond the +x face: (1 − 1/2)² = 1/4 of the push.
        let beyond = cube.acceleration_at(Vec3::new(4.0, 2.0, 0.0));
        assert!((beyond.y - 0.75).abs() < 1e-6, "{beyond}");
        // Past the falloff: nothing, however a periodic box would wrap the position.
        assert_eq!(cube.acceleration_at(Vec3::new(0.5, 0.0, 0.0)), Vec3::ZERO);
        assert_eq!(cube.acceleration_at(Vec3::new(-4.5, 0.0, 0.0)), Vec3::ZERO);
        // Diagonally past a corner the distance is Euclidean: (1, 1, 0) beyond → √2.
        let corner = cube.distance_outside(Vec3::new(6.0, 2.0, 0.0));
        assert!((corner - 2f32.sqrt()).abs() < 1e-5, "{corner}");
        // A sphere of radius 1.5 with no falloff stops at its surface.
        let ball = zone(Vec3::ZERO, 1.5, 0.0);
        assert_eq!(ball.acceleration_at(Vec3::new(4.0, 1.4, 0.0)).y, 3.0);
        assert_eq!(ball.acceleration_at(Vec3::new(4.0, 1.6, 0.0)), Vec3::ZERO);
    }

    #[test]
    fn air_leaving_through_an_open_face_comes_back_in_at_ambient_temperature() {
        let settings = crate::FireSettings::default();
        let size = Vec3::splat(4.0);
        let params = SphParams {
            gravity: Vec3::ZERO,
            ..settings.sph_params(Vec3::ZERO, Vec3::ZERO)
        };
        // Two hot particles about to leave through the top, one fast enough to cross it in a
        // step; open only along y, then only along x.
        let run = |open: glam::BVec3| {
            let mut particles = Particles::at_rest(
                vec![Vec3::new(0.0, 1.99, 0.0), Vec3::new(1.0, 1.0, 1.0)],
                600.0,
            );
            particles.velocities[0] = Vec3::Y * 1.0;
            let domain = Domain::periodic(size).with_open_faces(open);
            let mut solver = FireSolver::new(domain, particles);
            solver.step(&params, &settings.kernel(), &[], &[]);
            solver.particles().clone()
        };
        let open_top = run(glam::BVec3::new(false, true, false));
        // It wrapped to the bottom, still rising, as ambient air.
        assert!(open_top.positions[0].y < -1.9, "{}", open_top.positions[0]);
        assert!(open_top.velocities[0].y > 0.9);
        assert_eq!(open_top.temperatures[0], settings.ambient_temperature);
        // The one that stayed inside only cooled.
        assert!(open_top.temperatures[1] > 500.0);
        // Through a periodic face the air comes back as hot as it left.
        let open_sides = run(glam::BVec3::new(true, false, false));
        assert!(open_sides.positions[0].y < -1.9);
        assert!(open_sides.temperatures[0] > 500.0);
    }

    #[test]
    fn a_step_is_the_same_bit_for_bit_on_any_number_of_threads() {
        let settings = crate::FireSettings::default();
        let bench = crate::TestBench::Bench2;
        let domain = Domain::periodic(bench.volume_size());
        let (positions, _) = lattice_fill(&domain, settings.rest_spacing(), 3000);
        let (wick, wick_size) = bench.heat_source();
        let heat = [HeatBox {
            volume_to_box: Affine3A::from_translation(-wick),
            half_extents: wick_size * 0.5,
            temperature: settings.heat_source_temperature,
        }];
        let params = settings.sph_params(settings.gravity, Vec3::new(2.0, 0.0, 0.0));
        let run = |threads: usize| {
            let mut solver = FireSolver::new(
                domain,
                Particles::at_rest(positions.clone(), settings.ambient_temperature),
            )
            .with_threads(threads);
            for _ in 0..40 {
                solver.step(&params, &settings.kernel(), &heat, &[]);
            }
            solver.particles().clone()
        };
        let one = run(1);
        assert!(
            one.velocities.iter().any(|u| u.length() > 0.1),
            "the air moved"
        );
        for threads in [2, 3, 8] {
            assert!(run(threads) == one, "{threads} threads differ from one");
        }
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
        let s = summarize_flame(&particles, &domain, 800.0);
        assert_eq!((s.count, s.max_temperature), (3, 2000.0));
        assert!(
            (s.centroid - Vec3::new(5.5 / 3.0, 0.5, 0.0)).length() < 1e-5,
            "{s:?}"
        );
        assert!((s.min.x - 1.5).abs() < 1e-5 && (s.max.x - 2.1).abs() < 1e-5);
        let empty = summarize_flame(&Particles::default(), &domain, 800.0);
        assert_eq!(empty, FlameSummary::default());
    }
}
