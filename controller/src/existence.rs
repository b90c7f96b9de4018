//! The existence conditions of the sliding mode (Eqs. 5-9) for configured gains.
//!
//! From Eq. 1 and Eq. 4, `s ṡ` splits into the five terms of Eq. 5; if each is negative the
//! sliding mode exists (`s ṡ < 0`). (The paper's Eq. 5 prints ψγ in the disturbance term
//! `(k ψ − F) s / J`; the derivation gives ψf there.) With the identified J, B, k of `[controller.identified]`:
//!
//! | term of Eq. 5 | condition | limit |
//! |---|---|---|
//! | `s² (c − B/J)` | `c < B/J` | B/J |
//! | `s e (B c/J + k ψα/J − c²)` (Eq. 6) | `α1 < L < α2` | `L = (J c² − B c)/k` |
//! | `s θ̇d (k ψβ/J − B/J)` (Eq. 8) | `β1 < L < β2` | `L = B/k` |
//! | `s θ̈d (k ψγ/J − 1)` (Eq. 9) | `γ1 < L < γ2` | `L = J/k` |
//!
//! With the paper's c = 4 these limits are Table 5's, except two misprints there: the axis-2 γ
//! limit is J/k = 0.0485 (printed 0.485) and the axis-2 β limit B/k = 0.619 (printed 0.652, which
//! fits neither J, B nor the α limit that fixes k).
//!
//! Eq. 7, the term `s (k ψf − F)/J`, involves the disturbance F, which the identified model does
//! not know: [`evaluate`] leaves it out. [`evaluate_disturbance`] evaluates it for a bound on |F|
//! that the caller supplies (the Coulomb friction of the simulated arm, say), as information:
//! with `ψf = −sgn(s)(M1 + M2 |e|)` the term is negative for every `|F| ≤ F_max` when
//! `M1 > F_max / k`. Inside the dead zones M1 is reduced below that on purpose: there the state
//! is only asked to stay near the line (quasi-sliding mode), not to reach it.

use std::fmt;

use crate::config::ControllerConfig;

/// Which side of its limit a value must be on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Relation {
    /// `value < limit`.
    Less,
    /// `value > limit`.
    Greater,
}

impl Relation {
    /// `<` or `>`.
    pub fn symbol(self) -> &'static str {
        match self {
            Relation::Less => "<",
            Relation::Greater => ">",
        }
    }

    /// Whether `value` is on the right side of `limit` (strictly; NaN never holds).
    pub fn holds(self, value: f64, limit: f64) -> bool {
        match self {
            Relation::Less => value < limit,
            Relation::Greater => value > limit,
        }
    }
}

/// One existence condition, evaluated.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    /// The paper's equation: 5 (first term), 6, 7, 8 or 9.
    pub equation: u8,
    /// The axis, **1 or 2** as in the paper.
    pub axis: usize,
    /// The configured value's key relative to `[controller]`
    /// (`axis1.sliding.alpha_v_per_rad[0]`).
    pub gain_key: String,
    /// The configured value.
    pub value: f64,
    /// The limit it must stay on one side of.
    pub limit: f64,
    /// The side.
    pub relation: Relation,
    /// Whether `value relation limit`.
    pub holds: bool,
    /// The condition in words.
    pub description: String,
}

impl Condition {
    fn new(
        equation: u8,
        axis: usize,
        gain_key: String,
        value: f64,
        limit: f64,
        relation: Relation,
        description: String,
    ) -> Self {
        Self {
            equation,
            axis,
            gain_key,
            value,
            limit,
            relation,
            holds: relation.holds(value, limit),
            description,
        }
    }
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "Eq. {}, axis {}: {} = {} {} {:.6}: {} ({})",
            self.equation,
            self.axis,
            self.gain_key,
            self.value,
            self.relation.symbol(),
            self.limit,
            if self.holds { "holds" } else { "FAILS" },
            self.description
        )
    }
}

/// The limits of the switching parameters of one axis (the right column of Table 5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// B/J: c must stay below (Eq. 5, first term).
    pub c_per_s: f64,
    /// (J c² − B c)/k: α1 below, α2 above (Eq. 6).
    pub alpha_v_per_rad: f64,
    /// B/k: β1 below, β2 above (Eq. 8).
    pub beta_v_s_per_rad: f64,
    /// J/k: γ1 below, γ2 above (Eq. 9).
    pub gamma_v_s2_per_rad: f64,
}

