//! `scara bench soak`, short (CI): the set with its monitor for 75 s in realtime, every process's
//! resident memory sampled every 5 s; after a 15 s warm-up no process may grow by more than 1 MB.
//! Before the fix the launcher and the monitor kept every tick (about 500 and 400 bytes a tick):
//! 60 s of measurement was some 30 MB each (issue 9, item 6). And `bench realtime --json` prints
//! the JSON object alone on standard output (item 17).
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use common::*;

#[test]
fn a_short_soak_finds_no_process_growing() {
    let _serial = serial();
    let system = system("soak");
    let o = run(&[
        "bench",
        "soak",
        "--duration",
        "75",
        "--interval",
        "5",
        "--warmup",
        "15",
        "--system",
        &system,
        "--json",
    ]);
    let (_, err) = text(&o);
    let report = json(&o);
    assert_eq!(report["outcome"], "completed", "{err}");
    let names: Vec<&str> = report["processes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    for role in ["launcher", "monitor", "controller", "planner", "plant"] {
        assert!(names.contains(&role), "{role} sampled: {names:?}");
    }
    let samples = report["samples"].as_array().unwrap();
    assert!(samples.len() >= 12, "{} samples", samples.len());
    for s in samples {
        assert!(
            s["latency_us"]["count"].as_u64().unwrap() > 0,
            "latency measured in every interval: {s}"
        );
    }
    let growth = report["growth"].as_array().unwrap();
    assert_eq!(growth.len(), names.len());
    for g in growth {
        assert!(
            g["ok"].as_bool().unwrap(),
            "{} grew {} bytes after the warm-up ({} → {})",
            g["name"],
            g["growth_bytes"],
            g["baseline_bytes"],
            g["last_bytes"]
        );
    }
    assert_eq!(report["verdict"], "flat");
    assert!(o.status.success(), "{err}");
}

#[test]
fn bench_realtime_json_prints_only_the_json_object() {
    let _serial = serial();
    let o = run(&["bench", "realtime", "--cycles", "1", "--json"]);
    // The exit code says whether the targets were met on this (noisy) machine; either way stdout
    // is one JSON object, and the table went to standard error.
    let value = json(&o);
    assert_eq!(value["outcome"], "completed", "{}", text(&o).1);
    assert!(value["targets"]["latency_met"].is_boolean(), "{value}");
    assert!(
        text(&o).1.contains("sample → command sent"),
        "the table on stderr"
    );
}
