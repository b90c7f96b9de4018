//! Issue acceptance 1 and 2: the paper's comparison reproduced offline.
//!
//! Nominal case, paper gains: the fuzzy-SMC's high-pass RMS of u is at most 1/10 of the
//! two-dead-zone SMC's on each axis, its RMS tracking error at most 2× the SMC's and below 2 mrad,
//! and both laws end within 0.1 mm. With a 4 kg payload and the same gains both still track
//! (RMS below 2 mrad) and the fuzzy-SMC keeps its high-pass u at least 5× below the SMC's.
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
