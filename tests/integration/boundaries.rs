//! Open faces ([`VolumeBoundary::Open`]) as whole scenes on both backends: while bench 2's
//! flame burns, the air coming in at the bottom is ambient air, not the flame's own hot air
//! coming round again (as it does in a periodic box), and the particle count never changes.
//!
//! `cargo test --test integration boundaries -- --nocapture` prints the temperatures.

use crate::common::{Scene, bench_scene_in, create_app, create_gpu_app, mean, read_particles};
use bevy::prelude::*;
use bevy_sph_fire::paper::TestBench;
use bevy_sph_fire::prelude::*;

/// The bench-2 scene with `boundary` on `app`.
fn scene(app: App, boundary: VolumeBoundary) -> Scene {
    let mut scene = bench_scene_in(app, TestBench::Bench2);
    let volume = FireVolume::for_bench(TestBench::Bench2).with_boundary(boundary);
    scene
        .app
        .world_mut()
        .entity_mut(scene.volume)
        .insert(volume);
    scene
}

/// Mean and highest temperature of the particles in the bottom spacing of the box, the air
/// that has just come in through the bottom face (or round from the top, in a periodic box).
fn inflow_temperature(positions_and_temperatures: impl Iterator<Item = (Vec3, f32)>) -> (f32, f32) {
    let bench = TestBench::Bench2;
    let floor = -0.5 * bench.volume_size().y + FireSettings::default().rest_spacing();
    let inflow: Vec<f32> = positions_and_temperatures
        .filter(|(x, _)| x.y < floor)
        .map(|(_, t)| t)
        .collect();
    (
        mean(inflow.iter().copied()),
        inflow.iter().copied().fold(f32::MIN, f32::max),
    )
}

/// The mean and hottest inflow temperature over 2 s after 6 s of burning, sampled every 0.3 s
/// on the CPU, and the particle count at the end.
fn cpu_inflow(boundary: VolumeBoundary) -> ((f32, f32), u32) {
    let mut scene = scene(create_app(FireSettings::default()), boundary);
    scene.run_seconds(6.0);
    let mut temperatures = Vec::new();
    for _ in 0..7 {
        scene.run_seconds(0.3);
        assert!(scene.stats().is_lit(), "the flame burns");
        let p = scene.simulation().solver().particles();
        temperatures.push(inflow_temperature(
            p.positions
                .iter()
                .copied()
                .zip(p.temperatures.iter().copied()),
        ));
    }
    (summarise(&temperatures), scene.stats().particles)
}

/// The mean of the means and the highest of the highs.
fn summarise(samples: &[(f32, f32)]) -> (f32, f32) {
    (
        mean(samples.iter().map(|s| s.0)),
        samples.iter().map(|s| s.1).fold(f32::MIN, f32::max),
    )
}

/// The inflow of an open volume, (mean, hottest), is ambient air.
fn check_inflow(open: (f32, f32), ambient: f32) {
    assert!(
        (open.0 - ambient).abs() < 5.0,
        "the inflow is ambient air: {} °C",
        open.0
    );
    // Fresh air warms a little from the hot air across the face it came in at, no more.
    assert!(
        open.1 < ambient + 10.0,
        "no hot air comes round: {} °C",
        open.1
    );
}

#[test]
fn air_entering_an_open_volume_is_ambient_while_the_flame_burns_on_the_cpu() {
    let ambient = FireSettings::default().ambient_temperature;
    let (periodic, _) = cpu_inflow(VolumeBoundary::Periodic);
    let (open, count) = cpu_inflow(VolumeBoundary::Open);
    println!(
        "CPU: air in the bottom layer at {:.1} °C (hottest {:.1}) with open faces, {:.1} °C \
         (hottest {:.1}) periodic; ambient {ambient} °C",
        open.0, open.1, periodic.0, periodic.1
    );
    check_inflow(open, ambient);
    assert!(
        periodic.1 > ambient + 10.0,
        "a periodic box does bring hot air round, so the check can fail: {} °C",
        periodic.1
    );
    assert_eq!(count, 2904, "no particle is lost or made");
}

