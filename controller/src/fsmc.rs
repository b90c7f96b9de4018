//! The fuzzy part of the fuzzy-SMC (Eq. 11): inside the fuzzy dead zone ψf is replaced by
//! `ψfuzzy = K3 · u_f`, with `u_f` inferred from `s_f = K1 s` and `ṡ_f = K2 Δs`, where Δs is the
//! per-sample change of `s`: `s_k − s_(k−1)` on the measured state (estimator `"none"`), or the
//! estimated rate over one tick, `ṡ̂ T`, under an estimator ([`crate::estimator`]).
//!
//! `ṡ_f` is the per-sample change of `s`, not divided by the period: the paper's scaling factors
//! (K2 = 30, 35) are sized for it. Dividing by the 1 ms period would raise that loop gain about
//! 1000 times, and the law would oscillate at the Nyquist frequency.

use crate::config::FuzzyScalingConfig;
use crate::fuzzy::{FuzzyEngine, UNIVERSE};

/// The fuzzy dead zone and the scaling factors of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuzzyDeadZone {
    k1: f64,
    k2: f64,
    k3_v: f64,
    zone_d: f64,
}

impl FuzzyDeadZone {
    /// The zone of `cfg` for a switching line of slope `c_per_s` (for the default `zone_d`).
    pub fn new(cfg: &FuzzyScalingConfig, c_per_s: f64) -> Self {
        Self {
            k1: cfg.k1,
            k2: cfg.k2,
            k3_v: cfg.k3_v,
            zone_d: cfg.zone_d(c_per_s),
        }
    }

    /// The zone's half-width on D (Eq. 10).
    pub fn zone_d(&self) -> f64 {
        self.zone_d
    }

    /// Whether distance `d` from the switching line is inside the zone (inclusive).
    pub fn contains(&self, d: f64) -> bool {
        d <= self.zone_d
    }

    /// The fuzzified inputs `[s_f, ṡ_f] = [K1 s, K2 Δs]`, each clipped to [−1, 1]; `delta_s` is
    /// the per-sample change of `s`.
    pub fn inputs(&self, s: f64, delta_s: f64) -> [f64; 2] {
        let [lo, hi] = UNIVERSE;
        [
            (self.k1 * s).clamp(lo, hi),
            (self.k2 * delta_s).clamp(lo, hi),
        ]
    }

    /// `ψfuzzy = K3 · u_f` (Eq. 11), `u_f` inferred by `engine` (Table 1, Eqs. 12-13).
    pub fn psi_fuzzy_v(&self, engine: &FuzzyEngine, s: f64, delta_s: f64) -> f64 {
        self.k3_v * engine.infer(&self.inputs(s, delta_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zone() -> FuzzyDeadZone {
        FuzzyDeadZone::new(
            &FuzzyScalingConfig {
                k1: 40.0,
                k2: 30.0,
                k3_v: 0.2,
                zone_d: None,
            },
            4.0,
        )
    }

    #[test]
    fn inputs_are_scaled_per_sample_and_clipped() {
        let z = zone();
        // ṡ_f = K2 · Δs: 30 × 0.01 = 0.3, not 30 × 0.01 / 0.001 (which would clip to 1).
        // s = 0.005 after s = −0.005: Δs = 0.01.
        let [s_f, sdot_f] = z.inputs(0.005, 0.01);
        assert!((s_f - 0.2).abs() < 1e-15);
        assert!((sdot_f - 0.3).abs() < 1e-15);
        assert_eq!(z.inputs(1.0, 2.0), [1.0, 1.0]);
        assert_eq!(z.inputs(-1.0, -2.0), [-1.0, -1.0]);
    }

    #[test]
    fn zone_edge_is_where_s_f_leaves_its_universe() {
        let z = zone();
        let edge = z.zone_d();
        assert!(z.contains(edge));
        assert!(!z.contains(edge.next_up()));
        // At the edge |s| = D √17 = 1 / K1: s_f = 1.
        let s_at_edge = edge * 17f64.sqrt();
        assert!((z.inputs(s_at_edge, s_at_edge)[0] - 1.0).abs() < 1e-12);
    }
}
