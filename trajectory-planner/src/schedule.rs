//! The run: its path once, or back and forth for a number of cycles, then held at rest. The
//! path is `[planner]`'s straight line, or a job ([`RunPath`]).
//!
//! One cycle is the path forward and then its reverse. The legs share their end samples (the end
//! of one leg is the start of the next, at rest), so a leg of a plan with N+1 samples adds N ticks.

use crate::{ContinuousPathPlan, JobPathPlan, JointReference};

/// What a run follows: `[planner]`'s line, or a job (`[job]`).
#[derive(Debug, Clone, PartialEq)]
pub enum RunPath {
    /// The line, and its reverse for the way back.
    Line {
        /// Start to end.
        forward: ContinuousPathPlan,
        /// End to start.
        backward: ContinuousPathPlan,
    },
    /// A job: its way back is the job played backwards.
    Job(JobPathPlan),
}

impl From<ContinuousPathPlan> for RunPath {
    fn from(plan: ContinuousPathPlan) -> Self {
        RunPath::Line {
            backward: plan.reversed(),
            forward: plan,
        }
    }
}

impl From<JobPathPlan> for RunPath {
    fn from(plan: JobPathPlan) -> Self {
        RunPath::Job(plan)
    }
}

impl RunPath {
    /// Samples of one leg, ticks 0 to N.
    pub fn len(&self) -> usize {
        match self {
            RunPath::Line { forward, .. } => forward.len(),
            RunPath::Job(j) => j.len(),
        }
    }

    /// Never true for a built plan.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Tick period (s).
    pub fn period_s(&self) -> f64 {
        match self {
            RunPath::Line { forward, .. } => forward.period_s(),
            RunPath::Job(j) => j.period_s(),
        }
    }

    /// The tick at which the forward leg's motion ends (a job's: its last sample, at rest).
    pub fn move_end_tick(&self) -> u64 {
        match self {
            RunPath::Line { forward, .. } => forward.move_end_tick(),
            RunPath::Job(j) => j.len().saturating_sub(1) as u64,
        }
    }

    /// Where the path starts.
    pub fn initial_q_rad(&self) -> nalgebra::Vector2<f64> {
        match self {
            RunPath::Line { forward, .. } => forward.initial_q_rad(),
            RunPath::Job(j) => j.initial_q_rad(),
        }
    }

    /// The forward leg's reference at `tick` (past its end, its last sample at rest).
    pub fn sample(&self, tick: u64) -> JointReference {
        self.leg_sample(false, tick)
    }

    /// Every sample of the forward leg, in order.
    pub fn samples(&self) -> impl Iterator<Item = JointReference> + '_ {
        (0..self.len() as u64).map(|tick| self.sample(tick))
    }

    /// A leg's reference at its own `tick`; `u64::MAX` is its hold at the end.
    fn leg_sample(&self, backward: bool, tick: u64) -> JointReference {
        match (self, backward) {
            (RunPath::Line { forward, .. }, false) => forward.sample(tick),
            (RunPath::Line { backward, .. }, true) => backward.sample(tick),
            (RunPath::Job(j), false) => j.sample(tick),
            (RunPath::Job(j), true) => {
                let last = j.len().saturating_sub(1) as u64;
                played_backwards(j.sample(last.saturating_sub(tick)))
            }
        }
    }

    /// A leg's reference at its own time `local_s`, between ticks too.
    fn leg_reference_at(&self, backward: bool, local_s: f64, leg_s: f64) -> JointReference {
        match (self, backward) {
            (RunPath::Line { forward, .. }, false) => forward.line().reference_at(local_s),
            (RunPath::Line { backward, .. }, true) => backward.line().reference_at(local_s),
            (RunPath::Job(j), false) => j.job().state_at(local_s).reference,
            (RunPath::Job(j), true) => {
                played_backwards(j.job().state_at(leg_s - local_s).reference)
            }
        }
    }
}

