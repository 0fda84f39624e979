//! Headless Bevy apps with the fire plugin and manual time: one on the CPU backend
//! (`MinimalPlugins`, no renderer) and one with a real render device (`DefaultPlugins` without
//! a window). Shared by the tests and the examples (which include this file by path).

// Each includer uses only some of these helpers.
#![allow(dead_code)]

use bevy::app::PluginGroupBuilder;
use bevy::prelude::*;
use bevy::render::RenderPlugin;
use bevy::time::TimeUpdateStrategy;
use bevy::window::ExitCondition;
use bevy_sph_fire::prelude::*;
use bevy_sph_fire::{FireParticlesReadback, ReadbackFireParticles};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// An app without a renderer (`MinimalPlugins`), so on the CPU backend, with the fire plugin on
/// `settings`, whose every `update()` advances time by exactly one simulation step.
pub fn cpu_app(settings: FireSettings) -> App {
    let dt = settings.time_step;
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        TransformPlugin,
        FirePlugin::default().with_settings(settings),
    ));
    set_frame_time(&mut app, dt);
    app
}

/// The app with the fire on the GPU backend (asked for: see [`gpu_plugin`]), finished and
/// ready to pump with `update()`, each of which advances time by `frame_time` seconds. Fails
/// with the reason when no adapter is found or the device cannot run the fire's shaders.
pub fn headless_gpu_app(settings: FireSettings, frame_time: f32) -> Result<App, String> {
    gpu_app_checked(headless_app(gpu_plugin(settings), frame_time)?)
}

/// [`headless_gpu_app`] with pipelined rendering on, as games run: the render world steps on
/// its own thread, a frame behind the main world, so it cannot be looked into.
pub fn pipelined_gpu_app(settings: FireSettings, frame_time: f32) -> Result<App, String> {
    gpu_app_checked(build_headless_app(
        synchronous_render_plugin(),
        gpu_plugin(settings),
        frame_time,
        true,
        |_| {},
    )?)
}

/// [`headless_gpu_app`] with Bevy's render diagnostics on, so each compute stage's GPU time
/// reaches the `DiagnosticsStore` as `render/<stage>/elapsed_gpu` where the adapter has
/// timestamp queries.
pub fn profiled_gpu_app(settings: FireSettings, frame_time: f32) -> Result<App, String> {
    gpu_app_checked(build_headless_app(
        synchronous_render_plugin(),
        gpu_plugin(settings),
        frame_time,
        false,
        |app| {
            app.add_plugins(bevy::render::diagnostic::RenderDiagnosticsPlugin);
        },
    )?)
}

/// Where the `DiagnosticsStore` keeps the GPU time of one of the fire's compute stages
/// (`bevy_sph_fire::FIRE_GPU_STAGES`).
pub fn gpu_stage_path(stage: &str) -> bevy::diagnostic::DiagnosticPath {
    bevy::diagnostic::DiagnosticPath::new(format!("render/{stage}/elapsed_gpu"))
}

/// The fire plugin on `settings`, asked for the GPU backend, which a software renderer such as
/// lavapipe would otherwise not get.
pub fn gpu_plugin(settings: FireSettings) -> FirePlugin {
    FirePlugin::default()
        .with_settings(settings)
        .with_backend(FireBackend::Gpu)
}

fn gpu_app_checked(app: App) -> Result<App, String> {
    if *app.world().resource::<FireBackend>() == FireBackend::Gpu {
        Ok(app)
    } else {
        Err("the device cannot run the fire's compute shaders".into())
    }
}

/// `DefaultPlugins` for rendering with no window: no winit, pipelines compiled on the frame
/// they are asked for, and the render world stepped in `update()` itself rather than on its
/// own thread, so a test can look into it and frames are counted the same way every run.
pub fn windowless_plugins() -> PluginGroupBuilder {
    windowless_plugins_with_pipelining()
        .disable::<bevy::render::pipelined_rendering::PipelinedRenderingPlugin>()
}

