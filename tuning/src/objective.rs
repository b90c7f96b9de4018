//! The objective: tracking weighed against chattering, over the training scenarios, each figure
//! relative to the input configuration's own (the paper's parameters, for `configs/fsmc.toml`).
//!
//! For scenario `σ` and axis `i`, with the paper's figures as the reference:
//!
//! ```text
//! r = RMS e / RMS e_paper      m = max|e| / max|e|_paper      h = HP u / HP u_paper
//! tracking(σ, i)  = (r + W_MAX · m) / (1 + W_MAX)
//! axis(i)         = mean over σ of tracking(σ, i)
//! excess(σ, i)    = max(0, h / HP_CAP − 1) + max(0, RMS e / (SMC_CAP · RMS e_smc) − 1)
//! f = (mean(tracking) + max(axis(1), axis(2))) / 2 + W_HP · mean(h) + PENALTY · mean(excess)
//! ```
//!
//! `RMS e_smc` is the paper's SMC with two dead zones in the same scenario (the input's gains
//! under Eq. 4): the tuned fuzzy-SMC must track better than it everywhere, so coming within
//! `SMC_CAP` of it costs as chattering above the cap does (the margin, as HP_CAP's, is for the
//! held-out scenarios).
//!
//! The worse axis counts twice, so that the optimiser cannot buy one axis' tracking with the
//! other's: the two axes have separate gains, and both must improve.
//!
//! Chattering is a constraint, not only a weight: the high-pass RMS of u (the chattering measure,
//! `monitor`'s `hp_rms_u_mv`) may not exceed `HP_CAP` of the paper's in any training scenario
//! without a penalty that outweighs any tracking gain. The cap is below 1 so that the held-out
//! scenarios, which the tuner never sees, keep a margin. The paper's point itself scores 1 plus
//! the penalty of its own excess over the cap.

use monitor::RunMetrics;

/// Weight of the max-error ratio against the RMS-error ratio.
pub const W_MAX: f64 = 0.5;
/// The share of the paper's high-pass u a candidate may reach without penalty.
pub const HP_CAP: f64 = 0.85;
/// The share of the reference SMC's RMS e a candidate may reach without penalty.
pub const SMC_CAP: f64 = 0.95;
/// Weight of the mean high-pass ratio (prefers the smoother of two equal trackers).
pub const W_HP: f64 = 0.02;
/// Weight of the mean excess over the cap.
pub const PENALTY: f64 = 50.0;
/// A reference figure below this (mV or mrad) is taken as this, so a ratio stays finite.
const FLOOR: f64 = 1e-9;

/// The three figures of one axis the objective reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisFigures {
    /// RMS tracking error, mrad.
    pub rms_e_mrad: f64,
    /// Largest |e|, mrad.
    pub max_e_mrad: f64,
    /// RMS of the high-passed u (chattering), mV.
    pub hp_rms_u_mv: f64,
}

/// Axis 1, axis 2 of one run.
pub type RunFigures = [AxisFigures; 2];

/// The figures of a run's metrics.
pub fn figures(m: &RunMetrics) -> RunFigures {
    m.axes.map(|a| AxisFigures {
        rms_e_mrad: a.rms_e_mrad,
        max_e_mrad: a.max_e_mrad,
        hp_rms_u_mv: a.hp_rms_u_mv,
    })
}

/// Whether every figure is a finite number.
pub fn finite(f: &RunFigures) -> bool {
    f.iter()
        .all(|a| a.rms_e_mrad.is_finite() && a.max_e_mrad.is_finite() && a.hp_rms_u_mv.is_finite())
}

