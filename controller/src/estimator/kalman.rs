//! The steady-state Kalman gain of a three-state model measured in its first state: the solution
//! of the filter's discrete algebraic Riccati equation, by iterating the Riccati recursion to its
//! fixed point.
//!
//! ```text
//! P⁺ = P − P cᵀ c P / (c P cᵀ + r)          (measurement update, c = [1 0 0])
//! P  = A P⁺ Aᵀ + Q                           (time update: the a-priori covariance)
//! L  = P cᵀ / (c P cᵀ + r)                   (the gain at the fixed point)
//! ```
//!
//! For a detectable (A, c) and Q ⪰ 0, r > 0 the recursion converges from any P ⪰ 0 to the
//! stabilising solution; it runs once, at construction.

use nalgebra::{Matrix3, Vector3};

/// At most this many iterations: the slowest observer this accepts (a 0.1 Hz pole at 1 kHz)
/// converges in about 3·10⁵.
const MAX_ITERATIONS: u32 = 2_000_000;
/// Converged when no entry of P moves by more than this share of P's largest entry.
const RELATIVE_TOLERANCE: f64 = 1e-15;

/// The filter at its steady state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyState {
    /// The a-priori error covariance P (before each measurement).
    pub p_prior: Matrix3<f64>,
    /// The a-posteriori error covariance P⁺ (after each measurement).
    pub p_post: Matrix3<f64>,
    /// The gain L: the state moves by L · (y − c x̂⁻) at each measurement.
    pub gain: Vector3<f64>,
}

/// The steady state of the Kalman filter for x⁺ = A x + w (cov Q), y = x₀ + v (var r); `None`
/// if the recursion does not converge (an undetectable or non-finite model).
pub fn steady_state(a: &Matrix3<f64>, q: &Matrix3<f64>, r: f64) -> Option<SteadyState> {
    let mut p = *q + Matrix3::from_diagonal_element(r);
    for _ in 0..MAX_ITERATIONS {
        let next = time_update(a, q, &measurement_update(&p, r));
        let scale = next.amax();
        if !scale.is_finite() {
            return None;
        }
        let moved = (next - p).amax();
        p = next;
        if moved <= RELATIVE_TOLERANCE * scale {
            return Some(SteadyState {
                p_prior: p,
                p_post: measurement_update(&p, r),
                gain: gain(&p, r),
            });
        }
    }
    None
}

/// The gain of a-priori covariance `p`: P cᵀ / (c P cᵀ + r).
pub fn gain(p: &Matrix3<f64>, r: f64) -> Vector3<f64> {
    p.column(0) / (p[(0, 0)] + r)
}

fn measurement_update(p: &Matrix3<f64>, r: f64) -> Matrix3<f64> {
    let pc = p.column(0).into_owned();
    p - pc * pc.transpose() / (p[(0, 0)] + r)
}

fn time_update(a: &Matrix3<f64>, q: &Matrix3<f64>, p_post: &Matrix3<f64>) -> Matrix3<f64> {
    let p = a * p_post * a.transpose() + q;
    // Symmetric by construction; rounding is kept from accumulating asymmetry.
    (p + p.transpose()) * 0.5
}
