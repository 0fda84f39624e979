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
pub mod gpu_types;
pub mod palette;
pub mod pipelines;
pub mod simulation;

pub use billboard::FireAppearance;
pub use gpu_types::{
    GpuBillboardParams, GpuFlameStats, GpuHeatBox, GpuParticle, GpuScanLevel, GpuSimParams,
    GpuWindZone, GpuWindZones,
};
pub use palette::FirePalette;

use crate::quality::DeviceClass;
use crate::volume::{FireStats, simulation_frame};
use bevy::asset::embedded_asset;
use bevy::camera::visibility::VisibilitySystems;
use bevy::core_pipeline::core_3d::Transparent3d;
use bevy::core_pipeline::schedule::camera_driver;
use bevy::platform::collections::HashMap;
use bevy::prelude::*;
use bevy::render::render_phase::{AddRenderCommand, DrawFunctions};
use bevy::render::render_resource::{DownlevelFlags, SpecializedRenderPipelines, WgpuLimits};
use bevy::render::renderer::{
    RenderAdapter, RenderAdapterInfo, RenderDevice, RenderGraph, RenderGraphSystems,
};
use bevy::render::{ExtractSchedule, Render, RenderApp, RenderStartup, RenderSystems};
use bevy::shader::load_shader_library;
use bevy::transform::TransformSystems;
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
    /// The reference solver in the main world ([`crate::cpu`]): no render sub-app, a device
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

/// What the GPU last reported about a volume, beside its [`FireStats`]: how far it has been
/// stepped and how many neighbours its particles have. Added by the GPU backend.
///
/// `steps` counts the substeps actually run: the [`FireClock`](crate::FireClock)'s steps of
/// the first frames, while the shaders load and compile, are skipped.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Reflect)]
#[reflect(Component, Debug, PartialEq)]
pub struct GpuFireStatus {
    /// Substeps the GPU had run when the stats were computed.
    pub steps: u64,
    /// Mean neighbours per particle, the particle itself not counted.
    pub mean_neighbors: f32,
}

/// Put on a [`FireVolume`](crate::FireVolume) entity to read its whole particle buffer back
/// from the GPU, for tools and tests: while it is present, each frame whose previous readback
/// has arrived queues another, and each arrival triggers [`FireParticlesReadback`] on the
/// entity. This copies every particle across the bus; leave it off in a game.
#[derive(Component, Clone, Copy, Debug, Default, Reflect)]
#[reflect(Component, Debug)]
pub struct ReadbackFireParticles;

/// A volume's particles as read back from the GPU ([`ReadbackFireParticles`]).
#[derive(EntityEvent, Clone, Debug)]
pub struct FireParticlesReadback {
    /// The volume.
    pub entity: Entity,
    /// Substeps run when the copy was taken.
    pub steps: u64,
    /// The particles after the last substep, in the cell order of its sort.
    pub particles: Vec<GpuParticle>,
    /// The last substep's sorted copy, as its density pass left it: index `k` here is the
    /// state before the substep of `particles[k]`, with the density and pressure it used. Its
    /// `acceleration` is scratch: the vorticity where confinement is on, the previous step's
    /// acceleration otherwise.
    pub sorted: Vec<GpuParticle>,
    /// The last substep's grid: the particles of cell `c` are
    /// `sorted[cell_start[c]..cell_start[c + 1]]`, and the last entry is the particle count.
    pub cell_start: Vec<u32>,
}

/// Replaces a volume's particles on the GPU: when this is added or given a new `particles`,
/// the volume is refilled from it (wrapped into the box) instead of a lattice at rest. For
/// tools, tests, and backends that simulate elsewhere.
#[derive(Component, Clone, Debug, Default)]
pub struct FireParticleUpload {
    /// The particles; their count replaces the volume's budget.
    pub particles: Arc<Vec<GpuParticle>>,
}

impl FireParticleUpload {
    /// An upload of these particles.
    pub fn new(particles: Vec<GpuParticle>) -> Self {
        Self {
            particles: Arc::new(particles),
        }
    }

