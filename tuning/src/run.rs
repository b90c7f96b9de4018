//! One tuning run: an optimiser asks, the problem evaluates each generation in parallel (rayon,
//! results in the order asked), the optimiser is told, until the budget of evaluations is spent.
//! Every random draw is made serially from one ChaCha generator seeded with the run's seed, and
//! the best point is the first of the lowest objective, so a seed fixes the outcome bit for bit
//! whatever the number of threads.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rayon::prelude::*;

use crate::optimiser::{self, Method};
use crate::problem::{Evaluation, Problem};

/// What a run is asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Settings {
    /// The optimiser.
    pub method: Method,
    /// Evaluations (each runs every training scenario once).
    pub budget: usize,
    /// The seed of the run's one random generator.
    pub seed: u64,
}

/// How far a run is, after each generation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Evaluations made.
    pub evaluations: usize,
    /// The budget.
    pub budget: usize,
    /// The best objective so far.
    pub best_objective: f64,
}

/// What a run found.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The settings.
    pub settings: Settings,
    /// The best unit point.
    pub best_point: Vec<f64>,
    /// Its evaluation.
    pub best: Evaluation,
    /// The start point's (the input configuration's) objective.
    pub start_objective: f64,
    /// Evaluations made (the budget, unless it was below one generation's size... never less
    /// than the start point's one).
    pub evaluations: usize,
    /// Candidates rejected (a broken rule, an existence condition, a run without finite figures).
    pub rejected: usize,
    /// The best objective after each generation, with the evaluations made by then.
    pub history: Vec<(usize, f64)>,
}

/// Runs the optimiser of `settings` on `problem`, reporting through `progress` after each
/// generation.
pub fn optimise(
    problem: &Problem,
    settings: Settings,
    progress: &mut dyn FnMut(Progress),
) -> Outcome {
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let mut opt = optimiser::new(settings.method, problem.start(), settings.budget);
    let start = problem.evaluate(problem.start());
    let start_objective = start.objective();
    let (mut best_point, mut best) = (problem.start().to_vec(), start);
    let (mut evaluations, mut rejected) = (1, 0);
    let mut history = vec![(evaluations, start_objective)];
    while evaluations < settings.budget {
        let mut points = opt.ask(&mut rng);
        let full = points.len();
        points.truncate(settings.budget - evaluations);
        let results: Vec<Evaluation> = points.par_iter().map(|x| problem.evaluate(x)).collect();
        evaluations += points.len();
        let objectives: Vec<f64> = results.iter().map(Evaluation::objective).collect();
        for (x, r) in points.iter().zip(results) {
            if matches!(r, Evaluation::Rejected(_)) {
                rejected += 1;
            } else if r.objective() < best.objective() {
                best_point.clone_from(x);
                best = r;
            }
        }
        if points.len() == full {
            opt.tell(&points, &objectives);
        }
        history.push((evaluations, best.objective()));
        progress(Progress {
            evaluations,
            budget: settings.budget,
            best_objective: best.objective(),
        });
    }
    Outcome {
        settings,
        best_point,
        best,
        start_objective,
        evaluations,
        rejected,
        history,
    }
}

/// The default budget of `scara tune` (evaluations): sized so that a run fits in 3 minutes on the
/// project's 2-core machine (docs/tuning.md has the measured time).
pub const DEFAULT_BUDGET: usize = 2000;
/// The default seed of `scara tune`.
pub const DEFAULT_SEED: u64 = 1;

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::scenarios;

    #[test]
    fn a_seed_fixes_the_outcome_and_the_best_never_loses_to_the_start() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/fsmc.toml");
        let loaded = system_config::load(&path, &system_config::Overrides::default())
            .expect("fsmc.toml loads");
        let training = scenarios::training("nominal").expect("a training scenario");
        let problem = Problem::new(&loaded, &training, false).expect("the problem");
        for method in Method::ALL {
            let settings = |seed| Settings {
                method,
                budget: 45,
                seed,
            };
            let a = optimise(&problem, settings(7), &mut |_| {});
            let b = optimise(&problem, settings(7), &mut |_| {});
            assert_eq!(a, b, "{method}: same seed, same outcome");
            assert_eq!(a.evaluations, 45);
            assert!(a.best.objective() <= a.start_objective, "{method}");
            let c = optimise(&problem, settings(8), &mut |_| {});
            assert_ne!(
                a.history, c.history,
                "{method}: another seed searches elsewhere"
            );
        }
    }
}
