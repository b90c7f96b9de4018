//! `scara bench`: its flags, parsed into the option structs of the `bench` crate, which runs
//! the benchmarks (the offline composition and the controller step, the process set in realtime,
//! through the hardware bridge, over a long run, and under a flood of operator requests).

use std::process::ExitCode;

use clap::{Args, Subcommand};

use bench::{BridgeOptions, OfflineOptions, RealtimeOptions, SoakOptions};

/// Subcommands of `scara bench`.
#[derive(Subcommand)]
pub enum BenchCommand {
    /// The offline run, the controller step per law and per law × estimator, and the fuzzy
    /// inference.
    Offline(OfflineArgs),
    /// The process set in realtime for a long run, beside the machine's floor, against the targets.
    Realtime(RealtimeArgs),
    /// The set on the simulated arm, then through the hardware bridge to the device emulator:
    /// what the bridge adds to the loop's latency, and whether it tracks alike.
    Bridge(BridgeArgs),
    /// A long run of the set (with the monitor): every process's memory and the loop's latency per
    /// interval; fails when a process's memory grows after the warm-up.
    Soak(SoakArgs),
    /// Pairs of realtime runs, quiet and with rogue clients flooding the operator service: the
    /// loop's latency flooded over quiet.
    Flood(FloodArgs),
    /// A default-budget `scara tune` run against the 3-minute target, beside the same evaluations
    /// made one at a time (the baseline of the same run).
    Tune(TuneBenchArgs),
}

/// Arguments of `scara bench tune`.
#[derive(Args)]
pub struct TuneBenchArgs {
    /// Configuration to tune (default: the embedded paper fuzzy-SMC configuration).
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Evaluations of the timed run.
    #[arg(long, default_value_t = tuning::run::DEFAULT_BUDGET,
          value_parser = clap::builder::TypedValueParser::map(clap::value_parser!(u64).range(2..=1_000_000), |v| v as usize))]
    budget: usize,
    /// Evaluations of the serial baseline.
    #[arg(long, default_value_t = 60,
          value_parser = clap::builder::TypedValueParser::map(clap::value_parser!(u64).range(1..=100_000), |v| v as usize))]
    baseline_evaluations: usize,
    /// The target (s): exit 1 above it.
    #[arg(long, default_value_t = 180.0, value_parser = super::args::duration_s)]
    max_s: f64,
}

/// Arguments of `scara bench soak`.
#[derive(Args)]
pub struct SoakArgs {
    /// How long the set runs (s): the path, then held at its end.
    #[arg(long, value_name = "S")]
    duration: f64,
    /// Configuration file (default: the embedded paper fuzzy-SMC configuration).
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Sampling interval (s) [default: 60, or a tenth of a run shorter than 10 minutes].
    #[arg(long, value_name = "S")]
    interval: Option<f64>,
    /// Memory growth is measured from the first sample at or after this (s) [default: 60, or a
    /// fifth of a run shorter than 5 minutes].
    #[arg(long, value_name = "S")]
    warmup: Option<f64>,
    /// Most memory growth allowed per process after the warm-up (bytes).
    #[arg(long, default_value_t = 1_000_000)]
    max_growth_bytes: u64,
    /// System name (prefix of every bus service) [default: soak-<pid>].
    #[arg(long, value_name = "NAME")]
    system: Option<String>,
    /// Print the samples and the verdict as one JSON object (the table goes to standard error).
    #[arg(long)]
    json: bool,
}

/// Arguments of `scara bench bridge`.
#[derive(Args)]
pub struct BridgeArgs {
    /// Back-and-forth cycles of the path in each of the two runs (one cycle: 6 s).
    #[arg(long, default_value_t = 5)]
    cycles: u32,
    /// The bridge's configuration (default: the embedded `configs/bridge.toml`).
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// The baseline's configuration (default: the embedded `configs/fsmc.toml`).
    #[arg(long)]
    baseline: Option<std::path::PathBuf>,
    /// Print both summaries as JSON too, one line each (baseline first).
    #[arg(long)]
    json: bool,
}

/// Arguments of `scara bench realtime`.
#[derive(Args)]
pub struct RealtimeArgs {
    /// Back-and-forth cycles of the path (one cycle: 6 s).
    #[arg(long, default_value_t = 10)]
    cycles: u32,
    /// Configuration file (default: the embedded paper fuzzy-SMC configuration).
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Target: sample→command latency p50 below this (µs).
    #[arg(long, default_value_t = 100.0)]
    max_latency_p50_us: f64,
    /// Target: deadline misses at most this many times the floor's overruns.
    #[arg(long, default_value_t = 2.0)]
    max_misses_per_floor_overrun: f64,
    /// Print the summary as JSON too.
    #[arg(long)]
    json: bool,
}

