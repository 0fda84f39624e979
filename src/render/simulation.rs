//! The render-world half of the GPU backend: what is extracted from the main world each
//! frame, the storage buffers each volume owns, and the systems that prepare them, dispatch
//! the substeps and read results back.
//!
//! Per volume the render world keeps a [`GpuFireVolume`]: the particles (in cell order after
//! every substep), a second particle buffer the sort scatters into, the grid's cell starts and
//! prefix-sum levels, and the stats reduction's buffers. Only the settings, heat boxes and
//! wind cross from the main world (a few hundred bytes a frame); particles never do, except
//! when a game uploads them ([`FireParticleUpload`]) or asks for them
//! ([`ReadbackFireParticles`]).

use super::gpu_types::{
    GpuColliders, GpuFlameStats, GpuHeatBox, GpuParticle, GpuScanLevel, GpuSimParams, GpuWindZone,
    GpuWindZones, boundary_particles,
};
use super::pipelines::{
    CELLS_PER_SUPPORT, FirePipelines, PARTICLE_WORKGROUP, SCAN_BLOCK, STATS_BLOCK,
};
use super::{
    FireParticleUpload, FireParticlesReadback, GpuFireOutbox, GpuMemoryCounter, GpuStatsReport,
    ReadbackFireParticles,
};
use crate::clock::FireClock;
use crate::collider::VolumeSolids;
use crate::cpu::{CpuSimulation, fill_around_solids, heat_boxes};
use crate::heat::HeatSource;
use crate::settings::{ActiveFireSettings, ConfigError, FireSettings, VolumeSettings};
use crate::sim::boundary::SolidBoundary;
use crate::sim::grid::{Domain, UniformGrid};
use crate::volume::{FireVolume, check_volume_transform, simulation_frame};
use crate::wind::{Wind, WindZone, draught_zones};
use bevy::platform::collections::{HashMap, HashSet};
use bevy::prelude::*;
use bevy::render::Extract;
use bevy::render::diagnostic::{DiagnosticsRecorder, RecordDiagnostics};
use bevy::render::render_resource::{
    BindGroup, BindGroupEntries, Buffer, BufferDescriptor, BufferInitDescriptor, BufferUsages,
    ComputePass, ComputePassDescriptor, ComputePipeline, MapMode, PipelineCache, PollType,
    WgpuLimits,
};
use bevy::render::renderer::{RenderContext, RenderDevice, RenderQueue};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// What the render world knows of the main world's fire: updated in place by
/// [`extract_fire_volumes`] with what changed.
#[derive(Resource, Default)]
pub struct ExtractedFireFrame {
    /// Every volume's inputs, by main-world entity.
    pub volumes: HashMap<Entity, ExtractedFireVolume>,
    /// Heat sources seen last frame, to notice one despawned.
    source_count: usize,
    /// How many wind zones there were last frame, so a removed one counts as a change.
    zone_count: usize,
}

/// One volume's inputs.
pub struct ExtractedFireVolume {
    /// Bumped whenever the inputs below change, so the render world rewrites its uniforms only
    /// then.
    pub revision: u64,
    /// Solver steps it runs this frame ([`FireClock::steps_this_frame`]).
    pub steps: u32,
    /// How long each is ([`FireClock::step_length`]).
    pub step_length: f32,
    /// The settings it runs with (its own, or the global ones).
    pub settings: FireSettings,
    /// The volume as simulated, its size in world units ([`FireVolume::in_world`]); a change
    /// refills it.
    pub volume: FireVolume,
    /// The uniform of this frame, less the particle count and grid the render world knows.
    pub params: GpuSimParams,
    /// The enabled heat sources in the volume's frame.
    pub heat: Vec<GpuHeatBox>,
    /// The enabled wind zones in the volume's frame.
    pub draughts: Vec<GpuWindZone>,
    /// Its solids, sampled into boundary particles ([`VolumeSolids`]).
    pub solids: Option<Arc<SolidBoundary>>,
    /// Particles the game uploaded, if any.
    pub upload: Option<Arc<Vec<GpuParticle>>>,
    /// Whether the game asked for the particles this frame.
    pub readback: bool,
    /// The volume's [`simulation_frame`]: its rotation and translation.
    pub world_from_volume: Mat4,
    /// Why the volume's transform cannot be simulated, if it cannot.
    pub transform_error: Option<ConfigError>,
    /// Whether the CPU backend simulates this volume.
    pub cpu_simulated: bool,
    /// Its particles, on frames where the CPU backend stepped or refilled it (for drawing;
    /// the last ones sent are drawn until then).
    pub cpu_particles: Option<Vec<GpuParticle>>,
}

