//! `[controller.fuzzy_rule_base]`: the rule base as configuration, and its validation.
//!
//! Rules come in one of two forms, exactly one of which must be given:
//! - `table` (exactly 2 inputs, as Table 1): `columns` are the labels of input 2, and
//!   `rows.<label of input 1>` lists one output label per column. Every cell must be filled.
//! - `[[rules]]` (any number of inputs): `if = ["PB", "NM"]` (one label per input, in input
//!   order), `then = "NS"`. No two rules may share an antecedent.
//!
//! Validation errors name the key relative to `[controller.fuzzy_rule_base]`
//! (`table.rows.PM[3]`); [`ControllerConfig::validate`](crate::ControllerConfig::validate) adds
//! the `fuzzy_rule_base.` prefix.

use std::collections::BTreeMap;

use config_rules::{InvalidKey, count_in_range};
use serde::{Deserialize, Serialize};

use super::membership::Triangle;
use super::{MAX_INPUTS, MAX_SETS_PER_INPUT, UNIVERSE};

/// Points per unit of universe at which the input coverage is checked, on top of every
/// breakpoint of every set (which alone makes the check exact for piecewise-linear sets).
const COVERAGE_GRID_PER_UNIT: usize = 1000;

/// The t-norm that combines the memberships of a rule's antecedent into its firing strength.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TNorm {
    /// `"min"`: `w = A1(x1) ∧ A2(x2) ∧ …` (Eq. 12). The default.
    #[default]
    Min,
    /// `"product"`: `w = A1(x1) · A2(x2) · …`.
    Product,
}

/// How rule outputs are turned into one crisp value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Defuzzifier {
    /// `"height"`: `y = Σ wᵢ yᵢ / Σ wᵢ` over all rules, no max-aggregation per output set
    /// (Eq. 13); 0 when no rule fires. The default.
    #[default]
    Height,
}

/// `[controller.fuzzy_rule_base]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleBaseConfig {
    /// The t-norm of Eq. 12. Default `"min"`.
    #[serde(default)]
    pub t_norm: TNorm,
    /// The defuzzifier (Eq. 13). Default `"height"`.
    #[serde(default)]
    pub defuzzifier: Defuzzifier,
    /// `[[inputs]]`: the input variables, in the order `infer` takes them (1 to [`MAX_INPUTS`]).
    pub inputs: Vec<InputVariableConfig>,
    /// `[output]`: the output variable.
    pub output: OutputVariableConfig,
    /// `[table]`: the rules as a 2-input table. Exactly one of `table` and `rules`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<RuleTableConfig>,
    /// `[[rules]]`: the rules as a list. Exactly one of `table` and `rules`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rules: Option<Vec<RuleConfig>>,
}

/// `[[controller.fuzzy_rule_base.inputs]]`: one input variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputVariableConfig {
    /// The variable's name (`s_f`), unique among the inputs.
    pub name: String,
    /// Its sets (1 to [`MAX_SETS_PER_INPUT`]); together they must cover the universe [−1, 1].
    pub sets: Vec<FuzzySetConfig>,
}

/// One triangular set of an input variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzySetConfig {
    /// The set's label (`PB`), unique within its variable.
    pub label: String,
    /// `[left foot, peak, right foot]`; a foot equal to the peak is a shoulder ([`Triangle`]).
    pub triangle: [f64; 3],
}

/// `[controller.fuzzy_rule_base.output]`: the output variable, as singletons (height method).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputVariableConfig {
    /// The variable's name (`u_f`).
    pub name: String,
    /// Its singletons (at least one).
    pub singletons: Vec<SingletonConfig>,
}

/// One output singleton.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SingletonConfig {
    /// The singleton's label (`NS`), unique within the output.
    pub label: String,
    /// Its value, in the universe [−1, 1].
    pub y: f64,
}

