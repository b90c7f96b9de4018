//! The `[arm]` and `[planner]` sections of the configuration, and their rules.
//!
//! Rules that need the arm (is the path reachable, does it stay clear of the singularity) are
//! checked when the plan is built, [`crate::LinePlan::new`], and reported as [`crate::PlanError`].

use config_rules::{InvalidKey, each_in_range, finite, positive_at_most, show};
use serde::{Deserialize, Serialize};

use crate::{Elbow, Profile, TimeScaling};

/// `[arm]`: the arm's geometry.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// Link lengths L1, L2 in metres, base joint to elbow and elbow to tip (Table 2: 0.35, 0.30).
    pub link_lengths_m: [f64; 2],
    /// `[[min, max], [min, max]]` for θ1 and θ2 in rad: a live move (`scara ctl move-to`) that
    /// would leave them is refused. None (the default): no limits beyond the workspace.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_limits_rad: Option<[[f64; 2]; 2]>,
    /// The tip's speed limit for live moves, m/s (default [`DEFAULT_MAX_TIP_SPEED_M_S`]).
    #[serde(default = "default_max_tip_speed")]
    pub max_tip_speed_m_s: f64,
    /// The tip's acceleration limit for live moves, m/s² (default [`DEFAULT_MAX_TIP_ACCEL_M_S2`]).
    #[serde(default = "default_max_tip_accel")]
    pub max_tip_accel_m_s2: f64,
}

/// Default of [`ArmConfig::max_tip_speed_m_s`]: a little above the paper's line (0.28 m/s peak).
pub const DEFAULT_MAX_TIP_SPEED_M_S: f64 = 0.3;

/// Default of [`ArmConfig::max_tip_accel_m_s2`]: about twice the paper's line's peak.
pub const DEFAULT_MAX_TIP_ACCEL_M_S2: f64 = 1.0;

fn default_max_tip_speed() -> f64 {
    DEFAULT_MAX_TIP_SPEED_M_S
}

fn default_max_tip_accel() -> f64 {
    DEFAULT_MAX_TIP_ACCEL_M_S2
}

impl ArmConfig {
    /// The paper's arm geometry with `link_lengths_m` and the defaults of the other keys.
    pub fn with_links(link_lengths_m: [f64; 2]) -> Self {
        Self {
            link_lengths_m,
            joint_limits_rad: None,
            max_tip_speed_m_s: DEFAULT_MAX_TIP_SPEED_M_S,
            max_tip_accel_m_s2: DEFAULT_MAX_TIP_ACCEL_M_S2,
        }
    }
}

/// Shortest and longest link accepted (m): a SCARA link is centimetres to about a metre.
pub const LINK_LENGTH_RANGE_M: [f64; 2] = [0.01, 5.0];

/// Largest |x| or |y| of a path point (m); reachability by the arm is checked with the plan.
pub const MAX_XY_M: f64 = 10.0;

/// Longest move and run accepted (s): the planner precomputes every sample of the run (600 000
/// at 1 kHz). Longer runs repeat the path (`--cycles`) or hold its end (`--duration`).
pub const MAX_RUN_S: f64 = 600.0;

impl ArmConfig {
    /// Each link in [`LINK_LENGTH_RANGE_M`]; ordered joint limits within
    /// ±[`crate::MAX_JOINT_LIMIT_RAD`]; positive tip limits (at most the job's typo guards).
    pub fn validate(&self) -> Result<(), InvalidKey> {
        let [lo, hi] = LINK_LENGTH_RANGE_M;
        each_in_range("link_lengths_m", &self.link_lengths_m, lo, hi)?;
        if let Some(limits) = &self.joint_limits_rad {
            crate::job_config::validate_joint_limits("joint_limits_rad", limits)?;
        }
        positive_at_most(
            "max_tip_speed_m_s",
            self.max_tip_speed_m_s,
            crate::MAX_SPEED_LIMIT_M_S,
        )?;
        positive_at_most(
            "max_tip_accel_m_s2",
            self.max_tip_accel_m_s2,
            crate::MAX_ACCEL_LIMIT_M_S2,
        )
    }
}

/// Default of [`PlannerConfig::accel_fraction`].
pub const DEFAULT_ACCEL_FRACTION: f64 = 0.25;

fn default_accel_fraction() -> f64 {
    DEFAULT_ACCEL_FRACTION
}

/// `[planner]`: the continuous path (Fig. 5), a straight line in the x-y plane.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerConfig {
    /// Where the tip starts, x-y in metres in the base frame.
    pub start_xy_m: [f64; 2],
    /// Where the tip ends. Equal to the start is allowed: the plan is then a hold.
    pub end_xy_m: [f64; 2],
    /// Time scaling of the move.
    pub profile: Profile,
    /// Duration of the move in seconds; positive.
    pub move_s: f64,
    /// Duration of the run in seconds, at least `move_s`: the tip holds at the end point after the move.
    pub duration_s: f64,
    /// Inverse-kinematics branch, kept along the whole path.
    pub elbow: Elbow,
    /// Trapezoidal profile only: the share of `move_s` spent accelerating, and again decelerating.
    /// In (0, 0.5]; 0.5 is a triangular velocity profile. Default 0.25. Checked for every profile.
    #[serde(default = "default_accel_fraction")]
    pub accel_fraction: f64,
}

impl PlannerConfig {
    /// Finite points; `duration_s >= move_s > 0`; `accel_fraction` in (0, 0.5].
    pub fn validate(&self) -> Result<(), InvalidKey> {
        self.time_scaling().map(|_| ())
    }

