//! `scara launch`: brings the process set up on the configured cores, waits until every process
//! is up, runs the path, supervises, and stops the set in order — the plant first, so the arm is
//! safe before anything else goes — on the end of the run, Ctrl-C, SIGTERM, or the death or hang
//! of any process. Then it prints the summary and, with `--out`, writes the run like
//! `scara simulate --out`.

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

use super::health::Peers;
use super::planner::{self, RunLength};
use crate::config::{LoadedConfig, PlantKind, SystemConfig};
pub use children::signal;
use children::{SetMember, describe};
pub use recorder::record;
pub use recorder::{LoopRow, Recorder};
pub use summary::LaunchSummary;
use summary::{CommandCounts, FloorSummary, LostCounts, ProcessSummary};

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
}

/// How a launch ended, with everything recorded.
pub struct LaunchOutcome {
    /// The summary.
    pub summary: LaunchSummary,
    /// The recorded trace rows and loop rows.
    pub recorder: Recorder,
    /// The configuration the set ran.
    pub loaded: LoadedConfig,
    /// The tick the first move ends at.
    pub move_end_tick: u64,
}

impl LaunchOutcome {
    /// Whether the run went as planned (completed, or stopped by the user).
    pub fn ok(&self) -> bool {
        self.summary.failure.is_none()
    }
}

/// The order the set is stopped in: the plant goes safe first, the monitor (a reader) last.
const STOP_ORDER: [Role; 4] = [Role::Plant, Role::Controller, Role::Planner, Role::Monitor];

