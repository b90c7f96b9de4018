//! One TOML file describes a whole process set. Each section is owned and validated by the crate
//! that uses it; this module reads the layers (`extends`), applies command-line overrides, and
//! turns every failure into an error naming the file, the key and the rule.
//!
//! Dependency rule (enforced by `scripts/check-deps.sh`): it reads files and validates data —
//! never the runtime, recordings, reports, a terminal UI or `iceoryx2` ports among its direct
//! dependencies (it takes `bus` only for the `[runtime]` section's types).

#![warn(clippy::too_many_lines)]

mod cross_checks;
mod embedded;
mod error;
mod gains_file;
mod job_file;
pub mod layer_file;
mod layers;
mod system;

use std::path::{Path, PathBuf};

use controller::existence::Condition;
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

pub use embedded::{DEFAULT as EMBEDDED_DEFAULT, FILES as EMBEDDED_FILES};
pub use error::ConfigError;
pub use gains_file::{GAIN_TABLES, gains_table, with_gains};
pub use job_file::job_from_toml;
pub use layers::{Layered, MAX_FILE_BYTES, Source};
pub use system::{PlantKind, PlantSection, SystemSection};

/// The whole configuration of a process set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SystemConfig {
    /// `[system]`: name and tick period.
    pub system: SystemSection,
    /// `[runtime]`: how the process set runs.
    pub runtime: bus::RuntimeConfig,
    /// `[arm]`: the arm's geometry, shared by planner, plant and metrics.
    pub arm: trajectory_planner::ArmConfig,
    /// `[planner]`: the continuous path.
    pub planner: trajectory_planner::PlannerConfig,
    /// `[plant]`: the simulated arm (or, later, the bridge).
    pub plant: PlantSection,
    /// `[controller]`: law and gains.
    pub controller: controller::ControllerConfig,
    /// `[monitor]`: the live monitor's windows and alarms.
    pub monitor: monitor::MonitorConfig,
    /// `[metrics]`: the chattering metrics' filter.
    pub metrics: monitor::MetricsConfig,
    /// `[job]`: a job of lines and arcs the run follows instead of `[planner]`'s line, if given
    /// (the same keys as a job file of `scara ctl run`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub job: Option<trajectory_planner::JobConfig>,
    /// `[identify]`: the excitation of `scara identify` and its fit (every key has a default).
    #[serde(default)]
    pub identify: identification::IdentifyConfig,
}

impl SystemConfig {
    /// The run's path: `[job]` if given, else `[planner]`'s line, planned at the tick; an error
    /// names its key within the section.
    pub fn run_path(&self) -> Result<trajectory_planner::RunPath, config_rules::InvalidKey> {
        let kin =
            trajectory_planner::ScaraKinematics::new(&self.arm).map_err(|e| e.within("arm"))?;
        let period_s = self.system.tick_period_s;
        Ok(match &self.job {
            Some(job) => {
                let job = job.within_arm(&self.arm).map_err(|e| e.within("job"))?;
                trajectory_planner::JobPathPlan::new(&job, &kin, period_s)
                    .map_err(|e| config_rules::InvalidKey::from(e).within("job"))?
                    .into()
            }
            None => trajectory_planner::ContinuousPathPlan::new(&self.planner, &kin, period_s)
                .map_err(|e| config_rules::InvalidKey::from(e).within("planner"))?
                .into(),
        })
    }

    /// The inverse-kinematics branch the run keeps: the job's, else `[planner]`'s.
    pub fn run_elbow(&self) -> trajectory_planner::Elbow {
        self.job.as_ref().map_or(self.planner.elbow, |j| j.elbow)
    }
}

/// A configuration read and validated, with the files it came from.
#[derive(Debug, Clone)]
pub struct LoadedConfig {
    /// The configuration.
    pub config: SystemConfig,
    /// The layers, for error messages and for writing the effective configuration.
    pub layers: Layered,
    /// What a valid configuration must still be told (each a sentence naming file and key): a
    /// path that leaves the bridge's limits after its start, and the existence conditions
    /// violated under `controller.enforce_existence_conditions = false`.
    pub warnings: Vec<String>,
    /// Whether the files were the ones compiled into the binary (no `--config` given), not
    /// read from disk: a file of that path on disk, if any, was not read.
    pub embedded: bool,
}

impl LoadedConfig {
    /// The file the user named (the outermost layer).
    pub fn path(&self) -> &Path {
        self.layers
            .files
            .first()
            .map_or(Path::new(""), PathBuf::as_path)
    }

    /// The configuration's origin as a user should read it: the path of the file named, or
    /// `(embedded) <path>` when it is the copy compiled into the binary.
    pub fn origin(&self) -> String {
        if self.embedded {
            format!("(embedded) {}", self.path().display())
        } else {
            self.path().display().to_string()
        }
    }

    /// The effective configuration (all layers and overrides merged) as TOML.
    pub fn effective_toml(&self) -> String {
        toml::to_string(&self.layers.table).unwrap_or_default()
    }
}

