//! The dynamic parameters of the arm: the rigid-body inertia parameters a1, a2, a3 from masses,
//! lengths, λ and payload, and the per-axis actuator and friction values (`docs/model.md`,
//! "The plant").

use nalgebra::Vector2;

use crate::SimConfig;

/// Everything the equation of motion needs, derived once from the configuration.
///
/// `M11 = Jr1 + a1 + 2 a3 cos q2`, `M12 = a2 + a3 cos q2`, `M22 = Jr2 + a2`; see
/// [`crate::dynamics`] for the terms built from these.
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicParameters {
    /// Rigid-body inertia parameters (a1, a2, a3) in kg·m², payload included
    /// ([`inertia_parameters`]).
    pub a: [f64; 3],
    /// Rotor inertias Jr on the diagonal of M.
    pub rotor_inertia_kg_m2: Vector2<f64>,
    /// Viscous damping B.
    pub damping_kg_m2_s: Vector2<f64>,
    /// Actuator gain k (torque per applied volt).
    pub gain_nm_per_v: Vector2<f64>,
    /// Coulomb friction level Fc.
    pub coulomb_nm: Vector2<f64>,
    /// v_s in `Fc tanh(q̇ / v_s)`.
    pub coulomb_smoothing_rad_s: f64,
    /// Input saturation: applied voltages lie in ±`u_max_v`.
    pub u_max_v: f64,
}

impl DynamicParameters {
    /// The parameters of the configured arm with links of `link_lengths_m` (from `[arm]`).
    ///
    /// Does not validate: call [`SimConfig::validate`] first (as [`crate::ScaraPlant::new`] does).
    pub fn from_config(cfg: &SimConfig, link_lengths_m: [f64; 2]) -> Self {
        Self::with_payload(cfg, link_lengths_m, cfg.payload_kg)
    }

    /// The parameters of the configured arm with `payload_kg` at the tip in place of
    /// `cfg.payload_kg` (the arm after `payload_step`: `payload_kg + payload_step.kg`).
    ///
    /// Does not validate, as [`DynamicParameters::from_config`].
    pub fn with_payload(cfg: &SimConfig, link_lengths_m: [f64; 2], payload_kg: f64) -> Self {
        Self {
            a: inertia_parameters(
                cfg.link_masses_kg,
                link_lengths_m,
                cfg.inertia_scale,
                payload_kg,
            ),
            rotor_inertia_kg_m2: Vector2::from(cfg.rotor_inertia_kg_m2),
            damping_kg_m2_s: Vector2::from(cfg.damping_kg_m2_s),
            gain_nm_per_v: Vector2::from(cfg.gain_nm_per_v),
            coulomb_nm: Vector2::from(cfg.coulomb_nm),
            coulomb_smoothing_rad_s: cfg.coulomb_smoothing_rad_s,
            u_max_v: cfg.u_max_v,
        }
    }
}

