//! [`FireDescription`]: a fire described by what a game designer knows about it, in metres,
//! seconds and °C, plus one resolution knob, and the [`FireSettings`] the plugin derives from
//! it.

use bevy::prelude::*;

use crate::heat::HeatSource;
use crate::settings::{
    ConfigError, ConfigProblem, FireSettings, MAX_SOLVER_STEPS_PER_FRAME, Rule,
    SMOOTHING_PER_SPACING, TimeStepControl, check, check_vec,
};
use crate::sim::combustion::Combustion;
use crate::sim::equations;
use crate::sim::kernel::{CubicSpline, SmoothingKernel};
use crate::volume::{FireVolume, VolumeBoundary};

/// The density of air at room temperature, kg/m³: a described fire's rest density. Only the
/// pressure stiffness per unit density moves the air, so this sets the particle mass and
/// nothing a player sees.
pub const AIR_DENSITY: f32 = 1.2;

/// The frame time a described fire keeps pace at, s: it takes enough steps per frame to keep
/// up with game time at 30 frames per second or faster.
pub const DESCRIPTION_FRAME_TIME: f32 = 1.0 / 30.0;

/// A candle flame's Planck-mean absorption coefficient, 1/m: its soot, at a volume fraction
/// `f_v` of about one part per million in the luminous zone, absorbs as
/// `κ_P ≈ 3.83 f_v C_0 T / C_2` (Modest, *Radiative Heat Transfer*, on soot's Planck mean; `C_0 ≈ 4.9`
/// for soot's optical constants, `C_2 = 1.4388 × 10⁻² m K`), 2.6/m at 2,000 K, and the water
/// vapour and carbon dioxide it burns to add about 0.3/m at one atmosphere (the optically thin
/// model of the TNF workshop, Barlow et al. 2001). With it and no cooling knob, the described
/// candle's flame (gas over 800 °C) stood 55 mm tall with 2/m and 73 mm with 1/m, 2.5 to 3 s
/// after lighting.
pub const CANDLE_ABSORPTION: f32 = 3.0;

/// Particles across a described fire's heat source at which its look is tuned
/// ([`FireSettings::tuned_spacing`]): the default resolution, so a described fire at a finer
/// one is drawn as bright as at this one.
pub const LOOK_PARTICLES_ACROSS: f32 = 3.0;

/// How finely a [`FireDescription`] is resolved: the one knob that trades detail for cost.
/// The flame is the same at any resolution; a finer one shows more of its shape. Halving the
/// spacing costs about 16× per simulated second (8× the particles, twice the steps).
#[derive(Clone, Copy, Debug, PartialEq, Reflect)]
pub enum FireResolution {
    /// Particles this far apart at rest, m.
    Spacing(f32),
    /// This many particle spacings across the heat source's narrower horizontal side.
    AcrossHeatSource(f32),
}

