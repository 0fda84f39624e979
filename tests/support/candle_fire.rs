//! The candle room's fire and the draught from its window, shared by the `candle_room`
//! example and the tests that check what a player would see in it.

// Each includer uses only some of these helpers.
#![allow(dead_code)]

use bevy::prelude::*;
use bevy_sph_fire::prelude::*;

/// The candle's fire is the [`FirePreset::Candle`]'s air (25 °C, radiating like a sooty wax
/// flame, its sound ten times the 0.3 m/s its gases rise at) burning paraffin from a
/// [`bevy_sph_fire::Wick::CANDLE`] in a candle's wick box, 6 mm across and 10 mm tall, where
/// the preset's heat source is.
pub const FIRE: FirePreset = FirePreset::Candle;
/// The wick: its box's centre, where the preset's 12 mm heat source's is, 15 mm above the
/// top of the candle ([`CANDLE_TOP`]).
pub const WICK: Vec3 = Vec3::new(0.0, 0.945, 0.0);
/// How far above the candle's top the fire's box begins, m. The candle (7 cm across) is wider
/// than the box (4.8 cm), so where the box's open floor cut its dome, the air that the plume
/// carries out through the top came back in under the wick inside the wax, and the candle
/// pushed it out onto its dome under the flame: air heaped on air, the fastest-closing pairs
/// of the room. With the floor 2 mm clear of the dome, the candle room at rest (1 s after 2 s,
/// the ignored test `the_candle_rooms_air_at_rest`) went from a density error of 0.9 % mean
/// and 7.9 % at the 99th percentile to 0.4 % and 1.6 %, and from steps of 0.727 of still air's
/// to 0.884. Letting that air in beside the dome instead, at spots stepped across the floor,
/// was worse (1.4 % and 12.7 %): it lands where nothing has made room for it.
pub const FLOOR_CLEARANCE: f32 = 0.002;
/// The window is in the +x wall; air comes in through it towards −x.
pub const DRAUGHT: Vec3 = Vec3::NEG_X;
/// The draught's zone: the half metre of room inside the window's opening (x from 1.5 to
/// 2 m), fading over 3 m beyond it, so at the candle, 1.5 m from it, the air moves at a
/// quarter of the window's speed.
pub const DRAUGHT_ZONE_CENTRE: Vec3 = Vec3::new(1.75, 1.2, 0.0);
pub const DRAUGHT_ZONE_SIZE: Vec3 = Vec3::new(0.5, 1.0, 1.0);
pub const DRAUGHT_FALLOFF: f32 = 3.0;
/// Speed of the air coming in at the window while it is open, m/s: a draught through an open
/// window on a breezy day, 0.375 m/s at the candle, which bends its flame but leaves it
/// burning (at 0.5 m/s held for a second it went out).
pub const DRAUGHT_AIR_SPEED: f32 = 1.5;

/// A camera circling a point: its distance, and its yaw and pitch (radians) from looking
/// along −z.
#[derive(Component, Clone, Copy, Debug)]
pub struct Orbit {
    pub target: Vec3,
    pub distance: f32,
    pub yaw: f32,
    pub pitch: f32,
}

impl Orbit {
    /// The camera's transform, looking at the target.
    pub fn transform(&self) -> Transform {
        let rotation = Quat::from_euler(EulerRot::YXZ, self.yaw, self.pitch, 0.0);
        Transform::from_translation(self.target + rotation * Vec3::new(0.0, 0.0, self.distance))
            .looking_at(self.target, Vec3::Y)
    }
}

/// Where the candle room's camera starts: 30 cm from the flame, a little above it, the window
/// to the right.
pub const DEFAULT_ORBIT: Orbit = Orbit {
    target: Vec3::new(WICK.x, WICK.y + 0.015, WICK.z),
    distance: 0.3,
    yaw: -1.0,
    pitch: -0.2,
};

