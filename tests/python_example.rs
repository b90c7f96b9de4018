//! The Python examples (official iceoryx2 bindings): `joint_state_rate.py` subscribes to the joint
//! states of a running set and sees them at 1 kHz ± 5 %; `move_to.py` sends a `move-to` over the
//! operator service and the planner moves the reference there, or refuses with the reason. Needs
//! `.venv` from `scripts/setup.sh`.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::path::PathBuf;
use std::process::{Child, Output, Stdio};
use std::time::Duration;

use bus::messages::Reference;
use common::*;

/// The venv's Python, with the iceoryx2 bindings.
fn python() -> PathBuf {
    let python = root().join(".venv/bin/python");
    assert!(
        python.is_file(),
        "{} is missing: run scripts/setup.sh (it installs the iceoryx2 Python bindings)",
        python.display()
    );
    python
}

#[test]
fn the_python_example_sees_joint_states_at_1_khz() {
    let _s = serial();
    let python = python();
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

/// `examples/python/move_to.py --system S args…` to its end.
fn move_to(system: &str, args: &[&str]) -> Output {
    std::process::Command::new(python())
        .arg(root().join("examples/python/move_to.py"))
        .args(["--system", system])
        .args(args)
        .output()
        .unwrap()
}

/// Stops the set with SIGTERM when the test ends early (a failed assertion), so that it does not
/// run on; the test's own stop takes the child out first.
struct StopSet(Option<Child>);

impl StopSet {
    /// For a failed assertion's message: whether the set still runs, else how it ended and what
    /// it wrote (a set that failed under load explains a client that found no server).
    fn state(&mut self) -> String {
        use std::io::Read;
        let set = self.0.as_mut().unwrap();
        match set.try_wait().unwrap() {
            None => "the set runs".to_owned(),
            Some(status) => {
                let mut err = String::new();
                if let Some(mut e) = set.stderr.take() {
                    let _ = e.read_to_string(&mut err);
                }
                format!("the set has ended ({status}):\n{err}")
            }
        }
    }
}

impl Drop for StopSet {
    fn drop(&mut self) {
        if let Some(mut set) = self.0.take() {
            kill(set.id(), libc::SIGTERM);
            let _ = set.wait();
        }
    }
}

/// The newest `n` references are at `xy` (m) and at rest.
fn at_rest_at(xy: [f64; 2], n: usize) -> impl Fn(&[Reference]) -> bool {
    move |seen| {
        seen.len() >= n
            && seen[seen.len() - n..].iter().all(|r| {
                (r.xy_m[0] - xy[0]).abs() < 1e-9
                    && (r.xy_m[1] - xy[1]).abs() < 1e-9
                    && r.qd_rad_s == [0.0; 2]
            })
    }
}

#[test]
fn the_python_client_moves_the_idle_arm_and_reports_refusals() {
    let _s = serial();
    let system = system("py-move");
    // No set of that name: the client says so and fails.
    let o = move_to(&system, &["0.3", "0.2", "--wait", "1"]);
    let (out, err) = text(&o);
    assert!(!o.status.success() && out.is_empty(), "{out}{err}");
    assert!(
        err.contains(&format!(
            "no process of the set serves scara/{system}/operator"
        )),
        "{err}"
    );

    let bus = bus::Bus::join(&system, "test-py-move").unwrap();
    let refs = bus.subscriber::<Reference>(4096).unwrap();
    let mut set = StopSet(Some(
        scara()
            .args(["launch", "--idle", "--system", &system, "--no-monitor"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    ));
    let mut seen = Vec::new();
    keep_references_until(&refs, &mut seen, |s| s.len() > 200);
    assert!(seen.len() > 200, "the idle set streams its hold");
    assert!(seen.iter().all(|r| r.qd_rad_s == [0.0; 2]), "idle: at rest");
    let target = [0.3, 0.2];
    let hold = seen.last().unwrap().xy_m;
    assert!(
        (hold[0] - target[0]).hypot(hold[1] - target[1]) > 0.05,
        "the hold {hold:?} is away from the target"
    );

    let o = move_to(&system, &["0.3", "0.2"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}\n{}", set.state());
    assert!(
        out.starts_with(&format!(
            "move-to: accepted by the planner of system {system} at tick "
        )) && out.contains("moving to (0.3, 0.2) m"),
        "{out}"
    );
    let before = seen.len();
    keep_references_until(&refs, &mut seen, |s| {
        s[before..].iter().any(|r| r.qd_rad_s != [0.0; 2]) && at_rest_at(target, 100)(s)
    });
    assert!(
        seen[before..].iter().any(|r| r.qd_rad_s != [0.0; 2]),
        "the reference moved"
    );
    assert!(
        at_rest_at(target, 100)(&seen),
        "the reference arrived at {target:?} at rest: {:?}",
        seen.last()
    );

    // Unreachable: refused by the planner with the reason, exit 1, and nothing moves.
    let o = move_to(&system, &["0.9", "0.0", "--json"]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}{err}\n{}", set.state());
    assert!(
        err.contains("move-to: refused by the planner") && err.contains("unreachable"),
        "{err}"
    );
    let v = json(&o);
    assert_eq!(v["accepted"], false, "{v}");
    assert_eq!(v["role"], "planner", "{v}");
    assert!(v["reason"].as_str().unwrap().contains("unreachable"), "{v}");
    let after = seen.len();
    keep_references_until(&refs, &mut seen, |s| s.len() > after + 200);
    assert!(
        seen.len() > after + 200 && at_rest_at(target, seen.len() - after)(&seen),
        "after the refusal the reference stays at {target:?} at rest"
    );

    let set = set.0.take().unwrap();
    kill(set.id(), libc::SIGTERM);
    let o = set.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
