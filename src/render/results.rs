//! What crosses between the worlds besides the inputs: the stats, particle readbacks and
//! refusals the render world sends back through [`GpuFireOutbox`] (taken each frame by
//! [`receive_gpu_results`]), the particles a game uploads, and the GPU memory count.

use super::*;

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
    /// Which of the volume's buffers the stats came from: each fill or refill has a newer
    /// generation, and results from older ones describe particles that no longer exist.
    pub generation: u64,
}

/// Put on a [`FireVolume`](crate::FireVolume) entity to read its whole particle buffer back
/// from the GPU, for tools and tests: while it is present, each frame whose previous readback
/// has arrived queues another, and each arrival triggers [`FireParticlesReadback`] on the
/// entity. This copies every particle across the bus; leave it off in a game. On the CPU
/// backend each frame that steps the volume triggers one.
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
    /// Which filling of the volume's particles it was taken from: every fill and refill gets
    /// a larger one, so a copy still in flight from particles since replaced is dropped
    /// rather than delivered as current.
    pub generation: u64,
    /// The particles after the last substep, in the cell order of its sort (on the CPU
    /// backend, the solver's order).
    pub particles: Vec<GpuParticle>,
    /// The last substep's sorted copy, as its density pass left it: index `k` here is the
    /// state before the substep of `particles[k]`, with the density and pressure it used. Its
    /// `acceleration` is scratch: the vorticity where confinement is on, the previous step's
    /// acceleration otherwise. Empty on the CPU backend.
    pub sorted: Vec<GpuParticle>,
    /// The last substep's grid: the particles of cell `c` are
    /// `sorted[cell_start[c]..cell_start[c + 1]]`, and the last entry is the particle count.
    /// Empty on the CPU backend.
    pub cell_start: Vec<u32>,
}

/// Replaces a volume's particles, on either backend: when this is added or given a new
/// `particles`, the volume is refilled from it (wrapped into the box) instead of a lattice at
/// rest, and so is every later refill while it stays. For tools, tests, and backends that
/// simulate elsewhere. An upload with an impossible particle is not applied: the volume is
/// refused ([`VolumeRefusal::Upload`](crate::status::VolumeRefusal::Upload)) until it changes.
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
    /// zero, fuel, oxygen and smoke fractions from 0 to 1. An upload that fails is not
    /// applied, so no NaN reaches the buffers.
    pub fn validate(&self) -> Result<(), UploadError> {
        Self::check(&self.particles)
    }

    pub(crate) fn check(particles: &[GpuParticle]) -> Result<(), UploadError> {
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
            .and_then(|()| {
                check_vec(
                    OWNER,
                    [
                        "composition.fuel",
                        "composition.oxygen",
                        "composition.smoke",
                    ],
                    Vec3::from_array(p.composition),
                    Rule::Range(0.0, 1.0),
                )
            })
            .map_err(|error| UploadError { particle: i, error })?;
        }
        Ok(())
    }
}

/// Counts the fire's live GPU buffers and bytes; shared by the render world, which allocates,
/// and the main world, which reports [`FireGpuMemory`].
#[derive(Resource, Clone, Default)]
pub struct GpuMemoryCounter(Arc<(AtomicU32, AtomicU64)>);

impl GpuMemoryCounter {
    pub(crate) fn add(&self, bytes: u64) {
        self.0.0.fetch_add(1, Ordering::Relaxed);
        self.0.1.fetch_add(bytes, Ordering::Relaxed);
    }

    pub(crate) fn remove(&self, bytes: u64) {
        self.0.0.fetch_sub(1, Ordering::Relaxed);
        self.0.1.fetch_sub(bytes, Ordering::Relaxed);
    }

