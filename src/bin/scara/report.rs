//! `scara report`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use scara::{recording, report};

/// Arguments of `scara report`.
#[derive(Args)]
pub struct ReportArgs {
    /// Run directories (written by `simulate --out` or `launch --out`) or MCAP recordings (written
    /// by the monitor), in any mix.
    #[arg(required = true, value_name = "DIR_OR_FILE")]
    runs: Vec<PathBuf>,
    /// Where to write the PNG plots.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

pub fn report(a: &ReportArgs) -> anyhow::Result<ExitCode> {
    let mut runs = Vec::with_capacity(a.runs.len());
    for path in &a.runs {
        runs.push(report::read_run(path)?);
        if recording::is_recording(path)
            && let Some(stats) = recording::read_stats(path)?
        {
            for channel in recording::Channel::ALL {
                let missed = stats.of(channel).missed;
                if missed > 0 {
                    eprintln!(
                        "note: {}: the recorder missed {missed} messages on {}",
                        path.display(),
                        channel.topic()
                    );
                }
            }
        }
    }
    for path in report::write_plots(&runs, &a.out)? {
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
