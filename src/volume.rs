//! [`FireVolume`], the simulated air domain, and [`FireStats`], what the simulation reports
//! back about the flame in it.

use crate::clock::FireClock;
use crate::collider::VolumeSolids;
use crate::inputs::FireVolumeInputs;
use crate::motion::FireMotion;
use crate::settings::{
    ConfigError, ConfigProblem, FireSettings, Rule, TestBench, check, check_vec,
};
use crate::sim::grid::Domain;
use crate::status::FireVolumeStatus;
use bevy::camera::visibility::{VisibilityClass, add_visibility_class};
use bevy::math::Affine3A;
use bevy::prelude::*;
use bevy::render::sync_world::SyncToRenderWorld;

/// Most particles one [`FireVolume`] may hold.
pub const MAX_PARTICLES_PER_VOLUME: u32 = 1 << 24;

/// Most cells a [`FireVolume`]'s neighbour grid (cells one kernel support wide) may have.
pub const MAX_GRID_CELLS: u32 = 1 << 24;

/// Kernel supports of air a walled axis of a [`FireVolume`] must keep between its two wall
/// slabs (each a support thick, [`FaceKind::Wall`]): with less, the walls fill the box.
pub const MIN_AIR_BETWEEN_WALLS: f32 = 1.0;

/// A box of air simulated with SPH. Spawn it on an entity; its [`Transform`] places the box,
/// whose [`size`](FireVolume::size) is given in the entity's local space.
///
/// The simulation itself runs in world units: a volume scaled by 0.5 is a box half the size,
/// filled at the settings' spacing, under the same gravity in metres per second squared, not a
/// shrunken copy of a bigger fire (use [`FireSettings::at_length_scale`](crate::FireSettings::at_length_scale) for that). Its frame
/// is the entity's rotation and translation ([`simulation_frame`]), so gravity and wind, given
/// in world space, are rotated into it and nothing else.
///
/// When spawned (or changed) the box is filled with particles at rest at the
/// [rest density](FireSettings::rest_density) and ambient temperature. Any number of volumes
/// may exist; each is simulated on its own and they do not interact. Despawning the entity, or
/// removing this component, frees its particles.
///
/// It is drawn like any other Bevy entity: [`Visibility`] hides it (it is still simulated),
/// `RenderLayers` keeps it to the cameras of its layers, and a camera whose frustum misses
/// its box (its `Aabb`, which the plugin keeps up to date) does not draw it at all.
///
/// A volume that moves carries its heat sources and solids with it but not the air around
/// it: its air sees the surrounding air go by at the [`Wind`](crate::Wind) less the volume's
/// own velocity, and feels its acceleration reversed ([`FireMotion`],
/// [`SurroundingAir`](crate::SurroundingAir)), so a carried torch's flame trails behind it.
/// Its turning is not counted: the air turns with it.
///
/// It has an entity in the render world ([`SyncToRenderWorld`], required rather than added by
/// a `SyncComponentPlugin`, so that it syncs whatever order the plugins are added in). Its
/// buffers, bind groups and readbacks are components of that entity, and are freed with it.
#[derive(Component, Reflect, Clone, Debug, PartialEq)]
#[reflect(Component, Debug, PartialEq)]
#[require(
    Transform,
    Visibility,
    VisibilityClass,
    FireStats,
    FireClock,
    VolumeSolids,
    FireVolumeStatus,
    FireVolumeInputs,
    FireMotion,
    SyncToRenderWorld
)]
#[component(on_add = add_visibility_class::<FireVolume>)]
pub struct FireVolume {
    /// Full extents of the box, centred on the entity, in its local space.
    pub size: Vec3,
    /// Most particles this volume may hold. If filling [`size`](FireVolume::size) at the rest
    /// spacing needs more, the plugin warns and fills it more coarsely (below rest density).
    pub particle_budget: u32,
    /// What happens at the faces of the box.
    pub boundary: VolumeBoundary,
}

