//! The continuous path (Fig. 5) as a pure function of time: a straight x-y line, time-scaled,
//! through inverse kinematics to θd, θ̇d, θ̈d.
//!
//! x(t) = start + σ(t) (end − start), ẋ = σ̇ (end − start), ẍ = σ̈ (end − start);
//! θd = IK(x), θ̇d = J⁻¹ ẋ, θ̈d = J⁻¹ (ẍ − J̇ θ̇d). Analytic throughout: no finite differences.

use nalgebra::Vector2;

use crate::workspace::check_segment;
use crate::{Elbow, JointReference, PlanError, PlannerConfig, ScaraKinematics, TimeScaling};

/// A validated straight-line plan, evaluated at any time without precomputation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinePlan {
    kin: ScaraKinematics,
    start_xy_m: Vector2<f64>,
    end_xy_m: Vector2<f64>,
    scaling: TimeScaling,
    duration_s: f64,
    elbow: Elbow,
    /// θd at the start. q1 need not be wrapped: a reversed plan starts at the forward plan's
    /// end, as unwrapped as that is.
    start_q_rad: Vector2<f64>,
    /// atan2(L2 sin q2, L1 + L2 cos q2) at the start.
    start_link1_offset_rad: f64,
}

impl LinePlan {
    /// Checks the section's values and that the whole segment is reachable and clear of the
    /// singularity; after that, [`Self::reference_at`] cannot fail.
    pub fn new(cfg: &PlannerConfig, kin: &ScaraKinematics) -> Result<Self, PlanError> {
        let scaling = cfg.time_scaling()?;
        let start_xy_m = Vector2::from(cfg.start_xy_m);
        let end_xy_m = Vector2::from(cfg.end_xy_m);
        check_segment(kin, start_xy_m, end_xy_m)?;
        let start_q_rad = kin.inverse(start_xy_m, cfg.elbow)?;
        Ok(Self::anchored(
            *kin,
            [start_xy_m, end_xy_m],
            scaling,
            cfg.duration_s,
            cfg.elbow,
            start_q_rad,
        ))
    }

    /// A line from the arm's pose `start_q_rad` (at rest, as unwrapped as it is) to
    /// `end_xy_m`, timed by `scaling`: a live move from where the reference stands. Checks that
    /// the segment is reachable and clear of the singularity, and that the pose is on the
    /// `elbow` branch.
    pub fn from_pose(
        kin: &ScaraKinematics,
        start_q_rad: Vector2<f64>,
        end_xy_m: Vector2<f64>,
        scaling: TimeScaling,
        elbow: Elbow,
    ) -> Result<Self, PlanError> {
        let start_xy_m = kin.forward(start_q_rad);
        check_segment(kin, start_xy_m, end_xy_m)?;
        if start_q_rad[1] * elbow.sign() <= 0.0 {
            return Err(PlanError::ThroughSingularity {
                key: "start_xy_m",
                xy_m: start_xy_m.into(),
                radius_m: start_xy_m.norm(),
                abs_sin_q2: start_q_rad[1].sin().abs(),
                min_abs_sin_q2: crate::MIN_ABS_SIN_Q2,
                min_radius_m: kin.min_reach_m(),
                max_radius_m: kin.max_reach_m(),
            });
        }
        let duration_s = scaling.move_s();
        Ok(Self::anchored(
            *kin,
            [start_xy_m, end_xy_m],
            scaling,
            duration_s,
            elbow,
            start_q_rad,
        ))
    }

    /// θd at the fraction `f` in [0, 1] of the way along the line (not of the time).
    pub fn q_at_fraction(&self, f: f64) -> Vector2<f64> {
        self.q_at(self.start_xy_m.lerp(&self.end_xy_m, f))
    }

    fn anchored(
        kin: ScaraKinematics,
        [start_xy_m, end_xy_m]: [Vector2<f64>; 2],
        scaling: TimeScaling,
        duration_s: f64,
        elbow: Elbow,
        start_q_rad: Vector2<f64>,
    ) -> Self {
        Self {
            kin,
            start_xy_m,
            end_xy_m,
            scaling,
            duration_s,
            elbow,
            start_q_rad,
            start_link1_offset_rad: kin.link1_offset_rad(start_q_rad[1]),
        }
    }

