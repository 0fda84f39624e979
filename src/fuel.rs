//! [`FuelSource`]: a gas burner or a candle's wick that releases fuel vapour into the air,
//! which burns where the gas is hot enough ([`Combustion`]); its state
//! ([`FuelSourceState`]: lit or not, how hot its wick is, how much it released), the messages
//! a game hears when one catches or goes out ([`FuelIgnited`], [`FuelWentOut`]), and
//! [`update_fuel_sources`], which keeps the wicks from what the volumes measured.
//!
//! A wick is the feedback loop of a real candle: the flame heats the wick, the hot wick
//! vaporises wax, the vapour burns. Its temperature follows the gas in its box over its
//! [response time](Wick::response_time), and it releases vapour in proportion to how far
//! it is above its [ignition temperature](Wick::ignition_temperature). A gust that tears the
//! flame away leaves fresh vapour in cold air, which does not light; if the flame stays away
//! longer than the wick takes to cool, the wick goes out, and the vapour it still gives off
//! while it cools condenses into the smoke of a blown-out candle. A match (a small, short
//! [`HeatSource`](crate::HeatSource)), another flame, or [`FuelSourceState::ignite`] lights
//! it again.

use crate::FireSettings;
use crate::settings::{ConfigError, MAX_TEMPERATURE_CELSIUS, Rule, check, check_vec};
pub use crate::sim::combustion::Combustion;
use crate::sim::{SourceBox, SourceGas};
use bevy::math::{Affine3A, Vec3A};
use bevy::prelude::*;

/// How long [`FuelSourceState::ignite`] lights a source for, s: as long as a match is held to
/// a wick.
pub const LIGHTING_TIME: f32 = 0.3;

/// The temperature the gas in a source's box is held at while [`FuelSourceState::ignite`]
/// lights it, °C: a match's flame.
pub const LIGHTING_TEMPERATURE: f32 = 1_200.0;

/// A box that releases fuel vapour into every [`FireVolume`](crate::FireVolume) it is in, at
/// the volume's [`Combustion`]: a gas burner, or a candle's wick. The box is centred on the
/// entity and follows its [`GlobalTransform`], as a [`HeatSource`](crate::HeatSource)'s does.
///
/// The vapour burns only where the gas is above the fuel's ignition temperature, so a new
/// source needs lighting: a flame, a match, or [`FuelSourceState::ignite`]
/// (`FuelSourceState::lit()` spawns it being lit).
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component, Debug, PartialEq)]
#[require(Transform, FuelSourceState)]
pub struct FuelSource {
    /// Full extents of the box the vapour comes out of, in the entity's local space.
    pub size: Vec3,
    /// How much it releases.
    pub release: FuelRelease,
    /// The vapour's temperature as it is released, °C.
    pub vapour_temperature: f32,
    /// Whether it releases at all (a burner turned off keeps its source, disabled).
    pub enabled: bool,
}

/// How much fuel a [`FuelSource`] releases.
#[derive(Reflect, Clone, Copy, Debug, PartialEq)]
pub enum FuelRelease {
    /// A gas burner: `rate` kg/s while it is enabled, lit or not.
    Burner {
        /// Fuel released, kg/s.
        rate: f32,
    },
    /// A wick: as much as its flame heats it ([`Wick`]).
    Wick(Wick),
}

/// A candle's wick: the heat its flame gives back vaporises its fuel (see the
/// [module docs](self)).
#[derive(Reflect, Clone, Copy, Debug, PartialEq)]
pub struct Wick {
    /// Fuel released at full heat, kg/s.
    pub rate: f32,
    /// Wick temperature below which it releases nothing: it has gone out, °C.
    pub ignition_temperature: f32,
    /// Wick temperature at and above which it releases its full `rate`, °C.
    pub burning_temperature: f32,
    /// Time its temperature takes to follow the gas around it, s: about how long a flame can be
    /// torn away from it before it goes out.
    pub response_time: f32,
    /// How fast the gas in its box takes the wick's temperature, 1/s: the hot wick heats the
    /// vapour and air that touch it, which is what holds a flame's base on it.
    pub heating_rate: f32,
    /// Which of its box's gas temperatures it follows.
    pub follows: SurfaceGas,
}

