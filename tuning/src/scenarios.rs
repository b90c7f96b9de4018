//! The scenarios a candidate is scored on: plant (and sensor, and path) changes laid as TOML
//! layers over the input configuration. Five train the tuner; five others are held out: the
//! tuner never sees them, the final table shows how the tuned gains do there. A sixth training
//! scenario, `fast-move`, changes the path's timing: gains tuned on one path only chattered on
//! another (docs/tuning.md says how that was found).
//!
//! The real-sensor arm is the `[plant.sim.non_ideal]` and `[controller.estimator]` tables of
//! `configs/real-arm.toml`, the tour the `[job]` table of `configs/job-tour.toml`: read from those
//! files (compiled in), so the scenarios follow them.

use toml::{Table, Value};

/// Which set a scenario belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Set {
    /// Scored by the objective.
    Train,
    /// Never scored: the test of generalisation.
    HeldOut,
}

impl Set {
    /// `train` or `held-out`.
    pub fn name(self) -> &'static str {
        match self {
            Set::Train => "train",
            Set::HeldOut => "held-out",
        }
    }
}

/// One scenario of the catalogue.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Scenario {
    /// The name `--scenarios` takes (`payload-4kg`).
    pub name: &'static str,
    /// What it changes, in words.
    pub description: &'static str,
    /// Train or held-out.
    pub set: Set,
    /// The layer, as TOML text (see [`Scenario::layer`]).
    layer: Layer,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Layer {
    /// TOML text.
    Text(&'static str),
    /// The real-sensor arm, then TOML text over it.
    RealArm(&'static str),
    /// The tour's `[job]`.
    JobTour,
}

const REAL_ARM: &str = include_str!("../../configs/real-arm.toml");
const JOB_TOUR: &str = include_str!("../../configs/job-tour.toml");

/// Every scenario: the six training ones first, then the five held out.
pub const CATALOGUE: [Scenario; 11] = [
    Scenario {
        name: "nominal",
        description: "the input configuration as it is (the paper's line, no payload)",
        set: Set::Train,
        layer: Layer::Text(""),
    },
    Scenario {
        name: "payload-4kg",
        description: "4 kg at the tip for the whole run (the paper's payload test)",
        set: Set::Train,
        layer: Layer::Text("[plant.sim]\npayload_kg = 4.0\n"),
    },
    Scenario {
        name: "real-arm",
        description: "2^20-count encoders, 0.5 ms actuator lag, observer (configs/real-arm.toml)",
        set: Set::Train,
        layer: Layer::RealArm(""),
    },
    Scenario {
        name: "payload-step",
        description: "4 kg picked up at t = 1.0 s, mid-move",
        set: Set::Train,
        layer: Layer::Text("[plant.sim]\npayload_step = { at_s = 1.0, kg = 4.0 }\n"),
    },
    Scenario {
        name: "initial-offset",
        description: "the arm starts 0.02 rad off the path on both joints",
        set: Set::Train,
        layer: Layer::Text("[plant.sim]\ninitial_offset_rad = [0.02, 0.02]\n"),
    },
    Scenario {
        name: "fast-move",
        description: "the paper's line in 1.2 s instead of 2 s (a path the gains must not chatter on)",
        set: Set::Train,
        layer: Layer::Text("[planner]\nmove_s = 1.2\n"),
    },
    Scenario {
        name: "payload-2kg",
        description: "2 kg at the tip (between the trained 0 and 4 kg)",
        set: Set::HeldOut,
        layer: Layer::Text("[plant.sim]\npayload_kg = 2.0\n"),
    },
    Scenario {
        name: "payload-step-early",
        description: "3 kg picked up at t = 0.5 s, while accelerating",
        set: Set::HeldOut,
        layer: Layer::Text("[plant.sim]\npayload_step = { at_s = 0.5, kg = 3.0 }\n"),
    },
    Scenario {
        name: "initial-offset-mixed",
        description: "the arm starts −0.015 rad (axis 1) and +0.03 rad (axis 2) off the path",
        set: Set::HeldOut,
        layer: Layer::Text("[plant.sim]\ninitial_offset_rad = [-0.015, 0.03]\n"),
    },
    Scenario {
        name: "job-tour",
        description: "the eight-segment tour of configs/job-tour.toml (lines, arcs, a dwell)",
        set: Set::HeldOut,
        layer: Layer::JobTour,
    },
    Scenario {
        name: "real-arm-2kg",
        description: "the real-sensor arm carrying 2 kg",
        set: Set::HeldOut,
        layer: Layer::RealArm("[plant.sim]\npayload_kg = 2.0\n"),
    },
];

/// The default of `--scenarios`: every training scenario.
pub const DEFAULT_TRAINING: &str =
    "nominal,payload-4kg,real-arm,payload-step,initial-offset,fast-move";

/// The names of the training scenarios.
pub fn training_names() -> Vec<&'static str> {
    CATALOGUE
        .iter()
        .filter(|s| s.set == Set::Train)
        .map(|s| s.name)
        .collect()
}

/// The held-out scenarios.
pub fn held_out() -> Vec<Scenario> {
    CATALOGUE
        .iter()
        .copied()
        .filter(|s| s.set == Set::HeldOut)
        .collect()
}

/// Why a scenario list is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// A name no scenario has.
    #[error("unknown scenario `{0}`: the training scenarios are {names}", names = training_names().join(", "))]
    Unknown(String),
    /// A held-out scenario named for training.
    #[error(
        "`{0}` is a held-out scenario: it tests the tuned gains and is never trained on (the \
         training scenarios are {names})",
        names = training_names().join(", ")
    )]
    HeldOut(String),
    /// A name given twice.
    #[error("scenario `{0}` is named twice")]
    Twice(String),
    /// No name.
    #[error("no scenario named: at least one training scenario is needed")]
    Empty,
}

