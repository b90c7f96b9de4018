//! Faults in one process drive the arm to a safe state, never to a runaway:
//! - kill -9 the controller: the plant applies zero volts within the configured hold ticks, the
//!   launcher exits non-zero naming the controller, and the next launch starts cleanly;
//! - kill -9 the planner: the controller holds the last position with a bounded error (and under
//!   the launcher: a non-zero exit naming the planner, then a clean next launch);
//! - a NaN command is rejected and counted, and a controller that falls silent is stood in for
//!   `late_command_hold_ticks` ticks, then zero volts and a latched fault.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use bus::Bus;
use bus::messages::{
    Command, Health, JointState, LAYOUT_VERSION, LifeState, Role, command_flags, plant_counters,
    plant_status,
};
use common::*;

/// `late_command_hold_ticks` of the paper configs.
const HOLD_TICKS: u64 = 5;

/// Waits until the set's plant has published tick `tick` (watched through our own subscriber).
fn wait_for_tick(states: &bus::Subscriber<JointState>, tick: u64, timeout: Duration) -> JointState {
    let deadline = Instant::now() + timeout;
    loop {
        while let Some(s) = states.receive().unwrap() {
            if s.tick >= tick {
                return s;
            }
        }
        assert!(
            Instant::now() < deadline,
            "the plant never reached tick {tick}"
        );
        states.wait(Duration::from_millis(20)).unwrap();
    }
}

