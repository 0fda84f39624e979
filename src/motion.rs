//! [`FireMotion`]: how an entity the fire follows moved over the last frame, measured from
//! its `GlobalTransform` by [`track_fire_motion`]. A [`FireCollider`](crate::FireCollider)
//! pushes and drags the air with it; a [`FireVolume`](crate::FireVolume) leaves its air behind
//! in the world, so a carried torch's flame trails.

use bevy::prelude::*;

/// How an entity moved over the last frame, in world space, measured from its
/// `GlobalTransform` by [`track_fire_motion`]. Every [`FireCollider`](crate::FireCollider) and
/// [`FireVolume`](crate::FireVolume) has one.
#[derive(Component, Reflect, Clone, Copy, Debug, Default, PartialEq)]
#[reflect(Component, Debug, PartialEq, Default)]
pub struct FireMotion {
    /// Velocity of the entity's origin, m/s.
    pub linear: Vec3,
    /// Angular velocity about its origin, rad/s.
    pub angular: Vec3,
    /// How fast [`linear`](Self::linear) changed over the frame, m/s²: zero on the first frame
    /// of a motion measured after a teleport or a [`reset`](Self::reset), whose change of
    /// velocity is not known.
    pub acceleration: Vec3,
    #[reflect(ignore)]
    previous: Option<Previous>,
}

/// What the last frame measured, to measure this one against.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Previous {
    rotation: Quat,
    translation: Vec3,
    /// Its velocity, where it was measured (not a first frame or a teleport).
    linear: Option<Vec3>,
}

/// The fastest an entity is taken to move, m/s: past it (or past a quarter turn in one frame)
/// the frame's change of pose is a teleport, not motion, and pushes no air. Nothing a game
/// carries through a fire moves so fast (a thrown torch, a swung sword: tens of m/s), while a
/// jump across a room in one frame is hundreds.
pub const MAX_MOTION_SPEED: f32 = 100.0;

impl FireMotion {
    /// Forgets the entity's previous pose, so that its next measured motion is zero: for a
    /// game that moves an entity by a jump (a respawn, a door snapped shut) slower than
    /// [`MAX_MOTION_SPEED`], which would otherwise push the air at the jump's speed.
    pub fn reset(&mut self) {
        self.previous = None;
    }
}

/// Measures each [`FireMotion`] from how its entity's transform changed since the last frame;
/// a change faster than [`MAX_MOTION_SPEED`] or past a quarter turn is a teleport and measures
/// as rest. An entity that does not move is not marked changed.
pub fn track_fire_motion(time: Res<Time>, mut tracked: Query<(&GlobalTransform, &mut FireMotion)>) {
    let dt = time.delta_secs();
    for (transform, mut motion) in &mut tracked {
        let (_, rotation, translation) = transform.to_scale_rotation_translation();
        let measured = match motion.previous {
            Some(previous) if dt > 0.0 => {
                let (axis, angle) = (rotation * previous.rotation.inverse()).to_axis_angle();
                // The shorter way round: q and −q are the same turn.
                let angle = if angle > std::f32::consts::PI {
                    angle - std::f32::consts::TAU
                } else {
                    angle
                };
                let linear = (translation - previous.translation) / dt;
                let teleport = linear.length() > MAX_MOTION_SPEED
                    || angle.abs() > std::f32::consts::FRAC_PI_2
                    || !linear.is_finite();
                (!teleport).then(|| {
                    let acceleration = previous.linear.map_or(Vec3::ZERO, |v| (linear - v) / dt);
                    (linear, axis * angle / dt, acceleration)
                })
            }
            _ => None,
        };
        let (linear, angular, acceleration) = measured.unwrap_or_default();
        if motion.linear != linear
            || motion.angular != angular
            || motion.acceleration != acceleration
        {
            motion.linear = linear;
            motion.angular = angular;
            motion.acceleration = acceleration;
        }
        motion.bypass_change_detection().previous = Some(Previous {
            rotation,
            translation,
            linear: measured.map(|(linear, ..)| linear),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::ecs::system::RunSystemOnce;
    use std::time::Duration;

    #[test]
    fn motion_is_measured_from_how_the_transform_changed_over_the_frame() {
        let mut world = World::new();
        world.insert_resource(Time::<()>::default());
        let entity = world
            .spawn((FireMotion::default(), GlobalTransform::default()))
            .id();
        let frame = |world: &mut World, transform: Transform| {
            *world.get_mut::<GlobalTransform>(entity).unwrap() = transform.into();
            world
                .resource_mut::<Time>()
                .advance_by(Duration::from_millis(100));
            world.run_system_once(track_fire_motion).unwrap();
            *world.get::<FireMotion>(entity).unwrap()
        };
        // The first frame has nothing to compare with.
        assert_eq!(frame(&mut world, Transform::default()).linear, Vec3::ZERO);
        // 0.1 m along x and 0.05 rad about y in 0.1 s.
        let moved = frame(
            &mut world,
            Transform::from_xyz(0.1, 0.0, 0.0).with_rotation(Quat::from_rotation_y(0.05)),
        );
        assert!((moved.linear - Vec3::X).length() < 1e-4, "{moved:?}");
        assert!((moved.angular - Vec3::Y * 0.5).length() < 1e-4, "{moved:?}");
        // Turning back the short way round is a negative rate, not nearly a whole turn.
        let back = frame(&mut world, Transform::from_xyz(0.1, 0.0, 0.0));
        assert!((back.angular - Vec3::Y * -0.5).length() < 1e-4, "{back:?}");
        assert_eq!(back.linear, Vec3::ZERO);
        // From rest to 1 m/s along z in one frame is 10 m/s² over its 0.1 s; a jump is rest.
        let started = frame(&mut world, Transform::from_xyz(0.1, 0.0, 0.1));
        assert!(
            (started.acceleration - Vec3::Z * 10.0).length() < 1e-3,
            "{started:?}"
        );
        let jumped = frame(&mut world, Transform::from_xyz(0.1, 0.0, 50.0));
        assert_eq!(
            (jumped.linear, jumped.acceleration),
            (Vec3::ZERO, Vec3::ZERO)
        );
        // After a jump, the first motion's change of velocity is not known.
        let after = frame(&mut world, Transform::from_xyz(0.2, 0.0, 50.0));
        assert!((after.linear - Vec3::X).length() < 1e-4, "{after:?}");
        assert_eq!(after.acceleration, Vec3::ZERO);
    }
}
