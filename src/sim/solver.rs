//! [`FireSolver`]: one volume's particles and the step of the paper's Algorithm 1 over them,
//! function for function as the GPU's passes (heat and the grid sort, density, vorticity,
//! forces and the move), and the chunking that spreads each over threads.

use super::*;

/// One volume's particles and the scratch space to step them.
#[derive(Clone, Debug)]
pub struct FireSolver {
    domain: Domain,
    particles: Particles,
    search: NeighborSearch,
    threads: usize,
    grid: Option<UniformGrid>,
    neighbors: NeighborList,
    /// Scratch: each particle's density and pressure, then its new state, written by the
    /// threads before they are copied into the particles.
    density_rows: Vec<(f32, f32)>,
    next_rows: Vec<NextState>,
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

    /// The solids in the volume as they were set, shared, so a caller can tell whether a
    /// sampling is the one it holds ([`set_boundary`](Self::set_boundary) keeps none without
    /// colliders).
    pub fn boundary_arc(&self) -> Option<&Arc<SolidBoundary>> {
        self.boundary.as_ref()
    }

    /// Sets how many threads a step uses (every core by default). The result is the same bit
    /// for bit whatever the count: each particle's sums are taken by one thread in the same
    /// order, so a server or a replay gets the same fire every run.
    pub fn with_threads(mut self, threads: usize) -> Self {
        self.set_threads(threads);
        self
    }

