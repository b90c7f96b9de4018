//! The zero-phase Butterworth high-pass that separates chattering from the motion.
//!
//! Design and filtering mirror SciPy exactly: `scipy.signal.butter(order, cutoff_hz,
//! btype="highpass", fs=1/period_s, output="sos")` (analog Butterworth prototype, bilinear
//! transform with pre-warping, second-order sections), then `scipy.signal.sosfiltfilt` with its
//! default odd padding: forward pass, backward pass, each started in the steady state of its first
//! sample (`sosfilt_zi`). Both come from the `sci-rs` crate; the tests compare the result with
//! numbers SciPy produced (`tests/fixtures/highpass_reference.py`).
//!
//! Short inputs: SciPy's default padding is `3 (2 n_sections + 1)` samples (15 for order 4), and
//! SciPy (like `sci-rs`, which panics) refuses inputs not longer than it. Here an input of
//! `1..=padlen` samples is padded by `len − 1` samples instead, which is what
//! `sosfiltfilt(sos, x, padlen=len(x) - 1)` does; the result is defined and finite but dominated by
//! edge effects, so only a window much longer than the cutoff period (20 ms at 50 Hz) measures
//! chattering. An empty input gives an empty output (and an RMS of 0).

use config_rules::InvalidKey;
use sci_rs::signal::filter::design::{
    DigitalFilter, FilterBandType, FilterOutputType, Sos, SosFormatFilter, butter_dyn,
};
use sci_rs::signal::filter::{sosfilt_dyn, sosfilt_zi_dyn, sosfiltfilt_dyn};

use super::config::MetricsConfig;
use super::stats::rms;

/// A Butterworth high-pass, designed once, applied forward and backward (zero phase).
///
/// Construction validates the configuration against the sampling period and designs the filter;
/// filtering then never panics (an empty or short input included, see the module doc) and
/// allocates only its output and padding.
#[derive(Debug, Clone)]
pub struct HighPass {
    /// The designed sections, states zero.
    sections: Vec<Sos<f64>>,
    /// The same sections with the state of a unit step's steady state (`sosfilt_zi`).
    sections_zi: Vec<Sos<f64>>,
    cutoff_hz: f64,
    order: usize,
    period_s: f64,
}

impl HighPass {
    /// Designs the high-pass of `cfg` for samples `period_s` apart.
    ///
    /// Errors (keys relative to the `[metrics]` section) when `cfg` fails
    /// [`MetricsConfig::validate_for_period`], including a cutoff at or above Nyquist.
    pub fn new(cfg: &MetricsConfig, period_s: f64) -> Result<Self, InvalidKey> {
        cfg.validate_for_period(period_s)?;
        let key = "highpass_cutoff_hz";
        // Normalised cutoff as SciPy computes it from `fs`: Wn = 2 f_c / fs, in (0, 1).
        let fs_hz = 1.0 / period_s;
        let wn = 2.0 * cfg.highpass_cutoff_hz / fs_hz;
        if !(wn > 0.0 && wn < 1.0) {
            // Only reachable by rounding at a cutoff within an ulp of Nyquist.
            return Err(InvalidKey::new(
                key,
                format!(
                    "must be below the Nyquist frequency {} Hz (got {}, normalised {wn})",
                    0.5 * fs_hz,
                    cfg.highpass_cutoff_hz
                ),
            ));
        }
        let design = butter_dyn::<f64>(
            cfg.highpass_order,
            vec![wn],
            Some(FilterBandType::Highpass),
            Some(false),
            Some(FilterOutputType::Sos),
            None,
        );
        let DigitalFilter::Sos(SosFormatFilter { sos: sections }) = design else {
            return Err(InvalidKey::new(
                key,
                "the Butterworth design returned no second-order sections",
            ));
        };
        let all_finite = sections
            .iter()
            .all(|s| s.b.iter().chain(s.a.iter()).all(|c| c.is_finite()));
        if sections.len() != cfg.highpass_order / 2 || !all_finite {
            return Err(InvalidKey::new(
                key,
                format!(
                    "gives no usable order-{} Butterworth design at a {period_s} s period (got {})",
                    cfg.highpass_order, cfg.highpass_cutoff_hz
                ),
            ));
        }
        let mut sections_zi = sections.clone();
        sosfilt_zi_dyn::<f64, _, Sos<f64>>(sections_zi.iter_mut());
        Ok(Self {
            sections,
            sections_zi,
            cutoff_hz: cfg.highpass_cutoff_hz,
            order: cfg.highpass_order,
            period_s,
        })
    }

