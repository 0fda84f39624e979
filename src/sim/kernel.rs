//! Smoothing kernels: the weight functions every SPH sum is built from.
//!
//! [`SmoothingKernel`] is the small interface the solver needs (value, radial derivatives,
//! gradient, Laplacian, support radius), so a game or a researcher can try another kernel,
//! as the paper's conclusion asks. [`CubicSpline`] is the kernel of the paper's eqs. (2)–(4).

use glam::Vec3;
use std::f32::consts::PI;

/// The softening `η² = LAPLACIAN_SOFTENING · (support/2)²` in the denominator of Morris's
/// Laplacian weights (see [`laplacian_weights`](super::equations::laplacian_weights)), which
/// keeps a close pair's weight finite. The WGSL reads the same value (a shader def).
pub const LAPLACIAN_SOFTENING: f32 = 0.01;

/// `∫ 4π r² f(r) dr` over `[0, r_max]`: a radially symmetric function integrated over 3D space
/// (Simpson's rule in f64).
pub fn radial_integral(f: impl Fn(f32) -> f32, r_max: f32) -> f64 {
    let n = 4_000;
    let h = r_max as f64 / n as f64;
    (0..=n)
        .map(|i| {
            let r = i as f64 * h;
            let weight = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            weight * 4.0 * std::f64::consts::PI * r * r * f(r as f32) as f64
        })
        .sum::<f64>()
        * h
        / 3.0
}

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

    /// The second moment `M₂ = ∫ r² w dV`. A long wave's kernel-weighted mean differs from the
    /// field by `(M₂/6)·∇²`, which is how the paper's per-step diffusion fraction `α` (eq. 12)
    /// converts to a diffusivity (see [`TestBench`](crate::paper::TestBench)).
    fn second_moment(&self) -> f32 {
        radial_integral(|r| r * r * self.value(r), self.support()) as f32
    }

    /// `W = ∫ 2 (−r dw/dr) / (r² + η²) dV`: what Morris's Laplacian weights of a particle in
    /// air at rest density sum to. An explicit diffusion step of `dt` with coefficient `D`
    /// is stable and never overshoots while `dt·D·W ≤ 1`.
    fn laplacian_weight_sum(&self) -> f32 {
        let eta2 = LAPLACIAN_SOFTENING * (0.5 * self.support()).powi(2);
        radial_integral(
            |r| 2.0 * (-r * self.derivative(r)) / (r * r + eta2),
            self.support(),
        ) as f32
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

    /// `(2 − q)₊` and `(1 − q)₊` at `q = r/s`: eq. (2) is `σ[(2 − q)₊³/4 − (1 − q)₊³]`, the
    /// same spline as its two branches, without a branch, as the shaders write it: which
    /// branch a neighbour falls in is a coin toss the branch predictor loses, and on it the
    /// density pass took 60 % longer.
    #[inline]
    fn reaches(&self, r: f32) -> (f32, f32) {
        let q = r / self.smoothing_length;
        ((2.0 - q).max(0.0), (1.0 - q).max(0.0))
    }
}

impl SmoothingKernel for CubicSpline {
    fn support(&self) -> f32 {
        2.0 * self.smoothing_length
    }

    fn value(&self, r: f32) -> f32 {
        let (outer, inner) = self.reaches(r);
        self.norm * (0.25 * outer * outer * outer - inner * inner * inner)
    }

    fn derivative(&self, r: f32) -> f32 {
        let (outer, inner) = self.reaches(r);
        self.norm / self.smoothing_length * (3.0 * inner * inner - 0.75 * outer * outer)
    }