/// The gas temperature a [`Wick`]'s temperature follows.
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SurfaceGas {
    /// The mean of the gas in its box: a wick, standing in its own flame's base.
    #[default]
    Mean,
    /// The hottest gas in its box: a surface that chars wherever a flame licks it, as paper
    /// held over a candle does (the mean over a box round a sheet wider than the flame stays
    /// cool: at the mean, paper 14 mm over a candle never passed 228 °C).
    Hottest,
}

impl Wick {
    /// A household candle's: 0.11 g of wax a minute at full heat, about 80 W at paraffin's
    /// 43 MJ/kg (Hamins, Bundy and Dillon 2005 measured 0.1 g/min and 80 W on such candles),
    /// out below paraffin's boiling point (about 400 °C), a quarter of a second to respond.
    pub const CANDLE: Wick = Wick {
        rate: 1.9e-6,
        ignition_temperature: 300.0,
        burning_temperature: 600.0,
        response_time: 0.5,
        heating_rate: 200.0,
        follows: SurfaceGas::Mean,
    };

    /// The box a candle's wick releases its vapour in, full extents, m: 6 mm across and 10 mm
    /// tall, the wick and the dark zone of vapour round it. The fuel then leaves the box rich
    /// and burns as it mixes with the air round it, so the flame is a candle's shape: at the
    /// candle preset's resolution a 12 mm box burnt a flame 18.5 mm tall and 11.1 mm wide (the
    /// extents of its flame particles' centres), this one 23.7 mm by 5.2 mm, and a 4 mm box
    /// kept too few particles to take its full heat (40 W).
    pub const CANDLE_BOX: Vec3 = Vec3::new(0.006, 0.010, 0.006);

    /// This wick on a fire `scale` times the size, similar to this one in gravity (Froude
    /// similarity, as the [`FirePreset`](crate::FirePreset)s are to the candle): its rate times
    /// `scale^{5/2}` (a similar fire's heat release grows as `D^{5/2}`: its air flows through
    /// an area `D²` at a speed `√(g D)`, so the fuel's share of that air is this wick's), its
    /// response time times `√scale` and its heating rate divided by it (a similar fire's times
    /// grow as `√D`), its temperatures unchanged.
    pub fn froude_scaled(self, scale: f32) -> Wick {
        let root = scale.sqrt();
        Wick {
            rate: self.rate * scale * scale * root,
            response_time: self.response_time * root,
            heating_rate: self.heating_rate / root,
            ..self
        }
    }

    /// What it releases at `temperature` °C, kg/s: nothing below its ignition temperature, its
    /// full rate above its burning temperature, in proportion between.
    pub fn release_at(&self, temperature: f32) -> f32 {
        let span = (self.burning_temperature - self.ignition_temperature).max(f32::EPSILON);
        self.rate * ((temperature - self.ignition_temperature) / span).clamp(0.0, 1.0)
    }
}

impl FuelSource {
    /// A gas burner of the given full extents releasing `rate` kg/s of fuel at `vapour_temperature` °C.
    pub fn burner(size: Vec3, rate: f32, vapour_temperature: f32) -> Self {
        Self {
            size,
            release: FuelRelease::Burner { rate },
            vapour_temperature,
            enabled: true,
        }
    }

    /// A candle's wick of the given full extents ([`Wick::CANDLE`]; [`Wick::CANDLE_BOX`] is a
    /// candle's), its vapour at paraffin's boiling point, 400 °C.
    pub fn candle_wick(size: Vec3) -> Self {
        Self {
            size,
            release: FuelRelease::Wick(Wick::CANDLE),
            vapour_temperature: 400.0,
            enabled: true,
        }
    }

