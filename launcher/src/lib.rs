//! `scara launch`: brings the process set up on the configured cores, waits until every process
//! is up, runs the path, supervises, and stops the set in order — the plant first, so the arm is
//! safe before anything else goes — on the end of the run, Ctrl-C, SIGTERM, or the death or hang
//! of any process. Then it prints the summary and, with `--out`, writes the run like
//! `scara simulate --out`.
//!
//! Dependency rule (enforced by `scripts/check-deps.sh`): it starts the processes the `runtime`
//! crate runs and never depends on the `scara` command's package or its command-line parser
//! (`clap`): the binary parses, the launcher runs the set.

mod children;
mod floor;
mod link;
mod recorder;
mod summary;

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context;
use bus::clock::monotonic_ns;
use bus::messages::{
    HEALTH_COUNTERS, Health, LifeState, Role, controller_counters as cc, plant_counters as pk,
};
use bus::{Bus, Mode, StopFlag};
use trajectory_planner::ScaraKinematics;

pub use children::signal;
use children::{SetMember, describe};
pub use recorder::{LoopRow, Recorder, RecorderSetup};
pub use recording::record;
use runtime::health::{Peers, PerRole};
pub use runtime::memory::return_large_blocks_to_the_os;
use runtime::planner::{self, RunLength};
use summary::{CommandCounts, FloorSummary, LostCounts, ProcessSummary};
pub use summary::{EXIT_ERROR, EXIT_FAILED, EXIT_FAULTED, FaultSummary, LaunchSummary, Outcome};
use system_config::{LoadedConfig, PlantKind, SystemConfig};

/// Whether and how the launcher starts the monitor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MonitorMode {
    /// No monitor.
    #[default]
    Off,
    /// The monitor's terminal UI on the launcher's terminal.
    Terminal,
    /// A headless monitor, its lines relayed to the launcher's standard error.
    Headless,
}

/// What to run.
#[derive(Debug, Clone, Default)]
pub struct LaunchOptions {
    /// Back and forth this many times.
    pub cycles: Option<u32>,
    /// Run this long (s): the path, then held at its end.
    pub duration_s: Option<f64>,
    /// The monitor.
    pub monitor: MonitorMode,
    /// Have the monitor record every channel to this MCAP file.
    pub record: Option<std::path::PathBuf>,
    /// `--out DIR`: the run's `trace.csv` and `loop.csv` are written there as it goes; the rest
    /// by [`write_run`] at the end.
    pub out: Option<std::path::PathBuf>,
}

/// How a launch ended, with everything recorded.
pub struct LaunchOutcome {
    /// The summary.
    pub summary: LaunchSummary,
    /// What the recorder kept (bounded: metrics, histograms, counts).
    pub recorder: Recorder,
    /// With `--out`: the directory `trace.csv` and `loop.csv` were written to as the run went,
    /// or why they are incomplete.
    pub files: Option<Result<std::path::PathBuf, String>>,
    /// The configuration the set ran.
    pub loaded: LoadedConfig,
    /// The tick the first move ends at.
    pub move_end_tick: u64,
}

impl LaunchOutcome {
    /// Whether the run went as planned (completed, or stopped by the user, without a fault).
    pub fn ok(&self) -> bool {
        matches!(self.summary.outcome, Outcome::Completed | Outcome::Stopped)
    }
}

/// The order the set is stopped in: the plant goes safe first, the monitor (a reader) last.
const STOP_ORDER: [Role; 4] = [Role::Plant, Role::Controller, Role::Planner, Role::Monitor];

