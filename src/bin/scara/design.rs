//! `scara design` (placeholder while the work is under way; replaced before it is committed).

use std::process::ExitCode;

use clap::Args;

/// Arguments of `scara design`.
#[derive(Args)]
pub struct DesignArgs {}

pub fn design(_a: &DesignArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not yet")
}
