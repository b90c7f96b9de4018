//! The fit's zero-phase low-pass: a Butterworth of order 2 (SciPy's `butter(2, f_c, fs=1/T,
//! output="sos")`, from `sci-rs`), applied forward and backward (`sosfiltfilt`). Angles and
//! voltages pass the same filter, so the linear model between them holds for the filtered signals
//! too, while the encoder's quantisation steps are smoothed before they are differentiated.

use config_rules::InvalidKey;
use sci_rs::signal::filter::design::{
    DigitalFilter, FilterBandType, FilterOutputType, Sos, SosFormatFilter, butter_dyn,
};
use sci_rs::signal::filter::sosfiltfilt_dyn;

/// Inputs shorter than this are refused: SciPy's default padding of an order-2 design is 9.
pub const MIN_SAMPLES: usize = 64;

/// The designed filter.
#[derive(Debug, Clone)]
pub struct LowPass {
    sections: Vec<Sos<f64>>,
}

impl LowPass {
    /// The low-pass at `cutoff_hz` for samples `period_s` apart (`key` names the cutoff's key in
    /// an error).
    pub fn new(cutoff_hz: f64, period_s: f64, key: &str) -> Result<Self, InvalidKey> {
        let wn = 2.0 * cutoff_hz * period_s;
        if !(wn > 0.0 && wn < 1.0) {
            return Err(InvalidKey::new(
                key,
                format!(
                    "must lie between 0 and the Nyquist frequency {} Hz (got {cutoff_hz})",
                    0.5 / period_s
                ),
            ));
        }
        let design = butter_dyn::<f64>(
            2,
            vec![wn],
            Some(FilterBandType::Lowpass),
            Some(false),
            Some(FilterOutputType::Sos),
            None,
        );
        match design {
            DigitalFilter::Sos(SosFormatFilter { sos }) if !sos.is_empty() => {
                Ok(Self { sections: sos })
            }
            _ => Err(InvalidKey::new(key, "gives no usable Butterworth design")),
        }
    }

    /// `x` filtered forward and backward; `x` holds at least [`MIN_SAMPLES`] samples.
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        debug_assert!(x.len() >= MIN_SAMPLES);
        sosfiltfilt_dyn(x.iter(), &self.sections)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_passes_the_band_and_stops_above_the_cutoff() {
        let lp = LowPass::new(25.0, 0.001, "lowpass_hz").expect("valid");
        let tone = |f: f64| -> Vec<f64> {
            (0..4000)
                .map(|k| (2.0 * std::f64::consts::PI * f * k as f64 * 1e-3).sin())
                .collect()
        };
        let amp = |x: &[f64]| x[1000..3000].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!((amp(&lp.apply(&tone(2.0))) - 1.0).abs() < 0.01);
        assert!(amp(&lp.apply(&tone(200.0))) < 0.02);
        assert!(LowPass::new(600.0, 0.001, "lowpass_hz").is_err());
    }
}
