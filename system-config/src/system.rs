//! The sections the `scara` package owns itself: `[system]` and the choice of plant in `[plant]`.

use config_rules::{InvalidKey, Rule, in_range};
use serde::{Deserialize, Serialize};

/// `[system]`: what every process of a set shares.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SystemSection {
    /// Prefix of every bus service, so two process sets can run side by side.
    pub name: String,
    /// Sample, control and plant period (s).
    pub tick_period_s: f64,
}

impl SystemSection {
    /// Longest system name accepted (it becomes part of shared-memory file names).
    pub const MAX_NAME_LEN: usize = 40;

    /// Whether `name` is a valid system name: 1 to [`MAX_NAME_LEN`](Self::MAX_NAME_LEN)
    /// characters of A-Z, a-z, 0-9, `-` and `_` (it becomes part of shared-memory service and file
    /// names: no `/`, no `.`, nothing a shell or the file system reads specially). The error is
    /// the rule with the name given, for `system.name` and every `--system` flag alike.
    pub fn check_name(name: &str) -> Result<(), String> {
        let ok_chars = name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        if name.is_empty() || name.len() > Self::MAX_NAME_LEN || !ok_chars {
            return Err(format!(
                "must be 1 to {} characters of A-Z, a-z, 0-9, '-' or '_' (got {name:?})",
                Self::MAX_NAME_LEN,
            ));
        }
        Ok(())
    }

    /// Checks the section; keys relative to `[system]`.
    pub fn validate(&self) -> Rule {
        Self::check_name(&self.name).map_err(|rule| InvalidKey::new("name", rule))?;
        in_range("tick_period_s", self.tick_period_s, 1e-4, 0.1)
    }
}

/// Largest `plant.command_limit_v` (V), as every other voltage of the configuration.
pub const MAX_COMMAND_V: f64 = 100.0;

/// Which plant answers the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlantKind {
    /// The simulated arm (`plant-sim`), configured by `[plant.sim]`.
    Sim,
    /// The hardware bridge to a real drive, configured by `[plant.bridge]`.
    Bridge,
}

/// `[plant]`: the simulated arm, or in its place the hardware bridge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    /// Which plant.
    pub kind: PlantKind,
    /// Ticks a late command is stood in for by the last one before zero volts and a fault.
    pub late_command_hold_ticks: u32,
    /// Commands beyond this (V), or not finite, are rejected.
    pub command_limit_v: f64,
    /// The simulated arm; required when `kind = "sim"` (and by the device emulator).
    #[serde(default)]
    pub sim: Option<plant_sim::SimConfig>,
    /// The hardware bridge; required when `kind = "bridge"`.
    #[serde(default)]
    pub bridge: Option<hardware_bridge::BridgeConfig>,
}

impl PlantSection {
    /// The simulated arm's configuration, or the error that says it is missing.
    pub fn sim(&self) -> Result<&plant_sim::SimConfig, InvalidKey> {
        self.sim.as_ref().ok_or_else(|| {
            InvalidKey::new(
                "sim",
                "is required when `plant.kind = \"sim\"`: add a [plant.sim] table",
            )
        })
    }

    /// The bridge's configuration, or the error that says it is missing.
    pub fn bridge(&self) -> Result<&hardware_bridge::BridgeConfig, InvalidKey> {
        self.bridge.as_ref().ok_or_else(|| {
            InvalidKey::new(
                "bridge",
                "is required when `plant.kind = \"bridge\"`: add a [plant.bridge] table",
            )
        })
    }

    /// The late- and bad-command policy of the plant side.
    pub fn command_gate(&self) -> command_gate::CommandGateConfig {
        command_gate::CommandGateConfig {
            hold_ticks: self.late_command_hold_ticks,
            limit_v: self.command_limit_v,
        }
    }

    /// Checks the section; keys relative to `[plant]`.
    pub fn validate(&self) -> Rule {
        config_rules::count_in_range(
            "late_command_hold_ticks",
            self.late_command_hold_ticks,
            0,
            1000,
        )?;
        config_rules::positive_at_most("command_limit_v", self.command_limit_v, MAX_COMMAND_V)?;
        if let Some(sim) = &self.sim {
            sim.validate().map_err(|e| e.within("sim"))?;
        }
        match self.kind {
            PlantKind::Sim => self.sim().map(|_| ()),
            PlantKind::Bridge => self.bridge()?.validate().map_err(|e| e.within("bridge")),
        }
    }
}
