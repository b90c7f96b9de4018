//! Issue 13, commissioning a new arm: `scara identify` on the simulated arm with a 2^20
//! counts/rev encoder recovers J and B of each axis within 3 % of the truth (diag M(q) at the
//! pose and the configured damping), and through the bridge and the device emulator within 5 %;
//! `--from` the recording fits the same file again; on the stand-in arm (`configs/new-arm.toml`)
//! the identified-and-designed controller tracks within 1.5× of the paper's nominal RMS error,
//! where the paper's unchanged gains do worse; `scara check` accepts what `design` writes.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::path::Path;
use std::process::Stdio;

use common::*;

/// The printed truth and estimate: rows `axis J truth error B truth error ...` of identify.
fn estimates(stdout: &str) -> Vec<[f64; 4]> {
    stdout
        .lines()
        .filter(|l| l.starts_with("  1 ") || l.starts_with("  2 "))
        .map(|l| {
            let f: Vec<f64> = l
                .split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect();
            // axis, J, J truth, J error, "%", B, B truth, ...
            [f[1], f[2], f[4], f[5]]
        })
        .collect()
}

/// The identified model a written layer holds.
fn identified(path: &Path) -> scara::config::SystemConfig {
    scara::config::load_for_check(path).unwrap().config
}

/// J and B of the written layer against the truth printed beside them, within `tol`.
fn assert_within(stdout: &str, layer: &Path, tol: f64) {
    let rows = estimates(stdout);
    assert_eq!(rows.len(), 2, "{stdout}");
    let model = identified(layer).controller.identified;
    for (i, [j, j_truth, b, b_truth]) in rows.into_iter().enumerate() {
        assert!(
            (model.inertia_kg_m2[i] / j - 1.0).abs() < 1e-4,
            "the file holds the estimate"
        );
        assert!((model.damping_kg_m2_s[i] / b - 1.0).abs() < 1e-4);
        let (ej, eb) = (j / j_truth - 1.0, b / b_truth - 1.0);
        assert!(
            ej.abs() < tol && eb.abs() < tol,
            "axis {}: J {ej:+.4}, B {eb:+.4}\n{stdout}",
            i + 1
        );
    }
}

/// The truth the test holds independently of the command's print: diag M(q) at the path's
/// start, from the plant's parameters.
fn truth_of(cfg_file: &Path) -> [f64; 4] {
    let cfg = scara::config::load(cfg_file, &Default::default())
        .unwrap()
        .config;
    let sim = cfg.plant.sim().unwrap();
    let p = plant_sim::parameters::DynamicParameters::from_config(sim, cfg.arm.link_lengths_m);
    let q0 = cfg.run_path().unwrap().initial_q_rad();
    let j = p.held_axis_inertia_kg_m2(q0);
    [j[0], sim.damping_kg_m2_s[0], j[1], sim.damping_kg_m2_s[1]]
}

/// `scara identify --config CONFIG --out OUT EXTRA...` to the end.
fn identify(config: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "identify",
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn identify_on_the_2_20_encoder_arm_within_3_percent_and_again_from_its_recording() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("id.toml");
    let system = system("identify");
    let real_arm = config("real-arm.toml");
    let o = identify(
        &real_arm,
        &out,
        &["--mode", "lockstep", "--system", &system],
    );
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stderr}");
    assert_within(&stdout, &out, 0.03);
    let t = truth_of(&real_arm);
    let printed = estimates(&stdout);
    for i in 0..2 {
        assert!(
            (printed[i][1] / t[2 * i] - 1.0).abs() < 1e-4,
            "the printed truth is diag M"
        );
        assert!((printed[i][3] / t[2 * i + 1] - 1.0).abs() < 1e-4);
    }
    assert!(dir.path().join("id-velocity.png").is_file());
    assert!(dir.path().join("id.mcap").is_file());
    let first = std::fs::read_to_string(&out).unwrap();
    assert!(first.contains("[controller.identified]"), "{first}");
    // Again from the recording: the same model.
    let mcap = dir.path().join("id.mcap");
    let o = identify(&real_arm, &out, &["--from", mcap.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o).1);
    let again = std::fs::read_to_string(&out).unwrap();
    let body = |s: &str| s.split("extends").nth(1).unwrap_or_default().to_owned();
    assert_eq!(body(&again), body(&first));
    // The layer loads as the arm's configuration with the new model over it.
    assert_eq!(identified(&out).plant, identified(&real_arm).plant);
}

