//! [`Wind`], the external acceleration game code drives, and [`WindGust`], the message that
//! adds a passing gust to it.

use crate::settings::{ConfigError, Rule, check, check_vec};
use bevy::prelude::*;

/// The air's external acceleration (the paper's `a_ext`, eq. 14), in world space, shared by
/// every volume on top of [`FireSettings::external_acceleration`](crate::FireSettings::external_acceleration).
///
/// Set [`base`](Wind::base) for a steady draught; send [`WindGust`] messages for passing
/// gusts. The plugin folds the active gusts in every frame, in [`FireSystems::Configure`](crate::FireSystems::Configure).
/// With [`FireSettings::air_drag`](crate::FireSettings::air_drag) `d`, a steady acceleration `a`
/// moves the air at `a / d`.
#[derive(Resource, Reflect, Clone, Debug, Default, PartialEq)]
#[reflect(Resource, Debug, Default)]
pub struct Wind {
    /// Steady acceleration, m/s². Checked every frame: a value that is not finite or is past
    /// [`MAX_ACCELERATION`](crate::settings::MAX_ACCELERATION) is reported once and the last
    /// good one stays in effect.
    pub base: Vec3,
    /// The `base` in effect: the last one that passed the check.
    #[reflect(ignore)]
    applied_base: Vec3,
    gusts: Vec3,
    #[reflect(ignore)]
    active: Vec<ActiveGust>,
}

#[derive(Clone, Debug, PartialEq)]
struct ActiveGust {
    gust: WindGust,
    elapsed: f32,
}

impl Wind {
    /// A steady wind.
    pub fn steady(base: Vec3) -> Self {
        Self {
            base,
            applied_base: base,
            ..default()
        }
    }

    /// Checks [`base`](Self::base): finite, and within
    /// [`MAX_ACCELERATION`](crate::settings::MAX_ACCELERATION) on every axis.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_vec(
            "Wind",
            ["base.x", "base.y", "base.z"],
            self.base,
            Rule::Acceleration,
        )
    }

    /// The acceleration from gusts alone, as of this frame.
    pub fn gusts(&self) -> Vec3 {
        self.gusts
    }

    /// The total acceleration the air feels this frame: the base in effect plus gusts.
    pub fn acceleration(&self) -> Vec3 {
        self.applied_base + self.gusts
    }

    /// Number of gusts still blowing.
    pub fn active_gusts(&self) -> usize {
        self.active.len()
    }

    /// Advances the active gusts by `dt`, starts `new` ones (at elapsed 0, so their envelope
    /// this frame is its start), drops those that are over and sums the rest.
    pub fn advance(&mut self, dt: f32, new: impl IntoIterator<Item = WindGust>) {
        for g in &mut self.active {
            g.elapsed += dt;
        }
        self.active.retain(|g| g.elapsed < g.gust.duration());
        self.active.extend(
            new.into_iter()
                .map(|gust| ActiveGust { gust, elapsed: 0.0 }),
        );
        self.gusts = self
            .active
            .iter()
            .map(|g| g.gust.acceleration_at(g.elapsed))
            .sum();
    }
}

/// A passing gust of wind, sent by game code when something moves air: a window opens, a door
/// slams, a fireball goes past.
///
/// Its strength ramps linearly from zero over `rise` seconds, holds for `hold`, and falls back
/// to zero over `fall`. Gusts add up with each other and with [`Wind::base`].
#[derive(Message, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Debug, PartialEq)]
pub struct WindGust {
    /// Direction the air is pushed, world space (normalised when used; zero means no push).
    pub direction: Vec3,
    /// Peak acceleration, units/s².
    pub strength: f32,
    /// Seconds from zero to peak.
    pub rise: f32,
    /// Seconds at peak.
    pub hold: f32,
    /// Seconds from peak back to zero.
    pub fall: f32,
}

impl WindGust {
    /// A gust with a 0.25 s rise, 1 s hold and 0.5 s fall.
    pub fn new(direction: Vec3, strength: f32) -> Self {
        Self {
            direction,
            strength,
            rise: 0.25,
            hold: 1.0,
            fall: 0.5,
        }
    }

    /// Sets the rise, hold and fall times, in seconds.
    pub fn with_envelope(mut self, rise: f32, hold: f32, fall: f32) -> Self {
        self.rise = rise;
        self.hold = hold;
        self.fall = fall;
        self
    }

    /// Total time it blows.
    pub fn duration(&self) -> f32 {
        self.rise + self.hold + self.fall
    }

    /// Fraction of peak strength `t` seconds after it starts.
    pub fn envelope(&self, t: f32) -> f32 {
        if t < 0.0 || t >= self.duration() {
            0.0
        } else if t < self.rise {
            t / self.rise
        } else if t <= self.rise + self.hold {
            1.0
        } else {
            1.0 - (t - self.rise - self.hold) / self.fall
        }
    }

