//! The controller step tables of `scara bench offline`, per law and per law × estimator. Each row
//! has two figures of one `Controller::step`:
//!
//! - the mean per step over a whole run (the run timed whole, divided by its steps): p50, p90 and
//!   max of the repetitions; no timer inside the run, so this is the throughput figure;
//! - the single step: every call timed alone (`Instant`, CLOCK_MONOTONIC), less the p50 of an
//!   empty timed call measured in the same run: p50, p99, p99.9 and the worst single step of all
//!   the repetitions' steps.

use std::hint::black_box;
use std::time::Instant;

use controller::{Controller, EstimatorConfig, EstimatorKind};
use offline;
use system_config::Overrides;

use crate::OfflineOptions;
use crate::offline_bench::{LAWS, Percentiles, embedded, ns_per, time};

/// Single steps up to this (ns) are counted per nanosecond; a slower one (a step the host
/// preempted) is kept by itself.
const PER_NS_UP_TO: usize = 1 << 16;

/// The time of every single step (ns), counted per nanosecond below [`PER_NS_UP_TO`] and kept one
/// by one above it: every quantile is exact, in a bounded memory whatever the number of steps.
struct StepTimes {
    per_ns: Vec<u64>,
    slow_ns: Vec<u64>,
    steps: u64,
}

impl StepTimes {
    fn new() -> Self {
        Self {
            per_ns: vec![0; PER_NS_UP_TO],
            slow_ns: Vec::new(),
            steps: 0,
        }
    }

    fn record(&mut self, ns: u64) {
        match usize::try_from(ns) {
            Ok(i) if i < PER_NS_UP_TO => self.per_ns[i] += 1,
            _ => self.slow_ns.push(ns),
        }
        self.steps += 1;
    }

    /// The time at rank round((steps − 1)·q) in ascending order (the rank `percentiles` takes);
    /// `slow_ns` must be sorted.
    fn quantile_ns(&self, q: f64) -> u64 {
        let rank = (self.steps.saturating_sub(1) as f64 * q).round() as u64;
        let mut seen = 0;
        for (ns, &count) in self.per_ns.iter().enumerate() {
            seen += count;
            if seen > rank {
                return ns as u64;
            }
        }
        let i = usize::try_from(rank - seen).unwrap_or(usize::MAX);
        self.slow_ns.get(i).copied().unwrap_or(0)
    }

    /// The quantiles, each less `less_ns` (the timer's own cost), at 0 at least.
    fn summary(mut self, less_ns: u64) -> SingleStep {
        self.slow_ns.sort_unstable();
        let at = |q: f64| self.quantile_ns(q).saturating_sub(less_ns);
        SingleStep {
            p50: at(0.5),
            p99: at(0.99),
            p999: at(0.999),
            worst: at(1.0),
            steps: self.steps,
        }
    }
}

/// The distribution of a single step (ns).
pub(crate) struct SingleStep {
    pub(crate) p50: u64,
    pub(crate) p99: u64,
    pub(crate) p999: u64,
    /// The slowest single step of all.
    pub(crate) worst: u64,
    /// How many steps were timed.
    steps: u64,
}

/// `f` called once, timed alone into `times`.
#[inline(always)]
fn time_one<T>(times: &mut StepTimes, f: impl FnOnce() -> T) {
    let start = Instant::now();
    black_box(f());
    let elapsed = start.elapsed();
    times.record(u64::try_from(elapsed.as_nanos()).unwrap_or(u64::MAX));
}

