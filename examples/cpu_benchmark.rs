//! Benchmark of the CPU reference solver: particle-steps per second and mean neighbours per
//! particle, for the uniform grid and the paper's all-pairs loop, on bench 2's scene scaled to
//! several particle counts.
//!
//! ```text
//! cargo run --example cpu_benchmark
//! ```

use bevy_sph_fire::prelude::*;
use bevy_sph_fire::sim::grid::Domain;
use bevy_sph_fire::sim::{FireSolver, HeatBox, NeighborSearch, Particles, lattice_fill};
use glam::{Affine3A, Vec3};
use std::time::Instant;

fn main() {
    let settings = TestBench::Bench2.settings();
    let spacing = settings.rest_spacing();
    let kernel = settings.kernel();
    let params = settings.sph_params(settings.gravity, Vec3::ZERO);
    println!(
        "bench 2 scene, Δt = {} s, s = {:.3}",
        settings.time_step, settings.smoothing_length
    );
    println!(
        "{:>9}  {:>9}  {:>18}  {:>10}",
        "particles", "search", "particle-steps/s", "neighbours"
    );
    for target in [1_000usize, 3_000, 10_000, 30_000] {
        let width = (target as f32 / 2.0).cbrt() * spacing;
        let domain = Domain::periodic(Vec3::new(width, 2.0 * width, width));
        let (positions, _) = lattice_fill(&domain, spacing, target);
        let heat = [HeatBox {
            volume_to_box: Affine3A::from_translation(Vec3::new(0.0, 0.6 * width, 0.0)),
            half_extents: Vec3::splat(1.5 * spacing),
            temperature: settings.heat_source_temperature,
        }];
        for search in [NeighborSearch::Grid, NeighborSearch::AllPairs] {
            if search == NeighborSearch::AllPairs && target > 10_000 {
                continue; // minutes per step
            }
            let particles = Particles::at_rest(positions.clone(), settings.ambient_temperature);
            let mut solver = FireSolver::new(domain, particles).with_search(search);
            // Warm up until the flame has formed, so the timing sees moving, heated air.
            for _ in 0..30 {
                solver.step(&params, &kernel, &heat);
            }
            let steps = (300_000 / positions.len()).clamp(3, 100);
            let start = Instant::now();
            for _ in 0..steps {
                solver.step(&params, &kernel, &heat);
            }
            let rate = (steps * positions.len()) as f64 / start.elapsed().as_secs_f64();
            println!(
                "{:>9}  {:>9}  {:>18.0}  {:>10.1}",
                positions.len(),
                format!("{search:?}"),
                rate,
                solver.mean_neighbors()
            );
        }
    }
}
