//! What the plant side's one loop (`plant_loop.rs`) shares between the simulated arm
//! (`plant.rs`) and the hardware bridge (`bridge.rs`) beyond the loop itself: the command gate's
//! pick at each tick ([`command_for`]), the operator's reset ([`reset`]: one semantics, below) and
//! the heartbeat's counters ([`counters`]).
//!
//! How each side ticks (why the plant side waits on its own clock, not on the runner's WaitSet):
//! - the simulated arm in `realtime` sleeps to absolute CLOCK_MONOTONIC deadlines
//!   (`clock_nanosleep(TIMER_ABSTIME)`, [`bus::ticker::DeadlineTicker`]): a WaitSet interval is
//!   relative and re-armed after each wake, so its lateness would accumulate;
//! - the simulated arm in `lockstep` ticks when the command answering its sample has arrived
//!   (a wait on the command stream's event, bounded by the lockstep timeout);
//! - the bridge ticks on the device's state datagrams: a `poll` on its UDP socket, bounded by
//!   its own late deadline (iceoryx2's WaitSet takes only its own file-descriptor type).
//!
//! **Reset semantics** (the same for the simulated arm and the bridge): a reset request
//! (`scara reset`, a `Control` message with `RESET_FAULT`) clears a latched fault — the command
//! gate's and the plant side's own (the bridge's drive fault) — and brings the output back: the
//! gate restarts from zero volts and applies the controller's commands again (the bridge once its
//! drive is enabled again). A reset while no fault is latched does nothing — the gate keeps the
//! voltage it holds — and is logged as such. Counters are never reset.

use bus::messages::plant_counters as pk;
use bus::messages::{Command, HEALTH_COUNTERS};
use bus::{PortError, Subscriber};
use command_gate::{Applied, CommandGate, GateCounters};
use nalgebra::Vector2;

use super::loop_log::{LoopEvent, LoopLog};

/// What differs between the simulated arm and the bridge in a reset.
pub trait LatchedFault {
    /// Whether the plant side itself has latched a fault (besides the command gate's).
    fn own_fault_latched(&self) -> bool;

    /// Clears the plant side's own latched fault and starts bringing the output back (called
    /// only when a fault is latched).
    fn clear_own_fault(&mut self);

    /// What the loop log says when a fault was reset at tick `k`.
    fn reset_event(&self, k: u64) -> LoopEvent;
}

/// The simulated arm latches no fault of its own: the command gate's is the only one.
impl LatchedFault for plant_sim::ScaraPlant {
    fn own_fault_latched(&self) -> bool {
        false
    }

    fn clear_own_fault(&mut self) {}

    fn reset_event(&self, k: u64) -> LoopEvent {
        LoopEvent::PlantReset { tick: k }
    }
}

/// The bridge's own fault is its drive's (the safety layer's, the link's, or the gate's timeout
/// latched into it); clearing it takes the drive through its reset back to enabled.
impl LatchedFault for hardware_bridge::BridgeCore {
    fn own_fault_latched(&self) -> bool {
        self.fault().is_some()
    }

    fn clear_own_fault(&mut self) {
        self.request_reset();
    }

    fn reset_event(&self, k: u64) -> LoopEvent {
        LoopEvent::BridgeReset { tick: k }
    }
}

/// What a reset request did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ResetOutcome {
    /// A latched fault was cleared.
    Cleared,
    /// No fault was latched: nothing changed.
    NothingLatched,
}

/// The operator's reset, as the module doc says: clears the gate's and the side's latched
/// fault, or does nothing if none is latched; logs either.
pub fn reset(
    side: &mut impl LatchedFault,
    gate: &mut CommandGate,
    log: &mut LoopLog,
    k: u64,
) -> ResetOutcome {
    if gate.fault().is_none() && !side.own_fault_latched() {
        log.push(LoopEvent::NothingToReset { tick: k });
        return ResetOutcome::NothingLatched;
    }
    gate.reset();
    side.clear_own_fault();
    log.push(side.reset_event(k));
    ResetOutcome::Cleared
}

/// The voltage for tick `k` and how the gate chose it: the command due (the answer to sample
/// `k − 1`) if it came, else what the gate decides (hold, then zero volts and a latched fault).
pub fn command_for(
    commands: &Subscriber<Command>,
    gate: &mut CommandGate,
    k: u64,
) -> Result<(Vector2<f64>, Applied), PortError> {
    let arrived = super::due_command::due_command(commands, gate, k)?;
    Ok(gate.apply(k, arrived))
}

