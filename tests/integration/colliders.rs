//! [`FireCollider`]s as whole scenes on both backends: the air beside every shape has the
//! density of the air away from it, no air ends up inside one (still, or moving at the speed
//! limit), and a flame under a ceiling spreads along it instead of passing through.
//!
//! `cargo test --test integration colliders -- --nocapture` prints the densities and flame
//! sizes.

use crate::common::{create_app, create_gpu_app, mean, read_particles, set_frame_time, settle};
use bevy::prelude::*;
use bevy_sph_fire::CpuSimulation;
use bevy_sph_fire::VolumeSolids;
use bevy_sph_fire::paper::TestBench;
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
        (
            "box",
            FireCollider::cuboid(Vec3::new(12.0, 1.2, 12.0)),
            placed(0.3),
        ),
        ("sphere", FireCollider::sphere(1.0), placed(0.0)),
        ("capsule", FireCollider::capsule(0.6, 1.6), placed(0.7)),
    ]
}

/// The solids a volume holds.
fn solids(app: &App, volume: Entity) -> SolidBoundary {
    let solids = app.world().get::<VolumeSolids>(volume).unwrap();
    (**solids.boundary().expect("the collider reaches the volume")).clone()
}

/// One particle's state, from either backend.
struct Air {
    position: Vec3,
    velocity: Vec3,
    temperature: f32,
    density: f32,
}

/// A volume's particles as of the last step: the CPU solver's, or read back from the GPU
/// (a frame or two later, as the readback takes).
fn air_state(app: &mut App, volume: Entity) -> Vec<Air> {
    if let Some(cpu) = app.world().get::<CpuSimulation>(volume) {
        let p = cpu.solver().particles();
        return (0..p.len())
            .map(|i| Air {
                position: p.positions[i],
                velocity: p.velocities[i],
                temperature: p.temperatures[i],
                density: p.densities[i],
            })
            .collect();
    }
    read_particles(app, volume, 0)
        .particles
        .iter()
        .map(|p| Air {
            position: p.position(),
            velocity: p.velocity(),
            temperature: p.temperature,
            density: p.density,
        })
        .collect()
}

