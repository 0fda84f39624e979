//! `Cleanup`: maps the readback copies and hands their results to the main world.

use super::*;

/// Maps the readback copies queued this frame, once the frame's commands are submitted; the
/// results reach the main world through the [`GpuFireOutbox`] when the GPU is done
/// (`Cleanup`). Never waits on the GPU.
pub fn map_fire_readbacks(
    mut volumes: Query<(&MainEntity, &mut GpuFireVolume)>,
    outbox: Res<GpuFireOutbox>,
    device: Res<RenderDevice>,
) {
    for (main, mut volume) in &mut volumes {
        let entity = main.id();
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
                        let bad = stats.particle_count < expected;
                        if bad {
                            corrupted.store(true, Ordering::Release);
                        }
                        outbox.send_stats(
                            entity,
                            GpuStatsReport {
                                stats,
                                steps,
                                generation,
                                corrupted: bad,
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
                            generation,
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
