//! [`FireCollider`]: a solid the fire's air flows around (a table, a candle's body, a window
//! pane), and the systems that follow colliders as they move and turn every one into each
//! volume's [`VolumeSolids`].
//!
//! How a solid acts on the air is the CPU solver's [`boundary`](crate::sim::boundary): its
//! skin is sampled with boundary particles that add to the density of the air beside it and
//! push it away, and air never ends a step inside it.

use crate::motion::FireMotion;
use crate::settings::{
    ActiveFireSettings, ConfigError, FireSettings, Rule, VolumeSettings, check, check_vec,
};
use crate::sim::boundary::{SolidBoundary, SolidCollider};
use crate::status::FireVolumeStatus;
use crate::volume::{FireVolume, simulation_frame};
use bevy::math::Affine3A;
use bevy::prelude::*;
use std::sync::Arc;

/// Most [`FireCollider`]s one volume feels (the GPU keeps them in one small uniform buffer).
/// Only colliders that reach into a volume count towards it; past this many the rest are
/// ignored there, and a warning says so.
pub const MAX_FIRE_COLLIDERS: usize = 16;

/// Most boundary particles a volume's colliders may take, per particle of the volume's
/// [`particle_budget`](FireVolume::particle_budget): a collider whose skin needs more is
/// ignored with a warning, so that no collider can ask for unbounded memory.
pub const MAX_BOUNDARY_PER_BUDGET: usize = 4;

/// The shape of a [`FireCollider`], in its entity's frame, centred on the entity.
#[derive(Clone, Copy, Debug, PartialEq, Reflect)]
pub enum ColliderShape {
    /// A box of these full extents: walls, a ceiling, a table top, a window pane.
    Box(Vec3),
    /// A sphere of this radius: a ball, a lamp's globe, a fist.
    Sphere(f32),
    /// A cylinder with hemispherical caps along the entity's local y axis: a candle's body, a
    /// log, an arm. `length` is the distance between the caps' centres.
    Capsule {
        /// Radius of the cylinder and its caps.
        radius: f32,
        /// Length of the cylinder between the caps' centres (0 is a sphere).
        length: f32,
    },
}

/// A solid the fire's air flows around and cannot enter.
///
/// It follows its entity's `GlobalTransform`: move, turn or swing the entity and the solid
/// pushes the air (its velocity is measured from the transform's change each frame, see
/// [`FireMotion`]); the transform's scale multiplies the shape's sizes. Colliders can be
/// added, changed and removed while a fire burns; air that a new collider covers is pushed
/// out of it. A collider with a [`temperature`](Self::temperature) holds the air beside it to
/// that temperature by conduction (a cold window cools the air, a hot stove heats it); one
/// without neither takes nor gives heat.
#[derive(Component, Reflect, Clone, Debug, PartialEq)]
#[reflect(Component, Debug, PartialEq)]
#[require(Transform, FireMotion)]
pub struct FireCollider {
    /// The solid's shape, in its entity's frame.
    pub shape: ColliderShape,
    /// The temperature of its surface, °C, where heat conducts between it and the air.
    pub temperature: Option<f32>,
    /// Whether the air sees it.
    pub enabled: bool,
}

impl FireCollider {
    /// An enabled, insulating collider of `shape`.
    pub fn new(shape: ColliderShape) -> Self {
        Self {
            shape,
            temperature: None,
            enabled: true,
        }
    }

    /// A box of these full extents.
    pub fn cuboid(size: Vec3) -> Self {
        Self::new(ColliderShape::Box(size))
    }

    /// A sphere of this radius.
    pub fn sphere(radius: f32) -> Self {
        Self::new(ColliderShape::Sphere(radius))
    }

    /// A capsule along local y: `length` between its caps' centres, of `radius`.
    pub fn capsule(radius: f32, length: f32) -> Self {
        Self::new(ColliderShape::Capsule { radius, length })
    }

    /// Makes heat conduct between it and the air, its surface at `temperature` °C.
    pub fn with_temperature(mut self, temperature: f32) -> Self {
        self.temperature = Some(temperature);
        self
    }

    /// Checks that sizes are finite and positive (a capsule's length may be 0) and any
    /// temperature is above absolute zero.
    pub fn validate(&self) -> Result<(), ConfigError> {
        const OWNER: &str = "FireCollider";
        match self.shape {
            ColliderShape::Box(size) => check_vec(
                OWNER,
                ["shape.x", "shape.y", "shape.z"],
                size,
                Rule::Positive,
            )?,
            ColliderShape::Sphere(radius) => check(OWNER, "shape", radius, Rule::Positive)?,
            ColliderShape::Capsule { radius, length } => {
                check(OWNER, "shape.radius", radius, Rule::Positive)?;
                check(OWNER, "shape.length", length, Rule::NonNegative)?;
            }
        }
        if let Some(t) = self.temperature {
            check(OWNER, "temperature", t, Rule::AboveAbsoluteZero)?;
        }
        Ok(())
    }

