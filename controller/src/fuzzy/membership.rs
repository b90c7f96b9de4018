//! Triangular membership functions (Fig. 9).

/// A triangular fuzzy set `[left foot, peak, right foot]`.
///
/// Membership rises linearly from 0 at the left foot to 1 at the peak and falls back to 0 at the
/// right foot. A foot equal to the peak makes that side a shoulder: membership stays 1 beyond the
/// peak on that side (`[-1, -1, -0.5]` is 1 for every x ≤ −1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    left_foot: f64,
    peak: f64,
    right_foot: f64,
}

impl Triangle {
    /// The set of `[left foot, peak, right foot]`; the error is the broken rule in plain words.
    /// Rules: finite, `left foot ≤ peak ≤ right foot`, `left foot < right foot`.
    pub fn new(points: [f64; 3]) -> Result<Self, String> {
        let [left_foot, peak, right_foot] = points;
        if !points.iter().all(|p| p.is_finite()) {
            return Err(format!("must be three finite numbers (got {points:?})"));
        }
        if !(left_foot <= peak && peak <= right_foot) {
            return Err(format!(
                "must be ordered [left foot <= peak <= right foot] (got {points:?})"
            ));
        }
        if left_foot == right_foot {
            return Err(format!("must have a non-zero width (got {points:?})"));
        }
        Ok(Self {
            left_foot,
            peak,
            right_foot,
        })
    }

    /// The left foot, peak and right foot.
    pub fn points(&self) -> [f64; 3] {
        [self.left_foot, self.peak, self.right_foot]
    }

    /// The membership grade of `x`, in [0, 1].
    pub fn membership(&self, x: f64) -> f64 {
        if x < self.peak {
            if self.left_foot == self.peak {
                1.0
            } else if x <= self.left_foot {
                0.0
            } else {
                (x - self.left_foot) / (self.peak - self.left_foot)
            }
        } else if x > self.peak {
            if self.right_foot == self.peak {
                1.0
            } else if x >= self.right_foot {
                0.0
            } else {
                (self.right_foot - x) / (self.right_foot - self.peak)
            }
        } else {
            1.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_rises_peaks_and_falls() {
        let t = Triangle::new([0.0, 0.5, 1.0]).expect("valid");
        assert_eq!(t.membership(-0.1), 0.0);
        assert_eq!(t.membership(0.0), 0.0);
        assert_eq!(t.membership(0.25), 0.5);
        assert_eq!(t.membership(0.5), 1.0);
        assert_eq!(t.membership(0.875), 0.25);
        assert_eq!(t.membership(1.0), 0.0);
        assert_eq!(t.membership(2.0), 0.0);
    }

    #[test]
    fn degenerate_feet_are_shoulders() {
        let left = Triangle::new([-1.0, -1.0, -0.5]).expect("valid");
        assert_eq!(left.membership(-3.0), 1.0);
        assert_eq!(left.membership(-0.75), 0.5);
        assert_eq!(left.membership(-0.5), 0.0);
        let right = Triangle::new([0.5, 1.0, 1.0]).expect("valid");
        assert_eq!(right.membership(0.75), 0.5);
        assert_eq!(right.membership(5.0), 1.0);
    }

    #[test]
    fn bad_triangles_are_rejected() {
        assert!(Triangle::new([0.0, -0.5, 1.0]).is_err());
        assert!(Triangle::new([0.0, 1.5, 1.0]).is_err());
        assert!(Triangle::new([0.5, 0.5, 0.5]).is_err());
        assert!(Triangle::new([0.0, f64::NAN, 1.0]).is_err());
        assert!(Triangle::new([0.0, 0.0, 1.0]).is_ok());
    }
}