/// The candle room's camera at [`DEFAULT_ORBIT`]: HDR with bloom and Tony McMapface tone
/// mapping, and a depth prepass, which the fire's billboards read to fade where they meet the
/// candle and the table.
pub fn candle_camera() -> impl Bundle {
    (
        Camera3d::default(),
        bevy::post_process::bloom::Bloom::NATURAL,
        bevy::core_pipeline::tonemapping::Tonemapping::TonyMcMapface,
        bevy::core_pipeline::prepass::DepthPrepass,
        DEFAULT_ORBIT.transform(),
        DEFAULT_ORBIT,
    )
}

/// The draught that comes in at the window.
#[derive(Component)]
pub struct WindowDraught;

/// What a block of the room is made of (the example gives each its own material).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Surface {
    Floorboards,
    Plaster,
    Wood,
}

/// The room's solid blocks, each a box of `(surface, full extents, centre)`: a 4 m × 2.6 m ×
/// 4 m room centred on the table, open towards the camera at +z, its +x wall built around a 1 m × 1 m window opening centred
/// at y = 1.2, z = 0, and the table's top and legs.
pub const ROOM_BLOCKS: [(Surface, Vec3, Vec3); 13] = [
    (
        Surface::Floorboards,
        Vec3::new(4.0, 0.05, 4.0),
        Vec3::new(0.0, -0.025, 0.0),
    ),
    (
        Surface::Plaster,
        Vec3::new(4.0, 0.05, 4.0),
        Vec3::new(0.0, 2.625, 0.0),
    ),
    (
        Surface::Plaster,
        Vec3::new(4.0, 2.6, 0.05),
        Vec3::new(0.0, 1.3, -2.0),
    ),
    (
        Surface::Plaster,
        Vec3::new(0.05, 2.6, 4.0),
        Vec3::new(-2.0, 1.3, 0.0),
    ),
    (
        Surface::Plaster,
        Vec3::new(0.05, 0.7, 4.0),
        Vec3::new(2.0, 0.35, 0.0),
    ),
    (
        Surface::Plaster,
        Vec3::new(0.05, 0.9, 4.0),
        Vec3::new(2.0, 2.15, 0.0),
    ),
    (
        Surface::Plaster,
        Vec3::new(0.05, 1.0, 1.5),
        Vec3::new(2.0, 1.2, -1.25),
    ),
    (
        Surface::Plaster,
        Vec3::new(0.05, 1.0, 1.5),
        Vec3::new(2.0, 1.2, 1.25),
    ),
    (
        Surface::Wood,
        Vec3::new(1.2, 0.05, 0.8),
        Vec3::new(0.0, 0.75, 0.0),
    ),
    (
        Surface::Wood,
        Vec3::new(0.05, 0.75, 0.05),
        Vec3::new(-0.55, 0.375, -0.35),
    ),
    (
        Surface::Wood,
        Vec3::new(0.05, 0.75, 0.05),
        Vec3::new(0.55, 0.375, -0.35),
    ),
    (
        Surface::Wood,
        Vec3::new(0.05, 0.75, 0.05),
        Vec3::new(-0.55, 0.375, 0.35),
    ),
    (
        Surface::Wood,
        Vec3::new(0.05, 0.75, 0.05),
        Vec3::new(0.55, 0.375, 0.35),
    ),
];

/// The candle: a wax cylinder standing on the table, its top just under the wick.
pub const CANDLE_RADIUS: f32 = 0.035;
pub const CANDLE_HEIGHT: f32 = 0.155;
pub const CANDLE_CENTRE: Vec3 = Vec3::new(0.0, 0.775 + 0.5 * CANDLE_HEIGHT, 0.0);
/// The top of the candle's dome, m.
pub const CANDLE_TOP: f32 = CANDLE_CENTRE.y + 0.5 * CANDLE_HEIGHT;

