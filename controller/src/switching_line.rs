//! The switching line `s = c e + ė` (Eq. 3) and the distance of the error state from it (Eq. 10).

/// The switching line of one axis, `s = c e + ė` (Eq. 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchingLine {
    c_per_s: f64,
    inv_norm: f64,
}

impl SwitchingLine {
    /// The line of slope `c_per_s` (validated positive by the config).
    pub fn new(c_per_s: f64) -> Self {
        Self {
            c_per_s,
            inv_norm: 1.0 / (c_per_s * c_per_s + 1.0).sqrt(),
        }
    }

    /// The slope c.
    pub fn c_per_s(&self) -> f64 {
        self.c_per_s
    }

    /// `s = c e + ė` (Eq. 3), with `e = θ − θd` and `ė = θ̇ − θ̇d` (Eq. 2).
    pub fn s(&self, e_rad: f64, ed_rad_s: f64) -> f64 {
        self.c_per_s * e_rad + ed_rad_s
    }

    /// `D = |s| / √(c² + 1)` (Eq. 10): the distance of (e, ė) from the line in the phase plane,
    /// the paper's measure of chattering.
    pub fn distance(&self, s: f64) -> f64 {
        s.abs() * self.inv_norm
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn s_and_distance_follow_eqs_3_and_10() {
        let line = SwitchingLine::new(4.0);
        assert_eq!(line.s(0.01, -0.02), 4.0 * 0.01 - 0.02);
        // The point (e, ė) = (1, 0) lies 4/sqrt(17) from the line 4 e + ė = 0.
        assert!((line.distance(line.s(1.0, 0.0)) - 4.0 / 17f64.sqrt()).abs() < 1e-15);
        assert_eq!(line.distance(-2.0), line.distance(2.0));
    }
}
