//! The terms of the equation of motion as pure functions of the state (`docs/model.md`,
//! "The plant"; the full form of the paper's Eq. 1):
//!
//! ```text
//! M(q) q̈ + C(q, q̇) q̇ + B q̇ + Fc ⊙ tanh(q̇ / v_s) = k ⊙ sat(u, ±u_max)
//! ```
//!
//! Everything is fixed-size (`Vector2`/`Matrix2`) and heap-free: the integrator calls
//! [`DynamicParameters::forward_dynamics`] four times per substep.

use nalgebra::{Matrix2, Vector2};

use crate::DynamicParameters;

/// |x| beyond which tanh(x) rounds to exactly ±1 in f64 (1 − tanh(x) ≈ 2e^(−2x) < 2^(−53) for x > 18.7).
const TANH_SATURATED: f64 = 20.0;

/// tanh, skipping the libm call where the result is exactly ±1 anyway: the Coulomb term runs
/// 80 times per tick and the joints spend most of a move far beyond v_s. Bit-identical to `tanh`.
fn saturating_tanh(x: f64) -> f64 {
    if x > TANH_SATURATED {
        1.0
    } else if x < -TANH_SATURATED {
        -1.0
    } else {
        x.tanh()
    }
}

impl DynamicParameters {
    /// M(q): M11 = Jr1 + a1 + 2 a3 cos q2, M12 = M21 = a2 + a3 cos q2, M22 = Jr2 + a2.
    ///
    /// Symmetric positive definite for every q2 when masses and λ are positive and rotor
    /// inertias not negative: det M ≥ a2 (a1 − a2) − a3² > 0 for uniform rods with a payload.
    pub fn mass_matrix(&self, q_rad: Vector2<f64>) -> Matrix2<f64> {
        let [a1, a2, a3] = self.a;
        let c2 = q_rad.y.cos();
        let m12 = a2 + a3 * c2;
        Matrix2::new(
            self.rotor_inertia_kg_m2.x + a1 + 2.0 * a3 * c2,
            m12,
            m12,
            self.rotor_inertia_kg_m2.y + a2,
        )
    }

    /// The inertia each axis sees with the other held, at `q_rad`: the diagonal of M(q),
    /// `[Jr1 + a1 + 2 a3 cos q2, Jr2 + a2]`. This is the linearised J of Eq. 1 that identifying
    /// one axis at a time measures (`scara identify`), and the truth its result is checked against.
    pub fn held_axis_inertia_kg_m2(&self, q_rad: Vector2<f64>) -> [f64; 2] {
        let m = self.mass_matrix(q_rad);
        [m[(0, 0)], m[(1, 1)]]
    }

    /// Ṁ = (∂M/∂q2) q̇2: M depends on the elbow angle only.
    pub fn mass_matrix_rate(&self, q_rad: Vector2<f64>, qd_rad_s: Vector2<f64>) -> Matrix2<f64> {
        let h = self.a[2] * q_rad.y.sin();
        let qd2 = qd_rad_s.y;
        Matrix2::new(-2.0 * h * qd2, -h * qd2, -h * qd2, 0.0)
    }

    /// C(q, q̇) from the Christoffel symbols of M, with h = a3 sin q2:
    /// `[[−h q̇2, −h (q̇1 + q̇2)], [h q̇1, 0]]`. With this choice Ṁ − 2C is skew-symmetric.
    pub fn coriolis_matrix(&self, q_rad: Vector2<f64>, qd_rad_s: Vector2<f64>) -> Matrix2<f64> {
        let h = self.a[2] * q_rad.y.sin();
        Matrix2::new(
            -h * qd_rad_s.y,
            -h * (qd_rad_s.x + qd_rad_s.y),
            h * qd_rad_s.x,
            0.0,
        )
    }

