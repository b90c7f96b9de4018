//! The continuous path precomputed at the tick rate, for the real-time loop.

use nalgebra::Vector2;

use crate::{JointReference, LinePlan, PlanError, PlannerConfig, ScaraKinematics};

/// Most samples a plan precomputes: 640 MB of references, 2.7 h at 1 kHz. Only there so that a
/// typo in `duration_s` is an error rather than an out-of-memory abort.
pub const MAX_SAMPLES: usize = 10_000_000;

/// The `[planner]` path sampled once per tick: tick k is at t = k · `period_s`, from tick 0 at
/// t = 0 to tick N = round(`duration_s` / `period_s`).
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousPathPlan {
    line: LinePlan,
    period_s: f64,
    move_end_tick: u64,
    samples: Vec<JointReference>,
    /// The last sample at rest: what [`Self::sample`] returns past the end.
    hold: JointReference,
}

impl ContinuousPathPlan {
    /// Validates the section, the path against the arm, and `period_s` (positive, finite), then
    /// evaluates every sample.
    pub fn new(
        cfg: &PlannerConfig,
        kin: &ScaraKinematics,
        period_s: f64,
    ) -> Result<Self, PlanError> {
        let line = LinePlan::new(cfg, kin)?;
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(PlanError::InvalidPeriod { period_s });
        }
        let last_tick = (cfg.duration_s / period_s).round();
        let samples = last_tick + 1.0;
        // Compared as floats: the count may not fit an integer (or be infinite).
        let fits = samples <= MAX_SAMPLES as f64;
        if !fits {
            return Err(PlanError::TooManySamples {
                duration_s: cfg.duration_s,
                period_s,
                samples,
                max_samples: MAX_SAMPLES,
            });
        }
        Ok(Self::sampled(line, period_s, last_tick as usize))
    }

    fn sampled(line: LinePlan, period_s: f64, last_tick: usize) -> Self {
        let time_s = |tick: usize| tick as f64 * period_s;
        let samples = (0..=last_tick)
            .map(|tick| line.reference_at(time_s(tick)))
            .collect();
        Self {
            line,
            period_s,
            move_end_tick: (line.move_s() / period_s).round() as u64,
            samples,
            hold: line.reference_at(time_s(last_tick)).held(),
        }
    }

    /// Samples in the run: round(`duration_s` / `period_s`) + 1.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Never true for a built plan (it has at least tick 0).
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Time between samples, seconds.
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// The tick at which the move ends, round(`move_s` / `period_s`); the hold follows.
    pub fn move_end_tick(&self) -> u64 {
        self.move_end_tick
    }

    /// Time of `tick`, seconds from the start.
    pub fn time_s(&self, tick: u64) -> f64 {
        tick as f64 * self.period_s
    }

    /// The reference for `tick`; past the end, the last pose at rest. Allocates nothing.
    pub fn sample(&self, tick: u64) -> JointReference {
        usize::try_from(tick)
            .ok()
            .and_then(|i| self.samples.get(i))
            .copied()
            .unwrap_or(self.hold)
    }

    /// θd at tick 0: where the arm must be before the run starts.
    pub fn initial_q_rad(&self) -> Vector2<f64> {
        self.line.start_q_rad()
    }

    /// The same path run from end to start with the same timing and length, starting exactly at
    /// this plan's end pose: play it after this one to go back and forth.
    #[must_use]
    pub fn reversed(&self) -> Self {
        Self::sampled(
            self.line.reversed(),
            self.period_s,
            self.samples.len().saturating_sub(1),
        )
    }

    /// All samples, tick 0 to tick N.
    pub fn samples(&self) -> &[JointReference] {
        &self.samples
    }

    /// The underlying time-continuous plan.
    pub fn line(&self) -> &LinePlan {
        &self.line
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Profile;
    use crate::test_support::{paper_arm, paper_planner};
    use approx::assert_abs_diff_eq;

    const PERIOD_S: f64 = 0.001;

    fn paper_plan(profile: Profile) -> ContinuousPathPlan {
        let cfg = PlannerConfig {
            profile,
            ..paper_planner()
        };
        ContinuousPathPlan::new(&cfg, &paper_arm(), PERIOD_S).expect("paper plan")
    }

    #[test]
    fn has_one_sample_per_tick_including_both_ends() {
        let plan = paper_plan(Profile::Quintic);
        assert_eq!(plan.len(), 3001);
        assert!(!plan.is_empty());
        assert_eq!(plan.move_end_tick(), 2000);
        assert_eq!(plan.period_s(), PERIOD_S);
        assert_eq!(plan.samples().len(), plan.len());
        assert_eq!(plan.sample(0).q_rad, plan.initial_q_rad());
        assert_eq!(plan.sample(0).xy_m, Vector2::new(0.4, 0.15));
        assert_eq!(plan.sample(2000).xy_m, Vector2::new(0.4, -0.15));
        assert_eq!(plan.sample(3000).xy_m, Vector2::new(0.4, -0.15));
        // Non-integral ratios round: 2.9996 s / 1 ms → 3000 ticks → 3001 samples.
        let cfg = PlannerConfig {
            duration_s: 2.9996,
            ..paper_planner()
        };
        let rounded = ContinuousPathPlan::new(&cfg, &paper_arm(), PERIOD_S).expect("valid");
        assert_eq!(rounded.len(), 3001);
    }

    #[test]
    fn past_the_end_is_a_hold_at_the_last_pose() {
        let cfg = PlannerConfig {
            duration_s: 2.0,
            ..paper_planner()
        };
        let plan = ContinuousPathPlan::new(&cfg, &paper_arm(), PERIOD_S).expect("valid");
        let last = plan.sample(2000);
        for tick in [2001, 5000, u64::MAX] {
            let s = plan.sample(tick);
            assert_eq!(s.q_rad, last.q_rad);
            assert_eq!(s.qd_rad_s, Vector2::zeros());
            assert_eq!(s.qdd_rad_s2, Vector2::zeros());
        }
    }

    #[test]
    fn analytic_rates_match_differences_of_the_plans_own_positions() {
        for profile in [Profile::Quintic, Profile::Trapezoidal] {
            let plan = paper_plan(profile);
            let steps = plan.line().scaling().acceleration_steps_s();
            let breaks = [0.0, 2.0]
                .into_iter()
                .chain(steps.into_iter().flatten())
                .collect::<Vec<_>>();
            let h = plan.period_s();
            let mut checked = 0;
            for tick in 1..plan.len() as u64 - 1 {
                let t = plan.time_s(tick);
                // Where θ̈d steps (trapezoid corners, start and end of the move), a difference
                // across the step measures neither side.
                if breaks.iter().any(|b| (t - b).abs() < 1.5 * h) {
                    continue;
                }
                let (lo, mid, hi) = (
                    plan.sample(tick - 1),
                    plan.sample(tick),
                    plan.sample(tick + 1),
                );
                // Central differences at h = 1 ms err by h²/6 · |θ'''| (velocity), h²/12 · |θ''''|
                // (second difference) and h²/6 · |θ''''| (acceleration from velocity). Along this
                // path |θ'''| < 6.3 rad/s³ and |θ''''| < 20 rad/s⁴ (measured), so < 3.4e-6; rounding
                // adds ~1e-16 / h² = 1e-10. Dropping the J̇ θ̇d term moves θ̈d by up to 1.6 rad/s².
                let qd_fd = (hi.q_rad - lo.q_rad) / (2.0 * h);
                let qdd_fd = (hi.q_rad - 2.0 * mid.q_rad + lo.q_rad) / (h * h);
                let qdd_from_qd = (hi.qd_rad_s - lo.qd_rad_s) / (2.0 * h);
                assert_abs_diff_eq!(qd_fd, mid.qd_rad_s, epsilon = 1e-5);
                assert_abs_diff_eq!(qdd_fd, mid.qdd_rad_s2, epsilon = 1e-5);
                assert_abs_diff_eq!(qdd_from_qd, mid.qdd_rad_s2, epsilon = 1e-5);
                checked += 1;
            }
            assert!(checked > 2900, "{profile:?}: only {checked} ticks checked");
        }
    }

    #[test]
    fn reversed_starts_where_the_original_ends() {
        let plan = paper_plan(Profile::Quintic);
        let back = plan.reversed();
        let end = plan.sample(plan.len() as u64 - 1);
        assert_eq!(back.initial_q_rad(), end.q_rad);
        assert_eq!(back.sample(0).xy_m, end.xy_m);
        assert_eq!(back.len(), plan.len());
        assert_eq!(back.move_end_tick(), plan.move_end_tick());
        // ... and ends where the original starts.
        let back_end = back.sample(back.len() as u64 - 1);
        assert_abs_diff_eq!(back_end.q_rad, plan.initial_q_rad(), epsilon = 1e-12);
        assert_eq!(back_end.xy_m, plan.sample(0).xy_m);
        // Mid-move, it moves the other way.
        assert!(back.sample(1000).qd_rad_s[0] > 0.0 && plan.sample(1000).qd_rad_s[0] < 0.0);
    }

    #[test]
    fn rejects_a_bad_period_or_an_oversized_run() {
        let (cfg, kin) = (paper_planner(), paper_arm());
        for period_s in [0.0, -0.001, f64::NAN, f64::INFINITY] {
            let err = ContinuousPathPlan::new(&cfg, &kin, period_s).expect_err("bad period");
            assert!(matches!(err, PlanError::InvalidPeriod { .. }), "{err}");
            assert_eq!(err.key(), "");
        }
        let err = ContinuousPathPlan::new(&cfg, &kin, 1e-300).expect_err("too many samples");
        assert!(matches!(err, PlanError::TooManySamples { .. }), "{err}");
        assert_eq!(err.key(), "duration_s");
    }

    #[test]
    fn config_and_path_errors_surface_with_their_keys() {
        let kin = paper_arm();
        let cases = [
            (
                PlannerConfig {
                    move_s: 0.0,
                    ..paper_planner()
                },
                "move_s",
            ),
            (
                PlannerConfig {
                    end_xy_m: [0.7, 0.0],
                    ..paper_planner()
                },
                "end_xy_m",
            ),
            (
                PlannerConfig {
                    start_xy_m: [0.02, 0.0],
                    ..paper_planner()
                },
                "start_xy_m",
            ),
        ];
        for (cfg, key) in cases {
            let err = ContinuousPathPlan::new(&cfg, &kin, PERIOD_S).expect_err("bad plan");
            assert_eq!(err.key(), key, "{err}");
            let invalid = config_rules::InvalidKey::from(err.clone()).within("planner");
            assert_eq!(invalid.key, format!("planner.{key}"));
        }
    }
}
