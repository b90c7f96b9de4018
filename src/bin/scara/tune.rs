//! `scara tune`: tune the fuzzy-SMC's scaling factors, fuzzy dead zone and sliding gains (and,
//! with `--membership`, the membership functions) over several scenarios with an evolutionary
//! optimiser, write the tuned gains as a configuration that extends the input, and print the
//! paper's parameters against the tuned ones in every scenario, train and held-out
//! (docs/tuning.md).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use scara::config::{self, Overrides};
use tuning::objective::RunFigures;
use tuning::{Method, Outcome, Problem, Settings, assess, output, scenarios};

/// Arguments of `scara tune`.
#[derive(Args)]
pub struct TuneArgs {
    /// The configuration to tune (its law must be `fsmc`); its own gains are the start and the
    /// reference every figure is relative to.
    #[arg(long, value_name = "FILE")]
    config: PathBuf,
    /// Training scenarios, comma-separated (default: all six training scenarios).
    #[arg(long, value_name = "LIST", default_value = scenarios::DEFAULT_TRAINING)]
    scenarios: String,
    /// Evaluations (each runs every training scenario once).
    #[arg(long, value_name = "N", default_value_t = tuning::run::DEFAULT_BUDGET)]
    budget: usize,
    /// Seed of the optimiser's random generator: the same seed writes the same file.
    #[arg(long, value_name = "S", default_value_t = tuning::run::DEFAULT_SEED)]
    seed: u64,
    /// The optimiser: ga, de or cmaes.
    #[arg(long, value_name = "NAME", default_value = tuning::optimiser::DEFAULT_METHOD.name())]
    optimiser: String,
    /// Tune the NM/PM peaks of the two inputs' membership functions as well.
    #[arg(long)]
    membership: bool,
    /// Run every optimiser on the same budget and seed and print their comparison (Markdown);
    /// with `--out`, the best of them is written.
    #[arg(long)]
    compare: bool,
    /// Where to write the tuned configuration (it extends `--config`).
    #[arg(long, value_name = "TUNED.toml", required_unless_present = "compare")]
    out: Option<PathBuf>,
}

/// The smallest budget: the start point and one generation of the largest optimiser.
const MIN_BUDGET: usize = 2;