    /// Checks every value: a finite, positive size, rates and a response time that are finite
    /// and not negative, temperatures above absolute zero, and a wick whose burning
    /// temperature is above its ignition temperature.
    pub fn validate(&self) -> Result<(), ConfigError> {
        const OWNER: &str = "FuelSource";
        check_vec(
            OWNER,
            ["size.x", "size.y", "size.z"],
            self.size,
            Rule::Positive,
        )?;
        check(
            OWNER,
            "vapour_temperature",
            self.vapour_temperature,
            Rule::AboveAbsoluteZero,
        )?;
        match self.release {
            FuelRelease::Burner { rate } => check(OWNER, "release.rate", rate, Rule::NonNegative),
            FuelRelease::Wick(wick) => {
                check(OWNER, "release.rate", wick.rate, Rule::NonNegative)?;
                check(
                    OWNER,
                    "release.ignition_temperature",
                    wick.ignition_temperature,
                    Rule::AboveAbsoluteZero,
                )?;
                // Above its ignition temperature, which is above absolute zero.
                check(
                    OWNER,
                    "release.burning_temperature",
                    wick.burning_temperature,
                    Rule::Range(wick.ignition_temperature, MAX_TEMPERATURE_CELSIUS),
                )?;
                check(
                    OWNER,
                    "release.response_time",
                    wick.response_time,
                    Rule::NonNegative,
                )?;
                check(
                    OWNER,
                    "release.heating_rate",
                    wick.heating_rate,
                    Rule::Range(0.0, crate::validation::MAX_ACCELERATION),
                )
            }
        }
    }
}

/// What a [`FuelSource`] is doing: added with it, kept by [`update_fuel_sources`] from what the
/// volumes measure in its box, and read by the game.
#[derive(Component, Reflect, Clone, Copy, Debug, Default, PartialEq)]
#[reflect(Component, Debug, PartialEq)]
pub struct FuelSourceState {
    /// The wick's temperature, °C (`None` until first measured: the ambient air's then).
    wick_temperature: Option<f32>,
    /// The mean temperature of the gas in its box, as last measured, °C.
    gas_temperature: Option<f32>,
    /// How many particles its box held, as last measured.
    box_particles: Option<u32>,
    /// How many its box has held of late: the measurements' mean over [`BOX_COUNT_TIME`],
    /// which its release is shared among.
    mean_box_particles: Option<f32>,
    /// The hottest gas in its box, as last measured, °C.
    hottest_gas: Option<f32>,
    /// Heat released by burning within a kernel support of its box, as last measured, W.
    box_heat_release: Option<f32>,
    /// Whether it burns: it releases fuel and has a flame in its box (see
    /// [`is_burning`](FuelSourceState::is_burning)), or had one less than [`GUTTER_TIME`] ago.
    burning: bool,
    /// Seconds since it last had a flame in its box, while it still counts as burning.
    guttering: f32,
    /// Fuel it releases now, kg/s.
    release_rate: f32,
    /// Fuel it has released since it was spawned, kg.
    released: f64,
    /// Seconds it is still being lit for.
    lighting: f32,
}

impl FuelSourceState {
    /// A source being lit as it is spawned, as [`ignite`](Self::ignite) does.
    pub fn lit() -> Self {
        let mut state = Self::default();
        state.ignite();
        state
    }

    /// Lights the source: for [`LIGHTING_TIME`] the gas in its box is held at
    /// [`LIGHTING_TEMPERATURE`], and a wick is heated to its burning temperature, as a match
    /// held to it would. It burns on if its flame can keep itself alight there.
    pub fn ignite(&mut self) {
        self.lighting = LIGHTING_TIME;
    }

