//! Fuzzy inference: firing strengths by a t-norm (Eq. 12), height defuzzification (Eq. 13).

use config_rules::InvalidKey;

use super::membership::Triangle;
use super::rule_base::{CompiledRule, RuleBaseConfig, TNorm};
use super::{MAX_INPUTS, MAX_SETS_PER_INPUT, UNIVERSE};

/// A fuzzy inference engine built from a [`RuleBaseConfig`].
#[derive(Debug, Clone, PartialEq)]
pub struct FuzzyEngine {
    t_norm: TNorm,
    inputs: Vec<Vec<Triangle>>,
    rules: Vec<CompiledRule>,
}

impl FuzzyEngine {
    /// Validates the rule base and builds the engine; errors name the key relative to
    /// `[controller.fuzzy_rule_base]` (`table.rows.PM[3]`).
    pub fn from_config(cfg: &RuleBaseConfig) -> Result<Self, InvalidKey> {
        let compiled = cfg.compile()?;
        Ok(Self {
            t_norm: compiled.t_norm,
            inputs: compiled.inputs,
            rules: compiled.rules,
        })
    }

    /// The number of input variables `infer` takes.
    pub fn input_count(&self) -> usize {
        self.inputs.len()
    }

    /// The number of rules.
    pub fn rule_count(&self) -> usize {
        self.rules.len()
    }

    /// The t-norm of Eq. 12 in use.
    pub fn t_norm(&self) -> TNorm {
        self.t_norm
    }

