//! Benchmark of the simulation backends on bench 2's scene scaled to several particle counts:
//! particle-steps per second and mean neighbours per particle for the GPU path (compute
//! shaders in a headless Bevy app), the CPU grid solver on one thread and on every core, and
//! the paper's all-pairs loop, each as a ratio to the single-threaded grid solver.
//!
//! ```text
//! cargo run --example benchmark            # all three (the dev profile is optimised)
//! cargo run --example benchmark -- --gpu   # GPU only
//! cargo run --example benchmark -- --cpu   # CPU only
//! cargo run --example benchmark -- --sizes 1000,100000
//! ```
//!
//! The GPU figure is wall time from the first to the last substep, the GPU waited on through
//! the stats readback at both ends; it includes Bevy's per-frame overhead, spread over 8
//! substeps a frame.

#[path = "../tests/support/headless.rs"]
mod headless;

use bevy::prelude::*;
use bevy_sph_fire::prelude::*;
use bevy_sph_fire::sim::grid::Domain;
use bevy_sph_fire::sim::{FireSolver, HeatBox, NeighborSearch, Particles, lattice_fill};
use bevy_sph_fire::{FireClock, FireStats, GpuFireStatus};
use glam::Affine3A;
use headless::{headless_gpu_app, set_frame_time};
use std::time::Instant;

/// Substeps per frame on the GPU, so the frame's own cost is spread thin (at Δt = 0.03 s,
/// 0.24 s a frame: under `Time<Virtual>`'s 0.25 s cap on one frame's delta).
const GPU_SUBSTEPS: u32 = 8;

/// Bench 2's scene scaled to about `target` particles: a 1:2:1 box at rest spacing with a
/// three-spacing heat source low in it.
struct ScaledScene {
    size: Vec3,
    budget: usize,
    wick: Vec3,
    wick_size: Vec3,
}

impl ScaledScene {
    fn new(settings: &FireSettings, target: usize) -> Self {
        let spacing = settings.rest_spacing();
        let width = (target as f32 / 2.0).cbrt().round() * spacing;
        Self {
            size: Vec3::new(width, 2.0 * width, width),
            budget: target,
            wick: Vec3::new(0.0, -0.6 * width, 0.0),
            wick_size: Vec3::splat(3.0 * spacing),
        }
    }
}

fn cpu_rate(
    settings: &FireSettings,
    scene: &ScaledScene,
    search: NeighborSearch,
    threads: usize,
) -> (usize, f64, f32) {
    let domain = Domain::periodic(scene.size);
    let (positions, _) = lattice_fill(&domain, settings.rest_spacing(), scene.budget);
    let heat = [HeatBox {
        volume_to_box: Affine3A::from_translation(-scene.wick),
        half_extents: scene.wick_size * 0.5,
        temperature: settings.heat_source_temperature,
    }];
    let kernel = settings.kernel();
    let params = settings.sph_params(settings.gravity, Vec3::ZERO);
    let n = positions.len();
    let particles = Particles::at_rest(positions, settings.ambient_temperature);
    let mut solver = FireSolver::new(domain, particles)
        .with_search(search)
        .with_threads(threads);
    // Warm up until the flame has formed, so the timing sees moving, heated air.
    for _ in 0..30 {
        solver.step(&params, &kernel, &heat);
    }
    let steps = (300_000 / n).clamp(3, 100);
    let start = Instant::now();
    for _ in 0..steps {
        solver.step(&params, &kernel, &heat);
    }
    let rate = (steps * n) as f64 / start.elapsed().as_secs_f64();
    (n, rate, solver.mean_neighbors())
}

/// Pumps frames that advance no time until the GPU reports `steps` substeps done.
fn wait_for_gpu(app: &mut App, volume: Entity, steps: u64) -> GpuFireStatus {
    set_frame_time(app, 0.0);
    for _ in 0..10_000 {
        app.update();
        if let Some(status) = app.world().get::<GpuFireStatus>(volume)
            && status.steps >= steps
        {
            return *status;
        }
    }
    panic!(
        "the GPU never reported {steps} substeps of {volume}: {:?}, {:?}",
        app.world().get::<GpuFireStatus>(volume),
        app.world().get::<FireStats>(volume)
    );
}

