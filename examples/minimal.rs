//! The fewest lines that put a flame on screen.
//!
//! ```text
//! cargo run --example minimal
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
    let bench = TestBench::Bench2;
    let (wick, wick_size) = bench.heat_source();
    commands.spawn(FireVolume::for_bench(bench));
    commands.spawn((
        HeatSource::new(wick_size),
        Transform::from_translation(wick),
    ));
    commands.spawn((Camera3d::default(), Transform::from_xyz(0.0, -1.5, 9.0)));
}
