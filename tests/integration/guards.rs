//! Inputs and lifecycles a game can get wrong, through the public API: each is refused with a
//! reason the game can read, or put right, and the fire burns on; and the lifecycle rules the
//! two backends share (when a volume refills, what a refill counts, what uploads and readbacks
//! do) hold on the CPU backend as on the GPU.

use crate::common::{Scene, create_app, default_scene};
use bevy::prelude::*;
use bevy_sph_fire::CpuSimulation;
use bevy_sph_fire::paper::TestBench;
use bevy_sph_fire::prelude::*;
use bevy_sph_fire::{ConfigProblem, FireMotion, VolumeRefusal};
use bevy_sph_fire::{
    FireParticleUpload, FireParticlesReadback, GpuParticle, ReadbackFireParticles,
};
use std::sync::{Arc, Mutex};

fn status(app: &App, volume: Entity) -> FireVolumeStatus {
    app.world().get::<FireVolumeStatus>(volume).unwrap().clone()
}

/// Whether the CPU solver runs the scene's volume.
fn simulated(scene: &Scene) -> bool {
    scene
        .app
        .world()
        .get::<CpuSimulation>(scene.volume)
        .is_some()
}

/// A volume whose parent scales x alone and which is turned 45° about z inherits a sheared
/// transform: it is refused with the reason, and no solver runs on a rotation its matrix does
/// not have. Unsheared again, it runs.
#[test]
fn a_sheared_volume_is_refused_with_the_reason_in_its_status() {
    let mut scene = default_scene();
    let parent = scene
        .app
        .world_mut()
        .spawn(Transform::from_scale(Vec3::new(2.0, 1.0, 1.0)))
        .id();
    scene.app.world_mut().entity_mut(scene.volume).insert((
        ChildOf(parent),
        Transform::from_rotation(Quat::from_rotation_z(std::f32::consts::FRAC_PI_4)),
    ));
    scene.app.update();
    let refusal = status(&scene.app, scene.volume).refusal();
    match &refusal {
        Some(VolumeRefusal::Config(error)) => {
            assert_eq!(error.problem, ConfigProblem::Sheared, "{error}");
            assert!(error.to_string().contains("shear"), "{error}");
        }
        other => panic!("a sheared volume must be refused, got {other:?}"),
    }
    assert!(!simulated(&scene));
    *scene.app.world_mut().get_mut::<Transform>(parent).unwrap() = Transform::IDENTITY;
    scene.app.update();
    assert!(status(&scene.app, scene.volume).is_running());
    assert!(simulated(&scene));
}

/// A volume's own settings inserted on the entity before it became a volume are validated
/// when it does, and it is simulated with them.
#[test]
fn volume_settings_inserted_before_the_volume_are_applied() {
    let mut app = create_app(FireSettings::default());
    let own = FireSettings {
        cooling_rate: 2.0,
        ..FireSettings::default()
    };
    let volume = app.world_mut().spawn(VolumeFireSettings(own)).id();
    app.update();
    app.update();
    app.world_mut()
        .entity_mut(volume)
        .insert(FireVolume::for_bench(TestBench::Bench2));
    app.update();
    app.update();
    let active = app
        .world()
        .get::<bevy_sph_fire::ActiveVolumeFireSettings>(volume);
    assert_eq!(active.map(|a| a.cooling_rate), Some(2.0));
    assert!(app.world().get::<CpuSimulation>(volume).is_some());
}

/// Removing the resources the fire reads every frame does not panic the app: each is put
/// back (the settings as they ran, the wind still, the backend as built) and the flame burns
/// on, as tall as before.
#[test]
fn removing_the_fire_resources_puts_them_back_and_the_flame_burns_on() {
    let mut scene = default_scene();
    scene.run_seconds(4.0);
    let before = scene.stats();
    assert!(before.is_lit(), "{before:?}");
    let world = scene.app.world_mut();
    world.remove_resource::<FireSettings>();
    world.remove_resource::<Wind>();
    world.remove_resource::<FireBackend>();
    // Frame by frame: the scene's own helpers read the settings the game just removed.
    for _ in 0..30 {
        scene.app.update();
    }
    let world = scene.app.world();
    assert_eq!(
        world.get_resource::<FireSettings>(),
        Some(&FireSettings::default())
    );
    assert_eq!(world.get_resource::<Wind>(), Some(&Wind::default()));
    assert_eq!(world.get_resource::<FireBackend>(), Some(&FireBackend::Cpu));
    let after = scene.stats();
    assert!(
        after.is_lit() && after.max.y > before.min.y + 0.5 * (before.max.y - before.min.y),
        "burns on: {before:?} then {after:?}"
    );
    assert_eq!(status(&scene.app, scene.volume).refills(), 0);
}

