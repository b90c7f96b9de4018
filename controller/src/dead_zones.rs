//! The two dead zones of the reference SMC: M1 of ψf (Eq. 4) reduced near the switching line.
//!
//! The paper (Section 2.1, Fig. 6) reduces M1 "once the state variable falls into the two dead
//! zones"; they are read as two nested bands on D (Eq. 10): `D ≤ eps1` uses `m1_eps1_v`, the
//! narrower `D ≤ eps2` uses `m1_eps2_v`, elsewhere `m1_v`. M2 is the same everywhere.

use crate::config::DeadZonesConfig;
use crate::region::Region;

/// The two nested dead zones of one axis and the M1 of each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoDeadZones {
    m1_v: f64,
    eps1: f64,
    m1_eps1_v: f64,
    eps2: f64,
    m1_eps2_v: f64,
}

impl TwoDeadZones {
    /// The zones of `cfg` around a law whose M1 outside them is `m1_v`.
    pub fn new(cfg: &DeadZonesConfig, m1_v: f64) -> Self {
        Self {
            m1_v,
            eps1: cfg.eps1,
            m1_eps1_v: cfg.m1_eps1_v,
            eps2: cfg.eps2,
            m1_eps2_v: cfg.m1_eps2_v,
        }
    }

    /// The M1 to use at distance `d` from the switching line, and the region it belongs to.
    /// Both bounds are inclusive: `d == eps1` is in the outer zone.
    pub fn m1_v(&self, d: f64) -> (f64, Region) {
        if d <= self.eps2 {
            (self.m1_eps2_v, Region::DeadZone2)
        } else if d <= self.eps1 {
            (self.m1_eps1_v, Region::DeadZone1)
        } else {
            (self.m1_v, Region::Outside)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zones() -> TwoDeadZones {
        TwoDeadZones::new(
            &DeadZonesConfig {
                eps1: 0.006,
                m1_eps1_v: 0.04,
                eps2: 0.002,
                m1_eps2_v: 0.02,
            },
            0.08,
        )
    }

    #[test]
    fn m1_changes_exactly_at_the_zone_boundaries() {
        let z = zones();
        assert_eq!(z.m1_v(0.0), (0.02, Region::DeadZone2));
        assert_eq!(z.m1_v(0.002), (0.02, Region::DeadZone2));
        assert_eq!(z.m1_v(0.002f64.next_up()), (0.04, Region::DeadZone1));
        assert_eq!(z.m1_v(0.006), (0.04, Region::DeadZone1));
        assert_eq!(z.m1_v(0.006f64.next_up()), (0.08, Region::Outside));
        assert_eq!(z.m1_v(1.0), (0.08, Region::Outside));
    }
}