    /// Half the extents of its shape's box and the rounding radius, scaled by `scale`.
    fn rounded_box(&self, scale: Vec3) -> (Vec3, f32) {
        let scale = scale.abs();
        match self.shape {
            ColliderShape::Box(size) => (size * scale * 0.5, 0.0),
            ColliderShape::Sphere(radius) => (Vec3::ZERO, radius * scale.max_element()),
            ColliderShape::Capsule { radius, length } => (
                Vec3::new(0.0, 0.5 * length * scale.y, 0.0),
                radius * scale.x.max(scale.z),
            ),
        }
    }
}

/// The solids a [`FireVolume`] holds: its [`FireCollider`]s, sampled into boundary particles
/// in the volume's frame. Added with every volume and rewritten by [`update_volume_solids`]
/// whenever a collider, the volume or its settings change; both backends read it.
#[derive(Component, Clone, Debug, Default)]
pub struct VolumeSolids {
    boundary: Option<Arc<SolidBoundary>>,
}

impl VolumeSolids {
    /// The sampled solids, if any collider reaches into the volume.
    pub fn boundary(&self) -> Option<&Arc<SolidBoundary>> {
        self.boundary.as_ref()
    }

    /// Number of colliders reaching into the volume.
    pub fn collider_count(&self) -> usize {
        self.boundary.as_ref().map_or(0, |b| b.colliders.len())
    }
}

/// The enabled, valid colliders reaching within `margin` of a volume of `size` at
/// `world_from_sim`, as [`SolidCollider`]s in its frame: the first [`MAX_FIRE_COLLIDERS`].
/// Also returns how many reached it in all.
pub(crate) fn solid_colliders<'a>(
    colliders: impl Iterator<Item = (&'a FireCollider, &'a GlobalTransform, &'a FireMotion)>,
    world_from_sim: &Affine3A,
    size: Vec3,
    margin: f32,
) -> (Vec<SolidCollider>, usize) {
    let sim_from_world = world_from_sim.matrix3.transpose();
    let mut solids: Vec<SolidCollider> = colliders
        .filter(|(collider, transform, _)| {
            collider.enabled && collider.validate().is_ok() && transform.affine().is_finite()
        })
        .filter_map(|(collider, transform, motion)| {
            let (half_extents, radius) = collider.rounded_box(transform.scale());
            let volume_to_collider = simulation_frame(transform).inverse() * *world_from_sim;
            let solid = SolidCollider {
                volume_to_collider,
                half_extents,
                radius,
                velocity: sim_from_world * motion.linear,
                angular_velocity: sim_from_world * motion.angular,
                temperature: collider.temperature,
            };
            solid.reaches(size, margin).then_some(solid)
        })
        .collect();
    let reaching = solids.len();
    solids.truncate(MAX_FIRE_COLLIDERS);
    (solids, reaching)
}

/// The walls of a volume of `size` whose `walls` axes are walled
/// ([`FaceKind::Wall`](crate::FaceKind::Wall)): on each, a slab `support` thick just inside
/// either face, reaching past the box on the other axes.
fn wall_slabs(walls: BVec3, size: Vec3, support: f32) -> Vec<SolidCollider> {
    let mut slabs = Vec::new();
    for axis in (0..3).filter(|&a| walls.test(a)) {
        let mut half_extents = size * 1.5;
        half_extents[axis] = 0.5 * support;
        for side in [-1.0, 1.0] {
            let mut centre = Vec3::ZERO;
            centre[axis] = side * (0.5 * size[axis] - 0.5 * support);
            slabs.push(SolidCollider::at_rest(
                Affine3A::from_translation(-centre),
                half_extents,
                0.0,
            ));
        }
    }
    slabs
}

/// The walls and colliders of the volume `entity` (`simulated`, its size in world units, at
/// `world_from_sim`), sampled into boundary particles for `settings`; `None` where nothing
/// solid reaches it.
fn sample_solids(
    entity: Entity,
    simulated: &FireVolume,
    world_from_sim: &Affine3A,
    settings: &FireSettings,
    colliders: &Query<(&FireCollider, &GlobalTransform, &FireMotion)>,
) -> Option<Arc<SolidBoundary>> {
    let support = settings.kernel_support();
    let mut found = wall_slabs(simulated.boundary.wall_axes(), simulated.size, support);
    let (others, reaching_others) =
        solid_colliders(colliders.iter(), world_from_sim, simulated.size, support);
    let reaching = found.len() + reaching_others;
    found.extend(others);
    found.truncate(MAX_FIRE_COLLIDERS);
    if reaching > MAX_FIRE_COLLIDERS {
        warn_once!(
            "{reaching} FireColliders reach into {entity}; only the first \
             {MAX_FIRE_COLLIDERS} are simulated"
        );
    }
    (!found.is_empty()).then(|| {
        let sampled = SolidBoundary::sample(
            simulated.boundary.domain(simulated.size),
            support,
            settings.rest_spacing(),
            &found,
            settings.ambient_temperature,
            MAX_BOUNDARY_PER_BUDGET * simulated.particle_budget.max(1) as usize,
        );
        if sampled.skipped > 0 {
            warn_once!(
                "{} FireColliders reaching into {entity} would need more than \
                 {MAX_BOUNDARY_PER_BUDGET} boundary particles per particle of its budget; \
                 they are ignored",
                sampled.skipped
            );
        }
        Arc::new(sampled)
    })
}

