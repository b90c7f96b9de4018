//! The live monitor: its headless figures agree with the offline metrics, its live chattering
//! figure separates the two laws, it records every channel to MCAP, and killing and restarting it
//! mid-run leaves the loop untouched.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::process::{Child, Stdio};
use std::time::Duration;

use common::*;

/// A headless JSON monitor attached to `system`, started before the set.
fn spawn_monitor(system: &str, extra: &[&str]) -> Child {
    let child = scara()
        .args(["monitor", "--system", system, "--json"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    assert!(
        pid_of(system, "monitor", Duration::from_secs(10)).is_some(),
        "monitor up"
    );
    child
}

fn monitor_lines(child: Child) -> Vec<serde_json::Value> {
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success());
    text(&o)
        .0
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

fn launch(system: &str, cfg: &str, extra: &[&str]) -> serde_json::Value {
    let cfg = config(cfg);
    let o = run(&[
        &[
            "launch",
            cfg.to_str().unwrap(),
            "--system",
            system,
            "--json",
            "--no-monitor",
        ],
        extra,
    ]
    .concat());
    assert!(o.status.success(), "{}", text(&o).1);
    json(&o)
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-12)
}

#[test]
fn headless_figures_agree_with_the_offline_metrics() {
    let _s = serial();
    let system = system("mon-agree");
    let monitor = spawn_monitor(&system, &[]);
    let summary = launch(&system, "fsmc.toml", &[]);
    let lines = monitor_lines(monitor);
    let last = lines.last().unwrap();
    assert_eq!(last["type"], "final");
    assert!(
        lines.iter().any(|l| l["type"] == "window"),
        "one line per second while running"
    );
    assert_eq!(last["totals"]["ticks"], 3001, "the monitor saw every tick");
    let offline = json(&run(&[
        "simulate",
        "--config",
        config("fsmc.toml").to_str().unwrap(),
        "--json",
    ]));
    let keys = [
        "rms_e_mrad",
        "max_e_mrad",
        "hp_rms_u_mv",
        "tv_u_v_per_s",
        "hp_rms_qd_mrad_s",
    ];
    for axis in 0..2 {
        for key in keys {
            let live = last["axes"][axis][key].as_f64().unwrap();
            // The same run as the launcher recorded it: the same function on the same data.
            let recorded = summary["axes"][axis][key].as_f64().unwrap();
            assert!(
                close(live, recorded, 0.05),
                "axis {} {key}: monitor {live} vs launcher {recorded}",
                axis + 1
            );
            // And the offline run: always for tracking; for chattering when the loop had no miss
            // (a held command is a real difference in u, which the chattering figures see).
            let off = offline["axes"][axis][key].as_f64().unwrap();
            if key.contains("_e_") || summary["deadline_misses"] == 0 {
                assert!(
                    close(live, off, 0.05),
                    "axis {} {key}: monitor {live} vs offline {off}",
                    axis + 1
                );
            }
        }
    }
}

#[test]
fn switching_to_the_two_dead_zone_smc_raises_the_live_chattering_tenfold() {
    let _s = serial();
    let mut figures = Vec::new();
    for law in ["fsmc.toml", "smc-two-dead-zones.toml"] {
        let system = system("mon-chat");
        let monitor = spawn_monitor(&system, &[]);
        launch(&system, law, &[]);
        let lines = monitor_lines(monitor);
        // The live figure: the sliding window's high-pass RMS of u, averaged over the run's windows.
        let windows: Vec<&serde_json::Value> = lines
            .iter()
            .filter(|l| l["type"] == "window" && l["window_ticks"] == 1000)
            .collect();
        assert!(windows.len() >= 2, "{law}: {} full windows", windows.len());
        let mean = |axis: usize| {
            windows
                .iter()
                .map(|w| w["axes"][axis]["hp_rms_u_mv"].as_f64().unwrap())
                .sum::<f64>()
                / windows.len() as f64
        };
        figures.push([mean(0), mean(1)]);
    }
    let (fsmc, smc) = (figures[0], figures[1]);
    for axis in 0..2 {
        assert!(
            smc[axis] >= 10.0 * fsmc[axis],
            "axis {}: live hp RMS u smc {} mV vs fsmc {} mV",
            axis + 1,
            smc[axis],
            fsmc[axis]
        );
    }
}

#[test]
fn a_recording_holds_every_channel_at_1_khz() {
    let _s = serial();
    let system = system("mon-rec");
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("run.mcap");
    let monitor = spawn_monitor(&system, &["--record", file.to_str().unwrap()]);
    let summary = launch(&system, "fsmc.toml", &[]);
    let lines = monitor_lines(monitor);
    let dropped = lines.last().unwrap()["totals"]["missing_ticks"]
        .as_u64()
        .unwrap();
    let bytes = std::fs::read(&file).unwrap();
    let mut ticks: std::collections::BTreeMap<String, Vec<u64>> = Default::default();
    let mut schemas = std::collections::BTreeMap::new();
    let mut state_times = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(m.channel.message_encoding, "json");
        schemas.insert(m.channel.topic.clone(), schema.name.clone());
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        if m.channel.topic == "/scara/joint_state" {
            state_times.push(m.log_time);
        }
        let key = if m.channel.topic.ends_with("health") {
            "seq"
        } else {
            "tick"
        };
        ticks
            .entry(m.channel.topic.clone())
            .or_default()
            .push(v[key].as_u64().unwrap());
    }
    for topic in [
        "/scara/joint_state",
        "/scara/command",
        "/scara/reference",
        "/scara/health",
    ] {
        assert!(ticks.contains_key(topic), "{topic} missing: {schemas:?}");
    }
    let n = summary["ticks"].as_u64().unwrap();
    for topic in ["/scara/joint_state", "/scara/command"] {
        let t = &ticks[topic];
        // 1 kHz without gaps beyond those counted: consecutive ticks, as many as the run had.
        let gaps: u64 = t.windows(2).map(|w| w[1] - w[0] - 1).sum();
        assert_eq!(gaps, dropped, "{topic}: gaps not counted");
        assert!(
            t.len() as u64 + dropped >= n,
            "{topic}: {} messages for {n} ticks",
            t.len()
        );
    }
    // The joint states' stamps are 1 ms apart on average: the recording is at 1 kHz.
    let span_ns = state_times.last().unwrap() - state_times.first().unwrap();
    let mean_ms = span_ns as f64 / 1e6 / (state_times.len() - 1) as f64;
    assert!(
        (mean_ms - 1.0).abs() < 0.05,
        "mean sample interval {mean_ms} ms"
    );
    let o = run(&[
        "report",
        file.to_str().unwrap(),
        "--out",
        dir.path().join("plots").to_str().unwrap(),
    ]);
    assert!(
        o.status.success(),
        "report reads recordings: {}",
        text(&o).1
    );
    // The run is labelled as `scara simulate` labels it: the stem of the user's file.
    let recorded = scara::recording::read_recording(&file).unwrap();
    assert_eq!(recorded.info.label, "fsmc");
}