    /// [`with_threads`](Self::with_threads) on a running solver.
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads.max(1);
    }

    /// How many threads a step uses.
    pub fn threads(&self) -> usize {
        self.threads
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

    /// Applies the sources to every particle inside one: a heat source sets its temperature
    /// (paper §3.3), the last listed where they overlap, and a wick heats it towards its own
    /// ([`SourceBox::heat`]); a fuel source mixes in the vapour it
    /// released into the particle over the step ([`SourceBox::fuel_share`]), at the vapour's
    /// temperature.
    pub fn apply_sources(&mut self, params: &SphParams, sources: &[SourceBox]) {
        let p = &mut self.particles;
        for ((x, t), c) in p
            .positions
            .iter()
            .zip(&mut p.temperatures)
            .zip(&mut p.compositions)
        {
            for source in sources.iter().filter(|s| s.contains(*x)) {
                let a = source.fuel_share(params.mass, params.time_step);
                if a > 0.0 {
                    *c = c.with_fuel_added(a);
                    *t += a * (source.vapour_temperature - *t);
                }
                *t = source.heat(*t, params.time_step);
            }
        }
    }

    /// Whether anything in the volume can burn: fuel or smoke in a particle, or a source
    /// releasing fuel. Where nothing can, the step skips the composition's diffusion and the
    /// reaction, which would leave every particle as it is.
    fn has_matter(&self, sources: &[SourceBox]) -> bool {
        sources.iter().any(|s| s.fuel_release > 0.0)
            || self
                .particles
                .compositions
                .iter()
                .any(|c| *c != Composition::AIR)
    }

    /// Eqs. (8)–(9) for every particle, boundary particles included in the density sum, the
    /// rest density that of each particle's temperature where hot gas expands.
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
                let rest = equations::expanded_rest_density(
                    params.rest_density,
                    params.thermal_expansion,
                    params.ambient_temperature,
                    this.particles.temperatures[i],
                );
                let p = equations::pressure(params.stiffness, rho, rest);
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

    /// One step of Algorithm 1: the heat and fuel sources, neighbours, density and pressure,
    /// then for each particle diffusion (12, as `κ∇²T`, and of fuel, oxygen and smoke),
    /// burning ([`combustion::burn`]) and cooling (radiation and the knob), acceleration (14) with
    /// explicit viscosity (11, `ν∇²u`) and the local `wind_zones`, drag, the CFL clamp (15)
    /// and integration (1), with periodic wrap-around; air that wraps through an open face of
    /// the domain comes back in as the air around the volume there. The solids of [`set_boundary`](Self::set_boundary) add to
    /// density, pressure, viscosity and heat flow through their boundary particles, and air
    /// that would end the step inside one is moved out to its surface.
    ///
    /// Viscosity and diffusion are explicit, so `params.time_step` must be within their limit
    /// (`dt·max(ν, κ)·W ≤ 1`); [`FireSettings::solver_steps_per_step`](crate::FireSettings::solver_steps_per_step) splits
    /// a settings' `Δt` into such steps.
    pub fn step(
        &mut self,
        params: &SphParams,
        kernel: &impl SmoothingKernel,
        sources: &[SourceBox],
        wind_zones: &[VolumeWindZone],
    ) {
        self.apply_sources(params, sources);
        let burning = self.has_matter(sources);
        self.find_neighbors(kernel.support());
        self.compute_density_pressure(params, kernel);
        if params.vorticity_confinement > 0.0 {
            self.compute_vorticity(params, kernel);
        }
        self.compute_forces(params, kernel, wind_zones, burning);
        self.integrate(params, wind_zones);
    }

    /// Each particle's vorticity, for the confinement of the forces (the `compute_vorticity`
    /// pass).
    fn compute_vorticity(&mut self, params: &SphParams, kernel: &impl SmoothingKernel) {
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

    /// Every particle's new state up to the move (the `compute_forces` pass), from the old
    /// state only, in the neighbour list's order as for the density; with `burning` off the
    /// composition is left as it is and nothing burns.
    fn compute_forces(
        &mut self,
        params: &SphParams,
        kernel: &impl SmoothingKernel,
        wind_zones: &[VolumeWindZone],
        burning: bool,
    ) {
        let mut next = std::mem::take(&mut self.next_rows);
        let this = &*self;
        let order = this.neighbors.order();
        next.resize(this.particles.len(), NextState::default());
        for_each_chunk(self.threads, &mut next, |start, chunk| {
            for (k, out) in chunk.iter_mut().enumerate() {
                let i = order[start + k] as usize;
                *out = this.forces_on(i, params, kernel, wind_zones, burning);
            }
        });
        let p = &mut self.particles;
        for (&i, next) in self.neighbors.order().iter().zip(&next) {
            let i = i as usize;
            p.velocities[i] = next.velocity;
            p.temperatures[i] = next.temperature;
            p.accelerations[i] = next.acceleration;
            p.compositions[i] = next.composition;
            p.heat_releases[i] = next.heat_release;
        }
        self.next_rows = next;
    }

    /// Particle `i`'s state after this step: diffusion of heat (12) and of what it is made of,
    /// burning and cooling (radiation and the knob), then viscosity (11), pressure (10),
    /// buoyancy (13), the external acceleration and wind zones (14), vorticity confinement,
    /// drag and the CFL clamp (15), with the solids' share of each sum.
    fn forces_on(
        &self,
        i: usize,
        params: &SphParams,
        kernel: &impl SmoothingKernel,
        wind_zones: &[VolumeWindZone],
        burning: bool,
    ) -> NextState {
        let p = &self.particles;
        let dt = params.time_step;
        let neighbors = self.neighbors.of(i);
        let solid = self.boundary_neighbors_of(i);
        let wind = WindAt::new(params, wind_zones, p.positions[i]);
        let laplacians = self.laplacians(i, params, kernel, burning);
        let mixed = p.temperatures[i] + dt * params.thermal_diffusivity * laplacians.temperature;
        let (composition, mixed, step_release) = if burning {
            let composition = Composition::from_vec3(
                p.compositions[i].to_vec3()
                    + dt * params.thermal_diffusivity
                        * (laplacians.composition * params.combustion.mixing()),
            );
            let burnt = combustion::burn(&params.combustion, composition, mixed, dt);
            (burnt.composition, burnt.temperature, burnt.heat_release)
        } else {
            (p.compositions[i], mixed, 0.0)
        };
        let heat_release = combustion::mean_heat_release(p.heat_releases[i], step_release, dt);
        // Cooling (the closed benches' knob and radiation) is a relaxation to ambient, taken
        // implicitly so that no rate can cool the air below it.
        let rate = params.cooling_rate
            + equations::radiative_cooling_rate(
                params.radiative_absorption,
                params.ambient_temperature,
                mixed,
            );
        // As a factor, as before radiation: with it off, the benches step bit for bit as they did.
        let cooling = 1.0 / (1.0 + rate * dt);
        let t_new = params.ambient_temperature + (mixed - params.ambient_temperature) * cooling;
        let confinement = if params.vorticity_confinement > 0.0 {
            equations::vorticity_confinement(
                params.vorticity_confinement,
                params.mass,
                kernel,
                i,
                neighbors,
                &p.densities,
                &self.vorticities,
            )
        } else {
            Vec3::ZERO
        };
        let acceleration = params.viscosity * laplacians.velocity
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
            + wind.push
            + confinement;
        // Implicit drag towards the air around it, stable at any rate; in an open box only in
        // the sponge along its open faces.
        let sponge = self.domain.sponge_weight(p.positions[i], kernel.support());
        let drag = 1.0 / (1.0 + params.air_drag * sponge * dt);
        let u = wind.air + (p.velocities[i] + acceleration * dt - wind.air) * drag;
        NextState {
            velocity: equations::clamp_speed(u, wind.air, params.max_speed),
            temperature: t_new,
            acceleration,
            composition,
            heat_release,
        }
    }

    /// Particle `i`'s velocity and temperature Laplacians (eqs. 11, 12), the solids' share
    /// included, and with `burning` what its gas is made of (solids exchange none).
    fn laplacians(
        &self,
        i: usize,
        params: &SphParams,
        kernel: &impl SmoothingKernel,
        burning: bool,
    ) -> equations::Laplacians {
        let p = &self.particles;
        let neighbors = self.neighbors.of(i);
        let solid = self.boundary_neighbors_of(i);
        let (solid_velocity, solid_temperature) = match &self.boundary {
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
        let fluid = equations::fluid_laplacians(
            params.mass,
            kernel,
            i,
            neighbors,
            &p.densities,
            &p.velocities,
            &p.temperatures,
            burning.then_some(&p.compositions[..]),
            params.ambient_temperature,
        );
        equations::Laplacians {
            velocity: fluid.velocity + solid_velocity,
            temperature: fluid.temperature + solid_temperature,
            ..fluid
        }
    }

    /// Moves every particle by its new velocity (the end of the `compute_forces` pass): out of
    /// the solids, and through the faces, where air that leaves through an open one comes back
    /// in at the opposite one as the air around the volume there (the ambient temperature, the
    /// velocity of the wind and the zones).
    fn integrate(&mut self, params: &SphParams, wind_zones: &[VolumeWindZone]) {
        let dt = params.time_step;
        let p = &mut self.particles;
        for ((((x, u), t), c), q) in p
            .positions
            .iter_mut()
            .zip(&mut p.velocities)
            .zip(&mut p.temperatures)
            .zip(&mut p.compositions)
            .zip(&mut p.heat_releases)
        {
            let mut unwrapped = *x + *u * dt;
            // No air ends a step inside a solid: where it moved to, nor where it comes back
            // in if it wrapped round.
            if let Some(boundary) = &self.boundary {
                (unwrapped, *u) = boundary.resolve(unwrapped, *u);
            }
            // Air that leaves through an open face comes back in at the opposite one as fresh
            // ambient air, moving as the air around it does there: the room's air, entering
            // at the wind's speed upwind and at rest under a plume, not the jet that left.
            let recycled = self.domain.leaves_through_open_face(unwrapped);
            *x = self.domain.wrap_position(unwrapped);
            if recycled {
                *t = params.ambient_temperature;
                *u = WindAt::new(params, wind_zones, *x).air;
                *c = Composition::AIR;
                *q = 0.0;
            }
            if let Some(boundary) = &self.boundary {
                let (moved, v) = boundary.resolve(*x, *u);
                (*x, *u) = (self.domain.wrap_position(moved), v);
            }
        }
    }
}

/// One particle's state after the force pass, before the move.
#[derive(Clone, Copy, Debug, Default)]
struct NextState {
    velocity: Vec3,
    temperature: f32,
    acceleration: Vec3,
    composition: Composition,
    heat_release: f32,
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
pub(super) fn for_each_chunk<T: Send>(
    threads: usize,
    items: &mut [T],
    f: impl Fn(usize, &mut [T]) + Sync,
) {
    let chunk = chunk_size(threads, items.len());
    if chunk >= items.len() {
        return f(0, items);
    }
    share_out(threads, items.chunks_mut(chunk).enumerate(), |(k, part)| {
        f(k * chunk, part)
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn air_leaving_through_an_open_face_comes_back_in_as_the_surrounding_air() {
        let settings = crate::FireSettings::default();
        let size = Vec3::splat(4.0);
        let surrounding = Vec3::new(0.3, 0.0, -0.1);
        let params = SphParams {
            gravity: Vec3::ZERO,
            air_velocity: surrounding,
            ..settings.sph_params(Vec3::ZERO, Vec3::ZERO)
        };
        // Two hot particles near the top, one fast enough to cross it in a step, the other in
        // the sponge beneath it; open only along y, then only along x.
        let run = |open: glam::BVec3| {
            let mut particles = Particles::at_rest(
                vec![Vec3::new(0.0, 1.99, 0.0), Vec3::new(1.0, 1.8, 1.0)],
                600.0,
            );
            particles.velocities[0] = Vec3::Y * 1.0;
            let domain = Domain::periodic(size).with_open_faces(open);
            let mut solver = FireSolver::new(domain, particles);
            solver.step(&params, &settings.kernel(), &[], &[]);
            solver.particles().clone()
        };
        let open_top = run(glam::BVec3::new(false, true, false));
        // It wrapped to the bottom as the surrounding air: at its temperature and velocity.
        assert!(open_top.positions[0].y < -1.9, "{}", open_top.positions[0]);
        assert_eq!(open_top.velocities[0], surrounding);
        assert_eq!(open_top.temperatures[0], settings.ambient_temperature);
        // The one that stayed inside only cooled, and the sponge's drag moves it towards the
        // surrounding air.
        assert!(open_top.temperatures[1] > 500.0);
        assert!(open_top.velocities[1].x > 0.0 && open_top.velocities[1].z < 0.0);
        // Through a periodic face the air comes back as hot and fast as it left.
        let open_sides = run(glam::BVec3::new(true, false, false));
        assert!(open_sides.positions[0].y < -1.9);
        assert!(open_sides.temperatures[0] > 500.0);
        assert!(open_sides.velocities[0].y > 0.9);
    }

    #[test]
    fn fuel_vapour_mixes_at_its_lewis_number_share_of_oxygens_rate_and_smoke_not_at_all() {
        let settings = crate::FireSettings::default();
        let params = settings.sph_params(Vec3::ZERO, Vec3::ZERO);
        let spacing = settings.rest_spacing();
        let domain = Domain::periodic(Vec3::splat(8.0 * spacing));
        let (positions, _) = lattice_fill(&domain, spacing, 512);
        // Between condensation and ignition, where nothing burns or condenses: one particle
        // holds fuel and smoke, and as much less oxygen than air as it holds fuel.
        let mut particles = Particles::at_rest(positions, 400.0);
        let own = Composition {
            fuel: 0.1,
            oxygen: combustion::AIR_OXYGEN - 0.1,
            smoke: 0.1,
        };
        particles.compositions[0] = own;
        let mut solver = FireSolver::new(domain, particles);
        solver.step(&params, &settings.kernel(), &[], &[]);
        let after = &solver.particles().compositions;
        let centre = after
            .iter()
            .copied()
            .max_by(|a, b| a.fuel.total_cmp(&b.fuel))
            .unwrap();
        let (fuel_out, oxygen_in) = (own.fuel - centre.fuel, centre.oxygen - own.oxygen);
        println!("fuel out {fuel_out:.3e}, oxygen in {oxygen_in:.3e}");
        assert!(oxygen_in > 1e-4, "oxygen mixed in: {oxygen_in}");
        let lewis = settings.combustion.fuel_lewis_number;
        assert!(
            (fuel_out / oxygen_in * lewis - 1.0).abs() < 1e-3,
            "fuel out {fuel_out} against oxygen in {oxygen_in} at Le {lewis}"
        );
        // Each fraction's total is kept; the smoke stays where it was.
        let total: Vec3 = after.iter().map(|c| c.to_vec3()).sum();
        let air = combustion::AIR_OXYGEN * (after.len() - 1) as f32;
        let kept = Vec3::new(0.1, air + own.oxygen, 0.1);
        assert!(
            ((total - kept) / kept).abs().max_element() < 1e-5,
            "{total} against {kept}"
        );
        assert_eq!(centre.smoke, own.smoke);
        assert_eq!(after.iter().filter(|c| c.smoke != 0.0).count(), 1);
    }

    #[test]
    fn a_step_is_the_same_bit_for_bit_on_any_number_of_threads() {
        let settings = crate::FireSettings::default();
        let bench = crate::paper::TestBench::Bench2;
        let domain = Domain::periodic(bench.volume_size());
        let (positions, _) = lattice_fill(&domain, settings.rest_spacing(), 3000);
        let (wick, wick_size) = bench.heat_source();
        let heat = [SourceBox::holding(
            Affine3A::from_translation(-wick),
            wick_size * 0.5,
            settings.heat_source_temperature,
        )];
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
}