/// Copies what changed of the fire's inputs out of the main world (`ExtractSchedule`): each
/// volume's step count every frame; its settings, uniform and heat boxes when it, its
/// transform, its settings, the wind or any heat source changed; new and removed volumes (a
/// volume whose own settings have never been valid counts as removed). Particles cross
/// only where the game uploads them, or where the CPU backend simulates them (to be drawn).
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
pub fn extract_fire_volumes(
    mut frame: ResMut<ExtractedFireFrame>,
    global: Extract<Res<ActiveFireSettings>>,
    wind: Extract<Res<Wind>>,
    sources: Extract<Query<(&HeatSource, &GlobalTransform)>>,
    changed_sources: Extract<
        Query<
            (),
            (
                With<HeatSource>,
                Or<(Changed<HeatSource>, Changed<GlobalTransform>)>,
            ),
        >,
    >,
    zones: Extract<Query<(&WindZone, &GlobalTransform)>>,
    changed_zones: Extract<
        Query<
            (),
            (
                With<WindZone>,
                Or<(Changed<WindZone>, Changed<GlobalTransform>)>,
            ),
        >,
    >,
    volumes: Extract<
        Query<(
            Entity,
            Ref<FireVolume>,
            Ref<GlobalTransform>,
            Option<Ref<FireParticleUpload>>,
            Has<ReadbackFireParticles>,
            Option<Ref<CpuSimulation>>,
            &FireClock,
            VolumeSettings,
            Ref<VolumeSolids>,
        )>,
    >,
) {
    let source_count = sources.iter().len();
    let zone_count = zones.iter().len();
    let everything = global.is_changed()
        || wind.is_changed()
        || !changed_sources.is_empty()
        || !changed_zones.is_empty()
        || source_count != frame.source_count
        || zone_count != frame.zone_count;
    frame.source_count = source_count;
    frame.zone_count = zone_count;
    let live: HashSet<Entity> = volumes
        .iter()
        .filter(|(.., own, _)| own.get(&global).is_some())
        .map(|(entity, ..)| entity)
        .collect();
    frame.volumes.retain(|entity, _| live.contains(entity));
    for (entity, volume, transform, upload, readback, cpu, clock, own, solids) in &volumes {
        let own_changed = own.changed();
        let Some(settings) = own.get(&global) else {
            continue;
        };
        let steps = clock.steps_this_frame();
        let step_length = clock.step_length();
        // A CPU simulation changes when it steps or is refilled: only then are its particles
        // worth sending to be drawn.
        let cpu_simulated = cpu.is_some();
        let cpu_particles = cpu
            .filter(|cpu| cpu.is_changed())
            .map(|cpu| GpuParticle::from_particles(cpu.solver().particles()));
        let changed = everything
            || own_changed
            || volume.is_changed()
            || transform.is_changed()
            || solids.is_changed()
            || upload.as_ref().is_some_and(|u| u.is_changed());
        if let Some(known) = frame.volumes.get_mut(&entity)
            && !changed
        {
            known.steps = steps;
            known.step_length = step_length;
            known.readback = readback;
            known.cpu_simulated = cpu_simulated;
            known.cpu_particles = cpu_particles;
            continue;
        }
        let world_from_sim = simulation_frame(&transform);
        let sph = settings.sph_params_in(&world_from_sim, wind.acceleration());
        let heat: Vec<GpuHeatBox> = heat_boxes(
            sources.iter(),
            &world_from_sim,
            settings.heat_source_temperature,
        )
        .iter()
        .map(GpuHeatBox::from)
        .collect();
        let draughts = draught_zones(zones.iter(), &world_from_sim)
            .iter()
            .map(GpuWindZone::from)
            .collect();
        let transform_error = check_volume_transform(&transform).err();
        let volume = volume.in_world(&transform);
        let revision = frame.volumes.get(&entity).map_or(0, |v| v.revision + 1);
        frame.volumes.insert(
            entity,
            ExtractedFireVolume {
                revision,
                steps,
                step_length,
                settings: settings.clone(),
                params: GpuSimParams::new(&sph, settings, &volume.boundary.domain(volume.size)),
                volume,
                heat,
                draughts,
                solids: solids.boundary().cloned(),
                upload: upload.map(|u| u.particles.clone()),
                readback,
                world_from_volume: Mat4::from(world_from_sim),
                transform_error,
                cpu_simulated,
                cpu_particles,
            },
        );
    }
}

/// A GPU buffer counted in [`FireGpuMemory`](super::FireGpuMemory) for as long as it lives;
/// dropping it destroys the buffer at once rather than when wgpu gets round to it.
pub struct TrackedBuffer {
    buffer: Buffer,
    counter: GpuMemoryCounter,
}

impl TrackedBuffer {
    fn new(counter: &GpuMemoryCounter, buffer: Buffer) -> Self {
        counter.add(buffer.size());
        Self {
            buffer,
            counter: counter.clone(),
        }
    }
}

impl std::ops::Deref for TrackedBuffer {
    type Target = Buffer;
    fn deref(&self) -> &Buffer {
        &self.buffer
    }
}

impl Drop for TrackedBuffer {
    fn drop(&mut self) {
        self.counter.remove(self.buffer.size());
        self.buffer.destroy();
    }
}

/// Creates the render world's buffers, all counted by one [`GpuMemoryCounter`].
pub(crate) struct Allocator<'a> {
    device: &'a RenderDevice,
    counter: &'a GpuMemoryCounter,
}

impl<'a> Allocator<'a> {
    pub(crate) fn new(device: &'a RenderDevice, counter: &'a GpuMemoryCounter) -> Self {
        Self { device, counter }
    }

    fn with_data(
        &self,
        label: &'static str,
        contents: &[u8],
        usage: BufferUsages,
    ) -> TrackedBuffer {
        let buffer = self.device.create_buffer_with_data(&BufferInitDescriptor {
            label: Some(label),
            contents,
            usage,
        });
        TrackedBuffer::new(self.counter, buffer)
    }

    pub(crate) fn zeroed(
        &self,
        label: &'static str,
        size: u64,
        usage: BufferUsages,
    ) -> TrackedBuffer {
        let buffer = self.device.create_buffer(&BufferDescriptor {
            label: Some(label),
            // wgpu rejects empty bindings; every buffer holds at least one 16-byte element.
            size: size.max(16),
            usage,
            mapped_at_creation: false,
        });
        TrackedBuffer::new(self.counter, buffer)
    }

    fn storage(&self, label: &'static str, size: u64) -> TrackedBuffer {
        self.zeroed(
            label,
            size,
            BufferUsages::STORAGE | BufferUsages::COPY_SRC | BufferUsages::COPY_DST,
        )
    }

    pub(crate) fn uniform(&self, label: &'static str, contents: &[u8]) -> TrackedBuffer {
        self.with_data(
            label,
            contents,
            BufferUsages::UNIFORM | BufferUsages::COPY_DST,
        )
    }