/// Runs the set described by `loaded` to its end.
pub fn launch(loaded: LoadedConfig, options: &LaunchOptions) -> anyhow::Result<LaunchOutcome> {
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
        super::startup::init_logging();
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
    let (_, warnings) = bus::realtime::apply(&cfg.runtime.request(&cfg.runtime.launcher));
    for w in warnings {
        tracing::warn!("launcher: {w}");
    }
    let kin = ScaraKinematics::new(&cfg.arm).map_err(|e| e.within("arm"))?;
    let length = run_length(&cfg, options);
    let schedule = planner::schedule(&cfg, length)?;
    let mut recorder = Recorder::new(&bus, kin, cfg.system.tick_period_s)?;
    let mut peers = Peers::new(bus.subscriber::<Health>(256)?);
    let mut link = match cfg.plant.kind {
        PlantKind::Bridge => Some(link::LinkWatch::new(&bus)?),
        PlantKind::Sim => None,
    };
    let mut first_running: [Option<Health>; 6] = [None; 6];

    // The children read the effective configuration from a file of their own.
    let dir = tempfile::Builder::new().prefix("scara-launch-").tempdir()?;
    let config_path = dir.path().join("config.toml");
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

    let failure = supervise(
        &cfg,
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
        loaded,
        move_end_tick: schedule.move_end_tick(),
    })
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
    // A monitor may be waiting for the set: it is a reader, not a member.
    let members: Vec<String> = [Role::Plant, Role::Controller, Role::Planner, Role::Bridge]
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
    if options.monitor == MonitorMode::Headless {
        args.push("--headless".to_owned());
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
fn supervise(
    cfg: &SystemConfig,
    stop: &StopFlag,
    set: &mut [SetMember],
    peers: &mut Peers,
    recorder: &mut Recorder,
    mut link: Option<&mut link::LinkWatch>,
    first_running: &mut [Option<Health>; 6],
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
            if first_running[m.role as usize].is_none()
                && let Some(h) = peers.get(m.role)
                && LifeState::from_code(h.state).is_some_and(|s| s >= LifeState::Running)
            {
                first_running[m.role as usize] = Some(*h);
            }
        }
        if stop.is_raised() {
            tracing::info!("launcher: stop requested; stopping the set, plant first");
            return None;
        }
        let plant_done = peers.reached(Role::Plant, LifeState::Finished);
        for m in set.iter_mut() {
            if m.role == Role::Monitor {
                // A reader: its death never touches the loop. Said once.
                if m.exit.is_none()
                    && let Some(status) = m.poll()
                    && !plant_done
                {
                    tracing::warn!(
                        "launcher: the monitor {}; the set runs on",
                        describe(&status)
                    );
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

#[allow(clippy::too_many_arguments)]
fn summarise(
    cfg: &SystemConfig,
    loaded: &LoadedConfig,
    ticks_planned: u64,
    recorder: &Recorder,
    peers: &Peers,
    first_running: &[Option<Health>; 6],
    set: &[SetMember],
    floor: Option<floor::FloorStats>,
    link: Option<link::LinkSummary>,
    failure: Option<String>,
    user_stop: bool,
) -> LaunchSummary {
    let counters = |role: Role| peers.get(role).map_or([0; HEALTH_COUNTERS], |h| h.counters);
    let plant = counters(Role::Plant);
    let ctl = counters(Role::Controller);
    let mut latency = monitor::Durations::new();
    let mut wake = monitor::Durations::new();
    let mut jitter = monitor::Durations::new();
    for r in recorder.loop_rows.iter().filter(|r| r.answered) {
        latency.record_ns(r.t_sent_ns.saturating_sub(r.t_sample_ns));
        wake.record_ns(r.t_woke_ns.saturating_sub(r.t_sample_ns));
        if cfg.runtime.mode == Mode::Realtime {
            jitter.record_ns(r.t_sample_ns.saturating_sub(r.t_deadline_ns));
        }
    }
    let trace = monitor::Trace {
        period_s: cfg.system.tick_period_s,
        move_end_tick: planner::schedule(cfg, RunLength::default())
            .map_or(0, |s| s.move_end_tick()),
        records: recorder.records.clone(),
    };
    let metrics = (!trace.records.is_empty()).then(|| monitor::run_metrics(&trace, &cfg.metrics));
    let processes = set
        .iter()
        .map(|m| {
            let h = peers.get(m.role);
            let first = first_running[m.role as usize];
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
    let outcome = if failure.is_some() {
        "failed"
    } else if user_stop {
        "stopped"
    } else {
        "completed"
    };
    LaunchSummary {
        metrics,
        outcome: outcome.to_owned(),
        failure,
        system: cfg.system.name.clone(),
        mode: cfg.runtime.mode.name().to_owned(),
        law: cfg.controller.law.name().to_owned(),
        config: loaded.path().display().to_string(),
        ticks_planned,
        ticks: recorder.records.len() as u64,
        deadline_misses: plant[pk::DEADLINE_MISSES],
        commands: CommandCounts {
            on_time: plant[pk::ON_TIME],
            held: plant[pk::HELD],
            rejected_not_finite: plant[pk::REJECTED_NOT_FINITE],
            rejected_out_of_range: plant[pk::REJECTED_OUT_OF_RANGE],
            rejected_bad_tick: plant[pk::REJECTED_BAD_TICK],
            faulted_ticks: plant[pk::FAULTED],
            plant_fault: plant[pk::FAULTED] > 0
                || recorder
                    .last_state()
                    .is_some_and(|s| s.status & bus::messages::plant_status::FAULT != 0),
        },
        lost: LostCounts {
            controller_states_missed: ctl[cc::STATES_MISSED],
            reference_held_ticks: ctl[cc::REFERENCE_HELD],
            references_rejected_not_finite: ctl[cc::REFERENCES_NOT_FINITE],
            references_rejected_bad_tick: ctl[cc::REFERENCES_BAD_TICK],
            unanswered_states: recorder.counts().unanswered_states,
            out_of_order_commands: recorder.counts().out_of_order_commands,
            recorder_states_lost: recorder.counts().states_lost,
            recorder_orphan_commands: recorder.counts().orphan_commands,
        },
        latency_us: latency.percentiles(),
        controller_wake_us: wake.percentiles(),
        jitter_us: jitter.percentiles(),
        tick_overruns: plant[pk::TICK_OVERRUNS],
        floor: floor.map(|f| FloorSummary {
            ticks: f.ticks,
            overruns: f.overruns,
            jitter_us: f.jitter.percentiles(),
            core: f.realtime.core,
            policy: f.realtime.policy_name(),
        }),
        link,
        processes,
        allocation_counting: bus::alloc_counter::is_counting(),
    }
}

/// Where `--out` puts the run: the files of `scara simulate --out`, plus `loop.csv`.
pub fn write_run(dir: &Path, outcome: &LaunchOutcome) -> anyhow::Result<()> {
    let trace = monitor::Trace {
        period_s: outcome.loaded.config.system.tick_period_s,
        move_end_tick: outcome.move_end_tick,
        records: outcome.recorder.records.clone(),
    };
    let info = crate::run_dir::RunInfo::new(&outcome.loaded, "launch", &trace);
    let metrics = outcome
        .summary
        .metrics
        .clone()
        .context("nothing was recorded: no run to write")?;
    crate::run_dir::write(dir, &outcome.loaded, &info, &trace, &metrics)?;
    let mut text = String::from(
        "tick,status,applied_u1_v,applied_u2_v,t_deadline_ns,t_sample_ns,answered,t_woke_ns,t_sent_ns,command_flags\n",
    );
    for r in &outcome.recorder.loop_rows {
        text.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            r.tick,
            r.status,
            r.applied_u_v[0],
            r.applied_u_v[1],
            r.t_deadline_ns,
            r.t_sample_ns,
            u8::from(r.answered),
            r.t_woke_ns,
            r.t_sent_ns,
            r.command_flags
        ));
    }
    std::fs::write(dir.join("loop.csv"), text)?;
    std::fs::write(
        dir.join("summary.json"),
        serde_json::to_string_pretty(&outcome.summary)? + "\n",
    )?;
    Ok(())
}
