//! `scara device-emulator`: a servo-controller board in software, for the hardware bridge.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use scara::process::emulator::{self, EmulatorOptions};

/// Arguments of `scara device-emulator`.
#[derive(Args)]
pub struct EmulatorArgs {
    /// The configuration ([plant.bridge] for the protocol and faults, [plant.sim] for the model).
    #[arg(long)]
    config: PathBuf,
    /// Listen address (default: plant.bridge.device_addr); a port other than 0, for the bridge
    /// sends there.
    #[arg(long, value_name = "ADDR", value_parser = super::args::socket_addr)]
    listen: Option<String>,
    /// Where to send state datagrams (default: plant.bridge.bind_addr); a port other than 0.
    #[arg(long, value_name = "ADDR", value_parser = super::args::socket_addr)]
    peer: Option<String>,
    /// Share of state datagrams not sent (%).
    #[arg(long, value_name = "P")]
    loss_percent: Option<f64>,
    /// Drop every state datagram from this tick on, for --loss-burst-ticks ticks; TICK counts
    /// from the drive's first enable (0 = the first state with the drive enabled, about the
    /// start of the bridge's run), unlike --stuck-from.
    #[arg(long, value_name = "TICK", requires = "loss_burst_ticks")]
    loss_burst_at: Option<u64>,
    /// Length of the burst of --loss-burst-at.
    #[arg(long, value_name = "N", requires = "loss_burst_at")]
    loss_burst_ticks: Option<u64>,
    /// Open the board's emergency-stop input at this tick, momentarily (counted from the drive's
    /// first enable, as --loss-burst-at): the board faults with EMERGENCY_STOP until a reset.
    #[arg(long, value_name = "TICK")]
    estop_at: Option<u64>,
    /// Share of state datagrams with a flipped byte (%).
    #[arg(long, value_name = "P")]
    corrupt_percent: Option<f64>,
    /// Send every state datagram this late (µs, at most 1 s).
    #[arg(long, value_name = "US",
          value_parser = clap::value_parser!(u64).range(0..=hardware_bridge::config::MAX_EMULATOR_DELAY_US))]
    delay_us: Option<u64>,
    /// Freeze this axis's encoder (1 or 2) from --stuck-from on.
    #[arg(long, value_name = "AXIS", requires = "stuck_from")]
    stuck_encoder: Option<u8>,
    /// The tick the encoder freezes at; TICK counts from the emulator's start (0 = its first
    /// state datagram, enabled or not, a bridge listening or not), unlike --loss-burst-at.
    #[arg(long, value_name = "TICK", requires = "stuck_encoder")]
    stuck_from: Option<u64>,
    /// Seed of the fault injection.
    #[arg(long)]
    seed: Option<u64>,
    /// Stop after this long (s, at most a week).
    #[arg(long, value_name = "S", value_parser = super::args::duration_s)]
    duration: Option<f64>,
}

pub fn device_emulator(a: &EmulatorArgs) -> anyhow::Result<ExitCode> {
    if let Some(axis) = a.stuck_encoder
        && !(1..=2).contains(&axis)
    {
        anyhow::bail!("--stuck-encoder must be 1 or 2 (got {axis})");
    }
    for (flag, v) in [
        ("--loss-percent", a.loss_percent),
        ("--corrupt-percent", a.corrupt_percent),
    ] {
        if let Some(v) = v
            && !(0.0..=100.0).contains(&v)
        {
            anyhow::bail!("{flag} must lie in [0, 100] (got {v})");
        }
    }
    emulator::run(
        &a.config,
        &EmulatorOptions {
            listen: a.listen.clone(),
            peer: a.peer.clone(),
            loss_percent: a.loss_percent,
            loss_burst: a.loss_burst_at.zip(a.loss_burst_ticks),
            estop_at: a.estop_at,
            corrupt_percent: a.corrupt_percent,
            delay_us: a.delay_us,
            stuck_encoder: a.stuck_encoder.zip(a.stuck_from),
            seed: a.seed,
            duration_s: a.duration,
        },
    )?;
    Ok(ExitCode::SUCCESS)
}
