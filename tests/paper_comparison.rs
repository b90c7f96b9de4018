//! Issue acceptance 1 and 2: the paper's comparison reproduced offline.
//!
//! Nominal case, paper gains: the fuzzy-SMC's high-pass RMS of u is at most 1/10 of the
//! two-dead-zone SMC's on each axis, its RMS tracking error at most 2× the SMC's and below 2 mrad,
//! and both laws end within 0.1 mm. With a 4 kg payload and the same gains both still track
//! (RMS below 2 mrad) and the fuzzy-SMC keeps its high-pass u at least 5× below the SMC's.
//!
//! Issue 10, leaving the dead zones: the offline shell starts the arm at
//! `plant.sim.initial_offset_rad` off the path (both laws leave their zones, the hierarchy holds
//! axis 2 proportional and then latches, both return within 0.1 s), and switches to the loaded
//! arm at `plant.sim.payload_step`'s tick (identical before it, different after).
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use std::path::{Path, PathBuf};

use scara::config::{self, Overrides};
use scara::offline;

fn config_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs")
        .join(name)
}

fn run(name: &str, payload_kg: Option<f64>) -> monitor::RunMetrics {
    let loaded = config::load(
        &config_path(name),
        &Overrides {
            payload_kg,
            ..Overrides::default()
        },
    )
    .expect("config loads");
    offline::simulate(&loaded.config)
        .expect("simulation runs")
        .metrics
}

#[test]
fn nominal_fuzzy_smc_cuts_chattering_tenfold_and_tracks_as_well() {
    let fsmc = run("fsmc.toml", None);
    let smc = run("smc-two-dead-zones.toml", None);
    for axis in 0..2 {
        let (f, s) = (&fsmc.axes[axis], &smc.axes[axis]);
        assert!(
            f.hp_rms_u_mv <= s.hp_rms_u_mv / 10.0,
            "axis {}: fuzzy-SMC high-pass u {} mV is not 10× below the SMC's {} mV",
            axis + 1,
            f.hp_rms_u_mv,
            s.hp_rms_u_mv
        );
        assert!(
            f.rms_e_mrad <= 2.0 * s.rms_e_mrad,
            "axis {}: fuzzy-SMC RMS error {} mrad exceeds 2× the SMC's {} mrad",
            axis + 1,
            f.rms_e_mrad,
            s.rms_e_mrad
        );
        assert!(
            f.rms_e_mrad < 2.0,
            "axis {}: fuzzy-SMC RMS error {} mrad",
            axis + 1,
            f.rms_e_mrad
        );
        // The comparison is only meaningful if the SMC really chatters and the run really moves.
        assert!(s.hp_rms_u_mv > 0.0 && s.s_sign_changes_per_s > 0.0);
    }
    for (law, m) in [("fsmc", &fsmc), ("smc", &smc)] {
        assert!(
            m.end_error_mm_final < 0.1,
            "{law}: final end-point error {} mm",
            m.end_error_mm_final
        );
    }
}

#[test]
fn four_kilogram_payload_both_track_and_fuzzy_smc_stays_five_times_smoother() {
    let fsmc = run("fsmc.toml", Some(4.0));
    let smc = run("smc-two-dead-zones.toml", Some(4.0));
    for axis in 0..2 {
        let (f, s) = (&fsmc.axes[axis], &smc.axes[axis]);
        assert!(
            f.rms_e_mrad < 2.0,
            "axis {}: fsmc RMS e {} mrad",
            axis + 1,
            f.rms_e_mrad
        );
        assert!(
            s.rms_e_mrad < 2.0,
            "axis {}: smc RMS e {} mrad",
            axis + 1,
            s.rms_e_mrad
        );
        assert!(
            f.hp_rms_u_mv * 5.0 <= s.hp_rms_u_mv,
            "axis {}: fsmc high-pass u {} mV not 5× below smc {} mV",
            axis + 1,
            f.hp_rms_u_mv,
            s.hp_rms_u_mv
        );
    }
    // The payload must actually change the plant: the same law tracks differently with it.
    let nominal = run("fsmc.toml", None);
    assert_ne!(nominal.axes[0].rms_e_mrad, fsmc.axes[0].rms_e_mrad);
}