/// A fire described by what a game designer knows, in world units, and one resolution knob.
/// [`settings`](Self::settings) derives the solver's [`FireSettings`]:
///
/// - **spacing `h`** from [`resolution`](Self::resolution); **mass** `m = ρ h³`, with `ρ` the
///   density of air, [`AIR_DENSITY`]; **smoothing length** `s = 1.2 h`, about 50 neighbours in
///   the kernel's support.
/// - **pressure stiffness** `k = c²`, the speed of sound `c` being
///   [`sound_speed_ratio`](Self::sound_speed_ratio) times the [`flow_speed`](Self::flow_speed)
///   (weakly compressible SPH: the density then varies by about `(u/c)²`, 1 % at the default
///   10); **background pressure** `ρ U²`, `U` the flow speed: about the largest tension the
///   flow itself makes (twice its dynamic pressure), so air never pulls on itself. The paper's
///   presets use `k ρ / 2`, which at `c = 10 U` is 50 times that and holds the particles in a
///   lattice buoyancy cannot shear: a candle described with it barely rose (its flame's
///   centroid 1 mm above the hot zone's centre after 1.5 s, against 9 mm with `ρ U²`).
/// - **time step** `Δt`, the smallest of three limits:
///   - the acoustic CFL limit `0.4 h / c` (eq. 15's factor), so sound crosses a spacing in no
///     less than 2.5 steps;
///   - the force limit `0.25 √(h / a)`, `a = |g| (T_s − T_0)/T_s` the buoyancy of the hottest
///     air;
///   - the explicit limit of viscosity and diffusion, `1 / (max(ν, κ) W)` (see
///     [`FireSettings::solver_steps_per_step`]), so each step is one solver step;
///
///   and enough steps per frame to keep pace at [`DESCRIPTION_FRAME_TIME`]. That is the step
///   of the air at rest: each frame's follows the flow
///   ([`TimeStepControl::FollowFlow`]), shorter where neighbours close on each other or the
///   forces are stronger.
/// - **speed limit** (eq. 15's clamp): the speed of sound `c`, past which weakly compressible
///   SPH is no longer a good model of air; the particle diameter is set so that `0.4 D / Δt = c`.
/// - **tuned spacing** ([`FireSettings::tuned_spacing`]): the spacing of
///   [`LOOK_PARTICLES_ACROSS`] particles across the heat source, whatever the resolution, so
///   the fire is drawn as bright at any resolution.
///
/// The volume ([`volume`](Self::volume)) is 4 heat-source widths across and 8 tall, the heat
/// source a fifth of the way up ([`heat_source_position`](Self::heat_source_position)), as in
/// the paper's benches.
///
/// A fire costs in proportion to `c`: the default, a candle, takes about 1,900 steps per
/// second of 3,500 particles. The presets ([`FirePreset`](crate::FirePreset)) are described
/// fires. The paper's own parameters ([`TestBench`](crate::paper::TestBench)) run at a speed of
/// sound about equal to the flame's speed, a tenth of the cost and a far more compressible air.
#[derive(Clone, Debug, PartialEq, Reflect)]
pub struct FireDescription {
    /// Full extents of the heat source (the hot zone around a wick, a bed of embers), m.
    pub heat_source_size: Vec3,
    /// The heat source's temperature, °C (the paper's 2000 °C by default).
    pub heat_source_temperature: f32,
    /// The still air's temperature, °C.
    pub ambient_temperature: f32,
    /// The air's kinematic viscosity `ν`, m²/s. Still air's is 1.5 × 10⁻⁵; at the
    /// resolutions a game can afford, a flame's small eddies are not resolved, and a larger
    /// effective (eddy) viscosity stands in for them: the default is a candle's (see
    /// [`FirePreset`](crate::FirePreset) for the scaling to other sizes).
    pub viscosity: f32,
    /// The air's thermal diffusivity `κ`, m²/s (still air's is 2.2 × 10⁻⁵; the default is a
    /// candle's effective one).
    pub thermal_diffusivity: f32,
    /// Gravity, in world space, m/s².
    pub gravity: Vec3,
    /// The speed the hot air is expected to reach, m/s: a candle flame's gases rise at a few
    /// tenths of a metre per second. It sets the speed of sound and so the time step.
    pub flow_speed: f32,
    /// The speed of sound as a multiple of [`flow_speed`](Self::flow_speed): 10 is the usual
    /// weakly compressible SPH choice. Lower is cheaper in proportion and more compressible.
    pub sound_speed_ratio: f32,
    /// How finely the fire is resolved.
    pub resolution: FireResolution,
    /// Particles hotter than this, °C, are flame (the paper's 800 °C by default).
    pub flame_threshold: f32,
    /// Rate, 1/s, at which air loses heat to the surroundings (see
    /// [`FireSettings::cooling_rate`]): a knob for closed boxes, 0 by default, where the hot
    /// gas loses its heat by mixing and radiation instead.
    pub cooling_rate: f32,
    /// Planck-mean absorption coefficient of the hot gas, 1/m, with which it radiates its heat
    /// away (see [`FireSettings::radiative_absorption`]). The default,
    /// [`CANDLE_ABSORPTION`], is a sooty candle flame's.
    pub radiative_absorption: f32,
    /// How far hot gas expands, 0 to 1 (an ideal gas; see
    /// [`FireSettings::thermal_expansion`]). Off by default: at three particles across the
    /// hot zone the kernel cannot resolve a sevenfold density contrast (with 1, the described
    /// candle's density was 15 % from its temperature's rest density on average and 64 % at
    /// the 99th percentile, against 0.4 and 1.3 % without).
    pub thermal_expansion: f32,
    /// Rate, 1/s, at which air velocity relaxes to the air around the volume (see
    /// [`FireSettings::air_drag`]): in the described fire's open [`volume`](Self::volume),
    /// only in the sponge along its faces.
    pub air_drag: f32,
    /// Vorticity confinement strength, 1/s (see [`FireSettings::vorticity_confinement`]).
    pub vorticity_confinement: f32,
}

