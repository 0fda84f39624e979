//! [`HeatSource`]: a box that keeps the air inside it hot, like a candle wick (paper §3.3).

use crate::settings::{ConfigError, Rule, check};
use crate::sim::SourceBox;
use bevy::math::Affine3A;
use bevy::prelude::*;

/// A box heat source. Every step, particles of any [`FireVolume`](crate::FireVolume) that are
/// inside the box take its temperature (paper §3.3).
///
/// The box is centred on the entity and follows its [`GlobalTransform`], so a source can be
/// parented to a candle or a torch and moved, rotated or scaled with it. Several sources may
/// heat one volume.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Debug, PartialEq)]
#[require(Transform)]
pub struct HeatSource {
    /// Full extents of the box in the entity's local space.
    pub size: Vec3,
    /// Whether the source heats at all (a candle that is blown out keeps its source, disabled).
    pub enabled: bool,
    /// Temperature it sets, °C; `None` uses [`FireSettings::heat_source_temperature`](crate::FireSettings::heat_source_temperature).
    pub temperature: Option<f32>,
}

impl HeatSource {
    /// An enabled source of the given full extents at the settings' temperature.
    pub fn new(size: Vec3) -> Self {
        Self {
            size,
            enabled: true,
            temperature: None,
        }
    }

    /// Overrides the temperature it sets, °C.
    pub fn with_temperature(mut self, temperature: f32) -> Self {
        self.temperature = Some(temperature);
        self
    }

    /// Checks that the size is finite and positive and any temperature is above absolute zero.
    pub fn validate(&self) -> Result<(), ConfigError> {
        const OWNER: &str = "HeatSource";
        for (field, v) in ["size.x", "size.y", "size.z"]
            .into_iter()
            .zip(self.size.to_array())
        {
            check(OWNER, field, v, Rule::Positive)?;
        }
        if let Some(t) = self.temperature {
            check(OWNER, "temperature", t, Rule::AboveAbsoluteZero)?;
        }
        Ok(())
    }
}

/// Logs, once per change, any [`HeatSource`] whose values are invalid; such a source heats
/// nothing until it is fixed.
pub fn warn_invalid_heat_sources(sources: Query<(Entity, &HeatSource), Changed<HeatSource>>) {
    for (entity, source) in &sources {
        if let Err(error) = source.validate() {
            warn!("{error} on {entity}; the source heats nothing");
        }
    }
}

/// The enabled, valid heat sources, as boxes in a volume's
/// [`simulation_frame`](crate::volume::simulation_frame) `world_from_sim`: what both backends
/// heat the volume with.
pub(crate) fn heat_source_boxes<'a>(
    sources: impl Iterator<Item = (&'a HeatSource, &'a GlobalTransform)>,
    world_from_sim: &Affine3A,
    default_temperature: f32,
) -> Vec<SourceBox> {
    sources
        .filter(|(source, transform)| {
            source.enabled
                && source.validate().is_ok()
                && transform.affine().is_finite()
                && transform.affine().matrix3.determinant().is_normal()
        })
        .map(|(source, transform)| {
            SourceBox::holding(
                transform.affine().inverse() * *world_from_sim,
                source.size * 0.5,
                source.temperature.unwrap_or(default_temperature),
            )
        })
        .collect()
}
