//! Test helpers: headless apps on manual time (CPU and GPU backends) and a bench scene in
//! them.

use bevy::prelude::*;
use bevy_sph_fire::CpuSimulation;
use bevy_sph_fire::paper::TestBench;
use bevy_sph_fire::prelude::*;

#[path = "../support/headless.rs"]
mod headless;
pub use headless::{
    gpu_plugin, headless_app, headless_app_on, headless_gpu_app, pipelined_gpu_app, read_particles,
    set_frame_time, settle, synchronous_render_plugin,
};

/// A headless app on the CPU backend ([`headless::cpu_app`]) whose fire and systems run on
/// the test's own thread.
///
/// The harness runs two tests at a time on the machine's two cores. The apps' systems would
/// otherwise queue on the one compute task pool the process shares, so two tests ran one after
/// the other, and the solver's own threads cost a fifth more work than one thread for what
/// they gained. A step is the same bit for bit on any thread count (a unit test), and the
/// guards tests set other counts.
pub fn create_app(settings: FireSettings) -> App {
    let mut app = headless::cpu_app(settings);
    app.insert_resource(FireCpuThreads(1));
    for (_, schedule) in app.world_mut().resource_mut::<Schedules>().iter_mut() {
        schedule.set_executor(bevy::ecs::schedule::SingleThreadedExecutor::new());
    }
    app
}

/// A headless app with a real render device (`DefaultPlugins`, no window), the fire plugin on
/// `settings`, and manual time stepping one simulation step per `update()`; finished and
/// ready to pump. See [`gpu_or_skip`] for what happens without a usable GPU.
pub fn create_gpu_app(settings: FireSettings) -> Option<App> {
    let dt = settings.time_step;
    gpu_or_skip(headless_gpu_app(settings, dt))
}

/// [`create_gpu_app`] with pipelined rendering on, as games run.
pub fn create_pipelined_gpu_app(settings: FireSettings) -> Option<App> {
    let dt = settings.time_step;
    gpu_or_skip(pipelined_gpu_app(settings, dt))
}

/// The environment variable that lets GPU tests skip when there is no usable GPU adapter.
pub const SKIP_GPU_TESTS: &str = "BEVY_SPH_FIRE_SKIP_GPU_TESTS";

/// The app, or, without a usable GPU adapter, a failure: unless [`SKIP_GPU_TESTS`] is set to
/// `1`, in which case `None` and a `SKIPPED` line written straight to the terminal, past the
/// test harness's output capture, so the skip shows in the test output.
pub fn gpu_or_skip(app: Result<App, String>) -> Option<App> {
    let reason = match app {
        Ok(app) => return Some(app),
        Err(reason) => reason,
    };
    if std::env::var(SKIP_GPU_TESTS).as_deref() != Ok("1") {
        panic!(
            "no usable GPU adapter (install mesa-vulkan-drivers for lavapipe, or set \
             {SKIP_GPU_TESTS}=1 to skip GPU tests): {reason}"
        );
    }
    let test = std::thread::current()
        .name()
        .unwrap_or("a GPU test")
        .to_string();
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {test}: no usable GPU adapter and {SKIP_GPU_TESTS}=1 ({reason})"
    );
    None
}

/// A bench's volume and heat source, spawned at the origin.
pub struct Scene {
    pub app: App,
    pub volume: Entity,
    pub source: Entity,
    pub wick: Vec3,
}

/// A bench of Table 1 ([`TestBench::settings`]) in its own volume with its heat source.
pub fn bench_scene(bench: TestBench) -> Scene {
    bench_scene_in(create_app(bench.settings()), bench)
}

/// The scene most tests use: the default fire ([`FireSettings::default`], bench 2's parameters
/// at the plugin's smoothing length) in bench 2's volume with its heat source.
pub fn default_scene() -> Scene {
    bench_scene_in(create_app(FireSettings::default()), TestBench::Bench2)
}

/// The default scene on the GPU backend, if there is a device (see [`create_gpu_app`]).
pub fn gpu_default_scene() -> Option<Scene> {
    create_gpu_app(FireSettings::default()).map(|app| bench_scene_in(app, TestBench::Bench2))
}