/// A collider that jumps into the volume in one frame (a respawn) is not a solid moving at
/// the jump's speed: its motion is rest, while the same collider carried steadily reports
/// its speed.
#[test]
fn a_collider_teleported_in_one_frame_does_not_push_the_air() {
    let mut scene = default_scene();
    let spacing = FireSettings::default().rest_spacing();
    let dt = FireSettings::default().time_step;
    let collider = scene
        .app
        .world_mut()
        .spawn((
            FireCollider::sphere(spacing),
            Transform::from_xyz(0.0, 500.0, 0.0),
        ))
        .id();
    scene.run_seconds(1.0);
    let near = scene.wick + Vec3::new(2.0, 2.0, 0.0) * spacing;
    scene
        .app
        .world_mut()
        .get_mut::<Transform>(collider)
        .unwrap()
        .translation = near;
    scene.app.update();
    let jumped = *scene.app.world().get::<FireMotion>(collider).unwrap();
    assert_eq!(jumped.linear, Vec3::ZERO, "the jump is no motion");
    // Carried at half a spacing a step: that is motion.
    scene
        .app
        .world_mut()
        .get_mut::<Transform>(collider)
        .unwrap()
        .translation = near + Vec3::X * 0.5 * spacing;
    scene.app.update();
    let carried = *scene.app.world().get::<FireMotion>(collider).unwrap();
    let expected = 0.5 * spacing / dt;
    assert!(
        (carried.linear.x - expected).abs() < 1e-3 * expected,
        "{:?} against {expected}",
        carried.linear
    );
}

/// What the CPU backend does with the particle upload and readback the GPU backend has: an
/// upload refills the volume from it (wrapped into the box), a readback delivers the
/// particles each frame that steps, and an upload with a NaN is refused with its particle
/// and field, the volume not simulated until a good one replaces it.
#[test]
fn the_cpu_backend_takes_uploads_and_gives_readbacks() {
    let mut scene = default_scene();
    scene.app.update();
    let received: Arc<Mutex<Vec<FireParticlesReadback>>> = Arc::default();
    let sink = received.clone();
    scene
        .app
        .world_mut()
        .add_observer(move |readback: On<FireParticlesReadback>| {
            sink.lock().unwrap().push(readback.event().clone());
        });
    let size = TestBench::Bench2.volume_size();
    // 1,000 particles on a coarse lattice, one of them outside the box.
    let mut uploaded: Vec<GpuParticle> = (0..1000)
        .map(|k| {
            let cell = Vec3::new((k % 10) as f32, ((k / 10) % 10) as f32, (k / 100) as f32);
            GpuParticle::at_rest((cell / 10.0 - 0.45) * size, 25.0)
        })
        .collect();
    uploaded[0].position[0] += size.x;
    scene.app.world_mut().entity_mut(scene.volume).insert((
        FireParticleUpload::new(uploaded.clone()),
        ReadbackFireParticles,
    ));
    scene.app.update();
    scene.app.update();
    let readbacks = received.lock().unwrap().clone();
    let last = readbacks.last().expect("a readback each frame that steps");
    assert_eq!(last.entity, scene.volume);
    assert_eq!(last.particles.len(), 1000);
    assert!(last.sorted.is_empty() && last.cell_start.is_empty());
    let inside = |p: &GpuParticle| (p.position().abs() - 0.5 * size).max_element() <= 1e-4;
    assert!(last.particles.iter().all(inside), "wrapped into the box");
    assert_eq!(
        scene
            .app
            .world()
            .get::<FireStats>(scene.volume)
            .unwrap()
            .particles,
        1000
    );
    // A NaN upload: refused, named, and the volume not simulated.
    let mut bad = uploaded;
    bad[7].velocity[2] = f32::NAN;
    scene
        .app
        .world_mut()
        .entity_mut(scene.volume)
        .insert(FireParticleUpload::new(bad));
    scene.app.update();
    match status(&scene.app, scene.volume).refusal() {
        Some(VolumeRefusal::Upload(error)) => {
            assert_eq!((error.particle, error.error.field), (7, "velocity.z"));
        }
        other => panic!("a NaN upload must be refused, got {other:?}"),
    }
    assert!(!simulated(&scene));
    scene
        .app
        .world_mut()
        .entity_mut(scene.volume)
        .remove::<FireParticleUpload>();
    // Without the upload it fills at rest again.
    scene.app.update();
    assert!(status(&scene.app, scene.volume).is_running());
    assert!(simulated(&scene));
}

/// The CPU backend refills a volume when its value changes, as the GPU does, not whenever it
/// is written: the same value written again leaves the fire burning where it was.
#[test]
fn writing_a_volume_its_own_value_does_not_refill_it() {
    let mut scene = default_scene();
    scene.run_seconds(2.0);
    let steps = scene.simulation().steps();
    let same = scene
        .app
        .world()
        .get::<FireVolume>(scene.volume)
        .unwrap()
        .clone();
    *scene
        .app
        .world_mut()
        .get_mut::<FireVolume>(scene.volume)
        .unwrap() = same.clone();
    scene.app.update();
    assert_eq!(
        scene.simulation().steps(),
        steps + 1,
        "stepped on, not refilled"
    );
    let mut taller = same;
    taller.size.y *= 1.1;
    *scene
        .app
        .world_mut()
        .get_mut::<FireVolume>(scene.volume)
        .unwrap() = taller;
    scene.app.update();
    assert_eq!(scene.simulation().steps(), 1, "a new value refills");
    assert_eq!(status(&scene.app, scene.volume).refills(), 0);
}

/// The CPU solver's thread count is a runtime knob: written while the fire burns, it applies
/// to the running volume at its next step.
#[test]
fn the_cpu_thread_count_applies_to_running_volumes() {
    let mut scene = default_scene();
    scene.app.update();
    scene.app.insert_resource(FireCpuThreads(1));
    scene.app.update();
    assert_eq!(scene.simulation().solver().threads(), 1);
    scene.app.insert_resource(FireCpuThreads(2));
    scene.app.update();
    assert_eq!(scene.simulation().solver().threads(), 2);
}
