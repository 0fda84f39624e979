//! The same fire at three resolutions spanning 8× in particle count
//! ([`FireSettings::with_spacing`]) under one steady cross-wind: its mean height, width and
//! tilt, in metres and degrees. Minutes of work at the finest spacing, so ignored by default:
//! `cargo test --release --test integration convergence -- --ignored --nocapture`.

use crate::common::{create_app, create_gpu_app, mean};
use bevy::prelude::*;
use bevy_sph_fire::prelude::*;

/// Mean flame height, width (m) and tilt (degrees from upright) of the torch preset at
/// `spacing_ratio` times its own spacing, over 5 s after 4 s of warm-up, in a 1 m/s² wind.
fn torch_flame(spacing_ratio: f32, on_gpu: bool) -> Option<(u32, f32, f32, f32, f32)> {
    let preset = FirePreset::Torch;
    let base = preset.settings();
    let settings = base.with_spacing(base.rest_spacing() * spacing_ratio);
    let mut app = if on_gpu {
        create_gpu_app(settings.clone())?
    } else {
        create_app(settings.clone())
    };
    crate::common::set_frame_time(&mut app, 1.0 / 60.0);
    let (wick, wick_size) = preset.heat_source();
    let budget = (preset.volume_size() / settings.rest_spacing())
        .ceil()
        .element_product();
    let volume = app
        .world_mut()
        .spawn(FireVolume::new(preset.volume_size(), budget as u32 + 1))
        .id();
    app.world_mut().spawn((
        HeatSource::new(wick_size),
        Transform::from_translation(wick),
    ));
    app.insert_resource(Wind::steady(Vec3::X * 1.0));
    for _ in 0..240 {
        app.update();
    }
    let mut samples = Vec::new();
    for _ in 0..300 {
        app.update();
        samples.push(*app.world().get::<FireStats>(volume).unwrap());
    }
    let lit: Vec<&FireStats> = samples.iter().filter(|s| s.is_lit()).collect();
    let height = mean(lit.iter().map(|s| s.size().y));
    let width = mean(lit.iter().map(|s| s.size().x.max(s.size().z)));
    let tilt = mean(lit.iter().map(|s| {
        let d = s.centroid - wick;
        d.x.atan2(d.y).to_degrees()
    }));
    let flame = mean(lit.iter().map(|s| s.flame_particles as f32));
    Some((samples[0].particles, flame, height, width, tilt))
}

fn check_convergence(on_gpu: bool) {
    let mut rows = Vec::new();
    for ratio in [1.0, 0.79, 0.5] {
        let Some(row) = torch_flame(ratio, on_gpu) else {
            return;
        };
        println!(
            "{} spacing × {ratio}: {} particles, {:.0} flame particles, height {:.3} m, width \
             {:.3} m, tilt {:.1}°",
            if on_gpu { "GPU" } else { "CPU" },
            row.0,
            row.1,
            row.2,
            row.3,
            row.4
        );
        rows.push(row);
    }
    let (_, _, h, w, t) = rows[0];
    for &(n, _, height, width, tilt) in &rows[1..] {
        assert!(
            (height / h - 1.0).abs() < 0.15,
            "{n} particles: height {height} vs {h}"
        );
        assert!(
            (width / w - 1.0).abs() < 0.15,
            "{n} particles: width {width} vs {w}"
        );
        assert!(
            (tilt / t - 1.0).abs() < 0.15,
            "{n} particles: tilt {tilt} vs {t}"
        );
    }
}

#[test]
#[ignore = "minutes at the finest spacing; run with --ignored"]
fn the_torch_burns_the_same_flame_at_three_resolutions_on_the_cpu() {
    check_convergence(false);
}

#[test]
#[ignore = "many minutes on lavapipe; run with --ignored"]
fn the_torch_burns_the_same_flame_at_three_resolutions_on_the_gpu() {
    check_convergence(true);
}
