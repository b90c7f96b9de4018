//! New gains on the moving arm (issue 12, `scara ctl gains FILE`), end to end in realtime: a file
//! of gains that breaks a rule of `scara check` (an existence condition, a key's own rule) is
//! refused by the controller naming the key, a file that is no gains file is refused by `ctl`
//! itself naming the file and the key, and a good one is accepted with the tick it takes effect
//! at; the commands show the hand-over of `controller::law_switch` (the step in u there no larger,
//! per axis, than the largest tick-to-tick change of the 100 ticks before, unless the offset is
//! spread over exactly 1000 ticks); the controller's loop allocates nothing. (That the gains take
//! effect, bit for bit, is `controller/tests/retune.rs`.)
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::collections::BTreeMap;
use std::process::Stdio;
use std::time::{Duration, Instant};

use bus::Bus;
use bus::messages::{Command, JointState, command_flags};
use common::{hand_config, json, scara, serial, system};
use controller::law_switch::MAX_TRANSFER_TICKS;

/// The path takes the whole run (5 s), so the arm moves before and after the new gains.
const MOVING: &str = "[planner]\nmove_s = 5.0\nduration_s = 5.0\n";

/// `scara ctl --system S gains FILE` with `text` as FILE: (accepted, the answer's line).
fn gains(system: &str, dir: &std::path::Path, name: &str, text_: &str) -> (bool, String) {
    let file = dir.join(name);
    std::fs::write(&file, text_).unwrap();
    common::ctl(system, &["gains", file.to_str().unwrap()])
}

/// Keeps the commands by tick until the joint states reach `tick` (the subscriber's buffer
/// holds fewer than the run's commands).
fn keep_commands_until(
    states: &bus::Subscriber<JointState>,
    commands: &bus::Subscriber<Command>,
    kept: &mut BTreeMap<u64, Command>,
    tick: u64,
) {
    let mut newest = 0;
    let deadline = Instant::now() + Duration::from_secs(30);
    while newest < tick && Instant::now() < deadline {
        states.wait(Duration::from_millis(5)).unwrap();
        while let Some(s) = states.receive().unwrap() {
            newest = newest.max(s.tick);
        }
        while let Some(c) = commands.receive().unwrap() {
            kept.insert(c.tick, c);
        }
    }
    assert!(newest >= tick, "the set ran to tick {newest} only");
}

#[test]
fn new_gains_on_the_moving_arm_are_checked_and_taken_bumpless() {
    let _s = serial();
    let system = system("gains");
    let dir = tempfile::tempdir().unwrap();
    let cfg = hand_config(dir.path(), &system, MOVING);
    let bus = Bus::join(&system, "test-gains").unwrap();
    let states = bus.subscriber::<JointState>(4096).unwrap();
    let commands = bus.subscriber::<Command>(8192).unwrap();
    let launcher = scara()
        .args(["launch", cfg.to_str().unwrap(), "--json", "--no-monitor"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut by_tick = BTreeMap::new();
    keep_commands_until(&states, &commands, &mut by_tick, 1000);
    let d = dir.path();
    let (ok, line) = gains(
        &system,
        d,
        "eq6.toml",
        "[controller.axis1.sliding]\nalpha_v_per_rad = [-0.2, 0.621]\n",
    );
    assert!(!ok && line.contains("refused by the controller"), "{line}");
    assert!(
        line.contains("controller.axis1.sliding.alpha_v_per_rad[0]") && line.contains("Eq. 6"),
        "{line}"
    );
    let (ok, line) = gains(
        &system,
        d,
        "negative.toml",
        "[controller.axis2.sliding]\nc_per_s = -1.0\n",
    );
    assert!(
        !ok && line.contains("refused by the controller") && line.contains("c_per_s"),
        "{line}"
    );
    let (ok, line) = gains(&system, d, "law.toml", "[controller]\nlaw = \"pd\"\n");
    assert!(
        !ok && line.contains("law.toml") && line.contains("controller.law"),
        "{line}"
    );
    keep_commands_until(&states, &commands, &mut by_tick, 2000);
    let (ok, line) = gains(
        &system,
        d,
        "softer.toml",
        "[controller.axis1.fuzzy]\nk3_v = 0.4\n[controller.axis2.fuzzy]\nk3_v = 0.4\n",
    );
    assert!(ok && line.contains("new gains for fsmc"), "{line}");
    let k0: u64 = line
        .split("from the command of tick ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no tick in {line}"));

    keep_commands_until(&states, &commands, &mut by_tick, k0 + 1200);
    let o = launcher.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = json(&o);
    let controller = summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "controller")
        .unwrap();
    assert_eq!(controller["loop_allocations"], 0, "{controller}");

    let at = |k: u64| by_tick.get(&k).unwrap_or_else(|| panic!("no command {k}"));
    let transfer = |k: u64| at(k).flags & command_flags::LAW_TRANSFER != 0;
    assert!(!transfer(k0 - 1), "no transfer before the new gains");
    // The transfer (T1 of controller::law_switch): the step at k0 within B, the largest change
    // of the 100 ticks before, unless walking the offset at B would take more than 1000 ticks;
    // then it is spread over 1000 (and the step is larger than B). Its ticks: the commands it
    // flagged, as `controller/tests/law_switch.rs` counts them (the offset walked down to zero
    // over 1000 steps ends on the 999th or, by rounding, the 1000th).
    let ticks = (k0..k0 + 1100).take_while(|&k| transfer(k)).count() as u32;
    assert!(ticks <= MAX_TRANSFER_TICKS, "a transfer of {ticks} ticks");
    for i in 0..2 {
        let bound = (k0 - 100..k0)
            .map(|k| (at(k).u_v[i] - at(k - 1).u_v[i]).abs())
            .fold(0.0, f64::max);
        let step = (at(k0).u_v[i] - at(k0 - 1).u_v[i]).abs();
        println!(
            "axis {}: step {step:.3e} V at tick {k0}, B {bound:.3e} V; transfer {ticks} ticks",
            i + 1
        );
        assert!(
            step <= bound || ticks.abs_diff(MAX_TRANSFER_TICKS) <= 1,
            "axis {}: step {step} > B {bound}, and the transfer took {ticks} ticks",
            i + 1
        );
    }
}
