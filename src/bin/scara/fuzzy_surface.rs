//! `scara fuzzy-surface`: the normalised fuzzy output y (before K3) on a grid.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::bail;
use clap::Args;

use controller::FuzzyEngine;
use scara::config::{self, Overrides};

/// Arguments of `scara fuzzy-surface`.
#[derive(Args)]
pub struct FuzzySurfaceArgs {
    /// Configuration file.
    #[arg(long)]
    config: PathBuf,
    /// Axis (1 or 2).
    #[arg(long)]
    axis: usize,
    /// Points per input over [-1, 1], 2 to 1001 (at most a million rows).
    #[arg(long, default_value_t = 21,
          value_parser = clap::value_parser!(u32).range(2..=1001))]
    grid: u32,
}

pub fn fuzzy_surface(a: &FuzzySurfaceArgs) -> anyhow::Result<ExitCode> {
    if !(1..=2).contains(&a.axis) {
        bail!("--axis must be 1 or 2 (got {})", a.axis);
    }
    let loaded = config::load(&a.config, &Overrides::default())?;
    let engine = FuzzyEngine::from_config(loaded.config.controller.rule_base_for_axis(a.axis - 1))
        .map_err(|e| e.within("controller.fuzzy_rule_base"))?;
    if engine.input_count() != 2 {
        bail!(
            "the fuzzy surface needs a rule base with 2 inputs (s_f, sdot_f); this one has {}",
            engine.input_count()
        );
    }
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    writeln!(out, "s_f,sdot_f,y")?;
    let at = |i: u32| -1.0 + 2.0 * f64::from(i) / f64::from(a.grid - 1);
    for i in 0..a.grid {
        for j in 0..a.grid {
            let (s_f, sdot_f) = (at(i), at(j));
            writeln!(out, "{s_f},{sdot_f},{}", engine.infer(&[s_f, sdot_f]))?;
        }
    }
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}
