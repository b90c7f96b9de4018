//! A job precomputed at the tick rate, for the real-time loop (the job's
//! [`crate::ContinuousPathPlan`]).

use nalgebra::Vector2;

use crate::config::MAX_RUN_S;
use crate::job_plan::joint_limit_problem;
use crate::{
    JobConfig, JobPlan, JobState, JointReference, MAX_SAMPLES, PlanError, ScaraKinematics,
};

/// The job sampled once per tick: tick k is at t = k · `period_s`, from tick 0 at t = 0 to tick
/// N = ceil(`duration_s` / `period_s`), the first tick at or after the end (at rest there).
#[derive(Debug, Clone, PartialEq)]
pub struct JobPathPlan {
    job: JobPlan,
    period_s: f64,
    samples: Vec<JobState>,
}

impl JobPathPlan {
    /// Builds the [`JobPlan`] (all its checks), checks `period_s` (positive, finite), the length
    /// of the run (at most 600 s and [`MAX_SAMPLES`]), evaluates every sample and checks each
    /// against the joint limits if given.
    pub fn new(cfg: &JobConfig, kin: &ScaraKinematics, period_s: f64) -> Result<Self, PlanError> {
        let job = JobPlan::new(cfg, kin)?;
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(PlanError::InvalidPeriod { period_s });
        }
        let duration_s = job.duration_s();
        // Written so that NaN fails too.
        let within = duration_s <= MAX_RUN_S;
        if !within {
            return Err(config_rules::InvalidKey::new(
                "segment",
                format!(
                    "the job takes {duration_s:.3} s at these limits, more than the {MAX_RUN_S} s \
                     the planner precomputes: split it or raise max_speed_m_s"
                ),
            )
            .into());
        }
        let last_tick = (duration_s / period_s).ceil();
        let samples = last_tick + 1.0;
        // Compared as floats: the count may not fit an integer.
        let fits = samples <= MAX_SAMPLES as f64;
        if !fits {
            return Err(PlanError::TooManySamples {
                duration_s,
                period_s,
                samples,
                max_samples: MAX_SAMPLES,
            });
        }
        let samples: Vec<JobState> = (0..=last_tick as usize)
            .map(|tick| job.state_at(tick as f64 * period_s))
            .collect();
        if let Some(limits) = &cfg.joint_limits_rad {
            for (tick, s) in samples.iter().enumerate() {
                if let Some(problem) = joint_limit_problem(s.reference.q_rad, s.tip.xy_m, limits) {
                    let t_s = tick as f64 * period_s;
                    return Err(config_rules::InvalidKey::new(
                        "joint_limits_rad",
                        format!("at tick {tick} (t = {t_s:.4} s), {problem}"),
                    )
                    .into());
                }
            }
        }
        Ok(Self {
            job,
            period_s,
            samples,
        })
    }

    /// Samples in the run, ticks 0 to N.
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

    /// Time of `tick`, seconds from the start.
    pub fn time_s(&self, tick: u64) -> f64 {
        tick as f64 * self.period_s
    }

    /// The tip's state and the reference for `tick`; past the end, the last one (at rest).
    /// Allocates nothing.
    pub fn state(&self, tick: u64) -> JobState {
        usize::try_from(tick)
            .ok()
            .and_then(|i| self.samples.get(i))
            .or(self.samples.last())
            .copied()
            .unwrap_or_else(|| self.job.state_at(0.0))
    }

    /// The joint reference for `tick`, as [`crate::ContinuousPathPlan::sample`].
    pub fn sample(&self, tick: u64) -> JointReference {
        self.state(tick).reference
    }

    /// θd at tick 0: where the arm must be before the run starts.
    pub fn initial_q_rad(&self) -> Vector2<f64> {
        self.job.start_q_rad()
    }

    /// All samples, tick 0 to tick N.
    pub fn samples(&self) -> &[JobState] {
        &self.samples
    }

    /// The underlying time-continuous job.
    pub fn job(&self) -> &JobPlan {
        &self.job
    }
}
