//! The paper's Table 1 benches as whole scenes, each checked for what §4 says it does:
//! bench 1 is too slow to form a flame column, bench 2 forms a candle flame by about t = 8 s
//! that bends and lengthens under a cross-wind rising to 30 m/s², bench 4 jitters, and
//! benches 3 and 5 misbehave (§4.3).
//!
//! `cargo test --test integration benches -- --nocapture` prints every figure.

use crate::common::{Scene, bench_scene, mean};
use bevy::prelude::*;
use bevy_sph_fire::paper::TestBench;
use bevy_sph_fire::prelude::*;

/// What one bench does over a window of time, in units of its own heat source's size
/// where a length, so benches of different spacings compare.
#[derive(Debug)]
struct Outcome {
    /// Mean flame height (bounding box, vertical) over the wick's size.
    height: f32,
    /// Mean flame particles.
    flame: f32,
    /// RMS over every particle of the second difference of its velocity over two steps,
    /// `u(t+2Δt) − 2u(t+Δt) + u(t)`, m/s: motion that flips direction from step to step.
    jitter: f32,
    /// Mean fraction of the flame particles held at the speed limit (within 1 % of it).
    pinned: f32,
}

/// The RMS second difference in time of every particle's velocity over the next two steps.
fn jitter(scene: &mut Scene) -> f32 {
    let velocities = |scene: &Scene| scene.simulation().solver().particles().velocities.clone();
    let u0 = velocities(scene);
    scene.app.update();
    let u1 = velocities(scene);
    scene.app.update();
    let u2 = velocities(scene);
    mean((0..u0.len()).map(|i| (u2[i] - 2.0 * u1[i] + u0[i]).length_squared())).sqrt()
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
        let speeds: Vec<f32> = {
            let p = scene.simulation().solver().particles();
            (0..p.len())
                .filter(|&i| p.temperatures[i] > threshold)
                .map(|i| p.velocities[i].length() / limit)
                .collect()
        };
        samples.push((
            s.size().y / wick,
            s.flame_particles as f32,
            jitter(&mut scene),
            mean(speeds.iter().map(|&u| if u > 0.99 { 1.0 } else { 0.0 })),
        ));
    }
    let of = |f: fn(&(f32, f32, f32, f32)) -> f32| mean(samples.iter().map(f));
    let outcome = Outcome {
        height: of(|s| s.0),
        flame: of(|s| s.1),
        jitter: of(|s| s.2),
        pinned: of(|s| s.3),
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

/// Bench 4's speed of sound `√80 ≈ 8.9 m/s` crosses Table 1's smoothing length (0.75
/// spacings, 0.30 m) in 1.1 steps, so the step no longer resolves its pressure waves and every
/// particle's velocity flips from step to step: measured, an RMS second difference 124 times
/// bench 2's (2.71 against 0.022 m/s from 3 s to 4.5 s), whose `√10` takes 3.1 steps. Ruled
/// out on the way, each as a throwaway change: with the default fire's 1.2 spacings bench 4's
/// noise is 1.3 times bench 2's (1.7 at 0.9 and 1.0 spacings), and this solver's own limit
/// there is near `k = 240`; with no background pressure (eq. 9 as printed) it was 2.0 times and
/// bench 2's flame halved; eq. (3)'s derivative as printed (inner branch `3q(−1 + 3q/2)`, which
/// turns the pressure gradient attractive for `2/3 < q < 1`) made every bench jitter, bench 2
/// as well (1.8 m/s), and shrank its flame to 1.7 wick sizes.
#[test]
fn bench_4_jitters_far_more_than_bench_2() {
    let stiff = outcome(TestBench::Bench4, 3.0, 1.5);
    let candle = outcome(TestBench::Bench2, 3.0, 1.5);
    // 124 times measured; a bench 4 whose step resolved its sound (the default kernel's
    // 1.2 spacings) is 1.3 times: half the measured ratio is far past any fire that does not
    // jitter.
    assert!(
        stiff.jitter > 60.0 * candle.jitter,
        "velocity noise {} against bench 2's {}",
        stiff.jitter,
        candle.jitter
    );
}

/// §4.3 shows benches 3 and 5 in figures this text does not carry; what they do in this
/// mapping is what a model "not behaving as intended" looks like numerically: the flame is no
/// longer carried by the flow but pinned at the CFL clamp, almost every flame particle at the
/// speed limit (bench 3's buoyancy `g/m` is 25 times bench 2's; bench 5's limit is half as
/// fast). Measured: bench 3 holds all of its flame there and bench 5 93 %, bench 2 none from
/// 3 s to 4.5 s and 10 % from 6 s to 9 s.
#[test]
fn bench_3_with_a_very_low_mass_shoots_its_flame_at_the_speed_limit() {
    let light = outcome(TestBench::Bench3, 3.0, 1.5);
    let candle = outcome(TestBench::Bench2, 3.0, 1.5);
    assert!(
        light.pinned > 0.8 && candle.pinned < 0.3,
        "{light:?} against bench 2's {candle:?}"
    );
}

#[test]
fn bench_5_with_a_high_rest_density_pins_its_flame_at_the_speed_limit() {
    let dense = outcome(TestBench::Bench5, 6.0, 3.0);
    let candle = outcome(TestBench::Bench2, 6.0, 3.0);
    assert!(
        dense.pinned > 0.8 && candle.pinned < 0.3,
        "{dense:?} against bench 2's {candle:?}"
    );
    // And, held at the clamp, it stretches far past bench 2's flame.
    assert!(
        dense.height > 1.2 * candle.height,
        "{dense:?} against {candle:?}"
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
    // 3.8 : 1 measured; a flame that spreads into a ball or a sheet is nearer 1 : 1.
    assert!(h > 3.0 * w, "taller than wide: {h} vs {w}");
    assert!(t < b, "narrower at the tip: {t} vs {b}");
    assert!(flicker > 0.01, "it flickers");
    assert!(flicker < 0.5, "but stays stable");
}

/// The flame's length: the farthest flame particle from the wick, through periodic faces.
fn flame_length(scene: &Scene) -> f32 {
    let solver = scene.simulation().solver();
    let p = solver.particles();
    (0..p.len())
        .filter(|&i| p.temperatures[i] > 800.0)
        .map(|i| solver.domain().offset(p.positions[i], scene.wick).length())
        .fold(0.0, f32::max)
}

#[test]
fn bench_2_bends_and_lengthens_under_a_cross_wind_rising_to_30() {
    // Three times as wide as the bench's own box, so that a flame lying over in the wind is
    // not longer than half the box (where the periodic images would cut it short).
    let bench = TestBench::Bench2;
    let size = FireVolume::for_bench(bench).size * Vec3::new(3.0, 1.0, 1.0);
    let (wick, wick_size) = bench.heat_source();
    let mut scene = crate::common::scene_in(
        crate::common::create_app(bench.settings()),
        FireVolume::new(size, 3 * bench.settings().particle_count),
        wick,
        wick_size,
    );
    scene.run_seconds(6.0);
    let wick = scene.wick;
    let sample = |scene: &mut Scene, seconds: f32| {
        let mut samples = Vec::new();
        for _ in 0..(seconds / 0.03).round() as u32 {
            scene.app.update();
            samples.push((scene.stats().centroid - wick, flame_length(scene)));
        }
        samples
    };
    let upright = sample(&mut scene, 1.5);
    // A wind from −x rising steadily to 30 m/s² over 3 s, held for 1.5 s (Figure 4c).
    scene
        .app
        .world_mut()
        .write_message(WindGust::new(Vec3::X, 30.0).with_envelope(3.0, 1.5, 0.5));
    let blown = sample(&mut scene, 4.5);
    let strong = &blown[(3.0 / 0.03) as usize..];
    let lean = |s: &[(Vec3, f32)]| mean(s.iter().map(|(d, _)| d.x.atan2(d.y).to_degrees()));
    let length = |s: &[(Vec3, f32)]| mean(s.iter().map(|(_, l)| *l));
    let (a0, a1) = (lean(&upright), lean(strong));
    let (l0, l1) = (length(&upright), length(strong));
    println!(
        "bench 2 under a cross-wind of 30 m/s²: the centroid leans {a0:.0}° → {a1:.0}° from \
         upright, the flame's length {l0:.2} → {l1:.2} m"
    );
    // 75° measured: a flame merely nudged by the wind leans a few tens of degrees at most.
    assert!(a1 > a0 + 55.0, "it bends downwind: {a0}° → {a1}°");
    assert!(l1 > 1.1 * l0, "and grows longer: {l0} → {l1}");
}

#[path = "../support/soak.rs"]
mod soak;

/// The soak example's run, CI-sized: 300 CPU steps and 100 GPU steps a bench.
#[test]
fn every_bench_stays_finite_and_keeps_its_particles_over_a_short_soak_on_the_cpu_and_gpu() {
    for bench in TestBench::ALL {
        let cpu = soak::soak_cpu(bench, 300);
        println!("{cpu}");
        assert!(cpu.held(), "{cpu}");
        let Some(app) = crate::common::create_gpu_app(bench.settings()) else {
            continue;
        };
        let gpu = soak::soak_gpu(app, bench, 100, |app, volume, steps| {
            crate::common::read_particles(app, volume, steps)
        });
        println!("{gpu}");
        assert!(gpu.held(), "{gpu}");
        assert!(gpu.steps >= 100, "{gpu}");
    }
}

/// Flame clusters: flame particles joined when within one kernel support, through periodic
/// faces. More than one is a flame split into tongues.
fn flame_clusters(scene: &Scene, threshold: f32, support: f32) -> usize {
    let solver = scene.simulation().solver();
    let p = solver.particles();
    let flame: Vec<Vec3> = (0..p.len())
        .filter(|&i| p.temperatures[i] > threshold)
        .map(|i| p.positions[i])
        .collect();
    let mut label: Vec<usize> = (0..flame.len()).collect();
    fn root(label: &mut [usize], mut i: usize) -> usize {
        while label[i] != i {
            label[i] = label[label[i]];
            i = label[i];
        }
        i
    }
    for a in 0..flame.len() {
        for b in a + 1..flame.len() {
            if solver.domain().offset(flame[a], flame[b]).length() < support {
                let (ra, rb) = (root(&mut label, a), root(&mut label, b));
                label[ra] = rb;
            }
        }
    }
    (0..flame.len())
        .filter(|&i| root(&mut label, i) == i)
        .count()
}

/// Bench 2 at 0.3 of its size under real gravity (a campfire of the paper's parameters, as
/// the campfire preset was before it was described in SI units: confinement needs the paper's
/// compressible air, and the physical campfire's flame is a few dozen particles) with and
/// without vorticity confinement: its height's relative spread and how often (the share of
/// frames) the flame is split into tongues.
fn campfire_flicker(confinement: f32) -> (f32, f32, f32) {
    let scale = 0.3;
    let settings = FireSettings {
        vorticity_confinement: confinement,
        ..FireSettings::default().at_length_scale(scale)
    };
    let (wick, wick_size) = TestBench::Bench2.heat_source();
    let mut scene = crate::common::scene_in(
        crate::common::create_app(settings.clone()),
        FireVolume::new(
            TestBench::Bench2.volume_size() * scale,
            settings.particle_count,
        ),
        wick * scale,
        wick_size * scale,
    );
    scene.run_seconds(4.0);
    let mut heights = Vec::new();
    let mut split = 0;
    let frames = (4.0 / settings.time_step) as usize;
    for _ in 0..frames {
        scene.app.update();
        heights.push(scene.stats().size().y);
        if flame_clusters(&scene, settings.flame_threshold, settings.kernel_support()) > 1 {
            split += 1;
        }
    }
    let h = mean(heights.iter().copied());
    let spread = mean(heights.iter().map(|x| (x - h).powi(2))).sqrt() / h;
    (h, spread, split as f32 / frames as f32)
}

#[test]
fn vorticity_confinement_makes_the_campfire_flicker_and_split_into_tongues() {
    let (h0, spread0, split0) = campfire_flicker(0.0);
    let (h1, spread1, split1) = campfire_flicker(FirePreset::CAMPFIRE_CONFINEMENT);
    println!(
        "campfire over 4 s: without confinement height {h0:.2} m ± {:.0} %, split into tongues \
         in {:.0} % of frames; with ε = {} /s height {h1:.2} m ± {:.0} %, split in {:.0} %",
        100.0 * spread0,
        100.0 * split0,
        FirePreset::CAMPFIRE_CONFINEMENT,
        100.0 * spread1,
        100.0 * split1
    );
    assert!(
        spread1 > spread0 && split1 > split0,
        "more flicker and more tongues"
    );
}
