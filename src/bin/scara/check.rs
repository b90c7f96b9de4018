//! `scara check`: validate a configuration and evaluate the existence conditions (Eqs. 5-9).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use controller::existence::{self, Relation};
use scara::config;

/// Arguments of `scara check`.
#[derive(Args)]
pub struct CheckArgs {
    /// The configuration file to check.
    #[arg(value_name = "FILE")]
    file: PathBuf,
}

pub fn check(a: &CheckArgs) -> anyhow::Result<ExitCode> {
    // Every rule but the existence conditions, which are evaluated and reported below (as every
    // other command enforces them).
    let loaded = config::load_for_check(&a.file)?;
    let cfg = &loaded.config;
    let law = cfg.controller.law;
    println!(
        "{}: valid ({} files read; law {})",
        a.file.display(),
        loaded.layers.files.len(),
        law.name()
    );
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let conditions = existence::evaluate(&cfg.controller);
    println!(
        "sliding-mode existence conditions (Eq. 5 split into Eqs. 6-9) on [controller.identified]:"
    );
    println!(
        "  {:<4} {:<4} {:<48} {:>10}   {:>10}  holds",
        "eq.", "axis", "gain", "value", "limit"
    );
    for c in &conditions {
        let rel = match c.relation {
            Relation::Less => "<",
            Relation::Greater => ">",
        };
        println!(
            "  {:<4} {:<4} {:<48} {:>10.4} {} {:>10.4}  {}",
            c.equation,
            c.axis,
            format!("controller.{}", c.gain_key),
            c.value,
            rel,
            c.limit,
            if c.holds { "yes" } else { "NO" }
        );
    }
    let failed: Vec<_> = conditions.iter().filter(|c| !c.holds).collect();
    if failed.is_empty() {
        println!("every condition holds");
        return Ok(ExitCode::SUCCESS);
    }
    let uses_sliding = law.is_sliding();
    let enforced = cfg.controller.enforce_existence_conditions;
    for c in &failed {
        let rel = match c.relation {
            Relation::Less => "below",
            Relation::Greater => "above",
        };
        eprintln!(
            "{}{}: `controller.{}` = {} violates Eq. {}: it must be {rel} {:.4} ({})",
            match (uses_sliding, enforced) {
                (true, true) => "error: ",
                (true, false) => "warning: ",
                (false, _) => "note: ",
            },
            loaded
                .layers
                .origin_of(&format!("controller.{}", c.gain_key))
                .display(),
            c.gain_key,
            c.value,
            c.equation,
            c.limit,
            c.description
        );
    }
    if uses_sliding && enforced {
        Ok(ExitCode::FAILURE)
    } else if uses_sliding {
        println!(
            "`{}` = false in {}: simulate and launch run these gains anyway, as an experiment",
            config::OPT_OUT_KEY,
            loaded.layers.origin_of(config::OPT_OUT_KEY).display()
        );
        Ok(ExitCode::SUCCESS)
    } else {
        println!(
            "law {} does not use the sliding gains: not an error",
            law.name()
        );
        Ok(ExitCode::SUCCESS)
    }
}