/// [`windowless_plugins`] with pipelined rendering left on.
fn windowless_plugins_with_pipelining() -> PluginGroupBuilder {
    let plugins = DefaultPlugins.set(WindowPlugin {
        primary_window: None,
        exit_condition: ExitCondition::DontExit,
        ..default()
    });
    // Built with the examples' `window` feature, winit is in the group and would take over
    // the app's loop; without it there is none to leave out.
    #[cfg(feature = "window")]
    let plugins = plugins.disable::<bevy::winit::WinitPlugin>();
    plugins.set(synchronous_render_plugin())
}

/// A render plugin whose pipelines are ready on the frame they are asked for.
pub fn synchronous_render_plugin() -> RenderPlugin {
    RenderPlugin {
        synchronous_pipeline_compilation: true,
        ..default()
    }
}

/// The app with this fire plugin (on whichever backend it picks) and a render device.
pub fn headless_app(plugin: FirePlugin, frame_time: f32) -> Result<App, String> {
    headless_app_on(synchronous_render_plugin(), plugin, frame_time)
}

/// [`headless_app`] with a render plugin of its own (a constrained device, say).
pub fn headless_app_on(
    render: RenderPlugin,
    plugin: FirePlugin,
    frame_time: f32,
) -> Result<App, String> {
    build_headless_app(render, plugin, frame_time, false, |_| {})
}

/// The windowless app with `render`, `plugin` and whatever `extra` adds, finished.
fn build_headless_app(
    render: RenderPlugin,
    plugin: FirePlugin,
    frame_time: f32,
    pipelined: bool,
    extra: impl FnOnce(&mut App),
) -> Result<App, String> {
    let built = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
        let mut app = App::new();
        let plugins = if pipelined {
            windowless_plugins_with_pipelining()
        } else {
            windowless_plugins()
        };
        app.add_plugins((
            plugins.set(render).disable::<bevy::log::LogPlugin>(),
            plugin,
        ));
        extra(&mut app);
        set_frame_time(&mut app, frame_time);
        app.finish();
        app.cleanup();
        app
    }));
    match built {
        Ok(app) => Ok(app),
        // Only Bevy's own "no adapter" panic means there is no GPU; any other panic (the fire
        // plugin's setup included) is a bug and fails the test that asked for the app.
        Err(panic) => match panic_message(&*panic) {
            Some(message) if message.contains(NO_ADAPTER) => Err(message),
            _ => std::panic::resume_unwind(panic),
        },
    }
}

/// What Bevy's renderer panics with when it finds no adapter.
const NO_ADAPTER: &str = "Unable to find a GPU";

fn panic_message(panic: &(dyn std::any::Any + Send)) -> Option<String> {
    panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
}

/// Sets how much time each `update()` advances.
pub fn set_frame_time(app: &mut App, seconds: f32) {
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
        seconds,
    )));
}

/// Pumps frames until a particle readback of `entity` taken after at least `min_steps`
/// substeps arrives, and returns it.
pub fn read_particles(app: &mut App, entity: Entity, min_steps: u64) -> FireParticlesReadback {
    let slot: Arc<Mutex<Option<FireParticlesReadback>>> = Arc::default();
    let sink = slot.clone();
    let observer = app
        .world_mut()
        .spawn(
            Observer::new(move |event: On<FireParticlesReadback>| {
                if event.steps >= min_steps {
                    *sink.lock().unwrap() = Some(event.event().clone());
                }
            })
            .with_entity(entity),
        )
        .id();
    app.world_mut()
        .entity_mut(entity)
        .insert(ReadbackFireParticles);
    for _ in 0..100 {
        app.update();
        if let Some(readback) = slot.lock().unwrap().take() {
            app.world_mut()
                .entity_mut(entity)
                .remove::<ReadbackFireParticles>();
            app.world_mut().despawn(observer);
            return readback;
        }
    }
    panic!("no particle readback of {entity} after 100 frames");
}

/// Runs frames that advance no simulated time, so buffers and pipelines get ready.
pub fn settle(app: &mut App, frames: u32) {
    set_frame_time(app, 0.0);
    for _ in 0..frames {
        app.update();
    }
}
