//! The ECS surface under `MinimalPlugins` with the CPU backend: heat, wind, messages,
//! despawns, bad settings.

use crate::common::{bench_scene, create_app, mean};
use bevy::prelude::*;
use bevy_sph_fire::cpu::CpuSimulation;
use bevy_sph_fire::prelude::*;
use bevy_sph_fire::{ActiveFireSettings, ConfigProblem};

#[test]
fn a_heat_source_heats_the_air_and_the_hot_air_rises_above_it() {
    let mut scene = bench_scene(TestBench::Bench2);
    scene.app.update();
    let start = scene.stats();
    assert_eq!(start.flame_particles as usize, 0);
    assert!(start.particles > 2500);
    let samples = scene.sample(3.0);
    let last = samples.last().unwrap();
    assert!(last.is_lit(), "{last:?}");
    assert!(last.max_temperature > 1500.0);
    let centroid_y = mean(samples[50..].iter().map(|s| s.centroid.y));
    let top = mean(samples[50..].iter().map(|s| s.max.y));
    println!(
        "flame centroid {:.2} and top {:.2} above the wick",
        centroid_y - scene.wick.y,
        top - scene.wick.y
    );
    assert!(
        centroid_y > scene.wick.y + 0.2,
        "centroid {centroid_y} vs wick {}",
        scene.wick.y
    );
    assert!(top > scene.wick.y + 1.0, "top {top}");
}

#[test]
fn a_sideways_gust_bends_the_flame_downwind_and_it_straightens_after() {
    let mut scene = bench_scene(TestBench::Bench2);
    let (settled, bent) = scene.blow_gust();
    let before = mean(settled.iter().map(|s| s.centroid.x));
    scene.run_seconds(3.0);
    let after = mean(scene.sample(1.5).iter().map(|s| s.centroid.x));
    println!("flame centroid x: before {before:.2}, during gust {bent:.2}, after {after:.2}");
    assert!(bent > before + 0.4, "bent {bent} vs {before}");
    assert!(
        (after - before).abs() < 0.5 * (bent - before),
        "after {after}"
    );
}

#[test]
fn a_wind_gust_message_changes_wind_with_its_envelope() {
    let mut app = create_app(FireSettings::default());
    app.insert_resource(Wind::steady(Vec3::new(0.0, 0.0, 2.0)));
    app.update();
    // Δt = 0.03 s per update: a 0.3 s rise is 10 updates.
    app.world_mut()
        .write_message(WindGust::new(Vec3::new(2.0, 0.0, 0.0), 10.0).with_envelope(0.3, 0.3, 0.3));
    let mut seen = Vec::new();
    for _ in 0..35 {
        app.update();
        seen.push(app.world().resource::<Wind>().acceleration());
    }
    let x = |i: usize| seen[i].x;
    assert_eq!(x(0), 0.0, "starts from zero");
    assert!((x(5) - 5.0).abs() < 1e-3, "half way up the rise: {}", x(5));
    assert!(
        (x(10) - 10.0).abs() < 1e-3 && (x(19) - 10.0).abs() < 1e-3,
        "holds"
    );
    assert!((x(25) - 5.0).abs() < 0.02, "half way down: {}", x(25));
    assert_eq!(x(31), 0.0, "over");
    assert!(
        seen.iter().all(|a| a.z == 2.0 && a.y == 0.0),
        "base wind stays"
    );
    // A bad gust is ignored rather than poisoning the wind.
    app.world_mut()
        .write_message(WindGust::new(Vec3::X, f32::NAN));
    app.update();
    assert_eq!(
        app.world().resource::<Wind>().acceleration(),
        Vec3::new(0.0, 0.0, 2.0)
    );
}

#[test]
fn without_its_heat_source_the_flame_dies_out() {
    let mut scene = bench_scene(TestBench::Bench2);
    scene.run_seconds(2.0);
    assert!(scene.stats().is_lit());
    scene.app.world_mut().despawn(scene.source);
    scene.run_seconds(3.0);
    let stats = scene.stats();
    assert_eq!(stats.flame_particles, 0, "{stats:?}");
    assert!(stats.max_temperature < 800.0);
}

#[test]
fn a_disabled_heat_source_heats_nothing() {
    let mut scene = bench_scene(TestBench::Bench2);
    scene
        .app
        .world_mut()
        .get_mut::<HeatSource>(scene.source)
        .unwrap()
        .enabled = false;
    scene.run_seconds(1.0);
    assert!(scene.stats().max_temperature < 25.01);
}