    /// Acceleration `t` seconds after it starts.
    pub fn acceleration_at(&self, t: f32) -> Vec3 {
        self.direction.normalize_or_zero() * self.strength * self.envelope(t)
    }

    /// Checks that every value is finite and no time is negative.
    pub fn validate(&self) -> Result<(), ConfigError> {
        const OWNER: &str = "WindGust";
        check_vec(
            OWNER,
            ["direction.x", "direction.y", "direction.z"],
            self.direction,
            Rule::Finite,
        )?;
        check(OWNER, "strength", self.strength, Rule::Acceleration)?;
        check(OWNER, "rise", self.rise, Rule::NonNegative)?;
        check(OWNER, "hold", self.hold, Rule::NonNegative)?;
        check(OWNER, "fall", self.fall, Rule::NonNegative)
    }
}

/// Reads this frame's [`WindGust`] messages and folds every active gust into [`Wind`], and
/// puts a changed [`Wind::base`] into effect once it passes [`Wind::validate`]. An invalid gust
/// is logged and ignored; an invalid base is logged once and the last good one kept.
pub fn update_wind(
    time: Res<Time>,
    mut gusts: MessageReader<WindGust>,
    mut wind: ResMut<Wind>,
    mut reported: Local<Option<[u32; 3]>>,
) {
    // Compared bit for bit, so that a NaN base counts as unchanged once reported.
    let base = wind.base.to_array().map(f32::to_bits);
    if base != wind.applied_base.to_array().map(f32::to_bits) && *reported != Some(base) {
        match wind.validate() {
            Ok(()) => wind.applied_base = wind.base,
            Err(error) => {
                error!("{error}; the wind keeps its last good base");
                *reported = Some(base);
            }
        }
    }
    let new: Vec<WindGust> = gusts
        .read()
        .filter(|gust| match gust.validate() {
            Ok(()) => true,
            Err(error) => {
                warn!("{error}; the gust is ignored");
                false
            }
        })
        .copied()
        .collect();
    // Still air stays unchanged, so the render world is not sent it again.
    if !new.is_empty() || !wind.active.is_empty() {
        wind.advance(time.delta_secs(), new);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_rises_holds_and_falls() {
        let gust = WindGust::new(Vec3::X, 10.0).with_envelope(1.0, 2.0, 0.5);
        let at = |t: f32| gust.envelope(t);
        assert_eq!((at(-0.1), at(0.0), at(0.5), at(1.0)), (0.0, 0.0, 0.5, 1.0));
        assert_eq!((at(2.9), at(3.0), at(3.25)), (1.0, 1.0, 0.5));
        assert_eq!((at(3.5), at(10.0)), (0.0, 0.0));
        assert_eq!(gust.acceleration_at(0.5), Vec3::new(5.0, 0.0, 0.0));
        // A zero rise starts at full strength; a zero direction pushes nowhere.
        assert_eq!(
            WindGust::new(Vec3::Z, 3.0)
                .with_envelope(0.0, 1.0, 0.0)
                .envelope(0.0),
            1.0
        );
        assert_eq!(
            WindGust::new(Vec3::ZERO, 3.0).acceleration_at(0.5),
            Vec3::ZERO
        );
    }

    #[test]
    fn wind_sums_base_and_overlapping_gusts_and_forgets_finished_ones() {
        let mut wind = Wind::steady(Vec3::new(0.0, 0.0, 1.0));
        let a = WindGust::new(Vec3::X, 4.0).with_envelope(0.0, 1.0, 0.0);
        let b = WindGust::new(Vec3::NEG_X, 1.0).with_envelope(0.0, 0.25, 0.0);
        wind.advance(0.1, [a, b]);
        assert_eq!(wind.acceleration(), Vec3::new(3.0, 0.0, 1.0));
        wind.advance(0.3, []);
        assert_eq!(wind.acceleration(), Vec3::new(4.0, 0.0, 1.0), "b has ended");
        assert_eq!(wind.active_gusts(), 1);
        wind.advance(1.0, []);
        assert_eq!((wind.acceleration(), wind.active_gusts()), (Vec3::Z, 0));
    }

    #[test]
    fn bad_gusts_name_the_field() {
        let error = WindGust::new(Vec3::X, 1.0)
            .with_envelope(-1.0, 1.0, 1.0)
            .validate()
            .unwrap_err();
        assert_eq!(error.field, "rise");
        assert!(error.to_string().starts_with("WindGust.rise"));
        let error = WindGust::new(Vec3::new(f32::NAN, 0.0, 0.0), 1.0)
            .validate()
            .unwrap_err();
        assert_eq!(error.field, "direction.x");
    }
}
