//! Combustion on the particles: what each particle is made of besides its temperature
//! ([`Composition`]: fuel vapour, oxygen and smoke), the fuel's properties ([`Combustion`]),
//! and the one-step reaction that burns them ([`burn`]), the same on both backends.
//!
//! The model is a single global reaction, fuel + `s` oxygen → products, with no chemistry
//! beyond that (as the simple-chemistry mode of fire codes such as NIST's FDS):
//!
//! - **Burning.** In gas hotter than the [ignition temperature](Combustion::ignition_temperature),
//!   the limiting reactant is consumed at the [burn rate](Combustion::burn_rate) `k`: over a
//!   step `dt` a share `1 − e^(−k dt)` of `min(Y_F, Y_O/s)` (mass fractions of fuel and
//!   oxygen) burns, using `s` times its mass of oxygen, and raises the temperature by
//!   `ΔY ΔH_c / c_p` (the heat of combustion over the gas's specific heat
//!   [`GAS_SPECIFIC_HEAT`]). Gas colder than the ignition temperature does not burn, so a flame
//!   lives only where its own heat keeps the fresh fuel above it: the particles' diffusion
//!   mixes heat into new fuel and oxygen into the fuel.
//! - **Mixing.** Heat and oxygen diffuse at the settings' `κ`, fuel vapour at `κ/Le` (its
//!   [Lewis number](Combustion::fuel_lewis_number): a heavy vapour spreads more slowly than
//!   heat), and smoke not at all: soot and droplets are particles, carried by the gas, with a
//!   Brownian diffusivity thousands of times below its own ([`Combustion::mixing`]). With
//!   everything mixing at `κ`, the candle's vapour spread out of its flame's base into the
//!   cold air drawn in under it faster than the flame's heat did, rose unburnt beside the
//!   flame and condensed, and the soot of its rich core spread outwards with it: it released
//!   76 to 97 % of its wick's heat, and its smoke stood as a cool sheath round the flame. Now
//!   it releases 87 to 108 % (means over 0.3 s), and its smoke is mostly soot glowing in the
//!   flame, where it burns (the ignored report `the_burning_candles_smoke_and_efficiency`).
//! - **Extinction.** Gas burns only where it could hold a flame: where burning it in
//!   stoichiometric proportion with its own oxidizer (the gas besides its fuel and smoke)
//!   would take it past the [critical flame temperature](Combustion::critical_flame_temperature),
//!   as in the extinction model of NIST's FDS. Air that a flame has used its oxygen up in, or
//!   that has been diluted with products, no longer burns however hot it is: a candle under a
//!   sealed jar goes out with oxygen still in the jar.
//! - **Soot.** Where hot gas is short of air (more fuel than its oxygen can burn), a share
//!   [`soot_yield`](Combustion::soot_yield) of the fuel left over turns to soot per burn time;
//!   soot burns as fuel does where the gas is hot and has oxygen (the glowing soot of a
//!   candle's yellow flame burns away at its tip).
//! - **Condensation.** Unburnt vapour that has cooled below the
//!   [condensation temperature](Combustion::condensation_temperature) condenses at the
//!   [condensation rate](Combustion::condensation_rate) into droplets: the white smoke of a
//!   candle just blown out.
//!
//! Soot and droplets are one scalar, smoke, which holds the chemical energy of the fuel it
//! came from: burnt, it releases the same heat of combustion per kilogram. So the heat a
//! volume releases is `ΔH_c` times the fuel and smoke that burnt, and a particle's mass stays
//! fixed: fuel mixed into a particle displaces its share of what was there.

use super::equations::kelvin;
use bevy::reflect::Reflect;

/// The specific heat `c_p` of the burning gas, J/(kg K): air's mean over 300–2,300 K (1,005
/// at 300 K, about 1,290 at 2,300 K), the same as radiation's
/// ([`AIR_HEAT_CAPACITY_KELVIN`](super::equations::AIR_HEAT_CAPACITY_KELVIN)).
pub const GAS_SPECIFIC_HEAT: f32 = 1_150.0;

