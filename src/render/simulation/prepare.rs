//! `PrepareResources`: allocates and refills volumes' buffers to match what was extracted,
//! refusing (and reporting) what the device cannot hold, and writes the inputs that changed.

use super::*;

/// Whether a volume's buffers must be (re)filled: it has none, its particles went bad (the
/// main world counts the refill from the stats report that found them), its value changed or
/// the game uploaded new particles: the rule the CPU backend follows.
pub(super) fn is_stale(volume: Option<&GpuFireVolume>, extracted: &ExtractedFireVolume) -> bool {
    match volume {
        None => true,
        Some(v) if v.corrupted.load(Ordering::Acquire) => true,
        Some(v) => {
            v.volume != extracted.volume
                || match (&v.upload, &extracted.upload) {
                    (_, None) => false,
                    (Some(old), Some(new)) => !Arc::ptr_eq(old, new),
                    (None, Some(_)) => true,
                }
        }
    }
}

/// The grid a volume of `count` particles runs on, or why this device cannot run it: its
/// buffers and dispatches against the device's limits (every frame, as the settings may
/// have changed under a running volume), and an upload about to be applied.
pub(super) fn check_on_device(
    extracted: &ExtractedFireVolume,
    count: u32,
    stale: bool,
    limits: &WgpuLimits,
) -> Result<UniformGrid, VolumeRefusal> {
    let grid = gpu_grid(&extracted.settings, extracted.volume.size);
    let boundary = extracted
        .solids
        .as_ref()
        .map_or(0, |b| b.len().next_power_of_two());
    check_volume_fits(count, boundary, grid.cells(), limits).map_err(VolumeRefusal::Device)?;
    if let (Some(upload), true) = (&extracted.upload, stale) {
        FireParticleUpload::check(upload).map_err(VolumeRefusal::Upload)?;
    }
    Ok(grid)
}

/// Allocates and refills volumes' buffers to match what was extracted, refuses (and reports
/// once) what the device cannot hold, writes the uniforms and heat boxes that changed, and
/// builds bind groups for new buffers (`PrepareResources`). Each volume's state is a
/// component of its render entity, freed with it.
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn prepare_fire_buffers(
    mut commands: Commands,
    mut volumes: Query<(
        Entity,
        &MainEntity,
        &ExtractedFireVolume,
        Option<&mut GpuFireVolume>,
        Option<&VolumeRejection>,
    )>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    counter: Res<GpuMemoryCounter>,
    pipelines: Res<FirePipelines>,
    pipeline_cache: Res<PipelineCache>,
    outbox: Res<GpuFireOutbox>,
) {
    let alloc = Allocator::new(&device, &counter);
    let limits = device.limits();
    for (entity, main, extracted, mut running, rejected) in &mut volumes {
        let main = main.id();
        let stale = is_stale(running.as_deref(), extracted);
        let count = match (running.as_deref(), &extracted.upload) {
            (Some(v), _) if !stale => v.particle_count,
            (_, Some(upload)) => upload.len() as u32,
            _ => extracted.volume.particle_budget,
        };
        let grid = match check_admission(rejected, extracted, count, stale, &limits) {
            Ok(grid) => grid,
            Err(reason) => {
                // As they read, so that an upload's NaN is the same reason as the last one.
                if rejected.is_none_or(|r| r.reason.to_string() != reason.to_string()) {
                    outbox.send_verdict(main, Some(reason.clone()));
                }
                let upload = extracted.upload.clone();
                commands
                    .entity(entity)
                    .remove::<GpuFireVolume>()
                    .insert(VolumeRejection { reason, upload });
                continue;
            }
        };
        if rejected.is_some() {
            outbox.send_verdict(main, None);
            commands.entity(entity).remove::<VolumeRejection>();
        }
        let cells = grid.cells();
        let mut created =
            stale.then(|| create_volume(&alloc, &extracted.settings, extracted, cells, &limits));
        let Some(volume) = created.as_mut().or(running.as_deref_mut()) else {
            continue;
        };
        if volume.grid.cells != cells {
            volume.grid = GpuGrid::new(&alloc, cells);
            volume.inputs_written = false;
            volume.written_solids = None;
            volume.simulation_bind_group = None;
        }
        if !volume.inputs_written || extracted.inputs_changed {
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
        if volume.simulation_bind_group.is_none() {
            create_bind_groups(&device, &pipelines, &pipeline_cache, volume);
        }
        if let Some(created) = created {
            commands.entity(entity).insert(created);
        }
    }
}

/// The grid a volume runs on, or why it is refused: the upload refused last time if it is
/// still the one extracted (checking an upload is a pass over every particle), else
/// [`check_on_device`].
fn check_admission(
    rejected: Option<&VolumeRejection>,
    extracted: &ExtractedFireVolume,
    count: u32,
    stale: bool,
    limits: &WgpuLimits,
) -> Result<UniformGrid, VolumeRefusal> {
    let refused_upload = rejected
        .filter(|r| matches!(r.reason, VolumeRefusal::Upload(_)))
        .filter(|r| match (&r.upload, &extracted.upload) {
            (Some(old), Some(new)) => Arc::ptr_eq(old, new),
            _ => false,
        });
    match refused_upload {
        Some(r) => Err(r.reason.clone()),
        None => check_on_device(extracted, count, stale, limits),
    }
}

/// Builds a volume's simulation bind group from [`SimBinding::ALL`] and one scan bind group per
/// prefix-sum level, for the buffers it holds now.
fn create_bind_groups(
    device: &RenderDevice,
    pipelines: &FirePipelines,
    pipeline_cache: &PipelineCache,
    volume: &mut GpuFireVolume,
) {
    let entries = SimBinding::ALL.map(|binding| BindGroupEntry {
        binding: binding.index(),
        resource: volume.buffer(binding).as_entire_binding(),
    });
    volume.simulation_bind_group = Some(device.create_bind_group(
        "fire_simulation_bind_group",
        &pipeline_cache.get_bind_group_layout(&pipelines.simulation_layout),
        &entries,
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

/// Writes a volume's uniform, heat boxes and wind zones from what was extracted.
pub(super) fn write_inputs(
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
            extracted.sources.len() as u32,
            extracted.wind_zones.len() as u32,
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
    if volume.sources.write(alloc, queue, &extracted.sources) {
        volume.simulation_bind_group = None;
    }
    queue.write_buffer(
        &volume.wind_zones,
        0,
        bytemuck::bytes_of(&GpuWindZones::new(&extracted.wind_zones)),
    );
    volume.inputs_written = true;
}

/// Writes a volume's solids: the colliders' uniform, the boundary particles after the
/// volume's own in the sorted buffer (regrown, to the next power of two, when they outgrow
/// it) and their cells' starts in the volume's `grid` after the volume's own in the
/// cell-start buffer. The solids come sorted into the CPU solver's grid, whose cells are a
/// support wide, so they are sorted into the GPU's finer cells first; that is done only
/// when they change, as this is.
pub(super) fn write_boundary(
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