    /// Whether it is burning: releasing fuel, with a flame at its box (gas in it above its
    /// fuel's ignition temperature, and gas within a kernel support of it burning at least
    /// [`FLAME_SHARE`] of the heat its release could give), or with one there less than
    /// [`GUTTER_TIME`] ago. Hot gas that no longer
    /// burns (air whose oxygen a flame has used up, under a jar) is no flame.
    pub fn is_burning(&self) -> bool {
        self.burning
    }

    /// Whether it is being lit now ([`ignite`](Self::ignite)).
    pub fn is_being_lit(&self) -> bool {
        self.lighting > 0.0
    }

    /// The wick's temperature, °C, once measured (a burner has none).
    pub fn wick_temperature(&self) -> Option<f32> {
        self.wick_temperature
    }

    /// The mean temperature of the gas in its box, °C, once measured.
    pub fn gas_temperature(&self) -> Option<f32> {
        self.gas_temperature
    }

    /// The hottest gas in its box, °C, once measured.
    pub fn hottest_gas(&self) -> Option<f32> {
        self.hottest_gas
    }

    /// Heat released by burning within a kernel support of its box (the flame touching it),
    /// W, once measured.
    pub fn box_heat_release(&self) -> Option<f32> {
        self.box_heat_release
    }

    /// How many particles its box held when last measured.
    pub fn box_particles(&self) -> Option<u32> {
        self.box_particles
    }

    /// Fuel it releases now, kg/s.
    pub fn release_rate(&self) -> f32 {
        self.release_rate
    }

    /// Fuel it has released since it was spawned, kg.
    pub fn released(&self) -> f64 {
        self.released
    }

    /// One frame of `dt` simulated seconds in which the gas in its box was `gas` (if it was
    /// measured), in air at `ambient` °C, burning `fuel`: the wick follows the gas, the
    /// release follows the wick, and the lighting runs down. Returns whether it started or
    /// stopped burning.
    pub fn advance(
        &mut self,
        source: &FuelSource,
        gas: Option<SourceGas>,
        ambient: f32,
        fuel: &Combustion,
        dt: f32,
    ) -> Option<bool> {
        if let Some(gas) = gas {
            self.box_particles = Some(gas.particles);
            // Shared by one frame's count, a box's release gave more fuel the lower the frame
            // rate (each step's particles take the release divided by a count a frame old: the
            // rarer the counts, the less they track the box's); the mean is the box's at any
            // rate.
            let n = gas.particles as f32;
            let keep = (-dt / BOX_COUNT_TIME).exp();
            self.mean_box_particles = Some(match self.mean_box_particles {
                Some(mean) => n + keep * (mean - n),
                None => n,
            });
            if let Some(t) = gas.mean_temperature() {
                self.gas_temperature = Some(t);
                self.hottest_gas = gas.hottest();
                self.box_heat_release = Some(gas.heat_release);
            }
        }
        let gas = self.gas_temperature.unwrap_or(ambient);
        let hottest = self.hottest_gas.unwrap_or(gas);
        self.release_rate = match source.release {
            _ if !source.enabled => 0.0,
            FuelRelease::Burner { rate } => rate,
            FuelRelease::Wick(wick) => {
                let mut t = self.wick_temperature.unwrap_or(ambient);
                if self.lighting > 0.0 {
                    t = t.max(wick.burning_temperature);
                }
                // Exact for a gas that holds still over the frame, at any frame rate.
                let follow = if wick.response_time > 0.0 {
                    1.0 - (-dt / wick.response_time).exp()
                } else {
                    1.0
                };
                let surface_gas = match wick.follows {
                    SurfaceGas::Mean => gas,
                    SurfaceGas::Hottest => hottest,
                };
                t += follow * (surface_gas - t);
                if self.lighting > 0.0 {
                    t = t.max(wick.burning_temperature);
                }
                self.wick_temperature = Some(t);
                wick.release_at(t)
            }
        };
        self.released += self.release_rate as f64 * dt as f64;
        self.lighting = (self.lighting - dt).max(0.0);
        // Burning: a flame in its box (gas past the ignition temperature there, burning) fed by
        // its fuel; a match's heat alone is not, nor is the hot, spent air of a jar the flame
        // has used up, which the wick's own heat would otherwise keep lit for ever. It goes
        // out once it has had none for the gutter time, so a flame that flickers off its wick
        // for a frame neither goes out nor catches again.
        let burning_in_box = self.box_heat_release.unwrap_or(0.0)
            >= FLAME_SHARE * self.release_rate * fuel.heat_of_combustion;
        let flame =
            hottest > fuel.ignition_temperature && self.release_rate > 0.0 && burning_in_box;
        self.guttering = if flame { 0.0 } else { self.guttering + dt };
        let burning = flame || (self.burning && self.guttering < GUTTER_TIME);
        (burning != self.burning).then(|| {
            self.burning = burning;
            burning
        })
    }
}

