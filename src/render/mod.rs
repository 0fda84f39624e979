//! The GPU backend: the SPH fire in compute shaders on storage buffers owned by the render
//! world, one set per [`FireVolume`](crate::FireVolume).
//!
//! When the app has a render sub-app whose device can run the shaders and is not a software
//! renderer (or the game asks for the GPU), [`FirePlugin`](crate::FirePlugin) selects
//! [`FireBackend::Gpu`] and every volume is stepped
//! in `RenderGraph` systems ordered before the camera driver. Per substep: heat sources, a
//! uniform-grid counting sort (atomic cell counts, a multi-level exclusive prefix sum, a
//! scatter that copies the particles into cell order), density and pressure, then forces,
//! heat, buoyancy, wind, the CFL clamp and integration, with periodic wrap-around neighbour
//! lookup. After the last substep a reduction computes [`FireStats`], which
//! reach the main world a frame or two later through an asynchronous readback that never
//! stalls the frame.
//!
//! The shaders (`common.wgsl`, the kernel and grid library; `grid.wgsl`, `scan.wgsl`,
//! `sph.wgsl`, `stats.wgsl`) are embedded in the crate. What crosses between the worlds:
//! settings, heat boxes and wind each frame (main → render); stats, and on request
//! ([`ReadbackFireParticles`]) whole particle buffers (render → main); particles a game
//! uploads ([`FireParticleUpload`]).
//!
//! Without a render sub-app, or on a device that lacks what the shaders need
//! ([`check_device_limits`]), the plugin reports why and runs the CPU solver instead. Either
//! way, [`billboard`] draws the particles in the transparent 3D phase.

pub mod billboard;
mod device;
pub mod gpu_types;
pub mod palette;
pub mod pipelines;
mod results;
pub mod simulation;

pub use device::check_device_limits;
pub(crate) use device::{check_billboard_support, device_class, render_device_limits};
pub use results::{
    FireParticleUpload, FireParticlesReadback, GpuFireOutbox, GpuFireStatus, GpuMemoryCounter,
    GpuStatsReport, ReadbackFireParticles, receive_gpu_results,
};

pub use billboard::{FireAppearance, SMOKE_REFERENCE_FRACTION};
pub use gpu_types::{GpuFlameStats, GpuParticle};
pub use palette::FirePalette;

use crate::quality::{ActiveFireQuality, DeviceClass, FireQuality};
use crate::status::{FireVolumeStatus, UploadError, VolumeRefusal, set_backend_refusal};
use crate::volume::{FireStats, simulation_frame};
use bevy::asset::embedded_asset;
use bevy::core_pipeline::core_3d::Transparent3d;
use bevy::core_pipeline::schedule::camera_driver;
use bevy::prelude::*;
use bevy::render::render_phase::DrawFunctions;
use bevy::render::render_resource::{DownlevelFlags, WgpuLimits};
use bevy::render::renderer::{
    RenderAdapter, RenderAdapterInfo, RenderDevice, RenderGraph, RenderGraphSystems,
};
use bevy::render::{ExtractSchedule, GpuResourceAppExt, Render, RenderApp, RenderSystems};
use bevy::shader::load_shader_library;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// Where the simulation runs, chosen when the app is built (see
/// [`FirePlugin::with_backend`](crate::FirePlugin::with_backend)).
///
/// A report, not a switch: the backend cannot change in a running app, so the plugin puts
/// back a value written here and logs an error saying so.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq, Reflect)]
#[reflect(Resource, Debug, PartialEq)]
pub enum FireBackend {
    /// The reference solver in the main world ([`CpuSimulation`](crate::CpuSimulation)): no render sub-app, a device
    /// that cannot run the shaders, or a software renderer (see [`FireBackend::for_device`]).
    #[default]
    Cpu,
    /// Compute shaders in the render world.
    Gpu,
}

