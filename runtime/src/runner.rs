//! The one loop runner of the process set. A process is a struct with one step
//! ([`Process::process`]: what arrived in, what it sent out, in plain data); the runner owns
//! everything around the step that every process used to write by hand:
//!
//! - the start-up protocol: join the bus ([`startup::join`]), start the loop's logging thread
//!   (before going real-time, so it stays SCHED_OTHER), go real-time as the placement says, say
//!   `Ready`;
//! - the wait: one iceoryx2 `WaitSet` on the event of the stream that clocks the process and a
//!   heartbeat interval ([`bus::wait::wait_loop`]); a stop signal interrupts the wait at once;
//! - the books ([`LoopBook`], plain data): `Running` at the first handled tick, allocation
//!   accounting from the [`STEADY_AFTER`]-th handled tick on, a heartbeat with the counters every
//!   [`super::health::HEARTBEAT_TICKS`] ticks, and one per interval while nothing comes (alive while idle);
//! - the end: the allocation count stops ([`HealthReporter::loop_ended`]), `Finished` is said,
//!   the logging thread writes what is left.
//!
//! The plant side is clocked differently (the deadline ticker, lockstep, or the device's
//! datagrams): its one loop ([`Runner::run_plant`], `plant_loop.rs`) lets the side wait on its
//! own clock, with the same books and the same start and end from here.

use std::ops::ControlFlow;
use std::path::Path;
use std::time::Duration;

use anyhow::Context;
use bus::messages::{Command, Control, HEALTH_COUNTERS, JointState, LifeState, Role};
use bus::services::OnStream;
use bus::{Placement, PortError, Publisher, StopFlag, Subscriber};
use command_gate::CommandGate;

use super::health::HealthReporter;
use super::loop_log::{self, LogThread, LoopLog};
use super::plant_loop::{self, FaultBook, Outcome, PlantIo, PlantSide};
use super::startup::{self, Joined};

/// Handled ticks after which a loop counts as steady: its allocations are counted from there.
pub const STEADY_AFTER: u64 = 100;

/// The longest an idle loop goes without a heartbeat (and the longest a stop request that came
/// between two waits waits to be seen).
pub const HEARTBEAT_INTERVAL: Duration = Duration::from_millis(100);

/// What one step of a process did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Nothing to handle (a wake-up with nothing usable).
    Idle,
    /// Tick `tick` was handled.
    Handled {
        /// The tick.
        tick: u64,
    },
    /// Tick `tick` was the run's last: the loop ends after it.
    Last {
        /// The tick.
        tick: u64,
    },
}

/// What the runner tells the health reporter after a step or an interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Due {
    /// Say `Running` (the first handled tick).
    pub running: bool,
    /// Start counting allocations (the [`STEADY_AFTER`]-th handled tick).
    pub steady: bool,
    /// Publish a heartbeat now (an interval with nothing handled in it).
    pub idle_heartbeat: bool,
}

/// The loop's books, on plain data: handled ticks, steady state, idleness.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LoopBook {
    steady_after: u64,
    handled: u64,
    handled_since_interval: bool,
}

impl LoopBook {
    /// Books for a loop that is steady after `steady_after` handled ticks.
    pub fn new(steady_after: u64) -> Self {
        Self {
            steady_after,
            handled: 0,
            handled_since_interval: false,
        }
    }

    /// A tick was handled.
    pub fn handled(&mut self) -> Due {
        self.handled += 1;
        self.handled_since_interval = true;
        Due {
            running: self.handled == 1,
            steady: self.handled == self.steady_after,
            idle_heartbeat: false,
        }
    }

    /// The heartbeat interval elapsed: a heartbeat is due if no tick was handled in it (a
    /// handled tick publishes its own every [`super::health::HEARTBEAT_TICKS`]).
    pub fn interval(&mut self) -> Due {
        let idle = !self.handled_since_interval;
        self.handled_since_interval = false;
        Due {
            idle_heartbeat: idle,
            ..Due::default()
        }
    }

    /// Ticks handled so far.
    pub fn handled_ticks(&self) -> u64 {
        self.handled
    }
}

