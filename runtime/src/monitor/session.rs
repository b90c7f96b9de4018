//! The monitor's loop, one step per purpose: take in what arrived (recording it as it comes),
//! send the heartbeat, raise or clear alarms, show a frame or a line, and end or follow the run.

use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};

use bus::messages::{Health, LAYOUT_VERSION, LifeState, LinkStatus, Reference, Role};
use bus::operator::{OperatorClient, OperatorLogEntry, OperatorWatcher, request_kind};
use bus::{Bus, StopFlag, Subscriber};
use monitor::{LiveMonitor, TickTiming};
use trajectory_planner::ScaraKinematics;

use super::processes::Processes;
use super::view::Screen;
use super::{Display, MonitorOptions, PlantView, StatusSeen, headless, ui};
use crate::health::HealthReporter;
use crate::pairing::{Drained, Paired, StreamCounts, TickStreams};
use recording::run_dir::RunInfo;
use recording::{Channel, McapRecorder, RecordingError};
use system_config::{LoadedConfig, SystemConfig};

/// Alarm lines kept for the screen.
const ALARM_LOG_LINES: usize = 8;
/// How long a key's operator request waits for its answer (the screen is not redrawn meanwhile).
const KEY_ANSWER_WAIT: Duration = Duration::from_millis(300);
/// A request the watcher saw with no answer on the operator log this long after is recorded
/// alone, as unanswered (`scara ctl` waits 2 s for its answer by default).
const UNANSWERED_AFTER: Duration = Duration::from_secs(2);
/// Most requests waiting for their answer; beyond, the oldest is recorded as unanswered at once.
const MAX_UNANSWERED: usize = 256;

/// Where the run stands, as the status line says it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum RunPhase {
    /// No tick of a run seen yet.
    WaitingForTheSet,
    /// Ticks are coming.
    Running,
    /// The plant's final sample has come.
    Finished,
    /// `--follow`: the last run is over, the next one has not started.
    WaitingForTheNextRun,
}

impl RunPhase {
    /// The status line's words.
    pub(super) fn label(self) -> &'static str {
        match self {
            Self::WaitingForTheSet => "waiting for the set",
            Self::Running => "running",
            Self::Finished => "run finished",
            Self::WaitingForTheNextRun => "waiting for the next run",
        }
    }
}

/// The latest alarm lines, newest last, at most [`ALARM_LOG_LINES`].
#[derive(Debug, Default)]
struct AlarmLog(Vec<String>);

impl AlarmLog {
    fn push(&mut self, line: String) {
        self.0.push(line);
        if self.0.len() > ALARM_LOG_LINES {
            self.0.remove(0);
        }
    }
}

/// The MCAP file being written, if asked for, and the first error writing it.
struct Recording {
    recorder: Option<McapRecorder>,
    error: Option<String>,
}

impl Recording {
    /// Writes with `write` if recording; keeps the first error (it ends the monitor).
    fn write(&mut self, write: impl FnOnce(&mut McapRecorder) -> Result<(), RecordingError>) {
        if let Some(r) = self.recorder.as_mut()
            && let Err(e) = write(r)
        {
            self.error.get_or_insert(e.to_string());
        }
    }
}

/// The monitor's subscriptions: made before the configuration is read, so nothing the set sends
/// meanwhile is lost.
struct Inputs {
    health: Subscriber<Health>,
    references: Subscriber<Reference>,
    links: Subscriber<LinkStatus>,
    /// Every answer of the operator service with its request.
    operator_log: Subscriber<OperatorLogEntry>,
    /// Recording: every request of the operator service, those nobody answers included.
    watcher: Option<OperatorWatcher>,
    streams: TickStreams,
}

impl Inputs {
    fn subscribe(bus: &Bus, recording: bool) -> anyhow::Result<Self> {
        let watcher = if recording {
            // All the service's servers taken (other recorders): the answers are still
            // recorded, the requests nobody answers are not.
            OperatorWatcher::new(bus)
                .map_err(|e| {
                    tracing::warn!(
                        "monitor: {e}: the recording will hold the operator's answered requests only"
                    );
                })
                .ok()
        } else {
            None
        };
        Ok(Self {
            health: bus.subscriber::<Health>(256)?,
            references: bus.subscriber::<Reference>(bus::services::MAX_BUFFER)?,
            links: bus.subscriber::<LinkStatus>(64)?,
            operator_log: bus.subscriber::<OperatorLogEntry>(256)?,
            watcher,
            streams: TickStreams::new(bus, bus::services::MAX_BUFFER)?,
        })
    }
}

