//! The safety layer: what the bridge enforces whatever the controller asks.
//!
//! - Every command is clamped to ±`voltage_limit_v`; the clamped axes are reported, clamping is
//!   not a fault. A voltage that is not finite (NaN, ±∞) becomes 0 V and is reported as clamped,
//!   not as a fault: the late-command gate before the bridge already rejects and counts such
//!   commands, so one here is the shell's bug, and zero is the only safe value for it.
//! - A joint outside `position_limits_rad`, or with |qd| above `velocity_limit_rad_s`: zero
//!   volts and a latched fault naming the axis and the value.
//! - Encoder plausibility, two checks per axis, each with its own run of implausible samples;
//!   either run reaching `encoder_mismatch_ticks` latches `EncoderMismatch`:
//!   - *velocity*: the position's rate of change since the previous sample against the reported
//!     velocity (the mean of the two samples' velocities, which equals the rate exactly under
//!     constant acceleration); a difference above `encoder_mismatch_rad_s` is implausible. It
//!     catches a frozen position beside a velocity measured on its own (a tachometer, a
//!     board's observer). It cannot catch a board that differences its counts (the
//!     `velocity_counts_per_s` of most boards, and of the device emulator): a frozen count
//!     then reports 0 velocity, and rate and velocity agree;
//!   - *stall*: the encoder count did not change since the previous sample although the board
//!     applied at least `encoder_stall_v` over it, pushing the same way as over the run's
//!     earlier samples (a voltage that changes sign dithers the joint in place: it restarts the
//!     run). A joint pushed above its breakaway voltage moves a count within a few ticks; one
//!     that does not for `encoder_mismatch_ticks` samples has a stuck encoder, or is jammed.
//!     Judged on what any board reports (counts) and what the bridge sent; `encoder_stall_v`
//!     0 turns it off for that axis.
//!
//!   A sample whose tick does not follow the previous one by 1..=[`MAX_RATE_SPAN_TICKS`] is not
//!   judged (no run grows or restarts) and becomes the new reference.
//! - Once tripped, the output is zero until [`SafetyLayer::reset`].
//!
//! Checks run in order position, velocity, encoder; axis 1 before axis 2; the first that trips is
//! the fault.

use crate::config::{BridgeConfig, DEVICE_PERIOD_US};
use crate::fault::BridgeFault;

/// Widest tick span over which the position rate is still compared with the velocity (samples
/// missing in between). Beyond it the rate says little about the velocity at the ends.
pub const MAX_RATE_SPAN_TICKS: u64 = 20;

/// The safety layer's limits (from [`BridgeConfig`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyLimits {
    /// ±clamp per axis (V).
    pub voltage_limit_v: [f64; 2],
    /// `[min, max]` per axis (rad).
    pub position_limits_rad: [[f64; 2]; 2],
    /// |qd| limit per axis (rad/s).
    pub velocity_limit_rad_s: [f64; 2],
    /// Largest plausible |rate − velocity| (rad/s).
    pub encoder_mismatch_rad_s: f64,
    /// Implausible samples in a row that trip.
    pub encoder_mismatch_ticks: u32,
    /// Per axis: the applied voltage (V, magnitude) at or above which an unchanged encoder count
    /// is implausible; 0: no stall check on that axis.
    pub encoder_stall_v: [f64; 2],
}

impl SafetyLimits {
    /// The limits of `[plant.bridge]`.
    pub fn from_config(cfg: &BridgeConfig) -> Self {
        Self {
            voltage_limit_v: cfg.voltage_limit_v,
            position_limits_rad: cfg.position_limits_rad,
            velocity_limit_rad_s: cfg.velocity_limit_rad_s,
            encoder_mismatch_rad_s: cfg.encoder_mismatch_rad_s,
            encoder_mismatch_ticks: cfg.encoder_mismatch_ticks,
            encoder_stall_v: cfg.encoder_stall_v,
        }
    }
}

