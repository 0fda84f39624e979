//! [`FireVolumeInputs`]: everything one step of a volume reads from the world (the settings it
//! runs with, the step constants in its frame, its heat boxes, wind zones and solids),
//! computed once a frame in [`FireSystems::Configure`](crate::FireSystems::Configure) by
//! [`update_volume_inputs`] for both backends: the CPU step reads the component, the GPU
//! extract copies it when it changed. A new input (a fuel source, an inflow face) is added here
//! once and reaches both.

use crate::collider::VolumeSolids;
use crate::fuel::{FuelSource, FuelSourceState, fuel_source_boxes};
use crate::heat::{HeatSource, heat_source_boxes};
use crate::motion::FireMotion;
use crate::settings::{ActiveFireSettings, FireSettings, VolumeSettings};
use crate::sim::boundary::SolidBoundary;
use crate::sim::{SourceBox, SphParams, VolumeWindZone};
use crate::status::FireVolumeStatus;
use crate::volume::{FireVolume, simulation_frame};
use crate::wind::{SurroundingAir, Wind, WindZone, volume_wind_zones};
use bevy::math::Affine3A;
use bevy::prelude::*;
use std::sync::Arc;

/// What a [`FireVolume`]'s steps read from the world, in its frame: added with every volume,
/// rewritten by [`update_volume_inputs`] only when something in it changed (so a change tick
/// on it means the inputs are new), and read by both backends. A volume refused in its
/// [`FireVolumeStatus`] keeps its last inputs.
#[derive(Component, Clone, Debug)]
pub struct FireVolumeInputs {
    /// The settings the volume runs with: its own [`VolumeFireSettings`](crate::VolumeFireSettings)
    /// or the global ones, as last validated.
    pub settings: FireSettings,
    /// The volume as simulated: its size in world units ([`FireVolume::in_world`]).
    pub volume: FireVolume,
    /// Its [`simulation_frame`], to world space.
    pub world_from_sim: Affine3A,
    /// The step constants in its frame, gravity and wind turned into it, for a step of the
    /// settings' [`solver_step`](FireSettings::solver_step) (each backend takes the frame's own
    /// step length, [`FireClock::step_length`](crate::FireClock::step_length)).
    pub params: SphParams,
    /// The valid fuel sources, then the enabled, valid heat sources, as boxes in its frame
    /// (a heat source's temperature wins where they overlap).
    pub sources: Vec<SourceBox>,
    /// The entities of the fuel sources at the start of `sources`, in order: whose gas its
    /// [`FireStats::source_gas`](crate::FireStats::source_gas) is.
    pub fuel_sources: Vec<Entity>,
    /// The wind zones that reach it, nearest first, at most
    /// [`MAX_WIND_ZONES`](crate::MAX_WIND_ZONES).
    pub wind_zones: Vec<VolumeWindZone>,
    /// Its colliders, sampled into boundary particles ([`VolumeSolids`]).
    pub solids: Option<Arc<SolidBoundary>>,
}

impl PartialEq for FireVolumeInputs {
    fn eq(&self, other: &Self) -> bool {
        let same_solids = match (&self.solids, &other.solids) {
            (None, None) => true,
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            _ => false,
        };
        same_solids
            && self.settings == other.settings
            && self.volume == other.volume
            && self.world_from_sim == other.world_from_sim
            && self.params == other.params
            && self.sources == other.sources
            && self.fuel_sources == other.fuel_sources
            && self.wind_zones == other.wind_zones
    }
}

impl Default for FireVolumeInputs {
    fn default() -> Self {
        let settings = FireSettings::default();
        Self {
            params: settings.sph_params(Vec3::ZERO, Vec3::ZERO),
            settings,
            volume: FireVolume::new(Vec3::ZERO, 0),
            world_from_sim: Affine3A::IDENTITY,
            sources: Vec::new(),
            fuel_sources: Vec::new(),
            wind_zones: Vec::new(),
            solids: None,
        }
    }
}

impl FireVolumeInputs {
    /// The step constants for a step of `time_step` seconds.
    pub fn params_for_step(&self, time_step: f32) -> SphParams {
        SphParams {
            time_step,
            ..self.params
        }
    }
}

/// Computes every running volume's [`FireVolumeInputs`] from the settings, the wind as the
/// volume's motion sees it, the heat sources, the wind zones and its solids, and writes those that changed
/// (`FireSystems::Configure`, after the settings are applied and the solids sampled).
#[allow(clippy::type_complexity)]
pub fn update_volume_inputs(
    global: Res<ActiveFireSettings>,
    wind: Res<Wind>,
    sources: Query<(&HeatSource, &GlobalTransform)>,
    fuel: Query<(Entity, &FuelSource, &FuelSourceState, &GlobalTransform)>,
    zones: Query<(&WindZone, &GlobalTransform)>,
    mut volumes: Query<(
        Entity,
        &FireVolume,
        &GlobalTransform,
        &FireMotion,
        VolumeSettings,
        &VolumeSolids,
        &FireVolumeStatus,
        &mut FireVolumeInputs,
    )>,
) {
    for (entity, volume, transform, motion, own, solids, status, mut inputs) in &mut volumes {
        let Some(settings) = own.get(&global) else {
            continue;
        };
        if status.config_refusal().is_some() {
            continue;
        }
        let world_from_sim = simulation_frame(transform);
        let volume = volume.in_world(transform);
        let (mut boxes, fuel_sources) =
            fuel_source_boxes(fuel.iter(), &world_from_sim, 0.5 * volume.size, settings);
        boxes.extend(heat_source_boxes(
            sources.iter(),
            &world_from_sim,
            settings.heat_source_temperature,
        ));
        let new = FireVolumeInputs {
            params: settings
                .sph_params_in(&world_from_sim, &SurroundingAir::seen_from(&wind, motion)),
            sources: boxes,
            fuel_sources,
            wind_zones: volume_wind_zones(zones.iter(), &world_from_sim, 0.5 * volume.size, entity),
            solids: solids.boundary().cloned(),
            settings: settings.clone(),
            volume,
            world_from_sim,
        };
        inputs.set_if_neq(new);
    }
}