    pub(crate) fn read(&self) -> FireGpuMemory {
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
    /// Whether it counted fewer finite particles than the volume holds: the render world
    /// refills the volume, and the main world counts the refill.
    pub corrupted: bool,
}

#[derive(Default)]
pub(super) struct Outbox {
    stats: Vec<(Entity, GpuStatsReport)>,
    particles: Vec<FireParticlesReadback>,
    /// Volumes the render world refused, or took again (`None`), since the last frame.
    verdicts: Vec<(Entity, Option<VolumeRefusal>)>,
}

/// Where readback callbacks (which run on whatever thread polls the device) leave results
/// for the main world.
#[derive(Resource, Clone, Default)]
pub struct GpuFireOutbox(Arc<Mutex<Outbox>>);

impl GpuFireOutbox {
    pub(crate) fn send_stats(&self, entity: Entity, report: GpuStatsReport) {
        if let Ok(mut outbox) = self.0.lock() {
            outbox.stats.push((entity, report));
        }
    }

    pub(crate) fn send_particles(&self, readback: FireParticlesReadback) {
        if let Ok(mut outbox) = self.0.lock() {
            outbox.particles.push(readback);
        }
    }

    pub(crate) fn send_verdict(&self, entity: Entity, refusal: Option<VolumeRefusal>) {
        if let Ok(mut outbox) = self.0.lock() {
            outbox.verdicts.push((entity, refusal));
        }
    }

    fn take(&self) -> Outbox {
        self.0
            .lock()
            .map(|mut outbox| std::mem::take(&mut *outbox))
            .unwrap_or_default()
    }
}

/// Takes what the GPU has sent back since the last frame: stats into each volume's
/// [`FireStats`] and [`GpuFireStatus`], refusals and refills into its
/// [`FireVolumeStatus`], particle readbacks as [`FireParticlesReadback`] events (those from
/// particles since replaced dropped), and the memory count into [`FireGpuMemory`].
#[allow(clippy::type_complexity)]
pub fn receive_gpu_results(
    mut commands: Commands,
    outbox: Res<GpuFireOutbox>,
    counter: Res<GpuMemoryCounter>,
    mut memory: ResMut<FireGpuMemory>,
    mut volumes: Query<(
        &GlobalTransform,
        &mut FireStats,
        Option<&mut GpuFireStatus>,
        Option<&mut FireVolumeStatus>,
    )>,
) {
    let Outbox {
        mut stats,
        particles,
        verdicts,
    } = outbox.take();
    for (entity, refusal) in verdicts {
        if let Ok((.., Some(mut status))) = volumes.get_mut(entity) {
            set_backend_refusal(&mut status, entity, refusal);
        }
    }
    // Oldest first, so that of several reports in one frame the newest is the one kept, even
    // for a volume whose `GpuFireStatus` is only being inserted.
    stats.sort_by_key(|(entity, report)| (*entity, report.generation, report.steps));
    for (entity, report) in &stats {
        let Ok((transform, mut fire_stats, status, volume_status)) = volumes.get_mut(*entity)
        else {
            continue;
        };
        // Stats of buffers since refilled describe particles that no longer exist.
        if status
            .as_ref()
            .is_some_and(|s| report.generation < s.generation)
        {
            continue;
        }
        if let (true, Some(mut volume_status)) = (report.corrupted, volume_status) {
            volume_status.record_refill(*entity, Some(report.generation));
        }
        let summary = report.stats.summary();
        *fire_stats = FireStats::from_summary(
            &summary,
            report.stats.particle_count,
            &simulation_frame(transform),
        );
        let new_status = GpuFireStatus {
            steps: report.steps,
            mean_neighbors: report.stats.mean_neighbors(),
            generation: report.generation,
        };
        match status {
            Some(mut status) => *status = new_status,
            None => {
                commands.entity(*entity).try_insert(new_status);
            }
        }
    }
    for readback in particles {
        let Ok((_, _, status, _)) = volumes.get(readback.entity) else {
            continue;
        };
        // The newest buffers known: those of the last stats, this frame's included.
        let newest = stats
            .iter()
            .filter(|(entity, _)| *entity == readback.entity)
            .map(|(_, report)| report.generation)
            .chain(status.map(|s| s.generation))
            .max();
        if newest.is_none_or(|generation| readback.generation >= generation) {
            commands.trigger(readback);
        }
    }
    memory.set_if_neq(counter.read());
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A world with what `receive_gpu_results` reads, and the outbox to send it results.
    fn outbox_world() -> (World, GpuFireOutbox) {
        let mut world = World::new();
        let outbox = GpuFireOutbox::default();
        world.insert_resource(outbox.clone());
        world.insert_resource(GpuMemoryCounter::default());
        world.init_resource::<FireGpuMemory>();
        (world, outbox)
    }

    #[test]
    fn stats_still_in_flight_from_freed_buffers_are_dropped() {
        use bevy::ecs::system::RunSystemOnce;
        let (mut world, outbox) = outbox_world();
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
            corrupted: false,
        };
        // The refilled volume's first report, then a late one from the buffers it replaced.
        outbox.send_stats(volume, report(100, 3, 2));
        outbox.send_stats(volume, report(900, 500, 1));
        world.run_system_once(receive_gpu_results).unwrap();
        assert_eq!(world.get::<FireStats>(volume).unwrap().particles, 100);
        assert_eq!(world.get::<GpuFireStatus>(volume).unwrap().steps, 3);
    }

