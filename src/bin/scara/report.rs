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
    /// Plot from this time on (s): a close look at part of the run (a law switch, say).
    #[arg(long, value_name = "S")]
    from_s: Option<f64>,
    /// Plot up to this time (s).
    #[arg(long, value_name = "S")]
    to_s: Option<f64>,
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
    let (from_s, to_s) = (
        a.from_s.unwrap_or(f64::NEG_INFINITY),
        a.to_s.unwrap_or(f64::INFINITY),
    );
    if from_s.is_nan() || to_s.is_nan() || from_s >= to_s {
        anyhow::bail!("--from-s must be before --to-s (got {from_s} and {to_s})");
    }
    for run in &mut runs {
        run.trace
            .records
            .retain(|r| (from_s..=to_s).contains(&r.t_s));
    }
    for path in report::write_plots(&runs, &a.out)? {
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
