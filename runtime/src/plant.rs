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
    Command, Control, FaultCauses, JointState, LAYOUT_VERSION, LifeState, PlantStatus, Role,
    plant_counters as pk,
};
use bus::ticker::DeadlineTicker;
use bus::{Mode, PortError, Publisher, StopFlag, Subscriber};
use command_gate::{Applied, ArrivedCommand, CommandGate};
use plant_sim::ScaraPlant;

use super::health::HealthReporter;
use super::loop_log::{LoopEvent, LoopLog};
use super::plant_side;
use super::run_plan::{self, RunLength};
use super::runner::{LoopBook, Runner, STEADY_AFTER};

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
    let commands = bus.subscriber::<Command>(super::due_command::COMMAND_BUFFER)?;
    let states = bus.publisher::<JointState>()?;
    let controls = bus.subscriber::<Control>(8)?;
    runner.ready(&cfg.runtime.plant)?;

    let Some(run_ticks) = runner.joined.wait_for_the_loop()? else {
        runner.finish()?;
        return Ok(());
    };
    runner.joined.health.set_run_ticks(run_ticks);
    runner.joined.health.set_state(LifeState::Running)?;

    let (health, stop, log) = runner.parts();
    let mut lp = PlantLoop {
        plant,
        gate: CommandGate::new(cfg.plant.command_gate()),
        commands,
        states,
        controls,
        health,
        stop: stop.clone(),
        run_ticks,
        overruns: 0,
        fault_reported: false,
        log,
        book: LoopBook::new(STEADY_AFTER),
    };
    let outcome = match cfg.runtime.mode {
        Mode::Realtime => lp.realtime(cfg.system.tick_period_s),
        Mode::Lockstep => lp.lockstep(Duration::from_secs_f64(cfg.runtime.lockstep_timeout_s)),
    };
    let ended = match outcome {
        Ok(o) => lp.finish(o),
        Err(e) => Err(e.into()),
    };
    match ended {
        Ok(()) => Ok(runner.finish()?),
        Err(e) => {
            runner.abort();
            Err(e)
        }
    }
}

/// How the loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    /// Every tick of the run was done; the last sample went out with `FINAL`.
    Completed { last_tick: u64 },
    /// A stop request, or (lockstep) a silent controller, ended it early.
    Stopped { next_tick: u64 },
}

struct PlantLoop<'r> {
    plant: ScaraPlant,
    gate: CommandGate,
    commands: Subscriber<Command>,
    states: Publisher<JointState>,
    controls: Subscriber<Control>,
    health: &'r mut HealthReporter,
    stop: StopFlag,
    run_ticks: u64,
    overruns: u64,
    fault_reported: bool,
    log: &'r mut LoopLog,
    book: LoopBook,
}