impl Default for FireDescription {
    /// A candle: a 12 mm hot zone at 2000 °C in 25 °C air, its gases rising at 0.3 m/s, three
    /// particles across the hot zone, an effective viscosity and diffusivity of 1.3 × 10⁻³ and
    /// 1.1 × 10⁻⁴ m²/s, a sooty flame's radiation ([`CANDLE_ABSORPTION`]) in place of the
    /// cooling knob, and a drag of 5/s in the sponge along its open faces.
    fn default() -> Self {
        Self {
            heat_source_size: Vec3::splat(0.012),
            heat_source_temperature: 2000.0,
            ambient_temperature: 25.0,
            viscosity: 1.3e-3,
            thermal_diffusivity: 1.1e-4,
            gravity: Vec3::new(0.0, -9.81, 0.0),
            flow_speed: 0.3,
            sound_speed_ratio: 10.0,
            resolution: FireResolution::AcrossHeatSource(LOOK_PARTICLES_ACROSS),
            flame_threshold: 800.0,
            cooling_rate: 0.0,
            radiative_absorption: CANDLE_ABSORPTION,
            thermal_expansion: 0.0,
            air_drag: 5.0,
            vorticity_confinement: 0.0,
        }
    }
}

const OWNER: &str = "FireDescription";

impl FireDescription {
    /// The same fire at another resolution.
    pub fn with_resolution(mut self, resolution: FireResolution) -> Self {
        self.resolution = resolution;
        self
    }