#[test]
fn identify_refuses_a_sweep_that_leaves_its_travel_and_a_recording_that_is_no_excitation() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("identify-bad");
    let cfg = dir.path().join("tight.toml");
    std::fs::write(
        &cfg,
        format!(
            "extends = {:?}\n[identify]\ntravel_rad = [0.01, 0.5]\n",
            config("fsmc.toml").display().to_string()
        ),
    )
    .unwrap();
    let out = dir.path().join("id.toml");
    let o = identify(&cfg, &out, &["--mode", "lockstep", "--system", &system]);
    let stderr = text(&o).1;
    assert!(!o.status.success());
    assert!(stderr.contains("identify.travel_rad[0] = 0.01"), "{stderr}");
    assert!(!out.exists(), "nothing written");
    // A recording of a normal run is 3001 ticks: not the excitation of [identify].
    let mcap = dir.path().join("run.mcap");
    let o = run(&[
        "launch",
        config("fsmc.toml").to_str().unwrap(),
        "--mode",
        "lockstep",
        "--system",
        &system,
        "--record",
        mcap.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    let o = identify(
        &config("fsmc.toml"),
        &out,
        &["--from", mcap.to_str().unwrap()],
    );
    let stderr = text(&o).1;
    assert!(!o.status.success());
    assert!(
        stderr.contains("lacks") && stderr.contains("run.mcap"),
        "{stderr}"
    );
    assert!(!out.exists(), "nothing written");
}

#[test]
fn identify_through_the_bridge_and_the_device_emulator_within_5_percent() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("identify-bridge");
    let base = 43_000 + (std::process::id() % 1000) as u16 * 2;
    // A shorter sweep keeps the test's run to 13 s; the long answer window and link limits of
    // common::COMPARED_WITH_SIMULATE: the emulator is not a real-time board on this VM.
    let cfg = bridge_config_over(
        "real-arm-bridge.toml",
        dir.path(),
        &system,
        (base, base + 1),
        "[identify]\nsweep_s = 5.0\n",
        COMPARED_WITH_SIMULATE,
    );
    let mut device = scara()
        .args(["device-emulator", "--config", cfg.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let out = dir.path().join("id.toml");
    let o = identify(&cfg, &out, &[]);
    kill(device.id(), libc::SIGTERM);
    let _ = device.wait();
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("bridge plant"), "{stderr}");
    assert_within(&stdout, &out, 0.05);
}

/// RMS e of both axes of `scara simulate --json` on `file`.
fn rms_e(file: &Path) -> [f64; 2] {
    let o = run(&["simulate", "--config", file.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", text(&o).1);
    let m = json(&o);
    [0, 1].map(|i| m["axes"][i]["rms_e_mrad"].as_f64().unwrap())
}

#[test]
fn on_the_stand_in_arm_the_designed_controller_tracks_within_1_5_of_nominal_the_papers_does_not() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let system = system("commission");
    let (id, designed) = (dir.path().join("id.toml"), dir.path().join("designed.toml"));
    let new_arm = config("new-arm.toml");
    let o = identify(&new_arm, &id, &["--mode", "lockstep", "--system", &system]);
    assert!(o.status.success(), "{}", text(&o).1);
    // Its axis 2 comes out within 3 % too (B +2.9 %, J +0.9 %), but the acceptance holds the
    // stand-in to no bound: 5 % here, as through the bridge.
    assert_within(&text(&o).0, &id, 0.05);
    // The paper's gains on the new model break the existence conditions: check says so.
    let o = run(&["check", id.to_str().unwrap()]);
    assert!(!o.status.success(), "{}", text(&o).0);
    let o = run(&[
        "design",
        "--config",
        id.to_str().unwrap(),
        "--out",
        designed.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    let o = run(&["check", designed.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(text(&o).0.contains("every condition holds"));
    let nominal = rms_e(&config("fsmc.toml"));
    let unchanged = rms_e(&new_arm);
    let redesigned = rms_e(&designed);
    eprintln!(
        "RMS e (mrad): nominal {nominal:?}, stand-in with the paper's gains {unchanged:?}, identified and designed {redesigned:?}"
    );
    for i in 0..2 {
        assert!(
            redesigned[i] <= 1.5 * nominal[i],
            "axis {}: {redesigned:?} vs {nominal:?}",
            i + 1
        );
        assert!(
            unchanged[i] > 1.5 * nominal[i],
            "axis {}: the paper's gains do worse",
            i + 1
        );
    }
}
