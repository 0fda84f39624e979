//! The paper's own test benches: [`TestBench`], the five rows of its Table 1, mapped onto
//! [`FireSettings`]' physical description. For comparing with the paper; a game starts from
//! a [`FirePreset`](crate::FirePreset) or a [`FireDescription`](crate::FireDescription).

use crate::settings::{Combustion, FireSettings, TABLE_1_SMOOTHING_PER_SPACING, TimeStepControl};
use crate::sim::kernel::{CubicSpline, SmoothingKernel};
use bevy::prelude::*;

/// The paper's Table 1 test benches, mapped onto [`FireSettings`]' physical description.
///
/// Table 1 gives `N, m, ν, k, ρ_0, T_0, α, Δt, D` in the paper's own units (call them metres,
/// kilograms and seconds: it uses `g = 9.81`). Line by line, each preset takes:
///
/// - `N` → [`particle_count`](FireSettings::particle_count), as given.
/// - `m` → [`particle_mass`](FireSettings::particle_mass), as given, and also
///   [`buoyancy_scale`](FireSettings::buoyancy_scale) `= 1/m`: eq. (13) divides the buoyancy
///   by the mass, which the physical description does not, so this keeps the paper's force.
/// - `ν` → [`viscosity`](FireSettings::viscosity) `= ν / (1 + Δt ν W)`, `W ≈ 5.9/s²` the
///   Laplacian weight sum ([`FireSettings::laplacian_weight_sum`]). An explicit eq. (11) at
///   Table 1's `ν` and `Δt` is 15–160× past its stability limit, so the paper's flame cannot
///   have felt that viscosity; this is the viscosity its flame did feel under the
///   unconditionally stable (point-implicit) step the first version of this crate tuned the
///   benches with: ≈ 0.51 m²/s for bench 2 and ≈ 0.91 for bench 1 (≈ 1.27 and 2.1 at the
///   default fire's wider kernel). It is now honoured exactly.
/// - `k` → [`pressure_stiffness`](FireSettings::pressure_stiffness), as given (the speed of
///   sound is `√k`).
/// - `ρ_0` → [`rest_density`](FireSettings::rest_density), as given.
/// - `T_0` → [`ambient_temperature`](FireSettings::ambient_temperature), as given, °C.
/// - `α` → [`thermal_diffusivity`](FireSettings::thermal_diffusivity) `= α M₂ / (6 Δt)`,
///   `M₂ = 0.9 s²` the kernel's second moment: the rate at which eq. (12)'s fraction per step
///   diffuses a long wave (a test checks this against eq. 12 itself).
/// - `Δt` → [`time_step`](FireSettings::time_step), as given.
/// - `D` → [`particle_diameter`](FireSettings::particle_diameter) `=` the rest spacing
///   `(m/ρ_0)^(1/3)`, the diameter a particle actually has at rest. Table 1's `D = 0.001`
///   with eq. (15) caps speed at `0.4·0.001/0.03 ≈ 0.013` m/s, at which a flame would take
///   half a minute to rise one particle spacing; with the rest spacing bench 2's limit is
///   `0.4·0.397/0.03 ≈ 5.3` m/s.
///
/// And what the paper leaves unstated, the same for every bench:
///
/// - `s` = [`TABLE_1_SMOOTHING_PER_SPACING`] (0.75) × the rest spacing, whose docs say why
///   ([`settings_smoothed_over`](TestBench::settings_smoothed_over) takes another).
/// - heat source 2000 °C and flame threshold 800 °C, as in §4; gravity `(0, −9.81, 0)`.
/// - background pressure `k ρ_0 / 2`, cooling 1/s and air drag 1.5/s (not in the paper; see
///   the fields' docs).
/// - a domain twice as tall as it is wide that holds `N` particles at `ρ_0` (see
///   [`TestBench::volume_size`]), and a heat source low in it (see [`TestBench::heat_source`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Reflect)]
pub enum TestBench {
    /// Plain SPH, slow: too slow to carry heat into a column of flame (paper §4.1).
    Bench1,
    /// The paper's best parameters: a candle-shaped flame (§4.2).
    Bench2,
    /// Very low mass, `m = 0.02` (§4.3, Figure 6).
    Bench3,
    /// High pressure stiffness, `k = 80`: particles jitter (§4.3).
    Bench4,
    /// High reference density, `ρ_0 = 80` (§4.3, Figure 7).
    Bench5,
}

