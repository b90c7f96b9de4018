//! The live planner on a running set (issue 12): `pause`, `resume` and `move-to` from
//! `scara ctl` and from the terminal UI (space, `m`), with the reference the planner streams
//! continuous in position and velocity through all of them, and every refusal saying why.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use bus::Bus;
use bus::messages::Reference;
use common::{
    SetGuard, Tmux, ctl, drain_references, hand_config, keep_references_until, run_log, scara,
    serial, system,
};

/// The tick period (s) of the shipped configurations.
const DT: f64 = 1e-3;

/// The newest reference is at rest and has been for `n` ticks.
fn at_rest_for(n: usize) -> impl Fn(&[Reference]) -> bool {
    move |seen| {
        seen.len() > n
            && seen[seen.len() - n..]
                .iter()
                .all(|r| r.qd_rad_s == [0.0; 2])
    }
}

/// The references, tick after tick, continuous: each position step within the velocity over the
/// tick, each velocity step within the acceleration the planner stamped (plus the change of the
/// acceleration inside the tick), per axis; and every velocity step small. A jump of the path, or
/// a stop without deceleration, breaks one of them.
fn assert_continuous(seen: &[Reference]) {
    let mut largest = [0.0f64; 2];
    for w in seen.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        assert_eq!(b.tick, a.tick + 1, "no tick skipped");
        for (i, largest) in largest.iter_mut().enumerate() {
            let dq = (b.q_rad[i] - a.q_rad[i]).abs();
            // The velocity's own change inside the tick: the acceleration's share, dt²·|θ̈d|.
            let qdd = a.qdd_rad_s2[i].abs().max(b.qdd_rad_s2[i].abs());
            let dq_max = DT * a.qd_rad_s[i].abs().max(b.qd_rad_s[i].abs()) + DT * DT * qdd + 1e-9;
            assert!(
                dq <= dq_max,
                "tick {}: Δθd{} {dq} > {dq_max}",
                b.tick,
                i + 1
            );
            let dqd = (b.qd_rad_s[i] - a.qd_rad_s[i]).abs();
            let dqd_max = DT * qdd + 1e-4;
            assert!(
                dqd <= dqd_max,
                "tick {}: Δθ̇d{} {dqd} > {dqd_max}",
                b.tick,
                i + 1
            );
            *largest = largest.max(dqd);
        }
    }
    // And small: the paths' own accelerations here stay below 10 rad/s², a pause adds at most the
    // hold deceleration (4 rad/s²); a stop without deceleration is a step of about 0.1 rad/s.
    println!("largest velocity step per tick: {largest:?} rad/s");
    for (i, step) in largest.iter().enumerate() {
        assert!(
            *step <= DT * 14.0,
            "axis {}: Δθ̇d {step} rad/s in one tick",
            i + 1
        );
    }
}

