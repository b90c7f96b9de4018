//! Timing figures of the loop — sample→command latency, wake-up jitter — as percentiles, computed
//! the same way by the launcher's summary and the live monitor. Durations go in as nanoseconds
//! (differences of the messages' CLOCK_MONOTONIC stamps); figures come out in microseconds.

use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};

/// Longest duration recorded exactly (10 s); longer ones are clamped to it.
const MAX_NS: u64 = 10_000_000_000;

/// A distribution of durations.
#[derive(Debug, Clone)]
pub struct Durations {
    histogram: Histogram<u64>,
}

/// Percentiles of a [`Durations`], in microseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Percentiles {
    /// Number of samples.
    pub count: u64,
    /// Median (µs).
    pub p50_us: f64,
    /// 99th percentile (µs).
    pub p99_us: f64,
    /// 99.9th percentile (µs).
    pub p999_us: f64,
    /// Largest (µs).
    pub max_us: f64,
}

impl Default for Durations {
    fn default() -> Self {
        Self::new()
    }
}

impl Durations {
    /// Empty; three significant digits from 1 ns to 10 s.
    pub fn new() -> Self {
        Self {
            histogram: Histogram::new_with_bounds(1, MAX_NS, 3)
                .expect("1 ns to 10 s at 3 digits is a valid histogram"),
        }
    }

    /// Adds one duration (ns); zero counts as 1 ns, beyond 10 s as 10 s.
    pub fn record_ns(&mut self, ns: u64) {
        self.histogram.saturating_record(ns.clamp(1, MAX_NS));
    }

    /// Number of durations recorded.
    pub fn count(&self) -> u64 {
        self.histogram.len()
    }

    /// How many exceeded `ns`.
    pub fn count_above_ns(&self, ns: u64) -> u64 {
        self.histogram.len() - self.histogram.count_between(0, ns)
    }

    /// Forgets every sample (for sliding windows).
    pub fn clear(&mut self) {
        self.histogram.reset();
    }

    /// The percentiles; all zero when empty.
    pub fn percentiles(&self) -> Percentiles {
        if self.histogram.is_empty() {
            return Percentiles::default();
        }
        let us = |ns: u64| ns as f64 / 1e3;
        Percentiles {
            count: self.histogram.len(),
            p50_us: us(self.histogram.value_at_quantile(0.5)),
            p99_us: us(self.histogram.value_at_quantile(0.99)),
            p999_us: us(self.histogram.value_at_quantile(0.999)),
            max_us: us(self.histogram.max()),
        }
    }

    /// Counts per bucket of `width_us` from 0 up to `buckets` buckets (the last one holds
    /// everything beyond), for a histogram plot.
    pub fn buckets(&self, width_us: f64, buckets: usize) -> Vec<u64> {
        let mut out = vec![0; buckets.max(1)];
        let width_ns = (width_us * 1e3).max(1.0);
        for v in self.histogram.iter_recorded() {
            let i = ((v.value_iterated_to() as f64 / width_ns) as usize).min(out.len() - 1);
            out[i] += v.count_at_value();
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_a_known_distribution() {
        let mut d = Durations::new();
        for us in 1..=1000u64 {
            d.record_ns(us * 1000);
        }
        let p = d.percentiles();
        assert_eq!(p.count, 1000);
        // Three significant digits: within 0.1 % of the exact order statistics.
        assert!((p.p50_us - 500.0).abs() <= 0.5, "{p:?}");
        assert!((p.p99_us - 990.0).abs() <= 1.0, "{p:?}");
        assert!((p.p999_us - 999.0).abs() <= 1.0, "{p:?}");
        assert!((p.max_us - 1000.0).abs() <= 1.0, "{p:?}");
        assert_eq!(d.count_above_ns(900_000), 100);
    }

    #[test]
    fn empty_is_zero_and_clear_empties() {
        assert_eq!(Durations::new().percentiles(), Percentiles::default());
        let mut d = Durations::new();
        d.record_ns(5);
        d.clear();
        assert_eq!(d.count(), 0);
    }

    #[test]
    fn buckets_split_and_the_last_takes_the_tail() {
        let mut d = Durations::new();
        for ns in [1_000, 1_500, 12_000, 99_000_000] {
            d.record_ns(ns);
        }
        assert_eq!(d.buckets(10.0, 3), vec![2, 1, 1]);
    }
}