/// When the next heartbeat, screen refresh and headless line are due.
struct Pacing {
    started: Instant,
    refresh: Duration,
    next_refresh: Instant,
    next_line: Instant,
    next_heartbeat: Instant,
}

/// Everything the monitor's loop keeps between its steps.
pub(super) struct Session<'o> {
    o: &'o MonitorOptions,
    display: Display,
    cfg: SystemConfig,
    info: RunInfo,
    kin: ScaraKinematics,
    period_s: f64,
    inputs: Inputs,
    health: HealthReporter,
    live: LiveMonitor,
    recording: Recording,
    processes: Processes,
    alarm_log: AlarmLog,
    paired: Vec<Paired>,
    run_ticks: u64,
    finished: bool,
    /// `--follow`: the last run's final line is out; nothing to show until the next run's ticks.
    between_runs: bool,
    phase: RunPhase,
    link: Option<LinkStatus>,
    plant: PlantView,
    pacing: Pacing,
    terminal: Option<ratatui::DefaultTerminal>,
    /// The terminal UI's client on the operator service (its `e` and `r` keys).
    operator: Option<OperatorClient>,
    /// The law the newest command names (`scara ctl law` switches it); the configuration's
    /// until a command names one.
    law: controller::Law,
    /// Requests the watcher saw, waiting for their answer on the operator log.
    unanswered: Vec<OperatorLogEntry>,
    quit_reason: Option<&'static str>,
    /// The `move-to` line being typed, while its prompt is open.
    prompt: Option<String>,
}

impl<'o> Session<'o> {
    /// Subscribes to `system`, then reads the configuration (`configuration`), applies the
    /// monitor's placement and opens the recording: ready for [`Self::run`].
    pub(super) fn open(
        o: &'o MonitorOptions,
        display: Display,
        system: &str,
        configuration: impl FnOnce() -> anyhow::Result<LoadedConfig>,
    ) -> anyhow::Result<Self> {
        let bus = Bus::join(system, Role::Monitor.name())?;
        let inputs = Inputs::subscribe(&bus, o.record.is_some())?;
        let mut health = HealthReporter::new(
            bus.publisher::<Health>()?,
            Role::Monitor,
            &bus::realtime::current(),
        );
        let loaded = configuration()?;
        let cfg = loaded.config.clone();
        let (report, warnings) = bus::realtime::apply(&cfg.runtime.request(&cfg.runtime.monitor));
        for w in warnings {
            tracing::warn!("monitor: {w}");
        }
        health.set_realtime(&report);
        let kin = ScaraKinematics::new(&cfg.arm).map_err(|e| e.within("arm"))?;
        let period_s = cfg.system.tick_period_s;
        let move_end_tick = super::move_end_tick(&cfg)?;
        let live = LiveMonitor::new(&cfg.monitor, &cfg.metrics, period_s, move_end_tick);
        let info = RunInfo::for_config(&loaded, "monitor", period_s, move_end_tick);
        let recorder = match &o.record {
            Some(path) => Some(McapRecorder::create(path, &info, &loaded.effective_toml())?),
            None => None,
        };
        health.set_state(LifeState::Ready)?;
        let operator = match display {
            Display::Terminal => Some(OperatorClient::new(&bus)?),
            Display::Text | Display::Json => None,
        };
        let terminal = (display == Display::Terminal).then(ratatui::init);
        let now = Instant::now();
        let pacing = Pacing {
            started: now,
            refresh: Duration::from_secs_f64(1.0 / cfg.monitor.refresh_hz),
            next_refresh: now,
            next_line: now + Duration::from_secs(1),
            next_heartbeat: now,
        };
        Ok(Self {
            o,
            display,
            info,
            kin,
            period_s,
            inputs,
            health,
            live,
            recording: Recording {
                recorder,
                error: None,
            },
            processes: Processes::default(),
            alarm_log: AlarmLog::default(),
            paired: Vec::new(),
            run_ticks: 0,
            finished: false,
            between_runs: false,
            phase: RunPhase::WaitingForTheSet,
            link: None,
            plant: PlantView::default(),
            pacing,
            terminal,
            operator,
            unanswered: Vec::with_capacity(MAX_UNANSWERED),
            quit_reason: None,
            prompt: None,
            law: cfg.controller.law,
            cfg,
        })
    }

