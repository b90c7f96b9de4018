//! `scara plant open-loop`.

use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, Subcommand};

use scara::config::{self, Overrides};
use scara::{offline, open_loop};

/// Subcommands of `scara plant`.
#[derive(Subcommand)]
pub enum PlantCommand {
    /// The plant's response to a voltage sequence (CSV in, CSV out).
    OpenLoop(OpenLoopArgs),
}

/// Arguments of `scara plant open-loop`.
#[derive(Args)]
pub struct OpenLoopArgs {
    /// Configuration file (its `[plant.sim]`, `[arm]` and the path's start are used).
    #[arg(long)]
    config: PathBuf,
    /// Voltage sequence: header `t,u1,u2`, one row per tick.
    #[arg(long, value_name = "U.csv")]
    input: PathBuf,
    /// Output file (default: standard output): header `t,q1,q2,qd1,qd2`.
    #[arg(long, value_name = "X.csv")]
    out: Option<PathBuf>,
    /// Payload at the tip (kg).
    #[arg(long, value_name = "M")]
    payload_kg: Option<f64>,
}

pub fn run(cmd: &PlantCommand) -> anyhow::Result<ExitCode> {
    let PlantCommand::OpenLoop(a) = cmd;
    let loaded = config::load(
        &a.config,
        &Overrides {
            payload_kg: a.payload_kg,
            ..Overrides::default()
        },
    )?;
    let period_s = loaded.config.system.tick_period_s;
    let file = File::open(&a.input).with_context(|| format!("{}", a.input.display()))?;
    let inputs = open_loop::read_input(BufReader::new(file), period_s)
        .with_context(|| format!("{}", a.input.display()))?;
    let mut plant = offline::OfflineSet::new(&loaded.config)?.plant;
    match &a.out {
        Some(path) => {
            let file = File::create(path).with_context(|| format!("{}", path.display()))?;
            let mut out = BufWriter::new(file);
            open_loop::run(&mut plant, &inputs, period_s, &mut out)?;
            out.flush()?;
        }
        None => {
            let stdout = std::io::stdout();
            let mut out = BufWriter::new(stdout.lock());
            open_loop::run(&mut plant, &inputs, period_s, &mut out)?;
            out.flush()?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
