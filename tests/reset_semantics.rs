//! One reset semantics for the simulated arm and the bridge (`src/process/plant_side.rs`): a
//! reset with no fault latched changes nothing and is logged as such, on both plant sides.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use bus::Bus;
use bus::messages::{Control, JointState, LAYOUT_VERSION, control_request, plant_status};
use common::{STALL_TOLERANT, bridge_config_file, hand_config, kill, scara, serial, system};

/// The tick at which the operator's reset is sent.
const RESET_AT: u64 = 500;
const NOTHING_TO_RESET: &str = "with no fault latched: nothing to reset";

/// Launches the set on `cfg` (with `--mode MODE`), sends a reset at [`RESET_AT`] while no fault
/// is latched, and returns the launcher's standard error (every child's log lines) and whether
/// any joint state of the run had the fault bit.
fn reset_without_a_fault(cfg: &Path, system: &str, mode: &str) -> (String, bool) {
    let watcher = Bus::join(system, "test-reset").unwrap();
    let states = watcher.subscriber::<JointState>(4096).unwrap();
    let control = watcher.publisher::<Control>().unwrap();
    let launcher = scara()
        .args(["launch", cfg.to_str().unwrap(), "--json", "--no-monitor"])
        .args(["--mode", mode, "--cycles", "1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (mut sent, mut faulted) = (false, false);
    let deadline = Instant::now() + Duration::from_secs(40);
    'run: while Instant::now() < deadline {
        states.wait(Duration::from_millis(10)).unwrap();
        while let Some(s) = states.receive().unwrap() {
            faulted |= s.status & plant_status::FAULT != 0;
            if !sent && s.tick >= RESET_AT {
                sent = true;
                control
                    .send(Control {
                        layout_version: LAYOUT_VERSION,
                        request: control_request::RESET_FAULT,
                        seq: 1,
                        t_ns: 0,
                    })
                    .unwrap();
            }
            if s.status & plant_status::FINAL != 0 {
                break 'run;
            }
        }
    }
    let o = launcher.wait_with_output().unwrap();
    assert!(sent, "the run reached tick {RESET_AT}");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    (err, faulted)
}

fn assert_nothing_was_reset(err: &str, faulted: bool, who: &str) {
    assert!(!faulted, "{who}: no fault in this run");
    assert!(
        err.contains(NOTHING_TO_RESET),
        "{who}: the reset with no fault is logged as such: {err}"
    );
    assert!(
        !err.contains("fault reset by the operator"),
        "{who}: no fault was reset: {err}"
    );
}

#[test]
fn a_reset_without_a_fault_does_nothing_on_the_simulated_arm() {
    // Not beside the bridge's real-time set: its SCHED_FIFO loops would starve this one.
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("reset-sim");
    let cfg = hand_config(dir.path(), &system, "");
    let (err, faulted) = reset_without_a_fault(&cfg, &system, "lockstep");
    assert_nothing_was_reset(&err, faulted, "plant");
}

fn emulator(cfg: &Path) -> Child {
    scara()
        .args(["device-emulator", "--config", cfg.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// The bridge's configuration on ports of this test's own, tolerant of this host's stalls (as
/// [`STALL_TOLERANT`]: a link loss here would be a fault to reset).
fn bridge_config(dir: &Path, system: &str) -> PathBuf {
    let base = 36_000 + (std::process::id() % 2000) as u16 * 2;
    bridge_config_file(dir, system, (base, base + 1), "", STALL_TOLERANT)
}

#[test]
fn a_reset_without_a_fault_does_nothing_on_the_bridge() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("reset-br");
    let cfg = bridge_config(dir.path(), &system);
    let mut device = emulator(&cfg);
    let (err, faulted) = reset_without_a_fault(&cfg, &system, "realtime");
    kill(device.id(), libc::SIGTERM);
    let _ = device.wait();
    assert_nothing_was_reset(&err, faulted, "bridge");
}