/// Runs the set described by `loaded` to its end.
pub fn launch(loaded: LoadedConfig, options: &LaunchOptions) -> anyhow::Result<LaunchOutcome> {
    if let Some(path) = &options.record {
        // Before anything starts: a recording that cannot be written refuses the launch.
        recording::check_target(path).map_err(|e| anyhow::anyhow!("--record {e}"))?;
    }
    return_large_blocks_to_the_os();
    let cfg = loaded.config.clone();
    // While a terminal UI owns the screen, every log line goes to a file instead.
    let (log, log_path) = if options.monitor == MonitorMode::Terminal {
        let path = std::env::temp_dir().join(format!(
            "scara-launch-{}-{}.log",
            cfg.system.name,
            std::process::id()
        ));
        let file =
            std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        let for_tracing = file.try_clone()?;
        let _ = tracing_subscriber::fmt()
            .with_writer(std::sync::Mutex::new(for_tracing))
            .with_ansi(false)
            .with_target(false)
            .try_init();
        let sink: children::LogSink = std::sync::Arc::new(std::sync::Mutex::new(Box::new(file)));
        (sink, Some(path))
    } else {
        runtime::startup::init_logging();
        (children::stderr_sink(), None)
    };
    let stop = StopFlag::install().context("installing the SIGINT/SIGTERM handler")?;
    let bus = Bus::join(&cfg.system.name, "launcher")?;
    refuse_if_running(&cfg.system.name)?;
    let (cleaned, failed) = bus.clean_dead_nodes();
    if cleaned + failed > 0 {
        tracing::info!(
            "launcher: removed what {cleaned} dead nodes of an earlier run left ({failed} could not be removed)"
        );
    }
    // Held to the end of the run: the set runs only on services it created itself.
    let _services = bus.claim_services()?;
    let (_, warnings) = bus::realtime::apply(&cfg.runtime.request(&cfg.runtime.launcher));
    for w in warnings {
        tracing::warn!("launcher: {w}");
    }
    let kin = ScaraKinematics::new(&cfg.arm).map_err(|e| e.within("arm"))?;
    let length = run_length(&cfg, options);
    let schedule = planner::schedule(&cfg, length)?;
    let mut recorder = Recorder::new(&bus, kin, &recorder_setup(&cfg, options))?;
    let mut peers = Peers::new(bus.subscriber::<Health>(256)?);
    let mut link = match cfg.plant.kind {
        PlantKind::Bridge => Some(link::LinkWatch::new(&bus)?),
        PlantKind::Sim => None,
    };
    let mut first_running: PerRole<Option<Health>> = PerRole::new(None);

    // The children read the effective configuration from a file of their own, named as the
    // user's (its stem labels the run in recordings, as in `scara simulate`).
    let dir = tempfile::Builder::new().prefix("scara-launch-").tempdir()?;
    let config_path = dir.path().join(
        loaded
            .path()
            .file_name()
            .unwrap_or(std::ffi::OsStr::new("config.toml")),
    );
    std::fs::write(&config_path, loaded.effective_toml())?;
    let exe = std::env::current_exe().context("locating the scara binary")?;
    let io = children::ChildIo {
        log: log.clone(),
        relay_stdout: false,
        terminal: false,
    };
    let mut set = Vec::new();
    if options.monitor != MonitorMode::Off {
        set.push(spawn_monitor(&exe, &config_path, options, &log)?);
        // The monitor subscribes before the set starts, so it sees every tick.
        let deadline = Instant::now() + Duration::from_secs(5);
        while !peers.reached(Role::Monitor, LifeState::Ready) && Instant::now() < deadline {
            peers.update()?;
            if set[0].poll().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        if !peers.reached(Role::Monitor, LifeState::Ready) {
            if let Some(path) = &options.record {
                let m = &mut set[0];
                let status = m.poll();
                let tail = m.tail();
                m.stop(Duration::from_secs(2));
                anyhow::bail!(
                    "the monitor, to record to {}, did not come up ({}){}",
                    path.display(),
                    status.map_or_else(|| "not ready within 5 s".to_owned(), |s| describe(&s)),
                    if tail.is_empty() {
                        String::new()
                    } else {
                        format!("; its last words: {}", tail.join(" | "))
                    }
                );
            }
            tracing::warn!("launcher: the monitor is not up; the set runs without it");
        }
    }
    set.extend(spawn_set(&exe, &config_path, length, &io)?);

    let floor = (cfg.runtime.mode == Mode::Realtime && cfg.runtime.measure_floor).then(|| {
        let p = &cfg.runtime.plant;
        floor::Floor::start(
            p.core,
            (p.priority - 2).max(1),
            (cfg.system.tick_period_s * 1e9).round() as u64,
            cfg.runtime.lock_memory,
        )
    });

    let mut failure = supervise(
        &cfg,
        options.record.as_deref(),
        &stop,
        &mut set,
        &mut peers,
        &mut recorder,
        link.as_mut(),
        &mut first_running,
    );
    let user_stop = stop.is_raised() && failure.is_none();
    for role in STOP_ORDER {
        if let Some(m) = set.iter_mut().find(|m| m.role == role) {
            if role == Role::Monitor && failure.is_none() && !user_stop {
                // It ends by itself at the run's final sample, after its last lines.
                let deadline = Instant::now() + Duration::from_secs(3);
                while m.poll().is_none() && Instant::now() < deadline {
                    std::thread::sleep(Duration::from_millis(10));
                }
            }
            m.stop(Duration::from_secs(2));
        }
    }
    if let Some(path) = &options.record
        && failure.is_none()
        && let Some(m) = set.iter().find(|m| m.role == Role::Monitor)
        && let Some(status) = m.exit.filter(|s| !s.success())
    {
        // It failed while finishing the recording.
        failure = Some(monitor_failure(m, &status, path));
    }
    if let Some(path) = &log_path {
        eprintln!("logs of this run: {}", path.display());
    }
    // What the processes sent while stopping.
    std::thread::sleep(Duration::from_millis(20));
    recorder.drain()?;
    recorder.close();
    peers.update()?;
    if let Some(l) = link.as_mut() {
        l.update()?;
    }
    let files = recorder.finish_files();
    let floor = floor.and_then(floor::Floor::finish);
    let summary = summarise(
        &cfg,
        &loaded,
        schedule.ticks(),
        &recorder,
        &peers,
        &first_running,
        &set,
        floor,
        link.as_ref().and_then(link::LinkWatch::summary),
        failure,
        user_stop,
    );
    Ok(LaunchOutcome {
        summary,
        recorder,
        files,
        loaded,
        move_end_tick: schedule.move_end_tick(),
    })
}

/// The whole-run metrics take the end of the first move as `scara simulate` does.
fn recorder_setup(cfg: &SystemConfig, options: &LaunchOptions) -> RecorderSetup {
    RecorderSetup {
        period_s: cfg.system.tick_period_s,
        move_end_tick: planner::schedule(cfg, RunLength::default())
            .map_or(0, |s| s.move_end_tick()),
        metrics: cfg.metrics,
        realtime: cfg.runtime.mode == Mode::Realtime,
        out: options.out.clone(),
    }
}

fn run_length(cfg: &SystemConfig, options: &LaunchOptions) -> RunLength {
    RunLength {
        cycles: options.cycles,
        ticks: options
            .duration_s
            .map(|d| (d / cfg.system.tick_period_s).round() as u64 + 1),
    }
}

/// Another set with this system name would share our services: refuse rather than interfere.
fn refuse_if_running(system: &str) -> anyhow::Result<()> {
    use iceoryx2::node::NodeView;
    use iceoryx2::prelude::*;
    let mut alive = Vec::new();
    // A monitor may be waiting for the set: it is a reader, not a member. The bridge joins as the
    // plant (its node is `<system>-plant`), so these three cover both plant kinds.
    let members: Vec<String> = [Role::Plant, Role::Controller, Role::Planner]
        .iter()
        .map(|r| format!("{system}-{}", r.name()))
        .collect();
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Alive(view) = &state
            && let Some(d) = view.details()
        {
            let name = d.name().as_str().to_owned();
            if members.contains(&name) {
                alive.push(name);
            }
        }
        CallbackProgression::Continue
    });
    if alive.is_empty() {
        Ok(())
    } else {
        anyhow::bail!(
            "system `{system}` is already running ({}); stop it first, or give this set another name with --system NAME",
            alive.join(", ")
        )
    }
}

