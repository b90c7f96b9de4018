//! `scara planner|controller|plant`: one process of the set, as the launcher starts it (or as a
//! user starts it by hand, one terminal each).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use scara::process::{self, planner::RunLength};

/// Arguments every process takes.
#[derive(Args)]
pub struct ProcessArgs {
    /// Configuration file (default: the embedded paper fuzzy-SMC configuration).
    #[arg(long)]
    pub config: Option<PathBuf>,
}

/// Arguments of the planner process.
#[derive(Args)]
pub struct PlannerArgs {
    #[command(flatten)]
    common: ProcessArgs,
    /// Run the path back and forth this many times (1 to 100 000).
    #[arg(long,
          value_parser = clap::value_parser!(u32).range(1..=super::args::MAX_CYCLES))]
    cycles: Option<u32>,
    /// Run exactly this many ticks (holding at the end of the path); at least 1.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    ticks: Option<u64>,
    /// Hold the start and wait for the operator's requests until stopped.
    #[arg(long, conflicts_with_all = ["cycles", "ticks"])]
    idle: bool,
}

fn supervised() {
    if std::env::var_os("SCARA_SUPERVISED").is_some() {
        bus::stop::terminate_with_parent();
    }
}

pub fn planner(a: &PlannerArgs) -> anyhow::Result<ExitCode> {
    supervised();
    process::planner::run(
        a.common.config.as_deref(),
        RunLength {
            cycles: a.cycles,
            ticks: a.ticks,
            idle: a.idle,
        },
    )?;
    Ok(ExitCode::SUCCESS)
}

/// Arguments of the controller process.
#[derive(Args)]
pub struct ControllerArgs {
    #[command(flatten)]
    common: ProcessArgs,
    /// Run the excitation of `[identify]` in the control law's place (as `scara identify` starts
    /// it): each joint state answered with the exciter's voltages, the references not followed.
    #[arg(long)]
    excite: bool,
}

pub fn controller(a: &ControllerArgs) -> anyhow::Result<ExitCode> {
    supervised();
    if a.excite {
        process::exciter::run(a.common.config.as_deref())?;
    } else {
        process::controller::run(a.common.config.as_deref())?;
    }
    Ok(ExitCode::SUCCESS)
}

/// The plant side of the set: the simulated arm, or the hardware bridge, as `[plant] kind` says.
pub fn plant(a: &ProcessArgs) -> anyhow::Result<ExitCode> {
    supervised();
    let kind = scara::config::load_or_default(a.config.as_deref(), &Default::default())?
        .config
        .plant
        .kind;
    match kind {
        scara::config::PlantKind::Sim => process::plant::run(a.config.as_deref())?,
        scara::config::PlantKind::Bridge => process::bridge::run(a.config.as_deref())?,
    }
    Ok(ExitCode::SUCCESS)
}
