//! The references the controller follows: tick-stamped samples that arrive ahead of time, and
//! what to follow when the one due has not come (the planner is late, stopped or dead): a
//! controlled stop. The reference is brought to rest from where the last planned sample left it,
//! at a configured deceleration per axis, and then holds that position — the arm is never asked
//! for a velocity step it cannot follow.
//!
//! Generic over the sample type so the process shell can keep whatever travels with a reference
//! (e.g. the planned tip position) next to it. Pure and allocation-free after construction.

use nalgebra::Vector2;

use crate::JointReference;

/// A reference sample that carries a joint reference.
pub trait Planned: Copy {
    /// Its joint reference.
    fn joint(&self) -> JointReference;
    /// The same sample with another joint reference.
    fn with_joint(self, joint: JointReference) -> Self;
}

impl Planned for JointReference {
    fn joint(&self) -> JointReference {
        *self
    }
    fn with_joint(self, joint: JointReference) -> Self {
        joint
    }
}

/// Where the reference used at a tick came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceSource {
    /// The planner's sample for this tick.
    Planned,
    /// None for this tick: the controlled stop from the last planned sample, then its hold.
    Holding,
}

/// One tick of the controlled stop: each axis's velocity moves towards zero by at most
/// `deceleration_rad_s2 · period_s`, the position integrates it (trapezoid), the acceleration is
/// the velocity change over the tick.
pub fn stopping_step(
    r: &JointReference,
    deceleration_rad_s2: f64,
    period_s: f64,
) -> JointReference {
    let dv = deceleration_rad_s2 * period_s;
    let slow = |v: f64| {
        if v.abs() <= dv {
            0.0
        } else {
            v - dv * v.signum()
        }
    };
    let qd = r.qd_rad_s.map(slow);
    JointReference {
        q_rad: r.q_rad + (r.qd_rad_s + qd) * (0.5 * period_s),
        qd_rad_s: qd,
        qdd_rad_s2: if qd == Vector2::zeros() && r.qd_rad_s == Vector2::zeros() {
            Vector2::zeros()
        } else {
            (qd - r.qd_rad_s) / period_s
        },
    }
}

/// A ring of tick-stamped references plus the controlled-stop policy.
#[derive(Debug, Clone)]
pub struct ReferenceFeed<T: Planned> {
    slots: Vec<Option<(u64, T)>>,
    /// The reference followed at the previous tick (planned or stopping).
    last: Option<T>,
    deceleration_rad_s2: f64,
    period_s: f64,
    held_ticks: u64,
}

impl<T: Planned> ReferenceFeed<T> {
    /// A feed holding up to `capacity` references ahead (≥ 1), stopping at
    /// `deceleration_rad_s2` when they run out, for a loop of period `period_s`.
    pub fn new(capacity: usize, deceleration_rad_s2: f64, period_s: f64) -> Self {
        Self {
            slots: vec![None; capacity.max(1)],
            last: None,
            deceleration_rad_s2,
            period_s,
            held_ticks: 0,
        }
    }

    /// Stores the reference for `tick`, replacing whatever stood `capacity` ticks before it.
    pub fn push(&mut self, tick: u64, value: T) {
        let n = self.slots.len() as u64;
        self.slots[(tick % n) as usize] = Some((tick, value));
    }

    /// The reference for `tick`: the planned one if it has arrived, else the next step of the
    /// controlled stop. `None` only if no reference ever arrived (nothing to stop from).
    pub fn take(&mut self, tick: u64) -> Option<(T, ReferenceSource)> {
        let n = self.slots.len() as u64;
        let (value, source) = match self.slots[(tick % n) as usize] {
            Some((t, value)) if t == tick => (value, ReferenceSource::Planned),
            _ => {
                let last = self.last?;
                self.held_ticks += 1;
                let next = stopping_step(&last.joint(), self.deceleration_rad_s2, self.period_s);
                (last.with_joint(next), ReferenceSource::Holding)
            }
        };
        self.last = Some(value);
        Some((value, source))
    }

    /// How many ticks the ring holds: a reference for a tick `capacity` or more ahead of the one
    /// due would take the due one's slot.
    pub fn capacity(&self) -> usize {
        self.slots.len()
    }

