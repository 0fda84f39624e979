//! [`Wind`], the air's velocity and the push game code drives, [`WindZone`], a draught where
//! it is, and [`WindGust`], the message that adds a passing gust to either.

use crate::motion::FireMotion;
use crate::settings::{ConfigError, Rule, check, check_vec};
use crate::sim::VolumeWindZone;
use crate::volume::simulation_frame;
use bevy::math::Affine3A;
use bevy::prelude::*;

/// The wind every volume feels, in world space: the air's velocity, and an acceleration on
/// top (the paper's `a_ext`, eq. 14) added to
/// [`FireSettings::external_acceleration`](crate::FireSettings::external_acceleration).
///
/// - [`air_velocity`](Wind::air_velocity), m/s, is the wind as a player knows it: air that
///   moves. The air around every volume moves at it, and a volume's air comes to move at it
///   too, whatever the drag `d` ([`FireSettings::air_drag`](crate::FireSettings::air_drag)):
///   in a closed or periodic box dragged by the air around it, within a few `1/d` seconds; in
///   an open one because the air that comes in upwind comes in at the wind's velocity, and
///   the sponge along the faces holds them to it. A volume that moves sees the air go by at
///   the wind less its own velocity ([`FireMotion`]).
/// - [`base`](Wind::base), m/s², is a push for gameplay: a steady acceleration `a` moves still
///   air at `a / d`. Send [`WindGust`] messages for passing gusts, which push the same way. The
///   plugin folds the active gusts in every frame, in
///   [`FireSystems::Configure`](crate::FireSystems::Configure).
#[derive(Resource, Reflect, Clone, Debug, Default, PartialEq)]
#[reflect(Resource, Debug, Default)]
pub struct Wind {
    /// Steady acceleration, m/s². Checked every frame: a value that is not finite or is past
    /// [`MAX_ACCELERATION`](crate::settings::MAX_ACCELERATION) is reported once and the last
    /// good one stays in effect.
    pub base: Vec3,
    /// The air's velocity, m/s. Checked with [`base`](Self::base): a value that is not finite
    /// or is past [`MAX_WIND_SPEED`] on an axis is reported once and the last good one stays in
    /// effect.
    pub air_velocity: Vec3,
    /// The `base` and `air_velocity` in effect: the last ones that passed the check.
    #[reflect(ignore)]
    applied: [Vec3; 2],
    #[reflect(ignore)]
    gusts: GustTrain,
}

/// The fastest air a [`Wind`] may be given, m/s, on each axis: past a hurricane's 70 m/s.
pub const MAX_WIND_SPEED: f32 = 100.0;

/// What the air around a volume does to its air, in world space, as seen from the volume: the
/// [`Wind`]'s push and velocity, less the volume's own motion
/// ([`FireMotion`]), so that a volume carried through still air leaves its
/// air behind.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SurroundingAir {
    /// Acceleration on the volume's air, m/s²: the wind's push, and the volume's own
    /// acceleration reversed (the fictitious force of its frame).
    pub acceleration: Vec3,
    /// Velocity of the air around the volume relative to it, m/s, which drag relaxes the
    /// volume's air to.
    pub velocity: Vec3,
}

impl SurroundingAir {
    /// The air a volume moving with `motion` sees in `wind`.
    pub fn seen_from(wind: &Wind, motion: &FireMotion) -> Self {
        Self {
            acceleration: wind.acceleration() - motion.acceleration,
            velocity: wind.velocity() - motion.linear,
        }
    }
}

/// The gusts blowing in one place (the whole air, or one [`WindZone`]) and their sum.
#[derive(Clone, Debug, Default, PartialEq)]
struct GustTrain {
    active: Vec<ActiveGust>,
    sum: Vec3,
}

#[derive(Clone, Debug, PartialEq)]
struct ActiveGust {
    gust: WindGust,
    elapsed: f32,
}

impl GustTrain {
    /// Advances the active gusts by `dt`, starts `new` ones (at elapsed 0, so their envelope
    /// this frame is its start), drops those that are over and sums the rest.
    fn advance(&mut self, dt: f32, new: impl IntoIterator<Item = WindGust>) {
        for g in &mut self.active {
            g.elapsed += dt;
        }
        self.active.retain(|g| g.elapsed < g.gust.duration());
        self.active.extend(
            new.into_iter()
                .map(|gust| ActiveGust { gust, elapsed: 0.0 }),
        );
        self.sum = self
            .active
            .iter()
            .map(|g| g.gust.acceleration_at(g.elapsed))
            .sum();
    }
}