/// A reference of a path played backwards in time: the same pose and acceleration, the
/// velocity reversed.
fn played_backwards(r: JointReference) -> JointReference {
    JointReference {
        qd_rad_s: -r.qd_rad_s,
        ..r
    }
}

/// What to run and for how long, tick by tick.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSchedule {
    path: RunPath,
    /// Number of legs to run (1 for a single pass, 2 per cycle).
    legs: u64,
    /// Ticks in the run (the last one included): tick 0 … ticks − 1.
    ticks: u64,
}

impl RunSchedule {
    /// The path once: as many ticks as it has samples.
    pub fn once(path: impl Into<RunPath>) -> Self {
        let path = path.into();
        let ticks = path.len() as u64;
        Self {
            path,
            legs: 1,
            ticks,
        }
    }

    /// Forward and back `cycles` times (`cycles` ≥ 1), ending where it started.
    pub fn back_and_forth(path: impl Into<RunPath>, cycles: u32) -> Self {
        let path = path.into();
        let legs = 2 * u64::from(cycles.max(1));
        let leg_ticks = path.len().saturating_sub(1) as u64;
        Self {
            path,
            legs,
            ticks: legs * leg_ticks + 1,
        }
    }

    /// The same references, run for exactly `ticks` ticks: cut short, or held at the last sample.
    #[must_use]
    pub fn with_ticks(mut self, ticks: u64) -> Self {
        self.ticks = ticks;
        self
    }

    /// Ticks in the run.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Tick period (s).
    pub fn period_s(&self) -> f64 {
        self.path.period_s()
    }

    /// The tick at which the first move ends (the metrics' "end of the move").
    pub fn move_end_tick(&self) -> u64 {
        self.path.move_end_tick()
    }

    /// Where the run starts.
    pub fn initial_q_rad(&self) -> nalgebra::Vector2<f64> {
        self.path.initial_q_rad()
    }

    /// The path it runs.
    pub fn path(&self) -> &RunPath {
        &self.path
    }

    /// The tick from which the run is at rest for good: the end of the last leg's move.
    pub fn rest_from_tick(&self) -> u64 {
        let leg_ticks = self.path.len().saturating_sub(1) as u64;
        (self.legs - 1) * leg_ticks + self.path.move_end_tick()
    }

    /// The reference at `t_s` seconds from tick 0, between ticks too: the legs' continuous
    /// plans, evaluated without precomputation (what a re-timed run follows). At a tick's time
    /// it is [`Self::sample`] up to rounding. Allocates nothing.
    pub fn reference_at(&self, t_s: f64) -> JointReference {
        let leg_s = self.path.len().saturating_sub(1) as f64 * self.period_s();
        if leg_s <= 0.0 || t_s.is_nan() || t_s <= 0.0 {
            return self.sample(if t_s > 0.0 { u64::MAX } else { 0 });
        }
        let leg = (t_s / leg_s).floor();
        if leg >= self.legs as f64 {
            return self.sample(u64::MAX);
        }
        let local_s = t_s - leg * leg_s;
        self.path
            .leg_reference_at(!(leg as u64).is_multiple_of(2), local_s, leg_s)
    }