/// How particles behave at the faces of a [`FireVolume`].
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[reflect(Debug, PartialEq, Default)]
pub enum VolumeBoundary {
    /// A particle that leaves through a face comes back through the opposite one with the same
    /// velocity and temperature, and particles near a face are supported by those across it
    /// (paper §3.2.2). For a fire that is the whole world (a test bench), or a tile of a
    /// larger one.
    #[default]
    Periodic,
    /// Open air on every face: a particle that leaves through a face is recycled at the
    /// opposite one, now an inflow, as the room's air: at the ambient temperature and the
    /// velocity of the air around the volume there (at rest in still air, the wind's upwind),
    /// and the air's drag acts only in a sponge along the faces
    /// ([`FireSettings::air_drag`](crate::FireSettings::air_drag)). Support still reaches across
    /// the faces for density and pressure, so the air at a face has the density of the air
    /// inside, but not for heat or momentum: a neighbour across an open face counts as the
    /// room's air at its temperature and exchanges no momentum (an outflow's zero-gradient
    /// condition), and no solid's boundary particles are found across one. The particle count
    /// never changes. For a fire in a room or outdoors: hot air that rises out of the top, or
    /// is blown out of a side, never comes back hot.
    Open,
    /// Open on the axes that are `true`, periodic on the others: for instance open at the top
    /// and bottom and periodic around the sides, for a fire in a long row of them.
    OpenAlong(BVec3),
    /// Each axis's pair of faces chosen on its own (see [`FaceKind`]): for instance walls at
    /// the sides and open at the top and bottom, for a fire in a chimney or a lantern.
    PerAxis {
        /// The faces across x.
        x: FaceKind,
        /// The faces across y.
        y: FaceKind,
        /// The faces across z.
        z: FaceKind,
    },
}

/// What one pair of opposite faces of a [`FireVolume`] does, in [`VolumeBoundary::PerAxis`].
/// Faces come in pairs because air that leaves through an open face is recycled through the
/// opposite one.
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[reflect(Debug, PartialEq, Default)]
pub enum FaceKind {
    /// Air wraps round to the opposite face, as in [`VolumeBoundary::Periodic`].
    #[default]
    Periodic,
    /// Open air, as in [`VolumeBoundary::Open`].
    Open,
    /// A solid wall on both faces: a [`FireCollider`](crate::FireCollider) slab one kernel
    /// support thick just inside each face (so the air fills the box less that), with the
    /// same density, push and no-entry as any collider. For a fire in a fireplace, a lantern
    /// or a sealed box. The two slabs count towards
    /// [`MAX_FIRE_COLLIDERS`](crate::MAX_FIRE_COLLIDERS).
    Wall,
}

impl VolumeBoundary {
    /// Each axis's pair of faces.
    pub fn face_kinds(&self) -> [FaceKind; 3] {
        let from_open = |open: BVec3| {
            <[bool; 3]>::from(open).map(|o| {
                if o {
                    FaceKind::Open
                } else {
                    FaceKind::Periodic
                }
            })
        };
        match *self {
            VolumeBoundary::Periodic => from_open(BVec3::FALSE),
            VolumeBoundary::Open => from_open(BVec3::TRUE),
            VolumeBoundary::OpenAlong(axes) => from_open(axes),
            VolumeBoundary::PerAxis { x, y, z } => [x, y, z],
        }
    }

    /// The axes whose faces are open.
    pub fn open_axes(&self) -> BVec3 {
        BVec3::from(self.face_kinds().map(|k| k == FaceKind::Open))
    }

    /// The axes whose faces are walls.
    pub fn wall_axes(&self) -> BVec3 {
        BVec3::from(self.face_kinds().map(|k| k == FaceKind::Wall))
    }

    /// The simulation domain of a box of `size` with these faces.
    pub fn domain(&self, size: Vec3) -> Domain {
        Domain::periodic(size).with_open_faces(self.open_axes())
    }
}

impl FireVolume {
    /// A periodic volume of the given full extents holding at most `particle_budget` particles.
    pub fn new(size: Vec3, particle_budget: u32) -> Self {
        Self {
            size,
            particle_budget,
            boundary: VolumeBoundary::Periodic,
        }
    }

    /// The largest cube, a whole number of rest spacings wide, that holds at most
    /// [`FireSettings::particle_count`] particles at rest density.
    pub fn for_settings(settings: &FireSettings) -> Self {
        let across = (settings.particle_count as f32).cbrt().floor().max(1.0);
        Self::new(
            Vec3::splat(across * settings.rest_spacing()),
            settings.particle_count,
        )
    }

    /// The domain of one of the paper's test benches (see [`TestBench::volume_size`]).
    pub fn for_bench(bench: TestBench) -> Self {
        Self::new(bench.volume_size(), bench.settings().particle_count)
    }

    /// Sets the boundary behaviour.
    pub fn with_boundary(mut self, boundary: VolumeBoundary) -> Self {
        self.boundary = boundary;
        self
    }

