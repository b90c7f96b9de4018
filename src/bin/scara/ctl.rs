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
}

impl CtlRequest {
    fn kind(self) -> u32 {
        match self {
            Self::Estop => request_kind::ESTOP,
            Self::Reset => request_kind::RESET,
        }
    }
}

pub fn ctl(a: &CtlArgs) -> anyhow::Result<ExitCode> {
    let bus = Bus::join(&a.system, &format!("ctl-{}", std::process::id()))?;
    let mut client = OperatorClient::new(&bus)?;
    let kind = a.request.kind();
    let name = request_kind::name(kind);
    match client.ask(kind, [0.0; 4], Duration::from_secs_f64(a.wait)) {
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