/// What a process's step sees of the loop besides its own ports.
pub struct Ctx<'a> {
    health: &'a mut HealthReporter,
    stop: &'a StopFlag,
    log: &'a mut LoopLog,
}

impl Ctx<'_> {
    /// Whether a stop was requested (for a step that waits inside itself).
    pub fn stop_requested(&self) -> bool {
        self.stop.is_raised()
    }

    /// A heartbeat now: alive while the step waits for something.
    pub fn keep_alive(&mut self) -> Result<(), PortError> {
        self.health.send()
    }

    /// The loop's log (wait-free).
    pub fn log(&mut self) -> &mut LoopLog {
        self.log
    }
}

/// A process of the set: one step per wake-up of its clocking stream.
pub trait Process {
    /// The stream whose messages clock the process.
    type Clock: OnStream;

    /// One step: take what arrived on `clock` (and its other inputs), send what answers it.
    fn process(
        &mut self,
        clock: &Subscriber<Self::Clock>,
        ctx: &mut Ctx<'_>,
    ) -> Result<Step, PortError>;

    /// The counters its heartbeat carries.
    fn counters(&self) -> [u64; HEALTH_COUNTERS];
}

/// A process joined, with its loop log: what the runner holds from start-up to the end.
pub struct Runner {
    /// The role it joined as.
    pub role: Role,
    /// The joined process: configuration, bus, stop flag, heartbeat, peers.
    pub joined: Joined,
    log: LoopLog,
    log_thread: LogThread,
}

impl Runner {
    /// Joins the bus as `role` (as [`startup::join`]) and starts the loop's logging thread.
    pub fn join(role: Role, config: Option<&Path>) -> anyhow::Result<Self> {
        let joined = startup::join(role, config)?;
        // Before going real-time: the logging thread stays SCHED_OTHER.
        let (log, log_thread) = loop_log::start().context("starting the loop's logging thread")?;
        Ok(Self {
            role,
            joined,
            log,
            log_thread,
        })
    }

    /// Goes real-time as `placement` says and says `Ready`.
    pub fn ready(&mut self, placement: &Placement) -> Result<(), PortError> {
        self.joined.go_realtime(self.role, placement);
        self.joined.health.set_state(LifeState::Ready)
    }

