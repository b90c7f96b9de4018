//! The process set in lockstep: its per-tick trace equals `scara simulate`'s bit for bit, for each
//! law and, on the real-arm sensor, for each estimator; the loops of controller and plant make no
//! heap allocation in steady state; two sets with different system names run side by side without
//! interfering; with the plant disturbances (`initial_offset_rad`, `payload_step`) the trace still
//! equals `simulate`'s.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::path::Path;

use common::*;

fn lockstep_equals_simulate(law: &str) -> serde_json::Value {
    lockstep_trace_equals_simulate(&config(&format!("{law}.toml")), law).0
}

/// Launches the set on `cfg` in lockstep under its own system name (tagged `tag`) and checks its
/// trace equals `simulate`'s on the same file byte for byte; returns the launch summary and the
/// trace.
fn lockstep_trace_equals_simulate(cfg: &Path, tag: &str) -> (serde_json::Value, Vec<u8>) {
    let dir = tempfile::tempdir().unwrap();
    let (ls, sim) = (dir.path().join("lockstep"), dir.path().join("simulate"));
    let system = system(&format!("ls-{tag}"));
    let o = run(&[
        "launch",
        cfg.to_str().unwrap(),
        "--mode",
        "lockstep",
        "--system",
        &system,
        "--out",
        ls.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    let summary = json(&o);
    simulate_to(cfg, &sim);
    let a = std::fs::read(ls.join("trace.csv")).unwrap();
    let b = std::fs::read(sim.join("trace.csv")).unwrap();
    assert_eq!(a.len(), b.len(), "{tag}: traces differ in length");
    if a != b {
        let (ta, tb) = (String::from_utf8_lossy(&a), String::from_utf8_lossy(&b));
        let first = ta.lines().zip(tb.lines()).position(|(x, y)| x != y);
        panic!("{tag}: traces differ from line {first:?}");
    }
    assert_eq!(summary["ticks"], 3001);
    assert_eq!(summary["mode"], "lockstep");
    (summary, a)
}

/// Every real-time process of the set made no heap allocation in its loop, and the controller's
/// and plant's loops ran past steady state.
fn assert_loops_allocate_nothing(summary: &serde_json::Value) {
    assert_eq!(summary["allocation_counting"], true);
    for p in summary["processes"].as_array().unwrap() {
        let name = p["name"].as_str().unwrap();
        if name == "monitor" {
            // Not a real-time process: not counted.
            assert!(p["loop_allocations"].is_null(), "{p}");
            continue;
        }
        assert_eq!(
            p["loop_allocations"], 0,
            "{name} allocated in its loop: {p}"
        );
        assert_eq!(p["exit"], "exited normally", "{p}");
        if name == "controller" || name == "plant" {
            // The loops did run past steady state and publish every tick through the pool.
            assert!(p["loop_pooled_blocks"].as_u64().unwrap() > 2000, "{p}");
        }
    }
}

#[test]
fn lockstep_fsmc_equals_simulate_bit_for_bit_and_allocates_nothing() {
    let _s = serial();
    let summary = lockstep_equals_simulate("fsmc");
    assert_loops_allocate_nothing(&summary);
}

/// Issue 10: on the real arm's sensor (`configs/real-arm.toml`: a 2^20 counts/rev encoder, 0.5 ms
/// actuator lag), the set in lockstep equals `simulate` bit for bit with every estimator, and no
/// loop allocates.
#[test]
fn lockstep_equals_simulate_bit_for_bit_with_every_estimator_and_allocates_nothing() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let mut traces: Vec<(&str, Vec<u8>)> = Vec::new();
    for kind in ["none", "filtered-difference", "observer", "differentiator"] {
        let layer = dir.path().join(format!("{kind}.toml"));
        std::fs::write(
            &layer,
            format!(
                "extends = {:?}\n[controller.estimator]\nkind = {kind:?}\n",
                config("real-arm.toml").display().to_string()
            ),
        )
        .unwrap();
        let (summary, trace) = lockstep_trace_equals_simulate(&layer, kind);
        assert_eq!(summary["law"], "fsmc", "{kind}");
        assert_loops_allocate_nothing(&summary);
        traces.push((kind, trace));
    }
    // Each layer did change the estimator: no two kinds command the same voltages.
    for (i, (a, ta)) in traces.iter().enumerate() {
        for (b, tb) in &traces[i + 1..] {
            assert_ne!(ta, tb, "{a} and {b} gave the same trace");
        }
    }
}

#[test]
fn lockstep_smc_two_dead_zones_equals_simulate_bit_for_bit() {
    let _s = serial();
    lockstep_equals_simulate("smc-two-dead-zones");
}

#[test]
fn two_sets_side_by_side_do_not_interfere() {
    let _s = serial();
    let a = std::thread::spawn(|| lockstep_equals_simulate("fsmc"));
    let b = std::thread::spawn(|| lockstep_equals_simulate("pd"));
    let (a, b) = (a.join().unwrap(), b.join().unwrap());
    assert_ne!(a["system"], b["system"]);
    assert_eq!(
        (a["law"].as_str(), b["law"].as_str()),
        (Some("fsmc"), Some("pd"))
    );
    for s in [&a, &b] {
        assert_eq!(s["lost"]["recorder_orphan_commands"], 0, "{s}");
        assert_eq!(s["lost"]["unanswered_states"], 0, "{s}");
    }
}

#[test]
fn a_second_launch_with_a_running_system_name_is_refused() {
    let _s = serial();
    let system = system("dup");
    let mut first = scara()
        .args(["launch", "--system", &system, "--duration", "4", "--json"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    assert!(pid_of(&system, "plant", std::time::Duration::from_secs(10)).is_some());
    let o = run(&["launch", "--system", &system, "--mode", "lockstep"]);
    assert!(!o.status.success());
    assert!(text(&o).1.contains("already running"), "{}", text(&o).1);
    kill(first.id(), libc::SIGTERM);
    let status = first.wait().unwrap();
    assert!(
        status.success(),
        "a user stop (SIGTERM) is a clean exit: {status}"
    );
}

#[test]
fn lockstep_with_plant_disturbances_equals_simulate_and_allocates_nothing() {
    // The plant process builds its arm through the same core as `simulate`: an offset start and
    // a payload picked up at 0.7 s (after the loop is steady) give the same trace, and the
    // switch to the loaded arm allocates nothing.
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let layer = dir.path().join("disturbed.toml");
    let text = format!(
        "extends = \"{}\"\n[plant.sim]\ninitial_offset_rad = [0.02, -0.03]\n\
         payload_step = {{ at_s = 0.7, kg = 10.0 }}\n",
        config("smc-two-dead-zones.toml").display()
    );
    std::fs::write(&layer, text).unwrap();
    let summary = lockstep_trace_equals_simulate(&layer, "disturbed").0;
    for axis in 0..2 {
        let share = summary["axes"][axis]["dead_zone_share"].as_f64().unwrap();
        assert!(
            share < 1.0,
            "axis {}: the offset start must leave the zones",
            axis + 1
        );
    }
    let plant = summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "plant")
        .unwrap();
    assert_eq!(plant["loop_allocations"], 0, "{plant}");
}