/// `[controller.fuzzy_rule_base.table]`: a 2-input rule table (Table 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleTableConfig {
    /// The labels of input 2, one per column; every set of input 2 exactly once.
    pub columns: Vec<String>,
    /// `rows.<label of input 1>`: the output label of each column; a row for every set of input 1.
    pub rows: BTreeMap<String, Vec<String>>,
}

/// `[[controller.fuzzy_rule_base.rules]]`: one rule of the list form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleConfig {
    /// `if`: one set label per input, in input order.
    #[serde(rename = "if")]
    pub if_labels: Vec<String>,
    /// `then`: the output singleton's label.
    pub then: String,
}

/// A rule, resolved to indices: the set of each input and the singleton's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CompiledRule {
    /// For input `i`, the index of its set in the antecedent; unused past the input count.
    pub sets: [usize; MAX_INPUTS],
    /// The consequent singleton.
    pub y: f64,
}

/// A validated rule base, ready for inference.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CompiledRuleBase {
    pub t_norm: TNorm,
    pub inputs: Vec<Vec<Triangle>>,
    pub rules: Vec<CompiledRule>,
}

impl RuleBaseConfig {
    /// Checks every rule of the rule base; keys relative to `[controller.fuzzy_rule_base]`.
    pub fn validate(&self) -> Result<(), InvalidKey> {
        self.compile().map(|_| ())
    }

    /// Validates and resolves the rule base; keys relative to `[controller.fuzzy_rule_base]`.
    pub(crate) fn compile(&self) -> Result<CompiledRuleBase, InvalidKey> {
        // The height method is the only defuzzifier; a new one must be handled here and in `infer`.
        let Defuzzifier::Height = self.defuzzifier;
        count_in_range("inputs", self.inputs.len(), 1, MAX_INPUTS)?;
        let mut inputs = Vec::with_capacity(self.inputs.len());
        for (i, input) in self.inputs.iter().enumerate() {
            let key = format!("inputs[{i}]");
            if input.name.is_empty() {
                return Err(InvalidKey::new(format!("{key}.name"), "must not be empty"));
            }
            if let Some(j) = self.inputs[..i].iter().position(|o| o.name == input.name) {
                return Err(InvalidKey::new(
                    format!("{key}.name"),
                    format!("duplicates the name of inputs[{j}] (`{}`)", input.name),
                ));
            }
            inputs.push(compile_sets(&key, input)?);
        }
        let outputs = compile_singletons(&self.output)?;
        let rules = match (&self.table, &self.rules) {
            (Some(_), Some(_)) => {
                return Err(InvalidKey::new(
                    "rules",
                    "give the rules either as `table` or as `[[rules]]`, not both",
                ));
            }
            (None, None) => {
                return Err(InvalidKey::new(
                    "table",
                    "no rules: give `table` (2 inputs) or a `[[rules]]` list",
                ));
            }
            (Some(table), None) => compile_table(table, &self.inputs, &outputs)?,
            (None, Some(list)) => compile_list(list, &self.inputs, &outputs)?,
        };
        Ok(CompiledRuleBase {
            t_norm: self.t_norm,
            inputs,
            rules,
        })
    }
}

/// The sets of one input, validated, and their coverage of the universe.
fn compile_sets(key: &str, input: &InputVariableConfig) -> Result<Vec<Triangle>, InvalidKey> {
    count_in_range(
        &format!("{key}.sets"),
        input.sets.len(),
        1,
        MAX_SETS_PER_INPUT,
    )?;
    let mut sets = Vec::with_capacity(input.sets.len());
    for (j, set) in input.sets.iter().enumerate() {
        let set_key = format!("{key}.sets[{j}]");
        if set.label.is_empty() {
            return Err(InvalidKey::new(
                format!("{set_key}.label"),
                "must not be empty",
            ));
        }
        if let Some(o) = input.sets[..j].iter().position(|o| o.label == set.label) {
            return Err(InvalidKey::new(
                format!("{set_key}.label"),
                format!(
                    "duplicates the label of sets[{o}] (`{}`) of `{}`",
                    set.label, input.name
                ),
            ));
        }
        let triangle = Triangle::new(set.triangle)
            .map_err(|rule| InvalidKey::new(format!("{set_key}.triangle"), rule))?;
        sets.push(triangle);
    }
    if let Some(x) = uncovered_point(&sets) {
        return Err(InvalidKey::new(
            format!("{key}.sets"),
            format!(
                "the sets of `{}` must cover the universe [{}, {}]: no set has a membership above 0 at x = {x}",
                input.name, UNIVERSE[0], UNIVERSE[1]
            ),
        ));
    }
    Ok(sets)
}

