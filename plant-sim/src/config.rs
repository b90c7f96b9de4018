//! `[plant.sim]` and `[plant.sim.non_ideal]`: the simulated arm's configuration and its rules.

use config_rules::{
    InvalidKey, Rule, count_in_range, each_in_range, each_positive_at_most, in_range,
    positive_at_most, show,
};
use serde::{Deserialize, Serialize};

/// Largest accepted `non_ideal.extra_delay_ticks`: the delay line is a fixed array of this many
/// slots, so `advance` never allocates. 100 ticks is 100 ms at 1 kHz, far beyond any drive.
pub const MAX_EXTRA_DELAY_TICKS: u32 = 100;

/// Largest accepted `substeps`: bounds the per-tick cost of [`crate::ScaraPlant::advance`].
pub const MAX_SUBSTEPS: u32 = 1000;

/// Largest link mass (kg): a SCARA link is a few kg to a few tens of kg.
pub const MAX_MASS_KG: f64 = 1000.0;
/// Largest payload at the tip (kg): industrial SCARA arms carry up to about 50 kg.
pub const MAX_PAYLOAD_KG: f64 = 100.0;
/// Largest rotor inertia reflected to the joint (kg·m²).
pub const MAX_ROTOR_INERTIA_KG_M2: f64 = 100.0;
/// Largest viscous damping (kg·m²/s).
pub const MAX_DAMPING: f64 = 1000.0;
/// Largest torque constant, torque per volt at the joint (N·m/V).
pub const MAX_TORQUE_GAIN_NM_PER_V: f64 = 1000.0;
/// Largest Coulomb friction torque (N·m).
pub const MAX_COULOMB_NM: f64 = 1000.0;
/// Largest input saturation (V).
pub const MAX_VOLTAGE_V: f64 = 100.0;
/// Smallest and largest encoder resolution when quantised (counts per joint revolution).
pub const MIN_ENCODER_COUNTS: u32 = 64;
/// See [`MIN_ENCODER_COUNTS`].
pub const MAX_ENCODER_COUNTS: u32 = 1 << 30;
/// Largest standard deviation of the angle noise (rad): 0.1 rad is 5.7°, already no sensor.
pub const MAX_NOISE_Q_RAD: f64 = 0.1;
/// Largest standard deviation of the velocity noise (rad/s).
pub const MAX_NOISE_QD_RAD_S: f64 = 10.0;
/// Largest `initial_offset_rad[i]` in magnitude (rad): 0.5 rad (29°) is far beyond any homing or
/// encoder-zero error; an arm further from the path's start needs a path from where it is.
pub const MAX_INITIAL_OFFSET_RAD: f64 = 0.5;
/// Latest `payload_step.at_s` (s): a week, the longest run `scara launch --duration` accepts.
pub const MAX_PAYLOAD_STEP_AT_S: f64 = 604_800.0;

/// `[plant.sim]`: the nonlinear two-link arm in the horizontal plane (`docs/model.md`, "The
/// plant").
///
/// Link lengths are not here: they belong to `[arm]` and are passed to
/// [`crate::DynamicParameters::from_config`] and [`crate::ScaraPlant::new`] as an argument.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    /// Masses of link 1 and link 2 as uniform rods (Table 2: 15.07, 8.99 kg). Positive.
    pub link_masses_kg: [f64; 2],
    /// λ, scaling the rigid-body terms so that diag M matches Table 4's J at mid-path. Positive.
    pub inertia_scale: f64,
    /// Rotor inertias Jr added to the diagonal of M. Not negative.
    pub rotor_inertia_kg_m2: [f64; 2],
    /// Viscous damping B (Table 4). Not negative.
    pub damping_kg_m2_s: [f64; 2],
    /// Actuator gain k: torque per volt (implied by Table 5). Positive.
    pub gain_nm_per_v: [f64; 2],
    /// Coulomb friction level Fc. Not negative.
    pub coulomb_nm: [f64; 2],
    /// v_s in `Fc tanh(q̇ / v_s)`: the velocity over which Coulomb friction turns on. Positive.
    pub coulomb_smoothing_rad_s: f64,
    /// Input saturation: the applied voltage is clamped to ±`u_max_v`. Positive.
    pub u_max_v: f64,
    /// RK4 substeps per tick, in [1, [`MAX_SUBSTEPS`]].
    pub substeps: u32,
    /// Point mass at the tip of link 2. Not negative.
    pub payload_kg: f64,
    /// Where the arm starts, relative to the configuration it is given (the plan's start): at
    /// rest at `initial_q_rad + initial_offset_rad` ([`crate::ScaraPlant::new`]). Each in
    /// [−[`MAX_INITIAL_OFFSET_RAD`], [`MAX_INITIAL_OFFSET_RAD`]]; [0, 0] (the default): on the path.
    #[serde(default)]
    pub initial_offset_rad: [f64; 2],
    /// A payload picked up mid-run (on top of `payload_kg`); `None` (the default, table absent):
    /// none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload_step: Option<PayloadStep>,
    /// The non-ideal effects; all off when the table is absent.
    #[serde(default)]
    pub non_ideal: NonIdealConfig,
}

