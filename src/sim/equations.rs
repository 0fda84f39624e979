//! The paper's equations, one function each, over a particle's [`Neighbor`] list.
//!
//! Kept separate from the time stepping so each can be tested on a configuration whose
//! answer can be worked out by hand. Temperatures are in degrees Celsius, as in the paper;
//! [`buoyancy_acceleration`] converts to kelvin where it divides by temperature.

use super::grid::Neighbor;
use super::kernel::SmoothingKernel;
use glam::Vec3;

/// Absolute zero in degrees Celsius.
pub const ABSOLUTE_ZERO_CELSIUS: f32 = -273.15;

/// Eq. (8): `ρ_i = m Σ_j w(|x_i − x_j|)`, the particle itself included.
pub fn density(mass: f32, kernel: &impl SmoothingKernel, neighbors: &[Neighbor]) -> f32 {
    mass * neighbors
        .iter()
        .map(|n| kernel.value(n.distance))
        .sum::<f32>()
}

/// Eq. (9): `p_i = k(ρ_i − ρ_0)`.
pub fn pressure(stiffness: f32, density: f32, rest_density: f32) -> f32 {
    stiffness * (density - rest_density)
}

/// Eq. (10), as the acceleration it causes:
/// `−∇p_i/ρ_i = −m Σ_j (p_i/ρ_i² + p_j/ρ_j²) ∇w(x_i − x_j)`.
pub fn pressure_acceleration(
    mass: f32,
    kernel: &impl SmoothingKernel,
    i: usize,
    neighbors: &[Neighbor],
    densities: &[f32],
    pressures: &[f32],
) -> Vec3 {
    let own = pressures[i] / (densities[i] * densities[i]);
    -mass
        * neighbors
            .iter()
            .map(|n| {
                let j = n.index as usize;
                (own + pressures[j] / (densities[j] * densities[j])) * kernel.gradient(n.offset)
            })
            .sum::<Vec3>()
}

/// The weights `c_ij ≥ 0` of an SPH Laplacian, `∇²A_i ≈ Σ_j c_ij (A_j − A_i)`, in Morris's
/// (1997) form `c_ij = 2 (m/ρ_j) (−x_ij·∇w_ij) / (|x_ij|² + η²)`, `η = 0.1 s`.
///
/// The paper's eq. (11) uses the kernel's own Laplacian, which for the cubic spline is negative
/// for every `r < s`: close pairs would then push their velocities apart instead of evening
/// them out. Morris's form approximates the same operator (a test checks it on a quadratic
/// field) with weights that are never negative, which also lets the solver apply viscosity
/// without a time-step limit (see [`viscous_velocity`]).
pub fn laplacian_weights<'a>(
    mass: f32,
    kernel: &'a impl SmoothingKernel,
    neighbors: &'a [Neighbor],
    densities: &'a [f32],
) -> impl Iterator<Item = (usize, f32)> + 'a {
    let eta2 = 0.01 * (0.5 * kernel.support()).powi(2);
    neighbors.iter().map(move |n| {
        let j = n.index as usize;
        let radial = -n.distance * kernel.derivative(n.distance);
        (
            j,
            2.0 * mass / densities[j] * radial / (n.distance * n.distance + eta2),
        )
    })
}

/// Eq. (11)'s `∇²u_i` with [`laplacian_weights`].
pub fn velocity_laplacian(
    mass: f32,
    kernel: &impl SmoothingKernel,
    i: usize,
    neighbors: &[Neighbor],
    densities: &[f32],
    velocities: &[Vec3],
) -> Vec3 {
    laplacian_weights(mass, kernel, neighbors, densities)
        .map(|(j, c)| c * (velocities[j] - velocities[i]))
        .sum()
}

