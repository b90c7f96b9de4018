//! `"differentiator"`: Levant's second-order robust exact differentiator (Levant 2003, "Higher-
//! order sliding modes, differentiation and output-feedback control", recursive form with his
//! parameters λ₂ = 2, λ₁ = 1.5, λ₀ = 1.1):
//!
//! ```text
//! ν₀ = −2 L^(1/3) |z₀ − y|^(2/3) sign(z₀ − y) + z₁
//! ν₁ = −1.5 L^(1/2) |z₁ − ν₀|^(1/2) sign(z₁ − ν₀) + z₂
//! ż₀ = ν₀,   ż₁ = ν₁,   ż₂ = −1.1 L sign(z₂ − ν₁)
//! ```
//!
//! z₀, z₁, z₂ estimate θ, θ̇, θ̈, exactly in finite time when |θ⃛| ≤ L and the signal is clean.
//! Discretised at the tick by Euler with the Taylor term T²/2 · z₂ in z₀ (the proper
//! discretisation of Livne and Levant 2014, without which plain Euler lags by a tick); the step
//! gives the state at the next sample, which is taken back to this one by its own derivatives
//! (θ̂̇ = z₁ − T z₂). No model is needed, and none is used.
//!
//! Accuracy, measured on a 1 Hz sine with |θ⃛| ≤ L = 100 rad/s³ (`tests.rs`): the velocity error
//! stays below 4 (L^(1/3) ε^(2/3) + L T²) with ε half a count (worst 2.0 mrad/s at 2²⁰ counts, 5.8
//! at 2¹⁷), i.e. of order L^(1/3) ε^(2/3): larger L follows faster motion but passes more noise.
//! There is no fixed delay: it converges in finite time instead.

/// Levant's gains in the recursive form, outermost first.
const LAMBDA: [f64; 3] = [2.0, 1.5, 1.1];

/// The differentiator of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Differentiator {
    period_s: f64,
    l_cbrt: f64,
    l_sqrt: f64,
    l: f64,
    /// [z₀, z₁, z₂]; `None` until the first sample.
    z: Option<[f64; 3]>,
}

impl Differentiator {
    /// A differentiator exact for |θ⃛| ≤ `lipschitz_rad_s3`, at tick `period_s`.
    pub fn new(lipschitz_rad_s3: f64, period_s: f64) -> Self {
        Self {
            period_s,
            l_cbrt: lipschitz_rad_s3.cbrt(),
            l_sqrt: lipschitz_rad_s3.sqrt(),
            l: lipschitz_rad_s3,
            z: None,
        }
    }

    /// One tick: the measured angle and (to start only) the measured velocity; returns
    /// (θ̂, θ̂̇, θ̂̈) at this sample.
    pub fn update(&mut self, y_rad: f64, qd_measured_rad_s: f64) -> (f64, f64, f64) {
        let z = match self.z {
            None => [y_rad, qd_measured_rad_s, 0.0],
            Some([z0, z1, z2]) => {
                let e0 = z0 - y_rad;
                let nu0 = -LAMBDA[0] * self.l_cbrt * (e0 * e0).cbrt() * sign(e0) + z1;
                let e1 = z1 - nu0;
                let nu1 = -LAMBDA[1] * self.l_sqrt * e1.abs().sqrt() * sign(e1) + z2;
                let z2_rate = -LAMBDA[2] * self.l * sign(z2 - nu1);
                let t = self.period_s;
                [
                    z0 + t * nu0 + 0.5 * t * t * z2,
                    z1 + t * nu1,
                    z2 + t * z2_rate,
                ]
            }
        };
        self.z = Some(z);
        // z is the state at the next sample: back to this one.
        let t = self.period_s;
        (z[0] - t * z[1] + 0.5 * t * t * z[2], z[1] - t * z[2], z[2])
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        self.z = None;
    }
}

/// sign(x) with sign(0) = 0 (the set-valued sign's centre).
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