/// `[plant.sim.non_ideal]`: what makes a real arm differ from the model. Every key defaults to
/// "off" (zero), and so does a missing table; the noise seed defaults to 0.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NonIdealConfig {
    /// Encoder resolution. 0: exact angles and true velocity; otherwise angles are rounded to the
    /// grid of 2π / counts and velocity is the backward difference of the rounded angles.
    pub encoder_counts_per_rev: u32,
    /// Time constant of a first-order lag between the saturated command and the applied voltage.
    /// 0: none. Not negative.
    pub actuator_lag_s: f64,
    /// Standard deviation of Gaussian noise added to each measured angle. 0: none. Not negative.
    pub noise_q_rad: f64,
    /// Standard deviation of Gaussian noise added to each measured velocity. 0: none. Not negative.
    pub noise_qd_rad_s: f64,
    /// Seed of the noise generator: the same seed gives the same noisy run.
    pub noise_seed: u64,
    /// Transport delay of the command on top of the loop's one tick, in [0,
    /// [`MAX_EXTRA_DELAY_TICKS`]].
    pub extra_delay_ticks: u32,
}

/// `plant.sim.payload_step = { at_s, kg }`: at `at_s` the tip picks up `kg` more, as when the
/// arm grips a part: from tick round(`at_s` / period) on, the plant integrates with the inertia
/// parameters of `payload_kg + kg` ([`crate::ScaraPlant::advance`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadStep {
    /// When the payload is picked up, counted from the plant's tick 0 (s), in [0,
    /// [`MAX_PAYLOAD_STEP_AT_S`]].
    pub at_s: f64,
    /// The mass picked up (kg), in (0, [`MAX_PAYLOAD_KG`]]; with `payload_kg` at most
    /// [`MAX_PAYLOAD_KG`] in all.
    pub kg: f64,
}

impl PayloadStep {
    /// The first tick integrated with the payload: round(`at_s` / `period_s`).
    pub fn tick(&self, period_s: f64) -> u64 {
        // `as` saturates; `at_s` is validated finite and not negative.
        (self.at_s / period_s).round() as u64
    }

    /// Checks both values and the tip's total with `payload_kg`; keys relative to the table.
    pub fn validate(&self, payload_kg: f64) -> Rule {
        in_range("at_s", self.at_s, 0.0, MAX_PAYLOAD_STEP_AT_S)?;
        positive_at_most("kg", self.kg, MAX_PAYLOAD_KG)?;
        let total_kg = payload_kg + self.kg;
        if total_kg > MAX_PAYLOAD_KG {
            return Err(InvalidKey::new(
                "kg",
                format!(
                    "with payload_kg = {} the tip would carry {} kg, more than {} kg (got {})",
                    show(payload_kg),
                    show(total_kg),
                    show(MAX_PAYLOAD_KG),
                    show(self.kg)
                ),
            ));
        }
        Ok(())
    }
}

