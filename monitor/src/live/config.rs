//! `[monitor]`: the live monitor's windows, refresh rate and alarm thresholds.

use config_rules::{InvalidKey, Rule, in_range, positive_at_most};
use serde::{Deserialize, Serialize};

/// The `[monitor]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonitorConfig {
    /// Sliding window of the live chattering and timing figures (s).
    pub window_s: f64,
    /// History the plots show (s).
    pub history_s: f64,
    /// How often the figures are recomputed and the screen redrawn (Hz).
    pub refresh_hz: f64,
    /// Chattering alarm: high-pass RMS of u over the window above this, on either axis (mV).
    pub alarm_hp_rms_u_mv: f64,
    /// Latency alarm: sample→command p99 over the window above this (µs).
    pub alarm_latency_p99_us: f64,
    /// Deadline alarm: deadline misses per second over the window above this.
    pub alarm_deadline_misses_per_s: f64,
}

impl Default for MonitorConfig {
    fn default() -> Self {
        Self {
            window_s: 1.0,
            history_s: 5.0,
            refresh_hz: 10.0,
            alarm_hp_rms_u_mv: 5.0,
            alarm_latency_p99_us: 500.0,
            alarm_deadline_misses_per_s: 1.0,
        }
    }
}

impl MonitorConfig {
    /// Checks the section; keys relative to `[monitor]`.
    pub fn validate(&self) -> Rule {
        in_range("window_s", self.window_s, 0.05, 60.0)?;
        in_range("history_s", self.history_s, 0.1, 600.0)?;
        in_range("refresh_hz", self.refresh_hz, 0.2, 60.0)?;
        positive_at_most("alarm_hp_rms_u_mv", self.alarm_hp_rms_u_mv, 1e5)?;
        positive_at_most("alarm_latency_p99_us", self.alarm_latency_p99_us, 1e6)?;
        positive_at_most(
            "alarm_deadline_misses_per_s",
            self.alarm_deadline_misses_per_s,
            1000.0,
        )?;
        if self.history_s < self.window_s {
            return Err(InvalidKey::new(
                "history_s",
                format!(
                    "must be at least window_s ({} s) (got {})",
                    self.window_s, self.history_s
                ),
            ));
        }
        Ok(())
    }
}
