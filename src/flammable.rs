//! [`Flammable`]: a solid ([`FireCollider`]) that catches fire when the air at its surface is
//! hot enough for long enough, burns its fuel load from its surface, and burns out, so that
//! fire spreads: a candle held under a cloth lights it, a campfire's logs light from kindling.
//!
//! A flammable solid is a [`FuelSource`] the plugin keeps on its entity: its box is the
//! collider's, grown by a smoothing length so that it holds the air at the surface, and its
//! release is its [surface](Flammable::surface), a [`Wick`]: the surface's temperature follows
//! the air that touches it over its response time (the "long enough"), it gives off fuel once
//! past its ignition temperature, and the hot surface heats the air that touches it. When its
//! [load](Flammable::fuel_load) is spent the source is disabled and
//! [`FlammableBurntOut`] is sent; [`FuelIgnited`](crate::FuelIgnited) and
//! [`FuelWentOut`](crate::FuelWentOut) are sent for it as for any fuel source.

use crate::collider::{ColliderShape, FireCollider};
use crate::fuel::{FuelRelease, FuelSource, FuelSourceState, SurfaceGas, Wick};
use crate::settings::{ActiveFireSettings, ConfigError, Rule, check};
use bevy::prelude::*;

/// A solid that burns: put it beside a [`FireCollider`] (see the [module docs](self)). Its fuel
/// is the volume's ([`Combustion`](crate::Combustion)); the remaining load is
/// [`FlammableState::remaining`].
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Debug, PartialEq)]
#[require(FlammableState)]
pub struct Flammable {
    /// Fuel it holds, kg.
    pub fuel_load: f32,
    /// How its surface catches and burns: the temperature it ignites at, the rate it gives off
    /// fuel at once burning, how long it takes to heat, how hot it keeps the air that touches
    /// it.
    pub surface: Wick,
}

impl Flammable {
    /// A sheet of paper's surface: it gives off fuel from 250 °C (paper ignites at about
    /// 230–250 °C, the 451 °F of Bradbury's title being 233 °C), at full rate from 500 °C,
    /// heating over a fifth of a second towards the hottest gas that touches it; `rate` kg/s burning, `fuel_load` kg in all.
    pub fn paper(fuel_load: f32, rate: f32) -> Self {
        Self {
            fuel_load,
            surface: Wick {
                rate,
                ignition_temperature: 250.0,
                burning_temperature: 500.0,
                response_time: 0.2,
                heating_rate: 200.0,
                follows: SurfaceGas::Hottest,
            },
        }
    }

    /// Checks the load and the surface, naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check("Flammable", "fuel_load", self.fuel_load, Rule::NonNegative)?;
        FuelSource {
            size: Vec3::ONE,
            release: FuelRelease::Wick(self.surface),
            vapour_temperature: 25.0,
            enabled: true,
        }
        .validate()
        .map_err(|error| ConfigError {
            owner: "Flammable",
            field: match error.field {
                "release.rate" => "surface.rate",
                "release.ignition_temperature" => "surface.ignition_temperature",
                "release.burning_temperature" => "surface.burning_temperature",
                "release.response_time" => "surface.response_time",
                "release.heating_rate" => "surface.heating_rate",
                other => other,
            },
            ..error
        })
    }
}

/// How much of a [`Flammable`]'s load is left, and whether it has burnt out.
#[derive(Component, Reflect, Clone, Copy, Debug, Default, PartialEq)]
#[reflect(Component, Debug, PartialEq)]
pub struct FlammableState {
    remaining: Option<f32>,
    burnt_out: bool,
}

impl FlammableState {
    /// Fuel left, kg (its whole load until it has been kept once).
    pub fn remaining(&self, flammable: &Flammable) -> f32 {
        self.remaining.unwrap_or(flammable.fuel_load)
    }

    /// Whether its load is spent.
    pub fn is_burnt_out(&self) -> bool {
        self.burnt_out
    }
}

/// Sent once when a [`Flammable`]'s fuel load is spent.
#[derive(Message, Clone, Copy, Debug, PartialEq, Eq)]
pub struct FlammableBurntOut {
    /// Its entity.
    pub entity: Entity,
}

/// The full extents of the box that holds the air at the surface of `shape`: its bounds grown
/// by `margin` on every side.
fn surface_box(shape: &ColliderShape, margin: f32) -> Vec3 {
    let bounds = match *shape {
        ColliderShape::Box(size) => size,
        ColliderShape::Sphere(radius) => Vec3::splat(2.0 * radius),
        ColliderShape::Capsule { radius, length } => {
            Vec3::new(2.0 * radius, length + 2.0 * radius, 2.0 * radius)
        }
    };
    bounds + Vec3::splat(2.0 * margin)
}

/// Keeps the [`FuelSource`] of every valid [`Flammable`] with a [`FireCollider`]: added or
/// refitted when either changes (its box the collider's grown by the global settings'
/// smoothing length), its load counted down by what it released, and disabled with a
/// [`FlammableBurntOut`] once the load is spent (`FireSystems::Configure`, after the fuel
/// sources are kept).
#[allow(clippy::type_complexity)]
pub fn update_flammables(
    mut commands: Commands,
    settings: Res<ActiveFireSettings>,
    mut flammables: Query<(
        Entity,
        Ref<Flammable>,
        Ref<FireCollider>,
        &mut FlammableState,
        Option<(&mut FuelSource, &FuelSourceState)>,
    )>,
    mut burnt_out: MessageWriter<FlammableBurntOut>,
) {
    for (entity, flammable, collider, mut state, fuel) in &mut flammables {
        let valid = flammable.validate().is_ok() && collider.validate().is_ok();
        let fitted = FuelSource {
            size: surface_box(&collider.shape, settings.smoothing_length),
            release: FuelRelease::Wick(flammable.surface),
            vapour_temperature: flammable.surface.ignition_temperature,
            enabled: valid && collider.enabled && !state.burnt_out,
        };
        let Some((mut source, source_state)) = fuel else {
            commands.entity(entity).insert(fitted);
            continue;
        };
        if flammable.is_changed() || collider.is_changed() {
            source.set_if_neq(fitted);
        }
        let remaining = (flammable.fuel_load - source_state.released() as f32).max(0.0);
        state.remaining = Some(remaining);
        if remaining == 0.0 && !state.burnt_out {
            state.burnt_out = true;
            source.enabled = false;
            burnt_out.write(FlammableBurntOut { entity });
        }
    }
}

/// Logs, once per change, any [`Flammable`] whose values are invalid; such a solid does not
/// burn until it is fixed.
pub fn warn_invalid_flammables(flammables: Query<(Entity, &Flammable), Changed<Flammable>>) {
    for (entity, flammable) in &flammables {
        if let Err(error) = flammable.validate() {
            warn!("{error} on {entity}; it does not burn");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flammable_names_its_bad_field_and_its_surface_box_covers_its_shape() {
        let paper = Flammable::paper(1e-3, 1e-4);
        assert!(paper.validate().is_ok());
        let bad = Flammable {
            fuel_load: -1.0,
            ..paper
        };
        assert_eq!(bad.validate().unwrap_err().field, "fuel_load");
        let mut surface = paper.surface;
        surface.response_time = f32::NAN;
        let bad = Flammable { surface, ..paper };
        let error = bad.validate().unwrap_err();
        assert_eq!(
            (error.owner, error.field),
            ("Flammable", "surface.response_time")
        );
        assert_eq!(
            surface_box(
                &ColliderShape::Capsule {
                    radius: 0.1,
                    length: 0.5
                },
                0.05
            ),
            Vec3::new(0.3, 0.8, 0.3)
        );
    }
}
