//! Bad input gets a clear error naming the file, the key and the rule broken.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use std::path::{Path, PathBuf};

use scara::config::{self, ConfigError, Overrides};

fn configs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("configs")
}

/// Writes `text` as `name` in a temporary directory next to copies of the shipped configs, so
/// that `extends = "fsmc.toml"` resolves.
fn with_config(name: &str, text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("temp dir");
    for entry in std::fs::read_dir(configs_dir()).expect("configs dir") {
        let entry = entry.expect("entry");
        std::fs::copy(entry.path(), dir.path().join(entry.file_name())).expect("copy");
    }
    let path = dir.path().join(name);
    std::fs::write(&path, text).expect("write");
    (dir, path)
}

fn load_err(text: &str) -> (ConfigError, PathBuf, tempfile::TempDir) {
    let (dir, path) = with_config("case.toml", text);
    let err = config::load(&path, &Overrides::default()).expect_err("must be rejected");
    (err, path, dir)
}

#[test]
fn every_shipped_config_loads() {
    for name in ["fsmc.toml", "smc-two-dead-zones.toml", "pd.toml"] {
        let loaded = config::load(&configs_dir().join(name), &Overrides::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            loaded.layers.files.len(),
            2,
            "{name} extends paper-common.toml"
        );
    }
    let embedded = config::load_embedded_default(&Overrides::default()).expect("embedded default");
    let on_disk = config::load(&configs_dir().join("fsmc.toml"), &Overrides::default()).unwrap();
    assert_eq!(
        embedded.config, on_disk.config,
        "the embedded default is configs/fsmc.toml"
    );
}

#[test]
fn the_law_comparison_differs_only_in_the_law() {
    let load = |n: &str| config::load(&configs_dir().join(n), &Overrides::default()).unwrap();
    let (mut a, b) = (
        load("fsmc.toml").config,
        load("smc-two-dead-zones.toml").config,
    );
    assert_ne!(a.controller.law, b.controller.law);
    a.controller.law = b.controller.law;
    assert_eq!(a, b);
}

#[test]
fn unknown_key_names_file_and_key() {
    let (err, path, _d) =
        load_err("extends = 'fsmc.toml'\n[controller.axis1.sliding]\nc_per_sec = 4.0\n");
    let msg = err.to_string();
    assert_eq!(err.file(), path, "{msg}");
    assert_eq!(
        err.key(),
        Some("controller.axis1.sliding.c_per_sec"),
        "{msg}"
    );
    assert!(msg.contains("not a known key"), "{msg}");
}

#[test]
fn wrong_type_names_file_and_key() {
    let (err, path, _d) = load_err("extends = 'fsmc.toml'\n[plant.sim]\nsubsteps = 'ten'\n");
    assert_eq!(err.file(), path);
    assert_eq!(err.key(), Some("plant.sim.substeps"), "{err}");
}

#[test]
fn broken_rule_names_the_file_that_set_the_value() {
    let (err, path, _d) =
        load_err("extends = 'fsmc.toml'\n[controller.axis2.sliding]\nc_per_s = -4.0\n");
    assert_eq!(err.file(), path, "{err}");
    assert_eq!(err.key(), Some("controller.axis2.sliding.c_per_s"), "{err}");
    assert!(
        err.to_string().contains("-4"),
        "the rule quotes the value: {err}"
    );
}

#[test]
fn a_value_inherited_from_the_base_is_blamed_on_the_base() {
    // The case file only selects the law; the bad value sits in the base it extends.
    let (dir, _) = with_config("unused.toml", "");
    let base = dir.path().join("paper-common.toml");
    let text = std::fs::read_to_string(&base)
        .unwrap()
        .replace("u_max_v = 10.0", "u_max_v = -1.0");
    std::fs::write(&base, text).unwrap();
    let err = config::load(&dir.path().join("fsmc.toml"), &Overrides::default()).unwrap_err();
    assert_eq!(err.file(), base, "{err}");
    assert_eq!(err.key(), Some("plant.sim.u_max_v"), "{err}");
}

#[test]
fn missing_law_is_reported() {
    let (err, _p, _d) = load_err("extends = 'paper-common.toml'\n");
    assert_eq!(err.key(), Some("controller.law"), "{err}");
    assert!(err.to_string().contains("missing"), "{err}");
}

#[test]
fn syntax_error_names_the_line() {
    let (err, path, _d) = load_err("extends = 'fsmc.toml'\n[controller\nlaw = 'pd'\n");
    match err {
        ConfigError::Syntax { file, line, .. } => {
            assert_eq!(file, path);
            assert_eq!(line, 2);
        }
        other => panic!("expected a syntax error, got {other}"),
    }
}