    /// Checks every value, returning the first field that is wrong and why.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_vec(
            OWNER,
            [
                "heat_source_size.x",
                "heat_source_size.y",
                "heat_source_size.z",
            ],
            self.heat_source_size,
            Rule::Positive,
        )?;
        for (field, value) in [
            ("heat_source_temperature", self.heat_source_temperature),
            ("ambient_temperature", self.ambient_temperature),
            ("flame_threshold", self.flame_threshold),
        ] {
            check(OWNER, field, value, Rule::AboveAbsoluteZero)?;
        }
        if self.heat_source_temperature <= self.ambient_temperature {
            return Err(ConfigError {
                owner: OWNER,
                field: "heat_source_temperature",
                value: self.heat_source_temperature.into(),
                problem: ConfigProblem::OutOfRange {
                    min: self.ambient_temperature,
                    max: crate::settings::MAX_TEMPERATURE_CELSIUS,
                },
            });
        }
        for (field, value) in [
            ("viscosity", self.viscosity),
            ("thermal_diffusivity", self.thermal_diffusivity),
            ("cooling_rate", self.cooling_rate),
            ("radiative_absorption", self.radiative_absorption),
            ("thermal_expansion", self.thermal_expansion),
            ("air_drag", self.air_drag),
            ("vorticity_confinement", self.vorticity_confinement),
        ] {
            check(OWNER, field, value, Rule::NonNegative)?;
        }
        check_vec(
            OWNER,
            ["gravity.x", "gravity.y", "gravity.z"],
            self.gravity,
            Rule::Acceleration,
        )?;
        check(OWNER, "flow_speed", self.flow_speed, Rule::Positive)?;
        check(
            OWNER,
            "sound_speed_ratio",
            self.sound_speed_ratio,
            Rule::Positive,
        )?;
        match self.resolution {
            FireResolution::Spacing(h) => check(OWNER, "resolution", h, Rule::Positive),
            FireResolution::AcrossHeatSource(n) => check(OWNER, "resolution", n, Rule::Positive),
        }
    }

    /// The rest spacing `h` the resolution asks for, m.
    pub fn spacing(&self) -> f32 {
        match self.resolution {
            FireResolution::Spacing(h) => h,
            FireResolution::AcrossHeatSource(n) => self.narrower_side() / n,
        }
    }

    /// The heat source's narrower horizontal side, m.
    fn narrower_side(&self) -> f32 {
        self.heat_source_size.x.min(self.heat_source_size.z)
    }

    /// The speed of sound `c`, m/s.
    pub fn sound_speed(&self) -> f32 {
        self.sound_speed_ratio * self.flow_speed
    }

    /// The volume's full extents: 4 heat-source widths across and 8 tall, in whole spacings.
    pub fn volume_size(&self) -> Vec3 {
        let h = self.spacing();
        let width = self.heat_source_size.x.max(self.heat_source_size.z);
        let across = (4.0 * width / h).round().max(1.0);
        let up = (8.0 * width / h).round().max(1.0);
        Vec3::new(across, up, across) * h
    }

    /// A [`FireVolume`] of [`volume_size`](Self::volume_size) open on every face (a fire in
    /// the open air of a room: [`VolumeBoundary::Open`]), with room for the particles that fill
    /// it at rest.
    pub fn volume(&self) -> FireVolume {
        FireVolume::new(self.volume_size(), self.particle_count())
            .with_boundary(VolumeBoundary::Open)
    }

    /// The heat source's centre in the volume's frame: a fifth of the height above the floor.
    pub fn heat_source_position(&self) -> Vec3 {
        Vec3::new(0.0, -0.3 * self.volume_size().y, 0.0)
    }

    /// The heat source.
    pub fn heat_source(&self) -> HeatSource {
        HeatSource::new(self.heat_source_size).with_temperature(self.heat_source_temperature)
    }

    /// Particles that fill [`volume_size`](Self::volume_size) at rest.
    fn particle_count(&self) -> u32 {
        let cells = (self.volume_size() / self.spacing()).round();
        cells.element_product().min(u32::MAX as f32) as u32
    }

    /// The solver's settings, derived as the type's docs describe; or the first field that is
    /// wrong, including a resolution or flow speed that would need more steps per frame than
    /// [`MAX_SOLVER_STEPS_PER_FRAME`].
    pub fn settings(&self) -> Result<FireSettings, ConfigError> {
        self.validate()?;
        let h = self.spacing();
        let c = self.sound_speed();
        let smoothing_length = SMOOTHING_PER_SPACING * h;
        let ambient_kelvin = equations::kelvin(self.ambient_temperature);
        let source_kelvin = equations::kelvin(self.heat_source_temperature);
        let lift = self.gravity.length() * (source_kelvin - ambient_kelvin) / source_kelvin;
        // Still air's acoustic limit and the hottest air's buoyancy.
        let acoustic_and_force = equations::flow_step_limit(h, c, 0.0, lift);
        let weight_sum = CubicSpline::new(smoothing_length).laplacian_weight_sum();
        let diffusive = 1.0 / (self.viscosity.max(self.thermal_diffusivity) * weight_sum);
        let time_step = acoustic_and_force.min(diffusive);
        let steps_per_frame = (DESCRIPTION_FRAME_TIME / time_step).ceil();
        if steps_per_frame > MAX_SOLVER_STEPS_PER_FRAME as f32 {
            return Err(ConfigError {
                owner: OWNER,
                field: "resolution",
                value: h.into(),
                problem: ConfigProblem::ExceedsLimit {
                    what: "solver steps per 1/30 s frame",
                    needed: steps_per_frame,
                    limit: MAX_SOLVER_STEPS_PER_FRAME as f32,
                },
            });
        }
        let stiffness = c * c;
        let settings = FireSettings {
            particle_count: self.particle_count(),
            particle_mass: AIR_DENSITY * h.powi(3),
            particle_diameter: c * time_step / equations::max_speed(1.0, 1.0),
            pressure_stiffness: stiffness,
            background_pressure: AIR_DENSITY * self.flow_speed * self.flow_speed,
            viscosity: self.viscosity,
            thermal_diffusivity: self.thermal_diffusivity,
            rest_density: AIR_DENSITY,
            ambient_temperature: self.ambient_temperature,
            external_acceleration: Vec3::ZERO,
            gravity: self.gravity,
            buoyancy_scale: 1.0,
            smoothing_length,
            time_step,
            time_step_control: TimeStepControl::FollowFlow,
            max_steps_per_frame: steps_per_frame as u32,
            heat_source_temperature: self.heat_source_temperature,
            flame_threshold: self.flame_threshold,
            cooling_rate: self.cooling_rate,
            radiative_absorption: self.radiative_absorption,
            thermal_expansion: self.thermal_expansion,
            air_drag: self.air_drag,
            vorticity_confinement: self.vorticity_confinement,
            combustion: Combustion::PARAFFIN,
            tuned_spacing: self.narrower_side() / LOOK_PARTICLES_ACROSS,
        };
        settings.validate()?;
        Ok(settings)
    }
}

