//! The `[controller]` section of the configuration: its serde types and their validation.
//!
//! Every key is required unless its doc names a default. Every error names its key relative to
//! `[controller]` (`axis1.sliding.c_per_s`); the loader adds the `controller.` prefix and the file.

use config_rules::{
    InvalidKey, Rule, each_in_range, each_positive_at_most, in_range, positive_at_most, show,
};
use serde::{Deserialize, Serialize};

use crate::estimator::EstimatorConfig;
use crate::fuzzy::RuleBaseConfig;

/// Which control law runs (`controller.law`).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    Serialize,
    Deserialize,
    strum::IntoStaticStr,
    strum::EnumIter,
)]
#[serde(rename_all = "kebab-case")]
#[strum(serialize_all = "kebab-case")]
pub enum Law {
    /// `"fsmc"`: fuzzy-sliding mode control (Eq. 11), the paper's proposal.
    Fsmc,
    /// `"smc-two-dead-zones"`: sliding mode control (Eq. 4) with two dead zones, the paper's reference.
    SmcTwoDeadZones,
    /// `"pd"`: PD + feed-forward on the identified model, a baseline not in the paper.
    Pd,
}

impl Law {
    /// Every law, in a fixed order.
    pub const ALL: [Law; 3] = [Law::Fsmc, Law::SmcTwoDeadZones, Law::Pd];

    /// The configuration spelling (`"fsmc"`, `"smc-two-dead-zones"`, `"pd"`).
    pub fn name(self) -> &'static str {
        self.into()
    }

    /// Whether the law is a sliding-mode law (and so runs the hierarchy).
    pub fn is_sliding(self) -> bool {
        matches!(self, Law::Fsmc | Law::SmcTwoDeadZones)
    }

    /// The stable wire code (1 `fsmc`, 2 `smc-two-dead-zones`, 3 `pd`; 0 is no law): the
    /// command's `law` byte and the `law` request's argument (`docs/messages.md`). Never
    /// renumber.
    pub fn code(self) -> u8 {
        match self {
            Law::Fsmc => 1,
            Law::SmcTwoDeadZones => 2,
            Law::Pd => 3,
        }
    }

    /// The law of a wire code; `None` for a code no law has.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.code() == code)
    }

    /// The next law of the operator's cycle fsmc → smc-two-dead-zones → pd → fsmc.
    pub fn next(self) -> Self {
        match self {
            Law::Fsmc => Law::SmcTwoDeadZones,
            Law::SmcTwoDeadZones => Law::Pd,
            Law::Pd => Law::Fsmc,
        }
    }
}

impl std::fmt::Display for Law {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Largest voltage any key accepts (V): far above a servo drive's ±10 V command input, below
/// anything an amplifier of a two-axis SCARA arm delivers.
pub const MAX_VOLTAGE_V: f64 = 100.0;
/// Largest gain of the linear parts of the laws (α, β, γ, M2, PD, axis-2 proportional): 10⁴ V per
/// rad (or rad/s, rad/s²); 1 mrad of error would already ask for 10 V.
pub const MAX_GAIN: f64 = 1e4;
/// Largest identified inertia (kg·m²): a 5 m, 100 kg link is 830 kg·m²; a SCARA is far below.
pub const MAX_INERTIA_KG_M2: f64 = 100.0;
/// Largest identified damping (kg·m²/s) and torque constant (N·m/V).
pub const MAX_DAMPING_OR_TORQUE_GAIN: f64 = 1000.0;

fn default_enforce() -> bool {
    true
}

/// `[controller]`: the whole controller section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// The control law; set by the file that extends `paper-common.toml`.
    pub law: Law,
    /// The output is clamped to ±`u_limit_v` volts. Positive.
    pub u_limit_v: f64,
    /// When the references stop, the controller brings the reference to rest at this
    /// deceleration per axis (rad/s²), then holds that position ([`crate::ReferenceFeed`]).
    /// Positive.
    pub hold_deceleration_rad_s2: f64,
    /// `[controller.identified]`: the linear model the gains were designed on (Eq. 1, Table 4).
    pub identified: IdentifiedModel,
    /// `[controller.hierarchy]`: the hybrid hierarchy (Section 2.1).
    pub hierarchy: HierarchyConfig,
    /// `[controller.axis1]`: parameters of axis 1.
    pub axis1: AxisConfig,
    /// `[controller.axis2]`: parameters of axis 2.
    pub axis2: AxisConfig,
    /// `[controller.fuzzy_rule_base]`: Table 1, Fig. 9, Eqs. 12-13; shared by both axes. The
    /// fuzzy-SMC feeds it exactly 2 inputs, `s_f` then `ṡ_f`; validated under every law.
    pub fuzzy_rule_base: RuleBaseConfig,
    /// Whether a sliding law refuses gains that violate the existence conditions (Eqs. 5-9,
    /// [`crate::existence`]). Default `true`; `false` is the explicit opt-out for experiments:
    /// the gains run, and every violated condition is logged as a warning.
    #[serde(default = "default_enforce")]
    pub enforce_existence_conditions: bool,
    /// `[controller.estimator]`: what sits between the encoder and the law, and what the
    /// controller is told of its sensor. Optional; default `kind = "none"` (the measured state).
    #[serde(default)]
    pub estimator: EstimatorConfig,
}