    /// Runs until the run ends (unless `--follow`), `q`, `--duration` or a stop request; a
    /// recording that fails to write ends it too (it was asked to record).
    pub(super) fn run(&mut self, stop: &StopFlag) -> anyhow::Result<()> {
        while !stop.is_raised() && self.quit_reason.is_none() && self.recording.error.is_none() {
            self.inputs.streams.wait(Duration::from_millis(10))?;
            self.take_ticks()?;
            self.take_side_streams()?;
            self.watch_plant();
            let now = Instant::now();
            self.heartbeat(now)?;
            if now < self.pacing.next_refresh && !self.finished {
                continue;
            }
            self.pacing.next_refresh = now + self.pacing.refresh;
            self.refresh_alarms();
            if self.finished {
                self.phase = RunPhase::Finished;
            }
            self.show(now)?;
            self.end_or_follow_the_run();
            if self.o.duration_s.is_some_and(|d| self.elapsed_s() >= d) {
                self.quit_reason = Some("--duration reached");
            }
        }
        Ok(())
    }

    fn elapsed_s(&self) -> f64 {
        self.pacing.started.elapsed().as_secs_f64()
    }

    /// Everything that arrived on the tick streams: recorded as it came, paired into ticks for
    /// the live core.
    fn take_ticks(&mut self) -> anyhow::Result<()> {
        let recording = &mut self.recording;
        self.inputs.streams.drain(
            |m| {
                recording.write(|r| match m {
                    Drained::State(s) => r.joint_state(s),
                    Drained::Command(c) => r.command(c),
                });
            },
            &mut self.paired,
        )?;
        let mut paired = std::mem::take(&mut self.paired);
        for p in paired.drain(..) {
            let status = StatusSeen::read(p.state.status);
            if let Some(c) = &p.command {
                if let Some(law) = controller::Law::from_code(c.law) {
                    self.law = law;
                }
                let record = recording::record(&p.state, c, self.period_s, &self.kin);
                let timing = TickTiming {
                    t_deadline_ns: p.state.t_deadline_ns,
                    t_sample_ns: p.state.t_sample_ns,
                    t_woke_ns: c.t_woke_ns,
                    t_sent_ns: c.t_sent_ns,
                    plant_status: p.state.status,
                    deadline_missed: status.holding,
                };
                self.live.push(record, timing);
                if self.live.refresh_due() {
                    // A lockstep run (or a burst after a stall) outruns the clock's refreshes:
                    // every refresh period of ticks is judged all the same.
                    self.refresh_alarms();
                }
                self.between_runs = false;
                if self.phase != RunPhase::Running {
                    self.phase = RunPhase::Running;
                    self.health.set_state(LifeState::Running)?;
                }
            }
            if status.final_sample {
                self.finished = true;
            }
        }
        self.paired = paired;
        Ok(())
    }

    /// References, heartbeats, link status and the operator's requests and answers: recorded;
    /// heartbeats and links kept for the view, answers to others' requests shown in the alarm
    /// panel.
    fn take_side_streams(&mut self) -> anyhow::Result<()> {
        self.take_operator()?;
        while let Some(r) = self.inputs.references.receive()? {
            if r.layout_version == LAYOUT_VERSION {
                self.recording.write(|rec| rec.reference(&r));
            }
        }
        while let Some(h) = self.inputs.health.receive()? {
            if h.layout_version != LAYOUT_VERSION {
                continue;
            }
            self.processes.update(&h);
            self.recording.write(|rec| rec.health(&h));
            if Role::from_code(h.role) == Some(Role::Planner) && h.run_ticks > 0 {
                self.run_ticks = h.run_ticks;
            }
        }
        while let Some(l) = self.inputs.links.receive()? {
            if l.layout_version == LAYOUT_VERSION {
                self.recording.write(|rec| rec.link(&l));
                self.link = Some(l);
            }
        }
        Ok(())
    }

