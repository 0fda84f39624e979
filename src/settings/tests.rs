//! [`FireSettings`](super::FireSettings): derived quantities, rescaling and validation.

use super::*;

#[test]
fn every_bench_preset_is_valid_and_follows_table_1() {
    for bench in TestBench::ALL {
        let s = bench.settings();
        assert_eq!(s.validate(), Ok(()), "{bench:?}");
        assert_eq!(s.ambient_temperature, 25.0);
        assert_eq!(s.buoyancy_scale, 1.0 / s.particle_mass, "eq. (13)'s 1/m");
    }
    let b2 = TestBench::Bench2.settings();
    assert_eq!(
        (b2.particle_count, b2.particle_mass, b2.pressure_stiffness),
        (3000, 0.5, 10.0)
    );
    assert_eq!((b2.rest_density, b2.time_step), (8.0, 0.03));
    assert_eq!(TestBench::Bench3.settings().particle_mass, 0.02);
    assert_eq!(TestBench::Bench4.settings().pressure_stiffness, 80.0);
    assert_eq!(TestBench::Bench5.settings().rest_density, 80.0);
    // By hand: s = 0.75 (0.5/8)^(1/3) = 0.29764; α = 0.1 per Δt = 0.03 is
    // κ = 0.1 · 0.9 s² / (6 · 0.03) = 0.044295 m²/s.
    assert!((b2.smoothing_length / 0.29764 - 1.0).abs() < 1e-4);
    assert!((b2.thermal_diffusivity / 0.044295 - 1.0).abs() < 1e-3);
    // ν = 80 / (1 + 0.03 · 80 · W) with W s² ≈ 5.8, W ≈ 65.5/m²: between 0.45 and 0.55
    // m²/s, and within the explicit limit at Table 1's Δt, so bench 2 takes one solver
    // step per Δt.
    assert!(
        b2.viscosity > 0.45 && b2.viscosity < 0.55,
        "{}",
        b2.viscosity
    );
    assert_eq!(b2.solver_steps_per_step(), 1);
    // The default fire is bench 2's row at the plugin's smoothing length: s = 1.2 (0.5/8)^(1/3)
    // = 0.47622, κ = 0.1 · 0.9 s² / (6 · 0.03) = 0.11339 m²/s, ν between 1.1 and 1.3.
    let default = FireSettings::default();
    assert_eq!(
        default,
        TestBench::Bench2.settings_smoothed_over(SMOOTHING_PER_SPACING)
    );
    assert_eq!(
        FireSettings {
            smoothing_length: b2.smoothing_length,
            viscosity: b2.viscosity,
            thermal_diffusivity: b2.thermal_diffusivity,
            ..default.clone()
        },
        b2,
        "only the kernel's width and what follows from it differ"
    );
    assert!((default.smoothing_length / 0.47622 - 1.0).abs() < 1e-4);
    assert!((default.thermal_diffusivity / 0.11339 - 1.0).abs() < 1e-3);
    assert!(default.viscosity > 1.1 && default.viscosity < 1.3);
    assert_eq!(default.solver_steps_per_step(), 1);
}

#[test]
fn substeps_keep_explicit_viscosity_and_diffusion_within_their_limit() {
    let mut s = FireSettings::default();
    for nu in [0.0, 1.0, 10.0, 50.0] {
        s.viscosity = nu;
        let dt = s.solver_step();
        assert!(dt * nu * s.laplacian_weight_sum() <= 1.0 + 1e-5, "ν = {nu}");
        assert!((dt * s.solver_steps_per_step() as f32 - s.time_step).abs() < 1e-6);
    }
    // ν = 100 at Δt = 0.03 and W = 26 m⁻²: dtνW = 78, and 78 substeps > 64 are refused.
    s.viscosity = 100.0;
    assert_eq!(s.validate().unwrap_err().field, "viscosity");
    s.viscosity = 10.0;
    s.thermal_diffusivity = f32::MAX;
    assert_eq!(s.validate().unwrap_err().field, "thermal_diffusivity");
}

#[test]
fn a_finer_spacing_is_the_same_physical_fire() {
    let coarse = FireSettings::default();
    let fine = coarse.with_spacing(0.5 * coarse.rest_spacing());
    assert!((fine.rest_spacing() / coarse.rest_spacing() - 0.5).abs() < 1e-5);
    assert!((fine.particle_count as f32 / coarse.particle_count as f32 - 8.0).abs() < 1e-3);
    assert!((fine.max_speed() - coarse.max_speed()).abs() < 1e-4 * coarse.max_speed());
    let same = |f: &FireSettings| {
        (
            f.viscosity,
            f.thermal_diffusivity,
            f.gravity,
            f.buoyancy_scale,
            f.pressure_stiffness,
            f.rest_density,
        )
    };
    assert_eq!(same(&fine), same(&coarse));
    assert_eq!(fine.validate(), Ok(()));
    // Froude similarity: a fire a twentieth the size runs √20 times faster.
    let small = coarse.at_length_scale(0.05);
    assert!((small.rest_spacing() / coarse.rest_spacing() - 0.05).abs() < 1e-4);
    assert!((coarse.time_step / small.time_step - 20f32.sqrt()).abs() < 1e-3);
    assert_eq!(small.validate(), Ok(()));
}