/// Oxygen's share of air by mass (23.2 %).
pub const AIR_OXYGEN: f32 = 0.232;

/// What a particle is made of besides its heat, as mass fractions of it: the rest is
/// nitrogen and combustion products, which do nothing.
#[derive(Clone, Copy, Debug, PartialEq, Reflect)]
pub struct Composition {
    /// Fuel vapour, `Y_F`.
    pub fuel: f32,
    /// Oxygen, `Y_O`: [`AIR_OXYGEN`] in fresh air.
    pub oxygen: f32,
    /// Smoke, `Y_S`: soot and condensed fuel.
    pub smoke: f32,
}

impl Composition {
    /// Fresh air: no fuel, no smoke, [`AIR_OXYGEN`].
    pub const AIR: Composition = Composition {
        fuel: 0.0,
        oxygen: AIR_OXYGEN,
        smoke: 0.0,
    };

    /// The fractions as a vector `(fuel, oxygen, smoke)`, for the arithmetic of diffusion.
    pub fn to_vec3(self) -> glam::Vec3 {
        glam::Vec3::new(self.fuel, self.oxygen, self.smoke)
    }

    /// The fractions of a vector `(fuel, oxygen, smoke)`.
    pub fn from_vec3(v: glam::Vec3) -> Self {
        Self {
            fuel: v.x,
            oxygen: v.y,
            smoke: v.z,
        }
    }

    /// Whether every fraction is finite.
    pub fn is_finite(self) -> bool {
        self.to_vec3().is_finite()
    }

    /// This gas with `added` (a mass fraction of it) of fuel vapour mixed in: the vapour
    /// displaces its share of the gas, as fuel released into a particle of fixed mass must, so
    /// the fuel fraction rises by `added` (to at most 1) and the rest falls in proportion.
    pub fn with_fuel_added(self, added: f32) -> Self {
        // The share of the gas the vapour replaces: what it must be for the fuel to rise by
        // `added`, when the gas it replaces held fuel too.
        let a = (added / (1.0 - self.fuel).max(f32::EPSILON)).clamp(0.0, 1.0);
        let kept = 1.0 - a;
        Self {
            fuel: self.fuel * kept + a,
            oxygen: self.oxygen * kept,
            smoke: self.smoke * kept,
        }
    }
}

impl Default for Composition {
    fn default() -> Self {
        Self::AIR
    }
}