    /// Cutoff, Hz.
    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }

    /// Order of one pass.
    pub fn order(&self) -> usize {
        self.order
    }

    /// Sampling period the filter was designed for, s.
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// The second-order sections in SciPy's layout, one `[b0, b1, b2, a0, a1, a2]` per section.
    pub fn sections(&self) -> Vec<[f64; 6]> {
        self.sections
            .iter()
            .map(|s| [s.b[0], s.b[1], s.b[2], s.a[0], s.a[1], s.a[2]])
            .collect()
    }

    /// SciPy's default `padlen` of `sosfiltfilt` for this filter: `3 (2 n_sections + 1 − m)`, m the
    /// number of sections whose b2 and a2 are both zero (none for a high-pass). Inputs longer than
    /// this are padded by it; shorter ones by their length − 1.
    pub fn default_padlen(&self) -> usize {
        let b_zeros = self.sections.iter().filter(|s| s.b[2] == 0.0).count();
        let a_zeros = self.sections.iter().filter(|s| s.a[2] == 0.0).count();
        3 * (2 * self.sections.len() + 1 - b_zeros.min(a_zeros))
    }

    /// `x` filtered forward and backward: zero phase, magnitude response squared. Same length as
    /// `x`; empty for an empty `x`. See the module doc for inputs not longer than
    /// [`default_padlen`](Self::default_padlen).
    pub fn filter_zero_phase(&self, x: &[f64]) -> Vec<f64> {
        let n = x.len();
        if n == 0 {
            Vec::new()
        } else if n > self.default_padlen() {
            sosfiltfilt_dyn(x.iter(), &self.sections)
        } else {
            self.filtfilt_odd_padded(x, n - 1)
        }
    }

    /// RMS of [`filter_zero_phase`](Self::filter_zero_phase)`(x)`, in the unit of `x`; 0 for an
    /// empty `x`.
    pub fn zero_phase_rms(&self, x: &[f64]) -> f64 {
        rms(&self.filter_zero_phase(x))
    }

    /// `sosfiltfilt` with odd padding of `padlen` samples; `x` not empty, `padlen < x.len()`.
    fn filtfilt_odd_padded(&self, x: &[f64], padlen: usize) -> Vec<f64> {
        let n = x.len();
        debug_assert!(n > 0 && padlen < n);
        let (first, last) = (x[0], x[n - 1]);
        let mut ext = Vec::with_capacity(n + 2 * padlen);
        ext.extend((1..=padlen).rev().map(|i| 2.0 * first - x[i]));
        ext.extend_from_slice(x);
        ext.extend((1..=padlen).map(|i| 2.0 * last - x[n - 1 - i]));

        let mut forward = self.started_at(ext[0]);
        let mut y = sosfilt_dyn(ext.iter(), &mut forward);
        y.reverse();
        let mut backward = self.started_at(y[0]);
        let mut z = sosfilt_dyn(y.iter(), &mut backward);
        z.reverse();
        z.truncate(padlen + n);
        z.drain(..padlen);
        z
    }

    /// The sections in the steady state of a constant input `x0`.
    fn started_at(&self, x0: f64) -> Vec<Sos<f64>> {
        self.sections_zi
            .iter()
            .map(|s| Sos {
                zi0: s.zi0 * x0,
                zi1: s.zi1 * x0,
                ..*s
            })
            .collect()
    }
}

