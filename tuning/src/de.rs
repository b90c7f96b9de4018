//! Differential evolution, current-to-best/1/bin (Storn and Price, 1997; the current-to-best
//! mutation of Price, Storn and Lampinen, 2005): each target `x` gets the trial
//! `v = x + F (x_best − x) + F (x_r1 − x_r2)`, crossed with `x` gene by gene with probability
//! [`CR`] (one gene always from `v`), and replaces `x` if it scores no worse. A trial gene that
//! leaves the cube is put halfway between the target's gene and the bound it crossed.
//!
//! The first generation is the GA's: the start, points around it and points anywhere.

use rand_chacha::ChaCha8Rng;

use crate::optimiser::{Optimiser, ranking, uniform};

/// Targets per generation.
pub const POPULATION: usize = 30;
/// Differential weight.
pub const F: f64 = 0.5;
/// Crossover rate.
pub const CR: f64 = 0.9;

/// Differential evolution's state.
#[derive(Debug, Clone)]
pub struct De {
    start: Vec<f64>,
    population: Vec<(Vec<f64>, f64)>,
}

impl De {
    /// A DE started at `start` (the budget does not change its sizes).
    pub fn new(start: &[f64], _budget: usize) -> Self {
        Self {
            start: start.to_vec(),
            population: Vec::new(),
        }
    }
}

/// A uniform index below `n` other than each of `not`.
fn pick_other(n: usize, not: &[usize], rng: &mut ChaCha8Rng) -> usize {
    loop {
        let k = ((uniform(rng) * n as f64) as usize).min(n - 1);
        if !not.contains(&k) {
            return k;
        }
    }
}

impl Optimiser for De {
    fn ask(&mut self, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
        if self.population.is_empty() {
            return crate::ga::first_generation(&self.start, POPULATION, rng);
        }
        let np = self.population.len();
        let objectives: Vec<f64> = self.population.iter().map(|p| p.1).collect();
        let best = &self.population[ranking(&objectives)[0]].0;
        let n = self.start.len();
        (0..np)
            .map(|i| {
                let r1 = pick_other(np, &[i], rng);
                let r2 = pick_other(np, &[i, r1], rng);
                let (x, a, b) = (
                    &self.population[i].0,
                    &self.population[r1].0,
                    &self.population[r2].0,
                );
                let forced = ((uniform(rng) * n as f64) as usize).min(n - 1);
                (0..n)
                    .map(|g| {
                        if g != forced && uniform(rng) >= CR {
                            return x[g];
                        }
                        let v = x[g] + F * (best[g] - x[g]) + F * (a[g] - b[g]);
                        if v < 0.0 {
                            0.5 * x[g]
                        } else if v > 1.0 {
                            0.5 * (x[g] + 1.0)
                        } else {
                            v
                        }
                    })
                    .collect()
            })
            .collect()
    }

    fn tell(&mut self, points: &[Vec<f64>], objectives: &[f64]) {
        if self.population.is_empty() {
            self.population = points
                .iter()
                .cloned()
                .zip(objectives.iter().copied())
                .collect();
            return;
        }
        for (i, (p, &f)) in points.iter().zip(objectives).enumerate() {
            if let Some(target) = self.population.get_mut(i)
                && f <= target.1
            {
                *target = (p.clone(), f);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::SeedableRng;

    #[test]
    fn de_minimises_a_shifted_sphere() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let target = [0.3, 0.7, 0.5, 0.9];
        let f = |x: &[f64]| {
            x.iter()
                .zip(target)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
        };
        let mut de = De::new(&[0.5; 4], 3000);
        for _ in 0..100 {
            let pts = de.ask(&mut rng);
            let fs: Vec<f64> = pts.iter().map(|p| f(p)).collect();
            de.tell(&pts, &fs);
        }
        let best = de
            .population
            .iter()
            .map(|p| p.1)
            .fold(f64::INFINITY, f64::min);
        assert!(best < 1e-8, "{best}");
    }
}