#[test]
fn offline_runs_are_deterministic() {
    let a = run("fsmc.toml", None);
    let b = run("fsmc.toml", None);
    assert_eq!(a, b);
}

/// The shipped `name` with `sim_keys` layered over its `[plant.sim]`, run offline.
fn run_disturbed(name: &str, sim_keys: &str) -> offline::OfflineRun {
    let dir = tempfile::tempdir().unwrap();
    let layer = dir.path().join("layer.toml");
    let text = format!(
        "extends = \"{}\"\n[plant.sim]\n{sim_keys}\n",
        config_path(name).display()
    );
    std::fs::write(&layer, text).unwrap();
    let loaded = config::load(&layer, &Overrides::default()).expect("layer loads");
    offline::simulate(&loaded.config).expect("simulation runs")
}

/// The nominal offline run of `name`.
fn run_nominal(name: &str) -> offline::OfflineRun {
    let loaded = config::load(&config_path(name), &Overrides::default()).unwrap();
    offline::simulate(&loaded.config).unwrap()
}

#[test]
fn an_offset_start_leaves_the_dead_zones_and_both_laws_return() {
    use controller::Region;
    for name in ["fsmc.toml", "smc-two-dead-zones.toml"] {
        let run = run_disturbed(name, "initial_offset_rad = [0.02, 0.02]");
        let records = &run.trace.records;
        // The offline shell starts the arm at the plan's start plus the offset, at rest.
        let first = &records[0];
        for axis in 0..2 {
            assert_eq!(first.q_rad[axis], first.q_ref_rad[axis] + 0.02, "{name}");
            assert_eq!(first.qd_rad_s[axis], 0.0, "{name}");
        }
        // s1 = c e1 = 0.08 > the hierarchy's entry 0.05: axis 1 outside its zones, axis 2 held
        // proportional until axis 1 nears its line, then sliding for good (latched).
        assert_eq!(
            first.region,
            [Region::Outside as u8, Region::Proportional as u8]
        );
        for axis in 0..2 {
            let last_out = records
                .iter()
                .rposition(|r| !r.in_dead_zone[axis])
                .expect("the offset start is outside the zone");
            assert!(
                last_out < 100,
                "{name} axis {}: still outside its dead zones at tick {last_out}",
                axis + 1
            );
        }
        let left_proportional = records
            .iter()
            .position(|r| r.region[1] != Region::Proportional as u8)
            .unwrap();
        assert!(
            records[left_proportional..]
                .iter()
                .all(|r| r.region[1] != Region::Proportional as u8),
            "{name}: the hierarchy's switch must latch"
        );
        assert!(
            records
                .iter()
                .all(|r| r.u_v.iter().all(|u| u.is_finite() && u.abs() <= 10.0)),
            "{name}"
        );
        assert!(run.metrics.end_error_mm_final < 0.1, "{name}");
    }
}

#[test]
fn a_payload_step_changes_the_run_from_its_tick_on() {
    let nominal = run_nominal("fsmc.toml");
    let stepped = run_disturbed("fsmc.toml", "payload_step = { at_s = 1.0, kg = 4.0 }");
    let (a, b) = (&nominal.trace.records, &stepped.trace.records);
    assert_eq!(a.len(), b.len());
    // The plant integrates the interval from tick 1000 on with the payload: samples 0..=1000
    // are the nominal run's, bit for bit, and the arm moves differently from 1001 on.
    assert_eq!(a[..=1000], b[..=1000]);
    assert_ne!(a[1001].q_rad, b[1001].q_rad);
    assert_ne!(nominal.metrics, stepped.metrics);
}
