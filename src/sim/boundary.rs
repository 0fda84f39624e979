//! Rigid boundaries: the solids a volume's air flows around, and the boundary particles that
//! stand in for them in the SPH sums.
//!
//! A [`SolidCollider`] is a rounded box in the volume's frame (a box, a sphere or a capsule),
//! with the rigid motion it moves by. [`SolidBoundary::sample`] fills the solid's skin, every
//! point inside it within one kernel support of its surface, with particles on a lattice of
//! the fluid's own spacing. Following Akinci et al. (2012), "Versatile rigid–fluid coupling
//! for incompressible SPH", a boundary particle adds to the density of the air beside it and
//! pushes it away with the pressure the air itself has (pressure mirroring), so air next to a
//! wall sees the same full neighbourhood as air away from it: no gap and no sticking. Akinci
//! weights each particle by `ψ = ρ₀ / Σ_k w_bk` to even out an irregular sampling of a
//! surface; the skin here is a lattice of the fluid's spacing, where that weight is the fluid
//! particle's own mass, so every boundary particle simply weighs `m`. Overlapping solids are
//! sampled once: a point inside an earlier collider is left to that one.
//!
//! Pressure alone cannot stop air that moves fast enough to skip the skin in one step, so
//! after each step [`SolidCollider::resolve`] moves any air inside a solid back to its surface
//! and takes away its velocity into it, relative to the solid's own.

use super::grid::{Domain, UniformGrid};
use glam::{Affine3A, Vec3};

/// A rigid solid in a volume's frame: a box of `half_extents` rounded out by `radius` (a box
/// when the radius is 0, a sphere when the extents are, a capsule when two of them are),
/// moving rigidly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolidCollider {
    /// Maps volume-local positions into the solid's frame, where its shape is centred on the
    /// origin and axis-aligned. Rotation and translation only.
    pub volume_to_collider: Affine3A,
    /// Half the extents of the shape's box.
    pub half_extents: Vec3,
    /// How far the box is rounded out.
    pub radius: f32,
    /// Velocity of the solid's centre, in the volume's frame, m/s.
    pub velocity: Vec3,
    /// Angular velocity about its centre, in the volume's frame, rad/s.
    pub angular_velocity: Vec3,
    /// The temperature its surface holds the air beside it to, °C, if heat conducts between
    /// them; `None` for a solid that neither takes nor gives heat.
    pub temperature: Option<f32>,
}

impl SolidCollider {
    /// A solid at rest, neither taking nor giving heat.
    pub fn at_rest(volume_to_collider: Affine3A, half_extents: Vec3, radius: f32) -> Self {
        Self {
            volume_to_collider,
            half_extents,
            radius,
            velocity: Vec3::ZERO,
            angular_velocity: Vec3::ZERO,
            temperature: None,
        }
    }

    /// The solid's centre in the volume's frame.
    pub fn centre(&self) -> Vec3 {
        self.volume_to_collider.inverse().translation.into()
    }

