//! The paper's Table 1 benches as whole scenes, each checked for what §4 says it does:
//! bench 1 is too slow to form a flame column, bench 2 forms a candle flame by about t = 8 s
//! that bends and lengthens under a cross-wind rising to 30 m/s², bench 4 jitters, and
//! benches 3 and 5 misbehave (§4.3).
//!
//! `cargo test --test integration benches -- --nocapture` prints every figure.

use crate::common::{Scene, bench_scene, mean};
use bevy::prelude::*;
use bevy_sph_fire::prelude::*;

/// What one bench does over a window of time, in units of its own heat source's size
/// where a length, so benches of different spacings compare.
#[derive(Debug)]
struct Outcome {
    /// Mean flame height (bounding box, vertical) over the wick's size.
    height: f32,
    /// Mean flame width (bounding box, widest horizontal) over the wick's size.
    width: f32,
    /// Mean flame particles.
    flame: f32,
    /// RMS over every particle of its velocity minus its neighbours' mean velocity, m/s: the
    /// part of the motion no flow explains.
    jitter: f32,
    /// Mean speed of the flame particles over the bench's CFL speed limit.
    flame_speed: f32,
}

/// The RMS difference between each particle's velocity and its neighbours' mean.
fn jitter(scene: &Scene) -> f32 {
    let solver = scene.simulation().solver();
    let u = &solver.particles().velocities;
    let neighbors = solver.neighbors();
    let squares = (0..u.len()).map(|i| {
        let around = neighbors.of(i);
        let local = around.iter().map(|n| u[n.index as usize]).sum::<Vec3>() / around.len() as f32;
        (u[i] - local).length_squared()
    });
    mean(squares).sqrt()
}

/// Runs `bench` for `warm_up` seconds, then samples it every 0.3 s for `window` seconds.
fn outcome(bench: TestBench, warm_up: f32, window: f32) -> Outcome {
    let mut scene = bench_scene(bench);
    scene.run_seconds(warm_up);
    let wick = bench.heat_source().1.x;
    let limit = bench.settings().max_speed();
    let threshold = bench.settings().flame_threshold;
    let mut samples = Vec::new();
    for _ in 0..(window / 0.3).round() as u32 {
        scene.run_seconds(0.3);
        let s = scene.stats();
        let p = scene.simulation().solver().particles();
        let speed = mean(
            (0..p.len())
                .filter(|&i| p.temperatures[i] > threshold)
                .map(|i| p.velocities[i].length()),
        );
        samples.push((
            s.size().y / wick,
            s.size().x.max(s.size().z) / wick,
            s.flame_particles as f32,
            jitter(&scene),
            speed / limit,
        ));
    }
    let of = |f: fn(&(f32, f32, f32, f32, f32)) -> f32| mean(samples.iter().map(f));
    let outcome = Outcome {
        height: of(|s| s.0),
        width: of(|s| s.1),
        flame: of(|s| s.2),
        jitter: of(|s| s.3),
        flame_speed: of(|s| s.4),
    };
    println!(
        "{bench:?} from {warm_up} s to {} s: {outcome:?}",
        warm_up + window
    );
    outcome
}

#[test]
fn bench_1_is_too_slow_to_form_a_flame_column_where_bench_2_forms_one() {
    let slow = outcome(TestBench::Bench1, 6.0, 3.0);
    let candle = outcome(TestBench::Bench2, 6.0, 3.0);
    // A column is a flame at least twice as tall as its source; bench 1's heat does not
    // get that far before it diffuses away.
    assert!(
        candle.height > 2.0 && candle.flame > 20.0,
        "bench 2 forms a column: {candle:?}"
    );
    assert!(
        slow.height < 0.6 * candle.height,
        "bench 1 is too slow to: {slow:?} against {candle:?}"
    );
}

#[test]
fn bench_4_jitters_far_more_than_bench_2() {
    let stiff = outcome(TestBench::Bench4, 3.0, 1.5);
    let candle = outcome(TestBench::Bench2, 3.0, 1.5);
    assert!(
        stiff.jitter > 3.0 * candle.jitter,
        "velocity noise {} against bench 2's {}",
        stiff.jitter,
        candle.jitter
    );
}

#[test]
fn bench_3_with_a_very_low_mass_shoots_its_flame_at_the_speed_limit() {
    let light = outcome(TestBench::Bench3, 3.0, 1.5);
    let candle = outcome(TestBench::Bench2, 3.0, 1.5);
    assert!(
        light.flame_speed > 0.8 && light.flame_speed > 2.0 * candle.flame_speed,
        "flame speed over the limit {} against bench 2's {}",
        light.flame_speed,
        candle.flame_speed
    );
}

#[test]
fn bench_5_with_a_high_rest_density_loses_the_candle_shape() {
    let dense = outcome(TestBench::Bench5, 6.0, 3.0);
    let candle = outcome(TestBench::Bench2, 6.0, 3.0);
    let aspect = |o: &Outcome| o.height / o.width;
    assert!(
        aspect(&dense) < 0.7 * aspect(&candle),
        "height over width {} against bench 2's {}",
        aspect(&dense),
        aspect(&candle)
    );
}

