//! The absolute-deadline periodic tick: deadline k is `start + k · period`, never "now + period",
//! so lateness never accumulates. A tick that wakes after the following deadline is an overrun.

use crate::clock::{monotonic_ns, sleep_until_ns};

/// One wake-up of the ticker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tick {
    /// Tick number, from 0.
    pub index: u64,
    /// The deadline this tick was due at (CLOCK_MONOTONIC ns).
    pub deadline_ns: u64,
    /// When the thread actually woke.
    pub woke_ns: u64,
}

impl Tick {
    /// Wake-up lateness (ns).
    pub fn lateness_ns(&self) -> u64 {
        self.woke_ns.saturating_sub(self.deadline_ns)
    }
}

/// A 1/period clock on absolute deadlines.
#[derive(Debug, Clone)]
pub struct DeadlineTicker {
    start_ns: u64,
    period_ns: u64,
    next: u64,
    overruns: u64,
}

impl DeadlineTicker {
    /// A ticker whose tick 0 is due at `start_ns`.
    pub fn new(start_ns: u64, period_ns: u64) -> Self {
        Self {
            start_ns,
            period_ns: period_ns.max(1),
            next: 0,
            overruns: 0,
        }
    }

    /// The deadline of tick `index`.
    pub fn deadline_ns(&self, index: u64) -> u64 {
        self.start_ns + index * self.period_ns
    }

    /// Sleeps until the next tick's deadline and returns it. A tick whose deadline has already
    /// passed returns at once (catching up, tick by tick, as a real drive's clock would); one that
    /// wakes after the following deadline counts as an overrun. `None` if a signal interrupted the
    /// sleep (the caller checks its stop flag and calls again).
    pub fn wait(&mut self) -> Option<Tick> {
        let deadline_ns = self.deadline_ns(self.next);
        if !sleep_until_ns(deadline_ns) {
            return None;
        }
        let woke_ns = monotonic_ns();
        let tick = Tick {
            index: self.next,
            deadline_ns,
            woke_ns,
        };
        if woke_ns >= deadline_ns + self.period_ns {
            self.overruns += 1;
        }
        self.next += 1;
        Some(tick)
    }

    /// Ticks that woke a full period or more late.
    pub fn overruns(&self) -> u64 {
        self.overruns
    }

    /// The period (ns).
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadlines_are_absolute_and_ticks_consecutive() {
        let start = monotonic_ns() + 1_000_000;
        let mut t = DeadlineTicker::new(start, 1_000_000);
        for k in 0..5 {
            let tick = t.wait().expect("no signal here");
            assert_eq!(tick.index, k);
            assert_eq!(tick.deadline_ns, start + k * 1_000_000);
            assert!(tick.woke_ns >= tick.deadline_ns);
        }
    }

    #[test]
    fn a_deadline_long_past_is_an_overrun_and_caught_up() {
        let start = monotonic_ns() - 10_000_000;
        let mut t = DeadlineTicker::new(start, 1_000_000);
        let first = t.wait().unwrap();
        assert_eq!(first.index, 0);
        assert!(first.lateness_ns() >= 10_000_000);
        assert_eq!(t.overruns(), 1);
        // The next ones are also past due: returned at once, not skipped.
        assert_eq!(t.wait().unwrap().index, 1);
    }
}
