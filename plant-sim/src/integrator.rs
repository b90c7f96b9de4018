//! Classical fourth-order Runge–Kutta for a second-order system q̈ = f(q, q̇), on fixed-size
//! vectors (no heap).

use nalgebra::Vector2;

/// One RK4 step of length `h_s` for q̈ = `qdd_rad_s2(q, q̇)`; returns the new (q, q̇).
///
/// The input must be held constant by the caller over the step (zero-order hold).
pub fn rk4_step<F>(
    q_rad: Vector2<f64>,
    qd_rad_s: Vector2<f64>,
    h_s: f64,
    qdd_rad_s2: F,
) -> (Vector2<f64>, Vector2<f64>)
where
    F: Fn(Vector2<f64>, Vector2<f64>) -> Vector2<f64>,
{
    let half = 0.5 * h_s;
    let k1_q = qd_rad_s;
    let k1_qd = qdd_rad_s2(q_rad, qd_rad_s);
    let k2_q = qd_rad_s + k1_qd * half;
    let k2_qd = qdd_rad_s2(q_rad + k1_q * half, k2_q);
    let k3_q = qd_rad_s + k2_qd * half;
    let k3_qd = qdd_rad_s2(q_rad + k2_q * half, k3_q);
    let k4_q = qd_rad_s + k3_qd * h_s;
    let k4_qd = qdd_rad_s2(q_rad + k3_q * h_s, k4_q);
    let sixth = h_s / 6.0;
    (
        q_rad + (k1_q + 2.0 * (k2_q + k3_q) + k4_q) * sixth,
        qd_rad_s + (k1_qd + 2.0 * (k2_qd + k3_qd) + k4_qd) * sixth,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrates a damped oscillator q̈ = −ω² q − 2ζω q̇ per axis over 1 s and returns the error
    /// against the exact solution.
    fn oscillator_error(steps: u32) -> f64 {
        let omega = Vector2::new(3.0, 7.0);
        let zeta = 0.1;
        let h = 1.0 / f64::from(steps);
        let (mut q, mut qd) = (Vector2::new(1.0, 1.0), Vector2::zeros());
        for _ in 0..steps {
            (q, qd) = rk4_step(q, qd, h, |q, qd| {
                -omega.component_mul(&omega).component_mul(&q)
                    - 2.0 * zeta * omega.component_mul(&qd)
            });
        }
        let exact = |w: f64| {
            let wd = w * (1.0 - zeta * zeta).sqrt();
            (-zeta * w).exp() * (wd.cos() + zeta * w / wd * wd.sin())
        };
        (q.x - exact(omega.x))
            .abs()
            .max((q.y - exact(omega.y)).abs())
    }

    #[test]
    fn converges_at_fourth_order() {
        // Halving h divides the global error by 2⁴ = 16 for a fourth-order method; a third-order
        // slip would give 8. Accept 14..18 (higher-order terms at these step sizes).
        let e1 = oscillator_error(100);
        let e2 = oscillator_error(200);
        let ratio = e1 / e2;
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio} ({e1} / {e2})");
        assert!(e1 < 1e-5);
    }

    #[test]
    fn integrates_constant_acceleration_exactly() {
        let a = Vector2::new(2.0, -3.0);
        let (q, qd) = rk4_step(
            Vector2::new(1.0, 0.5),
            Vector2::new(0.1, 0.2),
            0.5,
            |_, _| a,
        );
        assert!(
            (q - (Vector2::new(1.0, 0.5) + Vector2::new(0.1, 0.2) * 0.5 + a * 0.125)).norm()
                < 1e-15
        );
        assert!((qd - (Vector2::new(0.1, 0.2) + a * 0.5)).norm() < 1e-15);
    }
}
