//! The live planner: pause and resume on the path, move-to from rest, the e-stop hold, and the
//! refusals, on the paper's arm and line.

use nalgebra::Vector2;
use trajectory_planner::{
    ArmConfig, ContinuousPathPlan, Elbow, JointReference, LiveLimits, LivePlanner, MoveRequest,
    Phase, PlanError, PlannerConfig, Profile, Refusal, RunSchedule, ScaraKinematics,
};

const DT: f64 = 1e-3;
const DECEL: f64 = 20.0;

fn arm() -> ScaraKinematics {
    ScaraKinematics::new(&ArmConfig::with_links([0.35, 0.30])).expect("paper arm")
}

fn limits() -> LiveLimits {
    LiveLimits {
        max_tip_speed_m_s: 0.3,
        max_tip_accel_m_s2: 1.0,
        joint_limits_rad: None,
        deceleration_rad_s2: DECEL,
    }
}

/// Fig. 5's line, (0.4, 0.15) to (0.4, −0.15) m in 2 s, run of 3 s.
fn schedule() -> RunSchedule {
    let cfg = PlannerConfig {
        start_xy_m: [0.4, 0.15],
        end_xy_m: [0.4, -0.15],
        profile: Profile::Quintic,
        move_s: 2.0,
        duration_s: 3.0,
        elbow: Elbow::Positive,
        accel_fraction: 0.25,
    };
    RunSchedule::once(ContinuousPathPlan::new(&cfg, &arm(), DT).expect("paper plan"))
}

fn planner(run_ticks: u64) -> LivePlanner {
    LivePlanner::new(schedule(), arm(), Elbow::Positive, limits(), run_ticks)
}

fn take(p: &mut LivePlanner, n: usize) -> Vec<JointReference> {
    (0..n).map(|_| p.next_reference()).collect()
}

fn bits(r: &JointReference) -> [[u64; 2]; 4] {
    [r.q_rad, r.qd_rad_s, r.qdd_rad_s2, r.xy_m].map(|v| [v.x.to_bits(), v.y.to_bits()])
}

/// Largest per-tick change of θd and of θ̇d over `refs`, per axis.
fn largest_steps(refs: &[JointReference]) -> (f64, f64) {
    refs.windows(2).fold((0.0f64, 0.0f64), |(dq, dqd), w| {
        (
            dq.max((w[1].q_rad - w[0].q_rad).abs().max()),
            dqd.max((w[1].qd_rad_s - w[0].qd_rad_s).abs().max()),
        )
    })
}

fn move_to(x: f64, y: f64) -> MoveRequest {
    MoveRequest {
        xy_m: [x, y],
        duration_s: None,
        max_speed_m_s: None,
    }
}

#[test]
fn without_requests_it_is_the_schedule_bit_for_bit() {
    let s = schedule();
    let mut p = planner(3001);
    for tick in 0..3001 {
        assert_eq!(
            bits(&p.next_reference()),
            bits(&s.sample(tick)),
            "tick {tick}"
        );
    }
}

#[test]
fn a_pause_stops_on_the_path_continuously_and_resume_goes_on_from_there() {
    let s = schedule();
    let unpaused: Vec<_> = (0..3001).map(|k| s.sample(k)).collect();
    let (plan_dq, plan_dqd) = largest_steps(&unpaused);
    let mut p = planner(10_000);
    let mut refs = take(&mut p, 800);
    assert_eq!(p.pause(), Ok(Phase::Pausing));
    refs.extend(take(&mut p, 1500));
    assert_eq!(p.phase(), Phase::Paused);
    let paused = *refs.last().expect("references");
    assert_eq!(paused.qd_rad_s, Vector2::zeros());
    // Stopped on the line x = 0.4 m, between where the pause began and the end.
    assert!((paused.xy_m.x - 0.4).abs() < 1e-9, "{:?}", paused.xy_m);
    assert!(paused.xy_m.y < refs[799].xy_m.y && paused.xy_m.y > -0.15);
    assert_eq!(p.resume(), Ok(Phase::Resuming));
    refs.extend(take(&mut p, 3000));
    assert_eq!(p.phase(), Phase::AtRest);
    let end = *refs.last().expect("references");
    assert!(
        (end.xy_m - Vector2::new(0.4, -0.15)).norm() < 1e-9,
        "{:?}",
        end.xy_m
    );
    assert_eq!(end.qd_rad_s, Vector2::zeros());
    // Continuous: no position step beyond the plan's own, and the velocity changes per tick
    // by at most the plan's own change plus the hold deceleration's.
    let (dq, dqd) = largest_steps(&refs);
    assert!(dq <= plan_dq * 1.001, "Δθd {dq} vs the plan's {plan_dq}");
    assert!(
        dqd <= plan_dqd + DECEL * DT * (1.0 + 1e-9),
        "Δθ̇d {dqd} vs the plan's {plan_dqd} + {}",
        DECEL * DT
    );
    // The pause made the run longer: the end came later than tick 2000.
    let arrived = refs
        .iter()
        .position(|r| (r.xy_m - end.xy_m).norm() < 1e-12 && r.qd_rad_s == Vector2::zeros())
        .expect("arrives");
    assert!(arrived > 2000 + 1000, "arrived at tick {arrived}");
}

