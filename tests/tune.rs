//! `scara tune` and the configuration it wrote (configs/fsmc-tuned.toml), run as a user runs
//! them; the tuned gains against the paper's fuzzy-SMC and the paper's SMC with two dead zones in
//! every scenario, train and held-out (docs/tuning.md).
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use std::path::{Path, PathBuf};
use std::process::Output;

use tuning::objective::RunFigures;
use tuning::{CATALOGUE, Scenario, Set};

mod common;

use common::{run as scara, text};

fn stdout(o: &Output) -> String {
    text(o).0
}

fn stderr(o: &Output) -> String {
    text(o).1
}

fn config(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs")
        .join(name)
}

/// The figures of configuration `name` under `scenario`.
fn figures(name: &str, scenario: &Scenario) -> RunFigures {
    let loaded = system_config::load(&config(name), &Default::default()).unwrap();
    let cfg = tuning::problem::configure(&loaded, scenario, None).unwrap();
    tuning::problem::run_figures(&cfg, scenario.name).unwrap()
}

/// Per held-out scenario, the largest tuned / paper ratios of RMS e and of HP u (axis 1, axis 2)
/// the shipped gains must keep. The target is RMS e ≤ 0.5 and HP u ≤ 1 on both axes; it
/// is not reached (docs/tuning.md, "Result", says why): each RMS bound is the measured ratio
/// rounded up by about 0.02, so a regression fails, and HP u is held to the target, 1, except on
/// the tour's axis 1, which measured 1.093 (its corners; the tour is held out).
const HELD_OUT_BOUNDS: [(&str, [f64; 2], [f64; 2]); 5] = [
    // measured RMS 0.802 / 0.523, HP 0.472 / 0.244
    ("payload-2kg", [0.82, 0.54], [1.0, 1.0]),
    // measured RMS 0.797 / 0.521, HP 0.550 / 0.233
    ("payload-step-early", [0.82, 0.54], [1.0, 1.0]),
    // measured RMS 0.897 / 0.772, HP 0.382 / 0.683: bounded by c < B/J (Eq. 5), see the doc
    ("initial-offset-mixed", [0.92, 0.79], [1.0, 1.0]),
    // measured RMS 0.776 / 0.800, HP 1.093 / 0.549
    ("job-tour", [0.80, 0.82], [1.12, 1.0]),
    // measured RMS 0.808 / 0.527, HP 0.842 / 0.283
    ("real-arm-2kg", [0.83, 0.55], [1.0, 1.0]),
];