/// The spread of flame particles around the flame's axis (RMS horizontal distance) in the
/// lowest and highest third of the flame.
fn base_and_tip_widths(scene: &Scene) -> Option<(f32, f32)> {
    let p = scene.simulation().solver().particles();
    let flame: Vec<Vec3> = p
        .positions
        .iter()
        .zip(&p.temperatures)
        .filter(|(_, t)| **t > 800.0)
        .map(|(x, _)| *x)
        .collect();
    if flame.len() < 10 {
        return None;
    }
    let axis = mean(flame.iter().map(|x| x.x));
    let axis_z = mean(flame.iter().map(|x| x.z));
    let (lo, hi) = flame.iter().fold((f32::MAX, f32::MIN), |(lo, hi), x| {
        (lo.min(x.y), hi.max(x.y))
    });
    let third = (hi - lo) / 3.0;
    let rms = |band: &dyn Fn(f32) -> bool| {
        let r2: Vec<f32> = flame
            .iter()
            .filter(|x| band(x.y))
            .map(|x| (x.x - axis).powi(2) + (x.z - axis_z).powi(2))
            .collect();
        mean(r2).sqrt()
    };
    Some((rms(&|y| y < lo + third), rms(&|y| y > hi - third)))
}

#[test]
fn bench_2_forms_a_candle_flame_by_eight_seconds_taller_than_wide_and_pointed() {
    let mut scene = bench_scene(TestBench::Bench2);
    scene.run_seconds(2.0);
    let mut heights = Vec::new();
    let mut widths = Vec::new();
    let mut counts = Vec::new();
    let mut base = Vec::new();
    let mut tip = Vec::new();
    // From t = 2 s to t = 8 s.
    for _ in 0..20 {
        scene.run_seconds(0.3);
        let s = scene.stats();
        assert!(s.is_lit(), "the flame never goes out");
        let size = s.size();
        heights.push(size.y);
        widths.push(size.x.max(size.z));
        counts.push(s.flame_particles as f32);
        if let Some((b, t)) = base_and_tip_widths(&scene) {
            base.push(b);
            tip.push(t);
        }
    }
    let (h, w) = (mean(heights.iter().copied()), mean(widths.iter().copied()));
    let n = mean(counts.iter().copied());
    let flicker = (mean(counts.iter().map(|c| (c - n).powi(2)))).sqrt() / n;
    let (b, t) = (mean(base.iter().copied()), mean(tip.iter().copied()));
    println!(
        "bench 2 flame from 2 s to 8 s: height {h:.2}, width {w:.2} (ratio {:.2}), \
         base RMS radius {b:.3}, tip RMS radius {t:.3}, {n:.0} flame particles ± {:.0} %",
        h / w,
        flicker * 100.0
    );
    assert!(h > 1.5 * w, "taller than wide: {h} vs {w}");
    assert!(t < b, "narrower at the tip: {t} vs {b}");
    assert!(flicker > 0.01, "it flickers");
    assert!(flicker < 0.5, "but stays stable");
}

#[test]
fn bench_2_bends_and_lengthens_under_a_cross_wind_rising_to_30() {
    let mut scene = bench_scene(TestBench::Bench2);
    scene.run_seconds(6.0);
    let wick = scene.wick;
    // The flame's reach: the farthest corner of its bounding box from the wick.
    let reach = |s: &FireStats| (s.max - wick).length().max((s.min - wick).length());
    let upright = scene.sample(1.5);
    // A wind from −x rising steadily to 30 m/s² over 3 s, held for 1.5 s (Figure 4c).
    scene
        .app
        .world_mut()
        .write_message(WindGust::new(Vec3::X, 30.0).with_envelope(3.0, 1.5, 0.5));
    let blown = scene.sample(4.5);
    let strong = &blown[(3.0 / 0.03) as usize..];
    let (x0, x1) = (
        mean(upright.iter().map(|s| s.centroid.x - wick.x)),
        mean(strong.iter().map(|s| s.centroid.x - wick.x)),
    );
    let (r0, r1) = (
        mean(upright.iter().map(reach)),
        mean(strong.iter().map(reach)),
    );
    println!(
        "bench 2 under a cross-wind of 30 m/s²: centroid {x0:.2} → {x1:.2} downwind of the \
         wick, reach {r0:.2} → {r1:.2}"
    );
    assert!(x1 > x0 + 0.5, "it bends downwind: {x0} → {x1}");
    assert!(r1 > 1.1 * r0, "and grows longer: {r0} → {r1}");
}

#[path = "../support/soak.rs"]
mod soak;

/// The soak example's run, CI-sized: 1,000 CPU steps and 400 GPU steps a bench.
#[test]
fn every_bench_stays_finite_and_keeps_its_particles_over_a_short_soak() {
    for bench in TestBench::ALL {
        let cpu = soak::soak_cpu(bench, 1_000);
        println!("{cpu}");
        assert!(cpu.finite && cpu.particles.0 == cpu.particles.1, "{cpu}");
        let Some(app) = crate::common::create_gpu_app(bench.settings()) else {
            continue;
        };
        let gpu = soak::soak_gpu(app, bench, 400, |app, volume, steps| {
            crate::common::read_particles(app, volume, steps).particles
        });
        println!("{gpu}");
        assert!(gpu.finite && gpu.particles.0 == gpu.particles.1, "{gpu}");
        assert!(gpu.steps >= 400, "{gpu}");
    }
}