    /// The reference at `t_s` seconds from the start. Before 0 it holds the start, from
    /// `move_s` on the end, at rest. Allocates nothing.
    pub fn reference_at(&self, t_s: f64) -> JointReference {
        let progress = self.scaling.at(t_s);
        let along = self.end_xy_m - self.start_xy_m;
        // lerp is exact at both ends (σ = 0 and σ = 1).
        let xy_m = self.start_xy_m.lerp(&self.end_xy_m, progress.sigma);
        let q_rad = self.q_at(xy_m);
        let qd_rad_s = self
            .kin
            .solve_jacobian(q_rad, along * progress.sigma_d_per_s);
        let qdd_rad_s2 =
            self.kin
                .acceleration_unchecked(q_rad, qd_rad_s, along * progress.sigma_dd_per_s2);
        JointReference {
            q_rad,
            qd_rad_s,
            qdd_rad_s2,
            xy_m,
        }
    }

    /// The same segment from end to start, same timing, starting exactly at this plan's end pose
    /// (q1 included, unwrapped), so the two can run back to back.
    #[must_use]
    pub fn reversed(&self) -> Self {
        let end_q_rad = self.reference_at(self.scaling.move_s()).q_rad;
        Self::anchored(
            self.kin,
            [self.end_xy_m, self.start_xy_m],
            self.scaling,
            self.duration_s,
            self.elbow,
            end_q_rad,
        )
    }

    /// θd at `t = 0`.
    pub fn start_q_rad(&self) -> Vector2<f64> {
        self.start_q_rad
    }

    /// Start of the line, metres.
    pub fn start_xy_m(&self) -> Vector2<f64> {
        self.start_xy_m
    }

    /// End of the line, metres.
    pub fn end_xy_m(&self) -> Vector2<f64> {
        self.end_xy_m
    }

    /// The time scaling of the move.
    pub fn scaling(&self) -> TimeScaling {
        self.scaling
    }

    /// Duration of the move, seconds.
    pub fn move_s(&self) -> f64 {
        self.scaling.move_s()
    }

    /// Duration of the run (move, then hold), seconds.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// The inverse-kinematics branch.
    pub fn elbow(&self) -> Elbow {
        self.elbow
    }

    /// The arm's kinematics.
    pub fn kinematics(&self) -> &ScaraKinematics {
        &self.kin
    }

    /// Inverse kinematics continuous along the path: q2 on the fixed elbow branch, and
    /// q1 = (polar angle of the tip) − atan2(L2 sin q2, L1 + L2 cos q2) with the polar angle
    /// measured as the angle swept from the start. That sweep stays inside (−π, π) because the
    /// segment misses the base (checked in `new`), so q1 never jumps by 2π where atan2 would.
    fn q_at(&self, xy_m: Vector2<f64>) -> Vector2<f64> {
        let start = self.start_xy_m;
        let swept_rad = start.perp(&xy_m).atan2(start.dot(&xy_m));
        let q2 = self
            .kin
            .elbow_q2(self.kin.cos_q2_at_radius(xy_m.norm()), self.elbow);
        let q1 = self.start_q_rad[0] + swept_rad
            - (self.kin.link1_offset_rad(q2) - self.start_link1_offset_rad);
        Vector2::new(q1, q2)
    }
}