/// Command-line overrides, laid over the files before validation.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `--payload-kg`: payload at the tip of the simulated arm.
    pub payload_kg: Option<f64>,
    /// `--system`: the system name (prefix of every bus service).
    pub system_name: Option<String>,
    /// `--mode`: `realtime` or `lockstep`.
    pub mode: Option<bus::Mode>,
}

impl Overrides {
    /// Each override as a layer (a table and the flag it came from), in order.
    fn layers(&self) -> Vec<(Table, &'static str)> {
        let nest = |section: &str, key: &str, value: Value| {
            let inner = Table::from_iter([(key.to_owned(), value)]);
            Table::from_iter([(section.to_owned(), Value::Table(inner))])
        };
        let mut layers = Vec::new();
        if let Some(payload) = self.payload_kg {
            let sim = Table::from_iter([("payload_kg".to_owned(), Value::Float(payload))]);
            layers.push((nest("plant", "sim", Value::Table(sim)), "--payload-kg"));
        }
        if let Some(name) = &self.system_name {
            layers.push((
                nest("system", "name", Value::String(name.clone())),
                "--system",
            ));
        }
        if let Some(mode) = self.mode {
            layers.push((
                nest("runtime", "mode", Value::String(mode.name().to_owned())),
                "--mode",
            ));
        }
        layers
    }
}

/// Reads, merges, overrides and validates a configuration from disk.
pub fn load(path: &Path, overrides: &Overrides) -> Result<LoadedConfig, ConfigError> {
    load_from(path, Source::Disk, overrides)
}

/// The embedded default (the paper's fuzzy-SMC on the simulated arm).
pub fn load_embedded_default(overrides: &Overrides) -> Result<LoadedConfig, ConfigError> {
    load_from(
        Path::new(EMBEDDED_DEFAULT),
        Source::Embedded(EMBEDDED_FILES),
        overrides,
    )
}

/// `path` from disk, or the embedded default when `None`.
pub fn load_or_default(
    path: Option<&Path>,
    overrides: &Overrides,
) -> Result<LoadedConfig, ConfigError> {
    match path {
        Some(p) => load(p, overrides),
        None => load_embedded_default(overrides),
    }
}

/// Reads, merges, overrides and validates a configuration from `source`: every rule, the
/// existence conditions of a sliding law included (unless the configuration opts out, when each
/// violated condition becomes one of [`LoadedConfig::warnings`]).
pub fn load_from(
    path: &Path,
    source: Source,
    overrides: &Overrides,
) -> Result<LoadedConfig, ConfigError> {
    let mut loaded = load_unenforced(path, source, overrides)?;
    let violated = existence_violations(&loaded.config.controller);
    if let Some(first) = violated.first()
        && loaded.config.controller.enforce_existence_conditions
    {
        return Err(invalid(&loaded.layers, violation_error(first)));
    }
    let opt_out = loaded.layers.origin_of(OPT_OUT_KEY);
    let existence = violated
        .iter()
        .map(|c| {
            format!(
                "{}: running gains that violate the existence conditions, because `{OPT_OUT_KEY}` \
                 = false ({}): {}",
                loaded
                    .layers
                    .origin_of(&format!("controller.{}", c.gain_key))
                    .display(),
                opt_out.display(),
                violation_error(c)
            )
        })
        .collect::<Vec<_>>();
    loaded.warnings.extend(existence);
    Ok(loaded)
}

/// The key of the experiment opt-out from the existence conditions.
pub const OPT_OUT_KEY: &str = "controller.enforce_existence_conditions";

/// [`load_from`] from disk without the existence conditions, for `scara check`, which evaluates
/// and reports them itself (and so agrees with every other command).
pub fn load_for_check(path: &Path) -> Result<LoadedConfig, ConfigError> {
    load_unenforced(path, Source::Disk, &Overrides::default())
}

fn load_unenforced(
    path: &Path,
    source: Source,
    overrides: &Overrides,
) -> Result<LoadedConfig, ConfigError> {
    let embedded = matches!(source, Source::Embedded(_));
    let mut layers = layers::load(path, source)?;
    for (table, origin) in overrides.layers() {
        layers.overlay(table, Path::new(origin));
    }
    let config = parse_and_validate(&layers)?;
    let warnings = path_warnings(&config, &layers);
    Ok(LoadedConfig {
        config,
        layers,
        warnings,
        embedded,
    })
}

/// A broken rule, with the file that holds its key.
/// The merged layers as a configuration, every section's rules and the cross rules checked.
fn parse_and_validate(layers: &Layered) -> Result<SystemConfig, ConfigError> {
    let config: SystemConfig = serde_path_to_error::deserialize(Value::Table(layers.table.clone()))
        .map_err(|e| {
            let (key, rule) = describe_serde_error(&e);
            ConfigError::Invalid {
                file: layers.origin_of(&key),
                key,
                rule,
            }
        })?;
    validate(&config).map_err(|e| invalid(layers, e))?;
    Ok(config)
}