    /// Waits, with heartbeats, until `role` has said `state`; `false` if a stop came first.
    pub fn wait_for_peer(&mut self, role: Role, state: LifeState) -> Result<bool, PortError> {
        while !self.joined.stop.is_raised() {
            self.joined.peers.update()?;
            if self.joined.peers.reached(role, state) {
                return Ok(true);
            }
            self.joined.health.send()?;
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(false)
    }

    /// The loop: `process` steps at each event of `clock` until its last tick or a stop request;
    /// heartbeats, health states and allocation accounting as the module doc says. Returns the
    /// handled ticks.
    pub fn run<P: Process>(
        &mut self,
        clock: &Subscriber<P::Clock>,
        process: &mut P,
    ) -> Result<u64, PortError> {
        let Self { joined, log, .. } = self;
        drive(clock, process, &mut joined.health, &joined.stop, log)
    }

    /// The end: allocation counting stops, `Finished` is said, the logging thread writes what
    /// is left.
    pub fn finish(mut self) -> Result<(), PortError> {
        self.joined.health.loop_ended();
        let said = self.joined.health.set_state(LifeState::Finished);
        self.log_thread.finish(self.log, self.role.name());
        said
    }

    /// The end of a loop that failed: allocation counting stops and the logging thread writes
    /// what is left; no `Finished` (the process exits with the error).
    pub fn abort(mut self) {
        self.joined.health.loop_ended();
        self.log_thread.finish(self.log, self.role.name());
    }

    /// The plant side's loop (`plant_loop.rs`): `side` ticks on its own clock for `run_ticks`
    /// ticks (or until a stop request) over `ports`, then goes safe. A loop that failed still
    /// goes safe ([`PlantSide::safe_stop`]) before its error is returned.
    pub fn run_plant<S: PlantSide>(
        &mut self,
        side: &mut S,
        ports: PlantPorts,
        run_ticks: u64,
    ) -> Result<Outcome, PortError> {
        let Self { joined, log, .. } = self;
        let mut io = PlantIo {
            commands: ports.commands,
            states: ports.states,
            controls: ports.controls,
            operator: Some(ports.operator),
            estop: super::operator_desk::EStopLatch::default(),
            gate: ports.gate,
            health: &mut joined.health,
            log,
            stop: joined.stop.clone(),
            faults: FaultBook::default(),
            last: None,
        };
        let outcome = match plant_loop::run(side, &mut io, run_ticks) {
            Ok(o) => o,
            Err(e) => {
                side.safe_stop();
                return Err(e);
            }
        };
        plant_loop::finish(side, &mut io, outcome)?;
        Ok(outcome)
    }
}

/// What a plant side's loop reads and writes on the bus, and its command gate.
pub struct PlantPorts {
    /// The controller's commands.
    pub commands: Subscriber<Command>,
    /// The joint states.
    pub states: Publisher<JointState>,
    /// The operator's control requests.
    pub controls: Subscriber<Control>,
    /// The operator service's server (`scara ctl estop`, `reset`).
    pub operator: bus::operator::OperatorServer,
    /// The late-command gate.
    pub gate: CommandGate,
}

/// The loop of [`Runner::run`], on its parts.
fn drive<P: Process>(
    clock: &Subscriber<P::Clock>,
    process: &mut P,
    health: &mut HealthReporter,
    stop: &StopFlag,
    log: &mut LoopLog,
) -> Result<u64, PortError> {
    let mut book = LoopBook::new(STEADY_AFTER);
    let ended = bus::wait::wait_loop(clock, HEARTBEAT_INTERVAL, |wake| {
        match on_wake(wake, &mut book, (clock, &mut *process), health, stop, log) {
            Ok(true) => ControlFlow::Continue(()),
            Ok(false) => ControlFlow::Break(Ok(())),
            Err(e) => ControlFlow::Break(Err(e)),
        }
    });
    ended??;
    Ok(book.handled_ticks())
}

/// One wake-up of the loop; `false` ends it.
fn on_wake<P: Process>(
    wake: bus::wait::Wake,
    book: &mut LoopBook,
    (clock, process): (&Subscriber<P::Clock>, &mut P),
    health: &mut HealthReporter,
    stop: &StopFlag,
    log: &mut LoopLog,
) -> Result<bool, PortError> {
    use bus::wait::Wake;
    if stop.is_raised() {
        return Ok(false);
    }
    match wake {
        Wake::Signal => Ok(true),
        Wake::Interval => {
            apply(book.interval(), health)?;
            Ok(true)
        }
        Wake::Event => {
            let mut ctx = Ctx { health, stop, log };
            let step = process.process(clock, &mut ctx)?;
            let (Step::Handled { tick } | Step::Last { tick }) = step else {
                return Ok(true);
            };
            apply(book.handled(), health)?;
            health.tick(tick, process.counters())?;
            Ok(!matches!(step, Step::Last { .. }))
        }
    }
}

/// Does what the books say is due.
pub fn apply(due: Due, health: &mut HealthReporter) -> Result<(), PortError> {
    if due.running {
        health.set_state(LifeState::Running)?;
    }
    if due.steady {
        health.steady();
    }
    if due.idle_heartbeat {
        health.send()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use bus::messages::{Health, JointState};

    #[test]
    fn running_at_the_first_handled_tick_and_steady_at_the_nth() {
        let mut b = LoopBook::new(3);
        let dues: Vec<Due> = (0..5).map(|_| b.handled()).collect();
        assert!(dues[0].running);
        assert!(dues[1..].iter().all(|d| !d.running));
        let steady: Vec<bool> = dues.iter().map(|d| d.steady).collect();
        assert_eq!(steady, [false, false, true, false, false]);
        assert_eq!(b.handled_ticks(), 5);
    }

    #[test]
    fn an_idle_interval_sends_a_heartbeat_a_busy_one_does_not() {
        let mut b = LoopBook::new(STEADY_AFTER);
        assert!(b.interval().idle_heartbeat, "nothing handled yet: idle");
        assert!(b.interval().idle_heartbeat, "still idle");
        b.handled();
        assert!(!b.interval().idle_heartbeat, "a tick was handled in it");
        assert!(b.interval().idle_heartbeat, "idle again");
        assert!(!b.interval().running && !b.interval().steady);
    }

    #[test]
    fn steady_is_said_once_even_for_a_long_run() {
        let mut b = LoopBook::new(STEADY_AFTER);
        let n = (0..10 * STEADY_AFTER)
            .filter(|_| b.handled().steady)
            .count();
        assert_eq!(n, 1);
    }

    /// A process that handles every state it gets, the one with `last` as its last.
    struct Echo {
        last: u64,
        seen: u64,
    }

    impl Process for Echo {
        type Clock = JointState;
        fn process(
            &mut self,
            states: &Subscriber<JointState>,
            _: &mut Ctx<'_>,
        ) -> Result<Step, PortError> {
            let mut step = Step::Idle;
            while let Some(s) = states.receive()? {
                self.seen += 1;
                step = if s.tick == self.last {
                    Step::Last { tick: s.tick }
                } else {
                    Step::Handled { tick: s.tick }
                };
            }
            Ok(step)
        }
        fn counters(&self) -> [u64; HEALTH_COUNTERS] {
            [self.seen; HEALTH_COUNTERS]
        }
    }

    fn system(tag: &str) -> String {
        format!("test-runner-{tag}-{}", std::process::id())
    }

    fn parts(tag: &str) -> (bus::Bus, HealthReporter, Subscriber<Health>, LoopLog) {
        let sys = system(tag);
        let bus = bus::Bus::join(&sys, "runner").unwrap();
        let health = HealthReporter::new(
            bus.publisher::<Health>().unwrap(),
            Role::Controller,
            &bus::realtime::current(),
        );
        let heartbeats = bus.subscriber::<Health>(64).unwrap();
        let (log, _thread) = loop_log::start().unwrap();
        (bus, health, heartbeats, log)
    }

    fn states_of(heartbeats: &Subscriber<Health>) -> Vec<u32> {
        std::iter::from_fn(|| heartbeats.receive().unwrap())
            .map(|h| h.state)
            .collect()
    }

    #[test]
    fn the_loop_ends_at_the_last_tick_running_from_the_first() {
        let (bus, mut health, heartbeats, mut log) = parts("last");
        let states = bus.subscriber::<JointState>(16).unwrap();
        let plant = bus.publisher::<JointState>().unwrap();
        for tick in 0..3 {
            plant
                .send(JointState {
                    tick,
                    ..JointState::default()
                })
                .unwrap();
        }
        let mut p = Echo { last: 2, seen: 0 };
        let handled = drive(&states, &mut p, &mut health, &StopFlag::new(), &mut log);
        assert_eq!(handled, Ok(1), "the three came in one wake-up");
        assert_eq!(p.seen, 3);
        let said = states_of(&heartbeats);
        assert_eq!(said.first(), Some(&(LifeState::Running as u32)), "{said:?}");
    }

    #[test]
    fn an_idle_loop_sends_heartbeats_and_ends_at_a_stop_request() {
        let (bus, mut health, _, mut log) = parts("stop");
        let states = bus.subscriber::<JointState>(16).unwrap();
        let stop = StopFlag::new();
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let raiser = {
            let stop = stop.clone();
            // The stop comes once the idle loop has said it is alive.
            std::thread::spawn(move || {
                let watcher = bus::Bus::join(&system("stop"), "watcher").unwrap();
                let heartbeats = watcher.subscriber::<Health>(64).unwrap();
                ready_tx.send(()).unwrap();
                while heartbeats.receive().unwrap().is_none() {
                    std::thread::sleep(Duration::from_millis(5));
                }
                stop.raise();
            })
        };
        ready_rx.recv().unwrap();
        let mut p = Echo { last: 0, seen: 0 };
        let handled = drive(&states, &mut p, &mut health, &stop, &mut log);
        raiser.join().unwrap();
        assert_eq!(handled, Ok(0));
        assert_eq!(p.seen, 0);
    }
}
