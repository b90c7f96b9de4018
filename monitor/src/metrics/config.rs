//! The `[metrics]` section of a run configuration: how chattering is measured.

use config_rules::{InvalidKey, Rule};
use serde::{Deserialize, Serialize};

/// Smallest Butterworth order accepted by [`MetricsConfig::validate`].
pub const MIN_HIGHPASS_ORDER: usize = 2;
/// Largest Butterworth order accepted by [`MetricsConfig::validate`].
pub const MAX_HIGHPASS_ORDER: usize = 8;

/// The `[metrics]` section: the high-pass that separates chattering from the motion (docs/model.md,
/// "Metrics"). Every caller (offline run, live monitor, reports) builds its metrics from this.
///
/// Defaults (used for a missing key or a missing section): `highpass_cutoff_hz = 50.0`,
/// `highpass_order = 4`, the values of docs/model.md.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsConfig {
    /// Cutoff (−3 dB point of each pass; the zero-phase result is −6 dB there) of the Butterworth
    /// high-pass applied to `u` and to the joint velocity, in Hz. Must lie in (0, Nyquist), Nyquist
    /// = 1 / (2 `period_s`): 500 Hz at the paper's 1 kHz. Default 50.
    pub highpass_cutoff_hz: f64,
    /// Order of the Butterworth high-pass (one pass; zero-phase filtering doubles its roll-off).
    /// Even, in 2..=8, so that the filter is a cascade of whole second-order sections. Default 4.
    pub highpass_order: usize,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        Self {
            highpass_cutoff_hz: 50.0,
            highpass_order: 4,
        }
    }
}

impl MetricsConfig {
    /// Checks the rules that do not depend on the sampling period: cutoff finite and positive,
    /// order even and in 2..=8. Keys are relative to the section (`highpass_order`).
    pub fn validate(&self) -> Result<(), InvalidKey> {
        config_rules::positive("highpass_cutoff_hz", self.highpass_cutoff_hz)?;
        config_rules::count_in_range(
            "highpass_order",
            self.highpass_order,
            MIN_HIGHPASS_ORDER,
            MAX_HIGHPASS_ORDER,
        )?;
        if !self.highpass_order.is_multiple_of(2) {
            return Err(InvalidKey::new(
                "highpass_order",
                format!("must be even (got {})", self.highpass_order),
            ));
        }
        Ok(())
    }

    /// [`validate`](Self::validate), plus the cutoff below the Nyquist frequency of `period_s`
    /// (the run's tick period, `system.tick_period_s`). A `period_s` that is not finite and
    /// positive has no Nyquist frequency; it is reported against `highpass_cutoff_hz`, the key
    /// that cannot be checked (the period's own section reports the period itself).
    pub fn validate_for_period(&self, period_s: f64) -> Result<(), InvalidKey> {
        self.validate()?;
        below_nyquist("highpass_cutoff_hz", self.highpass_cutoff_hz, period_s)
    }
}

