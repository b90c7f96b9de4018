//! `scara simulate` and `scara compare`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use scara::config::{self, Overrides};
use scara::{offline, run_dir, table};

/// Arguments of `scara simulate`.
#[derive(Args)]
pub struct SimulateArgs {
    /// Configuration file (default: the embedded paper fuzzy-SMC configuration).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Write the per-tick trace, metrics, run description and effective config into DIR.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Payload at the tip of the simulated arm (kg); overrides `plant.sim.payload_kg`.
    #[arg(long, value_name = "M")]
    payload_kg: Option<f64>,
    /// Print the metrics as one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Switch the law at tick TICK to LAW (fsmc, smc-two-dead-zones or pd), bumpless, as `scara
    /// ctl law` does on the running set; repeat for several switches.
    #[arg(long, value_name = "TICK:LAW", value_parser = law_switch)]
    switch_law: Vec<offline::LawSwitchAt>,
}

/// `TICK:LAW` of `--switch-law`.
fn law_switch(s: &str) -> Result<offline::LawSwitchAt, String> {
    let (tick, law) = s
        .split_once(':')
        .ok_or_else(|| format!("`{s}`: expected TICK:LAW, e.g. 2000:smc-two-dead-zones"))?;
    let tick = tick
        .parse()
        .map_err(|_| format!("`{tick}` is not a tick (a whole number from 0)"))?;
    let to = controller::Law::ALL
        .into_iter()
        .find(|l| l.name() == law)
        .ok_or_else(|| format!("unknown law `{law}`: expected fsmc, smc-two-dead-zones or pd"))?;
    Ok(offline::LawSwitchAt { tick, to })
}

/// Arguments of `scara compare`.
#[derive(Args)]
pub struct CompareArgs {
    /// Configuration files, one column each.
    #[arg(required = true, value_name = "FILE")]
    files: Vec<PathBuf>,
    /// Payload at the tip for every case (kg).
    #[arg(long, value_name = "M")]
    payload_kg: Option<f64>,
    /// Print a JSON array (one object per case, as `simulate --json`) instead of a table.
    #[arg(long)]
    json: bool,
    /// One row per file (its law, sensor and estimator, then per axis RMS e, high-pass u, TV u
    /// and the dead-zone share), as a Markdown table: for comparing many files.
    #[arg(long, conflicts_with = "json")]
    rows: bool,
}

pub fn simulate(a: &SimulateArgs) -> anyhow::Result<ExitCode> {
    let overrides = Overrides {
        payload_kg: a.payload_kg,
        ..Overrides::default()
    };
    let loaded = config::load_or_default(a.config.as_deref(), &overrides)?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let mut switches = a.switch_law.clone();
    switches.sort_by_key(|s| s.tick);
    let run = offline::simulate_switching(&loaded.config, &switches)?;
    let mut info = run_dir::RunInfo::new(&loaded, "simulate", &run.trace);
    for s in &switches {
        info.label.push_str(&format!(" -> {} @{}", s.to, s.tick));
    }
    if let Some(dir) = &a.out {
        run_dir::write(dir, &loaded, &info, &run.trace, &run.metrics)
            .with_context(|| format!("writing the run to {}", dir.display()))?;
    }
    if a.json {
        println!("{}", table::summary_json(&info, &run)?);
    } else {
        print!("{}", table::run_header(&info, &run.trace));
        print!(
            "{}",
            table::metrics_table(&[(info.label.as_str(), &run.metrics)])
        );
        if let Some(dir) = &a.out {
            println!("wrote {}", dir.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub fn compare(a: &CompareArgs) -> anyhow::Result<ExitCode> {
    let overrides = Overrides {
        payload_kg: a.payload_kg,
        ..Overrides::default()
    };
    let mut cases = Vec::new();
    let mut configs = Vec::new();
    for file in &a.files {
        let loaded = config::load(file, &overrides)?;
        for w in &loaded.warnings {
            eprintln!("warning: {w}");
        }
        let run = offline::simulate(&loaded.config)?;
        let info = run_dir::RunInfo::new(&loaded, "simulate", &run.trace);
        cases.push((info, run));
        configs.push(loaded.config);
    }
    if a.rows {
        let rows: Vec<table::CaseRow<'_>> = cases
            .iter()
            .zip(&configs)
            .map(|((info, run), cfg)| table::CaseRow {
                label: &info.label,
                law: &info.law,
                encoder_counts_per_rev: cfg
                    .plant
                    .sim()
                    .ok()
                    .map(|s| s.non_ideal.encoder_counts_per_rev),
                estimator: cfg.controller.estimator.kind.name(),
                metrics: &run.metrics,
            })
            .collect();
        print!("{}", table::rows_table(&rows));
    } else if a.json {
        let objects: Vec<String> = cases
            .iter()
            .map(|(info, run)| table::summary_json(info, run))
            .collect::<Result<_, _>>()?;
        println!("[{}]", objects.join(","));
    } else {
        let columns: Vec<(&str, &monitor::RunMetrics)> = cases
            .iter()
            .map(|(info, run)| (info.label.as_str(), &run.metrics))
            .collect();
        print!("{}", table::metrics_table(&columns));
    }
    Ok(ExitCode::SUCCESS)
}
