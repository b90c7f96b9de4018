//! The tuned configuration's text: a few comment lines saying how it was made, `extends = "…"`
//! (the input file, relative to the output's directory) and the tuned gain tables only. Nothing
//! in it depends on the clock or the machine, so the same seed writes the same bytes.

use std::path::{Component, Path, PathBuf};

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

/// The path of `to` relative to the directory `from_dir`, both absolute and normalised (no `.`
/// or `..`), as `extends` takes it (`../configs/fsmc.toml`).
pub fn relative(from_dir: &Path, to: &Path) -> PathBuf {
    let from: Vec<Component> = from_dir.components().collect();
    let to_parts: Vec<Component> = to.components().collect();
    let common = from
        .iter()
        .zip(&to_parts)
        .take_while(|(a, b)| a == b)
        .count();
    let mut out = PathBuf::new();
    for _ in common..from.len() {
        out.push("..");
    }
    for part in &to_parts[common..] {
        out.push(part);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_climb_then_descend() {
        let r = |a: &str, b: &str| relative(Path::new(a), Path::new(b));
        assert_eq!(
            r("/w/configs", "/w/configs/fsmc.toml"),
            Path::new("fsmc.toml")
        );
        assert_eq!(
            r("/w/out", "/w/configs/fsmc.toml"),
            Path::new("../configs/fsmc.toml")
        );
        assert_eq!(r("/tmp/a/b", "/w/f.toml"), Path::new("../../../w/f.toml"));
    }
}