impl Wind {
    /// A steady push of `base`, m/s². A base that fails [`validate`](Self::validate) is not put
    /// into effect: the air stays still, and the plugin reports it once, as for a base written
    /// later.
    pub fn steady(base: Vec3) -> Self {
        Self { base, ..default() }.applied_if_valid()
    }

    /// Air blowing at `air_velocity`, m/s. A velocity that fails [`validate`](Self::validate)
    /// is not put into effect, as with [`steady`](Self::steady).
    pub fn blowing(air_velocity: Vec3) -> Self {
        Self {
            air_velocity,
            ..default()
        }
        .applied_if_valid()
    }

    fn applied_if_valid(mut self) -> Self {
        if self.validate().is_ok() {
            self.applied = [self.base, self.air_velocity];
        }
        self
    }

    /// Checks [`base`](Self::base) (finite, and within
    /// [`MAX_ACCELERATION`](crate::settings::MAX_ACCELERATION) on every axis) and
    /// [`air_velocity`](Self::air_velocity) (finite, and within [`MAX_WIND_SPEED`]).
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_vec(
            "Wind",
            ["base.x", "base.y", "base.z"],
            self.base,
            Rule::Acceleration,
        )?;
        check_vec(
            "Wind",
            ["air_velocity.x", "air_velocity.y", "air_velocity.z"],
            self.air_velocity,
            Rule::Range(-MAX_WIND_SPEED, MAX_WIND_SPEED),
        )
    }

    /// The air's velocity in effect, m/s.
    pub fn velocity(&self) -> Vec3 {
        self.applied[1]
    }

    /// The acceleration from gusts alone, as of this frame.
    pub fn gusts(&self) -> Vec3 {
        self.gusts.sum
    }

    /// The total acceleration the air feels this frame: the base in effect plus gusts.
    pub fn acceleration(&self) -> Vec3 {
        self.applied[0] + self.gusts.sum
    }

    /// Number of gusts still blowing.
    pub fn active_gusts(&self) -> usize {
        self.gusts.active.len()
    }

    /// Advances the active gusts by `dt`, starts `new` ones (at elapsed 0, so their envelope
    /// this frame is its start), drops those that are over and sums the rest.
    pub fn advance(&mut self, dt: f32, new: impl IntoIterator<Item = WindGust>) {
        self.gusts.advance(dt, new);
    }
}

/// Most [`WindZone`]s a volume feels at once (the GPU keeps them in one small uniform buffer,
/// so that the fire's passes stay within WebGPU's eight storage buffers per stage). Where more
/// reach a volume it feels the nearest, and a warning says so; zones that do not reach it do
/// not count.
pub const MAX_WIND_ZONES: usize = 8;

/// The shape of a [`WindZone`], in the zone entity's frame.
#[derive(Clone, Copy, Debug, PartialEq, Reflect)]
pub enum ZoneShape {
    /// A box of these full extents: a doorway, a window's opening, the draught along a
    /// corridor.
    Box(Vec3),
    /// A sphere of this radius: the air a fan or a fireball stirs around itself.
    Sphere(f32),
}

/// A local draught: wind that blows where the zone is, on top of the global [`Wind`], such as
/// the air that comes in through an open window, strongest at the window and weaker across
/// the room. Like the [`Wind`] it has an air speed, m/s (air that moves, [`blowing`](Self::blowing)),
/// and a push, m/s² (for gameplay, [`new`](Self::new)); both fade together beyond the shape.
///
/// Its entity's `GlobalTransform` places and turns it; the transform's scale multiplies the
/// shape's sizes (as it does a [`FireVolume`](crate::FireVolume)'s) but not the push. Every
/// volume feels every enabled zone, wherever it overlaps the volume. Gusts sent with
/// [`WindGust::in_zone`] blow in the zone alone.
#[derive(Component, Reflect, Clone, Debug, PartialEq)]
#[reflect(Component, Debug)]
#[require(Transform)]
pub struct WindZone {
    /// Where it blows, in its entity's frame.
    pub shape: ZoneShape,
    /// Direction the air is pushed, in its entity's frame (normalised when used).
    pub direction: Vec3,
    /// Push inside the shape, m/s², for gameplay. With
    /// [`FireSettings::air_drag`](crate::FireSettings::air_drag) `d`, air held in it moves at
    /// `strength / d`.
    pub strength: f32,
    /// Speed of the air inside the shape along [`direction`](Self::direction), m/s, on top of
    /// the [`Wind`]'s `air_velocity`: the draught as air that moves, which a volume's air comes
    /// to move at whatever its drag, as it does the wind's. At most [`MAX_WIND_SPEED`].
    pub air_speed: f32,
    /// Distance beyond the shape's surface, m, over which the push fades to nothing, as
    /// `(1 − d/falloff)²`; 0 stops it at the surface.
    pub falloff: f32,
    /// Whether it blows.
    pub enabled: bool,
    #[reflect(ignore)]
    gusts: GustTrain,
}

