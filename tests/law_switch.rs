//! The law switched on the moving arm (issue 12, acceptance 2), end to end in realtime: `scara ctl
//! law smc-two-dead-zones` while the fuzzy-SMC drives the arm along its path is accepted by the
//! controller, naming the law and the tick; the recording (the monitor's MCAP) shows the step in
//! u at that tick no larger, per axis, than the largest tick-to-tick change of the 100 ticks
//! before, the fsmc's commands before it and the SMC's from it on; and the monitor's chattering
//! figure (the window's high-pass RMS of u) rises the way the two laws differ: in its live JSON
//! lines from the last window wholly before the switch to the first wholly after it (on one axis
//! at least: where those windows fall is the wall clock's), and, computed by the monitor's core
//! over the recording, from the 1000 ticks before the switch to the 1000 from it on, on both
//! axes. The controller's loop allocates nothing while it serves the request.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::collections::BTreeMap;
use std::process::Stdio;
use std::time::{Duration, Instant};

use bus::Bus;
use bus::messages::{JointState, command_flags};
use common::{hand_config, json, pid_of, run, scara, serial, system, text};

/// The path takes the whole run (5 s, 5001 ticks), so the arm moves before and after the switch
/// and the monitor has full 1 s windows on both sides of it.
const MOVING: &str = "[planner]\nmove_s = 5.0\nduration_s = 5.0\n";
/// The switch is asked for once the joint states reach this tick: a full window before it.
const ASK_AT_TICK: u64 = 2000;

/// One command of the recording.
#[derive(Debug, Clone, Copy)]
struct Recorded {
    u_v: [f64; 2],
    law: u64,
    transfer: bool,
}

/// The commands of the recording at `path`, by tick.
fn recorded_commands(path: &std::path::Path) -> BTreeMap<u64, Recorded> {
    let bytes = std::fs::read(path).unwrap();
    let mut out = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic != "/scara/command" {
            continue;
        }
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        let u = |i: usize| v["u_v"][i].as_f64().unwrap();
        out.insert(
            v["tick"].as_u64().unwrap(),
            Recorded {
                u_v: [u(0), u(1)],
                law: v["law"].as_u64().unwrap(),
                transfer: v["flags"].as_u64().unwrap() & u64::from(command_flags::LAW_TRANSFER)
                    != 0,
            },
        );
    }
    out
}

