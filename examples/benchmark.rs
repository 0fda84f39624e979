//! Throughput benchmark on bench 2's scene (its box and wick, burning the default fire,
//! [`FireSettings::default`]), scaled from 1,000 particles up: the paper's
//! all-pairs loop, the CPU grid solver on one thread and on every core, and the GPU path
//! (compute shaders in a headless Bevy app), in one run. For each path and size it prints the
//! particles, mean neighbours per particle, seconds per step, particle-steps per second and
//! the ratio to the single-threaded grid solver; then each path's cost per particle-step at
//! its smallest and largest size, and on the GPU where each substep's time goes.
//!
//! ```text
//! cargo run --example benchmark                       # every path
//! cargo run --example benchmark -- --gpu              # GPU only (--cpu: CPU only)
//! cargo run --example benchmark -- --sizes 1000,100000
//! cargo run --example benchmark -- --budget 20        # seconds one measurement may take
//! cargo run --example benchmark -- --json             # one JSON object on stdout
//! cargo run --example benchmark -- --out bench-out    # CSV and a log–log PNG plot there
//! ```
//!
//! Each path goes up the sizes until its next measurement is projected past the budget (from
//! its cost per step and how that grew between its last two sizes), so the O(n²) loop stops
//! early and the GPU reaches 1,000,000 where it can.
//!
//! The grid solver's one-thread and every-core figures are measured in turns of three steps
//! each, so a slow spell of a shared machine falls on both and their ratio holds. Besides
//! the mean over every turn, each gets the rate of its fastest turn and that rate's ratio to
//! the one-thread solver's fastest: the scaling of the code itself, with what other tenants of
//! a shared machine take from the cores left out (they take more from two threads, which
//! both have to finish a step, than from one).
//!
//! The GPU figure is wall time from the first to the last substep, the GPU waited on through
//! the stats readback at both ends, so it includes Bevy's per-frame overhead. The per-stage
//! breakdown comes from Bevy's render diagnostics: GPU timestamps around each stage's
//! dispatches where the adapter has timestamp queries inside passes; without them the output
//! says so and only the whole substep's wall time is given.

#[path = "../tests/support/headless.rs"]
mod headless;
#[path = "support/plot.rs"]
mod plot;
#[path = "support/scaled_scene.rs"]
mod scaled_scene;

use bevy::diagnostic::DiagnosticsStore;
use bevy::prelude::*;
use bevy_sph_fire::FIRE_GPU_STAGES;
use bevy_sph_fire::GpuFireStatus;
use bevy_sph_fire::prelude::*;
use bevy_sph_fire::sim::grid::Domain;
use bevy_sph_fire::sim::{FireSolver, NeighborSearch, Particles, SourceBox, lattice_fill};
use glam::Affine3A;
use headless::{gpu_stage_path, profiled_gpu_app, set_frame_time};
use scaled_scene::ScaledScene;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Particle-steps one measurement aims for: enough to average over several steps.
const WORK: usize = 2_000_000;

/// The paths, in the order they run at each size.
#[derive(Clone, Copy, PartialEq)]
enum Path {
    AllPairs,
    /// The grid solver on one thread and on every core, measured in turns.
    Grid,
    Gpu,
}

impl Path {
    /// The names of the rows a measurement of this path gives.
    fn names(self, cores: usize) -> Vec<String> {
        match self {
            Path::AllPairs => vec!["CPU all-pairs (paper)".into()],
            Path::Grid => grid_threads(cores)
                .into_iter()
                .map(|threads| match threads {
                    1 => GRID_ONE_THREAD.into(),
                    n => format!("CPU grid, {n} threads"),
                })
                .collect(),
            Path::Gpu => vec!["GPU".into()],
        }
    }
}

/// The row every other is compared with.
const GRID_ONE_THREAD: &str = "CPU grid, 1 thread";

/// The thread counts the grid solver is measured on: one, and every core.
fn grid_threads(cores: usize) -> Vec<usize> {
    if cores > 1 { vec![1, cores] } else { vec![1] }
}

