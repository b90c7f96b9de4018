//! A run's outcome and exit code tell whether the arm faulted; the plant applies only the command
//! due at its tick and counts every other one; an unwritable recording refuses the launch:
//! - SIGSTOP of the controller for 200 ms: the plant holds, goes to zero volts and latches a
//!   fault; the run ends `faulted` with its cause and exit code 3;
//! - a stopped run (SIGTERM, as Ctrl-C) reports no fault, and its last sample has no fault bit;
//! - `--record` into a missing directory, a directory or a special file (`/dev/full`) refuses
//!   the launch (and `scara monitor`) before anything starts, naming the file; a recording that
//!   fails mid-run fails the launch;
//! - commands stamped far ahead, with tick 2^64 − 1, for a past tick, or a second one for the
//!   same tick are counted by the plant and never applied, and do not corrupt the pairing of the
//!   launcher's recorder;
//! - the plant's per-tick drain of commands is bounded: a flood is cut off and counted.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use bus::Bus;
use bus::messages::{
    Command, Health, JointState, LAYOUT_VERSION, LifeState, Role, plant_counters, plant_status,
};
use common::*;

/// `scara launch`'s exit code for a run in which the plant side latched a fault.
const EXIT_FAULTED: i32 = 3;
/// `scara launch`'s exit code for a run in which a process failed.
const EXIT_FAILED: i32 = 4;
/// `scara`'s exit code for bad input (a file, a value) refused before anything runs.
const EXIT_ERROR: i32 = 1;

/// Waits until the set's plant has published tick `tick`; returns the states seen so far.
fn wait_for_tick(states: &bus::Subscriber<JointState>, tick: u64, seen: &mut Vec<JointState>) {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        while let Some(s) = states.receive().unwrap() {
            seen.push(s);
            if s.tick >= tick {
                return;
            }
        }
        assert!(
            Instant::now() < deadline,
            "the plant never reached tick {tick}"
        );
        states.wait(Duration::from_millis(5)).unwrap();
    }
}

