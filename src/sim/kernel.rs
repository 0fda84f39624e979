//! Smoothing kernels: the weight functions every SPH sum is built from.
//!
//! [`SmoothingKernel`] is the small interface the solver needs (value, radial derivatives,
//! gradient, Laplacian, support radius), so a game or a researcher can try another kernel,
//! as the paper's conclusion asks. [`CubicSpline`] is the kernel of the paper's eqs. (2)–(4).

use glam::Vec3;
use std::f32::consts::PI;

/// A radially symmetric SPH kernel `w(r)` with compact support.
///
/// Implementations give the scalar profile and its first two radial derivatives; the vector
/// gradient and the 3D Laplacian follow from those and have default implementations.
pub trait SmoothingKernel: Send + Sync + 'static {
    /// The distance `r_max` beyond which the kernel is exactly zero.
    fn support(&self) -> f32;

    /// The kernel value `w(r)`. Integrates to 1 over 3D space.
    fn value(&self, r: f32) -> f32;

    /// The radial derivative `dw/dr`.
    fn derivative(&self, r: f32) -> f32;

    /// The second radial derivative `d²w/dr²`.
    fn second_derivative(&self, r: f32) -> f32;

    /// The gradient `∇w` with respect to the first point, for the offset `d = x_i − x_j`:
    /// `dw/dr · d/|d|`. Zero at `d = 0`, where the kernel is flat.
    fn gradient(&self, d: Vec3) -> Vec3 {
        let r = d.length();
        if r <= f32::EPSILON * self.support() {
            Vec3::ZERO
        } else {
            d * (self.derivative(r) / r)
        }
    }

    /// The 3D Laplacian `∇²w = d²w/dr² + (2/r)·dw/dr`.
    ///
    /// The paper's text calls eq. (4) the Laplacian, but `d²w/dr²` alone is only its radial
    /// part; in three dimensions the `(2/r)·dw/dr` term is as large. At `r = 0` the limit
    /// `3·d²w/dr²(0)` is returned.
    fn laplacian(&self, r: f32) -> f32 {
        if r <= f32::EPSILON * self.support() {
            3.0 * self.second_derivative(0.0)
        } else {
            self.second_derivative(r) + 2.0 * self.derivative(r) / r
        }
    }
}

/// The cubic B-spline kernel of the paper's eq. (2) (Monaghan's M4), with smoothing length
/// `s` and support `2s`.
///
/// Eq. (3) as printed has `3r/s·(−1 + 3/2·r/s)` on the inner branch; the derivative of eq. (2)
/// is `3r/s·(−1 + 3/4·r/s)`, which is what [`CubicSpline::derivative`] returns (a finite-difference
/// test checks it). Eq. (4) is the correct second derivative of eq. (2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubicSpline {
    smoothing_length: f32,
    norm: f32,
}

impl CubicSpline {
    /// A cubic spline with smoothing length `s` (support `2s`). `s` must be positive.
    pub fn new(smoothing_length: f32) -> Self {
        debug_assert!(smoothing_length > 0.0);
        Self {
            smoothing_length,
            norm: 1.0 / (PI * smoothing_length.powi(3)),
        }
    }

    /// The smoothing length `s`.
    pub fn smoothing_length(&self) -> f32 {
        self.smoothing_length
    }
}

impl SmoothingKernel for CubicSpline {
    fn support(&self) -> f32 {
        2.0 * self.smoothing_length
    }

    fn value(&self, r: f32) -> f32 {
        let q = r / self.smoothing_length;
        self.norm
            * if q <= 1.0 {
                1.0 - 1.5 * q * q + 0.75 * q * q * q
            } else if q <= 2.0 {
                0.25 * (2.0 - q).powi(3)
            } else {
                0.0
            }
    }

    fn derivative(&self, r: f32) -> f32 {
        let q = r / self.smoothing_length;
        self.norm / self.smoothing_length
            * if q <= 1.0 {
                3.0 * q * (-1.0 + 0.75 * q)
            } else if q <= 2.0 {
                -0.75 * (2.0 - q).powi(2)
            } else {
                0.0
            }
    }

    fn second_derivative(&self, r: f32) -> f32 {
        let q = r / self.smoothing_length;
        self.norm / (self.smoothing_length * self.smoothing_length)
            * if q <= 1.0 {
                3.0 * (-1.0 + 1.5 * q)
            } else if q <= 2.0 {
                1.5 * (2.0 - q)
            } else {
                0.0
            }
    }
}
