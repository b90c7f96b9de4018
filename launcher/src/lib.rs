//! `scara launch`: brings the process set up on the configured cores, waits until every process
//! is up, runs the path, supervises, and stops the set in order — the plant first, so the arm is
//! safe before anything else goes — on the end of the run, Ctrl-C, SIGTERM, or the death or hang
//! of any process. Then it prints the summary and, with `--out`, writes the run like
//! `scara simulate --out`.
//!
//! Dependency rule (enforced by `scripts/check-deps.sh`): it starts the processes the `runtime`
//! crate runs and never depends on the `scara` command's package or its command-line parser
//! (`clap`): the binary parses, the launcher runs the set.

#![warn(clippy::too_many_lines)]

mod children;
mod decide;
mod floor;
mod link;
mod recorder;
mod summary;
mod supervise;

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context;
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
use runtime::run_plan::{self, RunLength};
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
    /// Hold the start and wait for the operator's requests until stopped (realtime only).
    pub idle: bool,
    /// Start the controller process as the exciter of `[identify]` (`scara identify`).
    pub excite: bool,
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

/// Runs the set described by `loaded` to its end.
pub fn launch(loaded: LoadedConfig, options: &LaunchOptions) -> anyhow::Result<LaunchOutcome> {
    if let Some(path) = &options.record {
        // Before anything starts: a recording that cannot be written refuses the launch.
        recording::check_target(path).map_err(|e| anyhow::anyhow!("--record {e}"))?;
    }
    return_large_blocks_to_the_os();
    let cfg = loaded.config.clone();
    let (log, log_path) = open_log(&cfg, options.monitor)?;
    let stop = StopFlag::install().context("installing the SIGINT/SIGTERM handler")?;
    let bus = Bus::join(&cfg.system.name, "launcher")?;
    // Held to the end of the run: the set runs only on services it created itself.
    let _services = take_the_system(&bus, &cfg)?;
    let kin = ScaraKinematics::new(&cfg.arm).map_err(|e| e.within("arm"))?;
    if options.idle && cfg.runtime.mode != Mode::Realtime {
        anyhow::bail!(
            "--idle needs the realtime mode (runtime.mode = \"realtime\" or --mode realtime): \
             a lockstep set waiting for requests would spin"
        );
    }
    let length = run_length(&cfg, options);
    let schedule = run_plan::schedule(&cfg, length)?;
    let mut recorder = Recorder::new(&bus, kin, &recorder_setup(&cfg, options))?;
    let mut peers = Peers::new(bus.subscriber::<Health>(256)?);
    let mut link = match cfg.plant.kind {
        PlantKind::Bridge => Some(link::LinkWatch::new(&bus)?),
        PlantKind::Sim => None,
    };
    let mut first_running: PerRole<Option<Health>> = PerRole::new(None);
    let (_dir, config_path) = write_child_config(&loaded)?;
    let exe = std::env::current_exe().context("locating the scara binary")?;
    let mut set = start_set(&exe, &config_path, options, length, &log, &mut peers)?;
    let floor = start_floor(&cfg);
    let mut failure = supervise::supervise(&mut supervise::Watch {
        cfg: &cfg,
        record: options.record.as_deref(),
        stop: &stop,
        set: &mut set,
        peers: &mut peers,
        recorder: &mut recorder,
        link: link.as_mut(),
        first_running: &mut first_running,
    });
    let user_stop = stop.is_raised() && failure.is_none();
    stop_set(&mut set, failure.is_some(), user_stop);
    if failure.is_none() {
        failure = recording_failure(&set, options.record.as_deref());
    }
    if let Some(path) = &log_path {
        eprintln!("logs of this run: {}", path.display());
    }
    take_in_the_last_messages(&mut recorder, &mut peers, link.as_mut())?;
    let files = recorder.finish_files();
    let summary = summarise(&RunEnd {
        cfg: &cfg,
        loaded: &loaded,
        // An idle run has no length: 0.
        ticks_planned: if length.idle { 0 } else { schedule.ticks() },
        recorder: &recorder,
        peers: &peers,
        first_running: &first_running,
        set: &set,
        floor: floor.and_then(floor::Floor::finish),
        link: link.as_ref().and_then(link::LinkWatch::summary),
        failure,
        user_stop,
    });
    Ok(LaunchOutcome {
        summary,
        recorder,
        files,
        loaded,
        move_end_tick: schedule.move_end_tick(),
    })
}

