//! Motor encoder counts ↔ joint angles: `[plant.bridge.axis1]`, `[plant.bridge.axis2]`.
//!
//! ```text
//! q_rad    = direction · 2π · (counts − zero_offset_counts) / (counts_per_rev · gear_ratio)
//! qd_rad_s = direction · 2π · counts_per_s               / (counts_per_rev · gear_ratio)
//! ```
//!
//! The inverse (angle → nearest count, rad/s → nearest count/s) saturates at the `i32` range of
//! the protocol's fields. The device emulator uses angle → count only: the velocity it reports is
//! the difference of its counts ([`crate::encoder_board`]), as a board's, never a converted
//! exact velocity.

use config_rules::{InvalidKey, Rule, count_in_range};
use serde::{Deserialize, Serialize};

/// One axis's calibration (a table `[plant.bridge.axisN]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisCalibration {
    /// Encoder counts per motor turn. At least 1.
    pub counts_per_rev: u32,
    /// Motor turns per joint turn. Positive (the sign is `direction`'s).
    pub gear_ratio: f64,
    /// Encoder counts at q = 0. Within the `i32` range the encoder reports.
    pub zero_offset_counts: i64,
    /// +1 or −1: the sign of q per count.
    pub direction: i8,
}

impl AxisCalibration {
    /// Checks every value; keys are relative to the axis table (`direction`).
    pub fn validate(&self) -> Rule {
        count_in_range("counts_per_rev", self.counts_per_rev, 1, u32::MAX)?;
        config_rules::positive_at_most("gear_ratio", self.gear_ratio, 10_000.0)?;
        let counts_per_joint_rev = f64::from(self.counts_per_rev) * self.gear_ratio;
        if !counts_per_joint_rev.is_finite() {
            return Err(InvalidKey::new(
                "gear_ratio",
                format!(
                    "counts_per_rev × gear_ratio must be a finite number (got {} × {})",
                    self.counts_per_rev, self.gear_ratio
                ),
            ));
        }
        count_in_range(
            "zero_offset_counts",
            self.zero_offset_counts,
            i64::from(i32::MIN),
            i64::from(i32::MAX),
        )?;
        if self.direction == 1 || self.direction == -1 {
            Ok(())
        } else {
            Err(InvalidKey::new(
                "direction",
                format!("must be 1 or -1 (got {})", self.direction),
            ))
        }
    }

    /// Joint radians per encoder count, with the sign of `direction`.
    pub fn rad_per_count(&self) -> f64 {
        f64::from(self.direction) * std::f64::consts::TAU
            / (f64::from(self.counts_per_rev) * self.gear_ratio)
    }

    /// The joint angle of an encoder reading.
    pub fn q_rad(&self, counts: i32) -> f64 {
        // Exact in i64 (and in f64: |difference| < 2^33 < 2^53) for a validated offset.
        let from_zero = i64::from(counts).saturating_sub(self.zero_offset_counts);
        from_zero as f64 * self.rad_per_count()
    }

    /// The joint velocity of an encoder velocity.
    pub fn qd_rad_s(&self, counts_per_s: i32) -> f64 {
        f64::from(counts_per_s) * self.rad_per_count()
    }

    /// The encoder count nearest to `q_rad`, saturating at the `i32` range; NaN reads as q = 0.
    pub fn counts(&self, q_rad: f64) -> i32 {
        let q_rad = if q_rad.is_nan() { 0.0 } else { q_rad };
        let counts = (q_rad / self.rad_per_count()).round() + self.zero_offset_counts as f64;
        // `as` saturates at the i32 range (and would map NaN to 0).
        counts as i32
    }

    /// The encoder velocity (counts/s) nearest to `qd_rad_s`, saturating at the `i32` range; NaN
    /// reads as 0.
    pub fn counts_per_s(&self, qd_rad_s: f64) -> i32 {
        (qd_rad_s / self.rad_per_count()).round() as i32
    }
}

