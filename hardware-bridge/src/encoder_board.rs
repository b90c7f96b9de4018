//! [`EncoderBoard`]: the velocity an encoder board reports beside its counts, for the device
//! emulator.
//!
//! A servo-controller board counts encoder edges; it does not measure velocity. What it puts in
//! the state datagram's `velocity_counts_per_s` field is an estimate from the counts. This one is
//! the simplest a board gives, a backward difference over the sample:
//!
//! ```text
//! velocity_k = (counts_k − counts_(k−1)) / T        counts/s, T = DEVICE_PERIOD_US
//! ```
//!
//! of the counts as reported (after any fault the emulator injects: a frozen encoder reports 0).
//! Before the first reading there is no history: the first reading primes it and reports 0 (the
//! arm starts at rest).
//!
//! The protocol's counts are absolute, not a wrapping counter (the calibration saturates at the
//! `i32` range, and the bridge reads a count as an angle), so the arithmetic saturates at the
//! `i32` range: a jump across the whole range reports `i32::MIN` or `i32::MAX`, which the bridge
//! then reads as a joint far beyond its velocity limit. Never panics, allocates nothing.

use crate::config::DEVICE_PERIOD_US;

/// Samples per second of the device's tick (1000 at 1 ms).
pub const SAMPLES_PER_S: i32 = {
    assert!(
        1_000_000 % DEVICE_PERIOD_US == 0,
        "the device period divides a second"
    );
    (1_000_000 / DEVICE_PERIOD_US) as i32
};

/// The velocity estimate of a board that differences its counts. See the module doc.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EncoderBoard {
    /// The previous sample's counts per axis; `None` before the first reading.
    previous_counts: Option<[i32; 2]>,
}

impl EncoderBoard {
    /// A board that has read nothing yet: its first reading reports 0 counts/s.
    pub fn new() -> Self {
        Self::default()
    }

    /// One sample: the counts reported this tick (both axes); returns the velocity to report
    /// beside them (counts/s), `(counts − previous counts) · SAMPLES_PER_S`, saturating at the
    /// `i32` range.
    pub fn read(&mut self, counts: [i32; 2]) -> [i32; 2] {
        let previous = self.previous_counts.unwrap_or(counts);
        self.previous_counts = Some(counts);
        [0, 1].map(|i| {
            counts[i]
                .saturating_sub(previous[i])
                .saturating_mul(SAMPLES_PER_S)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_device_period_is_a_millisecond() {
        assert_eq!(SAMPLES_PER_S, 1000);
    }

    #[test]
    fn the_first_reading_reports_rest() {
        let mut board = EncoderBoard::new();
        assert_eq!(board.read([123_456, -7]), [0, 0]);
        assert_eq!(board.read([123_456, -7]), [0, 0], "at rest: still 0");
    }

    #[test]
    fn constant_motion_of_n_counts_per_tick_reports_n_thousand_counts_per_s() {
        for n in [1, -1, 3, 250, -4096] {
            let mut board = EncoderBoard::new();
            board.read([1000, -1000]);
            for k in 1..100 {
                let counts = [1000 + n * k, -1000 - 2 * n * k];
                assert_eq!(
                    board.read(counts),
                    [n * 1000, -2 * n * 1000],
                    "n {n} at {k}"
                );
            }
        }
    }

    #[test]
    fn a_frozen_encoder_reports_zero_from_its_second_frozen_sample() {
        let mut board = EncoderBoard::new();
        board.read([0, 0]);
        assert_eq!(board.read([5, 7]), [5000, 7000]);
        // Axis 2 freezes at 7 while axis 1 moves on.
        assert_eq!(board.read([10, 7]), [5000, 0]);
        assert_eq!(board.read([15, 7]), [5000, 0]);
    }

    #[test]
    fn jumps_beyond_the_i32_range_saturate_instead_of_panicking() {
        let mut board = EncoderBoard::new();
        board.read([i32::MAX, i32::MIN]);
        assert_eq!(board.read([i32::MIN, i32::MAX]), [i32::MIN, i32::MAX]);
        // A difference within i32 whose rate is not: 3 000 000 counts in 1 ms.
        let mut board = EncoderBoard::new();
        board.read([0, 0]);
        assert_eq!(board.read([3_000_000, -3_000_000]), [i32::MAX, i32::MIN]);
        // The largest rate that fits is exact.
        let mut board = EncoderBoard::new();
        board.read([0, 0]);
        assert_eq!(
            board.read([i32::MAX / 1000, -(i32::MAX / 1000)]),
            [i32::MAX / 1000 * 1000, -(i32::MAX / 1000 * 1000)]
        );
    }
}