/// What the safety layer lets through at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyOutput {
    /// The voltage allowed (V): clamped, or zero once tripped.
    pub u_v: [f64; 2],
    /// Axes whose command was clamped (or was not finite).
    pub clamped: [bool; 2],
    /// The fault that tripped at this sample, if one did.
    pub tripped: Option<BridgeFault>,
}

#[derive(Debug, Clone, Copy)]
struct Sample {
    tick: u64,
    q_rad: [f64; 2],
    qd_rad_s: [f64; 2],
}

/// The safety layer. See the module doc.
#[derive(Debug, Clone)]
pub struct SafetyLayer {
    limits: SafetyLimits,
    previous: Option<Sample>,
    mismatch_run: [u32; 2],
    stall_run: [u32; 2],
    /// The sign of the voltage over the stall run's samples (meaningful while it is non-zero).
    stall_push_positive: [bool; 2],
    fault: Option<BridgeFault>,
}

impl SafetyLayer {
    /// A layer that has seen no sample.
    pub fn new(limits: SafetyLimits) -> Self {
        Self {
            limits,
            previous: None,
            mismatch_run: [0; 2],
            stall_run: [0; 2],
            stall_push_positive: [false; 2],
            fault: None,
        }
    }

    /// Checks one sample (device tick, joint angles and velocities) and the command for it.
    /// `applied_u_v` is the voltage the board was told to apply since the previous sample (the
    /// bridge's last answer, zero while the drive may not drive): the stall check's push.
    pub fn check(
        &mut self,
        tick: u64,
        q_rad: [f64; 2],
        qd_rad_s: [f64; 2],
        u_v: [f64; 2],
        applied_u_v: [f64; 2],
    ) -> SafetyOutput {
        let mut clamped = [false; 2];
        let mut out = [0.0; 2];
        for i in 0..2 {
            (out[i], clamped[i]) = clamp(u_v[i], self.limits.voltage_limit_v[i]);
        }
        let found = self
            .limit_violation(q_rad, qd_rad_s)
            .or_else(|| self.encoder_implausible(tick, q_rad, qd_rad_s, applied_u_v));
        self.previous = Some(Sample {
            tick,
            q_rad,
            qd_rad_s,
        });
        let tripped = match (self.fault, found) {
            (None, Some(f)) => {
                self.fault = Some(f);
                Some(f)
            }
            _ => None,
        };
        if self.fault.is_some() {
            out = [0.0; 2];
        }
        SafetyOutput {
            u_v: out,
            clamped,
            tripped,
        }
    }

    fn limit_violation(&self, q_rad: [f64; 2], qd_rad_s: [f64; 2]) -> Option<BridgeFault> {
        for (i, axis) in [1u8, 2].into_iter().enumerate() {
            let [min, max] = self.limits.position_limits_rad[i];
            if q_rad[i].is_nan() || q_rad[i] < min || q_rad[i] > max {
                return Some(BridgeFault::PositionLimit {
                    axis,
                    q_rad: q_rad[i],
                });
            }
        }
        for (i, axis) in [1u8, 2].into_iter().enumerate() {
            if qd_rad_s[i].is_nan() || qd_rad_s[i].abs() > self.limits.velocity_limit_rad_s[i] {
                return Some(BridgeFault::VelocityLimit {
                    axis,
                    qd_rad_s: qd_rad_s[i],
                });
            }
        }
        None
    }