impl FireBackend {
    /// The backend the plugin chooses for a device of `class` when the game does not
    /// ([`FirePlugin::with_backend`](crate::FirePlugin::with_backend)): the CPU solver on a
    /// software renderer, whose "GPU" is the same CPU cores running the shaders no faster,
    /// the GPU on any other.
    pub fn for_device(class: DeviceClass) -> FireBackend {
        match class {
            DeviceClass::Software => FireBackend::Cpu,
            DeviceClass::Discrete | DeviceClass::Other => FireBackend::Gpu,
        }
    }
}

/// Everything the render world keeps of one volume, as components of its render entity:
/// removed together when the volume goes or is refused, which frees its buffers.
pub type FireVolumeRenderState = (
    simulation::ExtractedFireVolume,
    simulation::GpuFireVolume,
    simulation::VolumeRejection,
    billboard::CpuParticleBuffer,
    billboard::VolumeBillboards,
);

/// The backend the app was built with, which [`FireBackend`] reports.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ActiveFireBackend(pub(crate) FireBackend);

/// Whether the fire runs on `backend` (a run condition).
pub(crate) fn runs_on(backend: FireBackend) -> impl Fn(Res<ActiveFireBackend>) -> bool {
    move |active: Res<ActiveFireBackend>| active.0 == backend
}

/// Puts back a [`FireBackend`] that game code changed, with an error: it is not a switch.
pub(crate) fn restore_fire_backend(
    active: Res<ActiveFireBackend>,
    mut backend: ResMut<FireBackend>,
) {
    if *backend != active.0 {
        error!(
            "FireBackend is where the fire runs, {:?}, and cannot be switched at run time \
             (choose it with FirePlugin::with_backend); {:?} was written and is undone",
            active.0, *backend
        );
        *backend = active.0;
    }
}

/// GPU memory the fire holds right now: every buffer it has allocated and not yet freed,
/// readback buffers included. Zero on the CPU backend.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq, Reflect)]
#[reflect(Resource, Debug, PartialEq)]
pub struct FireGpuMemory {
    /// Live buffers.
    pub buffers: u32,
    /// Their total size in bytes.
    pub bytes: u64,
}

/// The GPU simulation: in `finish`, once the render plugin has made the device, chooses where
/// the fire runs (the backend asked for, or [`FireBackend::for_device`]) and the quality
/// [`Auto`](crate::FireQuality::Auto) comes to, and on the GPU backend adds the compute
/// pipelines, the buffers and the passes to the render world. Without a render app, or on a
/// device that cannot run the shaders, the fire stays on the CPU. Part of
/// [`FirePlugin`](crate::FirePlugin); usable alone with [`FireSimulationPlugin`](crate::FireSimulationPlugin).
#[derive(Clone, Copy, Debug, Default)]
pub struct FireGpuSimulationPlugin {
    /// The backend asked for; `None` chooses it from the device.
    pub backend: Option<FireBackend>,
}

impl Plugin for FireGpuSimulationPlugin {
    fn build(&self, _app: &mut App) {}

    fn finish(&self, app: &mut App) {
        let class = device_class(app);
        let quality = app.world().resource::<FireQuality>().resolve(class);
        app.insert_resource(ActiveFireQuality(quality));
        let preferred = self
            .backend
            .unwrap_or_else(|| FireBackend::for_device(class));
        if self.backend.is_none()
            && preferred == FireBackend::Cpu
            && app.get_sub_app(RenderApp).is_some()
        {
            info!(
                "the render device is a software renderer, so the fire runs on the CPU solver, \
                 which is as fast or faster on the same cores; \
                 FirePlugin::with_backend(FireBackend::Gpu) runs it in compute shaders anyway"
            );
        }
        let backend = match (preferred, render_device_limits(app)) {
            (FireBackend::Cpu, _) | (_, None) => FireBackend::Cpu,
            (FireBackend::Gpu, Some(limits)) => match check_device_limits(&limits) {
                Ok(()) => FireBackend::Gpu,
                Err(reason) => {
                    error!("{reason}; the fire runs on the CPU instead");
                    FireBackend::Cpu
                }
            },
        };
        if backend == FireBackend::Gpu {
            add_render_world_common(app);
            add_gpu_simulation(app);
        }
        app.insert_resource(backend)
            .insert_resource(ActiveFireBackend(backend));
    }
}