    /// Whether the reference for `tick` is already there.
    pub fn has(&self, tick: u64) -> bool {
        let n = self.slots.len() as u64;
        matches!(self.slots[(tick % n) as usize], Some((t, _)) if t == tick)
    }

    /// Ticks followed on the stop (or its hold) so far.
    pub fn held_ticks(&self) -> u64 {
        self.held_ticks
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(q: f64, qd: f64) -> JointReference {
        JointReference {
            q_rad: Vector2::new(q, -q),
            qd_rad_s: Vector2::new(qd, -qd),
            qdd_rad_s2: Vector2::zeros(),
        }
    }

    const T: f64 = 0.001;

    #[test]
    fn follows_planned_samples_then_stops_and_holds() {
        let mut f = ReferenceFeed::new(4, 4.0, T);
        assert_eq!(
            f.take(0),
            None,
            "nothing to stop from before the first reference"
        );
        f.push(0, r(1.0, 0.0));
        f.push(1, r(1.0, 0.002));
        assert_eq!(f.take(0), Some((r(1.0, 0.0), ReferenceSource::Planned)));
        assert_eq!(f.take(1), Some((r(1.0, 0.002), ReferenceSource::Planned)));
        // The planner stops: 0.002 rad/s at 4 rad/s² is gone in one tick; then a still hold.
        let (a, src) = f.take(2).unwrap();
        assert_eq!(src, ReferenceSource::Holding);
        assert_eq!(a.qd_rad_s, Vector2::zeros());
        assert!((a.q_rad.x - (1.0 + 0.001 * T)).abs() < 1e-15);
        let (b, _) = f.take(3).unwrap();
        assert_eq!(
            (b.q_rad, b.qd_rad_s, b.qdd_rad_s2),
            (a.q_rad, Vector2::zeros(), Vector2::zeros())
        );
        assert_eq!(f.held_ticks(), 2);
        // References come back: planned again.
        f.push(4, r(2.0, 0.1));
        assert_eq!(f.take(4), Some((r(2.0, 0.1), ReferenceSource::Planned)));
    }

    #[test]
    fn the_stop_from_speed_is_a_ramp_of_the_configured_deceleration() {
        let (v0, a) = (0.72, 4.0);
        let mut f = ReferenceFeed::new(8, a, T);
        f.push(0, r(0.0, v0));
        f.take(0);
        let mut ticks = 0;
        let mut last = r(0.0, v0);
        loop {
            let (x, _) = f.take(1 + ticks).unwrap();
            ticks += 1;
            assert!(
                x.qd_rad_s.x <= last.qd_rad_s.x && x.qd_rad_s.x >= 0.0,
                "monotone to rest"
            );
            assert!(
                x.qdd_rad_s2.x >= -a - 1e-9,
                "never harder than the deceleration"
            );
            last = x;
            if x.qd_rad_s.x == 0.0 {
                break;
            }
        }
        // v0 / a = 0.18 s; distance v0² / 2a = 64.8 mrad (trapezoid integration).
        assert_eq!(ticks, 180);
        assert!(
            (last.q_rad.x - v0 * v0 / (2.0 * a)).abs() < 1e-3,
            "{}",
            last.q_rad.x
        );
        assert!(
            (last.q_rad.y + v0 * v0 / (2.0 * a)).abs() < 1e-3,
            "both axes, each its own sign"
        );
    }

    #[test]
    fn an_old_sample_in_the_slot_is_not_taken_for_a_new_tick() {
        let mut f = ReferenceFeed::new(4, 4.0, T);
        f.push(1, r(1.0, 0.0));
        assert_eq!(f.take(1).map(|x| x.1), Some(ReferenceSource::Planned));
        // Tick 5 maps to the same slot as tick 1 (capacity 4): it must not reuse it.
        assert!(!f.has(5));
        assert_eq!(f.take(5).map(|x| x.1), Some(ReferenceSource::Holding));
        f.push(5, r(3.0, 0.0));
        assert!(f.has(5) && !f.has(1));
    }
}