    /// Signed distance from the volume-local point `p` to the surface: negative inside.
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        rounded_box_distance(
            self.volume_to_collider.transform_point3(p),
            self.half_extents,
            self.radius,
        )
    }

    /// The outward unit normal of the surface nearest `p` (the distance's gradient), in the
    /// volume's frame.
    pub fn normal(&self, p: Vec3) -> Vec3 {
        let local = self.volume_to_collider.transform_point3(p);
        let q = local.abs() - self.half_extents;
        let outside = q.max(Vec3::ZERO);
        let n = if outside.length_squared() > 0.0 {
            outside.normalize() * local.signum()
        } else {
            // Inside the box: out through the nearest face.
            let axis = if q.x >= q.y && q.x >= q.z {
                Vec3::X
            } else if q.y >= q.z {
                Vec3::Y
            } else {
                Vec3::Z
            };
            axis * local.signum()
        };
        self.volume_to_collider.matrix3.transpose() * n
    }

    /// The velocity of the solid's material at `p`.
    pub fn velocity_at(&self, p: Vec3) -> Vec3 {
        self.velocity + self.angular_velocity.cross(p - self.centre())
    }

    /// Air at `x` moving at `u`, after the solid: moved out to its surface if it is inside,
    /// and without its velocity into the solid, relative to the solid's own, if it was.
    pub fn resolve(&self, x: Vec3, u: Vec3) -> (Vec3, Vec3) {
        let d = self.signed_distance(x);
        if d >= 0.0 {
            return (x, u);
        }
        let n = self.normal(x);
        let x = x - n * d;
        let into = (u - self.velocity_at(x)).dot(n);
        (x, if into < 0.0 { u - n * into } else { u })
    }

    /// The box, in the solid's frame, that holds all of it.
    fn local_bounds(&self) -> Vec3 {
        self.half_extents + Vec3::splat(self.radius)
    }

    /// The corners, in the solid's frame, of the axis-aligned box that holds a volume's box
    /// of `size` (centred on the volume's origin).
    fn box_in_own_frame(&self, size: Vec3) -> (Vec3, Vec3) {
        let half = size * 0.5;
        (0..8).fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), corner| {
                let c = Vec3::select(
                    glam::BVec3::new(corner & 1 != 0, corner & 2 != 0, corner & 4 != 0),
                    half,
                    -half,
                );
                let local = self.volume_to_collider.transform_point3(c);
                (lo.min(local), hi.max(local))
            },
        )
    }

    /// Whether any of the solid lies within `margin` of a volume's box of `size`: exact for a
    /// solid turned with the volume, and never false where it does reach.
    pub fn reaches(&self, size: Vec3, margin: f32) -> bool {
        let (lo, hi) = self.box_in_own_frame(size);
        let bounds = self.local_bounds() + margin;
        (lo.cmplt(bounds) & hi.cmpgt(-bounds)).all()
    }
}

/// `values` taken in `order`.
fn in_order<T: Copy>(values: &[T], order: &[u32]) -> Vec<T> {
    order.iter().map(|&i| values[i as usize]).collect()
}

/// Signed distance from `p` to a box of `half_extents` centred on the origin, rounded out by
/// `radius`.
pub fn rounded_box_distance(p: Vec3, half_extents: Vec3, radius: f32) -> f32 {
    let q = p.abs() - half_extents;
    q.max(Vec3::ZERO).length() + q.max_element().min(0.0) - radius
}

/// The boundary particles of a volume's solids, in cell order of the volume's grid, and the
/// solids themselves. Built once when the solids change, read by every step.
#[derive(Clone, Debug)]
pub struct SolidBoundary {
    /// The solids, in the order they were sampled.
    pub colliders: Vec<SolidCollider>,
    /// Boundary particle positions, volume-local, inside the domain.
    pub positions: Vec<Vec3>,
    /// Their velocities: their solid's, where they are.
    pub velocities: Vec<Vec3>,
    /// Their temperatures (their solid's, or ambient where it does not conduct).
    pub temperatures: Vec<f32>,
    /// Whether heat conducts between each and the air.
    pub conducts: Vec<bool>,
    /// How many colliders were left unsampled because their skin would have taken the
    /// boundary past its particle limit (see [`sample`](Self::sample)).
    pub skipped: usize,
    grid: UniformGrid,
}

