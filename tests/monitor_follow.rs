//! `scara monitor --follow` outlives a launch: each run under its system name gets its own final
//! line, the next run's ticks are picked up (not taken for out-of-order ones of the last run), and
//! between runs it prints nothing (issue 9, item 16).
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::process::Stdio;
use std::time::Duration;

use common::*;

fn launch_lockstep(system: &str) {
    let cfg = config("fsmc.toml");
    let o = run(&[
        "launch",
        cfg.to_str().unwrap(),
        "--system",
        system,
        "--mode",
        "lockstep",
        "--json",
        "--no-monitor",
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert_eq!(json(&o)["outcome"], "completed");
}

#[test]
fn a_following_monitor_picks_up_the_next_run_and_is_quiet_between_runs() {
    let _serial = serial();
    let system = system("follow");
    // Started before any set runs, it waits for the configuration, then takes the embedded
    // default's (the same law as fsmc.toml).
    let monitor = scara()
        .args(["monitor", "--system", &system, "--json", "--follow"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let pid = pid_of(&system, "monitor", Duration::from_secs(10)).expect("monitor up");
    launch_lockstep(&system);
    // Between the runs: the last run is over; a monitor that keeps showing it floods its output.
    std::thread::sleep(Duration::from_secs(2));
    launch_lockstep(&system);
    std::thread::sleep(Duration::from_secs(1));
    kill(pid, libc::SIGTERM);
    let o = monitor.wait_with_output().unwrap();
    assert!(o.status.success());
    let lines: Vec<serde_json::Value> = text(&o)
        .0
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect();
    let finals: Vec<&serde_json::Value> = lines.iter().filter(|l| l["type"] == "final").collect();
    assert_eq!(finals.len(), 2, "one final line per run: {finals:?}");
    for f in &finals {
        // Each run's own ticks of the paper's 3 s path, to its last one (tick 3000), none missing
        // (a lockstep set's first few ticks can go by before its publishers reach the monitor).
        assert!(f["totals"]["ticks"].as_u64().unwrap() > 2900, "{f}");
        assert_eq!(f["totals"]["last_tick"], 3000, "{f}");
        assert_eq!(f["totals"]["missing_ticks"], 0, "{f}");
        assert!(f["axes"][0]["rms_e_mrad"].as_f64().unwrap() > 0.0);
    }
    assert_eq!(
        finals[0]["run"], finals[1]["run"],
        "lockstep: the same run twice"
    );
    let windows = lines.iter().filter(|l| l["type"] == "window").count();
    // A lockstep run lasts well under a second: a line or two each, none between runs.
    assert!(windows <= 6, "{windows} window lines for two short runs");
}