/// `[controller.identified]`: the identified linear model `J θ̈ + B θ̇ + F = k u` (Eq. 1), per axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentifiedModel {
    /// J, the linear part of the inertia of link and motor (Table 4). Positive.
    pub inertia_kg_m2: [f64; 2],
    /// B, the equivalent damping (Table 4). Positive.
    pub damping_kg_m2_s: [f64; 2],
    /// k, torque per volt of control input (implied by Table 5). Positive.
    pub gain_nm_per_v: [f64; 2],
}

/// `[controller.hierarchy]`: the hybrid hierarchy of Section 2.1; axis 1 is the highest order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HierarchyConfig {
    /// Axis 2 runs `u2 = -gain · e2` until axis 1 enters its quasi-sliding band. Not negative.
    pub axis2_proportional_gain_v_per_rad: f64,
    /// Axis 2 switches to sliding mode (latched) once `|s1|` is below this. Positive.
    pub axis1_sliding_entry_s: f64,
}

/// `[controller.axisN]`: the parameters of one axis for every law.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisConfig {
    /// Switching line and switching gains (Eqs. 3-4).
    pub sliding: SlidingConfig,
    /// The two dead zones of the reference SMC.
    pub dead_zones: DeadZonesConfig,
    /// Scaling factors and dead zone of the fuzzy-SMC (Eq. 11).
    pub fuzzy: FuzzyScalingConfig,
    /// Gains of the PD baseline.
    pub pd: PdConfig,
}

/// `[controller.axisN.sliding]`: Eq. 3 and Eq. 4. Pairs are (value when s·x > 0, value when s·x < 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlidingConfig {
    /// c, the slope of the switching line `s = c e + ė` (Eq. 3). Positive.
    pub c_per_s: f64,
    /// (α1, α2): ψα of Eq. 4, selected by the sign of s·e.
    pub alpha_v_per_rad: [f64; 2],
    /// (β1, β2): ψβ of Eq. 4, selected by the sign of s·θ̇d.
    pub beta_v_s_per_rad: [f64; 2],
    /// (γ1, γ2): ψγ of Eq. 4, selected by the sign of s·θ̈d.
    pub gamma_v_s2_per_rad: [f64; 2],
    /// M1 of ψf (Eq. 4) outside every dead zone. Not negative.
    pub m1_v: f64,
    /// M2 of ψf (Eq. 4). Not negative.
    pub m2_v_per_rad: f64,
}

/// `[controller.axisN.dead_zones]`: two nested zones on D (Eq. 10) in which M1 is reduced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeadZonesConfig {
    /// Outer zone: D ≤ eps1 uses `m1_eps1_v`. Positive.
    pub eps1: f64,
    /// M1 inside the outer zone. Not negative, at most `sliding.m1_v`.
    pub m1_eps1_v: f64,
    /// Inner zone: D ≤ eps2 uses `m1_eps2_v`. Positive, less than `eps1`.
    pub eps2: f64,
    /// M1 inside the inner zone. Not negative, at most `m1_eps1_v`.
    pub m1_eps2_v: f64,
}

/// `[controller.axisN.fuzzy]`: scaling factors K1, K2, K3 and the fuzzy dead zone (Eq. 11).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzyScalingConfig {
    /// K1: `s_f = K1 s`. Positive.
    pub k1: f64,
    /// K2: `ṡ_f = K2 (s_k − s_(k−1))`, the per-sample change. Positive.
    pub k2: f64,
    /// K3: `ψfuzzy = K3 · u_f`. Positive.
    pub k3_v: f64,
    /// The fuzzy dead zone on D (Eq. 10). Optional; default `1 / (K1 √(c² + 1))`, where `s_f`
    /// reaches the edge of its universe. Positive when given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zone_d: Option<f64>,
}

