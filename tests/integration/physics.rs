//! Each term of the equations against the physics it stands for, at two spacings and two
//! time steps, on the CPU solver and on the GPU: a shear wave decays at `ν k²`, a temperature
//! wave at `κ k²`, a hot blob starts to rise at `g (T − T_0)/T` whatever the particle mass, and
//! hot gas expands to `T/T_0` of its cold volume.
//!
//! `cargo test --test integration physics -- --nocapture` prints the measured `ν` and `κ`
//! against the values set.

use crate::common::{create_gpu_app, mean_of_at_least, read_particles, set_frame_time, settle};
use bevy::prelude::*;
use bevy_sph_fire::prelude::*;
use bevy_sph_fire::sim::equations;
use bevy_sph_fire::sim::grid::Domain;
use bevy_sph_fire::sim::{FireSolver, Particles, lattice_fill};
use bevy_sph_fire::{FireParticleUpload, GpuParticle};
use std::f32::consts::TAU;

/// The periodic cube every case runs in.
const BOX: f32 = 1.2;
const VISCOSITY: f32 = 0.05;
const DIFFUSIVITY: f32 = 0.04;
/// The shear wave's speed amplitude and the temperature wave's amplitude.
const SHEAR: f32 = 0.1;
const HEAT: f32 = 200.0;
const AMBIENT: f32 = 25.0;
/// Pressure stiffness `k` of the wave and blob cases (see [`settings`]).
const PRESSURE: f32 = 0.0;

/// Air with only the terms under test switched on: no buoyancy unless asked, no drag or
/// cooling, and no pressure. (Under a pressure, a sheared lattice pushes back like an elastic
/// solid and hands some of the shear back: with `k = 1` and a background pressure the shear
/// wave read `ν` 18 % low on both backends, while `κ` stayed within 5 %.)
fn settings(spacing: f32, time_step: f32) -> FireSettings {
    let rest_density = 8.0;
    FireSettings {
        particle_count: 1728,
        particle_mass: rest_density * spacing.powi(3),
        particle_diameter: spacing,
        pressure_stiffness: PRESSURE,
        background_pressure: 0.5 * PRESSURE * rest_density,
        viscosity: VISCOSITY,
        thermal_diffusivity: DIFFUSIVITY,
        rest_density,
        ambient_temperature: AMBIENT,
        external_acceleration: Vec3::ZERO,
        gravity: Vec3::new(0.0, -9.81, 0.0),
        buoyancy_scale: 0.0,
        smoothing_length: bevy_sph_fire::settings::SMOOTHING_PER_SPACING * spacing,
        time_step,
        max_steps_per_frame: 4,
        heat_source_temperature: 2000.0,
        flame_threshold: 800.0,
        cooling_rate: 0.0,
        radiative_absorption: 0.0,
        thermal_expansion: 0.0,
        air_drag: 0.0,
        vorticity_confinement: 0.0,
        ..FireSettings::default()
    }
}

/// A lattice filling the box at `spacing`, with `state` giving each particle's velocity and
/// temperature from its position.
fn initial(spacing: f32, state: impl Fn(Vec3) -> (Vec3, f32)) -> Particles {
    let domain = Domain::periodic(Vec3::splat(BOX));
    let (positions, _) = lattice_fill(&domain, spacing, 1 << 20);
    let mut particles = Particles::at_rest(positions, AMBIENT);
    for i in 0..particles.len() {
        let (u, t) = state(particles.positions[i]);
        particles.velocities[i] = u;
        particles.temperatures[i] = t;
    }
    particles
}

/// Where a case ran and what it ended with.
struct Run {
    particles: Particles,
    /// Simulated seconds.
    elapsed: f32,
}

