//! The hybrid control hierarchy of Section 2.1 for the two axes of the arm.
//!
//! Axis 1 is the highest order and slides from the start. Axis 2 runs proportional control
//! `u2 = −K e2` until axis 1 is in quasi-sliding mode, `|s1| < ε`; from then on axis 2 slides too,
//! and stays sliding (latched) until [`Hierarchy::reset`], even if `|s1|` grows again. It applies
//! to both sliding laws, not to the PD baseline.

use crate::config::HierarchyConfig;

/// The hierarchy's state: whether axis 2 has entered sliding mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hierarchy {
    axis2_proportional_gain_v_per_rad: f64,
    axis1_sliding_entry_s: f64,
    axis2_sliding: bool,
}

impl Hierarchy {
    /// A hierarchy with axis 2 under proportional control.
    pub fn new(cfg: &HierarchyConfig) -> Self {
        Self {
            axis2_proportional_gain_v_per_rad: cfg.axis2_proportional_gain_v_per_rad,
            axis1_sliding_entry_s: cfg.axis1_sliding_entry_s,
            axis2_sliding: false,
        }
    }

    /// Advances the hierarchy with this tick's `s1`; returns whether axis 2 slides this tick.
    pub fn update(&mut self, s1: f64) -> bool {
        if s1.abs() < self.axis1_sliding_entry_s {
            self.axis2_sliding = true;
        }
        self.axis2_sliding
    }

    /// Takes over the latch of the hierarchy this one replaces (new gains, same run).
    pub fn keep_latch(&mut self, axis2_sliding: bool) {
        self.axis2_sliding = axis2_sliding;
    }

    /// Whether axis 2 has entered sliding mode.
    pub fn axis2_sliding(&self) -> bool {
        self.axis2_sliding
    }

    /// The proportional law of axis 2 before it slides: `u2 = −K e2`.
    pub fn axis2_proportional_v(&self, e2_rad: f64) -> f64 {
        -self.axis2_proportional_gain_v_per_rad * e2_rad
    }

    /// Back to the start: axis 2 under proportional control.
    pub fn reset(&mut self) {
        self.axis2_sliding = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis2_slides_once_s1_is_inside_the_band_and_stays_until_reset() {
        let mut h = Hierarchy::new(&HierarchyConfig {
            axis2_proportional_gain_v_per_rad: 10.0,
            axis1_sliding_entry_s: 0.05,
        });
        assert!(!h.update(0.3));
        assert!(!h.update(-0.05), "the band is strict: |s1| < 0.05");
        assert!(h.update(-0.049));
        assert!(h.update(2.0), "latched");
        h.reset();
        assert!(!h.axis2_sliding());
        assert!(!h.update(2.0));
        assert_eq!(h.axis2_proportional_v(0.01), -0.1);
    }
}
