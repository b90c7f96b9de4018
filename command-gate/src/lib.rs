//! What the plant does with the commands that reach it: the safe-degradation policy shared by the
//! simulated arm and the hardware bridge.
//!
//! At tick k the plant applies the command computed from its sample k−1 (the loop's one-tick
//! transport delay). If that command has not arrived, the last applied voltage is held for up to
//! `hold_ticks` consecutive ticks; one more miss and the output goes to zero volts and a fault is
//! latched until [`CommandGate::reset`]. A command that is not finite, exceeds the limit, or
//! carries a tick that cannot be right is rejected, counted, and treated as missing.
//!
//! A command is applied only at the tick it is due: the answer to sample k − 1 at tick k, never
//! earlier, never later. One stamped ahead of the sample it could answer (the plant has not
//! sampled that tick yet), or a second one for a tick already answered, is a bad tick; one
//! stamped for a tick already past is late. Each is counted once, when it arrives, and dropped:
//! nothing is kept for a later tick.
//!
//! Pure: the caller says which tick it is and what arrived; no clock, no I/O.
//!
//! This crate must never depend on IPC (the bus, iceoryx2), clocks (`std::time`), threads, the
//! simulator, the hardware bridge or any other core of the stack: its only dependency is
//! `nalgebra`, so the simulated plant and the bridge judge commands with the same code.

use nalgebra::Vector2;

/// The policy's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandGateConfig {
    /// Consecutive ticks a late command may be stood in for by the last applied one.
    pub hold_ticks: u32,
    /// A command with |u| above this (V) on any axis is rejected.
    pub limit_v: f64,
}

/// Why the gate latched a fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GateFault {
    /// More than `hold_ticks` consecutive ticks without a usable command.
    CommandTimeout,
}

/// How the command applied at a tick was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Applied {
    /// Before the first command is due (tick 0): zero volts, no miss.
    Idle,
    /// The command for the previous tick arrived in time and is applied.
    OnTime,
    /// It did not arrive (or was rejected): the last applied voltage is held.
    Holding,
    /// The fault is latched: zero volts.
    Faulted,
}

/// What the gate has counted since construction (or `reset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GateCounters {
    /// Commands applied on time.
    pub on_time: u64,
    /// Ticks whose command was not at the plant by its tick: deadline misses.
    pub deadline_misses: u64,
    /// Commands rejected for a non-finite value.
    pub rejected_not_finite: u64,
    /// Commands rejected for exceeding the limit.
    pub rejected_out_of_range: u64,
    /// Commands rejected for an impossible tick: ahead of the newest sample (the plant has not
    /// sampled it yet), or a second command for a tick already answered.
    pub rejected_bad_tick: u64,
    /// Commands that arrived after the tick they were due at (stamped for a past tick).
    pub rejected_late: u64,
    /// Ticks at which more commands were queued than the per-tick drain takes (a flood: the
    /// rest waits for the next tick, or is overwritten in the bounded buffer unseen).
    pub flooded_ticks: u64,
    /// Ticks the last voltage was held.
    pub held: u64,
    /// Ticks at zero volts because of the latched fault.
    pub faulted: u64,
}

/// The late-command and bad-command policy. See the module doc.
#[derive(Debug, Clone)]
pub struct CommandGate {
    cfg: CommandGateConfig,
    last_applied_v: Vector2<f64>,
    consecutive_misses: u32,
    fault: Option<GateFault>,
    counters: GateCounters,
    /// The newest tick a sane command was taken for: a second one for it, whenever it comes, is
    /// a bad tick (not late).
    answered_tick: Option<u64>,
}

/// A command as it reached the plant: the tick of the sample it answers and its voltages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArrivedCommand {
    /// The tick of the joint-state sample this command answers.
    pub tick: u64,
    /// Voltage per axis.
    pub u_v: [f64; 2],
}