impl FuzzyScalingConfig {
    /// The fuzzy dead zone for a switching line of slope `c_per_s`: `zone_d`, or its default
    /// `1 / (K1 √(c² + 1))`.
    pub fn zone_d(&self, c_per_s: f64) -> f64 {
        self.zone_d
            .unwrap_or_else(|| 1.0 / (self.k1 * (c_per_s * c_per_s + 1.0).sqrt()))
    }
}

/// `[controller.axisN.pd]`: gains of the PD + feed-forward baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdConfig {
    /// Proportional gain. Not negative.
    pub kp_v_per_rad: f64,
    /// Derivative gain. Not negative.
    pub kd_v_s_per_rad: f64,
}

impl ControllerConfig {
    /// The parameters of axis `i`, **0-based** like the per-axis vectors (`0` is axis 1, `1` is
    /// axis 2).
    ///
    /// # Panics
    /// If `i > 1`: the arm has two axes; any other index is a programming error.
    pub fn axis(&self, i: usize) -> &AxisConfig {
        match i {
            0 => &self.axis1,
            1 => &self.axis2,
            _ => panic!("axis index {i} out of range: the arm has axes 0 and 1"),
        }
    }

    /// The fuzzy rule base axis `i` (**0-based**) runs. Both axes share `fuzzy_rule_base` (the
    /// paper uses one rule table, with per-axis scaling factors); this is the one place that would
    /// change if an axis got a rule base of its own.
    ///
    /// # Panics
    /// If `i > 1`, as [`axis`](Self::axis).
    pub fn rule_base_for_axis(&self, i: usize) -> &RuleBaseConfig {
        assert!(
            i < 2,
            "axis index {i} out of range: the arm has axes 0 and 1"
        );
        &self.fuzzy_rule_base
    }

    /// Checks every rule of the section; the error names the key relative to `[controller]`.
    pub fn validate(&self) -> Result<(), InvalidKey> {
        positive_at_most("u_limit_v", self.u_limit_v, MAX_VOLTAGE_V)?;
        positive_at_most(
            "hold_deceleration_rad_s2",
            self.hold_deceleration_rad_s2,
            1000.0,
        )?;
        self.identified
            .validate()
            .map_err(|e| e.within("identified"))?;
        self.hierarchy
            .validate()
            .map_err(|e| e.within("hierarchy"))?;
        self.axis1.validate().map_err(|e| e.within("axis1"))?;
        self.axis2.validate().map_err(|e| e.within("axis2"))?;
        for (name, axis) in [("axis1", &self.axis1), ("axis2", &self.axis2)] {
            axis.validate_against_clamp(self.u_limit_v)
                .map_err(|e| e.within(name))?;
        }
        self.fuzzy_rule_base
            .validate()
            .map_err(|e| e.within("fuzzy_rule_base"))?;
        let inputs = self.fuzzy_rule_base.inputs.len();
        if inputs != 2 {
            return Err(InvalidKey::new(
                "fuzzy_rule_base.inputs",
                format!("the fuzzy-SMC feeds exactly 2 inputs, s_f then sdot_f (got {inputs})"),
            ));
        }
        Ok(())
    }
}

impl IdentifiedModel {
    /// Checks the model; keys relative to `[controller.identified]`.
    pub fn validate(&self) -> Rule {
        each_positive_at_most("inertia_kg_m2", &self.inertia_kg_m2, MAX_INERTIA_KG_M2)?;
        each_positive_at_most(
            "damping_kg_m2_s",
            &self.damping_kg_m2_s,
            MAX_DAMPING_OR_TORQUE_GAIN,
        )?;
        each_positive_at_most(
            "gain_nm_per_v",
            &self.gain_nm_per_v,
            MAX_DAMPING_OR_TORQUE_GAIN,
        )
    }
}

impl HierarchyConfig {
    /// Checks the hierarchy; keys relative to `[controller.hierarchy]`.
    pub fn validate(&self) -> Rule {
        in_range(
            "axis2_proportional_gain_v_per_rad",
            self.axis2_proportional_gain_v_per_rad,
            0.0,
            MAX_GAIN,
        )?;
        positive_at_most("axis1_sliding_entry_s", self.axis1_sliding_entry_s, 100.0)
    }
}

