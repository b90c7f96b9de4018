//! `scara check`: validate a configuration and evaluate the existence conditions (Eqs. 5-9).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use controller::existence::{self, Relation};
use scara::config::{self, Overrides};

/// Arguments of `scara check`.
#[derive(Args)]
pub struct CheckArgs {
    /// The configuration file to check.
    #[arg(value_name = "FILE")]
    file: PathBuf,
}

pub fn check(a: &CheckArgs) -> anyhow::Result<ExitCode> {
    let loaded = config::load(&a.file, &Overrides::default())?;
    let cfg = &loaded.config;
    let law = cfg.controller.law;
    println!(
        "{}: valid ({} files read; law {})",
        a.file.display(),
        loaded.layers.files.len(),
        law.name()
    );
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
    let uses_sliding = !matches!(law, controller::Law::Pd);
    for c in &failed {
        let rel = match c.relation {
            Relation::Less => "below",
            Relation::Greater => "above",
        };
        eprintln!(
            "{}{}: `controller.{}` = {} violates Eq. {}: it must be {rel} {:.4} ({})",
            if uses_sliding { "error: " } else { "note: " },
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
    if uses_sliding {
        Ok(ExitCode::FAILURE)
    } else {
        println!(
            "law {} does not use the sliding gains: not an error",
            law.name()
        );
        Ok(ExitCode::SUCCESS)
    }
}
