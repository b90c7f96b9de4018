//! `scara launch`: the process set on the configured cores, supervised, with its summary.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use scara::config::{self, Overrides};
use std::io::IsTerminal;

use scara::launch::{self, LaunchOptions, MonitorMode};

/// Arguments of `scara launch`.
#[derive(Args)]
pub struct LaunchArgs {
    /// Configuration file (default: the embedded paper fuzzy-SMC configuration on the simulated arm).
    #[arg(value_name = "FILE")]
    config: Option<PathBuf>,
    /// `realtime` (wall clock, the default of the configuration) or `lockstep` (deterministic).
    #[arg(long, value_parser = parse_mode)]
    mode: Option<bus::Mode>,
    /// Run this long (s, at most a week): the path, then held at its end.
    #[arg(long, value_name = "S", value_parser = super::args::duration_s, conflicts_with = "cycles")]
    duration: Option<f64>,
    /// Run the path back and forth N times (1 to 100 000).
    #[arg(long, value_name = "N",
          value_parser = clap::value_parser!(u32).range(1..=super::args::MAX_CYCLES))]
    cycles: Option<u32>,
    /// System name (prefix of every bus service), to run beside another set.
    #[arg(long, value_name = "NAME", value_parser = super::args::system_name)]
    system: Option<String>,
    /// Write the per-tick trace, metrics, loop timing and summary into DIR.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
    /// Do not start the monitor.
    #[arg(long)]
    no_monitor: bool,
    /// Have the monitor record every channel to an MCAP file.
    #[arg(long, value_name = "FILE", conflicts_with = "no_monitor")]
    record: Option<PathBuf>,
    /// Bring the set up holding its start, waiting for `scara ctl` requests, until SIGTERM or
    /// Ctrl-C (realtime only).
    #[arg(long, conflicts_with_all = ["duration", "cycles"])]
    idle: bool,
}

pub(crate) fn parse_mode(s: &str) -> Result<bus::Mode, String> {
    match s {
        "realtime" => Ok(bus::Mode::Realtime),
        "lockstep" => Ok(bus::Mode::Lockstep),
        other => Err(format!("`{other}` is not a mode: use realtime or lockstep")),
    }
}

pub fn launch(a: &LaunchArgs) -> anyhow::Result<ExitCode> {
    let overrides = Overrides {
        system_name: a.system.clone(),
        mode: a.mode,
        ..Overrides::default()
    };
    let loaded = config::load_or_default(a.config.as_deref(), &overrides)?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let outcome = launch::launch(
        loaded,
        &LaunchOptions {
            cycles: a.cycles,
            duration_s: a.duration,
            monitor: if a.no_monitor {
                MonitorMode::Off
            } else if std::io::stdout().is_terminal() && !a.json {
                MonitorMode::Terminal
            } else {
                MonitorMode::Headless
            },
            record: a.record.clone(),
            out: a.out.clone(),
            idle: a.idle,
            excite: false,
        },
    )?;
    if let Some(dir) = &a.out {
        launch::write_run(dir, &outcome)?;
    }
    if a.json {
        println!("{}", serde_json::to_string(&outcome.summary)?);
    } else {
        print!("{}", outcome.summary.render());
        if let Some(dir) = &a.out {
            println!("wrote {}", dir.display());
        }
    }
    let s = &outcome.summary;
    if let Some(f) = &s.failure {
        eprintln!("error: {f}");
    }
    if let Some(f) = &s.fault {
        eprintln!(
            "scara launch: the plant side latched a fault: {}",
            f.describe()
        );
    }
    let code = s.outcome.exit_code();
    if code != 0 {
        eprintln!("scara launch: {}: exit code {code}", s.outcome.name());
    }
    Ok(ExitCode::from(code))
}
