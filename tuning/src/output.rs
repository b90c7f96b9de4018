//! The tuned configuration's text: a few comment lines saying how it was made, `extends = "…"`
//! (the input file, relative to the output's directory) and the tuned gain tables only. Nothing
//! in it depends on the clock or the machine, so the same seed writes the same bytes.

use toml::{Table, Value};

use crate::run::Outcome;

/// What the header of the file says.
#[derive(Debug, Clone, PartialEq)]
pub struct Provenance<'a> {
    /// The input file as the user named it.
    pub input: &'a str,
    /// The training scenarios' names.
    pub scenarios: &'a [&'a str],
    /// Whether the membership functions were tuned.
    pub membership: bool,
}

/// The file's text.
pub fn tuned_file(extends: &str, gains: &Table, outcome: &Outcome, p: &Provenance) -> String {
    let s = outcome.settings;
    let mut text = format!(
        "# The fuzzy-SMC of {input} tuned by `scara tune` (docs/tuning.md): optimiser {method}, \
         budget {budget}, seed {seed},\n# training scenarios {scen}{memb}.\n# Objective {best:.6} \
         (the input's own gains: {start:.6}; lower is better).\n# Only the tuned gain tables \
         follow; everything else is the extended file's.\n",
        input = p.input,
        method = s.method,
        budget = s.budget,
        seed = s.seed,
        scen = p.scenarios.join(", "),
        memb = if p.membership {
            ", membership functions tuned"
        } else {
            ""
        },
        best = outcome.best.objective(),
        start = outcome.start_objective,
    );
    let head = Table::from_iter([("extends".to_owned(), Value::String(extends.to_owned()))]);
    text.push_str(&toml::to_string(&head).expect("a string value serialises"));
    text.push('\n');
    text.push_str(&toml::to_string(gains).expect("a table of numbers and strings serialises"));
    text
}