/// Both axes' calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Axis 1 and axis 2.
    pub axes: [AxisCalibration; 2],
}

impl Calibration {
    /// The pair `axis1`, `axis2`.
    pub fn new(axis1: AxisCalibration, axis2: AxisCalibration) -> Self {
        Self {
            axes: [axis1, axis2],
        }
    }

    /// Joint angles of both encoder readings.
    pub fn q_rad(&self, counts: [i32; 2]) -> [f64; 2] {
        [self.axes[0].q_rad(counts[0]), self.axes[1].q_rad(counts[1])]
    }

    /// Joint velocities of both encoder velocities.
    pub fn qd_rad_s(&self, counts_per_s: [i32; 2]) -> [f64; 2] {
        [
            self.axes[0].qd_rad_s(counts_per_s[0]),
            self.axes[1].qd_rad_s(counts_per_s[1]),
        ]
    }

    /// Nearest encoder counts of both joint angles (the emulator's direction).
    pub fn counts(&self, q_rad: [f64; 2]) -> [i32; 2] {
        [self.axes[0].counts(q_rad[0]), self.axes[1].counts(q_rad[1])]
    }

    /// Nearest encoder velocities of both joint velocities (a board with a velocity sensor of
    /// its own would report these; the device emulator does not).
    pub fn counts_per_s(&self, qd_rad_s: [f64; 2]) -> [i32; 2] {
        [
            self.axes[0].counts_per_s(qd_rad_s[0]),
            self.axes[1].counts_per_s(qd_rad_s[1]),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{PI, TAU};

    fn axis(counts_per_rev: u32, gear_ratio: f64, zero: i64, direction: i8) -> AxisCalibration {
        AxisCalibration {
            counts_per_rev,
            gear_ratio,
            zero_offset_counts: zero,
            direction,
        }
    }

    /// Equal up to f64 rounding of the product and quotient (a few ulps of values below 10).
    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn one_joint_turn_is_counts_per_rev_times_gear() {
        let a = axis(4096, 100.0, 0, 1);
        assert!(close(a.q_rad(409_600), TAU));
        assert!(close(a.q_rad(204_800), PI));
        assert!(close(a.q_rad(-102_400), -PI / 2.0));
        assert!(close(a.qd_rad_s(409_600), TAU));
        // The gear divides: the same counts through a gear of 80 are 100/80 as far.
        let b = axis(4096, 80.0, 0, 1);
        assert!(close(b.q_rad(409_600), TAU * 100.0 / 80.0));
        assert!(close(b.q_rad(327_680), TAU));
    }

    #[test]
    fn direction_flips_the_sign() {
        let plus = axis(4096, 80.0, 0, 1);
        let minus = axis(4096, 80.0, 0, -1);
        assert_eq!(minus.q_rad(1234), -plus.q_rad(1234));
        assert_eq!(minus.qd_rad_s(-99), -plus.qd_rad_s(-99));
        assert_eq!(minus.counts(0.5), -plus.counts(0.5));
    }

    #[test]
    fn offset_is_the_count_at_zero_and_does_not_touch_velocity() {
        let a = axis(4096, 100.0, 1000, 1);
        assert_eq!(a.q_rad(1000), 0.0);
        assert!(close(a.q_rad(1000 + 409_600), TAU));
        assert_eq!(a.counts(0.0), 1000);
        assert_eq!(a.counts(TAU), 1000 + 409_600);
        assert!(close(a.qd_rad_s(409_600), TAU));
        assert_eq!(a.counts_per_s(TAU), 409_600);
        let b = axis(4096, 100.0, -5000, -1);
        assert_eq!(b.q_rad(-5000), 0.0);
        assert_eq!(b.counts(-TAU), -5000 + 409_600);
    }

    #[test]
    fn round_trip_recovers_counts_and_angles_within_half_a_count() {
        for a in [
            axis(4096, 100.0, 0, 1),
            axis(4096, 80.0, 0, -1),
            axis(1 << 20, 121.0, -77_777, -1),
            axis(500, 3.7, 123_456, 1),
        ] {
            let step = a.rad_per_count().abs();
            for counts in (-2_000_000..2_000_000)
                .step_by(9_973)
                .chain([i32::MIN, i32::MAX])
            {
                assert_eq!(a.counts(a.q_rad(counts)), counts, "{a:?} at {counts}");
                assert_eq!(a.counts_per_s(a.qd_rad_s(counts)), counts, "{a:?}");
            }
            for i in -1000..1000 {
                let q = f64::from(i) * 0.002_7;
                let back = a.q_rad(a.counts(q));
                // Half a count is the quantisation bound; 1e-9 of a count covers f64 rounding.
                assert!((back - q).abs() <= step * (0.5 + 1e-9), "{a:?} at {q}");
                let qd = f64::from(i) * 0.01;
                let back = a.qd_rad_s(a.counts_per_s(qd));
                assert!((back - qd).abs() <= step * (0.5 + 1e-9), "{a:?} at {qd}");
            }
        }
    }

    #[test]
    fn inverse_saturates_at_the_i32_range() {
        let a = axis(4096, 100.0, 0, 1);
        assert_eq!(a.counts(1e9), i32::MAX);
        assert_eq!(a.counts(-1e9), i32::MIN);
        assert_eq!(a.counts(f64::INFINITY), i32::MAX);
        assert_eq!(a.counts(f64::NEG_INFINITY), i32::MIN);
        assert_eq!(a.counts_per_s(1e9), i32::MAX);
        assert_eq!(a.counts_per_s(-1e9), i32::MIN);
        let minus = axis(4096, 100.0, 0, -1);
        assert_eq!(minus.counts(1e9), i32::MIN);
        // An offset pushes the saturation point, not past it.
        let off = axis(4096, 100.0, i64::from(i32::MAX) - 10, 1);
        assert_eq!(off.counts(1.0), i32::MAX);
        // NaN reads as zero.
        assert_eq!(off.counts(f64::NAN), i32::MAX - 10);
        assert_eq!(a.counts_per_s(f64::NAN), 0);
    }

    #[test]
    fn pair_maps_each_axis_with_its_own_table() {
        let cal = Calibration::new(axis(4096, 100.0, 0, 1), axis(4096, 80.0, 0, -1));
        let q = cal.q_rad([409_600, 327_680]);
        assert!(close(q[0], TAU) && close(q[1], -TAU), "{q:?}");
        assert_eq!(cal.counts(q), [409_600, 327_680]);
        let qd = cal.qd_rad_s([409_600, 327_680]);
        assert!(close(qd[0], TAU) && close(qd[1], -TAU), "{qd:?}");
        assert_eq!(cal.counts_per_s([TAU, -TAU]), [409_600, 327_680]);
    }

    #[test]
    fn validation_names_the_bad_key() {
        let ok = axis(4096, 100.0, 0, 1);
        assert_eq!(ok.validate(), Ok(()));
        let key = |a: AxisCalibration| a.validate().unwrap_err();
        assert_eq!(key(axis(0, 100.0, 0, 1)).key, "counts_per_rev");
        assert_eq!(key(axis(4096, 0.0, 0, 1)).key, "gear_ratio");
        assert_eq!(key(axis(4096, -2.0, 0, 1)).key, "gear_ratio");
        assert_eq!(key(axis(4096, f64::NAN, 0, 1)).key, "gear_ratio");
        assert_eq!(key(axis(4096, 1e308, 0, 1)).key, "gear_ratio");
        assert_eq!(key(axis(4096, 1.0, 1 << 40, 1)).key, "zero_offset_counts");
        let e = key(axis(4096, 100.0, 0, 0));
        assert_eq!(e.key, "direction");
        assert_eq!(e.rule, "must be 1 or -1 (got 0)");
        assert_eq!(key(axis(4096, 100.0, 0, 2)).key, "direction");
    }
}
