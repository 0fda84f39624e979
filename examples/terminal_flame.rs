//! A candle flame drawn in the terminal: the paper's test bench run headless, with the flame
//! printed as ASCII art (a side view) and its [`FireStats`] over time.
//!
//! ```text
//! cargo run --example terminal_flame -- [--bench N] [--seconds S] [--gust]
//! ```
//!
//! `--gust` sends a sideways [`WindGust`] halfway through. The simulation runs as fast as the
//! CPU allows, at the bench's time step, with no window or GPU.

#[path = "../tests/support/headless.rs"]
mod headless;

use bevy::prelude::*;
use bevy_sph_fire::CpuSimulation;
use bevy_sph_fire::paper::TestBench;
use bevy_sph_fire::prelude::*;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .map(|s| {
                s.parse::<f32>()
                    .unwrap_or_else(|_| panic!("{flag} takes a number"))
            })
    };
    let bench = match value("--bench").unwrap_or(2.0) as u32 {
        1 => TestBench::Bench1,
        2 => TestBench::Bench2,
        3 => TestBench::Bench3,
        4 => TestBench::Bench4,
        5 => TestBench::Bench5,
        n => panic!("--bench takes 1 to 5, not {n}"),
    };
    let seconds = value("--seconds").unwrap_or(8.0);
    let gust = args.iter().any(|a| a == "--gust");

    let settings = bench.settings();
    let dt = settings.time_step;
    let mut app = headless::cpu_app(settings);
    let (wick, wick_size) = bench.heat_source();
    let volume = app.world_mut().spawn(FireVolume::for_bench(bench)).id();
    app.world_mut().spawn((
        HeatSource::new(wick_size),
        Transform::from_translation(wick),
    ));

    println!("{bench:?}: {} particles", bench.settings().particle_count);
    println!("   t (s)  flame  centroid (x, y)     size (w x h)   max T (°C)");
    let frames = (seconds / dt).round() as u32;
    let started = Instant::now();
    for frame in 1..=frames {
        if gust && frame == frames / 2 {
            app.world_mut()
                .write_message(WindGust::new(Vec3::X, 15.0).with_envelope(0.5, 1.5, 0.5));
        }
        app.update();
        if frame % (0.5 / dt).round() as u32 == 0 {
            let stats = *app.world().get::<FireStats>(volume).unwrap();
            let size = stats.size();
            println!(
                "{:8.2}  {:5}  ({:6.2}, {:6.2})  {:5.2} x {:5.2}   {:7.1}",
                frame as f32 * dt,
                stats.flame_particles,
                stats.centroid.x,
                stats.centroid.y,
                size.x,
                size.y,
                stats.max_temperature
            );
        }
    }
    let elapsed = started.elapsed().as_secs_f32();
    let simulation = app.world().get::<CpuSimulation>(volume).unwrap();
    let solver = simulation.solver();
    println!(
        "{frames} steps in {elapsed:.2} s ({:.0} particle-steps/s, {:.1} neighbours/particle)",
        frames as f32 * solver.particles().len() as f32 / elapsed,
        solver.mean_neighbors()
    );
    print_side_view(solver, bench.settings().flame_threshold);
}

/// Prints the x-y projection of the volume: `#` flame, `+` hot air, `.` warm air.
fn print_side_view(solver: &bevy_sph_fire::sim::FireSolver, threshold: f32) {
    let size = solver.domain().size;
    let (cols, rows) = (40usize, 40usize);
    let mut hottest = vec![f32::NEG_INFINITY; cols * rows];
    let particles = solver.particles();
    for (p, &t) in particles.positions.iter().zip(&particles.temperatures) {
        let u = ((p.x / size.x + 0.5) * cols as f32).clamp(0.0, cols as f32 - 1.0) as usize;
        let v = ((0.5 - p.y / size.y) * rows as f32).clamp(0.0, rows as f32 - 1.0) as usize;
        let cell = &mut hottest[v * cols + u];
        *cell = cell.max(t);
    }
    for row in hottest.chunks(cols) {
        let line: String = row
            .iter()
            .map(|&t| match t {
                t if t > threshold => '#',
                t if t > threshold * 0.5 => '+',
                t if t > 100.0 => '.',
                _ => ' ',
            })
            .collect();
        println!("|{line}|");
    }
}
