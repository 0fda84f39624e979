//! The CPU backend: runs the reference [`FireSolver`] for every [`FireVolume`] in the main
//! world, for apps without a renderer (`MinimalPlugins`, servers, tests).

use crate::clock::FireClock;
use crate::heat::HeatSource;
use crate::settings::ActiveFireSettings;
use crate::sim::grid::Domain;
use crate::sim::{FireSolver, HeatBox, Particles, lattice_fill, summarize_flame};
use crate::volume::{FireStats, FireVolume};
use crate::wind::Wind;
use bevy::prelude::*;

/// The CPU solver state of one [`FireVolume`], on the volume's entity. Created when the volume
/// is spawned or changed and removed with it.
#[derive(Component, Clone, Debug)]
pub struct CpuSimulation {
    solver: FireSolver,
}

impl CpuSimulation {
    /// The solver, for tools and tests that read particles.
    pub fn solver(&self) -> &FireSolver {
        &self.solver
    }

    /// Mutable access to the solver, for tools and tests that set up a state by hand.
    pub fn solver_mut(&mut self) -> &mut FireSolver {
        &mut self.solver
    }
}

/// Fills every new or changed [`FireVolume`] with particles at rest.
pub fn create_cpu_simulations(
    mut commands: Commands,
    settings: Res<ActiveFireSettings>,
    volumes: Query<(Entity, &FireVolume), Changed<FireVolume>>,
) {
    for (entity, volume) in &volumes {
        if let Err(error) = volume.validate(&settings) {
            warn!("{error} on {entity}; the volume is not simulated");
            commands.entity(entity).remove::<CpuSimulation>();
            continue;
        }
        let domain = Domain::periodic(volume.size);
        let spacing = settings.rest_spacing();
        let (positions, used) = lattice_fill(&domain, spacing, volume.particle_budget as usize);
        if used.max_element() > spacing * 1.05 {
            warn!(
                "FireVolume.particle_budget {} is too small to fill {entity} at rest density \
                 (spacing {spacing}); filled at spacing {used}, below rest density",
                volume.particle_budget
            );
        }
        let particles = Particles::at_rest(positions, settings.ambient_temperature);
        commands.entity(entity).insert(CpuSimulation {
            solver: FireSolver::new(domain, particles),
        });
    }
}

/// Frees the particles of entities that lost their [`FireVolume`].
pub fn remove_cpu_simulations(mut commands: Commands, mut removed: RemovedComponents<FireVolume>) {
    for entity in removed.read() {
        if let Ok(mut entity) = commands.get_entity(entity) {
            entity.try_remove::<CpuSimulation>();
        }
    }
}

/// The enabled, valid heat sources, as boxes in the frame of a volume at `volume`.
pub(crate) fn heat_boxes<'a>(
    sources: impl Iterator<Item = (&'a HeatSource, &'a GlobalTransform)>,
    volume: &GlobalTransform,
    default_temperature: f32,
) -> Vec<HeatBox> {
    sources
        .filter(|(source, _)| source.enabled && source.validate().is_ok())
        .map(|(source, transform)| HeatBox {
            volume_to_box: transform.affine().inverse() * volume.affine(),
            half_extents: source.size * 0.5,
            temperature: source.temperature.unwrap_or(default_temperature),
        })
        .collect()
}

/// Steps every volume's solver [`FireClock::steps_this_frame`] times.
pub fn step_cpu_simulations(
    clock: Res<FireClock>,
    settings: Res<ActiveFireSettings>,
    wind: Res<Wind>,
    sources: Query<(&HeatSource, &GlobalTransform)>,
    mut volumes: Query<(&GlobalTransform, &mut CpuSimulation)>,
) {
    if clock.steps_this_frame() == 0 {
        return;
    }
    let kernel = settings.kernel();
    for (transform, mut simulation) in &mut volumes {
        let to_local = transform.rotation().inverse();
        let params = settings.sph_params(
            to_local * settings.gravity,
            to_local * (settings.external_acceleration + wind.acceleration()),
        );
        let heat = heat_boxes(sources.iter(), transform, settings.heat_source_temperature);
        for _ in 0..clock.steps_this_frame() {
            simulation.solver.step(&params, &kernel, &heat);
        }
    }
}

/// Writes each volume's [`FireStats`] from its particles.
pub fn update_fire_stats(
    settings: Res<ActiveFireSettings>,
    mut volumes: Query<(&GlobalTransform, &CpuSimulation, &mut FireStats)>,
) {
    for (transform, simulation, mut stats) in &mut volumes {
        let particles = simulation.solver.particles();
        let summary = summarize_flame(
            particles,
            simulation.solver.domain(),
            settings.flame_threshold,
        );
        *stats = FireStats::from_summary(&summary, particles.len() as u32, transform);
    }
}