impl SolidBoundary {
    /// Samples the skin of each solid (the points inside it within `support` of its surface)
    /// on a lattice of `spacing` in its own frame, keeping the points inside `domain` and not
    /// inside an earlier solid; a solid that does not conduct gives its particles
    /// `ambient_temperature`. The particles are sorted into the cells of the grid the fluid
    /// uses, a grid of cells at least `support` wide. A collider whose lattice near the domain
    /// would take the boundary past `max_particles` is left out (and counted in
    /// [`skipped`](Self::skipped)), so no collider can ask for unbounded memory.
    pub fn sample(
        domain: Domain,
        support: f32,
        spacing: f32,
        colliders: &[SolidCollider],
        ambient_temperature: f32,
        max_particles: usize,
    ) -> Self {
        let mut skipped = 0;
        let half = domain.size * 0.5;
        let mut positions = Vec::new();
        let mut owners = Vec::new();
        for (k, collider) in colliders.iter().enumerate() {
            let bounds = collider.local_bounds();
            // Whole lattice cells across the shape, so its faces lie half a cell outside the
            // outermost particles, as a fluid lattice's would.
            let counts = (2.0 * bounds / spacing).round().max(Vec3::ONE);
            let step = 2.0 * bounds / counts;
            // Only the part of the lattice near the domain: a wall may be far larger.
            let to_volume = collider.volume_to_collider.inverse();
            let (lo, hi) = collider.box_in_own_frame(domain.size);
            let first = ((lo - support + bounds) / step - 0.5)
                .floor()
                .max(Vec3::ZERO);
            let last = ((hi + support + bounds) / step - 0.5)
                .ceil()
                .min(counts - 1.0);
            if first.cmpgt(last).any() {
                continue;
            }
            // Counted in f64 before a single point is made: a huge collider at a fine spacing
            // has more lattice points than memory holds.
            let points = (last - first + 1.0).as_dvec3().element_product();
            if !points.is_finite() || positions.len() as f64 + points > max_particles as f64 {
                skipped += 1;
                continue;
            }
            let (first, last) = (first.as_uvec3(), last.as_uvec3());
            for z in first.z..=last.z {
                for y in first.y..=last.y {
                    for x in first.x..=last.x {
                        let cell = glam::UVec3::new(x, y, z).as_vec3();
                        let local = -bounds + (cell + 0.5) * step;
                        let d = rounded_box_distance(local, collider.half_extents, collider.radius);
                        if d > 0.0 || d <= -support {
                            continue;
                        }
                        let p = to_volume.transform_point3(local);
                        if p.cmplt(-half).any() || p.cmpge(half).any() {
                            continue;
                        }
                        if colliders[..k].iter().any(|c| c.signed_distance(p) < 0.0) {
                            continue;
                        }
                        positions.push(p);
                        owners.push(k);
                    }
                }
            }
        }
        let unsorted = Self {
            colliders: colliders.to_vec(),
            velocities: positions
                .iter()
                .zip(&owners)
                .map(|(&p, &k)| colliders[k].velocity_at(p))
                .collect(),
            temperatures: owners
                .iter()
                .map(|&k| colliders[k].temperature.unwrap_or(ambient_temperature))
                .collect(),
            conducts: owners
                .iter()
                .map(|&k| colliders[k].temperature.is_some())
                .collect(),
            positions,
            skipped,
            grid: UniformGrid::new(domain, support).without_images_across_open_faces(),
        };
        unsorted.sorted_into(unsorted.grid.clone())
    }

    /// The same boundary particles sorted into the cells of `grid` instead, for a solver whose
    /// grid is not the one they were sampled on (the GPU's cells are half a support wide).
    pub fn sorted_into(&self, mut grid: UniformGrid) -> Self {
        // Sorted into cell order, then gridded again: the grid's ranges now index the
        // particles themselves, as the GPU reads them.
        grid.build(&self.positions);
        let order = grid.sorted_indices();
        let positions = in_order(&self.positions, order);
        let velocities = in_order(&self.velocities, order);
        let temperatures = in_order(&self.temperatures, order);
        let conducts = in_order(&self.conducts, order);
        grid.build(&positions);
        Self {
            colliders: self.colliders.clone(),
            positions,
            velocities,
            temperatures,
            conducts,
            skipped: self.skipped,
            grid,
        }
    }

    /// Number of boundary particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The grid the particles are sorted into: cell `c` holds particles
    /// `cell_start[c]..cell_start[c + 1]`, in the order of [`positions`](Self::positions).
    pub fn grid(&self) -> &UniformGrid {
        &self.grid
    }

    /// Whether `p` lies inside any of the solids.
    pub fn covers(&self, p: Vec3) -> bool {
        self.colliders.iter().any(|c| c.signed_distance(p) < 0.0)
    }

