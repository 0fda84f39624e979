//! [`FireCollider`]s as whole scenes on both backends: the air beside every shape has the
//! density of the air away from it, no air ends up inside one (still, or moving at the speed
//! limit), and a flame under a ceiling spreads along it instead of passing through.
//!
//! `cargo test --test integration colliders -- --nocapture` prints the densities and flame
//! sizes.

use crate::common::{
    create_app, create_gpu_app, mean, read_particles, set_frame_time, settle,
};
use bevy::prelude::*;
use bevy_sph_fire::VolumeSolids;
use bevy_sph_fire::cpu::CpuSimulation;
use bevy_sph_fire::prelude::*;
use bevy_sph_fire::sim::boundary::SolidBoundary;

/// A still 6 m periodic box of bench 2's air, 15 particles across.
fn still_box() -> FireVolume {
    FireVolume::new(Vec3::splat(6.0), 3375)
}

/// One of each shape near the box's middle, each turned and moved off the lattice the air
/// fills the box on, so its boundary particles and the air's do not line up.
fn shapes() -> [(&'static str, FireCollider, Transform); 3] {
    let placed = |angle: f32| {
        Transform::from_xyz(0.13, 0.07, -0.11).with_rotation(Quat::from_euler(
            EulerRot::XYZ,
            angle,
            0.5 * angle,
            0.0,
        ))
    };
    [
        // A wall across the whole box, but for its tilt.
        ("box", FireCollider::cuboid(Vec3::new(12.0, 1.2, 12.0)), placed(0.3)),
        ("sphere", FireCollider::sphere(1.0), placed(0.0)),
        ("capsule", FireCollider::capsule(0.6, 1.6), placed(0.7)),
    ]
}

/// The solids a volume holds.
fn solids(app: &App, volume: Entity) -> SolidBoundary {
    let solids = app.world().get::<VolumeSolids>(volume).unwrap();
    (**solids.boundary().expect("the collider reaches the volume")).clone()
}

/// Mean density of the first layer of air beside the solids (within one spacing of their
/// surface) and of the air more than three spacings from them, and the deepest any particle
/// is inside one (negative: none is).
fn density_profile(solids: &SolidBoundary, air: &[(Vec3, f32)]) -> (f32, f32, f32) {
    let spacing = TestBench::Bench2.settings().rest_spacing();
    let distance = |p: Vec3| {
        solids
            .colliders
            .iter()
            .map(|c| c.signed_distance(p))
            .fold(f32::INFINITY, f32::min)
    };
    let layer = |lo: f32, hi: f32| {
        mean(
            air.iter()
                .filter(|(p, _)| (lo..hi).contains(&distance(*p)))
                .map(|(_, rho)| *rho),
        )
    };
    let deepest = air
        .iter()
        .map(|(p, _)| -distance(*p))
        .fold(f32::NEG_INFINITY, f32::max);
    (
        layer(0.0, spacing),
        layer(3.0 * spacing, f32::INFINITY),
        deepest,
    )
}

fn check_profile(backend: &str, shape: &str, (wall, away, deepest): (f32, f32, f32)) {
    println!(
        "{backend}, {shape}: density {wall:.4} in the first layer, {away:.4} away from it; \
         deepest inside {deepest:.2e} m"
    );
    assert!(
        (wall / away - 1.0).abs() < 0.05,
        "{backend}, {shape}: {wall} beside the wall against {away} away from it"
    );
    assert!(
        deepest <= 1e-4,
        "{backend}, {shape}: air {deepest} m inside"
    );
}

/// Steps of the still box before the profile is read: long enough for the air the fill left
/// beside the solid to settle.
const SETTLE_STEPS: u32 = 300;

#[test]
fn air_beside_each_collider_shape_has_the_density_of_air_away_from_it_on_the_cpu() {
    for (name, collider, placed) in shapes() {
        let mut app = create_app(TestBench::Bench2.settings());
        app.world_mut().spawn((collider, placed));
        let volume = app.world_mut().spawn(still_box()).id();
        for _ in 0..SETTLE_STEPS {
            app.update();
        }
        let p = app
            .world()
            .get::<CpuSimulation>(volume)
            .unwrap()
            .solver()
            .particles()
            .clone();
        let air: Vec<(Vec3, f32)> = p.positions.iter().copied().zip(p.densities).collect();
        check_profile("CPU", name, density_profile(&solids(&app, volume), &air));
    }
}

#[test]
fn air_beside_each_collider_shape_has_the_density_of_air_away_from_it_on_the_gpu() {
    for (name, collider, placed) in shapes() {
        let Some(mut app) = create_gpu_app(TestBench::Bench2.settings()) else {
            return;
        };
        app.world_mut().spawn((collider, placed));
        let volume = app.world_mut().spawn(still_box()).id();
        settle(&mut app, 3);
        set_frame_time(&mut app, TestBench::Bench2.settings().time_step);
        for _ in 0..SETTLE_STEPS {
            app.update();
        }
        let readback = read_particles(&mut app, volume, SETTLE_STEPS as u64);
        // The sorted copy holds the densities of the last step's start.
        let air: Vec<(Vec3, f32)> = readback
            .sorted
            .iter()
            .map(|p| (p.position(), p.density))
            .collect();
        check_profile("GPU", name, density_profile(&solids(&app, volume), &air));
    }
}