impl WindZone {
    /// A zone of `shape` pushing along `direction` at `strength` m/s², with no falloff.
    pub fn new(shape: ZoneShape, direction: Vec3, strength: f32) -> Self {
        Self {
            shape,
            direction,
            strength,
            air_speed: 0.0,
            falloff: 0.0,
            enabled: true,
            gusts: GustTrain::default(),
        }
    }

    /// A zone of `shape` whose air moves along `direction` at `air_speed` m/s, with no push and
    /// no falloff.
    pub fn blowing(shape: ZoneShape, direction: Vec3, air_speed: f32) -> Self {
        Self {
            air_speed,
            ..Self::new(shape, direction, 0.0)
        }
    }

    /// Sets the falloff distance, m.
    pub fn with_falloff(mut self, falloff: f32) -> Self {
        self.falloff = falloff;
        self
    }

    /// Checks that every value is finite, sizes positive and the falloff not negative.
    pub fn validate(&self) -> Result<(), ConfigError> {
        const OWNER: &str = "WindZone";
        match self.shape {
            ZoneShape::Box(size) => check_vec(
                OWNER,
                ["shape.x", "shape.y", "shape.z"],
                size,
                Rule::Positive,
            )?,
            ZoneShape::Sphere(radius) => check(OWNER, "shape", radius, Rule::Positive)?,
        }
        check_vec(
            OWNER,
            ["direction.x", "direction.y", "direction.z"],
            self.direction,
            Rule::Finite,
        )?;
        check(OWNER, "strength", self.strength, Rule::Acceleration)?;
        check(
            OWNER,
            "air_speed",
            self.air_speed,
            Rule::Range(-MAX_WIND_SPEED, MAX_WIND_SPEED),
        )?;
        check(OWNER, "falloff", self.falloff, Rule::NonNegative)
    }

    /// The push inside the zone this frame, world space: its own plus its gusts'.
    pub fn acceleration(&self, transform: &GlobalTransform) -> Vec3 {
        let own = transform.rotation() * self.direction.normalize_or_zero() * self.strength;
        own + self.gusts.sum
    }

    /// The air's velocity inside the zone, world space, m/s.
    pub fn air_velocity(&self, transform: &GlobalTransform) -> Vec3 {
        transform.rotation() * self.direction.normalize_or_zero() * self.air_speed
    }

    /// Number of gusts blowing in it.
    pub fn active_gusts(&self) -> usize {
        self.gusts.active.len()
    }
}

/// The enabled, valid zones that reach a volume of `half_size` (half its extents) at
/// [`simulation_frame`] `world_from_sim`, as [`VolumeWindZone`]s in its frame: the
/// [`MAX_WIND_ZONES`] whose reach (shape and falloff) comes nearest its centre, so that zones
/// elsewhere in the world never crowd out the one at the fire. Also returns how many reached
/// it in all.
pub(crate) fn wind_zones_reaching<'a>(
    zones: impl Iterator<Item = (&'a WindZone, &'a GlobalTransform)>,
    world_from_sim: &Affine3A,
    half_size: Vec3,
) -> (Vec<VolumeWindZone>, usize) {
    let sim_from_world = world_from_sim.matrix3.transpose();
    let sim_from_world_point = world_from_sim.inverse();
    let volume_reach = half_size.length();
    let mut reaching: Vec<(f32, VolumeWindZone)> = zones
        .filter(|(zone, transform)| {
            zone.enabled && zone.validate().is_ok() && transform.affine().is_finite()
        })
        .filter_map(|(zone, transform)| {
            let scale = transform.scale().abs();
            let (half_extents, radius) = match zone.shape {
                ZoneShape::Box(size) => (size * scale * 0.5, 0.0),
                ZoneShape::Sphere(radius) => (Vec3::ZERO, radius * scale.max_element()),
            };
            let centre = sim_from_world_point.transform_point3(transform.translation());
            // Bounding spheres: a zone whose reach misses the volume's pushes none of its air.
            let gap = centre.length() - (half_extents.length() + radius + zone.falloff);
            (gap <= volume_reach).then(|| {
                let volume_to_zone = simulation_frame(transform).inverse() * *world_from_sim;
                let in_frame = VolumeWindZone {
                    volume_to_zone,
                    half_extents,
                    radius,
                    falloff: zone.falloff,
                    acceleration: sim_from_world * zone.acceleration(transform),
                    velocity: sim_from_world * zone.air_velocity(transform),
                };
                (gap, in_frame)
            })
        })
        .collect();
    let count = reaching.len();
    reaching.sort_by(|a, b| a.0.total_cmp(&b.0));
    let nearest = reaching
        .into_iter()
        .take(MAX_WIND_ZONES)
        .map(|(_, in_frame)| in_frame)
        .collect();
    (nearest, count)
}