/// Steps `particles` for about `seconds` on the CPU solver.
fn run_on_cpu(settings: &FireSettings, particles: Particles, seconds: f32) -> Run {
    assert_eq!(settings.validate(), Ok(()));
    let mut solver = FireSolver::new(Domain::periodic(Vec3::splat(BOX)), particles);
    let params = settings.sph_params(settings.gravity, Vec3::ZERO);
    let steps = (seconds / settings.time_step).round() as u32 * settings.solver_steps_per_step();
    for _ in 0..steps {
        solver.step(&params, &settings.kernel(), &[], &[]);
    }
    Run {
        particles: solver.particles().clone(),
        elapsed: steps as f32 * settings.solver_step(),
    }
}

/// Steps `particles` for about `seconds` on the GPU (uploaded, then read back). `None`
/// only when GPU tests are skipped.
fn run_on_gpu(settings: &FireSettings, particles: &Particles, seconds: f32) -> Option<Run> {
    let mut app = create_gpu_app(settings.clone())?;
    let upload = GpuParticle::from_particles(particles);
    let volume = app
        .world_mut()
        .spawn((
            FireVolume::new(Vec3::splat(BOX), upload.len() as u32),
            FireParticleUpload::new(upload),
        ))
        .id();
    settle(&mut app, 3);
    let frames = (seconds / settings.time_step).round() as u32;
    set_frame_time(&mut app, settings.time_step);
    for _ in 0..frames {
        app.update();
    }
    set_frame_time(&mut app, 0.0);
    let readback = read_particles(
        &mut app,
        volume,
        frames as u64 * settings.solver_steps_per_step() as u64,
    );
    let gpu = &readback.particles;
    let mut particles = Particles::at_rest(gpu.iter().map(|p| p.position()).collect(), 0.0);
    for (i, p) in gpu.iter().enumerate() {
        particles.velocities[i] = p.velocity();
        particles.temperatures[i] = p.temperature;
        particles.densities[i] = p.density;
        particles.accelerations[i] = p.acceleration();
    }
    Some(Run {
        particles,
        elapsed: readback.steps as f32 * settings.solver_step(),
    })
}

/// The amplitude of the `sin(k y)` mode of `f` over the particles.
fn amplitude(particles: &Particles, f: impl Fn(usize) -> f32) -> f32 {
    let k = TAU / BOX;
    let sum: f32 = (0..particles.len())
        .map(|i| f(i) * (k * particles.positions[i].y).sin())
        .sum();
    2.0 * sum / particles.len() as f32
}

/// Measured viscosity and diffusivity of one case: a shear wave `u_x = U sin(k y)` and a
/// temperature wave `T = T_0 + ΔT sin(k y)` decay as `exp(−D k² t)`.
fn measure(case: &str, spacing: f32, time_step: f32, on_gpu: bool) -> Option<(f32, f32)> {
    let settings = settings(spacing, time_step);
    let k = TAU / BOX;
    let particles = initial(spacing, |p| {
        let wave = (k * p.y).sin();
        (Vec3::X * SHEAR * wave, AMBIENT + HEAT * wave)
    });
    let shear0 = amplitude(&particles, |i| particles.velocities[i].x);
    let heat0 = amplitude(&particles, |i| particles.temperatures[i] - AMBIENT);
    // About one e-folding of the shear wave.
    let seconds = 0.6;
    let run = if on_gpu {
        run_on_gpu(&settings, &particles, seconds)?
    } else {
        run_on_cpu(&settings, particles.clone(), seconds)
    };
    let p = &run.particles;
    let shear = amplitude(p, |i| p.velocities[i].x);
    let heat = amplitude(p, |i| p.temperatures[i] - AMBIENT);
    let rate = |a0: f32, a: f32| (a0 / a).ln() / (k * k * run.elapsed);
    let (nu, kappa) = (rate(shear0, shear), rate(heat0, heat));
    println!(
        "{case}: {} particles, spacing {spacing}, Δt {time_step} ({} substeps), {:.2} s: \
         ν {nu:.4} (set {VISCOSITY}, {:+.1} %), κ {kappa:.4} (set {DIFFUSIVITY}, {:+.1} %)",
        p.len(),
        settings.solver_steps_per_step(),
        run.elapsed,
        100.0 * (nu / VISCOSITY - 1.0),
        100.0 * (kappa / DIFFUSIVITY - 1.0),
    );
    Some((nu, kappa))
}

