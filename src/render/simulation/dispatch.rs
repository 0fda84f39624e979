//! `RenderGraph`: the compute passes of each substep and the stats reduction, and the copies
//! that read results back.

use super::*;

pub(super) fn dispatch(pass: &mut ComputePass, pipeline: &ComputePipeline, items: u32, group: u32) {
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
pub(super) fn in_span(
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
    mut volumes: Query<(&ExtractedFireVolume, &mut GpuFireVolume)>,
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
    for (extracted, mut volume) in &mut volumes {
        let volume = volume.as_mut();
        let Some(bind_group) = volume.simulation_bind_group.clone() else {
            continue;
        };
        let steps = extracted.steps;
        let confined = extracted.params.vorticity_confinement > 0.0;
        let encoder = render_context.command_encoder();
        {
            let mut pass = encoder.begin_compute_pass(&ComputePassDescriptor {
                label: Some("fire_simulation"),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, &bind_group, &[]);
            let stages = Stages {
                passes: &passes,
                volume,
                bind_group: &bind_group,
                diagnostics,
            };
            for _ in 0..steps {
                stages.substep(&mut pass, confined);
            }
            if steps > 0 || volume.steps == 0 {
                stages.stats(&mut pass);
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
        if extracted.readback
            && volume.particles_to_map.is_none()
            && !volume.particles_in_flight.swap(true, Ordering::AcqRel)
        {
            queue_particle_readback(&mut render_context, volume);
        }
    }
}

/// One volume's dispatches, pass for pass as the CPU solver's step runs its functions.
struct Stages<'a> {
    passes: &'a FirePasses<&'a ComputePipeline>,
    volume: &'a GpuFireVolume,
    bind_group: &'a BindGroup,
    diagnostics: Option<&'a DiagnosticsRecorder>,
}

impl Stages<'_> {
    /// One substep: heat sources and cell counts, the prefix sum, the scatter into cell order,
    /// density, vorticity where confinement is on, and forces with integration.
    fn substep(&self, pass: &mut ComputePass, confined: bool) {
        let (passes, volume, n) = (self.passes, self.volume, self.volume.particle_count);
        let cell_entries = volume.grid.cells.element_product() + 1;
        in_span(pass, self.diagnostics, FIRE_GPU_STAGES[0], |pass| {
            dispatch(pass, passes.clear_cells, cell_entries, SCAN_BLOCK);
            dispatch(pass, passes.count_cells, n, PARTICLE_WORKGROUP);
        });
        let levels = &volume.grid.levels;
        in_span(pass, self.diagnostics, FIRE_GPU_STAGES[1], |pass| {
            for (k, level) in levels.iter().enumerate() {
                pass.set_bind_group(0, &volume.scan_bind_groups[k], &[]);
                dispatch(pass, passes.scan_blocks, level.count, SCAN_BLOCK);
            }
            for k in (0..levels.len().saturating_sub(1)).rev() {
                pass.set_bind_group(0, &volume.scan_bind_groups[k], &[]);
                dispatch(pass, passes.add_block_offsets, levels[k].count, SCAN_BLOCK);
            }
            pass.set_bind_group(0, self.bind_group, &[]);
        });
        in_span(pass, self.diagnostics, FIRE_GPU_STAGES[2], |pass| {
            dispatch(pass, passes.scatter_particles, n, PARTICLE_WORKGROUP);
        });
        in_span(pass, self.diagnostics, FIRE_GPU_STAGES[3], |pass| {
            dispatch(pass, passes.compute_density, n, PARTICLE_WORKGROUP);
        });
        if confined {
            in_span(pass, self.diagnostics, FIRE_GPU_STAGES[4], |pass| {
                dispatch(pass, passes.compute_vorticity, n, PARTICLE_WORKGROUP);
            });
        }
        in_span(pass, self.diagnostics, FIRE_GPU_STAGES[5], |pass| {
            dispatch(pass, passes.compute_forces, n, PARTICLE_WORKGROUP);
        });
    }

    /// The stats reduction: the hottest particle, then the flame's sums about it.
    fn stats(&self, pass: &mut ComputePass) {
        let (passes, n) = (self.passes, self.volume.particle_count);
        in_span(pass, self.diagnostics, FIRE_GPU_STAGES[6], |pass| {
            dispatch(pass, passes.reduce_hottest, n, STATS_BLOCK);
            dispatch(pass, passes.finish_hottest, 1, 1);
            dispatch(pass, passes.reduce_flame, n, STATS_BLOCK);
            dispatch(pass, passes.finish_flame, 1, 1);
        });
    }
}

/// Copies a volume's particles, its last substep's sorted copy and its cell starts into a new
/// staging buffer, which [`map_fire_readbacks`] maps once the frame is submitted.
fn queue_particle_readback(render_context: &mut RenderContext, volume: &mut GpuFireVolume) {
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