/// The velocity after one viscous step of length `dt`, `u_i + dt ν ∇²u_i`, taken implicitly in
/// `u_i` (neighbours held fixed): `(u_i + dtν Σ c_ij u_j) / (1 + dtν Σ c_ij)`.
///
/// For small `dt ν Σ c_ij` this is eq. (11)'s explicit step; for large values (the paper's
/// ν = 80 is far past the explicit limit) it stays a weighted average of the particle's and its
/// neighbours' velocities, so viscosity can never make a velocity grow.
pub fn viscous_velocity(
    mass: f32,
    kernel: &impl SmoothingKernel,
    i: usize,
    neighbors: &[Neighbor],
    densities: &[f32],
    velocities: &[Vec3],
    dt_viscosity: f32,
) -> Vec3 {
    let (weight, weighted) = laplacian_weights(mass, kernel, neighbors, densities)
        .fold((0.0, Vec3::ZERO), |(w, wu), (j, c)| {
            (w + c, wu + c * velocities[j])
        });
    (velocities[i] + dt_viscosity * weighted) / (1.0 + dt_viscosity * weight)
}

/// Eq. (12): the temperature change of one step,
/// `ΔT_i = α m Σ_j (T_j − T_i)/ρ_i · w(|x_i − x_j|)`.
///
/// Because `m Σ_j w_ij / ρ_i = 1`, this moves `T_i` the fraction `α` of the way to the
/// kernel-weighted mean temperature around it: for `0 ≤ α ≤ 1` it can never overshoot.
pub fn temperature_change(
    diffusion: f32,
    mass: f32,
    kernel: &impl SmoothingKernel,
    i: usize,
    neighbors: &[Neighbor],
    density_i: f32,
    temperatures: &[f32],
) -> f32 {
    let t_i = temperatures[i];
    diffusion * mass / density_i
        * neighbors
            .iter()
            .map(|n| (temperatures[n.index as usize] - t_i) * kernel.value(n.distance))
            .sum::<f32>()
}

/// Eqs. (13)–(14): the thermal buoyancy acceleration `(g/m)(T_0 − T)/T`.
///
/// The ratio is taken on absolute temperatures (kelvin): it is the ideal-gas density
/// contrast of hot air, it does not blow up at 0 °C, and a temperature can only be invalid at
/// or below absolute zero. With the paper's 25 °C and 2000 °C the hot-particle value is 87 %
/// of what degrees Celsius give. The division by `m` is the paper's.
pub fn buoyancy_acceleration(
    gravity: Vec3,
    mass: f32,
    ambient_celsius: f32,
    temperature_celsius: f32,
) -> Vec3 {
    let t = temperature_celsius - ABSOLUTE_ZERO_CELSIUS;
    let t0 = ambient_celsius - ABSOLUTE_ZERO_CELSIUS;
    gravity / mass * ((t0 - t) / t)
}

/// Eq. (15): the largest speed the CFL condition allows, `0.4 D / Δt`.
pub fn max_speed(particle_diameter: f32, time_step: f32) -> f32 {
    0.4 * particle_diameter / time_step
}