/// The limits for axis `i` (**0-based**) of `cfg` at its configured slope c.
pub fn limits(cfg: &ControllerConfig, i: usize) -> Limits {
    let id = &cfg.identified;
    let (j, b, k) = (
        id.inertia_kg_m2[i],
        id.damping_kg_m2_s[i],
        id.gain_nm_per_v[i],
    );
    let c = cfg.axis(i).sliding.c_per_s;
    Limits {
        c_per_s: b / j,
        alpha_v_per_rad: (j * c * c - b * c) / k,
        beta_v_s_per_rad: b / k,
        gamma_v_s2_per_rad: j / k,
    }
}

/// Every condition the identified model decides (Eq. 5's first term, Eqs. 6, 8, 9), for both axes:
/// seven per axis, axis 1 first.
pub fn evaluate(cfg: &ControllerConfig) -> Vec<Condition> {
    let mut out = Vec::with_capacity(14);
    for i in 0..2 {
        let axis = i + 1;
        let lim = limits(cfg, i);
        let sliding = &cfg.axis(i).sliding;
        let key = |name: &str| format!("axis{axis}.sliding.{name}");
        out.push(Condition::new(
            5,
            axis,
            key("c_per_s"),
            sliding.c_per_s,
            lim.c_per_s,
            Relation::Less,
            "first term of Eq. 5, s²(c − B/J) < 0: the slope c must stay below B/J".into(),
        ));
        let pairs = [
            (
                6,
                "alpha_v_per_rad",
                sliding.alpha_v_per_rad,
                lim.alpha_v_per_rad,
                [
                    "s·e > 0: k α1 + B c − J c² < 0",
                    "s·e < 0: k α2 + B c − J c² > 0",
                ],
                "(J c² − B c)/k",
            ),
            (
                8,
                "beta_v_s_per_rad",
                sliding.beta_v_s_per_rad,
                lim.beta_v_s_per_rad,
                ["s·θ̇d > 0: k β1 − B < 0", "s·θ̇d < 0: k β2 − B > 0"],
                "B/k",
            ),
            (
                9,
                "gamma_v_s2_per_rad",
                sliding.gamma_v_s2_per_rad,
                lim.gamma_v_s2_per_rad,
                ["s·θ̈d > 0: k γ1 − J < 0", "s·θ̈d < 0: k γ2 − J > 0"],
                "J/k",
            ),
        ];
        for (equation, name, values, limit, cases, formula) in pairs {
            for (n, relation) in [Relation::Less, Relation::Greater].into_iter().enumerate() {
                out.push(Condition::new(
                    equation,
                    axis,
                    key(&format!("{name}[{n}]")),
                    values[n],
                    limit,
                    relation,
                    format!(
                        "{}, so the gain must stay {} {formula}",
                        cases[n],
                        if relation == Relation::Less {
                            "below"
                        } else {
                            "above"
                        }
                    ),
                ));
            }
        }
    }
    out
}

