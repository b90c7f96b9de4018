//! Trajectory planner: the paper's continuous-path reference (Fig. 5) for the two SCARA axes.
//!
//! A straight line in the x-y plane ([`PlannerConfig`], section `[planner]`), time-scaled by a
//! quintic or trapezoidal profile ([`TimeScaling`]), taken through the arm's inverse kinematics
//! ([`ScaraKinematics`], section `[arm]`) to joint references θd, θ̇d, θ̈d, the rates from the
//! Jacobian and its derivative (analytic, no finite differences). [`LinePlan`] evaluates it at
//! any time; [`ContinuousPathPlan`] precomputes one sample per tick for the real-time loop, and
//! [`RunSchedule`] runs it once or back and forth.
//! Paths that leave the workspace or near a singularity are refused when the plan is built
//! ([`PlanError`]), never discovered mid-run.
//!
//! A job ([`JobConfig`]) is a sequence of lines and arcs with dwells and blended corners, timed
//! under tip speed and acceleration limits; [`JobPlan`] evaluates it at any time and
//! [`JobPathPlan`] precomputes one sample per tick.
//!
//! [`LivePlanner`] is the reference tick by tick as an operator changes it while it streams:
//! pause and resume on the path (re-timed, continuous), and straight moves from where it rests.
//!
//! A pure core: it must never depend on IPC, the clock, threads, files or the network, nor on any
//! other crate of the stack but `config-rules`. Time comes in as a number (`t_s`, a tick index).

mod config;
mod error;
mod job_config;
mod job_fillet;
mod job_geometry;
mod job_plan;
mod job_samples;
mod job_timing;
mod kinematics;
mod line_path;
mod live;
mod live_move;
mod live_refusal;
mod plan;
mod reference;
mod schedule;
mod time_scaling;
mod workspace;

#[cfg(test)]
mod test_support;

pub use config::{
    ArmConfig, DEFAULT_ACCEL_FRACTION, DEFAULT_MAX_TIP_ACCEL_M_S2, DEFAULT_MAX_TIP_SPEED_M_S,
    PlannerConfig,
};
pub use error::PlanError;
pub use job_config::{
    JobConfig, MAX_ACCEL_LIMIT_M_S2, MAX_BLEND_RADIUS_M, MAX_JOINT_LIMIT_RAD, MAX_SEGMENTS,
    MAX_SPEED_LIMIT_M_S, SegmentConfig,
};
pub use job_geometry::ARC_RADIUS_TOLERANCE_M;
pub use job_plan::{JOINT_LIMIT_STEP_M, JobPlan, JobState, TipState};
pub use job_samples::JobPathPlan;
pub use kinematics::{Elbow, MIN_ABS_SIN_Q2, ScaraKinematics};
pub use line_path::{LinePlan, reference_at};
pub use live::{JOB_START_TOLERANCE_RAD, LiveLimits, LivePlanner};
pub use live_move::{MIN_MOVE_S, MoveRequest};
pub use live_refusal::{Phase, Refusal};
pub use plan::{ContinuousPathPlan, MAX_SAMPLES};
pub use reference::JointReference;
pub use schedule::{RunPath, RunSchedule};
pub use time_scaling::{PathProgress, Profile, TimeScaling};
pub use workspace::{check_segment, nearest_point_to_base};