impl AxisConfig {
    /// Checks one axis; keys relative to `[controller.axisN]`.
    pub fn validate(&self) -> Rule {
        self.sliding.validate().map_err(|e| e.within("sliding"))?;
        self.dead_zones
            .validate(self.sliding.m1_v)
            .map_err(|e| e.within("dead_zones"))?;
        self.fuzzy.validate().map_err(|e| e.within("fuzzy"))?;
        self.pd.validate().map_err(|e| e.within("pd"))
    }

    /// The switching gains in volts against the output clamp `u_limit_v`: a gain beyond it
    /// never acts (the output saturates first). Keys relative to `[controller.axisN]`.
    pub fn validate_against_clamp(&self, u_limit_v: f64) -> Rule {
        for (key, value) in [
            ("sliding.m1_v", self.sliding.m1_v),
            ("fuzzy.k3_v", self.fuzzy.k3_v),
        ] {
            if value > u_limit_v {
                return Err(InvalidKey::new(
                    key,
                    format!(
                        "must not exceed the output clamp u_limit_v = {} V (got {})",
                        show(u_limit_v),
                        show(value)
                    ),
                ));
            }
        }
        Ok(())
    }
}

impl SlidingConfig {
    /// Checks the switching line and gains; keys relative to `[controller.axisN.sliding]`.
    pub fn validate(&self) -> Rule {
        positive_at_most("c_per_s", self.c_per_s, MAX_GAIN)?;
        each_in_range(
            "alpha_v_per_rad",
            &self.alpha_v_per_rad,
            -MAX_GAIN,
            MAX_GAIN,
        )?;
        each_in_range(
            "beta_v_s_per_rad",
            &self.beta_v_s_per_rad,
            -MAX_GAIN,
            MAX_GAIN,
        )?;
        each_in_range(
            "gamma_v_s2_per_rad",
            &self.gamma_v_s2_per_rad,
            -MAX_GAIN,
            MAX_GAIN,
        )?;
        in_range("m1_v", self.m1_v, 0.0, MAX_VOLTAGE_V)?;
        in_range("m2_v_per_rad", self.m2_v_per_rad, 0.0, MAX_GAIN)
    }
}

impl DeadZonesConfig {
    /// Checks the zones against the M1 outside them (`m1_v`); keys relative to
    /// `[controller.axisN.dead_zones]`.
    pub fn validate(&self, m1_v: f64) -> Rule {
        positive_at_most("eps1", self.eps1, 10.0)?;
        positive_at_most("eps2", self.eps2, 10.0)?;
        if self.eps2 >= self.eps1 {
            return Err(InvalidKey::new(
                "eps2",
                format!(
                    "the inner zone must be narrower than the outer: eps2 < eps1 (got eps2 = {}, eps1 = {})",
                    self.eps2, self.eps1
                ),
            ));
        }
        in_range("m1_eps1_v", self.m1_eps1_v, 0.0, MAX_VOLTAGE_V)?;
        in_range("m1_eps2_v", self.m1_eps2_v, 0.0, MAX_VOLTAGE_V)?;
        if self.m1_eps1_v > m1_v {
            return Err(InvalidKey::new(
                "m1_eps1_v",
                format!(
                    "a dead zone reduces M1: must not exceed sliding.m1_v = {m1_v} (got {})",
                    self.m1_eps1_v
                ),
            ));
        }
        if self.m1_eps2_v > self.m1_eps1_v {
            return Err(InvalidKey::new(
                "m1_eps2_v",
                format!(
                    "the inner zone reduces M1 further: must not exceed m1_eps1_v = {} (got {})",
                    self.m1_eps1_v, self.m1_eps2_v
                ),
            ));
        }
        Ok(())
    }
}

impl FuzzyScalingConfig {
    /// Checks the scaling factors; keys relative to `[controller.axisN.fuzzy]`.
    pub fn validate(&self) -> Rule {
        positive_at_most("k1", self.k1, 1e6)?;
        positive_at_most("k2", self.k2, 1e6)?;
        positive_at_most("k3_v", self.k3_v, MAX_VOLTAGE_V)?;
        if let Some(zone_d) = self.zone_d {
            positive_at_most("zone_d", zone_d, 10.0)?;
        }
        Ok(())
    }
}

