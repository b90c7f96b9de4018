//! Chattering metrics (docs/model.md, "Metrics") that need no filter: total variation of `u`, sign
//! changes of `s`, the dead zone and the share of ticks per controller region.
//!
//! The high-pass RMS of `u` and of the joint velocity are in [`highpass`](super::highpass).
//! Rates are per second of the window, T_total = number of samples × `period_s`; an empty window
//! gives 0.

use serde::{Deserialize, Serialize};

use super::stats::mean;

/// Duration of `n` samples, s.
fn window_s(n: usize, period_s: f64) -> f64 {
    n as f64 * period_s
}

/// Total variation of `u` per second: Σ|u_(k+1) − u_k| / T_total, T_total = `u.len()` ×
/// `period_s`. In the unit of `u` per second (V/s for volts). 0 for fewer than two samples.
pub fn total_variation_per_s(u: &[f64], period_s: f64) -> f64 {
    if u.len() < 2 {
        return 0.0;
    }
    let tv: f64 = u.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
    tv / window_s(u.len(), period_s)
}

/// Number of sign changes of `s`: consecutive nonzero signs that differ, exact zeros skipped
/// (`+, 0, −` is one change; `+, 0, +` none). NaN counts as a zero. `-0.0` is a zero.
pub fn sign_changes(s: &[f64]) -> usize {
    let mut last_positive: Option<bool> = None;
    let mut changes = 0;
    for &v in s {
        let positive = if v > 0.0 {
            true
        } else if v < 0.0 {
            false
        } else {
            continue;
        };
        if last_positive.is_some_and(|p| p != positive) {
            changes += 1;
        }
        last_positive = Some(positive);
    }
    changes
}

/// Sign changes of `s` ([`sign_changes`]) per second: count / T_total, T_total = `s.len()` ×
/// `period_s`. 0 for an empty `s`.
pub fn sign_changes_per_s(s: &[f64], period_s: f64) -> f64 {
    if s.is_empty() {
        return 0.0;
    }
    sign_changes(s) as f64 / window_s(s.len(), period_s)
}

/// Mean of `d` over the ticks inside the dead zone (`in_dead_zone[k]`); `None` when there are none.
/// Pairs `d[k]` with `in_dead_zone[k]`; a longer slice's extra samples are ignored.
pub fn mean_in_dead_zone(d: &[f64], in_dead_zone: &[bool]) -> Option<f64> {
    mean(
        d.iter()
            .zip(in_dead_zone)
            .filter(|(_, inside)| **inside)
            .map(|(d, _)| *d),
    )
}

/// Share of ticks inside the dead zone, in [0, 1]; 0 for an empty window.
pub fn dead_zone_share(in_dead_zone: &[bool]) -> f64 {
    if in_dead_zone.is_empty() {
        return 0.0;
    }
    in_dead_zone.iter().filter(|inside| **inside).count() as f64 / in_dead_zone.len() as f64
}

/// Share of the ticks spent in one controller region.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RegionShare {
    /// Region code, as the controller crate defines it.
    pub region: u8,
    /// Share of the window's ticks in that region, in (0, 1].
    pub share: f64,
}

/// Share of ticks in each region that occurs in `regions`, by ascending region code; regions never
/// visited are left out, so the shares add up to 1. Empty for an empty window.
pub fn region_shares(regions: &[u8]) -> Vec<RegionShare> {
    let mut counts = [0_usize; 256];
    for &r in regions {
        counts[usize::from(r)] += 1;
    }
    let n = regions.len() as f64;
    (0..=u8::MAX)
        .zip(counts)
        .filter(|(_, count)| *count > 0)
        .map(|(region, count)| RegionShare {
            region,
            share: count as f64 / n,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn total_variation_of_a_square_wave() {
        // ±1 V, toggling every 10 ticks, 1000 ticks at 1 ms: 99 steps of 2 V in 1 s = 198 V/s.
        let u: Vec<f64> = (0..1000)
            .map(|k| if (k / 10) % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert_eq!(total_variation_per_s(&u, 0.001), 198.0);
        // The same at 2 ms lasts 2 s: 99 V/s.
        assert_eq!(total_variation_per_s(&u, 0.002), 99.0);
        // A ramp of 0.5 V per tick over 4 ticks of 0.25 s: 1.5 V in 1 s.
        assert_eq!(total_variation_per_s(&[0.0, 0.5, 1.0, 1.5], 0.25), 1.5);
    }

    #[test]
    fn total_variation_of_short_windows_is_zero() {
        assert_eq!(total_variation_per_s(&[], 0.001), 0.0);
        assert_eq!(total_variation_per_s(&[5.0], 0.001), 0.0);
        assert_eq!(total_variation_per_s(&[5.0; 100], 0.001), 0.0);
    }

    #[test]
    fn sign_changes_skip_zeros() {
        let s = [
            1.0, 0.0, 0.0, -1.0, -2.0, 0.0, 3.0, 0.0, 0.0, 0.0, 4.0, -1.0,
        ];
        // + → − (across two zeros), − → + (across one), + → + (across three: none), + → −.
        assert_eq!(sign_changes(&s), 3);
        // 12 samples of 10 ms = 0.12 s: 25 per second.
        assert!((sign_changes_per_s(&s, 0.01) - 25.0).abs() < 1e-12);
        assert_eq!(sign_changes(&[0.0, 0.0, -1.0, 0.0, 1.0]), 1);
        assert_eq!(sign_changes(&[-0.0, 1.0, -0.0, 0.0, 1.0]), 0);
        assert_eq!(sign_changes(&[1.0, f64::NAN, -1.0]), 1);
        assert_eq!(sign_changes(&[1.0, -1.0, 1.0, -1.0]), 3);
        assert_eq!(sign_changes(&[0.0; 5]), 0);
        assert_eq!(sign_changes(&[]), 0);
        assert_eq!(sign_changes_per_s(&[], 0.001), 0.0);
    }

    #[test]
    fn dead_zone_mean_and_share() {
        let d = [0.5, 0.001, 0.003, 0.9, 0.002];
        let inside = [false, true, true, false, true];
        let m = mean_in_dead_zone(&d, &inside).expect("three ticks inside");
        assert!((m - 0.002).abs() < 1e-15, "{m}");
        assert_eq!(dead_zone_share(&inside), 0.6);
        assert_eq!(mean_in_dead_zone(&d, &[false; 5]), None);
        assert_eq!(mean_in_dead_zone(&[], &[]), None);
        assert_eq!(dead_zone_share(&[]), 0.0);
    }

    #[test]
    fn region_shares_count_each_code() {
        let shares = region_shares(&[2, 0, 2, 7, 2, 0, 2, 2]);
        assert_eq!(
            shares,
            vec![
                RegionShare {
                    region: 0,
                    share: 0.25
                },
                RegionShare {
                    region: 2,
                    share: 0.625
                },
                RegionShare {
                    region: 7,
                    share: 0.125
                },
            ]
        );
        assert!(region_shares(&[]).is_empty());
        assert_eq!(region_shares(&[255]).len(), 1);
    }
}