/// Eq. 7 as information, for a bound on the disturbance |F| (N·m) per axis given by the caller:
/// `M1 > F_max / k` makes `s (k ψf − F) < 0` for every `|F| ≤ F_max` outside the dead zones.
/// One condition per axis, on `axisN.sliding.m1_v`.
pub fn evaluate_disturbance(
    cfg: &ControllerConfig,
    disturbance_bound_nm: [f64; 2],
) -> Vec<Condition> {
    (0..2)
        .map(|i| {
            let axis = i + 1;
            let f_max = disturbance_bound_nm[i].abs();
            Condition::new(
                7,
                axis,
                format!("axis{axis}.sliding.m1_v"),
                cfg.axis(i).sliding.m1_v,
                f_max / cfg.identified.gain_nm_per_v[i],
                Relation::Greater,
                format!(
                    "information, F is unknown: with |F| ≤ {f_max} N·m, M1 must exceed |F|/k \
                     for ψf = −sgn(s)(M1 + M2|e|) to dominate it"
                ),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Law;
    use crate::test_support::paper_config;

    #[test]
    fn working_set_satisfies_every_condition() {
        let cfg = paper_config(Law::Fsmc);
        let conditions = evaluate(&cfg);
        assert_eq!(conditions.len(), 14);
        for c in &conditions {
            assert!(c.holds, "{c}");
        }
        let equations: Vec<u8> = conditions.iter().map(|c| c.equation).collect();
        assert_eq!(equations, [5, 6, 6, 8, 8, 9, 9, 5, 6, 6, 8, 8, 9, 9]);
    }

    #[test]
    fn alpha1_above_its_limit_fails_eq_6_for_that_gain() {
        let mut cfg = paper_config(Law::Fsmc);
        cfg.axis2.sliding.alpha_v_per_rad[0] = -1.5; // the limit is −1.700
        let failing: Vec<Condition> = evaluate(&cfg).into_iter().filter(|c| !c.holds).collect();
        assert_eq!(failing.len(), 1, "{failing:?}");
        let c = &failing[0];
        assert_eq!((c.equation, c.axis), (6, 2));
        assert_eq!(c.gain_key, "axis2.sliding.alpha_v_per_rad[0]");
        assert_eq!(c.relation, Relation::Less);
        assert_eq!(c.value, -1.5);
    }

    #[test]
    fn each_side_of_each_limit_is_checked() {
        let mut cfg = paper_config(Law::Fsmc);
        cfg.axis1.sliding.alpha_v_per_rad[1] = -0.5; // must stay above −0.379
        cfg.axis1.sliding.beta_v_s_per_rad[1] = 0.2; // must stay above 0.266
        cfg.axis2.sliding.c_per_s = 13.0; // must stay below 12.762
        cfg.axis2.sliding.gamma_v_s2_per_rad[0] = 0.05; // must stay below 0.0485
        let failing: Vec<String> = evaluate(&cfg)
            .into_iter()
            .filter(|c| !c.holds)
            .map(|c| c.gain_key)
            .collect();
        // c2 = 13 also moves axis 2's α limit to (0.06162 · 169 − 0.7864 · 13)/1.2705 = 0.150,
        // above α2 = −0.7.
        assert_eq!(
            failing,
            [
                "axis1.sliding.alpha_v_per_rad[1]",
                "axis1.sliding.beta_v_s_per_rad[1]",
                "axis2.sliding.c_per_s",
                "axis2.sliding.alpha_v_per_rad[1]",
                "axis2.sliding.gamma_v_s2_per_rad[0]",
            ]
        );
    }

    #[test]
    fn limits_match_table_5_with_its_two_misprints_corrected() {
        let cfg = paper_config(Law::Fsmc);
        // Table 5 prints 3-4 significant digits: agree to half a unit in the last printed digit.
        let table_5 = [
            (
                6.215,
                -0.379,
                0.266,
                0.0428,
                [0.0005, 0.0005, 0.0005, 0.00005],
            ),
            // Axis 2: β printed 0.652 (B/k is 0.619), γ printed 0.485 (J/k is 0.0485).
            (12.762, -1.7, 0.619, 0.0485, [0.0005, 0.05, 0.0005, 0.00005]),
        ];
        for (i, (c, alpha, beta, gamma, tol)) in table_5.into_iter().enumerate() {
            let lim = limits(&cfg, i);
            assert!((lim.c_per_s - c).abs() < tol[0], "axis {}: {lim:?}", i + 1);
            assert!(
                (lim.alpha_v_per_rad - alpha).abs() < tol[1],
                "axis {}: {lim:?}",
                i + 1
            );
            assert!(
                (lim.beta_v_s_per_rad - beta).abs() < tol[2],
                "axis {}: {lim:?}",
                i + 1
            );
            assert!(
                (lim.gamma_v_s2_per_rad - gamma).abs() < tol[3],
                "axis {}: {lim:?}",
                i + 1
            );
        }
        let axis2 = limits(&cfg, 1);
        assert!(
            (axis2.beta_v_s_per_rad - 0.652).abs() > 0.03,
            "0.652 is a misprint"
        );
        assert!(
            (axis2.gamma_v_s2_per_rad - 0.485).abs() > 0.4,
            "0.485 is a misprint"
        );
    }

    #[test]
    fn disturbance_condition_compares_m1_with_the_bound() {
        let cfg = paper_config(Law::Fsmc);
        // The simulated arm's Coulomb friction: 0.20, 0.05 N·m → 0.0419, 0.0394 V.
        let conditions = evaluate_disturbance(&cfg, [0.20, 0.05]);
        assert_eq!(conditions.len(), 2);
        assert!(conditions.iter().all(|c| c.equation == 7 && c.holds));
        assert!((conditions[0].limit - 0.20 / 4.776).abs() < 1e-15);
        assert_eq!(conditions[1].gain_key, "axis2.sliding.m1_v");
        let heavy = evaluate_disturbance(&cfg, [1.0, 0.05]);
        assert!(!heavy[0].holds);
        assert!(heavy[1].holds);
    }
}
