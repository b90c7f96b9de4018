//! Issue 10, acceptance 2: the real arm through the hardware bridge. `configs/real-arm-bridge.toml`
//! is `configs/real-arm.toml` with only `[plant]` changed, its calibration the same 2^20
//! counts/rev sensor; against the device emulator (which reports counts and a velocity differenced
//! from them, as a board does) the set's high-pass u and RMS e are within 10 % of `simulate` on
//! `real-arm.toml`, both axes.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::process::Stdio;

use common::*;

#[test]
fn the_real_arm_bridge_config_is_the_real_arm_with_the_same_sensor_behind_the_bridge() {
    let load = |n: &str| {
        scara::config::load(&config(n), &Default::default())
            .unwrap()
            .config
    };
    let (sim, bridge) = (load("real-arm.toml"), load("real-arm-bridge.toml"));
    let mut without_plant = bridge.clone();
    without_plant.plant = sim.plant.clone();
    assert_eq!(without_plant, sim, "nothing but [plant] differs");
    let b = bridge.plant.bridge().unwrap();
    let counts = sim.plant.sim().unwrap().non_ideal.encoder_counts_per_rev;
    assert_eq!(
        bridge.plant.sim().unwrap().non_ideal,
        sim.plant.sim().unwrap().non_ideal,
        "the emulator runs the same sensor"
    );
    for axis in [&b.axis1, &b.axis2] {
        assert_eq!(
            f64::from(axis.counts_per_rev) * axis.gear_ratio,
            f64::from(counts),
            "the calibration is the plant's encoder"
        );
    }
    assert_eq!(bridge.controller.estimator.encoder_counts_per_rev, counts);
}

#[test]
fn through_the_bridge_the_real_arm_chatters_and_tracks_as_simulated() {
    let _s = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("ra-bridge");
    let base = 41_000 + (std::process::id() % 2000) as u16 * 2;
    // Stall-tolerant link limits, as tests/bridge.rs explains: the emulator is not a real-time
    // board on this VM.
    let cfg = bridge_config_over(
        "real-arm-bridge.toml",
        dir.path(),
        &system,
        (base, base + 1),
        "",
        "max_consecutive_losses = 200\n[plant.bridge.emulator]\nwatchdog_ticks = 200\n",
    );
    let mut device = scara()
        .args(["device-emulator", "--config", cfg.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let o = run(&["launch", cfg.to_str().unwrap(), "--json", "--no-monitor"]);
    kill(device.id(), libc::SIGTERM);
    let _ = device.wait();
    assert!(o.status.success(), "{}", text(&o).1);
    let live = json(&o);
    let offline = json(&run(&[
        "simulate",
        "--config",
        config("real-arm.toml").to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(live["outcome"], "completed");
    assert_eq!(live["ticks"], 3001);
    for axis in 0..2 {
        for key in ["rms_e_mrad", "hp_rms_u_mv"] {
            let (l, s) = (
                live["axes"][axis][key].as_f64().unwrap(),
                offline["axes"][axis][key].as_f64().unwrap(),
            );
            assert!(
                (l - s).abs() <= 0.10 * s,
                "axis {} {key}: bridge {l} vs simulated {s}",
                axis + 1
            );
        }
    }
}
