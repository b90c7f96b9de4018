//! Timing of a job along arc length: a trapezoidal speed profile per piece under a speed limit
//! that is lower on curves, with the speeds at the piece boundaries from a forward and a backward
//! pass (the fastest profile that keeps the limits: tangential |s̈| ≤ a, ṡ ≤ v_max, ṡ²/r ≤ a).
//!
//! Speed is continuous everywhere (the boundary speeds are shared), acceleration steps.

/// Speed limit on a piece of radius `radius_m`: `max_speed_m_s`, lowered so that v²/r ≤ a.
pub fn speed_limit_m_s(max_speed_m_s: f64, max_accel_m_s2: f64, radius_m: f64) -> f64 {
    max_speed_m_s.min((max_accel_m_s2 * radius_m).sqrt())
}

/// Arc length s, speed ṡ and tangential acceleration s̈ at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArcProgress {
    /// Arc length from the piece start, metres.
    pub s_m: f64,
    /// Speed, m/s.
    pub sd_m_s: f64,
    /// Tangential acceleration, m/s².
    pub sdd_m_s2: f64,
}

/// A trapezoid (or triangle) on one piece: v0 up to vp at a, cruise, down to v1 at a.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PieceProfile {
    length_m: f64,
    accel_m_s2: f64,
    v0_m_s: f64,
    peak_m_s: f64,
    v1_m_s: f64,
    t_accel_s: f64,
    t_cruise_s: f64,
    duration_s: f64,
}

impl PieceProfile {
    /// The fastest profile over `length_m` from `v0_m_s` to `v1_m_s` under `limit_m_s` and
    /// `accel_m_s2`. The caller makes the ends feasible: |v1² − v0²| ≤ 2 a L, both ≤ the limit.
    pub fn new(length_m: f64, v0_m_s: f64, v1_m_s: f64, limit_m_s: f64, accel_m_s2: f64) -> Self {
        let a = accel_m_s2;
        let reachable = ((2.0 * a * length_m + v0_m_s * v0_m_s + v1_m_s * v1_m_s) / 2.0).sqrt();
        let peak_m_s = limit_m_s.min(reachable).max(v0_m_s).max(v1_m_s);
        let d_accel = (peak_m_s * peak_m_s - v0_m_s * v0_m_s) / (2.0 * a);
        let d_decel = (peak_m_s * peak_m_s - v1_m_s * v1_m_s) / (2.0 * a);
        let d_cruise = (length_m - d_accel - d_decel).max(0.0);
        let t_accel_s = (peak_m_s - v0_m_s) / a;
        let t_cruise_s = d_cruise / peak_m_s;
        let t_decel_s = (peak_m_s - v1_m_s) / a;
        Self {
            length_m,
            accel_m_s2: a,
            v0_m_s,
            peak_m_s,
            v1_m_s,
            t_accel_s,
            t_cruise_s,
            duration_s: t_accel_s + t_cruise_s + t_decel_s,
        }
    }

    /// Time to run the piece, seconds.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Highest speed on the piece, m/s.
    #[cfg(test)]
    pub fn peak_m_s(&self) -> f64 {
        self.peak_m_s
    }

    /// s, ṡ, s̈ at `t_s` from the piece start, clamped to [0, duration]. Exact at both ends:
    /// s = 0, ṡ = v0 at the start; s = L, ṡ = v1 at the end.
    pub fn at(&self, t_s: f64) -> ArcProgress {
        let a = self.accel_m_s2;
        let t = t_s.clamp(0.0, self.duration_s);
        let decel_from_s = self.t_accel_s + self.t_cruise_s;
        if t < self.t_accel_s {
            ArcProgress {
                s_m: self.v0_m_s * t + 0.5 * a * t * t,
                sd_m_s: self.v0_m_s + a * t,
                sdd_m_s2: a,
            }
        } else if t <= decel_from_s && self.t_cruise_s > 0.0 {
            let d_accel = (self.peak_m_s + self.v0_m_s) / 2.0 * self.t_accel_s;
            ArcProgress {
                s_m: d_accel + self.peak_m_s * (t - self.t_accel_s),
                sd_m_s: self.peak_m_s,
                sdd_m_s2: 0.0,
            }
        } else {
            // Measured back from the end, so that the piece ends exactly at L with v1.
            let u = self.duration_s - t;
            ArcProgress {
                s_m: (self.length_m - self.v1_m_s * u - 0.5 * a * u * u).max(0.0),
                sd_m_s: self.v1_m_s + a * u,
                sdd_m_s2: -a,
            }
        }
    }
}

/// Speeds at the piece boundaries (one more than pieces): zero at the start, the end and every
/// stop, otherwise the lower limit of the two pieces, then lowered so that each piece can
/// accelerate or brake between its ends at `accel_m_s2`.
pub fn boundary_speeds_m_s(
    lengths_m: &[f64],
    limits_m_s: &[f64],
    stops: &[bool],
    accel_m_s2: f64,
) -> Vec<f64> {
    let n = lengths_m.len();
    let mut v = vec![0.0; n + 1];
    for i in 0..n.saturating_sub(1) {
        if !stops[i] {
            v[i + 1] = limits_m_s[i].min(limits_m_s[i + 1]);
        }
    }
    for i in 0..n {
        let reach = (v[i] * v[i] + 2.0 * accel_m_s2 * lengths_m[i]).sqrt();
        v[i + 1] = v[i + 1].min(reach);
    }
    for i in (0..n).rev() {
        let reach = (v[i + 1] * v[i + 1] + 2.0 * accel_m_s2 * lengths_m[i]).sqrt();
        v[i] = v[i].min(reach);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn a_trapezoid_cruises_and_a_short_piece_is_a_triangle() {
        // 1 m at 0.5 m/s, 1 m/s²: 0.5 s up (0.125 m), 1.5 s cruise, 0.5 s down.
        let p = PieceProfile::new(1.0, 0.0, 0.0, 0.5, 1.0);
        assert_abs_diff_eq!(p.duration_s(), 2.5, epsilon = 1e-12);
        assert_abs_diff_eq!(p.at(1.25).s_m, 0.5, epsilon = 1e-12);
        assert_eq!(p.at(2.5).s_m, 1.0);
        // 0.1 m: the peak sqrt(a L) = 0.316 m/s is below the limit.
        let t = PieceProfile::new(0.1, 0.0, 0.0, 0.5, 1.0);
        assert_abs_diff_eq!(t.peak_m_s(), 0.1f64.sqrt(), epsilon = 1e-12);
        assert_abs_diff_eq!(t.duration_s(), 2.0 * 0.1f64.sqrt(), epsilon = 1e-12);
    }

    #[test]
    fn boundary_speeds_respect_stops_limits_and_braking() {
        let v = boundary_speeds_m_s(
            &[1.0, 0.01, 1.0],
            &[0.5, 0.2, 0.5],
            &[false, true, false],
            1.0,
        );
        assert_eq!(v[0], 0.0);
        assert_eq!(v[2], 0.0, "a stop");
        assert_eq!(v[3], 0.0, "the end");
        // Into the short piece: its limit, lowered so it can brake to 0 in 1 cm.
        assert_abs_diff_eq!(v[1], 0.02f64.sqrt().min(0.2), epsilon = 1e-15);
    }
}