    fn staging(&self, label: &'static str, size: u64) -> TrackedBuffer {
        self.zeroed(label, size, BufferUsages::MAP_READ | BufferUsages::COPY_DST)
    }
}

/// One level of the prefix sum over the cell counts.
struct ScanLevel {
    count: u32,
    uniform: TrackedBuffer,
    /// This level's data (level 0 is the cell-start buffer itself, so `None`).
    data: Option<TrackedBuffer>,
}

/// The grid buffers of a volume: they depend on the cell count, so a change of smoothing
/// length rebuilds them without touching the particles.
struct GpuGrid {
    cells: UVec3,
    cell_start: TrackedBuffer,
    levels: Vec<ScanLevel>,
    top_total: TrackedBuffer,
}

impl GpuGrid {
    fn new(alloc: &Allocator, cells: UVec3) -> Self {
        let entries = cells.element_product() + 1;
        let mut levels = Vec::new();
        let mut count = entries;
        loop {
            let uniform = alloc.uniform(
                "fire_scan_level",
                bytemuck::bytes_of(&GpuScanLevel {
                    count,
                    _padding: [0; 3],
                }),
            );
            let data =
                (!levels.is_empty()).then(|| alloc.storage("fire_scan_sums", count as u64 * 4));
            levels.push(ScanLevel {
                count,
                uniform,
                data,
            });
            if count <= SCAN_BLOCK {
                break;
            }
            count = count.div_ceil(SCAN_BLOCK);
        }
        Self {
            cells,
            // The particles' cell starts, then the boundary particles' (`write_boundary`).
            cell_start: alloc.storage("fire_cell_start", 2 * entries as u64 * 4),
            levels,
            top_total: alloc.storage("fire_scan_total", 16),
        }
    }

    fn level_data(&self, k: usize) -> &Buffer {
        match self.levels.get(k) {
            Some(ScanLevel { data: Some(d), .. }) => d,
            Some(_) => &self.cell_start,
            None => &self.top_total,
        }
    }
}

/// A particle readback on its way back from the GPU.
struct PendingParticleReadback {
    staging: Arc<TrackedBuffer>,
    steps: u64,
    particle_bytes: u64,
    cell_entries: usize,
}

/// One volume's GPU state.
pub struct GpuFireVolume {
    volume: FireVolume,
    upload: Option<Arc<Vec<GpuParticle>>>,
    particle_count: u32,
    particles: TrackedBuffer,
    sorted: TrackedBuffer,
    particle_cell: TrackedBuffer,
    /// The neighbour table's two pages: each particle's neighbour count, then its list
    /// (`neighbor_slot` in WGSL).
    neighbor_pages: [TrackedBuffer; 2],
    neighbor_table: NeighborTable,
    /// The stats reduction's workgroup partials, then its result.
    partials: TrackedBuffer,
    params: TrackedBuffer,
    heat: InputBuffer,
    draughts: TrackedBuffer,
    colliders: TrackedBuffer,
    /// Boundary particles the sorted buffer has room for after the volume's own.
    boundary_capacity: usize,
    /// The solids the buffers hold, so they are rewritten only when the solids change, not
    /// with every other input.
    written_solids: Option<Arc<SolidBoundary>>,
    grid: GpuGrid,
    stats_staging: Arc<TrackedBuffer>,
    stats_busy: Arc<AtomicBool>,
    stats_to_map: Option<u64>,
    particles_in_flight: Arc<AtomicBool>,
    particles_to_map: Option<PendingParticleReadback>,
    simulation_bind_group: Option<BindGroup>,
    scan_bind_groups: Vec<BindGroup>,
    steps: u64,
    generation: u64,
    /// The step length the uniform holds.
    written_step_length: f32,
    /// Set by the stats readback when it counted fewer finite particles than the volume has.
    corrupted: Arc<AtomicBool>,
    written_revision: Option<u64>,
}

/// The generation of the next volume's buffers (see [`GpuStatsReport::generation`]).
static NEXT_GENERATION: AtomicU64 = AtomicU64::new(0);

impl GpuFireVolume {
    /// The buffer holding the particles as of the last substep, in cell order: what the
    /// billboards draw.
    pub fn particles(&self) -> &Buffer {
        &self.particles
    }

    /// Particles in the volume.
    pub fn particle_count(&self) -> u32 {
        self.particle_count
    }
}

/// Every volume's GPU state, by main-world entity.
#[derive(Resource, Default)]
pub struct GpuFireVolumes {
    /// The volumes being simulated.
    pub volumes: HashMap<Entity, GpuFireVolume>,
    /// Volumes that could not be simulated, with why, so the error is reported once per
    /// reason rather than every frame.
    rejected: HashMap<Entity, Rejection>,
}

/// Why a volume is not simulated, and the upload that was refused, if that was the reason
/// (checking an upload is a pass over every particle, so the same one is not checked again).
struct Rejection {
    reason: String,
    upload: Option<Arc<Vec<GpuParticle>>>,
}

/// Where in the partials buffer the stats reduction of `particle_count` particles leaves its
/// result: after one partial per workgroup (`result_slot` in `stats.wgsl`).
fn stats_result_index(particle_count: u64) -> u64 {
    particle_count.div_ceil(STATS_BLOCK as u64)
}

/// The grid a volume of `size` is sorted into on the GPU: cells a
/// [`CELLS_PER_SUPPORT`]th of the kernel's support wide (the CPU solver's are a whole support).
fn gpu_grid(settings: &FireSettings, size: Vec3) -> UniformGrid {
    let cell = settings.kernel_support() / CELLS_PER_SUPPORT as f32;
    UniformGrid::new(Domain::periodic(size), cell)
}

