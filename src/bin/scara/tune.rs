//! `scara tune` (placeholder while the work is under way; replaced before it is committed).

use std::process::ExitCode;

use clap::Args;

/// Arguments of `scara tune`.
#[derive(Args)]
pub struct TuneArgs {}

pub fn tune(_a: &TuneArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not yet")
}
