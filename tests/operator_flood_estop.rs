//! The e-stop under a flood (issue 12, acceptance 1 and 5): while rogue clients flood the operator
//! service with requests that change nothing and drop them unanswered, every e-stop still reaches
//! the plant side at its next tick (the e-stop has a service of its own, `scara/<system>/estop`,
//! which the plant side takes whole every tick): 20 e-stops at random instants, each accepted and
//! at zero volts within 2 ticks of the newest tick sampled before it was sent, each released by
//! `scara reset` (the control stream, which no flood delays).
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::process::Stdio;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use bus::Bus;
use bus::messages::JointState;
use bus::operator::{OperatorClient, request_kind};
use common::{hand_config, run, scara, serial, system, text};

/// The newest tick the plant has sampled, as seen on the joint states now.
fn newest_tick(states: &bus::Subscriber<JointState>, newest: &mut u64) -> u64 {
    while let Some(s) = states.receive().unwrap() {
        *newest = (*newest).max(s.tick);
    }
    *newest
}

#[test]
fn every_estop_gets_through_a_flood_of_requests_within_two_ticks() {
    let _s = serial();
    let system = system("flood-estop");
    let dir = tempfile::tempdir().unwrap();
    let cfg = hand_config(dir.path(), &system, "");
    let set = scara()
        .args([
            "launch",
            cfg.to_str().unwrap(),
            "--idle",
            "--no-monitor",
            "--json",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    assert!(common::pid_of(&system, "plant", Duration::from_secs(10)).is_some());
    let bus = Bus::join(&system, "test-flood-estop").unwrap();
    let states = bus.subscriber::<JointState>(4096).unwrap();
    let mut newest = 0;
    while newest_tick(&states, &mut newest) < 200 {
        states.wait(Duration::from_millis(5)).unwrap();
    }
    let stop = Arc::new(AtomicBool::new(false));
    let rogues: Vec<_> = (0..2)
        .map(|i| {
            let (system, stop) = (system.clone(), Arc::clone(&stop));
            std::thread::spawn(move || {
                let bus = Bus::join(&system, &format!("rogue-{i}")).unwrap();
                let mut client = OperatorClient::new(&bus).unwrap();
                let mut sent = 0u64;
                // A resume with nothing paused, a law code no law has, a kind nobody owns.
                let kinds = [
                    (request_kind::RESUME, 0.0),
                    (request_kind::LAW, 99.0),
                    (999, 0.0),
                ];
                while !stop.load(Ordering::Relaxed) {
                    for (kind, code) in kinds {
                        sent += u64::from(client.send_and_forget(kind, [code, 0.0, 0.0, 0.0]));
                    }
                }
                sent
            })
        })
        .collect();
    std::thread::sleep(Duration::from_millis(300));
    // The operator's panel is a real-time client (the rogues, started before, stay ordinary
    // threads).
    common::become_a_realtime_client();
    let mut operator = OperatorClient::new(&bus).unwrap();
    let mut ticks_to_zero = Vec::new();
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    for _ in 0..20 {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        std::thread::sleep(Duration::from_micros(5_000 + rng % 20_000));
        let before = newest_tick(&states, &mut newest);
        let a = operator
            .ask(request_kind::ESTOP, [0.0; 4], Duration::from_secs(2))
            .unwrap_or_else(|e| panic!("an e-stop under the flood: {e}"));
        assert!(a.accepted(), "{}", a.reason_text());
        ticks_to_zero.push(a.tick.saturating_sub(before));
        let o = run(&["reset", "--system", &system]);
        assert!(o.status.success(), "{}", text(&o).1);
    }
    bus::realtime::leave_realtime();
    stop.store(true, Ordering::Relaxed);
    let sent: u64 = rogues.into_iter().map(|r| r.join().unwrap()).sum();
    common::kill(set.id(), libc::SIGTERM);
    let o = set.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    println!("{sent} rogue requests sent; ticks to zero volts: {ticks_to_zero:?}");
    assert!(sent > 100_000, "the flood ran: {sent}");
    assert!(
        ticks_to_zero.iter().all(|&t| (1..=2).contains(&t)),
        "{ticks_to_zero:?}"
    );
}