#[cfg(test)]
mod scipy_fixtures {
    //! Output of `tests/fixtures/highpass_reference.py`; the `signal_*` functions rebuild its
    //! inputs sample for sample.

    use std::f64::consts::PI;

    /// One SciPy reference case.
    pub struct Case {
        pub n: usize,
        pub fs_hz: f64,
        pub order: usize,
        pub cutoff_hz: f64,
        pub samples: &'static [(usize, f64)],
        pub rms: f64,
    }

    fn times(n: usize, fs_hz: f64) -> impl Iterator<Item = (usize, f64)> {
        (0..n).map(move |k| (k, k as f64 / fs_hz))
    }

    pub fn signal_a(n: usize, fs_hz: f64) -> Vec<f64> {
        times(n, fs_hz)
            .map(|(_, t)| {
                (2.0 * PI * 3.0 * t).sin()
                    + 0.2 * (2.0 * PI * 120.0 * t).sin()
                    + if t >= 1.5 { 1.0 } else { 0.0 }
            })
            .collect()
    }

    pub fn signal_b(n: usize, fs_hz: f64) -> Vec<f64> {
        times(n, fs_hz)
            .map(|(_, t)| 0.5 * t * t - t + (2.0 * PI * 37.0 * t + 0.3).sin() * (-t).exp())
            .collect()
    }

    pub fn signal_c(n: usize, fs_hz: f64) -> Vec<f64> {
        times(n, fs_hz)
            .map(|(k, t)| {
                let noise = ((k * 7919) % 101) as f64 / 100.0 - 0.5;
                (2.0 * PI * 60.0 * t).cos() + 0.5 * (2.0 * PI * 180.0 * t + 1.0).sin() + 0.1 * noise
            })
            .collect()
    }

    pub fn signal_short(n: usize, fs_hz: f64) -> Vec<f64> {
        (0..n)
            .map(|k| 0.3 + 0.05 * k as f64 + (2.0 * PI * 90.0 * k as f64 / fs_hz).sin())
            .collect()
    }

    // Generated by monitor/tests/fixtures/highpass_reference.py (SciPy 1.17.1).
    /// Case A: n = 3001, fs = 1000.0 Hz, order 4, cutoff 50.0 Hz, padlen default.
    pub const CASE_A: Case = Case {
        n: 3001,
        fs_hz: 1000.0,
        order: 4,
        cutoff_hz: 50.0,
        samples: &[
            (0, 0.0015673857091659804),
            (1, 0.135477915957679),
            (2, 0.1959632004653129),
            (7, -0.17302309534327479),
            (250, -1.5724646584835966e-10),
            (499, -0.1368196950548688),
            (500, -8.729128531115293e-15),
            (501, 0.13681969505485608),
            (2998, -0.1871330878310024),
            (2999, -0.12223437166300101),
            (3000, 0.015654098913914213),
        ],
        rms: 0.14294438525664774,
    };
    /// Case B: n = 800, fs = 500.0 Hz, order 2, cutoff 20.0 Hz, padlen default.
    pub const CASE_B: Case = Case {
        n: 800,
        fs_hz: 500.0,
        order: 2,
        cutoff_hz: 20.0,
        samples: &[
            (0, 0.0339949612866286),
            (1, 0.4649312813037044),
            (2, 0.7485906557054247),
            (7, -0.3467453959559629),
            (250, -0.16652161168041768),
            (499, -0.05554217360955299),
            (500, 0.10100046298893867),
            (501, 0.23551649129884197),
            (797, -0.0916623753967952),
            (798, -0.05093728858344207),
            (799, -0.03821101807665542),
        ],
        rms: 0.3572844011008033,
    };
    /// Case C: n = 1500, fs = 1000.0 Hz, order 8, cutoff 100.0 Hz, padlen default.
    pub const CASE_C: Case = Case {
        n: 1500,
        fs_hz: 1000.0,
        order: 8,
        cutoff_hz: 100.0,
        samples: &[
            (0, -0.002273796387107802),
            (1, 0.3166629885941648),
            (2, 0.023827204195490545),
            (7, 0.25498654894607087),
            (250, 0.4216231905589092),
            (499, -0.06722102320144158),
            (500, 0.4611987202867758),
            (501, 0.40680828770364197),
            (1497, -0.20464658551094111),
            (1498, -0.3696775867535174),
            (1499, 0.021148944532949965),
        ],
        rms: 0.3544362387932227,
    };
    /// Case SHORT: n = 12, fs = 1000.0 Hz, order 4, cutoff 50.0 Hz, padlen 11.
    pub const CASE_SHORT: Case = Case {
        n: 12,
        fs_hz: 1000.0,
        order: 4,
        cutoff_hz: 50.0,
        samples: &[
            (0, 0.1103243746594042),
            (1, 0.6384008682494012),
            (2, 0.988900615684578),
            (3, 1.0483490121898773),
            (4, 0.7911537033014743),
            (5, 0.28814416057380865),
            (6, -0.3146403841396239),
            (7, -0.8403149815234587),
            (8, -1.1348832478263526),
            (9, -1.1136767056583212),
            (10, -0.786145892002931),
            (11, -0.25143538384307407),
        ],
        rms: 0.7756850306339653,
    };
}