impl SimConfig {
    /// Checks every value; keys are relative to `[plant.sim]` (`non_ideal.actuator_lag_s`).
    pub fn validate(&self) -> Result<(), InvalidKey> {
        each_positive_at_most("link_masses_kg", &self.link_masses_kg, MAX_MASS_KG)?;
        positive_at_most("inertia_scale", self.inertia_scale, 10.0)?;
        each_in_range(
            "rotor_inertia_kg_m2",
            &self.rotor_inertia_kg_m2,
            0.0,
            MAX_ROTOR_INERTIA_KG_M2,
        )?;
        each_in_range("damping_kg_m2_s", &self.damping_kg_m2_s, 0.0, MAX_DAMPING)?;
        each_positive_at_most(
            "gain_nm_per_v",
            &self.gain_nm_per_v,
            MAX_TORQUE_GAIN_NM_PER_V,
        )?;
        each_in_range("coulomb_nm", &self.coulomb_nm, 0.0, MAX_COULOMB_NM)?;
        positive_at_most(
            "coulomb_smoothing_rad_s",
            self.coulomb_smoothing_rad_s,
            10.0,
        )?;
        positive_at_most("u_max_v", self.u_max_v, MAX_VOLTAGE_V)?;
        count_in_range("substeps", self.substeps, 1, MAX_SUBSTEPS)?;
        in_range("payload_kg", self.payload_kg, 0.0, MAX_PAYLOAD_KG)?;
        each_in_range(
            "initial_offset_rad",
            &self.initial_offset_rad,
            -MAX_INITIAL_OFFSET_RAD,
            MAX_INITIAL_OFFSET_RAD,
        )?;
        if let Some(step) = &self.payload_step {
            step.validate(self.payload_kg)
                .map_err(|e| e.within("payload_step"))?;
        }
        self.non_ideal.validate().map_err(|e| e.within("non_ideal"))
    }
}

