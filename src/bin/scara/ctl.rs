//! `scara ctl --system NAME <request>`: an operator's request to the running set over its
//! operator service (`bus::operator`). Prints the answer; exit code 0 when accepted, 1 when
//! refused or unanswered, with the reason.

use std::process::ExitCode;
use std::time::Duration;

use clap::{Args, Subcommand};

use bus::Bus;
use bus::messages::Role;
use bus::operator::{OperatorClient, request_kind};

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
#[derive(Subcommand, Clone, Copy)]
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
    fn kind(self) -> u32 {
        match self {
            Self::Estop => request_kind::ESTOP,
            Self::Reset => request_kind::RESET,
            Self::Pause => request_kind::PAUSE,
            Self::Resume => request_kind::RESUME,
            Self::MoveTo { .. } => request_kind::MOVE_TO,
            Self::Law { .. } => request_kind::LAW,
        }
    }

    /// The request's arguments (`bus::operator::request_kind`); NaN for an option not given.
    fn args(self) -> [f64; 4] {
        match self {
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

pub fn ctl(a: &CtlArgs) -> anyhow::Result<ExitCode> {
    let bus = Bus::join(&a.system, &format!("ctl-{}", std::process::id()))?;
    let mut client = OperatorClient::new(&bus)?;
    let kind = a.request.kind();
    let name = request_kind::name(kind);
    match client.ask(kind, a.request.args(), Duration::from_secs_f64(a.wait)) {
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
