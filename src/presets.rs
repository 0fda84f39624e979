//! [`FirePreset`]: fires of everyday sizes, in metres, each the default fire made
//! geometrically similar at its size.

use crate::paper::TestBench;
use crate::settings::FireSettings;
use crate::volume::FireVolume;
use bevy::prelude::*;

/// Fires of everyday sizes, in metres, for a volume's [`VolumeFireSettings`](crate::VolumeFireSettings) (several can burn
/// in one scene): each is the default fire ([`FireSettings::default`], bench 2's parameters
/// at the plugin's smoothing length) in bench 2's box, made geometrically similar at its size
/// under real gravity ([`FireSettings::at_length_scale`]), so a smaller flame flickers faster,
/// as small flames do; the campfire adds vorticity confinement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Reflect)]
pub enum FirePreset {
    /// A candle: a flame about 3 cm tall over a 1.2 cm hot zone (bench 2 at 1/100; the candle
    /// room burns it with a tenth of the drag).
    Candle,
    /// A torch: a flame about 14 cm tall (bench 2 at 1/20).
    Torch,
    /// A campfire 30 times the candle: a flame about 85 cm tall (bench 2 at 0.3).
    Campfire,
}

impl FirePreset {
    /// All three, smallest first.
    pub const ALL: [FirePreset; 3] = [FirePreset::Candle, FirePreset::Torch, FirePreset::Campfire];

    /// The campfire's vorticity confinement strength, 1/s (the others have none).
    pub const CAMPFIRE_CONFINEMENT: f32 = 30.0;

    /// How many times bench 2's size this fire is.
    pub fn length_scale(self) -> f32 {
        match self {
            FirePreset::Candle => 0.01,
            FirePreset::Torch => 0.05,
            FirePreset::Campfire => 0.3,
        }
    }

    /// Its settings.
    pub fn settings(self) -> FireSettings {
        FireSettings::default().at_length_scale(self.length_scale())
    }

    /// Its volume: bench 2's box at this size, with the particles of its settings. Spawn it
    /// with [`VolumeFireSettings`](crate::VolumeFireSettings)`(self.settings())`.
    pub fn volume(self) -> FireVolume {
        FireVolume::new(self.volume_size(), self.settings().particle_count)
    }

    /// Its volume's full extents, m.
    pub fn volume_size(self) -> Vec3 {
        TestBench::Bench2.volume_size() * self.length_scale()
    }

    /// Its heat source in the volume's frame: centre and full extents, m.
    pub fn heat_source(self) -> (Vec3, Vec3) {
        let (centre, size) = TestBench::Bench2.heat_source();
        (centre * self.length_scale(), size * self.length_scale())
    }
}