/// The shipped tuned gains against the paper's: lower RMS e and HP u than the paper's SMC with two
/// dead zones in every scenario, train and held-out, lower RMS e than the paper's fuzzy-SMC in
/// every scenario, and the held-out bounds above.
#[test]
fn tuned_gains_beat_the_paper_and_the_smc_in_every_scenario() {
    let mut failures = Vec::new();
    let mut held_out = 0;
    for scenario in CATALOGUE {
        let paper = figures("fsmc.toml", &scenario);
        let smc = figures("smc-two-dead-zones.toml", &scenario);
        let tuned = figures("fsmc-tuned.toml", &scenario);
        let bounds = HELD_OUT_BOUNDS.iter().find(|b| b.0 == scenario.name);
        assert_eq!(
            bounds.is_some(),
            scenario.set == Set::HeldOut,
            "{}",
            scenario.name
        );
        held_out += usize::from(bounds.is_some());
        for axis in 0..2 {
            let (p, s, t) = (paper[axis], smc[axis], tuned[axis]);
            let at = format!("{} axis {}", scenario.name, axis + 1);
            if t.rms_e_mrad >= s.rms_e_mrad || t.hp_rms_u_mv >= s.hp_rms_u_mv {
                failures.push(format!("{at}: does not beat the SMC: {t:?} vs {s:?}"));
            }
            if t.rms_e_mrad >= p.rms_e_mrad {
                failures.push(format!("{at}: RMS e not below the paper's: {t:?} vs {p:?}"));
            }
            if let Some((_, rms_max, hp_max)) = bounds {
                let rms = t.rms_e_mrad / p.rms_e_mrad;
                let hp = t.hp_rms_u_mv / p.hp_rms_u_mv;
                if rms > rms_max[axis] || hp > hp_max[axis] {
                    failures.push(format!(
                        "{at}: ratios RMS e {rms:.3}, HP u {hp:.3} out of bounds"
                    ));
                }
            }
        }
    }
    assert_eq!(held_out, HELD_OUT_BOUNDS.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The lines of a tuned file that are not comments: the configuration itself.
fn tables(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_same_seed_writes_the_same_file_and_another_seed_another() {
    let dir = tempfile::tempdir().unwrap();
    let run = |seed: &str, name: &str| {
        let out = dir.path().join(name);
        let o = scara(&[
            "tune",
            "--config",
            "configs/fsmc.toml",
            "--scenarios",
            "nominal,real-arm",
            "--budget",
            "40",
            "--seed",
            seed,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = stdout(&o);
        assert!(
            text.contains("held-out") && text.contains("elapsed"),
            "{text}"
        );
        out
    };
    // Two training scenarios and 40 evaluations keep it cheap; seeds 3 and 5 both find a point
    // better than the paper's within them (some seeds do not, and would write the paper's gains).
    let a = run("3", "a.toml");
    let b = run("3", "b.toml");
    let c = run("5", "c.toml");
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_ne!(tables(&a), tables(&c), "another seed, the same gains");
    // The file extends the input relative to itself and is a configuration `check` accepts.
    let text = std::fs::read_to_string(&a).unwrap();
    assert!(text.contains("extends = \""), "{text}");
    let o = scara(&["check", a.to_str().unwrap()]);
    assert!(o.status.success(), "{}{}", stdout(&o), stderr(&o));
}

#[test]
fn the_tuned_file_is_a_configuration_check_and_simulate_accept() {
    let o = scara(&["check", "configs/fsmc-tuned.toml"]);
    assert!(o.status.success(), "{}{}", stdout(&o), stderr(&o));
    assert!(
        stdout(&o).contains("every condition holds"),
        "{}",
        stdout(&o)
    );
    let o = scara(&["simulate", "--config", "configs/fsmc-tuned.toml", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(config("fsmc-tuned.toml")).unwrap();
    assert!(text.contains("extends = \"fsmc.toml\""), "{text}");
    for line in text.lines().filter(|l| l.starts_with('[')) {
        assert!(
            line.starts_with("[controller.axis")
                || line.starts_with("[[controller.fuzzy_rule_base"),
            "a table that is no tuned gain: {line}"
        );
    }
}

#[test]
fn bad_flags_are_refused_naming_the_flag_and_the_rule() {
    for (args, expected) in [
        (
            vec!["--optimiser", "pso"],
            "--optimiser `pso`: must be one of ga, de, cmaes",
        ),
        (vec!["--budget", "1"], "--budget 1: must be at least 2"),
        (
            vec!["--scenarios", "nominal,payload-2kg"],
            "`payload-2kg` is a held-out scenario",
        ),
        (vec!["--scenarios", "wind"], "unknown scenario `wind`"),
        (
            vec!["--out", "/nonexistent-dir/t.toml"],
            "--out /nonexistent-dir/t.toml",
        ),
        (vec!["--out", "configs/fsmc.toml"], "is the input file"),
    ] {
        let mut all = vec!["tune", "--config", "configs/fsmc.toml"];
        if !args.contains(&"--out") {
            all.extend(["--out", "/tmp/never-written.toml"]);
        }
        all.extend(args.iter().copied());
        let o = scara(&all);
        assert!(!o.status.success(), "{all:?} succeeded");
        assert!(stderr(&o).contains(expected), "{all:?}: {}", stderr(&o));
    }
    let o = scara(&["tune", "--config", "configs/fsmc.toml"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--out"), "{}", stderr(&o));
    let o = scara(&[
        "tune",
        "--config",
        "configs/smc-two-dead-zones.toml",
        "--out",
        "/tmp/never-written.toml",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("controller.law"), "{}", stderr(&o));
}