/// The reference of the `[planner]` plan at `t_s`, without precomputation: builds a [`LinePlan`]
/// (all the checks) each call. For repeated use build the [`LinePlan`] once.
pub fn reference_at(
    cfg: &PlannerConfig,
    kin: &ScaraKinematics,
    t_s: f64,
) -> Result<JointReference, PlanError> {
    Ok(LinePlan::new(cfg, kin)?.reference_at(t_s))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Profile;
    use crate::test_support::{paper_arm, paper_planner};
    use approx::assert_abs_diff_eq;

    #[test]
    fn every_reference_puts_the_tip_on_the_line() {
        let kin = paper_arm();
        let plan = LinePlan::new(&paper_planner(), &kin).expect("paper plan");
        for i in 0..=300 {
            let r = plan.reference_at(f64::from(i) * 0.01);
            assert_abs_diff_eq!(kin.forward(r.q_rad), r.xy_m, epsilon = 1e-12);
            assert_abs_diff_eq!(r.xy_m[0], 0.4, epsilon = 1e-15);
            // The tip velocity from the joint rates points along the line (x constant).
            let xd = kin.jacobian(r.q_rad) * r.qd_rad_s;
            assert_abs_diff_eq!(xd[0], 0.0, epsilon = 1e-12);
            assert!(r.q_rad[1] > 0.0, "elbow stays positive");
        }
    }

    #[test]
    fn agrees_with_the_public_kinematics() {
        let kin = paper_arm();
        let cfg = paper_planner();
        let plan = LinePlan::new(&cfg, &kin).expect("paper plan");
        for t in [0.3, 0.7, 1.0, 1.6] {
            let r = plan.reference_at(t);
            let s = plan.scaling().at(t);
            let along = plan.end_xy_m() - plan.start_xy_m();
            assert_abs_diff_eq!(
                kin.inverse(r.xy_m, cfg.elbow).expect("on the path"),
                r.q_rad,
                epsilon = 1e-12
            );
            let qd = kin
                .joint_velocity(r.q_rad, along * s.sigma_d_per_s)
                .expect("regular");
            let qdd = kin
                .joint_acceleration(r.q_rad, qd, along * s.sigma_dd_per_s2)
                .expect("regular");
            assert_eq!(r.qd_rad_s, qd);
            assert_eq!(r.qdd_rad_s2, qdd);
            assert_eq!(reference_at(&cfg, &kin, t), Ok(r));
        }
    }

    #[test]
    fn q1_stays_continuous_across_the_atan2_cut() {
        // A line crossing the negative x axis, where atan2(y, x) jumps from π to −π.
        let kin = paper_arm();
        let cfg = PlannerConfig {
            start_xy_m: [-0.4, 0.15],
            end_xy_m: [-0.4, -0.15],
            ..paper_planner()
        };
        let plan = LinePlan::new(&cfg, &kin).expect("reachable line");
        let mut previous = plan.reference_at(0.0).q_rad;
        for i in 1..=2000 {
            let r = plan.reference_at(f64::from(i) * 0.001);
            // Joint rates stay below 1 rad/s here, so a 1 ms step moves < 1 mrad; a wrap would be 2π.
            assert!((r.q_rad - previous).amax() < 1e-3, "jump at tick {i}");
            assert_abs_diff_eq!(kin.forward(r.q_rad), r.xy_m, epsilon = 1e-12);
            previous = r.q_rad;
        }
    }

    #[test]
    fn holds_before_the_start_and_after_the_move() {
        let kin = paper_arm();
        let plan = LinePlan::new(&paper_planner(), &kin).expect("paper plan");
        let before = plan.reference_at(-1.0);
        assert_eq!(before.q_rad, plan.start_q_rad());
        assert_eq!(before.qd_rad_s, Vector2::zeros());
        for t in [2.0, 2.5, 3.0, 10.0] {
            let r = plan.reference_at(t);
            assert_eq!(r.xy_m, Vector2::new(0.4, -0.15));
            assert_eq!(r.qd_rad_s, Vector2::zeros());
            assert_eq!(r.qdd_rad_s2, Vector2::zeros());
        }
    }

    #[test]
    fn reversed_runs_the_same_points_backwards() {
        let kin = paper_arm();
        for profile in [Profile::Quintic, Profile::Trapezoidal] {
            let cfg = PlannerConfig {
                profile,
                ..paper_planner()
            };
            let forward = LinePlan::new(&cfg, &kin).expect("paper plan");
            let back = forward.reversed();
            assert_eq!(back.start_q_rad(), forward.reference_at(2.0).q_rad);
            // Both profiles are symmetric: σ_back(t) = 1 − σ(T − t), so the pose at t backwards
            // is the pose at T − t forwards and the velocity flips sign. The two are computed
            // from opposite ends (lerp, σ vs 1 − σ), so they agree to rounding of O(1) values.
            for i in 0..=20 {
                let t = f64::from(i) * 0.1;
                let (b, f) = (back.reference_at(t), forward.reference_at(2.0 - t));
                assert_abs_diff_eq!(b.q_rad, f.q_rad, epsilon = 1e-12);
                assert_abs_diff_eq!(b.qd_rad_s, -f.qd_rad_s, epsilon = 1e-12);
                assert_abs_diff_eq!(b.qdd_rad_s2, f.qdd_rad_s2, epsilon = 1e-12);
            }
            assert_abs_diff_eq!(
                back.reversed().start_q_rad(),
                forward.start_q_rad(),
                epsilon = 1e-12
            );
        }
    }

    #[test]
    fn a_point_to_itself_is_a_hold() {
        let kin = paper_arm();
        let cfg = PlannerConfig {
            end_xy_m: [0.4, 0.15],
            ..paper_planner()
        };
        let plan = LinePlan::new(&cfg, &kin).expect("a hold");
        let r = plan.reference_at(1.0);
        assert_eq!(r.q_rad, plan.start_q_rad());
        assert_eq!(r.qd_rad_s, Vector2::zeros());
        assert_eq!(r.qdd_rad_s2, Vector2::zeros());
    }
}