/// The window pane: 2 cm of glass filling the opening, hinged on its −z edge.
pub const PANE_SIZE: Vec3 = Vec3::new(0.02, 1.0, 1.0);
pub const PANE_HINGE: Vec3 = Vec3::new(2.0, 1.2, -0.5);
/// The pane's centre from its hinge.
pub const PANE_FROM_HINGE: Vec3 = Vec3::new(0.0, 0.0, 0.5);

/// The candle's body as the fire's air sees it: a capsule as tall as the cylinder, so its
/// sides are the cylinder's and its top a dome (as a burning candle's is) a little lower at
/// the rim.
pub fn candle_collider() -> FireCollider {
    FireCollider::capsule(CANDLE_RADIUS, CANDLE_HEIGHT - 2.0 * CANDLE_RADIUS)
}

/// The collider of one of the [`ROOM_BLOCKS`].
pub fn block_collider(size: Vec3, centre: Vec3) -> (FireCollider, Transform) {
    (
        FireCollider::cuboid(size),
        Transform::from_translation(centre),
    )
}

/// The fire's settings: the candle preset's, with no changes for the room.
pub fn candle_settings() -> FireSettings {
    FIRE.settings()
}

/// The wick's box: a candle's ([`bevy_sph_fire::Wick::CANDLE_BOX`]).
pub fn candle_wick_size() -> Vec3 {
    bevy_sph_fire::Wick::CANDLE_BOX
}

/// What [`spawn_candle_fire`] spawned: the fire's volume, the wick's fuel source and the
/// window's draught.
#[derive(Clone, Copy, Debug)]
pub struct CandleFire {
    pub volume: Entity,
    pub wick: Entity,
    pub window_zone: Entity,
}

/// Spawns the fire's volume (open to the room on every face, so the air the draught blows
/// out of it comes back in as room air; its floor [`FLOOR_CLEARANCE`] above the candle's top,
/// the wick 13 mm above it), the candle's wick (a [`FuelSource::candle_wick`],
/// lit), and the window's draught, still until the window opens. The volume holds as many
/// particles as the world's [`FireSettings`] ask for (more at a finer quality).
pub fn spawn_candle_fire(world: &mut World) -> CandleFire {
    let size = FIRE.volume_size();
    let centre = Vec3::new(WICK.x, CANDLE_TOP + FLOOR_CLEARANCE + 0.5 * size.y, WICK.z);
    let particle_budget = world
        .get_resource::<FireSettings>()
        .map_or(candle_settings().particle_count, |s| s.particle_count);
    let volume = world
        .spawn((
            FireVolume::new(size, particle_budget).with_boundary(VolumeBoundary::Open),
            Transform::from_translation(centre),
        ))
        .id();
    let wick = world
        .spawn((
            FuelSource::candle_wick(candle_wick_size()),
            FuelSourceState::lit(),
            Transform::from_translation(WICK),
        ))
        .id();
    let window_zone = world
        .spawn((
            WindZone::new(ZoneShape::Box(DRAUGHT_ZONE_SIZE), DRAUGHT, 0.0)
                .with_falloff(DRAUGHT_FALLOFF),
            Transform::from_translation(DRAUGHT_ZONE_CENTRE),
            WindowDraught,
        ))
        .id();
    CandleFire {
        volume,
        wick,
        window_zone,
    }
}

/// Spawns the room's solids as colliders alone, for a scene without meshes: its blocks, the
/// candle's body and the shut window pane.
pub fn spawn_room_colliders(world: &mut World) {
    for (_, size, centre) in ROOM_BLOCKS {
        world.spawn(block_collider(size, centre));
    }
    world.spawn((
        candle_collider(),
        Transform::from_translation(CANDLE_CENTRE),
    ));
    world.spawn((
        FireCollider::cuboid(PANE_SIZE),
        Transform::from_translation(PANE_HINGE + PANE_FROM_HINGE),
    ));
}