    /// The crisp output for `inputs` (one per input variable, in configuration order), in [−1, 1].
    ///
    /// Each input is clipped to the universe [−1, 1]. Every rule fires with
    /// `wᵢ = T(A_i1(x1), …, A_iN(xN))` (Eq. 12) and the output is `Σ wᵢ yᵢ / Σ wᵢ` over all rules
    /// (Eq. 13, height method), 0 when no rule fires. A missing input counts as 0, extra inputs are
    /// ignored, and a NaN input gives NaN. Allocates nothing.
    pub fn infer(&self, inputs: &[f64]) -> f64 {
        let mut membership = [[0.0_f64; MAX_SETS_PER_INPUT]; MAX_INPUTS];
        for (i, (sets, grades)) in self.inputs.iter().zip(membership.iter_mut()).enumerate() {
            let x = inputs.get(i).copied().unwrap_or(0.0);
            if x.is_nan() {
                return f64::NAN;
            }
            let x = x.clamp(UNIVERSE[0], UNIVERSE[1]);
            for (set, grade) in sets.iter().zip(grades.iter_mut()) {
                *grade = set.membership(x);
            }
        }
        let n = self.inputs.len();
        let mut sum_w = 0.0;
        let mut sum_wy = 0.0;
        for rule in &self.rules {
            let grades = rule.sets[..n]
                .iter()
                .zip(&membership)
                .map(|(&set, grades)| grades[set]);
            // Eq. 12
            let w = match self.t_norm {
                TNorm::Min => grades.fold(1.0, f64::min),
                TNorm::Product => grades.product(),
            };
            sum_w += w;
            sum_wy += w * rule.y;
        }
        // Eq. 13 (height method)
        if sum_w > 0.0 { sum_wy / sum_w } else { 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Law;
    use crate::fuzzy::{FuzzySetConfig, InputVariableConfig, RuleConfig};
    use crate::test_support::paper_config;

    fn paper_rule_base() -> RuleBaseConfig {
        paper_config(Law::Fsmc).fuzzy_rule_base
    }

    fn paper_engine() -> FuzzyEngine {
        FuzzyEngine::from_config(&paper_rule_base()).expect("the paper's rule base is valid")
    }

    fn peak(label: &str) -> f64 {
        match label {
            "NB" => -1.0,
            "NM" => -0.5,
            "ZO" => 0.0,
            "PM" => 0.5,
            "PB" => 1.0,
            _ => unreachable!("input label {label}"),
        }
    }

    fn singleton(label: &str) -> f64 {
        match label {
            "NB" => -1.0,
            "NM" => -2.0 / 3.0,
            "NS" => -1.0 / 3.0,
            "ZO" => 0.0,
            "PS" => 1.0 / 3.0,
            "PM" => 2.0 / 3.0,
            "PB" => 1.0,
            _ => unreachable!("output label {label}"),
        }
    }

    /// Table 1 of the paper, typed in independently of the configuration: rows are s_f, columns ṡ_f.
    const TABLE_1_COLUMNS: [&str; 5] = ["PB", "PM", "ZO", "NM", "NB"];
    const TABLE_1: [(&str, [&str; 5]); 5] = [
        ("PB", ["NB", "NB", "NM", "NS", "ZO"]),
        ("PM", ["NB", "NM", "NS", "ZO", "PS"]),
        ("ZO", ["NM", "NS", "ZO", "PS", "PM"]),
        ("NM", ["NS", "ZO", "PS", "PM", "PB"]),
        ("NB", ["ZO", "PS", "PM", "PB", "PB"]),
    ];

    #[test]
    fn reproduces_every_table_1_entry_at_the_rule_centres() {
        let engine = paper_engine();
        assert_eq!(engine.input_count(), 2);
        assert_eq!(engine.rule_count(), 25);
        for (row, outputs) in TABLE_1 {
            for (column, output) in TABLE_1_COLUMNS.iter().zip(outputs) {
                let y = engine.infer(&[peak(row), peak(column)]);
                assert_eq!(y, singleton(output), "s_f = {row}, sdot_f = {column}");
            }
        }
    }

    #[test]
    fn paper_rules_p1_to_p5() {
        // Section 2.2: the five rules read off the phase plane (Fig. 3).
        let engine = paper_engine();
        for (s_f, sdot_f, u_f) in [
            ("PB", "NM", "NS"),
            ("ZO", "NB", "PM"),
            ("NB", "NB", "PB"),
            ("ZO", "PB", "NM"),
            ("PM", "PB", "NB"),
        ] {
            assert_eq!(engine.infer(&[peak(s_f), peak(sdot_f)]), singleton(u_f));
        }
    }

    fn grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> + Clone {
        (0..=n).map(move |k| lo + (hi - lo) * k as f64 / n as f64)
    }

    #[test]
    fn is_odd_symmetric() {
        let engine = paper_engine();
        for a in grid(-1.2, 1.2, 96) {
            for b in grid(-1.2, 1.2, 96) {
                let y = engine.infer(&[a, b]);
                let mirrored = engine.infer(&[-a, -b]);
                // Mirrored points sum the same terms in another order: only rounding may differ.
                assert!(
                    (y + mirrored).abs() < 1e-12,
                    "y({a}, {b}) = {y}, y(-a, -b) = {mirrored}"
                );
            }
        }
        // Not trivially zero: the grid holds points where the output is far from 0.
        assert!(engine.infer(&[0.7, 0.2]).abs() > 0.5);
    }

    #[test]
    fn is_bounded_by_the_output_universe() {
        let engine = paper_engine();
        let mut extremes = (f64::INFINITY, f64::NEG_INFINITY);
        for a in grid(-2.0, 2.0, 160).chain([f64::INFINITY, f64::NEG_INFINITY]) {
            for b in grid(-2.0, 2.0, 160).chain([f64::INFINITY, f64::NEG_INFINITY]) {
                let y = engine.infer(&[a, b]);
                assert!((-1.0..=1.0).contains(&y), "y({a}, {b}) = {y}");
                extremes = (extremes.0.min(y), extremes.1.max(y));
            }
        }
        assert_eq!(extremes, (-1.0, 1.0));
    }

    #[test]
    fn is_continuous() {
        // Lipschitz bound of the paper's rule base, per unit of one input: every membership has
        // slope ≤ 2; a step in one input changes at most 3 × 2 = 6 firing strengths, each by ≤ 2δ;
        // the sets form a partition of unity, so Σw ≥ 1 under the min t-norm; and for y = N/W,
        // |Δy| ≤ 2 Σ|Δw| / W ≤ 24 δ. A jump anywhere would break it.
        const LIPSCHITZ_PER_UNIT: f64 = 24.0;
        let engine = paper_engine();
        let delta = 1e-4;
        for a in grid(-1.1, 1.1, 440) {
            for b in grid(-1.1, 1.1, 110) {
                let y = engine.infer(&[a, b]);
                for (da, db) in [(delta, 0.0), (0.0, delta)] {
                    let moved = engine.infer(&[a + da, b + db]);
                    assert!(
                        (moved - y).abs() <= LIPSCHITZ_PER_UNIT * delta + 1e-12,
                        "y({a}, {b}) = {y}, y({}, {}) = {moved}",
                        a + da,
                        b + db
                    );
                }
            }
        }
    }

    #[test]
    fn min_and_product_t_norms_follow_eq_12() {
        // s_f = 0.25: ZO 0.5, PM 0.5. sdot_f = 0.1: ZO 0.8, PM 0.2.
        // Rules: (ZO, ZO) → ZO, (ZO, PM) → NS, (PM, ZO) → NS, (PM, PM) → NM.
        let (zo, ns, nm) = (singleton("ZO"), singleton("NS"), singleton("NM"));
        let min = paper_engine();
        let y_min = (0.5 * zo + 0.2 * ns + 0.5 * ns + 0.2 * nm) / 1.4;
        assert!((min.infer(&[0.25, 0.1]) - y_min).abs() < 1e-15);

        let mut cfg = paper_rule_base();
        cfg.t_norm = TNorm::Product;
        let product = FuzzyEngine::from_config(&cfg).expect("valid");
        assert_eq!(product.t_norm(), TNorm::Product);
        let y_product = (0.4 * zo + 0.1 * ns + 0.4 * ns + 0.1 * nm) / 1.0;
        assert!((product.infer(&[0.25, 0.1]) - y_product).abs() < 1e-15);
        assert!((y_min - y_product).abs() > 0.02);
    }

    #[test]
    fn inputs_are_clipped_to_the_universe() {
        let engine = paper_engine();
        assert_eq!(engine.infer(&[5.0, -0.3]), engine.infer(&[1.0, -0.3]));
        assert_eq!(engine.infer(&[f64::NEG_INFINITY, 0.0]), singleton("PM"));
        assert!(engine.infer(&[f64::NAN, 0.0]).is_nan());
    }

    fn table_as_list(cfg: &RuleBaseConfig) -> Vec<RuleConfig> {
        let table = cfg.table.as_ref().expect("the paper gives a table");
        table
            .rows
            .iter()
            .flat_map(|(row, cells)| {
                table
                    .columns
                    .iter()
                    .zip(cells)
                    .map(|(column, cell)| RuleConfig {
                        if_labels: vec![row.clone(), column.clone()],
                        then: cell.clone(),
                    })
            })
            .collect()
    }

    #[test]
    fn list_form_infers_like_the_table_form() {
        let table_engine = paper_engine();
        let mut cfg = paper_rule_base();
        let mut rules = table_as_list(&cfg);
        rules.reverse();
        cfg.rules = Some(rules);
        cfg.table = None;
        let list_engine = FuzzyEngine::from_config(&cfg).expect("valid");
        assert_eq!(list_engine.rule_count(), 25);
        for a in grid(-1.0, 1.0, 40) {
            for b in grid(-1.0, 1.0, 40) {
                let (t, l) = (table_engine.infer(&[a, b]), list_engine.infer(&[a, b]));
                // Same rules, summed in reverse order: only rounding may differ.
                assert!((t - l).abs() < 1e-12, "({a}, {b}): {t} vs {l}");
            }
        }
    }

    fn input(name: &str, sets: &[(&str, [f64; 3])]) -> InputVariableConfig {
        InputVariableConfig {
            name: name.into(),
            sets: sets
                .iter()
                .map(|&(label, triangle)| FuzzySetConfig {
                    label: label.into(),
                    triangle,
                })
                .collect(),
        }
    }

    fn rule(labels: &[&str], then: &str) -> RuleConfig {
        RuleConfig {
            if_labels: labels.iter().map(|&l| l.to_owned()).collect(),
            then: then.into(),
        }
    }

    #[test]
    fn one_input_interpolates_between_singletons() {
        let mut cfg = paper_rule_base();
        cfg.inputs.truncate(1);
        cfg.table = None;
        cfg.rules = Some(vec![
            rule(&["NB"], "PB"),
            rule(&["NM"], "PM"),
            rule(&["ZO"], "ZO"),
            rule(&["PM"], "NM"),
            rule(&["PB"], "NB"),
        ]);
        let engine = FuzzyEngine::from_config(&cfg).expect("valid");
        assert_eq!(engine.input_count(), 1);
        assert_eq!(engine.infer(&[-0.5]), 2.0 / 3.0);
        assert!((engine.infer(&[0.25]) - -1.0 / 3.0).abs() < 1e-15);
        assert_eq!(engine.infer(&[]), 0.0, "a missing input counts as 0");
    }

    #[test]
    fn three_inputs_with_shoulders() {
        let shoulders = [("N", [-1.0, -1.0, 1.0]), ("P", [-1.0, 1.0, 1.0])];
        let mut cfg = paper_rule_base();
        cfg.inputs = vec![
            input("a", &shoulders),
            input("b", &shoulders),
            input("c", &shoulders),
        ];
        cfg.table = None;
        // Output PB only when all three are P, NB only when all three are N.
        cfg.rules = Some(vec![
            rule(&["P", "P", "P"], "PB"),
            rule(&["N", "N", "N"], "NB"),
            rule(&["P", "N", "N"], "ZO"),
            rule(&["N", "P", "N"], "ZO"),
            rule(&["N", "N", "P"], "ZO"),
        ]);
        let engine = FuzzyEngine::from_config(&cfg).expect("valid");
        assert_eq!(engine.input_count(), 3);
        assert_eq!(engine.infer(&[1.0, 1.0, 1.0]), 1.0);
        assert_eq!(engine.infer(&[-1.0, -1.0, -1.0]), -1.0);
        // (P, P, N) has no rule: nothing fires.
        assert_eq!(engine.infer(&[1.0, 1.0, -1.0]), 0.0);
        // At (0.5, 1, 1): a is P 0.75, N 0.25 → PPP fires 0.75, NPN/NNP 0, PNN 0 → PB.
        assert_eq!(engine.infer(&[0.5, 1.0, 1.0]), 1.0);
    }

    fn rejection(change: impl FnOnce(&mut RuleBaseConfig)) -> InvalidKey {
        let mut cfg = paper_rule_base();
        change(&mut cfg);
        FuzzyEngine::from_config(&cfg).expect_err("the rule base was made invalid")
    }

    #[test]
    fn unknown_output_label_in_a_cell_is_named() {
        let err = rejection(|c| {
            c.table.as_mut().expect("table").rows.insert(
                "PM".into(),
                ["NB", "NM", "NS", "PX", "PS"].map(String::from).to_vec(),
            );
        });
        assert_eq!(err.key, "table.rows.PM[3]");
        assert!(
            err.rule.contains("unknown output label `PX`"),
            "{}",
            err.rule
        );
    }

    #[test]
    fn missing_table_cell_is_rejected() {
        let err = rejection(|c| {
            c.table
                .as_mut()
                .expect("table")
                .rows
                .get_mut("ZO")
                .expect("row ZO")
                .pop();
        });
        assert_eq!(err.key, "table.rows.ZO");
        assert!(err.rule.contains("has 4 cells, needs 5"), "{}", err.rule);
    }

    #[test]
    fn missing_row_or_column_is_rejected() {
        let err = rejection(|c| {
            c.table.as_mut().expect("table").rows.remove("NB");
        });
        assert_eq!(err.key, "table.rows");
        assert!(err.rule.contains("`NB`"), "{}", err.rule);
        let err = rejection(|c| {
            let table = c.table.as_mut().expect("table");
            table.columns.pop();
            for cells in table.rows.values_mut() {
                cells.pop();
            }
        });
        assert_eq!(err.key, "table.columns");
    }

    #[test]
    fn unknown_input_labels_are_named() {
        let err = rejection(|c| c.table.as_mut().expect("table").columns[2] = "Z0".into());
        assert_eq!(err.key, "table.columns[2]");
        assert!(
            err.rule.contains("unknown `sdot_f` label `Z0`"),
            "{}",
            err.rule
        );
        let err = rejection(|c| {
            let rows = &mut c.table.as_mut().expect("table").rows;
            let cells = rows.remove("PM").expect("row PM");
            rows.insert("PS".into(), cells);
        });
        assert_eq!(err.key, "table.rows.PS");
        let err = rejection(|c| {
            c.rules = Some(table_as_list(c));
            c.table = None;
            c.rules.as_mut().expect("rules")[7].if_labels[1] = "XX".into();
        });
        assert_eq!(err.key, "rules[7].if[1]");
        let err = rejection(|c| {
            c.rules = Some(table_as_list(c));
            c.table = None;
            c.rules.as_mut().expect("rules")[3].then = "PX".into();
        });
        assert_eq!(err.key, "rules[3].then");
    }

    #[test]
    fn exactly_one_rule_form_must_be_given() {
        let err = rejection(|c| c.rules = Some(vec![rule(&["ZO", "ZO"], "ZO")]));
        assert_eq!(err.key, "rules");
        assert!(err.rule.contains("not both"), "{}", err.rule);
        let err = rejection(|c| c.table = None);
        assert_eq!(err.key, "table");
    }

    #[test]
    fn list_rules_are_checked() {
        let err = rejection(|c| {
            c.table = None;
            c.rules = Some(vec![rule(&["ZO"], "ZO")]);
        });
        assert_eq!(err.key, "rules[0].if");
        let err = rejection(|c| {
            c.table = None;
            c.rules = Some(vec![rule(&["ZO", "PM"], "ZO"), rule(&["ZO", "PM"], "NS")]);
        });
        assert_eq!(err.key, "rules[1].if");
        let err = rejection(|c| {
            c.table = None;
            c.rules = Some(vec![]);
        });
        assert_eq!(err.key, "rules");
    }

    #[test]
    fn input_count_is_bounded() {
        let err = rejection(|c| c.inputs.clear());
        assert_eq!(err.key, "inputs");
        let err = rejection(|c| {
            let first = c.inputs[0].clone();
            c.inputs = (0..=MAX_INPUTS)
                .map(|i| InputVariableConfig {
                    name: format!("x{i}"),
                    ..first.clone()
                })
                .collect();
        });
        assert_eq!(err.key, "inputs");
        assert!(err.rule.contains("[1, 4]"), "{}", err.rule);
        let err = rejection(|c| {
            let mut third = c.inputs[0].clone();
            third.name = "third".into();
            c.inputs.push(third);
        });
        assert_eq!(err.key, "table");
    }

    #[test]
    fn sets_are_checked() {
        let err = rejection(|c| c.inputs[1].sets[3].triangle = [0.0, -0.5, 1.0]);
        assert_eq!(err.key, "inputs[1].sets[3].triangle");
        let err = rejection(|c| c.inputs[0].sets[4].label = "NB".into());
        assert_eq!(err.key, "inputs[0].sets[4].label");
        let err = rejection(|c| c.inputs[1].name = "s_f".into());
        assert_eq!(err.key, "inputs[1].name");
        let err = rejection(|c| c.output.singletons[6].y = 1.5);
        assert_eq!(err.key, "output.singletons[6].y");
        let err = rejection(|c| c.output.singletons[0].label = "PB".into());
        assert_eq!(err.key, "output.singletons[6].label");
        assert!(err.rule.contains("singletons[0]"), "{}", err.rule);
    }

    #[test]
    fn uncovered_universe_is_rejected() {
        // ZO = [-0.5, 0, 0.1] and PM = [0.1, 0.5, 1] meet at a shared foot: x = 0.1 has no
        // membership anywhere, a single-point gap.
        let err = rejection(|c| {
            c.inputs[0].sets[2].triangle = [-0.5, 0.0, 0.1];
            c.inputs[0].sets[3].triangle = [0.1, 0.5, 1.0];
        });
        assert_eq!(err.key, "inputs[0].sets");
        assert!(err.rule.contains("x = 0.1"), "{}", err.rule);
        // A gap at the universe's edge: PB peaking at 0.9 with its right foot at 0.95.
        let err = rejection(|c| c.inputs[1].sets[4].triangle = [0.5, 0.9, 0.95]);
        assert_eq!(err.key, "inputs[1].sets");
    }
}