#[test]
fn a_path_outside_the_workspace_is_rejected_with_the_key() {
    let (err, path, _d) = load_err("extends = 'fsmc.toml'\n[planner]\nend_xy_m = [0.9, -0.15]\n");
    assert_eq!(err.file(), path, "{err}");
    assert!(
        err.key().is_some_and(|k| k.starts_with("planner.")),
        "{err}"
    );
}

#[test]
fn payload_override_is_applied_and_validated() {
    let loaded = config::load(
        &configs_dir().join("fsmc.toml"),
        &Overrides {
            payload_kg: Some(4.0),
            ..Overrides::default()
        },
    )
    .unwrap();
    assert_eq!(loaded.config.plant.sim.as_ref().unwrap().payload_kg, 4.0);
    let err = config::load(
        &configs_dir().join("fsmc.toml"),
        &Overrides {
            payload_kg: Some(-1.0),
            ..Overrides::default()
        },
    )
    .unwrap_err();
    assert_eq!(err.key(), Some("plant.sim.payload_kg"), "{err}");
    assert_eq!(err.file(), Path::new("--payload-kg"), "{err}");
}

#[test]
fn system_and_mode_overrides_are_applied_and_validated() {
    let loaded = config::load(
        &configs_dir().join("fsmc.toml"),
        &Overrides {
            system_name: Some("side-b".into()),
            mode: Some(bus::Mode::Lockstep),
            ..Overrides::default()
        },
    )
    .unwrap();
    assert_eq!(loaded.config.system.name, "side-b");
    assert_eq!(loaded.config.runtime.mode, bus::Mode::Lockstep);
    let err = config::load(
        &configs_dir().join("fsmc.toml"),
        &Overrides {
            system_name: Some("no spaces/allowed".into()),
            ..Overrides::default()
        },
    )
    .unwrap_err();
    assert_eq!(err.key(), Some("system.name"), "{err}");
    assert_eq!(err.file(), Path::new("--system"), "{err}");
}

#[test]
fn estimator_settings_are_checked_with_file_key_and_rule() {
    for (extra, key, rule) in [
        (
            "kind = \"kalman\"",
            "controller.estimator.kind",
            "unknown variant",
        ),
        (
            "kind = \"observer\"",
            "controller.estimator.encoder_counts_per_rev",
            "the observer needs to know the sensor",
        ),
        (
            "encoder_counts_per_rev = 10",
            "controller.estimator.encoder_counts_per_rev",
            "64",
        ),
        (
            "cutoff_hz = 500.0",
            "controller.estimator.cutoff_hz",
            "Nyquist",
        ),
        (
            "cutoff_hz = 0.0",
            "controller.estimator.cutoff_hz",
            "Nyquist",
        ),
        (
            "disturbance_walk_nm_per_sqrt_s = [0.01, -1.0]",
            "controller.estimator.disturbance_walk_nm_per_sqrt_s[1]",
            "",
        ),
        (
            "lipschitz_rad_s3 = [0.0, 1.0]",
            "controller.estimator.lipschitz_rad_s3[0]",
            "",
        ),
        (
            "command_delay_ticks = 9",
            "controller.estimator.command_delay_ticks",
            "4",
        ),
        (
            "noise_q_rad = -1e-6",
            "controller.estimator.noise_q_rad",
            "",
        ),
        ("gain = 3.0", "controller.estimator.gain", "not a known key"),
    ] {
        let (err, path, _d) = load_err(&format!(
            "extends = 'fsmc.toml'\n[controller.estimator]\n{extra}\n"
        ));
        assert_eq!(err.file(), path, "{extra}: {err}");
        assert_eq!(err.key(), Some(key), "{extra}: {err}");
        assert!(err.to_string().contains(rule), "{extra}: {err}");
    }
}