impl TryFrom<&FireDescription> for FireSettings {
    type Error = ConfigError;

    fn try_from(description: &FireDescription) -> Result<Self, ConfigError> {
        description.settings()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32, tolerance: f32) -> bool {
        (a - b).abs() <= tolerance * b.abs()
    }

    #[test]
    fn the_default_candle_derives_its_settings_as_documented() {
        let d = FireDescription::default();
        let s = d.settings().unwrap();
        // 12 mm across in three spacings.
        let h = 0.004;
        assert!(close(s.rest_spacing(), h, 1e-5), "{}", s.rest_spacing());
        // Its look is tuned at three particles across the hot zone, at any resolution.
        assert!(close(s.tuned_spacing, h, 1e-5), "{}", s.tuned_spacing);
        let fine = d
            .clone()
            .with_resolution(FireResolution::AcrossHeatSource(6.0));
        assert_eq!(fine.settings().unwrap().tuned_spacing, s.tuned_spacing);
        assert!(close(s.particle_mass, 1.2 * 0.004f32.powi(3), 1e-5));
        assert!(close(s.smoothing_length, 0.0048, 1e-5));
        // c = 10 · 0.3 m/s, k = c².
        assert!(close(s.pressure_stiffness, 9.0, 1e-5));
        assert!(close(s.background_pressure, 1.2 * 0.3 * 0.3, 1e-5));
        // Acoustic 0.4 · 0.004 / 3 = 5.33e-4 s; force 0.25 √(0.004 / 8.52) = 5.4e-3 s;
        // diffusive 1 / (1.3e-3 · 5.85 / 0.0048²) ≈ 3.0e-3 s. The acoustic limit wins.
        assert!(
            close(s.time_step, 0.4 * 0.004 / 3.0, 1e-4),
            "{}",
            s.time_step
        );
        assert_eq!(s.solver_steps_per_step(), 1);
        // 1/30 s in steps of 5.33e-4 s: 62.5, so 63 per frame.
        assert_eq!(s.max_steps_per_frame, 63);
        // The speed limit is the speed of sound.
        assert!(close(s.max_speed(), 3.0, 1e-4), "{}", s.max_speed());
        assert_eq!(s.buoyancy_scale, 1.0);
        // 48 × 96 × 48 mm in 4 mm cells: 12 × 24 × 12.
        assert_eq!(s.particle_count, 12 * 24 * 12);
        assert!((d.volume_size() - Vec3::new(0.048, 0.096, 0.048)).length() < 1e-6);
    }