/// (a1, a2, a3) = λ (p1, p2, p3) for two uniform rods of `link_masses_kg` and `link_lengths_m`
/// and a point payload of `payload_kg` at the tip of link 2 (`docs/model.md`, "The plant"):
///
/// - p1 = m1 L1²/3 + m2 (L1² + L2²/3) + m_p (L1² + L2²)
/// - p2 = m2 L2²/3 + m_p L2²
/// - p3 = m2 L1 L2 / 2 + m_p L1 L2
///
/// λ (`inertia_scale`) scales rods and payload alike: it stands for the gap between the
/// uniform-rod idealisation and the identified arm (Table 4), which a payload does not change.
pub fn inertia_parameters(
    link_masses_kg: [f64; 2],
    link_lengths_m: [f64; 2],
    inertia_scale: f64,
    payload_kg: f64,
) -> [f64; 3] {
    let [m1, m2] = link_masses_kg;
    let [l1, l2] = link_lengths_m;
    let mp = payload_kg;
    let p1 = m1 * l1 * l1 / 3.0 + m2 * (l1 * l1 + l2 * l2 / 3.0) + mp * (l1 * l1 + l2 * l2);
    let p2 = m2 * l2 * l2 / 3.0 + mp * l2 * l2;
    let p3 = m2 * l1 * l2 / 2.0 + mp * l1 * l2;
    [inertia_scale * p1, inertia_scale * p2, inertia_scale * p3]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{PAPER_LINK_LENGTHS_M, nominal_q2_rad, paper_config};

    /// `docs/model.md` prints a to 6 decimals (±5e-7), computed with λ unrounded, while the
    /// config carries λ = 0.116765 rounded to 6 digits (relative ±5e-7 / 0.116765 = 4.3e-6).
    fn assert_matches_printed(a: [f64; 3], printed: [f64; 3]) {
        for i in 0..3 {
            let tol = 5e-7 + printed[i] * 4.3e-6;
            assert!(
                (a[i] - printed[i]).abs() <= tol,
                "a{} = {} vs printed {} (tol {tol})",
                i + 1,
                a[i],
                printed[i]
            );
        }
    }

    const PRINTED_A: [f64; 3] = [0.231935, 0.031492, 0.055110];
    const PRINTED_A_4KG: [f64; 3] = [0.331186, 0.073527, 0.104152];

    #[test]
    fn paper_a_parameters() {
        let p = DynamicParameters::from_config(&paper_config(), PAPER_LINK_LENGTHS_M);
        assert_matches_printed(p.a, PRINTED_A);
    }

    #[test]
    fn payload_a_parameters() {
        let mut cfg = paper_config();
        cfg.payload_kg = 4.0;
        let p = DynamicParameters::from_config(&cfg, PAPER_LINK_LENGTHS_M);
        assert_matches_printed(p.a, PRINTED_A_4KG);
    }

    #[test]
    fn printed_figures_follow_from_unrounded_lambda_to_the_last_digit() {
        // Solve λ from M11 = Table 4's J1 at mid-path, then every printed a must agree to its
        // printed precision (±5e-7), with and without payload: a stronger check of the formulas.
        let c = nominal_q2_rad().cos();
        let unit = inertia_parameters([15.07, 8.99], PAPER_LINK_LENGTHS_M, 1.0, 0.0);
        let lambda = 0.20438 / (unit[0] + 2.0 * unit[2] * c);
        for (payload, printed) in [(0.0, PRINTED_A), (4.0, PRINTED_A_4KG)] {
            let a = inertia_parameters([15.07, 8.99], PAPER_LINK_LENGTHS_M, lambda, payload);
            for i in 0..3 {
                assert!(
                    (a[i] - printed[i]).abs() <= 5e-7,
                    "payload {payload}: a{} = {} vs {}",
                    i + 1,
                    a[i],
                    printed[i]
                );
            }
        }
    }

    #[test]
    fn payload_adds_point_mass_terms() {
        let [l1, l2] = PAPER_LINK_LENGTHS_M;
        let bare = inertia_parameters([15.07, 8.99], PAPER_LINK_LENGTHS_M, 0.5, 0.0);
        let loaded = inertia_parameters([15.07, 8.99], PAPER_LINK_LENGTHS_M, 0.5, 2.0);
        let expected = [
            0.5 * 2.0 * (l1 * l1 + l2 * l2),
            0.5 * 2.0 * l2 * l2,
            0.5 * 2.0 * l1 * l2,
        ];
        for i in 0..3 {
            assert!((loaded[i] - bare[i] - expected[i]).abs() < 1e-15);
        }
    }

    #[test]
    fn vectors_come_from_the_config() {
        let cfg = paper_config();
        let p = DynamicParameters::from_config(&cfg, PAPER_LINK_LENGTHS_M);
        assert_eq!(p.rotor_inertia_kg_m2, Vector2::new(0.0, 0.030128));
        assert_eq!(p.damping_kg_m2_s, Vector2::new(1.2703, 0.7864));
        assert_eq!(p.gain_nm_per_v, Vector2::new(4.776, 1.2705));
        assert_eq!(p.coulomb_nm, Vector2::new(0.20, 0.05));
        assert_eq!(p.coulomb_smoothing_rad_s, 0.01);
        assert_eq!(p.u_max_v, 10.0);
    }
}