fn spawn_launch(system: &str, out: &std::path::Path) -> Child {
    scara()
        .args([
            "launch",
            "--system",
            system,
            "--cycles",
            "2",
            "--json",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn relaunch_cleanly(system: &str) {
    let o = run(&["launch", "--system", system, "--mode", "lockstep", "--json"]);
    assert!(
        o.status.success(),
        "the next launch must start cleanly: {}",
        text(&o).1
    );
    assert_eq!(json(&o)["ticks"], 3001);
}

#[test]
fn killing_the_controller_zeroes_the_plant_within_the_hold_and_names_the_controller() {
    let _s = serial();
    let system = system("kill-ctl");
    let dir = tempfile::tempdir().unwrap();
    let watcher = Bus::join(&system, "test-watch").unwrap();
    let states = watcher.subscriber::<JointState>(64).unwrap();
    let launch = spawn_launch(&system, dir.path());
    wait_for_tick(&states, 1200, Duration::from_secs(20));
    let pid = pid_of(&system, "controller", Duration::from_secs(1)).expect("controller pid");
    kill(pid, libc::SIGKILL);
    let o = launch.wait_with_output().unwrap();
    assert!(
        !o.status.success(),
        "a dead controller must fail the launch"
    );
    let summary = json(&o);
    let failure = summary["failure"].as_str().unwrap_or_default().to_owned();
    assert!(
        failure.starts_with("controller") && failure.contains("SIGKILL"),
        "{failure}"
    );
    assert!(text(&o).1.contains("error: controller"), "{}", text(&o).1);

    // What the plant applied after the last command it got.
    let rows = csv_rows(&dir.path().join("loop.csv"));
    let last_answered: u64 = rows
        .iter()
        .filter(|r| r["answered"] == "1")
        .map(|r| r["tick"].parse().unwrap())
        .max()
        .unwrap();
    let after: Vec<_> = rows
        .iter()
        .filter(|r| r["tick"].parse::<u64>().unwrap() > last_answered)
        .collect();
    assert!(
        !after.is_empty(),
        "the plant published past the controller's death"
    );
    for r in &after {
        let tick: u64 = r["tick"].parse().unwrap();
        let u: [f64; 2] = [
            r["applied_u1_v"].parse().unwrap(),
            r["applied_u2_v"].parse().unwrap(),
        ];
        if tick > last_answered + 1 + HOLD_TICKS {
            assert_eq!(
                u,
                [0.0, 0.0],
                "tick {tick}: the plant must be at zero volts"
            );
        }
    }
    let final_status: u32 = after.last().unwrap()["status"].parse().unwrap();
    // Faulted (the hold ran out), or stopped by the launcher before it did: zero volts either
    // way, checked above (a stop is no longer a fault: issue 9, item 17).
    assert_ne!(
        final_status & (plant_status::FAULT | plant_status::STOPPED),
        0,
        "the plant ends safe, faulted or stopped: {final_status:#x}"
    );
    relaunch_cleanly(&system);
}

#[test]
fn killing_the_planner_under_the_launcher_names_it_and_the_next_launch_is_clean() {
    let _s = serial();
    let system = system("kill-pl");
    let dir = tempfile::tempdir().unwrap();
    let watcher = Bus::join(&system, "test-watch").unwrap();
    let states = watcher.subscriber::<JointState>(64).unwrap();
    let launch = spawn_launch(&system, dir.path());
    wait_for_tick(&states, 800, Duration::from_secs(20));
    kill(
        pid_of(&system, "planner", Duration::from_secs(1)).expect("planner pid"),
        libc::SIGKILL,
    );
    let o = launch.wait_with_output().unwrap();
    assert!(!o.status.success());
    let failure = json(&o)["failure"].as_str().unwrap_or_default().to_owned();
    assert!(
        failure.starts_with("planner") && failure.contains("SIGKILL"),
        "{failure}"
    );
    relaunch_cleanly(&system);
}

#[test]
fn a_nan_command_is_rejected_and_a_silent_controller_is_held_then_zeroed() {
    let _s = serial();
    let system = system("nan");
    let dir = tempfile::tempdir().unwrap();
    let cfg = hand_config(dir.path(), &system, "");
    let cfg = cfg.to_str().unwrap();
    // The test is the controller: it says it is ready, then answers the plant itself — from a
    // thread placed like the controller (core 1, SCHED_FIFO 81) so that it answers in time on a
    // busy machine; where that is not permitted it runs on as it is.
    let _ = bus::realtime::apply(&bus::realtime::RealtimeRequest {
        core: Some(1),
        policy: bus::realtime::Policy::Fifo,
        priority: 81,
        lock_memory: false,
        timer_slack_ns: 1_000,
    });
    let me = Bus::join(&system, "controller").unwrap();
    let states = me.subscriber::<JointState>(64).unwrap();
    let commands = me.publisher::<Command>().unwrap();
    let health = me.publisher::<Health>().unwrap();
    let plant_health = me.subscriber::<Health>(256).unwrap();
    let mut plant = spawn_process(&["plant", "--config", cfg]);
    let mut planner = spawn_process(&["planner", "--config", cfg]);
    let ready = Health {
        layout_version: LAYOUT_VERSION,
        role: Role::Controller as u32,
        state: LifeState::Ready as u32,
        ..Health::default()
    };
    let (nan_tick, silent_from, reset_at) = (500u64, 1000u64, 1500u64);
    let control = me.publisher::<bus::messages::Control>().unwrap();
    let mut seen: Vec<JointState> = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut last_plant_health = None;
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
        states.wait(Duration::from_millis(10)).unwrap();
        while let Some(s) = states.receive().unwrap() {
            seen.push(s);
            if s.status & plant_status::FINAL != 0 {
                break 'run;
            }
            if s.tick == reset_at {
                // The operator's explicit reset (what `scara reset` sends).
                control
                    .send(bus::messages::Control {
                        layout_version: LAYOUT_VERSION,
                        request: bus::messages::control_request::RESET_FAULT,
                        seq: 1,
                        t_ns: 0,
                    })
                    .unwrap();
            }
            if s.tick < silent_from || s.tick >= reset_at {
                let u = if s.tick == nan_tick { f64::NAN } else { 0.01 };
                commands
                    .send(Command {
                        layout_version: LAYOUT_VERSION,
                        tick: s.tick,
                        u_v: [u, -u],
                        ..Command::default()
                    })
                    .unwrap();
            }
        }
    }
    assert!(plant.wait().unwrap().success());
    let _ = planner.kill();
    let _ = planner.wait();
    let at = |tick: u64| {
        *seen
            .iter()
            .find(|s| s.tick == tick)
            .unwrap_or_else(|| panic!("no state {tick}"))
    };
    // The NaN answer to sample 500 is not applied at tick 501: the last good one is held.
    // (This test thread is not real-time: any of its answers may come late, which holds too; so
    // the exact ticks below are read from what the plant reported, not assumed.)
    assert_ne!(at(nan_tick + 1).status & plant_status::HOLDING, 0);
    assert_eq!(at(nan_tick + 1).applied_u_v, [0.01, -0.01]);
    assert!(
        (nan_tick + 2..nan_tick + 50).any(|t| at(t).status & plant_status::HOLDING == 0),
        "recovers on the next good command"
    );
    // Silent from sample 1000: the command due at tick 1001 never comes. From the last tick that
    // had its command, the plant holds for the hold ticks ...
    let last_on_time = (silent_from - 50..=silent_from)
        .rev()
        .find(|&t| at(t).status & (plant_status::HOLDING | plant_status::FAULT) == 0)
        .expect("commands were applied before the silence");
    assert!(
        last_on_time + HOLD_TICKS >= silent_from,
        "the fault comes from the silence, not from late answers before it"
    );
    for tick in last_on_time + 1..=last_on_time + HOLD_TICKS {
        let s = at(tick);
        assert_ne!(s.status & plant_status::HOLDING, 0, "tick {tick}");
        assert_eq!(s.applied_u_v, [0.01, -0.01], "tick {tick}");
    }
    // ... then zero volts, latched — commands coming back do not clear it ...
    for s in seen
        .iter()
        .filter(|s| s.tick > last_on_time + HOLD_TICKS && s.tick <= reset_at)
    {
        assert_ne!(s.status & plant_status::FAULT, 0, "tick {}", s.tick);
        assert_ne!(
            s.status & plant_status::cause(6),
            0,
            "the cause: command timeout"
        );
        assert_eq!(s.applied_u_v, [0.0, 0.0], "tick {}", s.tick);
    }
    // ... until the operator's reset: then the commands are applied again.
    let after: Vec<_> = seen.iter().filter(|s| s.tick > reset_at + 10).collect();
    assert!(!after.is_empty());
    assert!(
        after
            .iter()
            .all(|s| s.status & plant_status::FAULT == 0 && s.applied_u_v == [0.01, -0.01])
    );
    // The plant counted the rejection and the misses in its heartbeat.
    while let Some(h) = plant_health.receive().unwrap() {
        if h.role == Role::Plant as u32 {
            last_plant_health = Some(h);
        }
    }
    let last = last_plant_health.expect("plant heartbeats");
    assert_eq!(last.counters[plant_counters::REJECTED_NOT_FINITE], 1);
    assert!(last.counters[plant_counters::DEADLINE_MISSES] > HOLD_TICKS);
    assert_eq!(LifeState::from_code(last.state), Some(LifeState::Finished));
    assert!(
        last.counters[plant_counters::FAULTED] > reset_at - silent_from - HOLD_TICKS - 10,
        "the faulted ticks are counted, and a reset keeps the counts"
    );
}

#[test]
fn without_its_planner_the_controller_holds_the_last_position_with_a_bounded_error() {
    let _s = serial();
    let system = system("hold");
    let dir = tempfile::tempdir().unwrap();
    let cfg = hand_config(dir.path(), &system, "");
    let cfg = cfg.to_str().unwrap();
    let watcher = Bus::join(&system, "test-watch").unwrap();
    let commands = watcher.subscriber::<Command>(4096).unwrap();
    let mut controller = spawn_process(&["controller", "--config", cfg]);
    let mut planner = spawn_process(&["planner", "--config", cfg]);
    let mut plant = spawn_process(&["plant", "--config", cfg]);
    let mut got: Vec<Command> = Vec::new();
    let mut killed_at = None;
    let deadline = Instant::now() + Duration::from_secs(30);
    while Instant::now() < deadline && plant.try_wait().unwrap().is_none() {
        commands.wait(Duration::from_millis(10)).unwrap();
        while let Some(c) = commands.receive().unwrap() {
            got.push(c);
        }
        // Mid-move: the arm is at speed when its references stop.
        if killed_at.is_none() && got.last().is_some_and(|c| c.tick >= 800) {
            planner.kill().unwrap();
            killed_at = got.last().map(|c| c.tick);
        }
    }
    assert!(
        plant.wait().unwrap().success(),
        "the plant finishes its run"
    );
    assert!(
        controller.wait().unwrap().success(),
        "the controller ends with the plant"
    );
    let _ = planner.wait();
    let killed_at = killed_at.expect("the planner was killed");
    while let Some(c) = commands.receive().unwrap() {
        got.push(c);
    }
    let held: Vec<&Command> = got
        .iter()
        .filter(|c| c.flags & command_flags::REFERENCE_HELD != 0)
        .collect();
    assert!(
        held.len() > 1500,
        "held for the rest of the run ({} ticks)",
        held.len()
    );
    assert!(
        held.iter().all(|c| c.tick > killed_at),
        "never held while references came"
    );
    // A controlled stop (4 rad/s² in the paper configs), then a still hold: the reference comes
    // to rest within 0.72/4 = 0.18 s of the cut and stays there.
    let still: Vec<&&Command> = held.iter().filter(|c| c.qd_ref_rad_s == [0.0; 2]).collect();
    assert!(
        still.len() > held.len() - 200,
        "at rest after the stop ramp"
    );
    let hold_q = still[0].q_ref_rad;
    assert!(
        still.iter().all(|c| c.q_ref_rad == hold_q),
        "the hold does not move"
    );
    // The error stays bounded through the stop and the arm settles on the hold.
    let worst = held
        .iter()
        .flat_map(|c| c.e_rad)
        .fold(0.0f64, |m, e| m.max(e.abs()));
    assert!(worst < 0.005, "error under the stop and hold: {worst} rad");
    let last = got.last().unwrap();
    assert!(
        last.e_rad.iter().all(|e| e.abs() < 0.002),
        "settled near the hold: {:?}",
        last.e_rad
    );
}