impl CommandGate {
    /// A gate that has applied nothing yet.
    pub fn new(cfg: CommandGateConfig) -> Self {
        Self {
            cfg,
            last_applied_v: Vector2::zeros(),
            consecutive_misses: 0,
            fault: None,
            counters: GateCounters::default(),
            answered_tick: None,
        }
    }

    /// The voltage to apply over tick `tick`, given the newest command that arrived since the
    /// previous tick (`None` if none did).
    pub fn apply(&mut self, tick: u64, arrived: Option<ArrivedCommand>) -> (Vector2<f64>, Applied) {
        if self.fault.is_some() {
            self.counters.faulted += 1;
            self.last_applied_v = Vector2::zeros();
            return (self.last_applied_v, Applied::Faulted);
        }
        let Some(due) = tick.checked_sub(1) else {
            return (Vector2::zeros(), Applied::Idle);
        };
        if let Some(u) = arrived.and_then(|c| self.usable(due, c)) {
            self.counters.on_time += 1;
            self.consecutive_misses = 0;
            self.last_applied_v = u;
            return (u, Applied::OnTime);
        }
        self.counters.deadline_misses += 1;
        self.consecutive_misses += 1;
        if self.consecutive_misses > self.cfg.hold_ticks {
            self.fault = Some(GateFault::CommandTimeout);
            self.counters.faulted += 1;
            self.last_applied_v = Vector2::zeros();
            return (self.last_applied_v, Applied::Faulted);
        }
        self.counters.held += 1;
        (self.last_applied_v, Applied::Holding)
    }

    /// Judges a command as it arrives, before tick `tick`, whether or not it will be the one
    /// applied: a bad one (not finite, beyond the limit, answering a sample not taken yet, a
    /// second one for a tick already answered) or a late one (for a tick already past) is counted
    /// and dropped here, so it is counted even when nothing else happens at this tick. Only the
    /// command due at `tick` (the answer to sample `tick − 1`) is returned, for `apply`. Each
    /// command is counted once: `apply` finds nothing wrong with a command that passed here.
    pub fn screen(&mut self, tick: u64, c: ArrivedCommand) -> Option<ArrivedCommand> {
        let Some(due) = tick.checked_sub(1) else {
            // Nothing is due before the first sample: any command is from the future.
            self.counters.rejected_bad_tick += 1;
            return None;
        };
        if !self.judge(due, &c) {
            return None;
        }
        self.answered_tick = Some(due);
        Some(c)
    }

    /// Counts a tick at which the drain stopped at its bound with commands still queued.
    pub fn count_flood(&mut self) {
        self.counters.flooded_ticks += 1;
    }

    /// Whether `c` is the sane command due for tick `due`; counts a rejection if not.
    fn judge(&mut self, due: u64, c: &ArrivedCommand) -> bool {
        if c.u_v.iter().any(|u| !u.is_finite()) {
            self.counters.rejected_not_finite += 1;
            return false;
        }
        if c.u_v.iter().any(|u| u.abs() > self.cfg.limit_v) {
            self.counters.rejected_out_of_range += 1;
            return false;
        }
        if c.tick > due || self.answered_tick == Some(c.tick) {
            self.counters.rejected_bad_tick += 1;
            return false;
        }
        if c.tick < due {
            self.counters.rejected_late += 1;
            return false;
        }
        true
    }

    /// The command's voltages if it is the one due at tick `due + 1`. A command that passed
    /// [`screen`](Self::screen) is; one handed over without screening is judged (and counted)
    /// here.
    fn usable(&mut self, due: u64, c: ArrivedCommand) -> Option<Vector2<f64>> {
        let screened = self.answered_tick == Some(due) && c.tick == due;
        (screened || self.judge(due, &c)).then(|| {
            self.answered_tick = Some(due);
            Vector2::new(c.u_v[0], c.u_v[1])
        })
    }