    /// Moves air at `x` moving at `u` out of every solid (see [`SolidCollider::resolve`]).
    pub fn resolve(&self, x: Vec3, u: Vec3) -> (Vec3, Vec3) {
        self.colliders
            .iter()
            .fold((x, u), |(x, u), c| c.resolve(x, u))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn turned(translation: Vec3, angle: f32) -> Affine3A {
        Affine3A::from_rotation_translation(glam::Quat::from_rotation_z(angle), translation)
            .inverse()
    }

    #[test]
    fn distance_and_normal_of_each_shape_match_geometry_and_finite_differences() {
        let sphere = SolidCollider::at_rest(turned(Vec3::new(1.0, 0.0, 0.0), 0.0), Vec3::ZERO, 0.5);
        assert!((sphere.signed_distance(Vec3::new(2.0, 0.0, 0.0)) - 0.5).abs() < 1e-6);
        assert!((sphere.signed_distance(Vec3::new(1.0, 0.2, 0.0)) + 0.3).abs() < 1e-6);
        // A capsule along y: 0.4 long between its caps' centres, radius 0.1.
        let capsule = SolidCollider::at_rest(Affine3A::IDENTITY, Vec3::new(0.0, 0.2, 0.0), 0.1);
        assert!((capsule.signed_distance(Vec3::new(0.0, 0.5, 0.0)) - 0.2).abs() < 1e-6);
        assert!((capsule.signed_distance(Vec3::new(0.3, 0.1, 0.0)) - 0.2).abs() < 1e-6);
        // A box turned 30° about z.
        let cube = SolidCollider::at_rest(
            turned(Vec3::new(0.0, 1.0, 0.0), std::f32::consts::FRAC_PI_6),
            Vec3::new(0.5, 0.25, 0.3),
            0.0,
        );
        let h = 1e-3;
        for shape in [sphere, capsule, cube] {
            for p in [
                Vec3::new(0.7, 0.3, 0.1),
                Vec3::new(1.2, 1.1, -0.2),
                Vec3::new(-0.3, 0.9, 0.05),
                Vec3::new(1.1, 0.05, 0.02),
            ] {
                let fd = Vec3::new(
                    shape.signed_distance(p + Vec3::X * h) - shape.signed_distance(p - Vec3::X * h),
                    shape.signed_distance(p + Vec3::Y * h) - shape.signed_distance(p - Vec3::Y * h),
                    shape.signed_distance(p + Vec3::Z * h) - shape.signed_distance(p - Vec3::Z * h),
                ) / (2.0 * h);
                let n = shape.normal(p);
                assert!((n - fd).length() < 2e-2, "{shape:?} at {p}: {n} vs {fd}");
            }
        }
    }

    #[test]
    fn resolve_moves_air_out_and_stops_it_going_in_relative_to_a_moving_solid() {
        let mut wall = SolidCollider::at_rest(Affine3A::IDENTITY, Vec3::new(0.1, 1.0, 1.0), 0.0);
        // Still air outside is left alone.
        let outside = (Vec3::new(0.2, 0.0, 0.0), Vec3::new(-1.0, 0.5, 0.0));
        assert_eq!(wall.resolve(outside.0, outside.1), outside);
        // Air inside, moving in: back on the nearest face, with only its tangential motion.
        let (x, u) = wall.resolve(Vec3::new(0.08, 0.3, 0.0), Vec3::new(-1.0, 0.5, 0.0));
        assert!((x - Vec3::new(0.1, 0.3, 0.0)).length() < 1e-6, "{x}");
        assert!((u - Vec3::new(0.0, 0.5, 0.0)).length() < 1e-6, "{u}");
        // The wall advancing at 2 m/s along +x carries the air with it.
        wall.velocity = Vec3::new(2.0, 0.0, 0.0);
        let (_, u) = wall.resolve(Vec3::new(0.08, 0.3, 0.0), Vec3::new(-1.0, 0.5, 0.0));
        assert!((u - Vec3::new(2.0, 0.5, 0.0)).length() < 1e-6, "{u}");
        // A spinning disc's rim moves at ω r.
        let mut disc = SolidCollider::at_rest(Affine3A::IDENTITY, Vec3::ZERO, 1.0);
        disc.angular_velocity = Vec3::Z * 3.0;
        assert!((disc.velocity_at(Vec3::X) - Vec3::Y * 3.0).length() < 1e-6);
    }

    #[test]
    fn a_wall_is_sampled_in_its_skin_on_the_fluid_lattice_and_overlaps_once() {
        let domain = Domain::periodic(Vec3::splat(4.0));
        let (spacing, support) = (0.2, 0.48);
        // A slab 0.8 thick across the box's bottom.
        let floor = SolidCollider::at_rest(
            Affine3A::from_translation(Vec3::new(0.0, 1.6, 0.0)),
            Vec3::new(2.0, 0.4, 2.0),
            0.0,
        );
        let one = SolidBoundary::sample(domain, support, spacing, &[floor], 25.0, 1 << 20);
        // 20 × 20 particles a layer, in four layers 0.1 and 0.3 from the slab's faces, all
        // inside the skin.
        assert_eq!(one.len(), 20 * 20 * 2 * 2);
        assert!(one.positions.iter().all(|p| {
            let from_centre = (p.y + 1.6).abs();
            (from_centre - 0.3).abs() < 1e-4 || (from_centre - 0.1).abs() < 1e-4
        }));
        // The same slab twice is sampled once.
        let twice = SolidBoundary::sample(domain, support, spacing, &[floor, floor], 25.0, 1 << 20);
        assert_eq!(twice.len(), one.len());
        // Sorted by cell, and each cell's range holds exactly its particles: on the grid they
        // were sampled on, and sorted again into one of cells half as wide.
        let in_cell_order = |boundary: &SolidBoundary| {
            let grid = boundary.grid();
            (0..grid.cells().element_product()).all(|c| {
                grid.cell_particles(c)
                    .iter()
                    .all(|&i| grid.cell_of(boundary.positions[i as usize]) == c)
            })
        };
        assert!(in_cell_order(&one));
        let finer = one.sorted_into(UniformGrid::new(domain, 0.5 * support));
        assert_eq!(finer.grid().cells(), 2 * one.grid().cells());
        assert!(in_cell_order(&finer));
        assert_ne!(finer.positions, one.positions, "the order changed");
        // Each particle keeps its own velocity: a spinning slab's varies from one to the next.
        let mut spinning = floor;
        spinning.angular_velocity = Vec3::Y * 2.0;
        spinning.temperature = Some(300.0);
        let spun = SolidBoundary::sample(domain, support, spacing, &[spinning], 25.0, 1 << 20)
            .sorted_into(UniformGrid::new(domain, 0.5 * support));
        assert_eq!(spun.len(), one.len());
        assert!((0..spun.len()).all(|i| {
            spun.velocities[i] == spinning.velocity_at(spun.positions[i])
                && spun.temperatures[i] == 300.0
                && spun.conducts[i]
        }));
        assert!(one.conducts.iter().all(|c| !c));
        // Past the particle limit the collider is left out, and counted.
        let capped = SolidBoundary::sample(domain, support, spacing, &[floor], 25.0, 1000);
        assert_eq!((capped.len(), capped.skipped), (0, 1));
        assert!(one.temperatures.iter().all(|&t| t == 25.0));
    }

    #[test]
    fn boundary_particles_give_the_air_beside_a_solid_the_density_it_lacks() {
        use crate::sim::kernel::SmoothingKernel;
        use crate::sim::{FireSolver, Particles, lattice_fill};
        let settings = crate::FireSettings::default();
        let kernel = settings.kernel();
        let params = settings.sph_params(Vec3::ZERO, Vec3::ZERO);
        let domain = Domain::periodic(Vec3::splat(6.0));
        let spacing = settings.rest_spacing();
        for (half_extents, radius) in [
            (Vec3::new(3.0, 0.6, 3.0), 0.0),
            (Vec3::ZERO, 1.0),
            (Vec3::new(0.0, 0.8, 0.0), 0.6),
        ] {
            let solid = SolidCollider::at_rest(Affine3A::IDENTITY, half_extents, radius);
            let boundary =
                SolidBoundary::sample(domain, kernel.support(), spacing, &[solid], 25.0, 1 << 20);
            let (mut positions, _) = lattice_fill(&domain, spacing, 4000);
            positions.retain(|&p| !boundary.covers(p));
            let densities = |with_boundary: bool| {
                let mut solver =
                    FireSolver::new(domain, Particles::at_rest(positions.clone(), 25.0));
                if with_boundary {
                    solver.set_boundary(Some(std::sync::Arc::new(boundary.clone())));
                }
                solver.find_neighbors(kernel.support());
                solver.compute_density_pressure(&params, &kernel);
                let p = solver.particles();
                let layer = |lo: f32, hi: f32| {
                    let d: Vec<f32> = (0..p.len())
                        .filter(|&i| (lo..hi).contains(&solid.signed_distance(p.positions[i])))
                        .map(|i| p.densities[i])
                        .collect();
                    (d.iter().sum::<f32>() / d.len() as f32, d.len())
                };
                (layer(0.0, spacing), layer(3.0 * spacing, f32::INFINITY))
            };
            let ((bare, n), (away, _)) = densities(false);
            let ((walled, _), _) = densities(true);
            println!(
                "{half_extents} {radius}: {n} beside, {bare:.3} bare, {walled:.3} with its boundary, {away:.3} away"
            );
            assert!(n > 20);
            assert!(
                bare < 0.9 * away,
                "without its boundary the air thins: {bare} {away}"
            );
            assert!(
                (walled / away - 1.0).abs() < 0.05,
                "{walled} against {away}"
            );
        }
    }
}
