//! The plant side's one loop, for the simulated arm (`plant.rs`) and the hardware bridge
//! (`bridge.rs`) alike: ros2_control's split, the loop owning the tick's sequence and its books,
//! the side being hardware with a clock, a read and a write ([`PlantSide`]). The runner runs it
//! ([`super::runner::Runner::run_plant`]).
//!
//! Each tick, in this order:
//! 1. [`PlantSide::next`]: the side waits on its own clock (`plant_side`'s module doc says why
//!    not on a WaitSet) and samples the joints: tick `k`'s sample, or nothing to publish yet;
//! 2. the e-stops that arrived on their own service ([`super::operator_desk`]): an e-stop taken
//!    now puts this tick's voltage, and every later one until a reset, at zero (`ESTOPPED`);
//! 3. the command gate's pick for tick `k` ([`PlantSide::pick`]: the command answering sample
//!    `k − 1`, or the gate's hold, then zero volts and a latched fault);
//! 4. [`PlantSide::write`]: the voltage goes to the arm (the simulated arm integrates the tick;
//!    the bridge sends its command datagram), and the side says what the bus is told;
//! 5. the joint state is published (`FINAL` on the run's last tick) and its readers woken;
//! 6. the books: the steady state, the operator's reset (`plant_side::reset`, one semantics:
//!    from the control stream, and the operator service's requests, effective from the next tick),
//!    a fault reported once (the heartbeat, `Faulted`, the loop log) and the way back to
//!    `Running`, the heartbeat's counters.
//!
//! At the end ([`finish`]): [`PlantSide::safe_stop`], then, on a stop, a last joint state
//! `FINAL | STOPPED` at zero volts (with `FAULT` and its causes only if one is latched), where
//! the arm was last seen, and a last heartbeat.

use bus::clock::monotonic_ns;
use bus::messages::{
    Command, Control, FaultCauses, HEALTH_COUNTERS, JointState, LAYOUT_VERSION, LifeState,
    PlantStatus,
};
use bus::operator::OperatorServer;
use bus::{PortError, Publisher, StopFlag, Subscriber};
use command_gate::{Applied, CommandGate};
use nalgebra::Vector2;

use super::health::HealthReporter;
use super::loop_log::{LoopEvent, LoopLog};
use super::operator_desk::{self, Desk, EStopLatch};
use super::plant_side::{self, LatchedFault};
use super::runner::{LoopBook, STEADY_AFTER};

/// When tick `k` was sampled, for its joint state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sample {
    /// The bus tick.
    pub k: u64,
    /// When the sample was taken (ns, CLOCK_MONOTONIC).
    pub t_sample_ns: u64,
    /// When it was due (ns, CLOCK_MONOTONIC).
    pub t_deadline_ns: u64,
}

/// What the side's clock brought.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Next {
    /// The sample of a tick of the run.
    Tick(Sample),
    /// Nothing to publish (a wait that ended early, a datagram that is no new tick, a tick of
    /// silence): the loop looks at its stop flag and asks again.
    Idle,
    /// The clock will not tick again (lockstep: the controller is silent): the run stops.
    Stop,
}

/// What a tick wrote, as the bus is told.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Written {
    /// The joint angles of the sample (rad).
    pub q_rad: [f64; 2],
    /// The joint velocities of the sample (rad/s).
    pub qd_rad_s: [f64; 2],
    /// The voltage applied over the tick (V).
    pub applied_u_v: [f64; 2],
    /// The side's status bits of the tick (`FINAL` is the loop's).
    pub status: PlantStatus,
}

/// How the loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Every tick of the run was done; the last sample went out with `FINAL`.
    Completed {
        /// The run's last tick.
        last_tick: u64,
    },
    /// A stop request, or a clock that stopped, ended it early.
    Stopped {
        /// The tick the final stopped sample goes out as.
        next_tick: u64,
    },
}

/// A fault reported once, and the way back.
#[derive(Debug, Clone, Copy, Default)]
pub struct FaultBook {
    reported: Option<FaultCauses>,
    health_faulted: bool,
}