/// The launcher's log: standard error, or — while a terminal UI owns the screen — a file (its
/// path returned), where the children's lines go too.
fn open_log(
    cfg: &SystemConfig,
    monitor: MonitorMode,
) -> anyhow::Result<(children::LogSink, Option<std::path::PathBuf>)> {
    if monitor != MonitorMode::Terminal {
        runtime::startup::init_logging();
        return Ok((children::stderr_sink(), None));
    }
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
    Ok((sink, Some(path)))
}

/// Makes the system name ours: refused if a set of that name runs, what dead nodes of an
/// earlier run left removed, every service of the set claimed (held to the end of the run), and
/// the launcher placed as configured.
fn take_the_system(bus: &Bus, cfg: &SystemConfig) -> anyhow::Result<bus::services::SetServices> {
    refuse_if_running(&cfg.system.name)?;
    let (cleaned, failed) = bus.clean_dead_nodes();
    if cleaned + failed > 0 {
        tracing::info!(
            "launcher: removed what {cleaned} dead nodes of an earlier run left ({failed} could not be removed)"
        );
    }
    let services = bus.claim_services()?;
    let (_, warnings) = bus::realtime::apply(&cfg.runtime.request(&cfg.runtime.launcher));
    for w in warnings {
        tracing::warn!("launcher: {w}");
    }
    Ok(services)
}

/// The children read the effective configuration from a file of their own, named as the user's
/// (its stem labels the run in recordings, as in `scara simulate`), in a directory that lives
/// as long as the returned handle.
fn write_child_config(
    loaded: &LoadedConfig,
) -> anyhow::Result<(tempfile::TempDir, std::path::PathBuf)> {
    let dir = tempfile::Builder::new().prefix("scara-launch-").tempdir()?;
    let config_path = dir.path().join(
        loaded
            .path()
            .file_name()
            .unwrap_or(std::ffi::OsStr::new("config.toml")),
    );
    std::fs::write(&config_path, loaded.effective_toml())?;
    Ok((dir, config_path))
}

/// Starts the monitor (if asked for, and waits for it to subscribe), then the loop's processes.
fn start_set(
    exe: &Path,
    config_path: &Path,
    options: &LaunchOptions,
    length: RunLength,
    log: &children::LogSink,
    peers: &mut Peers,
) -> anyhow::Result<Vec<SetMember>> {
    let mut set = Vec::new();
    if options.monitor != MonitorMode::Off {
        let mut monitor = spawn_monitor(exe, config_path, options, log)?;
        wait_for_the_monitor(&mut monitor, peers, options.record.as_deref())?;
        set.push(monitor);
    }
    let io = children::ChildIo {
        log: log.clone(),
        relay_stdout: false,
        terminal: false,
    };
    set.extend(spawn_set(exe, config_path, length, options.excite, &io)?);
    Ok(set)
}

/// The monitor subscribes before the set starts, so it sees every tick: waits up to 5 s for it.
/// One that does not come up fails the launch if it was to record, else the set runs without.
fn wait_for_the_monitor(
    m: &mut SetMember,
    peers: &mut Peers,
    record: Option<&Path>,
) -> anyhow::Result<()> {
    let deadline = Instant::now() + Duration::from_secs(5);
    while !peers.reached(Role::Monitor, LifeState::Ready) && Instant::now() < deadline {
        peers.update()?;
        if m.poll().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    if peers.reached(Role::Monitor, LifeState::Ready) {
        return Ok(());
    }
    let Some(path) = record else {
        tracing::warn!("launcher: the monitor is not up; the set runs without it");
        return Ok(());
    };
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
    )
}

