//! The Python example (official iceoryx2 bindings) subscribes to the joint states of a running set
//! and sees them at 1 kHz ± 5 %. Needs `.venv` from `scripts/setup.sh`.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::process::Stdio;
use std::time::Duration;

use common::*;

#[test]
fn the_python_example_sees_joint_states_at_1_khz() {
    let _s = serial();
    let python = root().join(".venv/bin/python");
    assert!(
        python.is_file(),
        "{} is missing: run scripts/setup.sh (it installs the iceoryx2 Python bindings)",
        python.display()
    );
    let system = system("py");
    let mut set = scara()
        .args(["launch", "--system", &system, "--duration", "8"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    assert!(
        pid_of(&system, "plant", Duration::from_secs(10)).is_some(),
        "the set came up"
    );
    let o = std::process::Command::new(&python)
        .arg(root().join("examples/python/joint_state_rate.py"))
        .args(["--system", &system, "--seconds", "3", "--json"])
        .output()
        .unwrap();
    kill(set.id(), libc::SIGTERM);
    let _ = set.wait();
    assert!(o.status.success(), "{}", text(&o).1);
    let v = json(&o);
    let rate = v["rate_hz"].as_f64().unwrap();
    assert!((950.0..=1050.0).contains(&rate), "rate {rate} Hz: {v}");
    assert!(v["received"].as_u64().unwrap() > 2500, "{v}");
}
