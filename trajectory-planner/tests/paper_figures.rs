//! The paper path (Fig. 5) as configs/paper-common.toml sets it reproduces the figures in
//! docs/model.md ("The path"): q1 −0.410 → −1.127 rad, q2 1.714 → 1.823 → 1.714 rad (axis 2
//! reverses), peak |θ̇d| ≈ 0.72, 0.20 rad/s.

use trajectory_planner::{ArmConfig, ContinuousPathPlan, PlannerConfig, ScaraKinematics};

fn paper_plan() -> ContinuousPathPlan {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/paper-common.toml");
    let text = std::fs::read_to_string(path).expect("configs/paper-common.toml is in the repo");
    let file: toml::Table = toml::from_str(&text).expect("valid TOML");
    let arm: ArmConfig = file["arm"].clone().try_into().expect("[arm]");
    let planner: PlannerConfig = file["planner"].clone().try_into().expect("[planner]");
    let period_s = file["system"]["tick_period_s"]
        .as_float()
        .expect("tick period");
    let kin = ScaraKinematics::new(&arm).expect("valid arm");
    ContinuousPathPlan::new(&planner, &kin, period_s).expect("the paper path is valid")
}

/// The figures are printed rounded to `decimals`; a value reproduces one if it rounds to it.
fn assert_rounds_to(what: &str, value: f64, printed: f64, decimals: i32) {
    let scale = 10f64.powi(decimals);
    assert!(
        ((value * scale).round() - printed * scale).abs() < 1e-6,
        "{what}: {value} does not round to {printed}"
    );
}

#[test]
fn joint_angles_at_start_middle_and_end() {
    let plan = paper_plan();
    let (start, end) = (plan.sample(0), plan.sample(plan.move_end_tick()));
    let middle = plan.sample(plan.move_end_tick() / 2);
    assert_rounds_to("q1 start", start.q_rad[0], -0.410, 3);
    assert_rounds_to("q1 end", end.q_rad[0], -1.127, 3);
    assert_rounds_to("q2 start", start.q_rad[1], 1.714, 3);
    assert_rounds_to("q2 middle", middle.q_rad[1], 1.823, 3);
    assert_rounds_to("q2 end", end.q_rad[1], 1.714, 3);
    // q2 peaks in the middle, where the line passes nearest the base (x = 0.4 m, y = 0).
    let q2_max = plan
        .samples()
        .iter()
        .map(|s| s.q_rad[1])
        .fold(f64::MIN, f64::max);
    assert_eq!(q2_max, middle.q_rad[1]);
    // The whole run holds the end pose after the move.
    assert_eq!(plan.sample(plan.len() as u64 - 1).q_rad, end.q_rad);
}

#[test]
fn axis1_turns_one_way_and_axis2_reverses_once_at_the_middle() {
    let plan = paper_plan();
    let moving = &plan.samples()[1..plan.move_end_tick() as usize];
    assert!(
        moving.iter().all(|s| s.qd_rad_s[0] < 0.0),
        "q1 decreases throughout"
    );
    // Ticks k at which θ̇d2 has another sign than at k − 1. At tick 1000 (t = 1 s, nearest the
    // base) θ̇d2 is zero up to rounding, so the change shows at 1000, 1001 or both.
    let reversals: Vec<u64> = (2..plan.move_end_tick())
        .filter(|&k| plan.sample(k - 1).qd_rad_s[1].signum() != plan.sample(k).qd_rad_s[1].signum())
        .collect();
    assert!(
        !reversals.is_empty() && reversals.iter().all(|k| (1000..=1001).contains(k)),
        "axis 2 reversals at ticks {reversals:?}"
    );
    assert!(plan.sample(500).qd_rad_s[1] > 0.0 && plan.sample(1500).qd_rad_s[1] < 0.0);
}

#[test]
fn peak_joint_velocities() {
    let plan = paper_plan();
    let peak = |axis: usize| {
        plan.samples()
            .iter()
            .map(|s| s.qd_rad_s[axis].abs())
            .fold(0.0, f64::max)
    };
    assert_rounds_to("peak |qd1|", peak(0), 0.72, 2);
    assert_rounds_to("peak |qd2|", peak(1), 0.20, 2);
}