/// The most neighbours a particle's list holds (the rest search their cells again). A
/// particle at rest density has about 58 (the kernel's support is 2.4 spacings), and a
/// compressed one a few more: a list that rarely overflows keeps a workgroup's invocations on
/// the same path. The table then takes `4 (1 + 96)` = 388 bytes a particle (388 MB for a
/// million), eight times the particle itself.
pub const MAX_NEIGHBOR_LIST: u32 = 96;

/// The shortest neighbour list worth keeping: with fewer entries nearly every particle (about
/// 57 neighbours at rest density) would overflow its list, so the lists would cost the density
/// pass their writes and spare the passes after it nothing. A table of lists of 32, what one
/// 128 MiB binding holds at a million particles, left nearly every particle searching its
/// cells in the force pass: 5.05 s a substep on lavapipe (5.14 s in a run before the lists).
pub const MIN_NEIGHBOR_LIST: u32 = 48;

/// How a volume's neighbour table is laid out: how many neighbours each particle's list
/// holds, and how many of the table's rows (the counts, then one row per list entry, as
/// `neighbor_slot` in `common.wgsl` says) are in its first page; the rest are in the second.
/// Two pages, each a binding of its own, hold twice what one of the device's bindings can:
/// lists of 65 for a million particles in lavapipe's (and WebGPU's default) 128 MiB.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NeighborTable {
    /// Neighbours each list holds: at most [`MAX_NEIGHBOR_LIST`], and 0 (no lists, every
    /// particle searches its cells, as the density pass does) where the device could not bind
    /// [`MIN_NEIGHBOR_LIST`].
    pub capacity: u32,
    /// Rows in the first page, the counts' row among them.
    pub first_page_rows: u32,
}

impl NeighborTable {
    /// The longest lists for `particle_count` particles that this device binds in two pages.
    pub fn new(particle_count: u32, limits: &WgpuLimits) -> Self {
        let bytes = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let rows_per_page = (bytes / 4 / particle_count.max(1) as u64).max(1);
        let rows = (2 * rows_per_page).min(1 + MAX_NEIGHBOR_LIST as u64);
        let capacity = (rows - 1) as u32;
        if capacity < MIN_NEIGHBOR_LIST {
            return Self {
                capacity: 0,
                first_page_rows: 1,
            };
        }
        Self {
            capacity,
            first_page_rows: rows.min(rows_per_page) as u32,
        }
    }

    /// Bytes of each page for `particle_count` particles. A page no row falls in still holds
    /// one word, since a binding cannot be empty.
    fn page_bytes(&self, particle_count: u64) -> [u64; 2] {
        let second_rows = (1 + self.capacity - self.first_page_rows) as u64;
        [
            particle_count.max(1) * self.first_page_rows as u64 * 4,
            (particle_count * second_rows * 4).max(4),
        ]
    }
}

/// Why a volume cannot run on this device, if it cannot.
fn check_volume_fits(particle_count: u32, cells: UVec3, limits: &WgpuLimits) -> Result<(), String> {
    let bytes = particle_count as u64 * size_of::<GpuParticle>() as u64;
    let max_binding = limits.max_storage_buffer_binding_size;
    if bytes > max_binding {
        return Err(format!(
            "{particle_count} particles need a {bytes}-byte storage buffer; this device binds \
             at most {max_binding}"
        ));
    }
    let max_groups = limits.max_compute_workgroups_per_dimension as u64;
    let cell_entries = cells.element_product() as u64 + 1;
    if (particle_count as u64).div_ceil(PARTICLE_WORKGROUP as u64) > max_groups
        || cell_entries.div_ceil(SCAN_BLOCK as u64) > max_groups
    {
        return Err(format!(
            "{particle_count} particles on {cell_entries} grid cells need more than this \
             device's {max_groups} workgroups per dispatch"
        ));
    }
    Ok(())
}

fn initial_particles(settings: &FireSettings, extracted: &ExtractedFireVolume) -> Vec<GpuParticle> {
    let domain = Domain::periodic(extracted.volume.size);
    if let Some(upload) = &extracted.upload {
        // The grid expects every particle inside the box.
        let mut particles = upload.as_ref().clone();
        for p in &mut particles {
            p.position = domain.wrap_position(p.position()).to_array();
        }
        return particles;
    }
    let (positions, _) = fill_around_solids(
        &domain,
        settings.rest_spacing(),
        extracted.volume.particle_budget,
        extracted.solids.as_deref(),
    );
    positions
        .into_iter()
        .map(|p| GpuParticle::at_rest(p, settings.ambient_temperature))
        .collect()
}

fn create_volume(
    alloc: &Allocator,
    settings: &FireSettings,
    extracted: &ExtractedFireVolume,
    cells: UVec3,
    limits: &WgpuLimits,
) -> GpuFireVolume {
    let particles = initial_particles(settings, extracted);
    let n = particles.len() as u64;
    let neighbor_table = NeighborTable::new(n as u32, limits);
    let [first_page, second_page] = neighbor_table.page_bytes(n);
    let particle_bytes = n * size_of::<GpuParticle>() as u64;
    let partial_bytes = (stats_result_index(n) + 1) * size_of::<GpuFlameStats>() as u64;
    let storage_usage = BufferUsages::STORAGE | BufferUsages::COPY_SRC | BufferUsages::COPY_DST;
    GpuFireVolume {
        volume: extracted.volume.clone(),
        upload: extracted.upload.clone(),
        particle_count: n as u32,
        particles: alloc.with_data(
            "fire_particles",
            bytemuck::cast_slice(&particles),
            storage_usage | BufferUsages::VERTEX,
        ),
        sorted: alloc.storage("fire_sorted_particles", particle_bytes),
        boundary_capacity: 0,
        written_solids: None,
        particle_cell: alloc.storage("fire_particle_cell", n * 8),
        neighbor_pages: [
            alloc.storage("fire_neighbor_table", first_page),
            alloc.storage("fire_neighbor_table_second_page", second_page),
        ],
        neighbor_table,
        partials: alloc.storage("fire_stats_partials", partial_bytes),
        params: alloc.uniform("fire_params", bytemuck::bytes_of(&extracted.params)),
        heat: InputBuffer::new(alloc, "fire_heat_boxes", size_of::<GpuHeatBox>()),
        draughts: alloc.uniform(
            "fire_wind_zones",
            bytemuck::bytes_of(&GpuWindZones::new(&extracted.draughts)),
        ),
        colliders: alloc.uniform(
            "fire_colliders",
            bytemuck::bytes_of(&GpuColliders::default()),
        ),
        grid: GpuGrid::new(alloc, cells),
        stats_staging: Arc::new(
            alloc.staging("fire_stats_readback", size_of::<GpuFlameStats>() as u64),
        ),
        stats_busy: Arc::new(AtomicBool::new(false)),
        stats_to_map: None,
        particles_in_flight: Arc::new(AtomicBool::new(false)),
        particles_to_map: None,
        simulation_bind_group: None,
        scan_bind_groups: Vec::new(),
        steps: 0,
        generation: NEXT_GENERATION.fetch_add(1, Ordering::Relaxed),
        corrupted: Arc::new(AtomicBool::new(false)),
        written_step_length: extracted.params.time_step,
        written_revision: None,
    }
}

