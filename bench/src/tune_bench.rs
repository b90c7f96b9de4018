//! `scara bench tune`: a default-budget `scara tune` run timed against the 3-minute target, beside
//! a baseline measured in the same run: the same evaluations one at a time on one thread, so the
//! ratio says what the parallel evaluation (rayon, both cores) buys, and the per-generation times
//! say how steady it was.

use std::time::Instant;

use anyhow::Context;
use system_config::LoadedConfig;
use tuning::{Method, Problem, Settings, scenarios};

/// Options of `scara bench tune`.
#[derive(Debug, Clone)]
pub struct TuneBenchOptions {
    /// Evaluations of the timed run (the default budget of `scara tune`).
    pub budget: usize,
    /// Evaluations of the serial baseline.
    pub baseline_evaluations: usize,
    /// The target (s): the run fails above it.
    pub max_s: f64,
}

/// What the bench measured.
#[derive(Debug, Clone)]
pub struct TuneBenchReport {
    /// Wall time of the whole default-budget run (s).
    pub elapsed_s: f64,
    /// Evaluations it made.
    pub evaluations: usize,
    /// Mean wall time per evaluation in the run (ms).
    pub parallel_eval_ms: f64,
    /// Mean time per evaluation of the serial baseline (ms).
    pub serial_eval_ms: f64,
    /// Per-evaluation time of each generation (ms): p50, p99, worst.
    pub generation_eval_ms: [f64; 3],
    /// The target (s).
    pub max_s: f64,
}

impl TuneBenchReport {
    /// Whether the run stayed within the target.
    pub fn met(&self) -> bool {
        self.elapsed_s <= self.max_s
    }

    /// The report as lines.
    pub fn render(&self) -> String {
        format!(
            "scara tune, default budget ({} evaluations, CMA-ES, the six training scenarios):\n\
             \x20 elapsed                         {:>8.1} s   (target ≤ {} s: {})\n\
             \x20 per evaluation, parallel        {:>8.2} ms\n\
             \x20 per evaluation, serial baseline {:>8.2} ms   (same run, one thread)\n\
             \x20 parallel speed-up               {:>8.2} ×\n\
             \x20 per evaluation by generation    p50 {:.2} ms, p99 {:.2} ms, worst {:.2} ms\n\
             \x20 the budget at the serial rate   {:>8.1} s\n",
            self.evaluations,
            self.elapsed_s,
            self.max_s,
            if self.met() { "met" } else { "MISSED" },
            self.parallel_eval_ms,
            self.serial_eval_ms,
            self.serial_eval_ms / self.parallel_eval_ms,
            self.generation_eval_ms[0],
            self.generation_eval_ms[1],
            self.generation_eval_ms[2],
            self.serial_eval_ms * self.evaluations as f64 / 1e3,
        )
    }
}

/// Runs the bench on `loaded` (the paper's fuzzy-SMC by default).
pub fn run(loaded: &LoadedConfig, o: &TuneBenchOptions) -> anyhow::Result<TuneBenchReport> {
    let training =
        scenarios::training(scenarios::DEFAULT_TRAINING).context("the default scenarios")?;
    let problem = Problem::new(loaded, &training, false)?;
    // The baseline: the start point and its neighbours along each coordinate, one at a time.
    let dims = problem.start().len();
    let started = Instant::now();
    for n in 0..o.baseline_evaluations {
        let mut x = problem.start().to_vec();
        let i = n % dims;
        x[i] = (x[i] + 0.01 * (1 + n / dims) as f64).min(1.0);
        std::hint::black_box(problem.evaluate(&x));
    }
    let serial_eval_ms = started.elapsed().as_secs_f64() * 1e3 / o.baseline_evaluations as f64;
    let mut per_generation = Vec::new();
    let mut last = (Instant::now(), 1usize);
    let started = Instant::now();
    let outcome = tuning::optimise(
        &problem,
        Settings {
            method: Method::CmaEs,
            budget: o.budget,
            seed: tuning::run::DEFAULT_SEED,
        },
        &mut |p| {
            let now = Instant::now();
            let made = p.evaluations - last.1;
            if made > 0 {
                per_generation.push(now.duration_since(last.0).as_secs_f64() * 1e3 / made as f64);
            }
            last = (now, p.evaluations);
        },
    );
    let elapsed_s = started.elapsed().as_secs_f64();
    per_generation.sort_by(f64::total_cmp);
    let at = |q: f64| {
        per_generation
            .get(((per_generation.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    Ok(TuneBenchReport {
        elapsed_s,
        evaluations: outcome.evaluations,
        parallel_eval_ms: elapsed_s * 1e3 / outcome.evaluations as f64,
        serial_eval_ms,
        generation_eval_ms: [
            at(0.5),
            at(0.99),
            per_generation.last().copied().unwrap_or(f64::NAN),
        ],
        max_s: o.max_s,
    })
}
