//! The monitor process: subscribes to every stream of a set and to each process's health, feeds
//! the live core ([`monitor::LiveMonitor`]), and shows it — a terminal UI, or one line per second
//! headless — and, with `--record FILE`, writes every channel into an MCAP file. It runs on the
//! non-real-time core and never slows the loop: it only subscribes (with large buffers that
//! overwrite rather than block), and what it fails to drain is counted, not waited for.

mod discover;
mod headless;
mod processes;
pub mod ui;
pub mod view;

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;
use bus::messages::{Health, LifeState, LinkStatus, PlantStatus, Reference, Role};
use bus::{Bus, StopFlag};
use monitor::{LiveMonitor, TickTiming};
use trajectory_planner::ScaraKinematics;

use super::health::HealthReporter;
use super::pairing::{Drained, Paired, TickStreams};
use crate::config::{self, LoadedConfig, Overrides};
use crate::recording::{Channel, McapRecorder};
use crate::run_dir::RunInfo;
use processes::Processes;
use view::Screen;

/// Alarm lines kept for the screen.
const ALARM_LOG_LINES: usize = 8;

/// How the monitor shows what it sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Display {
    /// The terminal UI.
    Terminal,
    /// One line of text per second.
    Text,
    /// One JSON object per second.
    Json,
}

/// What `scara monitor` was asked.
#[derive(Debug, Clone, Default)]
pub struct MonitorOptions {
    /// The configuration file (else discovered from the running set, else the embedded default).
    pub config: Option<PathBuf>,
    /// The system to attach to (else the configuration's).
    pub system: Option<String>,
    /// No terminal UI, even on a terminal.
    pub headless: bool,
    /// JSON lines (implies headless).
    pub json: bool,
    /// Record every channel to this MCAP file.
    pub record: Option<PathBuf>,
    /// Keep watching after a run ends (for the next one).
    pub follow: bool,
    /// Stop after this long (s).
    pub duration_s: Option<f64>,
    /// Print no final table when the run ends: `scara launch` prints the run's summary (its
    /// metrics included) on the same terminal.
    pub no_final_table: bool,
}

