//! The real-coded genetic algorithm (the paper's "genetic algorithms", Section 5, future work):
//! tournament selection, simulated binary crossover (SBX), polynomial mutation, elitism.
//!
//! The first generation is the start point, half of the rest scattered around it (normal,
//! σ = [`START_SPREAD`] of the cube) and half uniform over the cube. Each later generation keeps
//! the [`ELITES`] best of the last population unevaluated (evaluation is deterministic) and asks
//! for `POPULATION − ELITES` children.

use rand_chacha::ChaCha8Rng;

use crate::optimiser::{Optimiser, normal, ranking, uniform, uniform_point};

/// Individuals per generation.
pub const POPULATION: usize = 40;
/// The best individuals carried over unchanged.
pub const ELITES: usize = 2;
/// Individuals drawn per tournament.
pub const TOURNAMENT: usize = 3;
/// Probability that a pair of parents is crossed.
pub const CROSSOVER_P: f64 = 0.9;
/// SBX distribution index (larger: children nearer their parents).
pub const SBX_ETA: f64 = 15.0;
/// Polynomial mutation's distribution index.
pub const MUTATION_ETA: f64 = 20.0;
/// Spread of the first generation around the start point, share of the cube.
pub const START_SPREAD: f64 = 0.15;

/// The genetic algorithm's state.
#[derive(Debug, Clone)]
pub struct Ga {
    start: Vec<f64>,
    population: Vec<(Vec<f64>, f64)>,
}

impl Ga {
    /// A GA started at `start` (the budget does not change its sizes).
    pub fn new(start: &[f64], _budget: usize) -> Self {
        Self {
            start: start.to_vec(),
            population: Vec::new(),
        }
    }

    fn tournament(&self, rng: &mut ChaCha8Rng) -> &[f64] {
        let n = self.population.len();
        let mut best = pick(n, rng);
        for _ in 1..TOURNAMENT {
            let other = pick(n, rng);
            if self.population[other].1 < self.population[best].1 {
                best = other;
            }
        }
        &self.population[best].0
    }
}

/// A uniform index below `n`.
fn pick(n: usize, rng: &mut ChaCha8Rng) -> usize {
    ((uniform(rng) * n as f64) as usize).min(n - 1)
}

/// The first generation: the start, points around it, points anywhere.
pub(crate) fn first_generation(start: &[f64], size: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    let n = start.len();
    let mut out = vec![start.to_vec()];
    for k in 1..size {
        if k % 2 == 1 {
            out.push(
                start
                    .iter()
                    .map(|&s| (s + START_SPREAD * normal(rng)).clamp(0.0, 1.0))
                    .collect(),
            );
        } else {
            out.push(uniform_point(n, rng));
        }
    }
    out
}

/// SBX on one gene pair (Deb and Agrawal, 1995), children clamped to [0, 1].
fn sbx(a: f64, b: f64, rng: &mut ChaCha8Rng) -> (f64, f64) {
    let u = uniform(rng);
    let beta = if u <= 0.5 {
        (2.0 * u).powf(1.0 / (SBX_ETA + 1.0))
    } else {
        (1.0 / (2.0 * (1.0 - u))).powf(1.0 / (SBX_ETA + 1.0))
    };
    let c1 = 0.5 * ((1.0 + beta) * a + (1.0 - beta) * b);
    let c2 = 0.5 * ((1.0 - beta) * a + (1.0 + beta) * b);
    (c1.clamp(0.0, 1.0), c2.clamp(0.0, 1.0))
}

/// Polynomial mutation of one gene in [0, 1] (Deb and Goyal, 1996).
fn mutate(x: f64, rng: &mut ChaCha8Rng) -> f64 {
    let u = uniform(rng);
    let delta = if u < 0.5 {
        (2.0 * u).powf(1.0 / (MUTATION_ETA + 1.0)) - 1.0
    } else {
        1.0 - (2.0 * (1.0 - u)).powf(1.0 / (MUTATION_ETA + 1.0))
    };
    (x + delta).clamp(0.0, 1.0)
}

impl Optimiser for Ga {
    fn ask(&mut self, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
        if self.population.is_empty() {
            return first_generation(&self.start, POPULATION, rng);
        }
        let n = self.start.len();
        let mut children = Vec::with_capacity(POPULATION - ELITES);
        while children.len() < POPULATION - ELITES {
            let mut a = self.tournament(rng).to_vec();
            let mut b = self.tournament(rng).to_vec();
            if uniform(rng) < CROSSOVER_P {
                for g in 0..n {
                    if uniform(rng) < 0.5 {
                        (a[g], b[g]) = sbx(a[g], b[g], rng);
                    }
                }
            }
            for child in [&mut a, &mut b] {
                for gene in child.iter_mut() {
                    if uniform(rng) < 1.0 / n as f64 {
                        *gene = mutate(*gene, rng);
                    }
                }
            }
            children.push(a);
            if children.len() < POPULATION - ELITES {
                children.push(b);
            }
        }
        children
    }

    fn tell(&mut self, points: &[Vec<f64>], objectives: &[f64]) {
        let mut next: Vec<(Vec<f64>, f64)> = Vec::with_capacity(POPULATION);
        if !self.population.is_empty() {
            let old: Vec<f64> = self.population.iter().map(|p| p.1).collect();
            for &i in ranking(&old).iter().take(ELITES) {
                next.push(self.population[i].clone());
            }
        }
        next.extend(points.iter().cloned().zip(objectives.iter().copied()));
        self.population = next;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::SeedableRng;

    #[test]
    fn operators_stay_in_the_cube() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..1000 {
            let (a, b) = (uniform(&mut rng), uniform(&mut rng));
            let (c, d) = sbx(a, b, &mut rng);
            assert!((0.0..=1.0).contains(&c) && (0.0..=1.0).contains(&d));
            // SBX keeps the pair's mean unless a child was clamped.
            if c > 0.0 && c < 1.0 && d > 0.0 && d < 1.0 {
                assert!(((c + d) - (a + b)).abs() < 1e-12);
            }
            assert!((0.0..=1.0).contains(&mutate(a, &mut rng)));
        }
    }
}