#[test]
fn pause_and_resume_say_when_there_is_nothing_to_do() {
    let mut p = planner(10_000);
    assert_eq!(p.resume(), Err(Refusal::NotPaused(Phase::Moving)));
    take(&mut p, 2500);
    assert_eq!(p.phase(), Phase::AtRest);
    assert_eq!(p.pause(), Err(Refusal::NothingToPause(Phase::AtRest)));
}

#[test]
fn move_to_is_refused_while_moving_and_runs_a_straight_line_from_rest() {
    let mut p = planner(20_000);
    take(&mut p, 500);
    assert_eq!(
        p.move_to(&move_to(0.3, 0.2)),
        Err(Refusal::Moving(Phase::Moving))
    );
    p.pause().expect("pause");
    take(&mut p, 1000);
    assert_eq!(p.phase(), Phase::Paused);
    let start = p.next_reference();
    let end_tick = p.move_to(&move_to(0.3, 0.2)).expect("reachable");
    let n = (end_tick - p.tick() + 10) as usize;
    let refs = take(&mut p, n);
    assert_eq!(p.phase(), Phase::AtRest);
    let last = *refs.last().expect("references");
    assert!((last.xy_m - Vector2::new(0.3, 0.2)).norm() < 1e-12);
    assert_eq!(last.qd_rad_s, Vector2::zeros());
    // It starts where the pause stopped, at rest, and stays on the straight line.
    assert!((refs[0].q_rad - start.q_rad).norm() < 1e-12);
    let along = (Vector2::new(0.3, 0.2) - start.xy_m).normalize();
    let mut peak_speed = 0.0f64;
    for w in refs.windows(2) {
        let off = (w[1].xy_m - start.xy_m).perp(&along).abs();
        assert!(off < 1e-9, "{off} m off the line");
        peak_speed = peak_speed.max((w[1].xy_m - w[0].xy_m).norm() / DT);
    }
    assert!(peak_speed <= 0.3 * 1.001, "peak {peak_speed} m/s");
    assert!(peak_speed >= 0.29, "uses the limit: peak {peak_speed} m/s");
}

#[test]
fn move_to_refuses_what_the_arm_cannot_do_and_changes_nothing() {
    let mut p = planner(20_000);
    take(&mut p, 2500);
    let before = p.clone();
    let unreachable = p.move_to(&move_to(0.8, 0.0));
    assert!(matches!(
        unreachable,
        Err(Refusal::Path(PlanError::OutsideWorkspace { .. }))
    ));
    // (0.05, 0.0) m is just inside the inner edge (0.05 m): nearly folded.
    let folded = p.move_to(&move_to(0.0501, 0.0));
    assert!(
        matches!(
            folded,
            Err(Refusal::Path(PlanError::ThroughSingularity { .. }))
        ),
        "{folded:?}"
    );
    let too_fast = p.move_to(&MoveRequest {
        duration_s: Some(0.05),
        ..move_to(0.3, 0.2)
    });
    assert!(
        matches!(too_fast, Err(Refusal::TooFast { what: "speed", .. })),
        "{too_fast:?}"
    );
    let bad = p.move_to(&move_to(f64::NAN, 0.0));
    assert!(matches!(bad, Err(Refusal::Argument { name: "x", .. })));
    assert_eq!(p, before, "a refusal leaves the planner as it was");
    for r in [unreachable, folded, too_fast, bad] {
        let text = r.expect_err("refused").to_string();
        assert!(text.len() <= 96, "fits an answer: {text}");
    }
    let mut short = planner(2600);
    take(&mut short, 2500);
    assert!(matches!(
        short.move_to(&move_to(0.3, 0.2)),
        Err(Refusal::PastRunEnd {
            run_ticks: 2600,
            ..
        })
    ));
}

