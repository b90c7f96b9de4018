//! Multi-segment jobs through the public API: continuity, limits, kinematics, refusals, dwells.

use nalgebra::Vector2;
use trajectory_planner::{
    ArmConfig, Elbow, JobConfig, JobPathPlan, JobPlan, PlanError, ScaraKinematics, SegmentConfig,
};

const PERIOD_S: f64 = 0.001;
const MAX_SPEED_M_S: f64 = 0.25;
const MAX_ACCEL_M_S2: f64 = 1.5;
/// Rounding slack on limits compared as floats.
const SLACK: f64 = 1e-9;

fn paper_arm() -> ScaraKinematics {
    ScaraKinematics::new(&ArmConfig::with_links([0.35, 0.30])).expect("the paper's links are valid")
}

fn line(x: f64, y: f64) -> SegmentConfig {
    SegmentConfig::Line {
        to_m: [x, y],
        dwell_s: None,
    }
}

fn arc(center_m: [f64; 2], to_m: [f64; 2], clockwise: bool) -> SegmentConfig {
    SegmentConfig::Arc {
        center_m,
        to_m,
        clockwise,
        dwell_s: None,
    }
}

fn job(segments: Vec<SegmentConfig>, blend_radius_m: f64) -> JobConfig {
    JobConfig {
        start_xy_m: [0.4, 0.15],
        elbow: Elbow::Positive,
        max_speed_m_s: MAX_SPEED_M_S,
        max_accel_m_s2: MAX_ACCEL_M_S2,
        blend_radius_m,
        joint_limits_rad: None,
        segments,
    }
}

/// Eight segments: lines and arcs, tangent joins, two blended 90° and 108° corners, a dwell,
/// a stop after it.
fn mixed_job() -> JobConfig {
    job(
        vec![
            line(0.4, -0.1),
            arc([0.3, -0.1], [0.3, -0.2], true), // tangent to the line before and after
            line(0.15, -0.2),
            line(0.15, 0.05), // 90° corner, blended
            arc([0.25, 0.05], [0.35, 0.05], true),
            line(0.35, -0.05),
            SegmentConfig::Line {
                to_m: [0.5, 0.0], // 108° corner, blended
                dwell_s: Some(0.3),
            },
            line(0.45, 0.2),
        ],
        0.02,
    )
}

fn mixed_plan() -> JobPathPlan {
    JobPathPlan::new(&mixed_job(), &paper_arm(), PERIOD_S).expect("the mixed job is valid")
}

/// Corners between arcs, and between arcs and lines, none tangent: all blended.
fn arc_corner_job() -> JobConfig {
    job(
        vec![
            line(0.4, 0.0),
            arc([0.4, -0.1], [0.3, -0.1], false), // line → arc, 90° right
            arc([0.3, -0.2], [0.4, -0.2], true),  // arc → arc, 90° left
            line(0.5, -0.25),                     // arc → line, 63° left
            arc([0.4, -0.25], [0.4, -0.15], false),
        ],
        0.02,
    )
}

#[test]
fn the_mixed_job_is_continuous_within_its_limits_and_ends_at_rest() {
    let plan = mixed_plan();
    let (dx, dv) = check_continuity_and_limits(&plan, [0.45, 0.2]);
    println!(
        "mixed job: {:.4} s, {} samples, largest per-tick |dx| {dx:.3e} m, |dv| {dv:.3e} m/s",
        plan.job().duration_s(),
        plan.len()
    );
}

#[test]
fn corners_with_arcs_are_blended_continuously() {
    let plan = JobPathPlan::new(&arc_corner_job(), &paper_arm(), PERIOD_S).expect("valid");
    assert_eq!(plan.job().stops_s().count(), 0, "every corner blended");
    let (dx, dv) = check_continuity_and_limits(&plan, [0.4, -0.15]);
    println!(
        "arc-corner job: {:.4} s, {} samples, largest per-tick |dx| {dx:.3e} m, |dv| {dv:.3e} m/s",
        plan.job().duration_s(),
        plan.len()
    );
    // Without blends each of the four corners is a stop.
    let stopping = JobConfig {
        blend_radius_m: 0.0,
        ..arc_corner_job()
    };
    let plan = JobPathPlan::new(&stopping, &paper_arm(), PERIOD_S).expect("valid");
    assert_eq!(plan.job().stops_s().count(), 4);
    check_continuity_and_limits(&plan, [0.4, -0.15]);
}

