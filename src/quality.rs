//! [`FireQuality`]: how finely a game's fires are resolved, chosen from the GPU unless the
//! game sets it, and [`ActiveFireQuality`], what it came to on this machine.
//!
//! The resolution knob is the particle spacing ([`FireSettings::with_spacing`]): the same fire
//! at a finer spacing, with everything physical unchanged, in more detail and at more cost.
//! A quality level is a spacing relative to the one a fire was tuned at (its preset's or its
//! description's), so one setting serves every fire in a scene.

use crate::settings::{ConfigError, FireSettings};
use bevy::prelude::*;

/// How finely fires are resolved: a reflected resource a game sets (or leaves at
/// [`Auto`](Self::Auto)) and reads as [`ActiveFireQuality`] when it builds its fires, with
/// [`ActiveFireQuality::apply`].
///
/// Each level is a particle spacing relative to the fire's own: [`Low`](Self::Low) keeps it,
/// [`Medium`](Self::Medium) is [`MEDIUM_SPACING`] of it (about 2.9 times the particles),
/// [`High`](Self::High) [`HIGH_SPACING`] (8 times). Billboards are sized in spacings, so a
/// finer fire also draws finer, and as bright: each of its particles draws its share of the
/// light of one at the spacing the fire was tuned at ([`FireSettings::tuned_spacing`]).
#[derive(Resource, Reflect, Clone, Copy, Debug, Default, PartialEq)]
#[reflect(Resource, Debug, PartialEq, Default)]
pub enum FireQuality {
    /// Chosen from the render device when the plugin starts: a software renderer (such as
    /// Mesa's lavapipe) or no renderer at all gets [`Low`](Self::Low), a discrete GPU
    /// [`High`](Self::High), anything else [`Medium`](Self::Medium).
    #[default]
    Auto,
    /// The fire's own spacing: what it was tuned at.
    Low,
    /// [`MEDIUM_SPACING`] of the fire's spacing.
    Medium,
    /// [`HIGH_SPACING`] of the fire's spacing.
    High,
}

/// [`FireQuality::Medium`]'s spacing, as a fraction of the fire's own.
pub const MEDIUM_SPACING: f32 = 0.7;
/// [`FireQuality::High`]'s spacing, as a fraction of the fire's own.
pub const HIGH_SPACING: f32 = 0.5;

/// The kind of device the fire renders on, as far as quality goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeviceClass {
    /// No renderer, or one that runs on the CPU (lavapipe, SwiftShader, WARP).
    Software,
    /// A GPU of its own.
    Discrete,
    /// Anything else: an integrated or virtual GPU.
    Other,
}

impl FireQuality {
    /// What [`Auto`](Self::Auto) comes to on a device of `class`; other levels are kept.
    pub fn resolve(self, class: DeviceClass) -> FireQuality {
        match (self, class) {
            (FireQuality::Auto, DeviceClass::Software) => FireQuality::Low,
            (FireQuality::Auto, DeviceClass::Discrete) => FireQuality::High,
            (FireQuality::Auto, DeviceClass::Other) => FireQuality::Medium,
            (level, _) => level,
        }
    }

    /// The spacing this level gives a fire tuned at `settings`' (unresolved
    /// [`Auto`](Self::Auto) counts as [`Low`](Self::Low)).
    pub fn spacing(&self, settings: &FireSettings) -> f32 {
        let own = settings.rest_spacing();
        match *self {
            FireQuality::Auto | FireQuality::Low => own,
            FireQuality::Medium => own * MEDIUM_SPACING,
            FireQuality::High => own * HIGH_SPACING,
        }
    }

    /// The fire of `settings` at this level's spacing ([`FireSettings::with_spacing`]: its
    /// particle count, mass, smoothing length and step follow; nothing physical changes).
    /// Settings that [`FireSettings::validate`] refuses at this spacing (a spacing so fine
    /// that its steps would not fit a frame, say) are refused, so what it returns can run.
    /// A fire's own spacing is set where the fire is made
    /// ([`FireResolution`](crate::FireResolution) or [`FireSettings::with_spacing`]); a quality
    /// level only refines it, so one setting serves every fire in a scene.
    pub fn apply(&self, settings: &FireSettings) -> Result<FireSettings, ConfigError> {
        let spacing = self.spacing(settings);
        let refined = if spacing == settings.rest_spacing() {
            settings.clone()
        } else {
            settings.with_spacing(spacing)
        };
        refined.validate()?;
        Ok(refined)
    }
}

/// The quality fires run at on this machine: [`FireQuality`] with [`Auto`](FireQuality::Auto)
/// resolved from the render device when the plugin finished building (a resource).
#[derive(Resource, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Resource, Debug, PartialEq)]
pub struct ActiveFireQuality(pub FireQuality);

impl ActiveFireQuality {
    /// The fire of `settings` at this quality (see [`FireQuality::apply`]).
    pub fn apply(&self, settings: &FireSettings) -> Result<FireSettings, ConfigError> {
        self.0.apply(settings)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_quality_follows_the_device_and_each_level_refines_the_same_fire() {
        assert_eq!(
            FireQuality::Auto.resolve(DeviceClass::Software),
            FireQuality::Low
        );
        assert_eq!(
            FireQuality::Auto.resolve(DeviceClass::Discrete),
            FireQuality::High
        );
        assert_eq!(
            FireQuality::Auto.resolve(DeviceClass::Other),
            FireQuality::Medium
        );
        assert_eq!(
            FireQuality::Low.resolve(DeviceClass::Discrete),
            FireQuality::Low
        );
        let candle = crate::FirePreset::Candle.settings();
        assert_eq!(FireQuality::Low.apply(&candle).unwrap(), candle);
        let high = FireQuality::High.apply(&candle).unwrap();
        assert!((high.rest_spacing() - 0.5 * candle.rest_spacing()).abs() < 1e-6);
        // Eight times the particles, the same physics.
        assert_eq!(high.particle_count, candle.particle_count * 8);
        assert_eq!(high.viscosity, candle.viscosity);
        assert_eq!(high.gravity, candle.gravity);
        assert_eq!(high.heat_source_temperature, candle.heat_source_temperature);
        // And drawn as bright: its look is still tuned at the candle's own spacing.
        assert_eq!(high.tuned_spacing, candle.tuned_spacing);
        let medium = FireQuality::Medium.apply(&candle).unwrap();
        let ratio = candle.rest_spacing() / medium.rest_spacing();
        assert!((ratio - 1.0 / MEDIUM_SPACING).abs() < 1e-4);
        // A fire so fine that High's steps cannot fit a frame comes back refused, not as
        // settings that would be refused only once a volume ran them.
        // The finest candle that validates, found by bisection on its spacing.
        let at = |factor: f32| candle.with_spacing(candle.rest_spacing() * factor);
        let (mut fits, mut fails) = (1.0_f32, 1.0e-3_f32);
        assert!(at(fails).validate().is_err());
        for _ in 0..40 {
            let mid = (fits * fails).sqrt();
            if at(mid).validate().is_ok() {
                fits = mid;
            } else {
                fails = mid;
            }
        }
        let fine = at(fits);
        assert!(
            FireQuality::Low.apply(&fine).is_ok(),
            "the fire runs as it is"
        );
        let refused = FireQuality::High.apply(&fine).unwrap_err();
        assert_eq!(refused.owner, "FireSettings", "{refused}");
        let mut broken = candle.clone();
        broken.flame_threshold = broken.heat_source_temperature + 1.0;
        let error = FireQuality::Low.apply(&broken).unwrap_err();
        assert_eq!(error.field, "flame_threshold", "{error}");
    }
}
