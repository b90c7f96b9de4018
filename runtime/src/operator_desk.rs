//! The plant side's desk on the operator service (`bus::operator`): it owns `estop` and
//! `reset`, because it applies the voltage. The e-stop service is polled once per tick by the
//! plant loop before the tick's voltage is picked, so an e-stop that arrived by then puts that
//! very tick at zero volts; the operator service (a `reset`, or an `estop` sent there) once per
//! tick after the joint state is published, off the path from sample to command, where a flood
//! of requests costs the loop nothing it must be quick for: what it takes there counts from the
//! next tick.
//!
//! - `estop`: latched ([`EStopLatch`]); zero volts from the tick it is taken at, every tick
//!   after, until a reset. Always accepted (a second one while latched changes nothing).
//! - `reset`: releases the e-stop, then clears a latched fault with the one reset semantics of
//!   `plant_side::reset`; with neither latched it changes nothing and says so.
//!
//! The answers' texts are fixed strings (no allocation in the loop); the tick they took effect
//! at travels in the answer's `tick`.

use bus::clock::monotonic_ns;
use bus::messages::{Control, LAYOUT_VERSION, Role, control_request};
use bus::operator::{OperatorAnswer, OperatorRequest, OperatorServer, request_kind};
use bus::{PortError, Subscriber};
use command_gate::CommandGate;

use super::loop_log::{LoopEvent, LoopLog};
use super::plant_side::{self, LatchedFault, ResetOutcome};

/// The operator's e-stop: latched from the tick it was taken at.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EStopLatch {
    engaged_at: Option<u64>,
    /// The device's own e-stop input as last seen (the bridge's board).
    device_open: bool,
}

impl EStopLatch {
    /// Whether the e-stop is latched.
    pub fn engaged(&self) -> bool {
        self.engaged_at.is_some()
    }

    /// Latches it at tick `k` (kept at the first tick if it already was). Returns the tick
    /// from which the output is zero.
    pub fn engage(&mut self, k: u64) -> u64 {
        *self.engaged_at.get_or_insert(k)
    }

    /// The device's e-stop input at tick `k`: its opening latches the e-stop (an edge, so a
    /// reset while the board still reports it — its own fault reset under way — does not latch
    /// it again; a board whose input stays open keeps its device fault, and zero volts, anyway).
    /// Returns whether it latched now.
    pub fn device_input(&mut self, open: bool, k: u64) -> bool {
        let opened = open && !self.device_open;
        self.device_open = open;
        if opened && !self.engaged() {
            self.engage(k);
            return true;
        }
        false
    }

    /// Releases it; whether it was latched.
    pub fn release(&mut self) -> bool {
        self.engaged_at.take().is_some()
    }
}

/// What an operator's reset did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OperatorReset {
    /// The e-stop was released (and a fault cleared, if one was latched too).
    EStopReleased,
    /// A latched fault was cleared.
    FaultCleared,
    /// Nothing was latched: nothing changed.
    NothingLatched,
}

/// The one reset, for `scara ctl reset` and `scara reset` alike: the e-stop released, then the
/// latched fault cleared (`plant_side::reset`).
pub fn reset(
    estop: &mut EStopLatch,
    side: &mut impl LatchedFault,
    gate: &mut CommandGate,
    log: &mut LoopLog,
    (k, seq): (u64, u64),
) -> OperatorReset {
    let released = estop.release();
    if released {
        log.push(LoopEvent::EStopReleased { tick: k, seq });
        // A fault latched as well is cleared by the same reset; with none, nothing more to say.
        if gate.fault().is_none() && !side.own_fault_latched() {
            return OperatorReset::EStopReleased;
        }
    }
    match (plant_side::reset(side, gate, log, k), released) {
        (_, true) => OperatorReset::EStopReleased,
        (ResetOutcome::Cleared, false) => OperatorReset::FaultCleared,
        (ResetOutcome::NothingLatched, false) => OperatorReset::NothingLatched,
    }
}