fn spawn_launch(args: &[&str]) -> Child {
    scara()
        .arg("launch")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn sigstop_of_the_controller_faults_the_run_and_exits_with_the_faulted_code() {
    let _s = serial();
    let system = system("sigstop");
    let watcher = Bus::join(&system, "test-watch").unwrap();
    let states = watcher.subscriber::<JointState>(4096).unwrap();
    let launch = spawn_launch(&[
        "--system",
        &system,
        "--duration",
        "2.5",
        "--json",
        "--no-monitor",
    ]);
    let mut seen = Vec::new();
    wait_for_tick(&states, 1000, &mut seen);
    let pid = pid_of(&system, "controller", Duration::from_secs(1)).expect("controller pid");
    kill(pid, libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(200));
    kill(pid, libc::SIGCONT);
    let o = launch.wait_with_output().unwrap();
    let summary = json(&o);
    assert_eq!(
        o.status.code(),
        Some(EXIT_FAULTED),
        "a faulted run exits with its own code: {}",
        text(&o).1
    );
    assert_eq!(summary["outcome"], "faulted", "{summary}");
    assert_eq!(summary["failure"], serde_json::Value::Null, "{summary}");
    assert_eq!(summary["commands"]["plant_fault"], true);
    assert_eq!(
        summary["fault"]["causes"],
        serde_json::json!(["command timeout"]),
        "{summary}"
    );
    assert_eq!(summary["fault"]["latched_at_end"], true, "{summary}");
    // The run went on to its end (tick 2500) at zero volts.
    while let Some(s) = states.receive().unwrap() {
        seen.push(s);
    }
    let last = seen.last().unwrap();
    assert_eq!(last.tick, 2500);
    assert_ne!(last.status & plant_status::FINAL, 0);
    assert_ne!(last.status & plant_status::FAULT, 0, "latched to the end");
    assert_eq!(last.applied_u_v, [0.0, 0.0]);
    // The text summary says so too.
    assert!(
        text(&o).1.contains("faulted"),
        "the launcher says why it exits non-zero: {}",
        text(&o).1
    );
}

#[test]
fn a_stopped_run_reports_no_fault_and_ends_without_the_fault_bit() {
    let _s = serial();
    let system = system("sigterm");
    let watcher = Bus::join(&system, "test-watch").unwrap();
    let states = watcher.subscriber::<JointState>(4096).unwrap();
    let launch = spawn_launch(&["--system", &system, "--cycles", "2", "--no-monitor"]);
    let mut seen = Vec::new();
    wait_for_tick(&states, 500, &mut seen);
    // What Ctrl-C does: SIGINT to the launcher (its children are in their own process group).
    kill(launch.id(), libc::SIGINT);
    let o = launch.wait_with_output().unwrap();
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let head = out.lines().next().unwrap_or_default();
    assert!(head.ends_with(", stopped"), "{out}");
    assert!(
        out.contains("plant fault none") && !out.contains("LATCHED"),
        "a stop is not a fault: {out}"
    );
    let deadline = Instant::now() + Duration::from_secs(2);
    while seen
        .last()
        .is_none_or(|s| s.status & plant_status::FINAL == 0)
        && Instant::now() < deadline
    {
        while let Some(s) = states.receive().unwrap() {
            seen.push(s);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let last = seen.last().unwrap();
    assert_ne!(last.status & plant_status::FINAL, 0, "{:#x}", last.status);
    assert_eq!(last.status & plant_status::FAULT, 0, "{:#x}", last.status);
    assert_eq!(last.applied_u_v, [0.0, 0.0], "stopped at zero volts");
    assert!(seen.iter().all(|s| s.status & plant_status::FAULT == 0));
}

#[test]
fn an_unwritable_record_target_refuses_the_launch_and_the_monitor_before_anything_starts() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no-such-dir").join("run.mcap");
    let here = dir.path().to_str().unwrap().to_owned();
    for target in [missing.to_str().unwrap(), &here, "/dev/full"] {
        let system = system("rec-bad");
        let o = run(&[
            "launch", "--system", &system, "--mode", "lockstep", "--record", target,
        ]);
        let (out, err) = text(&o);
        assert_eq!(o.status.code(), Some(EXIT_ERROR), "{target}: {out}{err}");
        assert!(
            err.contains(target) && err.contains("--record"),
            "names the file and the flag: {err}"
        );
        assert!(out.is_empty(), "nothing ran: {out}");
        assert!(
            !err.contains("[plant]") && !err.contains("[monitor]"),
            "no process was started: {err}"
        );
        let o = run(&[
            "monitor",
            "--system",
            &system,
            "--headless",
            "--duration",
            "0.5",
            "--record",
            target,
        ]);
        let err = text(&o).1;
        assert_eq!(o.status.code(), Some(EXIT_ERROR), "monitor {target}: {err}");
        assert!(err.contains(target), "names the file: {err}");
    }
    assert!(!missing.parent().unwrap().exists(), "nothing was created");
}

#[test]
fn a_recording_monitor_that_dies_mid_run_fails_the_launch_naming_the_file() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("run.mcap");
    let system = system("rec-kill");
    let watcher = Bus::join(&system, "test-watch").unwrap();
    let states = watcher.subscriber::<JointState>(4096).unwrap();
    let launch = spawn_launch(&[
        "--system",
        &system,
        "--cycles",
        "1",
        "--json",
        "--record",
        file.to_str().unwrap(),
    ]);
    let mut seen = Vec::new();
    wait_for_tick(&states, 500, &mut seen);
    let pid = pid_of(&system, "monitor", Duration::from_secs(1)).expect("monitor pid");
    kill(pid, libc::SIGKILL);
    let o = launch.wait_with_output().unwrap();
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(EXIT_FAILED), "{out}{err}");
    let summary: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(summary["outcome"], "failed");
    let failure = summary["failure"].as_str().unwrap();
    assert!(
        failure.starts_with("monitor")
            && failure.contains("SIGKILL")
            && failure.contains(file.to_str().unwrap()),
        "names the monitor and the file: {failure}"
    );
}

