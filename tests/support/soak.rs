//! Long runs of every Table 1 bench: does every particle stay finite, does the particle count
//! hold, and how long does it take. Shared by the `soak` example (100,000 CPU steps and 20,000
//! GPU steps a bench) and a CI-sized test.

// Each includer uses only some of these helpers.
#![allow(dead_code)]

use bevy::prelude::*;
use bevy_sph_fire::paper::TestBench;
use bevy_sph_fire::prelude::*;
use bevy_sph_fire::sim::grid::Domain;
use bevy_sph_fire::sim::{FireSolver, Particles, SourceBox, lattice_fill};
use std::time::Instant;

/// What a soak run saw.
#[derive(Clone, Debug)]
pub struct SoakReport {
    /// The bench.
    pub bench: TestBench,
    /// `"CPU"` or `"GPU"`.
    pub backend: &'static str,
    /// Solver steps taken.
    pub steps: u64,
    /// Particles at the start and at the end.
    pub particles: (usize, usize),
    /// Whether every position, velocity and temperature was finite at the end (and, on the
    /// CPU, after every step).
    pub finite: bool,
    /// Times the plugin refilled the volume because its particles went non-finite (on the
    /// GPU, where a refill would otherwise hide a NaN from `finite`; the CPU soak steps the
    /// solver itself and checks every step).
    pub refills: u32,
    /// Wall-clock seconds.
    pub seconds: f64,
}

impl SoakReport {
    /// Whether the run held: every particle finite, none refilled, none lost.
    pub fn held(&self) -> bool {
        self.finite && self.refills == 0 && self.particles.0 == self.particles.1
    }
}

impl std::fmt::Display for SoakReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:?} on the {}: {} steps in {:.1} s, particles {} → {}, {} refills, {}",
            self.bench,
            self.backend,
            self.steps,
            self.seconds,
            self.particles.0,
            self.particles.1,
            self.refills,
            if self.finite {
                "every particle finite"
            } else {
                "NON-FINITE PARTICLES"
            }
        )
    }
}

/// The bench's domain and the particles the plugin fills it with.
fn bench_fill(bench: TestBench) -> (Domain, Vec<Vec3>) {
    let settings = bench.settings();
    let domain = Domain::periodic(FireVolume::for_bench(bench).size);
    let (positions, _) = lattice_fill(
        &domain,
        settings.rest_spacing(),
        settings.particle_count as usize,
    );
    (domain, positions)
}

/// Steps `bench`'s scene `steps` times on the CPU solver, checking every step.
pub fn soak_cpu(bench: TestBench, steps: u64) -> SoakReport {
    let settings = bench.settings();
    let (domain, positions) = bench_fill(bench);
    let (wick, wick_size) = bench.heat_source();
    let heat = [SourceBox::holding(
        bevy::math::Affine3A::from_translation(-wick),
        wick_size * 0.5,
        settings.heat_source_temperature,
    )];
    let n = positions.len();
    let mut solver = FireSolver::new(
        domain,
        Particles::at_rest(positions, settings.ambient_temperature),
    );
    let params = settings.sph_params(settings.gravity, Vec3::ZERO);
    let kernel = settings.kernel();
    let start = Instant::now();
    let mut finite = true;
    for _ in 0..steps {
        solver.step(&params, &kernel, &heat, &[]);
        finite &= solver.particles().is_finite();
    }
    SoakReport {
        bench,
        backend: "CPU",
        steps,
        particles: (n, solver.particles().len()),
        finite,
        refills: 0,
        seconds: start.elapsed().as_secs_f64(),
    }
}

/// Steps `bench`'s scene about `steps` times on the GPU of `app` (a headless app with the fire
/// on the GPU backend, see `headless.rs`), in frames of `max_steps_per_frame` steps, then reads the
/// particles back and checks them.
pub fn soak_gpu(
    mut app: App,
    bench: TestBench,
    steps: u64,
    read_particles: impl Fn(&mut App, Entity, u64) -> bevy_sph_fire::FireParticlesReadback,
) -> SoakReport {
    let settings = bench.settings();
    let (wick, wick_size) = bench.heat_source();
    let volume = app.world_mut().spawn(FireVolume::for_bench(bench)).id();
    app.world_mut().spawn((
        HeatSource::new(wick_size),
        Transform::from_translation(wick),
    ));
    let per_frame = settings.max_steps_per_frame as u64 * settings.solver_steps_per_step() as u64;
    // Frames of no time first, so that buffers and pipelines are ready when the clock runs.
    let frame_time = |app: &mut App, seconds: f32| {
        app.insert_resource(bevy::time::TimeUpdateStrategy::ManualDuration(
            std::time::Duration::from_secs_f32(seconds),
        ));
    };
    frame_time(&mut app, 0.0);
    for _ in 0..3 {
        app.update();
    }
    let n = bench_fill(bench).1.len();
    frame_time(
        &mut app,
        settings.time_step * settings.max_steps_per_frame as f32,
    );
    let start = Instant::now();
    for _ in 0..steps.div_ceil(per_frame) {
        app.update();
    }
    frame_time(&mut app, 0.0);
    let readback = read_particles(&mut app, volume, 1);
    let seconds = start.elapsed().as_secs_f64();
    let particles = &readback.particles;
    let finite = particles
        .iter()
        .all(|p| p.position().is_finite() && p.velocity().is_finite() && p.temperature.is_finite());
    let refills = app
        .world()
        .get::<FireVolumeStatus>(volume)
        .map_or(0, |status| status.refills());
    SoakReport {
        bench,
        backend: "GPU",
        steps: readback.steps,
        particles: (n, particles.len()),
        finite,
        refills,
        seconds,
    }
}