    /// The volume as the simulation sees it at `transform`: its [`size`](Self::size) in world
    /// units, times the magnitude of the transform's scale on each axis.
    pub fn in_world(&self, transform: &GlobalTransform) -> FireVolume {
        FireVolume {
            size: self.size * transform.scale().abs(),
            ..self.clone()
        }
    }

    /// Checks the volume against the settings it will run with: a finite, positive size at
    /// least two kernel supports wide on every axis (so that a particle never meets two
    /// periodic images of one neighbour), and [`MIN_AIR_BETWEEN_WALLS`] supports wider on a
    /// walled axis (so that air is left between its walls), a budget of 1 to
    /// [`MAX_PARTICLES_PER_VOLUME`] particles, and at most [`MAX_GRID_CELLS`] neighbour-grid
    /// cells, so that no volume can ask for unbounded memory.
    pub fn validate(&self, settings: &FireSettings) -> Result<(), ConfigError> {
        const OWNER: &str = "FireVolume";
        let min = 2.0 * settings.kernel_support();
        for (field, v) in ["size.x", "size.y", "size.z"]
            .into_iter()
            .zip(self.size.to_array())
        {
            check(OWNER, field, v, Rule::Positive)?;
            check(OWNER, field, v, Rule::Range(min, f32::MAX))?;
        }
        // Compared as integers: 2²⁴ + 1 is 2²⁴ as an f32.
        if !(1..=MAX_PARTICLES_PER_VOLUME).contains(&self.particle_budget) {
            return Err(ConfigError {
                owner: OWNER,
                field: "particle_budget",
                value: self.particle_budget.into(),
                problem: ConfigProblem::OutOfRange {
                    min: 1.0,
                    max: MAX_PARTICLES_PER_VOLUME as f32,
                },
            });
        }
        // A walled axis loses a support-thick slab at each face; what is left must hold air.
        let walled = min + MIN_AIR_BETWEEN_WALLS * settings.kernel_support();
        for axis in (0..3).filter(|&a| self.boundary.wall_axes().test(a)) {
            check(
                OWNER,
                ["size.x", "size.y", "size.z"][axis],
                self.size[axis],
                Rule::Range(walled, f32::MAX),
            )?;
        }
        let cells = (self.size / settings.kernel_support()).floor();
        let count = cells.x as f64 * cells.y as f64 * cells.z as f64;
        if count > MAX_GRID_CELLS as f64 {
            // Name the longest axis: it is the one to shorten.
            let axis = self.size.max_position();
            return Err(ConfigError {
                owner: OWNER,
                field: ["size.x", "size.y", "size.z"][axis],
                value: self.size[axis].into(),
                problem: ConfigProblem::ExceedsLimit {
                    what: "neighbour-grid cells",
                    needed: count as f32,
                    limit: MAX_GRID_CELLS as f32,
                },
            });
        }
        Ok(())
    }
}

/// The largest cosine between two axes of a volume's transform that still counts as square:
/// well past the rounding of a transform propagated down a hierarchy, well short of a shear
/// anyone would make.
const MAX_AXIS_COSINE: f32 = 1.0e-3;

/// Checks that a volume's transform is finite, so that nothing it places (gravity in its frame,
/// its heat boxes, its stats) can be NaN, and does not shear: the volume's frame is its
/// rotation ([`simulation_frame`]), which a sheared matrix does not have.
pub fn check_volume_transform(transform: &GlobalTransform) -> Result<(), ConfigError> {
    const OWNER: &str = "FireVolume's GlobalTransform";
    let axes = transform.affine().matrix3;
    let [x, y, z] =
        [axes.x_axis, axes.y_axis, axes.z_axis].map(|a| Vec3::from(a).normalize_or_zero());
    let cosine = x.dot(y).abs().max(y.dot(z).abs()).max(z.dot(x).abs());
    if cosine > MAX_AXIS_COSINE {
        return Err(ConfigError {
            owner: OWNER,
            field: "matrix",
            value: cosine.into(),
            problem: ConfigProblem::Sheared,
        });
    }
    let (scale, rotation, translation) = transform.to_scale_rotation_translation();
    check_vec(
        OWNER,
        ["translation.x", "translation.y", "translation.z"],
        translation,
        Rule::Finite,
    )?;
    check_vec(
        OWNER,
        ["scale.x", "scale.y", "scale.z"],
        scale,
        Rule::Finite,
    )?;
    check_vec(
        OWNER,
        ["rotation.x", "rotation.y", "rotation.z"],
        rotation.xyz(),
        Rule::Finite,
    )?;
    check(OWNER, "rotation.w", rotation.w, Rule::Finite)
}