#[test]
fn despawning_or_removing_a_volume_frees_its_particles_and_volumes_do_not_interact() {
    let mut scene = bench_scene(TestBench::Bench2);
    // A second volume far away, with no heat source of its own.
    let other = scene
        .app
        .world_mut()
        .spawn((
            FireVolume::for_bench(TestBench::Bench2),
            Transform::from_xyz(100.0, 0.0, 0.0),
        ))
        .id();
    scene.run_seconds(1.5);
    let count = |app: &mut App| {
        app.world_mut()
            .query::<&CpuSimulation>()
            .iter(app.world())
            .count()
    };
    assert_eq!(count(&mut scene.app), 2);
    assert!(scene.stats().is_lit());
    let far = *scene.app.world().get::<FireStats>(other).unwrap();
    assert!(!far.is_lit() && far.max_temperature < 25.01, "{far:?}");

    scene.app.world_mut().despawn(other);
    scene.app.update();
    assert_eq!(count(&mut scene.app), 1);
    scene
        .app
        .world_mut()
        .entity_mut(scene.volume)
        .remove::<FireVolume>();
    scene.app.update();
    assert_eq!(count(&mut scene.app), 0);
    assert!(
        scene.app.world().get_entity(scene.volume).is_ok(),
        "the entity itself stays"
    );
}

#[test]
fn invalid_settings_are_rejected_and_the_simulation_keeps_running_on_the_previous_ones() {
    let mut scene = bench_scene(TestBench::Bench2);
    scene.run_seconds(1.5);
    for (change, field) in [
        (
            Box::new(|s: &mut FireSettings| s.particle_mass = 0.0)
                as Box<dyn Fn(&mut FireSettings)>,
            "particle_mass",
        ),
        (
            Box::new(|s: &mut FireSettings| s.ambient_temperature = -300.0),
            "ambient_temperature",
        ),
        (
            Box::new(|s: &mut FireSettings| s.time_step = f32::NAN),
            "time_step",
        ),
    ] {
        change(&mut scene.app.world_mut().resource_mut::<FireSettings>());
        scene.app.update();
        let active = scene.app.world().resource::<ActiveFireSettings>();
        let error = active.last_error().expect("rejected");
        assert_eq!(error.field, field);
        assert_eq!(
            active.settings(),
            &TestBench::Bench2.settings(),
            "previous settings kept"
        );
        // Game time still advances the simulation at the old Δt.
        for _ in 0..30 {
            scene.app.update();
        }
        assert!(scene.stats().is_lit() && scene.all_finite());
        *scene.app.world_mut().resource_mut::<FireSettings>() = TestBench::Bench2.settings();
        scene.app.update();
    }
    // A valid change is taken up.
    scene
        .app
        .world_mut()
        .resource_mut::<FireSettings>()
        .heat_source_temperature = 1500.0;
    scene.app.update();
    let active = scene.app.world().resource::<ActiveFireSettings>();
    assert_eq!(
        (active.last_error(), active.heat_source_temperature),
        (None, 1500.0)
    );
}

#[test]
fn a_volume_too_small_for_the_kernel_is_refused_without_panicking() {
    let mut app = create_app(FireSettings::default());
    let volume = app
        .world_mut()
        .spawn(FireVolume::new(Vec3::new(0.5, 5.0, 5.0), 1000))
        .id();
    app.update();
    assert!(app.world().get::<CpuSimulation>(volume).is_none());
    let error = FireVolume::new(Vec3::new(0.5, 5.0, 5.0), 1000)
        .validate(&FireSettings::default())
        .unwrap_err();
    assert_eq!(error.field, "size.x");
    assert!(matches!(error.problem, ConfigProblem::OutOfRange { .. }));
}

#[test]
fn a_heat_source_follows_its_entity() {
    let mut scene = bench_scene(TestBench::Bench2);
    let moved = scene.wick + Vec3::new(1.2, 0.0, 0.0);
    scene
        .app
        .world_mut()
        .get_mut::<Transform>(scene.source)
        .unwrap()
        .translation = moved;
    let samples = scene.sample(1.5);
    let x = mean(samples[20..].iter().map(|s| s.centroid.x));
    assert!(
        (x - moved.x).abs() < 0.4,
        "flame at x = {x}, source at {}",
        moved.x
    );
}
