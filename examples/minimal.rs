//! The fewest lines that put a flame on screen.
//!
//! ```text
//! cargo run --example minimal --features window
//! ```

use bevy::prelude::*;
use bevy_sph_fire::prelude::*;

fn main() {
    App::new()
        .add_plugins((DefaultPlugins, FirePlugin::default()))
        .add_systems(Startup, setup)
        .run();
}

fn setup(mut commands: Commands) {
    // A torch: a 6 cm head, its flame about 10 cm tall, in its own box of air, 24 × 48 cm.
    let torch = FirePreset::Torch;
    let (wick, wick_size) = torch.heat_source();
    commands.spawn((torch.volume(), VolumeFireSettings(torch.settings())));
    commands.spawn((
        HeatSource::new(wick_size),
        Transform::from_translation(wick),
    ));
    commands.spawn((Camera3d::default(), Transform::from_xyz(0.0, -0.075, 0.45)));
}
