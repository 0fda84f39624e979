//! [`FireSettings`]: every simulation constant of the paper's §3.5 and those it leaves
//! implicit, the bounds [`FireSettings::validate`] holds them to, and the systems that apply
//! validated settings (globally, and a volume's own).

pub use crate::paper::TestBench;
pub use crate::presets::FirePreset;
use crate::sim::SphParams;
pub use crate::sim::combustion::Combustion;
use crate::sim::equations;
use crate::sim::kernel::{CubicSpline, SmoothingKernel};
pub use crate::validation::{
    ConfigError, ConfigProblem, MAX_ACCELERATION, MAX_TEMPERATURE_CELSIUS,
};
pub(crate) use crate::validation::{Rule, check, check_vec};
use crate::wind::SurroundingAir;
use bevy::ecs::query::QueryData;
use bevy::math::Affine3A;
use bevy::prelude::*;
use std::sync::OnceLock;

/// The smoothing length `s` in rest spacings: about 50 neighbours in the support `2s`, the
/// usual SPH choice, and a lattice density within a few per cent of `ρ_0`.
pub const SMOOTHING_PER_SPACING: f32 = 1.2;

/// The smoothing length `s` in rest spacings of the paper's Table 1 benches ([`TestBench`]),
/// which the paper does not state: 0.75, 18 lattice neighbours in the support. Of the ratios
/// measured (0.75, 0.9, 1.0, 1.2) it is the only one at which bench 4's stiffness `k = 80`
/// outruns the step and the particles jitter, as §4.3 says they do: its speed of sound `√80`
/// crosses `s` in 1.1 `Δt`, while bench 2's `√10` takes 3.1, and every other bench still does
/// what §4 says. A kernel this narrow over-counts a lattice at the rest spacing by 9 % (at 1.2
/// spacings, within 2 %), so the benches start slightly compressed. The plugin's own fires use
/// [`SMOOTHING_PER_SPACING`].
pub const TABLE_1_SMOOTHING_PER_SPACING: f32 = 0.75;

/// The widest smoothing length [`FireSettings::validate`] accepts, in rest spacings: about
/// 900 neighbours in the support, where the plugin's fires have about 60.
pub const MAX_SMOOTHING_PER_SPACING: f32 = 3.0;

/// The largest particle diameter [`FireSettings::validate`] accepts, in smoothing lengths: at
/// the speed limit `0.4 D/Δt` a particle then moves one smoothing length a step.
pub const MAX_DIAMETER_PER_SMOOTHING: f32 = 2.5;

/// The most smoothing lengths sound may cross in one solver step, `√k Δt / s`, for
/// [`FireSettings::validate`]. Explicit weakly compressible SPH is stable to about 0.4
/// (Monaghan 1992); Table 1's bench 4 is at 0.9 and jitters, as the paper says. Past 4 the
/// pressure force carries a particle across its whole kernel in a step.
pub const MAX_ACOUSTIC_NUMBER: f32 = 4.0;

/// The largest [`FireSettings::radiative_absorption`] accepted, 1/m: a thousand times a sooty
/// flame's (about 1/m), where a centimetre of gas is already black.
pub const MAX_RADIATIVE_ABSORPTION: f32 = 1_000.0;

/// Most solver steps one `Δt` is split into (see [`FireSettings::solver_steps_per_step`]); settings that
/// would need more are refused.
pub const MAX_SUBSTEPS_PER_STEP: u32 = 64;

/// Most solver steps one frame may take, substeps included; settings that could ask for more
/// are refused, so no frame stalls on them.
pub const MAX_SOLVER_STEPS_PER_FRAME: u32 = 256;