/// Allocates, refills and frees volumes' buffers to match what was extracted, writes the
/// uniforms and heat boxes that changed, and builds bind groups for new buffers
/// (`PrepareResources`).
#[allow(clippy::too_many_arguments)]
pub fn prepare_fire_buffers(
    frame: Res<ExtractedFireFrame>,
    mut gpu: ResMut<GpuFireVolumes>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    counter: Res<GpuMemoryCounter>,
    pipelines: Res<FirePipelines>,
    pipeline_cache: Res<PipelineCache>,
) {
    let alloc = Allocator::new(&device, &counter);
    gpu.volumes
        .retain(|entity, _| frame.volumes.contains_key(entity));
    gpu.rejected
        .retain(|entity, _| frame.volumes.contains_key(entity));
    let limits = device.limits();
    let GpuFireVolumes { volumes, rejected } = gpu.as_mut();
    for (&entity, extracted) in &frame.volumes {
        let settings = &extracted.settings;
        let stale = match volumes.get(&entity) {
            None => true,
            // Every input is checked, so only a bug (or a cosmic ray) gets here: start the
            // volume afresh rather than let the NaN spread.
            Some(v) if v.corrupted.load(Ordering::Acquire) => {
                error!(
                    "a particle of {entity} became non-finite on the GPU; the volume is refilled"
                );
                true
            }
            Some(v) => {
                v.volume != extracted.volume
                    || match (&v.upload, &extracted.upload) {
                        (_, None) => false,
                        (Some(old), Some(new)) => !Arc::ptr_eq(old, new),
                        (None, Some(_)) => true,
                    }
            }
        };
        // Every frame, as the settings may have changed under a running volume: its size
        // against the kernel, then its grid and dispatches against the device (the cell
        // count is only computed once the size is known to be bounded).
        let count = match (volumes.get(&entity), &extracted.upload) {
            (Some(v), _) if !stale => v.particle_count,
            (_, Some(upload)) => upload.len() as u32,
            _ => extracted.volume.particle_budget,
        };
        let checked = extracted
            .transform_error
            .clone()
            .map_or(Ok(()), Err)
            .and_then(|()| extracted.volume.validate(settings))
            .map_err(|e| e.to_string())
            .and_then(|()| {
                let grid = gpu_grid(settings, extracted.volume.size);
                check_volume_fits(count, grid.cells(), &limits).map(|()| grid)
            })
            .and_then(|grid| match &extracted.upload {
                Some(upload) if stale => {
                    let refused_before = rejected
                        .get(&entity)
                        .and_then(|r| r.upload.as_ref())
                        .is_some_and(|old| Arc::ptr_eq(old, upload));
                    if refused_before {
                        Err(rejected[&entity].reason.clone())
                    } else {
                        FireParticleUpload::check(upload).map(|()| grid)
                    }
                }
                _ => Ok(grid),
            });
        let grid = match checked {
            Ok(grid) => grid,
            Err(reason) => {
                volumes.remove(&entity);
                if rejected.get(&entity).is_none_or(|r| r.reason != reason) {
                    error!("{reason} on {entity}; the volume is not simulated on the GPU");
                }
                rejected.insert(
                    entity,
                    Rejection {
                        reason,
                        upload: extracted.upload.clone(),
                    },
                );
                continue;
            }
        };
        rejected.remove(&entity);
        let cells = grid.cells();
        if stale {
            volumes.insert(
                entity,
                create_volume(&alloc, settings, extracted, cells, &limits),
            );
        }
        let Some(volume) = volumes.get_mut(&entity) else {
            continue;
        };
        if volume.grid.cells != cells {
            volume.grid = GpuGrid::new(&alloc, cells);
            volume.written_revision = None;
            volume.written_solids = None;
            volume.simulation_bind_group = None;
        }
        if volume.written_revision != Some(extracted.revision) {
            write_inputs(&alloc, &queue, volume, extracted, grid);
        }
        // The step fits the frame, so its length changes with the frame time: only it is
        // rewritten, and only when it changed.
        if volume.written_step_length != extracted.step_length && extracted.steps > 0 {
            queue.write_buffer(
                &volume.params,
                std::mem::offset_of!(GpuSimParams, time_step) as u64,
                bytemuck::bytes_of(&extracted.step_length),
            );
            volume.written_step_length = extracted.step_length;
        }
        // The bind groups live as long as the buffers they bind.
        if volume.simulation_bind_group.is_some() {
            continue;
        }
        volume.simulation_bind_group = Some(device.create_bind_group(
            "fire_simulation_bind_group",
            &pipeline_cache.get_bind_group_layout(&pipelines.simulation_layout),
            &BindGroupEntries::sequential((
                volume.params.as_entire_binding(),
                volume.particles.as_entire_binding(),
                volume.sorted.as_entire_binding(),
                volume.grid.cell_start.as_entire_binding(),
                volume.particle_cell.as_entire_binding(),
                volume.heat.buffer.as_entire_binding(),
                volume.neighbor_pages[0].as_entire_binding(),
                volume.partials.as_entire_binding(),
                volume.neighbor_pages[1].as_entire_binding(),
                volume.draughts.as_entire_binding(),
                volume.colliders.as_entire_binding(),
            )),
        ));
        let scan_layout = pipeline_cache.get_bind_group_layout(&pipelines.scan_layout);
        volume.scan_bind_groups = (0..volume.grid.levels.len())
            .map(|k| {
                device.create_bind_group(
                    "fire_scan_bind_group",
                    &scan_layout,
                    &BindGroupEntries::sequential((
                        volume.grid.levels[k].uniform.as_entire_binding(),
                        volume.grid.level_data(k).as_entire_binding(),
                        volume.grid.level_data(k + 1).as_entire_binding(),
                    )),
                )
            })
            .collect();
    }
}