/// The time, s, over which a [`FuelSource`] averages the count of particles in its box that its
/// release is shared among.
pub const BOX_COUNT_TIME: f32 = 0.1;

/// The least share of the heat a [`FuelSource`]'s release could give that the gas within a
/// kernel support of its box must be burning for it to have a flame there. A flame at a wick
/// burns most of what it releases there: the candle preset's in still air 64.0 W of its
/// wick's 81.7 W (78 %), never less than 18.4 W (23 %) in a frame. Below a tenth, most of the
/// vapour escapes unburnt and the wick smokes: under a sealed jar the candle's flame at its
/// wick fell from 30.8 W to 6.7 and 5.9 W in its fifth and sixth seconds, at 11 % oxygen. Spent
/// air burns nothing. (At 1 %, with the heat release of a frame's last step alone, that
/// candle seemed to gutter from its third second, at 27 W; measured over the frame's steps
/// ([`HEAT_RELEASE_TIME`](crate::sim::combustion::HEAT_RELEASE_TIME)) it never went out.)
pub const FLAME_SHARE: f32 = 0.1;

/// How long a burning [`FuelSource`] can have no flame in its box before it counts as out, s:
/// a guttering candle whose flame leaves its wick for a frame or two has not gone out.
pub const GUTTER_TIME: f32 = 0.1;

/// Sent when a [`FuelSource`] catches: it releases fuel and the gas in its box has caught
/// ([`FuelSourceState::is_burning`]).
#[derive(Message, Clone, Copy, Debug, PartialEq, Eq)]
pub struct FuelIgnited {
    /// The source's entity.
    pub source: Entity,
}

/// Sent when a [`FuelSource`] goes out: it has had no flame in its box
/// ([`FuelSourceState::is_burning`]), or it has released no fuel, for [`GUTTER_TIME`] (blown
/// out, starved of fuel or of air, or put out).
#[derive(Message, Clone, Copy, Debug, PartialEq, Eq)]
pub struct FuelWentOut {
    /// The source's entity.
    pub source: Entity,
}

/// Logs, once per change, any [`FuelSource`] whose values are invalid; such a source releases
/// nothing until it is fixed.
pub fn warn_invalid_fuel_sources(sources: Query<(Entity, &FuelSource), Changed<FuelSource>>) {
    for (entity, source) in &sources {
        if let Err(error) = source.validate() {
            warn!("{error} on {entity}; the source releases nothing");
        }
    }
}