/// The constants of a fire simulation: as a resource, those of every
/// [`FireVolume`](crate::FireVolume); in a [`VolumeFireSettings`] component on a volume's
/// entity, that volume's own, so that a candle and a campfire can burn in one scene.
///
/// Insert or change either at any time: the plugin validates it when it changes, and if the
/// new values are impossible it logs a [`ConfigError`] once and keeps simulating with the last
/// good settings (see [`ActiveFireSettings`]); a volume whose own settings have never been
/// valid is not simulated.
///
/// Everything is in world units: metres, kilograms, seconds, °C, whatever the volume's
/// transform (its scale sizes the box, it does not shrink the physics). Each term means what
/// it says at any `Δt` and spacing: `ν` and `κ` are rates in m²/s, buoyancy is an
/// acceleration independent of the particle mass, gravity and wind are in m/s². What follows
/// from them:
///
/// - the rest spacing `(m/ρ_0)^(1/3)` ([`rest_spacing`](Self::rest_spacing)), the kernel
///   support `2s`, and the CFL speed limit `0.4 D/Δt` ([`max_speed`](Self::max_speed));
/// - the speed of sound `√k` of eq. (9), which sets how compressible the air is;
/// - the explicit limit of viscosity and diffusion, `Δt·max(ν, κ)·W ≤ 1` with `W ≈ 5.9/s²`,
///   past which each `Δt` is taken in [`solver_steps_per_step`](Self::solver_steps_per_step).
///
/// [`with_spacing`](Self::with_spacing) is the same fire at another resolution and
/// [`at_length_scale`](Self::at_length_scale) the same fire at another size. The default is
/// bench 2's row of Table 1, the paper's best-looking parameters, smoothed over
/// [`SMOOTHING_PER_SPACING`] instead of the benches' [`TABLE_1_SMOOTHING_PER_SPACING`]
/// ([`TestBench::settings_smoothed_over`]): the same flame with three times the neighbours,
/// whose pressure the step resolves at any stiffness up to about twice Table 1's highest.
#[derive(Resource, Reflect, Clone, Debug, PartialEq)]
#[reflect(Resource, Default, Debug, PartialEq)]
pub struct FireSettings {
    /// Number of particles a volume made with [`FireVolume::for_settings`](crate::FireVolume::for_settings)
    /// holds (§3.5 "number of particles").
    pub particle_count: u32,
    /// Particle mass `m` (eqs. 6–14). The paper notes that `m = 0` breaks the simulation.
    pub particle_mass: f32,
    /// Particle diameter `D`, which sets the CFL speed limit `0.4 D / Δt` (eq. 15).
    pub particle_diameter: f32,
    /// Pressure stiffness `k` (eq. 9).
    pub pressure_stiffness: f32,
    /// Pressure added to eq. (9) everywhere. Not in the paper: with eq. (9) alone, air below
    /// rest density is under tension, particles clump, and the hole a rising flame leaves in
    /// its heat source never refills, so the flame goes out. A positive background pressure
    /// keeps every pair pushing apart, so air flows back into the source.
    pub background_pressure: f32,
    /// Kinematic viscosity `ν`, m²/s (eqs. 5, 11): the viscous acceleration is `ν∇²u`,
    /// whatever the step and spacing (the step is split into [`solver_steps_per_step`](Self::solver_steps_per_step)
    /// where `Δt` is past the explicit limit).
    pub viscosity: f32,
    /// Thermal diffusivity `κ`, m²/s: `dT/dt = κ∇²T`. The paper's eq. (12) has instead a
    /// fraction `α` per step; [`TestBench`] converts it.
    pub thermal_diffusivity: f32,
    /// Reference (rest) density `ρ_0` (eq. 9). Volumes are filled at this density.
    pub rest_density: f32,
    /// Ambient temperature `T_0`, °C (eq. 13).
    pub ambient_temperature: f32,
    /// Constant external acceleration `a_ext` (eq. 14), in world space. The [`Wind`](crate::Wind)
    /// resource adds to it.
    pub external_acceleration: Vec3,
    /// Gravity `g` of the buoyancy term (eq. 13), in world space, m/s².
    pub gravity: Vec3,
    /// Multiplier on the buoyancy `g (T_0 − T)/T` of air at `T` in air at `T_0`: 1 is the
    /// physical value, an acceleration independent of the particle mass. The paper's eq. (13)
    /// divides by the mass `m`; its presets reproduce that with `1/m`.
    pub buoyancy_scale: f32,
    /// Kernel smoothing length `s`; the kernel support is `2s` (eq. 2).
    pub smoothing_length: f32,
    /// Simulated time per step `Δt`, s. It sets the CFL speed limit (eq. 15); where it is past
    /// the explicit limit of viscosity or diffusion, each step is taken as
    /// [`solver_steps_per_step`](Self::solver_steps_per_step) shorter ones. With
    /// [`TimeStepControl::FollowFlow`] it is the longest step, shortened to what the flow
    /// allows.
    pub time_step: f32,
    /// Whether each frame's step follows the flow ([`TimeStepControl`]).
    pub time_step_control: TimeStepControl,
    /// Most steps of `Δt` taken in one frame. The simulation keeps pace with game time; after a
    /// slow frame it takes at most this many and drops the rest of the backlog, so a slow
    /// frame cannot make the next one slower.
    pub max_steps_per_frame: u32,
    /// Temperature a [`HeatSource`](crate::HeatSource) sets, °C, unless the source overrides it
    /// (the paper uses 2000 °C).
    pub heat_source_temperature: f32,
    /// Particles hotter than this, °C, are flame (the paper uses 800 °C).
    pub flame_threshold: f32,
    /// Rate (1/s) at which particles lose heat to the surroundings, relaxing to `T_0`. Not in
    /// the paper: without it a closed periodic box only ever gains heat from its sources.
    pub cooling_rate: f32,
    /// Planck-mean absorption coefficient `a`, 1/m, of the hot gas: it radiates
    /// `4 a σ (T⁴ − T_0⁴)` W per m³ of emitting gas, heat that leaves the fire
    /// ([`radiative_cooling_rate`](equations::radiative_cooling_rate)). A flame of depth `L`
    /// has emissivity `1 − e^(−a L)`. Not in the paper; 0 (the benches') turns it off.
    pub radiative_absorption: f32,
    /// How far hot gas expands, from 0 (not at all, the paper's air) to 1 (an ideal gas, which
    /// at `T` occupies `T/T_0` of its cold volume, on absolute temperatures): eq. (9)'s rest
    /// density at each particle's temperature
    /// ([`expanded_rest_density`](equations::expanded_rest_density)).
    pub thermal_expansion: f32,
    /// Rate (1/s) at which air velocity relaxes to the air around the volume (at rest, or the
    /// wind's), the drag of the room around it. Not in the paper: without it a periodic box
    /// keeps every bit of momentum a gust gives it and the flame never straightens. In a volume
    /// with open faces it acts only in a sponge layer one kernel support deep along them, in
    /// full at the face and falling as the square of the depth
    /// ([`Domain::sponge_weight`](crate::sim::grid::Domain::sponge_weight)): its air comes to
    /// rest by leaving. A steady push `a` gives air speed `a / drag` where it acts.
    pub air_drag: f32,
    /// Vorticity confinement strength `ε`, 1/s (Fedkiw, Stam & Jensen 2001): spins the small
    /// eddies a fire larger than a candle needs back up, as the acceleration `ε s (N × ω)`.
    /// Not in the paper (its conclusion names the lack); 0, the benches' value, turns it off.
    pub vorticity_confinement: f32,
    /// The fuel that [`FuelSource`](crate::FuelSource)s release into the volume and how it
    /// burns ([`Combustion`], paraffin by default). Not in the paper, whose heat sources are
    /// boxes held hot; a volume with no fuel source burns nothing.
    pub combustion: Combustion,
    /// The rest spacing, m, this fire's look is tuned at: the renderer gives each particle
    /// `rest_spacing / tuned_spacing` of a tuned particle's light and smoke, because the
    /// billboards of a fire at a finer spacing overlap that many times deeper along a line of
    /// sight (billboards are sized in spacings). The fire is then as bright and as smoky at any
    /// resolution. [`with_spacing`](Self::with_spacing) and the quality levels keep it;
    /// [`at_length_scale`](Self::at_length_scale) scales it with the fire. A described fire's
    /// is the spacing of [`LOOK_PARTICLES_ACROSS`](crate::LOOK_PARTICLES_ACROSS) particles
    /// across its heat source, whatever its resolution; a bench's, its own spacing.
    /// Within [`MAX_TUNED_SPACING_RATIO`] of the rest spacing either way, so no particle's
    /// light is scaled past what a colour can hold.
    pub tuned_spacing: f32,
}