#[cfg(test)]
mod tests {
    use super::scipy_fixtures::*;
    use super::*;
    use std::f64::consts::PI;

    /// Tolerance against SciPy: both run the same recursions in f64, so they differ by rounding
    /// only (observed ≤ 5e-16 on these cases); 1e-12 leaves room for a different order of
    /// operations and still catches any change of design, padding or initial state.
    const SCIPY_TOL: f64 = 1e-12;

    fn high_pass(order: usize, cutoff_hz: f64, period_s: f64) -> HighPass {
        let cfg = MetricsConfig {
            highpass_cutoff_hz: cutoff_hz,
            highpass_order: order,
        };
        HighPass::new(&cfg, period_s).expect("valid test filter")
    }

    fn paper_high_pass() -> HighPass {
        HighPass::new(&MetricsConfig::default(), 0.001).expect("paper filter")
    }

    fn sine(n: usize, freq_hz: f64, phase: f64, period_s: f64) -> Vec<f64> {
        (0..n)
            .map(|k| (2.0 * PI * freq_hz * k as f64 * period_s + phase).sin())
            .collect()
    }

    /// |H(f)|² of one pass of the digital Butterworth high-pass (bilinear, pre-warped):
    /// 1 / (1 + (tan(π f_c T) / tan(π f T))^(2N)). Zero-phase filtering multiplies a sinusoid by
    /// |H|² (forward and backward pass), so this is the predicted RMS ratio.
    fn predicted_zero_phase_gain(order: usize, cutoff_hz: f64, freq_hz: f64, period_s: f64) -> f64 {
        let ratio = (PI * cutoff_hz * period_s).tan() / (PI * freq_hz * period_s).tan();
        1.0 / (1.0 + ratio.powi(2 * order as i32))
    }

    fn check_case(case: &Case, x: &[f64], padlen_default: bool) {
        let hp = high_pass(case.order, case.cutoff_hz, 1.0 / case.fs_hz);
        assert_eq!(x.len(), case.n);
        assert_eq!(hp.default_padlen() < case.n, padlen_default);
        let y = hp.filter_zero_phase(x);
        assert_eq!(y.len(), case.n);
        for &(i, expected) in case.samples {
            assert!(
                (y[i] - expected).abs() <= SCIPY_TOL * expected.abs().max(1.0),
                "sample {i}: got {}, SciPy {expected}",
                y[i]
            );
        }
        let got = hp.zero_phase_rms(x);
        assert!(
            (got - case.rms).abs() <= SCIPY_TOL * case.rms,
            "rms: got {got}, SciPy {}",
            case.rms
        );
    }

