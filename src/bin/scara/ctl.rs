//! `scara ctl --system NAME <request>`: an operator's request to the running set over its
//! operator service (`bus::operator`). Prints the answer; exit code 0 when accepted, 1 when
//! refused or unanswered, with the reason. A request with a file (`run JOB.toml`) checks the
//! file's own rules here first, naming the file and the key, and sends its bytes beside the
//! request (`bus::operator_files`); the set checks it again against its arm.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use clap::{Args, Subcommand};

use bus::Bus;
use bus::messages::Role;
use bus::operator::{OperatorClient, request_kind};
use bus::operator_files::{FileSender, MAX_FILE_BYTES};

/// Arguments of `scara ctl`.
#[derive(Args)]
pub struct CtlArgs {
    /// The system name of the set.
    #[arg(long, value_name = "NAME", default_value = "scara",
          value_parser = super::args::system_name)]
    system: String,
    /// How long to wait for the answer (s, 0 to 600).
    #[arg(long, default_value_t = 2.0, value_parser = super::args::wait_s)]
    wait: f64,
    #[command(subcommand)]
    request: CtlRequest,
}

/// The requests.
#[derive(Subcommand, Clone)]
pub enum CtlRequest {
    /// Emergency stop: zero volts at the plant side from the next tick, latched until `reset`.
    Estop,
    /// Release the e-stop and clear a latched fault (as `scara reset`).
    Reset,
    /// A controlled stop on the path, at the hold deceleration.
    Pause,
    /// Continue the paused path from where the reference stopped, re-timed.
    Resume,
    /// A straight line from the reference at rest to X Y (m), timed by the speed limit (or
    /// `--duration`).
    MoveTo {
        /// x of the target, metres in the base frame.
        #[arg(allow_negative_numbers = true)]
        x: f64,
        /// y of the target, metres.
        #[arg(allow_negative_numbers = true)]
        y: f64,
        /// The move's duration (s); otherwise timed by the tip's speed and acceleration limits.
        #[arg(long, conflicts_with = "max_velocity")]
        duration: Option<f64>,
        /// The tip's speed limit for this move (m/s); otherwise the set's default.
        #[arg(long)]
        max_velocity: Option<f64>,
    },
    /// Run a job of lines and arcs (a job file, or a configuration with a `[job]` table), checked
    /// whole before anything moves; the arm must rest where the job starts.
    Run {
        /// The job file (TOML).
        file: PathBuf,
    },
    /// Load new gains for the running law, bumpless: a file of `[controller]` gain tables
    /// (`axis1`, `axis2`, `hierarchy`, `fuzzy_rule_base`) laid over the set's configuration,
    /// refused unless `scara check`'s rules pass.
    Gains {
        /// The gains file (TOML).
        file: PathBuf,
    },
    /// Switch the control law on the running arm, bumpless.
    Law {
        /// `fsmc`, `smc-two-dead-zones`, `pd`, or `next`.
        #[arg(value_parser = law_code)]
        name: f64,
    },
}

/// A law's name to its [`bus::operator::law_code`].
fn law_code(name: &str) -> Result<f64, String> {
    use bus::operator::law_code as c;
    match name {
        "fsmc" => Ok(c::FSMC),
        "smc-two-dead-zones" => Ok(c::SMC_TWO_DEAD_ZONES),
        "pd" => Ok(c::PD),
        "next" => Ok(c::NEXT),
        _ => Err(format!(
            "unknown law `{name}`: expected fsmc, smc-two-dead-zones, pd or next"
        )),
    }
}

impl CtlRequest {
    fn kind(&self) -> u32 {
        match self {
            Self::Estop => request_kind::ESTOP,
            Self::Reset => request_kind::RESET,
            Self::Pause => request_kind::PAUSE,
            Self::Resume => request_kind::RESUME,
            Self::MoveTo { .. } => request_kind::MOVE_TO,
            Self::Law { .. } => request_kind::LAW,
            Self::Run { .. } => request_kind::RUN,
            Self::Gains { .. } => request_kind::GAINS,
        }
    }

    /// The file that goes with the request, read and checked, if it has one.
    /// Its own rules are checked here (the set checks the rest).
    fn file(&self) -> anyhow::Result<Option<Vec<u8>>> {
        let (Self::Run { file } | Self::Gains { file }) = self else {
            return Ok(None);
        };
        let bytes = read_request_file(file)?;
        let text = std::str::from_utf8(&bytes)
            .map_err(|_| anyhow::anyhow!("{}: is not UTF-8 text", file.display()))?;
        let checked = match self {
            Self::Run { .. } => system_config::job_from_toml(text).map(|_| ()),
            _ => system_config::gains_table(text).map(|_| ()),
        };
        checked.map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
        Ok(Some(bytes))
    }

    /// The request's arguments (`bus::operator::request_kind`); NaN for an option not given.
    fn args(&self) -> [f64; 4] {
        match *self {
            Self::MoveTo {
                x,
                y,
                duration,
                max_velocity,
            } => [
                x,
                y,
                duration.unwrap_or(f64::NAN),
                max_velocity.unwrap_or(f64::NAN),
            ],
            Self::Law { name } => [name, 0.0, 0.0, 0.0],
            _ => [0.0; 4],
        }
    }
}

/// A request's file, whole, at most [`MAX_FILE_BYTES`]; the error names it.
fn read_request_file(path: &Path) -> anyhow::Result<Vec<u8>> {
    let bytes =
        std::fs::read(path).map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", path.display()))?;
    if bytes.len() > MAX_FILE_BYTES {
        anyhow::bail!(
            "{}: {} bytes, more than the {MAX_FILE_BYTES} a request's file may have",
            path.display(),
            bytes.len()
        );
    }
    Ok(bytes)
}

pub fn ctl(a: &CtlArgs) -> anyhow::Result<ExitCode> {
    let kind = a.request.kind();
    let name = request_kind::name(kind);
    let file = match a.request.file() {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {name}: {e:#}");
            return Ok(ExitCode::FAILURE);
        }
    };
    let bus = Bus::join(&a.system, &format!("ctl-{}", std::process::id()))?;
    let mut client = OperatorClient::new(&bus)?;
    // Kept until the answer came: the set reads the file from the sender's memory.
    let mut _sender = None;
    let args = match &file {
        Some(bytes) => {
            let sender = FileSender::new(&bus)?;
            let args = sender.send(kind, bytes)?;
            _sender = Some(sender);
            args
        }
        None => a.request.args(),
    };
    match client.ask(kind, args, Duration::from_secs_f64(a.wait)) {
        Ok(answer) => {
            let who = Role::from_code(answer.role).map_or("?", Role::name);
            let line = format!(
                "{name}: {} by the {who} of system {} at tick {}: {}",
                if answer.accepted() {
                    "accepted"
                } else {
                    "refused"
                },
                a.system,
                answer.tick,
                answer.reason_text()
            );
            if answer.accepted() {
                println!("{line}");
                Ok(ExitCode::SUCCESS)
            } else {
                eprintln!("error: {line}");
                Ok(ExitCode::FAILURE)
            }
        }
        Err(e) => {
            eprintln!("error: {name} to system {}: {e}", a.system);
            Ok(ExitCode::FAILURE)
        }
    }
}
