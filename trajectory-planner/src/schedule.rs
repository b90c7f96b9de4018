//! The run: the plan once, or back and forth for a number of cycles, then held at rest.
//!
//! One cycle is the plan forward and then its reverse. The legs share their end samples (the end
//! of one leg is the start of the next, at rest), so a leg of a plan with N+1 samples adds N ticks.

use crate::{ContinuousPathPlan, JointReference};

/// What to run and for how long, tick by tick.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSchedule {
    forward: ContinuousPathPlan,
    backward: ContinuousPathPlan,
    /// Number of legs to run (1 for a single pass, 2 per cycle).
    legs: u64,
    /// Ticks in the run (the last one included): tick 0 … ticks − 1.
    ticks: u64,
}

impl RunSchedule {
    /// The plan once: as many ticks as it has samples.
    pub fn once(plan: ContinuousPathPlan) -> Self {
        let ticks = plan.len() as u64;
        Self {
            backward: plan.reversed(),
            forward: plan,
            legs: 1,
            ticks,
        }
    }

    /// Forward and back `cycles` times (`cycles` ≥ 1), ending where it started.
    pub fn back_and_forth(plan: ContinuousPathPlan, cycles: u32) -> Self {
        let legs = 2 * u64::from(cycles.max(1));
        let leg_ticks = plan.len().saturating_sub(1) as u64;
        Self {
            backward: plan.reversed(),
            forward: plan,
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
        self.forward.period_s()
    }

    /// The tick at which the first move ends (the metrics' "end of the move").
    pub fn move_end_tick(&self) -> u64 {
        self.forward.move_end_tick()
    }

    /// Where the run starts.
    pub fn initial_q_rad(&self) -> nalgebra::Vector2<f64> {
        self.forward.initial_q_rad()
    }

    /// The tick from which the run is at rest for good: the end of the last leg's move.
    pub fn rest_from_tick(&self) -> u64 {
        let leg_ticks = self.forward.len().saturating_sub(1) as u64;
        (self.legs - 1) * leg_ticks + self.forward.move_end_tick()
    }

    /// The reference at `t_s` seconds from tick 0, between ticks too: the legs' continuous
    /// plans, evaluated without precomputation (what a re-timed run follows). At a tick's time
    /// it is [`Self::sample`] up to rounding. Allocates nothing.
    pub fn reference_at(&self, t_s: f64) -> JointReference {
        let leg_s = self.forward.len().saturating_sub(1) as f64 * self.period_s();
        if leg_s <= 0.0 || t_s.is_nan() || t_s <= 0.0 {
            return self.sample(if t_s > 0.0 { u64::MAX } else { 0 });
        }
        let leg = (t_s / leg_s).floor();
        if leg >= self.legs as f64 {
            return self.sample(u64::MAX);
        }
        let local_s = t_s - leg * leg_s;
        if (leg as u64).is_multiple_of(2) {
            self.forward.line().reference_at(local_s)
        } else {
            self.backward.line().reference_at(local_s)
        }
    }

    /// The reference at `tick`: past the last leg (or the run), the final sample at rest.
    /// Allocates nothing.
    pub fn sample(&self, tick: u64) -> JointReference {
        let leg_ticks = self.forward.len().saturating_sub(1) as u64;
        if leg_ticks == 0 {
            return self.forward.sample(tick);
        }
        let (leg, local) = (tick / leg_ticks, tick % leg_ticks);
        if leg >= self.legs {
            let last = if self.legs.is_multiple_of(2) {
                &self.backward
            } else {
                &self.forward
            };
            // The last leg's own final sample, then the hold.
            let at_end = leg == self.legs && local == 0;
            return last.sample(if at_end { leg_ticks } else { u64::MAX });
        }
        if leg.is_multiple_of(2) {
            self.forward.sample(local)
        } else {
            self.backward.sample(local)
        }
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
}