    /// The reference at `tick`: past the last leg (or the run), the final sample at rest.
    /// Allocates nothing.
    pub fn sample(&self, tick: u64) -> JointReference {
        let leg_ticks = self.path.len().saturating_sub(1) as u64;
        if leg_ticks == 0 {
            return self.path.sample(tick);
        }
        let (leg, local) = (tick / leg_ticks, tick % leg_ticks);
        if leg >= self.legs {
            let last_backward = self.legs.is_multiple_of(2);
            // The last leg's own final sample, then the hold.
            let at_end = leg == self.legs && local == 0;
            return self
                .path
                .leg_sample(last_backward, if at_end { leg_ticks } else { u64::MAX });
        }
        self.path.leg_sample(!leg.is_multiple_of(2), local)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::paper_plan;

    #[test]
    fn once_is_the_plan() {
        let plan = paper_plan();
        let s = RunSchedule::once(plan.clone());
        assert_eq!(s.ticks(), 3001);
        for tick in [0, 1, 1000, 2000, 2999, 3000] {
            // Bit for bit (a lockstep run must equal the offline one): `==` would take −0 for 0.
            let bits = |r: JointReference| {
                [r.q_rad, r.qd_rad_s, r.qdd_rad_s2, r.xy_m].map(|v| [v.x.to_bits(), v.y.to_bits()])
            };
            assert_eq!(bits(s.sample(tick)), bits(plan.sample(tick)), "tick {tick}");
        }
        assert_eq!(s.sample(5000).q_rad, plan.sample(3000).q_rad);
        assert_eq!(s.sample(5000).qd_rad_s, nalgebra::Vector2::zeros());
    }

    #[test]
    fn back_and_forth_alternates_legs_and_ends_at_the_start() {
        let plan = paper_plan();
        let back = plan.reversed();
        let s = RunSchedule::back_and_forth(plan.clone(), 2);
        assert_eq!(s.ticks(), 4 * 3000 + 1);
        assert_eq!(s.sample(0), plan.sample(0));
        assert_eq!(s.sample(2999), plan.sample(2999));
        // Leg boundary: the start of the way back, which is where the forward leg ends.
        assert_eq!(s.sample(3000), back.sample(0));
        assert!((back.sample(0).q_rad - plan.sample(3000).q_rad).norm() < 1e-12);
        assert_eq!(s.sample(4500), back.sample(1500));
        assert_eq!(s.sample(6000), plan.sample(0));
        assert_eq!(s.sample(9000 + 7), back.sample(7));
        // After the last leg: held at the start, at rest.
        let end = s.sample(s.ticks() - 1);
        assert!((end.q_rad - plan.initial_q_rad()).norm() < 1e-12);
        assert_eq!(end.qd_rad_s, nalgebra::Vector2::zeros());
        assert_eq!(s.sample(u64::MAX).q_rad, end.q_rad);
    }

    #[test]
    fn with_ticks_cuts_or_extends_the_run() {
        let s = RunSchedule::once(paper_plan()).with_ticks(10_000);
        assert_eq!(s.ticks(), 10_000);
        assert_eq!(s.sample(9_999).q_rad, paper_plan().sample(3000).q_rad);
        assert_eq!(RunSchedule::once(paper_plan()).with_ticks(5).ticks(), 5);
    }

    #[test]
    fn a_job_goes_back_as_itself_played_backwards() {
        use crate::job_config::tests::one_line;
        use crate::test_support::paper_arm;
        let plan = JobPathPlan::new(&one_line(), &paper_arm(), 1e-3).expect("a valid job");
        let n = plan.len() as u64 - 1;
        let s = RunSchedule::back_and_forth(plan.clone(), 1);
        assert_eq!(s.ticks(), 2 * n + 1);
        assert_eq!(s.move_end_tick(), n);
        assert_eq!(s.rest_from_tick(), 2 * n);
        for k in [0, 1, n / 3, n - 1, n] {
            assert_eq!(s.sample(k), plan.sample(k), "forward tick {k}");
            let (back, fwd) = (s.sample(n + k), plan.sample(n - k));
            assert_eq!((back.q_rad, back.qdd_rad_s2), (fwd.q_rad, fwd.qdd_rad_s2));
            assert_eq!(back.qd_rad_s, -fwd.qd_rad_s, "backward tick {k}");
            // Between ticks too, as a pause re-times it.
            let at = s.reference_at((n + k) as f64 * 1e-3);
            assert!((at.q_rad - back.q_rad).norm() < 1e-9, "tick {k}");
            assert!((at.qd_rad_s - back.qd_rad_s).norm() < 1e-9, "tick {k}");
        }
        assert_eq!(s.sample(u64::MAX).q_rad, plan.initial_q_rad());
    }
}