    /// The operator's answers (each with its request) from the operator log: recorded as they
    /// come. The requests the watcher sees (when recording) wait for their answer; one that has
    /// none on the log [`UNANSWERED_AFTER`] after it was seen is recorded alone (`verdict` 0).
    /// The watcher's own copy of an answered request is not recorded: the answer carries it,
    /// and a short-lived client (`scara ctl`) may be gone, its request with it, before the
    /// watcher is drained.
    fn take_operator(&mut self) -> anyhow::Result<()> {
        if let Some(watcher) = &self.inputs.watcher {
            let pending = &mut self.unanswered;
            watcher.take(|request| {
                pending.push(OperatorLogEntry::seen(
                    request,
                    Role::Monitor,
                    bus::clock::monotonic_ns(),
                ));
            })?;
        }
        while let Some(e) = self.inputs.operator_log.receive()? {
            if e.layout_version != LAYOUT_VERSION {
                continue;
            }
            self.recording.write(|rec| rec.operator(&e));
            self.unanswered.retain(|seen| !seen.same_request(&e));
            if e.is_answer() && !self.is_own(&e) {
                let who = Role::from_code(e.role).map_or("?", Role::name);
                self.alarm_log.push(format!(
                    "{}: {} by the {who} at tick {}: {}",
                    bus::operator::request_kind::name(e.kind),
                    e.verdict_name(),
                    e.tick,
                    e.reason_text()
                ));
            }
        }
        let now = bus::clock::monotonic_ns();
        let due = |seen: &OperatorLogEntry| {
            now.saturating_sub(seen.t_arrived_ns) >= UNANSWERED_AFTER.as_nanos() as u64
        };
        // The oldest beyond the bound, then every one whose wait is over (oldest first).
        let mut over = self.unanswered.len().saturating_sub(MAX_UNANSWERED);
        let mut i = 0;
        while i < self.unanswered.len() {
            if over > 0 || due(&self.unanswered[i]) {
                over = over.saturating_sub(1);
                let seen = self.unanswered.remove(i);
                self.record_unanswered(&seen);
            } else {
                i += 1;
            }
        }
        Ok(())
    }

    /// A request the terminal UI sent itself (its keys show their own lines).
    fn is_own(&self, e: &OperatorLogEntry) -> bool {
        self.operator
            .as_ref()
            .and_then(OperatorClient::last_sent)
            .is_some_and(|r| e.is_of(&r))
    }

    /// Records a request nobody answered and says so in the alarm panel.
    fn record_unanswered(&mut self, seen: &OperatorLogEntry) {
        self.recording.write(|rec| rec.operator(seen));
        if !self.is_own(seen) {
            self.alarm_log.push(format!(
                "{} (request {}): no answer",
                bus::operator::request_kind::name(seen.kind),
                seen.seq
            ));
        }
    }

    /// The plant side's fault state from the newest joint state: a log line when it changes.
    fn watch_plant(&mut self) {
        let status = self
            .inputs
            .streams
            .last_state()
            .map_or_else(StatusSeen::default, |s| StatusSeen::read(s.status));
        if self
            .plant
            .update(self.cfg.plant.kind, status, self.link.as_ref())
        {
            if self.plant.fault {
                tracing::warn!("monitor: {}", self.plant.line);
            } else {
                tracing::info!("monitor: {}", self.plant.line);
            }
            self.alarm_log.push(self.plant.line.clone());
        }
    }

    /// The monitor's own heartbeat, every 100 ms.
    fn heartbeat(&mut self, now: Instant) -> anyhow::Result<()> {
        if now >= self.pacing.next_heartbeat {
            self.health.tick(
                self.live.totals().last_tick.unwrap_or(0),
                [0; bus::messages::HEALTH_COUNTERS],
            )?;
            self.health.send()?;
            self.pacing.next_heartbeat = now + Duration::from_millis(100);
        }
        Ok(())
    }

    /// A key's operator request (`e`, `r`): sent, and its answer (or why none came) logged and
    /// shown in the alarm panel.
    fn ask(&mut self, kind: u32, args: [f64; 4]) {
        let Some(client) = self.operator.as_mut() else {
            return;
        };
        let name = request_kind::name(kind);
        let line = match client.ask(kind, args, KEY_ANSWER_WAIT) {
            Ok(a) => format!(
                "{name}: {} at tick {}: {}",
                if a.accepted() { "accepted" } else { "refused" },
                a.tick,
                a.reason_text()
            ),
            Err(e) => format!("{name}: {e}"),
        };
        tracing::warn!("monitor: {line}");
        self.alarm_log.push(line);
    }

    /// The live core's alarms raised or cleared since the last refresh: logged and kept.
    fn refresh_alarms(&mut self) {
        for e in self.live.refresh() {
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
            self.alarm_log.push(line);
        }
    }