    #[test]
    fn matches_scipy_order_4_at_50_hz_3001_samples() {
        check_case(&CASE_A, &signal_a(CASE_A.n, CASE_A.fs_hz), true);
    }

    #[test]
    fn matches_scipy_order_2_at_20_hz_500_hz_sampling() {
        check_case(&CASE_B, &signal_b(CASE_B.n, CASE_B.fs_hz), true);
    }

    #[test]
    fn matches_scipy_order_8_at_100_hz() {
        check_case(&CASE_C, &signal_c(CASE_C.n, CASE_C.fs_hz), true);
    }

    #[test]
    fn matches_scipy_on_a_window_shorter_than_the_padding() {
        // 12 samples ≤ padlen 15: padded by 11, as sosfiltfilt(sos, x, padlen=11).
        check_case(
            &CASE_SHORT,
            &signal_short(CASE_SHORT.n, CASE_SHORT.fs_hz),
            false,
        );
    }

    #[test]
    fn paper_design_matches_scipy_butter() {
        // scipy.signal.butter(4, 50, btype="highpass", fs=1000, output="sos")
        let scipy = [
            [
                0.6620158372026176,
                -1.3240316744052352,
                0.6620158372026176,
                1.0,
                -1.4796742169311934,
                0.5558215432824889,
            ],
            [1.0, -2.0, 1.0, 1.0, -1.700964331943526, 0.7884997398152981],
        ];
        let hp = paper_high_pass();
        assert_eq!(hp.order(), 4);
        assert_eq!(hp.cutoff_hz(), 50.0);
        assert_eq!(hp.period_s(), 0.001);
        assert_eq!(hp.default_padlen(), 15);
        let got = hp.sections();
        assert_eq!(got.len(), 2);
        for (g, s) in got.iter().zip(scipy.iter()) {
            for (a, b) in g.iter().zip(s.iter()) {
                assert!((a - b).abs() < 1e-14, "{got:?}");
            }
        }
    }

    #[test]
    fn low_frequency_sine_is_removed() {
        // 4th-order Butterworth at 50 Hz, 1 kHz: one pass gives |H(3 Hz)| = 1.254e-5, so
        // zero-phase filtering predicts an RMS ratio |H|² = 1.5724e-10 for a steady 3 Hz sine.
        let hp = paper_high_pass();
        let predicted = predicted_zero_phase_gain(4, 50.0, 3.0, 0.001);
        assert!((predicted - 1.5724e-10).abs() < 1e-14, "{predicted}");
        let x = sine(3001, 3.0, 0.7, 0.001);
        let y = hp.filter_zero_phase(&x);
        // Whole run: the padded edges leave a start-up residue (SciPy: 4.45e-5 of the input RMS);
        // the brief's bar is 1e-3.
        let whole = rms(&y) / rms(&x);
        assert!(whole < 1e-3, "{whole}");
        // Away from the edges (transients decay as 0.89^k, gone after 1 s) only the steady state
        // remains, so the ratio is |H|² up to rounding (SciPy: 1.57243e-10, 2e-8 relative off).
        let interior = rms(&y[1000..2000]) / rms(&x[1000..2000]);
        assert!(
            (interior / predicted - 1.0).abs() < 1e-4,
            "{interior} vs {predicted}"
        );
    }

    #[test]
    fn high_frequency_sine_passes() {
        // |H(200 Hz)|² = 0.999995: the 200 Hz sine passes; edges move the RMS by 2e-4 (SciPy).
        let hp = paper_high_pass();
        let x = sine(3001, 200.0, 0.7, 0.001);
        let ratio = hp.zero_phase_rms(&x) / rms(&x);
        assert!((ratio - 1.0).abs() < 0.01, "{ratio}");
        assert!((predicted_zero_phase_gain(4, 50.0, 200.0, 0.001) - 1.0).abs() < 1e-5);
    }

