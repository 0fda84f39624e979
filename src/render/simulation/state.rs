//! One volume's GPU state ([`GpuFireVolume`], on its render entity): its particle, grid, neighbour-table and stats
//! buffers, how they are sized for the device, and how they are first filled.

use super::*;

/// One level of the prefix sum over the cell counts.
pub(super) struct ScanLevel {
    pub(super) count: u32,
    pub(super) uniform: TrackedBuffer,
    /// This level's data (level 0 is the cell-start buffer itself, so `None`).
    pub(super) data: Option<TrackedBuffer>,
}

/// The grid buffers of a volume: they depend on the cell count, so a change of smoothing
/// length rebuilds them without touching the particles.
pub(super) struct GpuGrid {
    pub(super) cells: UVec3,
    pub(super) cell_start: TrackedBuffer,
    pub(super) levels: Vec<ScanLevel>,
    pub(super) top_total: TrackedBuffer,
}

impl GpuGrid {
    pub(super) fn new(alloc: &Allocator, cells: UVec3) -> Self {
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

    pub(super) fn level_data(&self, k: usize) -> &Buffer {
        match self.levels.get(k) {
            Some(ScanLevel { data: Some(d), .. }) => d,
            Some(_) => &self.cell_start,
            None => &self.top_total,
        }
    }
}

/// A particle readback on its way back from the GPU.
pub(super) struct PendingParticleReadback {
    pub(super) staging: Arc<TrackedBuffer>,
    pub(super) steps: u64,
    pub(super) particle_bytes: u64,
    pub(super) cell_entries: usize,
}

/// One volume's GPU state: a component of its render entity, made and refilled by
/// `prepare_fire_buffers`.
#[derive(Component)]
pub struct GpuFireVolume {
    pub(super) volume: FireVolume,
    pub(super) upload: Option<Arc<Vec<GpuParticle>>>,
    pub(super) particle_count: u32,
    pub(super) particles: TrackedBuffer,
    pub(super) sorted: TrackedBuffer,
    pub(super) particle_cell: TrackedBuffer,
    /// The neighbour table's two pages: each particle's neighbour count, then its list
    /// (`neighbor_slot` in WGSL).
    pub(super) neighbor_pages: [TrackedBuffer; 2],
    pub(super) neighbor_table: NeighborTable,
    /// The stats reduction's workgroup partials, then its result.
    pub(super) partials: TrackedBuffer,
    pub(super) params: TrackedBuffer,
    pub(super) sources: InputBuffer,
    pub(super) wind_zones: TrackedBuffer,
    pub(super) colliders: TrackedBuffer,
    /// Boundary particles the sorted buffer has room for after the volume's own.
    pub(super) boundary_capacity: usize,
    /// The solids the buffers hold, so they are rewritten only when the solids change, not
    /// with every other input.
    pub(super) written_solids: Option<Arc<SolidBoundary>>,
    pub(super) grid: GpuGrid,
    pub(super) stats_staging: Arc<TrackedBuffer>,
    pub(super) stats_busy: Arc<AtomicBool>,
    pub(super) stats_to_map: Option<u64>,
    pub(super) particles_in_flight: Arc<AtomicBool>,
    pub(super) particles_to_map: Option<PendingParticleReadback>,
    pub(super) simulation_bind_group: Option<BindGroup>,
    pub(super) scan_bind_groups: Vec<BindGroup>,
    pub(super) steps: u64,
    pub(super) generation: u64,
    /// The step length the uniform holds.
    pub(super) written_step_length: f32,
    /// Set by the stats readback when it counted fewer finite particles than the volume has.
    pub(super) corrupted: Arc<AtomicBool>,
    /// Whether the uniform, heat boxes, wind zones and solids hold the inputs extracted last;
    /// new buffers and a new grid hold none yet.
    pub(super) inputs_written: bool,
}

impl GpuFireVolume {
    /// The buffer bound at `binding` of the simulation layout.
    pub(super) fn buffer(&self, binding: SimBinding) -> &Buffer {
        match binding {
            SimBinding::Params => &self.params,
            SimBinding::Particles => &self.particles,
            SimBinding::Sorted => &self.sorted,
            SimBinding::CellStart => &self.grid.cell_start,
            SimBinding::ParticleCell => &self.particle_cell,
            SimBinding::SourceBoxes => &self.sources.buffer,
            SimBinding::Neighbors => &self.neighbor_pages[0],
            SimBinding::Partials => &self.partials,
            SimBinding::NeighborsSecondPage => &self.neighbor_pages[1],
            SimBinding::WindZones => &self.wind_zones,
            SimBinding::Colliders => &self.colliders,
        }
    }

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

/// Why a volume is not simulated, and the upload that was refused, if that was the reason
/// (checking an upload is a pass over every particle, so the same one is not checked again):
/// a component of its render entity while it is refused, so the error is reported once per
/// reason rather than every frame.
#[derive(Component)]
pub struct VolumeRejection {
    pub(super) reason: VolumeRefusal,
    pub(super) upload: Option<Arc<Vec<GpuParticle>>>,
}

/// Where in the partials buffer the stats reduction of `particle_count` particles leaves its
/// result: after one partial per workgroup (`result_slot` in `stats.wgsl`).
pub(super) fn stats_result_index(particle_count: u64) -> u64 {
    particle_count.div_ceil(STATS_BLOCK as u64)
}

/// The grid a volume of `size` is sorted into on the GPU: cells a
/// [`CELLS_PER_SUPPORT`]th of the kernel's support wide (the CPU solver's are a whole support).
pub(super) fn gpu_grid(settings: &FireSettings, size: Vec3) -> UniformGrid {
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
    pub(super) fn page_bytes(&self, particle_count: u64) -> [u64; 2] {
        let second_rows = (1 + self.capacity - self.first_page_rows) as u64;
        [
            particle_count.max(1) * self.first_page_rows as u64 * 4,
            (particle_count * second_rows * 4).max(4),
        ]
    }
}

/// Why a volume of `particle_count` particles (and room for `boundary` boundary particles
/// after them in the sorted buffer) on a grid of `cells` cannot run on this device, if it
/// cannot.
pub(super) fn check_volume_fits(
    particle_count: u32,
    boundary: usize,
    cells: UVec3,
    limits: &WgpuLimits,
) -> Result<(), DeviceLimit> {
    let particle_size = size_of::<GpuParticle>() as u64;
    let binding = |what, needed| DeviceLimit {
        what,
        limit_name: "max_storage_buffer_binding_size",
        needed,
        limit: limits.max_storage_buffer_binding_size,
    };
    let bytes = particle_count as u64 * particle_size;
    let sorted = (particle_count as u64 + boundary as u64) * particle_size;
    for limit in [
        binding("bytes of particles in one binding", bytes),
        binding(
            "bytes of particles and boundary particles in one binding",
            sorted,
        ),
    ] {
        if limit.needed > limit.limit {
            return Err(limit);
        }
    }
    let cell_entries = cells.element_product() as u64 + 1;
    let groups = (particle_count as u64)
        .div_ceil(PARTICLE_WORKGROUP as u64)
        .max(cell_entries.div_ceil(SCAN_BLOCK as u64));
    let max_groups = limits.max_compute_workgroups_per_dimension as u64;
    if groups > max_groups {
        return Err(DeviceLimit {
            what: "workgroups in one dispatch",
            limit_name: "max_compute_workgroups_per_dimension",
            needed: groups,
            limit: max_groups,
        });
    }
    Ok(())
}

pub(super) fn initial_particles(
    settings: &FireSettings,
    extracted: &ExtractedFireVolume,
) -> Vec<GpuParticle> {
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

pub(super) fn create_volume(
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
        sources: InputBuffer::new(alloc, "fire_source_boxes", size_of::<GpuSourceBox>()),
        wind_zones: alloc.uniform(
            "fire_wind_zones",
            bytemuck::bytes_of(&GpuWindZones::new(&extracted.wind_zones)),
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
        generation: next_generation(),
        corrupted: Arc::new(AtomicBool::new(false)),
        written_step_length: extracted.params.time_step,
        inputs_written: false,
    }
}
