//! The switching gains ψα, ψβ, ψγ of Eq. 4, each selected by the sign of `s·x`.

use crate::config::SlidingConfig;

/// A gain that switches with the sign of `s·x` (Eq. 4): its "1" value when `s·x > 0`, its "2"
/// value when `s·x < 0`, and the mean of the two when `s·x = 0` (the paper leaves that case open;
/// the mean keeps the law continuous in the value at the switch).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchingGain {
    /// The value when `s·x > 0` (α1, β1, γ1).
    pub when_positive: f64,
    /// The value when `s·x < 0` (α2, β2, γ2).
    pub when_negative: f64,
}

impl SwitchingGain {
    /// The gain of a config pair `[value when s·x > 0, value when s·x < 0]`.
    pub fn from_pair(pair: [f64; 2]) -> Self {
        Self {
            when_positive: pair[0],
            when_negative: pair[1],
        }
    }

    /// The gain for the sign of `s_times_x`.
    pub fn select(&self, s_times_x: f64) -> f64 {
        if s_times_x > 0.0 {
            self.when_positive
        } else if s_times_x < 0.0 {
            self.when_negative
        } else {
            0.5 * (self.when_positive + self.when_negative)
        }
    }
}

/// ψα, ψβ, ψγ of one axis (Eq. 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchingGains {
    /// ψα, switched by `s·e`.
    pub alpha_v_per_rad: SwitchingGain,
    /// ψβ, switched by `s·θ̇d`.
    pub beta_v_s_per_rad: SwitchingGain,
    /// ψγ, switched by `s·θ̈d`.
    pub gamma_v_s2_per_rad: SwitchingGain,
}

impl SwitchingGains {
    /// The gains of a `[controller.axisN.sliding]` section.
    pub fn from_config(cfg: &SlidingConfig) -> Self {
        Self {
            alpha_v_per_rad: SwitchingGain::from_pair(cfg.alpha_v_per_rad),
            beta_v_s_per_rad: SwitchingGain::from_pair(cfg.beta_v_s_per_rad),
            gamma_v_s2_per_rad: SwitchingGain::from_pair(cfg.gamma_v_s2_per_rad),
        }
    }

    /// `ψα e + ψβ θ̇d + ψγ θ̈d`: every term of Eq. 4 (and Eq. 11) but the disturbance term.
    /// The gains switch on the *desired* velocity and acceleration, not the measured ones.
    pub fn control_v(
        &self,
        s: f64,
        e_rad: f64,
        qd_desired_rad_s: f64,
        qdd_desired_rad_s2: f64,
    ) -> f64 {
        self.alpha_v_per_rad.select(s * e_rad) * e_rad
            + self.beta_v_s_per_rad.select(s * qd_desired_rad_s) * qd_desired_rad_s
            + self.gamma_v_s2_per_rad.select(s * qdd_desired_rad_s2) * qdd_desired_rad_s2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gain_follows_the_sign_of_s_times_x_with_the_mean_at_zero() {
        let g = SwitchingGain::from_pair([-1.379, 0.621]);
        assert_eq!(g.select(1e-12), -1.379);
        assert_eq!(g.select(3.0), -1.379);
        assert_eq!(g.select(-1e-12), 0.621);
        assert_eq!(g.select(0.0), -0.379);
        assert_eq!(g.select(-0.0), -0.379);
    }

    #[test]
    fn each_gain_switches_on_its_own_product() {
        let gains = SwitchingGains {
            alpha_v_per_rad: SwitchingGain::from_pair([1.0, 2.0]),
            beta_v_s_per_rad: SwitchingGain::from_pair([10.0, 20.0]),
            gamma_v_s2_per_rad: SwitchingGain::from_pair([100.0, 200.0]),
        };
        // s > 0; e > 0 (α1), θ̇d < 0 (β2), θ̈d > 0 (γ1).
        assert_eq!(gains.control_v(0.5, 1.0, -1.0, 1.0), 1.0 - 20.0 + 100.0);
        // s < 0 flips every choice.
        assert_eq!(gains.control_v(-0.5, 1.0, -1.0, 1.0), 2.0 - 10.0 + 200.0);
        // s = 0: every gain is the mean.
        assert_eq!(gains.control_v(0.0, 1.0, 1.0, 1.0), 1.5 + 15.0 + 150.0);
        // e = 0 with s ≠ 0: α's product is zero but so is its term.
        assert_eq!(gains.control_v(0.5, 0.0, 1.0, 0.0), 10.0);
    }
}