    /// Checks every particle: finite position and velocity, a temperature above absolute
    /// zero. An upload that fails is not applied, so no NaN reaches the buffers.
    pub fn validate(&self) -> Result<(), String> {
        Self::check(&self.particles)
    }

    fn check(particles: &[GpuParticle]) -> Result<(), String> {
        use crate::settings::{Rule, check, check_vec};
        const OWNER: &str = "FireParticleUpload";
        for (i, p) in particles.iter().enumerate() {
            check_vec(
                OWNER,
                ["position.x", "position.y", "position.z"],
                p.position(),
                Rule::Finite,
            )
            .and_then(|()| {
                check_vec(
                    OWNER,
                    ["velocity.x", "velocity.y", "velocity.z"],
                    p.velocity(),
                    Rule::Range(-1.0e6, 1.0e6),
                )
            })
            .and_then(|()| check(OWNER, "temperature", p.temperature, Rule::AboveAbsoluteZero))
            .map_err(|error| format!("{error} (particle {i})"))?;
        }
        Ok(())
    }
}

/// Counts the fire's live GPU buffers and bytes; shared by the render world, which allocates,
/// and the main world, which reports [`FireGpuMemory`].
#[derive(Resource, Clone, Default)]
pub struct GpuMemoryCounter(Arc<(AtomicU32, AtomicU64)>);

impl GpuMemoryCounter {
    fn add(&self, bytes: u64) {
        self.0.0.fetch_add(1, Ordering::Relaxed);
        self.0.1.fetch_add(bytes, Ordering::Relaxed);
    }

    fn remove(&self, bytes: u64) {
        self.0.0.fetch_sub(1, Ordering::Relaxed);
        self.0.1.fetch_sub(bytes, Ordering::Relaxed);
    }

    fn read(&self) -> FireGpuMemory {
        FireGpuMemory {
            buffers: self.0.0.load(Ordering::Relaxed),
            bytes: self.0.1.load(Ordering::Relaxed),
        }
    }
}

/// A stats reduction read back from the GPU.
#[derive(Clone, Copy, Debug)]
pub struct GpuStatsReport {
    /// The reduction.
    pub stats: GpuFlameStats,
    /// Substeps run when it was taken.
    pub steps: u64,
    /// Which filling of the volume's buffers it was taken from: every (re)allocation gets a
    /// larger one, so a report still in flight from freed buffers can be told apart.
    pub generation: u64,
}

#[derive(Default)]
struct Outbox {
    stats: Vec<(Entity, GpuStatsReport)>,
    particles: Vec<FireParticlesReadback>,
}

/// Where readback callbacks (which run on whatever thread polls the device) leave results
/// for the main world.
#[derive(Resource, Clone, Default)]
pub struct GpuFireOutbox(Arc<Mutex<Outbox>>);

impl GpuFireOutbox {
    fn send_stats(&self, entity: Entity, report: GpuStatsReport) {
        if let Ok(mut outbox) = self.0.lock() {
            outbox.stats.push((entity, report));
        }
    }

    fn send_particles(&self, readback: FireParticlesReadback) {
        if let Ok(mut outbox) = self.0.lock() {
            outbox.particles.push(readback);
        }
    }

    fn take(&self) -> Outbox {
        self.0
            .lock()
            .map(|mut outbox| std::mem::take(&mut *outbox))
            .unwrap_or_default()
    }
}

