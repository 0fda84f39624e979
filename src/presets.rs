//! [`FirePreset`]: a candle, a torch and a campfire, each a [`FireDescription`] of a real
//! fire in SI units, and the settings, volume and heat source derived from it.

use crate::description::{CANDLE_ABSORPTION, FireDescription};
use crate::fuel::{FuelRelease, FuelSource, Wick};
use crate::settings::FireSettings;
use crate::volume::FireVolume;
use bevy::prelude::*;

/// A wood fire's effective absorption coefficient, 1/m: about 0.8/m for the flames of wood
/// cribs (Tien, Lee and Stretton, "Radiation heat transfer", *SFPE Handbook of Fire
/// Protection Engineering*, their table of flame absorption coefficients), a third of a
/// candle's ([`CANDLE_ABSORPTION`]): wood burns with less soot than wax.
pub const WOOD_FIRE_ABSORPTION: f32 = 0.8;

/// Fires of everyday sizes for a volume's [`VolumeFireSettings`](crate::VolumeFireSettings)
/// (several can burn in one scene). Each is a [`FireDescription`]
/// ([`description`](Self::description)): a hot zone of a real fire's size at the paper's
/// 2,000 °C in 25 °C air under 9.81 m/s² of gravity, three particles across it, its gases
/// expected to rise in proportion to `√D` from the candle's 0.3 m/s (as the plume's Froude
/// velocity `√(g D)` over a source `D` wide does; the candle's is 0.87 of its `√(g D)`), sound
/// at ten times that, its heat leaving by radiation at its fuel's absorption coefficient and by
/// mixing. The air's effective (eddy) viscosity and diffusivity scale as `D^{3/2}` from the
/// candle's, the scaling under which flames of different sizes are similar in gravity
/// (viscosity ∝ length × velocity).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Reflect)]
pub enum FirePreset {
    /// A candle: a 12 mm hot zone around the wick, its gases rising at 0.3 m/s, a sooty wax
    /// flame's radiation ([`FireDescription::default`]).
    Candle,
    /// A torch: a 6 cm head of burning rag, its gases rising at 0.67 m/s, radiating like the
    /// candle (paraffin and kerosene soot alike). On its own fuel
    /// ([`fuel_source`](Self::fuel_source)) it burns as a candle five times the size.
    Torch,
    /// A campfire: a 36 cm bed of embers 15 cm deep, its gases rising at 1.64 m/s, radiating
    /// as a wood fire ([`WOOD_FIRE_ABSORPTION`]).
    Campfire,
}

impl FirePreset {
    /// All three, smallest first.
    pub const ALL: [FirePreset; 3] = [FirePreset::Candle, FirePreset::Torch, FirePreset::Campfire];

    /// A vorticity confinement strength, 1/s, that makes a campfire-sized fire of the paper's
    /// parameters (bench 2 at 0.3 of its size) split into tongues. None of the presets has it
    /// on: at three particles across its bed, the campfire's flame is too few particles for
    /// confinement to shape.
    pub const CAMPFIRE_CONFINEMENT: f32 = 30.0;

    /// The fire, as the type's docs describe it.
    pub fn description(self) -> FireDescription {
        let candle = FireDescription::default();
        // Froude similarity from the candle: velocities as √D, viscosity and diffusivity as
        // D^{3/2}.
        let similar = |width: f32, depth: f32, radiative_absorption: f32| {
            let scale = width / candle.heat_source_size.x;
            let root = scale.sqrt();
            FireDescription {
                heat_source_size: Vec3::new(width, depth, width),
                flow_speed: candle.flow_speed * root,
                viscosity: candle.viscosity * scale * root,
                thermal_diffusivity: candle.thermal_diffusivity * scale * root,
                radiative_absorption,
                ..candle.clone()
            }
        };
        match self {
            FirePreset::Candle => candle,
            FirePreset::Torch => similar(0.06, 0.06, CANDLE_ABSORPTION),
            FirePreset::Campfire => similar(0.36, 0.15, WOOD_FIRE_ABSORPTION),
        }
    }

    /// Its settings ([`FireDescription::settings`]).
    pub fn settings(self) -> FireSettings {
        self.description()
            .settings()
            .expect("every preset's description is valid (tested)")
    }

    /// Its volume, open on every face ([`FireDescription::volume`]). Spawn it with
    /// [`VolumeFireSettings`](crate::VolumeFireSettings)`(self.settings())`.
    pub fn volume(self) -> FireVolume {
        self.description().volume()
    }

    /// Its volume's full extents, m.
    pub fn volume_size(self) -> Vec3 {
        self.description().volume_size()
    }

