//! [`FireClock`]: how many steps, and how long, each volume's simulation takes each frame.

use crate::settings::{ActiveFireSettings, VolumeSettings};
use bevy::prelude::*;

/// Keeps the simulation in step with game time: every frame advances the fire by exactly that
/// frame's time, so motion is as smooth as the frame rate (no frames with no step, as fixed
/// steps of 0.03 s at 60 fps would give).
///
/// Each frame is split into the fewest equal steps no longer than
/// [`FireSettings::solver_step`](crate::FireSettings::solver_step), the longest step the
/// settings are stable at; steps that fit the frame were chosen over interpolating drawn
/// positions because they need no second copy of the particles and no lag of a step. A frame
/// that would need more than [`FireSettings::max_steps_per_frame`](crate::FireSettings::max_steps_per_frame)
/// steps of `Δt` (each of [`solver_steps_per_step`](crate::FireSettings::solver_steps_per_step) solver steps) takes that
/// many full steps and drops the rest of its time, so one slow frame cannot make the next one
/// slower.
///
/// Every [`FireVolume`](crate::FireVolume) has one: volumes with settings of their own step at
/// their own rate.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct FireClock {
    steps_this_frame: u32,
    step_length: f32,
    total_steps: u64,
    simulated: f64,
}

impl FireClock {
    /// Steps the volume takes this frame.
    pub fn steps_this_frame(&self) -> u32 {
        self.steps_this_frame
    }

    /// The length of each of this frame's steps, s.
    pub fn step_length(&self) -> f32 {
        self.step_length
    }

    /// Steps taken since the volume was spawned.
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }

    /// Simulated seconds since the volume was spawned.
    pub fn simulated_seconds(&self) -> f64 {
        self.simulated
    }

    /// Works out this frame's steps for `dt` seconds of game time: the fewest equal steps no
    /// longer than `max_step`, at most `max_steps` of them.
    pub fn advance(&mut self, dt: f32, max_step: f32, max_steps: u32) {
        // The tolerance keeps a frame of exactly `max_step` from taking two steps.
        let needed = (dt / max_step - 1e-4).ceil().max(0.0);
        (self.steps_this_frame, self.step_length) = if needed > max_steps as f32 {
            (max_steps, max_step)
        } else if needed >= 1.0 {
            (needed as u32, dt / needed)
        } else {
            (0, max_step)
        };
        self.total_steps += self.steps_this_frame as u64;
        self.simulated += self.steps_this_frame as f64 * self.step_length as f64;
    }
}

/// Advances every volume's [`FireClock`] by this frame's virtual time, in the steps of the
/// settings it runs with.
pub fn advance_fire_clocks(
    time: Res<Time>,
    global: Res<ActiveFireSettings>,
    mut volumes: Query<(&mut FireClock, VolumeSettings)>,
) {
    for (mut clock, settings) in &mut volumes {
        let Some(settings) = settings.get(&global) else {
            continue;
        };
        clock.advance(
            time.delta_secs(),
            settings.solver_step(),
            settings.max_steps_per_frame * settings.solver_steps_per_step(),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_frame_advances_by_its_own_time_in_steps_no_longer_than_the_limit() {
        let mut clock = FireClock::default();
        // 60 fps with steps of at most 0.03 s: one step of 1/60 s every frame.
        for _ in 0..600 {
            clock.advance(1.0 / 60.0, 0.03, 4);
            assert_eq!(clock.steps_this_frame(), 1);
            assert!((clock.step_length() - 1.0 / 60.0).abs() < 1e-7);
        }
        assert!((clock.simulated_seconds() - 10.0).abs() < 1e-4);
        // 20 fps: two steps of 0.025 s, not one of 0.03 and a remainder carried over.
        clock.advance(0.05, 0.03, 4);
        assert_eq!(clock.steps_this_frame(), 2);
        assert!((clock.step_length() - 0.025).abs() < 1e-7);
        // A frame of exactly one step, and a frame of no time.
        clock.advance(0.03, 0.03, 4);
        assert_eq!((clock.steps_this_frame(), clock.step_length()), (1, 0.03));
        clock.advance(0.0, 0.03, 4);
        assert_eq!(clock.steps_this_frame(), 0);
        // A one-second hitch takes 4 full steps and drops the rest.
        let mut clock = FireClock::default();
        clock.advance(1.0, 0.03, 4);
        assert_eq!((clock.steps_this_frame(), clock.step_length()), (4, 0.03));
    }
}
