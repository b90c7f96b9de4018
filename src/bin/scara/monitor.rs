//! `scara monitor`: watch a running set live.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use scara::process::monitor::{self, MonitorOptions};

/// Arguments of `scara monitor`.
#[derive(Args)]
pub struct MonitorArgs {
    /// The set's configuration (default: read from the running set, else the embedded default).
    #[arg(long, conflicts_with = "system")]
    config: Option<PathBuf>,
    /// The system name of the set to attach to.
    #[arg(long, value_name = "NAME", value_parser = super::args::system_name)]
    system: Option<String>,
    /// One line per second instead of the terminal UI (automatic when stdout is not a terminal).
    #[arg(long)]
    headless: bool,
    /// One JSON object per line (implies --headless).
    #[arg(long)]
    json: bool,
    /// Record every channel to an MCAP file.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
    /// Keep watching after the run ends, for the next one.
    #[arg(long)]
    follow: bool,
    /// Stop after this long (s, at most a week).
    #[arg(long, value_name = "S", value_parser = super::args::duration_s)]
    duration: Option<f64>,
    /// Print no final table (for `scara launch`, which prints the run's summary itself).
    #[arg(long, hide = true)]
    no_final_table: bool,
}

pub fn monitor(a: &MonitorArgs) -> anyhow::Result<ExitCode> {
    if std::env::var_os("SCARA_SUPERVISED").is_some() {
        bus::stop::terminate_with_parent();
    }
    monitor::run(&MonitorOptions {
        config: a.config.clone(),
        system: a.system.clone(),
        headless: a.headless,
        json: a.json,
        record: a.record.clone(),
        follow: a.follow,
        duration_s: a.duration,
        no_final_table: a.no_final_table,
    })?;
    Ok(ExitCode::SUCCESS)
}
