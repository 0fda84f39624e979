//! The candle preset at three resolutions spanning 8× in particle count
//! ([`FireSettings::with_spacing`]) under one steady cross-wind: its mean height, width and
//! tilt, in metres and degrees, and what a step costs. Minutes of work at the finest spacing
//! (the GPU test took 35 minutes on Mesa 22.3's lavapipe, 10 on Mesa 25's), so ignored by
//! default:
//! `cargo test --test integration convergence -- --ignored --nocapture --test-threads 1`. The
//! CI-sized variant compares the two coarser resolutions (2× in count) on the CPU.

use crate::common::{create_app, create_gpu_app, mean};
use bevy::prelude::*;
use bevy_sph_fire::prelude::*;
use std::time::Instant;

/// One resolution's flame, averaged over the sampled frames.
struct Flame {
    particles: u32,
    flame_particles: f32,
    height: f32,
    width: f32,
    tilt: f32,
    seconds_per_step: f64,
}

/// The candle preset at `spacing_ratio` times its own spacing in its open box, sampled for
/// half a second after 0.6 s of warm-up (its flame forms in about half a second) in a 1 m/s² wind. The height and width are the extents of the flame particles'
/// own volumes, one spacing more than the extents of their centres: the centres of a
/// coarser fire sit further inside the region it fills.
fn candle_flame(spacing_ratio: f32, on_gpu: bool) -> Option<Flame> {
    let preset = FirePreset::Candle;
    let base = preset.settings();
    let settings = base.with_spacing(base.rest_spacing() * spacing_ratio);
    let spacing = settings.rest_spacing();
    let mut app = if on_gpu {
        create_gpu_app(settings.clone())?
    } else {
        create_app(settings.clone())
    };
    crate::common::set_frame_time(&mut app, 1.0 / 60.0);
    let (wick, wick_size) = preset.heat_source();
    let budget = (preset.volume_size() / spacing).ceil().element_product();
    let volume = app
        .world_mut()
        .spawn(FireVolume {
            particle_budget: budget as u32 + 1,
            ..preset.volume()
        })
        .id();
    app.world_mut().spawn((
        HeatSource::new(wick_size),
        Transform::from_translation(wick),
    ));
    app.insert_resource(Wind::steady(Vec3::X * 1.0));
    for _ in 0..36 {
        app.update();
    }
    let steps_before = app.world().get::<FireClock>(volume).unwrap().total_steps();
    let started = Instant::now();
    let mut samples = Vec::new();
    for _ in 0..30 {
        app.update();
        samples.push(*app.world().get::<FireStats>(volume).unwrap());
    }
    let steps = app.world().get::<FireClock>(volume).unwrap().total_steps() - steps_before;
    let lit: Vec<&FireStats> = samples.iter().filter(|s| s.is_lit()).collect();
    Some(Flame {
        particles: samples[0].particles,
        flame_particles: mean(lit.iter().map(|s| s.flame_particles as f32)),
        height: mean(lit.iter().map(|s| s.size().y + spacing)),
        width: mean(lit.iter().map(|s| s.size().x.max(s.size().z) + spacing)),
        tilt: mean(lit.iter().map(|s| {
            let d = s.centroid - wick;
            d.x.atan2(d.y).to_degrees()
        })),
        seconds_per_step: started.elapsed().as_secs_f64() / steps.max(1) as f64,
    })
}

/// The candle's spacing at each resolution, over the preset's: 1×, 2× and 8× its particles.
const SPACING_RATIOS: [f32; 3] = [1.0, 0.79, 0.5];

/// Burns the candle at each of `ratios` times its spacing (the coarsest first) and checks that
/// each finer flame's height, width and tilt are within 15 % of the coarsest's.
fn check_convergence(on_gpu: bool, ratios: &[f32]) {
    let backend = if on_gpu { "GPU" } else { "CPU" };
    let mut rows: Vec<Flame> = Vec::new();
    for &ratio in ratios {
        let Some(row) = candle_flame(ratio, on_gpu) else {
            return;
        };
        println!(
            "{backend} spacing × {ratio}: {} particles, {:.0} flame particles, height {:.2} mm, \
             width {:.2} mm, tilt {:.1}°, {:.2} ms per step",
            row.particles,
            row.flame_particles,
            row.height * 1e3,
            row.width * 1e3,
            row.tilt,
            row.seconds_per_step * 1e3,
        );
        rows.push(row);
    }
    let coarse = &rows[0];
    for row in &rows[1..] {
        let n = row.particles;
        for (name, value, reference) in [
            ("height", row.height, coarse.height),
            ("width", row.width, coarse.width),
            ("tilt", row.tilt, coarse.tilt),
        ] {
            assert!(
                (value / reference - 1.0).abs() < 0.15,
                "{backend}, {n} particles: {name} {value} against {reference} at the coarsest"
            );
        }
    }
}

#[test]
#[ignore = "minutes at the finest spacing; run with --ignored"]
fn the_candle_burns_the_same_flame_at_three_resolutions_on_the_cpu() {
    check_convergence(false, &SPACING_RATIOS);
}

#[test]
fn the_candle_burns_the_same_flame_at_twice_the_particles_on_the_cpu() {
    check_convergence(false, &SPACING_RATIOS[..2]);
}

#[test]
#[ignore = "10 minutes on Mesa 25's lavapipe, 35 on Mesa 22.3's; run with --ignored"]
fn the_candle_burns_the_same_flame_at_three_resolutions_on_the_gpu() {
    check_convergence(true, &SPACING_RATIOS);
}
