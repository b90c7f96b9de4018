//! The final assessment: the paper's gains (the input configuration's), the tuned gains and the
//! paper's SMC with two dead zones (the input under `law = "smc-two-dead-zones"`), run in every
//! training scenario and every held-out one, in parallel.

use rayon::prelude::*;
use system_config::LoadedConfig;
use toml::Table;

use crate::objective::RunFigures;
use crate::problem::{self, ProblemError};
use crate::scenarios::{self, Scenario, Set};

/// One scenario's figures under the three controllers.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The scenario.
    pub scenario: Scenario,
    /// Whether the tuner trained on it (held-out scenarios never are).
    pub set: Set,
    /// The input configuration's gains (the paper's).
    pub paper: RunFigures,
    /// The tuned gains.
    pub tuned: RunFigures,
    /// The reference SMC with two dead zones (the input's gains, Eq. 4).
    pub smc: RunFigures,
}

/// The rows: the training scenarios `training` first (set `Train`), then every held-out one.
pub fn assess(
    loaded: &LoadedConfig,
    tuned: &Table,
    training: &[Scenario],
) -> Result<Vec<Row>, ProblemError> {
    let smc = problem::with_law(controller::Law::SmcTwoDeadZones);
    let mut cases: Vec<(Scenario, Set)> = training.iter().map(|s| (*s, Set::Train)).collect();
    cases.extend(scenarios::held_out().into_iter().map(|s| (s, Set::HeldOut)));
    cases
        .par_iter()
        .map(|&(scenario, set)| {
            let run = |gains: Option<&Table>| {
                let cfg = problem::configure(loaded, &scenario, gains)?;
                problem::run_figures(&cfg, scenario.name)
            };
            Ok(Row {
                scenario,
                set,
                paper: run(None)?,
                tuned: run(Some(tuned))?,
                smc: run(Some(&smc))?,
            })
        })
        .collect()
}