#[test]
fn move_to_refuses_a_line_outside_the_joint_limits_naming_the_joint() {
    let limits = LiveLimits {
        joint_limits_rad: Some([[-1.5, 1.0], [0.1, 3.0]]),
        ..limits()
    };
    let mut p = LivePlanner::new(schedule(), arm(), Elbow::Positive, limits, 20_000);
    take(&mut p, 2500);
    // (−0.2, 0.45) m needs θ1 ≈ 1.35 rad.
    let e = p
        .move_to(&move_to(-0.2, 0.45))
        .expect_err("outside θ1's limits");
    assert!(matches!(e, Refusal::JointLimit { joint: 1, .. }), "{e:?}");
    assert!(e.to_string().contains("θ1"), "{e}");
    p.move_to(&move_to(0.45, 0.0)).expect("inside the limits");
}

#[test]
fn while_e_stopped_it_holds_the_measured_pose_and_refuses_moves() {
    let mut p = planner(20_000);
    take(&mut p, 700);
    let measured = Vector2::new(0.1, 1.2);
    p.set_estop(true, measured);
    assert_eq!(p.phase(), Phase::EStopped);
    assert_eq!(p.pause(), Err(Refusal::EStopped));
    assert_eq!(p.move_to(&move_to(0.3, 0.2)), Err(Refusal::EStopped));
    let held = p.next_reference();
    assert_eq!(held.q_rad, measured);
    assert_eq!(held.qd_rad_s, Vector2::zeros());
    assert!((held.xy_m - arm().forward(measured)).norm() < 1e-15);
    p.set_estop(false, Vector2::new(9.0, 9.0));
    assert_eq!(p.phase(), Phase::AtRest);
    assert_eq!(
        p.next_reference().q_rad,
        measured,
        "after the reset: where the arm was"
    );
    p.move_to(&move_to(0.3, 0.2)).expect("from the held pose");
}

#[test]
fn pause_or_resume_toggles_by_what_the_arm_is_doing() {
    let mut p = planner(10_000);
    take(&mut p, 500);
    assert_eq!(p.pause_or_resume(), Ok(Phase::Pausing));
    take(&mut p, 10);
    assert_eq!(
        p.pause_or_resume(),
        Ok(Phase::Resuming),
        "while slowing down: back up"
    );
    assert_eq!(p.pause_or_resume(), Ok(Phase::Pausing));
    take(&mut p, 2000);
    assert_eq!(p.phase(), Phase::Paused);
    assert_eq!(p.pause_or_resume(), Ok(Phase::Resuming));
    take(&mut p, 4000);
    assert_eq!(
        p.pause_or_resume(),
        Err(Refusal::NothingToPause(Phase::AtRest))
    );
}

/// A pause at any instant of a move, even just after its start (where σ falls fast): every
/// velocity step is the stamped acceleration over the tick (the plan's own phase switches aside,
/// within 1e-5 rad/s), and the arm still stops and arrives.
#[test]
fn the_stamped_acceleration_is_the_velocity_step_for_a_pause_at_any_instant() {
    let mut worst = (0.0f64, 0usize);
    for pause_at in (0..700).step_by(7) {
        let mut p = planner(100_000).holding(schedule().sample(0));
        p.move_to(&move_to(0.25, -0.25)).expect("move");
        let mut refs = take(&mut p, pause_at);
        p.pause().ok();
        refs.extend(take(&mut p, 1500));
        assert_eq!(p.phase(), Phase::Paused, "pause at {pause_at}");
        p.resume().expect("resume");
        refs.extend(take(&mut p, 2500));
        assert_eq!(p.phase(), Phase::AtRest, "pause at {pause_at}");
        for w in refs.windows(2) {
            for i in 0..2 {
                let qdd = w[0].qdd_rad_s2[i].abs().max(w[1].qdd_rad_s2[i].abs());
                let excess = (w[1].qd_rad_s[i] - w[0].qd_rad_s[i]).abs() - DT * qdd;
                if excess > worst.0 {
                    worst = (excess, pause_at);
                }
            }
        }
    }
    assert!(worst.0 < 1e-5, "{worst:?}");
}

