//! `"filtered-difference"`: the velocity by backward difference of the measured angle over one
//! tick, through a first-order low-pass; the acceleration likewise from the filtered velocity.
//!
//! ```text
//! v_k = v_(k−1) + α ((y_k − y_(k−1))/T − v_(k−1)),   α = 1 − e^(−2π f_c T)
//! a_k = a_(k−1) + α ((v_k − v_(k−1))/T − a_(k−1))
//! ```
//!
//! Delay: T/2 (the difference) + T (1 − α)/α (the low-pass's group delay at low frequency; about
//! 1/(2π f_c) − T/2 for f_c ≪ 1/T), 1.64 ms at 100 Hz and 1 kHz ([`delay_s`]); the acceleration
//! lags once more. Noise: white angle noise of σ becomes velocity noise of
//! σ · α √(2/(2 − α)) / T ([`velocity_noise_gain`]): 0.53 σ/T at 100 Hz (against √2 σ/T unfiltered).

/// The filtered difference of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilteredDifference {
    alpha: f64,
    period_s: f64,
    /// (previous angle, filtered velocity, filtered acceleration); `None` until the first sample.
    state: Option<(f64, f64, f64)>,
}

impl FilteredDifference {
    /// A filter of cut-off `cutoff_hz` at tick `period_s`.
    pub fn new(cutoff_hz: f64, period_s: f64) -> Self {
        Self {
            alpha: smoothing(cutoff_hz, period_s),
            period_s,
            state: None,
        }
    }

    /// One tick: the measured angle and (to start only) the measured velocity; returns
    /// (angle as measured, filtered velocity, filtered acceleration).
    pub fn update(&mut self, y_rad: f64, qd_measured_rad_s: f64) -> (f64, f64, f64) {
        let (v, a) = match self.state {
            None => (qd_measured_rad_s, 0.0),
            Some((y_previous, v_previous, a_previous)) => {
                let v =
                    v_previous + self.alpha * ((y_rad - y_previous) / self.period_s - v_previous);
                let a = a_previous + self.alpha * ((v - v_previous) / self.period_s - a_previous);
                (v, a)
            }
        };
        self.state = Some((y_rad, v, a));
        (y_rad, v, a)
    }

    /// Forgets the history.
    pub fn reset(&mut self) {
        self.state = None;
    }
}

/// α = 1 − e^(−2π f_c T): the share of each new sample the low-pass takes.
pub fn smoothing(cutoff_hz: f64, period_s: f64) -> f64 {
    -(-std::f64::consts::TAU * cutoff_hz * period_s).exp_m1()
}

/// The standard deviation of the filtered velocity per unit standard deviation of white angle
/// noise (1/s): the backward difference (1 − z⁻¹)/T through α/(1 − (1−α) z⁻¹), whose squared
/// impulse response (α/T, then −α² (1−α)ⁿ⁻¹/T) sums to 2α² / ((2 − α) T²).
pub fn velocity_noise_gain(cutoff_hz: f64, period_s: f64) -> f64 {
    let alpha = smoothing(cutoff_hz, period_s);
    alpha * (2.0 / (2.0 - alpha)).sqrt() / period_s
}

/// The delay of the filtered velocity behind the true one at low frequency (s):
/// T/2 + T (1 − α)/α.
pub fn delay_s(cutoff_hz: f64, period_s: f64) -> f64 {
    let alpha = smoothing(cutoff_hz, period_s);
    period_s / 2.0 + period_s * (1.0 - alpha) / alpha
}