/// Arguments of `scara bench flood`.
#[derive(Args)]
pub struct FloodArgs {
    /// Pairs of runs, quiet and flooded (the order alternates).
    #[arg(long, default_value_t = 4,
          value_parser = clap::builder::TypedValueParser::map(
              clap::value_parser!(u64).range(1..=1000), |n| n as usize))]
    pairs: usize,
    /// Back-and-forth cycles of the path per run (one cycle: 6 s).
    #[arg(long, default_value_t = 1,
          value_parser = clap::value_parser!(u32).range(1..=1000))]
    cycles: u32,
    /// Rogue clients (the operator service takes at most 8).
    #[arg(long, default_value_t = 2,
          value_parser = clap::builder::TypedValueParser::map(
              clap::value_parser!(u64).range(1..=6), |n| n as usize))]
    clients: usize,
    /// Configuration file (default: the embedded paper fuzzy-SMC configuration).
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Exit non-zero when the flooded run's p50 exceeds this many times the quiet one's.
    #[arg(long, default_value_t = 1.25, value_parser = positive_ratio)]
    max_p50_ratio: f64,
    /// Flood with a request kind no process owns only: taken and dropped, never answered or
    /// logged (what the flood costs without the answers).
    #[arg(long)]
    unowned_only: bool,
    /// Print the figures as JSON too.
    #[arg(long)]
    json: bool,
}

impl From<&FloodArgs> for bench::FloodOptions {
    fn from(a: &FloodArgs) -> Self {
        Self {
            pairs: a.pairs,
            cycles: a.cycles,
            clients: a.clients,
            config: a.config.clone(),
            max_p50_ratio: a.max_p50_ratio,
            unowned_only: a.unowned_only,
            json: a.json,
        }
    }
}

/// Arguments of `scara bench offline`.
#[derive(Args)]
pub struct OfflineArgs {
    /// Repetitions of each measurement (at least 1).
    #[arg(long, default_value_t = 30,
          value_parser = clap::builder::TypedValueParser::map(
              clap::value_parser!(u64).range(1..=100_000), |n| n as usize))]
    runs: usize,
    /// Exit non-zero when the fuzzy-SMC run is less than this many times faster than real time
    /// [default: not gating; the factor is printed beside 300×, what a quiet machine makes]. It
    /// depends on the host's load as much as on the code: `--max-plant-alone-ratio` gates instead.
    #[arg(long, value_name = "X", value_parser = non_negative)]
    min_realtime_factor: Option<f64>,
    /// Exit non-zero when the fuzzy-SMC run takes more than this many times as long as the plant
    /// alone over the same ticks, both timed in this run, alternated (p50 over p50).
    #[arg(long, value_name = "RATIO", default_value_t = 3.0, value_parser = positive_ratio)]
    max_plant_alone_ratio: f64,
    /// Exit non-zero when the fuzzy-SMC step with the observer (on the real-arm run's inputs)
    /// takes longer than this (ns; the mean per step over a run, p50 of the runs).
    #[arg(long, value_name = "NS", default_value_t = 300.0, value_parser = super::args::step_ns)]
    max_fsmc_observer_step_ns: f64,
}

/// A finite number at least 0 (`--min-realtime-factor`).
fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("must be a finite number at least 0 (got {s:?})")),
    }
}

/// A finite ratio above 0 (`--max-plant-alone-ratio`).
fn positive_ratio(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("must be a finite ratio above 0 (got {s:?})")),
    }
}

/// Runs one `scara bench` subcommand.
pub fn run(cmd: &BenchCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        BenchCommand::Offline(a) => bench::offline(&a.into()),
        BenchCommand::Realtime(a) => bench::realtime(&a.into()),
        BenchCommand::Bridge(a) => bench::bridge(&a.into()),
        BenchCommand::Soak(a) => bench::soak::run(&a.into()),
        BenchCommand::Flood(a) => bench::flood(&a.into()),
        BenchCommand::Tune(a) => tune(a),
    }
}

fn tune(a: &TuneBenchArgs) -> anyhow::Result<ExitCode> {
    let loaded =
        scara::config::load_or_default(a.config.as_deref(), &scara::config::Overrides::default())?;
    let report = bench::tune_bench::run(
        &loaded,
        &bench::tune_bench::TuneBenchOptions {
            budget: a.budget,
            baseline_evaluations: a.baseline_evaluations,
            max_s: a.max_s,
        },
    )?;
    print!("{}", report.render());
    Ok(if report.met() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

impl From<&SoakArgs> for SoakOptions {
    fn from(a: &SoakArgs) -> Self {
        Self {
            duration: a.duration,
            config: a.config.clone(),
            interval: a.interval,
            warmup: a.warmup,
            max_growth_bytes: a.max_growth_bytes,
            system: a.system.clone(),
            json: a.json,
        }
    }
}

impl From<&BridgeArgs> for BridgeOptions {
    fn from(a: &BridgeArgs) -> Self {
        Self {
            cycles: a.cycles,
            config: a.config.clone(),
            baseline: a.baseline.clone(),
            json: a.json,
        }
    }
}

impl From<&RealtimeArgs> for RealtimeOptions {
    fn from(a: &RealtimeArgs) -> Self {
        Self {
            cycles: a.cycles,
            config: a.config.clone(),
            max_latency_p50_us: a.max_latency_p50_us,
            max_misses_per_floor_overrun: a.max_misses_per_floor_overrun,
            json: a.json,
        }
    }
}

impl From<&OfflineArgs> for OfflineOptions {
    fn from(a: &OfflineArgs) -> Self {
        Self {
            runs: a.runs,
            min_realtime_factor: a.min_realtime_factor,
            max_plant_alone_ratio: a.max_plant_alone_ratio,
            max_fsmc_observer_step_ns: a.max_fsmc_observer_step_ns,
        }
    }
}