    /// Whether a command would be rejected outright (not finite, out of range), whatever its tick.
    pub fn rejects(&self, u_v: [f64; 2]) -> bool {
        u_v.iter()
            .any(|u| !u.is_finite() || u.abs() > self.cfg.limit_v)
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<GateFault> {
        self.fault
    }

    /// Counters since construction or the last reset.
    pub fn counters(&self) -> GateCounters {
        self.counters
    }

    /// Clears the fault (an explicit operator action, never automatic). The output restarts from
    /// zero volts; the counters keep counting.
    pub fn reset(&mut self) {
        self.fault = None;
        self.consecutive_misses = 0;
        self.last_applied_v = Vector2::zeros();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gate(hold_ticks: u32) -> CommandGate {
        CommandGate::new(CommandGateConfig {
            hold_ticks,
            limit_v: 10.0,
        })
    }

    fn cmd(tick: u64, u: f64) -> Option<ArrivedCommand> {
        Some(ArrivedCommand { tick, u_v: [u, -u] })
    }

    #[test]
    fn applies_the_command_for_the_previous_tick() {
        let mut g = gate(3);
        assert_eq!(g.apply(0, None), (Vector2::zeros(), Applied::Idle));
        assert_eq!(
            g.apply(1, cmd(0, 1.0)),
            (Vector2::new(1.0, -1.0), Applied::OnTime)
        );
        assert_eq!(g.apply(2, cmd(1, 2.0)).1, Applied::OnTime);
        assert_eq!(g.counters().on_time, 2);
        assert_eq!(g.counters().deadline_misses, 0);
    }

    #[test]
    fn holds_for_hold_ticks_then_zeroes_and_latches() {
        let mut g = gate(3);
        g.apply(1, cmd(0, 2.0));
        for k in 2..=4 {
            assert_eq!(
                g.apply(k, None),
                (Vector2::new(2.0, -2.0), Applied::Holding),
                "tick {k}"
            );
        }
        assert_eq!(g.apply(5, None), (Vector2::zeros(), Applied::Faulted));
        assert_eq!(g.fault(), Some(GateFault::CommandTimeout));
        // Latched: a good command afterwards does not clear it.
        assert_eq!(
            g.apply(6, cmd(5, 1.0)),
            (Vector2::zeros(), Applied::Faulted)
        );
        assert_eq!(g.counters().deadline_misses, 4);
        assert_eq!(g.counters().held, 3);
        g.reset();
        assert_eq!(g.fault(), None);
        assert_eq!(g.counters().deadline_misses, 4, "a reset keeps the counts");
        assert_eq!(g.apply(7, cmd(6, 1.0)).1, Applied::OnTime);
    }

    #[test]
    fn a_late_command_that_recovers_in_time_resets_the_hold() {
        let mut g = gate(2);
        g.apply(1, cmd(0, 1.0));
        assert_eq!(g.apply(2, None).1, Applied::Holding);
        assert_eq!(
            g.apply(3, cmd(1, 5.0)).1,
            Applied::Holding,
            "a stale command is not the one due"
        );
        assert_eq!(g.apply(4, cmd(3, 3.0)).1, Applied::OnTime);
        assert_eq!(g.apply(5, None).1, Applied::Holding);
        assert_eq!(g.apply(6, None).1, Applied::Holding);
        assert_eq!(g.apply(7, None).1, Applied::Faulted);
    }

    #[test]
    fn rejects_nan_out_of_range_and_future_ticks() {
        let mut g = gate(10);
        g.apply(1, cmd(0, 1.0));
        assert_eq!(
            g.apply(2, cmd(1, f64::NAN)),
            (Vector2::new(1.0, -1.0), Applied::Holding)
        );
        assert_eq!(g.apply(3, cmd(2, 10.5)).1, Applied::Holding);
        assert_eq!(g.apply(4, cmd(99, 1.0)).1, Applied::Holding);
        assert_eq!(
            g.apply(5, cmd(4, 10.0)).1,
            Applied::OnTime,
            "the limit itself is allowed"
        );
        let c = g.counters();
        assert_eq!(
            (
                c.rejected_not_finite,
                c.rejected_out_of_range,
                c.rejected_bad_tick
            ),
            (1, 1, 1)
        );
        assert_eq!(c.deadline_misses, 3);
        assert!(
            g.rejects([f64::INFINITY, 0.0]) && g.rejects([0.0, -11.0]) && !g.rejects([9.0, -9.0])
        );
    }

    #[test]
    fn a_bad_command_is_counted_when_it_arrives_even_too_late_to_matter() {
        let mut g = gate(10);
        g.apply(1, cmd(0, 1.0));
        // Before tick 3: the NaN answer to sample 1 came late, beside the due answer to sample 2.
        let late_nan = g.screen(
            3,
            ArrivedCommand {
                tick: 1,
                u_v: [f64::NAN, 0.0],
            },
        );
        let due = g.screen(
            3,
            ArrivedCommand {
                tick: 2,
                u_v: [2.0, -2.0],
            },
        );
        let future = g.screen(
            3,
            ArrivedCommand {
                tick: 7,
                u_v: [1.0, 1.0],
            },
        );
        let too_big = g.screen(
            3,
            ArrivedCommand {
                tick: 2,
                u_v: [11.0, 0.0],
            },
        );
        assert_eq!((late_nan, future, too_big), (None, None, None));
        assert_eq!(g.apply(3, due), (Vector2::new(2.0, -2.0), Applied::OnTime));
        let c = g.counters();
        assert_eq!(
            (
                c.rejected_not_finite,
                c.rejected_bad_tick,
                c.rejected_out_of_range
            ),
            (1, 1, 1),
            "each counted once, at arrival"
        );
    }

    #[test]
    fn only_the_command_due_is_taken_ahead_past_and_second_ones_are_counted() {
        let mut g = gate(10);
        let c = |tick: u64, u: f64| ArrivedCommand { tick, u_v: [u, u] };
        // Before tick 5 (due: the answer to sample 4).
        assert_eq!(g.screen(5, c(1004, 9.9)), None, "far ahead");
        assert_eq!(
            g.screen(5, c(u64::MAX, 9.9)),
            None,
            "the last tick there is"
        );
        assert_eq!(g.screen(5, c(5, 9.9)), None, "sample 5 is not taken yet");
        assert_eq!(g.screen(5, c(2, 9.9)), None, "for a tick already past");
        assert_eq!(g.screen(5, c(4, 1.0)), Some(c(4, 1.0)));
        assert_eq!(g.screen(5, c(4, 9.9)), None, "a second answer to sample 4");
        assert_eq!(g.apply(5, Some(c(4, 1.0))).1, Applied::OnTime);
        assert_eq!(
            g.screen(6, c(4, 9.9)),
            None,
            "a second answer, a tick later"
        );
        let n = g.counters();
        assert_eq!((n.rejected_bad_tick, n.rejected_late), (5, 1));
        // Nothing was kept: at tick 1005 the command stamped 1004 is not there.
        for k in 6..1005 {
            let due = g.screen(k, c(k - 1, 1.0));
            assert_eq!(g.apply(k, due).1, Applied::OnTime);
        }
        assert_eq!(g.apply(1005, None).1, Applied::Holding);
        // Before the first sample nothing can be due.
        let mut g = gate(10);
        assert_eq!(g.screen(0, c(0, 1.0)), None);
        assert_eq!(g.counters().rejected_bad_tick, 1);
        g.count_flood();
        assert_eq!(g.counters().flooded_ticks, 1);
    }

    #[test]
    fn zero_hold_ticks_faults_on_the_first_miss() {
        let mut g = gate(0);
        g.apply(1, cmd(0, 1.0));
        assert_eq!(g.apply(2, None).1, Applied::Faulted);
    }
}
