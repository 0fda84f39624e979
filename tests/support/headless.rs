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

/// The app with the fire on the GPU backend, finished and ready to pump with `update()`, each
/// of which advances time by `frame_time` seconds. Fails with the reason when no adapter is
/// found or the device cannot run the fire's shaders.
pub fn headless_gpu_app(settings: FireSettings, frame_time: f32) -> Result<App, String> {
    let app = headless_app(FirePlugin::default().with_settings(settings), frame_time)?;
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
    DefaultPlugins
        .set(WindowPlugin {
            primary_window: None,
            exit_condition: ExitCondition::DontExit,
            ..default()
        })
        .set(synchronous_render_plugin())
        .disable::<bevy::winit::WinitPlugin>()
        .disable::<bevy::render::pipelined_rendering::PipelinedRenderingPlugin>()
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
    let built = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
        let mut app = App::new();
        app.add_plugins((
            windowless_plugins()
                .set(render)
                .disable::<bevy::log::LogPlugin>(),
            plugin,
        ));
        set_frame_time(&mut app, frame_time);
        app.finish();
        app.cleanup();
        app
    }));
    match built {
        Ok(app) => Ok(app),
        Err(panic) => Err(panic
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "the renderer panicked while starting".into())),
    }
}

/// Sets how much time each `update()` advances.
pub fn set_frame_time(app: &mut App, seconds: f32) {
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
        seconds,
    )));
}