/// How far [`FireSettings::tuned_spacing`] may be from the rest spacing, as a ratio either
/// way: a fire a thousand times finer than its look was tuned at has a billion times the
/// particles.
pub const MAX_TUNED_SPACING_RATIO: f32 = 1000.0;

/// How long each frame's steps are ([`FireSettings::step_for_flow`]).
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq)]
#[reflect(Default, Debug, PartialEq)]
pub enum TimeStepControl {
    /// Every step is the settings' solver step ([`FireSettings::solver_step`]): the paper's
    /// Algorithm 1, whose speed limit (eq. 15) is what keeps it stable. The benches' choice, so
    /// that they do what the paper says they do.
    #[default]
    Fixed,
    /// The solver step is the longest step; each frame's is the shorter of it and the stable
    /// step of the flow the volume's last [`FireStats`](crate::FireStats) measured
    /// ([`flow_step_limit`](equations::flow_step_limit): the signal speed between neighbours
    /// that close on each other, and the largest acceleration), never under
    /// [`MIN_FLOW_STEP_SHARE`] of it. The speed limit is then a safety net, not what keeps the
    /// step stable. Described fires ([`FireDescription`](crate::FireDescription)) and the
    /// presets step this way.
    FollowFlow,
}

/// The shortest step [`TimeStepControl::FollowFlow`] takes, as a share of the solver step:
/// a flow that would need shorter (a solid driven through the air at many times the speed of
/// sound, a push of thousands of g) is held by the speed limit instead, and a frame's steps
/// stay within [`MAX_SOLVER_STEPS_PER_FRAME`].
pub const MIN_FLOW_STEP_SHARE: f32 = 0.125;