/// The fuel a volume burns, and how (see the [module docs](self)): one fuel per volume, as in
/// simple-chemistry fire models. The default is paraffin wax, a candle's.
#[derive(Clone, Copy, Debug, PartialEq, Reflect)]
pub struct Combustion {
    /// Heat released per kilogram of fuel burnt, `ΔH_c`, J/kg. Paraffin's is about 43 MJ/kg
    /// (its net heat of combustion; Hamins, Bundy and Dillon 2005, "Characterization of candle
    /// flames", J. Fire Prot. Eng. 15, take the same for candle wax).
    pub heat_of_combustion: f32,
    /// Kilograms of oxygen a kilogram of fuel burns with, `s`. Paraffin, `C₂₅H₅₂` (352 g/mol),
    /// takes `25 + 52/4 = 38` mol of `O₂` (1,216 g) per mole: 3.45.
    pub stoichiometric_oxygen: f32,
    /// The fuel vapour's Lewis number `Le = κ/D`, 1 or more: how many times more slowly it
    /// diffuses through the gas than heat does, so that it mixes at `κ/Le` (see
    /// [`mixing`](Self::mixing)). Paraffin's, 6, is an estimate from Fuller's correlation
    /// (Fuller, Schettler and Giddings 1966, as given in Poling, Prausnitz and O'Connell, *The
    /// Properties of Gases and Liquids*, with its atomic diffusion volumes): pentacosane
    /// (`C₂₅H₅₂`) diffuses through air at about 3.6 × 10⁻⁶ m²/s at 300 K, against air's
    /// thermal diffusivity of 2.2 × 10⁻⁵ m²/s, both growing about alike with temperature. At 1,
    /// as heat, the candle burnt 76 to 97 % of its wick's heat from 0.6 to 3.9 s; at 6, 93 to
    /// 108 % (each a mean over 0.3 s; at 4, 86 to 106 %).
    pub fuel_lewis_number: f32,
    /// Temperature above which fuel burns, °C: the one-step model's stand-in for chemistry
    /// fast enough to outrun the flow. Above the wick vapour's (paraffin boils at about
    /// 400 °C) so that vapour lights only from a flame, a match or a spark.
    pub ignition_temperature: f32,
    /// Rate `k`, 1/s, at which hot gas burns its limiting reactant: a burn time of `1/k`. Fast
    /// against the particles' mixing (`κ/s²`, about 60/s on the candle preset), so that fuel
    /// burns where it meets oxygen, as in a diffusion flame, not after it has been diluted: at
    /// 100/s the candle's flame cooled until it went out, at 1,000/s it burns steadily.
    pub burn_rate: f32,
    /// Share of the fuel that hot gas short of air cannot burn that turns to soot per burn
    /// time, 0 to 1.
    pub soot_yield: f32,
    /// Temperature below which unburnt vapour condenses into smoke, °C.
    pub condensation_temperature: f32,
    /// Rate, 1/s, at which cooled vapour condenses. Paraffin's, 200/s (a 5 ms time), is a
    /// model constant, not a measurement: supersaturated vapour mixing into cold air fogs at
    /// once, and the rate needs only to be fast against the rise of the vapour through a
    /// candle's box. At 20/s the vapour of a blown-out wick in the candle room rose out of the
    /// box's 77 mm above the wick before most of it had condensed: once the window had shut,
    /// the most smoke any particle held was 0.50 %, and the blown-out candle drew no smoke; at
    /// 200/s it is 1.35 % (the ignored report
    /// `the_blown_out_candle_rooms_smoke_rises_in_still_air`).
    pub condensation_rate: f32,
    /// The critical flame temperature, °C: gas burns only where burning it in stoichiometric
    /// proportion with its own oxidizer would heat it past this (see the
    /// [module docs](self)). Paraffin's is FDS's default, 1,327 °C (McGrattan et al., *Fire
    /// Dynamics Simulator Technical Reference Guide*, NIST SP 1018, its extinction model), taken
    /// as it is. The model's flames are hotter than real ones (no dissociation, one mean
    /// `c_p`: [`adiabatic_flame_temperature`](Self::adiabatic_flame_temperature) is 2,381 °C
    /// where paraffin's is about 2,000 °C), so from 25 °C an oxidizer needs 12.4 % oxygen by
    /// mass (about 11 % by volume) to pass it, where a real candle under a jar is usually said
    /// to go out at about 15 % by volume; preheated air burns leaner, as in a real flame.
    /// Higher values starved the open flame too: at 1,740 °C (16.6 % oxygen by mass from
    /// 25 °C) the candle in open air burnt 68.5 W of its wick's 81.7 W and paper held over it
    /// no longer caught; at 1,580 °C a blown-out candle held only 2.7 times the smoke of a
    /// burning one (3.8 at 1,327 °C).
    pub critical_flame_temperature: f32,
    /// The hottest its flame burns in open air, °C: not used by the simulation, but the top of
    /// the palette of a volume that burns it with no hotter heat source (the hot core then
    /// glows the palette's core colour, as a heat source's box does). A candle flame's
    /// luminous zone measures about 1,400 °C (thermocouple surveys such as Hamins, Bundy and
    /// Dillon 2005; from memory, no copy here); the candle's wick burns to 1,351 °C at the
    /// preset's resolution.
    pub flame_temperature: f32,
}