    /// Coriolis and centrifugal torque C q̇ = a3 sin q2 · [−(2 q̇1 q̇2 + q̇2²), q̇1²].
    pub fn coriolis_torque_nm(&self, q_rad: Vector2<f64>, qd_rad_s: Vector2<f64>) -> Vector2<f64> {
        let h = self.a[2] * q_rad.y.sin();
        let [qd1, qd2] = [qd_rad_s.x, qd_rad_s.y];
        Vector2::new(-h * (2.0 * qd1 * qd2 + qd2 * qd2), h * qd1 * qd1)
    }

    /// Friction torque B q̇ + Fc ⊙ tanh(q̇ / v_s): viscous plus Coulomb, smoothed so the
    /// right-hand side stays Lipschitz for RK4.
    pub fn friction_torque_nm(&self, qd_rad_s: Vector2<f64>) -> Vector2<f64> {
        let vs = self.coulomb_smoothing_rad_s;
        self.damping_kg_m2_s.component_mul(&qd_rad_s)
            + self
                .coulomb_nm
                .component_mul(&qd_rad_s.map(|v| saturating_tanh(v / vs)))
    }

    /// sat(u, ±u_max), per axis. A NaN component gives 0 V, so no input can poison the state.
    pub fn saturate_v(&self, u_v: Vector2<f64>) -> Vector2<f64> {
        // max/min rather than clamp: clamp panics on a NaN bound, and these fields are public.
        u_v.map(|u| {
            if u.is_nan() {
                0.0
            } else {
                u.max(-self.u_max_v).min(self.u_max_v)
            }
        })
    }

    /// Drive torque k ⊙ u of an applied (already saturated) voltage.
    pub fn input_torque_nm(&self, applied_u_v: Vector2<f64>) -> Vector2<f64> {
        self.gain_nm_per_v.component_mul(&applied_u_v)
    }

    /// q̈ = M⁻¹ (k ⊙ u − C q̇ − B q̇ − Fc ⊙ tanh(q̇ / v_s)) for an applied voltage `applied_u_v`
    /// (saturation is the caller's: the plant saturates before its actuator lag).
    ///
    /// Solves the 2×2 system by its explicit inverse: no heap, no pivoting needed since M is
    /// symmetric positive definite.
    pub fn forward_dynamics(
        &self,
        q_rad: Vector2<f64>,
        qd_rad_s: Vector2<f64>,
        applied_u_v: Vector2<f64>,
    ) -> Vector2<f64> {
        let rhs = self.input_torque_nm(applied_u_v)
            - self.coriolis_torque_nm(q_rad, qd_rad_s)
            - self.friction_torque_nm(qd_rad_s);
        solve_spd2(&self.mass_matrix(q_rad), rhs)
    }

    /// Kinetic energy ½ q̇ᵀ M(q) q̇ (the arm moves in the horizontal plane: no potential energy).
    pub fn kinetic_energy_j(&self, q_rad: Vector2<f64>, qd_rad_s: Vector2<f64>) -> f64 {
        0.5 * qd_rad_s.dot(&(self.mass_matrix(q_rad) * qd_rad_s))
    }

    /// The smallest eigenvalue of M over every elbow angle.
    ///
    /// M is affine in cos q2 and the smallest eigenvalue of a symmetric matrix is concave in it,
    /// so the minimum lies at cos q2 = ±1.
    pub fn min_mass_eigenvalue_kg_m2(&self) -> f64 {
        [0.0, std::f64::consts::PI]
            .into_iter()
            .map(|q2| min_eigenvalue_sym2(&self.mass_matrix(Vector2::new(0.0, q2))))
            .fold(f64::INFINITY, f64::min)
    }
}

/// x with `m x = b` for a symmetric 2×2 `m` (explicit inverse).
fn solve_spd2(m: &Matrix2<f64>, b: Vector2<f64>) -> Vector2<f64> {
    let (m11, m12, m22) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
    let det = m11 * m22 - m12 * m12;
    Vector2::new((m22 * b.x - m12 * b.y) / det, (m11 * b.y - m12 * b.x) / det)
}

