//! The process set on the wall clock, as the README's run command starts it: every process comes
//! up on its configured core, the path runs, the summary reports ticks, deadline misses, lost
//! messages and latency beside the machine's floor, and the tracking metrics are within 10 % of
//! `scara simulate` for the same configuration.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use common::*;

#[test]
fn the_default_set_runs_in_realtime_and_tracks_like_the_offline_run() {
    let _s = serial();
    let system = system("rt");
    let o = run(&["launch", "--system", &system, "--json"]);
    assert!(o.status.success(), "{}", text(&o).1);
    let live = json(&o);
    let sim = json(&run(&["simulate", "--json"]));
    assert_eq!(live["outcome"], "completed");
    assert_eq!(live["mode"], "realtime");
    assert_eq!(
        live["ticks"], 3001,
        "every tick recorded with its state and command"
    );
    for axis in 0..2 {
        for key in ["rms_e_mrad", "max_e_mrad"] {
            let (l, s) = (
                live["axes"][axis][key].as_f64().unwrap(),
                sim["axes"][axis][key].as_f64().unwrap(),
            );
            assert!(
                (l - s).abs() <= 0.10 * s,
                "axis {} {key}: live {l} vs offline {s}",
                axis + 1
            );
        }
    }
    // Timing is reported, beside the floor measured in the same run.
    assert!(live["deadline_misses"].is_u64());
    assert!(live["latency_us"]["p50_us"].as_f64().unwrap() > 0.0);
    assert_eq!(live["latency_us"]["count"], 3001);
    assert!(live["jitter_us"]["count"].as_u64().unwrap() > 0);
    assert!(
        live["floor"]["ticks"].as_u64().unwrap() > 2000,
        "{}",
        live["floor"]
    );
    for key in [
        "controller_states_missed",
        "unanswered_states",
        "recorder_states_lost",
    ] {
        assert!(live["lost"][key].is_u64(), "{key}");
    }
    // Each process on the core the configuration gives it (where the machine has that core).
    let cores = bus::realtime::online_cores();
    let expected = [
        ("controller", 1),
        ("plant", 1),
        ("planner", 0),
        ("monitor", 0),
    ];
    for p in live["processes"].as_array().unwrap() {
        let name = p["name"].as_str().unwrap();
        let core = expected
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, c)| *c)
            .unwrap();
        if core < cores {
            assert_eq!(p["core"], core, "{p}");
        }
        assert_eq!(p["exit"], "exited normally", "{p}");
        if name != "monitor" {
            assert_eq!(p["loop_allocations"], 0, "{p}");
        }
    }
}

#[test]
fn launch_out_writes_the_files_of_simulate_out_plus_loop_timing() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("rt-out");
    let o = run(&[
        "launch",
        "--system",
        &system,
        "--duration",
        "1",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    for f in [
        "trace.csv",
        "metrics.json",
        "run.json",
        "config.toml",
        "loop.csv",
        "summary.json",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    let rows = csv_rows(&dir.path().join("trace.csv"));
    assert_eq!(rows.len(), 1001, "one second at 1 kHz, both ends");
    // And `report` plots it like an offline run.
    let plots = dir.path().join("plots");
    let o = run(&[
        "report",
        dir.path().to_str().unwrap(),
        "--out",
        plots.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(plots.join("phase-plane.png").is_file());
    // The summary table names the processes and the floor.
    let (out, _) = text(&run(&["launch", "--system", &system, "--duration", "0.5"]));
    for needle in [
        "controller",
        "plant",
        "planner",
        "deadline misses",
        "floor overruns",
        "sample → command sent",
    ] {
        assert!(out.contains(needle), "{needle} missing from:\n{out}");
    }
}

#[test]
fn without_real_time_privileges_each_process_says_so_once_and_runs_on() {
    let _s = serial();
    // Root without CAP_SYS_NICE and CAP_IPC_LOCK: SCHED_FIFO and mlockall are refused.
    let system = system("noperm");
    // The plant and the controller then share core 1 under SCHED_OTHER, where the host can keep
    // a command from the plant for more than the shipped 5-tick hold: the gate's fault is not
    // this test's subject, so the hold is long (the paper configuration otherwise).
    let dir = tempfile::tempdir().unwrap();
    let layer = dir.path().join("long-hold.toml");
    std::fs::write(
        &layer,
        format!(
            "extends = {:?}\n[plant]\nlate_command_hold_ticks = 200\n",
            config("fsmc.toml").display().to_string()
        ),
    )
    .unwrap();
    let o = std::process::Command::new("setpriv")
        .args([
            "--bounding-set=-sys_nice,-ipc_lock",
            env!("CARGO_BIN_EXE_scara"),
        ])
        .args(["launch", layer.to_str().unwrap()])
        .args(["--system", &system, "--duration", "0.5", "--json"])
        .current_dir(root())
        .output()
        .expect("setpriv (util-linux) runs");
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let summary = json(&o);
    assert_eq!(summary["outcome"], "completed");
    assert_eq!(summary["ticks_planned"], 501);
    // Under SCHED_OTHER the controller may answer only the newer of two queued samples: a tick
    // or two can go unanswered (counted), but the run goes on to its end.
    let answered = summary["ticks"].as_u64().unwrap();
    let unanswered = summary["lost"]["unanswered_states"].as_u64().unwrap();
    assert!(answered >= 450 && answered + unanswered >= 501, "{summary}");
    for p in summary["processes"].as_array().unwrap() {
        assert_eq!(p["policy"], "SCHED_OTHER", "{p}");
        assert_eq!(p["memory_locked"], false, "{p}");
    }
    for (who, what) in [
        ("controller", "SCHED_FIFO 81 not permitted"),
        ("plant", "SCHED_FIFO 80 not permitted"),
    ] {
        let lines = err
            .lines()
            .filter(|l| l.contains(&format!("{who}: {what}")))
            .count();
        assert_eq!(lines, 1, "{who} says it once:\n{err}");
    }
    assert_eq!(
        err.lines()
            .filter(|l| l.contains("plant: mlockall not permitted"))
            .count(),
        1,
        "{err}"
    );
}