#[test]
fn the_real_arm_configs_load_with_their_sensor_and_estimator() {
    for name in ["real-arm.toml", "real-arm-smc.toml"] {
        let loaded = config::load(&configs_dir().join(name), &Overrides::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let c = &loaded.config;
        let sim = c.plant.sim().unwrap();
        assert_eq!(sim.non_ideal.encoder_counts_per_rev, 1 << 20, "{name}");
        assert_eq!(sim.non_ideal.actuator_lag_s, 0.0005, "{name}");
        assert_eq!(
            c.controller.estimator.encoder_counts_per_rev,
            1 << 20,
            "{name}"
        );
        assert_eq!(
            c.controller.estimator.kind,
            controller::EstimatorKind::Observer,
            "{name}"
        );
    }
}

#[test]
fn the_plant_disturbances_are_off_in_the_shipped_configs_and_load_from_a_layer() {
    for name in ["fsmc.toml", "smc-two-dead-zones.toml", "pd.toml"] {
        let loaded = config::load(&configs_dir().join(name), &Overrides::default()).unwrap();
        let sim = loaded.config.plant.sim.as_ref().unwrap();
        assert_eq!(sim.initial_offset_rad, [0.0, 0.0], "{name}");
        assert_eq!(sim.payload_step, None, "{name}");
    }
    let (_d, path) = with_config(
        "case.toml",
        "extends = 'fsmc.toml'\n[plant.sim]\ninitial_offset_rad = [0.02, -0.01]\n\
         payload_step = { at_s = 1.0, kg = 4.0 }\n",
    );
    let loaded = config::load(&path, &Overrides::default()).unwrap();
    let sim = loaded.config.plant.sim.as_ref().unwrap();
    assert_eq!(sim.initial_offset_rad, [0.02, -0.01]);
    assert_eq!(
        sim.payload_step,
        Some(plant_sim::PayloadStep { at_s: 1.0, kg: 4.0 })
    );
}

#[test]
fn bad_plant_disturbances_name_file_key_and_rule() {
    let cases = [
        (
            "initial_offset_rad = [0.02, 0.6]",
            "plant.sim.initial_offset_rad[1]",
            "must lie in [-0.5, 0.5] (got 0.6)",
        ),
        (
            "initial_offset_rad = [-0.51, 0.0]",
            "plant.sim.initial_offset_rad[0]",
            "must lie in [-0.5, 0.5] (got -0.51)",
        ),
        (
            "initial_offset_rad = [0.02]",
            "plant.sim.initial_offset_rad",
            "invalid length 1, expected an array of length 2",
        ),
        (
            "payload_step = { at_s = -1.0, kg = 4.0 }",
            "plant.sim.payload_step.at_s",
            "must lie in [0, 604800] (got -1)",
        ),
        (
            "payload_step = { at_s = 1.0, kg = 0.0 }",
            "plant.sim.payload_step.kg",
            "must be positive (got 0)",
        ),
        (
            "payload_step = { at_s = 1.0, kg = -4.0 }",
            "plant.sim.payload_step.kg",
            "must be positive (got -4)",
        ),
        (
            "payload_kg = 60.0\npayload_step = { at_s = 1.0, kg = 50.0 }",
            "plant.sim.payload_step.kg",
            "with payload_kg = 60 the tip would carry 110 kg, more than 100 kg (got 50)",
        ),
        (
            "payload_step = { at_s = 1.0, kg = 4.0, axis = 2 }",
            "plant.sim.payload_step.axis",
            "is not a known key",
        ),
        (
            "payload_step = { at_s = 1.0 }",
            "plant.sim.payload_step.kg",
            "is required but missing",
        ),
        (
            "payload_step = 4.0",
            "plant.sim.payload_step",
            "expected struct PayloadStep",
        ),
    ];
    for (body, key, rule) in cases {
        let (err, path, _d) = load_err(&format!("extends = 'fsmc.toml'\n[plant.sim]\n{body}\n"));
        let msg = err.to_string();
        assert_eq!(err.file(), path, "{body}: {msg}");
        assert_eq!(err.key(), Some(key), "{body}: {msg}");
        assert!(msg.contains(rule), "{body}: {msg}");
    }
}

/// A `[job]` is checked whole when the configuration loads: a point out of reach names the
/// file, `job.segment` and the segment; a speed above the arm's limit names `job.max_speed_m_s`.
#[test]
fn a_job_that_the_arm_cannot_follow_is_rejected_naming_the_segment() {
    let tour = std::fs::read_to_string(configs_dir().join("job-tour.toml")).unwrap();
    let (err, path, _d) = load_err(&tour.replace("to_m = [0.450, 0.200]", "to_m = [0.700, 0.200]"));
    let msg = err.to_string();
    assert_eq!(err.file(), path, "{msg}");
    assert_eq!(err.key(), Some("job.segment"), "{msg}");
    assert!(msg.contains("segment 8 (line)"), "{msg}");
    let (err, _p, _d) = load_err(&tour.replace("max_speed_m_s = 0.2 ", "max_speed_m_s = 0.5 "));
    assert_eq!(err.key(), Some("job.max_speed_m_s"), "{err}");
    assert!(
        err.to_string().contains("[arm] max_tip_speed_m_s = 0.3"),
        "{err}"
    );
}