/// The valid fuel sources as boxes in a volume's
/// [`simulation_frame`](crate::volume::simulation_frame) `world_from_sim` that runs on
/// `settings`, with their entities: each releases what its state says, shared among the
/// particles its box has held of late ([`BOX_COUNT_TIME`]; before the first measurement, as
/// many as fill it at rest density), and holds its gas at [`LIGHTING_TEMPERATURE`] while it is
/// being lit.
pub(crate) fn fuel_source_boxes<'a>(
    sources: impl Iterator<
        Item = (
            Entity,
            &'a FuelSource,
            &'a FuelSourceState,
            &'a GlobalTransform,
        ),
    >,
    world_from_sim: &Affine3A,
    half_size: Vec3,
    settings: &FireSettings,
) -> (Vec<SourceBox>, Vec<Entity>) {
    let sim_from_world = world_from_sim.inverse();
    sources
        .filter(|(_, source, _, transform)| {
            source.validate().is_ok()
                && transform.affine().is_finite()
                && transform.affine().matrix3.determinant().is_normal()
        })
        // Only the sources whose box can reach into the volume: each takes one of the few
        // measured places.
        .filter(|(_, source, _, transform)| {
            let centre = sim_from_world.transform_point3(transform.translation());
            let reach = (transform.affine().matrix3 * Vec3A::from(0.5 * source.size)).length();
            (centre.abs() - half_size).max_element() <= reach
        })
        .map(|(entity, source, state, transform)| {
            let world_volume =
                source.size.element_product() * transform.affine().matrix3.determinant().abs();
            let at_rest = world_volume * settings.rest_density / settings.particle_mass;
            let particles = match state.mean_box_particles {
                Some(n) if n > 0.0 => n,
                _ => at_rest.max(1.0),
            };
            // A match held to it holds its gas hot; a wick heats its gas towards its own heat.
            let (temperature, heating_rate) = match (state.is_being_lit(), source.release) {
                (true, _) => (Some(LIGHTING_TEMPERATURE), None),
                (false, FuelRelease::Wick(wick)) if wick.heating_rate > 0.0 => {
                    (state.wick_temperature, Some(wick.heating_rate))
                }
                (false, FuelRelease::Wick(_)) => (None, None),
                (false, FuelRelease::Burner { .. }) => (None, None),
            };
            let source_box = SourceBox {
                volume_to_box: transform.affine().inverse() * *world_from_sim,
                half_extents: source.size * 0.5,
                temperature,
                heating_rate,
                fuel_release: state.release_rate / particles,
                vapour_temperature: source.vapour_temperature,
            };
            (source_box, entity)
        })
        .unzip()
}