impl TestBench {
    /// All five benches, in order.
    pub const ALL: [TestBench; 5] = [
        TestBench::Bench1,
        TestBench::Bench2,
        TestBench::Bench3,
        TestBench::Bench4,
        TestBench::Bench5,
    ];

    /// Table 1's row for this bench, completed as the type's docs describe.
    pub fn settings(self) -> FireSettings {
        self.settings_smoothed_over(TABLE_1_SMOOTHING_PER_SPACING)
    }

    /// Table 1's row for this bench with the smoothing length `per_spacing` rest spacings. The
    /// viscosity and diffusivity follow, as their mapping depends on the kernel's width.
    pub fn settings_smoothed_over(self, per_spacing: f32) -> FireSettings {
        // (N, m, ν, k, ρ0, T0, α, Δt) from Table 1.
        let (n, m, nu, k, rho0, t0, alpha, dt): (u32, f32, f32, f32, f32, f32, f32, f32) =
            match self {
                TestBench::Bench1 => (2000, 1.0, 15.0, 10.0, 8.0, 25.0, 0.1, 0.025),
                TestBench::Bench2 => (3000, 0.5, 80.0, 10.0, 8.0, 25.0, 0.1, 0.03),
                TestBench::Bench3 => (3000, 0.02, 80.0, 10.0, 8.0, 25.0, 0.1, 0.03),
                TestBench::Bench4 => (3000, 0.5, 80.0, 80.0, 8.0, 25.0, 0.1, 0.03),
                TestBench::Bench5 => (3000, 0.5, 80.0, 10.0, 80.0, 25.0, 0.1, 0.03),
            };
        let spacing: f32 = (m / rho0).cbrt();
        let smoothing_length = per_spacing * spacing;
        let kernel = CubicSpline::new(smoothing_length);
        let weight_sum = kernel.laplacian_weight_sum();
        FireSettings {
            particle_count: n,
            particle_mass: m,
            particle_diameter: spacing,
            pressure_stiffness: k,
            background_pressure: 0.5 * k * rho0,
            viscosity: nu / (1.0 + dt * nu * weight_sum),
            thermal_diffusivity: alpha * kernel.second_moment() / (6.0 * dt),
            rest_density: rho0,
            ambient_temperature: t0,
            external_acceleration: Vec3::ZERO,
            gravity: Vec3::new(0.0, -9.81, 0.0),
            buoyancy_scale: 1.0 / m,
            smoothing_length,
            time_step: dt,
            time_step_control: TimeStepControl::Fixed,
            max_steps_per_frame: 4,
            heat_source_temperature: 2000.0,
            flame_threshold: 800.0,
            cooling_rate: 1.0,
            radiative_absorption: 0.0,
            thermal_expansion: 0.0,
            air_drag: 1.5,
            vorticity_confinement: 0.0,
            combustion: Combustion::PARAFFIN,
            tuned_spacing: spacing,
        }
    }

    /// The bench's domain: a box about twice as tall as it is wide, a whole number of rest
    /// spacings on every axis (so the periodic lattice has no seam and sits at exactly the rest
    /// density), holding as many of [`FireSettings::particle_count`] particles as fit.
    pub fn volume_size(self) -> Vec3 {
        let s = self.settings();
        let across = (s.particle_count as f32 / 2.0).cbrt().floor();
        let up = (s.particle_count as f32 / (across * across)).floor();
        Vec3::new(across, up, across) * s.rest_spacing()
    }

    /// The bench's heat source, in the volume's frame: its centre and full extents. A wick
    /// three rest spacings on a side (about 27 particles), a fifth of the height above the floor.
    pub fn heat_source(self) -> (Vec3, Vec3) {
        let spacing = self.settings().rest_spacing();
        let height = self.volume_size().y;
        (
            Vec3::new(0.0, -0.3 * height, 0.0),
            Vec3::splat(3.0) * spacing,
        )
    }
}