/// Checks that a device can run the fire's shaders, naming the first limit that falls short.
pub fn check_device_limits(limits: &WgpuLimits) -> Result<(), String> {
    let needs: [(&str, u64, u64); 6] = [
        (
            "max_storage_buffers_per_shader_stage",
            limits.max_storage_buffers_per_shader_stage as u64,
            8,
        ),
        (
            "max_uniform_buffers_per_shader_stage",
            limits.max_uniform_buffers_per_shader_stage as u64,
            1,
        ),
        (
            "max_compute_invocations_per_workgroup",
            limits.max_compute_invocations_per_workgroup as u64,
            pipelines::SCAN_BLOCK as u64,
        ),
        (
            "max_compute_workgroup_size_x",
            limits.max_compute_workgroup_size_x as u64,
            pipelines::SCAN_BLOCK as u64,
        ),
        (
            "max_compute_workgroup_storage_size",
            limits.max_compute_workgroup_storage_size as u64,
            (pipelines::STATS_WORKGROUP as usize * size_of::<GpuFlameStats>()) as u64,
        ),
        (
            "max_storage_buffer_binding_size",
            limits.max_storage_buffer_binding_size,
            // One bench-sized volume (Table 1's hold at most 3,000 particles).
            (4096 * size_of::<GpuParticle>()) as u64,
        ),
    ];
    for (name, have, need) in needs {
        if have < need {
            return Err(format!(
                "the GPU's {name} is {have}; the fire's compute shaders need at least {need}"
            ));
        }
    }
    Ok(())
}

/// Why this device cannot draw the billboards, if it cannot: they read the particles from a
/// storage buffer in the vertex stage, which WebGL 2 class devices lack.
pub(crate) fn check_billboard_support(
    limits: &WgpuLimits,
    flags: DownlevelFlags,
) -> Result<(), String> {
    if !flags.contains(DownlevelFlags::VERTEX_STORAGE)
        || limits.max_storage_buffers_per_shader_stage == 0
    {
        return Err(
            "this device cannot read storage buffers in the vertex stage, which the \
                    fire's billboards draw from"
                .into(),
        );
    }
    Ok(())
}

/// The class of the app's render device, for [`FireQuality::Auto`](crate::FireQuality::Auto):
/// software without one. wgpu's device type is read by name, as Bevy does not re-export it.
pub(crate) fn device_class(app: &App) -> DeviceClass {
    let Some(info) = app
        .get_sub_app(RenderApp)
        .and_then(|render| render.world().get_resource::<RenderAdapterInfo>())
    else {
        return DeviceClass::Software;
    };
    match format!("{:?}", info.device_type).as_str() {
        "Cpu" => DeviceClass::Software,
        "DiscreteGpu" => DeviceClass::Discrete,
        _ => DeviceClass::Other,
    }
}

