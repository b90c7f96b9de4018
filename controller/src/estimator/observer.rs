//! `"observer"`: a steady-state Kalman filter per axis on the identified model with a disturbance
//! state, fed the measured angle and the voltage the drive applied.
//!
//! Per axis the model is the paper's identified linear axis (Eq. 1, Table 4) with the torque it
//! misses lumped into d (coupling, friction, payload):
//!
//! ```text
//! J θ̈ + B θ̇ = k u + d,    ḋ = w  (a random walk: Var(d(t+τ) − d(t)) = σ_w² τ)
//! y = θ + v                        (Var v = r = q²/12 + σ_q², q = 2π / counts)
//! ```
//!
//! discretised exactly for a voltage held over each tick (x = [θ, θ̇, d], a = B/J, ε = e^(−aT)):
//!
//! ```text
//! A = [1  g₁  g₂/J; 0  ε  g₁/J; 0  0  1],  b = [g₂ k/J, g₁ k/J, 0],  Q = diag(0, 0, σ_w² T)
//! g₁ = (1 − ε)/a,  g₂ = (T − g₁)/a
//! ```
//!
//! The gain is the steady state of the Riccati recursion ([`super::kalman`]), computed once from
//! σ_w (`disturbance_walk_nm_per_sqrt_s`) and r (`encoder_counts_per_rev`, `noise_q_rad`). Each
//! tick: predict with the voltage applied over the last tick, correct with the angle, and report
//! θ̂, θ̂̇ and θ̂̈ = (k u + d̂ − B θ̂̇)/J with the voltage applied over the coming tick.

use config_rules::InvalidKey;
use nalgebra::{Matrix3, Vector3};

use super::kalman;

/// The identified linear model of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisModel {
    /// J (kg·m²).
    pub inertia_kg_m2: f64,
    /// B (kg·m²/s).
    pub damping_kg_m2_s: f64,
    /// k (N·m/V).
    pub gain_nm_per_v: f64,
}

impl AxisModel {
    /// The exact discretisation (A, b) for a voltage held over `period_s`.
    pub fn discretise(&self, period_s: f64) -> (Matrix3<f64>, Vector3<f64>) {
        let j = self.inertia_kg_m2;
        let a = self.damping_kg_m2_s / j;
        let decay = (-a * period_s).exp();
        // (1 − e^(−aT))/a without cancellation for small aT.
        let g1 = -(-a * period_s).exp_m1() / a;
        let g2 = (period_s - g1) / a;
        let a_m = Matrix3::new(1.0, g1, g2 / j, 0.0, decay, g1 / j, 0.0, 0.0, 1.0);
        let k = self.gain_nm_per_v;
        (a_m, Vector3::new(g2 * k / j, g1 * k / j, 0.0))
    }

    /// θ̈ of the model at velocity `qd_rad_s`, voltage `u_v` and disturbance `d_nm`.
    pub fn acceleration_rad_s2(&self, qd_rad_s: f64, u_v: f64, d_nm: f64) -> f64 {
        (self.gain_nm_per_v * u_v + d_nm - self.damping_kg_m2_s * qd_rad_s) / self.inertia_kg_m2
    }
}

/// The observer of one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisObserver {
    model: AxisModel,
    a: Matrix3<f64>,
    b: Vector3<f64>,
    gain: Vector3<f64>,
    /// The steady-state error covariance after each measurement.
    p_post: Matrix3<f64>,
    period_s: f64,
    /// [θ̂, θ̂̇, d̂] after the last measurement; `None` until the first.
    x: Option<Vector3<f64>>,
}

impl AxisObserver {
    /// The observer of `model` for disturbance walk σ_w (N·m/√s) and angle noise variance
    /// `r_rad2`, at tick `period_s`. Errors name the key whose values make the filter diverge.
    pub fn new(
        model: AxisModel,
        walk_nm_per_sqrt_s: f64,
        r_rad2: f64,
        period_s: f64,
    ) -> Result<Self, InvalidKey> {
        let (a, b) = model.discretise(period_s);
        let q = process_noise(walk_nm_per_sqrt_s, period_s);
        let steady = kalman::steady_state(&a, &q, r_rad2).ok_or_else(|| {
            InvalidKey::new(
                "disturbance_walk_nm_per_sqrt_s",
                "with this walk, the encoder's noise and the identified model the observer's \
                 Riccati recursion does not converge",
            )
        })?;
        Ok(Self {
            model,
            a,
            b,
            gain: steady.gain,
            p_post: steady.p_post,
            period_s,
            x: None,
        })
    }

    /// The steady-state gain L.
    pub fn gain(&self) -> Vector3<f64> {
        self.gain
    }

    /// The observer's poles as continuous-time frequencies |ln z| / (2π T) (Hz), slowest first:
    /// the eigenvalues z of its error dynamics (I − L c) A. They set how fast the estimate
    /// follows what the model does not explain.
    pub fn poles_hz(&self) -> [f64; 3] {
        let mut c = Matrix3::zeros();
        c[(0, 0)] = 1.0;
        let error_dynamics = (Matrix3::identity() - self.gain * c.row(0)) * self.a;
        let tau = std::f64::consts::TAU * self.period_s;
        let mut hz = [0.0; 3];
        for (h, z) in hz
            .iter_mut()
            .zip(error_dynamics.complex_eigenvalues().iter())
        {
            *h = z.ln().norm() / tau;
        }
        hz.sort_by(f64::total_cmp);
        hz
    }

    /// The standard deviations the filter expects of its errors in steady state, (θ, θ̇, d) in
    /// (rad, rad/s, N·m): its documented noise, when the disturbance wanders as assumed.
    pub fn expected_error_std(&self) -> (f64, f64, f64) {
        let d = self.p_post.diagonal().map(f64::sqrt);
        (d.x, d.y, d.z)
    }

    /// The disturbance estimate d̂ (N·m); 0 before the first measurement.
    pub fn disturbance_nm(&self) -> f64 {
        self.x.map_or(0.0, |x| x.z)
    }

    /// One tick: the angle `y_rad` measured now, the velocity the drive reported (used only to
    /// start), the voltage applied over the last tick and the one applied over the coming tick.
    /// Returns (θ̂, θ̂̇, θ̂̈).
    pub fn update(
        &mut self,
        y_rad: f64,
        qd_measured_rad_s: f64,
        u_last_v: f64,
        u_next_v: f64,
    ) -> (f64, f64, f64) {
        let x = match self.x {
            None => Vector3::new(y_rad, qd_measured_rad_s, 0.0),
            Some(x) => {
                let prior = self.a * x + self.b * u_last_v;
                prior + self.gain * (y_rad - prior.x)
            }
        };
        self.x = Some(x);
        (x.x, x.y, self.model.acceleration_rad_s2(x.y, u_next_v, x.z))
    }

    /// Forgets the state: the next measurement starts it again.
    pub fn reset(&mut self) {
        self.x = None;
    }
}

/// Q = diag(0, 0, σ_w² T): the disturbance's random step over one tick.
pub fn process_noise(walk_nm_per_sqrt_s: f64, period_s: f64) -> Matrix3<f64> {
    let mut q = Matrix3::zeros();
    q[(2, 2)] = walk_nm_per_sqrt_s * walk_nm_per_sqrt_s * period_s;
    q
}
