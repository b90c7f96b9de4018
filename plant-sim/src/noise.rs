//! Seeded Gaussian measurement noise on the reported angles and velocities.

use nalgebra::Vector2;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// Adds zero-mean Gaussian noise of fixed standard deviations to a measurement.
///
/// Deterministic: ChaCha8 seeded from `seed`, so the same seed and the same sequence of calls give
/// the same noise. A standard deviation of 0 draws no random numbers at all, so a noise-free run
/// is bit-identical whatever the seed.
#[derive(Debug, Clone)]
pub struct MeasurementNoise {
    std_q_rad: f64,
    std_qd_rad_s: f64,
    rng: ChaCha8Rng,
}

impl MeasurementNoise {
    /// Noise of `std_q_rad` on angles and `std_qd_rad_s` on velocities (both not negative).
    pub fn new(std_q_rad: f64, std_qd_rad_s: f64, seed: u64) -> Self {
        Self {
            std_q_rad,
            std_qd_rad_s,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// `q_rad` and `qd_rad_s` with noise added. Draws, in this order and only for a non-zero
    /// standard deviation: angle of axis 1, axis 2, then velocity of axis 1, axis 2.
    pub fn corrupt(
        &mut self,
        q_rad: Vector2<f64>,
        qd_rad_s: Vector2<f64>,
    ) -> (Vector2<f64>, Vector2<f64>) {
        let q = self.add(q_rad, self.std_q_rad);
        let qd = self.add(qd_rad_s, self.std_qd_rad_s);
        (q, qd)
    }

    fn add(&mut self, v: Vector2<f64>, std: f64) -> Vector2<f64> {
        if std == 0.0 {
            return v;
        }
        let n1: f64 = StandardNormal.sample(&mut self.rng);
        let n2: f64 = StandardNormal.sample(&mut self.rng);
        v + Vector2::new(n1, n2) * std
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples(noise: &mut MeasurementNoise, n: usize) -> Vec<(Vector2<f64>, Vector2<f64>)> {
        (0..n)
            .map(|_| noise.corrupt(Vector2::new(1.0, 2.0), Vector2::new(-1.0, 0.5)))
            .collect()
    }

    #[test]
    fn same_seed_same_noise_different_seed_different_noise() {
        let a = samples(&mut MeasurementNoise::new(1e-3, 1e-2, 7), 100);
        let b = samples(&mut MeasurementNoise::new(1e-3, 1e-2, 7), 100);
        let c = samples(&mut MeasurementNoise::new(1e-3, 1e-2, 8), 100);
        assert_eq!(a, b);
        assert!(a.iter().zip(&c).all(|(x, y)| x != y));
    }

    #[test]
    fn sample_statistics_match_the_configured_std() {
        // 20 000 draws: the sample std has a relative standard error of 1/√(2N) = 0.5 %, the mean
        // a standard error of σ/√N = 0.7 % of σ; 3 % and 3 % of σ are 6 and 4 standard errors.
        let n = 20_000;
        let (sq, sqd) = (2e-3, 5e-2);
        let truth = [1.0, 2.0, -1.0, 0.5];
        let std = [sq, sq, sqd, sqd];
        let draws = samples(&mut MeasurementNoise::new(sq, sqd, 42), n);
        for ch in 0..4 {
            let values: Vec<f64> = draws
                .iter()
                .map(|(q, qd)| if ch < 2 { q[ch] } else { qd[ch - 2] })
                .collect();
            let mean = values.iter().sum::<f64>() / n as f64;
            let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            assert!(
                (mean - truth[ch]).abs() < 0.03 * std[ch],
                "channel {ch}: mean {mean}"
            );
            assert!(
                (var.sqrt() / std[ch] - 1.0).abs() < 0.03,
                "channel {ch}: std {}",
                var.sqrt()
            );
        }
    }

    #[test]
    fn zero_std_draws_nothing() {
        // Angle noise off: the velocity noise must be the stream a velocity-only generator of the
        // same seed gives, i.e. the angle channel consumed no numbers.
        let mut angle_noise_off = MeasurementNoise::new(0.0, 1e-2, 3);
        let mut velocity_noise_off = MeasurementNoise::new(1e-2, 0.0, 3);
        for _ in 0..50 {
            let (q, qd) = angle_noise_off.corrupt(Vector2::new(1.0, 2.0), Vector2::zeros());
            let (q_other, qd_other) =
                velocity_noise_off.corrupt(Vector2::zeros(), Vector2::zeros());
            assert_eq!(q, Vector2::new(1.0, 2.0));
            assert_eq!(qd_other, Vector2::zeros());
            assert_eq!(qd, q_other);
        }
        let mut off = MeasurementNoise::new(0.0, 0.0, 3);
        let q = Vector2::new(0.1, 0.2);
        assert_eq!(off.corrupt(q, -q), (q, -q));
    }
}