fn check_decay_rates(on_gpu: bool) {
    let backend = if on_gpu { "GPU" } else { "CPU" };
    for spacing in [0.1, 0.06] {
        for time_step in [0.02, 0.005] {
            let case = format!("{backend} waves");
            let Some((nu, kappa)) = measure(&case, spacing, time_step, on_gpu) else {
                return;
            };
            assert!(
                (nu / VISCOSITY - 1.0).abs() < 0.2,
                "{backend} spacing {spacing} Δt {time_step}: ν {nu} vs {VISCOSITY}"
            );
            assert!(
                (kappa / DIFFUSIVITY - 1.0).abs() < 0.2,
                "{backend} spacing {spacing} Δt {time_step}: κ {kappa} vs {DIFFUSIVITY}"
            );
        }
    }
}

#[test]
fn shear_and_temperature_waves_decay_at_the_set_viscosity_and_diffusivity_on_the_cpu() {
    check_decay_rates(false);
}

#[test]
fn shear_and_temperature_waves_decay_at_the_set_viscosity_and_diffusivity_on_the_gpu() {
    check_decay_rates(true);
}

/// The mean vertical acceleration of a hot blob's particles in their first step.
fn blob_acceleration(spacing: f32, on_gpu: bool) -> Option<f32> {
    let settings = FireSettings {
        buoyancy_scale: 1.0,
        thermal_diffusivity: 0.0,
        ..settings(spacing, 0.01)
    };
    let hot = 1000.0;
    let particles = initial(spacing, |p| {
        let t = if p.length() < 0.3 { hot } else { AMBIENT };
        (Vec3::ZERO, t)
    });
    let run = if on_gpu {
        run_on_gpu(&settings, &particles, settings.time_step)?
    } else {
        run_on_cpu(&settings, particles.clone(), settings.time_step)
    };
    let p = &run.particles;
    let lift: Vec<f32> = (0..p.len())
        .filter(|&i| p.temperatures[i] > hot - 1.0)
        .map(|i| p.accelerations[i].y)
        .collect();
    Some(lift.iter().sum::<f32>() / lift.len() as f32)
}

fn check_blob(on_gpu: bool) {
    let kelvin = |c: f32| c + 273.15;
    let expected = 9.81 * (kelvin(1000.0) - kelvin(AMBIENT)) / kelvin(1000.0);
    let Some(coarse) = blob_acceleration(0.1, on_gpu) else {
        return;
    };
    let Some(fine) = blob_acceleration(0.05, on_gpu) else {
        return;
    };
    println!(
        "hot blob on the {}: initial lift {coarse:.3} at spacing 0.1 (mass {}), {fine:.3} at \
         0.05 (mass {}); g (T − T0)/T = {expected:.3} m/s²",
        if on_gpu { "GPU" } else { "CPU" },
        8.0 * 0.1f32.powi(3),
        8.0 * 0.05f32.powi(3),
    );
    assert!((fine / coarse - 1.0).abs() < 0.05, "{coarse} vs {fine}");
    assert!(
        (coarse / expected - 1.0).abs() < 0.05,
        "{coarse} vs {expected}"
    );
}

#[test]
fn a_hot_blob_rises_at_the_same_rate_at_two_spacings_on_the_cpu() {
    check_blob(false);
}

#[test]
fn a_hot_blob_rises_at_the_same_rate_at_two_spacings_on_the_gpu() {
    check_blob(true);
}