/// The billboards: in `finish`, where the app has a render device that can read storage
/// buffers in the vertex stage and a 3D core pipeline, draws every volume's particles in the
/// transparent 3D phase, from the GPU's buffers or, on the CPU backend, from the particles
/// uploaded each frame that stepped. Part of [`FirePlugin`](crate::FirePlugin), after
/// [`FireGpuSimulationPlugin`], whose choice of backend it reads.
#[derive(Clone, Copy, Debug, Default)]
pub struct FireBillboardPlugin;

impl Plugin for FireBillboardPlugin {
    fn build(&self, _app: &mut App) {}

    fn finish(&self, app: &mut App) {
        let Some(limits) = render_device_limits(app) else {
            if app.get_sub_app(RenderApp).is_some() {
                warn!("the render app has no GPU device; the fire is not drawn");
            }
            return;
        };
        let render_app = app.sub_app(RenderApp);
        let vertex_storage = render_app
            .world()
            .get_resource::<RenderAdapter>()
            .map(|adapter| adapter.get_downlevel_capabilities().flags)
            .unwrap_or(DownlevelFlags::empty());
        let has_3d = render_app
            .world()
            .contains_resource::<DrawFunctions<Transparent3d>>();
        match (has_3d, check_billboard_support(&limits, vertex_storage)) {
            (false, _) => {
                warn!("the app has no 3D core pipeline; the fire is simulated but not drawn");
                return;
            }
            (true, Err(reason)) => {
                warn!("{reason}; the fire is simulated but not drawn");
                return;
            }
            (true, Ok(())) => {}
        }
        add_render_world_common(app);
        let backend = app
            .world()
            .get_resource::<ActiveFireBackend>()
            .map_or(FireBackend::Cpu, |active| active.0);
        billboard::add_billboards(app, backend);
    }
}

/// What both render plugins need, added by whichever finishes first: the shaders, the memory
/// counter and outbox the worlds share, and the extraction of every volume's inputs.
fn add_render_world_common(app: &mut App) {
    if app.world().contains_resource::<GpuFireOutbox>() {
        return;
    }
    load_shader_library!(app, "common.wgsl");
    embedded_asset!(app, "grid.wgsl");
    embedded_asset!(app, "scan.wgsl");
    embedded_asset!(app, "sph.wgsl");
    embedded_asset!(app, "stats.wgsl");
    embedded_asset!(app, "billboard/billboard.wgsl");
    let counter = GpuMemoryCounter::default();
    let outbox = GpuFireOutbox::default();
    app.insert_resource(counter.clone())
        .insert_resource(outbox.clone())
        .init_resource::<FireGpuMemory>()
        .register_type::<GpuFireStatus>()
        .register_type::<ReadbackFireParticles>();
    app.sub_app_mut(RenderApp)
        .insert_resource(counter)
        .insert_resource(outbox)
        .add_systems(ExtractSchedule, simulation::extract_fire_volumes);
}

/// The compute side of the GPU backend: the pipelines, each volume's buffers, the passes and
/// the readbacks.
fn add_gpu_simulation(app: &mut App) {
    app.sub_app_mut(RenderApp)
        .init_gpu_resource::<pipelines::FirePipelines>()
        .add_systems(
            Render,
            (
                simulation::prepare_fire_buffers.in_set(RenderSystems::PrepareResources),
                simulation::map_fire_readbacks.in_set(RenderSystems::Cleanup),
            ),
        )
        .add_systems(
            RenderGraph,
            simulation::simulate_fire
                .in_set(RenderGraphSystems::Render)
                .before(camera_driver),
        );
}