fn gpu_rate(app: &mut App, settings: &FireSettings, scene: &ScaledScene) -> (u32, f64, f32) {
    let volume = app
        .world_mut()
        .spawn(FireVolume::new(scene.size, scene.budget as u32))
        .id();
    let source = app
        .world_mut()
        .spawn((
            HeatSource::new(scene.wick_size),
            Transform::from_translation(scene.wick),
        ))
        .id();
    let frame = settings.time_step * GPU_SUBSTEPS as f32;
    // Warm up: substeps are skipped until the shaders have loaded and compiled.
    set_frame_time(app, frame);
    let mut warm_frames = 0;
    while app
        .world()
        .get::<GpuFireStatus>(volume)
        .is_none_or(|s| s.steps < 4 * GPU_SUBSTEPS as u64)
    {
        app.update();
        warm_frames += 1;
        assert!(
            warm_frames < 1000,
            "the GPU never started stepping {volume}"
        );
    }
    // Let the reports catch up with what was submitted.
    set_frame_time(app, 0.0);
    for _ in 0..5 {
        app.update();
    }
    let warm = app.world().get::<GpuFireStatus>(volume).unwrap().steps;
    let n = app.world().get::<FireStats>(volume).unwrap().particles;
    let frames = ((2_000_000 / n.max(1)) / GPU_SUBSTEPS).clamp(2, 50);
    let start = Instant::now();
    set_frame_time(app, frame);
    let mut done = warm;
    for _ in 0..frames {
        app.update();
        done += app
            .world()
            .get::<FireClock>(volume)
            .unwrap()
            .steps_this_frame() as u64;
    }
    let status = wait_for_gpu(app, volume, done);
    let elapsed = start.elapsed();
    app.world_mut().despawn(volume);
    app.world_mut().despawn(source);
    let rate = ((done - warm) * n as u64) as f64 / elapsed.as_secs_f64();
    (n, rate, status.mean_neighbors)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let gpu = !args.iter().any(|a| a == "--cpu");
    let cpu = !args.iter().any(|a| a == "--gpu");
    let sizes: Vec<usize> = args
        .iter()
        .position(|a| a == "--sizes")
        .and_then(|i| args.get(i + 1))
        .map(|list| list.split(',').filter_map(|s| s.parse().ok()).collect())
        .unwrap_or_else(|| vec![1_000, 3_000, 10_000, 30_000]);
    let settings = FireSettings {
        max_substeps: GPU_SUBSTEPS,
        ..TestBench::Bench2.settings()
    };
    println!(
        "bench 2 scene, Δt = {} s, s = {:.3}",
        settings.time_step, settings.smoothing_length
    );
    let mut app = if gpu {
        match headless_gpu_app(settings.clone(), 0.0) {
            Ok(app) => Some(app),
            Err(reason) => {
                println!("no GPU backend: {reason}");
                None
            }
        }
    } else {
        None
    };
    if let Some(app) = &app {
        use bevy::render::renderer::RenderAdapter;
        let info = app
            .world()
            .get_resource::<RenderAdapter>()
            .map(|adapter| {
                let info = adapter.get_info();
                format!("{} ({:?}, {})", info.name, info.backend, info.driver_info)
            })
            .unwrap_or_else(|| "unknown".into());
        println!("GPU adapter: {info}");
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "{:>9}  {:>14}  {:>18}  {:>10}  {:>12}",
        "particles", "backend", "particle-steps/s", "neighbours", "× CPU grid 1t"
    );
    for &target in &sizes {
        let scene = ScaledScene::new(&settings, target);
        let mut rows: Vec<(usize, String, f64, f32)> = Vec::new();
        if cpu {
            let mut runs = vec![
                ("CPU grid, 1 thread".to_string(), NeighborSearch::Grid, 1),
                (
                    format!("CPU grid, {cores} threads"),
                    NeighborSearch::Grid,
                    cores,
                ),
            ];
            if target <= 10_000 {
                // The paper's loop, on one thread; minutes per step above this.
                runs.push(("CPU all-pairs".to_string(), NeighborSearch::AllPairs, 1));
            }
            for (name, search, threads) in runs {
                let (n, rate, neighbours) = cpu_rate(&settings, &scene, search, threads);
                rows.push((n, name, rate, neighbours));
            }
        }
        if let Some(app) = &mut app {
            let (n, rate, neighbours) = gpu_rate(app, &settings, &scene);
            rows.push((n as usize, "GPU".to_string(), rate, neighbours));
        }
        // The single-threaded grid solver is the yardstick.
        let reference = rows.first().filter(|_| cpu).map(|r| r.2);
        for (n, name, rate, neighbours) in rows {
            let ratio = reference.map_or("".to_string(), |r| format!("{:.2}", rate / r));
            println!("{n:>9}  {name:>14}  {rate:>18.0}  {neighbours:>10.1}  {ratio:>12}");
        }
    }
}
