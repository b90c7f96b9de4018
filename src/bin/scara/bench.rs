//! `scara bench offline`: how fast the offline composition runs, as a multiple of real time, and
//! what one controller step and one fuzzy inference cost — each against a baseline measured in the
//! same run.

use std::hint::black_box;
use std::path::Path;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::{Args, Subcommand};

use controller::{Controller, EstimatorConfig, EstimatorKind, FuzzyEngine};
use scara::config::{self, EMBEDDED_FILES, Overrides, Source};
use scara::offline::{self, OfflineSet};

mod soak;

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
    /// Exit non-zero when the fuzzy-SMC run is less than this many times faster than real time.
    #[arg(long, default_value_t = 300.0)]
    min_realtime_factor: f64,
    /// Exit non-zero when the fuzzy-SMC step with the observer (on the real-arm run's inputs)
    /// takes longer than this (ns, p50).
    #[arg(long, value_name = "NS", default_value_t = 300.0, value_parser = super::args::step_ns)]
    max_fsmc_observer_step_ns: f64,
}

const LAWS: [&str; 3] = [
    "configs/fsmc.toml",
    "configs/smc-two-dead-zones.toml",
    "configs/pd.toml",
];

struct Percentiles {
    p50: Duration,
    p90: Duration,
    max: Duration,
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

fn time<T>(runs: usize, mut f: impl FnMut() -> T) -> Percentiles {
    let samples = (0..runs.max(1))
        .map(|_| {
            let start = Instant::now();
            black_box(f());
            start.elapsed()
        })
        .collect();
    percentiles(samples)
}

fn ns_per(d: Duration, n: usize) -> f64 {
    d.as_nanos() as f64 / n as f64
}

pub fn run(cmd: &BenchCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        BenchCommand::Offline(a) => offline_bench(a),
        BenchCommand::Realtime(a) => realtime_bench(a),
        BenchCommand::Bridge(a) => bridge_bench(a),
        BenchCommand::Soak(a) => soak::run(a),
    }
}