fn spawn_monitor(
    exe: &Path,
    config: &Path,
    options: &LaunchOptions,
    log: &children::LogSink,
) -> anyhow::Result<SetMember> {
    let mut args = vec![
        "monitor".to_owned(),
        "--config".to_owned(),
        config.display().to_string(),
    ];
    match options.monitor {
        MonitorMode::Headless => args.push("--headless".to_owned()),
        // The UI shares our terminal, where the summary (its metrics included) follows.
        MonitorMode::Terminal => args.push("--no-final-table".to_owned()),
        MonitorMode::Off => {}
    }
    if let Some(r) = &options.record {
        args.extend(["--record".to_owned(), r.display().to_string()]);
    }
    let io = children::ChildIo {
        log: log.clone(),
        relay_stdout: options.monitor == MonitorMode::Headless,
        terminal: options.monitor == MonitorMode::Terminal,
    };
    SetMember::spawn(Role::Monitor, exe, &args, &io).context("starting the monitor")
}

fn spawn_set(
    exe: &Path,
    config: &Path,
    length: RunLength,
    io: &children::ChildIo,
) -> anyhow::Result<Vec<SetMember>> {
    let config = config.display().to_string();
    let mut planner_args = vec!["planner".to_owned(), "--config".to_owned(), config.clone()];
    if let Some(c) = length.cycles {
        planner_args.extend(["--cycles".to_owned(), c.to_string()]);
    }
    if let Some(t) = length.ticks {
        planner_args.extend(["--ticks".to_owned(), t.to_string()]);
    }
    let mut set = Vec::new();
    for (role, args) in [
        (
            Role::Controller,
            vec![
                "controller".to_owned(),
                "--config".to_owned(),
                config.clone(),
            ],
        ),
        (Role::Planner, planner_args),
        (
            Role::Plant,
            vec!["plant".to_owned(), "--config".to_owned(), config.clone()],
        ),
    ] {
        let member = SetMember::spawn(role, exe, &args, io)
            .with_context(|| format!("starting the {}", role.name()))?;
        set.push(member);
    }
    Ok(set)
}

