//! Two-link SCARA kinematics in the horizontal plane: forward and inverse position, the Jacobian
//! and its time derivative, and the joint rates they give.
//!
//! Frame: the base (axis 1) at the origin, x-y in metres; q1 measured from +x, q2 relative to link 1.
//! x = L1 cos q1 + L2 cos(q1 + q2), y = L1 sin q1 + L2 sin(q1 + q2).

use config_rules::InvalidKey;
use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};

use crate::{ArmConfig, PlanError};

/// Smallest `|sin q2|` accepted anywhere along a path, and by [`ScaraKinematics::joint_velocity`].
///
/// det J = L1 L2 sin q2, so below this the joint rates needed for a Cartesian speed grow past
/// 1 / (L1 L2 · 0.1) times it: the arm is within about 5.7° of stretched (q2 = 0) or folded (q2 = ±π).
/// The paper path stays above 0.96.
pub const MIN_ABS_SIN_Q2: f64 = 0.1;

/// Rounding slack on cos q2 from the law of cosines: a point on the reach boundary computed by
/// [`ScaraKinematics::forward`] may land 1e-16 outside; 1e-12 in cos q2 is ~1e-13 m in radius.
const COS_Q2_SLACK: f64 = 1e-12;

/// Branch of the inverse kinematics: the sign of q2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Elbow {
    /// q2 in [0, π].
    Positive,
    /// q2 in [−π, 0].
    Negative,
}

impl Elbow {
    /// +1 for [`Elbow::Positive`], −1 for [`Elbow::Negative`].
    pub fn sign(self) -> f64 {
        match self {
            Elbow::Positive => 1.0,
            Elbow::Negative => -1.0,
        }
    }
}

/// The arm's geometry, validated: link lengths L1, L2 (Table 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaraKinematics {
    l1_m: f64,
    l2_m: f64,
}

impl ScaraKinematics {
    /// Kinematics of the arm in `[arm]`; rejects link lengths that are not positive.
    pub fn new(arm: &ArmConfig) -> Result<Self, InvalidKey> {
        arm.validate()?;
        let [l1_m, l2_m] = arm.link_lengths_m;
        Ok(Self { l1_m, l2_m })
    }

    /// `[L1, L2]` in metres.
    pub fn link_lengths_m(&self) -> [f64; 2] {
        [self.l1_m, self.l2_m]
    }

    /// Inner edge of the workspace, |L1 − L2|: the hole around the base.
    pub fn min_reach_m(&self) -> f64 {
        (self.l1_m - self.l2_m).abs()
    }

    /// Outer edge of the workspace, L1 + L2.
    pub fn max_reach_m(&self) -> f64 {
        self.l1_m + self.l2_m
    }