    #[test]
    fn each_limit_sets_the_step_when_it_is_the_tightest() {
        let base = FireDescription::default();
        // A slow flow: the acoustic limit 0.4 · 0.004 / 0.03 = 0.053 s is past the force
        // limit 0.25 √(0.004 / 8.52) = 5.4e-3 s, and the diffusive one 3.0e-3 s wins.
        let slow = FireDescription {
            flow_speed: 0.003,
            ..base.clone()
        };
        let weight_sum = 5.85 / 0.0048f32.powi(2);
        let s = slow.settings().unwrap();
        assert!(
            close(s.time_step, 1.0 / (1.3e-3 * weight_sum), 0.01),
            "{}",
            s.time_step
        );
        // Without viscosity or diffusion the force limit does.
        let inviscid = FireDescription {
            viscosity: 0.0,
            thermal_diffusivity: 0.0,
            ..slow
        };
        let lift: f32 = 9.81 * 1975.0 / 2273.15;
        let s = inviscid.settings().unwrap();
        assert!(close(s.time_step, 0.25 * (0.004 / lift).sqrt(), 1e-4));
        // The speed limit is still the speed of sound.
        assert!(close(s.max_speed(), 0.03, 1e-4), "{}", s.max_speed());
    }

    #[test]
    fn the_resolution_changes_the_spacing_and_nothing_physical() {
        let coarse = FireDescription::default().settings().unwrap();
        let fine = FireDescription::default()
            .with_resolution(FireResolution::Spacing(0.002))
            .settings()
            .unwrap();
        assert!(close(fine.rest_spacing(), 0.002, 1e-5));
        assert!(close(fine.time_step, coarse.time_step / 2.0, 1e-4));
        assert_eq!(fine.particle_count, 8 * coarse.particle_count);
        for (a, b) in [
            (fine.pressure_stiffness, coarse.pressure_stiffness),
            (fine.viscosity, coarse.viscosity),
            (fine.thermal_diffusivity, coarse.thermal_diffusivity),
            (fine.buoyancy_scale, coarse.buoyancy_scale),
            (fine.max_speed(), coarse.max_speed()),
        ] {
            assert!(close(a, b, 1e-4), "{a} vs {b}");
        }
    }

    #[test]
    fn bad_descriptions_name_the_field_and_the_reason() {
        let bad = |d: FireDescription| d.settings().unwrap_err();
        let base = FireDescription::default();
        let e = bad(FireDescription {
            flow_speed: -1.0,
            ..base.clone()
        });
        assert_eq!(
            (e.field, e.problem),
            ("flow_speed", ConfigProblem::NotPositive)
        );
        let e = bad(FireDescription {
            heat_source_size: Vec3::new(0.01, f32::NAN, 0.01),
            ..base.clone()
        });
        assert_eq!(
            (e.field, e.problem),
            ("heat_source_size.y", ConfigProblem::NotFinite)
        );
        let e = bad(FireDescription {
            heat_source_temperature: 20.0,
            ..base.clone()
        });
        assert_eq!(e.field, "heat_source_temperature");
        let e = bad(base
            .clone()
            .with_resolution(FireResolution::AcrossHeatSource(0.0)));
        assert_eq!(
            (e.field, e.problem),
            ("resolution", ConfigProblem::NotPositive)
        );
        // 100 particles across a 12 mm source: 0.12 mm spacing, 2000 steps a frame.
        let e = bad(base.with_resolution(FireResolution::AcrossHeatSource(100.0)));
        assert_eq!(e.field, "resolution");
        assert!(
            matches!(e.problem, ConfigProblem::ExceedsLimit { .. }),
            "{e}"
        );
        assert!(e.to_string().contains("FireDescription.resolution"), "{e}");
    }
}