/// The tick an answer line of `scara ctl` names ("... at tick N: ...").
fn answer_tick(line: &str) -> u64 {
    line.split(" at tick ")
        .nth(1)
        .and_then(|rest| rest.split(':').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no tick in {line:?}"))
}

#[test]
fn a_law_switch_while_moving_is_bumpless_and_the_chattering_follows_the_law() {
    let _s = serial();
    let system = system("law-switch");
    let dir = tempfile::tempdir().unwrap();
    let cfg = hand_config(dir.path(), &system, MOVING);
    let file = dir.path().join("run.mcap");
    let monitor = scara()
        .args(["monitor", "--system", &system, "--json"])
        .args(["--record", file.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    assert!(pid_of(&system, "monitor", Duration::from_secs(10)).is_some());
    let bus = Bus::join(&system, "test-law-switch").unwrap();
    let states = bus.subscriber::<JointState>(4096).unwrap();
    let launcher = scara()
        .args(["launch", cfg.to_str().unwrap(), "--json", "--no-monitor"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut newest = 0;
    let deadline = Instant::now() + Duration::from_secs(30);
    while newest < ASK_AT_TICK && Instant::now() < deadline {
        states.wait(Duration::from_millis(5)).unwrap();
        while let Some(s) = states.receive().unwrap() {
            newest = newest.max(s.tick);
        }
    }
    assert!(newest >= ASK_AT_TICK, "the set ran to tick {newest} only");
    let o = run(&["ctl", "--system", &system, "law", "smc-two-dead-zones"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(
        out.contains("law: accepted by the controller")
            && out.contains("switched from fsmc to smc-two-dead-zones"),
        "{out}"
    );
    let k0 = answer_tick(&out);
    // The same law again: refused, with the reason, and nothing changes.
    let o = run(&["ctl", "--system", &system, "law", "smc-two-dead-zones"]);
    let (_, again) = text(&o);
    assert!(!o.status.success());
    assert!(
        again.contains("already running smc-two-dead-zones"),
        "{again}"
    );

    let o = launcher.wait_with_output().unwrap();
    let log = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{log}");
    let summary = json(&o);
    let m = monitor.wait_with_output().unwrap();
    let lines: Vec<serde_json::Value> = text(&m)
        .0
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();

    // The loop served it allocation-free, and logged it.
    let controller = summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "controller")
        .unwrap();
    assert_eq!(controller["loop_allocations"], 0, "{controller}");
    assert!(
        log.contains("controller: law switched from fsmc to smc-two-dead-zones"),
        "{log}"
    );

    // The recording: fsmc up to the switch, the SMC from the answer's tick on.
    let commands = recorded_commands(&file);
    let at = |k: u64| {
        *commands
            .get(&k)
            .unwrap_or_else(|| panic!("tick {k} not recorded"))
    };
    assert!(commands.range(..k0).all(|(_, c)| c.law == 1), "fsmc before");
    assert!(
        commands.range(k0..).all(|(_, c)| c.law == 2),
        "SMC from {k0}"
    );
    // The step at the switch against the 100 ticks before, per axis, exactly.
    let (before, first) = (at(k0 - 1), at(k0));
    for i in 0..2 {
        let bound = (k0 - 100..k0)
            .map(|k| (at(k).u_v[i] - at(k - 1).u_v[i]).abs())
            .fold(0.0, f64::max);
        let step = (first.u_v[i] - before.u_v[i]).abs();
        println!(
            "axis {}: step at the switch tick {k0}: {step:.3e} V; largest of the 100 ticks before: {bound:.3e} V",
            i + 1
        );
        assert!(step <= bound, "axis {}: {step} V > {bound} V", i + 1);
    }
    let transfer_ticks = commands.range(k0..).take_while(|(_, c)| c.transfer).count();
    println!("transfer: {transfer_ticks} ticks");
    assert!(
        transfer_ticks <= 1000,
        "the transfer ends: {transfer_ticks}"
    );

    // The monitor's live windows (its JSON lines, one a second): the last full one wholly before
    // the switch names the fsmc, the first wholly after it the SMC, and its chattering figure
    // has risen.
    let windows: Vec<&serde_json::Value> = lines
        .iter()
        .filter(|l| l["type"] == "window" && l["window_ticks"] == 1000)
        .collect();
    let last_tick = |w: &serde_json::Value| w["tick"].as_u64().unwrap();
    let pre = windows
        .iter()
        .rev()
        .find(|w| last_tick(w) < k0)
        .expect("a full window before the switch");
    let post = windows
        .iter()
        .find(|w| last_tick(w) >= k0 + 1000)
        .expect("a full window after the switch");
    assert_eq!(pre["law"], "fsmc");
    assert_eq!(post["law"], "smc-two-dead-zones");
    let hp = |w: &serde_json::Value, i: usize| w["axes"][i]["hp_rms_u_mv"].as_f64().unwrap();
    for i in 0..2 {
        println!(
            "axis {}: monitor's live window: high-pass RMS u {:.4} mV (fsmc, ticks to {}) -> {:.4} mV (smc, ticks to {})",
            i + 1,
            hp(pre, i),
            last_tick(pre),
            hp(post, i),
            last_tick(post)
        );
    }
    // Where the live window falls is the wall clock's: the SMC's chattering on this path comes
    // and goes with the state (one window here had 30 mV on axis 2, another late in the move
    // 0.001 mV), so the live lines are held to a rise on one axis at least.
    assert!(
        (0..2).any(|i| hp(post, i) >= 5.0 * hp(pre, i)),
        "no axis's chattering rose: {pre} -> {post}"
    );
    // The same figure by the monitor's own core over the recording, on windows placed by the
    // switch: the 1000 ticks before it against the 1000 from it on, on both axes.
    let recorded = scara::recording::read_recording(&file).unwrap().trace;
    let cfg = scara::config::load(&cfg, &Default::default())
        .unwrap()
        .config;
    let window = |from: u64| {
        let mut live =
            monitor::LiveMonitor::new(&cfg.monitor, &cfg.metrics, 0.001, recorded.move_end_tick);
        for r in recorded
            .records
            .iter()
            .filter(|r| (from..from + 1000).contains(&r.tick))
        {
            live.push(*r, monitor::TickTiming::default());
        }
        live.refresh();
        let w = *live.window();
        assert_eq!(
            w.ticks, 1000,
            "the window from {from} is whole in the recording"
        );
        w.axes.map(|a| a.metrics.unwrap().hp_rms_u_mv)
    };
    let (before_mv, after_mv) = (window(k0 - 1000), window(k0));
    for i in 0..2 {
        println!(
            "axis {}: monitor's figure over the recording: {:.4} mV (the 1000 ticks before) -> {:.4} mV (the 1000 from the switch)",
            i + 1,
            before_mv[i],
            after_mv[i]
        );
        // The two-dead-zone SMC chatters at least ten times more than the fuzzy-SMC on the
        // paper's arm (tests/monitor.rs, whole runs); a switch that did not reach the output
        // would leave the figure where it was.
        assert!(
            after_mv[i] >= 5.0 * before_mv[i],
            "axis {}: {} mV after vs {} mV before",
            i + 1,
            after_mv[i],
            before_mv[i]
        );
    }
}

/// The offline composition with the same core (`scara simulate --switch-law`): the README's
/// picture. Deterministic: the trace before the switch is the unswitched run's, bit for bit; the
/// step at the switch is within the bound; the transfer ends, and the high-pass RMS of u over the
/// 0.5 s after the transfer is the SMC's, against the fuzzy-SMC's over the same ticks unswitched.
#[test]
fn offline_the_switch_is_bumpless_and_the_trace_before_it_unchanged() {
    use scara::offline::{self, LawSwitchAt};
    let loaded = scara::config::load(&common::config("fsmc.toml"), &Default::default()).unwrap();
    let k0 = 1000;
    let to = controller::Law::SmcTwoDeadZones;
    let plain = offline::simulate(&loaded.config).unwrap().trace.records;
    let switched = offline::simulate_switching(&loaded.config, &[LawSwitchAt { tick: k0, to }])
        .unwrap()
        .trace
        .records;
    let k0 = k0 as usize;
    for k in 0..k0 {
        assert_eq!(switched[k].u_v, plain[k].u_v, "tick {k}, before the switch");
    }
    for i in 0..2 {
        let bound = (k0 - 100..k0)
            .map(|k| (switched[k].u_v[i] - switched[k - 1].u_v[i]).abs())
            .fold(0.0, f64::max);
        let step = (switched[k0].u_v[i] - switched[k0 - 1].u_v[i]).abs();
        println!(
            "offline, axis {}: step {step:.3e} V at the switch, bound {bound:.3e} V",
            i + 1
        );
        assert!(step <= bound, "axis {}: {step} > {bound}", i + 1);
    }
    // The figures of the 500 ticks from 1.1 s (past any transfer: at most 1000 ticks at 1 kHz,
    // and this one, at the SMC's, far shorter) against the unswitched run's.
    let hp = monitor::HighPass::new(&loaded.config.metrics, 0.001).unwrap();
    let hp_rms_mv = |records: &[monitor::TickRecord], i: usize| {
        let u: Vec<f64> = records[1100..1600].iter().map(|r| r.u_v[i]).collect();
        hp.zero_phase_rms(&u) * 1e3
    };
    for i in 0..2 {
        let (a, b) = (hp_rms_mv(&plain, i), hp_rms_mv(&switched, i));
        println!(
            "offline, axis {}: HP RMS u 1.1-1.6 s: fsmc {a:.3} mV, switched to the SMC {b:.3} mV",
            i + 1
        );
        assert!(b >= 5.0 * a, "axis {}: {b} vs {a}", i + 1);
    }
    // Refused: the law running, and a tick beyond the run.
    let refused =
        |tick, to| offline::simulate_switching(&loaded.config, &[LawSwitchAt { tick, to }]);
    assert!(refused(10, controller::Law::Fsmc).is_err());
    assert!(refused(1_000_000, controller::Law::Pd).is_err());
}