/// The objective of `runs` (one per training scenario) against `reference` (the paper's, same
/// order) and `smc` (the paper's SMC with two dead zones, same order). Lower is better.
///
/// # Panics
/// If the three have different lengths or are empty: one reference per scenario.
pub fn score(runs: &[RunFigures], reference: &[RunFigures], smc: &[RunFigures]) -> f64 {
    assert_eq!(runs.len(), reference.len(), "one reference per scenario");
    assert_eq!(runs.len(), smc.len(), "one SMC reference per scenario");
    assert!(!runs.is_empty(), "at least one scenario");
    let (mut per_axis, mut hp, mut excess) = ([0.0; 2], 0.0, 0.0);
    for ((run, paper), smc) in runs.iter().zip(reference).zip(smc) {
        for (i, ((a, p), q)) in run.iter().zip(paper).zip(smc).enumerate() {
            let r = a.rms_e_mrad / p.rms_e_mrad.max(FLOOR);
            let m = a.max_e_mrad / p.max_e_mrad.max(FLOOR);
            let h = a.hp_rms_u_mv / p.hp_rms_u_mv.max(FLOOR);
            per_axis[i] += (r + W_MAX * m) / (1.0 + W_MAX);
            hp += h;
            excess += (h / HP_CAP - 1.0).max(0.0);
            excess += (a.rms_e_mrad / (SMC_CAP * q.rms_e_mrad).max(FLOOR) - 1.0).max(0.0);
        }
    }
    let scenarios = runs.len() as f64;
    let n = 2.0 * scenarios;
    let axis = per_axis.map(|t| t / scenarios);
    let tracking = 0.5 * (axis[0] + axis[1]) / 2.0 + 0.5 * axis[0].max(axis[1]);
    tracking + W_HP * hp / n + PENALTY * excess / n
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An SMC reference so far behind that it never costs.
    const FREE: [RunFigures; 1] = [[fig(1e3, 1e3, 1e3), fig(1e3, 1e3, 1e3)]];

    const fn fig(rms: f64, max: f64, hp: f64) -> AxisFigures {
        AxisFigures {
            rms_e_mrad: rms,
            max_e_mrad: max,
            hp_rms_u_mv: hp,
        }
    }

    #[test]
    fn halving_the_errors_halves_the_tracking_term() {
        let paper = [[fig(1.0, 2.0, 0.5), fig(0.8, 1.5, 0.2)]];
        let quiet = 0.5 * HP_CAP;
        let half = [[fig(0.5, 1.0, 0.5 * quiet), fig(0.4, 0.75, 0.2 * quiet)]];
        let f = score(&half, &paper, &FREE);
        assert!((f - (0.5 + W_HP * quiet)).abs() < 1e-12, "{f}");
    }

    #[test]
    fn the_worse_axis_counts_twice() {
        let paper = [[fig(1.0, 1.0, 1.0), fig(1.0, 1.0, 1.0)]];
        let quiet = 0.5 * HP_CAP;
        // Axis 2 four times better and axis 1 unchanged (mean ratio 0.625), against both axes
        // twice better (mean 0.5): the balanced point wins, and the lopsided one pays for its
        // worse axis (1.0) at half weight.
        let lopsided = [[fig(1.0, 1.0, quiet), fig(0.25, 0.25, quiet)]];
        let balanced = [[fig(0.5, 0.5, quiet), fig(0.5, 0.5, quiet)]];
        assert!(score(&balanced, &paper, &FREE) < score(&lopsided, &paper, &FREE));
        let f = score(&lopsided, &paper, &FREE);
        assert!(
            (f - (0.5 * 0.625 + 0.5 * 1.0 + W_HP * quiet)).abs() < 1e-12,
            "{f}"
        );
    }

    #[test]
    fn chattering_above_the_cap_outweighs_any_tracking_gain() {
        let paper = [[fig(1.0, 2.0, 0.5), fig(0.8, 1.5, 0.2)]];
        let at_cap = [[fig(0.5, 1.0, 0.5 * HP_CAP), fig(0.4, 0.75, 0.2 * HP_CAP)]];
        // Perfect tracking with 50 % more chattering than the paper on one axis.
        let loud = [[fig(0.0, 0.0, 0.75), fig(0.0, 0.0, 0.2 * HP_CAP)]];
        assert!(score(&loud, &paper, &FREE) > score(&at_cap, &paper, &FREE) + 1.0);
        // The paper itself: tracking 1, and its own excess over the cap on both axes.
        let own = score(&paper, &paper, &FREE);
        let expected = 1.0 + W_HP + PENALTY * (1.0 / HP_CAP - 1.0);
        assert!((own - expected).abs() < 1e-12, "{own}");
        // Tracking behind the SMC's (axis 1) or within SMC_CAP of it (axis 2) costs like
        // chattering above its cap.
        let smc = [[fig(0.45, 2.0, 9.0), fig(0.4, 1.5, 9.0)]];
        let behind = score(&at_cap, &paper, &smc) - score(&at_cap, &paper, &FREE);
        let excess = (0.5 / (SMC_CAP * 0.45) - 1.0) + (1.0 / SMC_CAP - 1.0);
        assert!((behind - PENALTY * excess / 2.0).abs() < 1e-12, "{behind}");
    }
}
