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
    let (weight, weighted) = laplacian_weights(mass, kernel, neighbors, densities).fold(
        (0.0, Vec3::ZERO),
        |(w, wu), (j, c)| (w + c, wu + c * velocities[j]),
    );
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