/// The frame a volume at `transform` is simulated in, to world space: the transform's rotation
/// and translation, without its scale (the simulation works in world units; see
/// [`FireVolume::in_world`]).
pub fn simulation_frame(transform: &GlobalTransform) -> Affine3A {
    let (_, rotation, translation) = transform.to_scale_rotation_translation();
    Affine3A::from_rotation_translation(rotation, translation)
}

/// What the simulation reports about the flame in a [`FireVolume`]: the particles hotter than
/// [`FireSettings::flame_threshold`]. Positions are in world space.
///
/// Added with every volume and updated in [`FireSystems::Stats`](crate::FireSystems::Stats)
/// each frame; gameplay reads it (is the candle lit, where is the flame's tip) and so do tests.
#[derive(Component, Reflect, Clone, Copy, Debug, Default, PartialEq)]
#[reflect(Component, Debug, PartialEq, Default)]
pub struct FireStats {
    /// Particles the volume simulates.
    pub particles: u32,
    /// Particles above the flame threshold.
    pub flame_particles: u32,
    /// Mean position of the flame particles (zero when there are none).
    pub centroid: Vec3,
    /// World-space bounding box of the flame particles, lower corner (zero when unlit).
    pub min: Vec3,
    /// World-space bounding box of the flame particles, upper corner (zero when unlit).
    pub max: Vec3,
    /// Highest particle temperature in the volume, °C.
    pub max_temperature: f32,
    /// Heat the volume's burning releases, W, over the last
    /// [`HEAT_RELEASE_TIME`](crate::sim::combustion::HEAT_RELEASE_TIME) (every step of a
    /// 60 fps frame, the same mean at any frame rate): what its
    /// [`FuelSource`](crate::FuelSource)s' fuel gives as it burns. Heat sources hold their
    /// boxes hot and release none.
    pub heat_release_rate: f32,
    /// Unburnt fuel vapour in the volume, kg.
    pub fuel_mass: f32,
    /// Smoke in the volume, kg: soot and condensed vapour.
    pub smoke_mass: f32,
    /// The gas in each of the volume's first
    /// [`MEASURED_SOURCES`](crate::sim::MEASURED_SOURCES) source boxes
    /// ([`FireVolumeInputs::sources`](crate::FireVolumeInputs::sources)): its fuel sources',
    /// in the order of [`FireVolumeInputs::fuel_sources`](crate::FireVolumeInputs::fuel_sources),
    /// then its heat sources'. What the wicks feel of their flames.
    pub source_gas: [crate::sim::SourceGas; crate::sim::MEASURED_SOURCES],
    /// The fastest any two neighbouring particles closed on each other in the last step,
    /// `max(0, −(u_i − u_j) · r̂_ij)`, m/s (pairs across an open face not counted): with
    /// [`max_acceleration`](Self::max_acceleration), what the next frame's step follows
    /// ([`TimeStepControl::FollowFlow`](crate::TimeStepControl::FollowFlow)). A uniform drift
    /// closes nothing, so a wind leaves it as it is. On the GPU it is measured over the
    /// neighbour lists of the frame's last substep: on a device too small for every list, the
    /// particles whose list overflowed are left out.
    pub max_closing_speed: f32,
    /// The largest acceleration of any particle in the last step, m/s²: pressure, viscosity,
    /// buoyancy and every push together, before drag and the speed limit.
    pub max_acceleration: f32,
}

impl FireStats {
    /// Whether any particle is flame.
    pub fn is_lit(&self) -> bool {
        self.flame_particles > 0
    }

    /// Extents of the flame's bounding box.
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }
}