    fn encoder_implausible(
        &mut self,
        tick: u64,
        q_rad: [f64; 2],
        qd_rad_s: [f64; 2],
        applied_u_v: [f64; 2],
    ) -> Option<BridgeFault> {
        let prev = self.previous?;
        let span = tick.wrapping_sub(prev.tick);
        if !(1..=MAX_RATE_SPAN_TICKS).contains(&span) {
            return None;
        }
        let dt_s = (span * DEVICE_PERIOD_US) as f64 * 1e-6;
        let mut found = None;
        for (i, axis) in [1u8, 2].into_iter().enumerate() {
            let rate = (q_rad[i] - prev.q_rad[i]) / dt_s;
            let velocity = 0.5 * (qd_rad_s[i] + prev.qd_rad_s[i]);
            self.mismatch_run[i] = if (rate - velocity).abs() > self.limits.encoder_mismatch_rad_s {
                self.mismatch_run[i].saturating_add(1)
            } else {
                0
            };
            // The same count reads as the same angle, bit for bit: equality is "no count moved".
            let unmoved = q_rad[i] == prev.q_rad[i];
            self.stall_run[i] = self.stall_step(i, unmoved, applied_u_v[i]);
            let run = self.mismatch_run[i].max(self.stall_run[i]);
            if run >= self.limits.encoder_mismatch_ticks && found.is_none() {
                found = Some(BridgeFault::EncoderMismatch { axis });
            }
        }
        found
    }

    /// The stall run of axis `i` after a sample whose count did (not) move, `applied_u_v` having
    /// been applied over it.
    fn stall_step(&mut self, i: usize, unmoved: bool, applied_u_v: f64) -> u32 {
        let threshold_v = self.limits.encoder_stall_v[i];
        let pushed = threshold_v > 0.0 && applied_u_v.abs() >= threshold_v;
        if !(unmoved && pushed) {
            return 0;
        }
        let positive = applied_u_v > 0.0;
        let run = if self.stall_run[i] > 0 && self.stall_push_positive[i] != positive {
            0
        } else {
            self.stall_run[i]
        };
        self.stall_push_positive[i] = positive;
        run.saturating_add(1)
    }

    /// The latched fault.
    pub fn fault(&self) -> Option<BridgeFault> {
        self.fault
    }

    /// Samples in a row so far whose position rate disagreed with the reported velocity, per
    /// axis.
    pub fn mismatch_run(&self) -> [u32; 2] {
        self.mismatch_run
    }

    /// Samples in a row so far whose count did not move under at least `encoder_stall_v`, per
    /// axis.
    pub fn stall_run(&self) -> [u32; 2] {
        self.stall_run
    }

    /// Clears the latched fault and the plausibility history (an operator's reset).
    pub fn reset(&mut self) {
        self.fault = None;
        self.previous = None;
        self.mismatch_run = [0; 2];
        self.stall_run = [0; 2];
    }
}