/// Advances every [`FuelSourceState`] by its volume's frame from the gas its volume last
/// measured in its box ([`FireStats::source_gas`](crate::FireStats::source_gas)), and sends
/// [`FuelIgnited`] and [`FuelWentOut`] as sources catch and go out (`FireSystems::Configure`,
/// after the clocks and before the inputs, which take the new release rates). A source no
/// volume holds cools to the ambient air.
pub fn update_fuel_sources(
    volumes: Query<(
        &crate::FireClock,
        &crate::FireStats,
        &crate::FireVolumeInputs,
    )>,
    global: Res<crate::ActiveFireSettings>,
    mut sources: Query<(Entity, &FuelSource, &mut FuelSourceState)>,
    mut ignited: MessageWriter<FuelIgnited>,
    mut went_out: MessageWriter<FuelWentOut>,
) {
    let frame = volumes
        .iter()
        .map(|(clock, ..)| clock.steps_this_frame() as f32 * clock.step_length())
        .fold(0.0, f32::max);
    for (entity, source, mut state) in &mut sources {
        // As the first volume whose particles fill its box saw it.
        let measured = volumes.iter().find_map(|(clock, stats, inputs)| {
            let k = inputs.fuel_sources.iter().position(|&e| e == entity)?;
            let gas = stats.source_gas.get(k).copied();
            if gas.is_some_and(|g| g.particles == 0) {
                return None;
            }
            let settings = &inputs.settings;
            Some((
                gas,
                settings.ambient_temperature,
                settings.combustion,
                clock.steps_this_frame() as f32 * clock.step_length(),
            ))
        });
        let (gas, ambient, fuel, dt) =
            measured.unwrap_or((None, global.ambient_temperature, global.combustion, frame));
        match state.advance(source, gas, ambient, &fuel, dt) {
            Some(true) => {
                ignited.write(FuelIgnited { source: entity });
            }
            Some(false) => {
                went_out.write(FuelWentOut { source: entity });
            }
            None => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PARAFFIN: Combustion = Combustion::PARAFFIN;

    /// Gas at `t` °C filling a box with 27 particles, burning (releasing 50 W) where it is
    /// past paraffin's ignition temperature.
    fn gas(t: f32) -> SourceGas {
        SourceGas {
            temperature_sum: 27.0 * t,
            particles: 27,
            max_temperature: t,
            heat_release: if t > PARAFFIN.ignition_temperature {
                50.0
            } else {
                0.0
            },
        }
    }

    #[test]
    fn a_wick_follows_its_gas_over_its_response_time_and_releases_by_its_heat() {
        let wick = FuelSource::candle_wick(Vec3::splat(0.01));
        let mut state = FuelSourceState::default();
        // Cold air: nothing released, not burning.
        assert_eq!(
            state.advance(&wick, Some(gas(25.0)), 25.0, &PARAFFIN, 0.1),
            None
        );
        assert_eq!(state.release_rate(), 0.0);
        // Gas at 1,600 °C for one response time: the wick is 1 − 1/e of the way there.
        let response = Wick::CANDLE.response_time;
        assert_eq!(
            state.advance(&wick, Some(gas(1_600.0)), 25.0, &PARAFFIN, response),
            Some(true)
        );
        let t = state.wick_temperature().unwrap();
        let expected = 25.0 + (1.0 - (-1.0f32).exp()) * 1_575.0;
        assert!((t - expected).abs() < 0.5, "{t} against {expected}");
        // 1,020 °C is past the burning temperature: the full rate.
        assert_eq!(state.release_rate(), Wick::CANDLE.rate);
        // The same time in one frame or in fifty: the wick's temperature does not depend on
        // the frame rate.
        let mut fine = FuelSourceState::default();
        for _ in 0..50 {
            fine.advance(&wick, Some(gas(1_600.0)), 25.0, &PARAFFIN, response / 50.0);
        }
        assert!((fine.wick_temperature().unwrap() - t).abs() < 0.5);
        // Cold gas again: it gutters for the gutter time, then it is out, and its wick cools
        // and stops releasing.
        assert_eq!(
            state.advance(&wick, Some(gas(25.0)), 25.0, &PARAFFIN, 0.5 * GUTTER_TIME),
            None
        );
        assert!(state.is_burning());
        assert_eq!(
            state.advance(&wick, Some(gas(25.0)), 25.0, &PARAFFIN, 0.6 * GUTTER_TIME),
            Some(false)
        );
        assert!(state.release_rate() > 0.0, "a hot wick still smokes");
        state.advance(&wick, Some(gas(25.0)), 25.0, &PARAFFIN, 8.0 * response);
        assert_eq!(state.release_rate(), 0.0);
    }

    #[test]
    fn hot_gas_that_burns_nothing_in_its_box_is_no_flame() {
        // A wick lit and burning in its flame, then in spent air as hot (a sealed jar whose
        // oxygen the flame used up): the wick stays hot and releases, but nothing burns.
        let wick = FuelSource::candle_wick(Vec3::splat(0.01));
        let mut state = FuelSourceState::default();
        assert_eq!(
            state.advance(&wick, Some(gas(1_000.0)), 25.0, &PARAFFIN, 0.5),
            Some(true)
        );
        let spent = SourceGas {
            heat_release: 0.0,
            ..gas(1_000.0)
        };
        assert_eq!(
            state.advance(&wick, Some(spent), 25.0, &PARAFFIN, 0.5 * GUTTER_TIME),
            None
        );
        assert_eq!(
            state.advance(&wick, Some(spent), 25.0, &PARAFFIN, 0.6 * GUTTER_TIME),
            Some(false)
        );
        assert!(state.release_rate() > 0.0, "the wick is still hot");
        // A trace of burning, below FLAME_SHARE of what its release could give, is none.
        let full = Wick::CANDLE.rate * PARAFFIN.heat_of_combustion;
        let trace = SourceGas {
            heat_release: 0.5 * FLAME_SHARE * full,
            ..gas(1_000.0)
        };
        assert_eq!(
            state.advance(&wick, Some(trace), 25.0, &PARAFFIN, 0.1),
            None
        );
        assert_eq!(state.box_heat_release(), Some(0.5 * FLAME_SHARE * full));
    }

    #[test]
    fn a_surface_that_follows_the_hottest_gas_heats_where_a_flame_licks_it() {
        // A box of 27 particles, one of them at 1,000 °C and the rest at 25 °C: the mean is
        // 61.1 °C. Over one response time a wick heats 1 − 1/e of the way to the mean, a
        // surface that follows the hottest gas as far towards 1,000 °C.
        let licked = SourceGas {
            temperature_sum: 26.0 * 25.0 + 1_000.0,
            particles: 27,
            max_temperature: 1_000.0,
            heat_release: 50.0,
        };
        let heat = |follows: SurfaceGas| {
            let surface = Wick {
                follows,
                ..Wick::CANDLE
            };
            let source = FuelSource {
                release: FuelRelease::Wick(surface),
                ..FuelSource::candle_wick(Vec3::splat(0.01))
            };
            let mut state = FuelSourceState::default();
            state.advance(
                &source,
                Some(licked),
                25.0,
                &PARAFFIN,
                surface.response_time,
            );
            state.wick_temperature().unwrap()
        };
        let step = 1.0 - (-1.0f32).exp();
        let mean = 25.0 + 975.0 / 27.0;
        assert!((heat(SurfaceGas::Mean) - (25.0 + step * (mean - 25.0))).abs() < 0.01);
        assert!((heat(SurfaceGas::Hottest) - (25.0 + step * 975.0)).abs() < 0.1);
    }

    #[test]
    fn lighting_a_wick_heats_it_for_the_lighting_time_and_a_burner_releases_its_rate() {
        let wick = FuelSource::candle_wick(Vec3::splat(0.01));
        let mut state = FuelSourceState::lit();
        assert!(state.is_being_lit());
        state.advance(&wick, Some(gas(25.0)), 25.0, &PARAFFIN, 0.1);
        assert_eq!(state.release_rate(), Wick::CANDLE.rate);
        state.advance(&wick, Some(gas(25.0)), 25.0, &PARAFFIN, LIGHTING_TIME);
        assert!(!state.is_being_lit());
        let burner = FuelSource::burner(Vec3::ONE, 1e-3, 25.0);
        let mut state = FuelSourceState::default();
        state.advance(&burner, None, 25.0, &PARAFFIN, 0.5);
        assert_eq!(state.release_rate(), 1e-3);
        assert!((state.released() - 5e-4).abs() < 1e-9);
        let off = FuelSource {
            enabled: false,
            ..burner
        };
        state.advance(&off, None, 25.0, &PARAFFIN, 0.5);
        assert_eq!(state.release_rate(), 0.0);
    }

    #[test]
    fn a_fuel_source_names_its_bad_field() {
        let wick = FuelSource::candle_wick(Vec3::splat(0.01));
        let bad = |source: FuelSource| source.validate().unwrap_err().field;
        assert_eq!(
            bad(FuelSource {
                size: Vec3::new(0.01, -1.0, 0.01),
                ..wick
            }),
            "size.y"
        );
        assert_eq!(
            bad(FuelSource {
                vapour_temperature: f32::NAN,
                ..wick
            }),
            "vapour_temperature"
        );
        assert_eq!(
            bad(FuelSource::burner(Vec3::ONE, -1.0, 25.0)),
            "release.rate"
        );
        let cold = Wick {
            burning_temperature: 100.0,
            ..Wick::CANDLE
        };
        assert_eq!(
            bad(FuelSource {
                release: FuelRelease::Wick(cold),
                ..wick
            }),
            "release.burning_temperature"
        );
        assert!(wick.validate().is_ok());
    }
}