/// Takes `scara reset`'s requests (the control stream) that arrived; each is the one
/// [`reset`]. Returns whether any cleared something.
pub fn take_controls<L: LatchedFault>(
    controls: &Subscriber<Control>,
    desk: Desk<'_, L>,
    k: u64,
) -> Result<bool, PortError> {
    let mut cleared = false;
    while let Some(c) = controls.receive()? {
        if c.layout_version == LAYOUT_VERSION && c.request == control_request::RESET_FAULT {
            let done = reset(desk.estop, desk.side, desk.gate, desk.log, (k, c.seq));
            cleared |= done != OperatorReset::NothingLatched;
        }
    }
    Ok(cleared)
}

/// The desk's parts the loop lends it for one tick.
pub struct Desk<'a, L: LatchedFault> {
    /// The e-stop.
    pub estop: &'a mut EStopLatch,
    /// What a reset clears besides the gate's fault.
    pub side: &'a mut L,
    /// The command gate.
    pub gate: &'a mut CommandGate,
    /// The loop's log.
    pub log: &'a mut LoopLog,
}

/// Which of the plant side's two polls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Poll {
    /// The e-stop service, before tick `k`'s voltage is picked: effective at `k`.
    EStops,
    /// The operator service, after tick `k`'s joint state is published: effective at `k + 1`.
    Operator,
}

/// Takes the operator's requests of `poll` at tick `k` and answers the ones the plant side
/// owns.
pub fn serve<L: LatchedFault>(
    server: &OperatorServer,
    desk: Desk<'_, L>,
    k: u64,
    poll: Poll,
) -> Result<(), PortError> {
    let Desk {
        estop,
        side,
        gate,
        log,
    } = desk;
    // The first tick whose voltage a request taken now can change.
    let k = match poll {
        Poll::EStops => k,
        Poll::Operator => k + 1,
    };
    let decide = |request: &OperatorRequest| {
        let t_arrived_ns = monotonic_ns();
        let (tick, reason) = match request.kind {
            request_kind::ESTOP => {
                let was = estop.engaged();
                let from = estop.engage(k);
                if !was {
                    log.push(LoopEvent::EStop {
                        tick: from,
                        seq: request.seq,
                    });
                }
                let reason = if was {
                    "e-stop already latched: zero volts until `scara ctl reset`"
                } else {
                    "e-stop latched: zero volts until `scara ctl reset`"
                };
                (from, reason)
            }
            request_kind::RESET => {
                let reason = match reset(estop, side, gate, log, (k, request.seq)) {
                    OperatorReset::EStopReleased => {
                        "e-stop released: the output follows the controller again"
                    }
                    OperatorReset::FaultCleared => "latched fault cleared: the output comes back",
                    OperatorReset::NothingLatched => "nothing to reset: no e-stop or fault latched",
                };
                (k, reason)
            }
            _ => return None,
        };
        Some(answer(request, tick, t_arrived_ns, reason))
    };
    match poll {
        Poll::EStops => server.take_estops(decide),
        Poll::Operator => server.take(decide),
    }
}

/// The plant side's accepted answer to `request`, effective at `tick`.
fn answer(request: &OperatorRequest, tick: u64, t_arrived_ns: u64, reason: &str) -> OperatorAnswer {
    let mut a = OperatorAnswer::new(Role::Plant, request, true, reason);
    a.tick = tick;
    a.t_arrived_ns = t_arrived_ns;
    a.t_answered_ns = monotonic_ns();
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_latch_keeps_its_first_tick_until_released() {
        let mut e = EStopLatch::default();
        assert!(!e.engaged());
        assert_eq!(e.engage(7), 7);
        assert_eq!(e.engage(9), 7, "a second e-stop keeps the first tick");
        assert!(e.engaged());
        assert!(e.release());
        assert!(!e.engaged());
        assert!(!e.release(), "nothing left to release");
        assert_eq!(e.engage(12), 12);
    }

    #[test]
    fn the_devices_input_latches_on_its_opening_only() {
        let mut e = EStopLatch::default();
        assert!(!e.device_input(false, 1));
        assert!(e.device_input(true, 2), "it opened");
        assert!(!e.device_input(true, 3), "still open: latched already");
        assert!(e.release());
        // Released while the board still reports it (its fault reset under way): not again.
        assert!(!e.device_input(true, 4));
        assert!(!e.engaged());
        assert!(!e.device_input(false, 5));
        assert!(e.device_input(true, 6), "a new opening latches again");
        assert_eq!(e.engage(9), 6);
    }
}