/// Watches the set until the run ends; returns the failure, if any, naming the process.
#[allow(clippy::too_many_arguments)]
fn supervise(
    cfg: &SystemConfig,
    record: Option<&Path>,
    stop: &StopFlag,
    set: &mut [SetMember],
    peers: &mut Peers,
    recorder: &mut Recorder,
    mut link: Option<&mut link::LinkWatch>,
    first_running: &mut PerRole<Option<Health>>,
) -> Option<String> {
    let startup_deadline = Instant::now() + Duration::from_secs_f64(cfg.runtime.startup_timeout_s);
    let heartbeat_timeout_ns = (cfg.runtime.heartbeat_timeout_s * 1e9) as u64;
    let mut started = false;
    loop {
        if let Err(e) = recorder.wait_and_drain(Duration::from_millis(5)) {
            return Some(format!("the launcher lost the bus: {e}"));
        }
        if let Err(e) = peers.update() {
            return Some(format!("the launcher lost the bus: {e}"));
        }
        if let Some(l) = link.as_deref_mut()
            && let Err(e) = l.update()
        {
            return Some(format!("the launcher lost the bus: {e}"));
        }
        for m in set.iter() {
            if first_running[m.role].is_none()
                && let Some(h) = peers.get(m.role)
                && LifeState::from_code(h.state).is_some_and(|s| s >= LifeState::Running)
            {
                first_running[m.role] = Some(*h);
            }
        }
        if stop.is_raised() {
            tracing::info!("launcher: stop requested; stopping the set, plant first");
            return None;
        }
        let plant_done = peers.reached(Role::Plant, LifeState::Finished);
        for m in set.iter_mut() {
            if m.role == Role::Monitor {
                // A reader: its death never touches the loop. Said once — unless it was
                // recording: the recording asked for is lost, and the run fails.
                if m.exit.is_none()
                    && let Some(status) = m.poll()
                {
                    if let Some(path) = record
                        && !status.success()
                    {
                        return Some(monitor_failure(m, &status, path));
                    }
                    if !plant_done {
                        tracing::warn!(
                            "launcher: the monitor {}; the set runs on",
                            describe(&status)
                        );
                    }
                }
                continue;
            }
            if let Some(status) = m.poll() {
                let finished = peers.reached(m.role, LifeState::Finished);
                if status.success() && (finished || plant_done) {
                    continue;
                }
                let when = if started { "" } else { " during start-up" };
                let mut msg = format!(
                    "{} (pid {}) {}{when}",
                    m.role.name(),
                    m.pid(),
                    describe(&status)
                );
                if let Some(last) = recorder.last_state() {
                    msg.push_str(&format!(" at tick {}", last.tick));
                }
                let tail = m.tail();
                if !tail.is_empty() && !status.success() && status.code().is_some() {
                    msg.push_str(&format!("; its last words: {}", tail.join(" | ")));
                }
                return Some(msg);
            }
        }
        if !started {
            if peers.reached(Role::Plant, LifeState::Running) {
                started = true;
                tracing::info!("launcher: every process is up; the plant is running");
            } else if Instant::now() > startup_deadline {
                let slow: Vec<&str> = set
                    .iter()
                    .filter(|m| !peers.reached(m.role, LifeState::Ready))
                    .map(|m| m.role.name())
                    .collect();
                let hint = match (cfg.plant.kind, cfg.plant.bridge()) {
                    (PlantKind::Bridge, Ok(b)) => format!(
                        "; the bridge waits for its device at {}: is the board (or `scara device-emulator`) running?",
                        b.device_addr
                    ),
                    _ => String::new(),
                };
                return Some(format!(
                    "the set did not come up within {} s (not ready: {}){hint}",
                    cfg.runtime.startup_timeout_s,
                    if slow.is_empty() {
                        "none; the plant never started".to_owned()
                    } else {
                        slow.join(", ")
                    }
                ));
            }
            continue;
        }
        if plant_done
            && set
                .iter_mut()
                .all(|m| m.poll().is_some() || m.role == Role::Plant)
        {
            return None;
        }
        if plant_done {
            // The plant is safe and done; the others follow within a moment or are stopped.
            continue;
        }
        let now = monotonic_ns();
        for m in set.iter().filter(|m| m.role != Role::Monitor) {
            if let Some(h) = peers.get(m.role)
                && LifeState::from_code(h.state).is_some_and(|s| s < LifeState::Finished)
                && now.saturating_sub(h.t_ns) > heartbeat_timeout_ns
            {
                return Some(format!(
                    "{} (pid {}) hung: no heartbeat for {:.0} ms",
                    m.role.name(),
                    m.pid(),
                    now.saturating_sub(h.t_ns) as f64 / 1e6
                ));
            }
        }
    }
}

