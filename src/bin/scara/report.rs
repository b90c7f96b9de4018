//! `scara report`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use scara::{report, run_dir};

/// Arguments of `scara report`.
#[derive(Args)]
pub struct ReportArgs {
    /// Run directories (written by `simulate --out`).
    #[arg(required = true, value_name = "DIR")]
    runs: Vec<PathBuf>,
    /// Where to write the PNG plots.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

pub fn report(a: &ReportArgs) -> anyhow::Result<ExitCode> {
    let runs = a
        .runs
        .iter()
        .map(|dir| run_dir::read(dir))
        .collect::<Result<Vec<_>, _>>()?;
    for path in report::write_plots(&runs, &a.out)? {
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