    fn second_derivative(&self, r: f32) -> f32 {
        let (outer, inner) = self.reaches(r);
        self.norm / (self.smoothing_length * self.smoothing_length) * (1.5 * outer - 6.0 * inner)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: f32 = 0.7;

    #[test]
    fn integrates_to_one_over_its_support() {
        let k = CubicSpline::new(S);
        let total = radial_integral(|r| k.value(r), k.support());
        assert!((total - 1.0).abs() < 1e-4, "∫w = {total}");
    }

    #[test]
    fn moments_match_their_closed_forms() {
        // ∫ r² w dV = 4 s² ∫₀² q⁴ f(q) dq = 4 s² (1/5 − 3/14 + 3/32 + 0.5821/4) = 0.9 s².
        let k = CubicSpline::new(S);
        assert!((k.second_moment() / (0.9 * S * S) - 1.0).abs() < 1e-4);
        // Without the softening W = (8/s²) ∫₀² −f'(q) q dq = 6/s²; η² = 0.01 s² lowers it a
        // few per cent.
        let w = k.laplacian_weight_sum() * S * S;
        assert!(w < 6.0 && w > 5.6, "W s² = {w}");
    }

    #[test]
    fn vanishes_at_and_beyond_twice_the_smoothing_length() {
        let k = CubicSpline::new(S);
        assert_eq!(k.support(), 2.0 * S);
        for r in [2.0 * S, 2.0 * S + 1e-4, 3.0 * S, 100.0] {
            assert_eq!(k.value(r), 0.0, "w({r})");
            assert_eq!(k.derivative(r), 0.0, "w'({r})");
            assert_eq!(k.second_derivative(r), 0.0, "w''({r})");
        }
        assert!(k.value(2.0 * S - 1e-3) > 0.0);
        // w(0) = 1/(π s³), from eq. (2).
        assert!((k.value(0.0) - 1.0 / (PI * S * S * S)).abs() < 1e-6);
    }

    /// The kernel is evaluated in f32, whose rounding (a few 1e-7 of `w'`) a step of 1e-4
    /// amplified to about the test's tolerance; the spline is a cubic on each side of its
    /// joins, so the step's own error, `h²/6·w'''`, is 1e-7 at this one.
    fn central_difference(f: impl Fn(f64) -> f64, x: f64) -> f64 {
        let h = 1e-3;
        (f(x + h) - f(x - h)) / (2.0 * h)
    }

    #[test]
    fn radial_derivatives_match_finite_differences() {
        let k = CubicSpline::new(S);
        for i in 1..40 {
            let r = i as f32 * 0.05 * S; // both branches and the join at r = s
            if (r - S).abs() < 1e-3 {
                continue;
            }
            let fd1 = central_difference(|x| k.value(x as f32) as f64, r as f64);
            let fd2 = central_difference(|x| k.derivative(x as f32) as f64, r as f64);
            let tol = |v: f64| 1e-3 * (1.0 + v.abs());
            assert!(
                (fd1 - k.derivative(r) as f64).abs() < tol(fd1),
                "w'({r}): {fd1} vs {}",
                k.derivative(r)
            );
            assert!(
                (fd2 - k.second_derivative(r) as f64).abs() < tol(fd2),
                "w''({r}): {fd2} vs {}",
                k.second_derivative(r)
            );
        }
    }

    #[test]
    fn the_papers_printed_eq3_is_not_the_derivative_of_eq2() {
        // Eq. (3) as printed: (1/πs⁴)·3q(−1 + 3/2 q) on the inner branch.
        let k = CubicSpline::new(S);
        let printed = |r: f32| {
            let q = r / S;
            3.0 * q * (-1.0 + 1.5 * q) / (PI * S.powi(4))
        };
        let r = 0.5 * S;
        let fd = central_difference(|x| k.value(x as f32) as f64, r as f64);
        assert!((fd - k.derivative(r) as f64).abs() < 1e-3);
        assert!((fd - printed(r) as f64).abs() > 0.1 * fd.abs());
    }

    #[test]
    fn gradient_and_laplacian_match_finite_differences_in_3d() {
        let k = CubicSpline::new(S);
        let w = |p: Vec3| k.value(p.length()) as f64;
        let h = 1e-3f32;
        for p in [
            Vec3::new(0.3, -0.2, 0.1) * S,
            Vec3::new(0.9, 0.4, -0.5) * S,
            Vec3::new(-1.1, 0.6, 0.3) * S,
        ] {
            let g = k.gradient(p);
            let mut laplacian = 0.0;
            for axis in 0..3 {
                let e = Vec3::AXES[axis] * h;
                let fd = (w(p + e) - w(p - e)) / (2.0 * h as f64);
                assert!(
                    (fd - g[axis] as f64).abs() < 2e-3 * (1.0 + fd.abs()),
                    "∂w/∂x{axis} at {p}"
                );
                // f32 kernel values: a wider step keeps rounding out of the second difference.
                let e2 = Vec3::AXES[axis] * 2e-2;
                laplacian += (w(p + e2) - 2.0 * w(p) + w(p - e2)) / 4e-4;
            }
            let analytic = k.laplacian(p.length()) as f64;
            assert!(
                (laplacian - analytic).abs() < 1e-2 * (1.0 + analytic.abs()),
                "∇²w at {p}: {laplacian} vs {analytic}"
            );
            // d²w/dr² alone (the paper's "Laplacian") is not it.
            assert!((laplacian - k.second_derivative(p.length()) as f64).abs() > 1e-2);
        }
        assert_eq!(k.gradient(Vec3::ZERO), Vec3::ZERO);
    }
}