/// Starts at the job's start and ends at `end_m`, at rest; per-tick jumps, speed and
/// accelerations within the limits; velocity the derivative of position. Returns the largest
/// per-tick jumps in position and velocity.
fn check_continuity_and_limits(plan: &JobPathPlan, end_m: [f64; 2]) -> (f64, f64) {
    let s = plan.samples();
    assert!(s.len() > 1000, "{} samples", s.len());
    let (first, last) = (s[0].tip, s[s.len() - 1].tip);
    assert_eq!(first.xy_m, Vector2::new(0.4, 0.15));
    assert_eq!(first.velocity_m_s, Vector2::zeros());
    assert!(
        (last.xy_m - Vector2::from(end_m)).norm() < 1e-12,
        "{last:?}"
    );
    assert_eq!(last.velocity_m_s, Vector2::zeros());
    assert_eq!(plan.state(u64::MAX).tip, last);
    // Velocity can change by at most |a| h per tick, |a| ≤ √2 a_max (tangential and normal
    // each ≤ a_max); position by at most v_max h. A missing blend or a speed jump breaks these.
    let max_dv = 2f64.sqrt() * MAX_ACCEL_M_S2 * PERIOD_S + SLACK;
    let (mut worst_dx, mut worst_dv) = (0.0_f64, 0.0_f64);
    for pair in s.windows(2) {
        let (a, b) = (pair[0].tip, pair[1].tip);
        worst_dx = worst_dx.max((b.xy_m - a.xy_m).norm());
        worst_dv = worst_dv.max((b.velocity_m_s - a.velocity_m_s).norm());
    }
    assert!(
        worst_dx <= MAX_SPEED_M_S * PERIOD_S + SLACK,
        "dx {worst_dx}"
    );
    assert!(worst_dv <= max_dv, "dv {worst_dv}");
    for (tick, state) in s.iter().enumerate() {
        let tip = state.tip;
        let speed = tip.velocity_m_s.norm();
        assert!(speed <= MAX_SPEED_M_S + SLACK, "tick {tick}: {speed} m/s");
        let (tangential, normal) = if speed > 1e-9 {
            let t = tip.velocity_m_s / speed;
            (tip.accel_m_s2.dot(&t), t.perp(&tip.accel_m_s2))
        } else {
            (tip.accel_m_s2.norm(), 0.0)
        };
        assert!(tangential.abs() <= MAX_ACCEL_M_S2 + SLACK, "tick {tick}");
        assert!(
            normal.abs() <= MAX_ACCEL_M_S2 + SLACK,
            "tick {tick}: {normal}"
        );
    }
    // The velocity is the derivative of the position: central differences agree within
    // h/2 · |a|max (the acceleration steps, so no better bound holds at every tick).
    for k in 1..s.len() - 1 {
        let fd = (s[k + 1].tip.xy_m - s[k - 1].tip.xy_m) / (2.0 * PERIOD_S);
        let err = (fd - s[k].tip.velocity_m_s).norm();
        assert!(
            err <= 0.5 * PERIOD_S * 2f64.sqrt() * MAX_ACCEL_M_S2 + SLACK,
            "tick {k}: {err}"
        );
    }
    (worst_dx, worst_dv)
}

#[test]
fn the_mixed_job_reaches_its_cruise_speed_and_blends_its_corners() {
    let plan = mixed_plan();
    let peak = plan
        .samples()
        .iter()
        .map(|s| s.tip.velocity_m_s.norm())
        .fold(0.0, f64::max);
    assert!(peak > 0.99 * MAX_SPEED_M_S, "peak {peak}");
    // Stops only at the dwell: the blended corners and tangent joins are passed moving.
    let stops: Vec<(f64, f64)> = plan.job().stops_s().collect();
    assert_eq!(stops.len(), 1, "{stops:?}");
    // Near the 90° corner (0.15, -0.2) the tip passes at the blend's speed limit √(a r), no stop,
    // and no closer to the corner than the blend allows: r (√2 − 1) ≈ 8.3 mm.
    let corner = Vector2::new(0.15, -0.2);
    let nearest = plan
        .samples()
        .iter()
        .min_by(|a, b| {
            let da = (a.tip.xy_m - corner).norm();
            let db = (b.tip.xy_m - corner).norm();
            da.total_cmp(&db)
        })
        .expect("samples");
    let gap = (nearest.tip.xy_m - corner).norm();
    assert!((gap - 0.02 * (2f64.sqrt() - 1.0)).abs() < 2e-4, "gap {gap}");
    let v = nearest.tip.velocity_m_s.norm();
    assert!(
        (v - (MAX_ACCEL_M_S2 * 0.02).sqrt()).abs() < 1e-6,
        "{v} m/s at the corner"
    );
}

