//! The tuning problem: the input configuration, the space over its gains, the training scenarios
//! and the paper's figures in each. [`Problem::evaluate`] decodes a point, lays its gains over
//! every scenario, validates each configuration as `scara check` does (existence conditions,
//! Eqs. 5-9, included: a candidate that breaks one is rejected), runs it offline and scores it.

use std::path::Path;

use system_config::{ConfigError, LoadedConfig, SystemConfig};
use toml::{Table, Value};

use crate::objective::{self, RunFigures};
use crate::scenarios::Scenario;
use crate::space::{Space, SpaceError};

/// Why the problem cannot be set up, or a configuration cannot be evaluated.
#[derive(Debug, thiserror::Error)]
pub enum ProblemError {
    /// The input configuration under a scenario is not valid.
    #[error("scenario `{scenario}`: {source}")]
    Scenario {
        /// The scenario.
        scenario: String,
        /// The broken rule.
        source: ConfigError,
    },
    /// The offline run could not start.
    #[error("scenario `{scenario}`: {reason}")]
    Run {
        /// The scenario.
        scenario: String,
        /// Why.
        reason: String,
    },
    /// The input's law is not the fuzzy-SMC.
    #[error(
        "controller.law is `{0}`: the tuner tunes the fuzzy-SMC (law = \"fsmc\"); give a \
         configuration that runs it (configs/fsmc.toml)"
    )]
    NotFsmc(controller::Law),
    /// The space cannot be built.
    #[error("{0}")]
    Space(#[from] SpaceError),
}

/// The score of one candidate.
#[derive(Debug, Clone, PartialEq)]
pub enum Evaluation {
    /// Valid in every scenario: its objective and figures (one per training scenario).
    Scored {
        /// The objective ([`objective::score`]); lower is better.
        objective: f64,
        /// The figures per training scenario.
        figures: Vec<RunFigures>,
    },
    /// Refused: the first rule it broke (an existence condition, a key's rule), or a run that
    /// produced no finite figures.
    Rejected(String),
}

impl Evaluation {
    /// The objective; `+∞` for a rejected candidate.
    pub fn objective(&self) -> f64 {
        match self {
            Evaluation::Scored { objective, .. } => *objective,
            Evaluation::Rejected(_) => f64::INFINITY,
        }
    }
}

/// The origin a candidate's layer is named by in errors.
const CANDIDATE: &str = "(tuning candidate)";

/// The input configuration under one scenario.
#[derive(Debug, Clone)]
struct ScenarioBase {
    scenario: Scenario,
    loaded: LoadedConfig,
}

/// What the optimisers minimise.
#[derive(Debug, Clone)]
pub struct Problem {
    space: Space,
    start: Vec<f64>,
    bases: Vec<ScenarioBase>,
    reference: Vec<RunFigures>,
    smc: Vec<RunFigures>,
}

impl Problem {
    /// The problem over `loaded`'s gains, trained on `training`; `membership` adds the NM/PM
    /// peaks to the space. Runs the input configuration once per scenario for the reference, and
    /// once more under `law = "smc-two-dead-zones"` for the SMC's.
    pub fn new(
        loaded: &LoadedConfig,
        training: &[Scenario],
        membership: bool,
    ) -> Result<Self, ProblemError> {
        if loaded.config.controller.law != controller::Law::Fsmc {
            return Err(ProblemError::NotFsmc(loaded.config.controller.law));
        }
        let space = Space::new(&loaded.config.controller, membership)?;
        let start = space.encode(&loaded.config.controller);
        let bases = training
            .iter()
            .map(|s| scenario_base(loaded, *s))
            .collect::<Result<Vec<_>, _>>()?;
        let reference = bases
            .iter()
            .map(|b| run_figures(&b.loaded.config, b.scenario.name))
            .collect::<Result<Vec<_>, _>>()?;
        let law = with_law(controller::Law::SmcTwoDeadZones);
        let smc = training
            .iter()
            .map(|s| run_figures(&configure(loaded, s, Some(&law))?, s.name))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            space,
            start,
            bases,
            reference,
            smc,
        })
    }

    /// The space.
    pub fn space(&self) -> &Space {
        &self.space
    }

    /// The unit point of the input configuration's own gains.
    pub fn start(&self) -> &[f64] {
        &self.start
    }

    /// The training scenarios, in order.
    pub fn scenarios(&self) -> Vec<Scenario> {
        self.bases.iter().map(|b| b.scenario).collect()
    }

    /// The input configuration's figures per training scenario.
    pub fn reference(&self) -> &[RunFigures] {
        &self.reference
    }

    /// Decodes, validates, runs and scores the unit point `x`.
    pub fn evaluate(&self, x: &[f64]) -> Evaluation {
        self.evaluate_gains(&self.space.gains_table(x))
    }

    /// Validates, runs and scores the gains layer `gains`.
    pub fn evaluate_gains(&self, gains: &Table) -> Evaluation {
        let mut figures = Vec::with_capacity(self.bases.len());
        for base in &self.bases {
            let cfg = match system_config::with_gains(
                &base.loaded,
                gains.clone(),
                Path::new(CANDIDATE),
            ) {
                Ok(cfg) => cfg,
                Err(e) => return Evaluation::Rejected(e.to_string()),
            };
            match run_figures(&cfg, base.scenario.name) {
                Ok(f) if objective::finite(&f) => figures.push(f),
                Ok(_) => {
                    return Evaluation::Rejected(format!(
                        "scenario `{}`: figures not finite",
                        base.scenario.name
                    ));
                }
                Err(e) => return Evaluation::Rejected(e.to_string()),
            }
        }
        Evaluation::Scored {
            objective: objective::score(&figures, &self.reference, &self.smc),
            figures,
        }
    }
}