impl PlantLoop<'_> {
    fn realtime(&mut self, period_s: f64) -> Result<Outcome, PortError> {
        let period_ns = (period_s * 1e9).round() as u64;
        let mut ticker = DeadlineTicker::new(monotonic_ns() + 2 * period_ns, period_ns);
        let mut k = 0;
        while k < self.run_ticks {
            let Some(tick) = ticker.wait() else {
                if self.stop.is_raised() {
                    return Ok(Outcome::Stopped { next_tick: k });
                }
                continue;
            };
            if self.stop.is_raised() {
                return Ok(Outcome::Stopped { next_tick: k });
            }
            k = tick.index;
            let (u, applied) = plant_side::command_for(&self.commands, &mut self.gate, k)?;
            self.overruns = ticker.overruns();
            let m = self.plant.measurement();
            self.publish(k, tick.woke_ns, tick.deadline_ns, m, u, applied)?;
            self.plant.advance(u);
            self.after_tick(k)?;
            k += 1;
        }
        // The answer to the last sample is not applied, but wait for it so every tick of the run
        // has its command on the bus for whoever records it.
        let _ = ticker.wait();
        Ok(Outcome::Completed {
            last_tick: k.saturating_sub(1),
        })
    }

    fn lockstep(&mut self, timeout: Duration) -> Result<Outcome, PortError> {
        let mut previous: Option<ArrivedCommand> = None;
        for k in 0..self.run_ticks {
            if self.stop.is_raised() {
                return Ok(Outcome::Stopped { next_tick: k });
            }
            let (u, applied) = self.gate.apply(k, previous);
            let m = self.plant.measurement();
            let now = monotonic_ns();
            self.publish(k, now, now, m, u, applied)?;
            // Advance only once the command answering this sample is here.
            let deadline = Instant::now() + timeout;
            previous = loop {
                if let Some(c) = self.drain_commands(k)? {
                    break Some(c);
                }
                if Instant::now() >= deadline || self.stop.is_raised() {
                    tracing::error!(
                        "plant: no command for tick {k} in {timeout:?}: the controller is gone; going safe"
                    );
                    return Ok(Outcome::Stopped { next_tick: k + 1 });
                }
                self.commands.wait(Duration::from_millis(10))?;
            };
            self.plant.advance(u);
            self.after_tick(k)?;
        }
        Ok(Outcome::Completed {
            last_tick: self.run_ticks.saturating_sub(1),
        })
    }

    fn publish(
        &mut self,
        k: u64,
        t_sample_ns: u64,
        t_deadline_ns: u64,
        m: plant_sim::JointMeasurement,
        u: nalgebra::Vector2<f64>,
        applied: Applied,
    ) -> Result<(), PortError> {
        let mut status = match applied {
            Applied::Holding => PlantStatus::HOLDING,
            // The gate latches only one fault: commands that stopped coming.
            Applied::Faulted => PlantStatus::fault(FaultCauses::COMMAND_TIMEOUT),
            Applied::Idle | Applied::OnTime => PlantStatus::empty(),
        };
        if k + 1 == self.run_ticks {
            status |= PlantStatus::FINAL;
        }
        self.states.send(JointState {
            layout_version: LAYOUT_VERSION,
            status: status.bits(),
            tick: k,
            t_sample_ns,
            t_deadline_ns,
            q_rad: [m.q_rad.x, m.q_rad.y],
            qd_rad_s: [m.qd_rad_s.x, m.qd_rad_s.y],
            applied_u_v: [u.x, u.y],
        })
    }

    fn after_tick(&mut self, k: u64) -> Result<(), PortError> {
        // The plant is Running from before its first tick: only the steady state is the books'.
        if self.book.handled().steady {
            self.health.steady();
        }
        // An operator's explicit reset clears a latched fault (never cleared by itself).
        let cleared = plant_side::take_controls(
            &self.controls,
            &mut self.plant,
            &mut self.gate,
            self.log,
            k,
        )?;
        if cleared {
            self.fault_reported = false;
            self.health.set_state(LifeState::Running)?;
        }
        if self.gate.fault().is_some() && !self.fault_reported {
            self.fault_reported = true;
            self.health.tick(
                k,
                plant_side::counters(&self.gate.counters(), self.overruns),
            )?;
            self.health.set_state(LifeState::Faulted)?;
            self.log.push(LoopEvent::PlantFault { tick: k });
        }
        self.health.tick(
            k,
            plant_side::counters(&self.gate.counters(), self.overruns),
        )
    }

    /// Lockstep: the command answering sample `k` (due at tick `k + 1`), if it has arrived;
    /// every other command is judged and counted by the gate as in realtime.
    fn drain_commands(&mut self, k: u64) -> Result<Option<ArrivedCommand>, PortError> {
        super::due_command::due_command(&self.commands, &mut self.gate, k + 1)
    }

    /// Goes safe: zero volts, a last sample marked `FINAL` if the run did not end with one, and a
    /// last heartbeat (the runner then says `Finished`).
    fn finish(self, outcome: Outcome) -> anyhow::Result<()> {
        self.health.loop_ended();
        let counters = plant_side::counters(&self.gate.counters(), self.overruns);
        if let Outcome::Stopped { next_tick } = outcome {
            let m = self.plant.measurement();
            let now = monotonic_ns();
            // A stop is not a fault: `STOPPED` at zero volts, and `FAULT` only if one is latched.
            let fault = match self.gate.fault() {
                Some(_) => PlantStatus::fault(FaultCauses::COMMAND_TIMEOUT),
                None => PlantStatus::empty(),
            };
            self.states.send(JointState {
                layout_version: LAYOUT_VERSION,
                status: (PlantStatus::FINAL | PlantStatus::STOPPED | fault).bits(),
                tick: next_tick,
                t_sample_ns: now,
                t_deadline_ns: now,
                q_rad: [m.q_rad.x, m.q_rad.y],
                qd_rad_s: [m.qd_rad_s.x, m.qd_rad_s.y],
                applied_u_v: [0.0; 2],
            })?;
        }
        let last_tick = match outcome {
            Outcome::Completed { last_tick } => last_tick,
            Outcome::Stopped { next_tick } => next_tick,
        };
        self.health.tick(last_tick, counters)?;
        tracing::info!(
            "plant: {outcome:?}; {} on time, {} deadline misses, {} held, {} rejected, fault {:?}",
            counters[pk::ON_TIME],
            counters[pk::DEADLINE_MISSES],
            counters[pk::HELD],
            counters[pk::REJECTED_NOT_FINITE]
                + counters[pk::REJECTED_OUT_OF_RANGE]
                + counters[pk::REJECTED_BAD_TICK]
                + counters[pk::REJECTED_LATE],
            self.gate.fault()
        );
        Ok(())
    }
}