/// The loop's ports and books, lent to the side's hooks.
pub struct PlantIo<'r> {
    /// The controller's commands.
    pub commands: Subscriber<Command>,
    /// The joint states published.
    pub states: Publisher<JointState>,
    /// The operator's control requests (`scara reset`).
    pub controls: Subscriber<Control>,
    /// The operator service's server (`scara ctl`): the plant side owns `estop` and `reset`.
    pub operator: Option<OperatorServer>,
    /// The operator's e-stop.
    pub estop: EStopLatch,
    /// The late-command gate.
    pub gate: CommandGate,
    /// The heartbeat.
    pub health: &'r mut HealthReporter,
    /// The loop's log.
    pub log: &'r mut LoopLog,
    /// The stop request.
    pub stop: StopFlag,
    /// The fault reported, shared with the side (the bridge reports a link loss in a silence).
    pub faults: FaultBook,
    /// The newest joint state published.
    pub last: Option<JointState>,
}

impl PlantIo<'_> {
    /// The fault reported last, if it still stands.
    pub fn faults_reported(&self) -> Option<FaultCauses> {
        self.faults.reported
    }

    /// Reports `fault` if it is news: the heartbeat's counters, `Faulted`, `event` in the log.
    /// Returns whether it was news.
    pub fn report_fault(
        &mut self,
        k: u64,
        fault: FaultCauses,
        event: LoopEvent,
        counters: [u64; HEALTH_COUNTERS],
    ) -> Result<bool, PortError> {
        if self.faults.reported == Some(fault) {
            return Ok(false);
        }
        self.faults.reported = Some(fault);
        self.faults.health_faulted = true;
        self.health.tick(k, counters)?;
        self.health.set_state(LifeState::Faulted)?;
        self.log.push(event);
        Ok(true)
    }
}

/// A plant side: the simulated arm or the bridge to a real drive.
pub trait PlantSide {
    /// What a reset clears besides the gate's fault (`plant_side`'s reset semantics).
    type Latch: LatchedFault;

    /// Waits on the side's own clock for the next tick's sample (`k` or later: a clock that
    /// overran skips ticks).
    fn next(&mut self, k: u64, io: &mut PlantIo) -> Result<Next, PortError>;

    /// The voltage for tick `k` and how the gate chose it.
    fn pick(&mut self, k: u64, io: &mut PlantIo) -> Result<(Vector2<f64>, Applied), PortError> {
        plant_side::command_for(&io.commands, &mut io.gate, k)
    }

    /// Writes `u` to the arm for tick `k`; what the bus is told of the tick.
    fn write(&mut self, k: u64, u: Vector2<f64>, applied: Applied) -> Written;

    /// The side's own books once tick `k`'s joint state is out.
    fn after_publish(&mut self, _k: u64, _io: &mut PlantIo) -> Result<(), PortError> {
        Ok(())
    }

    /// Whether the device's own emergency stop is open now (the bridge: its board reports
    /// `EMERGENCY_STOP`): the loop latches the operator's e-stop from it.
    fn device_estop(&self) -> bool {
        false
    }

    /// The fault latched now, as the bus names its causes (the gate's, or the side's own).
    fn fault(&self, gate: &CommandGate) -> Option<FaultCauses>;

    /// What the loop log says when the fault is first seen at tick `k`.
    fn fault_event(&self, k: u64) -> LoopEvent;

    /// The side's own report of a fault that is news (the bridge: its link status).
    fn on_fault_reported(&mut self, _k: u64, _io: &mut PlantIo) -> Result<(), PortError> {
        Ok(())
    }

    /// Whether the output is back after a reset (the bridge: its drive enabled again), and
    /// what the log then says.
    fn back(&self, _k: u64) -> Option<Option<LoopEvent>> {
        Some(None)
    }

    /// What a reset clears besides the gate's fault.
    fn latch(&mut self) -> &mut Self::Latch;

    /// Tick overruns of the side's clock (the heartbeat's counter).
    fn tick_overruns(&self) -> u64 {
        0
    }

    /// After the run's last tick `k`: waits for what is still due (the answer to the last
    /// sample). `false`: it did not come (a stop, a silent controller), and the run stops.
    fn settle(&mut self, _k: u64, _io: &mut PlantIo) -> Result<bool, PortError> {
        Ok(true)
    }

    /// Zero volts for good, at the end of the run or on a stop.
    fn safe_stop(&mut self) {}

    /// The arm now, for a stopped run's final sample (`None`: as last published).
    fn now_seen(&self) -> Option<([f64; 2], [f64; 2])> {
        None
    }