impl NonIdealConfig {
    /// Checks every value; keys are relative to `[plant.sim.non_ideal]`.
    pub fn validate(&self) -> Rule {
        // Any count is a valid grid; 0 means off.
        let counts = self.encoder_counts_per_rev;
        if counts != 0 && !(MIN_ENCODER_COUNTS..=MAX_ENCODER_COUNTS).contains(&counts) {
            return Err(InvalidKey::new(
                "encoder_counts_per_rev",
                format!(
                    "must be 0 (exact angles) or lie in [{MIN_ENCODER_COUNTS}, \
                     {MAX_ENCODER_COUNTS}] (got {counts})"
                ),
            ));
        }
        in_range("actuator_lag_s", self.actuator_lag_s, 0.0, 1.0)?;
        in_range("noise_q_rad", self.noise_q_rad, 0.0, MAX_NOISE_Q_RAD)?;
        in_range(
            "noise_qd_rad_s",
            self.noise_qd_rad_s,
            0.0,
            MAX_NOISE_QD_RAD_S,
        )?;
        count_in_range(
            "extra_delay_ticks",
            self.extra_delay_ticks,
            0,
            MAX_EXTRA_DELAY_TICKS,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::paper_config;

    #[test]
    fn paper_common_plant_sim_table_deserializes() {
        let cfg = paper_config();
        assert_eq!(cfg.link_masses_kg, [15.07, 8.99]);
        assert_eq!(cfg.inertia_scale, 0.116765);
        assert_eq!(cfg.rotor_inertia_kg_m2, [0.0, 0.030128]);
        assert_eq!(cfg.damping_kg_m2_s, [1.2703, 0.7864]);
        assert_eq!(cfg.gain_nm_per_v, [4.776, 1.2705]);
        assert_eq!(cfg.coulomb_nm, [0.20, 0.05]);
        assert_eq!(cfg.coulomb_smoothing_rad_s, 0.01);
        assert_eq!(cfg.u_max_v, 10.0);
        assert_eq!(cfg.substeps, 10);
        assert_eq!(cfg.payload_kg, 0.0);
        // The paper configs switch every non-ideal effect off; only the seed is set.
        assert_eq!(
            cfg.non_ideal,
            NonIdealConfig {
                noise_seed: 1,
                ..NonIdealConfig::default()
            }
        );
        assert_eq!(cfg.validate(), Ok(()));
    }

    fn paper_toml_without_non_ideal() -> String {
        r#"
            link_masses_kg = [15.07, 8.99]
            inertia_scale = 0.116765
            rotor_inertia_kg_m2 = [0.0, 0.030128]
            damping_kg_m2_s = [1.2703, 0.7864]
            gain_nm_per_v = [4.776, 1.2705]
            coulomb_nm = [0.20, 0.05]
            coulomb_smoothing_rad_s = 0.01
            u_max_v = 10.0
            substeps = 10
            payload_kg = 0.0
        "#
        .to_owned()
    }

    #[test]
    fn missing_non_ideal_table_means_all_off() {
        let cfg: SimConfig = toml::from_str(&paper_toml_without_non_ideal()).unwrap();
        assert_eq!(cfg.non_ideal, NonIdealConfig::default());
        assert_eq!(cfg.non_ideal.encoder_counts_per_rev, 0);
        assert_eq!(cfg.non_ideal.actuator_lag_s, 0.0);
        assert_eq!(cfg.non_ideal.noise_q_rad, 0.0);
        assert_eq!(cfg.non_ideal.noise_qd_rad_s, 0.0);
        assert_eq!(cfg.non_ideal.extra_delay_ticks, 0);
    }

    #[test]
    fn partial_non_ideal_table_defaults_the_rest() {
        let text = paper_toml_without_non_ideal() + "[non_ideal]\nactuator_lag_s = 0.002\n";
        let cfg: SimConfig = toml::from_str(&text).unwrap();
        assert_eq!(
            cfg.non_ideal,
            NonIdealConfig {
                actuator_lag_s: 0.002,
                ..NonIdealConfig::default()
            }
        );
    }

    #[test]
    fn the_disturbances_are_off_by_default() {
        let cfg: SimConfig = toml::from_str(&paper_toml_without_non_ideal()).unwrap();
        assert_eq!(cfg.initial_offset_rad, [0.0, 0.0]);
        assert_eq!(cfg.payload_step, None);
        let shipped = paper_config();
        assert_eq!(shipped.initial_offset_rad, [0.0, 0.0]);
        assert_eq!(shipped.payload_step, None);
    }

    #[test]
    fn the_disturbance_keys_deserialize() {
        let text = paper_toml_without_non_ideal()
            + "initial_offset_rad = [0.02, -0.01]\npayload_step = { at_s = 1.0, kg = 4.0 }\n";
        let cfg: SimConfig = toml::from_str(&text).unwrap();
        assert_eq!(cfg.initial_offset_rad, [0.02, -0.01]);
        assert_eq!(cfg.payload_step, Some(PayloadStep { at_s: 1.0, kg: 4.0 }));
        assert_eq!(cfg.validate(), Ok(()));
        // A table written out in full is the same.
        let text = paper_toml_without_non_ideal() + "[payload_step]\nat_s = 1.0\nkg = 4.0\n";
        let full: SimConfig = toml::from_str(&text).unwrap();
        assert_eq!(full.payload_step, cfg.payload_step);
    }

    #[test]
    fn the_payload_step_table_refuses_unknown_and_missing_keys() {
        let typo = paper_toml_without_non_ideal() + "payload_step = { at = 1.0, kg = 4.0 }\n";
        let err = toml::from_str::<SimConfig>(&typo).unwrap_err();
        assert!(err.to_string().contains("unknown field `at`"), "{err}");
        let missing = paper_toml_without_non_ideal() + "payload_step = { at_s = 1.0 }\n";
        let err = toml::from_str::<SimConfig>(&missing).unwrap_err();
        assert!(err.to_string().contains("kg"), "{err}");
        let one_axis = paper_toml_without_non_ideal() + "initial_offset_rad = [0.02]\n";
        assert!(toml::from_str::<SimConfig>(&one_axis).is_err());
    }

    #[test]
    fn the_payload_step_tick_is_rounded() {
        let step = |at_s| PayloadStep { at_s, kg: 1.0 };
        assert_eq!(step(0.0).tick(0.001), 0);
        assert_eq!(step(1.0).tick(0.001), 1000);
        assert_eq!(step(0.0496).tick(0.001), 50);
        assert_eq!(step(0.0504).tick(0.001), 50);
        assert_eq!(step(MAX_PAYLOAD_STEP_AT_S).tick(1e-4), 6_048_000_000);
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let typo = paper_toml_without_non_ideal() + "substep = 5\n";
        let err = toml::from_str::<SimConfig>(&typo).unwrap_err();
        assert!(err.to_string().contains("substep"), "{err}");
        let typo = paper_toml_without_non_ideal() + "[non_ideal]\nnoise_q = 0.1\n";
        let err = toml::from_str::<SimConfig>(&typo).unwrap_err();
        assert!(err.to_string().contains("noise_q"), "{err}");
    }

    #[test]
    fn missing_required_key_is_rejected() {
        let text = paper_toml_without_non_ideal().replace("u_max_v = 10.0", "");
        let err = toml::from_str::<SimConfig>(&text).unwrap_err();
        assert!(err.to_string().contains("u_max_v"), "{err}");
    }

    /// Applies `edit` to the paper config and returns the key validation names.
    fn rejected_key(edit: impl FnOnce(&mut SimConfig)) -> String {
        let mut cfg = paper_config();
        edit(&mut cfg);
        cfg.validate().unwrap_err().key
    }

    #[test]
    fn validation_names_the_bad_key() {
        assert_eq!(
            rejected_key(|c| c.link_masses_kg[1] = -8.99),
            "link_masses_kg[1]"
        );
        assert_eq!(
            rejected_key(|c| c.link_masses_kg[0] = 0.0),
            "link_masses_kg[0]"
        );
        assert_eq!(
            rejected_key(|c| c.inertia_scale = f64::NAN),
            "inertia_scale"
        );
        assert_eq!(
            rejected_key(|c| c.rotor_inertia_kg_m2[1] = -1e-6),
            "rotor_inertia_kg_m2[1]"
        );
        assert_eq!(
            rejected_key(|c| c.damping_kg_m2_s[0] = -1.0),
            "damping_kg_m2_s[0]"
        );
        assert_eq!(
            rejected_key(|c| c.gain_nm_per_v[1] = 0.0),
            "gain_nm_per_v[1]"
        );
        assert_eq!(rejected_key(|c| c.coulomb_nm[0] = -0.2), "coulomb_nm[0]");
        assert_eq!(
            rejected_key(|c| c.coulomb_smoothing_rad_s = 0.0),
            "coulomb_smoothing_rad_s"
        );
        assert_eq!(rejected_key(|c| c.u_max_v = -10.0), "u_max_v");
        assert_eq!(rejected_key(|c| c.u_max_v = f64::INFINITY), "u_max_v");
        assert_eq!(rejected_key(|c| c.substeps = 0), "substeps");
        assert_eq!(rejected_key(|c| c.substeps = MAX_SUBSTEPS + 1), "substeps");
        assert_eq!(rejected_key(|c| c.payload_kg = -4.0), "payload_kg");
        assert_eq!(rejected_key(|c| c.payload_kg = 1e300), "payload_kg");
        assert_eq!(
            rejected_key(|c| c.initial_offset_rad[1] = 0.6),
            "initial_offset_rad[1]"
        );
        assert_eq!(
            rejected_key(|c| c.initial_offset_rad[0] = -0.5001),
            "initial_offset_rad[0]"
        );
        assert_eq!(
            rejected_key(|c| c.initial_offset_rad[0] = f64::NAN),
            "initial_offset_rad[0]"
        );
        let step = |at_s, kg| Some(PayloadStep { at_s, kg });
        assert_eq!(
            rejected_key(|c| c.payload_step = step(-0.001, 4.0)),
            "payload_step.at_s"
        );
        assert_eq!(
            rejected_key(|c| c.payload_step = step(f64::INFINITY, 4.0)),
            "payload_step.at_s"
        );
        assert_eq!(
            rejected_key(|c| c.payload_step = step(MAX_PAYLOAD_STEP_AT_S * 2.0, 4.0)),
            "payload_step.at_s"
        );
        assert_eq!(
            rejected_key(|c| c.payload_step = step(1.0, 0.0)),
            "payload_step.kg"
        );
        assert_eq!(
            rejected_key(|c| c.payload_step = step(1.0, f64::NAN)),
            "payload_step.kg"
        );
        assert_eq!(
            rejected_key(|c| c.payload_step = step(1.0, 1e300)),
            "payload_step.kg"
        );
        assert_eq!(
            rejected_key(|c| {
                c.payload_kg = 60.0;
                c.payload_step = step(1.0, 50.0);
            }),
            "payload_step.kg"
        );
        assert_eq!(
            rejected_key(|c| c.non_ideal.noise_q_rad = 1e300),
            "non_ideal.noise_q_rad"
        );
        assert_eq!(
            rejected_key(|c| c.non_ideal.encoder_counts_per_rev = 1),
            "non_ideal.encoder_counts_per_rev"
        );
        assert_eq!(
            rejected_key(|c| c.non_ideal.actuator_lag_s = -0.001),
            "non_ideal.actuator_lag_s"
        );
        assert_eq!(
            rejected_key(|c| c.non_ideal.actuator_lag_s = f64::INFINITY),
            "non_ideal.actuator_lag_s"
        );
        assert_eq!(
            rejected_key(|c| c.non_ideal.noise_q_rad = -1e-3),
            "non_ideal.noise_q_rad"
        );
        assert_eq!(
            rejected_key(|c| c.non_ideal.noise_qd_rad_s = f64::NAN),
            "non_ideal.noise_qd_rad_s"
        );
        assert_eq!(
            rejected_key(|c| c.non_ideal.extra_delay_ticks = MAX_EXTRA_DELAY_TICKS + 1),
            "non_ideal.extra_delay_ticks"
        );
    }

    #[test]
    fn validation_states_the_rule_and_the_value() {
        let mut cfg = paper_config();
        cfg.non_ideal.extra_delay_ticks = 500;
        let err = cfg.validate().unwrap_err();
        assert!(err.rule.contains("500"), "{err}");
        assert!(
            err.rule.contains(&MAX_EXTRA_DELAY_TICKS.to_string()),
            "{err}"
        );
    }

    #[test]
    fn the_tip_total_rule_says_what_the_tip_would_carry() {
        let mut cfg = paper_config();
        cfg.payload_kg = 60.0;
        cfg.payload_step = Some(PayloadStep {
            at_s: 1.0,
            kg: 50.0,
        });
        let err = cfg.validate().unwrap_err();
        assert!(err.rule.contains("payload_kg = 60"), "{err}");
        assert!(err.rule.contains("110 kg"), "{err}");
        assert!(err.rule.contains("(got 50)"), "{err}");
        let mut cfg = paper_config();
        cfg.initial_offset_rad = [0.7, 0.0];
        let err = cfg.validate().unwrap_err();
        assert_eq!(err.rule, "must lie in [-0.5, 0.5] (got 0.7)");
    }

    #[test]
    fn validation_accepts_the_limits() {
        let mut cfg = paper_config();
        cfg.initial_offset_rad = [-MAX_INITIAL_OFFSET_RAD, MAX_INITIAL_OFFSET_RAD];
        cfg.payload_kg = 40.0;
        cfg.payload_step = Some(PayloadStep {
            at_s: 0.0,
            kg: MAX_PAYLOAD_KG - 40.0,
        });
        assert_eq!(cfg.validate(), Ok(()));
        cfg.payload_step = Some(PayloadStep {
            at_s: MAX_PAYLOAD_STEP_AT_S,
            kg: 1e-9,
        });
        assert_eq!(cfg.validate(), Ok(()));
        cfg.substeps = 1;
        cfg.damping_kg_m2_s = [0.0, 0.0];
        cfg.coulomb_nm = [0.0, 0.0];
        cfg.non_ideal = NonIdealConfig {
            encoder_counts_per_rev: 4096,
            actuator_lag_s: 0.002,
            noise_q_rad: 1e-4,
            noise_qd_rad_s: 1e-2,
            noise_seed: u64::MAX,
            extra_delay_ticks: MAX_EXTRA_DELAY_TICKS,
        };
        assert_eq!(cfg.validate(), Ok(()));
    }
}
