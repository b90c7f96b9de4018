//! The live planner: the reference tick by tick, changed by an operator's requests while it
//! streams. Pure and deterministic: requests come in as calls between two ticks, and the same
//! calls at the same ticks give the same references, bit for bit.
//!
//! - With no request it is the run's schedule, exactly ([`RunSchedule::sample`]).
//! - `pause` re-times the motion it follows: the path's own time τ advances at a rate σ ≤ 1
//!   that falls to 0, so the reference stays on the path and stops there. With m(τ) the motion,
//!   θd = m(τ), θ̇d = σ m′(τ), θ̈d = σ² m″(τ) + σ̇ m′(τ) (stamped as the change to the next
//!   tick's θ̇d over the tick, which it is to first order); σ changes each tick by at most
//!   `deceleration · Δt / max|m′(τ)|`, so the change of θ̇d the pause adds stays within the
//!   controller's hold deceleration (`[controller] hold_deceleration_rad_s2`, the one the
//!   controlled stop uses). `resume` raises σ back to 1 the same way: position and velocity are
//!   continuous throughout, and the motion goes on from where it stopped, later.
//! - `move-to` needs the arm at rest (paused, or at the end of its move) and replaces the motion
//!   with a straight line from where the reference stands ([`crate::live_move`]).
//! - `run` a job ([`JobPlan`], checked whole when it was built) needs the arm at rest where the
//!   job starts, and replaces the motion with it; a job is paused and resumed like any motion.
//! - While the set's e-stop is latched the reference holds where the arm is measured, so the
//!   arm does not chase its old path after the reset.

use nalgebra::Vector2;

use crate::live_move::{self, MoveRequest};
use crate::{
    Elbow, JobPlan, JointReference, LinePlan, Phase, Refusal, RunSchedule, ScaraKinematics,
};

/// How far from a job's start the reference at rest may be, per joint, rad: the same pose up to
/// rounding (a `move-to` the job's start ends there to about 1e-12 rad).
pub const JOB_START_TOLERANCE_RAD: f64 = 1e-6;

/// The limits live moves obey.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveLimits {
    /// Tip speed limit, m/s (`[arm] max_tip_speed_m_s`).
    pub max_tip_speed_m_s: f64,
    /// Tip acceleration limit, m/s² (`[arm] max_tip_accel_m_s2`).
    pub max_tip_accel_m_s2: f64,
    /// `[arm] joint_limits_rad`, if any.
    pub joint_limits_rad: Option<[[f64; 2]; 2]>,
    /// Per-axis deceleration of a pause, rad/s² (`[controller] hold_deceleration_rad_s2`).
    pub deceleration_rad_s2: f64,
}

/// What the reference follows.
#[derive(Debug, Clone, PartialEq)]
enum Motion {
    /// The run's schedule from the configuration ([`LivePlanner::schedule`]).
    Run,
    /// A live straight line.
    Line(LinePlan),
    /// A job.
    Job(Box<JobPlan>),
    /// A pose at rest.
    Hold(JointReference),
}

impl Motion {
    /// At its own tick `k` (its time k·Δt), as it was planned.
    fn at_tick(&self, s: &RunSchedule, k: u64, period_s: f64) -> JointReference {
        match self {
            Motion::Run => s.sample(k),
            Motion::Line(l) => l.reference_at(k as f64 * period_s),
            Motion::Job(j) => j.state_at(k as f64 * period_s).reference,
            Motion::Hold(r) => *r,
        }
    }

    /// At its own time `t_s`, between ticks too.
    fn at_s(&self, s: &RunSchedule, t_s: f64) -> JointReference {
        match self {
            Motion::Run => s.reference_at(t_s),
            Motion::Line(l) => l.reference_at(t_s),
            Motion::Job(j) => j.state_at(t_s).reference,
            Motion::Hold(r) => *r,
        }
    }

    /// Its own time from which it is at rest for good.
    fn rest_from_s(&self, s: &RunSchedule, period_s: f64) -> f64 {
        match self {
            Motion::Run => s.rest_from_tick() as f64 * period_s,
            Motion::Line(l) => l.move_s(),
            Motion::Job(j) => j.duration_s(),
            Motion::Hold(_) => 0.0,
        }
    }
}

/// The re-timing of a pause: the motion's own time and its rate.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Warp {
    /// The motion's own time at the next tick, seconds.
    tau_s: f64,
    /// Its rate dτ/dt at the next tick, in [0, 1].
    sigma: f64,
    /// 0 while pausing or paused, 1 while resuming or resumed.
    target: f64,
}