impl PdConfig {
    /// Checks the gains; keys relative to `[controller.axisN.pd]`.
    pub fn validate(&self) -> Rule {
        in_range("kp_v_per_rad", self.kp_v_per_rad, 0.0, MAX_GAIN)?;
        in_range("kd_v_s_per_rad", self.kd_v_s_per_rad, 0.0, MAX_GAIN)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::paper_config;

    fn key_of(cfg: &ControllerConfig) -> String {
        cfg.validate().expect_err("the config was made invalid").key
    }

    #[test]
    fn paper_common_controller_tree_deserializes_and_validates() {
        for law in Law::ALL {
            let cfg = paper_config(law);
            assert_eq!(cfg.law, law);
            assert_eq!(cfg.axis1.sliding.c_per_s, 4.0);
            assert_eq!(cfg.axis2.fuzzy.k1, 45.0);
            assert_eq!(cfg.identified.gain_nm_per_v, [4.776, 1.2705]);
            assert_eq!(cfg.fuzzy_rule_base.inputs.len(), 2);
            assert_eq!(cfg.validate(), Ok(()));
        }
    }

    #[test]
    fn law_spellings_match_the_config() {
        #[derive(Deserialize)]
        struct L {
            law: Law,
        }
        for law in Law::ALL {
            let doc = format!("law = \"{}\"", law.name());
            let parsed: L = toml::from_str(&doc).expect("a law name parses");
            assert_eq!(parsed.law, law);
            assert_eq!(law.to_string(), law.name());
        }
        assert!(toml::from_str::<L>("law = \"smc\"").is_err());
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let text = std::fs::read_to_string(crate::test_support::PAPER_COMMON).expect("readable");
        let mut doc: toml::Table = text.parse().expect("valid TOML");
        let ctl = doc
            .get_mut("controller")
            .and_then(|v| v.as_table_mut())
            .expect("a [controller] table");
        ctl.insert("law".into(), "pd".into());
        ctl.get_mut("axis1")
            .and_then(|v| v.as_table_mut())
            .and_then(|t| t.get_mut("sliding"))
            .and_then(|v| v.as_table_mut())
            .expect("axis1.sliding")
            .insert("c".into(), 4.0.into());
        let err = toml::Value::Table(ctl.clone())
            .try_into::<ControllerConfig>()
            .expect_err("unknown key `c`");
        assert!(err.to_string().contains("unknown field `c`"), "{err}");
    }

    #[test]
    fn negative_slope_is_rejected_naming_the_key() {
        let mut cfg = paper_config(Law::Fsmc);
        cfg.axis2.sliding.c_per_s = -4.0;
        let err = cfg.validate().expect_err("negative c");
        assert_eq!(err.key, "axis2.sliding.c_per_s");
        assert!(err.rule.contains("-4"), "{}", err.rule);
    }

    #[test]
    fn inner_zone_wider_than_outer_is_rejected() {
        let mut cfg = paper_config(Law::SmcTwoDeadZones);
        cfg.axis1.dead_zones.eps2 = 0.01;
        assert_eq!(key_of(&cfg), "axis1.dead_zones.eps2");
    }

    #[test]
    fn dead_zone_m1_above_the_outside_m1_is_rejected() {
        let mut cfg = paper_config(Law::SmcTwoDeadZones);
        cfg.axis2.dead_zones.m1_eps1_v = 0.2;
        assert_eq!(key_of(&cfg), "axis2.dead_zones.m1_eps1_v");
        let mut cfg = paper_config(Law::SmcTwoDeadZones);
        cfg.axis2.dead_zones.m1_eps2_v = 0.06;
        assert_eq!(key_of(&cfg), "axis2.dead_zones.m1_eps2_v");
    }

    #[test]
    fn other_bad_values_name_their_keys() {
        type BreakIt = fn(&mut ControllerConfig);
        let cases: [(BreakIt, &str); 9] = [
            (|c| c.u_limit_v = 0.0, "u_limit_v"),
            (
                |c| c.identified.gain_nm_per_v[1] = -1.0,
                "identified.gain_nm_per_v[1]",
            ),
            (
                |c| c.hierarchy.axis1_sliding_entry_s = 0.0,
                "hierarchy.axis1_sliding_entry_s",
            ),
            (
                |c| c.axis1.sliding.alpha_v_per_rad[0] = f64::NAN,
                "axis1.sliding.alpha_v_per_rad[0]",
            ),
            (|c| c.axis1.sliding.m1_v = -0.1, "axis1.sliding.m1_v"),
            (|c| c.axis2.fuzzy.k2 = 0.0, "axis2.fuzzy.k2"),
            (|c| c.axis2.fuzzy.zone_d = Some(-1.0), "axis2.fuzzy.zone_d"),
            (
                |c| c.axis1.pd.kd_v_s_per_rad = -2.0,
                "axis1.pd.kd_v_s_per_rad",
            ),
            (
                |c| {
                    let mut extra = c.fuzzy_rule_base.inputs[0].clone();
                    extra.name = "third".into();
                    c.fuzzy_rule_base.inputs.push(extra);
                    c.fuzzy_rule_base.table = None;
                    c.fuzzy_rule_base.rules = Some(vec![crate::fuzzy::RuleConfig {
                        if_labels: vec!["ZO".into(), "ZO".into(), "ZO".into()],
                        then: "ZO".into(),
                    }]);
                },
                "fuzzy_rule_base.inputs",
            ),
        ];
        for (break_it, key) in cases {
            let mut cfg = paper_config(Law::Fsmc);
            break_it(&mut cfg);
            assert_eq!(key_of(&cfg), key);
        }
    }

    #[test]
    fn absurd_finite_values_are_out_of_range() {
        type BreakIt = fn(&mut ControllerConfig);
        let cases: [(BreakIt, &str); 6] = [
            (|c| c.u_limit_v = 1e300, "u_limit_v"),
            (|c| c.axis1.fuzzy.k3_v = 1e300, "axis1.fuzzy.k3_v"),
            (|c| c.axis2.fuzzy.k3_v = 12.0, "axis2.fuzzy.k3_v"),
            (|c| c.axis1.sliding.m1_v = 11.0, "axis1.sliding.m1_v"),
            (
                |c| c.axis2.sliding.beta_v_s_per_rad[1] = 1e300,
                "axis2.sliding.beta_v_s_per_rad[1]",
            ),
            (
                |c| c.identified.inertia_kg_m2[0] = 1e300,
                "identified.inertia_kg_m2[0]",
            ),
        ];
        for (break_it, key) in cases {
            let mut cfg = paper_config(Law::Fsmc);
            break_it(&mut cfg);
            assert_eq!(key_of(&cfg), key);
        }
    }

    #[test]
    fn rule_base_errors_are_named_from_the_controller_section() {
        let mut cfg = paper_config(Law::Fsmc);
        cfg.fuzzy_rule_base
            .table
            .as_mut()
            .expect("the paper gives a table")
            .rows
            .get_mut("PM")
            .expect("row PM")[3] = "PX".into();
        let err = cfg.validate().expect_err("unknown output label");
        assert_eq!(err.key, "fuzzy_rule_base.table.rows.PM[3]");
        assert!(
            err.rule.contains("unknown output label `PX`"),
            "{}",
            err.rule
        );
        // Seen from the rule base itself the key has no prefix.
        let err = cfg.fuzzy_rule_base.validate().expect_err("same error");
        assert_eq!(err.key, "table.rows.PM[3]");
    }

    #[test]
    fn both_axes_share_the_rule_base() {
        let cfg = paper_config(Law::Fsmc);
        assert!(std::ptr::eq(
            cfg.rule_base_for_axis(0),
            &cfg.fuzzy_rule_base
        ));
        assert!(std::ptr::eq(
            cfg.rule_base_for_axis(1),
            &cfg.fuzzy_rule_base
        ));
    }

    #[test]
    fn default_fuzzy_zone_is_the_edge_of_the_s_f_universe() {
        let cfg = paper_config(Law::Fsmc);
        let zone = cfg.axis1.fuzzy.zone_d(4.0);
        // D = |s| / sqrt(17) at |s| = 1 / K1 = 0.025 (s_f = 1).
        assert!((zone - 0.025 / 17f64.sqrt()).abs() < 1e-15);
        let given = FuzzyScalingConfig {
            zone_d: Some(0.01),
            ..cfg.axis1.fuzzy.clone()
        };
        assert_eq!(given.zone_d(4.0), 0.01);
    }

    #[test]
    fn axis_index_is_zero_based() {
        let mut cfg = paper_config(Law::Pd);
        cfg.axis2.sliding.c_per_s = 7.0;
        assert_eq!(cfg.axis(0).sliding.c_per_s, 4.0);
        assert_eq!(cfg.axis(1).sliding.c_per_s, 7.0);
    }
}