/// Resamples the [`VolumeSolids`] of every volume whose colliders, transform or settings
/// changed (`FireSystems::Configure`).
#[allow(clippy::type_complexity)]
pub fn update_volume_solids(
    global: Res<ActiveFireSettings>,
    colliders: Query<(&FireCollider, &GlobalTransform, &FireMotion)>,
    changed: Query<
        (),
        (
            With<FireCollider>,
            Or<(
                Changed<FireCollider>,
                Changed<GlobalTransform>,
                Changed<FireMotion>,
            )>,
        ),
    >,
    mut removed: RemovedComponents<FireCollider>,
    mut known_count: Local<usize>,
    mut volumes: Query<(
        Entity,
        Ref<FireVolume>,
        Ref<GlobalTransform>,
        VolumeSettings,
        Ref<FireVolumeStatus>,
        &mut VolumeSolids,
    )>,
) {
    let count = colliders.iter().len();
    let everything = global.is_changed()
        || !changed.is_empty()
        || removed.read().count() > 0
        || count != *known_count;
    *known_count = count;
    for (entity, volume, transform, own, status, mut solids) in &mut volumes {
        if !(everything
            || own.changed()
            || volume.is_changed()
            || transform.is_changed()
            || status.is_changed())
        {
            continue;
        }
        let Some(settings) = own.get(&global) else {
            continue;
        };
        let world_from_sim = simulation_frame(&transform);
        let simulated = volume.in_world(&transform);
        // A volume that cannot be simulated holds no solids (and its grid could not be built).
        if status.config_refusal().is_some() {
            if solids.boundary.is_some() {
                solids.boundary = None;
            }
            continue;
        }
        let boundary = sample_solids(entity, &simulated, &world_from_sim, settings, &colliders);
        if boundary.is_some() || solids.boundary.is_some() {
            solids.boundary = boundary;
        }
    }
}

/// Logs, once per change, any [`FireCollider`] whose values are invalid; the air ignores such
/// a collider until it is fixed.
pub fn warn_invalid_fire_colliders(
    colliders: Query<(Entity, &FireCollider), Changed<FireCollider>>,
) {
    for (entity, collider) in &colliders {
        if let Err(error) = collider.validate() {
            warn!("{error} on {entity}; the collider is ignored");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_colliders_name_the_field_and_are_left_out() {
        let nan = FireCollider::sphere(f32::NAN).validate().unwrap_err();
        assert!(nan.to_string().contains("FireCollider.shape"), "{nan}");
        let flat = FireCollider::cuboid(Vec3::new(1.0, 0.0, 1.0))
            .validate()
            .unwrap_err();
        assert!(flat.to_string().contains("shape.y"), "{flat}");
        let long = FireCollider::capsule(0.1, -1.0).validate().unwrap_err();
        assert!(long.to_string().contains("shape.length"), "{long}");
        let cold = FireCollider::sphere(1.0)
            .with_temperature(-300.0)
            .validate()
            .unwrap_err();
        assert!(cold.to_string().contains("temperature"), "{cold}");
        assert_eq!(FireCollider::capsule(0.1, 0.0).validate(), Ok(()));
        let at = GlobalTransform::default();
        let still = FireMotion::default();
        let colliders = [
            (FireCollider::sphere(f32::NAN), at, still),
            (FireCollider::sphere(0.5), at, still),
        ];
        let (found, reaching) = solid_colliders(
            colliders.iter().map(|(c, t, m)| (c, t, m)),
            &Affine3A::IDENTITY,
            Vec3::ONE,
            0.1,
        );
        assert_eq!((found.len(), reaching), (1, 1));
        assert_eq!(found[0].radius, 0.5);
    }

    #[test]
    fn a_collider_far_from_a_volume_does_not_reach_it_and_a_turned_one_is_scaled() {
        let still = FireMotion::default();
        let far = GlobalTransform::from_translation(Vec3::new(3.0, 0.0, 0.0));
        let near = GlobalTransform::from(
            Transform::from_xyz(0.6, 0.0, 0.0)
                .with_rotation(Quat::from_rotation_z(0.5))
                .with_scale(Vec3::new(2.0, 1.0, 1.0)),
        );
        let cube = FireCollider::cuboid(Vec3::splat(0.2));
        let colliders = [(cube.clone(), far, still), (cube, near, still)];
        let (found, _) = solid_colliders(
            colliders.iter().map(|(c, t, m)| (c, t, m)),
            &Affine3A::IDENTITY,
            Vec3::ONE,
            0.1,
        );
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].half_extents, Vec3::new(0.2, 0.1, 0.1));
        // Its centre is where the entity is, in the volume's frame.
        assert!((found[0].centre() - Vec3::new(0.6, 0.0, 0.0)).length() < 1e-5);
    }
}
