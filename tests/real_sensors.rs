//! Issue 10, acceptance 1: the chattering reduction survives a real encoder.
//!
//! `configs/real-arm.toml` (fuzzy-SMC, 2^20 counts/rev, 0.5 ms actuator lag, observer) against
//! `configs/real-arm-smc.toml` (the same under the two-dead-zone SMC): the fuzzy-SMC's high-pass
//! RMS u at least 10× below the SMC's on both axes, at an RMS tracking error at most 1.2× the
//! ideal-sensor fuzzy-SMC's (`fsmc.toml`, computed in the same test). The same with a 2^17
//! counts/rev encoder layered over both files. And the controls that make the claim mean
//! something: without the estimator the same sensor breaks it, and the files differ only in the
//! law.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use std::path::{Path, PathBuf};

use scara::config::{self, Overrides};
use scara::offline;

fn config_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs")
        .join(name)
}

fn run(path: &Path) -> monitor::RunMetrics {
    let loaded = config::load(path, &Overrides::default()).expect("config loads");
    offline::simulate(&loaded.config)
        .expect("simulation runs")
        .metrics
}

/// A layer file over `base` (a shipped config) with `extra` TOML.
fn layer(dir: &Path, name: &str, base: &str, extra: &str) -> PathBuf {
    let path = dir.join(name);
    let text = format!(
        "extends = {:?}\n{extra}\n",
        config_path(base).display().to_string()
    );
    std::fs::write(&path, text).unwrap();
    path
}

const COUNTS_2_17: &str = "[plant.sim.non_ideal]\nencoder_counts_per_rev = 131072\n\
                           [controller.estimator]\nencoder_counts_per_rev = 131072\n";

/// The claim of acceptance 1 for one sensor: 10× on both axes, RMS e ≤ 1.2× the ideal fsmc's.
fn assert_claim(sensor: &str, fsmc: &monitor::RunMetrics, smc: &monitor::RunMetrics) {
    let ideal = run(&config_path("fsmc.toml"));
    for axis in 0..2 {
        let (f, s, i) = (&fsmc.axes[axis], &smc.axes[axis], &ideal.axes[axis]);
        assert!(
            f.hp_rms_u_mv * 10.0 <= s.hp_rms_u_mv,
            "{sensor}, axis {}: fuzzy-SMC high-pass u {} mV is not 10× below the SMC's {} mV",
            axis + 1,
            f.hp_rms_u_mv,
            s.hp_rms_u_mv
        );
        assert!(
            f.rms_e_mrad <= 1.2 * i.rms_e_mrad,
            "{sensor}, axis {}: fuzzy-SMC RMS e {} mrad above 1.2× the ideal sensor's {} mrad",
            axis + 1,
            f.rms_e_mrad,
            i.rms_e_mrad
        );
        // The SMC really chatters (that the sensor is really on is the next test's control).
        assert!(
            s.s_sign_changes_per_s > 10.0,
            "{sensor}: the SMC does not switch"
        );
    }
}

#[test]
fn real_arm_fuzzy_smc_cuts_chattering_tenfold_on_a_2_20_encoder_at_ideal_tracking() {
    let fsmc = run(&config_path("real-arm.toml"));
    let smc = run(&config_path("real-arm-smc.toml"));
    assert_claim("2^20 counts/rev", &fsmc, &smc);
}

#[test]
fn real_arm_fuzzy_smc_cuts_chattering_tenfold_on_a_2_17_encoder_at_ideal_tracking() {
    let dir = tempfile::tempdir().unwrap();
    let fsmc = run(&layer(dir.path(), "f.toml", "real-arm.toml", COUNTS_2_17));
    let smc = run(&layer(
        dir.path(),
        "s.toml",
        "real-arm-smc.toml",
        COUNTS_2_17,
    ));
    assert_claim("2^17 counts/rev", &fsmc, &smc);
}

#[test]
fn without_the_estimator_the_same_sensor_breaks_the_claim() {
    let dir = tempfile::tempdir().unwrap();
    let none = "[controller.estimator]\nkind = \"none\"\n";
    let fsmc = run(&layer(dir.path(), "f.toml", "real-arm.toml", none));
    let smc = run(&layer(dir.path(), "s.toml", "real-arm-smc.toml", none));
    let broken = (0..2).any(|a| fsmc.axes[a].hp_rms_u_mv * 10.0 > smc.axes[a].hp_rms_u_mv);
    assert!(
        broken,
        "on the raw differenced encoder the fuzzy-SMC should chatter like the SMC: {:?} vs {:?}",
        fsmc.axes.map(|a| a.hp_rms_u_mv),
        smc.axes.map(|a| a.hp_rms_u_mv)
    );
}

#[test]
fn every_estimator_tracks_the_real_arm_under_both_laws() {
    let dir = tempfile::tempdir().unwrap();
    for kind in ["none", "filtered-difference", "observer", "differentiator"] {
        for base in ["real-arm.toml", "real-arm-smc.toml"] {
            let extra = format!("[controller.estimator]\nkind = \"{kind}\"\n");
            let m = run(&layer(dir.path(), &format!("{kind}-{base}"), base, &extra));
            for axis in &m.axes {
                assert!(
                    axis.rms_e_mrad < 2.0 && axis.hp_rms_u_mv.is_finite(),
                    "{kind} on {base}: RMS e {} mrad",
                    axis.rms_e_mrad
                );
            }
        }
    }
}

