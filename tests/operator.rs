//! The operator service (`scara ctl`, `bus::operator`): the e-stop puts zero volts at the plant
//! side within two ticks of the request, on the simulated arm and through the bridge, in
//! realtime; it stays latched until a reset; the plant's loop allocates nothing while it serves
//! the requests; `scara ctl` says what was done and exits 0, or says why not and exits non-zero.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::net::UdpSocket;
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use bus::Bus;
use bus::clock::monotonic_ns;
use bus::messages::{JointState, PlantStatus};
use bus::operator::{OperatorAnswer, OperatorClient, request_kind};
use common::{
    STALL_TOLERANT, Tmux, bridge_config_file, hand_config, json, run, run_log, scara, serial,
    system,
};

/// E-stop trials per run.
const TRIALS: usize = 100;
/// How long one answer may take (a host stall is no failure of the e-stop: its tick is judged).
const ANSWER_WAIT: Duration = Duration::from_secs(2);

/// The joint state of one tick, as the test keeps it.
#[derive(Debug, Clone, Copy)]
struct Seen {
    tick: u64,
    t_sample_ns: u64,
    estopped: bool,
    zero_volts: bool,
}

/// One trial: when the e-stop was sent, its answer, and the reset's answer.
#[derive(Debug, Clone, Copy)]
struct Trial {
    t_sent_ns: u64,
    estop: OperatorAnswer,
    reset: OperatorAnswer,
}

/// A small deterministic generator for the trials' random instants.
struct Lcg(u64);

impl Lcg {
    fn below(&mut self, n: u64) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 33) % n
    }
}

