//! The optimisers' common shape: generations of points of the unit cube asked for, then told
//! their objectives (lower is better). Every random draw comes from the one seeded generator the
//! run passes in, serially, so a seed fixes the whole search; the run evaluates each generation
//! in parallel and hands the objectives back in the order the points were asked.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Which optimiser (`--optimiser`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// `ga`: the real-coded genetic algorithm the paper names as future work.
    Ga,
    /// `de`: differential evolution, current-to-best/1/bin.
    De,
    /// `cmaes`: the covariance-matrix-adaptation evolution strategy.
    CmaEs,
}

impl Method {
    /// Every method, in the order the comparison shows them.
    pub const ALL: [Method; 3] = [Method::Ga, Method::De, Method::CmaEs];

    /// The `--optimiser` spelling.
    pub fn name(self) -> &'static str {
        match self {
            Method::Ga => "ga",
            Method::De => "de",
            Method::CmaEs => "cmaes",
        }
    }

    /// The method of a `--optimiser` spelling.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An optimiser over the unit cube `[0, 1]ⁿ`.
pub trait Optimiser {
    /// The next generation's points, each within the cube.
    fn ask(&mut self, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>>;
    /// The objectives of the points last asked, in their order (`+∞` for a rejected one).
    fn tell(&mut self, points: &[Vec<f64>], objectives: &[f64]);
}

/// The optimiser of `method` for an `n`-dimensional cube, started at `start` (the input
/// configuration's own point), sized for `budget` evaluations.
pub fn new(method: Method, start: &[f64], budget: usize) -> Box<dyn Optimiser> {
    match method {
        Method::Ga => Box::new(crate::ga::Ga::new(start, budget)),
        Method::De => Box::new(crate::de::De::new(start, budget)),
        Method::CmaEs => Box::new(crate::cmaes::CmaEs::new(start)),
    }
}

/// A uniform draw in [0, 1).
pub(crate) fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    rng.random::<f64>()
}

/// A standard normal draw.
pub(crate) fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// A point drawn uniformly in the cube.
pub(crate) fn uniform_point(n: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
    (0..n).map(|_| uniform(rng)).collect()
}

/// The indices of `objectives` from best to worst (ties by index, so the order is fixed).
pub(crate) fn ranking(objectives: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..objectives.len()).collect();
    idx.sort_by(|&a, &b| objectives[a].total_cmp(&objectives[b]).then(a.cmp(&b)));
    idx
}

/// The default of `--optimiser`: the winner of the comparison in docs/tuning.md.
pub const DEFAULT_METHOD: Method = Method::CmaEs;