    #[test]
    fn zero_phase_means_no_lag() {
        // A narrow pulse at tick 1000: a causal filter would move (and skew) it, the zero-phase
        // one keeps the peak on tick 1000 and its response symmetric about it.
        let hp = paper_high_pass();
        let x: Vec<f64> = (0..2001)
            .map(|k| (-((k as f64 - 1000.0) / 2.0).powi(2)).exp())
            .collect();
        let y = hp.filter_zero_phase(&x);
        let peak = y
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .map(|(i, _)| i);
        assert_eq!(peak, Some(1000));
        for k in 1..200 {
            assert!(
                (y[1000 + k] - y[1000 - k]).abs() < 1e-12,
                "asymmetric at ±{k}: {} vs {}",
                y[1000 + k],
                y[1000 - k]
            );
        }
        // The same pulse through one causal pass peaks later: the test above can fail.
        let mut causal = hp.started_at(0.0);
        let single = sosfilt_dyn(x.iter(), &mut causal);
        let single_peak = single
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .map(|(i, _)| i);
        assert_ne!(single_peak, Some(1000));
    }

    #[test]
    fn short_path_is_the_same_algorithm_as_the_long_one() {
        // The crate's sosfiltfilt (inputs longer than 15) and the fallback used for shorter ones
        // must be one algorithm: asked for the same padding, the fallback gives the same result.
        let hp = paper_high_pass();
        for n in [16, 40, 3001] {
            let x = signal_a(n, 1000.0);
            let crate_path = hp.filter_zero_phase(&x);
            let own_path = hp.filtfilt_odd_padded(&x, hp.default_padlen());
            for (a, b) in crate_path.iter().zip(own_path.iter()) {
                assert!((a - b).abs() < 1e-14, "n = {n}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn no_panic_on_empty_short_or_odd_inputs() {
        for order in [2, 4, 6, 8] {
            let hp = high_pass(order, 50.0, 0.001);
            assert!(hp.filter_zero_phase(&[]).is_empty());
            assert_eq!(hp.zero_phase_rms(&[]), 0.0);
            for n in 1..=(hp.default_padlen() + 2) {
                let x = signal_short(n, 1000.0);
                let y = hp.filter_zero_phase(&x);
                assert_eq!(y.len(), n);
                assert!(y.iter().all(|v| v.is_finite()), "order {order}, n {n}");
            }
        }
        let hp = paper_high_pass();
        // One sample is a constant: a high-pass removes it.
        assert!(hp.filter_zero_phase(&[3.0])[0].abs() < 1e-12);
        // A constant of any length is removed.
        assert!(hp.zero_phase_rms(&[2.5; 1000]) < 1e-12);
        // Non-finite input propagates instead of panicking.
        let y = hp.filter_zero_phase(&[1.0, f64::NAN, 2.0, 3.0]);
        assert_eq!(y.len(), 4);
    }

    #[test]
    fn designs_at_the_edges_of_the_valid_range() {
        for cutoff_hz in [1e-3, 1.0, 250.0, 499.0, 499.999] {
            for order in [2, 4, 6, 8] {
                let hp = high_pass(order, cutoff_hz, 0.001);
                assert_eq!(hp.sections().len(), order / 2);
                let y = hp.filter_zero_phase(&signal_a(500, 1000.0));
                assert!(
                    y.iter().all(|v| v.is_finite()),
                    "{cutoff_hz} Hz order {order}"
                );
            }
        }
    }

    #[test]
    fn construction_rejects_cutoff_at_nyquist_or_bad_period() {
        let at_nyquist = MetricsConfig {
            highpass_cutoff_hz: 500.0,
            ..MetricsConfig::default()
        };
        let err = HighPass::new(&at_nyquist, 0.001).expect_err("at Nyquist");
        assert_eq!(err.key, "highpass_cutoff_hz");
        let odd = MetricsConfig {
            highpass_order: 5,
            ..MetricsConfig::default()
        };
        assert_eq!(
            HighPass::new(&odd, 0.001).expect_err("odd order").key,
            "highpass_order"
        );
        assert!(HighPass::new(&MetricsConfig::default(), 0.0).is_err());
    }
}
