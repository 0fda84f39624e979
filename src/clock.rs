//! [`FireClock`]: how many fixed steps of `Δt` the simulation takes each frame.

use crate::settings::{
    ActiveFireSettings, ActiveVolumeFireSettings, VolumeFireSettings, volume_settings,
};
use bevy::prelude::*;

/// Keeps the simulation in step with game time in fixed solver steps of
/// [`FireSettings::solver_step`](crate::FireSettings::solver_step), independent of frame rate.
///
/// Each frame adds the frame's delta to an accumulator and takes as many whole steps as it
/// holds, at most [`FireSettings::max_substeps`](crate::FireSettings::max_substeps) steps of
/// `Δt` (each of [`substeps`](crate::FireSettings::substeps) solver steps); a backlog beyond
/// that is dropped, so one slow frame cannot make the next one slower.
///
/// Every [`FireVolume`](crate::FireVolume) has one: volumes with settings of their own step at
/// their own rate.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct FireClock {
    accumulator: f32,
    steps_this_frame: u32,
    total_steps: u64,
}

impl FireClock {
    /// Steps the volume takes this frame.
    pub fn steps_this_frame(&self) -> u32 {
        self.steps_this_frame
    }

    /// Steps taken since the volume was spawned.
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }

    /// Adds `dt` seconds of game time and works out this frame's steps of `time_step`.
    pub fn advance(&mut self, dt: f32, time_step: f32, max_substeps: u32) {
        self.accumulator += dt;
        // The tolerance keeps a frame of exactly `time_step` from rounding down to no step.
        let due = (self.accumulator / time_step + 1e-4).floor() as u32;
        if due > max_substeps {
            self.steps_this_frame = max_substeps;
            self.accumulator = 0.0;
        } else {
            self.steps_this_frame = due;
            self.accumulator = (self.accumulator - due as f32 * time_step).max(0.0);
        }
        self.total_steps += self.steps_this_frame as u64;
    }
}

/// Advances every volume's [`FireClock`] by this frame's virtual time, in the steps of the
/// settings it runs with.
pub fn advance_fire_clocks(
    time: Res<Time>,
    global: Res<ActiveFireSettings>,
    mut volumes: Query<(
        &mut FireClock,
        Option<&ActiveVolumeFireSettings>,
        Has<VolumeFireSettings>,
    )>,
) {
    for (mut clock, own, has_own) in &mut volumes {
        let Some(settings) = volume_settings(&global, own, has_own) else {
            continue;
        };
        clock.advance(
            time.delta_secs(),
            settings.solver_step(),
            settings.max_substeps * settings.substeps(),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_keep_pace_with_time_and_a_slow_frame_is_capped() {
        let mut clock = FireClock::default();
        let steps = |clock: &mut FireClock, dt| {
            clock.advance(dt, 0.03, 4);
            clock.steps_this_frame()
        };
        // 60 fps at Δt = 0.03: one step every other frame or so, 1 per 0.03 s on average.
        let taken: u32 = (0..600).map(|_| steps(&mut clock, 1.0 / 60.0)).sum();
        assert_eq!(taken, 333);
        assert_eq!(steps(&mut FireClock::default(), 0.03), 1);
        // A one-second hitch takes 4 steps and drops the rest.
        let mut clock = FireClock::default();
        assert_eq!(steps(&mut clock, 1.0), 4);
        assert_eq!(steps(&mut clock, 0.03), 1);
    }
}