/// The live planner's state between two ticks.
#[derive(Debug, Clone, PartialEq)]
pub struct LivePlanner {
    kin: ScaraKinematics,
    elbow: Elbow,
    period_s: f64,
    limits: LiveLimits,
    run_ticks: u64,
    /// Kept whole even when another motion replaced it: the loop frees nothing.
    schedule: RunSchedule,
    motion: Motion,
    /// The tick at which the motion's own time is 0.
    origin_tick: u64,
    warp: Option<Warp>,
    estopped: bool,
    /// A job another motion replaced, for the shell to free outside the loop.
    retired: Option<Box<JobPlan>>,
    /// The next tick [`Self::next_reference`] gives.
    tick: u64,
}

impl LivePlanner {
    /// The run's schedule, from tick 0, for `run_ticks` ticks.
    pub fn new(
        schedule: RunSchedule,
        kin: ScaraKinematics,
        elbow: Elbow,
        limits: LiveLimits,
        run_ticks: u64,
    ) -> Self {
        Self {
            kin,
            elbow,
            period_s: schedule.period_s(),
            limits,
            run_ticks,
            motion: Motion::Run,
            schedule,
            origin_tick: 0,
            warp: None,
            estopped: false,
            retired: None,
            tick: 0,
        }
    }

    /// Holding `at` from tick 0 (an idle set, waiting for requests).
    #[must_use]
    pub fn holding(mut self, at: JointReference) -> Self {
        self.motion = Motion::Hold(at.held());
        self
    }

    /// Ticks in the run (`u64::MAX`: no run length).
    pub fn run_ticks(&self) -> u64 {
        self.run_ticks
    }

    /// The next tick [`Self::next_reference`] gives.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// The reference for [`Self::tick`]; then on to the next tick. Allocates nothing.
    pub fn next_reference(&mut self) -> JointReference {
        let r = match self.warp.as_mut() {
            None => {
                self.motion
                    .at_tick(&self.schedule, self.tick - self.origin_tick, self.period_s)
            }
            Some(w) => retimed_step(&self.motion, &self.schedule, w, &self.limits, self.period_s),
        };
        self.tick += 1;
        r
    }

    /// What it is doing at the next tick.
    pub fn phase(&self) -> Phase {
        if self.estopped {
            return Phase::EStopped;
        }
        let rest_s = self.motion.rest_from_s(&self.schedule, self.period_s);
        match self.warp {
            Some(w) if w.target == 0.0 && w.sigma == 0.0 => Phase::Paused,
            Some(w) if w.target == 0.0 => Phase::Pausing,
            Some(w) if w.sigma < 1.0 => Phase::Resuming,
            Some(w) if w.tau_s < rest_s => Phase::Moving,
            Some(_) => Phase::AtRest,
            None if ((self.tick - self.origin_tick) as f64 * self.period_s) < rest_s => {
                Phase::Moving
            }
            None => Phase::AtRest,
        }
    }

    /// A controlled stop on the path from the next tick.
    pub fn pause(&mut self) -> Result<Phase, Refusal> {
        match self.phase() {
            Phase::EStopped => Err(Refusal::EStopped),
            p @ (Phase::Paused | Phase::Pausing | Phase::AtRest) => Err(Refusal::NothingToPause(p)),
            Phase::Moving | Phase::Resuming => {
                self.warp_mut().target = 0.0;
                Ok(self.phase())
            }
        }
    }

    /// Back to the path's own timing from the next tick, from where it stopped.
    pub fn resume(&mut self) -> Result<Phase, Refusal> {
        match self.phase() {
            Phase::EStopped => Err(Refusal::EStopped),
            Phase::Paused | Phase::Pausing => {
                self.warp_mut().target = 1.0;
                Ok(self.phase())
            }
            p => Err(Refusal::NotPaused(p)),
        }
    }

    /// [`Self::resume`] when paused or pausing, else [`Self::pause`].
    pub fn pause_or_resume(&mut self) -> Result<Phase, Refusal> {
        match self.phase() {
            Phase::Paused | Phase::Pausing => self.resume(),
            _ => self.pause(),
        }
    }

    /// A straight line from the reference at rest to `request`'s target, from the next tick.
    /// Returns the tick at which it ends.
    pub fn move_to(&mut self, request: &MoveRequest) -> Result<u64, Refusal> {
        match self.phase() {
            Phase::EStopped => return Err(Refusal::EStopped),
            Phase::Paused | Phase::AtRest => {}
            p => return Err(Refusal::Moving(p)),
        }
        let here = self.pose_now();
        let line = live_move::plan(&self.kin, self.elbow, &self.limits, here, request)?;
        let end_tick = self.tick + (line.move_s() / self.period_s).ceil() as u64;
        if end_tick >= self.run_ticks {
            return Err(Refusal::PastRunEnd {
                end_tick,
                run_ticks: self.run_ticks,
            });
        }
        self.start(Motion::Line(line));
        Ok(end_tick)
    }

