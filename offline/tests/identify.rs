//! Identification on the simulated arm, in one process: the excitation of `[identify]` and the
//! fit recover the linearised J and B of each axis (diag M(q) at the pose, and the configured
//! damping), with the truth from the plant's own parameters.

use std::path::Path;

use identification::{FitOptions, Recorded};
use plant_sim::parameters::DynamicParameters;
use system_config::{Overrides, SystemConfig};

fn config(file: &str) -> SystemConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .join(file);
    system_config::load(&path, &Overrides::default())
        .unwrap_or_else(|e| panic!("{file}: {e}"))
        .config
}

/// (J, B) truth per axis at the record's pose.
fn truth(cfg: &SystemConfig, q0: [f64; 2]) -> [[f64; 2]; 2] {
    let sim = cfg.plant.sim().expect("a simulated arm");
    let p = DynamicParameters::from_config(sim, cfg.arm.link_lengths_m);
    let j = p.held_axis_inertia_kg_m2(nalgebra::Vector2::from(q0));
    [
        [j[0], sim.damping_kg_m2_s[0]],
        [j[1], sim.damping_kg_m2_s[1]],
    ]
}

fn identify(cfg: &SystemConfig) -> ([identification::AxisFit; 2], [[f64; 2]; 2]) {
    let rec = offline::excite::excite(cfg).expect("excitation runs");
    assert_eq!(
        rec.cut,
        [false, false],
        "the default sweep stays within its travel"
    );
    let fits = identification::fit(
        &Recorded {
            period_s: rec.period_s,
            q_rad: &rec.q_rad,
            u_v: &rec.u_v,
        },
        &rec.schedule,
        &FitOptions {
            lowpass_hz: cfg.identify.lowpass_hz,
            max_delay_ticks: cfg.identify.max_delay_ticks,
            travel_rad: cfg.identify.travel_rad,
            gain_nm_per_v: cfg.controller.identified.gain_nm_per_v,
        },
    )
    .expect("the fit succeeds");
    (fits, truth(cfg, rec.q_rad[0]))
}

#[test]
fn the_2_20_encoder_arm_is_identified_within_3_percent() {
    let cfg = config("real-arm.toml");
    assert_eq!(
        cfg.plant
            .sim()
            .expect("sim")
            .non_ideal
            .encoder_counts_per_rev,
        1 << 20
    );
    let (fits, truth) = identify(&cfg);
    for (i, f) in fits.iter().enumerate() {
        let [j, b] = truth[i];
        let ej = f.inertia_kg_m2 / j - 1.0;
        let eb = f.damping_kg_m2_s / b - 1.0;
        eprintln!(
            "axis {}: J {:.5} (truth {j:.5}, {:+.2} %), B {:.4} (truth {b:.4}, {:+.2} %), Fc {:?}, delay {} ticks, R² {:.5}, velocity fit {:.1} %",
            i + 1,
            f.inertia_kg_m2,
            100.0 * ej,
            f.damping_kg_m2_s,
            100.0 * eb,
            f.coulomb_nm,
            f.delay_ticks,
            f.r_squared,
            f.velocity_fit_pct
        );
        assert!(
            ej.abs() < 0.03,
            "axis {}: J off by {:.2} %",
            i + 1,
            100.0 * ej
        );
        assert!(
            eb.abs() < 0.03,
            "axis {}: B off by {:.2} %",
            i + 1,
            100.0 * eb
        );
    }
}
