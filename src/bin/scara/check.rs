//! `scara check`: validate a configuration and evaluate the existence conditions (Eqs. 5-9).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use controller::existence::{self, Condition, Relation};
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
    println!(
        "{}: valid ({} files read; law {})",
        a.file.display(),
        loaded.layers.files.len(),
        cfg.controller.law.name()
    );
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    print_estimator(cfg)?;
    let conditions = existence::evaluate(&cfg.controller);
    print_conditions(&conditions);
    let failed: Vec<_> = conditions.iter().filter(|c| !c.holds).collect();
    if failed.is_empty() {
        println!("every condition holds");
        return Ok(ExitCode::SUCCESS);
    }
    report_violations(&loaded, &failed);
    Ok(verdict(&loaded))
}

/// The table of the existence conditions: equation, axis, gain, value, limit, whether it holds.
fn print_conditions(conditions: &[Condition]) {
    println!(
        "sliding-mode existence conditions (Eq. 5 split into Eqs. 6-9) on [controller.identified]:"
    );
    println!(
        "  {:<4} {:<4} {:<48} {:>10}   {:>10}  holds",
        "eq.", "axis", "gain", "value", "limit"
    );
    for c in conditions {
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
}

/// One line per violated condition, naming the file that set the gain: an error, a warning
/// (enforcement turned off) or a note (the law does not use the sliding gains).
fn report_violations(loaded: &config::LoadedConfig, failed: &[&Condition]) {
    let uses_sliding = loaded.config.controller.law.is_sliding();
    let enforced = loaded.config.controller.enforce_existence_conditions;
    for c in failed {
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
}

/// With a condition violated: a failure if the law slides and the conditions are enforced, else
/// success, saying why.
fn verdict(loaded: &config::LoadedConfig) -> ExitCode {
    let law = loaded.config.controller.law;
    if law.is_sliding() && loaded.config.controller.enforce_existence_conditions {
        ExitCode::FAILURE
    } else if law.is_sliding() {
        println!(
            "`{}` = false in {}: simulate and launch run these gains anyway, as an experiment",
            config::OPT_OUT_KEY,
            loaded.layers.origin_of(config::OPT_OUT_KEY).display()
        );
        ExitCode::SUCCESS
    } else {
        println!(
            "law {} does not use the sliding gains: not an error",
            law.name()
        );
        ExitCode::SUCCESS
    }
}

/// What the estimator between encoder and law does with this sensor: its delay and noise, and
/// for the observer its poles and the errors it expects (README, "Real sensors").
fn print_estimator(cfg: &scara::config::SystemConfig) -> anyhow::Result<()> {
    use controller::estimator::filtered_difference;
    let e = &cfg.controller.estimator;
    let period_s = cfg.system.tick_period_s;
    let sensor = match e.encoder_counts_per_rev {
        0 => "no encoder resolution given".to_owned(),
        n => format!("a {n} counts/rev encoder"),
    };
    let sigma_urad = e.angle_noise_variance_rad2().sqrt() * 1e6;
    println!(
        "estimator (controller.estimator): {} on {sensor} (angle noise σ {sigma_urad:.3} µrad)",
        e.kind
    );
    match e.kind {
        controller::EstimatorKind::None => {
            println!("  the law sees the measured angle and velocity; ṡ_f from the change of s");
        }
        controller::EstimatorKind::FilteredDifference => println!(
            "  velocity delay {:.3} ms, noise gain {:.3} σ/T (cut-off {} Hz)",
            filtered_difference::delay_s(e.cutoff_hz, period_s) * 1e3,
            filtered_difference::velocity_noise_gain(e.cutoff_hz, period_s) * period_s,
            e.cutoff_hz
        ),
        controller::EstimatorKind::Differentiator => println!(
            "  exact for |θ⃛| ≤ L = {:?} rad/s³; velocity error of order L^(1/3) ε^(2/3)",
            e.lipschitz_rad_s3
        ),
        controller::EstimatorKind::Observer => {
            let est = controller::Estimator::new(e, &cfg.controller.identified, period_s)?;
            for (i, axis) in est.observers().into_iter().flatten().enumerate() {
                let [p1, p2, p3] = axis.poles_hz();
                let (q, qd, d) = axis.expected_error_std();
                println!(
                    "  axis {}: poles {p1:.1} / {p2:.1} / {p3:.1} Hz; expected error σ: θ {:.3} µrad, θ̇ {:.3} mrad/s, d {:.3} mN·m",
                    i + 1,
                    q * 1e6,
                    qd * 1e3,
                    d * 1e3
                );
            }
        }
    }
    Ok(())
}