fn invalid(layers: &Layered, e: config_rules::InvalidKey) -> ConfigError {
    ConfigError::Invalid {
        file: layers.origin_of(&e.key),
        key: e.key,
        rule: e.rule,
    }
}

/// The existence conditions (Eqs. 5-9) that the gains violate, when the law is a sliding law
/// (the PD baseline does not use the sliding gains).
pub fn existence_violations(cfg: &controller::ControllerConfig) -> Vec<Condition> {
    if !cfg.law.is_sliding() {
        return Vec::new();
    }
    controller::existence::evaluate(cfg)
        .into_iter()
        .filter(|c| !c.holds)
        .collect()
}

/// A violated condition as a rule broken by its gain's key.
pub fn violation_error(c: &Condition) -> config_rules::InvalidKey {
    let side = match c.relation {
        controller::existence::Relation::Less => "below",
        controller::existence::Relation::Greater => "above",
    };
    config_rules::InvalidKey::new(
        format!("controller.{}", c.gain_key),
        format!(
            "violates Eq. {}: must be {side} {:.4} (got {}): {}; `{OPT_OUT_KEY} = false` runs it \
             anyway, as an experiment",
            c.equation,
            c.limit,
            config_rules::show(c.value),
            c.description
        ),
    )
}

/// Key and rule from a deserialisation error: unknown keys, missing keys, wrong types.
fn describe_serde_error(e: &serde_path_to_error::Error<toml::de::Error>) -> (String, String) {
    let path = e.path().to_string();
    let path = if path == "." { String::new() } else { path };
    // toml appends "in `key`" lines; the path already says where.
    let message = e.inner().to_string();
    let message = message.lines().next().unwrap_or_default().trim().to_owned();
    if let Some(field) = message
        .strip_prefix("missing field `")
        .and_then(|rest| rest.strip_suffix('`'))
    {
        let key = if path.is_empty() {
            field.to_owned()
        } else {
            format!("{path}.{field}")
        };
        return (key, "is required but missing".to_owned());
    }
    if message.starts_with("unknown field") {
        return (path, format!("is not a known key ({message})"));
    }
    (path, message)
}

/// Every section's own rules, then the rules that span sections.
pub fn validate(cfg: &SystemConfig) -> Result<(), config_rules::InvalidKey> {
    cfg.system.validate().map_err(|e| e.within("system"))?;
    cfg.runtime.validate().map_err(|e| e.within("runtime"))?;
    cfg.arm.validate().map_err(|e| e.within("arm"))?;
    cfg.planner.validate().map_err(|e| e.within("planner"))?;
    cfg.plant.validate().map_err(|e| e.within("plant"))?;
    cfg.controller
        .validate()
        .map_err(|e| e.within("controller"))?;
    // The estimator is checked against the tick (and the observer's gain computed once) here.
    controller::Estimator::new(
        &cfg.controller.estimator,
        &cfg.controller.identified,
        cfg.system.tick_period_s,
    )
    .map_err(|e| e.within("controller.estimator"))?;
    cfg.monitor.validate().map_err(|e| e.within("monitor"))?;
    cfg.identify
        .validate(cfg.system.tick_period_s)
        .map_err(|e| e.within("identify"))?;
    cfg.metrics.validate().map_err(|e| e.within("metrics"))?;
    cfg.metrics
        .validate_for_period(cfg.system.tick_period_s)
        .map_err(|e| e.within("metrics"))?;
    // The path must be feasible for this arm: the plan is built once here to say so early.
    let plan = cfg.run_path()?;
    cross_checks::commands_pass_the_plant(cfg)?;
    if cfg.plant.kind == PlantKind::Bridge {
        let bridge = cfg.plant.bridge().map_err(|e| e.within("plant"))?;
        if let Some((0, e)) = cross_checks::path_against_the_bridge(&plan, bridge) {
            return Err(e.within("plant.bridge"));
        }
    }
    Ok(())
}

/// What a valid configuration must still be told: a path that leaves the bridge's limits
/// after its start (the safety layer will fault the run there), as a sentence naming the file
/// and the key.
fn path_warnings(cfg: &SystemConfig, layers: &Layered) -> Vec<String> {
    let Some(bridge) = cfg
        .plant
        .bridge
        .as_ref()
        .filter(|_| cfg.plant.kind == PlantKind::Bridge)
    else {
        return Vec::new();
    };
    let Some(plan) = cross_checks::plan_of(cfg) else {
        return Vec::new();
    };
    cross_checks::path_against_the_bridge(&plan, bridge)
        .map(|(_, e)| {
            let e = e.within("plant.bridge");
            format!(
                "{}: `{}`: {}",
                layers.origin_of(&e.key).display(),
                e.key,
                e.rule
            )
        })
        .into_iter()
        .collect()
}