#[test]
fn the_joint_references_follow_the_tip_and_are_consistent() {
    let kin = paper_arm();
    check_joints(&mixed_plan(), &kin);
    check_joints(
        &JobPathPlan::new(&arc_corner_job(), &kin, PERIOD_S).expect("valid"),
        &kin,
    );
}

/// θd puts the tip where the plan says, θ̇d and θ̈d give its velocity and acceleration; θd is
/// continuous and θ̇d agrees with its central differences.
fn check_joints(plan: &JobPathPlan, kin: &ScaraKinematics) {
    let s = plan.samples();
    assert_eq!(s[0].reference.q_rad, plan.initial_q_rad());
    let max_qd = s
        .iter()
        .map(|x| x.reference.qd_rad_s.amax())
        .fold(0.0, f64::max);
    let max_qdd = s
        .iter()
        .map(|x| x.reference.qdd_rad_s2.amax())
        .fold(0.0, f64::max);
    let mut worst_fd = 0.0_f64;
    for k in 0..s.len() {
        let r = s[k].reference;
        assert!(
            (kin.forward(r.q_rad) - s[k].tip.xy_m).norm() < 1e-12,
            "tick {k}"
        );
        assert!((kin.jacobian(r.q_rad) * r.qd_rad_s - s[k].tip.velocity_m_s).norm() < 1e-12);
        let xdd = kin.jacobian(r.q_rad) * r.qdd_rad_s2
            + kin.jacobian_derivative(r.q_rad, r.qd_rad_s) * r.qd_rad_s;
        assert!((xdd - s[k].tip.accel_m_s2).norm() < 1e-9, "tick {k}");
        assert!(r.q_rad[1] > 0.0, "elbow stays positive");
        if k == 0 || k + 1 == s.len() {
            continue;
        }
        // θd continuous: no step larger than the fastest joint moves in a tick (a 2π wrap or a
        // branch flip would be far larger).
        let dq = (s[k + 1].reference.q_rad - r.q_rad).amax();
        assert!(dq <= max_qd * PERIOD_S * 1.01 + SLACK, "tick {k}: {dq}");
        // θ̇d against central differences of θd: within h/2 · |θ̈d|max (2 % margin for the
        // maximum between ticks).
        let fd = (s[k + 1].reference.q_rad - s[k - 1].reference.q_rad) / (2.0 * PERIOD_S);
        let err = (fd - r.qd_rad_s).amax();
        worst_fd = worst_fd.max(err);
        assert!(err <= 0.5 * PERIOD_S * max_qdd * 1.02, "tick {k}: {err}");
    }
    println!(
        "joints: |qd|max {max_qd:.3} rad/s, |qdd|max {max_qdd:.3} rad/s², worst fd error {worst_fd:.3e} rad/s"
    );
}

#[test]
fn arc_points_lie_at_the_radius() {
    let kin = paper_arm();
    for (to_m, clockwise) in [
        ([0.3, 0.1], false),
        ([0.3, -0.1], true),
        ([0.4, 0.0], false),
    ] {
        let cfg = JobConfig {
            start_xy_m: [0.4, 0.0],
            segments: vec![arc([0.3, 0.0], to_m, clockwise)],
            ..job(vec![], 0.0)
        };
        let plan = JobPathPlan::new(&cfg, &kin, PERIOD_S).expect("a reachable arc");
        for state in plan.samples() {
            let r = (state.tip.xy_m - Vector2::new(0.3, 0.0)).norm();
            assert!((r - 0.1).abs() < 1e-12, "{r}");
            assert!((kin.forward(state.reference.q_rad) - state.tip.xy_m).norm() < 1e-12);
        }
        let end = plan.state(u64::MAX).tip.xy_m;
        assert!((end - Vector2::from(to_m)).norm() < 1e-12, "{end:?}");
    }
    // The quarter turn counter-clockwise goes up (+y) first, the clockwise one down.
    let up = JobPlan::new(
        &JobConfig {
            start_xy_m: [0.4, 0.0],
            segments: vec![arc([0.3, 0.0], [0.3, 0.1], false)],
            ..job(vec![], 0.0)
        },
        &kin,
    )
    .expect("valid");
    assert!(up.state_at(0.1).tip.velocity_m_s[1] > 0.0);
}