    /// The validated time scaling of the move; also checks the points and `duration_s`.
    pub fn time_scaling(&self) -> Result<TimeScaling, InvalidKey> {
        each_in_range("start_xy_m", &self.start_xy_m, -MAX_XY_M, MAX_XY_M)?;
        each_in_range("end_xy_m", &self.end_xy_m, -MAX_XY_M, MAX_XY_M)?;
        finite("move_s", self.move_s)?;
        if self.move_s > MAX_RUN_S {
            positive_at_most("move_s", self.move_s, MAX_RUN_S)?;
        }
        let scaling = TimeScaling::new(self.profile, self.move_s, self.accel_fraction)?;
        finite("duration_s", self.duration_s)?;
        if self.duration_s > MAX_RUN_S {
            return Err(InvalidKey::new(
                "duration_s",
                format!(
                    "must not exceed {MAX_RUN_S} s: the planner precomputes the whole run; \
                     repeat the path or hold its end for longer runs (got {})",
                    show(self.duration_s)
                ),
            ));
        }
        if self.duration_s < self.move_s {
            return Err(InvalidKey::new(
                "duration_s",
                format!(
                    "must be at least move_s = {} s: the run contains the move (got {})",
                    self.move_s, self.duration_s
                ),
            ));
        }
        Ok(scaling)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::paper_planner;

    fn paper_common() -> toml::Table {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/paper-common.toml");
        let text = std::fs::read_to_string(path).expect("configs/paper-common.toml is in the repo");
        toml::from_str(&text).expect("paper-common.toml is valid TOML")
    }

    #[test]
    fn paper_common_sections_deserialize_and_build_the_plan() {
        let file = paper_common();
        let arm: ArmConfig = file["arm"].clone().try_into().expect("[arm] deserializes");
        let planner: PlannerConfig = file["planner"]
            .clone()
            .try_into()
            .expect("[planner] deserializes");
        let period_s = file["system"]["tick_period_s"]
            .as_float()
            .expect("system.tick_period_s is a float");
        assert_eq!(arm.link_lengths_m, [0.35, 0.30]);
        assert_eq!(planner, paper_planner());
        arm.validate().expect("paper [arm] is valid");
        planner.validate().expect("paper [planner] is valid");

        let kin = crate::ScaraKinematics::new(&arm).expect("valid arm");
        let plan = crate::ContinuousPathPlan::new(&planner, &kin, period_s).expect("paper plan");
        assert_eq!(plan.len(), 3001);
        assert_eq!(plan.move_end_tick(), 2000);
        approx::assert_abs_diff_eq!(
            kin.forward(plan.initial_q_rad()),
            nalgebra::Vector2::new(0.4, 0.15),
            epsilon = 1e-12
        );
    }

    #[test]
    fn unknown_keys_and_profiles_are_refused() {
        let mut planner = paper_common()["planner"].clone();
        let table = planner.as_table_mut().expect("[planner] is a table");
        table.insert("move_ms".into(), toml::Value::Float(2000.0));
        assert!(planner.clone().try_into::<PlannerConfig>().is_err());

        let mut planner = paper_common()["planner"].clone();
        let table = planner.as_table_mut().expect("[planner] is a table");
        table.insert("profile".into(), toml::Value::String("cubic".into()));
        assert!(planner.try_into::<PlannerConfig>().is_err());

        let arm: Result<ArmConfig, _> = toml::from_str("link_lengths_m = [0.35, 0.30]\nlinks = 2");
        assert!(arm.is_err());
    }

    #[test]
    fn accel_fraction_defaults_and_trapezoidal_parses() {
        let planner: PlannerConfig = toml::from_str(
            "start_xy_m = [0.4, 0.15]\nend_xy_m = [0.4, -0.15]\nprofile = \"trapezoidal\"\n\
             move_s = 2.0\nduration_s = 3.0\nelbow = \"negative\"",
        )
        .expect("a complete [planner]");
        assert_eq!(planner.accel_fraction, 0.25);
        assert_eq!(planner.profile, Profile::Trapezoidal);
        assert_eq!(planner.elbow, Elbow::Negative);
    }

    #[test]
    fn validation_names_the_bad_key() {
        type Spoil = fn(&mut PlannerConfig);
        let cases: [(Spoil, &str); 7] = [
            (|c| c.move_s = 0.0, "move_s"),
            (|c| c.move_s = -1.0, "move_s"),
            (|c| c.duration_s = 1.5, "duration_s"),
            (|c| c.duration_s = f64::NAN, "duration_s"),
            (|c| c.accel_fraction = 0.6, "accel_fraction"),
            (|c| c.start_xy_m[1] = f64::INFINITY, "start_xy_m[1]"),
            (|c| c.end_xy_m[0] = f64::NAN, "end_xy_m[0]"),
        ];
        for (spoil, key) in cases {
            let mut cfg = paper_planner();
            spoil(&mut cfg);
            let err = cfg.validate().expect_err("spoiled config must be rejected");
            assert_eq!(err.key, key, "{err}");
        }
        let err = PlannerConfig {
            duration_s: 1.5,
            ..paper_planner()
        }
        .validate()
        .expect_err("shorter run than move");
        assert_eq!(
            err.rule,
            "must be at least move_s = 2 s: the run contains the move (got 1.5)"
        );
        // duration_s == move_s is a run that ends with the move.
        let exact = PlannerConfig {
            duration_s: 2.0,
            ..paper_planner()
        };
        assert!(exact.validate().is_ok());

        for (links, key) in [
            ([0.0, 0.3], "link_lengths_m[0]"),
            ([0.35, -0.3], "link_lengths_m[1]"),
            ([f64::NAN, 0.3], "link_lengths_m[0]"),
        ] {
            let arm = ArmConfig::with_links(links);
            assert_eq!(arm.validate().expect_err("bad links").key, key);
            assert_eq!(
                crate::ScaraKinematics::new(&arm)
                    .expect_err("bad links")
                    .key,
                key
            );
        }
    }
}