/// The push of air as the window swings open (in) or shut (a last puff), blowing in its zone;
/// the steady air it lets in is [`window_air_speed`]'s.
pub fn window_draught(open: bool, window_zone: Entity) -> WindGust {
    if open {
        WindGust::new(DRAUGHT, 6.0)
            .with_envelope(0.3, 0.7, 1.0)
            .in_zone(window_zone)
    } else {
        WindGust::new(DRAUGHT, 8.0)
            .with_envelope(0.1, 0.1, 0.4)
            .in_zone(window_zone)
    }
}

/// A gust that bursts the window open: the air at the window moves at this speed, m/s, for
/// [`GUST_TIME`] seconds (2 m/s at the candle, which blows it out) before it settles to the
/// open window's draught.
pub const GUST_AIR_SPEED: f32 = 8.0;
pub const GUST_TIME: f32 = 0.5;

/// How long the example's script leaves the window open after a gust burst it open, s: a
/// tenth of a second past the gust, so that the blown-out wick's smoke rises in still air (in
/// the draught of the open window it leaves the fire's box within a tenth of a second).
pub const GUST_OPEN_FOR: f32 = 0.6;

/// The window's air speed, m/s, `since_gust` seconds after a gust burst it open (`None`: no
/// gust blows), with the window `open` or shut.
pub fn window_air_speed(open: bool, since_gust: Option<f32>) -> f32 {
    match since_gust {
        Some(t) if t < GUST_TIME => GUST_AIR_SPEED,
        _ if open => DRAUGHT_AIR_SPEED,
        _ => 0.0,
    }
}

/// A match struck at the wick: a 16 mm flame at 1,200 °C (a short-lived heat source), held
/// for [`MATCH_TIME`] seconds.
pub const MATCH_TIME: f32 = 0.5;

/// The struck match's flame, to spawn at the wick and despawn after [`MATCH_TIME`].
pub fn match_flame() -> HeatSource {
    HeatSource::new(Vec3::splat(0.016)).with_temperature(1_200.0)
}

/// A twist of paper held over the candle: a 10 mm ball 14 mm above the wick, in its plume,
/// holding 0.5 mg of fuel that burns at up to 1 mg/s (half a second of flame).
pub const PAPER_SIZE: Vec3 = Vec3::splat(0.01);
pub const PAPER_ABOVE_WICK: f32 = 0.014;

/// The paper spill's collider, its [`Flammable`] and where it is held.
pub fn paper_spill() -> (FireCollider, Flammable, Transform) {
    (
        FireCollider::cuboid(PAPER_SIZE),
        Flammable::paper(5e-7, 1e-6),
        Transform::from_translation(WICK + Vec3::Y * PAPER_ABOVE_WICK),
    )
}

/// A finger passed over the candle: a capsule (along z) 10 mm above the wick, through the
/// flame's lower half (it reaches about 30 mm), swept along +x at `HAND_SPEED` from `HAND_START` for `HAND_SWEEP`
/// seconds.
pub const HAND_RADIUS: f32 = 0.008;
pub const HAND_LENGTH: f32 = 0.06;
pub const HAND_HEIGHT: f32 = WICK.y + 0.01;
pub const HAND_SPEED: f32 = 0.15;
pub const HAND_START: f32 = -0.06;
pub const HAND_SWEEP: f32 = 1.4;

/// The hand's collider.
pub fn hand_collider() -> FireCollider {
    FireCollider::capsule(HAND_RADIUS, HAND_LENGTH)
}

/// Where the hand is `t` seconds into its pass (held at the end after it).
pub fn hand_at(t: f32) -> Transform {
    let x = HAND_START + HAND_SPEED * t.clamp(0.0, HAND_SWEEP);
    Transform::from_xyz(x, HAND_HEIGHT, 0.0)
        .with_rotation(Quat::from_rotation_x(std::f32::consts::FRAC_PI_2))
}
