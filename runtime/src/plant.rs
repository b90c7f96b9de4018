//! The plant process: the simulated arm as the clock master. Every tick it samples the joints and
//! publishes them, applies the command that answered the previous sample (the loop's one-tick
//! transport delay) — or, when that command is late or bad, what the command gate decides: hold,
//! then zero volts and a latched fault — and integrates over the tick.
//!
//! `realtime`: ticks on absolute deadlines of the wall clock. `lockstep`: advances a tick only when
//! the command for the current one has arrived, as fast as the machine allows; the run then equals
//! the offline one bit for bit.

use std::path::Path;
use std::time::{Duration, Instant};

use bus::clock::monotonic_ns;
use bus::messages::{
    Command, Control, FaultCauses, HEALTH_COUNTERS, JointState, LifeState, PlantStatus, Role,
    plant_counters as pk,
};
use bus::ticker::DeadlineTicker;
use bus::{Mode, PortError};
use command_gate::{Applied, ArrivedCommand, CommandGate};
use nalgebra::Vector2;
use plant_sim::{JointMeasurement, ScaraPlant};

use super::loop_log::LoopEvent;
use super::plant_loop::{Next, Outcome, PlantIo, PlantSide, Sample, Written};
use super::run_plan::{self, RunLength};
use super::runner::{PlantPorts, Runner};

/// Runs the plant process: waits until the controller is ready and the planner primed, runs the
/// planner's number of ticks (or until a stop request), then goes safe.
pub fn run(config: Option<&Path>) -> anyhow::Result<()> {
    let mut runner = Runner::join(Role::Plant, config)?;
    let cfg = runner.joined.loaded.config.clone();
    let sim = cfg.plant.sim().map_err(|e| e.within("plant"))?;
    let start_q = run_plan::schedule(&cfg, RunLength::default())?.initial_q_rad();
    let arm = trajectory_planner::ScaraKinematics::new(&cfg.arm).map_err(|e| e.within("arm"))?;
    let plant = ScaraPlant::new(sim, arm.link_lengths_m(), start_q, cfg.system.tick_period_s)
        .map_err(|e| e.within("plant.sim"))?;
    let bus = &runner.joined.bus;
    let ports = PlantPorts {
        commands: bus.subscriber::<Command>(super::due_command::COMMAND_BUFFER)?,
        states: bus.publisher::<JointState>()?,
        controls: bus.subscriber::<Control>(8)?,
        operator: bus::operator::OperatorServer::for_plant_side(bus)?,
        gate: CommandGate::new(cfg.plant.command_gate()),
    };
    runner.ready(&cfg.runtime.plant)?;

    let Some(run_ticks) = runner.joined.wait_for_the_loop()? else {
        runner.finish()?;
        return Ok(());
    };
    runner.joined.health.set_run_ticks(run_ticks);
    runner.joined.health.set_state(LifeState::Running)?;
    let clock = match cfg.runtime.mode {
        Mode::Realtime => {
            let period_ns = (cfg.system.tick_period_s * 1e9).round() as u64;
            SimClock::Realtime(DeadlineTicker::new(
                monotonic_ns() + 2 * period_ns,
                period_ns,
            ))
        }
        Mode::Lockstep => SimClock::Lockstep {
            timeout: Duration::from_secs_f64(cfg.runtime.lockstep_timeout_s),
            due: None,
        },
    };
    let mut arm = SimArm {
        plant,
        clock,
        sample: None,
        u: Vector2::zeros(),
    };
    match runner.run_plant(&mut arm, ports, run_ticks) {
        Ok(_) => Ok(runner.finish()?),
        Err(e) => {
            runner.abort();
            Err(e.into())
        }
    }
}

/// The simulated arm's clock.
enum SimClock {
    /// Absolute deadlines of the wall clock.
    Realtime(DeadlineTicker),
    /// The command answering the previous sample: a tick when it has come.
    Lockstep {
        /// A controller silent this long is gone.
        timeout: Duration,
        /// The command due at the tick being done.
        due: Option<ArrivedCommand>,
    },
}

/// The simulated arm as a plant side.
struct SimArm {
    plant: ScaraPlant,
    clock: SimClock,
    /// The sample of the tick being done.
    sample: Option<JointMeasurement>,
    /// The voltage written for the tick being done (integrated once its state is out).
    u: Vector2<f64>,
}

impl SimArm {
    /// Lockstep: waits until the command due at tick `k` (the answer to sample `k − 1`) has come;
    /// every other command is judged and counted by the gate as in realtime.
    fn wait_for_due(
        &mut self,
        k: u64,
        io: &mut PlantIo,
        timeout: Duration,
    ) -> Result<Option<ArrivedCommand>, PortError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(c) = super::due_command::due_command(&io.commands, &mut io.gate, k)? {
                return Ok(Some(c));
            }
            if io.stop.is_raised() {
                return Ok(None);
            }
            if Instant::now() >= deadline {
                tracing::error!(
                    "plant: no command for tick {} in {timeout:?}: the controller is gone; going safe",
                    k - 1
                );
                return Ok(None);
            }
            io.commands.wait(Duration::from_millis(10))?;
        }
    }
}

