//! The CPU backend: runs the reference [`FireSolver`] for every [`FireVolume`] in the main
//! world, for apps without a renderer (`MinimalPlugins`, servers, tests).

use crate::clock::FireClock;
use crate::collider::VolumeSolids;
use crate::heat::HeatSource;
use crate::settings::{ActiveFireSettings, FireSettings, VolumeSettings};
use crate::sim::boundary::SolidBoundary;
use crate::sim::grid::Domain;
use crate::sim::{FireSolver, HeatBox, Particles, SphParams, lattice_fill, summarize_flame};
use crate::volume::{
    FireStats, FireVolume, VolumeBoundary, check_volume_transform, simulation_frame,
};
use crate::wind::{Wind, WindZone, draught_zones};
use bevy::math::Affine3A;
use bevy::platform::collections::HashMap;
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

/// Fills every new or changed [`FireVolume`] with particles at rest, refills one whose
/// transform's scale changed its size in world units, and re-checks every volume when the
/// settings change: one they make invalid is refused (and freed) with an error, once per
/// reason, while the others keep running.
#[allow(clippy::type_complexity)]
pub fn create_cpu_simulations(
    mut commands: Commands,
    global: Res<ActiveFireSettings>,
    volumes: Query<(
        Entity,
        Ref<FireVolume>,
        &GlobalTransform,
        Option<&CpuSimulation>,
        &VolumeSolids,
        VolumeSettings,
    )>,
    mut refused: Local<HashMap<Entity, String>>,
) {
    refused.retain(|entity, _| volumes.contains(*entity));
    for (entity, volume, transform, simulation, solids, own) in &volumes {
        let settings_changed = global.is_changed() || own.changed();
        let Some(settings) = own.get(&global) else {
            // Its own settings have never been valid (and were reported as such).
            if simulation.is_some() {
                commands.entity(entity).remove::<CpuSimulation>();
            }
            continue;
        };
        let volume_in_world = volume.in_world(transform);
        // Bitwise, so that a NaN size counts as unchanged once reported.
        let resized = simulation.is_none_or(|s| {
            s.solver.domain().size.to_array().map(f32::to_bits)
                != volume_in_world.size.to_array().map(f32::to_bits)
        });
        if !volume.is_changed() && !resized && !settings_changed {
            continue;
        }
        let checked =
            check_volume_transform(transform).and_then(|()| volume_in_world.validate(settings));
        if let Err(error) = checked {
            let reason = error.to_string();
            if refused.get(&entity) != Some(&reason) {
                warn!("{reason} on {entity}; the volume is not simulated");
                refused.insert(entity, reason);
            }
            if simulation.is_some() {
                commands.entity(entity).remove::<CpuSimulation>();
            }
            continue;
        }
        refused.remove(&entity);
        if simulation.is_some() && !volume.is_changed() && !resized {
            continue;
        }
        commands.entity(entity).insert(CpuSimulation {
            solver: fill_volume(entity, &volume_in_world, settings, solids),
        });
    }
}

/// A solver over `volume` (its size in world units) filled with particles at rest, none
/// inside its solids.
fn fill_volume(
    entity: Entity,
    volume: &FireVolume,
    settings: &FireSettings,
    solids: &VolumeSolids,
) -> FireSolver {
    let domain = volume.boundary.domain(volume.size);
    let spacing = settings.rest_spacing();
    let (positions, used) = fill_around_solids(
        &domain,
        spacing,
        volume.particle_budget,
        solids.boundary().map(|b| &**b),
    );
    if used.max_element() > spacing * 1.05 {
        warn!(
            "FireVolume.particle_budget {} is too small to fill {entity} at rest density \
             (spacing {spacing}); filled at spacing {used}, below rest density",
            volume.particle_budget
        );
    }
    let mut solver = FireSolver::new(
        domain,
        Particles::at_rest(positions, settings.ambient_temperature),
    );
    solver.set_boundary(solids.boundary().cloned());
    solver
}

/// [`lattice_fill`] of `domain`, less the positions inside `solids`: what both backends start
/// a volume from.
pub(crate) fn fill_around_solids(
    domain: &Domain,
    spacing: f32,
    budget: u32,
    solids: Option<&SolidBoundary>,
) -> (Vec<Vec3>, Vec3) {
    let (mut positions, used) = lattice_fill(domain, spacing, budget as usize);
    if let Some(boundary) = solids {
        positions.retain(|&p| !boundary.covers(p));
    }
    (positions, used)
}