/// The timer's own cost: `calls` empty timed calls, nothing subtracted.
fn empty_timed_call(calls: usize) -> SingleStep {
    let mut times = StepTimes::new();
    for _ in 0..calls {
        time_one(&mut times, || ());
    }
    times.summary(0)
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

/// A row of a step table: the mean per step over a run, and the single step.
struct StepRow {
    run_mean: Percentiles,
    single: SingleStep,
}

/// The baseline row: reading the inputs only, whole runs then each read alone.
fn read_inputs_row(runs: usize, inputs: &RecordedInputs, timer_ns: u64) -> StepRow {
    let run_mean = time(runs, || {
        let mut acc = 0.0;
        for (r, x) in inputs {
            acc += black_box(r).q_rad.x - black_box(x).q_rad.x;
        }
        acc
    });
    let mut times = StepTimes::new();
    for _ in 0..runs.max(1) {
        for (r, x) in inputs {
            time_one(&mut times, || black_box(r).q_rad.x - black_box(x).q_rad.x);
        }
    }
    StepRow {
        run_mean,
        single: times.summary(timer_ns),
    }
}

/// `Controller::step` over every input from a reset controller, per repetition: whole runs, then
/// each step alone.
fn step_row(runs: usize, ctl: &mut Controller, inputs: &RecordedInputs, timer_ns: u64) -> StepRow {
    let run_mean = time(runs, || {
        ctl.reset();
        let mut acc = 0.0;
        for (r, x) in inputs {
            acc += ctl.step(black_box(r), black_box(x)).u_v.x;
        }
        acc
    });
    let mut times = StepTimes::new();
    for _ in 0..runs.max(1) {
        ctl.reset();
        for (r, x) in inputs {
            time_one(&mut times, || ctl.step(black_box(r), black_box(x)).u_v.x);
        }
    }
    StepRow {
        run_mean,
        single: times.summary(timer_ns),
    }
}

/// The lines above a step table: what each group of columns is, the timer's cost (measured now,
/// over as many calls as a row times steps) and the column names; returns that cost's p50 (ns).
fn print_step_header(width: usize, first: &str, runs: usize, n: usize) -> u64 {
    let timer = empty_timed_call(runs.max(1) * n);
    let plural = if runs == 1 { "" } else { "s" };
    println!(
        "  mean per step over a run: p50/p90/max of {runs} run{plural}; single step: p50/p99/p99.9/worst of {} steps, each timed alone",
        timer.steps
    );
    println!(
        "  single step: less {} ns, the p50 of an empty timed call (CLOCK_MONOTONIC; in this run: p50 {}, p99 {}, p99.9 {}, worst {} ns)",
        timer.p50, timer.p50, timer.p99, timer.p999, timer.worst
    );
    println!(
        "  {:<width$} {:>29}   {:>35}",
        "", "mean per step over a run (ns)", "single step (ns)"
    );
    println!(
        "  {first:<width$} {:>9} {:>9} {:>9}   {:>8} {:>8} {:>8} {:>8}",
        "p50", "p90", "max", "p50", "p99", "p99.9", "worst"
    );
    timer.p50
}

/// One row of a step table: `row` over `n` steps a run.
fn print_step_row(width: usize, label: &str, row: &StepRow, n: usize) {
    let (m, s) = (&row.run_mean, &row.single);
    println!(
        "  {label:<width$} {:>9.1} {:>9.1} {:>9.1}   {:>8} {:>8} {:>8} {:>8}",
        ns_per(m.p50, n),
        ns_per(m.p90, n),
        ns_per(m.max, n),
        s.p50,
        s.p99,
        s.p999,
        s.worst
    );
}

/// Controller step per law: replay the fuzzy-SMC run's references and states through each law.
pub(crate) fn law_steps(a: &OfflineOptions) -> anyhow::Result<()> {
    let loaded = system_config::load_embedded_default(&Overrides::default())?;
    let inputs = recorded_inputs(&offline::simulate(&loaded.config)?.trace);
    let n = inputs.len();
    println!(
        "\ncontroller step over the {n} ticks of the fuzzy-SMC run, {} repetitions",
        a.runs
    );
    const W: usize = 32;
    let timer_ns = print_step_header(W, "law", a.runs, n);
    let baseline = read_inputs_row(a.runs, &inputs, timer_ns);
    print_step_row(W, "baseline: read the inputs only", &baseline, n);
    for path in LAWS {
        let loaded = embedded(path)?;
        let cfg = &loaded.config;
        let mut ctl = Controller::new(&cfg.controller, cfg.system.tick_period_s)?;
        let row = step_row(a.runs, &mut ctl, &inputs, timer_ns);
        print_step_row(W, cfg.controller.law.name(), &row, n);
    }
    Ok(())
}

/// The estimator rows' figures the target line needs.
pub(crate) struct ObserverStep {
    /// Fuzzy-SMC with the observer: mean per step over a run, p50 (ns).
    pub(crate) observer_ns: f64,
    /// Fuzzy-SMC with the observer, each step alone.
    pub(crate) observer_single: SingleStep,
    /// Fuzzy-SMC with no estimator, on the same inputs: mean per step over a run, p50 (ns).
    pub(crate) none_ns: f64,
}

/// The configuration file the estimator rows take their sensor and estimator settings from.
const REAL_ARM: &str = "configs/real-arm.toml";

/// Controller step per law × estimator, over the references and states of the real-arm run (the
/// angles on its encoder's count grid, the velocity by difference of counts, as a drive reports
/// them): each law's configuration with `[controller.estimator]` of `configs/real-arm.toml`, its
/// `kind` set to each estimator in turn.
pub(crate) fn estimator_steps(a: &OfflineOptions) -> anyhow::Result<ObserverStep> {
    let real_arm = embedded(REAL_ARM)?;
    let sensor = real_arm.config.controller.estimator.clone();
    let inputs = recorded_inputs(&offline::simulate(&real_arm.config)?.trace);
    let n = inputs.len();
    println!(
        "\ncontroller step with each estimator over the {n} ticks of the {REAL_ARM} run (angles on its {} counts/rev grid), {} repetitions",
        sensor.encoder_counts_per_rev, a.runs
    );
    const W: usize = 42;
    let timer_ns = print_step_header(W, "law + estimator", a.runs, n);
    let baseline = read_inputs_row(a.runs, &inputs, timer_ns);
    print_step_row(W, "baseline: read the inputs only", &baseline, n);
    let (mut observer, mut none) = (None, None);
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
            let row = step_row(a.runs, &mut ctl, &inputs, timer_ns);
            let law = cfg.controller.law;
            print_step_row(W, &format!("{} + {kind}", law.name()), &row, n);
            match (law, kind) {
                (controller::Law::Fsmc, EstimatorKind::Observer) => observer = Some(row),
                (controller::Law::Fsmc, EstimatorKind::None) => none = Some(row),
                _ => {}
            }
        }
    }
    let (Some(observer), Some(none)) = (observer, none) else {
        anyhow::bail!("no fuzzy-SMC row with the observer and without an estimator among {LAWS:?}");
    };
    Ok(ObserverStep {
        observer_ns: ns_per(observer.run_mean.p50, n),
        observer_single: observer.single,
        none_ns: ns_per(none.run_mean.p50, n),
    })
}
