//! `scara bench offline`: how fast the offline composition runs, as a multiple of real time and as
//! a ratio to the plant alone timed in the same run, what one controller step costs (over a whole
//! run and each step alone, [`crate::steps`]) and what one fuzzy inference costs — each against a
//! baseline measured in the same run.

use std::hint::black_box;
use std::path::Path;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use controller::FuzzyEngine;
use offline::{self, OfflineSet};
use system_config::{self as config, EMBEDDED_FILES, Overrides, Source};

use crate::OfflineOptions;
use crate::steps::{self, ObserverStep};

/// The laws every table times, by their shipped configuration.
pub(crate) const LAWS: [&str; 3] = [
    "configs/fsmc.toml",
    "configs/smc-two-dead-zones.toml",
    "configs/pd.toml",
];

/// The absolute figure printed beside the real-time factor when `--min-realtime-factor` is not
/// given (× real time): what the fuzzy-SMC run makes on a quiet 2.6 GHz Xeon VM with margin.
const REFERENCE_REALTIME_FACTOR: f64 = 300.0;

/// p50, p90 and max of repeated measurements.
pub(crate) struct Percentiles {
    pub(crate) p50: Duration,
    pub(crate) p90: Duration,
    pub(crate) max: Duration,
}

fn percentiles(mut samples: Vec<Duration>) -> Percentiles {
    samples.sort();
    let at = |q: f64| samples[((samples.len() - 1) as f64 * q).round() as usize];
    Percentiles {
        p50: at(0.5),
        p90: at(0.9),
        max: at(1.0),
    }
}

/// `f` timed whole, `runs` times.
pub(crate) fn time<T>(runs: usize, mut f: impl FnMut() -> T) -> Percentiles {
    let samples = (0..runs.max(1)).map(|_| timed(&mut f)).collect();
    percentiles(samples)
}

fn timed<T>(f: &mut impl FnMut() -> T) -> Duration {
    let start = Instant::now();
    black_box(f());
    start.elapsed()
}

/// `f` and `g` timed whole, alternated run by run: both see the same host, so that the ratio of
/// their figures holds on a busy machine where each figure alone does not.
fn time_interleaved<T, U>(
    runs: usize,
    mut f: impl FnMut() -> T,
    mut g: impl FnMut() -> U,
) -> (Percentiles, Percentiles) {
    let (f_samples, g_samples) = (0..runs.max(1))
        .map(|_| (timed(&mut f), timed(&mut g)))
        .unzip();
    (percentiles(f_samples), percentiles(g_samples))
}

/// `d` per one of `n` items, in ns.
pub(crate) fn ns_per(d: Duration, n: usize) -> f64 {
    d.as_nanos() as f64 / n as f64
}

/// A shipped configuration, from the copy embedded in the binary.
pub(crate) fn embedded(path: &str) -> anyhow::Result<config::LoadedConfig> {
    Ok(config::load_from(
        Path::new(path),
        Source::Embedded(EMBEDDED_FILES),
        &Overrides::default(),
    )?)
}

/// The fuzzy-SMC offline run's figures the target lines need (p50 of the runs).
struct RunFigures {
    /// Simulated time over wall time.
    realtime_factor: f64,
    /// Wall time of the whole run over that of the plant alone on the same ticks, both timed
    /// interleaved in this run.
    per_plant_alone: f64,
}