/// What the hand-made controller sent besides the due answers.
#[derive(Default, Debug)]
struct Junk {
    far_ahead: u64,
    max_tick: u64,
    past: u64,
    duplicate: u64,
}

#[test]
fn commands_far_ahead_at_the_last_tick_past_or_twice_are_counted_and_never_applied() {
    let _s = serial();
    let system = system("junk");
    let dir = tempfile::tempdir().unwrap();
    let cfg = hand_config(dir.path(), &system, "[runtime]\nmode = \"lockstep\"\n");
    let cfg = cfg.to_str().unwrap();
    let me = Bus::join(&system, "controller").unwrap();
    let states = me.subscriber::<JointState>(4096).unwrap();
    let commands = me.publisher::<Command>().unwrap();
    let health = me.publisher::<Health>().unwrap();
    let plant_health = me.subscriber::<Health>(256).unwrap();
    // The launcher's recorder, on the same bus: it pairs states and commands for the summary.
    let loaded = scara::config::load(std::path::Path::new(cfg), &Default::default()).unwrap();
    let kin = trajectory_planner::ScaraKinematics::new(&loaded.config.arm).unwrap();
    let trace_dir = dir.path().join("recorded");
    let setup = scara::launch::RecorderSetup {
        period_s: 0.001,
        move_end_tick: 0,
        metrics: loaded.config.metrics,
        realtime: false,
        out: Some(trace_dir.clone()),
    };
    let mut recorder = scara::launch::Recorder::new(&me, kin, &setup).unwrap();
    let mut plant = spawn_process(&["plant", "--config", cfg]);
    let mut planner = spawn_process(&["planner", "--config", cfg]);
    let ready = Health {
        layout_version: LAYOUT_VERSION,
        role: Role::Controller as u32,
        state: LifeState::Ready as u32,
        ..Health::default()
    };
    let send = |tick: u64, u: f64| {
        commands
            .send(Command {
                layout_version: LAYOUT_VERSION,
                tick,
                u_v: [u, -u],
                ..Command::default()
            })
            .unwrap();
    };
    let mut junk = Junk::default();
    let mut seen: Vec<JointState> = Vec::new();
    let mut last_plant_health = None;
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut last_ready = Instant::now() - Duration::from_secs(1);
    'run: while Instant::now() < deadline {
        if last_ready.elapsed() > Duration::from_millis(50) {
            health.send(ready).unwrap();
            last_ready = Instant::now();
        }
        while let Some(h) = plant_health.receive().unwrap() {
            if h.role == Role::Plant as u32 {
                last_plant_health = Some(h);
            }
        }
        recorder.drain().unwrap();
        states.wait(Duration::from_millis(10)).unwrap();
        while let Some(s) = states.receive().unwrap() {
            seen.push(s);
            let k = s.tick;
            // Before the answer: one stamped 1000 ticks ahead (the plant is at k + 1000 later:
            // it must not be kept for then), one with the last tick there is.
            if k % 10 == 3 {
                send(k + 1000, 9.9);
                junk.far_ahead += 1;
            }
            if k % 10 == 5 {
                send(u64::MAX, 9.9);
                junk.max_tick += 1;
            }
            if k % 10 == 7 && k >= 5 {
                send(k - 5, 9.9);
                junk.past += 1;
            }
            send(k, 0.01);
            if k % 10 == 9 {
                send(k, 9.9);
                junk.duplicate += 1;
            }
            if s.status & plant_status::FINAL != 0 {
                break 'run;
            }
        }
    }
    assert!(plant.wait().unwrap().success());
    let _ = planner.kill();
    let _ = planner.wait();
    std::thread::sleep(Duration::from_millis(20));
    recorder.drain().unwrap();
    recorder.close();
    while let Some(h) = plant_health.receive().unwrap() {
        if h.role == Role::Plant as u32 {
            last_plant_health = Some(h);
        }
    }
    assert_eq!(seen.last().unwrap().tick, 3000, "the whole run");
    // Only the due answer was ever applied.
    for s in seen.iter().filter(|s| s.tick >= 1) {
        assert_eq!(s.applied_u_v, [0.01, -0.01], "tick {}", s.tick);
        assert_eq!(s.status & plant_status::HOLDING, 0, "tick {}", s.tick);
    }
    // The plant counted each: ahead, at 2^64 − 1 and the second one for a tick as bad ticks.
    let h = last_plant_health.expect("plant heartbeats");
    let c = h.counters;
    assert_eq!(
        c[plant_counters::REJECTED_BAD_TICK],
        junk.far_ahead + junk.max_tick + junk.duplicate,
        "{junk:?} {c:?}"
    );
    assert_eq!(
        c[plant_counters::REJECTED_LATE],
        junk.past,
        "{junk:?} {c:?}"
    );
    assert_eq!(c[plant_counters::ON_TIME], 3000);
    assert_eq!(c[plant_counters::DEADLINE_MISSES], 0);
    // The recorder paired every state with its answer, whatever else came.
    let counts = recorder.counts();
    assert_eq!(counts.unanswered_states, 0, "{counts:?}");
    assert_eq!(counts.orphan_commands, 0, "{counts:?}");
    assert_eq!(
        counts.impossible_tick_commands,
        junk.far_ahead + junk.max_tick,
        "{counts:?}"
    );
    assert_eq!(
        counts.out_of_order_commands,
        junk.past + junk.duplicate,
        "{counts:?}"
    );
    // The recorder writes its trace as the run goes: every tick, each with the real answer.
    assert_eq!(recorder.ticks(), 3001);
    recorder.finish_files().unwrap().unwrap();
    let trace = std::fs::read_to_string(trace_dir.join("trace.csv")).unwrap();
    let mut lines = trace.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (u1, u2) = (col("u1_v"), col("u2_v"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3001);
    assert!(
        rows.iter().all(|r| r[u1] == "0.01" && r[u2] == "-0.01"),
        "the trace holds the answers the plant applied"
    );
}

