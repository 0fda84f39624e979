//! [`FirePreset`]: a candle, a torch and a campfire, each a [`FireDescription`] of a real
//! fire in SI units, and the settings, volume and heat source derived from it.

use crate::description::{CANDLE_ABSORPTION, FireDescription};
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
    /// candle (paraffin and kerosene soot alike).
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
        assert_eq!(width(FirePreset::Campfire), 0.36);
        assert!((width(FirePreset::Campfire) / width(FirePreset::Candle) - 30.0).abs() < 1e-4);
    }
}