impl FireStats {
    /// World-space statistics from a [`FlameSummary`](crate::sim::FlameSummary) in the
    /// [`simulation_frame`] `world_from_sim` of a volume with `particles` particles.
    pub fn from_summary(
        summary: &crate::sim::FlameSummary,
        particles: u32,
        world_from_sim: &Affine3A,
    ) -> Self {
        let (min, max) = if summary.count == 0 {
            (Vec3::ZERO, Vec3::ZERO)
        } else {
            (0..8).fold(
                (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
                |(lo, hi), corner| {
                    let pick = |bit: u32, a: f32, b: f32| if corner & bit == 0 { a } else { b };
                    let local = Vec3::new(
                        pick(1, summary.min.x, summary.max.x),
                        pick(2, summary.min.y, summary.max.y),
                        pick(4, summary.min.z, summary.max.z),
                    );
                    let world = world_from_sim.transform_point3(local);
                    (lo.min(world), hi.max(world))
                },
            )
        };
        Self {
            particles,
            flame_particles: summary.count,
            centroid: if summary.count == 0 {
                Vec3::ZERO
            } else {
                world_from_sim.transform_point3(summary.centroid)
            },
            min,
            max,
            max_temperature: summary.max_temperature,
            heat_release_rate: summary.heat_release,
            fuel_mass: summary.fuel_mass,
            smoke_mass: summary.smoke_mass,
            source_gas: summary.sources,
            max_closing_speed: summary.max_closing_speed,
            max_acceleration: summary.max_acceleration,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_huge_volume_or_budget_is_refused_with_the_limit_it_passes() {
        let settings = FireSettings::default();
        let huge = FireVolume::new(Vec3::new(1.0e6, 10.0, 10.0), 1000);
        let error = huge.validate(&settings).unwrap_err();
        assert_eq!(error.field, "size.x");
        assert!(
            matches!(error.problem, ConfigProblem::ExceedsLimit { limit, .. } if limit == MAX_GRID_CELLS as f32),
            "{error}"
        );
        let error = FireVolume::new(Vec3::splat(10.0), u32::MAX)
            .validate(&settings)
            .unwrap_err();
        assert_eq!(error.field, "particle_budget");
        // One past the limit, which an f32 cannot tell from the limit itself.
        let error = FireVolume::new(Vec3::splat(10.0), MAX_PARTICLES_PER_VOLUME + 1)
            .validate(&settings)
            .unwrap_err();
        assert_eq!(error.field, "particle_budget");
        assert!(error.to_string().contains("16777217"), "{error}");
        assert_eq!(
            FireVolume::new(Vec3::splat(10.0), MAX_PARTICLES_PER_VOLUME).validate(&settings),
            Ok(())
        );
        // Filling a box far larger than any integer count of cells does not overflow: the
        // lattice is coarsened to the budget.
        let domain = crate::sim::grid::Domain::periodic(Vec3::splat(1.0e12));
        let (positions, spacing) = crate::sim::lattice_fill(&domain, 1.0e-3, 1000);
        assert!(positions.len() <= 1000 && spacing.x > 1.0e9, "{spacing}");
    }

    #[test]
    fn walls_that_leave_no_room_for_air_are_refused() {
        let settings = FireSettings::default();
        let support = settings.kernel_support();
        let walled = VolumeBoundary::PerAxis {
            x: FaceKind::Wall,
            y: FaceKind::Periodic,
            z: FaceKind::Periodic,
        };
        // 2.5 supports across: wide enough for a periodic axis, but the two wall slabs, a
        // support each, leave half a support of air.
        let narrow = FireVolume::new(Vec3::new(2.5, 4.0, 4.0) * support, 10_000);
        assert_eq!(narrow.validate(&settings), Ok(()));
        let error = narrow
            .clone()
            .with_boundary(walled)
            .validate(&settings)
            .unwrap_err();
        assert_eq!(error.field, "size.x", "{error}");
        let roomy = FireVolume::new(Vec3::new(3.5, 4.0, 4.0) * support, 10_000);
        assert_eq!(roomy.with_boundary(walled).validate(&settings), Ok(()));
    }

    #[test]
    fn a_sheared_transform_is_refused_and_a_rotated_scaled_one_is_not() {
        let turned = GlobalTransform::from(
            Transform::from_rotation(Quat::from_rotation_z(0.7))
                .with_scale(Vec3::new(2.0, 1.0, 3.0)),
        );
        assert_eq!(check_volume_transform(&turned), Ok(()));
        // A parent's non-uniform scale over a child's turn: the child's axes are not square.
        let sheared = GlobalTransform::from(Transform::from_scale(Vec3::new(2.0, 1.0, 1.0)))
            * GlobalTransform::from(Transform::from_rotation(Quat::from_rotation_z(0.7)));
        let error = check_volume_transform(&sheared).unwrap_err();
        assert_eq!(
            (error.field, error.problem),
            ("matrix", ConfigProblem::Sheared)
        );
    }
}
