//! The operator's requests and answers are recorded (issue 12): a realtime set launched with
//! `--record` gets `scara ctl estop`, `reset` (it releases the e-stop), `reset` again (nothing
//! to reset) and a request of a kind nobody owns; the recording's `/scara/operator` channel,
//! read back with the crate's reader, holds each answer with its request, in order, with the
//! verdict, the reason, the kind and the tick `scara ctl` was told (and the recorded joint
//! states are e-stopped from that tick to the reset's); the request nobody answered is there,
//! alone; the plant's log has one line per answer.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::process::Stdio;
use std::time::{Duration, Instant};

use bus::Bus;
use bus::messages::{JointState, PlantStatus, Role};
use bus::operator::{AskError, OperatorClient, request_kind, verdict};
use common::{hand_config, run, scara, serial, system};

/// A kind no process owns (nor ever will: the codes of `request_kind` stop at 6).
const UNOWNED_KIND: u32 = 99;

/// The tick in `scara ctl`'s "… at tick N: …".
fn tick_of(line: &str) -> u64 {
    let after = line
        .split_once(" at tick ")
        .unwrap_or_else(|| panic!("no tick in {line:?}"))
        .1;
    after
        .split(':')
        .next()
        .and_then(|t| t.trim().parse().ok())
        .unwrap_or_else(|| panic!("no tick in {line:?}"))
}

/// The recorded joint states' (tick, e-stopped), from the MCAP file as any reader sees it.
fn recorded_estop_states(path: &std::path::Path) -> Vec<(u64, bool)> {
    let bytes = std::fs::read(path).unwrap();
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic != "/scara/joint_state" {
            continue;
        }
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        let status = v["status"].as_u64().unwrap() as u32;
        let estopped = PlantStatus::from_bits_retain(status).contains(PlantStatus::ESTOPPED);
        out.push((v["tick"].as_u64().unwrap(), estopped));
    }
    out
}

#[test]
fn every_request_and_its_answer_is_on_the_recordings_operator_channel_in_order() {
    let _s = serial();
    let system = system("op-record");
    let dir = tempfile::tempdir().unwrap();
    let cfg = hand_config(dir.path(), &system, "");
    let file = dir.path().join("run.mcap");
    let bus = Bus::join(&system, "test-op-record").unwrap();
    let states = bus.subscriber::<JointState>(4096).unwrap();
    let launcher = scara()
        .args(["launch", cfg.to_str().unwrap(), "--json"])
        .args(["--record", file.to_str().unwrap(), "--duration", "60"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Past the start-up, the arm moving.
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut newest = 0;
    while newest < 300 && Instant::now() < deadline {
        states.wait(Duration::from_millis(5)).unwrap();
        while let Some(s) = states.receive().unwrap() {
            newest = newest.max(s.tick);
        }
    }
    assert!(newest >= 300, "the set runs: tick {newest}");

    let ctl = |request: &str| {
        let o = run(&["ctl", "--system", &system, request]);
        let (out, err) = common::text(&o);
        assert!(o.status.success(), "ctl {request}: {out}{err}");
        out.trim().to_owned()
    };
    let estop = ctl("estop");
    assert!(estop.contains("estop: accepted by the plant"), "{estop}");
    let released = ctl("reset");
    assert!(released.contains("e-stop released"), "{released}");
    let nothing = ctl("reset");
    assert!(nothing.contains("nothing to reset"), "{nothing}");
    let (estop_tick, released_tick, nothing_tick) =
        (tick_of(&estop), tick_of(&released), tick_of(&nothing));
    // A request nobody owns: no answer.
    let mut client = OperatorClient::new(&bus).unwrap();
    let wait = Duration::from_millis(300);
    assert_eq!(
        client.ask(UNOWNED_KIND, [1.0, 2.0, 3.0, 4.0], wait),
        Err(AskError::NoAnswer(wait))
    );
    let unowned = client.last_sent().unwrap();

    common::kill(launcher.id(), libc::SIGINT);
    let o = launcher.wait_with_output().unwrap();
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{log}");

    // The channel, read back: the three answers with their requests, in order, then the
    // request nobody answered, alone.
    let entries = recording::read_operator_log(&file).unwrap();
    let shape: Vec<(u32, bool)> = entries.iter().map(|e| (e.kind, e.is_answer())).collect();
    use request_kind::{ESTOP, RESET};
    assert_eq!(
        shape,
        [
            (ESTOP, true),
            (RESET, true),
            (RESET, true),
            (UNOWNED_KIND, false)
        ],
        "{entries:#?}"
    );
    // Each answer from the plant, accepted, with the tick and the reason `scara ctl` was told.
    let mut t_sent = 0;
    for (answer, (tick, reason)) in entries.iter().zip([
        (estop_tick, "e-stop latched"),
        (released_tick, "e-stop released"),
        (nothing_tick, "nothing to reset"),
    ]) {
        assert_eq!(answer.role, Role::Plant as u32, "{answer:?}");
        assert_eq!(answer.verdict, verdict::ACCEPTED, "{answer:?}");
        assert_eq!(answer.tick, tick, "{answer:?}");
        assert!(answer.reason_text().contains(reason), "{answer:?}");
        assert_eq!(
            (answer.seq, answer.args),
            (1, [0.0; 4]),
            "each ctl's first request"
        );
        assert!(
            t_sent < answer.t_sent_ns
                && answer.t_sent_ns <= answer.t_arrived_ns
                && answer.t_arrived_ns <= answer.t_answered_ns,
            "sent after the one before, then taken, then answered: {answer:?}"
        );
        t_sent = answer.t_sent_ns;
    }
    assert!(estop_tick < released_tick && released_tick <= nothing_tick);
    // The request nobody owns: there, as sent, seen by the recorder, never answered.
    let last = entries.last().unwrap();
    assert!(
        last.is_of(&unowned) && last.args == [1.0, 2.0, 3.0, 4.0],
        "{last:?}"
    );
    assert_eq!(
        (last.role, last.verdict),
        (Role::Monitor as u32, verdict::NONE)
    );
    assert!(last.t_arrived_ns >= unowned.t_sent_ns && last.reason_text().is_empty());

    // The recorded joint states agree with the answers' ticks: e-stopped from the e-stop's tick
    // until the reset's, not before nor after.
    let recorded = recorded_estop_states(&file);
    let (during, outside): (Vec<_>, Vec<_>) = recorded
        .iter()
        .partition(|(tick, _)| (estop_tick..released_tick).contains(tick));
    assert!(
        !during.is_empty() && during.iter().all(|(_, e)| *e),
        "{during:?}"
    );
    assert!(outside.iter().any(|(t, _)| *t < estop_tick));
    assert!(outside.iter().any(|(t, _)| *t >= released_tick));
    assert!(
        outside.iter().all(|(_, e)| !*e),
        "e-stopped outside the e-stop"
    );

    // The plant's log: one line per answer, the same for every owner.
    for (kind, tick, reason) in [
        ("estop", estop_tick, "e-stop latched"),
        ("reset", released_tick, "e-stop released"),
        ("reset", nothing_tick, "nothing to reset"),
    ] {
        let line =
            format!("operator: {kind} (request 1) accepted by the plant at tick {tick}: {reason}");
        assert!(log.contains(&line), "no `{line}` in\n{log}");
    }
}