/// A job from the paper's start: a line, a tangent arc, a blended corner, a dwell.
fn job() -> trajectory_planner::JobConfig {
    use trajectory_planner::SegmentConfig::{Arc, Line};
    trajectory_planner::JobConfig {
        start_xy_m: [0.4, 0.15],
        elbow: Elbow::Positive,
        max_speed_m_s: 0.2,
        max_accel_m_s2: 1.0,
        blend_radius_m: 0.02,
        joint_limits_rad: None,
        segments: vec![
            Line {
                to_m: [0.4, -0.1],
                dwell_s: None,
            },
            Arc {
                center_m: [0.3, -0.1],
                to_m: [0.3, -0.2],
                clockwise: true,
                dwell_s: Some(0.2),
            },
            Line {
                to_m: [0.15, -0.2],
                dwell_s: None,
            },
            Line {
                to_m: [0.15, 0.05],
                dwell_s: None,
            },
        ],
    }
}

#[test]
fn a_job_runs_from_rest_at_its_start_as_its_samples_bit_for_bit() {
    use trajectory_planner::{JobPathPlan, JobPlan};
    let samples = JobPathPlan::new(&job(), &arm(), DT).expect("a valid job");
    let plan = || Box::new(JobPlan::new(&job(), &arm()).expect("a valid job"));
    let mut p = planner(u64::MAX);
    // Moving along the paper's line: refused, the job handed back.
    take(&mut p, 100);
    let (why, _back) = p.run_job(plan()).expect_err("moving");
    assert_eq!(why, Refusal::Moving(Phase::Moving));
    // At rest at the line's end, (0.4, −0.15): not where the job starts.
    take(&mut p, 3000);
    let (why, _back) = p.run_job(plan()).expect_err("elsewhere");
    assert!(
        why.to_string()
            .contains("the job starts at (0.400, 0.150): move-to 0.4 0.15 first"),
        "{why}"
    );
    p.move_to(&move_to(0.4, 0.15)).expect("back to the start");
    let before = take(&mut p, 2000);
    assert_eq!(p.phase(), Phase::AtRest);
    let first = p.tick();
    let end = p.run_job(plan()).expect("at rest at its start");
    assert_eq!(end - first, samples.len() as u64 - 1);
    let run = take(&mut p, samples.len() + 50);
    for (k, r) in run.iter().enumerate() {
        assert_eq!(bits(r), bits(&samples.sample(k as u64)), "job tick {k}");
    }
    assert_eq!(p.phase(), Phase::AtRest);
    let (dq, _) = largest_steps(&[*before.last().unwrap(), run[0]]);
    assert!(dq < 1e-9, "no jump into the job: {dq}");
    // A job replaced (here by the hold of an e-stop) is handed out to be freed elsewhere.
    assert!(p.take_retired().is_none());
    p.set_estop(true, run.last().unwrap().q_rad);
    assert!(p.take_retired().is_some());
    let (why, _back) = p.run_job(plan()).expect_err("e-stopped");
    assert_eq!(why, Refusal::EStopped);
}

#[test]
fn a_job_pauses_and_resumes_on_its_path_continuously() {
    use trajectory_planner::JobPlan;
    let mut p = LivePlanner::new(schedule(), arm(), Elbow::Positive, limits(), u64::MAX)
        .holding(schedule().sample(0));
    p.run_job(Box::new(JobPlan::new(&job(), &arm()).expect("valid")))
        .expect("the idle set rests at the job's start");
    let mut refs = take(&mut p, 700);
    p.pause().expect("moving");
    refs.extend(take(&mut p, 600));
    assert_eq!(p.phase(), Phase::Paused);
    let paused = *refs.last().unwrap();
    assert_eq!(paused.qd_rad_s, Vector2::zeros());
    p.resume().expect("paused");
    refs.extend(take(&mut p, 6000));
    assert_eq!(p.phase(), Phase::AtRest);
    let end = refs.last().unwrap().xy_m;
    assert!((end - Vector2::new(0.15, 0.05)).norm() < 1e-9, "{end:?}");
    let (dq, dqd) = largest_steps(&refs);
    assert!(dq < 2e-3 && dqd < DT * (DECEL + 10.0), "{dq} {dqd}");
}