/// A point of the universe where no set has a membership above 0, if any.
///
/// The sum of piecewise-linear memberships is linear between breakpoints, so checking every
/// breakpoint inside the universe (and its edges) is exact; the fine grid is a second net.
fn uncovered_point(sets: &[Triangle]) -> Option<f64> {
    let [lo, hi] = UNIVERSE;
    let steps = ((hi - lo) * COVERAGE_GRID_PER_UNIT as f64) as usize;
    let grid = (0..=steps).map(|k| lo + (hi - lo) * k as f64 / steps as f64);
    let breakpoints = sets
        .iter()
        .flat_map(|t| t.points())
        .filter(|x| (lo..=hi).contains(x));
    grid.chain(breakpoints)
        .find(|&x| sets.iter().map(|t| t.membership(x)).sum::<f64>() <= 0.0)
}

/// The singletons, validated, as (label, y).
fn compile_singletons(output: &OutputVariableConfig) -> Result<Vec<(&str, f64)>, InvalidKey> {
    if output.name.is_empty() {
        return Err(InvalidKey::new("output.name", "must not be empty"));
    }
    if output.singletons.is_empty() {
        return Err(InvalidKey::new(
            "output.singletons",
            "must hold at least one singleton",
        ));
    }
    let mut singletons: Vec<(&str, f64)> = Vec::with_capacity(output.singletons.len());
    for (j, singleton) in output.singletons.iter().enumerate() {
        let key = format!("output.singletons[{j}]");
        if singleton.label.is_empty() {
            return Err(InvalidKey::new(format!("{key}.label"), "must not be empty"));
        }
        if let Some(o) = singletons.iter().position(|(l, _)| *l == singleton.label) {
            return Err(InvalidKey::new(
                format!("{key}.label"),
                format!(
                    "duplicates the label of singletons[{o}] (`{}`)",
                    singleton.label
                ),
            ));
        }
        config_rules::in_range(&format!("{key}.y"), singleton.y, UNIVERSE[0], UNIVERSE[1])?;
        singletons.push((singleton.label.as_str(), singleton.y));
    }
    Ok(singletons)
}

fn set_index(input: &InputVariableConfig, label: &str) -> Option<usize> {
    input.sets.iter().position(|s| s.label == label)
}

fn singleton(outputs: &[(&str, f64)], label: &str) -> Option<f64> {
    outputs.iter().find(|(l, _)| *l == label).map(|&(_, y)| y)
}

fn unknown_input_label(key: String, input: &InputVariableConfig, label: &str) -> InvalidKey {
    let known: Vec<&str> = input.sets.iter().map(|s| s.label.as_str()).collect();
    InvalidKey::new(
        key,
        format!(
            "unknown `{}` label `{label}` (known: {})",
            input.name,
            known.join(", ")
        ),
    )
}

fn unknown_output_label(key: String, outputs: &[(&str, f64)], label: &str) -> InvalidKey {
    let known: Vec<&str> = outputs.iter().map(|&(l, _)| l).collect();
    InvalidKey::new(
        key,
        format!(
            "unknown output label `{label}` (known: {})",
            known.join(", ")
        ),
    )
}

