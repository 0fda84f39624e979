//! The paper's Table 1 benches as whole scenes: long runs stay finite, and bench 2 forms a
//! candle-shaped flame.

use crate::common::{bench_scene, mean};
use bevy::prelude::*;
use bevy_sph_fire::prelude::*;

/// Runs a bench for 2000 steps (60 s of simulated time for Δt = 0.03) and checks that every
/// particle stays finite and within the CFL speed limit.
fn stays_finite_over_two_thousand_steps(bench: TestBench) {
    let mut scene = bench_scene(bench);
    for _ in 0..2000 {
        scene.app.update();
    }
    {
        let stats = scene.stats();
        let max_speed = scene
            .simulation()
            .solver()
            .particles()
            .velocities
            .iter()
            .map(|u| u.length())
            .fold(0.0, f32::max);
        println!("{bench:?}: {stats:?}, fastest particle {max_speed:.2}");
        assert!(scene.all_finite(), "{bench:?}");
        assert!(
            max_speed <= bench.settings().max_speed() * 1.0001,
            "{bench:?} CFL clamp"
        );
        assert!(stats.max_temperature <= 2000.0 && stats.max_temperature >= 25.0);
    }
}

// One test per bench, so the test threads share the work.
#[test]
fn bench_1_stays_finite_over_two_thousand_steps() {
    stays_finite_over_two_thousand_steps(TestBench::Bench1);
}

#[test]
fn bench_2_stays_finite_over_two_thousand_steps() {
    stays_finite_over_two_thousand_steps(TestBench::Bench2);
}

#[test]
fn bench_3_stays_finite_over_two_thousand_steps() {
    stays_finite_over_two_thousand_steps(TestBench::Bench3);
}

#[test]
fn bench_4_stays_finite_over_two_thousand_steps() {
    stays_finite_over_two_thousand_steps(TestBench::Bench4);
}

#[test]
fn bench_5_stays_finite_over_two_thousand_steps() {
    stays_finite_over_two_thousand_steps(TestBench::Bench5);
}

/// The spread of flame particles around the flame's axis (RMS horizontal distance) in the
/// lowest and highest third of the flame.
fn base_and_tip_widths(scene: &crate::common::Scene) -> Option<(f32, f32)> {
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
fn bench_2_forms_a_candle_flame_taller_than_wide_and_pointed() {
    let mut scene = bench_scene(TestBench::Bench2);
    scene.run_seconds(4.0);
    let mut heights = Vec::new();
    let mut widths = Vec::new();
    let mut counts = Vec::new();
    let mut base = Vec::new();
    let mut tip = Vec::new();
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
        "bench 2 flame over 6 s: height {h:.2}, width {w:.2} (ratio {:.2}), \
         base RMS radius {b:.3}, tip RMS radius {t:.3}, {n:.0} flame particles ± {:.0} %",
        h / w,
        flicker * 100.0
    );
    assert!(h > 1.5 * w, "taller than wide: {h} vs {w}");
    assert!(t < b, "narrower at the tip: {t} vs {b}");
    assert!(flicker > 0.01, "it flickers");
    assert!(flicker < 0.5, "but stays stable");
}