/// `scara bench offline`: every table, then the target lines; exits 1 when a gating target is
/// missed.
pub(crate) fn offline_bench(a: &OfflineOptions) -> anyhow::Result<ExitCode> {
    let run = offline_runs(a)?;
    let default = config::load_embedded_default(&Overrides::default())?;
    steps::law_steps(a)?;
    let observer = steps::estimator_steps(a)?;
    fuzzy_inference(a, &default.config.controller)?;

    println!();
    let met = [
        realtime_target(a, &run),
        plant_alone_target(a, &run),
        observer_target(a, &observer),
    ];
    Ok(if met.iter().all(|&m| m) {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// The absolute figure: gates only when `--min-realtime-factor` is given (it depends on the host's
/// load as much as on the code).
fn realtime_target(a: &OfflineOptions, run: &RunFigures) -> bool {
    let factor = run.realtime_factor;
    match a.min_realtime_factor {
        Some(min) => {
            println!(
                "fuzzy-SMC offline run: {factor:.0}× faster than real time (p50; target ≥ {min}×)"
            );
            if factor < min {
                eprintln!("error: below the target of {min}× real time");
                return false;
            }
        }
        None => println!(
            "fuzzy-SMC offline run: {factor:.0}× faster than real time (p50; not gating: {REFERENCE_REALTIME_FACTOR:.0}× on a quiet machine, --min-realtime-factor gates on it)"
        ),
    }
    true
}

/// The ratio to the plant alone in the same run: gates by default.
fn plant_alone_target(a: &OfflineOptions, run: &RunFigures) -> bool {
    let max = a.max_plant_alone_ratio;
    println!(
        "fuzzy-SMC offline run: ×{:.2} the time of the plant alone over the same ticks (p50 over p50, timed interleaved in this run; target ≤ ×{max})",
        run.per_plant_alone
    );
    if run.per_plant_alone > max {
        eprintln!(
            "error: the fuzzy-SMC offline run takes ×{:.2} the time of the plant alone, above the target of ×{max}",
            run.per_plant_alone
        );
        return false;
    }
    true
}

/// The observer's cost, on the mean per step over a run (p50 of the runs).
fn observer_target(a: &OfflineOptions, o: &ObserverStep) -> bool {
    println!(
        "fuzzy-SMC + observer step: {:.1} ns (mean per step over a run, p50 of the runs; single step: p50 {} ns, p99.9 {} ns, worst {} ns), ×{:.2} the fuzzy-SMC step without an estimator ({:.1} ns) (target ≤ {} ns)",
        o.observer_ns,
        o.observer_single.p50,
        o.observer_single.p999,
        o.observer_single.worst,
        o.observer_ns / o.none_ns,
        o.none_ns,
        a.max_fsmc_observer_step_ns
    );
    if o.observer_ns > a.max_fsmc_observer_step_ns {
        eprintln!(
            "error: the fuzzy-SMC + observer step is above the target of {} ns",
            a.max_fsmc_observer_step_ns
        );
        return false;
    }
    true
}

/// The offline run of each law against its baselines; returns the fuzzy-SMC's figures.
fn offline_runs(a: &OfflineOptions) -> anyhow::Result<RunFigures> {
    let mut fsmc = RunFigures {
        realtime_factor: f64::NAN,
        per_plant_alone: f64::NAN,
    };
    println!(
        "offline run (build + run + metrics), {} repetitions each (wall time of a whole run: p50/p90/max of the repetitions)",
        a.runs
    );
    println!(
        "  {:<26} {:>9} {:>9} {:>9} {:>11} {:>11}",
        "case", "p50 ms", "p90 ms", "max ms", "×RT (p50)", "×RT (max)"
    );
    for path in LAWS {
        let loaded = embedded(path)?;
        let cfg = &loaded.config;
        let ticks = OfflineSet::new(cfg)?.path.len();
        let simulated_s = ticks as f64 * cfg.system.tick_period_s;
        // Baseline in the same run, alternated with the whole run: the plant alone over the same
        // ticks, no controller or metrics.
        let (full, plant_only) = time_interleaved(
            a.runs,
            || offline::simulate(cfg).map(|r| r.metrics),
            || plant_alone(cfg, ticks),
        );
        let build = time(a.runs, || OfflineSet::new(cfg).map(|s| s.path.len()));
        let build_and_run = time(a.runs, || {
            OfflineSet::new(cfg).map(|s| s.run().records.len())
        });
        let trace = OfflineSet::new(cfg)?.run();
        let metrics = time(a.runs, || monitor::run_metrics(&trace, &cfg.metrics));
        let name = Path::new(path)
            .file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        for (label, p) in [
            (name.as_str(), &full),
            ("  build the cores", &build),
            ("  build + run, no metrics", &build_and_run),
            ("  metrics of the trace", &metrics),
            ("  baseline: plant alone", &plant_only),
        ] {
            print_run_row(label, p, simulated_s);
        }
        if path.ends_with("fsmc.toml") {
            fsmc = RunFigures {
                realtime_factor: simulated_s / full.p50.as_secs_f64(),
                per_plant_alone: full.p50.as_secs_f64() / plant_only.p50.as_secs_f64(),
            };
        }
    }
    Ok(fsmc)
}

/// The plant of `cfg` at rest over `ticks` ticks, with no input.
fn plant_alone(cfg: &config::SystemConfig, ticks: usize) -> anyhow::Result<nalgebra::Vector2<f64>> {
    let mut plant = OfflineSet::new(cfg)?.plant;
    for _ in 0..ticks {
        plant.advance(black_box(nalgebra::Vector2::zeros()));
    }
    Ok(plant.q_rad())
}

/// One row of the offline-run table: `p` in ms, and as a multiple of `simulated_s`.
fn print_run_row(label: &str, p: &Percentiles, simulated_s: f64) {
    let factor = |d: Duration| simulated_s / d.as_secs_f64();
    println!(
        "  {:<26} {:>9.3} {:>9.3} {:>9.3} {:>11.0} {:>11.0}",
        label,
        p.p50.as_secs_f64() * 1e3,
        p.p90.as_secs_f64() * 1e3,
        p.max.as_secs_f64() * 1e3,
        factor(p.p50),
        factor(p.max)
    );
}

/// One fuzzy inference over a grid of the input square, against multiplying the inputs.
fn fuzzy_inference(a: &OfflineOptions, cfg: &controller::ControllerConfig) -> anyhow::Result<()> {
    let engine = FuzzyEngine::from_config(cfg.rule_base_for_axis(0))?;
    let grid: Vec<[f64; 2]> = (0..101)
        .flat_map(|i| (0..101).map(move |j| [-1.0 + 0.02 * i as f64, -1.0 + 0.02 * j as f64]))
        .collect();
    let m = grid.len();
    let baseline = time(a.runs, || {
        grid.iter()
            .map(|g| black_box(g)[0] * black_box(g)[1])
            .sum::<f64>()
    });
    let infer = time(a.runs, || {
        grid.iter().map(|g| engine.infer(black_box(g))).sum::<f64>()
    });
    println!(
        "\nfuzzy inference (Table 1, 25 rules) over a {m}-point grid, {} repetitions (mean per inference over a pass of the grid: p50/p90/max of the repetitions)",
        a.runs
    );
    println!(
        "  {:<32} {:>10} {:>10} {:>10}",
        "", "p50 ns", "p90 ns", "max ns"
    );
    for (label, p) in [
        ("baseline: multiply the inputs", &baseline),
        ("FuzzyEngine::infer", &infer),
    ] {
        println!(
            "  {label:<32} {:>10.1} {:>10.1} {:>10.1}",
            ns_per(p.p50, m),
            ns_per(p.p90, m),
            ns_per(p.max, m)
        );
    }
    Ok(())
}