/// One measurement.
struct Row {
    path: String,
    particles: usize,
    neighbours: f32,
    seconds_per_step: f64,
    /// Seconds per step in the fastest turn, where the steps were timed in turns.
    fastest_turn_seconds_per_step: Option<f64>,
    /// Mean GPU milliseconds per substep of each stage, where timestamps were recorded.
    stages: Vec<(&'static str, f64)>,
}

impl Row {
    fn rate(&self) -> f64 {
        self.particles as f64 / self.seconds_per_step
    }
}

/// The CPU solver on `scene` with `search`, once for each of `threads`: every solver is
/// warmed up, then they step in turns, a few steps each, until each has taken its timed steps,
/// so a slow spell of a shared machine falls on every thread count alike and their ratio
/// stays honest.
fn cpu_rows(
    settings: &FireSettings,
    scene: &ScaledScene,
    search: NeighborSearch,
    threads: &[usize],
) -> Vec<Row> {
    const STEPS_PER_TURN: usize = 3;
    let domain = Domain::periodic(scene.size);
    let (positions, _) = lattice_fill(&domain, settings.rest_spacing(), scene.budget);
    let heat = [SourceBox::holding(
        Affine3A::from_translation(-scene.wick),
        scene.wick_size * 0.5,
        settings.heat_source_temperature,
    )];
    let kernel = settings.kernel();
    let params = settings.sph_params(settings.gravity, Vec3::ZERO);
    let n = positions.len();
    let (warm, steps) = cpu_steps(n);
    // Warm up, so the timing sees moving, heated air.
    let mut solvers: Vec<(FireSolver, f64, f64)> = threads
        .iter()
        .map(|&threads| {
            let particles = Particles::at_rest(positions.clone(), settings.ambient_temperature);
            let mut solver = FireSolver::new(domain, particles)
                .with_search(search)
                .with_threads(threads);
            for _ in 0..warm {
                solver.step(&params, &kernel, &heat, &[]);
            }
            (solver, 0.0, f64::INFINITY)
        })
        .collect();
    let mut done = 0;
    while done < steps {
        let turn = STEPS_PER_TURN.min(steps - done);
        for (solver, seconds, fastest) in &mut solvers {
            let timed = Instant::now();
            for _ in 0..turn {
                solver.step(&params, &kernel, &heat, &[]);
            }
            let elapsed = timed.elapsed().as_secs_f64();
            *seconds += elapsed;
            *fastest = fastest.min(elapsed / turn as f64);
        }
        done += turn;
    }
    solvers
        .into_iter()
        .map(|(solver, seconds, fastest)| Row {
            path: String::new(),
            particles: n,
            neighbours: solver.mean_neighbors(),
            seconds_per_step: seconds / steps as f64,
            fastest_turn_seconds_per_step: Some(fastest),
            stages: Vec::new(),
        })
        .collect()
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
        "the GPU never reported {steps} substeps of {volume}: {:?}",
        app.world().get::<GpuFireStatus>(volume),
    );
}

fn gpu_row(app: &mut App, settings: &FireSettings, scene: &ScaledScene) -> Row {
    let (volume, source) = scene.spawn(app.world_mut(), true);
    let (per_frame, frames) = gpu_frames(scene.budget);
    set_frame_time(app, settings.time_step * per_frame as f32);
    // Substeps are skipped until the shaders have compiled and the buffers exist.
    let mut warm_frames = 0;
    while app
        .world()
        .get::<GpuFireStatus>(volume)
        .is_none_or(|s| s.steps < 2 * per_frame as u64)
    {
        app.update();
        warm_frames += 1;
        assert!(warm_frames < 1000, "the GPU never started stepping");
    }
    let warm = wait_for_gpu(app, volume, 0).steps;
    let n = scene.budget.min(
        app.world()
            .get::<FireStats>(volume)
            .map_or(scene.budget, |s| s.particles as usize),
    );
    if let Some(mut store) = app.world_mut().get_resource_mut::<DiagnosticsStore>() {
        for stage in FIRE_GPU_STAGES {
            if let Some(d) = store.get_mut(&gpu_stage_path(stage)) {
                d.clear_history();
            }
        }
    }
    let timed = Instant::now();
    set_frame_time(app, settings.time_step * per_frame as f32);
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
    let elapsed = timed.elapsed().as_secs_f64();
    // A couple more frames so the last timestamps reach the main world.
    for _ in 0..3 {
        app.update();
    }
    let stages = app
        .world()
        .get_resource::<DiagnosticsStore>()
        .map(|store| {
            FIRE_GPU_STAGES
                .iter()
                .filter_map(|&stage| {
                    let d = store.get(&gpu_stage_path(stage))?;
                    let values: Vec<f64> = d.values().copied().collect();
                    (!values.is_empty())
                        .then(|| (stage, values.iter().sum::<f64>() / values.len() as f64))
                })
                .collect()
        })
        .unwrap_or_default();
    app.world_mut().despawn(volume);
    if let Some(source) = source {
        app.world_mut().despawn(source);
    }
    Row {
        path: String::new(),
        particles: n,
        neighbours: status.mean_neighbors,
        seconds_per_step: elapsed / (done - warm) as f64,
        fastest_turn_seconds_per_step: None,
        stages,
    }
}