fn launch(cfg: &std::path::Path, extra: &[&str]) -> Child {
    scara()
        .args(["launch", cfg.to_str().unwrap(), "--json", "--no-monitor"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Retries `args` until accepted while the only refusal is the arm still slowing down.
fn ctl_once_paused(system: &str, args: &[&str]) -> String {
    for _ in 0..400 {
        let (ok, line) = ctl(system, args);
        if ok {
            return line;
        }
        assert!(line.contains("the arm is pausing"), "{line}");
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("{args:?} never accepted");
}

#[test]
fn ctl_pauses_resumes_and_moves_the_arm_with_a_continuous_reference() {
    let _s = serial();
    let system = system("live-ctl");
    let dir = tempfile::tempdir().unwrap();
    let cfg = hand_config(dir.path(), &system, "");
    let bus = Bus::join(&system, "test-live").unwrap();
    let refs = bus.subscriber::<Reference>(4096).unwrap();
    let mut launcher = SetGuard(Some(launch(&cfg, &["--idle"])));
    let mut seen = Vec::new();
    keep_references_until(&refs, &mut seen, |s| s.len() > 200);
    assert!(seen.len() > 200, "the idle set streams its hold");
    assert!(seen.iter().all(|r| r.qd_rad_s == [0.0; 2]), "idle: at rest");
    let (ok, line) = ctl(&system, &["pause"]);
    assert!(
        !ok && line.contains("nothing to pause: the arm is at rest"),
        "{line}"
    );
    let (ok, line) = ctl(&system, &["move-to", "0.25", "-0.25"]);
    assert!(ok && line.contains("moving to (0.25, -0.25) m"), "{line}");
    keep_references_until(&refs, &mut seen, |s| s.last().unwrap().qd_rad_s != [0.0; 2]);
    let (ok, line) = ctl(&system, &["move-to", "0.4", "0.0"]);
    assert!(!ok && line.contains("the arm is moving"), "{line}");
    let (ok, line) = ctl(&system, &["pause"]);
    assert!(ok && line.contains("pausing on the path"), "{line}");
    keep_references_until(&refs, &mut seen, at_rest_for(50));
    let paused = *seen.last().unwrap();
    assert!(
        (paused.xy_m[0] - 0.25).abs() > 1e-3,
        "paused short of the target: {:?}",
        paused.xy_m
    );
    let (ok, line) = ctl(&system, &["resume"]);
    assert!(ok && line.contains("resuming"), "{line}");
    keep_references_until(&refs, &mut seen, |s| {
        let r = s.last().unwrap();
        (r.xy_m[0] - 0.25).abs() < 1e-9 && (r.xy_m[1] + 0.25).abs() < 1e-9 && r.qd_rad_s == [0.0; 2]
    });
    let (ok, line) = ctl(
        &system,
        &["move-to", "0.45", "0.1", "--max-velocity", "0.2"],
    );
    assert!(ok, "{line}");
    keep_references_until(&refs, &mut seen, |s| s.last().unwrap().qd_rad_s != [0.0; 2]);
    ctl_once_paused(&system, &["pause"]);
    let line = ctl_once_paused(&system, &["move-to", "0.35", "0.1", "--duration", "3"]);
    assert!(line.contains("accepted by the planner"), "{line}");
    keep_references_until(&refs, &mut seen, |s| {
        let r = s.last().unwrap();
        (r.xy_m[0] - 0.35).abs() < 1e-9 && (r.xy_m[1] - 0.1).abs() < 1e-9 && r.qd_rad_s == [0.0; 2]
    });
    for (args, why) in [
        (&["move-to", "0.9", "0.0"][..], "unreachable"),
        (&["move-to", "0.0501", "0.0"][..], "through the singularity"),
        (
            &["move-to", "0.3", "0.2", "--duration", "0.05"][..],
            "too fast",
        ),
        (&["resume"][..], "nothing to resume"),
    ] {
        let (ok, line) = ctl(&system, args);
        assert!(!ok && line.contains(why), "{args:?}: {line}");
    }
    keep_references_until(&refs, &mut seen, at_rest_for(50));
    let launcher = launcher.0.take().unwrap();
    common::kill(launcher.id(), libc::SIGTERM);
    let o = launcher.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    drain_references(&refs, &mut seen);
    assert_continuous(&seen);
    let last = seen.last().unwrap();
    assert!((last.xy_m[0] - 0.35).abs() < 1e-9 && (last.xy_m[1] - 0.1).abs() < 1e-9);
    let summary = common::json(&o);
    assert_eq!(summary["outcome"], "stopped", "{summary}");
}

/// In a real terminal (tmux): space pauses the moving arm on its path and resumes it; `m`, a
/// target typed at the prompt and Enter moves it there; `l` switches to the next law; the
/// reference stays continuous.
#[test]
fn in_the_terminal_ui_space_pauses_and_resumes_and_m_moves_the_arm() {
    let _s = serial();
    let system = system("live-tui");
    let dir = tempfile::tempdir().unwrap();
    let cfg = hand_config(dir.path(), &system, "");
    let bus = Bus::join(&system, "test-live-tui").unwrap();
    let refs = bus.subscriber::<Reference>(4096).unwrap();
    let command = format!(
        "{} launch {} --duration 60",
        env!("CARGO_BIN_EXE_scara"),
        cfg.display()
    );
    let tmux = Tmux::start(&format!("scara-{system}"), &command);
    let mut seen = Vec::new();
    // The paper's line is under way (it moves from tick 0 to 2000).
    keep_references_until(&refs, &mut seen, |s| s.last().is_some_and(|r| r.tick > 400));
    assert!(!seen.is_empty(), "the set runs under tmux");
    let moving = |s: &[Reference]| s.last().is_some_and(|r| r.qd_rad_s != [0.0; 2]);
    assert!(moving(&seen), "moving when the key is pressed");
    tmux.keys(&["Space"]);
    keep_references_until(&refs, &mut seen, at_rest_for(100));
    let paused = *seen.last().unwrap();
    assert!(
        paused.tick < 2000 && paused.xy_m[1] > -0.149,
        "stopped on the path before its end: {paused:?}"
    );
    tmux.keys(&["Space"]);
    keep_references_until(&refs, &mut seen, moving);
    assert!(moving(&seen), "resumed");
    keep_references_until(&refs, &mut seen, at_rest_for(100));
    let end = *seen.last().unwrap();
    assert!((end.xy_m[0] - 0.4).abs() < 1e-9 && (end.xy_m[1] + 0.15).abs() < 1e-9);
    tmux.keys(&["m"]);
    tmux.keys(&["-l", "0.3 0.1"]);
    tmux.keys(&["Enter"]);
    keep_references_until(&refs, &mut seen, moving);
    keep_references_until(&refs, &mut seen, at_rest_for(100));
    let there = *seen.last().unwrap();
    assert!(
        (there.xy_m[0] - 0.3).abs() < 1e-9 && (there.xy_m[1] - 0.1).abs() < 1e-9,
        "moved to the typed target: {:?}",
        there.xy_m
    );
    // `l`: the next law in the cycle, fsmc → smc-two-dead-zones.
    tmux.keys(&["l"]);
    let deadline = Instant::now() + Duration::from_secs(10);
    while !run_log(&system).contains("monitor: law:") && Instant::now() < deadline {
        drain_references(&refs, &mut seen);
        std::thread::sleep(Duration::from_millis(20));
    }
    tmux.keys(&["C-c"]);
    tmux.wait_until_gone(Duration::from_secs(20));
    drain_references(&refs, &mut seen);
    assert_continuous(&seen);
    let log = run_log(&system);
    assert!(log.contains("monitor: pause/resume: accepted"), "{log}");
    assert!(log.contains("monitor: move-to: accepted"), "{log}");
    assert!(log.contains("monitor: law: accepted"), "{log}");
    assert!(log.contains("smc-two-dead-zones"), "{log}");
}