/// `u_v` within ±`limit_v`, and whether it had to be changed. Not finite: 0 V, changed. Never
/// panics, whatever the limit.
fn clamp(u_v: f64, limit_v: f64) -> (f64, bool) {
    if !u_v.is_finite() {
        return (0.0, true);
    }
    if u_v > limit_v {
        (limit_v, true)
    } else if u_v < -limit_v {
        (-limit_v, true)
    } else {
        (u_v, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> SafetyLimits {
        SafetyLimits {
            voltage_limit_v: [10.0, 8.0],
            position_limits_rad: [[-2.6, 2.6], [0.3, 2.8]],
            velocity_limit_rad_s: [3.0, 2.0],
            encoder_mismatch_rad_s: 0.5,
            encoder_mismatch_ticks: 50,
            encoder_stall_v: [0.0; 2],
        }
    }

    /// No voltage applied since the previous sample: the stall check has nothing to judge.
    const IDLE: [f64; 2] = [0.0; 2];

    const HOME: [f64; 2] = [0.0, 1.0];

    #[test]
    fn commands_beyond_the_limit_are_clamped_and_reported_without_fault() {
        let mut s = SafetyLayer::new(limits());
        let out = s.check(0, HOME, [0.0; 2], [12.0, -8.5], IDLE);
        assert_eq!(out.u_v, [10.0, -8.0]);
        assert_eq!(out.clamped, [true, true]);
        assert_eq!(out.tripped, None);
        let out = s.check(1, HOME, [0.0; 2], [-9.99, 8.0], IDLE);
        assert_eq!(out.u_v, [-9.99, 8.0]);
        assert_eq!(out.clamped, [false, false]);
        assert_eq!(s.fault(), None);
    }

    #[test]
    fn non_finite_commands_become_zero_and_count_as_clamped() {
        let mut s = SafetyLayer::new(limits());
        let out = s.check(0, HOME, [0.0; 2], [f64::NAN, f64::INFINITY], IDLE);
        assert_eq!(out.u_v, [0.0, 0.0]);
        assert_eq!(out.clamped, [true, true]);
        let out = s.check(1, HOME, [0.0; 2], [f64::NEG_INFINITY, 1.0], IDLE);
        assert_eq!(out.u_v, [0.0, 1.0]);
        assert_eq!(out.clamped, [true, false]);
        assert_eq!(s.fault(), None);
    }

    #[test]
    fn crossing_a_position_limit_zeroes_and_latches_until_reset() {
        let mut s = SafetyLayer::new(limits());
        // On the limit is inside.
        let out = s.check(0, [0.0, 2.8], [0.0; 2], [5.0, 5.0], IDLE);
        assert_eq!((out.u_v, out.tripped), ([5.0, 5.0], None));
        let out = s.check(1, [0.0, 2.8001], [0.0; 2], [5.0, 5.0], IDLE);
        assert_eq!(out.u_v, [0.0, 0.0]);
        assert_eq!(
            out.tripped,
            Some(BridgeFault::PositionLimit {
                axis: 2,
                q_rad: 2.8001
            })
        );
        // Back inside: still zero, still the first fault, not tripped again.
        for k in 2..100 {
            let out = s.check(k, HOME, [0.0; 2], [5.0, 5.0], IDLE);
            assert_eq!((out.u_v, out.tripped), ([0.0, 0.0], None));
        }
        assert!(matches!(
            s.fault(),
            Some(BridgeFault::PositionLimit { axis: 2, .. })
        ));
        s.reset();
        assert_eq!(s.fault(), None);
        let out = s.check(100, HOME, [0.0; 2], [5.0, 5.0], IDLE);
        assert_eq!((out.u_v, out.tripped), ([5.0, 5.0], None));
        // Below the lower limit of axis 1.
        let out = s.check(101, [-2.61, 1.0], [0.0; 2], [5.0, 5.0], IDLE);
        assert_eq!(
            out.tripped,
            Some(BridgeFault::PositionLimit {
                axis: 1,
                q_rad: -2.61
            })
        );
    }

    #[test]
    fn velocity_limit_trips_on_either_sign() {
        let mut s = SafetyLayer::new(limits());
        let out = s.check(0, HOME, [-3.0, 2.0], [1.0, 1.0], IDLE);
        assert_eq!((out.u_v, out.tripped), ([1.0, 1.0], None));
        let mut s = SafetyLayer::new(limits());
        let out = s.check(0, HOME, [0.0, -2.01], [1.0, 1.0], IDLE);
        assert_eq!(out.u_v, [0.0, 0.0]);
        assert_eq!(
            out.tripped,
            Some(BridgeFault::VelocityLimit {
                axis: 2,
                qd_rad_s: -2.01
            })
        );
        let out = s.check(1, HOME, [0.0; 2], [1.0, 1.0], IDLE);
        assert_eq!(out.u_v, [0.0, 0.0]);
    }

    #[test]
    fn a_position_that_follows_its_velocity_is_plausible() {
        let mut s = SafetyLayer::new(limits());
        // Constant acceleration 20 rad/s² on axis 1 from 1 rad/s, 1 ms ticks, for 0.05 s.
        for k in 0..50u64 {
            let t = k as f64 * 1e-3;
            let q = [0.1 + t + 10.0 * t * t, 1.0 - 0.4 * t];
            let qd = [1.0 + 20.0 * t, -0.4];
            let out = s.check(k, q, qd, [1.0, 1.0], IDLE);
            assert_eq!(out.tripped, None, "at {k}");
        }
        assert_eq!(s.mismatch_run(), [0, 0]);
    }

    #[test]
    fn stuck_encoder_trips_after_exactly_encoder_mismatch_ticks() {
        let mut s = SafetyLayer::new(limits());
        // Axis 2's position frozen at 1.5 rad while it reports 1 rad/s.
        s.check(0, [0.0, 1.5], [0.0, 1.0], [1.0, 1.0], IDLE);
        for k in 1..50 {
            let out = s.check(k, [0.0, 1.5], [0.0, 1.0], [1.0, 1.0], IDLE);
            assert_eq!(out.tripped, None, "at {k}");
            assert_eq!(out.u_v, [1.0, 1.0]);
        }
        assert_eq!(s.mismatch_run(), [0, 49]);
        let out = s.check(50, [0.0, 1.5], [0.0, 1.0], [1.0, 1.0], IDLE);
        assert_eq!(out.tripped, Some(BridgeFault::EncoderMismatch { axis: 2 }));
        assert_eq!(out.u_v, [0.0, 0.0]);
    }

    fn with_stall(encoder_stall_v: [f64; 2]) -> SafetyLayer {
        SafetyLayer::new(SafetyLimits {
            encoder_stall_v,
            ..limits()
        })
    }

    #[test]
    fn a_stuck_encoder_behind_a_differencing_board_trips_the_stall_check_not_the_velocity_check() {
        let mut s = with_stall([0.1, 0.1]);
        // Axis 2's count frozen at 1.5 rad, and the board's difference of it 0, while the board
        // applies 0.5 V to it; axis 1 moves as its velocity says under 2 V.
        let q = |k: u64| [0.001 * k as f64, 1.5];
        s.check(0, q(0), [1.0, 0.0], [2.0, 0.5], [2.0, 0.5]);
        for k in 1..50 {
            let out = s.check(k, q(k), [1.0, 0.0], [2.0, 0.5], [2.0, 0.5]);
            assert_eq!(out.tripped, None, "at {k}");
        }
        assert_eq!(s.mismatch_run(), [0, 0], "rate and velocity agree");
        assert_eq!(s.stall_run(), [0, 49]);
        let out = s.check(50, q(50), [1.0, 0.0], [2.0, 0.5], [2.0, 0.5]);
        assert_eq!(out.tripped, Some(BridgeFault::EncoderMismatch { axis: 2 }));
        assert_eq!(out.u_v, [0.0, 0.0]);
        // Without the stall check the same samples never trip.
        let mut s = with_stall([0.1, 0.0]);
        for k in 0..200 {
            let out = s.check(k, q(k), [1.0, 0.0], [2.0, 0.5], [2.0, 0.5]);
            assert_eq!(out.tripped, None, "at {k}");
        }
    }

    #[test]
    fn only_a_push_of_one_sign_at_or_above_the_stall_voltage_builds_the_stall_run() {
        let mut s = with_stall([0.2, 0.1]);
        s.check(0, HOME, [0.0; 2], IDLE, IDLE);
        // Below the threshold on axis 1, at it on axis 2.
        for k in 1..=10 {
            s.check(k, HOME, [0.0; 2], IDLE, [-0.199, -0.1]);
        }
        assert_eq!(s.stall_run(), [0, 10]);
        // A push that changes sign dithers the joint in place: the run restarts at 1.
        s.check(11, HOME, [0.0; 2], IDLE, [0.3, 0.1]);
        assert_eq!(s.stall_run(), [1, 1]);
        s.check(12, HOME, [0.0; 2], IDLE, [0.3, 0.1]);
        assert_eq!(s.stall_run(), [2, 2]);
        // A sample below the threshold restarts it; so does one count of motion.
        s.check(13, HOME, [0.0; 2], IDLE, [0.1, 0.0]);
        assert_eq!(s.stall_run(), [0, 0]);
        s.check(14, HOME, [0.0; 2], IDLE, [0.3, 0.1]);
        assert_eq!(s.stall_run(), [1, 1]);
        s.check(15, [1e-5, 1.0], [0.0; 2], IDLE, [0.3, 0.1]);
        assert_eq!(s.stall_run(), [0, 2]);
        // A gap too wide to judge holds the run; the next sample adds to it.
        s.check(
            16 + MAX_RATE_SPAN_TICKS,
            [1e-5, 1.0],
            [0.0; 2],
            IDLE,
            [0.3, 0.1],
        );
        assert_eq!(s.stall_run(), [0, 2]);
        s.check(
            17 + MAX_RATE_SPAN_TICKS,
            [1e-5, 1.0],
            [0.0; 2],
            IDLE,
            [0.3, 0.1],
        );
        assert_eq!(s.stall_run(), [1, 3]);
        // Reset clears it.
        s.reset();
        assert_eq!(s.stall_run(), [0, 0]);
    }

    #[test]
    fn a_plausible_sample_restarts_the_mismatch_run() {
        let mut s = SafetyLayer::new(limits());
        s.check(0, HOME, [1.0, 0.0], [0.0; 2], IDLE);
        for k in 1..40 {
            s.check(k, HOME, [1.0, 0.0], [0.0; 2], IDLE);
        }
        assert_eq!(s.mismatch_run(), [39, 0]);
        // One sample where the position moved as the velocity says.
        s.check(40, [0.001, 1.0], [1.0, 0.0], [0.0; 2], IDLE);
        assert_eq!(s.mismatch_run(), [0, 0]);
        for k in 41..90 {
            assert_eq!(
                s.check(k, [0.001, 1.0], [1.0, 0.0], [0.0; 2], IDLE).tripped,
                None
            );
        }
        assert_eq!(
            s.check(90, [0.001, 1.0], [1.0, 0.0], [0.0; 2], IDLE)
                .tripped,
            Some(BridgeFault::EncoderMismatch { axis: 1 })
        );
    }

    #[test]
    fn missing_samples_span_the_rate_and_far_gaps_are_not_judged() {
        let mut s = SafetyLayer::new(limits());
        // Moving at 1 rad/s; a sample 5 ticks later moved 5 mrad: plausible.
        s.check(0, [0.0, 1.0], [1.0, 0.0], [0.0; 2], IDLE);
        s.check(5, [0.005, 1.0], [1.0, 0.0], [0.0; 2], IDLE);
        assert_eq!(s.mismatch_run(), [0, 0]);
        // Stuck for 3 samples, then a gap too wide to judge, then one more: the run holds.
        for k in 6..9 {
            s.check(k, [0.005, 1.0], [1.0, 0.0], [0.0; 2], IDLE);
        }
        assert_eq!(s.mismatch_run(), [3, 0]);
        s.check(
            9 + MAX_RATE_SPAN_TICKS,
            [0.005, 1.0],
            [1.0, 0.0],
            [0.0; 2],
            IDLE,
        );
        assert_eq!(s.mismatch_run(), [3, 0]);
        s.check(
            10 + MAX_RATE_SPAN_TICKS,
            [0.005, 1.0],
            [1.0, 0.0],
            [0.0; 2],
            IDLE,
        );
        assert_eq!(s.mismatch_run(), [4, 0]);
        // A repeated tick is not judged either.
        s.check(
            10 + MAX_RATE_SPAN_TICKS,
            [0.005, 1.0],
            [1.0, 0.0],
            [0.0; 2],
            IDLE,
        );
        assert_eq!(s.mismatch_run(), [4, 0]);
    }

    #[test]
    fn reset_clears_the_plausibility_history() {
        let mut s = SafetyLayer::new(limits());
        s.check(0, HOME, [0.0, 1.0], [0.0; 2], IDLE);
        for k in 1..=50 {
            s.check(k, HOME, [0.0, 1.0], [0.0; 2], IDLE);
        }
        assert_eq!(s.fault(), Some(BridgeFault::EncoderMismatch { axis: 2 }));
        s.reset();
        assert_eq!(s.mismatch_run(), [0, 0]);
        // The first sample after the reset has nothing to compare with.
        let out = s.check(51, HOME, [0.0, 1.0], [2.0; 2], IDLE);
        assert_eq!((out.u_v, out.tripped), ([2.0, 2.0], None));
        assert_eq!(s.mismatch_run(), [0, 0]);
    }
}
