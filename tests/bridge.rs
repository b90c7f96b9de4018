//! The hardware bridge in place of the simulated plant, against the device emulator: it tracks
//! like the simulated arm with the same controller section; losses, bursts and corruption on the
//! link are counted on the bus and a long burst faults it; the safety layer clamps the voltage and
//! latches a fault at a limit until `scara reset`.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::sync::atomic::{AtomicU16, Ordering};
use std::time::{Duration, Instant};

use bus::Bus;
use bus::messages::{JointState, LinkStatus, plant_status};
use common::*;

fn bridge_config(dir: &Path, system: &str, extra: &str) -> PathBuf {
    static NEXT: AtomicU16 = AtomicU16::new(0);
    let base = 20_000
        + (std::process::id() % 2000) as u16 * 10
        + NEXT.fetch_add(2, Ordering::Relaxed) % 10;
    bridge_config_file(dir, system, (base, base + 1), "", extra)
}

fn emulator(cfg: &Path, flags: &[&str]) -> Child {
    scara()
        .args(["device-emulator", "--config", cfg.to_str().unwrap()])
        .args(flags)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

fn stop(mut child: Child) {
    kill(child.id(), libc::SIGTERM);
    let _ = child.wait();
}

/// Everything published on a stream of `system` until `until` is true of the messages so far.
fn watch<T: bus::services::OnStream>(sub: &bus::Subscriber<T>, out: &mut Vec<T>) {
    while let Some(m) = sub.receive().unwrap() {
        out.push(m);
    }
}

#[test]
fn the_bridge_tracks_like_the_simulated_arm_with_the_same_controller_section() {
    let _s = serial();
    // The shipped configuration differs from the default only in [plant].
    let load = |n: &str| {
        scara::config::load(&config(n), &Default::default())
            .unwrap()
            .config
    };
    let (sim, bridge) = (load("fsmc.toml"), load("bridge.toml"));
    assert_eq!(
        sim.controller, bridge.controller,
        "the controller section is identical"
    );
    let mut without_plant = bridge.clone();
    without_plant.plant = sim.plant.clone();
    assert_eq!(without_plant, sim, "nothing but [plant] differs");
    assert_ne!(sim.plant.kind, bridge.plant.kind);

    let dir = tempfile::tempdir().unwrap();
    // The board reports counts (and their difference): the simulated arm to compare with has
    // the same sensor, axis by axis (the plant's encoder setting is one for both axes, so one
    // simulation per axis, at that axis's joint counts per turn of the bridge's calibration).
    let calibration = bridge.plant.bridge().unwrap().calibration();
    let offline: Vec<serde_json::Value> = calibration
        .axes
        .iter()
        .map(|a| {
            let joint_counts = f64::from(a.counts_per_rev) * a.gear_ratio;
            let layer = dir.path().join(format!("sim-{joint_counts}.toml"));
            std::fs::write(
                &layer,
                format!(
                    "extends = {:?}\n[plant.sim.non_ideal]\nencoder_counts_per_rev = {joint_counts}\n",
                    config("fsmc.toml").display().to_string()
                ),
            )
            .unwrap();
            json(&run(&["simulate", "--config", layer.to_str().unwrap(), "--json"]))
        })
        .collect();
    // Within 10 % on one of at most three runs; a run the host left alone (the board drove no
    // tick without its own answer, the gate held none) must be within 10 % at once. A host that
    // stalls the link perturbs the trajectory (tests/real_sensors_bridge.rs says how).
    let mut seen = Vec::new();
    let live = (0..3)
        .find_map(|attempt| {
            let (live, perturbed_ticks) = tracked_run(dir.path(), attempt);
            let misses = tracking_misses(&live, &offline);
            if misses.is_empty() {
                return Some(live);
            }
            assert!(
                perturbed_ticks > 0,
                "a run the host left alone misses: {misses:?}"
            );
            seen.push((perturbed_ticks, misses));
            None
        })
        .unwrap_or_else(|| panic!("no run within 10 % (ticks perturbed, misses): {seen:?}"));
    let plant = live["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "plant")
        .unwrap();
    assert_eq!(
        plant["loop_allocations"], 0,
        "the bridge's loop allocates nothing: {plant}"
    );
    assert!(
        plant["loop_pooled_blocks"].as_u64().unwrap() > 2000,
        "{plant}"
    );
}

/// One run of `configs/bridge.toml` against the emulator: its summary, and the ticks the host
/// perturbed (the board drove them without their own answer, or the gate held a voltage).
fn tracked_run(dir: &Path, attempt: u32) -> (serde_json::Value, u64) {
    let system = system(&format!("br-track{attempt}"));
    let cfg = bridge_config(dir, &system, COMPARED_WITH_SIMULATE);
    run_on_the_emulator(&cfg)
}

/// Where `live`'s RMS and max error are more than 10 % from the simulated arm's (per axis, on
/// that axis's sensor): each as (axis, key, bridge, simulated).
fn tracking_misses(
    live: &serde_json::Value,
    offline: &[serde_json::Value],
) -> Vec<(usize, &'static str, f64, f64)> {
    let mut misses = Vec::new();
    for axis in 0..2 {
        for key in ["rms_e_mrad", "max_e_mrad"] {
            let (l, s) = (
                live["axes"][axis][key].as_f64().unwrap(),
                offline[axis]["axes"][axis][key].as_f64().unwrap(),
            );
            if (l - s).abs() > 0.10 * s {
                misses.push((axis + 1, key, l, s));
            }
        }
    }
    misses
}

/// Runs a set on the emulator with `flags`, watching its joint states and link status.
fn run_watched(
    tag: &str,
    extra: &str,
    flags: &[&str],
    mut during: impl FnMut(&JointState, &Bus),
) -> (serde_json::Value, Vec<JointState>, Vec<LinkStatus>) {
    let dir = tempfile::tempdir().unwrap();
    let system = system(tag);
    let cfg = bridge_config(dir.path(), &system, extra);
    let watcher = Bus::join(&system, "test-watch").unwrap();
    let states_sub = watcher.subscriber::<JointState>(4096).unwrap();
    let link_sub = watcher.subscriber::<LinkStatus>(512).unwrap();
    let device = emulator(&cfg, flags);
    let launcher = scara()
        .args([
            "launch",
            cfg.to_str().unwrap(),
            "--json",
            "--no-monitor",
            "--cycles",
            "1",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let (mut states, mut links) = (Vec::new(), Vec::new());
    let deadline = Instant::now() + Duration::from_secs(40);
    let mut seen = 0;
    loop {
        states_sub.wait(Duration::from_millis(10)).unwrap();
        watch(&states_sub, &mut states);
        watch(&link_sub, &mut links);
        for s in &states[seen..] {
            during(s, &watcher);
        }
        seen = states.len();
        if states
            .last()
            .is_some_and(|s| s.status & plant_status::FINAL != 0)
            || Instant::now() > deadline
        {
            break;
        }
    }
    let o = launcher.wait_with_output().unwrap();
    stop(device);
    watch(&link_sub, &mut links);
    (json(&o), states, links)
}

/// No joint state of the run has the fault bit; if one has, the failure names its tick and cause.
fn assert_no_fault(states: &[JointState], why: &str) {
    if let Some(s) = states.iter().find(|s| s.status & plant_status::FAULT != 0) {
        panic!(
            "{why}: tick {} faulted with {:?}",
            s.tick,
            plant_status::causes(s.status).collect::<Vec<_>>()
        );
    }
}

#[test]
fn one_percent_loss_is_counted_on_the_bus_and_the_loop_runs_on() {
    let _s = serial();
    let (summary, states, links) = run_watched(
        "br-loss",
        STALL_TOLERANT,
        &["--loss-percent", "1", "--seed", "3"],
        |_, _| {},
    );
    assert_eq!(summary["outcome"], "completed", "{summary}");
    let link = links.last().expect("link status published");
    // 6 s at 1 kHz with 1 % lost: about 60 (a binomial spread of ±4σ ≈ ±31).
    assert!((29..=91).contains(&link.lost), "lost {}", link.lost);
    assert_eq!(link.corrupt, 0);
    assert_no_fault(&states, "1 % loss is no fault");
    // Each lost datagram is a tick the bus never saw.
    let gaps: u64 = states.windows(2).map(|w| w[1].tick - w[0].tick - 1).sum();
    assert!(
        gaps >= link.lost.saturating_sub(5),
        "gaps {gaps} vs lost {}",
        link.lost
    );
}

#[test]
fn a_loss_burst_longer_than_the_limit_faults_and_zeroes_the_output() {
    let _s = serial();
    // 30 ticks lost from about bus tick 1500 (mid-move), beyond max_consecutive_losses = 10.
    // The board's own watchdog is set above the burst: with the shipped 20 ticks, a stall of the
    // host at the burst's start could let the board's watchdog fault (a device fault) reach the
    // bridge before its own count of the silence; the subject here is the bridge's link loss.
    let (summary, states, links) = run_watched(
        "br-burst",
        "[plant.bridge.emulator]\nwatchdog_ticks = 100\n",
        &["--loss-burst-at", "1500", "--loss-burst-ticks", "30"],
        |_, _| {},
    );
    // The set runs on, safe, to the end of the run; the run says it faulted (issue 9, item 4).
    assert_eq!(summary["outcome"], "faulted", "{summary}");
    assert_eq!(summary["fault"]["causes"], serde_json::json!(["link loss"]));
    let gap = states
        .windows(2)
        .find(|w| w[1].tick - w[0].tick > 20)
        .expect("the burst shows as a gap");
    let (before, after) = (gap[0].tick, gap[1].tick);
    assert!(after - before >= 30, "{before} → {after}");
    for s in states.iter().filter(|s| s.tick >= after) {
        assert_ne!(
            s.status & plant_status::FAULT,
            0,
            "tick {}: faulted after the burst",
            s.tick
        );
        assert_ne!(s.status & plant_status::cause(3), 0, "the cause: link loss");
        assert_eq!(s.applied_u_v, [0.0, 0.0], "tick {}: zero volts", s.tick);
    }
    let link = links.last().unwrap();
    assert!(
        link.max_consecutive_losses > 10,
        "{}",
        link.max_consecutive_losses
    );
    assert_eq!(link.drive_state, 3, "the drive is in fault");
    assert!(link.fault_causes & hardware_bridge::fault_bits::LINK_LOSS != 0);
}

#[test]
fn corrupted_datagrams_are_rejected_and_counted() {
    let _s = serial();
    let (summary, states, links) = run_watched(
        "br-crc",
        // Its subject is the corruption count, and its outcome must be `completed`: the link-loss
        // limit and the board's watchdog far above this VM's stalls, as the other such tests.
        STALL_TOLERANT,
        &["--corrupt-percent", "2", "--seed", "5"],
        |_, _| {},
    );
    assert_eq!(summary["outcome"], "completed");
    let link = links.last().unwrap();
    // 2 % of about 6000: 120 (±4σ ≈ ±44).
    assert!(
        (76..=164).contains(&link.corrupt),
        "corrupt {}",
        link.corrupt
    );
    assert!(
        states
            .iter()
            .all(|s| s.q_rad.iter().all(|q| q.is_finite() && q.abs() < 4.0)),
        "no garbage reached the bus"
    );
}

#[test]
fn a_command_beyond_the_voltage_limit_is_clamped() {
    let _s = serial();
    // The path needs up to about 0.25 V on axis 1: a limit of 0.15 V clamps it, without a fault.
    let (summary, states, links) = run_watched(
        "br-clamp",
        &format!("voltage_limit_v = [0.15, 0.15]\n{STALL_TOLERANT}"),
        &[],
        |_, _| {},
    );
    assert_eq!(summary["outcome"], "completed");
    assert!(
        links.last().unwrap().clamped_ticks > 100,
        "{:?}",
        links.last()
    );
    assert!(
        states
            .iter()
            .all(|s| s.applied_u_v.iter().all(|u| u.abs() <= 0.15 + 1e-6))
    );
    assert!(
        states.iter().any(|s| s.applied_u_v[0].abs() > 0.149),
        "the limit was reached"
    );
    assert_no_fault(&states, "clamping is not a fault");
}

#[test]
fn crossing_a_position_limit_zeroes_the_output_and_latches_the_fault() {
    let _s = serial();
    // Axis 1 runs from -0.41 to -1.127 rad: a lower limit of -1.0 rad is crossed mid-move.
    let (summary, states, links) = run_watched(
        "br-poslim",
        &format!("position_limits_rad = [[-1.0, 2.6], [0.3, 2.8]]\n{STALL_TOLERANT}"),
        &[],
        |_, _| {},
    );
    // The set runs on, safe, to the end of the run; the run says it faulted (issue 9, item 4).
    assert_eq!(summary["outcome"], "faulted", "{summary}");
    assert_eq!(
        summary["fault"]["causes"],
        serde_json::json!(["position limit"])
    );
    let tripped = states
        .iter()
        .find(|s| s.status & plant_status::FAULT != 0)
        .expect("the limit tripped");
    assert!(
        tripped.q_rad[0] <= -1.0 && tripped.q_rad[0] > -1.05,
        "at the limit: {:?}",
        tripped.q_rad
    );
    assert!(
        states
            .iter()
            .filter(|s| s.tick < tripped.tick)
            .all(|s| s.q_rad[0] > -1.0)
    );
    // Latched: zero volts to the end of the run, with its cause, though no command stopped.
    for s in states.iter().filter(|s| s.tick >= tripped.tick) {
        assert_ne!(s.status & plant_status::FAULT, 0, "tick {}", s.tick);
        assert_ne!(
            s.status & plant_status::cause(0),
            0,
            "the cause: position limit"
        );
        assert_eq!(s.applied_u_v, [0.0, 0.0], "tick {}", s.tick);
    }
    assert_eq!(links.last().unwrap().drive_state, 3);
    // The launcher's summary names the fault; logging it cost the loop no allocation (the
    // line is formatted by the loop log's own thread).
    assert_eq!(summary["link"]["drive_state"], "fault", "{summary}");
    assert_eq!(
        summary["link"]["fault_causes"],
        serde_json::json!(["position limit"])
    );
    let bridge = summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "plant")
        .unwrap();
    assert_eq!(bridge["loop_allocations"], 0, "{bridge}");
}

#[test]
fn a_stuck_encoder_behind_a_differencing_board_faults_the_bridge_and_zeroes_the_output() {
    let _s = serial();
    // Axis 2's encoder freezes at board tick 1000 (mid-move once the run started, about 200
    // ticks after the board). The board differences its counts, so the frozen encoder reports
    // 0 velocity too: rate and velocity agree, and only the stall check (an unchanged count
    // under at least 0.1 V, 2.5× the emulated joint's breakaway voltage) can see it.
    let (summary, states, links) = run_watched(
        "br-stuck",
        &format!("encoder_stall_v = [0.1, 0.1]\n{STALL_TOLERANT}"),
        &["--stuck-encoder", "2", "--stuck-from", "1000"],
        |_, _| {},
    );
    assert_eq!(summary["outcome"], "faulted", "{summary}");
    assert_eq!(
        summary["fault"]["causes"],
        serde_json::json!(["encoder mismatch"])
    );
    let tripped = states
        .iter()
        .find(|s| s.status & plant_status::FAULT != 0)
        .expect("the stuck encoder tripped");
    // The last tick axis 2 moved before the fault: the freeze. A full run of 50 unmoved samples
    // lies between the two.
    let frozen_at = states
        .windows(2)
        .filter(|w| w[1].tick <= tripped.tick && w[1].q_rad[1] != w[0].q_rad[1])
        .map(|w| w[1].tick)
        .next_back()
        .unwrap_or(0);
    assert!(
        tripped.tick >= frozen_at + 50,
        "tripped at {}, frozen at {frozen_at}",
        tripped.tick
    );
    for s in states.iter().filter(|s| s.tick >= tripped.tick) {
        assert_ne!(s.status & plant_status::cause(2), 0, "tick {}", s.tick);
        assert_eq!(s.applied_u_v, [0.0, 0.0], "tick {}: zero volts", s.tick);
    }
    assert_eq!(
        links.last().unwrap().drive_state,
        3,
        "the drive is in fault"
    );
}

#[test]
fn the_emulator_reports_counts_and_their_backward_difference_never_the_plants_velocity() {
    let _s = serial();
    use device_link::{CommandDatagram, StateDatagram, control};
    // The test is the bridge: it answers every state with ENABLE and a voltage, so the
    // emulated arm accelerates, and reads what the board reports. Axis 2's encoder freezes at
    // board tick 150.
    let dir = tempfile::tempdir().unwrap();
    let cfg = bridge_config(dir.path(), &system("br-enc"), "");
    let loaded = scara::config::load(&cfg, &Default::default()).unwrap();
    let bind_addr = loaded.config.plant.bridge().unwrap().bind_addr.clone();
    let socket = std::net::UdpSocket::bind(&bind_addr).unwrap();
    socket
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let device = emulator(&cfg, &["--stuck-encoder", "2", "--stuck-from", "150"]);
    let mut states: Vec<StateDatagram> = Vec::new();
    let mut buf = [0u8; 64];
    while states.len() < 300 {
        let (n, from) = socket.recv_from(&mut buf).expect("the board sends states");
        let Ok(state) = StateDatagram::decode(&buf[..n]) else {
            continue;
        };
        let answer = CommandDatagram {
            seq: states.len() as u32,
            tick: state.tick,
            volts: [0.5, -0.5],
            control: control::ENABLE,
        };
        socket.send_to(&answer.encode_to_array(), from).unwrap();
        states.push(state);
    }
    stop(device);
    if states[0].tick == 0 {
        assert_eq!(
            states[0].velocity_counts_per_s,
            [0, 0],
            "at rest at power-up"
        );
    }
    let mut judged = 0;
    for w in states.windows(2).filter(|w| w[1].tick == w[0].tick + 1) {
        let moved = [0, 1].map(|i| w[1].encoder_counts[i] - w[0].encoder_counts[i]);
        assert_eq!(
            w[1].velocity_counts_per_s,
            moved.map(|c| c * 1000),
            "tick {}: the velocity is the counts' difference over 1 ms",
            w[1].tick
        );
        if w[1].tick > 150 {
            assert_eq!(moved[1], 0, "tick {}: axis 2 frozen", w[1].tick);
        }
        judged += 1;
    }
    assert!(judged > 250, "consecutive ticks judged: {judged}");
    let last = states.last().unwrap();
    assert!(
        last.velocity_counts_per_s[0] > 10_000,
        "axis 1 moves under its 0.5 V: {last:?}"
    );
}

#[test]
fn a_latched_fault_holds_until_scara_reset_and_then_the_drive_comes_back() {
    let _s = serial();
    // A link-loss fault while the arm holds at the end of its move (a 250-tick burst from bus
    // tick ~2300, beyond the 200 missing ticks allowed here), then `scara reset` at tick 2700:
    // the drive is enabled again and follows the controller. The limits are stall-tolerant (the
    // board's watchdog above the burst) so that the host's own stalls, tens of ms on this VM,
    // latch no second fault after the reset: the subject is the reset, not the host.
    let reset_at = 2700;
    let mut reset: Option<Child> = None;
    let (summary, states, _) = run_watched(
        "br-reset",
        "max_consecutive_losses = 200\n[plant.bridge.emulator]\nwatchdog_ticks = 1000\n",
        &["--loss-burst-at", "2300", "--loss-burst-ticks", "250"],
        |s, bus| {
            if reset.is_none() && s.tick >= reset_at {
                let system = bus.system().to_owned();
                reset = Some(
                    scara()
                        .args(["reset", "--system", &system])
                        .stdout(Stdio::piped())
                        .spawn()
                        .unwrap(),
                );
            }
        },
    );
    let o = reset
        .expect("the reset was sent")
        .wait_with_output()
        .unwrap();
    assert!(
        o.status.success(),
        "scara reset reports the plant running again: {}",
        text(&o).0
    );
    // A run that faulted says so, even when the operator's reset brought the drive back.
    assert_eq!(summary["outcome"], "faulted", "{summary}");
    assert_eq!(summary["fault"]["latched_at_end"], false, "{summary}");
    assert_eq!(summary["fault"]["cleared"], 1, "{summary}");
    let faulted: Vec<_> = states
        .iter()
        .filter(|s| s.status & plant_status::FAULT != 0)
        .collect();
    assert!(!faulted.is_empty(), "the burst faulted the bridge");
    let (first, last) = (faulted[0].tick, faulted[faulted.len() - 1].tick);
    assert!(
        first < reset_at && last >= reset_at - 10,
        "latched from {first} until the reset ({last})"
    );
    assert!(faulted.iter().all(|s| s.applied_u_v == [0.0, 0.0]));
    // Back: enabled, no fault, the controller's voltage applied.
    let back: Vec<_> = states.iter().filter(|s| s.tick > reset_at + 200).collect();
    assert!(!back.is_empty());
    assert!(
        back.iter()
            .all(|s| s.status & (plant_status::FAULT | plant_status::NOT_ENABLED) == 0),
        "enabled again"
    );
    assert!(
        back.iter().any(|s| s.applied_u_v[0] != 0.0),
        "the voltage is applied again"
    );
}

#[test]
fn the_monitor_shows_and_logs_a_bridge_fault_and_the_link_counts() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("br-mon");
    let cfg = bridge_config(dir.path(), &system, "");
    let device = emulator(
        &cfg,
        &[
            "--loss-burst-at",
            "1500",
            "--loss-burst-ticks",
            "30",
            "--loss-percent",
            "1",
        ],
    );
    let monitor = scara()
        .args(["monitor", "--config", cfg.to_str().unwrap(), "--json"])
        .args(["--record", dir.path().join("run.mcap").to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    assert!(pid_of(&system, "monitor", Duration::from_secs(10)).is_some());
    // The burst faults the run: the launch exits with the faulted code (3).
    let o = run(&["launch", cfg.to_str().unwrap(), "--json", "--no-monitor"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o).1);
    assert_eq!(json(&o)["outcome"], "faulted");
    let o = monitor.wait_with_output().unwrap();
    stop(device);
    let (out, err) = text(&o);
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let last = lines.last().unwrap();
    assert_eq!(last["plant"]["fault"], true, "{}", last["plant"]);
    assert_eq!(last["plant"]["causes"][0], "link loss");
    assert!(
        last["plant"]["summary"]
            .as_str()
            .unwrap()
            .contains("PLANT FAULT: link loss")
    );
    let counted = lines
        .iter()
        .filter_map(|l| l["plant"]["link"]["lost"].as_u64())
        .max()
        .unwrap();
    assert!(
        counted >= 30,
        "the burst and the 1 % are counted on the bus: {counted}"
    );
    assert!(err.contains("PLANT FAULT: link loss"), "and logged: {err}");
    // The recording holds the link channel too.
    let stats = scara::recording::read_stats(&dir.path().join("run.mcap"))
        .unwrap()
        .expect("the recording's counts");
    let links = stats.of(scara::recording::Channel::Link).messages;
    assert!(links >= 20, "about 10 Hz over the 3 s run: {links}");
}

#[test]
fn without_its_device_the_launch_fails_and_says_where_the_bridge_waits() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("br-nodev");
    // No emulator; a short start-up timeout.
    let cfg = bridge_config(dir.path(), &system, "");
    let text_cfg = std::fs::read_to_string(&cfg).unwrap();
    std::fs::write(
        &cfg,
        format!("{text_cfg}[runtime]\nstartup_timeout_s = 2.0\n"),
    )
    .unwrap();
    let o = run(&["launch", cfg.to_str().unwrap(), "--json", "--no-monitor"]);
    assert!(!o.status.success(), "no device: the launch fails");
    let summary = json(&o);
    assert_eq!(summary["outcome"], "failed");
    let failure = summary["failure"].as_str().unwrap();
    let device = text_cfg
        .lines()
        .find_map(|l| l.strip_prefix("device_addr = "))
        .unwrap()
        .trim_matches('"');
    assert!(
        failure.contains(device) && failure.contains("scara device-emulator"),
        "{failure}"
    );
    assert_eq!(summary["ticks"], 0, "nothing ran");
}

#[test]
fn killing_the_controller_under_the_bridge_zeroes_the_output_within_the_hold() {
    let _s = serial();
    const HOLD_TICKS: u64 = 5; // plant.late_command_hold_ticks of the shipped configs
    let mut killed_at = None;
    let mut system_name = String::new();
    let (summary, states, _links) = run_watched("br-kill", "", &[], |s, bus| {
        if s.tick == 1500 && killed_at.is_none() {
            system_name = bus.system().to_owned();
            let pid = pid_of(&system_name, "controller", Duration::from_secs(1)).unwrap();
            kill(pid, libc::SIGKILL);
            killed_at = Some(s.tick);
        }
    });
    let killed_at = killed_at.expect("the run reached tick 1500");
    assert_eq!(summary["outcome"], "failed", "{summary}");
    let failure = summary["failure"].as_str().unwrap();
    assert!(failure.starts_with("controller"), "{failure}");
    let after: Vec<&JointState> = states.iter().filter(|s| s.tick > killed_at).collect();
    assert!(
        !after.is_empty(),
        "the bridge published past the controller's death"
    );
    // The test sees state 1500 a few milliseconds late and the controller may have answered
    // more before the kill lands: the first tick without its command is where the hold starts.
    let first_missed = after
        .iter()
        .find(|s| s.status & (plant_status::HOLDING | plant_status::FAULT) != 0)
        .expect("a tick without its command")
        .tick;
    for s in &after {
        if s.tick >= first_missed + HOLD_TICKS {
            assert_eq!(s.applied_u_v, [0.0, 0.0], "tick {}: zero volts", s.tick);
        }
    }
    let last = after.last().unwrap();
    assert_eq!(last.applied_u_v, [0.0, 0.0]);
    // Safe: faulted (the hold ran out) or stopped by the launcher first, at zero volts either
    // way (a stop is no longer a fault: issue 9, item 17).
    assert_ne!(
        last.status & (plant_status::FAULT | plant_status::STOPPED),
        0,
        "ends safe: {:#x}",
        last.status
    );
    assert_ne!(
        last.status & plant_status::FINAL,
        0,
        "and says the run is over: {:#x}",
        last.status
    );
}

#[test]
fn bench_bridge_runs_the_baseline_and_the_bridge_and_prints_both() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let cfg = bridge_config(dir.path(), &system("br-bench"), "");
    let o = run(&[
        "bench",
        "bridge",
        "--cycles",
        "1",
        "--config",
        cfg.to_str().unwrap(),
        "--json",
    ]);
    let (out, err) = text(&o);
    // On a host that stalls for tens of milliseconds the board's watchdog may trip: the bench
    // then says the comparison is void and exits non-zero, after printing everything.
    let void = err.contains("the comparison is void");
    assert!(o.status.success() || void, "{err}");
    for line in [
        "baseline: simulated arm",
        "hardware bridge",
        "bridge / baseline: p50 ×",
        "bridge loop heap allocations: 0",
        "axis 2 RMS e: simulated",
    ] {
        assert!(out.contains(line), "`{line}` missing:\n{out}");
    }
    let summaries: Vec<serde_json::Value> = out
        .lines()
        .filter(|l| l.starts_with('{'))
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(summaries.len(), 2);
    let (sim, bridge) = (&summaries[0], &summaries[1]);
    assert!(sim["link"].is_null(), "the baseline is the simulated arm");
    assert!(
        bridge["link"]["received"].as_u64().unwrap() >= 6000,
        "{}",
        bridge["link"]
    );
    for s in [sim, bridge] {
        // A run whose board's watchdog tripped is `faulted` (and the comparison void).
        if !void {
            assert_eq!(s["outcome"], "completed");
        }
        assert_eq!(s["ticks"], 6001);
    }
    // A config without a bridge is refused, naming the file.
    let o = run(&[
        "bench",
        "bridge",
        "--config",
        config("fsmc.toml").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(text(&o).1.contains("fsmc.toml"), "{}", text(&o).1);
}
