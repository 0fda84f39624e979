//! The paper's Figure 3 protocol on the GPU path: frames per second against particle count,
//! with a heat source and without. Particles are added in steps; at each count the frame
//! rate is the mean of the last 10 frames' rates; the run stops once it falls below 10 fps.
//! It writes `figure3.csv` and `figure3.png` into the folder named by `--out`.
//!
//! ```text
//! cargo run --example figure3 -- --out figure3-out
//! cargo run --example figure3 -- --out figure3-out --max 20000
//! ```
//!
//! One frame is one solver step of bench 2's `Δt`, as in the paper, in a headless app (bench
//! 2's box and wick burning the default fire, [`FireSettings::default`]): the
//! GPU is waited on at the end of every frame, so a frame's time is the simulation's whole
//! cost, Bevy's per-frame work included; nothing is drawn (no camera), so the figures are the
//! simulation's, not the paper's simulation-plus-billboards.
//!
//! The step: 500 particles, the paper's, up to 5,000 (about where the paper's O(n²) loop
//! fell below 10 fps); past that a quarter of the count, rounded to 500, so the curve keeps
//! even spacing on the way to the far larger counts the grid search reaches, in tens of
//! points rather than hundreds.

#[path = "../tests/support/headless.rs"]
mod headless;
#[path = "support/plot.rs"]
mod plot;
#[path = "support/scaled_scene.rs"]
mod scaled_scene;

use bevy::prelude::*;
use bevy::render::RenderApp;
use bevy::render::render_resource::PollType;
use bevy::render::renderer::RenderDevice;
use bevy_sph_fire::GpuFireStatus;
use bevy_sph_fire::prelude::*;
use headless::{headless_gpu_app, set_frame_time};
use scaled_scene::ScaledScene;
use std::path::PathBuf;
use std::time::Instant;

/// The frame rate below which the protocol stops.
const STOP_BELOW_FPS: f64 = 10.0;
/// Frames whose rates are averaged at each count.
const MEASURED_FRAMES: usize = 10;

/// The next particle count after `n` (see the module docs).
fn next_count(n: usize) -> usize {
    if n < 5_000 {
        n + 500
    } else {
        n + ((n / 4) as f64 / 500.0).round() as usize * 500
    }
}

/// One frame, waited on until the GPU is done with it; its length in seconds.
fn timed_frame(app: &mut App) -> f64 {
    let start = Instant::now();
    app.update();
    let device = app.sub_app(RenderApp).world().resource::<RenderDevice>();
    // Only fails if the device is lost, which the next frame would report anyway.
    let _ = device.poll(PollType::wait_indefinitely());
    start.elapsed().as_secs_f64()
}

/// The frame rate at about `target` particles, heated or not: (particles, fps).
fn measure(app: &mut App, settings: &FireSettings, target: usize, heated: bool) -> (u32, f64) {
    let scene = ScaledScene::new(settings, target);
    let (volume, source) = scene.spawn(app.world_mut(), heated);
    set_frame_time(app, settings.time_step);
    // Frames skip stepping until the buffers exist (and, the first time, the shaders compile).
    let mut frames = 0;
    while app
        .world()
        .get::<GpuFireStatus>(volume)
        .is_none_or(|s| s.steps < 2)
    {
        app.update();
        frames += 1;
        assert!(frames < 1000, "the GPU never started stepping");
    }
    let times: Vec<f64> = (0..MEASURED_FRAMES + 5).map(|_| timed_frame(app)).collect();
    let last = &times[times.len() - MEASURED_FRAMES..];
    let fps = last.iter().map(|t| 1.0 / t).sum::<f64>() / MEASURED_FRAMES as f64;
    let particles = app
        .world()
        .get::<FireStats>(volume)
        .map_or(0, |s| s.particles);
    app.world_mut().despawn(volume);
    if let Some(source) = source {
        app.world_mut().despawn(source);
    }
    (particles, fps)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let Some(out) = value("--out").map(PathBuf::from) else {
        eprintln!("usage: cargo run --example figure3 -- --out DIR [--max PARTICLES]");
        std::process::exit(2);
    };
    let max: usize = value("--max")
        .and_then(|m| m.parse().ok())
        .unwrap_or(usize::MAX);
    let settings = FireSettings::default();
    let mut app = match headless_gpu_app(settings.clone(), settings.time_step) {
        Ok(app) => app,
        Err(reason) => {
            eprintln!("no GPU backend: {reason}");
            std::process::exit(1);
        }
    };
    {
        use bevy::render::renderer::RenderAdapter;
        if let Some(adapter) = app.world().get_resource::<RenderAdapter>() {
            let info = adapter.get_info();
            println!(
                "GPU adapter: {} ({:?}, {})",
                info.name, info.backend, info.driver_info
            );
        }
    }
    println!("{:>14}  {:>9}  {:>8}", "configuration", "particles", "fps");
    let mut series = Vec::new();
    let mut rows = Vec::new();
    for (name, heated) in [("with heat", true), ("without heat", false)] {
        let mut points = Vec::new();
        let mut target = 500;
        while target <= max {
            let (particles, fps) = measure(&mut app, &settings, target, heated);
            println!("{name:>14}  {particles:>9}  {fps:>8.1}");
            points.push((particles as f64, fps));
            rows.push(vec![
                name.to_string(),
                particles.to_string(),
                format!("{fps:.2}"),
            ]);
            if fps < STOP_BELOW_FPS {
                break;
            }
            target = next_count(target);
        }
        series.push(plot::Series {
            name: name.to_string(),
            points,
        });
    }
    let written = std::fs::create_dir_all(&out)
        .map_err(Into::into)
        .and_then(|()| {
            plot::write_csv(
                &out.join("figure3.csv"),
                &["configuration", "particles", "fps"],
                &rows,
            )
        })
        .and_then(|()| {
            plot::write_line_plot(
                &out.join("figure3.png"),
                &plot::PlotSpec {
                    title: "Figure 3 protocol: GPU path, bench 2",
                    x_label: "particles",
                    y_label: "frames per second",
                    log_log: false,
                    legend: plot::SeriesLabelPosition::UpperRight,
                },
                &series,
            )
        });
    if let Err(e) = written {
        eprintln!("could not write to {}: {e}", out.display());
        std::process::exit(1);
    }
    println!("wrote {0}/figure3.csv and {0}/figure3.png", out.display());
}