/// Every set of `input` has its `line` (`"row"` or `"column"`) in the table: `has(label)`.
fn every_set_has_its(
    line: &str,
    input: &InputVariableConfig,
    has: impl Fn(&str) -> bool,
) -> Result<(), InvalidKey> {
    match input.sets.iter().find(|s| !has(&s.label)) {
        Some(missing) => Err(InvalidKey::new(
            format!("table.{line}s"),
            format!(
                "missing a {line} for `{}` set `{}`: every cell must be filled",
                input.name, missing.label
            ),
        )),
        None => Ok(()),
    }
}

/// The table form: one rule per cell.
fn compile_table(
    table: &RuleTableConfig,
    inputs: &[InputVariableConfig],
    outputs: &[(&str, f64)],
) -> Result<Vec<CompiledRule>, InvalidKey> {
    let [row_input, column_input] = inputs else {
        return Err(InvalidKey::new(
            "table",
            format!(
                "the table form needs exactly 2 inputs (got {}); use a `[[rules]]` list",
                inputs.len()
            ),
        ));
    };
    let mut columns = Vec::with_capacity(table.columns.len());
    for (j, label) in table.columns.iter().enumerate() {
        let key = format!("table.columns[{j}]");
        let index = set_index(column_input, label)
            .ok_or_else(|| unknown_input_label(key.clone(), column_input, label))?;
        if columns.contains(&index) {
            return Err(InvalidKey::new(key, format!("duplicate column `{label}`")));
        }
        columns.push(index);
    }
    every_set_has_its("column", column_input, |label| {
        table.columns.iter().any(|c| c == label)
    })?;
    let mut rules = Vec::with_capacity(table.rows.len() * columns.len());
    for (row_label, cells) in &table.rows {
        let key = format!("table.rows.{row_label}");
        let row = set_index(row_input, row_label)
            .ok_or_else(|| unknown_input_label(key.clone(), row_input, row_label))?;
        if cells.len() != columns.len() {
            return Err(InvalidKey::new(
                key,
                format!(
                    "has {} cells, needs {} (one per column)",
                    cells.len(),
                    columns.len()
                ),
            ));
        }
        for (j, (cell, &column)) in cells.iter().zip(&columns).enumerate() {
            let y = singleton(outputs, cell)
                .ok_or_else(|| unknown_output_label(format!("{key}[{j}]"), outputs, cell))?;
            let mut sets = [0; MAX_INPUTS];
            sets[0] = row;
            sets[1] = column;
            rules.push(CompiledRule { sets, y });
        }
    }
    every_set_has_its("row", row_input, |label| table.rows.contains_key(label))?;
    Ok(rules)
}

/// The list form: one rule per entry.
fn compile_list(
    list: &[RuleConfig],
    inputs: &[InputVariableConfig],
    outputs: &[(&str, f64)],
) -> Result<Vec<CompiledRule>, InvalidKey> {
    if list.is_empty() {
        return Err(InvalidKey::new("rules", "must hold at least one rule"));
    }
    let mut rules: Vec<CompiledRule> = Vec::with_capacity(list.len());
    for (r, rule) in list.iter().enumerate() {
        let key = format!("rules[{r}]");
        if rule.if_labels.len() != inputs.len() {
            return Err(InvalidKey::new(
                format!("{key}.if"),
                format!(
                    "needs one label per input: {} (got {})",
                    inputs.len(),
                    rule.if_labels.len()
                ),
            ));
        }
        let mut sets = [0; MAX_INPUTS];
        for (i, (label, input)) in rule.if_labels.iter().zip(inputs).enumerate() {
            sets[i] = set_index(input, label)
                .ok_or_else(|| unknown_input_label(format!("{key}.if[{i}]"), input, label))?;
        }
        if let Some(o) = rules.iter().position(|c| c.sets == sets) {
            return Err(InvalidKey::new(
                format!("{key}.if"),
                format!("the same antecedent as rules[{o}]: every rule must have its own"),
            ));
        }
        let y = singleton(outputs, &rule.then)
            .ok_or_else(|| unknown_output_label(format!("{key}.then"), outputs, &rule.then))?;
        rules.push(CompiledRule { sets, y });
    }
    Ok(rules)
}