/// Whether `path`'s next measurement, at `n` particles and `steps` steps (warm-up
/// included), is projected within `budget` seconds, from the cost per step at its last size
/// and how that cost grew between its last two sizes (linearly, after one).
fn fits(rows: &[Row], name: &str, n: usize, steps: usize, budget: f64) -> bool {
    let mine: Vec<&Row> = rows.iter().filter(|r| r.path == name).collect();
    let Some(last) = mine.last() else {
        return true;
    };
    let exponent = match mine.len() {
        1 => 1.0,
        k => {
            let prev = mine[k - 2];
            ((last.seconds_per_step / prev.seconds_per_step).ln()
                / (last.particles as f64 / prev.particles as f64).ln())
            .max(1.0)
        }
    };
    let per_step = last.seconds_per_step * (n as f64 / last.particles as f64).powf(exponent);
    per_step * steps as f64 <= budget
}

/// Steps a CPU measurement of `n` particles takes: warm-up and timed.
fn cpu_steps(n: usize) -> (usize, usize) {
    let timed = (WORK / n).clamp(3, 100);
    (timed.min(30), timed)
}

/// Substeps per frame, and timed frames, of a GPU measurement of `n` particles: few
/// substeps a frame at large counts, so a frame stays short and the warm-up cheap.
fn gpu_frames(n: usize) -> (u32, usize) {
    let per_frame = (1_000_000 / n.max(1)).clamp(1, 8) as u32;
    (per_frame, (WORK / (n * per_frame as usize)).clamp(2, 50))
}

