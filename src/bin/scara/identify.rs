//! `scara identify` (placeholder while the work is under way; replaced before it is committed).

use std::process::ExitCode;

use clap::Args;

/// Arguments of `scara identify`.
#[derive(Args)]
pub struct IdentifyArgs {}

pub fn identify(_a: &IdentifyArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not yet")
}
