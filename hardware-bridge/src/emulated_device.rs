//! The board side of the link, for `scara device-emulator`: what a servo-controller board does
//! with the commands it gets (the drive rules of `docs/device-protocol.md`), and the faults the
//! emulator injects (lost, late and corrupted datagrams, a stuck encoder). Pure: the emulator's
//! shell owns the clock, the socket and the plant model.

use device_link::{control, device_fault, status};

/// The board's drive, as the protocol describes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BoardState {
    Disabled,
    Enabled,
    Fault,
}

/// The emulated board's drive state and command watchdog.
#[derive(Debug, Clone)]
pub struct EmulatedDrive {
    state: BoardState,
    fault_bits: u16,
    watchdog_ticks: u32,
    ticks_without_command: u32,
    last_control: u16,
    last_volts: [f32; 2],
}

impl EmulatedDrive {
    /// A powered-up board: disabled and ready, no command yet.
    pub fn new(watchdog_ticks: u32) -> Self {
        Self {
            state: BoardState::Disabled,
            fault_bits: 0,
            watchdog_ticks: watchdog_ticks.max(1),
            ticks_without_command: 0,
            last_control: 0,
            last_volts: [0.0; 2],
        }
    }

    /// A valid command arrived: it takes effect at once (FAULT_RESET outranks ENABLE, STOP
    /// outranks everything but FAULT_RESET).
    pub fn on_command(&mut self, control_bits: u16, volts: [f32; 2]) {
        self.ticks_without_command = 0;
        self.last_control = control_bits;
        self.last_volts = volts;
        if control_bits & control::FAULT_RESET != 0 {
            if self.state == BoardState::Fault {
                self.state = BoardState::Disabled;
                self.fault_bits = 0;
            }
            return;
        }
        if self.state == BoardState::Fault {
            return;
        }
        self.state = if control_bits & control::STOP != 0 || control_bits & control::ENABLE == 0 {
            BoardState::Disabled
        } else {
            BoardState::Enabled
        };
    }

    /// The board's emergency-stop input opened (a momentary press): the output goes off at once
    /// and `FAULT` latches with `EMERGENCY_STOP`, until a `FAULT_RESET`.
    pub fn press_emergency_stop(&mut self) {
        self.state = BoardState::Fault;
        self.fault_bits |= device_fault::EMERGENCY_STOP;
    }

    /// One tick of the board's clock: the watchdog counts; returns the status and fault bits to
    /// report and the voltage the amplifiers apply over the tick.
    pub fn tick(&mut self) -> (u16, u16, [f64; 2]) {
        self.ticks_without_command = self.ticks_without_command.saturating_add(1);
        let timed_out = self.ticks_without_command > self.watchdog_ticks;
        if timed_out && self.state == BoardState::Enabled {
            self.state = BoardState::Fault;
            self.fault_bits |= device_fault::WATCHDOG;
        }
        let mut bits = match self.state {
            BoardState::Disabled => status::READY,
            BoardState::Enabled => status::READY | status::ENABLED,
            BoardState::Fault => status::FAULT,
        };
        if timed_out {
            bits |= status::COMMAND_TIMEOUT;
        }
        let volts = if self.state == BoardState::Enabled && !timed_out {
            [f64::from(self.last_volts[0]), f64::from(self.last_volts[1])]
        } else {
            [0.0; 2]
        };
        (bits, self.fault_bits, volts)
    }
}

/// What the board makes of a command datagram that decoded, at its own tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandVerdict {
    /// The answer to this tick's state: applied.
    OnTime,
    /// The answer to an earlier state: still the newest, applied (and counted late).
    Late,
    /// A voltage that is not finite or beyond the amplifiers' rating: refused, not applied, and
    /// it does not feed the watchdog (it is no valid command).
    BadValue,
    /// An answer to a state the board has not sent yet: refused, as [`CommandVerdict::BadValue`].
    FutureTick,
}

impl CommandVerdict {
    /// Whether the board applies the command.
    pub fn is_applied(self) -> bool {
        matches!(self, CommandVerdict::OnTime | CommandVerdict::Late)
    }
}

/// Judges a decoded command with `volts` answering `command_tick`, at board tick `tick`, for
/// amplifiers rated `limit_v` per axis (V). The value is judged before the tick: a forged NaN is
/// refused as such, not counted late.
pub fn judge_command(
    command_tick: u64,
    volts: [f32; 2],
    tick: u64,
    limit_v: [f64; 2],
) -> CommandVerdict {
    let sane = volts
        .iter()
        .zip(limit_v)
        .all(|(v, limit)| v.is_finite() && f64::from(v.abs()) <= limit);
    if !sane {
        CommandVerdict::BadValue
    } else if command_tick > tick {
        CommandVerdict::FutureTick
    } else if command_tick < tick {
        CommandVerdict::Late
    } else {
        CommandVerdict::OnTime
    }
}

/// What the injector does to one outgoing state datagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Injection {
    /// Send it as it is.
    Send,
    /// Do not send it.
    Drop,
    /// Flip the bits of byte `index` (the CRC then fails at the bridge).
    Corrupt {
        /// Which byte.
        index: usize,
    },
}

/// Seeded, reproducible fault injection.
#[derive(Debug, Clone)]
pub struct FaultInjector {
    state: u64,
    loss_percent: f64,
    corrupt_percent: f64,
    burst: Option<(u64, u64)>,
    /// Datagrams dropped so far.
    pub dropped: u64,
    /// Datagrams corrupted so far.
    pub corrupted: u64,
}

