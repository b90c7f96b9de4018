//! Jobs on the process set (issue 12, acceptance 3): a job of eight segments (lines and arcs,
//! blended corners, a dwell; `configs/job-tour.toml`) runs in lockstep with the same trace as
//! `scara simulate`, bit for bit, and in realtime from `scara ctl run` on an idle set with the
//! planned reference tick for tick; a job with one unreachable point, or starting elsewhere than
//! where the arm rests, is refused before anything moves, the refusal naming the segment.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};

use bus::Bus;
use bus::messages::Reference;
use common::{
    SetGuard, csv_rows, ctl, drain_references, keep_references_until, run, scara, serial, system,
    text,
};
use scara::config::{self, Overrides};
use trajectory_planner::RunPath;

/// `configs/job-tour.toml` under the system name `system`, in `dir`.
fn tour_config(dir: &Path, system: &str) -> PathBuf {
    let path = dir.join("tour.toml");
    let text = format!(
        "extends = {:?}\n[system]\nname = {system:?}\n",
        common::config("job-tour.toml").display().to_string()
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// The tour's path as every process of the set plans it.
fn tour_path(cfg: &Path) -> RunPath {
    let loaded = config::load(cfg, &Overrides::default()).unwrap();
    let path = loaded.config.run_path().unwrap();
    assert!(matches!(path, RunPath::Job(_)), "[job] is the run's path");
    path
}

#[test]
fn a_job_runs_in_lockstep_with_the_trace_of_simulate_bit_for_bit() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("job-ls");
    let cfg = tour_config(dir.path(), &system);
    let (ls, sim) = (dir.path().join("lockstep"), dir.path().join("simulate"));
    let o = run(&[
        "launch",
        cfg.to_str().unwrap(),
        "--mode",
        "lockstep",
        "--out",
        ls.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    let summary = common::json(&o);
    common::simulate_to(&cfg, &sim);
    let a = std::fs::read(ls.join("trace.csv")).unwrap();
    let b = std::fs::read(sim.join("trace.csv")).unwrap();
    assert!(a == b, "the lockstep trace differs from simulate's");
    let path = tour_path(&cfg);
    assert_eq!(summary["ticks"], path.len() as u64, "{summary}");
    // The trace is the job's: its reference at every tick is the job's sample.
    let rows = csv_rows(&ls.join("trace.csv"));
    assert_eq!(rows.len(), path.len());
    for (tick, row) in rows.iter().enumerate() {
        let planned = path.sample(tick as u64);
        for (col, v) in [("x_ref_m", planned.xy_m.x), ("y_ref_m", planned.xy_m.y)] {
            let got: f64 = row[col].parse().unwrap();
            assert!((got - v).abs() < 1e-12, "tick {tick}: {col} {got} ≠ {v}");
        }
    }
    // And it tracks it: the figures the README states.
    let metrics: serde_json::Value =
        serde_json::from_slice(&std::fs::read(ls.join("metrics.json")).unwrap()).unwrap();
    for axis in 0..2 {
        let rms = metrics["axes"][axis]["rms_e_mrad"].as_f64().unwrap();
        let max = metrics["axes"][axis]["max_e_mrad"].as_f64().unwrap();
        println!(
            "axis {}: RMS e {rms:.3} mrad, max |e| {max:.3} mrad",
            axis + 1
        );
        assert!(rms < 2.0 && max < 5.0, "axis {}: {rms} / {max}", axis + 1);
    }
}

fn launch_idle(cfg: &Path) -> Child {
    scara()
        .args(["launch", cfg.to_str().unwrap(), "--idle", "--json"])
        .arg("--no-monitor")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The tick of an accepted `run`'s answer line: "... ticks A to B".
fn job_ticks(line: &str) -> (u64, u64) {
    let at = line.find("ticks ").unwrap() + "ticks ".len();
    let mut words = line[at..].split_whitespace();
    let first = words.next().unwrap().parse().unwrap();
    assert_eq!(words.next(), Some("to"), "{line}");
    let last = words.next().unwrap().parse().unwrap();
    (first, last)
}

#[test]
fn ctl_run_streams_the_job_as_planned_and_refuses_a_bad_one_naming_the_segment() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("job-ctl");
    let cfg = tour_config(dir.path(), &system);
    let path = tour_path(&cfg);
    let tour = common::config("job-tour.toml");
    let bus = Bus::join(&system, "test-jobs").unwrap();
    let refs = bus.subscriber::<Reference>(4096).unwrap();
    let mut set = SetGuard(Some(launch_idle(&cfg)));
    let mut seen = Vec::new();
    keep_references_until(&refs, &mut seen, |s| s.len() > 100);
    assert!(seen.len() > 100, "the idle set streams its hold");

    // One point out of reach (the last segment ends 0.73 m from the base; the arm reaches
    // 0.65): refused before anything moves, naming the segment.
    let bad_text = std::fs::read_to_string(&tour)
        .unwrap()
        .replace("to_m = [0.450, 0.200]", "to_m = [0.700, 0.200]");
    let bad = dir.path().join("bad-job.toml");
    std::fs::write(&bad, bad_text).unwrap();
    let (ok, line) = ctl(&system, &["run", bad.to_str().unwrap()]);
    assert!(!ok && line.contains("segment 8"), "{line}");
    assert!(line.contains("refused by the planner"), "{line}");
    // Starting elsewhere: refused, with the move that would make it start.
    let elsewhere = dir.path().join("elsewhere.toml");
    std::fs::write(
        &elsewhere,
        std::fs::read_to_string(&tour)
            .unwrap()
            .replace("start_xy_m = [0.400, 0.150]", "start_xy_m = [0.350, 0.150]"),
    )
    .unwrap();
    let (ok, line) = ctl(&system, &["run", elsewhere.to_str().unwrap()]);
    assert!(
        !ok && line.contains("the job starts at (0.350, 0.150)") && line.contains("move-to"),
        "{line}"
    );
    // A file that breaks a rule of its own is refused by ctl itself, naming the file and key.
    let fast = dir.path().join("fast.toml");
    std::fs::write(
        &fast,
        std::fs::read_to_string(&tour)
            .unwrap()
            .replace("max_speed_m_s = 0.2 ", "max_speed_m_s = -0.2 "),
    )
    .unwrap();
    let (ok, line) = ctl(&system, &["run", fast.to_str().unwrap()]);
    assert!(
        !ok && line.contains("fast.toml") && line.contains("job.max_speed_m_s"),
        "{line}"
    );
    drain_references(&refs, &mut seen);
    assert!(
        seen.iter()
            .all(|r| r.qd_rad_s == [0.0; 2] && r.q_rad == seen[0].q_rad),
        "nothing moved"
    );

    let (ok, line) = ctl(&system, &["run", tour.to_str().unwrap()]);
    assert!(ok && line.contains("running the job"), "{line}");
    let (first, last) = job_ticks(&line);
    assert_eq!(last - first, path.len() as u64 - 1, "{line}");
    let (ok, again) = ctl(&system, &["run", tour.to_str().unwrap()]);
    assert!(!ok && again.contains("the arm is moving"), "{again}");
    keep_references_until(&refs, &mut seen, |s| s.last().unwrap().tick > last + 10);
    let mut set_child = set.0.take().unwrap();
    common::kill(set_child.id(), libc::SIGTERM);
    let _ = set_child.wait();
    drain_references(&refs, &mut seen);
    // From its first tick, every reference is the job's sample, bit for bit.
    let bits = |v: [f64; 2]| v.map(f64::to_bits);
    let mut checked = 0;
    for r in seen.iter().filter(|r| r.tick >= first && r.tick <= last) {
        let planned = path.sample(r.tick - first);
        let want = [
            [planned.q_rad.x, planned.q_rad.y],
            [planned.qd_rad_s.x, planned.qd_rad_s.y],
            [planned.qdd_rad_s2.x, planned.qdd_rad_s2.y],
        ];
        assert_eq!(
            [bits(r.q_rad), bits(r.qd_rad_s), bits(r.qdd_rad_s2)],
            want.map(bits),
            "tick {} (job tick {})",
            r.tick,
            r.tick - first
        );
        checked += 1;
    }
    assert_eq!(checked, path.len(), "every tick of the job was seen");
}