#[test]
fn the_real_arm_files_differ_only_in_the_law() {
    let table = |name: &str| {
        let loaded = config::load(&config_path(name), &Overrides::default()).unwrap();
        let mut t: toml::Table = toml::from_str(&loaded.effective_toml()).unwrap();
        let controller = t.get_mut("controller").unwrap().as_table_mut().unwrap();
        let law = controller.remove("law").unwrap();
        (t, law)
    };
    let (fsmc, fsmc_law) = table("real-arm.toml");
    let (smc, smc_law) = table("real-arm-smc.toml");
    assert_eq!(fsmc, smc);
    assert_eq!(fsmc_law.as_str(), Some("fsmc"));
    assert_eq!(smc_law.as_str(), Some("smc-two-dead-zones"));
}

/// Issue 10, acceptance 4, on the real arm: the trace of `base` with `sim_keys` in `[plant.sim]`.
fn run_disturbed(dir: &Path, base: &str, sim_keys: &str) -> scara::offline::OfflineRun {
    let path = layer(
        dir,
        &format!("d-{base}"),
        base,
        &format!("[plant.sim]\n{sim_keys}\n"),
    );
    let loaded = config::load(&path, &Overrides::default()).unwrap();
    offline::simulate(&loaded.config).unwrap()
}

/// For each axis: the first and one past the last tick outside every dead zone, if any.
fn excursions(run: &scara::offline::OfflineRun) -> [Option<(usize, usize)>; 2] {
    [0, 1].map(|axis| {
        let records = &run.trace.records;
        let first = records.iter().position(|r| !r.in_dead_zone[axis])?;
        let last = records.iter().rposition(|r| !r.in_dead_zone[axis])?;
        Some((first, last + 1))
    })
}

/// No NaN and no voltage beyond the controller's clamp (itself within the arm's u_max).
fn assert_sane(what: &str, run: &scara::offline::OfflineRun) {
    for r in &run.trace.records {
        for u in r.u_v {
            assert!(
                u.is_finite() && u.abs() <= 10.0,
                "{what}: u = {u} at tick {}",
                r.tick
            );
        }
        assert!(r.e_rad.iter().all(|e| e.is_finite()), "{what}: NaN error");
    }
}

#[test]
fn on_the_real_arm_an_offset_start_leaves_the_zones_and_both_laws_return_latching_the_hierarchy() {
    use controller::Region;
    let dir = tempfile::tempdir().unwrap();
    for base in ["real-arm.toml", "real-arm-smc.toml"] {
        let run = run_disturbed(dir.path(), base, "initial_offset_rad = [0.02, 0.02]");
        assert_sane(base, &run);
        for (axis, ex) in excursions(&run).iter().enumerate() {
            let (first, back) = ex.unwrap_or_else(|| panic!("{base} axis {}: never out", axis + 1));
            assert_eq!(first, 0, "{base}: the offset starts outside");
            // Back within 0.1 s and in a zone for the rest of the run.
            assert!(
                back < 100,
                "{base} axis {}: back only at tick {back}",
                axis + 1
            );
        }
        // The hierarchy held axis 2 proportional at first, then latched it to sliding.
        let records = &run.trace.records;
        assert_eq!(records[0].region[1], Region::Proportional as u8, "{base}");
        let slides = records
            .iter()
            .position(|r| r.region[1] != Region::Proportional as u8)
            .unwrap();
        assert!(
            records[slides..]
                .iter()
                .all(|r| r.region[1] != Region::Proportional as u8),
            "{base}: the hierarchy let go"
        );
    }
}

#[test]
fn on_the_real_arm_a_payload_pickup_is_ridden_out_or_left_and_reentered() {
    let dir = tempfile::tempdir().unwrap();
    for base in ["real-arm.toml", "real-arm-smc.toml"] {
        // 4 kg at 1 s (mid-move, no reference acceleration): neither law leaves its zones.
        let run = run_disturbed(dir.path(), base, "payload_step = { at_s = 1.0, kg = 4.0 }");
        assert_sane(base, &run);
        assert_eq!(excursions(&run), [None, None], "{base}: 4 kg at 1 s");
        // 20 kg at 0.3 s (accelerating): axis 2 leaves and is back before the move ends.
        let run = run_disturbed(dir.path(), base, "payload_step = { at_s = 0.3, kg = 20.0 }");
        assert_sane(base, &run);
        let (first, back) = excursions(&run)[1].unwrap_or_else(|| panic!("{base}: 20 kg"));
        assert!(first >= 300, "{base}: out before the pickup, at {first}");
        assert!(
            back < run.trace.move_end_tick as usize,
            "{base}: back at {back}"
        );
    }
}

#[test]
fn scara_check_shows_what_the_estimator_does_with_the_sensor() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_scara"))
        .args(["check", config_path("real-arm.toml").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("observer on a 1048576 counts/rev encoder"),
        "{text}"
    );
    for axis in ["axis 1: poles ", "axis 2: poles "] {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(axis))
            .unwrap();
        let first: f64 = line.trim_start()[axis.len()..]
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(first > 1.0 && first < 500.0, "{line}");
        assert!(line.contains("mrad/s"), "{line}");
    }
    let dir = tempfile::tempdir().unwrap();
    let fd = layer(
        dir.path(),
        "fd.toml",
        "real-arm.toml",
        "[controller.estimator]\nkind = \"filtered-difference\"\n",
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_scara"))
        .args(["check", fd.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("velocity delay 1.644 ms"), "{text}");
}
