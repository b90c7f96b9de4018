//! Time scaling: how far along the path (σ from 0 to 1) the tip is at time t, with analytic σ̇, σ̈.
//!
//! Before t = 0 the path has not started (σ = 0); from `move_s` on it is held at its end (σ = 1);
//! both with zero rates.

use config_rules::InvalidKey;
use serde::{Deserialize, Serialize};

/// Shape of σ(t) over the move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Profile {
    /// σ = 10τ³ − 15τ⁴ + 6τ⁵, τ = t / move_s: zero velocity and acceleration at both ends.
    Quintic,
    /// Constant acceleration for `accel_fraction · move_s`, cruise, the mirror deceleration.
    /// Velocity continuous, acceleration steps at the three switching times.
    Trapezoidal,
}

/// Progress along the path at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathProgress {
    /// σ in [0, 1]: share of the path covered.
    pub sigma: f64,
    /// dσ/dt in 1/s.
    pub sigma_d_per_s: f64,
    /// d²σ/dt² in 1/s².
    pub sigma_dd_per_s2: f64,
}

impl PathProgress {
    const AT_REST_START: Self = Self {
        sigma: 0.0,
        sigma_d_per_s: 0.0,
        sigma_dd_per_s2: 0.0,
    };
    const AT_REST_END: Self = Self {
        sigma: 1.0,
        sigma_d_per_s: 0.0,
        sigma_dd_per_s2: 0.0,
    };
}

/// σ(t) for one move: a profile over `move_s` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeScaling {
    profile: Profile,
    move_s: f64,
    accel_fraction: f64,
}

impl TimeScaling {
    /// A profile over `move_s`; `accel_fraction` is used by [`Profile::Trapezoidal`] only but always
    /// checked. Errors name the `[planner]` keys `move_s` and `accel_fraction`.
    pub fn new(profile: Profile, move_s: f64, accel_fraction: f64) -> Result<Self, InvalidKey> {
        config_rules::positive("move_s", move_s)?;
        config_rules::finite("accel_fraction", accel_fraction)?;
        if !(accel_fraction > 0.0 && accel_fraction <= 0.5) {
            return Err(InvalidKey::new(
                "accel_fraction",
                format!(
                    "must lie in (0, 0.5]: the share of move_s spent accelerating, and again \
                     decelerating (got {accel_fraction})"
                ),
            ));
        }
        Ok(Self {
            profile,
            move_s,
            accel_fraction,
        })
    }

    /// The profile.
    pub fn profile(&self) -> Profile {
        self.profile
    }

    /// Duration of the move in seconds.
    pub fn move_s(&self) -> f64 {
        self.move_s
    }

    /// Times at which σ̈ jumps, inside (0, move_s): the end of acceleration and the start of
    /// deceleration for [`Profile::Trapezoidal`] (equal when `accel_fraction` is 0.5); none for quintic.
    pub fn acceleration_steps_s(&self) -> Option<[f64; 2]> {
        match self.profile {
            Profile::Quintic => None,
            Profile::Trapezoidal => {
                let ta = self.accel_fraction * self.move_s;
                Some([ta, self.move_s - ta])
            }
        }
    }

    /// σ, σ̇, σ̈ at `t_s` seconds after the start of the move.
    pub fn at(&self, t_s: f64) -> PathProgress {
        if t_s <= 0.0 {
            return PathProgress::AT_REST_START;
        }
        if t_s >= self.move_s {
            return PathProgress::AT_REST_END;
        }
        match self.profile {
            Profile::Quintic => self.quintic(t_s),
            Profile::Trapezoidal => self.trapezoidal(t_s),
        }
    }