/// Writes a volume's uniform, heat boxes and wind zones from what was extracted.
fn write_inputs(
    alloc: &Allocator,
    queue: &RenderQueue,
    volume: &mut GpuFireVolume,
    extracted: &ExtractedFireVolume,
    grid: UniformGrid,
) {
    let cells = grid.cells();
    // Solids sampled for settings that changed since are still sorted into this grid and
    // used: their skin is one frame out of date, and the next frame brings new ones.
    let solids = extracted.solids.as_deref().filter(|b| !b.is_empty());
    let collider_count = solids.map_or(0, |b| b.colliders.len() as u32);
    let params = extracted.params.for_buffers(
        volume.particle_count,
        cells,
        [
            extracted.heat.len() as u32,
            extracted.draughts.len() as u32,
            collider_count,
        ],
        volume.neighbor_table,
    );
    queue.write_buffer(&volume.params, 0, bytemuck::bytes_of(&params));
    let unchanged = match (&volume.written_solids, &extracted.solids) {
        (Some(written), Some(now)) => Arc::ptr_eq(written, now),
        _ => false,
    };
    if let (Some(solids), false) = (solids, unchanged) {
        write_boundary(alloc, queue, volume, solids, grid);
        volume.written_solids = extracted.solids.clone();
    }
    volume.written_step_length = params.time_step;
    if volume.heat.write(alloc, queue, &extracted.heat) {
        volume.simulation_bind_group = None;
    }
    queue.write_buffer(
        &volume.draughts,
        0,
        bytemuck::bytes_of(&GpuWindZones::new(&extracted.draughts)),
    );
    volume.written_revision = Some(extracted.revision);
}

/// Writes a volume's solids: the colliders' uniform, the boundary particles after the
/// volume's own in the sorted buffer (regrown, to the next power of two, when they outgrow
/// it) and their cells' starts in the volume's `grid` after the volume's own in the
/// cell-start buffer. The solids come sorted into the CPU solver's grid, whose cells are a
/// support wide, so they are sorted into the GPU's finer cells first; that is done only
/// when they change, as this is.
fn write_boundary(
    alloc: &Allocator,
    queue: &RenderQueue,
    volume: &mut GpuFireVolume,
    solids: &SolidBoundary,
    grid: UniformGrid,
) {
    let cells = grid.cells();
    let solids = solids.sorted_into(grid);
    queue.write_buffer(
        &volume.colliders,
        0,
        bytemuck::bytes_of(&GpuColliders::new(&solids.colliders)),
    );
    let own = volume.particle_count as usize;
    let particle_size = size_of::<GpuParticle>();
    if solids.len() > volume.boundary_capacity {
        volume.boundary_capacity = solids.len().next_power_of_two();
        volume.sorted = alloc.storage(
            "fire_sorted_particles",
            ((own + volume.boundary_capacity) * particle_size) as u64,
        );
        volume.simulation_bind_group = None;
    }
    queue.write_buffer(
        &volume.sorted,
        (own * particle_size) as u64,
        bytemuck::cast_slice(&boundary_particles(&solids)),
    );
    let starts: Vec<u32> = solids
        .grid()
        .cell_starts()
        .iter()
        .map(|&s| s + own as u32)
        .collect();
    queue.write_buffer(
        &volume.grid.cell_start,
        (4 * (cells.element_product() + 1)) as u64,
        bytemuck::cast_slice(&starts),
    );
}

/// A storage buffer of inputs the volume rewrites when they change (its heat boxes), replaced
/// by one of the next power of two in size when they outgrow it.
struct InputBuffer {
    buffer: TrackedBuffer,
    capacity: usize,
    label: &'static str,
    item_size: usize,
}

impl InputBuffer {
    fn new(alloc: &Allocator, label: &'static str, item_size: usize) -> Self {
        Self {
            buffer: alloc.storage(label, item_size as u64),
            capacity: 1,
            label,
            item_size,
        }
    }

    /// Writes `items`; true if the buffer was replaced, so its bind group must be rebuilt.
    fn write<T: bytemuck::Pod>(
        &mut self,
        alloc: &Allocator,
        queue: &RenderQueue,
        items: &[T],
    ) -> bool {
        let regrown = items.len() > self.capacity;
        if regrown {
            self.capacity = items.len().next_power_of_two();
            self.buffer = alloc.storage(self.label, (self.capacity * self.item_size) as u64);
        }
        if !items.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytemuck::cast_slice(items));
        }
        regrown
    }
}