/// Frees the particles of entities that lost their [`FireVolume`].
pub fn remove_cpu_simulations(mut commands: Commands, mut removed: RemovedComponents<FireVolume>) {
    for entity in removed.read() {
        if let Ok(mut entity) = commands.get_entity(entity) {
            entity.try_remove::<CpuSimulation>();
        }
    }
}

/// The enabled, valid heat sources, as boxes in a volume's [`simulation_frame`]
/// `world_from_sim`.
pub(crate) fn heat_boxes<'a>(
    sources: impl Iterator<Item = (&'a HeatSource, &'a GlobalTransform)>,
    world_from_sim: &Affine3A,
    default_temperature: f32,
) -> Vec<HeatBox> {
    sources
        .filter(|(source, transform)| {
            source.enabled
                && source.validate().is_ok()
                && transform.affine().is_finite()
                && transform.affine().matrix3.determinant().is_normal()
        })
        .map(|(source, transform)| HeatBox {
            volume_to_box: transform.affine().inverse() * *world_from_sim,
            half_extents: source.size * 0.5,
            temperature: source.temperature.unwrap_or(default_temperature),
        })
        .collect()
}

/// Steps every volume's solver [`FireClock::steps_this_frame`] times, with the settings it
/// runs with.
#[allow(clippy::type_complexity)]
pub fn step_cpu_simulations(
    global: Res<ActiveFireSettings>,
    wind: Res<Wind>,
    sources: Query<(&HeatSource, &GlobalTransform)>,
    zones: Query<(&WindZone, &GlobalTransform)>,
    mut volumes: Query<(
        Entity,
        &GlobalTransform,
        &FireClock,
        VolumeSettings,
        Ref<VolumeSolids>,
        &mut CpuSimulation,
    )>,
) {
    for (entity, transform, clock, own, solids, mut simulation) in &mut volumes {
        let Some(settings) = own.get(&global) else {
            continue;
        };
        if solids.is_changed() && !simulation.is_added() {
            simulation.solver.set_boundary(solids.boundary().cloned());
        }
        if clock.steps_this_frame() == 0 {
            continue;
        }
        let kernel = settings.kernel();
        let world_from_sim = simulation_frame(transform);
        let params = SphParams {
            time_step: clock.step_length(),
            ..settings.sph_params_in(&world_from_sim, wind.acceleration())
        };
        let heat = heat_boxes(
            sources.iter(),
            &world_from_sim,
            settings.heat_source_temperature,
        );
        let draughts = draught_zones(zones.iter(), &world_from_sim);
        for _ in 0..clock.steps_this_frame() {
            simulation.solver.step(&params, &kernel, &heat, &draughts);
        }
        // Every input is checked, so only a bug (or a cosmic ray) gets here: start the volume
        // afresh rather than let the NaN spread.
        if !simulation.solver.particles().is_finite() {
            error!("a particle of {entity} became non-finite; the volume is refilled at rest");
            let domain = *simulation.solver.domain();
            let volume = FireVolume::new(domain.size, simulation.solver.particles().len() as u32)
                .with_boundary(VolumeBoundary::OpenAlong(domain.open));
            simulation.solver = fill_volume(entity, &volume, settings, &solids);
        }
    }
}

/// Writes each volume's [`FireStats`] from its particles.
#[allow(clippy::type_complexity)]
pub fn update_fire_stats(
    global: Res<ActiveFireSettings>,
    mut volumes: Query<(
        &GlobalTransform,
        &CpuSimulation,
        VolumeSettings,
        &mut FireStats,
    )>,
) {
    for (transform, simulation, own, mut stats) in &mut volumes {
        let Some(settings) = own.get(&global) else {
            continue;
        };
        let particles = simulation.solver.particles();
        let summary = summarize_flame(
            particles,
            simulation.solver.domain(),
            settings.flame_threshold,
        );
        *stats = FireStats::from_summary(
            &summary,
            particles.len() as u32,
            &simulation_frame(transform),
        );
    }
}
