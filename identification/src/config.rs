//! `[identify]`: the excitation `scara identify` runs, and the fit's filter. Every key has a
//! default, so a configuration without the section identifies the paper's arm as it is.

use config_rules::{InvalidKey, Rule, each, each_positive_at_most, positive, positive_at_most};
use serde::{Deserialize, Serialize};

/// Highest `amplitude_v` (V): the paper's input saturation.
pub const MAX_AMPLITUDE_V: f64 = 10.0;
/// Longest `sweep_s` and `settle_s` (s): ten minutes of excitation is far beyond any use.
pub const MAX_SEGMENT_S: f64 = 600.0;
/// Largest `travel_rad` (rad): half a turn.
pub const MAX_TRAVEL_RAD: f64 = std::f64::consts::PI;

/// `[identify]`: a swept sine (chirp) of voltage on each axis in turn, the other axis held
/// (the signal compression method's excitation), and the fit's low-pass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IdentifyConfig {
    /// Chirp amplitude per axis (V), on top of the centring term. In (0, 10].
    pub amplitude_v: [f64; 2],
    /// The sweep's first frequency (Hz). Positive.
    pub f_start_hz: f64,
    /// The sweep's last frequency (Hz). Above `f_start_hz`, below `lowpass_hz`.
    pub f_end_hz: f64,
    /// Length of one axis's sweep (s), tapered in and out. In (0, 600].
    pub sweep_s: f64,
    /// Rest before, between and after the sweeps, both axes held (s). In (0, 600].
    pub settle_s: f64,
    /// How far the excited axis may move from the pose (rad): beyond it the sweep of that axis
    /// is cut, the axis held, and the identification refused. In (0, π].
    pub travel_rad: [f64; 2],
    /// Proportional term that keeps the excited axis near the pose (V/rad). Not negative.
    pub centre_kp_v_per_rad: [f64; 2],
    /// Derivative term on the excited axis (V·s/rad): damps the resonance the centring term
    /// makes, which bounds the sweep's peak velocity to about `k A / (B + k Kd)`. Not negative.
    pub centre_kd_v_s_per_rad: [f64; 2],
    /// Proportional gain of the hold of the axis not excited (V/rad). Positive.
    pub hold_kp_v_per_rad: [f64; 2],
    /// Derivative gain of the hold (V·s/rad). Not negative.
    pub hold_kd_v_s_per_rad: [f64; 2],
    /// Cutoff of the zero-phase low-pass (Butterworth, order 4) applied to angles and voltages
    /// alike before the fit (Hz). Below Nyquist.
    pub lowpass_hz: f64,
    /// Largest transport delay the fit searches (ticks, in quarter ticks). In (0, 20].
    pub max_delay_ticks: f64,
}

impl Default for IdentifyConfig {
    fn default() -> Self {
        Self {
            amplitude_v: [1.0, 0.6],
            f_start_hz: 0.5,
            f_end_hz: 8.0,
            sweep_s: 10.0,
            settle_s: 1.0,
            travel_rad: [0.5, 0.5],
            centre_kp_v_per_rad: [8.0, 2.0],
            centre_kd_v_s_per_rad: [0.3, 0.1],
            hold_kp_v_per_rad: [60.0, 25.0],
            hold_kd_v_s_per_rad: [2.0, 0.8],
            lowpass_hz: 25.0,
            max_delay_ticks: 8.0,
        }
    }
}

impl IdentifyConfig {
    /// Checks every key; `period_s` is the tick (for the Nyquist limit).
    pub fn validate(&self, period_s: f64) -> Rule {
        each_positive_at_most("amplitude_v", &self.amplitude_v, MAX_AMPLITUDE_V)?;
        positive("f_start_hz", self.f_start_hz)?;
        positive("f_end_hz", self.f_end_hz)?;
        if self.f_end_hz <= self.f_start_hz {
            return Err(InvalidKey::new(
                "f_end_hz",
                format!(
                    "must be above f_start_hz = {} (got {})",
                    self.f_start_hz, self.f_end_hz
                ),
            ));
        }
        positive_at_most("sweep_s", self.sweep_s, MAX_SEGMENT_S)?;
        positive_at_most("settle_s", self.settle_s, MAX_SEGMENT_S)?;
        each_positive_at_most("travel_rad", &self.travel_rad, MAX_TRAVEL_RAD)?;
        each("centre_kp_v_per_rad", &self.centre_kp_v_per_rad, non_neg)?;
        each(
            "centre_kd_v_s_per_rad",
            &self.centre_kd_v_s_per_rad,
            non_neg,
        )?;
        each("hold_kp_v_per_rad", &self.hold_kp_v_per_rad, positive)?;
        each("hold_kd_v_s_per_rad", &self.hold_kd_v_s_per_rad, non_neg)?;
        let nyquist_hz = 0.5 / period_s;
        positive("lowpass_hz", self.lowpass_hz)?;
        if self.lowpass_hz >= nyquist_hz {
            return Err(InvalidKey::new(
                "lowpass_hz",
                format!(
                    "must be below the Nyquist frequency {nyquist_hz} Hz (got {})",
                    self.lowpass_hz
                ),
            ));
        }
        if self.f_end_hz >= self.lowpass_hz {
            return Err(InvalidKey::new(
                "f_end_hz",
                format!(
                    "must be below lowpass_hz = {} so the fit sees the whole sweep (got {})",
                    self.lowpass_hz, self.f_end_hz
                ),
            ));
        }
        positive_at_most("max_delay_ticks", self.max_delay_ticks, 20.0)?;
        if self.sweep_s * self.f_start_hz < 1.0 {
            return Err(InvalidKey::new(
                "sweep_s",
                format!(
                    "must hold at least one period of f_start_hz = {} Hz (got {} s)",
                    self.f_start_hz, self.sweep_s
                ),
            ));
        }
        Ok(())
    }
}

fn non_neg(key: &str, v: f64) -> Rule {
    config_rules::non_negative(key, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_valid_and_bad_keys_are_named() {
        assert_eq!(IdentifyConfig::default().validate(0.001), Ok(()));
        let bad = |f: fn(&mut IdentifyConfig)| {
            let mut c = IdentifyConfig::default();
            f(&mut c);
            c.validate(0.001).expect_err("must be refused").key
        };
        assert_eq!(bad(|c| c.amplitude_v[1] = 11.0), "amplitude_v[1]");
        assert_eq!(bad(|c| c.f_end_hz = 0.2), "f_end_hz");
        assert_eq!(bad(|c| c.lowpass_hz = 600.0), "lowpass_hz");
        assert_eq!(bad(|c| c.f_end_hz = 30.0), "f_end_hz");
        assert_eq!(bad(|c| c.travel_rad[0] = 0.0), "travel_rad[0]");
        assert_eq!(
            bad(|c| c.hold_kp_v_per_rad[0] = f64::NAN),
            "hold_kp_v_per_rad[0]"
        );
        assert_eq!(bad(|c| c.sweep_s = 1.0), "sweep_s");
    }
}
