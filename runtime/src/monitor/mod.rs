//! The monitor process: subscribes to every stream of a set and to each process's health, feeds
//! the live core ([`monitor::LiveMonitor`]), and shows it — a terminal UI, or one line per second
//! headless — and, with `--record FILE`, writes every channel into an MCAP file. It runs on the
//! non-real-time core and never slows the loop: it only subscribes (with large buffers that
//! overwrite rather than block), and what it fails to drain is counted, not waited for.

mod discover;
mod headless;
mod processes;
mod session;
pub mod ui;
pub mod view;

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use bus::StopFlag;
use bus::messages::{LinkStatus, PlantStatus};

use session::Session;
use system_config::{self as config, LoadedConfig, Overrides};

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
    super::memory::return_large_blocks_to_the_os();
    let display = display(o);
    if let Some(path) = &o.record {
        // Before anything: a recording that cannot be written is refused, naming the file.
        recording::check_target(path).map_err(|e| anyhow::anyhow!("--record {e}"))?;
    }
    let log_path = init_logging(display, o.system.as_deref())?;
    let stop = StopFlag::install().context("installing the SIGINT/SIGTERM handler")?;
    // Subscribe first, then look for the configuration: nothing the set sends meanwhile is lost.
    let mut session = Session::open(o, display, &system_name(o)?, || configuration(o))?;
    session.run(&stop)?;
    session.close(log_path.as_deref())
}

/// How to show what the monitor sees: asked for, or text when standard output is no terminal.
fn display(o: &MonitorOptions) -> Display {
    if o.json {
        Display::Json
    } else if o.headless || !std::io::stdout().is_terminal() {
        Display::Text
    } else {
        Display::Terminal
    }
}

/// The system to attach to: asked for, else the configuration's, else the embedded default's.
fn system_name(o: &MonitorOptions) -> anyhow::Result<String> {
    Ok(match (&o.system, &o.config) {
        (Some(s), _) => s.clone(),
        (None, Some(_)) => configuration(o)?.config.system.name,
        (None, None) => {
            config::load_embedded_default(&Overrides::default())?
                .config
                .system
                .name
        }
    })
}

/// The tick at which the run's first move ends (the metrics' "end of the move"): the
/// planner's own schedule says it, as it does for the launcher's recorder and `simulate`.
fn move_end_tick(cfg: &system_config::SystemConfig) -> anyhow::Result<u64> {
    Ok(super::run_plan::schedule(cfg, super::run_plan::RunLength::default())?.move_end_tick())
}

/// A joint state's status bits as the monitor reads them (the one place it reads them), through
/// the typed [`PlantStatus`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StatusSeen {
    /// The command for the previous tick came late: the last one is held (a deadline miss).
    pub holding: bool,
    /// A fault is latched: the output is zero volts.
    pub fault: bool,
    /// The last sample of the run.
    pub final_sample: bool,
    /// The bridge's drive is not (yet) enabled.
    pub not_enabled: bool,
    /// The latched fault's cause bits, as sent (`plant_status::FAULT_CAUSES` from bit 8).
    cause_bits: u32,
}

impl StatusSeen {
    /// Reads the bits of `JointState::status`.
    pub fn read(bits: u32) -> Self {
        let typed = PlantStatus::from_bits_retain(bits);
        Self {
            holding: typed.contains(PlantStatus::HOLDING),
            fault: typed.contains(PlantStatus::FAULT),
            final_sample: typed.contains(PlantStatus::FINAL),
            not_enabled: typed.contains(PlantStatus::NOT_ENABLED),
            cause_bits: (typed & PlantStatus::CAUSES).bits(),
        }
    }

    /// The names of the latched fault's causes.
    pub fn causes(self) -> impl Iterator<Item = &'static str> {
        PlantStatus::from_bits_retain(self.cause_bits).cause_names()
    }

    /// What the plant view shows and logs: the fault, its causes and the drive's enable,
    /// without the per-tick bits (holding, final).
    fn condition(self) -> Self {
        Self {
            holding: false,
            final_sample: false,
            ..self
        }
    }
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
    condition: StatusSeen,
}

impl PlantView {
    /// Updates from the latest joint state's status and link status; `true` if the fault
    /// state changed (worth a log line).
    fn update(
        &mut self,
        kind: system_config::PlantKind,
        status: StatusSeen,
        link: Option<&LinkStatus>,
    ) -> bool {
        let condition = status.condition();
        let changed = condition != self.condition;
        self.condition = condition;
        self.link = link.copied();
        self.fault = condition.fault;
        self.causes = condition.causes().collect();
        self.line = if self.fault {
            format!("PLANT FAULT: {}", self.causes.join(", "))
        } else {
            match (kind, link) {
                (system_config::PlantKind::Sim, _) => "plant: simulated arm".to_owned(),
                (system_config::PlantKind::Bridge, None) => "plant: bridge".to_owned(),
                (system_config::PlantKind::Bridge, Some(l)) => format!(
                    "bridge: drive {} · link lost {} dup {} reord {} corrupt {}",
                    l.drive_state_name(),
                    l.lost,
                    l.duplicates,
                    l.reordered,
                    l.corrupt
                ),
            }
        };
        if condition.not_enabled && !self.fault {
            self.line.push_str(" · not enabled");
        }
        changed
    }
}