    /// The job from the next tick: the arm must rest where it starts. Returns the tick at which
    /// it ends; a refused job comes back with the refusal.
    pub fn run_job(&mut self, job: Box<JobPlan>) -> Result<u64, (Refusal, Box<JobPlan>)> {
        match self.phase() {
            Phase::EStopped => return Err((Refusal::EStopped, job)),
            Phase::Paused | Phase::AtRest => {}
            p => return Err((Refusal::Moving(p), job)),
        }
        let here = self.pose_now();
        if (here - job.start_q_rad()).abs().max() > JOB_START_TOLERANCE_RAD {
            let start = job.state_at(0.0).tip.xy_m;
            let rest = self.kin.forward(here);
            return Err((
                Refusal::NotAtJobStart {
                    rest_xy_m: [rest.x, rest.y],
                    start_xy_m: [start.x, start.y],
                },
                job,
            ));
        }
        let end_tick = self.tick + (job.duration_s() / self.period_s).ceil() as u64;
        if end_tick >= self.run_ticks {
            let run_ticks = self.run_ticks;
            return Err((
                Refusal::PastRunEnd {
                    end_tick,
                    run_ticks,
                },
                job,
            ));
        }
        self.start(Motion::Job(job));
        Ok(end_tick)
    }

    /// A job that was replaced (by another motion, or by the hold of an e-stop), to be freed
    /// outside the loop.
    pub fn take_retired(&mut self) -> Option<Box<JobPlan>> {
        self.retired.take()
    }

    /// The set's e-stop as the plant reports it, with the arm's measured angles: while latched
    /// the reference holds the measured pose (at rest); the motion is dropped.
    pub fn set_estop(&mut self, latched: bool, measured_q_rad: Vector2<f64>) {
        if latched {
            let xy_m = self.kin.forward(measured_q_rad);
            self.start(Motion::Hold(JointReference {
                q_rad: measured_q_rad,
                qd_rad_s: Vector2::zeros(),
                qdd_rad_s2: Vector2::zeros(),
                xy_m,
            }));
        }
        self.estopped = latched;
    }

    /// θd at the next tick, without moving on (at rest, the pose that tick holds).
    fn pose_now(&self) -> Vector2<f64> {
        match self.warp {
            Some(w) => self.motion.at_s(&self.schedule, w.tau_s).q_rad,
            None => {
                self.motion
                    .at_tick(&self.schedule, self.tick - self.origin_tick, self.period_s)
                    .q_rad
            }
        }
    }

    fn start(&mut self, motion: Motion) {
        if let Motion::Job(old) = core::mem::replace(&mut self.motion, motion) {
            self.retired = Some(old);
        }
        self.origin_tick = self.tick;
        self.warp = None;
    }

    /// The re-timing, started at the next tick's own time if there is none yet.
    fn warp_mut(&mut self) -> &mut Warp {
        let tau_s = (self.tick - self.origin_tick) as f64 * self.period_s;
        self.warp.get_or_insert(Warp {
            tau_s,
            sigma: 1.0,
            target: 1.0,
        })
    }
}

/// One re-timed tick: the motion at τ with its rates scaled by σ; then σ one step towards its
/// target and τ on by the mean rate over the tick.
fn retimed_step(
    motion: &Motion,
    schedule: &RunSchedule,
    w: &mut Warp,
    limits: &LiveLimits,
    period_s: f64,
) -> JointReference {
    let m = motion.at_s(schedule, w.tau_s);
    let speed_rad_s = m.qd_rad_s.abs().max();
    let step = if speed_rad_s > 0.0 {
        (limits.deceleration_rad_s2 * period_s / speed_rad_s).min(1.0)
    } else {
        1.0
    };
    let next_sigma = if w.target > w.sigma {
        (w.sigma + step).min(w.target)
    } else {
        (w.sigma - step).max(w.target)
    };
    let qd_rad_s = m.qd_rad_s * w.sigma;
    w.tau_s += 0.5 * (w.sigma + next_sigma) * period_s;
    w.sigma = next_sigma;
    // θ̈d as the change to the next tick's θ̇d: σ² m″ + σ̇ m′ to first order, and exact over the
    // tick when σ changes much in one (a pause just after a move started).
    let next_qd_rad_s = motion.at_s(schedule, w.tau_s).qd_rad_s * next_sigma;
    JointReference {
        q_rad: m.q_rad,
        qd_rad_s,
        qdd_rad_s2: (next_qd_rad_s - qd_rad_s) / period_s,
        xy_m: m.xy_m,
    }
}
