//! CMA-ES, the (μ/μ_w, λ) covariance-matrix-adaptation evolution strategy with cumulative step-size
//! adaptation, rank-one and rank-μ updates, written after Hansen's tutorial ("The CMA Evolution
//! Strategy: A Tutorial", 2016, the default parameters of its Table 1). No crate of the registry
//! fits: the maintained ones bring a second `nalgebra` or none of the bounds handling below.
//!
//! The mean starts at the start point with step size [`SIGMA0`] (share of the cube). A sample
//! that leaves the cube is clamped into it, and the clamped point is the one evaluated and the
//! one the update learns from, so the distribution never chases points it was not scored on.

use nalgebra::{DMatrix, DVector};
use rand_chacha::ChaCha8Rng;

use crate::optimiser::{Optimiser, normal, ranking};

/// Initial step size, share of the cube.
pub const SIGMA0: f64 = 0.2;

/// The strategy's state.
#[derive(Debug, Clone)]
pub struct CmaEs {
    n: usize,
    lambda: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    cc: f64,
    cs: f64,
    c1: f64,
    cmu: f64,
    damps: f64,
    chi_n: f64,
    mean: DVector<f64>,
    sigma: f64,
    pc: DVector<f64>,
    ps: DVector<f64>,
    c: DMatrix<f64>,
    b: DMatrix<f64>,
    d: DVector<f64>,
    generation: u32,
}

impl CmaEs {
    /// The strategy over the cube of `start`'s dimension, its mean at `start`.
    pub fn new(start: &[f64]) -> Self {
        let n = start.len();
        let nf = n as f64;
        let lambda = 4 + (3.0 * nf.ln()).floor() as usize;
        let mu = lambda / 2;
        let raw: Vec<f64> = (0..mu)
            .map(|i| (mu as f64 + 0.5).ln() - ((i + 1) as f64).ln())
            .collect();
        let total: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / total).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let cc = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let cs = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let c1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let cmu =
            (1.0 - c1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let damps = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Self {
            n,
            lambda,
            weights,
            mu_eff,
            cc,
            cs,
            c1,
            cmu,
            damps,
            chi_n,
            mean: DVector::from_column_slice(start),
            sigma: SIGMA0,
            pc: DVector::zeros(n),
            ps: DVector::zeros(n),
            c: DMatrix::identity(n, n),
            b: DMatrix::identity(n, n),
            d: DVector::from_element(n, 1.0),
            generation: 0,
        }
    }

    /// Points per generation, λ = 4 + ⌊3 ln n⌋.
    pub fn lambda(&self) -> usize {
        self.lambda
    }

    /// C = B D² Bᵀ, after each update.
    fn decompose(&mut self) {
        // Keep C exactly symmetric against rounding before the decomposition.
        let c = (&self.c + self.c.transpose()) * 0.5;
        let eig = c.clone().symmetric_eigen();
        self.c = c;
        self.b = eig.eigenvectors;
        self.d = eig.eigenvalues.map(|v| v.max(1e-20).sqrt());
    }
}

impl Optimiser for CmaEs {
    fn ask(&mut self, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
        (0..self.lambda)
            .map(|_| {
                let z = DVector::from_fn(self.n, |_, _| normal(rng));
                let y = &self.b * self.d.component_mul(&z);
                (&self.mean + y * self.sigma)
                    .iter()
                    .map(|v| v.clamp(0.0, 1.0))
                    .collect()
            })
            .collect()
    }

    fn tell(&mut self, points: &[Vec<f64>], objectives: &[f64]) {
        let order = ranking(objectives);
        let old = self.mean.clone();
        let ys: Vec<DVector<f64>> = order
            .iter()
            .take(self.weights.len())
            .map(|&i| (DVector::from_column_slice(&points[i]) - &old) / self.sigma)
            .collect();
        let y_w = ys
            .iter()
            .zip(&self.weights)
            .fold(DVector::zeros(self.n), |acc, (y, w)| acc + y * *w);
        self.mean = &old + &y_w * self.sigma;
        // C^(−1/2) y_w = B D⁻¹ Bᵀ y_w.
        let inv_sqrt = &self.b * (self.b.transpose() * &y_w).component_div(&self.d);
        self.ps = &self.ps * (1.0 - self.cs)
            + inv_sqrt * (self.cs * (2.0 - self.cs) * self.mu_eff).sqrt();
        self.generation += 1;
        let decay = 1.0 - (1.0 - self.cs).powi(2 * self.generation as i32);
        let hsig = self.ps.norm() / decay.sqrt() / self.chi_n < 1.4 + 2.0 / (self.n as f64 + 1.0);
        let h = if hsig { 1.0 } else { 0.0 };
        self.pc = &self.pc * (1.0 - self.cc)
            + &y_w * (h * (self.cc * (2.0 - self.cc) * self.mu_eff).sqrt());
        let rank_mu = ys
            .iter()
            .zip(&self.weights)
            .fold(DMatrix::zeros(self.n, self.n), |acc, (y, w)| {
                acc + y * y.transpose() * *w
            });
        let correction = (1.0 - h) * self.cc * (2.0 - self.cc);
        self.c = &self.c * (1.0 - self.c1 - self.cmu)
            + (&self.pc * self.pc.transpose() + &self.c * correction) * self.c1
            + rank_mu * self.cmu;
        self.sigma *= ((self.cs / self.damps) * (self.ps.norm() / self.chi_n - 1.0)).exp();
        self.sigma = self.sigma.clamp(1e-12, 1.0);
        self.decompose();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::SeedableRng;

    #[test]
    fn cmaes_minimises_an_ill_conditioned_ellipsoid() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let target = [0.3, 0.7, 0.5, 0.9, 0.2, 0.6];
        let f = |x: &[f64]| {
            x.iter()
                .zip(target)
                .enumerate()
                .map(|(i, (a, b))| 10f64.powi(i as i32) * (a - b).powi(2))
                .sum::<f64>()
        };
        let mut es = CmaEs::new(&[0.5; 6]);
        for _ in 0..300 {
            let pts = es.ask(&mut rng);
            let fs: Vec<f64> = pts.iter().map(|p| f(p)).collect();
            es.tell(&pts, &fs);
        }
        let at_mean = f(es.mean.as_slice());
        assert!(at_mean < 1e-10, "{at_mean}");
    }
}