/// The plant side's heartbeat counters from the command gate's (the simulated plant and the
/// bridge report the same ones).
pub fn counters(g: &GateCounters, overruns: u64) -> [u64; HEALTH_COUNTERS] {
    let mut c = [0; HEALTH_COUNTERS];
    c[pk::DEADLINE_MISSES] = g.deadline_misses;
    c[pk::ON_TIME] = g.on_time;
    c[pk::REJECTED_NOT_FINITE] = g.rejected_not_finite;
    c[pk::REJECTED_OUT_OF_RANGE] = g.rejected_out_of_range;
    c[pk::REJECTED_BAD_TICK] = g.rejected_bad_tick;
    c[pk::HELD] = g.held;
    c[pk::FAULTED] = g.faulted;
    c[pk::TICK_OVERRUNS] = overruns;
    c[pk::REJECTED_LATE] = g.rejected_late;
    c[pk::FLOODED_TICKS] = g.flooded_ticks;
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use hardware_bridge::{BridgeCore, BridgeFault};

    fn gate() -> CommandGate {
        CommandGate::new(command_gate::CommandGateConfig {
            hold_ticks: 3,
            limit_v: 10.0,
        })
    }

    fn cmd(tick: u64, u: f64) -> Option<command_gate::ArrivedCommand> {
        Some(command_gate::ArrivedCommand { tick, u_v: [u, -u] })
    }

    /// A gate that applied 1 V at tick 1 and holds it at tick 2 (the command is late).
    fn holding_gate() -> CommandGate {
        let mut g = gate();
        g.apply(0, None);
        g.apply(1, cmd(0, 1.0));
        assert_eq!(
            g.apply(2, None),
            (Vector2::new(1.0, -1.0), Applied::Holding)
        );
        g
    }

    fn sim() -> plant_sim::ScaraPlant {
        let cfg = system_config::load_or_default(None, &Default::default()).unwrap();
        let c = &cfg.config;
        plant_sim::ScaraPlant::new(
            c.plant.sim().unwrap(),
            [0.4, 0.3],
            Vector2::new(0.1, 0.5),
            c.system.tick_period_s,
        )
        .unwrap()
    }

    fn bridge() -> BridgeCore {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/bridge.toml");
        let cfg =
            system_config::load_or_default(Some(std::path::Path::new(path)), &Default::default())
                .unwrap();
        BridgeCore::new(cfg.config.plant.bridge().unwrap())
    }

    /// Without a latched fault a reset changes nothing: the gate still holds what it applied.
    fn assert_nothing_to_reset(side: &mut impl LatchedFault) {
        let (mut log, thread) = super::super::loop_log::start().unwrap();
        let mut g = holding_gate();
        assert_eq!(
            reset(side, &mut g, &mut log, 2),
            ResetOutcome::NothingLatched
        );
        assert_eq!(
            g.apply(3, None),
            (Vector2::new(1.0, -1.0), Applied::Holding),
            "the held voltage survives a reset with nothing latched"
        );
        assert!(!side.own_fault_latched());
        thread.finish(log, "test");
    }

    #[test]
    fn a_reset_without_a_fault_does_nothing_on_the_simulated_arm_and_on_the_bridge() {
        assert_nothing_to_reset(&mut sim());
        assert_nothing_to_reset(&mut bridge());
    }

    /// A latched gate fault: the reset clears it and the controller's commands apply again.
    fn assert_gate_fault_cleared(side: &mut impl LatchedFault) {
        let (mut log, thread) = super::super::loop_log::start().unwrap();
        let mut g = holding_gate();
        for k in 3..6 {
            g.apply(k, None);
        }
        assert!(g.fault().is_some(), "timed out: latched");
        assert_eq!(reset(side, &mut g, &mut log, 6), ResetOutcome::Cleared);
        assert_eq!(g.fault(), None);
        assert_eq!(
            g.apply(7, cmd(6, 2.0)),
            (Vector2::new(2.0, -2.0), Applied::OnTime)
        );
        thread.finish(log, "test");
    }

    #[test]
    fn a_reset_clears_a_latched_gate_fault_on_the_simulated_arm_and_on_the_bridge() {
        assert_gate_fault_cleared(&mut sim());
        assert_gate_fault_cleared(&mut bridge());
    }

    #[test]
    fn a_reset_clears_the_bridges_own_fault() {
        let (mut log, thread) = super::super::loop_log::start().unwrap();
        let mut core = bridge();
        core.latch(BridgeFault::CommandTimeout);
        let mut g = holding_gate();
        assert_eq!(reset(&mut core, &mut g, &mut log, 2), ResetOutcome::Cleared);
        // The drive's reset is under way; the gate restarts from zero volts.
        assert_eq!(g.apply(3, None).0, Vector2::zeros());
        thread.finish(log, "test");
    }
}