pub fn tune(a: &TuneArgs) -> anyhow::Result<ExitCode> {
    let method = Method::from_name(&a.optimiser).with_context(|| {
        format!(
            "--optimiser `{}`: must be one of ga, de, cmaes",
            a.optimiser
        )
    })?;
    if a.budget < MIN_BUDGET {
        bail!(
            "--budget {}: must be at least {MIN_BUDGET} evaluations (the start and one more)",
            a.budget
        );
    }
    let training = scenarios::training(&a.scenarios).context("--scenarios")?;
    let extends = match &a.out {
        Some(out) => Some(extends_path(&a.config, out)?),
        None => None,
    };
    let loaded = config::load(&a.config, &Overrides::default())?;
    let problem = Problem::new(&loaded, &training, a.membership)?;
    let started = Instant::now();
    let methods: Vec<Method> = if a.compare {
        Method::ALL.to_vec()
    } else {
        vec![method]
    };
    let outcomes: Vec<Outcome> = methods
        .iter()
        .map(|&m| {
            run_one(
                &problem,
                Settings {
                    method: m,
                    budget: a.budget,
                    seed: a.seed,
                },
            )
        })
        .collect();
    let elapsed_s = started.elapsed().as_secs_f64();
    let best = outcomes
        .iter()
        .min_by(|x, y| x.best.objective().total_cmp(&y.best.objective()))
        .expect("at least one optimiser ran");
    let gains = problem.space().gains_table(&best.best_point);
    if a.compare {
        print!("{}", comparison(&problem, &outcomes));
    }
    let rows = assess::assess(&loaded, &gains, &training)?;
    print!("{}", figures_table(&rows));
    println!(
        "best objective {:.4} (the input's own gains: {:.4}); optimiser {}; {} evaluations ({} \
         rejected); {} training scenarios; elapsed {elapsed_s:.1} s",
        best.best.objective(),
        best.start_objective,
        best.settings.method,
        best.evaluations,
        best.rejected,
        training.len(),
    );
    if let (Some(out), Some(extends)) = (&a.out, extends) {
        let names: Vec<&str> = training.iter().map(|s| s.name).collect();
        let provenance = output::Provenance {
            input: &a.config.display().to_string(),
            scenarios: &names,
            membership: a.membership,
        };
        let text = output::tuned_file(&extends, &gains, best, &provenance);
        std::fs::write(out, text)
            .with_context(|| format!("--out {}: cannot write", out.display()))?;
        println!("wrote {}", out.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// One optimiser's run with its progress bar (on stderr; hidden when stderr is not a terminal).
fn run_one(problem: &Problem, settings: Settings) -> Outcome {
    let bar = ProgressBar::new(settings.budget as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{elapsed_precise}] {bar:40} {pos}/{len} evaluations, best {msg} (eta {eta})",
        )
        .expect("a valid template"),
    );
    bar.set_prefix(settings.method.name());
    let outcome = tuning::optimise(problem, settings, &mut |p| {
        bar.set_position(p.evaluations as u64);
        bar.set_message(format!("{:.4}", p.best_objective));
    });
    bar.finish_and_clear();
    outcome
}

/// `extends` of the output: the input relative to the output's directory. Both must be
/// reachable: the input exists, the output's directory exists.
fn extends_path(input: &Path, out: &Path) -> anyhow::Result<String> {
    let input_abs = std::fs::canonicalize(input)
        .with_context(|| format!("--config {}: cannot read", input.display()))?;
    let dir = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let dir_abs = std::fs::canonicalize(dir).with_context(|| {
        format!(
            "--out {}: its directory {} does not exist",
            out.display(),
            dir.display()
        )
    })?;
    if out.is_dir() {
        bail!(
            "--out {}: is a directory; name the file to write",
            out.display()
        );
    }
    if std::fs::canonicalize(out).is_ok_and(|o| o == input_abs) {
        bail!(
            "--out {}: is the input file; the tuned file extends it, so it must be another",
            out.display()
        );
    }
    let rel = config::layer_file::relative_to(&input_abs, &dir_abs);
    rel.to_str()
        .map(str::to_owned)
        .with_context(|| format!("--config {}: its path is not UTF-8", input.display()))
}

/// The optimisers side by side: best objective and, per training scenario, the best point's
/// RMS e and HP u per axis relative to the paper's.
fn comparison(problem: &Problem, outcomes: &[Outcome]) -> String {
    let mut s = String::from("| optimiser | evaluations | rejected | best objective |");
    let scen = problem.scenarios();
    for sc in &scen {
        let _ = write!(
            s,
            " {} RMS e ×paper (a1/a2) | {} HP u ×paper (a1/a2) |",
            sc.name, sc.name
        );
    }
    s.push('\n');
    s.push_str(&"|---".repeat(4 + 2 * scen.len()));
    s.push_str("|\n");
    for o in outcomes {
        let _ = write!(
            s,
            "| {} | {} | {} | {:.4} |",
            o.settings.method,
            o.evaluations,
            o.rejected,
            o.best.objective()
        );
        if let tuning::Evaluation::Scored { figures, .. } = &o.best {
            for (f, p) in figures.iter().zip(problem.reference()) {
                let ratio =
                    |i: usize, g: fn(&tuning::objective::AxisFigures) -> f64| g(&f[i]) / g(&p[i]);
                let _ = write!(
                    s,
                    " {:.3} / {:.3} | {:.3} / {:.3} |",
                    ratio(0, |a| a.rms_e_mrad),
                    ratio(1, |a| a.rms_e_mrad),
                    ratio(0, |a| a.hp_rms_u_mv),
                    ratio(1, |a| a.hp_rms_u_mv)
                );
            }
        }
        s.push('\n');
    }
    s.push('\n');
    s
}

/// Paper vs tuned (and the reference SMC) per scenario and axis, as a Markdown table.
fn figures_table(rows: &[assess::Row]) -> String {
    let mut s = String::from(
        "| scenario | set | axis | RMS e paper (mrad) | RMS e tuned | ×paper | max e paper (mrad) \
         | max e tuned | HP u paper (mV) | HP u tuned | ×paper | RMS e SMC | HP u SMC |\n",
    );
    s.push_str(&"|---".repeat(13));
    s.push_str("|\n");
    for r in rows {
        for axis in 0..2 {
            row_line(&mut s, r, axis);
        }
    }
    s.push('\n');
    s
}

fn row_line(s: &mut String, r: &assess::Row, axis: usize) {
    let (p, t, m): (&RunFigures, &RunFigures, &RunFigures) = (&r.paper, &r.tuned, &r.smc);
    let (p, t, m) = (p[axis], t[axis], m[axis]);
    let _ = writeln!(
        s,
        "| {} | {} | {} | {:.4} | {:.4} | {:.3} | {:.4} | {:.4} | {:.4} | {:.4} | {:.3} | {:.4} | {:.3} |",
        r.scenario.name,
        r.set.name(),
        axis + 1,
        p.rms_e_mrad,
        t.rms_e_mrad,
        t.rms_e_mrad / p.rms_e_mrad,
        p.max_e_mrad,
        t.max_e_mrad,
        p.hp_rms_u_mv,
        t.hp_rms_u_mv,
        t.hp_rms_u_mv / p.hp_rms_u_mv,
        m.rms_e_mrad,
        m.hp_rms_u_mv,
    );
}