#[test]
fn impossible_values_are_rejected_with_the_field_and_reason() {
    let base = FireSettings::default();
    let reject = |change: fn(&mut FireSettings), field: &str, problem: ConfigProblem| {
        let mut s = base.clone();
        change(&mut s);
        let error = s.validate().unwrap_err();
        assert_eq!((error.field, error.problem), (field, problem));
        assert!(
            error.to_string().contains(&format!("FireSettings.{field}")),
            "{error}"
        );
    };
    reject(
        |s| s.particle_mass = 0.0,
        "particle_mass",
        ConfigProblem::NotPositive,
    );
    reject(
        |s| s.particle_mass = -1.0,
        "particle_mass",
        ConfigProblem::NotPositive,
    );
    reject(
        |s| s.time_step = 0.0,
        "time_step",
        ConfigProblem::NotPositive,
    );
    reject(
        |s| s.smoothing_length = -0.1,
        "smoothing_length",
        ConfigProblem::NotPositive,
    );
    reject(
        |s| s.particle_diameter = 0.0,
        "particle_diameter",
        ConfigProblem::NotPositive,
    );
    reject(
        |s| s.viscosity = f32::NAN,
        "viscosity",
        ConfigProblem::NotFinite,
    );
    reject(
        |s| s.rest_density = f32::INFINITY,
        "rest_density",
        ConfigProblem::NotFinite,
    );
    reject(
        |s| s.gravity.y = f32::NEG_INFINITY,
        "gravity.y",
        ConfigProblem::NotFinite,
    );
    reject(
        |s| s.ambient_temperature = -273.15,
        "ambient_temperature",
        ConfigProblem::AtOrBelowAbsoluteZero,
    );
    reject(
        |s| s.heat_source_temperature = -300.0,
        "heat_source_temperature",
        ConfigProblem::AtOrBelowAbsoluteZero,
    );
    reject(
        |s| s.thermal_diffusivity = -0.1,
        "thermal_diffusivity",
        ConfigProblem::Negative,
    );
    reject(
        |s| s.buoyancy_scale = f32::NAN,
        "buoyancy_scale",
        ConfigProblem::NotFinite,
    );
    reject(
        |s| s.max_steps_per_frame = 0,
        "max_steps_per_frame",
        ConfigProblem::OutOfRange {
            min: 1.0,
            max: MAX_SOLVER_STEPS_PER_FRAME as f32,
        },
    );
    reject(
        |s| s.radiative_absorption = -1.0,
        "radiative_absorption",
        ConfigProblem::OutOfRange {
            min: 0.0,
            max: MAX_RADIATIVE_ABSORPTION,
        },
    );
    reject(
        |s| s.thermal_expansion = 1.5,
        "thermal_expansion",
        ConfigProblem::OutOfRange { min: 0.0, max: 1.0 },
    );
    let mut cold_but_fine = base.clone();
    cold_but_fine.ambient_temperature = -40.0;
    assert_eq!(cold_but_fine.validate(), Ok(()), "below 0 °C is allowed");
}

#[test]
fn values_past_what_the_step_can_take_are_rejected_with_the_bound_that_holds() {
    let base = FireSettings::default();
    let reject = |change: &dyn Fn(&mut FireSettings), field: &str| {
        let mut s = base.clone();
        change(&mut s);
        let error = s.validate().unwrap_err();
        assert_eq!(error.field, field, "{error}");
        assert!(
            matches!(error.problem, ConfigProblem::OutOfRange { .. }),
            "{error}"
        );
        error
    };
    // A look tuned a million times finer or coarser than the fire would scale its light past
    // what a colour holds.
    reject(
        &|s| s.tuned_spacing = 1e-6 * s.rest_spacing(),
        "tuned_spacing",
    );
    reject(
        &|s| s.tuned_spacing = 1e6 * s.rest_spacing(),
        "tuned_spacing",
    );
    for huge in [1.0e30, 1.0e12] {
        reject(&|s| s.buoyancy_scale = huge, "buoyancy_scale");
        reject(&|s| s.background_pressure = huge, "background_pressure");
        reject(&|s| s.pressure_stiffness = huge, "pressure_stiffness");
        reject(&|s| s.particle_diameter = huge, "particle_diameter");
    }
    // Twenty spacings: tens of thousands of neighbours each.
    let spacing = base.rest_spacing();
    reject(&|s| s.smoothing_length = 20.0 * spacing, "smoothing_length");
    // A flame threshold the heat source cannot reach, or that room air is past.
    let error = reject(
        &|s| s.flame_threshold = s.heat_source_temperature + 100.0,
        "flame_threshold",
    );
    assert!(error.to_string().contains("2000"), "{error}");
    reject(
        &|s| s.flame_threshold = s.ambient_temperature - 1.0,
        "flame_threshold",
    );
    // Each bound is where its docs put it: just inside passes, just outside fails.
    let sound = MAX_ACOUSTIC_NUMBER * base.smoothing_length / base.solver_step();
    let mut stiff = base.clone();
    stiff.pressure_stiffness = 0.99 * sound * sound;
    assert_eq!(stiff.validate(), Ok(()));
    stiff.pressure_stiffness = 1.01 * sound * sound;
    assert!(stiff.validate().is_err());
    let mut wide = base.clone();
    wide.smoothing_length = 0.99 * MAX_SMOOTHING_PER_SPACING * spacing;
    assert_eq!(wide.validate(), Ok(()));
    // Every preset stays inside every bound, at every quality.
    for settings in TestBench::ALL
        .map(TestBench::settings)
        .into_iter()
        .chain(FirePreset::ALL.map(FirePreset::settings))
    {
        assert_eq!(settings.validate(), Ok(()));
        for level in [crate::FireQuality::Medium, crate::FireQuality::High] {
            assert!(level.apply(&settings).is_ok(), "{level:?}");
        }
    }
}