/// Picks the configuration: the given file, else the running set's, else the embedded default.
fn configuration(o: &MonitorOptions) -> anyhow::Result<LoadedConfig> {
    let overrides = Overrides {
        system_name: o.system.clone(),
        ..Overrides::default()
    };
    if let Some(path) = &o.config {
        return Ok(config::load(path, &overrides)?);
    }
    if let Some(system) = &o.system {
        // Give a set that is starting up a moment to appear.
        let deadline = Instant::now() + Duration::from_secs(5);
        loop {
            if let Some(path) = discover::running_config(system) {
                return Ok(config::load(&path, &overrides)?);
            }
            if Instant::now() > deadline {
                break;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        tracing::warn!(
            "monitor: no running set `{system}` to read the configuration from; using the embedded default's law and gains"
        );
    }
    Ok(config::load_embedded_default(&overrides)?)
}

/// Runs the monitor until the run ends (unless `follow`), `q`, or a stop request.
pub fn run(o: &MonitorOptions) -> anyhow::Result<()> {
    super::launch::return_large_blocks_to_the_os();
    let display = if o.json {
        Display::Json
    } else if o.headless || !std::io::stdout().is_terminal() {
        Display::Text
    } else {
        Display::Terminal
    };
    if let Some(path) = &o.record {
        // Before anything: a recording that cannot be written is refused, naming the file.
        crate::recording::check_target(path).map_err(|e| anyhow::anyhow!("--record {e}"))?;
    }
    let log_path = init_logging(display, o.system.as_deref())?;
    let stop = StopFlag::install().context("installing the SIGINT/SIGTERM handler")?;
    // Subscribe first, then look for the configuration: nothing the set sends meanwhile is lost.
    let system = match (&o.system, &o.config) {
        (Some(s), _) => s.clone(),
        (None, Some(_)) => configuration(o)?.config.system.name,
        (None, None) => {
            config::load_embedded_default(&Overrides::default())?
                .config
                .system
                .name
        }
    };
    let bus = Bus::join(&system, Role::Monitor.name())?;
    let health_in = bus.subscriber::<Health>(256)?;
    let references = bus.subscriber::<Reference>(bus::services::MAX_BUFFER)?;
    let links = bus.subscriber::<LinkStatus>(64)?;
    let mut streams = TickStreams::new(&bus, bus::services::MAX_BUFFER)?;
    let mut health = HealthReporter::new(
        bus.publisher::<Health>()?,
        Role::Monitor,
        &bus::realtime::current(),
    );
    let loaded = configuration(o)?;
    let cfg = loaded.config.clone();
    let (report, warnings) = bus::realtime::apply(&cfg.runtime.request(&cfg.runtime.monitor));
    for w in warnings {
        tracing::warn!("monitor: {w}");
    }
    health.set_realtime(&report);
    let kin = ScaraKinematics::new(&cfg.arm).map_err(|e| e.within("arm"))?;
    let period_s = cfg.system.tick_period_s;
    let move_end_tick = (cfg.planner.move_s / period_s).round() as u64;
    let mut live = LiveMonitor::new(&cfg.monitor, &cfg.metrics, period_s, move_end_tick);
    let info = RunInfo::for_config(&loaded, "monitor", period_s, move_end_tick);
    let mut recorder = match &o.record {
        Some(path) => Some(McapRecorder::create(path, &info, &loaded.effective_toml())?),
        None => None,
    };
    health.set_state(LifeState::Ready)?;

    let mut terminal = (display == Display::Terminal).then(ratatui::init);
    let started = Instant::now();
    let refresh = Duration::from_secs_f64(1.0 / cfg.monitor.refresh_hz);
    let mut next_refresh = Instant::now();
    let mut next_line = Instant::now() + Duration::from_secs(1);
    let mut next_heartbeat = Instant::now();
    let mut processes = Processes::default();
    let mut alarm_log: Vec<String> = Vec::new();
    let mut paired: Vec<Paired> = Vec::new();
    let mut run_ticks = 0u64;
    let mut finished = false;
    // `--follow`: the last run's final line is out; nothing to show until the next run's ticks.
    let mut between_runs = false;
    let mut status = "waiting for the set".to_owned();
    let mut quit_reason: Option<&str> = None;
    let mut link: Option<LinkStatus> = None;
    let mut plant = PlantView::default();
    let mut recording_error: Option<String> = None;

    // A recording that fails to write ends the monitor with an error: it was asked to record.
    while !stop.is_raised() && quit_reason.is_none() && recording_error.is_none() {
        streams.wait(Duration::from_millis(10))?;
        // Everything that arrived: recorded as it came, paired into ticks for the live core.
        streams.drain(
            |m| {
                if let Some(r) = recorder.as_mut() {
                    let written = match m {
                        Drained::State(s) => r.joint_state(s),
                        Drained::Command(c) => r.command(c),
                    };
                    if let Err(e) = written {
                        recording_error.get_or_insert(e.to_string());
                    }
                }
            },
            &mut paired,
        )?;
        for p in paired.drain(..) {
            if let Some(c) = &p.command {
                let record = super::launch::record(&p.state, c, period_s, &kin);
                let timing = TickTiming {
                    t_deadline_ns: p.state.t_deadline_ns,
                    t_sample_ns: p.state.t_sample_ns,
                    t_woke_ns: c.t_woke_ns,
                    t_sent_ns: c.t_sent_ns,
                    plant_status: p.state.status,
                    deadline_missed: p.state.status_flags().contains(PlantStatus::HOLDING),
                };
                live.push(record, timing);
                between_runs = false;
                if status != "running" {
                    status = "running".to_owned();
                    health.set_state(LifeState::Running)?;
                }
            }
            if p.state.status_flags().contains(PlantStatus::FINAL) {
                finished = true;
            }
        }
        while let Some(r) = references.receive()? {
            if r.layout_version != bus::messages::LAYOUT_VERSION {
                continue;
            }
            if let Some(rec) = recorder.as_mut()
                && let Err(e) = rec.reference(&r)
            {
                recording_error.get_or_insert(e.to_string());
            }
        }
        while let Some(h) = health_in.receive()? {
            if h.layout_version != bus::messages::LAYOUT_VERSION {
                continue;
            }
            processes.update(&h);
            if let Some(rec) = recorder.as_mut()
                && let Err(e) = rec.health(&h)
            {
                recording_error.get_or_insert(e.to_string());
            }
            if h.role == Role::Planner as u32 && h.run_ticks > 0 {
                run_ticks = h.run_ticks;
            }
        }
        while let Some(l) = links.receive()? {
            if l.layout_version == bus::messages::LAYOUT_VERSION {
                if let Some(rec) = recorder.as_mut()
                    && let Err(e) = rec.link(&l)
                {
                    recording_error.get_or_insert(e.to_string());
                }
                link = Some(l);
            }
        }
        let fault_status = streams.last_state().map_or(0, |s| {
            (s.status_flags()
                & (PlantStatus::FAULT | PlantStatus::NOT_ENABLED | PlantStatus::CAUSES))
                .bits()
        });
        if plant.update(cfg.plant.kind, fault_status, link.as_ref()) {
            if plant.fault {
                tracing::warn!("monitor: {}", plant.line);
            } else {
                tracing::info!("monitor: {}", plant.line);
            }
            alarm_log.push(plant.line.clone());
            if alarm_log.len() > ALARM_LOG_LINES {
                alarm_log.remove(0);
            }
        }
        let now = Instant::now();
        if now >= next_heartbeat {
            health.tick(
                live.totals().last_tick.unwrap_or(0),
                [0; bus::messages::HEALTH_COUNTERS],
            )?;
            health.send()?;
            next_heartbeat = now + Duration::from_millis(100);
        }
        if now < next_refresh && !finished {
            continue;
        }
        next_refresh = now + refresh;
        for e in live.refresh() {
            let line = format!(
                "{} {}: {:.3} against a threshold of {:.3}",
                e.kind.label(),
                if e.raised { "ALARM" } else { "cleared" },
                e.value,
                e.threshold
            );
            if e.raised {
                tracing::warn!("monitor: {line}");
            } else {
                tracing::info!("monitor: {line}");
            }
            alarm_log.push(line);
            if alarm_log.len() > ALARM_LOG_LINES {
                alarm_log.remove(0);
            }
        }
        let dropped = streams.counts.states_lost;
        let rows = processes.rows(cfg.runtime.heartbeat_timeout_s);
        let t_s = started.elapsed().as_secs_f64();
        if finished {
            status = "run finished".to_owned();
        }
        match display {
            Display::Terminal => {
                if let Some(term) = terminal.as_mut() {
                    let phase_plane = info.phase_plane.clone();
                    let screen = Screen {
                        system: &cfg.system.name,
                        law: cfg.controller.law.name(),
                        mode: cfg.runtime.mode.name(),
                        live: &live,
                        processes: &rows,
                        phase_plane: &phase_plane,
                        run_ticks,
                        dropped,
                        recording: o.record.as_deref().and_then(Path::to_str),
                        alarm_log: &alarm_log,
                        status: &status,
                        plant: &plant.line,
                        plant_fault: plant.fault,
                    };
                    term.draw(|f| ui::draw(f, &screen))?;
                }
                quit_reason = keys()?;
            }
            Display::Text | Display::Json if !between_runs && (now >= next_line || finished) => {
                next_line = now + Duration::from_secs(1);
                if live.totals().ticks > 0 {
                    let line = match display {
                        Display::Json => headless::json_line(&live, t_s, &rows, dropped, &plant),
                        _ => format!("{}  | {}", headless::text_line(&live, t_s), plant.line),
                    };
                    println!("{line}");
                    let _ = std::io::stdout().flush();
                }
            }
            _ => {}
        }
        if finished && !o.follow {
            quit_reason = Some("the run ended");
        } else if finished {
            // Following: this run's final line now (the terminal UI shows it on screen), then
            // wait for the next run.
            if display != Display::Terminal && !o.no_final_table {
                print_final(display, &live, &processes, &cfg, dropped, &plant);
                between_runs = true;
            }
            finished = false;
            status = "waiting for the next run".to_owned();
        }
        if o.duration_s.is_some_and(|d| t_s >= d) {
            quit_reason = Some("--duration reached");
        }
    }
    if terminal.is_some() {
        ratatui::restore();
    }
    if !between_runs && !o.no_final_table {
        print_final(
            display,
            &live,
            &processes,
            &cfg,
            streams.counts.states_lost,
            &plant,
        );
    }
    if let Some(e) = recording_error {
        health.set_state(LifeState::Finished)?;
        anyhow::bail!("the recording failed: {e}");
    }
    if let Some(mut r) = recorder {
        // Gaps in the recording: states lost to the monitor's buffer; ticks with no command in
        // it (never answered, or lost before the monitor drained them).
        r.note_missed(Channel::JointState, streams.counts.states_lost);
        r.note_missed(Channel::Command, streams.counts.unanswered_states);
        let stats = r.finish()?;
        tracing::info!(
            "monitor: recorded {} joint states, {} commands, {} references, {} heartbeats",
            stats.of(Channel::JointState).messages,
            stats.of(Channel::Command).messages,
            stats.of(Channel::Reference).messages,
            stats.of(Channel::Health).messages
        );
    }
    if let Some(path) = log_path {
        eprintln!("monitor log: {}", path.display());
    }
    health.set_state(LifeState::Finished)?;
    Ok(())
}

/// The run's final line (its whole-run metrics, totals, alarms).
fn print_final(
    display: Display,
    live: &LiveMonitor,
    processes: &Processes,
    cfg: &crate::config::SystemConfig,
    dropped: u64,
    plant: &PlantView,
) {
    let rows = processes.rows(cfg.runtime.heartbeat_timeout_s);
    match display {
        Display::Json => println!("{}", headless::final_json(live, &rows, dropped, plant)),
        Display::Text | Display::Terminal => {
            print!("{}", headless::final_text(live, cfg.controller.law.name()))
        }
    }
    let _ = std::io::stdout().flush();
}

/// The plant side as the monitor shows it: a line, and whether a fault is latched.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlantView {
    /// What the screen and the lines say.
    pub line: String,
    /// Whether a fault is latched.
    pub fault: bool,
    /// The fault's causes.
    pub causes: Vec<&'static str>,
    /// The bridge's latest link status, if any.
    pub link: Option<LinkStatus>,
    status: u32,
}

impl PlantView {
    /// Updates from the latest joint state's status bits and link status; `true` if the fault
    /// state changed (worth a log line).
    fn update(
        &mut self,
        kind: crate::config::PlantKind,
        status: u32,
        link: Option<&LinkStatus>,
    ) -> bool {
        let changed = status != self.status;
        self.status = status;
        self.link = link.copied();
        let typed = PlantStatus::from_bits_retain(status);
        self.fault = typed.contains(PlantStatus::FAULT);
        self.causes = typed.cause_names().collect();
        self.line = if self.fault {
            format!("PLANT FAULT: {}", self.causes.join(", "))
        } else {
            match (kind, link) {
                (crate::config::PlantKind::Sim, _) => "plant: simulated arm".to_owned(),
                (crate::config::PlantKind::Bridge, None) => "plant: bridge".to_owned(),
                (crate::config::PlantKind::Bridge, Some(l)) => format!(
                    "bridge: drive {} · link lost {} dup {} reord {} corrupt {}",
                    l.drive_state_name(),
                    l.lost,
                    l.duplicates,
                    l.reordered,
                    l.corrupt
                ),
            }
        };
        if typed.contains(PlantStatus::NOT_ENABLED) && !self.fault {
            self.line.push_str(" · not enabled");
        }
        changed
    }
}

/// `q` quits the monitor; Ctrl-C stops the set (the launcher, if it started us) and quits.
fn keys() -> anyhow::Result<Option<&'static str>> {
    use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
    while event::poll(Duration::ZERO)? {
        if let Event::Key(k) = event::read()?
            && k.kind == KeyEventKind::Press
        {
            match k.code {
                KeyCode::Char('q') | KeyCode::Esc => return Ok(Some("q")),
                KeyCode::Char('c') if k.modifiers.contains(KeyModifiers::CONTROL) => {
                    if std::env::var_os("SCARA_SUPERVISED").is_some() {
                        // SAFETY: kill(2) on our parent, the launcher, with SIGINT.
                        #[allow(unsafe_code)]
                        unsafe {
                            libc::kill(libc::getppid(), libc::SIGINT);
                        }
                    }
                    return Ok(Some("Ctrl-C"));
                }
                _ => {}
            }
        }
    }
    Ok(None)
}

/// Headless, or standard error not a terminal: log to standard error. Terminal UI on the
/// terminal's standard error: log to a file (its path returned), so lines never tear the screen.
fn init_logging(display: Display, system: Option<&str>) -> anyhow::Result<Option<PathBuf>> {
    // Standard error is the log unless it is the screen the UI draws on: under `scara launch`
    // it is a pipe into the run's log, the file whose path the launcher prints.
    if display != Display::Terminal || !std::io::stderr().is_terminal() {
        super::startup::init_logging();
        return Ok(None);
    }
    let path = std::env::temp_dir().join(format!(
        "scara-monitor-{}-{}.log",
        system.unwrap_or("default"),
        std::process::id()
    ));
    let file =
        std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
    let _ = tracing_subscriber::fmt()
        .with_writer(std::sync::Mutex::new(file))
        .with_ansi(false)
        .with_target(false)
        .try_init();
    Ok(Some(path))
}
