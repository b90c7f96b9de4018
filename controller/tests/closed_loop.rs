//! Closed-loop sanity of the laws on the identified linear model itself (Eq. 1 with Coulomb
//! friction as the disturbance F), decoupled per axis, with the loop's one tick of transport delay.
//!
//! This is not the nonlinear arm of `plant-sim`; it checks what the controller alone can promise:
//! the signs make every law converge and track, and the fuzzy-SMC chatters less than the
//! two-dead-zone SMC (the paper's claim) on the model the gains were designed on.

mod common;

use common::paper_config;
use controller::{Controller, JointReference, JointState, Law, Region};
use nalgebra::Vector2;

const PERIOD_S: f64 = 0.001;
const SUBSTEPS: usize = 10;
const MOVE_S: f64 = 2.0;
const RUN_S: f64 = 3.0;
/// Coulomb friction of the simulated arm (`[plant.sim] coulomb_nm`) and its smoothing velocity.
const COULOMB_NM: [f64; 2] = [0.20, 0.05];
const COULOMB_SMOOTHING_RAD_S: f64 = 0.01;

/// A quintic rest-to-rest move from `q0` to `q1` over `MOVE_S`, then hold.
fn reference(t_s: f64) -> JointReference {
    let (q0, q1) = (Vector2::new(-0.410, 1.714), Vector2::new(-1.127, 1.823));
    let tau = (t_s / MOVE_S).clamp(0.0, 1.0);
    let moving = t_s < MOVE_S;
    let p = 10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5);
    let dp = if moving {
        (30.0 * tau.powi(2) - 60.0 * tau.powi(3) + 30.0 * tau.powi(4)) / MOVE_S
    } else {
        0.0
    };
    let ddp = if moving {
        (60.0 * tau - 180.0 * tau.powi(2) + 120.0 * tau.powi(3)) / (MOVE_S * MOVE_S)
    } else {
        0.0
    };
    let dq = q1 - q0;
    JointReference {
        q_rad: q0 + dq * p,
        qd_rad_s: dq * dp,
        qdd_rad_s2: dq * ddp,
    }
}

struct Run {
    max_abs_e_rad: Vector2<f64>,
    /// Σ|u_(k+1) − u_k| / T: the total variation of u per second, a chattering measure.
    u_variation_v_per_s: Vector2<f64>,
    regions: Vec<[Region; 2]>,
}

fn run(law: Law) -> Run {
    let cfg = paper_config(law);
    let id = cfg.identified.clone();
    let mut controller = Controller::new(&cfg, PERIOD_S).expect("valid config");
    let mut x = JointState {
        q_rad: reference(0.0).q_rad,
        qd_rad_s: Vector2::zeros(),
    };
    let mut applied_u_v = Vector2::zeros(); // one tick of transport delay
    let mut previous_u_v: Option<Vector2<f64>> = None;
    let mut out = Run {
        max_abs_e_rad: Vector2::zeros(),
        u_variation_v_per_s: Vector2::zeros(),
        regions: Vec::new(),
    };
    let ticks = (RUN_S / PERIOD_S).round() as usize;
    for k in 0..ticks {
        let r = reference(k as f64 * PERIOD_S);
        let c = controller.step(&r, &x);
        out.max_abs_e_rad = out.max_abs_e_rad.zip_map(&c.e_rad, |m, e| m.max(e.abs()));
        if let Some(p) = previous_u_v {
            out.u_variation_v_per_s += (c.u_v - p).abs() / RUN_S;
        }
        previous_u_v = Some(c.u_v);
        out.regions.push(c.region);
        // The plant: J θ̈ + B θ̇ + Fc tanh(θ̇ / v_s) = k u, semi-implicit Euler substeps.
        let h = PERIOD_S / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            for i in 0..2 {
                let friction = COULOMB_NM[i] * (x.qd_rad_s[i] / COULOMB_SMOOTHING_RAD_S).tanh();
                let qdd = (id.gain_nm_per_v[i] * applied_u_v[i]
                    - id.damping_kg_m2_s[i] * x.qd_rad_s[i]
                    - friction)
                    / id.inertia_kg_m2[i];
                x.qd_rad_s[i] += h * qdd;
                x.q_rad[i] += h * x.qd_rad_s[i];
            }
        }
        applied_u_v = c.u_v;
    }
    out
}

#[test]
fn every_law_tracks_the_move() {
    for law in Law::ALL {
        let r = run(law);
        // Every working law stays near 1-2 mrad here. A broken term does not: without the
        // ψβ θ̇d feed-forward the error reaches ~23 mrad, with ψf's printed sign the SMC diverges.
        // 5 mrad (0.3°) separates the two with room for retuned gains.
        for i in 0..2 {
            assert!(
                r.max_abs_e_rad[i] < 5e-3,
                "{law}: axis {} max |e| = {} rad",
                i + 1,
                r.max_abs_e_rad[i]
            );
        }
    }
}

#[test]
fn hierarchy_lets_axis_2_slide_early_in_the_run() {
    for law in [Law::Fsmc, Law::SmcTwoDeadZones] {
        let r = run(law);
        let first_sliding = r
            .regions
            .iter()
            .position(|reg| reg[1] != Region::Proportional);
        // Axis 1 starts on its line (zero initial error), so |s1| < 0.05 from the first ticks.
        assert!(
            matches!(first_sliding, Some(k) if k < 10),
            "{law}: axis 2 slides from tick {first_sliding:?}"
        );
        assert!(
            r.regions[first_sliding.unwrap_or(0)..]
                .iter()
                .all(|reg| reg[1] != Region::Proportional)
        );
    }
}

#[test]
fn fuzzy_smc_chatters_less_than_the_two_dead_zone_smc() {
    let (fsmc, smc) = (run(Law::Fsmc), run(Law::SmcTwoDeadZones));
    for i in 0..2 {
        // The paper's claim (Figs. 8 vs 11, 14 vs 16); docs/model.md expects one to three orders of
        // magnitude on the reference model: ask for at least one.
        assert!(
            fsmc.u_variation_v_per_s[i] * 10.0 < smc.u_variation_v_per_s[i],
            "axis {}: TV(u) fsmc {} vs smc {} V/s",
            i + 1,
            fsmc.u_variation_v_per_s[i],
            smc.u_variation_v_per_s[i]
        );
    }
    assert!(fsmc.regions.iter().any(|r| r[0] == Region::Fuzzy));
}