pub fn bench_scene_in(app: App, bench: TestBench) -> Scene {
    let (wick, wick_size) = bench.heat_source();
    scene_in(app, FireVolume::for_bench(bench), wick, wick_size)
}

/// The particles of the CPU volume `volume` of `app`.
pub fn cpu_particles(app: &App, volume: Entity) -> &bevy_sph_fire::sim::Particles {
    app.world()
        .get::<CpuSimulation>(volume)
        .unwrap()
        .solver()
        .particles()
}

/// `volume` at the origin with a heat source of `wick_size` at `wick`, in `app`.
pub fn scene_in(mut app: App, volume: FireVolume, wick: Vec3, wick_size: Vec3) -> Scene {
    let volume = app.world_mut().spawn(volume).id();
    let source = app
        .world_mut()
        .spawn((
            HeatSource::new(wick_size),
            Transform::from_translation(wick),
        ))
        .id();
    Scene {
        app,
        volume,
        source,
        wick,
    }
}

impl Scene {
    pub fn run_seconds(&mut self, seconds: f32) {
        let dt = self.app.world().resource::<FireSettings>().time_step;
        for _ in 0..(seconds / dt).round() as u32 {
            self.app.update();
        }
    }

    pub fn stats(&self) -> FireStats {
        *self.app.world().get::<FireStats>(self.volume).unwrap()
    }

    pub fn simulation(&self) -> &CpuSimulation {
        self.app.world().get::<CpuSimulation>(self.volume).unwrap()
    }

    /// Runs `seconds` and returns the stats after every step.
    pub fn sample(&mut self, seconds: f32) -> Vec<FireStats> {
        let dt = self.app.world().resource::<FireSettings>().time_step;
        (0..(seconds / dt).round() as u32)
            .map(|_| {
                self.app.update();
                self.stats()
            })
            .collect()
    }

    pub fn all_finite(&self) -> bool {
        let p = self.simulation().solver().particles();
        p.positions.iter().all(|x| x.is_finite())
            && p.velocities.iter().all(|u| u.is_finite())
            && p.temperatures.iter().all(|t| t.is_finite())
            && p.densities.iter().all(|d| d.is_finite())
    }
}

impl Scene {
    /// Blows the standard test gust (15 units/s² to +x for 2 s) at a settled flame and returns
    /// the flame's settled stats before it and its mean centroid x while bent.
    pub fn blow_gust(&mut self) -> (Vec<FireStats>, f32) {
        self.run_seconds(4.0);
        let settled = self.sample(1.5);
        self.app
            .world_mut()
            .write_message(WindGust::new(Vec3::X, 15.0).with_envelope(0.5, 2.0, 0.5));
        let during = self.sample(3.0);
        let bent = mean(during[30..70].iter().map(|s| s.centroid.x));
        (settled, bent)
    }
}

/// A component of `volume`'s render entity (its [`FireVolumeRenderState`]), if it has one.
///
/// [`FireVolumeRenderState`]: bevy_sph_fire::render_world::FireVolumeRenderState
pub fn render_component<T: Component>(app: &App, volume: Entity) -> Option<&T> {
    let render_entity = app
        .world()
        .get::<bevy::render::sync_world::RenderEntity>(volume)?
        .id();
    app.get_sub_app(bevy::render::RenderApp)?
        .world()
        .get::<T>(render_entity)
}

/// The mean of `values`, which must not be empty: a check that "the air stays still" over a
/// filter that selects nothing would otherwise pass on a mean of 0.
pub fn mean(values: impl IntoIterator<Item = f32>) -> f32 {
    mean_of_at_least(values, 1)
}

/// The mean of `values`, failing the test unless there are at least `min` of them.
pub fn mean_of_at_least(values: impl IntoIterator<Item = f32>, min: usize) -> f32 {
    let (sum, n) = values
        .into_iter()
        .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    assert!(
        n >= min,
        "a mean over {n} samples, where at least {min} are needed"
    );
    sum / n as f32
}