fn launch(cfg: &Path) -> Child {
    scara()
        .args(["launch", cfg.to_str().unwrap(), "--json", "--no-monitor"])
        .args(["--duration", "60"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Takes every joint state that arrived.
fn drain(states: &bus::Subscriber<JointState>, seen: &mut Vec<Seen>) {
    while let Some(s) = states.receive().unwrap() {
        let status = s.status_flags();
        seen.push(Seen {
            tick: s.tick,
            t_sample_ns: s.t_sample_ns,
            estopped: status.contains(PlantStatus::ESTOPPED),
            zero_volts: s.applied_u_v == [0.0, 0.0],
        });
    }
}

/// Sleeps `ms` while keeping the joint states.
fn keep_for(ms: u64, states: &bus::Subscriber<JointState>, seen: &mut Vec<Seen>) {
    let until = Instant::now() + Duration::from_millis(ms);
    while Instant::now() < until {
        states.wait(Duration::from_millis(1)).unwrap();
        drain(states, seen);
    }
}

/// Runs [`TRIALS`] e-stops at random instants (each released by a reset after a random hold)
/// against the set on `cfg`, which must be running; then stops the set. Returns the trials,
/// the joint states and the launcher's JSON summary.
fn estop_trials(cfg: &Path, system: &str) -> (Vec<Trial>, Vec<Seen>, serde_json::Value) {
    let bus = Bus::join(system, "test-operator").unwrap();
    let states = bus.subscriber::<JointState>(4096).unwrap();
    let mut client = OperatorClient::new(&bus).unwrap();
    let launcher = launch(cfg);
    let mut seen = Vec::new();
    // Moving, past the start-up: the e-stops hit the arm on its path.
    let deadline = Instant::now() + Duration::from_secs(30);
    while seen.last().is_none_or(|s: &Seen| s.tick < 300) && Instant::now() < deadline {
        keep_for(5, &states, &mut seen);
    }
    // The operator's panel is a real-time client, as an e-stop's should be.
    common::become_a_realtime_client();
    let mut rng = Lcg(0x5ca2a);
    let mut trials = Vec::new();
    for _ in 0..TRIALS {
        keep_for(3 + rng.below(25), &states, &mut seen);
        let t_sent_ns = monotonic_ns();
        let estop = client
            .ask(request_kind::ESTOP, [0.0; 4], ANSWER_WAIT)
            .unwrap();
        keep_for(5 + rng.below(15), &states, &mut seen);
        let reset = client
            .ask(request_kind::RESET, [0.0; 4], ANSWER_WAIT)
            .unwrap();
        trials.push(Trial {
            t_sent_ns,
            estop,
            reset,
        });
    }
    keep_for(20, &states, &mut seen);
    bus::realtime::leave_realtime();
    common::kill(launcher.id(), libc::SIGINT);
    let o = launcher.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (trials, seen, json(&o))
}

/// The ticks from the request to zero volts at the plant side, per trial: the e-stop's tick less
/// the newest tick sampled before the request was sent (0: the tick being written then; 1: the
/// next one). Asserts what every trial must show on its joint states.
fn ticks_to_zero_volts(trials: &[Trial], seen: &[Seen]) -> Vec<(u64, u64)> {
    let at = |tick: u64| seen.iter().find(|s| s.tick == tick);
    let mut out = Vec::new();
    for (i, t) in trials.iter().enumerate() {
        assert!(t.estop.accepted() && t.reset.accepted(), "trial {i}: {t:?}");
        assert_eq!(t.estop.role, bus::messages::Role::Plant as u32);
        let e = t.estop.tick;
        let before = seen
            .iter()
            .filter(|s| s.t_sample_ns < t.t_sent_ns)
            .map(|s| s.tick)
            .max()
            .unwrap();
        assert!(
            e >= before,
            "trial {i}: e-stop at tick {e}, sent after tick {before}"
        );
        // The plant side's own loop around the request: its largest gap between two samples
        // from `before` to `e` (a host stall freezes it: then the ticks count the stall).
        let gap_ns = seen
            .windows(2)
            .filter(|w| w[0].tick >= before && w[1].tick <= e)
            .map(|w| w[1].t_sample_ns.saturating_sub(w[0].t_sample_ns))
            .max()
            .unwrap_or(0);
        out.push((e - before, gap_ns));
        // The first tick that says so is the one the answer names, and the arm is at zero volts
        // from it to the reset.
        assert!(
            at(e - 1).is_none_or(|s| !s.estopped),
            "trial {i}: tick {} was e-stopped already",
            e - 1
        );
        for k in e..t.reset.tick {
            let s = at(k).unwrap_or_else(|| panic!("trial {i}: tick {k} not seen"));
            assert!(s.estopped && s.zero_volts, "trial {i}: tick {k}: {s:?}");
        }
        assert!(t.reset.tick > e, "trial {i}: reset after the e-stop");
        let after = at(t.reset.tick).unwrap();
        assert!(!after.estopped, "trial {i}: released at the reset's tick");
    }
    out
}

/// A gap between two of the plant side's samples this long is reported as a host stall (the
/// loop samples every 1 ms).
const STALL_NS: u64 = 3_000_000;

/// Every trial within 2 ticks (the failure shows each trial's ticks and the plant side's
/// largest gap between two samples around it, in ns).
fn assert_within_two_ticks(ticks: &[(u64, u64)]) {
    assert!(ticks.iter().all(|(t, _)| *t <= 2), "{ticks:?}");
}

/// The distribution, printed.
fn report(what: &str, ticks: &[(u64, u64)], trials: &[Trial]) {
    let mut hist = [0usize; 4];
    for (t, _) in ticks {
        hist[(*t as usize).min(3)] += 1;
    }
    let stalls: Vec<String> = ticks
        .iter()
        .filter(|(_, gap)| *gap > STALL_NS)
        .map(|(t, gap)| format!("{t} ticks in a {:.1} ms stall", *gap as f64 / 1e6))
        .collect();
    let mut us: Vec<f64> = trials
        .iter()
        .map(|t| (t.estop.t_arrived_ns.saturating_sub(t.t_sent_ns)) as f64 / 1e3)
        .collect();
    us.sort_by(f64::total_cmp);
    println!(
        "{what}: {} e-stops, ticks from the request to zero volts: 0: {}, 1: {}, 2: {}, more: {}; \
         request sent -> taken by the plant: p50 {:.0} us, max {:.0} us; host stalls: {:?}",
        ticks.len(),
        hist[0],
        hist[1],
        hist[2],
        hist[3],
        us[us.len() / 2],
        us[us.len() - 1],
        stalls
    );
}

/// The plant side's loop made no heap allocation while it served the requests.
fn assert_plant_loop_allocated_nothing(summary: &serde_json::Value, name: &str) {
    let p = summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == name)
        .unwrap_or_else(|| panic!("no {name} in {summary}"));
    assert_eq!(p["loop_allocations"], 0, "{p}");
}

#[test]
fn an_estop_puts_the_simulated_arm_at_zero_volts_within_two_ticks_in_every_trial() {
    let _s = serial();
    let system = system("estop-sim");
    let dir = tempfile::tempdir().unwrap();
    let cfg = hand_config(dir.path(), &system, "");
    let (trials, seen, summary) = estop_trials(&cfg, &system);
    let ticks = ticks_to_zero_volts(&trials, &seen);
    report("simulated arm", &ticks, &trials);
    assert_within_two_ticks(&ticks);
    assert_plant_loop_allocated_nothing(&summary, "plant");
}

#[test]
fn an_estop_puts_the_bridge_at_zero_volts_within_two_ticks_in_every_trial() {
    let _s = serial();
    let system = system("estop-bridge");
    let dir = tempfile::tempdir().unwrap();
    let (cfg, device) = bridge_on_the_emulator(dir.path(), &system, &[]);
    let (trials, seen, summary) = estop_trials(&cfg, &system);
    drop(device);
    let ticks = ticks_to_zero_volts(&trials, &seen);
    report("bridge", &ticks, &trials);
    assert_within_two_ticks(&ticks);
    assert_plant_loop_allocated_nothing(&summary, "plant");
}

#[test]
fn scara_ctl_says_what_was_done_and_why_not() {
    let _s = serial();
    // No set of that name: refused with the reason, non-zero.
    let o = run(&[
        "ctl",
        "--system",
        &system("ctl-none"),
        "--wait",
        "0.5",
        "estop",
    ]);
    let (_, err) = common::text(&o);
    assert!(!o.status.success());
    assert!(err.contains("no process of the set serves"), "{err}");
    // A running set: accepted, latched, released.
    let system = system("ctl");
    let dir = tempfile::tempdir().unwrap();
    let cfg = hand_config(dir.path(), &system, "");
    let bus = Bus::join(&system, "test-ctl").unwrap();
    let states = bus.subscriber::<JointState>(4096).unwrap();
    let launcher = launch(&cfg);
    let mut seen = Vec::new();
    while seen.last().is_none_or(|s: &Seen| s.tick < 200) {
        keep_for(5, &states, &mut seen);
    }
    let ctl = |request: &str| {
        let o = run(&["ctl", "--system", &system, request]);
        let (out, err) = common::text(&o);
        (o.status.success(), out, err)
    };
    let (ok, out, err) = ctl("estop");
    assert!(ok, "{err}");
    assert!(out.contains("estop: accepted by the plant"), "{out}");
    let (ok, out, _) = ctl("estop");
    assert!(ok && out.contains("already latched"), "{out}");
    keep_for(20, &states, &mut seen);
    assert!(
        seen.last().unwrap().estopped,
        "still latched: {:?}",
        seen.last()
    );
    let (ok, out, _) = ctl("reset");
    assert!(ok && out.contains("e-stop released"), "{out}");
    let (ok, out, _) = ctl("reset");
    assert!(ok && out.contains("nothing to reset"), "{out}");
    keep_for(20, &states, &mut seen);
    assert!(!seen.last().unwrap().estopped);
    common::kill(launcher.id(), libc::SIGINT);
    let o = launcher.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("operator: e-stop (request"), "logged: {err}");
    assert!(err.contains("operator: e-stop released"), "logged: {err}");
}

/// The terminal UI's keys, in a real terminal (tmux): `e` e-stops the running set, `r` resets it;
/// the joint states show both, and the run's log has the monitor's lines with the answers.
#[test]
fn in_the_terminal_ui_e_estops_and_r_resets_the_running_set() {
    let _s = serial();
    let system = system("tui-keys");
    let dir = tempfile::tempdir().unwrap();
    let cfg = hand_config(dir.path(), &system, "");
    let bus = Bus::join(&system, "test-keys").unwrap();
    let states = bus.subscriber::<JointState>(4096).unwrap();
    let command = format!(
        "{} launch {} --duration 60",
        env!("CARGO_BIN_EXE_scara"),
        cfg.display()
    );
    let tmux = Tmux::start(&format!("scara-{system}"), &command);
    let mut seen = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(30);
    while seen.last().is_none_or(|s: &Seen| s.tick < 500) && Instant::now() < deadline {
        keep_for(5, &states, &mut seen);
    }
    assert!(!seen.is_empty(), "the set runs under tmux");
    // Each key until the joint states show it (a key pressed while the UI was busy is read at
    // its next frame).
    let press_until = |key: &str, estopped: bool, seen: &mut Vec<Seen>| {
        tmux.keys(&[key]);
        let deadline = Instant::now() + Duration::from_secs(10);
        while seen.last().is_none_or(|s| s.estopped != estopped) && Instant::now() < deadline {
            keep_for(5, &states, seen);
        }
        assert_eq!(
            seen.last().map(|s| s.estopped),
            Some(estopped),
            "after `{key}`"
        );
    };
    press_until("e", true, &mut seen);
    let estopped_at = seen.last().unwrap().tick;
    keep_for(50, &states, &mut seen);
    assert!(
        seen.iter()
            .filter(|s| s.tick >= estopped_at)
            .all(|s| s.estopped && s.zero_volts)
    );
    press_until("r", false, &mut seen);
    tmux.keys(&["C-c"]);
    tmux.wait_until_gone(Duration::from_secs(20));
    // The run's log (the launcher's while the UI owns the screen): the monitor's answers.
    let log = run_log(&system);
    assert!(log.contains("monitor: estop: accepted at tick"), "{log}");
    assert!(log.contains("monitor: reset: accepted at tick"), "{log}");
    assert!(log.contains("e-stop released"), "{log}");
}

/// The board's own emergency stop (`EMERGENCY_STOP`, `docs/device-protocol.md`) latches the
/// operator's e-stop on the bus at the very tick the bridge sees it, beside the device fault; a
/// `scara ctl reset` releases both and the drive comes back.
#[test]
fn the_boards_emergency_stop_latches_the_estop_until_a_reset() {
    let _s = serial();
    let system = system("device-estop");
    let dir = tempfile::tempdir().unwrap();
    let (cfg, device) = bridge_on_the_emulator(dir.path(), &system, &["--estop-at", "800"]);
    let bus = Bus::join(&system, "test-device-estop").unwrap();
    let states = bus.subscriber::<JointState>(4096).unwrap();
    let mut client = OperatorClient::new(&bus).unwrap();
    let launcher = launch(&cfg);
    let mut raw: Vec<JointState> = Vec::new();
    let take = |raw: &mut Vec<JointState>, ms: u64| {
        let until = Instant::now() + Duration::from_millis(ms);
        while Instant::now() < until {
            states.wait(Duration::from_millis(1)).unwrap();
            while let Some(s) = states.receive().unwrap() {
                raw.push(s);
            }
        }
    };
    let flags = |s: &JointState| s.status_flags();
    let deadline = Instant::now() + Duration::from_secs(30);
    while !raw.iter().any(|s| flags(s).contains(PlantStatus::ESTOPPED)) && Instant::now() < deadline
    {
        take(&mut raw, 10);
    }
    let first = raw
        .iter()
        .position(|s| flags(s).contains(PlantStatus::ESTOPPED))
        .expect("the board's e-stop reached the bus");
    let device_fault = PlantStatus::fault(bus::messages::FaultCauses::DEVICE_FAULT);
    let first_fault = raw
        .iter()
        .position(|s| flags(s).contains(device_fault))
        .expect("and the device fault");
    assert_eq!(first, first_fault, "the same tick: {:?}", raw[first]);
    take(&mut raw, 50);
    assert!(
        raw[first..]
            .iter()
            .all(|s| flags(s).contains(PlantStatus::ESTOPPED) && s.applied_u_v == [0.0, 0.0]),
        "latched at zero volts"
    );
    let answer = client
        .ask(request_kind::RESET, [0.0; 4], ANSWER_WAIT)
        .unwrap();
    assert!(answer.accepted(), "{answer:?}");
    assert!(
        answer.reason_text().contains("e-stop released"),
        "{}",
        answer.reason_text()
    );
    let back = Instant::now() + Duration::from_secs(10);
    let running = |s: &JointState| {
        !flags(s).intersects(PlantStatus::ESTOPPED | PlantStatus::FAULT | PlantStatus::NOT_ENABLED)
    };
    while !raw.last().is_some_and(running) && Instant::now() < back {
        take(&mut raw, 10);
    }
    assert!(raw.last().is_some_and(running), "back: {:?}", raw.last());
    common::kill(launcher.id(), libc::SIGINT);
    let o = launcher.wait_with_output().unwrap();
    drop(device);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("the device's emergency stop is open"), "{err}");
}

/// The device emulator, stopped (SIGTERM, then waited for) when the test ends, however it ends.
struct KillOnDrop(Child);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        common::kill(self.0.id(), libc::SIGTERM);
        let _ = self.0.wait();
    }
}

/// `configs/bridge.toml` for `system` on two free ports (stall-tolerant limits), and the device
/// emulator on it with `flags`, stopped when the returned guard drops.
fn bridge_on_the_emulator(
    dir: &Path,
    system: &str,
    flags: &[&str],
) -> (std::path::PathBuf, KillOnDrop) {
    let sockets: Vec<UdpSocket> = (0..2)
        .map(|_| UdpSocket::bind("127.0.0.1:0").unwrap())
        .collect();
    let port = |i: usize| sockets[i].local_addr().unwrap().port();
    let cfg = bridge_config_file(dir, system, (port(0), port(1)), "", STALL_TOLERANT);
    drop(sockets);
    let device = scara()
        .args(["device-emulator", "--config", cfg.to_str().unwrap()])
        .args(flags)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    (cfg, KillOnDrop(device))
}