#[test]
fn air_entering_an_open_volume_is_ambient_while_the_flame_burns_on_the_gpu() {
    let settings = FireSettings::default();
    let ambient = settings.ambient_temperature;
    let dt = settings.time_step;
    let Some(app) = create_gpu_app(settings) else {
        return;
    };
    let mut scene = scene(app, VolumeBoundary::Open);
    scene.run_seconds(6.0);
    let mut temperatures = Vec::new();
    let mut counts = Vec::new();
    let mut steps = 0;
    for _ in 0..4 {
        scene.run_seconds(0.5);
        steps += (0.5 / dt).round() as u64;
        let readback = read_particles(&mut scene.app, scene.volume, (6.0 / dt) as u64 + steps);
        counts.push(readback.particles.len());
        temperatures.push(inflow_temperature(
            readback
                .particles
                .iter()
                .map(|p| (p.position(), p.temperature)),
        ));
    }
    assert!(scene.stats().is_lit(), "the flame burns");
    let open = summarise(&temperatures);
    println!(
        "GPU: air in the bottom layer at {:.1} °C (hottest {:.1}) with open faces; ambient \
         {ambient} °C",
        open.0, open.1
    );
    check_inflow(open, ambient);
    assert!(counts.iter().all(|&n| n == 2904), "{counts:?}");
}

/// Mean density of the particles within a spacing of an x face, of a y face and well inside,
/// for bench 2's box at rest.
fn face_densities(positions_and_densities: &[(Vec3, f32)]) -> (f32, f32, f32) {
    let bench = TestBench::Bench2;
    let half = 0.5 * bench.volume_size();
    let spacing = FireSettings::default().rest_spacing();
    let near = |v: f32, h: f32| v.abs() > h - spacing;
    let of = |keep: &dyn Fn(Vec3) -> bool| {
        mean(
            positions_and_densities
                .iter()
                .filter(|(x, _)| keep(*x))
                .map(|(_, d)| *d),
        )
    };
    (
        of(&|x| near(x.x, half.x)),
        of(&|x| near(x.y, half.y)),
        of(&|x| (x.abs() - half).max_element() < -3.0 * spacing),
    )
}

fn check_face_densities(backend: &str, (x_face, y_face, inside): (f32, f32, f32)) {
    println!(
        "{backend}, open top and bottom: density {x_face:.4} at a periodic face, {y_face:.4} at \
         an open face, {inside:.4} inside"
    );
    for (name, value) in [("periodic", x_face), ("open", y_face)] {
        assert!(
            (value / inside - 1.0).abs() < 0.005,
            "{backend}: at the {name} face {value} against {inside} inside"
        );
    }
}

/// Faces of both kinds in one box: air at rest next to a periodic face and next to an open
/// one has the density of the air inside it.
#[test]
fn at_rest_the_air_at_periodic_and_open_faces_has_the_inside_density_on_the_cpu_and_gpu() {
    let settings = FireSettings::default();
    let boundary = VolumeBoundary::OpenAlong(BVec3::new(false, true, false));
    let mut cpu = create_app(settings.clone());
    let volume = cpu
        .world_mut()
        .spawn(FireVolume::for_bench(TestBench::Bench2).with_boundary(boundary))
        .id();
    // The first frame fills the volume, the second steps it once.
    cpu.update();
    cpu.update();
    let p = cpu
        .world()
        .get::<bevy_sph_fire::CpuSimulation>(volume)
        .unwrap()
        .solver()
        .particles()
        .clone();
    let pairs: Vec<(Vec3, f32)> = p.positions.iter().copied().zip(p.densities).collect();
    check_face_densities("CPU", face_densities(&pairs));

    let Some(mut gpu) = create_gpu_app(settings) else {
        return;
    };
    let volume = gpu
        .world_mut()
        .spawn(FireVolume::for_bench(TestBench::Bench2).with_boundary(boundary))
        .id();
    crate::common::settle(&mut gpu, 3);
    crate::common::set_frame_time(&mut gpu, FireSettings::default().time_step);
    gpu.update();
    let readback = read_particles(&mut gpu, volume, 1);
    // The sorted copy holds the densities of the step's start, the rest state.
    let pairs: Vec<(Vec3, f32)> = readback
        .sorted
        .iter()
        .map(|p| (p.position(), p.density))
        .collect();
    check_face_densities("GPU", face_densities(&pairs));
}