impl Default for FireSettings {
    fn default() -> Self {
        TestBench::Bench2.settings_smoothed_over(SMOOTHING_PER_SPACING)
    }
}

const OWNER: &str = "FireSettings";

impl FireSettings {
    /// Checks that every value is one the simulation can run with, returning the first field
    /// that is not: each field on its own (finite, signed and bounded as its docs say), then
    /// the bounds that follow from the others:
    ///
    /// - the smoothing length at most [`MAX_SMOOTHING_PER_SPACING`] rest spacings (past it each
    ///   particle has over a thousand neighbours);
    /// - the particle diameter at most [`MAX_DIAMETER_PER_SMOOTHING`] smoothing lengths, so the
    ///   speed limit `0.4 D/Δt` moves a particle at most one smoothing length a step;
    /// - sound no faster than [`MAX_ACOUSTIC_NUMBER`] smoothing lengths a solver step, for the
    ///   stiffness `k` and the background pressure `p_b / ρ_0` each (the pressure force of a
    ///   stiffer gas overshoots a whole kernel in one step and the particles fly apart);
    /// - buoyancy `|g|·buoyancy_scale` at most [`MAX_ACCELERATION`];
    /// - the flame threshold between the ambient and the heat source temperatures (outside it
    ///   every particle, or none, is flame);
    /// - viscosity and diffusion within what [`MAX_SUBSTEPS_PER_STEP`] explicit steps can take,
    ///   and `max_steps_per_frame` within [`MAX_SOLVER_STEPS_PER_FRAME`];
    /// - the tuned spacing within [`MAX_TUNED_SPACING_RATIO`] of the rest spacing either way.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check_each_field()?;
        self.check_bounds()
    }

    /// Each field on its own: finite, and signed and bounded as its docs say.
    fn check_each_field(&self) -> Result<(), ConfigError> {
        use Rule::{AboveAbsoluteZero, NonNegative, Positive};
        let s = self;
        #[rustfmt::skip]
        let fields: [(&'static str, f32, Rule); 20] = [
            ("particle_mass", s.particle_mass, Positive),
            ("particle_diameter", s.particle_diameter, Positive),
            ("pressure_stiffness", s.pressure_stiffness, NonNegative),
            ("background_pressure", s.background_pressure, NonNegative),
            ("viscosity", s.viscosity, NonNegative),
            ("thermal_diffusivity", s.thermal_diffusivity, NonNegative),
            ("rest_density", s.rest_density, Positive),
            ("ambient_temperature", s.ambient_temperature, AboveAbsoluteZero),
            ("buoyancy_scale", s.buoyancy_scale, NonNegative),
            ("smoothing_length", s.smoothing_length, Positive),
            ("time_step", s.time_step, Positive),
            ("heat_source_temperature", s.heat_source_temperature, AboveAbsoluteZero),
            ("flame_threshold", s.flame_threshold, AboveAbsoluteZero),
            ("cooling_rate", s.cooling_rate, NonNegative),
            ("radiative_absorption", s.radiative_absorption, Rule::Range(0.0, MAX_RADIATIVE_ABSORPTION)),
            ("thermal_expansion", s.thermal_expansion, Rule::Range(0.0, 1.0)),
            ("air_drag", s.air_drag, NonNegative),
            ("vorticity_confinement", s.vorticity_confinement, Rule::Range(0.0, MAX_ACCELERATION)),
            ("particle_count", s.particle_count as f32, Positive),
            ("tuned_spacing", s.tuned_spacing, Positive),
        ];
        for (field, value, rule) in fields {
            check(OWNER, field, value, rule)?;
        }
        #[rustfmt::skip]
        let vectors = [
            (["external_acceleration.x", "external_acceleration.y", "external_acceleration.z"], s.external_acceleration),
            (["gravity.x", "gravity.y", "gravity.z"], s.gravity),
        ];
        for (fields, value) in vectors {
            check_vec(OWNER, fields, value, Rule::Acceleration)?;
        }
        self.check_combustion()
    }

    /// The fuel's properties: a heat of combustion no larger than can heat pure fuel to
    /// [`MAX_TEMPERATURE_CELSIUS`], a share of soot from 0 to 1, rates bounded as the
    /// accelerations are, temperatures above absolute zero, and a Lewis number of at least 1
    /// (the step is chosen for heat's diffusion, so nothing may diffuse faster).
    fn check_combustion(&self) -> Result<(), ConfigError> {
        use Rule::{AboveAbsoluteZero, Range};
        let c = &self.combustion;
        let most_heat = MAX_TEMPERATURE_CELSIUS * crate::sim::combustion::GAS_SPECIFIC_HEAT;
        #[rustfmt::skip]
        let fields: [(&'static str, f32, Rule); 10] = [
            ("combustion.heat_of_combustion", c.heat_of_combustion, Range(0.0, most_heat)),
            ("combustion.stoichiometric_oxygen", c.stoichiometric_oxygen, Range(f32::MIN_POSITIVE, 1.0e3)),
            ("combustion.fuel_lewis_number", c.fuel_lewis_number, Range(1.0, 1.0e3)),
            ("combustion.ignition_temperature", c.ignition_temperature, AboveAbsoluteZero),
            ("combustion.burn_rate", c.burn_rate, Range(0.0, MAX_ACCELERATION)),
            ("combustion.soot_yield", c.soot_yield, Range(0.0, 1.0)),
            ("combustion.condensation_temperature", c.condensation_temperature, AboveAbsoluteZero),
            ("combustion.condensation_rate", c.condensation_rate, Range(0.0, MAX_ACCELERATION)),
            ("combustion.critical_flame_temperature", c.critical_flame_temperature, AboveAbsoluteZero),
            ("combustion.flame_temperature", c.flame_temperature, AboveAbsoluteZero),
        ];
        for (field, value, rule) in fields {
            check(OWNER, field, value, rule)?;
        }
        Ok(())
    }

    /// The bounds each field takes from the others, once each is known to be finite and
    /// signed right (see [`validate`](Self::validate)).
    fn check_bounds(&self) -> Result<(), ConfigError> {
        let s = self;
        let sound = MAX_ACOUSTIC_NUMBER * s.smoothing_length / s.solver_step();
        let lift = s.gravity.length();
        let buoyancy = if lift > 0.0 {
            MAX_ACCELERATION / lift
        } else {
            f32::MAX
        };
        // Past what MAX_SUBSTEPS_PER_STEP explicit steps can take, every frame would stall.
        let explicit = MAX_SUBSTEPS_PER_STEP as f32 / (s.time_step * s.laplacian_weight_sum());
        let steps = (MAX_SOLVER_STEPS_PER_FRAME / s.solver_steps_per_step()).max(1) as f32;
        #[rustfmt::skip]
        let bounds: [(&'static str, f32, f32, f32); 10] = [
            ("smoothing_length", s.smoothing_length, 0.0, MAX_SMOOTHING_PER_SPACING * s.rest_spacing()),
            ("particle_diameter", s.particle_diameter, 0.0, MAX_DIAMETER_PER_SMOOTHING * s.smoothing_length),
            ("pressure_stiffness", s.pressure_stiffness, 0.0, sound * sound),
            ("background_pressure", s.background_pressure, 0.0, s.rest_density * sound * sound),
            ("buoyancy_scale", s.buoyancy_scale, 0.0, buoyancy),
            ("flame_threshold", s.flame_threshold, s.ambient_temperature, s.heat_source_temperature),
            ("viscosity", s.viscosity, 0.0, explicit),
            ("thermal_diffusivity", s.thermal_diffusivity, 0.0, explicit),
            ("max_steps_per_frame", s.max_steps_per_frame as f32, 1.0, steps),
            ("tuned_spacing", s.tuned_spacing, s.rest_spacing() / MAX_TUNED_SPACING_RATIO, s.rest_spacing() * MAX_TUNED_SPACING_RATIO),
        ];
        for (field, value, min, max) in bounds {
            check(OWNER, field, value, Rule::Range(min, max))?;
        }
        Ok(())
    }

    /// `W`, what the Laplacian weights of a particle at rest sum to for this smoothing length
    /// ([`SmoothingKernel::laplacian_weight_sum`]): `≈ 5.9 / s²` for the cubic spline.
    pub fn laplacian_weight_sum(&self) -> f32 {
        static UNIT: OnceLock<f32> = OnceLock::new();
        let unit = *UNIT.get_or_init(|| CubicSpline::new(1.0).laplacian_weight_sum());
        unit / (self.smoothing_length * self.smoothing_length)
    }

    /// How many explicit solver steps each `Δt` is taken in: the fewest that keep
    /// `dt·max(ν, κ)·W ≤ 1`, the bound within which an explicit viscous or diffusive step is a
    /// weighted average (stable, with no overshoot; the stability limit itself is 2).
    pub fn solver_steps_per_step(&self) -> u32 {
        let stiffness = self.time_step * self.viscosity.max(self.thermal_diffusivity);
        let n = (stiffness * self.laplacian_weight_sum()).ceil();
        if n.is_finite() {
            (n as u32).clamp(1, MAX_SUBSTEPS_PER_STEP)
        } else {
            MAX_SUBSTEPS_PER_STEP
        }
    }

    /// The length of one solver step, `Δt /` [`solver_steps_per_step`](Self::solver_steps_per_step).
    pub fn solver_step(&self) -> f32 {
        self.time_step / self.solver_steps_per_step() as f32
    }

    /// The longest step for a flow whose neighbours close on each other at up to
    /// `closing_speed` m/s and whose largest acceleration is `acceleration` m/s² (a volume's
    /// [`FireStats`](crate::FireStats)), as [`time_step_control`](Self::time_step_control)
    /// says: the solver step where it is [`Fixed`](TimeStepControl::Fixed); otherwise the
    /// shorter of it and [`flow_step_limit`](equations::flow_step_limit) at the rest spacing
    /// and the speed of sound `√k`, no shorter than [`MIN_FLOW_STEP_SHARE`] of it. A NaN
    /// measurement counts as no flow, an infinite one as the most violent.
    pub fn step_for_flow(&self, closing_speed: f32, acceleration: f32) -> f32 {
        let longest = self.solver_step();
        match self.time_step_control {
            TimeStepControl::Fixed => longest,
            TimeStepControl::FollowFlow => equations::flow_step_limit(
                self.rest_spacing(),
                self.pressure_stiffness.sqrt(),
                closing_speed,
                acceleration,
            )
            .clamp(MIN_FLOW_STEP_SHARE * longest, longest),
        }
    }

    /// The most simulated time one frame advances, s: [`max_steps_per_frame`](Self::max_steps_per_frame)
    /// steps of `Δt`. A longer frame drops the rest, however short the flow makes its steps.
    pub fn max_time_per_frame(&self) -> f32 {
        self.max_steps_per_frame as f32 * self.time_step
    }

    /// The same fire at another resolution: particles `spacing` apart at rest (so mass
    /// `ρ_0·spacing³`), the smoothing length and particle diameter in the same proportion to
    /// the spacing, and `Δt` in proportion too, which keeps the CFL speed limit
    /// `0.4 D/Δt`. Everything physical (`ν`, `κ`, gravity, buoyancy, pressure, temperatures,
    /// cooling, drag) is unchanged, so the flame should be too, in more detail; the particle
    /// count of [`FireVolume::for_settings`](crate::FireVolume::for_settings) and the step cap
    /// follow. Heat sources and volumes are sized in world units, so they stay as they are.
    pub fn with_spacing(&self, spacing: f32) -> FireSettings {
        let ratio = spacing / self.rest_spacing();
        FireSettings {
            particle_count: (self.particle_count as f32 / ratio.powi(3))
                .round()
                .max(1.0) as u32,
            particle_mass: self.rest_density * spacing.powi(3),
            particle_diameter: self.particle_diameter * ratio,
            smoothing_length: self.smoothing_length * ratio,
            time_step: self.time_step * ratio,
            max_steps_per_frame: (self.max_steps_per_frame as f32 / ratio).ceil().max(1.0) as u32,
            ..self.clone()
        }
    }

    /// A geometrically similar fire `scale` times the size, under the same gravity
    /// (Froude similarity, `u ∝ √L`): lengths and the spacing times `scale`, times times
    /// `√scale`, viscosity and diffusivity times `scale^1.5`, pressure (per unit density, a
    /// speed squared) times `scale`, rates over `√scale`. The flame keeps its shape and burns
    /// `1/√scale` times faster, as a small flame does. Volumes and heat sources must be made
    /// `scale` times the size too (the bench helpers take a scale).
    pub fn at_length_scale(&self, scale: f32) -> FireSettings {
        let root = scale.sqrt();
        FireSettings {
            particle_mass: self.particle_mass * scale.powi(3),
            particle_diameter: self.particle_diameter * scale,
            smoothing_length: self.smoothing_length * scale,
            pressure_stiffness: self.pressure_stiffness * scale,
            background_pressure: self.background_pressure * scale,
            viscosity: self.viscosity * scale * root,
            thermal_diffusivity: self.thermal_diffusivity * scale * root,
            time_step: self.time_step * root,
            max_steps_per_frame: (self.max_steps_per_frame as f32 / root).ceil().max(1.0) as u32,
            cooling_rate: self.cooling_rate / root,
            // Radiation cools at a rate in proportion to `a`: kept in step with the rates
            // (a fire of that size with the same soot would be optically thicker).
            radiative_absorption: self.radiative_absorption / root,
            air_drag: self.air_drag / root,
            vorticity_confinement: self.vorticity_confinement / root,
            tuned_spacing: self.tuned_spacing * scale,
            ..self.clone()
        }
    }

    /// The lattice spacing at which particles of mass `m` make the rest density `ρ_0`:
    /// `(m / ρ_0)^(1/3)`.
    pub fn rest_spacing(&self) -> f32 {
        (self.particle_mass / self.rest_density).cbrt()
    }

    /// The CFL speed limit of eq. (15), `0.4 D / Δt`, on the speed through the air around a
    /// particle ([`clamp_speed`](crate::sim::equations::clamp_speed)).
    pub fn max_speed(&self) -> f32 {
        equations::max_speed(self.particle_diameter, self.time_step)
    }

    /// The kernel's support radius `2s`.
    pub fn kernel_support(&self) -> f32 {
        2.0 * self.smoothing_length
    }

    /// The kernel of eq. (2) with this smoothing length.
    pub fn kernel(&self) -> CubicSpline {
        CubicSpline::new(self.smoothing_length)
    }

    /// The per-step constants for a volume simulated in the frame `world_from_sim` (see
    /// [`simulation_frame`](crate::volume::simulation_frame)) in the world-space `air` around
    /// it: gravity, the air's push and velocity and the constant external acceleration rotated
    /// into that frame.
    pub fn sph_params_in(&self, world_from_sim: &Affine3A, air: &SurroundingAir) -> SphParams {
        let sim_from_world = world_from_sim.matrix3.transpose();
        SphParams {
            air_velocity: sim_from_world * air.velocity,
            ..self.sph_params(
                sim_from_world * self.gravity,
                sim_from_world * (self.external_acceleration + air.acceleration),
            )
        }
    }

    /// The per-step constants for a volume whose local frame sees gravity `gravity` and the
    /// total external acceleration `external` (both already rotated into that frame).
    pub fn sph_params(&self, gravity: Vec3, external: Vec3) -> SphParams {
        SphParams {
            mass: self.particle_mass,
            rest_density: self.rest_density,
            stiffness: self.pressure_stiffness,
            background_pressure: self.background_pressure,
            viscosity: self.viscosity,
            thermal_diffusivity: self.thermal_diffusivity,
            ambient_temperature: self.ambient_temperature,
            gravity,
            buoyancy_scale: self.buoyancy_scale,
            external_acceleration: external,
            time_step: self.solver_step(),
            max_speed: self.max_speed(),
            cooling_rate: self.cooling_rate,
            radiative_absorption: self.radiative_absorption,
            thermal_expansion: self.thermal_expansion,
            air_drag: self.air_drag,
            air_velocity: Vec3::ZERO,
            vorticity_confinement: self.vorticity_confinement,
            combustion: self.combustion,
        }
    }
}

/// The settings the simulation is running with: the last [`FireSettings`] that passed
/// [`FireSettings::validate`], and the error that rejected the latest change, if it was. A
/// resource for the global settings; [`ActiveVolumeFireSettings`] for a volume's own.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct ActiveFireSettings {
    settings: FireSettings,
    last_error: Option<ConfigError>,
}

impl ActiveFireSettings {
    /// The settings in use.
    pub fn settings(&self) -> &FireSettings {
        &self.settings
    }

    /// Why the most recent change to [`FireSettings`] was rejected; `None` once a valid change
    /// has been applied.
    pub fn last_error(&self) -> Option<&ConfigError> {
        self.last_error.as_ref()
    }
}

impl std::ops::Deref for ActiveFireSettings {
    type Target = FireSettings;

    fn deref(&self) -> &FireSettings {
        &self.settings
    }
}

/// Validates [`FireSettings`] whenever it changes (and when first added), and makes it the
/// [`ActiveFireSettings`] if it is valid; otherwise logs the error once and keeps the last good
/// settings running.
pub fn apply_fire_settings(settings: Res<FireSettings>, mut active: ResMut<ActiveFireSettings>) {
    if !settings.is_changed() {
        return;
    }
    match settings.validate() {
        Ok(()) => {
            active.settings = settings.clone();
            active.last_error = None;
        }
        Err(error) => {
            error!("{error}; the fire keeps its previous settings");
            active.last_error = Some(error);
        }
    }
}

/// A volume's own fire: put it on a [`FireVolume`](crate::FireVolume)'s entity to override
/// the global [`FireSettings`] resource for that volume alone (its clock steps at its own
/// `Δt`). Validated like the resource; see [`ActiveVolumeFireSettings`].
#[derive(Component, Reflect, Clone, Debug, PartialEq, Deref, DerefMut)]
#[reflect(Component, Debug, PartialEq)]
pub struct VolumeFireSettings(pub FireSettings);

/// The settings a volume with [`VolumeFireSettings`] runs with: the last of them that passed
/// validation, and why the latest change was rejected, if it was. Added beside them by the
/// plugin; a volume whose own settings have never been valid has none and is not simulated.
#[derive(Component, Clone, Debug, Default, PartialEq, Deref)]
pub struct ActiveVolumeFireSettings(ActiveFireSettings);

/// Validates every volume's [`VolumeFireSettings`] when they change or the entity becomes a
/// volume (the settings may have been inserted first), and keeps the last good ones beside
/// them as [`ActiveVolumeFireSettings`] (removed with them).
#[allow(clippy::type_complexity)]
pub fn apply_volume_fire_settings(
    mut commands: Commands,
    mut volumes: Query<(
        Entity,
        Ref<VolumeFireSettings>,
        Ref<crate::FireVolume>,
        Option<&mut ActiveVolumeFireSettings>,
    )>,
    mut removed: RemovedComponents<VolumeFireSettings>,
) {
    for entity in removed.read() {
        if let Ok(mut entity) = commands.get_entity(entity) {
            entity.try_remove::<ActiveVolumeFireSettings>();
        }
    }
    for (entity, settings, volume, active) in &mut volumes {
        if !settings.is_changed() && !volume.is_added() {
            continue;
        }
        match (settings.validate(), active) {
            (Ok(()), Some(mut active)) => {
                active.0.settings = settings.0.clone();
                active.0.last_error = None;
            }
            (Ok(()), None) => {
                commands
                    .entity(entity)
                    .insert(ActiveVolumeFireSettings(ActiveFireSettings {
                        settings: settings.0.clone(),
                        last_error: None,
                    }));
            }
            (Err(error), Some(mut active)) => {
                error!("{error} on {entity}; the volume keeps its previous settings");
                active.0.last_error = Some(error);
            }
            (Err(error), None) => {
                error!("{error} on {entity}; the volume is not simulated until they are valid");
            }
        }
    }
}

/// A query term for the settings a volume runs with: its own last good ones where it has
/// [`VolumeFireSettings`] (none while those have never been valid), the global ones otherwise.
#[derive(QueryData)]
pub struct VolumeSettings {
    own: Option<Ref<'static, ActiveVolumeFireSettings>>,
    has_own: Has<VolumeFireSettings>,
}

impl VolumeSettingsItem<'_, '_> {
    /// The settings the volume runs with, given the global ones; `None` while its own have
    /// never been valid.
    pub fn get<'a>(&'a self, global: &'a ActiveFireSettings) -> Option<&'a FireSettings> {
        match (self.has_own, &self.own) {
            (false, _) => Some(global.settings()),
            (true, Some(own)) => Some(own.settings()),
            (true, None) => None,
        }
    }

    /// Whether the volume's own settings changed since the system last ran.
    pub fn changed(&self) -> bool {
        self.own.as_ref().is_some_and(|own| own.is_changed())
    }
}

#[cfg(test)]
mod tests;
