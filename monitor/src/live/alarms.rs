//! Alarms: a figure crossing its threshold raises an alarm, which clears when it falls back
//! below. Each raise is counted and reported once (the shell logs it and shows it).

use serde::{Deserialize, Serialize};

/// What an alarm is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AlarmKind {
    /// High-pass RMS of u above its threshold on axis 1.
    ChatteringAxis1,
    /// ... on axis 2.
    ChatteringAxis2,
    /// Sample→command latency p99 above its threshold.
    Latency,
    /// Deadline misses per second above their threshold.
    DeadlineMisses,
}

impl AlarmKind {
    /// Every kind, in display order.
    pub const ALL: [Self; 4] = [
        Self::ChatteringAxis1,
        Self::ChatteringAxis2,
        Self::Latency,
        Self::DeadlineMisses,
    ];

    /// A short label.
    pub fn label(self) -> &'static str {
        match self {
            Self::ChatteringAxis1 => "chattering axis 1",
            Self::ChatteringAxis2 => "chattering axis 2",
            Self::Latency => "latency",
            Self::DeadlineMisses => "deadline misses",
        }
    }

    fn index(self) -> usize {
        Self::ALL.iter().position(|k| *k == self).unwrap_or(0)
    }
}

/// A change of an alarm's state, with the figure and the threshold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AlarmEvent {
    /// Which alarm.
    pub kind: AlarmKind,
    /// Raised (true) or cleared.
    pub raised: bool,
    /// The figure at the change.
    pub value: f64,
    /// Its threshold.
    pub threshold: f64,
}

/// The state of every alarm.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Alarms {
    active: [bool; 4],
    raised_count: [u64; 4],
}

impl Alarms {
    /// Compares `value` with `threshold` for `kind`; returns the event if the state changed.
    pub fn check(&mut self, kind: AlarmKind, value: f64, threshold: f64) -> Option<AlarmEvent> {
        let i = kind.index();
        let above = value > threshold;
        if above == self.active[i] {
            return None;
        }
        self.active[i] = above;
        if above {
            self.raised_count[i] += 1;
        }
        Some(AlarmEvent {
            kind,
            raised: above,
            value,
            threshold,
        })
    }

    /// Whether `kind` is raised now.
    pub fn is_active(&self, kind: AlarmKind) -> bool {
        self.active[kind.index()]
    }

    /// How many times `kind` was raised.
    pub fn raised(&self, kind: AlarmKind) -> u64 {
        self.raised_count[kind.index()]
    }

    /// Raises of every kind.
    pub fn total_raised(&self) -> u64 {
        self.raised_count.iter().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raises_once_counts_and_clears() {
        let mut a = Alarms::default();
        assert_eq!(a.check(AlarmKind::Latency, 100.0, 500.0), None);
        let e = a.check(AlarmKind::Latency, 600.0, 500.0).unwrap();
        assert!(e.raised && e.value == 600.0);
        assert_eq!(
            a.check(AlarmKind::Latency, 700.0, 500.0),
            None,
            "raised once, not every refresh"
        );
        assert!(a.is_active(AlarmKind::Latency));
        assert!(!a.check(AlarmKind::Latency, 400.0, 500.0).unwrap().raised);
        a.check(AlarmKind::Latency, 900.0, 500.0);
        assert_eq!(a.raised(AlarmKind::Latency), 2);
        assert_eq!(a.raised(AlarmKind::ChatteringAxis1), 0);
        assert_eq!(a.total_raised(), 2);
    }
}