    /// The fire burning on its own fuel, to spawn at its [heat source](Self::heat_source)'s
    /// centre in place of the [`HeatSource`](crate::HeatSource): the candle's wick
    /// ([`Wick::CANDLE`] releasing into [`Wick::CANDLE_BOX`]) for the candle, and for the torch
    /// the same wick [Froude-scaled](Wick::froude_scaled) to its 6 cm head, a rag soaked in wax
    /// (as tallow and pitch torches were) burning 0.11 g/s, 4.6 kW. The torch's rate is
    /// not a measured torch's: it is the rate at which a head five times a candle's burns as a
    /// candle does, with the same share of fuel in the air its plume draws. The head's kerosene
    /// pool rate (26.6 mg/s, 1.1 kW, Babrauskas's `ṁ''∞ (1 − e^{−kβ D})` for a 6 cm pool)
    /// mixed into the preset's 2 cm particles as 0.9 % of their air, too lean to burn past the
    /// flame threshold. `None` for the campfire: its wood burns from its logs' surfaces
    /// ([`Flammable`](crate::Flammable)), not from a wick, and the candle's wick scaled to its
    /// 36 cm bed would burn 400 kW, a bonfire's heat.
    pub fn fuel_source(self) -> Option<FuelSource> {
        let scale = self.scale();
        (self != FirePreset::Campfire).then(|| FuelSource {
            size: Wick::CANDLE_BOX * scale,
            release: FuelRelease::Wick(Wick::CANDLE.froude_scaled(scale)),
            ..FuelSource::candle_wick(Wick::CANDLE_BOX)
        })
    }

    /// How many times the candle's size it is: its heat source's width over the candle's (1,
    /// 5 and 30), the factor its description is Froude-scaled from the candle's by.
    pub fn scale(self) -> f32 {
        self.heat_source().1.x / FirePreset::Candle.heat_source().1.x
    }

    /// Its heat source in the volume's frame: centre and full extents, m.
    pub fn heat_source(self) -> (Vec3, Vec3) {
        let description = self.description();
        (
            description.heat_source_position(),
            description.heat_source_size,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The torch's head is the candle's wick five times the size: 5^{5/2} = 55.9 times its
    /// fuel, 4.57 kW of paraffin, its times √5 = 2.24 times longer.
    #[test]
    fn the_torchs_head_is_a_froude_scaled_candle_wick() {
        let torch = FirePreset::Torch.fuel_source().unwrap();
        torch.validate().unwrap();
        let FuelRelease::Wick(head) = torch.release else {
            panic!("the torch's head is a wick: {torch:?}")
        };
        let watts = head.rate * crate::sim::combustion::Combustion::PARAFFIN.heat_of_combustion;
        assert!((watts - 4_566.0).abs() < 5.0, "{watts} W");
        assert!((head.response_time / Wick::CANDLE.response_time - 5f32.sqrt()).abs() < 1e-5);
        assert!((head.heating_rate * 5f32.sqrt() - Wick::CANDLE.heating_rate).abs() < 1e-3);
        assert_eq!(head.ignition_temperature, Wick::CANDLE.ignition_temperature);
        assert!(
            (torch.size - Vec3::new(0.03, 0.05, 0.03))
                .abs()
                .max_element()
                < 1e-7
        );
        assert!(torch.size.x < FirePreset::Torch.heat_source().1.x);
        assert_eq!(Wick::CANDLE.froude_scaled(1.0), Wick::CANDLE);
    }

    #[test]
    fn every_preset_is_a_valid_description_of_its_size() {
        for preset in FirePreset::ALL {
            let d = preset.description();
            let s = d.settings().unwrap_or_else(|e| panic!("{preset:?}: {e}"));
            // Sound ten times the expected flow; the speed limit at the sound speed.
            assert!((s.pressure_stiffness.sqrt() - 10.0 * d.flow_speed).abs() < 1e-4);
            assert!((s.max_speed() - 10.0 * d.flow_speed).abs() < 1e-3 * s.max_speed());
            assert_eq!(s.buoyancy_scale, 1.0, "{preset:?}");
            assert_eq!(s.cooling_rate, 0.0, "{preset:?}");
            // Froude-similar: the flow speed over √D is the candle's.
            let candle = FireDescription::default();
            let froude = |d: &FireDescription| d.flow_speed / d.heat_source_size.x.sqrt();
            assert!(
                (froude(&d) / froude(&candle) - 1.0).abs() < 1e-4,
                "{preset:?}"
            );
            assert_eq!(preset.volume().particle_budget, s.particle_count);
        }
        let width = |p: FirePreset| p.heat_source().1.x;
        assert_eq!(
            FirePreset::Candle.fuel_source(),
            Some(FuelSource::candle_wick(Wick::CANDLE_BOX))
        );
        assert_eq!(FirePreset::Campfire.fuel_source(), None);
        assert_eq!(width(FirePreset::Campfire), 0.36);
        assert!((width(FirePreset::Campfire) / width(FirePreset::Candle) - 30.0).abs() < 1e-4);
    }
}