fn json_string(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let flag = |name: &str| args.iter().any(|a| a == name);
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let (gpu, cpu, json) = (!flag("--cpu"), !flag("--gpu"), flag("--json"));
    let sizes: Vec<usize> = value("--sizes")
        .map(|list| list.split(',').filter_map(|s| s.parse().ok()).collect())
        .unwrap_or_else(|| vec![1_000, 3_000, 10_000, 30_000, 100_000, 300_000, 1_000_000]);
    let budget: f64 = value("--budget")
        .and_then(|b| b.parse().ok())
        .unwrap_or(60.0);
    let out = value("--out").map(PathBuf::from);
    // With --json the progress goes to stderr and stdout holds only the object.
    let say = |line: String| {
        if json {
            eprintln!("{line}");
        } else {
            println!("{line}");
        }
    };
    let settings = FireSettings {
        max_steps_per_frame: 8,
        ..FireSettings::default()
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut app = if gpu {
        match profiled_gpu_app(settings.clone(), 0.0) {
            Ok(app) => Some(app),
            Err(reason) => {
                say(format!("no GPU backend: {reason}"));
                None
            }
        }
    } else {
        None
    };
    let adapter = app.as_ref().map(|app| {
        use bevy::render::renderer::{RenderAdapter, RenderDevice};
        use bevy::render::settings::WgpuFeatures;
        let info = app
            .world()
            .get_resource::<RenderAdapter>()
            .map(|adapter| {
                let info = adapter.get_info();
                format!("{} ({:?}, {})", info.name, info.backend, info.driver_info)
            })
            .unwrap_or_else(|| "unknown".into());
        let features = app.world().resource::<RenderDevice>().features();
        let has = |f: WgpuFeatures| if features.contains(f) { "yes" } else { "no" };
        format!(
            "{info}; timestamp queries: {}, inside encoders: {}, inside passes: {}",
            has(WgpuFeatures::TIMESTAMP_QUERY),
            has(WgpuFeatures::TIMESTAMP_QUERY_INSIDE_ENCODERS),
            has(WgpuFeatures::TIMESTAMP_QUERY_INSIDE_PASSES),
        )
    });
    say(format!(
        "bench 2 scene, Δt = {} s, s = {:.3}; {cores} CPU cores; GPU: {}; budget {budget} s \
         a measurement",
        settings.time_step,
        settings.smoothing_length,
        adapter.as_deref().unwrap_or("none"),
    ));
    say(format!(
        "{:>9}  {:>22}  {:>10}  {:>12}  {:>16}  {:>13}  {:>20}",
        "particles",
        "path",
        "neighbours",
        "s per step",
        "particle-steps/s",
        "× CPU grid 1t",
        "fastest turns × 1t"
    ));
    let mut paths = Vec::new();
    if cpu {
        paths.extend([Path::Grid, Path::AllPairs]);
    }
    if app.is_some() {
        paths.push(Path::Gpu);
    }
    let mut rows: Vec<Row> = Vec::new();
    for &target in &sizes {
        let scene = ScaledScene::new(&settings, target);
        for &path in &paths {
            let names = path.names(cores);
            let steps = names.len()
                * match path {
                    Path::Gpu => {
                        let (per_frame, frames) = gpu_frames(scene.budget);
                        per_frame as usize * (frames + 2)
                    }
                    _ => {
                        let (warm, timed) = cpu_steps(scene.budget);
                        warm + timed
                    }
                };
            if !fits(&rows, &names[0], scene.budget, steps, budget) {
                continue;
            }
            let measured = match path {
                Path::AllPairs => cpu_rows(&settings, &scene, NeighborSearch::AllPairs, &[1]),
                Path::Grid => cpu_rows(
                    &settings,
                    &scene,
                    NeighborSearch::Grid,
                    &grid_threads(cores),
                ),
                Path::Gpu => vec![gpu_row(app.as_mut().unwrap(), &settings, &scene)],
            };
            for (mut row, name) in measured.into_iter().zip(names) {
                row.path = name;
                let reference = rows
                    .iter()
                    .chain([&row])
                    .find(|r| r.particles == row.particles && r.path == GRID_ONE_THREAD);
                let ratio = reference.map(|r| format!("{:.2}", row.rate() / r.rate()));
                let fastest_ratio = reference
                    .and_then(|r| {
                        Some(r.fastest_turn_seconds_per_step? / row.fastest_turn_seconds_per_step?)
                    })
                    .map(|x| format!("{x:.2}"));
                say(format!(
                    "{:>9}  {:>22}  {:>10.1}  {:>12.3e}  {:>16.0}  {:>13}  {:>20}",
                    row.particles,
                    row.path,
                    row.neighbours,
                    row.seconds_per_step,
                    row.rate(),
                    ratio.unwrap_or_default(),
                    fastest_ratio.unwrap_or_default()
                ));
                rows.push(row);
            }
        }
    }

    // Cost per particle-step at each path's smallest and largest size.
    say(String::new());
    say("cost per particle-step (µs), smallest → largest size:".into());
    let mut costs = Vec::new();
    for name in paths.iter().flat_map(|p| p.names(cores)) {
        let mine: Vec<&Row> = rows.iter().filter(|r| r.path == name).collect();
        if let (Some(first), Some(last)) = (mine.first(), mine.last()) {
            let (a, b) = (1e6 / first.rate(), 1e6 / last.rate());
            say(format!(
                "  {name:>22}: {a:.3} at {} → {b:.3} at {} (× {:.2})",
                first.particles,
                last.particles,
                b / a
            ));
            costs.push((name, first.particles, a, last.particles, b));
        }
    }

    // Where the GPU's substep goes.
    let gpu_name = Path::Gpu.names(cores).remove(0);
    let gpu_rows: Vec<&Row> = rows.iter().filter(|r| r.path == gpu_name).collect();
    if !gpu_rows.is_empty() {
        say(String::new());
        if gpu_rows.iter().all(|r| r.stages.is_empty()) {
            say(
                "GPU per-stage breakdown: the adapter has no timestamp queries inside passes, so \
                 only the whole substep is timed, by wall time around a wait for the GPU (the \
                 s per step column)."
                    .into(),
            );
        } else {
            say("GPU time per substep by stage (ms, from timestamp queries):".into());
            let header: String = FIRE_GPU_STAGES
                .iter()
                .map(|s| format!("{:>16}", s.trim_start_matches("fire_")))
                .collect();
            say(format!(
                "{:>9}{header}{:>12}{:>12}",
                "particles", "sum", "wall"
            ));
            for row in &gpu_rows {
                let mut line = format!("{:>9}", row.particles);
                let mut sum = 0.0;
                for stage in FIRE_GPU_STAGES {
                    match row.stages.iter().find(|(s, _)| *s == stage) {
                        Some((_, ms)) => {
                            // Stats run once a frame, not once a substep.
                            if stage != "fire_stats" {
                                sum += ms;
                            }
                            let _ = write!(line, "{ms:>16.3}");
                        }
                        None => line.push_str(&format!("{:>16}", "-")),
                    }
                }
                let _ = write!(line, "{sum:>12.3}{:>12.3}", row.seconds_per_step * 1e3);
                say(line);
            }
            say(
                "(sum: the substep's stages; stats run once a frame and are left out of it; \
                 vorticity runs only with confinement on; wall: s per step)"
                    .into(),
            );
        }
    }

    if json {
        let mut s = String::from("{");
        let _ = write!(
            s,
            "\"scene\":\"bench 2\",\"time_step\":{},\"cpu_cores\":{cores},\"gpu_adapter\":{},\"rows\":[",
            settings.time_step,
            adapter.as_deref().map_or("null".into(), json_string)
        );
        for (i, row) in rows.iter().enumerate() {
            let stages: Vec<String> = row
                .stages
                .iter()
                .map(|(stage, ms)| format!("{}:{ms}", json_string(stage)))
                .collect();
            let _ = write!(
                s,
                "{}{{\"path\":{},\"particles\":{},\"mean_neighbours\":{},\"seconds_per_step\":{},\
                 \"fastest_turn_seconds_per_step\":{},\"particle_steps_per_second\":{},\
                 \"gpu_stage_ms_per_substep\":{{{}}}}}",
                if i > 0 { "," } else { "" },
                json_string(&row.path),
                row.particles,
                row.neighbours,
                row.seconds_per_step,
                row.fastest_turn_seconds_per_step
                    .map_or("null".into(), |s| s.to_string()),
                row.rate(),
                stages.join(",")
            );
        }
        s.push_str("],\"cost_per_particle_step_us\":[");
        for (i, (name, n0, a, n1, b)) in costs.iter().enumerate() {
            let _ = write!(
                s,
                "{}{{\"path\":{},\"smallest\":{{\"particles\":{n0},\"us\":{a}}},\
                 \"largest\":{{\"particles\":{n1},\"us\":{b}}}}}",
                if i > 0 { "," } else { "" },
                json_string(name)
            );
        }
        s.push_str("]}");
        println!("{s}");
    }

    if let Some(dir) = out {
        if let Err(e) = write_outputs(&dir, &rows, &paths, cores) {
            eprintln!("could not write to {}: {e}", dir.display());
            std::process::exit(1);
        }
        say(format!(
            "wrote {0}/throughput.csv and {0}/throughput.png",
            dir.display()
        ));
    }
}

fn write_outputs(
    dir: &std::path::Path,
    rows: &[Row],
    paths: &[Path],
    cores: usize,
) -> Result<(), Box<dyn std::error::Error>> {
    std::fs::create_dir_all(dir)?;
    let table: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.path.clone(),
                r.particles.to_string(),
                format!("{:.2}", r.neighbours),
                format!("{:e}", r.seconds_per_step),
                r.fastest_turn_seconds_per_step
                    .map_or(String::new(), |s| format!("{s:e}")),
                format!("{:.0}", r.rate()),
            ]
        })
        .collect();
    plot::write_csv(
        &dir.join("throughput.csv"),
        &[
            "path",
            "particles",
            "mean_neighbours",
            "seconds_per_step",
            "fastest_turn_seconds_per_step",
            "particle_steps_per_second",
        ],
        &table,
    )?;
    let series: Vec<plot::Series> = paths
        .iter()
        .flat_map(|p| p.names(cores))
        .map(|name| plot::Series {
            points: rows
                .iter()
                .filter(|r| r.path == name)
                .map(|r| (r.particles as f64, r.rate()))
                .collect(),
            name,
        })
        .filter(|s| !s.points.is_empty())
        .collect();
    plot::write_line_plot(
        &dir.join("throughput.png"),
        &plot::PlotSpec {
            title: "Throughput on bench 2's scene",
            x_label: "particles",
            y_label: "particle-steps per second",
            log_log: true,
            // The fastest paths' lines run along the top right at a million particles.
            legend: plot::SeriesLabelPosition::LowerRight,
        },
        &series,
    )
}