impl FaultInjector {
    /// Drops `loss_percent` % and corrupts `corrupt_percent` % of the datagrams at random (from
    /// `seed`), and drops every one of the ticks `burst = (first, count)`.
    pub fn new(
        seed: u64,
        loss_percent: f64,
        corrupt_percent: f64,
        burst: Option<(u64, u64)>,
    ) -> Self {
        Self {
            state: seed.max(1),
            loss_percent,
            corrupt_percent,
            burst,
            dropped: 0,
            corrupted: 0,
        }
    }

    fn next(&mut self) -> u64 {
        // xorshift64: reproducible, no dependency.
        self.state ^= self.state << 13;
        self.state ^= self.state >> 7;
        self.state ^= self.state << 17;
        self.state
    }

    fn chance(&mut self, percent: f64) -> bool {
        percent > 0.0 && (self.next() % 1_000_000) as f64 / 10_000.0 < percent
    }

    /// The decision for the datagram of `tick`, `len` bytes long.
    pub fn decide(&mut self, tick: u64, len: usize) -> Injection {
        if self
            .burst
            .is_some_and(|(first, count)| tick >= first && tick - first < count)
            || self.chance(self.loss_percent)
        {
            self.dropped += 1;
            return Injection::Drop;
        }
        if self.chance(self.corrupt_percent) {
            self.corrupted += 1;
            return Injection::Corrupt {
                index: (self.next() as usize) % len.max(1),
            };
        }
        Injection::Send
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enables_on_request_and_applies_the_voltage() {
        let mut d = EmulatedDrive::new(20);
        assert_eq!(d.tick().0, status::READY);
        d.on_command(control::ENABLE, [1.5, -2.0]);
        let (s, f, u) = d.tick();
        assert_eq!((s, f), (status::READY | status::ENABLED, 0));
        assert_eq!(u, [1.5, -2.0]);
        d.on_command(control::ENABLE | control::STOP, [1.5, -2.0]);
        assert_eq!(d.tick(), (status::READY, 0, [0.0; 2]), "STOP disables");
        d.on_command(0, [1.0, 1.0]);
        assert_eq!(d.tick().2, [0.0; 2], "no ENABLE: disabled");
    }

    #[test]
    fn the_watchdog_switches_off_and_latches_until_a_fault_reset() {
        let mut d = EmulatedDrive::new(3);
        d.on_command(control::ENABLE, [1.0, 1.0]);
        for _ in 0..3 {
            assert_eq!(d.tick().2, [1.0, 1.0]);
        }
        let (s, f, u) = d.tick();
        assert_eq!(u, [0.0; 2]);
        assert_ne!(s & status::FAULT, 0);
        assert_ne!(s & status::COMMAND_TIMEOUT, 0);
        assert_eq!(f, device_fault::WATCHDOG);
        // Commands again: still faulted (latched), COMMAND_TIMEOUT clears.
        d.on_command(control::ENABLE, [1.0, 1.0]);
        let (s, _, u) = d.tick();
        assert_eq!((s, u), (status::FAULT, [0.0; 2]));
        // FAULT_RESET outranks ENABLE; then a fresh ENABLE enables.
        d.on_command(control::ENABLE | control::FAULT_RESET, [1.0, 1.0]);
        assert_eq!(d.tick(), (status::READY, 0, [0.0; 2]));
        d.on_command(control::ENABLE, [0.5, 0.5]);
        assert_eq!(d.tick().2, [0.5, 0.5]);
    }

    #[test]
    fn forged_values_are_refused_before_the_tick_is_judged() {
        let limit = [10.0, 8.0];
        for volts in [
            [f32::NAN, 0.0],
            [0.0, f32::INFINITY],
            [1e6, 0.0],
            [0.0, -8.5],
        ] {
            // Whatever its tick (earlier, due, later): a bad value, never "late".
            for command_tick in [5, 10, 11] {
                assert_eq!(
                    judge_command(command_tick, volts, 10, limit),
                    CommandVerdict::BadValue,
                    "{volts:?} at {command_tick}"
                );
            }
        }
        assert_eq!(
            judge_command(10, [10.0, -8.0], 10, limit),
            CommandVerdict::OnTime
        );
        assert_eq!(
            judge_command(9, [1.0, 1.0], 10, limit),
            CommandVerdict::Late
        );
        assert_eq!(
            judge_command(11, [1.0, 1.0], 10, limit),
            CommandVerdict::FutureTick
        );
        assert!(CommandVerdict::Late.is_applied() && !CommandVerdict::FutureTick.is_applied());
    }

    #[test]
    fn injection_is_reproducible_and_at_the_configured_rate() {
        let run = |seed| {
            let mut inj = FaultInjector::new(seed, 1.0, 0.5, Some((100, 20)));
            (0..100_000).map(|t| inj.decide(t, 52)).collect::<Vec<_>>()
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
        let decisions = run(7);
        assert!(
            decisions[100..120].iter().all(|d| *d == Injection::Drop),
            "the burst"
        );
        let drops = decisions.iter().filter(|d| **d == Injection::Drop).count();
        let corrupts = decisions
            .iter()
            .filter(|d| matches!(d, Injection::Corrupt { .. }))
            .count();
        // 1 % of 100 000 ≈ 1000 (± 4σ ≈ 126), plus the 20 of the burst.
        assert!((874..=1146).contains(&(drops - 20)), "{drops}");
        assert!((410..=590).contains(&corrupts), "{corrupts}");
        assert!(
            decisions
                .iter()
                .all(|d| !matches!(d, Injection::Corrupt { index } if *index >= 52))
        );
        let mut none = FaultInjector::new(1, 0.0, 0.0, None);
        assert!((0..10_000).all(|t| none.decide(t, 52) == Injection::Send));
    }
}