#[test]
fn an_arc_whose_ends_are_not_equally_far_from_its_center_is_refused() {
    let cfg = JobConfig {
        start_xy_m: [0.4, 0.0],
        segments: vec![line(0.4, 0.05), arc([0.3, 0.0], [0.3, 0.1], false)],
        ..job(vec![], 0.0)
    };
    let err = JobPlan::new(&cfg, &paper_arm()).expect_err("radii differ");
    assert!(
        matches!(
            err,
            PlanError::JobSegment {
                index: 2,
                kind: "arc",
                ..
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string().starts_with("segment 2 (arc): the start"),
        "{err}"
    );
}

#[test]
fn an_unreachable_point_is_refused_naming_the_segment() {
    // The arc's ends are reachable, its far side is not: |centre| + r = 0.4272 + 0.25 m > L1 + L2.
    let cfg = JobConfig {
        start_xy_m: [0.3, 0.0],
        segments: vec![
            line(0.3, -0.1),
            line(0.4, -0.1),
            arc([0.4, 0.15], [0.4, 0.4], false),
            line(0.3, 0.3),
        ],
        ..job(vec![], 0.02)
    };
    let err = JobPathPlan::new(&cfg, &paper_arm(), PERIOD_S).expect_err("out of reach");
    match &err {
        PlanError::JobSegment { index, kind, .. } => assert_eq!((*index, *kind), (3, "arc")),
        other => panic!("wrong error: {other}"),
    }
    assert_eq!(err.key(), "segment");
    let text = err.to_string();
    assert!(
        text.starts_with("segment 3 (arc): the path passes (0.6341, 0.2378) m, 0.6772 m"),
        "{text}"
    );
    assert!(text.contains("outside the arm's workspace"), "{text}");
    // The same path through the singular band near the base names its line.
    let near_base = job(vec![line(0.4, 0.0), line(-0.3, 0.055)], 0.0);
    let err = JobPlan::new(&near_base, &paper_arm()).expect_err("through the folded arm");
    assert!(err.to_string().starts_with("segment 2 (line)"), "{err}");
}

#[test]
fn a_blend_too_large_for_its_corner_is_refused_naming_it() {
    // Segment 3 is 0.15 m long; a 90° blend of 0.2 m takes 0.2 m off its end.
    let mut cfg = mixed_job();
    cfg.blend_radius_m = 0.2;
    let err = JobPlan::new(&cfg, &paper_arm()).expect_err("too large");
    match err {
        PlanError::BlendTooLarge {
            corner,
            blend_radius_m,
            max_radius_m,
            ..
        } => {
            assert_eq!(corner, 3);
            assert_eq!(blend_radius_m, 0.2);
            assert!(max_radius_m < 0.2 && max_radius_m > 0.0, "{max_radius_m}");
        }
        ref other => panic!("wrong error: {other}"),
    }
    assert!(
        err.to_string()
            .starts_with("corner 3 (between segments 3 and 4)"),
        "{err}"
    );
    assert_eq!(err.key(), "blend_radius_m");
    // A U-turn cannot be blended at any radius.
    let u_turn = job(vec![line(0.4, 0.0), line(0.4, 0.1)], 0.001);
    let err = JobPlan::new(&u_turn, &paper_arm()).expect_err("a reversal");
    assert!(
        matches!(err, PlanError::BlendTooLarge { corner: 1, .. }),
        "{err}"
    );
    // Without a blend the same U-turn is a stop.
    assert!(
        JobPlan::new(
            &job(vec![line(0.4, 0.0), line(0.4, 0.1)], 0.0),
            &paper_arm()
        )
        .is_ok()
    );
}

#[test]
fn a_dwell_holds_the_tip_still() {
    let plan = mixed_plan();
    let stops: Vec<(f64, f64)> = plan.job().stops_s().collect();
    let (t_stop, dwell_s) = stops[0];
    assert_eq!(dwell_s, 0.3);
    let job = plan.job();
    let at_stop = job.state_at(t_stop);
    assert!((at_stop.tip.xy_m - Vector2::new(0.5, 0.0)).norm() < 1e-12);
    for i in 0..=300 {
        let t = t_stop + dwell_s * f64::from(i) / 300.0;
        let s = job.state_at(t);
        assert_eq!(s.tip.xy_m, at_stop.tip.xy_m, "t = {t}");
        assert_eq!(s.tip.velocity_m_s, Vector2::zeros());
        assert_eq!(s.reference.q_rad, at_stop.reference.q_rad);
        assert_eq!(s.reference.qd_rad_s, Vector2::zeros());
    }
    // Moving just before and just after.
    assert!(job.state_at(t_stop - 0.01).tip.velocity_m_s.norm() > 1e-3);
    assert!(
        job.state_at(t_stop + dwell_s + 0.01)
            .tip
            .velocity_m_s
            .norm()
            > 1e-3
    );
    // The ticks agree.
    let first = (t_stop / PERIOD_S).ceil() as u64;
    let last = ((t_stop + dwell_s) / PERIOD_S).floor() as u64;
    assert!(last - first >= 299);
    for tick in first..=last {
        assert_eq!(plan.state(tick).tip.xy_m, at_stop.tip.xy_m, "tick {tick}");
    }
}

#[test]
fn joint_limits_are_checked_naming_the_segment() {
    let kin = paper_arm();
    let two = || job(vec![line(0.4, 0.0), line(0.4, -0.15)], 0.0);
    let q1_mid = kin
        .inverse(Vector2::new(0.4, -0.05), Elbow::Positive)
        .expect("reachable")[0];
    let cfg = JobConfig {
        joint_limits_rad: Some([[q1_mid, 3.0], [0.0, 3.0]]),
        ..two()
    };
    let err = JobPlan::new(&cfg, &kin).expect_err("θ1 leaves its limit in segment 2");
    assert!(
        matches!(
            err,
            PlanError::JobSegment {
                index: 2,
                kind: "line",
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("θ1"), "{err}");
    let wide = JobConfig {
        joint_limits_rad: Some([[-3.0, 3.0], [0.0, 3.0]]),
        ..two()
    };
    assert!(JobPathPlan::new(&wide, &kin, PERIOD_S).is_ok());
}

#[test]
fn the_job_is_deterministic_and_matches_its_time_function() {
    let (a, b) = (mixed_plan(), mixed_plan());
    assert_eq!(a, b);
    for tick in [0, 1, 500, 2345, a.len() as u64 - 1] {
        assert_eq!(a.state(tick), a.job().state_at(a.time_s(tick)));
    }
    let err = JobPathPlan::new(&mixed_job(), &paper_arm(), 0.0).expect_err("bad period");
    assert!(matches!(err, PlanError::InvalidPeriod { .. }));
}

#[test]
fn q1_unwraps_continuously_round_the_base() {
    // A full circle about the base: θ1 turns by 2π without a jump, θ2 stays put.
    let kin = paper_arm();
    let cfg = JobConfig {
        start_xy_m: [0.4, 0.0],
        segments: vec![arc([0.0, 0.0], [0.4, 0.0], false)],
        ..job(vec![], 0.0)
    };
    let plan = JobPathPlan::new(&cfg, &kin, PERIOD_S).expect("a reachable circle");
    let s = plan.samples();
    for pair in s.windows(2) {
        let dq = (pair[1].reference.q_rad - pair[0].reference.q_rad).amax();
        assert!(dq < MAX_SPEED_M_S / 0.4 * PERIOD_S * 1.01, "{dq}");
    }
    let (q0, q1) = (s[0].reference.q_rad, s[s.len() - 1].reference.q_rad);
    assert!(
        (q1[0] - q0[0] - std::f64::consts::TAU).abs() < 1e-9,
        "{q0} {q1}"
    );
    assert!((q1[1] - q0[1]).abs() < 1e-9);
}