impl Combustion {
    /// Paraffin wax burning in air: a candle.
    pub const PARAFFIN: Combustion = Combustion {
        heat_of_combustion: 43.0e6,
        stoichiometric_oxygen: 3.45,
        fuel_lewis_number: 6.0,
        ignition_temperature: 600.0,
        burn_rate: 1000.0,
        soot_yield: 0.05,
        condensation_temperature: 250.0,
        condensation_rate: 200.0,
        critical_flame_temperature: 1_327.0,
        flame_temperature: 1_400.0,
    };

    /// What each of a particle's fractions `(fuel, oxygen, smoke)` diffuses at, as a share of
    /// the thermal diffusivity `κ`: `1/Le` for the fuel, 1 for oxygen (its Lewis number in air
    /// is about 1), 0 for smoke (see the [module docs](self)).
    pub fn mixing(&self) -> glam::Vec3 {
        glam::Vec3::new(1.0 / self.fuel_lewis_number, 1.0, 0.0)
    }

    /// The temperature rise of gas that burns a mass fraction `burnt` of itself, K.
    pub fn temperature_rise(&self, burnt: f32) -> f32 {
        burnt * (self.heat_of_combustion / GAS_SPECIFIC_HEAT)
    }

    /// The fuel mass fraction that burns all of air's oxygen: `Y_O / (s + Y_O)` of a mixture
    /// of fuel and air, about 6.3 % for paraffin.
    pub fn stoichiometric_fuel(&self) -> f32 {
        AIR_OXYGEN / (self.stoichiometric_oxygen + AIR_OXYGEN)
    }

    /// The temperature of a stoichiometric mixture at `ambient` °C burnt to completion with no
    /// heat lost, °C: about 2,400 °C for paraffin with this model's `c_p`.
    pub fn adiabatic_flame_temperature(&self, ambient: f32) -> f32 {
        self.stoichiometric_temperature(AIR_OXYGEN, ambient)
    }

    /// The temperature, °C, of fuel and an oxidizer holding a mass fraction `oxygen` of oxygen,
    /// mixed in stoichiometric proportion at `temperature` °C and burnt to completion with no
    /// heat lost.
    pub fn stoichiometric_temperature(&self, oxygen: f32, temperature: f32) -> f32 {
        let fuel = oxygen / (self.stoichiometric_oxygen + oxygen).max(f32::MIN_POSITIVE);
        temperature + self.temperature_rise(fuel)
    }

    /// Whether gas of `composition` at `temperature` °C can burn: hotter than the ignition
    /// temperature, and its oxidizer rich enough in oxygen for a flame to pass the
    /// [critical flame temperature](Self::critical_flame_temperature).
    pub fn can_burn(&self, composition: Composition, temperature: f32) -> bool {
        let oxidizer = (1.0 - composition.fuel - composition.smoke).max(f32::MIN_POSITIVE);
        let oxygen = (composition.oxygen / oxidizer).min(1.0);
        // Compared on absolute temperatures, as the GPU does, so the two agree at the
        // thresholds.
        kelvin(temperature) > kelvin(self.ignition_temperature)
            && kelvin(self.stoichiometric_temperature(oxygen, temperature))
                >= kelvin(self.critical_flame_temperature)
    }
}

impl Default for Combustion {
    fn default() -> Self {
        Self::PARAFFIN
    }
}

/// The time, s, over which each particle's heat release is averaged ([`mean_heat_release`]):
/// a 60 fps frame's. A step burns its particles' fuel in a burst (a share `1 − e^(−k dt)`
/// of what mixed in since the last, at [`Combustion::burn_rate`]), so one step's release, the
/// last of a frame's, told the stats and the wicks little about the frame. The mean over this
/// time takes in every step of a frame at 60 fps, and is the same mean at any frame rate.
pub const HEAT_RELEASE_TIME: f32 = 1.0 / 60.0;