/// What a key asks for: `q` quits the monitor; Ctrl-C stops the set (the launcher, if it
/// started us) and quits; `e` e-stop, `r` reset, space pause/resume, `l` the next law, `m` a
/// `move-to` typed at a prompt.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Key {
    /// End the monitor, for this reason.
    Quit(&'static str),
    /// Send the set this operator request (`bus::operator::request_kind`), no arguments.
    Request(u32),
    /// Send a `move-to` to x, y (m).
    MoveTo([f64; 2]),
    /// The `move-to` prompt could not be read: say why.
    BadPrompt(&'static str),
}

/// The keys that arrived. `prompt` is the `move-to` line being typed (`m` opens it, Enter sends
/// it, Esc drops it); while it is open, keys go to it.
fn keys(prompt: &mut Option<String>) -> anyhow::Result<Option<Key>> {
    use bus::operator::request_kind;
    use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
    while event::poll(Duration::ZERO)? {
        if let Event::Key(k) = event::read()?
            && k.kind == KeyEventKind::Press
        {
            if let Some(line) = prompt.as_mut() {
                match k.code {
                    KeyCode::Char(c) if c.is_ascii_digit() || " .-+eE".contains(c) => line.push(c),
                    KeyCode::Backspace => {
                        line.pop();
                    }
                    KeyCode::Esc => *prompt = None,
                    KeyCode::Enter => {
                        let key = parse_move_to(line);
                        *prompt = None;
                        return Ok(Some(key));
                    }
                    _ => {}
                }
                continue;
            }
            match k.code {
                KeyCode::Char(' ') => return Ok(Some(Key::Request(request_kind::PAUSE_OR_RESUME))),
                // `law` with args[0] = law_code::NEXT: the next law in the cycle.
                KeyCode::Char('l') => return Ok(Some(Key::Request(request_kind::LAW))),
                KeyCode::Char('m') => *prompt = Some(String::new()),
                KeyCode::Char('q') | KeyCode::Esc => return Ok(Some(Key::Quit("q"))),
                KeyCode::Char('e') => {
                    return Ok(Some(Key::Request(bus::operator::request_kind::ESTOP)));
                }
                KeyCode::Char('r') => {
                    return Ok(Some(Key::Request(bus::operator::request_kind::RESET)));
                }
                KeyCode::Char('c') if k.modifiers.contains(KeyModifiers::CONTROL) => {
                    if std::env::var_os("SCARA_SUPERVISED").is_some() {
                        // Our parent, the launcher, with SIGINT.
                        if let Some(launcher) = rustix::process::getppid() {
                            let signal = rustix::process::Signal::INT;
                            let _ = rustix::process::kill_process(launcher, signal);
                        }
                    }
                    return Ok(Some(Key::Quit("Ctrl-C")));
                }
                _ => {}
            }
        }
    }
    Ok(None)
}

/// "x y" in metres, as typed at the `move-to` prompt.
fn parse_move_to(line: &str) -> Key {
    let words: Vec<&str> = line.split_whitespace().collect();
    match words.as_slice() {
        [x, y] => match (x.parse(), y.parse()) {
            (Ok(x), Ok(y)) => Key::MoveTo([x, y]),
            _ => Key::BadPrompt("move-to: x and y must be numbers of metres, e.g. 0.3 0.2"),
        },
        _ => Key::BadPrompt("move-to: type x and y in metres, e.g. 0.3 0.2"),
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use bus::messages::plant_status;
    use system_config::PlantKind;

    #[test]
    fn the_move_to_prompt_takes_two_numbers_of_metres() {
        assert_eq!(parse_move_to(" 0.3  -0.2 "), Key::MoveTo([0.3, -0.2]));
        assert_eq!(parse_move_to("3e-1 0"), Key::MoveTo([0.3, 0.0]));
        for bad in ["", "0.3", "0.3 0.2 0.1", "0.3 -"] {
            assert!(
                matches!(parse_move_to(bad), Key::BadPrompt(_)),
                "{bad:?} is no target"
            );
        }
    }

    #[test]
    fn the_status_bits_are_read_each_to_its_field() {
        let bits = plant_status::HOLDING
            | plant_status::FAULT
            | plant_status::CAUSE_LINK_LOSS
            | plant_status::CAUSE_COMMAND_TIMEOUT;
        let s = StatusSeen::read(bits);
        assert!(s.holding && s.fault && !s.final_sample && !s.not_enabled);
        assert_eq!(
            s.causes().collect::<Vec<_>>(),
            ["link loss", "command timeout"]
        );
        let s = StatusSeen::read(plant_status::FINAL | plant_status::NOT_ENABLED);
        assert!(s.final_sample && s.not_enabled && !s.holding && !s.fault);
        assert_eq!(s.causes().count(), 0);
        // Bits above the causes (none defined) are no cause.
        assert_eq!(StatusSeen::read(1 << 20).causes().count(), 0);
    }

    #[test]
    fn the_plant_view_changes_with_the_fault_not_with_holding_or_the_final_sample() {
        let mut view = PlantView::default();
        assert!(!view.update(PlantKind::Sim, StatusSeen::read(0), None));
        assert_eq!(view.line, "plant: simulated arm");
        let holding = plant_status::HOLDING | plant_status::FINAL;
        assert!(!view.update(PlantKind::Sim, StatusSeen::read(holding), None));
        let fault = plant_status::FAULT | plant_status::CAUSE_POSITION_LIMIT;
        assert!(view.update(PlantKind::Sim, StatusSeen::read(fault), None));
        assert!(view.fault);
        assert_eq!(view.line, "PLANT FAULT: position limit");
        assert!(!view.update(
            PlantKind::Sim,
            StatusSeen::read(fault | plant_status::HOLDING),
            None
        ));
        assert!(view.update(
            PlantKind::Bridge,
            StatusSeen::read(plant_status::NOT_ENABLED),
            None
        ));
        assert_eq!(view.line, "plant: bridge · not enabled");
    }
}