/// The training scenarios of a comma-separated list of names, in the order given.
pub fn training(list: &str) -> Result<Vec<Scenario>, ScenarioError> {
    let mut out: Vec<Scenario> = Vec::new();
    for name in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        let s = CATALOGUE
            .iter()
            .find(|s| s.name == name)
            .ok_or_else(|| ScenarioError::Unknown(name.to_owned()))?;
        if s.set == Set::HeldOut {
            return Err(ScenarioError::HeldOut(name.to_owned()));
        }
        if out.iter().any(|o| o.name == name) {
            return Err(ScenarioError::Twice(name.to_owned()));
        }
        out.push(*s);
    }
    if out.is_empty() {
        return Err(ScenarioError::Empty);
    }
    Ok(out)
}

impl Scenario {
    /// The layer this scenario lays over the input configuration.
    pub fn layer(&self) -> Table {
        match self.layer {
            Layer::Text(text) => parse(text),
            Layer::RealArm(text) => {
                let mut layer = real_arm();
                merge(&mut layer, parse(text));
                layer
            }
            Layer::JobTour => {
                let tour = parse(JOB_TOUR);
                let job = tour.get("job").cloned().expect("job-tour.toml has [job]");
                Table::from_iter([("job".to_owned(), job)])
            }
        }
    }
}

fn parse(text: &str) -> Table {
    text.parse()
        .expect("the catalogue's layers and the shipped files are TOML")
}

/// `[plant.sim.non_ideal]` and `[controller.estimator]` of `configs/real-arm.toml`.
fn real_arm() -> Table {
    let file = parse(REAL_ARM);
    let pick = |path: [&str; 3]| -> Value {
        let mut v = file.get(path[0]);
        for key in &path[1..] {
            v = v.and_then(|v| v.get(key));
        }
        v.cloned().expect("real-arm.toml has the table")
    };
    let non_ideal = pick(["plant", "sim", "non_ideal"]);
    let estimator = file
        .get("controller")
        .and_then(|c| c.get("estimator"))
        .cloned()
        .expect("real-arm.toml has [controller.estimator]");
    let sim = Table::from_iter([("non_ideal".to_owned(), non_ideal)]);
    let plant = Table::from_iter([("sim".to_owned(), Value::Table(sim))]);
    let controller = Table::from_iter([("estimator".to_owned(), estimator)]);
    Table::from_iter([
        ("plant".to_owned(), Value::Table(plant)),
        ("controller".to_owned(), Value::Table(controller)),
    ])
}

/// `over` merged into `base` key by key (tables merge, other values replace), as `extends`.
fn merge(base: &mut Table, over: Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(Value::Table(b)), Value::Table(o)) => merge(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_layer_parses_and_the_sets_are_six_and_five() {
        for s in CATALOGUE {
            let _ = s.layer();
        }
        assert_eq!(training_names().len(), 6);
        assert_eq!(DEFAULT_TRAINING, training_names().join(","));
        assert_eq!(held_out().len(), 5);
        let real = CATALOGUE[10].layer();
        let sim = &real["plant"]["sim"];
        assert_eq!(sim["payload_kg"].as_float(), Some(2.0));
        assert_eq!(
            sim["non_ideal"]["encoder_counts_per_rev"].as_integer(),
            Some(1 << 20)
        );
        assert_eq!(
            real["controller"]["estimator"]["kind"].as_str(),
            Some("observer")
        );
    }

    #[test]
    fn lists_are_checked_by_name_and_set() {
        let names = training("nominal, real-arm").expect("two training names");
        assert_eq!(names.len(), 2);
        assert_eq!(names[1].name, "real-arm");
        assert_eq!(
            training("nominal,payload-2kg"),
            Err(ScenarioError::HeldOut("payload-2kg".into()))
        );
        assert_eq!(
            training("nominal,wind"),
            Err(ScenarioError::Unknown("wind".into()))
        );
        assert_eq!(
            training("nominal,nominal"),
            Err(ScenarioError::Twice("nominal".into()))
        );
        assert_eq!(training(" , "), Err(ScenarioError::Empty));
    }
}
