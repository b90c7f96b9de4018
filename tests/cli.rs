//! The `scara` command's offline subcommands, run as a user runs them.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scara(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_scara"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("scara runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("configs")
}

#[test]
fn simulate_json_has_the_documented_keys() {
    let o = scara(&["simulate", "--config", "configs/fsmc.toml", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).expect("one JSON object");
    let axes = v["axes"].as_array().expect("axes array");
    assert_eq!(axes.len(), 2);
    for axis in axes {
        for key in [
            "rms_e_mrad",
            "max_e_mrad",
            "hp_rms_u_mv",
            "tv_u_v_per_s",
            "hp_rms_qd_mrad_s",
            "s_sign_changes_per_s",
        ] {
            assert!(axis[key].is_number(), "missing {key} in {axis}");
        }
    }
    assert!(v["end_error_mm_move"].is_number());
    assert!(v["end_error_mm_final"].is_number());
}

#[test]
fn simulate_without_config_uses_the_embedded_default_from_any_directory() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_scara"))
        .args(["simulate", "--json"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(v["law"], "fsmc");
    assert_eq!(v["config"], "(embedded) configs/fsmc.toml");
}

#[test]
fn simulate_says_whether_its_config_is_the_embedded_default_or_a_file() {
    let dir = tempfile::tempdir().unwrap();
    // From a directory without `configs/`, the file is the compiled-in copy.
    let embedded = Command::new(env!("CARGO_BIN_EXE_scara"))
        .arg("simulate")
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(embedded.status.success(), "{}", stderr(&embedded));
    let header = stdout(&embedded)
        .lines()
        .next()
        .unwrap_or_default()
        .to_owned();
    assert!(
        header.ends_with(", config (embedded) configs/fsmc.toml"),
        "{header}"
    );
    // From the repository with `--config`, the file on disk, without the mark.
    let named = scara(&["simulate", "--config", "configs/fsmc.toml"]);
    assert!(named.status.success(), "{}", stderr(&named));
    let header = stdout(&named).lines().next().unwrap_or_default().to_owned();
    assert!(header.ends_with(", config configs/fsmc.toml"), "{header}");
}

#[test]
fn simulate_out_writes_a_run_that_report_plots() {
    let dir = tempfile::tempdir().unwrap();
    let fsmc = dir.path().join("fsmc");
    let smc = dir.path().join("smc");
    for (cfg, out) in [
        ("configs/fsmc.toml", &fsmc),
        ("configs/smc-two-dead-zones.toml", &smc),
    ] {
        let o = scara(&["simulate", "--config", cfg, "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        for f in ["trace.csv", "metrics.json", "run.json", "config.toml"] {
            assert!(out.join(f).is_file(), "{f} missing");
        }
    }
    let trace = std::fs::read_to_string(fsmc.join("trace.csv")).unwrap();
    let mut lines = trace.lines();
    assert_eq!(
        lines.next(),
        Some(scara::trace_csv::COLUMNS.join(",").as_str())
    );
    assert_eq!(
        lines.count(),
        3001,
        "one row per tick over 3 s at 1 kHz, both ends included"
    );
    // The metrics file is the same object `--json` prints (same keys, same values).
    let metrics: monitor::RunMetrics =
        serde_json::from_str(&std::fs::read_to_string(fsmc.join("metrics.json")).unwrap()).unwrap();
    let run = scara::run_dir::read(&fsmc).unwrap();
    let cfg = scara::config::load(&configs().join("fsmc.toml"), &Default::default()).unwrap();
    assert_eq!(
        monitor::run_metrics(&run.trace, &cfg.config.metrics),
        metrics,
        "trace round trip"
    );

    let plots = dir.path().join("plots");
    let o = scara(&[
        "report",
        fsmc.to_str().unwrap(),
        smc.to_str().unwrap(),
        "--out",
        plots.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "joint-angles.png",
        "joint-velocities.png",
        "control-input.png",
        "velocity-error.png",
        "tracking-error.png",
        "phase-plane.png",
    ] {
        let bytes = std::fs::read(plots.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(&bytes[1..4], b"PNG", "{f} is a PNG");
        assert!(bytes.len() > 10_000, "{f} has content");
    }
}

#[test]
fn compare_prints_both_cases_and_their_ratio() {
    let o = scara(&[
        "compare",
        "configs/fsmc.toml",
        "configs/smc-two-dead-zones.toml",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let header = out.lines().next().unwrap();
    assert!(
        header.contains("fsmc") && header.contains("smc-two-dead-zones / fsmc"),
        "{out}"
    );
    assert!(
        out.contains("axis 1  HP RMS u (mV)") && out.contains("axis 2  HP RMS u (mV)"),
        "{out}"
    );
}

#[test]
fn check_accepts_the_paper_gains_and_rejects_a_gain_violating_eq_6() {
    let o = scara(&["check", "configs/fsmc.toml"]);
    assert!(o.status.success(), "{}{}", stdout(&o), stderr(&o));
    assert!(
        stdout(&o).contains("every condition holds"),
        "{}",
        stdout(&o)
    );

    // α1 of axis 1 must be below (J c² − B c)/k = −0.379; 0.5 is above it.
    let dir = tempfile::tempdir().unwrap();
    for f in ["paper-common.toml", "fsmc.toml"] {
        std::fs::copy(configs().join(f), dir.path().join(f)).unwrap();
    }
    let bad = dir.path().join("bad-alpha.toml");
    std::fs::write(
        &bad,
        "extends = 'fsmc.toml'\n[controller.axis1.sliding]\nalpha_v_per_rad = [0.5, 0.621]\n",
    )
    .unwrap();
    let o = scara(&["check", bad.to_str().unwrap()]);
    assert!(
        !o.status.success(),
        "a violated Eq. 6 must fail: {}",
        stdout(&o)
    );
    let err = stderr(&o);
    assert!(
        err.contains("controller.axis1.sliding.alpha_v_per_rad[0]"),
        "{err}"
    );
    assert!(err.contains("Eq. 6"), "{err}");
    assert!(err.contains("bad-alpha.toml"), "names the file: {err}");
}

#[test]
fn check_reports_a_bad_config_with_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("typo.toml");
    std::fs::write(
        &bad,
        format!(
            "extends = '{}'\n[planner]\nmove_sec = 2.0\n",
            configs().join("fsmc.toml").display()
        ),
    )
    .unwrap();
    let o = scara(&["check", bad.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("typo.toml") && err.contains("planner.move_sec"),
        "{err}"
    );
}

#[test]
fn fuzzy_surface_is_the_grid_s_f_slowest() {
    let o = scara(&[
        "fuzzy-surface",
        "--config",
        "configs/fsmc.toml",
        "--axis",
        "1",
        "--grid",
        "5",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let rows: Vec<Vec<f64>> = out
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(out.lines().next(), Some("s_f,sdot_f,y"));
    assert_eq!(rows.len(), 25);
    assert_eq!((rows[0][0], rows[0][1]), (-1.0, -1.0));
    assert_eq!(
        (rows[1][0], rows[1][1]),
        (-1.0, -0.5),
        "sdot_f varies fastest"
    );
    // Table 1 corners: s_f NB & sdot_f NB → PB; s_f PB & sdot_f PB → NB; centre ZO.
    assert_eq!(rows[0][2], 1.0);
    assert_eq!(rows[24][2], -1.0);
    assert_eq!(rows[12][2], 0.0);
    let o = scara(&[
        "fuzzy-surface",
        "--config",
        "configs/fsmc.toml",
        "--axis",
        "3",
    ]);
    assert!(!o.status.success());
}

#[test]
fn plant_open_loop_follows_the_input_and_rejects_bad_rows() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("u.csv");
    let mut text = String::from("t,u1,u2\n");
    for k in 0..200 {
        text.push_str(&format!("{},{},{}\n", k as f64 * 0.001, 2.0, 0.0));
    }
    std::fs::write(&input, &text).unwrap();
    let out = dir.path().join("x.csv");
    let o = scara(&[
        "plant",
        "open-loop",
        "--config",
        "configs/fsmc.toml",
        "--input",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let x = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<Vec<f64>> = x
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(x.lines().next(), Some("t,q1,q2,qd1,qd2"));
    assert_eq!(
        rows.len(),
        201,
        "the initial state plus one row per input tick"
    );
    // Starts at the path's initial configuration, at rest.
    assert!((rows[0][1] - (-0.4097)).abs() < 1e-3 && (rows[0][2] - 1.7141).abs() < 1e-3);
    assert_eq!((rows[0][3], rows[0][4]), (0.0, 0.0));
    // +2 V on axis 1 accelerates it positively.
    assert!(
        rows[200][3] > 0.1,
        "qd1 after 0.2 s at 2 V: {}",
        rows[200][3]
    );

    std::fs::write(&input, "t,u1,u2\n0,1,1\n0.005,1,1\n").unwrap();
    let o = scara(&[
        "plant",
        "open-loop",
        "--config",
        "configs/fsmc.toml",
        "--input",
        input.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("line 3"), "{}", stderr(&o));
}

/// The rows of the `scara bench offline` step table whose title line starts with `title` and
/// whose column names start with `first`: each label with its seven figures, the mean per step
/// over a run (p50, p90, max) then the single step (p50, p99, p99.9, worst).
fn step_rows(out: &str, title: &str, first: &str) -> Vec<(String, [f64; 7])> {
    let table = out
        .split_once(&format!("\n{title}"))
        .unwrap_or_else(|| panic!("no table {title:?}: {out}"))
        .1;
    table
        .lines()
        .skip_while(|l| !l.trim_start().starts_with(first))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .map(|l| {
            let fields: Vec<&str> = l.split_whitespace().collect();
            let (label, figures) = fields.split_at(fields.len().saturating_sub(7));
            let figures: Vec<f64> = figures
                .iter()
                .map(|f| f.parse().unwrap_or_else(|_| panic!("{f:?} in {l:?}")))
                .collect();
            let figures: [f64; 7] = figures
                .try_into()
                .unwrap_or_else(|_| panic!("not 7 figures: {l:?}"));
            (label.join(" "), figures)
        })
        .collect()
}

/// Every step table's header says what its two groups of columns are and what the single step is
/// less of; every row is ordered within each group.
fn assert_step_table(out: &str, title: &str, first: &str, expected: &[String]) {
    let table = out.split_once(&format!("\n{title}")).map_or("", |t| t.1);
    let header: Vec<&str> = table.lines().take(6).collect();
    let header = header.join("\n");
    for words in [
        "mean per step over a run: p50/p90/max of 1 run; single step: p50/p99/p99.9/worst of 3001 steps, each timed alone",
        "the p50 of an empty timed call (CLOCK_MONOTONIC; in this run: p50 ",
        "mean per step over a run (ns)",
        "single step (ns)",
    ] {
        assert!(header.contains(words), "{title}: no {words:?}: {header}");
    }
    let columns = ["p50", "p90", "max", "p50", "p99", "p99.9", "worst"];
    let names = header.lines().find(|l| l.trim_start().starts_with(first));
    let names: Vec<&str> = names.map_or(vec![], |l| l.split_whitespace().collect());
    assert!(names.ends_with(&columns), "{title}: {names:?}");
    let rows = step_rows(out, title, first);
    let labels: Vec<&str> = rows.iter().map(|(l, _)| l.as_str()).collect();
    assert_eq!(labels, expected, "{out}");
    for (label, [m50, m90, mmax, s50, s99, s999, worst]) in &rows {
        let all = [m50, m90, mmax, s50, s99, s999, worst];
        assert!(
            all.iter().all(|f| f.is_finite() && **f >= 0.0),
            "{label}: {all:?}"
        );
        assert!(m50 <= m90 && m90 <= mmax, "{label}: run means {all:?}");
        assert!(
            s50 <= s99 && s99 <= s999 && s999 <= worst,
            "{label}: single {all:?}"
        );
    }
}

#[test]
fn bench_offline_reports_every_law_with_every_estimator_and_the_observer_target() {
    // Timings are not asserted: the targets are set out of reach of any machine, one way or the
    // other, so only the report and the exit code are checked.
    let lenient = [
        "bench",
        "offline",
        "--runs",
        "1",
        "--max-plant-alone-ratio",
        "1e9",
        "--max-fsmc-observer-step-ns",
        "1e9",
    ];
    let o = scara(&lenient);
    assert!(o.status.success(), "{}{}", stdout(&o), stderr(&o));
    let out = stdout(&o);
    let baseline = "baseline: read the inputs only".to_owned();
    let mut expected = vec![baseline.clone()];
    expected.extend(["fsmc", "smc-two-dead-zones", "pd"].map(String::from));
    assert_step_table(
        &out,
        "controller step over the 3001 ticks",
        "law",
        &expected,
    );
    let mut expected = vec![baseline];
    for law in ["fsmc", "smc-two-dead-zones", "pd"] {
        for kind in ["none", "filtered-difference", "observer", "differentiator"] {
            expected.push(format!("{law} + {kind}"));
        }
    }
    let title = "controller step with each estimator";
    assert_step_table(&out, title, "law + estimator", &expected);
    assert!(
        out.contains("configs/real-arm.toml run (angles on its 1048576 counts/rev grid)"),
        "{out}"
    );
    let line = |start: &str| {
        out.lines()
            .find(|l| l.starts_with(start))
            .unwrap_or_else(|| panic!("no line {start:?}: {out}"))
    };
    let target = line("fuzzy-SMC + observer step: ");
    assert!(
        target.contains("ns (mean per step over a run, p50 of the runs; single step: p50 ")
            && target.contains("the fuzzy-SMC step without an estimator")
            && target.ends_with("(target ≤ 1000000000 ns)"),
        "{target}"
    );
    // The absolute factor is printed; it gates only when asked to.
    let absolute = line("fuzzy-SMC offline run: ");
    assert!(
        absolute.contains("faster than real time (p50; not gating: 300× on a quiet machine"),
        "{absolute}"
    );
    let ratio = line("fuzzy-SMC offline run: ×");
    assert!(
        ratio.contains("the time of the plant alone over the same ticks (p50 over p50")
            && ratio.ends_with("target ≤ ×1000000000)"),
        "{ratio}"
    );

    // Targets no machine can meet: the command says so for each, and exits non-zero.
    let strict = [
        "bench",
        "offline",
        "--runs",
        "1",
        "--min-realtime-factor",
        "1e12",
        "--max-plant-alone-ratio",
        "0.001",
        "--max-fsmc-observer-step-ns",
        "0.001",
    ];
    let o = scara(&strict);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    for (shown, said) in [
        (
            "faster than real time (p50; target ≥ 1000000000000×)",
            "below the target of 1000000000000× real time",
        ),
        (
            "target ≤ ×0.001)",
            "the time of the plant alone, above the target of ×0.001",
        ),
        (
            "(target ≤ 0.001 ns)",
            "the fuzzy-SMC + observer step is above the target of 0.001 ns",
        ),
    ] {
        assert!(stdout(&o).contains(shown), "{shown}: {}", stdout(&o));
        assert!(stderr(&o).contains(said), "{said}: {}", stderr(&o));
    }
}

#[test]
fn launch_refuses_both_duration_and_cycles_before_starting_anything() {
    // Each names a run length: neither may silently win over the other.
    let o = scara(&[
        "launch",
        "--system",
        "cli-both-lengths",
        "--duration",
        "1",
        "--cycles",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("'--duration <S>' cannot be used with '--cycles <N>'"),
        "{err}"
    );
    assert!(stdout(&o).is_empty(), "nothing ran: {}", stdout(&o));
}

#[test]
fn device_emulator_help_says_where_each_fault_tick_counts_from() {
    let o = scara(&["device-emulator", "--help"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let help = stdout(&o);
    // The flag's line and its continuation lines, up to the next flag, as one sentence.
    let flag = |name: &str| {
        let mut lines = help
            .lines()
            .skip_while(|l| !l.trim_start().starts_with(&format!("--{name} ")));
        let first = lines.next().unwrap_or_else(|| panic!("--{name} in {help}"));
        let rest = lines.take_while(|l| !l.trim_start().starts_with('-'));
        std::iter::once(first)
            .chain(rest)
            .flat_map(str::split_whitespace)
            .collect::<Vec<_>>()
            .join(" ")
    };
    let stuck = flag("stuck-from");
    assert!(
        stuck.contains("counts from the emulator's start"),
        "{stuck}"
    );
    let burst = flag("loss-burst-at");
    assert!(
        burst.contains("counts from the drive's first enable"),
        "{burst}"
    );
}
