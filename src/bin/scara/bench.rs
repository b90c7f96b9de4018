//! `scara bench`: the offline composition and the controller step ([`offline`], [`steps`]), the
//! process set in realtime, through the hardware bridge ([`bridge`]), and over a long run
//! ([`soak`]).

use std::process::ExitCode;

use clap::{Args, Subcommand};

use scara::config::{self, Overrides};

mod bridge;
mod offline;
mod soak;
mod steps;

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
        BenchCommand::Offline(a) => offline::offline_bench(a),
        BenchCommand::Realtime(a) => realtime_bench(a),
        BenchCommand::Bridge(a) => bridge::bridge_bench(a),
        BenchCommand::Soak(a) => soak::run(a),
    }
}

fn realtime_bench(a: &RealtimeArgs) -> anyhow::Result<ExitCode> {
    use scara::launch::{self, LaunchOptions};
    let overrides = Overrides {
        mode: Some(bus::Mode::Realtime),
        system_name: Some(format!("bench-{}", std::process::id())),
        ..Overrides::default()
    };
    let loaded = config::load_or_default(a.config.as_deref(), &overrides)?;
    let outcome = launch::launch(
        loaded,
        &LaunchOptions {
            cycles: Some(a.cycles),
            duration_s: None,
            // The monitor runs too, headless: its cost is part of the figures.
            monitor: launch::MonitorMode::Headless,
            record: None,
            out: None,
        },
    )?;
    let s = &outcome.summary;
    // With --json, standard output carries the JSON object alone; the table goes to stderr.
    if a.json {
        eprint!("{}", s.render());
    } else {
        print!("{}", s.render());
    }
    if let Some(f) = &s.failure {
        if a.json {
            println!("{}", serde_json::to_string(s)?);
        }
        eprintln!("error: {f}");
    }
    if let Some(f) = &s.fault {
        eprintln!("error: the plant side latched a fault: {}", f.describe());
    }
    if s.outcome.exit_code() != 0 {
        return Ok(ExitCode::from(s.outcome.exit_code()));
    }
    let floor_overruns = s.floor.as_ref().map_or(0, |f| f.overruns);
    let allowed = (a.max_misses_per_floor_overrun * floor_overruns as f64).floor() as u64;
    let latency_ok = s.latency_us.p50_us < a.max_latency_p50_us;
    let misses_ok = s.deadline_misses <= allowed;
    if a.json {
        let mut value = serde_json::to_value(s)?;
        value["targets"] = serde_json::json!({
            "latency_p50_us_below": a.max_latency_p50_us,
            "latency_met": latency_ok,
            "deadline_misses_allowed": allowed,
            "misses_met": misses_ok,
        });
        println!("{value}");
    }
    let line = format!(
        "\ntargets: sample→command p50 {:.1} µs < {} µs: {}; deadline misses {} ≤ {}× floor overruns ({} → {allowed}): {}",
        s.latency_us.p50_us,
        a.max_latency_p50_us,
        if latency_ok { "met" } else { "MISSED" },
        s.deadline_misses,
        a.max_misses_per_floor_overrun,
        floor_overruns,
        if misses_ok { "met" } else { "MISSED" },
    );
    if a.json {
        eprintln!("{line}");
    } else {
        println!("{line}");
    }
    Ok(if latency_ok && misses_ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
