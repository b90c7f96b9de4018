//! `scara reset --system NAME`: the operator's explicit reset of a latched plant or bridge fault.

use std::process::ExitCode;

use clap::Args;

use bus::Bus;
use bus::messages::{Control, LAYOUT_VERSION, control_request};

/// Arguments of `scara reset`.
#[derive(Args)]
pub struct ResetArgs {
    /// The system name of the set.
    #[arg(long, value_name = "NAME", default_value = "scara")]
    system: String,
}

pub fn reset(a: &ResetArgs) -> anyhow::Result<ExitCode> {
    let bus = Bus::join(&a.system, &format!("reset-{}", std::process::id()))?;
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
    println!("reset sent to system {}", a.system);
    Ok(ExitCode::SUCCESS)
}