fn dispatch(pass: &mut ComputePass, pipeline: &ComputePipeline, items: u32, group: u32) {
    pass.set_pipeline(pipeline);
    pass.dispatch_workgroups(items.div_ceil(group).max(1), 1, 1);
}

/// The compute stages of a substep (and the stats reduction after them), as Bevy's render
/// diagnostics name their GPU time: `render/<stage>/elapsed_gpu` in the `DiagnosticsStore`,
/// where the adapter has timestamp queries inside passes and the app has
/// `RenderDiagnosticsPlugin`. Each substep records one span of each of the first six
/// (`fire_vorticity` only with vorticity confinement on).
pub const FIRE_GPU_STAGES: [&str; 7] = [
    "fire_heat_and_count",
    "fire_scan",
    "fire_scatter",
    "fire_density",
    "fire_vorticity",
    "fire_forces",
    "fire_stats",
];

/// Records `stage`'s dispatches in a span of Bevy's render diagnostics, named `name`: GPU time
/// per stage where the adapter has timestamp queries inside passes
/// (`render/<name>/elapsed_gpu` in the `DiagnosticsStore`). Without Bevy's
/// `RenderDiagnosticsPlugin` it only records.
fn in_span(
    pass: &mut ComputePass,
    diagnostics: Option<&DiagnosticsRecorder>,
    name: &'static str,
    stage: impl FnOnce(&mut ComputePass),
) {
    let span = diagnostics.pass_span(pass, name);
    stage(pass);
    span.end(pass);
}