/// The bare timer loop beside the set (realtime, when asked for): on the plant's core, below the
/// control pair.
fn start_floor(cfg: &SystemConfig) -> Option<floor::Floor> {
    (cfg.runtime.mode == Mode::Realtime && cfg.runtime.measure_floor).then(|| {
        let p = &cfg.runtime.plant;
        floor::Floor::start(
            p.core,
            decide::floor_priority(p.priority),
            (cfg.system.tick_period_s * 1e9).round() as u64,
            cfg.runtime.lock_memory,
        )
    })
}

/// Stops the set in [`decide::STOP_ORDER`], the plant first; at the run's own end the monitor
/// is given a moment to end by itself, after its last lines.
fn stop_set(set: &mut [SetMember], failed: bool, user_stop: bool) {
    for role in decide::STOP_ORDER {
        if let Some(m) = set.iter_mut().find(|m| m.role == role) {
            if role == Role::Monitor && decide::monitor_ends_by_itself(failed, user_stop) {
                let deadline = Instant::now() + Duration::from_secs(3);
                while m.poll().is_none() && Instant::now() < deadline {
                    std::thread::sleep(Duration::from_millis(10));
                }
            }
            m.stop(Duration::from_secs(2));
        }
    }
}

/// A monitor that was recording and exited with an error: it failed while finishing the
/// recording.
fn recording_failure(set: &[SetMember], record: Option<&Path>) -> Option<String> {
    let path = record?;
    let m = set.iter().find(|m| m.role == Role::Monitor)?;
    let status = m.exit.filter(|s| !s.success())?;
    Some(monitor_failure(m, &status, path))
}

/// What the processes sent while stopping: recorded, the recorder closed.
fn take_in_the_last_messages(
    recorder: &mut Recorder,
    peers: &mut Peers,
    link: Option<&mut link::LinkWatch>,
) -> anyhow::Result<()> {
    std::thread::sleep(Duration::from_millis(20));
    recorder.drain()?;
    recorder.close();
    peers.update()?;
    if let Some(l) = link {
        l.update()?;
    }
    Ok(())
}