/// Sets up the render-world side of the fire (called from [`FirePlugin`]'s `finish`, after
/// the render plugin has created the device) and returns the backend chosen: the billboards
/// whenever there is a render app, and the GPU simulation when `preferred` is
/// [`FireBackend::Gpu`] and the device can run it.
///
/// [`FirePlugin`]: crate::FirePlugin
pub(crate) fn setup_render(app: &mut App, preferred: FireBackend) -> FireBackend {
    let Some(render_app) = app.get_sub_app(RenderApp) else {
        return FireBackend::Cpu;
    };
    let Some(device) = render_app.world().get_resource::<RenderDevice>() else {
        warn!("the render app has no GPU device; the fire runs on the CPU and is not drawn");
        return FireBackend::Cpu;
    };
    let backend = match (preferred, check_device_limits(&device.limits())) {
        (FireBackend::Cpu, _) => FireBackend::Cpu,
        (FireBackend::Gpu, Ok(())) => FireBackend::Gpu,
        (FireBackend::Gpu, Err(reason)) => {
            error!("{reason}; the fire runs on the CPU instead");
            FireBackend::Cpu
        }
    };
    let vertex_storage = render_app
        .world()
        .get_resource::<RenderAdapter>()
        .map(|adapter| adapter.get_downlevel_capabilities().flags)
        .unwrap_or(DownlevelFlags::empty());
    let draws = match (
        render_app
            .world()
            .contains_resource::<DrawFunctions<Transparent3d>>(),
        check_billboard_support(&device.limits(), vertex_storage),
    ) {
        (false, _) => {
            warn!("the app has no 3D core pipeline; the fire is simulated but not drawn");
            false
        }
        (true, Err(reason)) => {
            warn!("{reason}; the fire is simulated but not drawn");
            false
        }
        (true, Ok(())) => true,
    };
    load_shader_library!(app, "common.wgsl");
    embedded_asset!(app, "grid.wgsl");
    embedded_asset!(app, "scan.wgsl");
    embedded_asset!(app, "sph.wgsl");
    embedded_asset!(app, "stats.wgsl");
    embedded_asset!(app, "billboard.wgsl");
    let counter = GpuMemoryCounter::default();
    let outbox = GpuFireOutbox::default();
    app.insert_resource(counter.clone())
        .insert_resource(outbox.clone())
        .init_resource::<FireGpuMemory>()
        .init_resource::<billboard::FireAppearance>()
        .register_type::<billboard::FireAppearance>()
        .register_type::<palette::FirePalette>()
        .add_systems(
            PostUpdate,
            billboard::update_fire_volume_bounds
                .after(TransformSystems::Propagate)
                .before(VisibilitySystems::CheckVisibility),
        )
        .register_type::<GpuFireStatus>()
        .register_type::<ReadbackFireParticles>();
    let render_app = app.sub_app_mut(RenderApp);
    render_app
        .insert_resource(counter)
        .insert_resource(outbox)
        .init_resource::<simulation::ExtractedFireFrame>()
        .add_systems(
            ExtractSchedule,
            (
                simulation::extract_fire_volumes,
                billboard::extract_fire_appearance,
            ),
        );
    if draws {
        render_app
            .init_resource::<billboard::ExtractedFireAppearance>()
            .init_resource::<billboard::FireBillboardBindGroups>()
            .init_resource::<billboard::QueuedFireDraws>()
            .init_resource::<SpecializedRenderPipelines<billboard::FireBillboardPipeline>>()
            .add_render_command::<Transparent3d, billboard::DrawFireBillboards>()
            .add_systems(RenderStartup, billboard::init_fire_billboard_pipeline)
            .add_systems(
                Render,
                (
                    (
                        billboard::prepare_fire_billboards,
                        billboard::prepare_fire_view_depth,
                    )
                        .in_set(RenderSystems::PrepareBindGroups),
                    billboard::queue_fire_billboards.in_set(RenderSystems::Queue),
                ),
            );
    }
    match backend {
        FireBackend::Gpu => {
            render_app
                .init_resource::<simulation::GpuFireVolumes>()
                .add_systems(RenderStartup, pipelines::init_fire_pipelines)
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
        FireBackend::Cpu => {
            render_app
                .init_resource::<billboard::CpuParticleBuffers>()
                .add_systems(
                    Render,
                    billboard::prepare_cpu_particle_buffers.in_set(RenderSystems::PrepareResources),
                );
        }
    }
    backend
}

/// Takes what the GPU has sent back since the last frame: stats into each volume's
/// [`FireStats`] and [`GpuFireStatus`], particle readbacks as [`FireParticlesReadback`]
/// events, and the memory count into [`FireGpuMemory`].
pub fn receive_gpu_results(
    mut commands: Commands,
    outbox: Res<GpuFireOutbox>,
    counter: Res<GpuMemoryCounter>,
    mut memory: ResMut<FireGpuMemory>,
    mut volumes: Query<(&GlobalTransform, &mut FireStats, Option<&mut GpuFireStatus>)>,
    mut latest: Local<HashMap<Entity, u64>>,
) {
    let Outbox { stats, particles } = outbox.take();
    latest.retain(|entity, _| volumes.contains(*entity));
    for (entity, report) in stats {
        let Ok((transform, mut fire_stats, status)) = volumes.get_mut(entity) else {
            continue;
        };
        // Stats of buffers since refilled describe particles that no longer exist.
        let generation = latest.entry(entity).or_default();
        if report.generation < *generation {
            continue;
        }
        *generation = report.generation;
        let summary = report.stats.summary();
        *fire_stats = FireStats::from_summary(
            &summary,
            report.stats.particle_count,
            &simulation_frame(transform),
        );
        let new_status = GpuFireStatus {
            steps: report.steps,
            mean_neighbors: report.stats.mean_neighbors(),
        };
        match status {
            Some(mut status) => *status = new_status,
            None => {
                commands.entity(entity).try_insert(new_status);
            }
        }
    }
    for readback in particles {
        if volumes.contains(readback.entity) {
            commands.trigger(readback);
        }
    }
    memory.set_if_neq(counter.read());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_device_check_accepts_webgpu_defaults_and_names_what_a_weaker_device_lacks() {
        assert_eq!(check_device_limits(&WgpuLimits::default()), Ok(()));
        // WebGL 2 has no storage buffers at all.
        let error = check_device_limits(&WgpuLimits::downlevel_webgl2_defaults()).unwrap_err();
        assert!(
            error.contains("max_storage_buffers_per_shader_stage is 0"),
            "{error}"
        );
        let small_workgroups = WgpuLimits {
            max_compute_invocations_per_workgroup: 128,
            ..WgpuLimits::default()
        };
        let error = check_device_limits(&small_workgroups).unwrap_err();
        assert!(
            error.contains("max_compute_invocations_per_workgroup is 128") && error.contains("256"),
            "{error}"
        );
    }

    #[test]
    fn stats_still_in_flight_from_freed_buffers_are_dropped() {
        use bevy::ecs::system::RunSystemOnce;
        let mut world = World::new();
        let outbox = GpuFireOutbox::default();
        world.insert_resource(outbox.clone());
        world.insert_resource(GpuMemoryCounter::default());
        world.init_resource::<FireGpuMemory>();
        let volume = world
            .spawn((GlobalTransform::IDENTITY, FireStats::default()))
            .id();
        let report = |particles: u32, steps: u64, generation: u64| GpuStatsReport {
            stats: GpuFlameStats {
                particle_count: particles,
                ..GpuFlameStats::default()
            },
            steps,
            generation,
        };
        // The refilled volume's first report, then a late one from the buffers it replaced.
        outbox.send_stats(volume, report(100, 3, 2));
        outbox.send_stats(volume, report(900, 500, 1));
        world.run_system_once(receive_gpu_results).unwrap();
        assert_eq!(world.get::<FireStats>(volume).unwrap().particles, 100);
        assert_eq!(world.get::<GpuFireStatus>(volume).unwrap().steps, 3);
    }

    #[test]
    fn billboards_need_storage_buffers_in_the_vertex_stage() {
        assert_eq!(
            check_billboard_support(&WgpuLimits::default(), DownlevelFlags::all()),
            Ok(())
        );
        let webgl2 = WgpuLimits::downlevel_webgl2_defaults();
        let flags = DownlevelFlags::all() - DownlevelFlags::VERTEX_STORAGE;
        let error = check_billboard_support(&webgl2, flags).unwrap_err();
        assert!(error.contains("vertex stage"), "{error}");
        assert!(check_billboard_support(&WgpuLimits::default(), flags).is_err());
    }

    #[test]
    fn an_upload_with_a_nan_or_frozen_particle_is_refused_with_its_field_and_index() {
        let good = GpuParticle::at_rest(Vec3::ONE, 25.0);
        assert_eq!(FireParticleUpload::new(vec![good; 3]).validate(), Ok(()));
        let mut nan = good;
        nan.velocity[1] = f32::NAN;
        let error = FireParticleUpload::new(vec![good, nan])
            .validate()
            .unwrap_err();
        assert!(
            error.contains("FireParticleUpload.velocity.y") && error.contains("particle 1"),
            "{error}"
        );
        let frozen = GpuParticle::at_rest(Vec3::ZERO, -300.0);
        let error = FireParticleUpload::new(vec![frozen])
            .validate()
            .unwrap_err();
        assert!(
            error.contains("temperature") && error.contains("particle 0"),
            "{error}"
        );
    }

    #[test]
    fn the_memory_counter_returns_to_zero() {
        let counter = GpuMemoryCounter::default();
        counter.add(100);
        counter.add(28);
        assert_eq!(
            counter.read(),
            FireGpuMemory {
                buffers: 2,
                bytes: 128
            }
        );
        counter.remove(100);
        counter.remove(28);
        assert_eq!(counter.read(), FireGpuMemory::default());
    }
}