/// `loaded` under `scenario`: its layer laid over the files, validated (the input's own gains,
/// existence conditions included).
fn scenario_base(loaded: &LoadedConfig, scenario: Scenario) -> Result<ScenarioBase, ProblemError> {
    let layer = scenario.layer();
    let origin = format!("(scenario {})", scenario.name);
    let config =
        system_config::with_gains(loaded, layer.clone(), Path::new(&origin)).map_err(|source| {
            ProblemError::Scenario {
                scenario: scenario.name.to_owned(),
                source,
            }
        })?;
    let mut loaded = loaded.clone();
    loaded.layers.overlay(layer, Path::new(&origin));
    loaded.config = config;
    Ok(ScenarioBase { scenario, loaded })
}

/// The configuration `loaded` with `layers` laid over it in order (scenario, then gains), checked.
pub fn configure(
    loaded: &LoadedConfig,
    scenario: &Scenario,
    gains: Option<&Table>,
) -> Result<SystemConfig, ProblemError> {
    let base = scenario_base(loaded, *scenario)?;
    match gains {
        None => Ok(base.loaded.config),
        Some(g) => system_config::with_gains(&base.loaded, g.clone(), Path::new(CANDIDATE))
            .map_err(|source| ProblemError::Scenario {
                scenario: scenario.name.to_owned(),
                source,
            }),
    }
}

/// The figures of one offline run of `cfg`.
pub fn run_figures(cfg: &SystemConfig, scenario: &str) -> Result<RunFigures, ProblemError> {
    offline::simulate(cfg)
        .map(|run| objective::figures(&run.metrics))
        .map_err(|e| ProblemError::Run {
            scenario: scenario.to_owned(),
            reason: e.to_string(),
        })
}

/// The layer `controller.law = law` (the reference SMC's: the input's gains under Eq. 4).
pub fn with_law(law: controller::Law) -> Table {
    let controller = Table::from_iter([("law".to_owned(), Value::String(law.name().to_owned()))]);
    Table::from_iter([("controller".to_owned(), Value::Table(controller))])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenarios;

    fn paper() -> LoadedConfig {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/fsmc.toml");
        system_config::load(&path, &system_config::Overrides::default()).expect("fsmc.toml loads")
    }

    fn nominal_problem() -> Problem {
        let training = scenarios::training("nominal").expect("a training scenario");
        Problem::new(&paper(), &training, false).expect("the paper's problem")
    }

    #[test]
    fn a_candidate_breaking_an_existence_condition_is_rejected() {
        let problem = nominal_problem();
        let mut gains = problem.space().gains_table(problem.start());
        // α1 of axis 1 above its limit (J c² − B c)/k = −0.379 at c = 4 (Eq. 6).
        let alpha = toml::Value::Array(vec![toml::Value::Float(-0.3), toml::Value::Float(0.621)]);
        gains["controller"]["axis1"]["sliding"]
            .as_table_mut()
            .expect("the sliding table")
            .insert("alpha_v_per_rad".to_owned(), alpha);
        match problem.evaluate_gains(&gains) {
            Evaluation::Rejected(why) => {
                assert!(
                    why.contains("alpha_v_per_rad") && why.contains("Eq. 6"),
                    "{why}"
                );
            }
            scored => panic!("scored a candidate that violates Eq. 6: {scored:?}"),
        }
        // And c at its limit B/J (Eq. 5, first term).
        let mut gains = problem.space().gains_table(problem.start());
        gains["controller"]["axis2"]["sliding"]
            .as_table_mut()
            .expect("the sliding table")
            .insert("c_per_s".to_owned(), toml::Value::Float(0.7864 / 0.06162));
        assert!(matches!(
            problem.evaluate_gains(&gains),
            Evaluation::Rejected(_)
        ));
    }

    #[test]
    fn the_start_is_the_paper_and_scores_its_own_figures() {
        let problem = nominal_problem();
        let Evaluation::Scored { objective, figures } = problem.evaluate(problem.start()) else {
            panic!("the paper's gains are valid");
        };
        // Decoding the paper's point reproduces its gains to rounding: the same figures.
        for (a, p) in figures[0].iter().zip(&problem.reference()[0]) {
            assert!(
                (a.rms_e_mrad / p.rms_e_mrad - 1.0).abs() < 1e-6,
                "{a:?} {p:?}"
            );
        }
        let expected = objective::score(problem.reference(), problem.reference(), &problem.smc);
        assert!(
            (objective - expected).abs() < 1e-6,
            "{objective} vs {expected}"
        );
    }

    #[test]
    fn a_law_other_than_the_fuzzy_smc_is_refused() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/smc-two-dead-zones.toml");
        let smc = system_config::load(&path, &system_config::Overrides::default()).expect("loads");
        let training = scenarios::training("nominal").expect("a training scenario");
        let err = Problem::new(&smc, &training, false).expect_err("not the fuzzy-SMC");
        assert!(err.to_string().contains("controller.law"), "{err}");
    }
}