/// Limits a velocity's magnitude to `max_speed`, keeping its direction.
///
/// Algorithm 1 writes `max(u_new, u_max)`; a clamp is what the CFL condition means.
pub fn clamp_speed(velocity: Vec3, max_speed: f32) -> Vec3 {
    velocity.clamp_length_max(max_speed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::grid::{Domain, NeighborList, UniformGrid};
    use crate::sim::kernel::CubicSpline;
    use std::f32::consts::PI;

    const S: f32 = 0.5;
    const M: f32 = 0.5;

    /// Two particles `r` apart on the x axis; each list includes the particle itself.
    fn pair(r: f32) -> [Vec<Neighbor>; 2] {
        let me = |index| Neighbor {
            index,
            offset: Vec3::ZERO,
            distance: 0.0,
        };
        let other = |index, sign: f32| Neighbor {
            index,
            offset: Vec3::X * r * sign,
            distance: r,
        };
        [vec![me(0), other(1, -1.0)], vec![me(1), other(0, 1.0)]]
    }

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    #[test]
    fn density_of_a_pair_at_one_smoothing_length() {
        let k = CubicSpline::new(S);
        let [n0, _] = pair(S);
        // w(0) = 1/(πs³), w(s) = 1/(4πs³).
        let expected = M * 1.25 / (PI * S * S * S);
        assert!(close(density(M, &k, &n0), expected, 1e-6));
        assert_eq!(pressure(10.0, 9.0, 8.0), 10.0);
        assert_eq!(pressure(10.0, 7.0, 8.0), -10.0);
    }

    #[test]
    fn pressure_pushes_a_compressed_pair_apart_equally() {
        let k = CubicSpline::new(S);
        let neighbors = pair(S);
        let densities = [4.0, 4.0];
        let pressures = [2.0, 2.0];
        let a0 = pressure_acceleration(M, &k, 0, &neighbors[0], &densities, &pressures);
        let a1 = pressure_acceleration(M, &k, 1, &neighbors[1], &densities, &pressures);
        // −m (p/ρ² + p/ρ²) w'(s) x̂ with w'(s) = −3/(4πs⁴): particle 0 (at −x) pushed to −x.
        let expected = -M * (2.0 * 2.0 / 16.0) * 0.75 / (PI * S.powi(4));
        assert!(close(a0.x, expected, 1e-5), "{a0}");
        assert_eq!(a0.y, 0.0);
        assert!((a0 + a1).length() < 1e-5, "equal and opposite");
    }

    #[test]
    fn pressure_forces_conserve_momentum_on_a_random_cloud() {
        let k = CubicSpline::new(S);
        let domain = Domain::periodic(Vec3::splat(3.0));
        let positions: Vec<Vec3> = (0..300)
            .map(|i| {
                let f = |m: u32| ((i * m + 17) % 101) as f32 / 101.0 - 0.5;
                domain.wrap_position(Vec3::new(f(37), f(53), f(71)) * 3.0)
            })
            .collect();
        let mut grid = UniformGrid::new(domain, k.support());
        grid.build(&positions);
        let mut list = NeighborList::default();
        grid.neighbors(&positions, k.support(), &mut list);
        let densities: Vec<f32> = (0..positions.len())
            .map(|i| density(M, &k, list.of(i)))
            .collect();
        let pressures: Vec<f32> = densities.iter().map(|&d| pressure(10.0, d, 8.0)).collect();
        let total: Vec3 = (0..positions.len())
            .map(|i| pressure_acceleration(M, &k, i, list.of(i), &densities, &pressures))
            .sum();
        let scale: f32 = (0..positions.len())
            .map(|i| pressure_acceleration(M, &k, i, list.of(i), &densities, &pressures).length())
            .sum();
        assert!(total.length() < 1e-4 * scale, "net {total} of {scale}");
    }

    /// An interior particle of a cubic lattice with spacing `a`, its neighbours and the
    /// lattice's densities.
    fn lattice(a: f32) -> (Vec<Vec3>, NeighborList, Vec<f32>, usize, CubicSpline) {
        let k = CubicSpline::new(1.2 * a);
        let n = 12;
        let domain = Domain::periodic(Vec3::splat(n as f32 * a));
        let positions: Vec<Vec3> = (0..n * n * n)
            .map(|i| {
                let c = Vec3::new((i % n) as f32, ((i / n) % n) as f32, (i / (n * n)) as f32);
                (c - n as f32 / 2.0) * a
            })
            .collect();
        let mut grid = UniformGrid::new(domain, k.support());
        grid.build(&positions);
        let mut list = NeighborList::default();
        grid.neighbors(&positions, k.support(), &mut list);
        let densities = (0..positions.len())
            .map(|i| density(M, &k, list.of(i)))
            .collect();
        let centre = positions.iter().position(|p| *p == Vec3::ZERO).unwrap();
        (positions, list, densities, centre, k)
    }

    #[test]
    fn laplacian_of_a_quadratic_field_is_its_constant_second_derivative() {
        let (positions, list, densities, i, k) = lattice(0.4);
        // u = (x², y²+z², 0): ∇²u = (2, 4, 0). The box is periodic, so use offsets from the
        // centre particle (at the origin) rather than wrapped positions.
        let field = |d: Vec3| Vec3::new(d.x * d.x, d.y * d.y + d.z * d.z, 0.0);
        let mut velocities = vec![Vec3::ZERO; positions.len()];
        for n in list.of(i) {
            velocities[n.index as usize] = field(-n.offset);
        }
        let lap = velocity_laplacian(M, &k, i, list.of(i), &densities, &velocities);
        // Within 5 % (it is 2.7 % here: the lattice Shepard sum is not exactly 1).
        let expected = Vec3::new(2.0, 4.0, 0.0);
        assert!(
            (lap - expected).length() < 0.05 * expected.length(),
            "∇²u = {lap}"
        );
    }

    #[test]
    fn implicit_viscosity_matches_the_explicit_step_when_small_and_never_overshoots() {
        let (positions, list, densities, i, k) = lattice(0.4);
        let velocities: Vec<Vec3> = (0..positions.len())
            .map(|j| Vec3::new((j % 7) as f32 - 3.0, (j % 5) as f32, 0.0))
            .collect();
        let neighbors = list.of(i);
        let lap = velocity_laplacian(M, &k, i, neighbors, &densities, &velocities);
        let small = 1e-5;
        let implicit = viscous_velocity(M, &k, i, neighbors, &densities, &velocities, small);
        let explicit = velocities[i] + small * lap;
        assert!((implicit - explicit).length() < 1e-3 * (small * lap).length());
        // With the paper's ν = 80 and Δt = 0.03 the explicit step overshoots wildly; the
        // implicit one stays inside the neighbours' range.
        let (lo, hi) = neighbors
            .iter()
            .fold((Vec3::MAX, Vec3::MIN), |(lo, hi), n| {
                let u = velocities[n.index as usize];
                (lo.min(u), hi.max(u))
            });
        let large = viscous_velocity(M, &k, i, neighbors, &densities, &velocities, 2.4);
        assert!(
            large.cmpge(lo).all() && large.cmple(hi).all(),
            "{large} outside {lo}..{hi}"
        );
        assert!(
            (velocities[i] + 2.4 * lap).cmpgt(hi).any()
                || (velocities[i] + 2.4 * lap).cmplt(lo).any()
        );
    }

    #[test]
    fn diffusion_moves_a_pair_towards_each_other() {
        let k = CubicSpline::new(S);
        let [n0, n1] = pair(S);
        let rho = density(M, &k, &n0);
        let temperatures = [1000.0, 0.0];
        let dt0 = temperature_change(0.1, M, &k, 0, &n0, rho, &temperatures);
        let dt1 = temperature_change(0.1, M, &k, 1, &n1, rho, &temperatures);
        // α (T_j − T_i) w(s) / (w(0) + w(s)) = 0.1 · (−1000) · 0.25 / 1.25.
        assert!(close(dt0, -20.0, 1e-5), "{dt0}");
        assert!(close(dt1, 20.0, 1e-5), "{dt1}");
        // α = 1 brings each to the kernel-weighted mean, never past it.
        let full = temperature_change(1.0, M, &k, 0, &n0, rho, &temperatures);
        assert!(1000.0 + full >= 0.0 && full < 0.0);
    }

    #[test]
    fn buoyancy_lifts_hot_air_and_leaves_ambient_air_alone() {
        let g = Vec3::new(0.0, -9.81, 0.0);
        assert_eq!(buoyancy_acceleration(g, 0.5, 25.0, 25.0), Vec3::ZERO);
        // (g/m)(T0 − T)/T in kelvin: 19.62 · 1975 / 2273.15 upwards.
        let hot = buoyancy_acceleration(g, 0.5, 25.0, 2000.0);
        assert!(close(hot.y, 19.62 * 1975.0 / 2273.15, 1e-5), "{hot}");
        assert!(
            buoyancy_acceleration(g, 0.5, 25.0, 0.0).y < 0.0,
            "cold air sinks, finitely"
        );
        assert!(buoyancy_acceleration(g, 0.5, 25.0, 0.0).is_finite());
    }

    #[test]
    fn cfl_speed_limit_and_clamp() {
        assert!(close(max_speed(0.001, 0.03), 0.4 * 0.001 / 0.03, 1e-6));
        let u = clamp_speed(Vec3::new(3.0, 4.0, 0.0), 1.0);
        assert!(close(u.length(), 1.0, 1e-6) && close(u.x / u.y, 0.75, 1e-6));
        assert_eq!(
            clamp_speed(Vec3::new(0.1, 0.0, 0.0), 1.0),
            Vec3::new(0.1, 0.0, 0.0)
        );
    }
}