    fn quintic(&self, t_s: f64) -> PathProgress {
        let big_t = self.move_s;
        let tau = t_s / big_t;
        let one_minus = 1.0 - tau;
        PathProgress {
            sigma: tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau)),
            // d/dt (10τ³ − 15τ⁴ + 6τ⁵) = 30 τ² (1 − τ)² / T
            sigma_d_per_s: 30.0 * tau * tau * one_minus * one_minus / big_t,
            // d²/dt² = 60 τ (1 − τ)(1 − 2τ) / T²
            sigma_dd_per_s2: 60.0 * tau * one_minus * (1.0 - 2.0 * tau) / (big_t * big_t),
        }
    }

    fn trapezoidal(&self, t_s: f64) -> PathProgress {
        let big_t = self.move_s;
        let ta = self.accel_fraction * big_t;
        // Cruise speed covers the whole path: area of the trapezoid v (T − ta) = 1.
        let v = 1.0 / (big_t - ta);
        let a = v / ta;
        if t_s < ta {
            PathProgress {
                sigma: 0.5 * a * t_s * t_s,
                sigma_d_per_s: a * t_s,
                sigma_dd_per_s2: a,
            }
        } else if t_s <= big_t - ta {
            PathProgress {
                sigma: 0.5 * v * ta + v * (t_s - ta),
                sigma_d_per_s: v,
                sigma_dd_per_s2: 0.0,
            }
        } else {
            // Mirror of the acceleration phase, measured back from the end.
            let u = big_t - t_s;
            PathProgress {
                sigma: 1.0 - 0.5 * a * u * u,
                sigma_d_per_s: a * u,
                sigma_dd_per_s2: -a,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn profiles() -> Vec<TimeScaling> {
        let mut all = vec![TimeScaling::new(Profile::Quintic, 2.0, 0.25).expect("valid")];
        for f in [0.1, 0.25, 0.5] {
            all.push(TimeScaling::new(Profile::Trapezoidal, 2.0, f).expect("valid"));
        }
        all
    }

    #[test]
    fn starts_and_ends_at_rest_and_holds() {
        for s in profiles() {
            assert_eq!(s.at(-1.0), PathProgress::AT_REST_START);
            assert_eq!(s.at(0.0), PathProgress::AT_REST_START);
            assert_eq!(s.at(2.0), PathProgress::AT_REST_END);
            assert_eq!(s.at(5.0), PathProgress::AT_REST_END);
            // Continuous into the rests: the pieces meet the ends.
            let near_start = s.at(1e-9);
            let near_end = s.at(2.0 - 1e-9);
            assert_abs_diff_eq!(near_start.sigma, 0.0, epsilon = 1e-12);
            assert_abs_diff_eq!(near_end.sigma, 1.0, epsilon = 1e-12);
            assert_abs_diff_eq!(near_start.sigma_d_per_s, 0.0, epsilon = 1e-8);
            assert_abs_diff_eq!(near_end.sigma_d_per_s, 0.0, epsilon = 1e-8);
        }
    }

    #[test]
    fn quintic_matches_its_closed_form_figures() {
        let s = TimeScaling::new(Profile::Quintic, 2.0, 0.25).expect("valid");
        let mid = s.at(1.0);
        assert_abs_diff_eq!(mid.sigma, 0.5, epsilon = 1e-15);
        // Peak σ̇ = 30/16 / T at τ = 1/2.
        assert_abs_diff_eq!(mid.sigma_d_per_s, 1.875 / 2.0, epsilon = 1e-15);
        assert_abs_diff_eq!(mid.sigma_dd_per_s2, 0.0, epsilon = 1e-15);
        // Peak σ̈ = 10/√3 / T² at τ = (3 − √3)/6.
        let tau = (3.0 - 3f64.sqrt()) / 6.0;
        assert_abs_diff_eq!(
            s.at(tau * 2.0).sigma_dd_per_s2,
            10.0 / 3f64.sqrt() / 4.0,
            epsilon = 1e-12
        );
    }

    #[test]
    fn trapezoid_cruises_at_the_speed_that_covers_the_path() {
        let s = TimeScaling::new(Profile::Trapezoidal, 2.0, 0.25).expect("valid");
        // v = 1 / (T (1 − f)), reached at f T and held until (1 − f) T.
        for t in [0.5, 1.0, 1.5] {
            assert_abs_diff_eq!(s.at(t).sigma_d_per_s, 1.0 / 1.5, epsilon = 1e-15);
        }
        assert_abs_diff_eq!(s.at(1.0).sigma, 0.5, epsilon = 1e-15);
        assert_eq!(s.acceleration_steps_s(), Some([0.5, 1.5]));
    }

    #[test]
    fn analytic_rates_match_differences_of_sigma() {
        let h = 1e-5;
        for s in profiles() {
            let steps = s.acceleration_steps_s().unwrap_or([-1.0, -1.0]);
            for i in 1..400 {
                let t = f64::from(i) * 0.005;
                if steps.iter().any(|ts| (t - ts).abs() <= h) {
                    continue; // σ̈ steps there: a central difference straddles the jump
                }
                let (lo, mid, hi) = (s.at(t - h), s.at(t), s.at(t + h));
                // Truncation h²/6 · |σ'''| with |σ'''| ≤ 60/T³ = 7.5: ~1.3e-10; rounding 1e-16/h.
                assert_abs_diff_eq!(
                    (hi.sigma - lo.sigma) / (2.0 * h),
                    mid.sigma_d_per_s,
                    epsilon = 1e-9
                );
                // Same budget on σ̈ from σ̇ (|σ''''| ≤ 360/T⁴ = 22.5).
                assert_abs_diff_eq!(
                    (hi.sigma_d_per_s - lo.sigma_d_per_s) / (2.0 * h),
                    mid.sigma_dd_per_s2,
                    epsilon = 1e-8
                );
            }
        }
    }

    #[test]
    fn rejects_bad_timing_naming_the_key() {
        let bad = [
            (TimeScaling::new(Profile::Quintic, 0.0, 0.25), "move_s"),
            (TimeScaling::new(Profile::Quintic, f64::NAN, 0.25), "move_s"),
            (
                TimeScaling::new(Profile::Trapezoidal, 2.0, 0.0),
                "accel_fraction",
            ),
            (
                TimeScaling::new(Profile::Trapezoidal, 2.0, 0.51),
                "accel_fraction",
            ),
            (
                TimeScaling::new(Profile::Quintic, 2.0, f64::INFINITY),
                "accel_fraction",
            ),
        ];
        for (result, key) in bad {
            assert_eq!(result.expect_err("must be rejected").key, key);
        }
    }
}