/// [`wind_zones_reaching`] for the volume `entity`, warning (once) where more than
/// [`MAX_WIND_ZONES`] reach it.
pub(crate) fn volume_wind_zones<'a>(
    zones: impl Iterator<Item = (&'a WindZone, &'a GlobalTransform)>,
    world_from_sim: &Affine3A,
    half_size: Vec3,
    entity: Entity,
) -> Vec<VolumeWindZone> {
    let (wind_zones, reaching) = wind_zones_reaching(zones, world_from_sim, half_size);
    if reaching > MAX_WIND_ZONES {
        warn_once!(
            "{reaching} wind zones reach {entity}; it feels the nearest {MAX_WIND_ZONES} \
             (MAX_WIND_ZONES)"
        );
    }
    wind_zones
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
    /// The [`WindZone`] it blows in alone, or `None` for all the air.
    pub zone: Option<Entity>,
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
            zone: None,
        }
    }

    /// Blows in the [`WindZone`] on `zone` alone (its falloff included), not in all the air. A
    /// gust for an entity with no zone is dropped with a warning.
    pub fn in_zone(mut self, zone: Entity) -> Self {
        self.zone = Some(zone);
        self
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

/// Logs, once per change, any [`WindZone`] whose values are invalid (such a zone pushes
/// nothing until it is fixed).
pub fn warn_invalid_wind_zones(zones: Query<(Entity, &WindZone), Changed<WindZone>>) {
    for (entity, zone) in &zones {
        if let Err(error) = zone.validate() {
            warn!("{error} on {entity}; the zone pushes nothing");
        }
    }
}

/// Reads this frame's [`WindGust`] messages and folds every active gust into [`Wind`], and
/// puts a changed [`Wind::base`] into effect once it passes [`Wind::validate`]. An invalid gust
/// is logged and ignored; an invalid base is logged once and the last good one kept.
pub fn update_wind(
    time: Res<Time>,
    mut gusts: MessageReader<WindGust>,
    mut wind: ResMut<Wind>,
    mut zones: Query<(Entity, &mut WindZone)>,
    mut reported: Local<Option<[[u32; 3]; 2]>>,
) {
    // Compared bit for bit, so that a NaN counts as unchanged once reported.
    let bits = |values: [Vec3; 2]| values.map(|v| v.to_array().map(f32::to_bits));
    let written = bits([wind.base, wind.air_velocity]);
    if written != bits(wind.applied) && *reported != Some(written) {
        match wind.validate() {
            Ok(()) => wind.applied = [wind.base, wind.air_velocity],
            Err(error) => {
                error!("{error}; the wind keeps its last good value");
                *reported = Some(written);
            }
        }
    }
    let mut new: Vec<WindGust> = Vec::new();
    let mut for_zones: Vec<(Entity, WindGust)> = Vec::new();
    for gust in gusts.read() {
        if let Err(error) = gust.validate() {
            warn!("{error}; the gust is ignored");
            continue;
        }
        match gust.zone {
            None => new.push(*gust),
            Some(entity) if zones.contains(entity) => for_zones.push((entity, *gust)),
            Some(entity) => warn!("a WindGust for {entity}, which has no WindZone, is ignored"),
        }
    }
    let dt = time.delta_secs();
    // Still air stays unchanged, so the render world is not sent it again.
    if !new.is_empty() || !wind.gusts.active.is_empty() {
        wind.advance(dt, new);
    }
    for (entity, mut zone) in &mut zones {
        let arriving = for_zones
            .iter()
            .filter(|(e, _)| *e == entity)
            .map(|(_, g)| *g);
        if arriving.clone().next().is_some() || !zone.gusts.active.is_empty() {
            zone.gusts.advance(dt, arriving);
        }
    }
}

#[cfg(test)]
mod tests;