/// The smaller eigenvalue of a symmetric 2×2 matrix.
fn min_eigenvalue_sym2(m: &Matrix2<f64>) -> f64 {
    let mean = 0.5 * (m[(0, 0)] + m[(1, 1)]);
    let half_diff = 0.5 * (m[(0, 0)] - m[(1, 1)]);
    mean - half_diff.hypot(m[(0, 1)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturating_tanh_is_bit_identical_to_tanh() {
        let mut x = -40.0;
        while x <= 40.0 {
            assert_eq!(saturating_tanh(x).to_bits(), x.tanh().to_bits(), "x = {x}");
            x += 0.013;
        }
        for x in [
            TANH_SATURATED,
            -TANH_SATURATED,
            1e300,
            -1e300,
            f64::INFINITY,
        ] {
            assert_eq!(saturating_tanh(x), x.tanh(), "x = {x}");
        }
        assert!(saturating_tanh(f64::NAN).is_nan());
    }
    use crate::test_support::{PAPER_LINK_LENGTHS_M, nominal_q2_rad, paper_config};

    fn paper(payload_kg: f64) -> DynamicParameters {
        let mut cfg = paper_config();
        cfg.payload_kg = payload_kg;
        DynamicParameters::from_config(&cfg, PAPER_LINK_LENGTHS_M)
    }

    /// Elbow angles over a full turn, plus the singular poses.
    fn elbow_grid() -> impl Iterator<Item = f64> {
        (0..=72).map(|i| -std::f64::consts::PI + i as f64 * std::f64::consts::PI / 36.0)
    }

    /// A spread of states, including reversing and fast joints.
    fn states() -> Vec<(Vector2<f64>, Vector2<f64>)> {
        let mut out = Vec::new();
        for q2 in elbow_grid() {
            for qd in [
                Vector2::new(1.0, -1.5),
                Vector2::new(-0.3, 0.7),
                Vector2::new(2.0, 3.0),
                Vector2::new(0.0, -2.5),
            ] {
                out.push((Vector2::new(0.4 * q2, q2), qd));
            }
        }
        out
    }

    #[test]
    fn diag_mass_matrix_equals_table_4_at_mid_path() {
        let m = paper(0.0).mass_matrix(Vector2::new(-0.7, nominal_q2_rad()));
        // Table 4 prints J to 5 significant digits: ±5e-6 and ±5e-7 (half a unit in the last
        // printed place), with the λ rounding of the config well inside.
        assert!((m[(0, 0)] - 0.20438).abs() <= 5e-6, "M11 = {}", m[(0, 0)]);
        assert!((m[(1, 1)] - 0.06162).abs() <= 5e-7, "M22 = {}", m[(1, 1)]);
    }

    #[test]
    fn payload_raises_diag_mass_matrix_by_37_and_68_percent() {
        let q = Vector2::new(-0.7, nominal_q2_rad());
        let bare = paper(0.0).mass_matrix(q);
        let loaded = paper(4.0).mass_matrix(q);
        // From the printed payload a: M11 = 0.331186 − 0.5 · 0.104152, M22 = 0.030128 + 0.073527;
        // tolerance covers the λ rounding of the config (see parameters.rs).
        assert!(
            (loaded[(0, 0)] - 0.279110).abs() <= 3e-6,
            "{}",
            loaded[(0, 0)]
        );
        assert!(
            (loaded[(1, 1)] - 0.103655).abs() <= 1e-6,
            "{}",
            loaded[(1, 1)]
        );
        // docs/model.md rounds the increase to whole percent.
        let r11 = loaded[(0, 0)] / bare[(0, 0)] - 1.0;
        let r22 = loaded[(1, 1)] / bare[(1, 1)] - 1.0;
        assert!((r11 - 0.37).abs() <= 0.005, "+{r11}");
        assert!((r22 - 0.68).abs() <= 0.005, "+{r22}");
    }

    #[test]
    fn mass_matrix_entries_follow_the_formula() {
        let p = paper(0.0);
        let [a1, a2, a3] = p.a;
        // cos q2 = 0: the coupling term vanishes.
        let m = p.mass_matrix(Vector2::new(1.0, std::f64::consts::FRAC_PI_2));
        assert!((m[(0, 0)] - a1).abs() < 1e-15);
        assert!((m[(0, 1)] - a2).abs() < 1e-15);
        assert!((m[(1, 1)] - (0.030128 + a2)).abs() < 1e-15);
        // Stretched arm: cos q2 = 1.
        let m = p.mass_matrix(Vector2::new(-2.0, 0.0));
        assert!((m[(0, 0)] - (a1 + 2.0 * a3)).abs() < 1e-15);
        assert!((m[(0, 1)] - (a2 + a3)).abs() < 1e-15);
        // q1 does not matter.
        assert_eq!(
            p.mass_matrix(Vector2::new(0.0, 0.3)),
            p.mass_matrix(Vector2::new(5.0, 0.3))
        );
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite_over_the_elbow() {
        for params in [paper(0.0), paper(4.0)] {
            let lambda_min = params.min_mass_eigenvalue_kg_m2();
            assert!(lambda_min > 0.0);
            for q2 in elbow_grid() {
                let m = params.mass_matrix(Vector2::new(0.0, q2));
                assert_eq!(m, m.transpose());
                assert!(m.cholesky().is_some(), "q2 = {q2}: {m}");
                let eig = m.symmetric_eigenvalues();
                assert!(eig.min() > 0.0);
                // The closed-form bound is the true minimum over the elbow.
                assert!(eig.min() >= lambda_min * (1.0 - 1e-12), "q2 = {q2}");
            }
        }
    }

    #[test]
    fn mass_matrix_stays_positive_definite_for_extreme_valid_masses() {
        // Link 1 nearly massless, no rotor inertia: the worst case of the det bound.
        let mut cfg = paper_config();
        cfg.link_masses_kg = [1e-9, 8.99];
        cfg.rotor_inertia_kg_m2 = [0.0, 0.0];
        for payload in [0.0, 100.0] {
            cfg.payload_kg = payload;
            let p = DynamicParameters::from_config(&cfg, PAPER_LINK_LENGTHS_M);
            for q2 in elbow_grid() {
                assert!(p.mass_matrix(Vector2::new(0.0, q2)).cholesky().is_some());
            }
        }
    }

    #[test]
    fn coriolis_torque_is_the_coriolis_matrix_times_velocity() {
        let p = paper(4.0);
        for (q, qd) in states() {
            let diff = p.coriolis_torque_nm(q, qd) - p.coriolis_matrix(q, qd) * qd;
            assert!(diff.norm() < 1e-14, "{q} {qd}: {diff}");
        }
    }

    #[test]
    fn mass_rate_minus_twice_coriolis_is_skew_symmetric() {
        let p = paper(0.0);
        for (q, qd) in states() {
            let n = p.mass_matrix_rate(q, qd) - 2.0 * p.coriolis_matrix(q, qd);
            assert!((n + n.transpose()).norm() < 1e-15, "{q} {qd}: {n}");
            assert!(qd.dot(&(n * qd)).abs() < 1e-15);
        }
    }

    #[test]
    fn coriolis_torque_satisfies_euler_lagrange() {
        // Independent of the analytic C: for L = ½ q̇ᵀ M(q) q̇ the velocity-product force is
        // Ṁ q̇ − ∂L/∂q. Central differences with δ = 1e-6: truncation ~δ² ≈ 1e-12, rounding
        // ~1e-16/δ ≈ 1e-10; 1e-8 leaves a margin of 100 and catches any wrong term (~0.1).
        let p = paper(4.0);
        let delta = 1e-6;
        for (q, qd) in states() {
            let m_rate =
                (p.mass_matrix(q + qd * delta) - p.mass_matrix(q - qd * delta)) / (2.0 * delta);
            let dl_dq = Vector2::new(
                (p.kinetic_energy_j(q + Vector2::x() * delta, qd)
                    - p.kinetic_energy_j(q - Vector2::x() * delta, qd))
                    / (2.0 * delta),
                (p.kinetic_energy_j(q + Vector2::y() * delta, qd)
                    - p.kinetic_energy_j(q - Vector2::y() * delta, qd))
                    / (2.0 * delta),
            );
            let expected = m_rate * qd - dl_dq;
            let diff = p.coriolis_torque_nm(q, qd) - expected;
            assert!(diff.norm() < 1e-8, "{q} {qd}: {diff}");
            assert!((m_rate - p.mass_matrix_rate(q, qd)).norm() < 1e-8);
        }
    }

    #[test]
    fn forward_dynamics_balances_power() {
        // dE/dt = q̇ᵀ M q̈ + ½ q̇ᵀ Ṁ q̇ must equal the power of drive minus friction torques:
        // this checks the vector the integrator actually uses.
        let p = paper(4.0);
        for (q, qd) in states() {
            for u in [Vector2::new(3.0, -2.0), Vector2::zeros()] {
                let qdd = p.forward_dynamics(q, qd, u);
                let de_dt = qd.dot(&(p.mass_matrix(q) * qdd))
                    + 0.5 * qd.dot(&(p.mass_matrix_rate(q, qd) * qd));
                let power = qd.dot(&(p.input_torque_nm(u) - p.friction_torque_nm(qd)));
                assert!(
                    (de_dt - power).abs() < 1e-12 * (1.0 + power.abs()),
                    "{de_dt} vs {power}"
                );
            }
        }
    }

    #[test]
    fn forward_dynamics_solves_the_equation_of_motion() {
        let p = paper(0.0);
        for (q, qd) in states() {
            let u = Vector2::new(-4.0, 7.5);
            let qdd = p.forward_dynamics(q, qd, u);
            let residual =
                p.mass_matrix(q) * qdd + p.coriolis_torque_nm(q, qd) + p.friction_torque_nm(qd)
                    - p.gain_nm_per_v.component_mul(&u);
            assert!(residual.norm() < 1e-12, "{residual}");
        }
    }

    #[test]
    fn friction_is_viscous_plus_smoothed_coulomb() {
        let p = paper(0.0);
        assert_eq!(p.friction_torque_nm(Vector2::zeros()), Vector2::zeros());
        // Well above v_s the Coulomb part is at its full level, with the sign of the motion.
        let f = p.friction_torque_nm(Vector2::new(1.0, -1.0));
        assert!((f.x - (1.2703 + 0.20)).abs() < 1e-12);
        assert!((f.y - (-0.7864 - 0.05)).abs() < 1e-12);
        // At v_s it is tanh(1) of it.
        let f = p.friction_torque_nm(Vector2::new(0.01, 0.01));
        assert!((f.x - (1.2703 * 0.01 + 0.20 * 1f64.tanh())).abs() < 1e-15);
        assert!((f.y - (0.7864 * 0.01 + 0.05 * 1f64.tanh())).abs() < 1e-15);
    }

    #[test]
    fn saturation_clamps_at_u_max() {
        let p = paper(0.0);
        assert_eq!(
            p.saturate_v(Vector2::new(25.0, -11.0)),
            Vector2::new(10.0, -10.0)
        );
        assert_eq!(
            p.saturate_v(Vector2::new(9.5, -10.0)),
            Vector2::new(9.5, -10.0)
        );
        assert_eq!(
            p.saturate_v(Vector2::new(f64::INFINITY, f64::NEG_INFINITY)),
            Vector2::new(10.0, -10.0)
        );
        assert_eq!(
            p.saturate_v(Vector2::new(f64::NAN, 3.0)),
            Vector2::new(0.0, 3.0)
        );
    }

    #[test]
    fn rotating_the_whole_arm_at_constant_speed_needs_no_torque_on_the_shoulder() {
        // A rigid rotation (q̇2 = 0) has only the centrifugal reaction on the elbow: a3 sin q2 q̇1².
        let p = paper(0.0);
        let q = Vector2::new(0.0, nominal_q2_rad());
        let tau = p.coriolis_torque_nm(q, Vector2::new(2.0, 0.0));
        assert_eq!(tau.x, 0.0);
        assert!((tau.y - p.a[2] * nominal_q2_rad().sin() * 4.0).abs() < 1e-15);
    }
}
