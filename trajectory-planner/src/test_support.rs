//! The paper's arm and plan (configs/paper-common.toml), for unit tests.

use crate::{ArmConfig, DEFAULT_ACCEL_FRACTION, Elbow, PlannerConfig, Profile, ScaraKinematics};

/// Table 2 links, 0.35 m and 0.30 m.
pub fn paper_arm() -> ScaraKinematics {
    ScaraKinematics::new(&ArmConfig::with_links([0.35, 0.30])).expect("the paper's links are valid")
}

/// Fig. 5: (0.4, 0.15) m to (0.4, −0.15) m, quintic over 2 s, run of 3 s, elbow q2 > 0.
pub fn paper_planner() -> PlannerConfig {
    PlannerConfig {
        start_xy_m: [0.4, 0.15],
        end_xy_m: [0.4, -0.15],
        profile: Profile::Quintic,
        move_s: 2.0,
        duration_s: 3.0,
        elbow: Elbow::Positive,
        accel_fraction: DEFAULT_ACCEL_FRACTION,
    }
}

/// The paper's plan at 1 kHz.
pub fn paper_plan() -> crate::ContinuousPathPlan {
    crate::ContinuousPathPlan::new(&paper_planner(), &paper_arm(), 1e-3).expect("paper plan")
}
