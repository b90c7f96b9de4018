//! What every process of the set does before its loop: read the configuration, install the stop
//! handler, join the bus, and go real-time as its placement says. Nothing here runs in a loop.

use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;
use bus::messages::{Health, LifeState, Role};
use bus::realtime::{self, Policy, RealtimeReport};
use bus::{Bus, Mode, Placement, StopFlag};

use super::health::{HealthReporter, Peers};
use system_config::{self as config, LoadedConfig, Overrides};

/// A process joined to its set, not yet real-time.
pub struct Joined {
    /// The validated configuration.
    pub loaded: LoadedConfig,
    /// Its node on the bus.
    pub bus: Bus,
    /// Raised by SIGINT/SIGTERM.
    pub stop: StopFlag,
    /// Its heartbeat.
    pub health: HealthReporter,
    /// Everyone else's heartbeats.
    pub peers: Peers,
}

/// Set by the launcher in each child's environment: `1` when the child's log lines, relayed by
/// the launcher, end on a terminal (and may carry colour), `0` when they end in a pipe or a file.
/// A child's own standard error is always a pipe to the launcher, so it cannot tell by itself.
pub const LOG_COLOUR_ENV: &str = "SCARA_LOG_COLOUR";

/// Whether this process's log lines carry colour codes; set once by [`init_logging`].
static LOG_COLOUR: AtomicBool = AtomicBool::new(false);

/// Whether log lines to standard error may carry ANSI colour: never with `NO_COLOR` set
/// (<https://no-color.org>), as the launcher says in [`LOG_COLOUR_ENV`] for its children, and
/// otherwise only when standard error is a terminal.
fn log_colour() -> bool {
    if std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty()) {
        return false;
    }
    match std::env::var(LOG_COLOUR_ENV).as_deref() {
        Ok("1") => true,
        Ok("0") => false,
        _ => std::io::stderr().is_terminal(),
    }
}

/// The value of [`LOG_COLOUR_ENV`] for a child whose standard error this process relays to its
/// own log: colour only if this process's own lines carry it (a launcher whose log goes to a
/// file, under the terminal UI, never called [`init_logging`], and says `0`).
pub fn child_log_colour() -> &'static str {
    if LOG_COLOUR.load(Ordering::Relaxed) {
        "1"
    } else {
        "0"
    }
}

/// Logs to standard error (the launcher prefixes each child's lines with its name), in colour
/// only on a terminal ([`log_colour`]).
pub fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_env("SCARA_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let colour = log_colour();
    LOG_COLOUR.store(colour, Ordering::Relaxed);
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(colour)
        .with_target(false)
        .try_init();
}

/// Reads the configuration (the embedded default without a path), installs the stop handler and
/// joins the bus as `role`.
pub fn join(role: Role, config: Option<&Path>) -> anyhow::Result<Joined> {
    init_logging();
    let loaded = config::load_or_default(config, &Overrides::default())?;
    if role == Role::Controller {
        for w in &loaded.warnings {
            tracing::warn!("controller: {w}");
        }
    }
    let stop = StopFlag::install().context("installing the SIGINT/SIGTERM handler")?;
    let bus = Bus::join(&loaded.config.system.name, role.name())?;
    let health = HealthReporter::new(bus.publisher::<Health>()?, role, &realtime::current());
    let peers = Peers::new(bus.subscriber::<Health>(64)?);
    Ok(Joined {
        loaded,
        bus,
        stop,
        health,
        peers,
    })
}

impl Joined {
    /// The plant side's start barrier: the loop starts when it is complete — a controller ready
    /// and the planner's first references out. Returns the run's length in ticks (`u64::MAX`:
    /// endless), or `None` if a stop request came first.
    pub fn wait_for_the_loop(&mut self) -> anyhow::Result<Option<u64>> {
        while !self.stop.is_raised() {
            if let Some(ticks) = self.set_ready()? {
                return Ok(Some(ticks));
            }
            self.health.send()?;
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        Ok(None)
    }

    /// Whether the set is ready for the plant side's loop — a controller ready and the
    /// planner's first references out — and if so the run's length in ticks (`u64::MAX`:
    /// endless). Reads the newest heartbeats first.
    pub fn set_ready(&mut self) -> Result<Option<u64>, bus::PortError> {
        self.peers.update()?;
        if !(self.peers.reached(Role::Controller, LifeState::Ready)
            && self.peers.reached(Role::Planner, LifeState::Primed))
        {
            return Ok(None);
        }
        let ticks = self.peers.get(Role::Planner).map_or(0, |h| h.run_ticks);
        Ok(Some(if ticks == 0 { u64::MAX } else { ticks }))
    }

    /// Pins, schedules and locks the calling thread as `placement` says (SCHED_OTHER in lockstep,
    /// where priority buys nothing and a spinning set must not starve the machine). Each refusal
    /// is said once, as a warning; the process runs on.
    pub fn go_realtime(&mut self, role: Role, placement: &Placement) -> RealtimeReport {
        let runtime = &self.loaded.config.runtime;
        let mut request = runtime.request(placement);
        if runtime.mode == Mode::Lockstep {
            request.policy = Policy::Other;
        }
        if !bus::alloc_counter::enable_pool() {
            tracing::warn!(
                "{}: no allocation pool for the loop thread: its sends will reach the heap",
                role.name()
            );
        }
        let (report, warnings) = realtime::apply(&request);
        for w in &warnings {
            tracing::warn!("{}: {w}", role.name());
        }
        tracing::info!(
            "{}: core {}, {}, memory {}",
            role.name(),
            report.core,
            report.policy_name(),
            if report.memory_locked {
                "locked"
            } else {
                "not locked"
            }
        );
        self.health.set_realtime(&report);
        report
    }
}