    /// A frame of the terminal UI (and its keys), or a headless line once a second.
    fn show(&mut self, now: Instant) -> anyhow::Result<()> {
        let dropped = self.inputs.streams.counts.states_lost;
        let rows = self.processes.rows(self.cfg.runtime.heartbeat_timeout_s);
        match self.display {
            Display::Terminal => {
                if let Some(term) = self.terminal.as_mut() {
                    let screen = Screen {
                        system: &self.cfg.system.name,
                        law: self.law.name(),
                        mode: self.cfg.runtime.mode.name(),
                        live: &self.live,
                        processes: &rows,
                        phase_plane: &self.info.phase_plane,
                        run_ticks: self.run_ticks,
                        dropped,
                        recording: self.o.record.as_deref().and_then(Path::to_str),
                        alarm_log: &self.alarm_log.0,
                        status: self.phase.label(),
                        plant: &self.plant.line,
                        plant_fault: self.plant.fault,
                        prompt: self.prompt.as_deref(),
                    };
                    term.draw(|f| ui::draw(f, &screen))?;
                }
                match super::keys(&mut self.prompt)? {
                    Some(super::Key::Quit(reason)) => self.quit_reason = Some(reason),
                    Some(super::Key::Request(kind)) => self.ask(kind, [0.0; 4]),
                    Some(super::Key::MoveTo([x, y])) => {
                        self.ask(request_kind::MOVE_TO, [x, y, f64::NAN, f64::NAN]);
                    }
                    Some(super::Key::BadPrompt(why)) => self.alarm_log.push(why.to_owned()),
                    None => {}
                }
            }
            Display::Text | Display::Json
                if !self.between_runs && (now >= self.pacing.next_line || self.finished) =>
            {
                self.pacing.next_line = now + Duration::from_secs(1);
                if self.live.totals().ticks > 0 {
                    let t_s = self.elapsed_s();
                    let line = match self.display {
                        Display::Json => headless::json_line(
                            &self.live,
                            t_s,
                            self.law.name(),
                            &rows,
                            dropped,
                            &self.plant,
                        ),
                        _ => format!(
                            "{}  | {}",
                            headless::text_line(&self.live, t_s),
                            self.plant.line
                        ),
                    };
                    println!("{line}");
                    let _ = std::io::stdout().flush();
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// The run's final sample came: quit, or (`--follow`) print its final line and wait for the
    /// next run (the terminal UI shows it on screen).
    fn end_or_follow_the_run(&mut self) {
        if !self.finished {
            return;
        }
        if !self.o.follow {
            self.quit_reason = Some("the run ended");
            return;
        }
        if self.display != Display::Terminal && !self.o.no_final_table {
            self.print_final();
            self.between_runs = true;
        }
        self.finished = false;
        self.phase = RunPhase::WaitingForTheNextRun;
    }

    /// The run's final line (its whole-run metrics, totals, alarms).
    fn print_final(&self) {
        let dropped = self.inputs.streams.counts.states_lost;
        let rows = self.processes.rows(self.cfg.runtime.heartbeat_timeout_s);
        match self.display {
            Display::Json => println!(
                "{}",
                headless::final_json(&self.live, &rows, dropped, &self.plant)
            ),
            Display::Text | Display::Terminal => {
                print!(
                    "{}",
                    headless::final_text(&self.live, self.cfg.controller.law.name())
                );
            }
        }
        let _ = std::io::stdout().flush();
    }

    /// Restores the terminal, prints the final line (unless printed already or not wanted),
    /// closes the recording noting its gaps, and says where the log went (`log_path`); the
    /// recording's first error, if any.
    pub(super) fn close(mut self, log_path: Option<&Path>) -> anyhow::Result<()> {
        if self.terminal.take().is_some() {
            ratatui::restore();
        }
        if !self.between_runs && !self.o.no_final_table {
            self.print_final();
        }
        // The last answers, then the requests still without one: unanswered.
        self.take_operator()?;
        for seen in std::mem::take(&mut self.unanswered) {
            self.record_unanswered(&seen);
        }
        if let Some(e) = self.recording.error.take() {
            self.health.set_state(LifeState::Finished)?;
            anyhow::bail!("the recording failed: {e}");
        }
        if let Some(r) = self.recording.recorder.take() {
            finish_recording(r, &self.inputs.streams.counts)?;
        }
        if let Some(path) = log_path {
            eprintln!("monitor log: {}", path.display());
        }
        self.health.set_state(LifeState::Finished)?;
        Ok(())
    }
}

/// Notes the recording's gaps and closes it: states lost to the monitor's buffer; ticks with no
/// command in it (never answered, or lost before the monitor drained them).
fn finish_recording(mut r: McapRecorder, counts: &StreamCounts) -> anyhow::Result<()> {
    r.note_missed(Channel::JointState, counts.states_lost);
    r.note_missed(Channel::Command, counts.unanswered_states);
    let stats = r.finish()?;
    tracing::info!(
        "monitor: recorded {} joint states, {} commands, {} references, {} heartbeats, {} operator requests and answers",
        stats.of(Channel::JointState).messages,
        stats.of(Channel::Command).messages,
        stats.of(Channel::Reference).messages,
        stats.of(Channel::Health).messages,
        stats.of(Channel::Operator).messages
    );
    Ok(())
}