/// Mean density of the first layer of air beside the solids (within one spacing of their
/// surface) and of the air more than three spacings from them, and the deepest any particle
/// is inside one (negative: none is).
fn density_profile(solids: &SolidBoundary, air: &[(Vec3, f32)]) -> (f32, f32, f32) {
    let spacing = FireSettings::default().rest_spacing();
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
/// The GPU's share of them, as lavapipe is some 50 times slower than the CPU solver here.
const GPU_SETTLE_STEPS: u32 = 100;

#[test]
fn air_beside_each_collider_shape_has_the_density_of_air_away_from_it_on_the_cpu() {
    for (name, collider, placed) in shapes() {
        let mut app = create_app(FireSettings::default());
        app.world_mut().spawn((collider, placed));
        let volume = app.world_mut().spawn(still_box()).id();
        for _ in 0..SETTLE_STEPS {
            app.update();
        }
        let air: Vec<(Vec3, f32)> = air_state(&mut app, volume)
            .iter()
            .map(|a| (a.position, a.density))
            .collect();
        check_profile("CPU", name, density_profile(&solids(&app, volume), &air));
    }
}

#[test]
fn air_beside_each_collider_shape_has_the_density_of_air_away_from_it_on_the_gpu() {
    for (name, collider, placed) in shapes() {
        let Some(mut app) = create_gpu_app(FireSettings::default()) else {
            return;
        };
        app.world_mut().spawn((collider, placed));
        let volume = app.world_mut().spawn(still_box()).id();
        settle(&mut app, 3);
        set_frame_time(&mut app, FireSettings::default().time_step);
        for _ in 0..GPU_SETTLE_STEPS {
            app.update();
        }
        let readback = read_particles(&mut app, volume, GPU_SETTLE_STEPS as u64);
        // The sorted copy holds the densities of the last step's start.
        let air: Vec<(Vec3, f32)> = readback
            .sorted
            .iter()
            .map(|p| (p.position(), p.density))
            .collect();
        check_profile("GPU", name, density_profile(&solids(&app, volume), &air));
    }
}

/// Where a sphere swept back and forth along x at `speed` is after `t` seconds: from −1.5 m
/// to 1.5 m and back.
fn swept(t: f32, speed: f32) -> f32 {
    let period = 2.0 * 3.0 / speed;
    let phase = (t / period).fract();
    -1.5 + 3.0 * (1.0 - (2.0 * phase - 1.0).abs())
}

/// The sweep's direction along x at `t`.
fn sweep_direction(t: f32, speed: f32) -> f32 {
    if (t * speed / 6.0).fract() < 0.5 {
        1.0
    } else {
        -1.0
    }
}

/// How deep the deepest particle is inside the swept `solid` (negative: none is), and the
/// mean x velocity, along the sweep's `direction`, of the air within a spacing of its leading
/// side and of the air more than 1.6 m from it.
fn sweep_check(air: &[(Vec3, Vec3)], solids: &SolidBoundary, direction: f32) -> (f32, f32, f32) {
    let spacing = FireSettings::default().rest_spacing();
    let solid = solids.colliders[0];
    let centre = solid.centre();
    let deepest = air
        .iter()
        .map(|(p, _)| -solid.signed_distance(*p))
        .fold(f32::NEG_INFINITY, f32::max);
    let ahead = mean(
        air.iter()
            .filter(|(p, _)| {
                solid.signed_distance(*p) < spacing && (p.x - centre.x) * direction > 0.3
            })
            .map(|(_, u)| u.x * direction),
    );
    let far = mean(
        air.iter()
            .filter(|(p, _)| solid.signed_distance(*p) > 1.6)
            .map(|(_, u)| u.x * direction),
    );
    (deepest, ahead, far)
}

/// The sweep's outcome: no air inside, and the air ahead carried along far more than the air
/// away from it. Bench 2's sound speed, `√k` ≈ 3.2 m/s, is below the speed limit, so the
/// solid outruns the pressure waves that would push the air ahead of it to its own speed:
/// the air piles up in front and is carried at a fraction of it.
fn check_sweep(backend: &str, steps: u32, speed: f32, deepest: f32, samples: &[(f32, f32)]) {
    let ahead = mean(samples.iter().map(|s| s.0));
    let far = mean(samples.iter().map(|s| s.1));
    println!(
        "{backend}: swept at {speed:.2} m/s for {steps} steps; deepest air inside \
         {deepest:.2e} m; air ahead of it moves with it at {ahead:.2} m/s, air 1.6 m away at \
         {far:.2} m/s"
    );
    assert!(
        deepest <= 1e-4,
        "{backend}: air {deepest} m inside the sphere"
    );
    assert!(
        ahead > 0.2 * speed,
        "{backend}: the air ahead moves with the sphere: {ahead} m/s"
    );
    assert!(
        far.abs() < 0.1 * ahead,
        "{backend}: the air away from it stays: {far} m/s"
    );
}

const SWEEP_RADIUS: f32 = 0.8;
/// Steps of the GPU sweep: there and back once.
const GPU_SWEEP_STEPS: u64 = 240;

/// `collider`, turned, swept through the still box at the speed limit for `steps` steps on
/// the CPU: the deepest any air got inside it and the sweep's samples.
fn sweep_on_the_cpu(collider: FireCollider, turn: Quat, steps: u32) -> (f32, Vec<(f32, f32)>) {
    let settings = FireSettings::default();
    let (dt, speed) = (settings.time_step, settings.max_speed());
    let mut app = create_app(settings);
    let solid = app
        .world_mut()
        .spawn((
            collider,
            Transform::from_xyz(swept(0.0, speed), 0.0, 0.0).with_rotation(turn),
        ))
        .id();
    let volume = app.world_mut().spawn(still_box()).id();
    let (mut deepest, mut pushed) = (f32::NEG_INFINITY, Vec::new());
    for step in 1..=steps {
        let t = step as f32 * dt;
        app.world_mut()
            .get_mut::<Transform>(solid)
            .unwrap()
            .translation
            .x = swept(t, speed);
        app.update();
        let air: Vec<(Vec3, Vec3)> = air_state(&mut app, volume)
            .iter()
            .map(|a| (a.position, a.velocity))
            .collect();
        let (depth, ahead, far) =
            sweep_check(&air, &solids(&app, volume), sweep_direction(t, speed));
        deepest = deepest.max(depth);
        pushed.push((ahead, far));
    }
    (deepest, pushed)
}

/// Each shape swept at the speed limit through still air, turned so that its edges lead: none
/// of the air gets inside it, and the air ahead of it is pushed along.
#[test]
fn no_air_gets_inside_any_shape_swept_at_the_speed_limit_and_each_pushes_the_air_on_the_cpu() {
    let speed = FireSettings::default().max_speed();
    let turn = Quat::from_euler(EulerRot::XYZ, 0.3, 0.4, 0.7);
    for (name, collider) in [
        ("sphere", FireCollider::sphere(SWEEP_RADIUS)),
        ("box", FireCollider::cuboid(Vec3::splat(1.2))),
        ("capsule", FireCollider::capsule(0.5, 1.0)),
    ] {
        // Two sweeps there and back (each 6 m at the speed limit, 38 steps): every stretch
        // of the path is crossed four times, leading side first both ways.
        let steps = 80;
        let (deepest, pushed) = sweep_on_the_cpu(collider, turn, steps);
        check_sweep(&format!("CPU, {name}"), steps, speed, deepest, &pushed);
    }
}

#[test]
fn no_air_gets_inside_a_sphere_swept_at_the_speed_limit_and_it_pushes_the_air_on_the_gpu() {
    let settings = FireSettings::default();
    let (dt, speed) = (settings.time_step, settings.max_speed());
    let Some(mut app) = create_gpu_app(settings) else {
        return;
    };
    let sphere = app
        .world_mut()
        .spawn((
            FireCollider::sphere(SWEEP_RADIUS),
            Transform::from_xyz(swept(0.0, speed), 0.0, 0.0),
        ))
        .id();
    let volume = app.world_mut().spawn(still_box()).id();
    settle(&mut app, 3);
    set_frame_time(&mut app, dt);
    let (mut deepest, mut pushed) = (f32::NEG_INFINITY, Vec::new());
    for step in 1..=GPU_SWEEP_STEPS {
        let t = step as f32 * dt;
        app.world_mut()
            .get_mut::<Transform>(sphere)
            .unwrap()
            .translation
            .x = swept(t, speed);
        if step % 40 != 0 {
            app.update();
            continue;
        }
        // It may take a frame or two to come back, with the sphere held where it is.
        let readback = read_particles(&mut app, volume, step);
        let air: Vec<(Vec3, Vec3)> = readback
            .particles
            .iter()
            .map(|p| (p.position(), p.velocity()))
            .collect();
        let (depth, ahead, far) =
            sweep_check(&air, &solids(&app, volume), sweep_direction(t, speed));
        deepest = deepest.max(depth);
        pushed.push((ahead, far));
    }
    check_sweep(
        "GPU, sphere",
        GPU_SWEEP_STEPS as u32,
        speed,
        deepest,
        &pushed,
    );
}

/// Bench 2's flame in an open box, with a ceiling across the whole box `ceiling` m above
/// its wick if any. Returns, over 2 s after 8 s: the mean height of the flame's top above the
/// wick, and the mean number of hot air particles (over 100 °C) more than 2.5 spacings from
/// the wick's axis in the two spacings below `band` m above the wick, where the ceiling's
/// underside is or would be.
fn flame_under(app: App, ceiling: Option<f32>, band: f32) -> (f32, f32) {
    let bench = TestBench::Bench2;
    let settings = FireSettings::default();
    let spacing = settings.rest_spacing();
    let mut scene = crate::common::bench_scene_in(app, bench);
    scene
        .app
        .world_mut()
        .entity_mut(scene.volume)
        .insert(FireVolume::for_bench(bench).with_boundary(VolumeBoundary::Open));
    if let Some(height) = ceiling {
        let thickness = 1.0;
        scene.app.world_mut().spawn((
            FireCollider::cuboid(Vec3::new(20.0, thickness, 20.0)),
            Transform::from_translation(scene.wick + Vec3::Y * (height + 0.5 * thickness)),
        ));
    }
    scene.run_seconds(8.0);
    let (mut tops, mut spreads, mut highest_hot) = (Vec::new(), Vec::new(), f32::MIN);
    for _ in 0..10 {
        scene.run_seconds(0.2);
        let stats = scene.stats();
        assert!(stats.is_lit(), "the flame burns");
        tops.push(stats.max.y - scene.wick.y);
        let air = air_state(&mut scene.app, scene.volume);
        let hot = || {
            air.iter()
                .filter(|a| a.temperature > settings.ambient_temperature + 100.0)
                .map(|a| a.position - scene.wick)
        };
        highest_hot = hot().map(|d| d.y).fold(highest_hot, f32::max);
        // Hot air in the band more than 2.5 spacings (a wick's width and a little) out.
        spreads.push(
            hot()
                .filter(|d| (band - 2.0 * spacing..band).contains(&d.y))
                .filter(|d| d.xz().length() > 2.5 * spacing)
                .count() as f32,
        );
    }
    if let Some(height) = ceiling {
        assert!(
            highest_hot <= height + 1e-4,
            "no hot air passes the ceiling {height} m above the wick: some reached {highest_hot} m"
        );
    }
    (mean(tops), mean(spreads))
}

fn cpu() -> App {
    create_app(FireSettings::default())
}

/// The free flame on the CPU: the height of a ceiling at 40 % of its height above the wick's
/// top, its top, and its hot air off its axis at the ceiling's height.
fn free_flame_on_the_cpu() -> (f32, f32, f32) {
    let wick_top = 0.5 * TestBench::Bench2.heat_source().1.y;
    let (free_top, _) = flame_under(cpu(), None, 0.0);
    let height = wick_top + 0.4 * (free_top - wick_top);
    let (_, free_spread) = flame_under(cpu(), None, height);
    (height, free_top, free_spread)
}

#[test]
fn a_flame_under_a_ceiling_spreads_along_it_and_does_not_pass_through_on_the_gpu() {
    let (height, _, free_spread) = free_flame_on_the_cpu();
    let Some(app) = create_gpu_app(FireSettings::default()) else {
        return;
    };
    let (top, spread) = flame_under(app, Some(height), height);
    println!(
        "GPU, under a ceiling {height:.2} m up: top {top:.2} m, {spread:.1} hot particles off \
         the axis under it; the free flame on the CPU has {free_spread:.1}"
    );
    assert!(top < height, "the flame stays under the ceiling: {top} m");
    assert!(
        spread > 4.0 * free_spread + 10.0,
        "the hot air spreads along the ceiling: {spread} against {free_spread} without it"
    );
}

#[test]
fn a_flame_under_a_ceiling_spreads_along_it_and_does_not_pass_through() {
    let (height, free_top, free_spread) = free_flame_on_the_cpu();
    let (top, spread) = flame_under(cpu(), Some(height), height);
    println!(
        "free flame: top {free_top:.2} m above the wick, {free_spread:.1} hot particles off its \
         axis {height:.2} m up; under a ceiling there: top {top:.2} m, {spread:.1} hot \
         particles off the axis under it"
    );
    assert!(top < height, "the flame stays under the ceiling: {top} m");
    assert!(
        spread > 4.0 * free_spread + 10.0,
        "the hot air spreads along the ceiling: {spread} hot particles off the axis under it \
         against {free_spread} without it"
    );
}

/// Bench 2's flame in a box walled across x and y (periodic across z): no air gets into the
/// walls, and the hot air that rises against the top wall does not come round through the
/// floor, as it would in a periodic box.
#[test]
fn a_flame_in_a_walled_box_keeps_out_of_the_walls_and_its_hot_air_under_the_top() {
    let bench = TestBench::Bench2;
    let settings = FireSettings::default();
    let mut scene = crate::common::default_scene();
    let walled = VolumeBoundary::PerAxis {
        x: FaceKind::Wall,
        y: FaceKind::Wall,
        z: FaceKind::Periodic,
    };
    scene
        .app
        .world_mut()
        .entity_mut(scene.volume)
        .insert(FireVolume::for_bench(bench).with_boundary(walled));
    scene.run_seconds(6.0);
    assert!(scene.stats().is_lit(), "the flame burns");
    let inner = 0.5 * bench.volume_size() - settings.kernel_support();
    let p = scene.simulation().solver().particles();
    let outermost = p
        .positions
        .iter()
        .map(|x| (x.abs() - inner).xy().max_element())
        .fold(f32::MIN, f32::max);
    let floor: Vec<f32> = p
        .positions
        .iter()
        .zip(&p.temperatures)
        .filter(|(x, _)| x.y < -inner.y + settings.rest_spacing())
        .map(|(_, t)| *t)
        .collect();
    let hottest_at_floor = floor.iter().copied().fold(f32::MIN, f32::max);
    println!(
        "walled box: {} particles, the outermost {outermost:.2e} m past the walls' inner faces; \
         {} by the floor, the hottest at {hottest_at_floor:.1} °C",
        p.len(),
        floor.len()
    );
    assert!(outermost <= 1e-4, "air inside a wall: {outermost} m");
    assert!(!floor.is_empty());
    assert!(
        hottest_at_floor < settings.ambient_temperature + 10.0,
        "no hot air comes round through the floor: {hottest_at_floor} °C"
    );
}

/// The deepest any of a CPU volume's particles is inside its solids (negative: none is).
fn deepest_inside(app: &App, volume: Entity) -> f32 {
    let solver = app.world().get::<CpuSimulation>(volume).unwrap().solver();
    let Some(boundary) = solver.boundary() else {
        return f32::NEG_INFINITY;
    };
    solver
        .particles()
        .positions
        .iter()
        .flat_map(|&p| {
            boundary
                .colliders
                .iter()
                .map(move |c| -c.signed_distance(p))
        })
        .fold(f32::NEG_INFINITY, f32::max)
}

/// A collider added to a burning volume, grown, moved and removed: the volume is never
/// refilled (its particle count never changes), the air is pushed out of the collider
/// wherever it is, and once it is gone the volume holds no solid.
#[test]
fn a_collider_added_resized_moved_and_removed_at_run_time_never_refills_the_volume() {
    let mut scene = crate::common::default_scene();
    scene.run_seconds(1.0);
    let count = scene.stats().particles;
    let generation = |scene: &crate::common::Scene| scene.simulation().solver().particles().len();
    let ball = scene
        .app
        .world_mut()
        .spawn((
            FireCollider::sphere(0.8),
            Transform::from_xyz(0.0, 1.5, 0.0),
        ))
        .id();
    // The volume sits at the origin unturned, so its frame is the world's.
    let check = |scene: &mut crate::common::Scene, what: &str, centre: Vec3, radius: f32| {
        scene.run_seconds(0.5);
        // The solver holds this ball, where it is now and as large as it is now: without it
        // "no air inside" would hold of no solid at all.
        let solver = scene.simulation().solver();
        let boundary = solver
            .boundary()
            .unwrap_or_else(|| panic!("{what}: no solid"));
        assert!(
            boundary
                .colliders
                .iter()
                .any(|c| (c.signed_distance(centre) + radius).abs() < 1e-4),
            "{what}: no collider of radius {radius} at {centre}"
        );
        assert!(!boundary.is_empty(), "{what}: the ball's skin is sampled");
        let deepest = deepest_inside(&scene.app, scene.volume);
        println!("{what}: deepest air inside {deepest:.2e} m");
        assert!(deepest <= 1e-4, "{what}: air {deepest} m inside");
        assert_eq!(
            scene.stats().particles,
            count,
            "{what}: the volume was not refilled"
        );
        assert_eq!(generation(scene), count as usize);
    };
    check(&mut scene, "added", Vec3::new(0.0, 1.5, 0.0), 0.8);
    scene
        .app
        .world_mut()
        .get_mut::<FireCollider>(ball)
        .unwrap()
        .shape = ColliderShape::Sphere(1.2);
    check(&mut scene, "grown", Vec3::new(0.0, 1.5, 0.0), 1.2);
    scene
        .app
        .world_mut()
        .get_mut::<Transform>(ball)
        .unwrap()
        .translation
        .x = 0.8;
    check(&mut scene, "moved", Vec3::new(0.8, 1.5, 0.0), 1.2);
    scene.app.world_mut().despawn(ball);
    scene.run_seconds(0.1);
    let solids = scene.app.world().get::<VolumeSolids>(scene.volume).unwrap();
    assert_eq!(solids.collider_count(), 0, "removed");
    assert!(scene.simulation().solver().boundary().is_none());
    assert_eq!(scene.stats().particles, count);
}

/// 2 s of 25 °C air beside a 0 °C slab that conducts or insulates, on `app`: the particles'
/// positions and temperatures at the end.
fn beside_cold_wall(mut app: App, conducts: bool) -> Vec<(Vec3, f32)> {
    let wall = FireCollider::cuboid(Vec3::new(12.0, 1.2, 12.0));
    app.world_mut().spawn(if conducts {
        wall.with_temperature(0.0)
    } else {
        wall
    });
    let volume = app.world_mut().spawn(still_box()).id();
    let steps = (2.0 / FireSettings::default().time_step) as u64;
    if app
        .world()
        .contains_resource::<bevy::render::renderer::RenderDevice>()
    {
        // On the GPU: ready the pipelines without stepping, then read the particles back.
        settle(&mut app, 3);
        set_frame_time(&mut app, FireSettings::default().time_step);
        for _ in 1..steps {
            app.update();
        }
        let readback = read_particles(&mut app, volume, steps);
        assert_eq!(readback.steps, steps);
        return readback
            .particles
            .iter()
            .map(|p| (p.position(), p.temperature))
            .collect();
    }
    for _ in 0..steps {
        app.update();
    }
    air_state(&mut app, volume)
        .iter()
        .map(|a| (a.position, a.temperature))
        .collect()
}

/// Mean temperature of the air within `reach` of the slab's faces.
fn mean_within(air: &[(Vec3, f32)], reach: f32) -> f32 {
    mean(
        air.iter()
            .filter(|(x, _)| (0.6..0.6 + reach).contains(&x.y.abs()))
            .map(|(_, t)| *t),
    )
}

#[test]
fn a_cold_wall_that_conducts_cools_the_air_beside_it_and_an_insulating_one_does_not() {
    let spacing = FireSettings::default().rest_spacing();
    let conducting = beside_cold_wall(create_app(FireSettings::default()), true);
    let insulating = beside_cold_wall(create_app(FireSettings::default()), false);
    let (cooled, farther) = (
        mean_within(&conducting, spacing),
        mean_within(&conducting, 4.0 * spacing),
    );
    let insulated = mean_within(&insulating, spacing);
    println!(
        "air by a 0 °C wall in 25 °C air: {cooled:.2} °C when it conducts ({farther:.2} °C \
         averaged over four spacings), {insulated:.2} °C when it insulates"
    );
    assert!(
        cooled < 24.0,
        "the conducting wall cools the air beside it: {cooled} °C"
    );
    assert!(
        farther > cooled,
        "the air nearest the wall is coldest: {farther} °C"
    );
    assert!(
        (insulated - 25.0).abs() < 1e-3,
        "an insulating wall exchanges no heat: {insulated} °C"
    );
}

#[test]
fn a_cold_wall_cools_the_air_beside_it_on_the_gpu_as_on_the_cpu() {
    let spacing = FireSettings::default().rest_spacing();
    let cpu = mean_within(
        &beside_cold_wall(create_app(FireSettings::default()), true),
        spacing,
    );
    let Some(app) = create_gpu_app(FireSettings::default()) else {
        return;
    };
    let gpu = mean_within(&beside_cold_wall(app, true), spacing);
    println!("air by a 0 °C wall after 2 s: {gpu:.3} °C on the GPU, {cpu:.3} °C on the CPU");
    assert!(gpu < 24.0, "the wall cools the air on the GPU: {gpu} °C");
    assert!(
        (gpu - cpu).abs() < 0.05 * (25.0 - cpu),
        "GPU {gpu} °C against CPU {cpu} °C"
    );
}
