//! The PD + feed-forward baseline (not in the paper), on the identified model of Eq. 1.
//!
//! `u = (B/k) θ̇d + (J/k) θ̈d − kp e − kd ė`: the feed-forward inverts `J θ̈ + B θ̇ = k u`, so the
//! error obeys `J ë + (B + k kd) ė + k kp e = −F`, a second-order loop with
//! `ωn = √(k kp / J)` and `ζ = (B + k kd) / (2 √(J k kp))`.

use crate::config::PdConfig;

/// The PD + feed-forward law of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdLaw {
    kp_v_per_rad: f64,
    kd_v_s_per_rad: f64,
    /// B/k, the velocity feed-forward.
    b_over_k_v_s_per_rad: f64,
    /// J/k, the acceleration feed-forward.
    j_over_k_v_s2_per_rad: f64,
}

impl PdLaw {
    /// The law of gains `pd` on an axis with inertia J, damping B and gain k.
    pub fn new(
        pd: &PdConfig,
        inertia_kg_m2: f64,
        damping_kg_m2_s: f64,
        gain_nm_per_v: f64,
    ) -> Self {
        Self {
            kp_v_per_rad: pd.kp_v_per_rad,
            kd_v_s_per_rad: pd.kd_v_s_per_rad,
            b_over_k_v_s_per_rad: damping_kg_m2_s / gain_nm_per_v,
            j_over_k_v_s2_per_rad: inertia_kg_m2 / gain_nm_per_v,
        }
    }

    /// `u = (B/k) θ̇d + (J/k) θ̈d − kp e − kd ė`.
    pub fn control_v(
        &self,
        e_rad: f64,
        ed_rad_s: f64,
        qd_desired_rad_s: f64,
        qdd_desired_rad_s2: f64,
    ) -> f64 {
        self.b_over_k_v_s_per_rad * qd_desired_rad_s
            + self.j_over_k_v_s2_per_rad * qdd_desired_rad_s2
            - self.kp_v_per_rad * e_rad
            - self.kd_v_s_per_rad * ed_rad_s
    }
}

/// The error dynamics of the PD loop on the identified model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoop {
    /// ωn = √(k kp / J).
    pub natural_frequency_rad_s: f64,
    /// ζ = (B + k kd) / (2 √(J k kp)).
    pub damping_ratio: f64,
}

/// The closed loop of gains `pd` on an axis with inertia J, damping B and gain k.
pub fn closed_loop(
    pd: &PdConfig,
    inertia_kg_m2: f64,
    damping_kg_m2_s: f64,
    gain_nm_per_v: f64,
) -> ClosedLoop {
    let stiffness = gain_nm_per_v * pd.kp_v_per_rad;
    let damping = damping_kg_m2_s + gain_nm_per_v * pd.kd_v_s_per_rad;
    ClosedLoop {
        natural_frequency_rad_s: (stiffness / inertia_kg_m2).sqrt(),
        damping_ratio: damping / (2.0 * (inertia_kg_m2 * stiffness).sqrt()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Law;
    use crate::test_support::paper_config;

    #[test]
    fn law_output_on_a_known_input() {
        let pd = PdConfig {
            kp_v_per_rad: 40.0,
            kd_v_s_per_rad: 2.0,
        };
        // J = 0.2, B = 1.0, k = 4: B/k = 0.25, J/k = 0.05.
        let law = PdLaw::new(&pd, 0.2, 1.0, 4.0);
        // (B/k) θ̇d + (J/k) θ̈d − kp e − kd ė = 0.1 + 0.1 − 0.4 − 0.1.
        let u = law.control_v(0.01, 0.05, 0.4, 2.0);
        assert!((u - -0.3).abs() < 1e-15, "{u}");
        assert!((law.control_v(0.0, 0.0, 1.0, 0.0) - 0.25).abs() < 1e-15);
    }

    #[test]
    fn paper_common_gains_give_30_rad_s_critically_damped() {
        let cfg = paper_config(Law::Pd);
        let id = &cfg.identified;
        for i in 0..2 {
            let cl = closed_loop(
                &cfg.axis(i).pd,
                id.inertia_kg_m2[i],
                id.damping_kg_m2_s[i],
                id.gain_nm_per_v[i],
            );
            // The gains are printed with 3 significant digits: within 1 % of the design point.
            assert!(
                (cl.natural_frequency_rad_s - 30.0).abs() < 0.3,
                "axis {}: {cl:?}",
                i + 1
            );
            assert!(
                (cl.damping_ratio - 1.0).abs() < 0.01,
                "axis {}: {cl:?}",
                i + 1
            );
        }
    }
}