fn realtime_bench(a: &RealtimeArgs) -> anyhow::Result<ExitCode> {
    use scara::process::launch::{self, LaunchOptions};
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

/// The baseline (the simulated arm) and the bridge, one after the other with the same law,
/// placement and length; the emulator runs on core 0 as `[plant.bridge.emulator]` says.
fn bridge_bench(a: &BridgeArgs) -> anyhow::Result<ExitCode> {
    use scara::process::launch::{self, LaunchOptions, LaunchSummary};
    let load = |given: Option<&Path>, embedded: &str, tag: &str| {
        let overrides = Overrides {
            mode: Some(bus::Mode::Realtime),
            system_name: Some(format!("bench-{tag}-{}", std::process::id())),
            ..Overrides::default()
        };
        match given {
            Some(p) => config::load(p, &overrides),
            None => config::load_from(
                Path::new(embedded),
                Source::Embedded(EMBEDDED_FILES),
                &overrides,
            ),
        }
    };
    let options = LaunchOptions {
        cycles: Some(a.cycles),
        duration_s: None,
        monitor: launch::MonitorMode::Off,
        record: None,
        out: None,
    };
    let run = |loaded| -> anyhow::Result<LaunchSummary> {
        let outcome = launch::launch(loaded, &options)?;
        let s = outcome.summary;
        match &s.failure {
            Some(f) => anyhow::bail!("{}: {f}", s.system),
            // A fault is reported below, after the figures: the comparison is void then.
            None if !matches!(
                s.outcome,
                launch::Outcome::Completed | launch::Outcome::Faulted
            ) =>
            {
                anyhow::bail!("{}: {}", s.system, s.outcome.name())
            }
            None => Ok(s),
        }
    };
    let bridge_cfg = load(a.config.as_deref(), "configs/bridge.toml", "bridge")?;
    let sim_cfg = load(a.baseline.as_deref(), "configs/fsmc.toml", "sim")?;
    if bridge_cfg.config.plant.kind != config::PlantKind::Bridge {
        anyhow::bail!(
            "{}: `plant.kind` is not \"bridge\": nothing to compare",
            bridge_cfg.path().display()
        );
    }
    if sim_cfg.config.plant.kind != config::PlantKind::Sim {
        anyhow::bail!(
            "{}: the baseline must run the simulated arm (`plant.kind = \"sim\"`)",
            sim_cfg.path().display()
        );
    }
    let sim = run(sim_cfg)?;

    let dir = tempfile::tempdir()?;
    let emulator_cfg = dir.path().join("emulator.toml");
    std::fs::write(&emulator_cfg, bridge_cfg.effective_toml())?;
    let mut emulator = std::process::Command::new(std::env::current_exe()?)
        .arg("device-emulator")
        .arg("--config")
        .arg(&emulator_cfg)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()?;
    let bridged = run(bridge_cfg);
    launch::signal(emulator.id(), libc::SIGTERM);
    let _ = emulator.wait();
    let bridged = bridged?;

    println!(
        "the set on the simulated arm, then through the bridge to the device emulator: {} cycles ({} ticks) each, law {}",
        a.cycles, sim.ticks_planned, sim.law
    );
    println!(
        "  {:<34} {:>9} {:>9} {:>9} {:>9} {:>8}",
        "sample → command sent (µs)", "p50", "p99", "p99.9", "max", "misses"
    );
    for (label, s) in [
        ("baseline: simulated arm", &sim),
        ("hardware bridge", &bridged),
    ] {
        let l = &s.latency_us;
        println!(
            "  {label:<34} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>8}",
            l.p50_us, l.p99_us, l.p999_us, l.max_us, s.deadline_misses
        );
    }
    let (b, m) = (&bridged.latency_us, &sim.latency_us);
    println!(
        "  bridge / baseline: p50 ×{:.2} (+{:.1} µs), p99 ×{:.2} (+{:.1} µs)",
        b.p50_us / m.p50_us,
        b.p50_us - m.p50_us,
        b.p99_us / m.p99_us,
        b.p99_us - m.p99_us
    );
    if let Some(l) = &bridged.link {
        println!(
            "  the bridge's own share, worst one-second p99: datagram in → joint state {:.1} µs, → command datagram out {:.1} µs",
            l.worst_state_to_publish_p99_us, l.worst_state_to_command_p99_us
        );
        println!(
            "  link: {} received, {} lost, {} corrupt; longest silence {} ticks; drive {}; fault {}",
            l.received,
            l.lost,
            l.corrupt,
            l.max_consecutive_losses,
            l.drive_state,
            if l.fault_causes.is_empty() {
                "none".to_owned()
            } else {
                l.fault_causes.join(", ")
            }
        );
    }
    let bridge_allocations = bridged
        .processes
        .iter()
        .find(|p| p.name == "plant")
        .and_then(|p| p.loop_allocations);
    println!(
        "  bridge loop heap allocations: {}",
        bridge_allocations.map_or_else(|| "not counted".to_owned(), |n| n.to_string())
    );
    if let (Some(ms), Some(mb)) = (&sim.metrics, &bridged.metrics) {
        for (i, (s, b)) in ms.axes.iter().zip(&mb.axes).enumerate() {
            println!(
                "  axis {} RMS e: simulated {:.4} mrad, bridge {:.4} mrad ({:+.2} %)",
                i + 1,
                s.rms_e_mrad,
                b.rms_e_mrad,
                (b.rms_e_mrad / s.rms_e_mrad - 1.0) * 100.0
            );
        }
    }
    if a.json {
        println!("{}", serde_json::to_string(&sim)?);
        println!("{}", serde_json::to_string(&bridged)?);
    }
    // A latched fault stops the arm mid-path: the figures above are not a comparison then.
    for s in [&sim, &bridged] {
        if s.commands.plant_fault {
            eprintln!(
                "error: {}: the plant side latched a fault during the run ({}); the comparison is void",
                s.system,
                s.fault
                    .as_ref()
                    .map_or_else(String::new, launch::FaultSummary::describe)
            );
            return Ok(ExitCode::from(launch::EXIT_FAULTED));
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn offline_bench(a: &OfflineArgs) -> anyhow::Result<ExitCode> {
    let fsmc_factor = offline_runs(a)?;
    let default = config::load_embedded_default(&Overrides::default())?;
    law_steps(a)?;
    let observer = estimator_steps(a)?;
    fuzzy_inference(a, &default.config.controller)?;

    println!(
        "\nfuzzy-SMC offline run: {fsmc_factor:.0}× faster than real time (p50; target ≥ {:.0}×)",
        a.min_realtime_factor
    );
    println!(
        "fuzzy-SMC + observer step: {:.1} ns (p50), ×{:.2} the fuzzy-SMC step without an estimator ({:.1} ns) (target ≤ {} ns)",
        observer.observer_ns,
        observer.observer_ns / observer.none_ns,
        observer.none_ns,
        a.max_fsmc_observer_step_ns
    );
    let mut met = true;
    if fsmc_factor < a.min_realtime_factor {
        eprintln!(
            "error: below the target of {:.0}× real time",
            a.min_realtime_factor
        );
        met = false;
    }
    if observer.observer_ns > a.max_fsmc_observer_step_ns {
        eprintln!(
            "error: the fuzzy-SMC + observer step is above the target of {} ns",
            a.max_fsmc_observer_step_ns
        );
        met = false;
    }
    Ok(if met {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// A shipped configuration, from the copy embedded in the binary.
fn embedded(path: &str) -> anyhow::Result<config::LoadedConfig> {
    Ok(config::load_from(
        Path::new(path),
        Source::Embedded(EMBEDDED_FILES),
        &Overrides::default(),
    )?)
}

/// The offline run of each law against its baselines; returns the fuzzy-SMC's real-time factor
/// (p50).
fn offline_runs(a: &OfflineArgs) -> anyhow::Result<f64> {
    let mut fsmc_factor = f64::INFINITY;
    println!(
        "offline run (build + run + metrics), {} repetitions each",
        a.runs
    );
    println!(
        "  {:<26} {:>9} {:>9} {:>9} {:>11} {:>11}",
        "case", "p50 ms", "p90 ms", "max ms", "×RT (p50)", "×RT (max)"
    );
    for path in LAWS {
        let loaded = embedded(path)?;
        let cfg = &loaded.config;
        let ticks = OfflineSet::new(cfg)?.plan.len();
        let simulated_s = ticks as f64 * cfg.system.tick_period_s;
        let full = time(a.runs, || offline::simulate(cfg).map(|r| r.metrics));
        // Baseline in the same run: the plant alone over the same ticks, no controller or metrics.
        let plant_only = time(a.runs, || {
            let mut plant = OfflineSet::new(cfg).map(|s| s.plant);
            if let Ok(p) = plant.as_mut() {
                for _ in 0..ticks {
                    p.advance(black_box(nalgebra::Vector2::zeros()));
                }
            }
            plant.map(|p| p.q_rad())
        });
        let build = time(a.runs, || OfflineSet::new(cfg).map(|s| s.plan.len()));
        let build_and_run = time(a.runs, || {
            OfflineSet::new(cfg).map(|s| s.run().records.len())
        });
        let trace = OfflineSet::new(cfg)?.run();
        let metrics = time(a.runs, || monitor::run_metrics(&trace, &cfg.metrics));
        let factor = |d: Duration| simulated_s / d.as_secs_f64();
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
        if path.ends_with("fsmc.toml") {
            fsmc_factor = factor(full.p50);
        }
    }
    Ok(fsmc_factor)
}

/// What the controller was given at each tick of a recorded run: the reference and the measured
/// state (on a real sensor: the angle on the encoder's grid, the velocity as the drive reports it).
type RecordedInputs = Vec<(controller::JointReference, controller::JointState)>;

fn recorded_inputs(trace: &monitor::Trace) -> RecordedInputs {
    let v = |a: [f64; 2]| nalgebra::Vector2::new(a[0], a[1]);
    trace
        .records
        .iter()
        .map(|r| {
            (
                controller::JointReference {
                    q_rad: v(r.q_ref_rad),
                    qd_rad_s: v(r.qd_ref_rad_s),
                    qdd_rad_s2: v(r.qdd_ref_rad_s2),
                },
                controller::JointState {
                    q_rad: v(r.q_rad),
                    qd_rad_s: v(r.qd_rad_s),
                },
            )
        })
        .collect()
}

/// The baseline of the step tables: reading the inputs only.
fn read_inputs_time(runs: usize, inputs: &RecordedInputs) -> Percentiles {
    time(runs, || {
        let mut acc = 0.0;
        for (r, x) in inputs {
            acc += black_box(r).q_rad.x - black_box(x).q_rad.x;
        }
        acc
    })
}

/// `Controller::step` over every input, from a reset controller, per repetition.
fn step_time(runs: usize, ctl: &mut Controller, inputs: &RecordedInputs) -> Percentiles {
    time(runs, || {
        ctl.reset();
        let mut acc = 0.0;
        for (r, x) in inputs {
            acc += ctl.step(black_box(r), black_box(x)).u_v.x;
        }
        acc
    })
}

/// One row of a per-step table: `p` over `n` steps, in ns per step.
fn print_ns_row(width: usize, label: &str, p: &Percentiles, n: usize) {
    println!(
        "  {label:<width$} {:>10.1} {:>10.1} {:>10.1}",
        ns_per(p.p50, n),
        ns_per(p.p90, n),
        ns_per(p.max, n)
    );
}

/// Controller step per law: replay the fuzzy-SMC run's references and states through each law.
fn law_steps(a: &OfflineArgs) -> anyhow::Result<()> {
    let loaded = config::load_embedded_default(&Overrides::default())?;
    let inputs = recorded_inputs(&offline::simulate(&loaded.config)?.trace);
    let n = inputs.len();
    println!(
        "\ncontroller step over the {n} ticks of the fuzzy-SMC run, {} repetitions",
        a.runs
    );
    println!(
        "  {:<32} {:>10} {:>10} {:>10}",
        "law", "p50 ns", "p90 ns", "max ns"
    );
    let baseline = read_inputs_time(a.runs, &inputs);
    print_ns_row(32, "baseline: read the inputs only", &baseline, n);
    for path in LAWS {
        let loaded = embedded(path)?;
        let cfg = &loaded.config;
        let mut ctl = Controller::new(&cfg.controller, cfg.system.tick_period_s)?;
        let p = step_time(a.runs, &mut ctl, &inputs);
        print_ns_row(32, cfg.controller.law.name(), &p, n);
    }
    Ok(())
}

/// The estimator rows' figures the target line needs (ns per step, p50).
struct ObserverStep {
    /// Fuzzy-SMC with the observer.
    observer_ns: f64,
    /// Fuzzy-SMC with no estimator, on the same inputs.
    none_ns: f64,
}

/// The configuration file the estimator rows take their sensor and estimator settings from.
const REAL_ARM: &str = "configs/real-arm.toml";

/// Controller step per law × estimator, over the references and states of the real-arm run (the
/// angles on its encoder's count grid, the velocity by difference of counts, as a drive reports
/// them): each law's configuration with `[controller.estimator]` of `configs/real-arm.toml`, its
/// `kind` set to each estimator in turn.
fn estimator_steps(a: &OfflineArgs) -> anyhow::Result<ObserverStep> {
    let real_arm = embedded(REAL_ARM)?;
    let sensor = real_arm.config.controller.estimator.clone();
    let inputs = recorded_inputs(&offline::simulate(&real_arm.config)?.trace);
    let n = inputs.len();
    println!(
        "\ncontroller step with each estimator over the {n} ticks of the {REAL_ARM} run (angles on its {} counts/rev grid), {} repetitions",
        sensor.encoder_counts_per_rev, a.runs
    );
    const W: usize = 42;
    println!(
        "  {:<W$} {:>10} {:>10} {:>10}",
        "law + estimator", "p50 ns", "p90 ns", "max ns"
    );
    let baseline = read_inputs_time(a.runs, &inputs);
    print_ns_row(W, "baseline: read the inputs only", &baseline, n);
    let mut figures = ObserverStep {
        observer_ns: f64::NAN,
        none_ns: f64::NAN,
    };
    for path in LAWS {
        let mut loaded = embedded(path)?;
        let cfg = &mut loaded.config;
        for kind in EstimatorKind::ALL {
            cfg.controller.estimator = EstimatorConfig {
                kind,
                ..sensor.clone()
            };
            let mut ctl = Controller::new(&cfg.controller, cfg.system.tick_period_s)
                .map_err(|e| anyhow::anyhow!("{path} with {REAL_ARM}'s estimator: {e}"))?;
            let p = step_time(a.runs, &mut ctl, &inputs);
            let law = cfg.controller.law;
            print_ns_row(W, &format!("{} + {kind}", law.name()), &p, n);
            if law == controller::Law::Fsmc {
                match kind {
                    EstimatorKind::Observer => figures.observer_ns = ns_per(p.p50, n),
                    EstimatorKind::None => figures.none_ns = ns_per(p.p50, n),
                    _ => {}
                }
            }
        }
    }
    Ok(figures)
}

/// One fuzzy inference over a grid of the input square, against multiplying the inputs.
fn fuzzy_inference(a: &OfflineArgs, cfg: &controller::ControllerConfig) -> anyhow::Result<()> {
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
        "\nfuzzy inference (Table 1, 25 rules) over a {m}-point grid, {} repetitions",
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
        print_ns_row(32, label, p, m);
    }
    Ok(())
}