#[test]
fn a_flood_of_commands_is_cut_off_at_the_per_tick_bound_and_counted() {
    use scara::process::due_command::{MAX_COMMANDS_PER_TICK, due_command};
    let system = system("flood");
    let me = Bus::join(&system, "test").unwrap();
    let commands = me.publisher::<Command>().unwrap();
    // A buffer larger than the plant's, so that more is queued than one tick takes.
    let queue = me.subscriber::<Command>(64).unwrap();
    let mut gate = command_gate::CommandGate::new(command_gate::CommandGateConfig {
        hold_ticks: 5,
        limit_v: 10.0,
    });
    let k = 100;
    let command = |tick: u64, u: f64| Command {
        layout_version: LAYOUT_VERSION,
        tick,
        u_v: [u, u],
        ..Command::default()
    };
    commands.send(command(k - 1, 0.5)).unwrap();
    let flood = 30;
    for _ in 0..flood {
        commands.send(command(k - 1, f64::NAN)).unwrap();
    }
    // One tick takes the bound and one more (to see the flood): the due command among them.
    let due = due_command(&queue, &mut gate, k).unwrap();
    assert_eq!(due.map(|c| c.u_v), Some([0.5, 0.5]));
    let c = gate.counters();
    assert_eq!(c.rejected_not_finite, MAX_COMMANDS_PER_TICK as u64);
    assert_eq!(c.flooded_ticks, 1, "the cut is counted");
    // The rest waits for the next tick, where each is counted too.
    assert_eq!(due_command(&queue, &mut gate, k + 1).unwrap(), None);
    let c = gate.counters();
    assert_eq!(c.rejected_not_finite, flood);
    assert_eq!(c.flooded_ticks, 1);
}