    #[test]
    fn a_corrupted_report_counts_one_refill_per_buffers_and_stale_readbacks_are_dropped() {
        use bevy::ecs::system::RunSystemOnce;
        let (mut world, outbox) = outbox_world();
        let volume = world
            .spawn((
                GlobalTransform::IDENTITY,
                FireStats::default(),
                FireVolumeStatus::default(),
            ))
            .id();
        let delivered = Arc::new(Mutex::new(Vec::new()));
        let sink = delivered.clone();
        world.add_observer(move |readback: On<FireParticlesReadback>| {
            sink.lock().unwrap().push(readback.generation);
        });
        let report = |generation: u64, corrupted: bool| GpuStatsReport {
            stats: GpuFlameStats::default(),
            steps: 1,
            generation,
            corrupted,
        };
        let readback = |generation: u64| FireParticlesReadback {
            entity: volume,
            steps: 1,
            generation,
            particles: Vec::new(),
            sorted: Vec::new(),
            cell_start: Vec::new(),
        };
        // Two reports from the same bad buffers (the second was in flight when the first
        // arrived) are one refill; the refilled buffers' bad report is another.
        outbox.send_stats(volume, report(4, true));
        outbox.send_stats(volume, report(4, true));
        world.run_system_once(receive_gpu_results).unwrap();
        assert_eq!(world.get::<FireVolumeStatus>(volume).unwrap().refills(), 1);
        outbox.send_stats(volume, report(5, true));
        // A copy of the particles from before the refill, then one of the new buffers.
        outbox.send_particles(readback(4));
        outbox.send_particles(readback(5));
        world.run_system_once(receive_gpu_results).unwrap();
        world.flush();
        assert_eq!(world.get::<FireVolumeStatus>(volume).unwrap().refills(), 2);
        assert_eq!(*delivered.lock().unwrap(), vec![5]);
        // A verdict from the render world reaches the status, once.
        let limit = crate::status::DeviceLimit {
            what: "bytes",
            limit_name: "max_storage_buffer_binding_size",
            needed: 2,
            limit: 1,
        };
        outbox.send_verdict(volume, Some(VolumeRefusal::Device(limit)));
        world.run_system_once(receive_gpu_results).unwrap();
        let status = world.get::<FireVolumeStatus>(volume).unwrap();
        assert_eq!(status.refusal(), Some(VolumeRefusal::Device(limit)));
        outbox.send_verdict(volume, None);
        world.run_system_once(receive_gpu_results).unwrap();
        assert!(world.get::<FireVolumeStatus>(volume).unwrap().is_running());
    }

    #[test]
    fn an_upload_with_a_nan_or_frozen_particle_is_refused_with_its_field_and_index() {
        let good = GpuParticle::at_rest(Vec3::ONE, 25.0);
        assert_eq!(FireParticleUpload::new(vec![good; 3]).validate(), Ok(()));
        let mut nan = good;
        nan.velocity[1] = f32::NAN;
        let error = FireParticleUpload::new(vec![good, nan])
            .validate()
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("FireParticleUpload.velocity.y") && error.contains("particle 1"),
            "{error}"
        );
        let frozen = GpuParticle::at_rest(Vec3::ZERO, -300.0);
        let error = FireParticleUpload::new(vec![frozen])
            .validate()
            .unwrap_err()
            .to_string();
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
