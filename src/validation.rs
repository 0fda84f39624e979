//! [`ConfigError`]: a rejected value in any piece of game-facing configuration, naming its
//! type, field and why, and the rules (`check`) every `validate` in the crate is written
//! with.

use crate::sim::equations::ABSOLUTE_ZERO_CELSIUS;
use bevy::prelude::*;
use std::fmt;

/// The hottest temperature any setting, source or particle may have, °C: far past any flame,
/// and low enough that no sum of temperatures can overflow.
pub const MAX_TEMPERATURE_CELSIUS: f32 = 1.0e5;

/// The largest acceleration (gravity, wind, a gust), m/s², a setting may ask for: far past any
/// draught, and low enough that no sum of them overflows.
pub const MAX_ACCELERATION: f32 = 1.0e6;

/// Why a [`FireSettings`](crate::FireSettings) field was rejected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConfigProblem {
    /// The value is NaN or infinite.
    NotFinite,
    /// The value must be greater than zero.
    NotPositive,
    /// The value must not be negative.
    Negative,
    /// A temperature at or below absolute zero (−273.15 °C); eq. (13) divides by it.
    AtOrBelowAbsoluteZero,
    /// The value would need more of a bounded resource than the plugin allows.
    ExceedsLimit {
        /// What it needs too much of.
        what: &'static str,
        /// How much it would need.
        needed: f32,
        /// The most allowed.
        limit: f32,
    },
    /// A transform that shears: its axes are not at right angles (the value is the largest
    /// cosine between two of them), so it is not a rotation and a scale, which is all a
    /// volume's frame can be.
    Sheared,
    /// The value must lie in the closed range.
    OutOfRange {
        /// Smallest allowed value.
        min: f32,
        /// Largest allowed value.
        max: f32,
    },
}

/// A rejected value in [`FireSettings`](crate::FireSettings) or another piece of game-facing configuration
/// ([`FireVolume`](crate::FireVolume), [`HeatSource`](crate::HeatSource),
/// [`WindGust`](crate::WindGust)): which type and field, its value, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigError {
    /// The type the value belongs to, e.g. `"FireSettings"`.
    pub owner: &'static str,
    /// The field's name, with `.x`/`.y`/`.z` for a vector component.
    pub field: &'static str,
    /// The rejected value (an `f64`, so that every count a `u32` holds is shown exactly).
    pub value: f64,
    /// What is wrong with it.
    pub problem: ConfigProblem,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (owner, field) = (self.owner, self.field);
        // As the `f32` it came from where it was one, so 0.1 reads 0.1, not 0.10000000149.
        let value: &dyn fmt::Display =
            if self.value as f32 as f64 == self.value || !self.value.is_finite() {
                &(self.value as f32)
            } else {
                &self.value
            };
        match self.problem {
            ConfigProblem::NotFinite => write!(f, "{owner}.{field} must be finite (got {value})"),
            ConfigProblem::NotPositive => {
                write!(f, "{owner}.{field} must be greater than zero (got {value})")
            }
            ConfigProblem::Negative => {
                write!(f, "{owner}.{field} must not be negative (got {value})")
            }
            ConfigProblem::AtOrBelowAbsoluteZero => write!(
                f,
                "{owner}.{field} must be above absolute zero, {ABSOLUTE_ZERO_CELSIUS} °C \
                 (got {value} °C); the buoyancy term divides by it"
            ),
            ConfigProblem::ExceedsLimit {
                what,
                needed,
                limit,
            } => write!(
                f,
                "{owner}.{field} = {value} needs {needed} {what}, more than the limit of {limit}"
            ),
            ConfigProblem::Sheared => write!(
                f,
                "{owner}.{field} shears (its axes meet at a cosine of {value}, not 0); a fire's \
                 frame can be rotated and scaled but not sheared"
            ),
            ConfigProblem::OutOfRange { min, max } => {
                write!(
                    f,
                    "{owner}.{field} must lie in [{min}, {max}] (got {value})"
                )
            }
        }
    }
}

impl std::error::Error for ConfigError {}

/// Checks one value against a rule, naming the owner and field on failure.
pub(crate) fn check(
    owner: &'static str,
    field: &'static str,
    value: f32,
    rule: Rule,
) -> Result<(), ConfigError> {
    let problem = if !value.is_finite() {
        Some(ConfigProblem::NotFinite)
    } else {
        match rule {
            Rule::Finite => None,
            Rule::Positive => (value <= 0.0).then_some(ConfigProblem::NotPositive),
            Rule::NonNegative => (value < 0.0).then_some(ConfigProblem::Negative),
            Rule::AboveAbsoluteZero => {
                if value <= ABSOLUTE_ZERO_CELSIUS {
                    Some(ConfigProblem::AtOrBelowAbsoluteZero)
                } else {
                    (value > MAX_TEMPERATURE_CELSIUS).then_some(ConfigProblem::OutOfRange {
                        min: ABSOLUTE_ZERO_CELSIUS,
                        max: MAX_TEMPERATURE_CELSIUS,
                    })
                }
            }
            Rule::Acceleration => {
                (value.abs() > MAX_ACCELERATION).then_some(ConfigProblem::OutOfRange {
                    min: -MAX_ACCELERATION,
                    max: MAX_ACCELERATION,
                })
            }
            Rule::Range(min, max) => {
                (!(min..=max).contains(&value)).then_some(ConfigProblem::OutOfRange { min, max })
            }
        }
    };
    match problem {
        Some(problem) => Err(ConfigError {
            owner,
            field,
            value: value.into(),
            problem,
        }),
        None => Ok(()),
    }
}

/// What [`check`] requires of a value (every rule also requires it to be finite).
#[derive(Clone, Copy)]
pub(crate) enum Rule {
    Finite,
    Positive,
    NonNegative,
    /// Above absolute zero and at most [`MAX_TEMPERATURE_CELSIUS`].
    AboveAbsoluteZero,
    /// At most [`MAX_ACCELERATION`] in magnitude.
    Acceleration,
    Range(f32, f32),
}

/// Checks every component of a vector against `rule`.
pub(crate) fn check_vec(
    owner: &'static str,
    fields: [&'static str; 3],
    value: Vec3,
    rule: Rule,
) -> Result<(), ConfigError> {
    for (field, v) in fields.into_iter().zip(value.to_array()) {
        check(owner, field, v, rule)?;
    }
    Ok(())
}