    /// The side's last log line.
    fn say_the_end(&self, outcome: Outcome, counters: &[u64; HEALTH_COUNTERS], gate: &CommandGate);
}

/// The plant side's heartbeat counters.
fn counters(side: &impl PlantSide, gate: &CommandGate) -> [u64; HEALTH_COUNTERS] {
    plant_side::counters(&gate.counters(), side.tick_overruns())
}

/// The loop of the module doc, up to the run's last tick or a stop.
pub fn run(
    side: &mut impl PlantSide,
    io: &mut PlantIo,
    run_ticks: u64,
) -> Result<Outcome, PortError> {
    let mut book = LoopBook::new(STEADY_AFTER);
    let mut k = 0;
    loop {
        if io.stop.is_raised() {
            return Ok(Outcome::Stopped { next_tick: k });
        }
        let s = match side.next(k, io)? {
            Next::Tick(s) => s,
            Next::Idle => continue,
            Next::Stop => return Ok(Outcome::Stopped { next_tick: k }),
        };
        if io.stop.is_raised() {
            return Ok(Outcome::Stopped { next_tick: k });
        }
        k = s.k;
        serve_operator(side, io, k, operator_desk::Poll::EStops)?;
        let (u, applied) = side.pick(k, io)?;
        let estopped = io.estop.engaged();
        let mut w = side.write(k, if estopped { Vector2::zeros() } else { u }, applied);
        if io.estop.device_input(side.device_estop(), k) {
            // The board's e-stop input opened: its output is off already; ours from this tick on.
            io.log.push(LoopEvent::DeviceEStop { tick: k });
        }
        if io.estop.engaged() {
            w.status |= PlantStatus::ESTOPPED;
        }
        let is_last = k + 1 >= run_ticks;
        if is_last {
            w.status |= PlantStatus::FINAL;
        }
        io.last = Some(publish(io, &s, &w)?);
        side.after_publish(k, io)?;
        if book.handled().steady {
            io.health.steady();
        }
        books(side, io, k)?;
        if is_last {
            return Ok(if side.settle(k, io)? {
                Outcome::Completed { last_tick: k }
            } else {
                Outcome::Stopped { next_tick: k + 1 }
            });
        }
        k += 1;
    }
}

/// The operator's requests of `poll` at tick `k` (`operator_desk`).
fn serve_operator(
    side: &mut impl PlantSide,
    io: &mut PlantIo,
    k: u64,
    poll: operator_desk::Poll,
) -> Result<(), PortError> {
    let Some(server) = io.operator.as_ref() else {
        return Ok(());
    };
    let desk = Desk {
        estop: &mut io.estop,
        side: side.latch(),
        gate: &mut io.gate,
        log: io.log,
    };
    operator_desk::serve(server, desk, k, poll)
}

/// Publishes tick `s.k`'s joint state, then wakes its readers.
fn publish(io: &mut PlantIo, s: &Sample, w: &Written) -> Result<JointState, PortError> {
    let state = JointState {
        layout_version: LAYOUT_VERSION,
        status: w.status.bits(),
        tick: s.k,
        t_sample_ns: s.t_sample_ns,
        t_deadline_ns: s.t_deadline_ns,
        q_rad: w.q_rad,
        qd_rad_s: w.qd_rad_s,
        applied_u_v: w.applied_u_v,
    };
    io.states.send(state)?;
    Ok(state)
}

/// The books after tick `k` (the module doc's step 6).
fn books(side: &mut impl PlantSide, io: &mut PlantIo, k: u64) -> Result<(), PortError> {
    let desk = Desk {
        estop: &mut io.estop,
        side: side.latch(),
        gate: &mut io.gate,
        log: io.log,
    };
    operator_desk::take_controls(&io.controls, desk, k)?;
    serve_operator(side, io, k, operator_desk::Poll::Operator)?;
    let fault = side.fault(&io.gate);
    match fault {
        Some(f) => {
            let c = counters(side, &io.gate);
            if io.report_fault(k, f, side.fault_event(k), c)? {
                side.on_fault_reported(k, io)?;
            }
        }
        // The reset went through: the next fault is news again.
        None => io.faults.reported = None,
    }
    if fault.is_none()
        && io.faults.health_faulted
        && let Some(event) = side.back(k)
    {
        io.faults.health_faulted = false;
        if let Some(e) = event {
            io.log.push(e);
        }
        io.health.set_state(LifeState::Running)?;
    }
    io.health.tick(k, counters(side, &io.gate))
}