/// A slab of gas at 600 °C, a fifth of the particles, across the middle of the closed box of
/// 25 °C gas, with an ideal gas's expansion and no diffusion (each particle keeps its
/// temperature) comes to rest at one pressure. Eq. (9) with the rest density of each
/// particle's temperature then gives the hot gas the density `ρ_0 T_0/T + (ρ_c − ρ_0)`, `ρ_c`
/// the cold gas's: in the open air, where the cold gas is at rest density, `T/T_0` of the
/// cold's volume per particle; in a closed box, which the slab compresses, a little less.
/// Measured on the SPH density, and on the volume the slab fills (its width, to midway between
/// its outermost particle and the cold gas's innermost, over its count).
fn check_expansion(on_gpu: bool) -> Option<()> {
    let (spacing, hot) = (0.06, 600.0);
    let stiffness = 4.0;
    let base = settings(spacing, 0.01);
    let settings = FireSettings {
        pressure_stiffness: stiffness,
        background_pressure: 0.5 * stiffness * base.rest_density,
        thermal_diffusivity: 0.0,
        air_drag: 2.0,
        thermal_expansion: 1.0,
        ..base
    };
    let particles = initial(spacing, |p| {
        let t = if p.x.abs() < BOX / 10.0 { hot } else { AMBIENT };
        (Vec3::ZERO, t)
    });
    let seconds = 3.0;
    let run = if on_gpu {
        run_on_gpu(&settings, &particles, seconds)?
    } else {
        run_on_cpu(&settings, particles, seconds)
    };
    let p = &run.particles;
    let is_hot = |i: usize| p.temperatures[i] > hot - 1.0;
    let n = p.len();
    let hot_count = (0..n).filter(|&i| is_hot(i)).count();
    let extent = (0..n)
        .filter(|&i| is_hot(i))
        .map(|i| p.positions[i].x.abs())
        .fold(0.0f32, f32::max);
    let cold_edge = (0..n)
        .filter(|&i| !is_hot(i))
        .map(|i| p.positions[i].x.abs())
        .fold(f32::INFINITY, f32::min);
    let half_width = 0.5 * (extent + cold_edge);
    let support = settings.kernel_support();
    let hot_density = mean_of_at_least(
        (0..n)
            .filter(|&i| is_hot(i) && p.positions[i].x.abs() < extent - support)
            .map(|i| p.densities[i]),
        100,
    );
    let cold_density = mean_of_at_least(
        (0..n)
            .filter(|&i| !is_hot(i) && p.positions[i].x.abs() > extent + support)
            .map(|i| p.densities[i]),
        100,
    );
    let ratio = equations::kelvin(hot) / equations::kelvin(AMBIENT);
    let rho0 = settings.rest_density;
    let expected = rho0 / ratio + (cold_density - rho0);
    let slab =
        (2.0 * half_width / hot_count as f32) / ((BOX - 2.0 * half_width) / (n - hot_count) as f32);
    println!(
        "expansion on the {}: hot gas {hot_density:.3} kg/m³ against {expected:.3} \
         (ρ_0 T_0/T + the cold's excess), cold {cold_density:.3} (ρ_0 {rho0}); volume per \
         particle hot/cold {:.2} from the densities, {slab:.2} from the slab's width; \
         T/T_0 {ratio:.2}, {:.2} at the cold's compression",
        if on_gpu { "GPU" } else { "CPU" },
        cold_density / hot_density,
        cold_density / expected,
    );
    assert!(
        (hot_density / expected - 1.0).abs() < 0.05,
        "hot {hot_density} against {expected}"
    );
    assert!(
        (slab / (cold_density / expected) - 1.0).abs() < 0.1,
        "the slab's volume per particle {slab} against {}",
        cold_density / expected
    );
    Some(())
}

#[test]
fn hot_gas_expands_to_its_temperature_ratio_at_one_pressure_on_the_cpu() {
    check_expansion(false);
}

#[test]
fn hot_gas_expands_to_its_temperature_ratio_at_one_pressure_on_the_gpu() {
    check_expansion(true);
}
