//! `scara reset --system NAME`: the operator's explicit reset of a latched plant or bridge fault.
//! It waits for the plant side to say whether the fault cleared.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Args;

use bus::Bus;
use bus::messages::{Control, Health, LAYOUT_VERSION, LifeState, Role, control_request};

/// Arguments of `scara reset`.
#[derive(Args)]
pub struct ResetArgs {
    /// The system name of the set.
    #[arg(long, value_name = "NAME", default_value = "scara",
          value_parser = super::args::system_name)]
    system: String,
    /// How long to wait for the plant side to come back (s, 0 to 600).
    #[arg(long, default_value_t = 2.0, value_parser = super::args::wait_s)]
    wait: f64,
}

pub fn reset(a: &ResetArgs) -> anyhow::Result<ExitCode> {
    let bus = Bus::join(&a.system, &format!("reset-{}", std::process::id()))?;
    let health = bus.subscriber::<Health>(256)?;
    let control = bus.publisher::<Control>()?;
    let now = bus::clock::monotonic_ns();
    control
        .send(Control {
            layout_version: LAYOUT_VERSION,
            request: control_request::RESET_FAULT,
            seq: now,
            t_ns: now,
        })
        .map_err(|e| anyhow::anyhow!("sending the reset: {e}"))?;
    // The publisher stays alive while we wait: its sample is readable only as long as it is.
    let deadline = Instant::now() + Duration::from_secs_f64(a.wait);
    let mut last = None;
    while Instant::now() < deadline {
        while let Some(h) = health.receive().map_err(|e| anyhow::anyhow!("{e}"))? {
            if h.layout_version == LAYOUT_VERSION && h.role == Role::Plant as u32 && h.t_ns > now {
                last = LifeState::from_code(h.state);
            }
        }
        if last == Some(LifeState::Running) {
            println!("reset: the plant of system {} is running again", a.system);
            return Ok(ExitCode::SUCCESS);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    match last {
        Some(LifeState::Faulted) => {
            eprintln!(
                "error: the plant of system {} is still faulted: the cause persists (see its log)",
                a.system
            );
            Ok(ExitCode::FAILURE)
        }
        Some(s) => {
            println!(
                "reset sent; the plant of system {} is {}",
                a.system,
                s.name()
            );
            Ok(ExitCode::SUCCESS)
        }
        None => {
            eprintln!("error: no plant of system {} answered", a.system);
            Ok(ExitCode::FAILURE)
        }
    }
}