impl PlantSide for SimArm {
    type Latch = ScaraPlant;

    fn next(&mut self, k: u64, io: &mut PlantIo) -> Result<Next, PortError> {
        let sample = match &mut self.clock {
            SimClock::Realtime(ticker) => match ticker.wait() {
                Some(t) => Sample {
                    k: t.index,
                    t_sample_ns: t.woke_ns,
                    t_deadline_ns: t.deadline_ns,
                },
                None => return Ok(Next::Idle),
            },
            SimClock::Lockstep { timeout, .. } => {
                let timeout = *timeout;
                let due = match k {
                    0 => None,
                    _ => match self.wait_for_due(k, io, timeout)? {
                        Some(c) => Some(c),
                        None if io.stop.is_raised() => return Ok(Next::Idle),
                        None => return Ok(Next::Stop),
                    },
                };
                if let SimClock::Lockstep { due: d, .. } = &mut self.clock {
                    *d = due;
                }
                let now = monotonic_ns();
                Sample {
                    k,
                    t_sample_ns: now,
                    t_deadline_ns: now,
                }
            }
        };
        self.sample = Some(self.plant.measurement());
        Ok(Next::Tick(sample))
    }

    fn pick(&mut self, k: u64, io: &mut PlantIo) -> Result<(Vector2<f64>, Applied), PortError> {
        match &mut self.clock {
            SimClock::Realtime(_) => super::plant_side::command_for(&io.commands, &mut io.gate, k),
            SimClock::Lockstep { due, .. } => Ok(io.gate.apply(k, due.take())),
        }
    }

    fn write(&mut self, _k: u64, u: Vector2<f64>, applied: Applied) -> Written {
        let m = self
            .sample
            .take()
            .unwrap_or_else(|| self.plant.measurement());
        self.u = u;
        Written {
            q_rad: [m.q_rad.x, m.q_rad.y],
            qd_rad_s: [m.qd_rad_s.x, m.qd_rad_s.y],
            applied_u_v: [u.x, u.y],
            status: match applied {
                Applied::Holding => PlantStatus::HOLDING,
                // The gate latches only one fault: commands that stopped coming.
                Applied::Faulted => PlantStatus::fault(FaultCauses::COMMAND_TIMEOUT),
                Applied::Idle | Applied::OnTime => PlantStatus::empty(),
            },
        }
    }

    /// The arm integrates the tick once its sample is out (the readers are not kept waiting).
    fn after_publish(&mut self, _k: u64, _io: &mut PlantIo) -> Result<(), PortError> {
        self.plant.advance(self.u);
        Ok(())
    }

    fn fault(&self, gate: &CommandGate) -> Option<FaultCauses> {
        gate.fault().map(|_| FaultCauses::COMMAND_TIMEOUT)
    }

    fn fault_event(&self, k: u64) -> LoopEvent {
        LoopEvent::PlantFault { tick: k }
    }

    fn latch(&mut self) -> &mut ScaraPlant {
        &mut self.plant
    }

    fn tick_overruns(&self) -> u64 {
        match &self.clock {
            SimClock::Realtime(ticker) => ticker.overruns(),
            SimClock::Lockstep { .. } => 0,
        }
    }

    /// The answer to the last sample is not applied, but wait for it so every tick of the run
    /// has its command on the bus for whoever records it (lockstep: the run stops without it).
    fn settle(&mut self, k: u64, io: &mut PlantIo) -> Result<bool, PortError> {
        match &mut self.clock {
            SimClock::Realtime(ticker) => {
                let _ = ticker.wait();
                Ok(true)
            }
            SimClock::Lockstep { timeout, .. } => {
                let timeout = *timeout;
                Ok(self.wait_for_due(k + 1, io, timeout)?.is_some())
            }
        }
    }

    fn now_seen(&self) -> Option<([f64; 2], [f64; 2])> {
        let m = self.plant.measurement();
        Some(([m.q_rad.x, m.q_rad.y], [m.qd_rad_s.x, m.qd_rad_s.y]))
    }

    fn say_the_end(&self, outcome: Outcome, c: &[u64; HEALTH_COUNTERS], gate: &CommandGate) {
        tracing::info!(
            "plant: {outcome:?}; {} on time, {} deadline misses, {} held, {} rejected, fault {:?}",
            c[pk::ON_TIME],
            c[pk::DEADLINE_MISSES],
            c[pk::HELD],
            c[pk::REJECTED_NOT_FINITE]
                + c[pk::REJECTED_OUT_OF_RANGE]
                + c[pk::REJECTED_BAD_TICK]
                + c[pk::REJECTED_LATE],
            gate.fault()
        );
    }
}
