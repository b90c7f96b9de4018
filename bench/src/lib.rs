//! The benchmarks of `scara bench`, each printing its figures against a baseline measured in the
//! same run: the offline composition and the controller step ([`offline_bench`], [`steps`]), the
//! process set in realtime ([`realtime`]), through the hardware bridge ([`bridge_bench`]) and over
//! a long run ([`soak`]), and a default-budget tuning run ([`tune_bench`]). The `scara` command parses the flags into the option structs here.
//!
//! Dependency rule (enforced by `scripts/check-deps.sh`): it never depends on the `scara`
//! command's package or its command-line parser (`clap`): the binary parses, the benches measure.

#![warn(clippy::too_many_lines)]

use std::path::PathBuf;
use std::process::ExitCode;

use system_config::{self as config, Overrides};

pub mod bridge_bench;
mod flood;
pub mod offline_bench;
pub mod soak;
pub mod steps;
pub mod tune_bench;

/// Options of `scara bench soak`.
#[derive(Debug, Clone)]
pub struct SoakOptions {
    /// How long the set runs (s): the path, then held at its end.
    pub duration: f64,
    /// Configuration file (default: the embedded paper fuzzy-SMC configuration).
    pub config: Option<PathBuf>,
    /// Sampling interval (s); default: 60, or a tenth of a run shorter than 10 minutes.
    pub interval: Option<f64>,
    /// Memory growth is measured from the first sample at or after this (s); default: 60, or a
    /// fifth of a run shorter than 5 minutes.
    pub warmup: Option<f64>,
    /// Most memory growth allowed per process after the warm-up (bytes).
    pub max_growth_bytes: u64,
    /// System name (prefix of every bus service); default: soak-<pid>.
    pub system: Option<String>,
    /// Print the samples and the verdict as one JSON object (the table goes to standard error).
    pub json: bool,
}

/// Options of `scara bench bridge`.
#[derive(Debug, Clone)]
pub struct BridgeOptions {
    /// Back-and-forth cycles of the path in each of the two runs (one cycle: 6 s).
    pub cycles: u32,
    /// The bridge's configuration (default: the embedded `configs/bridge.toml`).
    pub config: Option<PathBuf>,
    /// The baseline's configuration (default: the embedded `configs/fsmc.toml`).
    pub baseline: Option<PathBuf>,
    /// Print both summaries as JSON too, one line each (baseline first).
    pub json: bool,
}

/// Options of `scara bench realtime`.
#[derive(Debug, Clone)]
pub struct RealtimeOptions {
    /// Back-and-forth cycles of the path (one cycle: 6 s).
    pub cycles: u32,
    /// Configuration file (default: the embedded paper fuzzy-SMC configuration).
    pub config: Option<PathBuf>,
    /// Target: sample→command latency p50 below this (µs).
    pub max_latency_p50_us: f64,
    /// Target: deadline misses at most this many times the floor's overruns.
    pub max_misses_per_floor_overrun: f64,
    /// Print the summary as JSON too.
    pub json: bool,
}

/// Options of `scara bench flood`.
#[derive(Debug, Clone)]
pub struct FloodOptions {
    /// Pairs of runs (quiet, flooded; the order alternates).
    pub pairs: usize,
    /// Back-and-forth cycles of the path per run (one cycle: 6 s).
    pub cycles: u32,
    /// Rogue clients flooding the operator service.
    pub clients: usize,
    /// Configuration file (default: the embedded paper fuzzy-SMC configuration).
    pub config: Option<PathBuf>,
    /// Exit non-zero when the flooded p50 is above this many times the quiet one (median of
    /// the pairs).
    pub max_p50_ratio: f64,
    /// Flood with a kind no process owns only (nothing is answered or logged).
    pub unowned_only: bool,
    /// Print the figures as JSON too.
    pub json: bool,
}

/// `scara bench flood`.
pub fn flood(a: &FloodOptions) -> anyhow::Result<ExitCode> {
    flood::flood_bench(a)
}

/// Options of `scara bench offline`.
#[derive(Debug, Clone)]
pub struct OfflineOptions {
    /// Repetitions of each measurement (at least 1).
    pub runs: usize,
    /// Exit non-zero when the fuzzy-SMC run is less than this many times faster than real time
    /// (`None`: not gating).
    pub min_realtime_factor: Option<f64>,
    /// Exit non-zero when the fuzzy-SMC run takes more than this many times as long as the plant
    /// alone over the same ticks, both timed in this run, alternated (p50 over p50).
    pub max_plant_alone_ratio: f64,
    /// Exit non-zero when the fuzzy-SMC step with the observer (on the real-arm run's inputs)
    /// takes longer than this (ns; the mean per step over a run, p50 of the runs).
    pub max_fsmc_observer_step_ns: f64,
}

/// `scara bench offline`.
pub fn offline(a: &OfflineOptions) -> anyhow::Result<ExitCode> {
    offline_bench::offline_bench(a)
}

/// `scara bench bridge`.
pub fn bridge(a: &BridgeOptions) -> anyhow::Result<ExitCode> {
    bridge_bench::bridge_bench(a)
}

/// `scara bench realtime`: the process set in realtime for a long run, beside the machine's
/// floor, against the targets.
pub fn realtime(a: &RealtimeOptions) -> anyhow::Result<ExitCode> {
    use launcher::{self as launch, LaunchOptions};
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
            idle: false,
            excite: false,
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
