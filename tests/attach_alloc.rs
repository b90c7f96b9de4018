//! Tools attaching to a running set and leaving it again — a headless monitor, a raw subscriber
//! of the joint states and commands, `scara reset` — cost the real-time loops no heap
//! allocation: each loop's count in the launch summary stays 0 (issue 9, item 15).
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use bus::Bus;
use bus::messages::{Command, Health, JointState, LifeState, Role};
use common::*;

/// Ticks every loop must have run before the tools attach: well past its steady state (tick
/// 100), from where its allocations are counted.
const ATTACH_AFTER_TICK: u64 = 400;
/// Ticks the plant side must run after the last tool left, so every loop has sent (and updated
/// its connections) many times since.
const SETTLE_TICKS: u64 = 300;
/// Longest the test waits for a set to get somewhere before it fails (the VM stalls; far above).
const PATIENCE: Duration = Duration::from_secs(30);

/// The latest heartbeat of each role of `system`, read through `health`.
fn heartbeats(health: &bus::Subscriber<Health>, latest: &mut [Option<Health>; 6]) {
    while let Some(h) = health.receive().unwrap() {
        if let Some(role) = Role::from_code(h.role) {
            latest[role as usize] = Some(h);
        }
    }
}

/// Waits until every role in `roles` runs at tick `tick` or later.
fn wait_for_tick(health: &bus::Subscriber<Health>, roles: &[Role], tick: u64) {
    let mut latest = [None; 6];
    let deadline = Instant::now() + PATIENCE;
    loop {
        heartbeats(health, &mut latest);
        let there = roles.iter().all(|&r| {
            latest[r as usize].is_some_and(|h| {
                h.tick >= tick && LifeState::from_code(h.state) == Some(LifeState::Running)
            })
        });
        if there {
            return;
        }
        assert!(Instant::now() < deadline, "no tick {tick} from {roles:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The latest tick of `role`.
fn latest_tick(health: &bus::Subscriber<Health>, role: Role) -> u64 {
    let mut latest = [None; 6];
    heartbeats(health, &mut latest);
    latest[role as usize].map_or(0, |h| h.tick)
}

/// A raw subscriber of the joint states and one of the commands, created by this process: each
/// gets a message (so the loops' publishers did connect to them), then both leave.
fn attach_raw_subscribers(bus: &Bus) {
    let states = bus.subscriber::<JointState>(4).unwrap();
    let commands = bus.subscriber::<Command>(4).unwrap();
    let deadline = Instant::now() + PATIENCE;
    let (mut got_state, mut got_command) = (false, false);
    while !(got_state && got_command) {
        assert!(
            Instant::now() < deadline,
            "nothing received on the raw subscribers"
        );
        states.wait(Duration::from_millis(10)).unwrap();
        got_state |= states.receive().unwrap().is_some();
        got_command |= commands.receive().unwrap().is_some();
    }
}

/// `scara args` to the end, successfully.
fn run_ok(args: &[&str]) {
    let o = run(args);
    assert!(o.status.success(), "scara {args:?}: {}", text(&o).1);
}

/// Attaches the tools to the running `system` one after the other, once its `loops` are well
/// past steady state, and waits until they have run on after the last one left (the plant side,
/// the set's clock, first in `loops`).
fn attach_and_leave(system: &str, loops: &[Role]) {
    let bus = Bus::join(system, &format!("attach-test-{}", std::process::id())).unwrap();
    let health = bus.subscriber::<Health>(256).unwrap();
    wait_for_tick(&health, loops, ATTACH_AFTER_TICK);
    attach_raw_subscribers(&bus);
    run_ok(&[
        "monitor",
        "--system",
        system,
        "--headless",
        "--duration",
        "1",
    ]);
    run_ok(&["reset", "--system", system]);
    let after = latest_tick(&health, loops[0]) + SETTLE_TICKS;
    wait_for_tick(&health, loops, after);
}

/// Stops the launcher with SIGTERM (a user stop) and returns its summary.
fn stop_and_summarize(launcher: Child) -> serde_json::Value {
    kill(launcher.id(), libc::SIGTERM);
    let o = launcher.wait_with_output().unwrap();
    assert!(
        o.status.success(),
        "a user stop is a clean exit: {}",
        text(&o).1
    );
    json(&o)
}

/// Every real-time loop of the summary made 0 heap allocations, and did run through its pool.
fn assert_no_loop_allocated(summary: &serde_json::Value, loops: &[&str]) {
    assert_eq!(summary["allocation_counting"], true, "{summary}");
    let processes = summary["processes"].as_array().unwrap();
    let mut counts = Vec::new();
    for name in loops {
        let p = processes
            .iter()
            .find(|p| p["name"] == *name)
            .unwrap_or_else(|| panic!("no {name} in {summary}"));
        counts.push((name, p["loop_allocations"].clone()));
        assert!(p["loop_pooled_blocks"].as_u64().unwrap() > 0, "{p}");
    }
    assert!(
        counts.iter().all(|(_, n)| *n == 0),
        "heap allocations in the loops while tools attached and left: {counts:?}"
    );
}

fn launch(args: &[&str]) -> Child {
    scara()
        .args(args)
        .args(["--duration", "60", "--no-monitor", "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn tools_attaching_and_leaving_cost_the_simulated_set_no_loop_allocation() {
    let _s = serial();
    let system = system("attach");
    let launcher = launch(&["launch", "--system", &system]);
    attach_and_leave(&system, &[Role::Plant, Role::Controller, Role::Planner]);
    let summary = stop_and_summarize(launcher);
    assert_no_loop_allocated(&summary, &["plant", "controller", "planner"]);
}

/// `configs/bridge.toml` with this test's system name and UDP ports, and link limits far above
/// this VM's stalls (the subject here is allocation, not the link: see tests/bridge.rs).
fn bridge_config(dir: &Path, system: &str) -> PathBuf {
    let base = 24_000 + (std::process::id() % 1000) as u16 * 4;
    bridge_config_file(dir, system, (base, base + 1), "", STALL_TOLERANT)
}

#[test]
fn tools_attaching_and_leaving_cost_the_bridge_set_no_loop_allocation() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("attach-br");
    let cfg = bridge_config(dir.path(), &system);
    let cfg = cfg.to_str().unwrap();
    let mut emulator = scara()
        .args(["device-emulator", "--config", cfg])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let launcher = launch(&["launch", cfg]);
    attach_and_leave(&system, &[Role::Plant, Role::Controller, Role::Planner]);
    let summary = stop_and_summarize(launcher);
    kill(emulator.id(), libc::SIGTERM);
    let _ = emulator.wait();
    let plant_side = summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] != "controller" && p["name"] != "planner" && p["name"] != "monitor")
        .and_then(|p| p["name"].as_str())
        .unwrap()
        .to_owned();
    assert_no_loop_allocated(&summary, &[&plant_side, "controller", "planner"]);
}
