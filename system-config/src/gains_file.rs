//! A gains file (`scara ctl gains FILE`): new gains for the running set, written as a layer of
//! its configuration that holds gains only: `[controller.axis1]`, `[controller.axis2]` (the
//! switching lines and gains, the dead zones, the fuzzy scaling, the PD gains),
//! `[controller.hierarchy]` and `[controller.fuzzy_rule_base]`. It lies over the set's own
//! configuration (each gains file over that, not over the previous one) and must pass every rule
//! `scara check` applies, the existence conditions (Eqs. 5-9) included as for a sliding law
//! whatever law runs now (a switch may bring one), unless the configuration opts out.

use std::path::Path;

use config_rules::InvalidKey;
use toml::{Table, Value};

use super::{ConfigError, LoadedConfig, SystemConfig};

/// The tables of `[controller]` a gains file may hold.
pub const GAIN_TABLES: [&str; 4] = ["axis1", "axis2", "hierarchy", "fuzzy_rule_base"];

/// The gains `text` holds, as a configuration layer; an error names the key that is no gain
/// (or says why the text is not TOML).
pub fn gains_table(text: &str) -> Result<Table, InvalidKey> {
    let table: Table = text.parse().map_err(|e: toml::de::Error| {
        InvalidKey::new("", format!("is not TOML: {}", e.message()))
    })?;
    if let Some(key) = table.keys().find(|k| *k != "controller") {
        return Err(InvalidKey::new(
            key.as_str(),
            "is not a gain: a gains file holds [controller] gain tables only",
        ));
    }
    let Some(controller) = table.get("controller") else {
        return Err(InvalidKey::new(
            "controller",
            "is missing: no gains to load",
        ));
    };
    let Value::Table(controller) = controller else {
        return Err(InvalidKey::new("controller", "must be a table"));
    };
    if let Some(key) = controller
        .keys()
        .find(|k| !GAIN_TABLES.contains(&k.as_str()))
    {
        let why = match key.as_str() {
            "law" => "is not a gain: switch the law with `scara ctl law`".to_owned(),
            _ => format!(
                "is not a gain: a gains file holds [controller.{}] tables only",
                GAIN_TABLES.join("], [controller.")
            ),
        };
        return Err(InvalidKey::new(format!("controller.{key}"), why));
    }
    Ok(table)
}

/// The set's configuration `loaded` with `gains` over it (from the file `origin`, as errors name
/// it), checked by `scara check`'s rules.
pub fn with_gains(
    loaded: &LoadedConfig,
    gains: Table,
    origin: &Path,
) -> Result<SystemConfig, ConfigError> {
    let mut layers = loaded.layers.clone();
    layers.overlay(gains, origin);
    let config = super::parse_and_validate(&layers)?;
    let mut as_sliding = config.controller.clone();
    if !as_sliding.law.is_sliding() {
        as_sliding.law = controller::Law::Fsmc;
    }
    if let Some(first) = super::existence_violations(&as_sliding).first()
        && config.controller.enforce_existence_conditions
    {
        return Err(super::invalid(&layers, super::violation_error(first)));
    }
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gains_file_holds_gain_tables_only() {
        let ok = "[controller.axis1.sliding]\nc_per_s = 5.0\n[controller.hierarchy]\naxis1_sliding_entry_s = 0.1\n";
        assert!(gains_table(ok).is_ok());
        for (text, key) in [
            ("[controller]\nlaw = \"pd\"\n", "controller.law"),
            ("[controller]\nu_limit_v = 5.0\n", "controller.u_limit_v"),
            (
                "[controller.estimator]\nkind = \"observer\"\n",
                "controller.estimator",
            ),
            ("[planner]\nmove_s = 1.0\n", "planner"),
            ("", "controller"),
            ("controller = 3", "controller"),
            ("[controller", ""),
        ] {
            let err = gains_table(text).expect_err(text);
            assert_eq!(err.key, key, "{text}: {err}");
        }
        let law = gains_table("[controller]\nlaw = \"pd\"\n").expect_err("law");
        assert!(law.rule.contains("scara ctl law"), "{law}");
    }
}