/// The failure of a monitor that was recording to `path`.
fn monitor_failure(m: &SetMember, status: &std::process::ExitStatus, path: &Path) -> String {
    let tail = m.tail();
    let mut msg = format!(
        "monitor (pid {}) {} while recording to {}",
        m.pid(),
        describe(status),
        path.display()
    );
    if !tail.is_empty() {
        msg.push_str(&format!("; its last words: {}", tail.join(" | ")));
    }
    msg
}

/// The plant side's latched fault, from its joint states (and its heartbeat's count of faulted
/// ticks, should the states have been lost to the recorder).
fn fault_summary(recorder: &Recorder, faulted_ticks: u64) -> Option<FaultSummary> {
    let log = recorder.faults();
    if log.latched > 0 {
        return Some(FaultSummary {
            causes: log.causes().into_iter().map(str::to_owned).collect(),
            first_tick: log.first_tick,
            latched: log.latched,
            cleared: log.cleared,
            latched_at_end: log.active,
        });
    }
    (faulted_ticks > 0).then(|| FaultSummary {
        causes: vec!["command timeout".to_owned()],
        first_tick: None,
        latched: 1,
        cleared: 0,
        latched_at_end: true,
    })
}

#[allow(clippy::too_many_arguments)]
fn summarise(
    cfg: &SystemConfig,
    loaded: &LoadedConfig,
    ticks_planned: u64,
    recorder: &Recorder,
    peers: &Peers,
    first_running: &PerRole<Option<Health>>,
    set: &[SetMember],
    floor: Option<floor::FloorStats>,
    link: Option<link::LinkSummary>,
    failure: Option<String>,
    user_stop: bool,
) -> LaunchSummary {
    let counters = |role: Role| peers.get(role).map_or([0; HEALTH_COUNTERS], |h| h.counters);
    let plant = counters(Role::Plant);
    let ctl = counters(Role::Controller);
    let metrics = recorder.metrics();
    let processes = set
        .iter()
        .map(|m| {
            let h = peers.get(m.role);
            let first = first_running[m.role];
            let cpu_percent = match (first, h) {
                (Some(a), Some(b)) if b.t_ns > a.t_ns => {
                    (b.cpu_time_ns.saturating_sub(a.cpu_time_ns)) as f64 / (b.t_ns - a.t_ns) as f64
                        * 100.0
                }
                _ => 0.0,
            };
            let rt = h.map(|h| bus::realtime::RealtimeReport {
                core: h.core,
                policy: h.policy,
                priority: h.priority,
                memory_locked: h.memory_locked != 0,
                timer_slack_ns: 0,
            });
            ProcessSummary {
                name: m.role.name().to_owned(),
                pid: m.pid(),
                core: rt.map_or(-1, |r| r.core),
                policy: rt.map_or_else(|| "unknown".to_owned(), |r| r.policy_name()),
                memory_locked: rt.is_some_and(|r| r.memory_locked),
                loop_allocations: (m.role != Role::Monitor)
                    .then(|| h.map_or(0, |h| h.loop_allocations)),
                loop_pooled_blocks: (m.role != Role::Monitor)
                    .then(|| h.map_or(0, |h| h.loop_pooled_blocks)),
                cpu_percent,
                exit: m
                    .exit
                    .as_ref()
                    .map_or_else(|| "running".to_owned(), describe),
            }
        })
        .collect();
    let fault = fault_summary(recorder, plant[pk::FAULTED]);
    LaunchSummary {
        metrics,
        outcome: Outcome::of(failure.is_some(), fault.is_some(), user_stop),
        failure,
        system: cfg.system.name.clone(),
        mode: cfg.runtime.mode.name().to_owned(),
        law: cfg.controller.law.name().to_owned(),
        config: loaded.origin(),
        ticks_planned,
        ticks: recorder.ticks(),
        deadline_misses: plant[pk::DEADLINE_MISSES],
        commands: CommandCounts {
            on_time: plant[pk::ON_TIME],
            held: plant[pk::HELD],
            rejected_not_finite: plant[pk::REJECTED_NOT_FINITE],
            rejected_out_of_range: plant[pk::REJECTED_OUT_OF_RANGE],
            rejected_bad_tick: plant[pk::REJECTED_BAD_TICK],
            rejected_late: plant[pk::REJECTED_LATE],
            flooded_ticks: plant[pk::FLOODED_TICKS],
            faulted_ticks: plant[pk::FAULTED],
            plant_fault: fault.is_some(),
        },
        lost: LostCounts {
            controller_states_missed: ctl[cc::STATES_MISSED],
            reference_held_ticks: ctl[cc::REFERENCE_HELD],
            references_rejected_not_finite: ctl[cc::REFERENCES_NOT_FINITE],
            references_rejected_bad_tick: ctl[cc::REFERENCES_BAD_TICK],
            unanswered_states: recorder.counts().unanswered_states,
            out_of_order_commands: recorder.counts().out_of_order_commands,
            impossible_tick_commands: recorder.counts().impossible_tick_commands,
            recorder_states_lost: recorder.counts().states_lost,
            recorder_orphan_commands: recorder.counts().orphan_commands,
        },
        latency_us: recorder.latency().percentiles(),
        controller_wake_us: recorder.wake().percentiles(),
        jitter_us: recorder.jitter().percentiles(),
        tick_overruns: plant[pk::TICK_OVERRUNS],
        floor: floor.map(|f| FloorSummary {
            ticks: f.ticks,
            overruns: f.overruns,
            jitter_us: f.jitter.percentiles(),
            core: f.realtime.core,
            policy: f.realtime.policy_name(),
        }),
        fault,
        link,
        processes,
        allocation_counting: bus::alloc_counter::is_counting(),
    }
}