/// Runs this frame's substeps and the stats reduction of every volume, and queues the copies
/// that read results back (`RenderGraph`, before the camera driver so the billboards draw
/// this frame's particles).
pub fn simulate_fire(
    mut render_context: RenderContext,
    frame: Res<ExtractedFireFrame>,
    mut gpu: ResMut<GpuFireVolumes>,
    pipelines: Res<FirePipelines>,
    pipeline_cache: Res<PipelineCache>,
    mut reported: Local<bool>,
) {
    let Some(passes) = pipelines.ready(&pipeline_cache) else {
        let errors = pipelines.errors(&pipeline_cache);
        if !errors.is_empty() && !*reported {
            error!(
                "fire compute pipelines failed to build:\n{}",
                errors.join("\n")
            );
            *reported = true;
        }
        return;
    };
    let diagnostics = render_context.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    for (entity, volume) in gpu.volumes.iter_mut() {
        let Some(bind_group) = volume.simulation_bind_group.as_ref() else {
            continue;
        };
        let n = volume.particle_count;
        let steps = frame.volumes.get(entity).map_or(0, |v| v.steps);
        let confined = frame
            .volumes
            .get(entity)
            .is_some_and(|v| v.params.vorticity_confinement > 0.0);
        let cell_entries = volume.grid.cells.element_product() + 1;
        let encoder = render_context.command_encoder();
        {
            let mut pass = encoder.begin_compute_pass(&ComputePassDescriptor {
                label: Some("fire_simulation"),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, bind_group, &[]);
            for _ in 0..steps {
                in_span(&mut pass, diagnostics, FIRE_GPU_STAGES[0], |pass| {
                    dispatch(pass, passes.clear_cells, cell_entries, SCAN_BLOCK);
                    dispatch(pass, passes.count_cells, n, PARTICLE_WORKGROUP);
                });
                let levels = &volume.grid.levels;
                in_span(&mut pass, diagnostics, FIRE_GPU_STAGES[1], |pass| {
                    for (k, level) in levels.iter().enumerate() {
                        pass.set_bind_group(0, &volume.scan_bind_groups[k], &[]);
                        dispatch(pass, passes.scan_blocks, level.count, SCAN_BLOCK);
                    }
                    for k in (0..levels.len().saturating_sub(1)).rev() {
                        pass.set_bind_group(0, &volume.scan_bind_groups[k], &[]);
                        dispatch(pass, passes.add_block_offsets, levels[k].count, SCAN_BLOCK);
                    }
                    pass.set_bind_group(0, bind_group, &[]);
                });
                in_span(&mut pass, diagnostics, FIRE_GPU_STAGES[2], |pass| {
                    dispatch(pass, passes.scatter_particles, n, PARTICLE_WORKGROUP);
                });
                in_span(&mut pass, diagnostics, FIRE_GPU_STAGES[3], |pass| {
                    dispatch(pass, passes.compute_density, n, PARTICLE_WORKGROUP);
                });
                if confined {
                    in_span(&mut pass, diagnostics, FIRE_GPU_STAGES[4], |pass| {
                        dispatch(pass, passes.compute_vorticity, n, PARTICLE_WORKGROUP);
                    });
                }
                in_span(&mut pass, diagnostics, FIRE_GPU_STAGES[5], |pass| {
                    dispatch(pass, passes.compute_forces, n, PARTICLE_WORKGROUP);
                });
            }
            if steps > 0 || volume.steps == 0 {
                in_span(&mut pass, diagnostics, FIRE_GPU_STAGES[6], |pass| {
                    dispatch(pass, passes.reduce_hottest, n, STATS_BLOCK);
                    dispatch(pass, passes.finish_hottest, 1, 1);
                    dispatch(pass, passes.reduce_flame, n, STATS_BLOCK);
                    dispatch(pass, passes.finish_flame, 1, 1);
                });
            }
        }
        volume.steps += steps as u64;
        if volume.stats_to_map.is_none() && !volume.stats_busy.swap(true, Ordering::AcqRel) {
            encoder.copy_buffer_to_buffer(
                &volume.partials,
                stats_result_index(volume.particle_count as u64)
                    * size_of::<GpuFlameStats>() as u64,
                &volume.stats_staging,
                0,
                None,
            );
            volume.stats_to_map = Some(volume.steps);
        }
        if frame.volumes.get(entity).is_some_and(|v| v.readback)
            && volume.particles_to_map.is_none()
            && !volume.particles_in_flight.swap(true, Ordering::AcqRel)
        {
            let particle_bytes = volume.particles.size();
            let cell_bytes = volume.grid.cell_start.size();
            let alloc_size = 2 * particle_bytes + cell_bytes;
            let cell_entries = volume.grid.cells.element_product() as usize + 1;
            let staging = render_context
                .render_device()
                .create_buffer(&BufferDescriptor {
                    label: Some("fire_particle_readback"),
                    size: alloc_size,
                    usage: BufferUsages::MAP_READ | BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
            let staging = Arc::new(TrackedBuffer::new(&volume.particles.counter, staging));
            let encoder = render_context.command_encoder();
            encoder.copy_buffer_to_buffer(&volume.particles, 0, &staging, 0, None);
            encoder.copy_buffer_to_buffer(
                &volume.sorted,
                0,
                &staging,
                particle_bytes,
                Some(particle_bytes),
            );
            encoder.copy_buffer_to_buffer(
                &volume.grid.cell_start,
                0,
                &staging,
                2 * particle_bytes,
                None,
            );
            volume.particles_to_map = Some(PendingParticleReadback {
                staging,
                steps: volume.steps,
                particle_bytes,
                cell_entries,
            });
        }
    }
}

/// Maps the readback copies queued this frame, once the frame's commands are submitted; the
/// results reach the main world through the [`GpuFireOutbox`] when the GPU is done
/// (`Cleanup`). Never waits on the GPU.
pub fn map_fire_readbacks(
    mut gpu: ResMut<GpuFireVolumes>,
    outbox: Res<GpuFireOutbox>,
    device: Res<RenderDevice>,
) {
    for (&entity, volume) in gpu.volumes.iter_mut() {
        let count = volume.particle_count as usize;
        let generation = volume.generation;
        if let Some(steps) = volume.stats_to_map.take() {
            let staging = volume.stats_staging.clone();
            let corrupted = volume.corrupted.clone();
            let expected = volume.particle_count;
            let busy = volume.stats_busy.clone();
            let outbox = outbox.clone();
            volume
                .stats_staging
                .slice(..)
                .map_async(MapMode::Read, move |result| {
                    if result.is_ok() {
                        let stats: GpuFlameStats =
                            bytemuck::pod_read_unaligned(&staging.slice(..).get_mapped_range());
                        staging.unmap();
                        if stats.particle_count < expected {
                            corrupted.store(true, Ordering::Release);
                        }
                        outbox.send_stats(
                            entity,
                            GpuStatsReport {
                                stats,
                                steps,
                                generation,
                            },
                        );
                    }
                    busy.store(false, Ordering::Release);
                });
        }
        if let Some(pending) = volume.particles_to_map.take() {
            let in_flight = volume.particles_in_flight.clone();
            let outbox = outbox.clone();
            let staging = pending.staging.clone();
            pending
                .staging
                .slice(..)
                .map_async(MapMode::Read, move |result| {
                    if result.is_ok() {
                        let bytes = staging.slice(..).get_mapped_range();
                        let p = pending.particle_bytes as usize;
                        let particle_end = count * size_of::<GpuParticle>();
                        let cell_end = 2 * p + pending.cell_entries * 4;
                        let readback = FireParticlesReadback {
                            entity,
                            steps: pending.steps,
                            particles: bytemuck::pod_collect_to_vec(&bytes[..particle_end]),
                            sorted: bytemuck::pod_collect_to_vec(&bytes[p..p + particle_end]),
                            cell_start: bytemuck::pod_collect_to_vec(&bytes[2 * p..cell_end]),
                        };
                        drop(bytes);
                        staging.unmap();
                        outbox.send_particles(readback);
                    }
                    in_flight.store(false, Ordering::Release);
                });
        }
    }
    // Runs the callbacks of copies that have finished; does not block.
    let _ = device.poll(PollType::Poll);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn binding_of(bytes: u64) -> WgpuLimits {
        WgpuLimits {
            max_storage_buffer_binding_size: bytes,
            ..WgpuLimits::default()
        }
    }

    #[test]
    fn neighbour_lists_are_as_long_as_two_pages_the_device_binds_hold_or_not_kept_at_all() {
        // WebGPU's default 128 MiB holds the longest lists for 300,000 particles in one page.
        let table = |n, limits: &WgpuLimits| NeighborTable::new(n, limits);
        assert_eq!(
            table(300_000, &WgpuLimits::default()),
            NeighborTable {
                capacity: MAX_NEIGHBOR_LIST,
                first_page_rows: 1 + MAX_NEIGHBOR_LIST
            }
        );
        // Bindings of 30 rows for 1,000 particles: counts and 29 entries in the first page,
        // 30 more in the second.
        let paged = table(1_000, &binding_of(30 * 4 * 1_000));
        assert_eq!(
            paged,
            NeighborTable {
                capacity: 59,
                first_page_rows: 30
            }
        );
        assert_eq!(paged.page_bytes(1_000), [30 * 4 * 1_000, 30 * 4 * 1_000]);
        // A million particles in lavapipe's 128 MiB: 33 rows a page, lists of 65.
        assert_eq!(table(1_000_000, &binding_of(128 << 20)).capacity, 65);
        // Lists of 39 would overflow nearly everywhere: none.
        let none = table(1_000, &binding_of(20 * 4 * 1_000));
        assert_eq!(
            none,
            NeighborTable {
                capacity: 0,
                first_page_rows: 1
            }
        );
        assert_eq!(none.page_bytes(1_000), [4 * 1_000, 4]);
        assert_eq!(table(0, &WgpuLimits::default()).capacity, MAX_NEIGHBOR_LIST);
    }
}