#[test]
fn killing_and_restarting_the_monitor_leaves_the_loop_untouched() {
    let _s = serial();
    // Baseline: the same run with a monitor that stays.
    let base_sys = system("mon-base");
    let base = run(&["launch", "--system", &base_sys, "--cycles", "1", "--json"]);
    assert!(base.status.success());
    let base = json(&base);

    let system = system("mon-kill");
    let out = tempfile::tempdir().unwrap();
    let watcher = bus::Bus::join(&system, "test-watch").unwrap();
    let states = watcher
        .subscriber::<bus::messages::JointState>(4096)
        .unwrap();
    let launcher = scara()
        .args(["launch", "--system", &system, "--cycles", "1", "--json"])
        .args(["--out", out.path().to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let first =
        pid_of(&system, "monitor", Duration::from_secs(10)).expect("the launcher starts a monitor");
    std::thread::sleep(Duration::from_secs(2));
    kill(first, libc::SIGKILL);
    // The tick the kill landed at: the newest the set has published.
    let mut kill_tick = 0;
    while let Some(s) = states.receive().unwrap() {
        kill_tick = s.tick;
    }
    assert!(
        kill_tick > 1000,
        "the kill lands mid-run (tick {kill_tick})"
    );
    std::thread::sleep(Duration::from_millis(500));
    // A new monitor attaches to the running set and resumes.
    let second = scara()
        .args(["monitor", "--system", &system, "--json", "--duration", "2"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let lines = monitor_lines(second);
    let windows: Vec<_> = lines.iter().filter(|l| l["type"] == "window").collect();
    assert!(
        !windows.is_empty(),
        "the restarted monitor shows the live set"
    );
    assert!(
        windows.last().unwrap()["tick"].as_u64().unwrap() > 2500,
        "it resumed mid-run"
    );
    let o = launcher.wait_with_output().unwrap();
    assert!(
        o.status.success(),
        "the set runs on without its first monitor"
    );
    let killed = json(&o);
    assert_eq!(killed["outcome"], "completed");
    // The loop's figures: no worse than the floor allows, latency as without the kill.
    let floor = killed["floor"]["overruns"].as_u64().unwrap();
    assert!(
        killed["deadline_misses"].as_u64().unwrap()
            <= 2 * floor.max(base["deadline_misses"].as_u64().unwrap())
    );
    // Latency as without the kill: the same run's ticks from the kill through the restart
    // against the 1000 ticks before it (a baseline seconds away, not a whole run away: this VM's
    // host load changes from minute to minute — a separate baseline run failed a CI run here).
    let rows = csv_rows(&out.path().join("loop.csv"));
    let p50_of = |from: u64, to: u64| {
        let mut us: Vec<f64> = rows
            .iter()
            .filter(|r| r["answered"] == "1")
            .filter(|r| (from..to).contains(&r["tick"].parse::<u64>().unwrap()))
            .map(|r| {
                let sent: f64 = r["t_sent_ns"].parse().unwrap();
                let sample: f64 = r["t_sample_ns"].parse().unwrap();
                (sent - sample) / 1e3
            })
            .collect();
        assert!(us.len() > 500, "ticks {from}..{to}: {} answered", us.len());
        us.sort_by(f64::total_cmp);
        us[us.len() / 2]
    };
    let (base_p50, p50) = (
        p50_of(kill_tick - 1000, kill_tick),
        p50_of(kill_tick, kill_tick + 2500),
    );
    assert!(
        p50 < 1.5 * base_p50 + 10.0,
        "latency p50 {p50} µs from the kill through the restart vs {base_p50} µs before it"
    );
    assert_eq!(killed["lost"]["controller_states_missed"], 0);
}

/// `scara launch` on a terminal (under `script`, which gives it a pseudo-terminal): the monitor's
/// terminal UI, then the launcher's summary.
#[test]
fn on_a_terminal_the_metrics_print_once_and_the_alarms_reach_the_printed_log() {
    let _s = serial();
    let system = system("tty");
    let dir = tempfile::tempdir().unwrap();
    // A chattering threshold every run crosses, so that the monitor raises an alarm.
    let cfg = hand_config(dir.path(), &system, "[monitor]\nalarm_hp_rms_u_mv = 0.01\n");
    let command = format!(
        "{} launch {} --mode lockstep --cycles 1",
        env!("CARGO_BIN_EXE_scara"),
        cfg.display()
    );
    let o = std::process::Command::new("script")
        .args(["-q", "-e", "-c", &command, "/dev/null"])
        .stdin(Stdio::null())
        .output()
        .expect("`script` (util-linux) runs");
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    assert_eq!(
        out.matches("end-point error, final (mm)").count(),
        1,
        "one metrics table: {out}"
    );
    let log = out
        .lines()
        .find_map(|l| l.split("logs of this run: ").nth(1).map(str::trim))
        .unwrap_or_else(|| panic!("the log's path in {out}"));
    let log = std::fs::read_to_string(log).unwrap();
    assert!(
        log.lines()
            .any(|l| l.starts_with("[monitor]") && l.contains("ALARM")),
        "the monitor's alarm in the log: {log}"
    );
}