/// The whole-run metrics take the end of the first move as `scara simulate` does.
fn recorder_setup(cfg: &SystemConfig, options: &LaunchOptions) -> RecorderSetup {
    RecorderSetup {
        period_s: cfg.system.tick_period_s,
        move_end_tick: run_plan::schedule(cfg, RunLength::default())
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
        idle: options.idle,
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
    excite: bool,
    io: &children::ChildIo,
) -> anyhow::Result<Vec<SetMember>> {
    let config = config.display().to_string();
    let mut controller_args = vec![
        "controller".to_owned(),
        "--config".to_owned(),
        config.clone(),
    ];
    if excite {
        controller_args.push("--excite".to_owned());
    }
    let mut planner_args = vec!["planner".to_owned(), "--config".to_owned(), config.clone()];
    if let Some(c) = length.cycles {
        planner_args.extend(["--cycles".to_owned(), c.to_string()]);
    }
    if let Some(t) = length.ticks {
        planner_args.extend(["--ticks".to_owned(), t.to_string()]);
    }
    if length.idle {
        planner_args.push("--idle".to_owned());
    }
    let mut set = Vec::new();
    for (role, args) in [
        (Role::Controller, controller_args),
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

/// Everything the summary is made from, once the set has stopped.
struct RunEnd<'a> {
    cfg: &'a SystemConfig,
    loaded: &'a LoadedConfig,
    ticks_planned: u64,
    recorder: &'a Recorder,
    peers: &'a Peers,
    first_running: &'a PerRole<Option<Health>>,
    set: &'a [SetMember],
    floor: Option<floor::FloorStats>,
    link: Option<link::LinkSummary>,
    failure: Option<String>,
    user_stop: bool,
}

/// The launch's summary from its heartbeats, recorder and processes.
fn summarise(end: &RunEnd<'_>) -> LaunchSummary {
    let counters = |role: Role| {
        end.peers
            .get(role)
            .map_or([0; HEALTH_COUNTERS], |h| h.counters)
    };
    let plant = counters(Role::Plant);
    let ctl = counters(Role::Controller);
    let recorder = end.recorder;
    let fault = decide::fault_summary(&recorder.faults(), plant[pk::FAULTED]);
    let cfg = end.cfg;
    LaunchSummary {
        metrics: recorder.metrics(),
        outcome: Outcome::of(end.failure.is_some(), fault.is_some(), end.user_stop),
        failure: end.failure.clone(),
        system: cfg.system.name.clone(),
        mode: cfg.runtime.mode.name().to_owned(),
        law: cfg.controller.law.name().to_owned(),
        config: end.loaded.origin(),
        ticks_planned: end.ticks_planned,
        ticks: recorder.ticks(),
        deadline_misses: plant[pk::DEADLINE_MISSES],
        commands: command_counts(&plant, fault.is_some()),
        lost: lost_counts(&ctl, &recorder.counts()),
        latency_us: recorder.latency().percentiles(),
        controller_wake_us: recorder.wake().percentiles(),
        jitter_us: recorder.jitter().percentiles(),
        tick_overruns: plant[pk::TICK_OVERRUNS],
        floor: end.floor.as_ref().map(floor_summary),
        fault,
        link: end.link.clone(),
        processes: end
            .set
            .iter()
            .map(|m| process_summary(m, end.peers.get(m.role), end.first_running[m.role].as_ref()))
            .collect(),
        allocation_counting: bus::alloc_counter::is_counting(),
    }
}

/// What the plant did with the commands, from its heartbeat's counters.
fn command_counts(plant: &[u64; HEALTH_COUNTERS], plant_fault: bool) -> CommandCounts {
    CommandCounts {
        on_time: plant[pk::ON_TIME],
        held: plant[pk::HELD],
        rejected_not_finite: plant[pk::REJECTED_NOT_FINITE],
        rejected_out_of_range: plant[pk::REJECTED_OUT_OF_RANGE],
        rejected_bad_tick: plant[pk::REJECTED_BAD_TICK],
        rejected_late: plant[pk::REJECTED_LATE],
        flooded_ticks: plant[pk::FLOODED_TICKS],
        faulted_ticks: plant[pk::FAULTED],
        plant_fault,
    }
}

/// Losses and disorder, from the controller's heartbeat counters and the recorder's counts.
fn lost_counts(ctl: &[u64; HEALTH_COUNTERS], seen: &runtime::pairing::StreamCounts) -> LostCounts {
    LostCounts {
        controller_states_missed: ctl[cc::STATES_MISSED],
        reference_held_ticks: ctl[cc::REFERENCE_HELD],
        references_rejected_not_finite: ctl[cc::REFERENCES_NOT_FINITE],
        references_rejected_bad_tick: ctl[cc::REFERENCES_BAD_TICK],
        unanswered_states: seen.unanswered_states,
        out_of_order_commands: seen.out_of_order_commands,
        impossible_tick_commands: seen.impossible_tick_commands,
        recorder_states_lost: seen.states_lost,
        recorder_orphan_commands: seen.orphan_commands,
    }
}

/// The floor loop's figures as the summary gives them.
fn floor_summary(f: &floor::FloorStats) -> FloorSummary {
    FloorSummary {
        ticks: f.ticks,
        overruns: f.overruns,
        jitter_us: f.jitter.percentiles(),
        core: f.realtime.core,
        policy: f.realtime.policy_name(),
    }
}

/// One process as it ran: its last heartbeat `last`, the first of its loop `first_running`.
fn process_summary(
    m: &SetMember,
    last: Option<&Health>,
    first_running: Option<&Health>,
) -> ProcessSummary {
    let rt = last.map(decide::placement);
    let in_loop = m.role != Role::Monitor;
    ProcessSummary {
        name: m.role.name().to_owned(),
        pid: m.pid(),
        core: rt.map_or(-1, |r| r.core),
        policy: rt.map_or_else(|| "unknown".to_owned(), |r| r.policy_name()),
        memory_locked: rt.is_some_and(|r| r.memory_locked),
        loop_allocations: in_loop.then(|| last.map_or(0, |h| h.loop_allocations)),
        loop_pooled_blocks: in_loop.then(|| last.map_or(0, |h| h.loop_pooled_blocks)),
        cpu_percent: decide::cpu_percent(first_running, last),
        exit: m
            .exit
            .as_ref()
            .map_or_else(|| "running".to_owned(), describe),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_plant_counter_goes_to_its_own_field() {
        let mut plant = [0u64; HEALTH_COUNTERS];
        for (i, n) in plant.iter_mut().enumerate() {
            *n = 100 + i as u64;
        }
        let c = command_counts(&plant, true);
        assert_eq!(c.on_time, plant[pk::ON_TIME]);
        assert_eq!(c.held, plant[pk::HELD]);
        assert_eq!(c.rejected_not_finite, plant[pk::REJECTED_NOT_FINITE]);
        assert_eq!(c.rejected_out_of_range, plant[pk::REJECTED_OUT_OF_RANGE]);
        assert_eq!(c.rejected_bad_tick, plant[pk::REJECTED_BAD_TICK]);
        assert_eq!(c.rejected_late, plant[pk::REJECTED_LATE]);
        assert_eq!(c.flooded_ticks, plant[pk::FLOODED_TICKS]);
        assert_eq!(c.faulted_ticks, plant[pk::FAULTED]);
        assert!(c.plant_fault);
        // Eight counters, eight distinct values: none read twice.
        let read = [
            c.on_time,
            c.held,
            c.rejected_not_finite,
            c.rejected_out_of_range,
            c.rejected_bad_tick,
            c.rejected_late,
            c.flooded_ticks,
            c.faulted_ticks,
        ];
        let mut distinct = read.to_vec();
        distinct.sort_unstable();
        distinct.dedup();
        assert_eq!(distinct.len(), read.len());
    }

    #[test]
    fn each_controller_counter_and_recorder_count_goes_to_its_own_field() {
        let mut ctl = [0u64; HEALTH_COUNTERS];
        for (i, n) in ctl.iter_mut().enumerate() {
            *n = 200 + i as u64;
        }
        let seen = runtime::pairing::StreamCounts {
            unanswered_states: 1,
            out_of_order_commands: 2,
            impossible_tick_commands: 3,
            states_lost: 4,
            orphan_commands: 5,
            ..Default::default()
        };
        let l = lost_counts(&ctl, &seen);
        assert_eq!(l.controller_states_missed, ctl[cc::STATES_MISSED]);
        assert_eq!(l.reference_held_ticks, ctl[cc::REFERENCE_HELD]);
        assert_eq!(
            l.references_rejected_not_finite,
            ctl[cc::REFERENCES_NOT_FINITE]
        );
        assert_eq!(l.references_rejected_bad_tick, ctl[cc::REFERENCES_BAD_TICK]);
        assert_eq!(
            [
                l.unanswered_states,
                l.out_of_order_commands,
                l.impossible_tick_commands,
                l.recorder_states_lost,
                l.recorder_orphan_commands
            ],
            [1, 2, 3, 4, 5]
        );
    }

    #[test]
    fn a_duration_runs_its_ticks_and_the_one_at_its_end() {
        let loaded =
            system_config::load_embedded_default(&system_config::Overrides::default()).unwrap();
        let cfg = &loaded.config;
        let options = LaunchOptions {
            cycles: Some(2),
            duration_s: Some(1.5),
            ..LaunchOptions::default()
        };
        let length = run_length(cfg, &options);
        assert_eq!(length.cycles, Some(2));
        let ticks = (1.5 / cfg.system.tick_period_s).round() as u64 + 1;
        assert_eq!(length.ticks, Some(ticks));
        assert_eq!(run_length(cfg, &LaunchOptions::default()).ticks, None);
    }
}