    /// cos q2 of any configuration whose tip is `radius_m` from the base (law of cosines:
    /// r² = L1² + L2² + 2 L1 L2 cos q2). Outside [−1, 1] when the radius is out of reach.
    pub fn cos_q2_at_radius(&self, radius_m: f64) -> f64 {
        let (l1, l2) = (self.l1_m, self.l2_m);
        (radius_m * radius_m - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    }

    /// Radius at which cos q2 takes `cos_q2` (the inverse of [`Self::cos_q2_at_radius`]).
    pub fn radius_at_cos_q2(&self, cos_q2: f64) -> f64 {
        let (l1, l2) = (self.l1_m, self.l2_m);
        (l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * cos_q2).max(0.0).sqrt()
    }

    /// Tip position in metres.
    pub fn forward(&self, q_rad: Vector2<f64>) -> Vector2<f64> {
        let (l1, l2) = (self.l1_m, self.l2_m);
        let q12 = q_rad[0] + q_rad[1];
        Vector2::new(
            l1 * q_rad[0].cos() + l2 * q12.cos(),
            l1 * q_rad[0].sin() + l2 * q12.sin(),
        )
    }

    /// Joint angles that put the tip at `xy_m` on the `elbow` branch; q1 wrapped into (−π, π].
    ///
    /// q2 = ±acos(cos q2(r)); q1 = atan2(y, x) − atan2(L2 sin q2, L1 + L2 cos q2).
    /// Points on the reach boundary are accepted (they are singular, see [`MIN_ABS_SIN_Q2`]);
    /// points beyond it give [`PlanError::OutsideWorkspace`] with an empty key.
    pub fn inverse(&self, xy_m: Vector2<f64>, elbow: Elbow) -> Result<Vector2<f64>, PlanError> {
        let radius_m = xy_m.norm();
        let cos_q2 = self.cos_q2_at_radius(radius_m);
        // NaN (a non-finite point) compares false, so it is refused too.
        let reachable = cos_q2.abs() <= 1.0 + COS_Q2_SLACK;
        if !reachable {
            return Err(PlanError::OutsideWorkspace {
                key: "",
                xy_m: xy_m.into(),
                radius_m,
                min_radius_m: self.min_reach_m(),
                max_radius_m: self.max_reach_m(),
            });
        }
        let q2 = self.elbow_q2(cos_q2, elbow);
        let q1 = xy_m[1].atan2(xy_m[0]) - self.link1_offset_rad(q2);
        Ok(Vector2::new(wrap_pi(q1), q2))
    }

    /// d(xy)/dq.
    pub fn jacobian(&self, q_rad: Vector2<f64>) -> Matrix2<f64> {
        let (l1, l2) = (self.l1_m, self.l2_m);
        let (s1, c1) = q_rad[0].sin_cos();
        let (s12, c12) = (q_rad[0] + q_rad[1]).sin_cos();
        Matrix2::new(-l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12)
    }

    /// dJ/dt along a motion with joint rates `qd_rad_s` (each entry of J differentiated by the chain rule).
    pub fn jacobian_derivative(&self, q_rad: Vector2<f64>, qd_rad_s: Vector2<f64>) -> Matrix2<f64> {
        let (l1, l2) = (self.l1_m, self.l2_m);
        let (s1, c1) = q_rad[0].sin_cos();
        let (s12, c12) = (q_rad[0] + q_rad[1]).sin_cos();
        let qd1 = qd_rad_s[0];
        let qd12 = qd_rad_s[0] + qd_rad_s[1];
        Matrix2::new(
            -l1 * c1 * qd1 - l2 * c12 * qd12,
            -l2 * c12 * qd12,
            -l1 * s1 * qd1 - l2 * s12 * qd12,
            -l2 * s12 * qd12,
        )
    }

    /// q̇ = J⁻¹ ẋ. Fails with [`PlanError::SingularJacobian`] where `|sin q2| <` [`MIN_ABS_SIN_Q2`].
    pub fn joint_velocity(
        &self,
        q_rad: Vector2<f64>,
        xy_velocity_m_s: Vector2<f64>,
    ) -> Result<Vector2<f64>, PlanError> {
        self.check_regular(q_rad)?;
        Ok(self.solve_jacobian(q_rad, xy_velocity_m_s))
    }

    /// q̈ = J⁻¹ (ẍ − J̇ q̇), from differentiating ẋ = J q̇. Fails like [`Self::joint_velocity`].
    pub fn joint_acceleration(
        &self,
        q_rad: Vector2<f64>,
        qd_rad_s: Vector2<f64>,
        xy_acceleration_m_s2: Vector2<f64>,
    ) -> Result<Vector2<f64>, PlanError> {
        self.check_regular(q_rad)?;
        Ok(self.acceleration_unchecked(q_rad, qd_rad_s, xy_acceleration_m_s2))
    }

    /// q2 on the `elbow` branch for a given cos q2 (clamped: the caller has checked the reach).
    pub(crate) fn elbow_q2(&self, cos_q2: f64, elbow: Elbow) -> f64 {
        let c = cos_q2.clamp(-1.0, 1.0);
        let s = elbow.sign() * (1.0 - c * c).sqrt();
        s.atan2(c)
    }

    /// Angle between link 1 and the line base→tip, atan2(L2 sin q2, L1 + L2 cos q2):
    /// q1 = (polar angle of the tip) − this. In (0, π) for q2 in (0, π), (−π, 0) for q2 in (−π, 0).
    pub(crate) fn link1_offset_rad(&self, q2_rad: f64) -> f64 {
        let (s2, c2) = q2_rad.sin_cos();
        (self.l2_m * s2).atan2(self.l1_m + self.l2_m * c2)
    }

    /// J⁻¹ rhs in closed form: J⁻¹ = adj(J) / det J, det J = L1 L2 sin q2.
    /// Only for configurations known to be regular.
    pub(crate) fn solve_jacobian(&self, q_rad: Vector2<f64>, rhs: Vector2<f64>) -> Vector2<f64> {
        let j = self.jacobian(q_rad);
        let det = self.l1_m * self.l2_m * q_rad[1].sin();
        Vector2::new(
            (j[(1, 1)] * rhs[0] - j[(0, 1)] * rhs[1]) / det,
            (-j[(1, 0)] * rhs[0] + j[(0, 0)] * rhs[1]) / det,
        )
    }

    /// q̈ = J⁻¹ (ẍ − J̇ q̇) without the regularity check.
    pub(crate) fn acceleration_unchecked(
        &self,
        q_rad: Vector2<f64>,
        qd_rad_s: Vector2<f64>,
        xy_acceleration_m_s2: Vector2<f64>,
    ) -> Vector2<f64> {
        let jd_qd = self.jacobian_derivative(q_rad, qd_rad_s) * qd_rad_s;
        self.solve_jacobian(q_rad, xy_acceleration_m_s2 - jd_qd)
    }

    fn check_regular(&self, q_rad: Vector2<f64>) -> Result<(), PlanError> {
        let abs_sin_q2 = q_rad[1].sin().abs();
        // Written so that NaN also fails.
        if abs_sin_q2 >= MIN_ABS_SIN_Q2 {
            Ok(())
        } else {
            Err(PlanError::SingularJacobian {
                q_rad: q_rad.into(),
                abs_sin_q2,
                min_abs_sin_q2: MIN_ABS_SIN_Q2,
            })
        }
    }
}

/// `angle_rad` wrapped into (−π, π].
fn wrap_pi(angle_rad: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let wrapped = angle_rad - TAU * (angle_rad / TAU).round();
    if wrapped <= -PI {
        wrapped + TAU
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::paper_arm;
    use approx::assert_abs_diff_eq;

    /// Reachable points 5 mm inside both reach boundaries, on a polar grid that covers every
    /// quadrant (so q1 wraps).
    fn reachable_grid(kin: &ScaraKinematics) -> Vec<Vector2<f64>> {
        let (r_lo, r_hi) = (kin.min_reach_m() + 0.005, kin.max_reach_m() - 0.005);
        let mut points = Vec::new();
        for i in 0..=12 {
            let r = r_lo + (r_hi - r_lo) * f64::from(i) / 12.0;
            for k in 0..24 {
                let a = -3.1 + 6.2 * f64::from(k) / 23.0;
                points.push(Vector2::new(r * a.cos(), r * a.sin()));
            }
        }
        points
    }

    #[test]
    fn inverse_then_forward_returns_the_point_on_both_elbows() {
        let kin = paper_arm();
        for p in reachable_grid(&kin) {
            for elbow in [Elbow::Positive, Elbow::Negative] {
                let q = kin.inverse(p, elbow).expect("grid points are reachable");
                // Rounding only: a few ulps of ~1 m quantities through trig functions.
                assert_abs_diff_eq!(kin.forward(q), p, epsilon = 1e-12);
                assert_eq!(q[1].signum(), elbow.sign(), "q2 sign at {p:?}");
                assert!(q[0] > -std::f64::consts::PI && q[0] <= std::f64::consts::PI);
            }
        }
    }

    #[test]
    fn forward_then_inverse_returns_the_angles() {
        let kin = paper_arm();
        for i in 0..20 {
            for k in 1..20 {
                let q1 = -3.0 + 6.0 * f64::from(i) / 19.0;
                let q2 = -3.0 + 6.0 * f64::from(k) / 20.0;
                if q2.abs() < 0.05 {
                    continue; // the elbow branch is undefined on the stretched arm
                }
                let elbow = if q2 > 0.0 {
                    Elbow::Positive
                } else {
                    Elbow::Negative
                };
                let q = Vector2::new(q1, q2);
                let back = kin
                    .inverse(kin.forward(q), elbow)
                    .expect("reachable by construction");
                // acos loses precision near |cos q2| = 1; 1e-9 rad is far below any model error.
                assert_abs_diff_eq!(back, q, epsilon = 1e-9);
            }
        }
    }

    #[test]
    fn inverse_rejects_points_out_of_reach() {
        let kin = paper_arm();
        for p in [
            Vector2::new(0.66, 0.0),
            Vector2::new(0.0, 0.04),
            Vector2::zeros(),
        ] {
            match kin.inverse(p, Elbow::Positive) {
                Err(PlanError::OutsideWorkspace {
                    radius_m,
                    min_radius_m,
                    max_radius_m,
                    ..
                }) => {
                    assert_abs_diff_eq!(radius_m, p.norm());
                    assert_abs_diff_eq!(min_radius_m, 0.05, epsilon = 1e-15);
                    assert_abs_diff_eq!(max_radius_m, 0.65, epsilon = 1e-15);
                }
                other => panic!("{p:?} accepted or wrong error: {other:?}"),
            }
        }
        // The stretched arm itself is reachable (q2 = 0).
        let q = kin
            .inverse(Vector2::new(0.65, 0.0), Elbow::Positive)
            .expect("the boundary is reachable");
        assert_abs_diff_eq!(q, Vector2::zeros(), epsilon = 1e-6);
    }

    #[test]
    fn jacobian_matches_central_differences_of_forward() {
        let kin = paper_arm();
        // Central difference error: h²/6 · |x'''| ≤ 1e-12 · 0.65 m, plus rounding 1e-16 / h = 1e-10.
        let h = 1e-6;
        for i in 0..10 {
            for k in 0..10 {
                let q = Vector2::new(-3.0 + 0.6 * f64::from(i), -2.9 + 0.6 * f64::from(k));
                let mut fd = Matrix2::zeros();
                for axis in 0..2 {
                    let dq = Vector2::ith(axis, h);
                    let col = (kin.forward(q + dq) - kin.forward(q - dq)) / (2.0 * h);
                    fd.set_column(axis, &col);
                }
                assert_abs_diff_eq!(kin.jacobian(q), fd, epsilon = 1e-8);
            }
        }
    }

    #[test]
    fn jacobian_derivative_matches_differences_along_a_motion() {
        let kin = paper_arm();
        // A motion with changing rates, so a J̇ that ignored q̇2 or mixed axes would show.
        let q_at = |t: f64| Vector2::new(0.3 + 0.8 * t - 0.4 * t * t, 1.2 - 1.5 * t + 0.9 * t * t);
        let qd_at = |t: f64| Vector2::new(0.8 - 0.8 * t, -1.5 + 1.8 * t);
        let h = 1e-6;
        for i in 0..=20 {
            let t = f64::from(i) * 0.1;
            let fd = (kin.jacobian(q_at(t + h)) - kin.jacobian(q_at(t - h))) / (2.0 * h);
            // Same error budget as for J: truncation ~1e-12, rounding ~1e-10 (rates are ~1 rad/s).
            assert_abs_diff_eq!(
                kin.jacobian_derivative(q_at(t), qd_at(t)),
                fd,
                epsilon = 1e-8
            );
        }
    }

    #[test]
    fn joint_rates_reproduce_cartesian_rates() {
        let kin = paper_arm();
        let q = Vector2::new(-0.4, 1.7);
        let qd = Vector2::new(0.5, -0.2);
        let xd = kin.jacobian(q) * qd;
        assert_abs_diff_eq!(
            kin.joint_velocity(q, xd).expect("regular"),
            qd,
            epsilon = 1e-12
        );
        let qdd = Vector2::new(-1.0, 2.0);
        // ẍ = J q̈ + J̇ q̇
        let xdd = kin.jacobian(q) * qdd + kin.jacobian_derivative(q, qd) * qd;
        assert_abs_diff_eq!(
            kin.joint_acceleration(q, qd, xdd).expect("regular"),
            qdd,
            epsilon = 1e-12
        );
    }

    #[test]
    fn joint_rates_refuse_a_singular_arm() {
        let kin = paper_arm();
        for q2 in [0.0, 0.05, std::f64::consts::PI - 0.05] {
            let q = Vector2::new(0.2, q2);
            assert!(matches!(
                kin.joint_velocity(q, Vector2::new(0.1, 0.0)),
                Err(PlanError::SingularJacobian { .. })
            ));
            assert!(matches!(
                kin.joint_acceleration(q, Vector2::zeros(), Vector2::new(0.1, 0.0)),
                Err(PlanError::SingularJacobian { .. })
            ));
        }
    }

    #[test]
    fn radius_and_cos_q2_are_inverse() {
        let kin = paper_arm();
        for c in [-1.0, -0.25, 0.0, 0.7, 1.0] {
            assert_abs_diff_eq!(
                kin.cos_q2_at_radius(kin.radius_at_cos_q2(c)),
                c,
                epsilon = 1e-12
            );
        }
        assert_abs_diff_eq!(kin.radius_at_cos_q2(1.0), 0.65, epsilon = 1e-15);
        assert_abs_diff_eq!(kin.radius_at_cos_q2(-1.0), 0.05, epsilon = 1e-15);
    }

    #[test]
    fn wrap_pi_lands_in_the_half_open_interval() {
        use std::f64::consts::PI;
        assert_abs_diff_eq!(wrap_pi(3.0 * PI), PI, epsilon = 1e-12);
        assert_abs_diff_eq!(wrap_pi(-PI), PI, epsilon = 1e-12);
        assert_abs_diff_eq!(wrap_pi(-1.5 * PI), 0.5 * PI, epsilon = 1e-12);
        assert_abs_diff_eq!(wrap_pi(0.3), 0.3);
    }
}