/// A particle's heat release, W/kg, averaged over the last [`HEAT_RELEASE_TIME`]: `mean`,
/// the average up to the step before, moved towards `step`, the release of the step `dt` just
/// taken, by `1 − e^(−dt/τ)`. An exponential mean: steps of any length that cover the same
/// time weigh a steady release the same. Its time integral is the heat that burnt, as the
/// steps' is, only later, by `τ` on average.
pub fn mean_heat_release(mean: f32, step: f32, dt: f32) -> f32 {
    mean + (step - mean) * (1.0 - (-dt / HEAT_RELEASE_TIME).exp())
}

/// A particle after [`burn`]: its composition and temperature, and the heat it released,
/// W per kg of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Burnt {
    /// What it is made of now.
    pub composition: Composition,
    /// Its temperature, °C.
    pub temperature: f32,
    /// Heat released over the step, per second and per kilogram of the particle, W/kg.
    pub heat_release: f32,
}

/// One step `dt` of the reaction of the [module docs](self) in gas of `composition` at
/// `temperature` °C: where it [can burn](Combustion::can_burn), burning (fuel, then smoke,
/// with the oxygen there is) and soot from the fuel left short of air; condensation below the
/// condensation temperature. Each share is taken as `1 − e^(−rate dt)`, exact for a constant
/// rate, so no step burns more than there is.
pub fn burn(fuel: &Combustion, composition: Composition, temperature: f32, dt: f32) -> Burnt {
    let Composition {
        fuel: mut y_f,
        oxygen: mut y_o,
        smoke: mut y_s,
    } = composition;
    let s = fuel.stoichiometric_oxygen;
    let mut burnt = 0.0;
    if fuel.can_burn(composition, temperature) {
        let share = 1.0 - (-fuel.burn_rate * dt).exp();
        let burnt_fuel = share * y_f.min(y_o / s);
        y_f -= burnt_fuel;
        y_o = (y_o - s * burnt_fuel).max(0.0);
        let burnt_smoke = share * y_s.min(y_o / s);
        y_s -= burnt_smoke;
        y_o = (y_o - s * burnt_smoke).max(0.0);
        burnt = burnt_fuel + burnt_smoke;
        let soot = fuel.soot_yield * share * (y_f - y_o / s).max(0.0);
        y_f -= soot;
        y_s += soot;
    } else if kelvin(temperature) < kelvin(fuel.condensation_temperature) {
        let condensed = (1.0 - (-fuel.condensation_rate * dt).exp()) * y_f;
        y_f -= condensed;
        y_s += condensed;
    }
    Burnt {
        composition: Composition {
            fuel: y_f,
            oxygen: y_o,
            smoke: y_s,
        },
        temperature: temperature + fuel.temperature_rise(burnt),
        heat_release: if dt > 0.0 {
            burnt * fuel.heat_of_combustion / dt
        } else {
            0.0
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FUEL: Combustion = Combustion::PARAFFIN;

    #[test]
    fn a_lean_mixture_burns_its_fuel_at_the_burn_rate_and_heats_by_its_heat_of_combustion() {
        // 2 % fuel in air at 1,000 °C: fuel is the limiting reactant (0.02 < 0.232/3.45).
        let gas = Composition::AIR.with_fuel_added(0.02);
        let dt = 1e-3;
        let out = burn(&FUEL, gas, 1_000.0, dt);
        let share = 1.0 - (-FUEL.burn_rate * dt).exp();
        let burnt = share * 0.02;
        assert!(
            (out.composition.fuel - (0.02 - burnt)).abs() < 1e-7,
            "{out:?}"
        );
        let oxygen = 0.232 * 0.98 - 3.45 * burnt;
        assert!((out.composition.oxygen - oxygen).abs() < 1e-7, "{out:?}");
        // ΔT = ΔY ΔH / c_p = 0.0126 × 43e6 / 1150 ≈ 473 K.
        let rise = burnt * 43.0e6 / 1_150.0;
        assert!((out.temperature - 1_000.0 - rise).abs() < 1e-2, "{out:?}");
        assert!((out.heat_release - burnt * 43.0e6 / dt).abs() < 1e-3 * out.heat_release);
        // Lean gas forms no soot.
        assert_eq!(out.composition.smoke, 0.0);
    }

    #[test]
    fn a_rich_mixture_burns_its_oxygen_and_turns_some_leftover_fuel_to_soot() {
        let gas = Composition::AIR.with_fuel_added(0.3);
        // A long step: the whole share burns, and all the oxygen goes.
        let out = burn(&FUEL, gas, 1_500.0, 1.0);
        let oxygen = 0.232 * 0.7;
        let burnt = oxygen / 3.45;
        assert!(out.composition.oxygen.abs() < 1e-6, "{out:?}");
        // The fuel left over short of air turns to soot at the yield.
        let left = 0.3 - burnt;
        let soot = 0.05 * left;
        assert!((out.composition.smoke - soot).abs() < 1e-5, "{out:?}");
        assert!(
            (out.composition.fuel - (left - soot)).abs() < 1e-5,
            "{out:?}"
        );
        assert!((out.temperature - 1_500.0 - FUEL.temperature_rise(burnt)).abs() < 0.1);
    }

    #[test]
    fn cold_fuel_does_not_burn_and_cooled_vapour_condenses_into_smoke() {
        let gas = Composition::AIR.with_fuel_added(0.05);
        // Between condensation and ignition: nothing happens.
        assert_eq!(
            burn(&FUEL, gas, 400.0, 0.01),
            Burnt {
                composition: gas,
                temperature: 400.0,
                heat_release: 0.0
            }
        );
        // Below condensation, vapour turns to smoke at the condensation rate, with no heat.
        let out = burn(&FUEL, gas, 25.0, 0.01);
        // Paraffin's 200/s over 10 ms: 1 − e^−2 of the vapour.
        let condensed = (1.0 - (-200.0f32 * 0.01).exp()) * 0.05;
        assert!((out.composition.smoke - condensed).abs() < 1e-7, "{out:?}");
        assert!((out.composition.fuel + out.composition.smoke - 0.05).abs() < 1e-7);
        assert_eq!((out.temperature, out.heat_release), (25.0, 0.0));
    }

    #[test]
    fn hot_smoke_burns_where_there_is_oxygen_and_fuel_and_oxygen_never_go_negative() {
        let smoky = Composition {
            fuel: 0.0,
            oxygen: AIR_OXYGEN,
            smoke: 0.01,
        };
        let out = burn(&FUEL, smoky, 1_200.0, 10.0);
        assert!(out.composition.smoke < 1e-6, "{out:?}");
        assert!((out.temperature - 1_200.0 - FUEL.temperature_rise(0.01)).abs() < 0.1);
        // Any step, any mixture: nothing below zero, and fuel plus smoke only ever fall.
        for (fuel, oxygen, smoke, t, dt) in [
            (1.0, 0.0, 0.0, 2_000.0, 1.0),
            (0.5, 0.2, 0.5, 900.0, 100.0),
            (0.0, 0.0, 1.0, 3_000.0, 1e-6),
        ] {
            let gas = Composition {
                fuel,
                oxygen,
                smoke,
            };
            let out = burn(&FUEL, gas, t, dt);
            let c = out.composition;
            assert!(
                c.fuel >= 0.0 && c.oxygen >= 0.0 && c.smoke >= 0.0,
                "{out:?}"
            );
            assert!(c.fuel + c.smoke <= fuel + smoke + 1e-7, "{out:?}");
        }
    }

    #[test]
    fn gas_burns_only_where_its_oxidizer_could_hold_a_flame_past_the_critical_temperature() {
        // From 25 °C an oxidizer of 12.4 % oxygen just reaches the critical temperature:
        // 0.124 / (3.45 + 0.124) × 43e6 / 1150 = 1,297 K above 25 °C.
        let limit = FUEL.stoichiometric_temperature(0.124, 25.0);
        assert!((limit - 1_322.0).abs() < 2.0, "{limit}");
        assert!((FUEL.critical_flame_temperature - limit).abs() < 10.0);
        // Fuel at 650 °C in fresh air burns; in spent air (5 % oxygen) it does not, however
        // long the step: 650 + 0.05 / 3.5 × 37,391 = 1,184 °C, short of 1,327.
        let fresh = Composition::AIR.with_fuel_added(0.02);
        let spent = Composition {
            oxygen: 0.05,
            ..fresh
        };
        assert!(FUEL.can_burn(fresh, 650.0) && !FUEL.can_burn(spent, 650.0));
        let out = burn(&FUEL, spent, 650.0, 1.0);
        assert_eq!((out.composition, out.heat_release), (spent, 0.0));
        // Preheated, the same spent air burns: at 800 °C it reaches 1,334 °C.
        assert!(FUEL.can_burn(spent, 800.0));
        assert!(burn(&FUEL, spent, 800.0, 1e-3).heat_release > 0.0);
        // The oxidizer is the gas besides its fuel and smoke: vapour-rich gas whose little
        // oxygen is air's share of what is not fuel still burns.
        let rich = Composition::AIR.with_fuel_added(0.9);
        assert!((rich.oxygen - 0.1 * AIR_OXYGEN).abs() < 1e-6);
        assert!(FUEL.can_burn(rich, 650.0));
        // Pure vapour has no oxidizer: nothing burns, and nothing divides by zero.
        let vapour = Composition {
            fuel: 1.0,
            oxygen: 0.0,
            smoke: 0.0,
        };
        assert!(!FUEL.can_burn(vapour, 650.0));
        let out = burn(&FUEL, vapour, 2_000.0, 1.0);
        assert!(
            out.composition.is_finite() && out.heat_release == 0.0,
            "{out:?}"
        );
    }

    #[test]
    fn the_heat_release_is_the_mean_over_a_frames_time_whatever_the_steps() {
        let tau = HEAT_RELEASE_TIME;
        // A steady release: after one τ, 1 − 1/e of it, in one step or in 32.
        let one = mean_heat_release(0.0, 1.0, tau);
        let many = (0..32).fold(0.0, |q, _| mean_heat_release(q, 1.0, tau / 32.0));
        assert!((one - (1.0 - (-1.0f32).exp())).abs() < 1e-6, "{one}");
        assert!((many - one).abs() < 1e-5, "{many} against {one}");
        // A release that comes every other step, as a particle's burning does when fuel mixes
        // in between its bursts: the mean sits near half of it, where the last step alone
        // reads all or nothing.
        let dt = tau / 32.0;
        let mut q = 0.0;
        let mut last = [0.0; 2];
        for k in 0..320 {
            let step = if k % 2 == 0 { 2.0 } else { 0.0 };
            q = mean_heat_release(q, step, dt);
            last[k % 2] = q;
        }
        println!(
            "every other step: mean {:.3} / {:.3} of the release's mean",
            last[0], last[1]
        );
        assert!(last.iter().all(|q| (q - 1.0).abs() < 0.05), "{last:?}");
        // Its integral is the heat that burnt: a burst of 1 J/kg over one step, then nothing,
        // integrates to 1 J/kg.
        let mut q = mean_heat_release(0.0, 1.0 / dt, dt);
        let mut integral = q * dt;
        for _ in 0..2_000 {
            q = mean_heat_release(q, 0.0, dt);
            integral += q * dt;
        }
        assert!((integral - 1.0).abs() < 0.02, "{integral}");
    }

    #[test]
    fn a_stoichiometric_paraffin_flame_is_about_2400_celsius() {
        let t = FUEL.adiabatic_flame_temperature(25.0);
        println!("adiabatic flame temperature {t:.0} °C");
        // 0.0630 × 43e6 / 1150 = 2,356 K above 25 °C.
        assert!((t - 2_381.0).abs() < 5.0, "{t}");
    }
}