/// The end of the loop (the module doc's last paragraph).
pub fn finish(
    side: &mut impl PlantSide,
    io: &mut PlantIo,
    outcome: Outcome,
) -> Result<(), PortError> {
    io.health.loop_ended();
    side.safe_stop();
    let counters = counters(side, &io.gate);
    let last_tick = match outcome {
        Outcome::Completed { last_tick } => last_tick,
        Outcome::Stopped { next_tick } => next_tick,
    };
    if let Outcome::Stopped { next_tick } = outcome {
        let seen = side.now_seen().map(|(q, qd)| (q, qd, next_tick)).or(io
            .last
            .map(|l| (l.q_rad, l.qd_rad_s, next_tick.max(l.tick + 1))));
        if let Some((q_rad, qd_rad_s, tick)) = seen {
            let mut fault = side
                .fault(&io.gate)
                .map_or(PlantStatus::empty(), PlantStatus::fault);
            if io.estop.engaged() {
                fault |= PlantStatus::ESTOPPED;
            }
            let now = monotonic_ns();
            io.states.send(JointState {
                layout_version: LAYOUT_VERSION,
                // A stop is not a fault: `FAULT` only if one is latched.
                status: (PlantStatus::FINAL | PlantStatus::STOPPED | fault).bits(),
                tick,
                t_sample_ns: now,
                t_deadline_ns: now,
                q_rad,
                qd_rad_s,
                applied_u_v: [0.0; 2],
            })?;
        }
    }
    io.health.tick(last_tick, counters)?;
    side.say_the_end(outcome, &counters, &io.gate);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use bus::messages::{Health, plant_status};
    use command_gate::CommandGateConfig;

    /// A side with a scripted clock: `ticks` samples, then (if `stops`) a clock that stops.
    struct Scripted {
        next: u64,
        ticks: u64,
        stops: bool,
        written: Vec<[f64; 2]>,
        safe_stops: u32,
        reports: u32,
        latch: NoLatch,
    }

    impl Scripted {
        fn new(ticks: u64, stops: bool) -> Self {
            Self {
                next: 0,
                ticks,
                stops,
                written: Vec::new(),
                safe_stops: 0,
                reports: 0,
                latch: NoLatch,
            }
        }
    }

    /// Nothing of its own to latch.
    struct NoLatch;

    impl LatchedFault for NoLatch {
        fn own_fault_latched(&self) -> bool {
            false
        }
        fn clear_own_fault(&mut self) {}
        fn reset_event(&self, k: u64) -> LoopEvent {
            LoopEvent::PlantReset { tick: k }
        }
    }

    impl PlantSide for Scripted {
        type Latch = NoLatch;

        fn next(&mut self, _k: u64, _io: &mut PlantIo) -> Result<Next, PortError> {
            if self.next == self.ticks {
                return Ok(if self.stops { Next::Stop } else { Next::Idle });
            }
            self.next += 1;
            Ok(Next::Tick(Sample {
                k: self.next - 1,
                t_sample_ns: 1,
                t_deadline_ns: 1,
            }))
        }

        fn write(&mut self, _k: u64, u: Vector2<f64>, applied: Applied) -> Written {
            self.written.push([u.x, u.y]);
            Written {
                q_rad: [0.5, 1.0],
                qd_rad_s: [0.0; 2],
                applied_u_v: [u.x, u.y],
                status: match applied {
                    Applied::Faulted => PlantStatus::fault(FaultCauses::COMMAND_TIMEOUT),
                    _ => PlantStatus::empty(),
                },
            }
        }

        fn fault(&self, gate: &CommandGate) -> Option<FaultCauses> {
            gate.fault().map(|_| FaultCauses::COMMAND_TIMEOUT)
        }

        fn fault_event(&self, k: u64) -> LoopEvent {
            LoopEvent::PlantFault { tick: k }
        }

        fn on_fault_reported(&mut self, _k: u64, _io: &mut PlantIo) -> Result<(), PortError> {
            self.reports += 1;
            Ok(())
        }

        fn latch(&mut self) -> &mut NoLatch {
            &mut self.latch
        }

        fn safe_stop(&mut self) {
            self.safe_stops += 1;
        }

        fn say_the_end(&self, _: Outcome, _: &[u64; HEALTH_COUNTERS], _: &CommandGate) {}
    }

    /// Runs `side` for `run_ticks` on a bus of its own; the outcome, every joint state
    /// published and every health state said.
    fn run_on_a_bus(
        tag: &str,
        side: &mut Scripted,
        run_ticks: u64,
    ) -> (Outcome, Vec<JointState>, Vec<u32>) {
        let sys = format!("test-plant-loop-{tag}-{}", std::process::id());
        let bus = bus::Bus::join(&sys, "plant").unwrap();
        let watch = bus.subscriber::<JointState>(64).unwrap();
        let heartbeats = bus.subscriber::<Health>(256).unwrap();
        let mut health = super::HealthReporter::new(
            bus.publisher::<Health>().unwrap(),
            bus::messages::Role::Plant,
            &bus::realtime::current(),
        );
        let (mut log, _thread) = super::super::loop_log::start().unwrap();
        let mut io = PlantIo {
            commands: bus.subscriber::<Command>(16).unwrap(),
            states: bus.publisher::<JointState>().unwrap(),
            controls: bus.subscriber::<Control>(8).unwrap(),
            operator: None,
            estop: EStopLatch::default(),
            gate: CommandGate::new(CommandGateConfig {
                hold_ticks: 2,
                limit_v: 10.0,
            }),
            health: &mut health,
            log: &mut log,
            stop: StopFlag::new(),
            faults: FaultBook::default(),
            last: None,
        };
        let outcome = run(side, &mut io, run_ticks).unwrap();
        finish(side, &mut io, outcome).unwrap();
        let states = std::iter::from_fn(|| watch.receive().unwrap()).collect();
        let said = std::iter::from_fn(|| heartbeats.receive().unwrap())
            .map(|h| h.state)
            .collect();
        (outcome, states, said)
    }

    #[test]
    fn a_run_publishes_each_tick_final_on_the_last_and_goes_safe() {
        let mut side = Scripted::new(5, false);
        let (outcome, states, _) = run_on_a_bus("done", &mut side, 5);
        assert_eq!(outcome, Outcome::Completed { last_tick: 4 });
        let ticks: Vec<u64> = states.iter().map(|s| s.tick).collect();
        assert_eq!(ticks, [0, 1, 2, 3, 4]);
        let finals: Vec<bool> = states
            .iter()
            .map(|s| s.status & plant_status::FINAL != 0)
            .collect();
        assert_eq!(finals, [false, false, false, false, true]);
        assert_eq!(side.safe_stops, 1);
    }

    #[test]
    fn a_clock_that_stops_ends_in_a_stopped_state_at_zero_volts() {
        let mut side = Scripted::new(3, true);
        let (outcome, states, _) = run_on_a_bus("stop", &mut side, 10);
        assert_eq!(outcome, Outcome::Stopped { next_tick: 3 });
        let last = states.last().unwrap();
        assert_eq!(last.tick, 3);
        assert_eq!(last.applied_u_v, [0.0; 2]);
        assert_eq!(last.q_rad, [0.5, 1.0], "where the arm was last seen");
        let want = plant_status::FINAL | plant_status::STOPPED;
        assert_eq!(last.status & want, want);
        assert_eq!(side.safe_stops, 1);
    }

    #[test]
    fn a_gate_fault_is_reported_once_and_its_stop_carries_it() {
        // No command ever comes: the gate holds 2 ticks, then latches its timeout.
        let mut side = Scripted::new(8, true);
        let (_, states, said) = run_on_a_bus("fault", &mut side, 20);
        let faulted = said
            .windows(2)
            .filter(|w| w[1] == LifeState::Faulted as u32 && w[0] != w[1])
            .count();
        assert_eq!(faulted, 1, "Faulted said once: {said:?}");
        assert_eq!(side.reports, 1, "the fault is news once");
        assert!(side.written[4..].iter().all(|u| *u == [0.0; 2]));
        let last = states.last().unwrap();
        assert_ne!(last.status & plant_status::FAULT, 0, "{:#x}", last.status);
        assert_ne!(last.status & plant_status::STOPPED, 0);
    }
}