#[test]
fn bench_domain_is_filled_at_rest_density_within_the_particle_count() {
    use crate::sim::grid::{Domain, NeighborList, UniformGrid};
    use crate::sim::kernel::SmoothingKernel;
    use crate::sim::{equations::density, lattice_fill};
    // Table 1's narrow kernel over-counts a lattice at the rest spacing by 9 % (measured,
    // 8.75 for bench 1's 8); the default fire's wider one sums it to within 2 %.
    let benches = TestBench::ALL.map(|bench| (bench, bench.settings(), 0.1));
    let default = (TestBench::Bench2, FireSettings::default(), 0.02);
    for (bench, s, tolerance) in benches.into_iter().chain([default]) {
        let domain = Domain::periodic(bench.volume_size());
        let (positions, spacing) =
            lattice_fill(&domain, s.rest_spacing(), s.particle_count as usize);
        let n = positions.len() as f32;
        assert!(n <= s.particle_count as f32 && n > 0.9 * s.particle_count as f32);
        assert!((spacing / s.rest_spacing() - Vec3::ONE).abs().max_element() < 1e-4);
        assert!(domain.size.y > 1.8 * domain.size.x);
        let kernel = s.kernel();
        let mut grid = UniformGrid::new(domain, kernel.support());
        grid.build(&positions);
        let mut list = NeighborList::default();
        grid.neighbors(&positions, kernel.support(), &mut list);
        let mean = (0..positions.len())
            .map(|i| density(s.particle_mass, &kernel, list.of(i)))
            .sum::<f32>()
            / n;
        assert!(
            (mean / s.rest_density - 1.0).abs() < tolerance,
            "{bench:?}, s = {}: filled at {mean}, rest density {}",
            s.smoothing_length,
            s.rest_density
        );
    }
}

#[test]
fn a_described_fires_step_follows_the_flow_and_a_benchs_stays_fixed() {
    let candle = FirePreset::Candle.settings();
    assert_eq!(candle.time_step_control, TimeStepControl::FollowFlow);
    let (longest, h, c) = (
        candle.solver_step(),
        candle.rest_spacing(),
        candle.pressure_stiffness.sqrt(),
    );
    // Still air takes the longest step: the acoustic limit 0.4 h / c itself.
    assert!((longest - 0.4 * h / c).abs() < 1e-3 * longest);
    assert_eq!(candle.step_for_flow(0.0, 0.0), longest);
    // Neighbours closing at the speed of sound: 0.4 h / (c + 1.5 c), 40 % of it.
    let closing = candle.step_for_flow(c, 0.0);
    assert!((closing / longest - 0.4).abs() < 1e-4, "{closing}");
    // An acceleration whose force limit is half the longest step: 0.25 √(h / a) = longest / 2.
    let a = h / (longest / (2.0 * 0.25)).powi(2);
    assert!((candle.step_for_flow(0.0, a) / longest - 0.5).abs() < 1e-4);
    // Never shorter than the floor, nor longer than the longest; a NaN is no flow, an infinite
    // closing speed the most violent.
    assert_eq!(
        candle.step_for_flow(100.0 * c, 0.0),
        MIN_FLOW_STEP_SHARE * longest
    );
    assert_eq!(candle.step_for_flow(-5.0, 0.0), longest);
    assert_eq!(candle.step_for_flow(f32::NAN, f32::NAN), longest);
    assert_eq!(
        candle.step_for_flow(f32::INFINITY, 0.0),
        MIN_FLOW_STEP_SHARE * longest
    );
    // The paper's benches keep Algorithm 1's fixed step, whatever the flow.
    let bench = TestBench::Bench2.settings();
    assert_eq!(bench.time_step_control, TimeStepControl::Fixed);
    assert_eq!(bench.step_for_flow(100.0, 1.0e6), bench.solver_step());
    // A frame simulates at most its steps' worth of Δt.
    assert_eq!(
        candle.max_time_per_frame(),
        candle.max_steps_per_frame as f32 * candle.time_step
    );
}