/// `cutoff_hz` must lie strictly below the Nyquist frequency 1 / (2 `period_s`).
fn below_nyquist(key: &str, cutoff_hz: f64, period_s: f64) -> Rule {
    if !(period_s.is_finite() && period_s > 0.0) {
        return Err(InvalidKey::new(
            key,
            format!(
                "cannot be checked against the Nyquist frequency: the sampling period must be \
                 positive (got period_s = {period_s})"
            ),
        ));
    }
    let nyquist_hz = 0.5 / period_s;
    if cutoff_hz < nyquist_hz {
        Ok(())
    } else {
        Err(InvalidKey::new(
            key,
            format!(
                "must be below the Nyquist frequency {nyquist_hz} Hz of the {period_s} s period \
                 (got {cutoff_hz})"
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_model_md() {
        let cfg = MetricsConfig::default();
        assert_eq!(cfg.highpass_cutoff_hz, 50.0);
        assert_eq!(cfg.highpass_order, 4);
        assert!(cfg.validate().is_ok());
        assert!(cfg.validate_for_period(0.001).is_ok());
    }

    #[test]
    fn paper_common_metrics_section_deserializes() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/paper-common.toml");
        let text = std::fs::read_to_string(path).expect("configs/paper-common.toml is in the repo");
        let doc: toml::Table = toml::from_str(&text).expect("paper-common.toml parses");
        let section = doc
            .get("metrics")
            .expect("paper-common.toml has [metrics]")
            .clone();
        let cfg: MetricsConfig = section.try_into().expect("[metrics] fits MetricsConfig");
        assert_eq!(
            cfg,
            MetricsConfig {
                highpass_cutoff_hz: 50.0,
                highpass_order: 4
            }
        );
        let period_s = doc["system"]["tick_period_s"]
            .as_float()
            .expect("system.tick_period_s is a float");
        assert!(cfg.validate_for_period(period_s).is_ok());
    }

    #[test]
    fn missing_keys_take_defaults_and_unknown_keys_are_rejected() {
        let cfg: MetricsConfig = toml::from_str("highpass_order = 2").expect("partial section");
        assert_eq!(cfg.highpass_order, 2);
        assert_eq!(cfg.highpass_cutoff_hz, 50.0);
        let err = toml::from_str::<MetricsConfig>("highpass_cutoff = 50.0")
            .expect_err("a key without its unit is unknown");
        assert!(err.to_string().contains("highpass_cutoff"), "{err}");
    }

    #[test]
    fn order_must_be_even_and_in_range() {
        for order in [0, 1, 3, 5, 7, 9, 10] {
            let cfg = MetricsConfig {
                highpass_order: order,
                ..MetricsConfig::default()
            };
            let err = cfg.validate().expect_err("order out of rule");
            assert_eq!(err.key, "highpass_order");
            assert!(err.rule.contains(&order.to_string()), "{err}");
        }
        let err = MetricsConfig {
            highpass_order: 3,
            ..MetricsConfig::default()
        }
        .validate()
        .expect_err("odd order");
        assert_eq!(err.rule, "must be even (got 3)");
        for order in [2, 4, 6, 8] {
            let cfg = MetricsConfig {
                highpass_order: order,
                ..MetricsConfig::default()
            };
            assert!(cfg.validate_for_period(0.001).is_ok(), "order {order}");
        }
    }

    #[test]
    fn cutoff_must_be_positive_and_below_nyquist() {
        for bad in [0.0, -50.0, f64::NAN, f64::INFINITY] {
            let cfg = MetricsConfig {
                highpass_cutoff_hz: bad,
                ..MetricsConfig::default()
            };
            assert_eq!(
                cfg.validate().expect_err("bad cutoff").key,
                "highpass_cutoff_hz"
            );
        }
        // Nyquist of 1 ms is 500 Hz: 500 itself and above are rejected, just below is fine.
        for bad in [500.0, 600.0] {
            let cfg = MetricsConfig {
                highpass_cutoff_hz: bad,
                ..MetricsConfig::default()
            };
            assert!(cfg.validate().is_ok(), "no period, no Nyquist rule");
            let err = cfg
                .validate_for_period(0.001)
                .expect_err("cutoff >= Nyquist");
            assert_eq!(err.key, "highpass_cutoff_hz");
            assert!(err.rule.contains("Nyquist frequency 500 Hz"), "{err}");
            assert!(err.rule.contains(&format!("(got {bad})")), "{err}");
        }
        let cfg = MetricsConfig {
            highpass_cutoff_hz: 499.0,
            ..MetricsConfig::default()
        };
        assert!(cfg.validate_for_period(0.001).is_ok());
        // The same 50 Hz is above Nyquist at 10 ms (50 Hz Nyquist).
        let err = MetricsConfig::default()
            .validate_for_period(0.01)
            .expect_err("50 Hz at 100 Hz sampling");
        assert_eq!(err.key, "highpass_cutoff_hz");
        for bad_period in [0.0, -0.001, f64::NAN] {
            let err = MetricsConfig::default()
                .validate_for_period(bad_period)
                .expect_err("no Nyquist without a period");
            assert_eq!(err.key, "highpass_cutoff_hz");
        }
    }
}