/// Where `--out` puts the run: the files of `scara simulate --out`, plus `loop.csv` and
/// `summary.json`. `trace.csv` and `loop.csv` were written as the run went (the launch's
/// [`LaunchOptions::out`] must be `dir`); this writes the rest.
pub fn write_run(dir: &Path, outcome: &LaunchOutcome) -> anyhow::Result<()> {
    match &outcome.files {
        None => anyhow::bail!(
            "{}: the run was launched without --out there: no trace was written",
            dir.display()
        ),
        Some(Err(e)) => anyhow::bail!("the run's files are incomplete: {e}"),
        Some(Ok(written)) if written != dir => anyhow::bail!(
            "{}: the run's trace was written to {}",
            dir.display(),
            written.display()
        ),
        Some(Ok(_)) => {}
    }
    let cfg = &outcome.loaded.config;
    let info = recording::run_dir::RunInfo::for_config(
        &outcome.loaded,
        "launch",
        cfg.system.tick_period_s,
        outcome.move_end_tick,
    );
    let metrics = outcome
        .summary
        .metrics
        .clone()
        .context("nothing was recorded: no run to write")?;
    recording::run_dir::write_beside_trace(dir, &outcome.loaded, &info, &metrics)?;
    std::fs::write(
        dir.join("summary.json"),
        serde_json::to_string_pretty(&outcome.summary)? + "\n",
    )?;
    Ok(())
}
