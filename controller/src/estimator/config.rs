//! `[controller.estimator]`: which estimator sits between the encoder and the law, and what the
//! controller is told about its sensor (resolution, noise) and its arm.
//!
//! The controller never reads the plant's section: on a real arm it is told the encoder's
//! resolution here, as a drive's commissioning sheet would give it.

use config_rules::{InvalidKey, Rule, count_in_range, each_positive_at_most, in_range};
use serde::{Deserialize, Serialize};

/// Which estimator runs (`controller.estimator.kind`).
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    Hash,
    Serialize,
    Deserialize,
    strum::IntoStaticStr,
    strum::EnumIter,
)]
#[serde(rename_all = "kebab-case")]
#[strum(serialize_all = "kebab-case")]
pub enum EstimatorKind {
    /// `"none"`: the measured angle and velocity as given; `ṡ_f` from the per-sample change of
    /// `s` (the paper's law on an ideal sensor). The default.
    #[default]
    None,
    /// `"filtered-difference"`: velocity by backward difference of the measured angle, through a
    /// first-order low-pass of `cutoff_hz`; acceleration likewise from the filtered velocity.
    FilteredDifference,
    /// `"observer"`: a steady-state Kalman filter on the identified model with a disturbance
    /// state, fed the measured angle and the command the drive applied.
    Observer,
    /// `"differentiator"`: Levant's second-order robust exact differentiator of the angle.
    Differentiator,
}

impl EstimatorKind {
    /// Every estimator, in a fixed order.
    pub const ALL: [EstimatorKind; 4] = [
        EstimatorKind::None,
        EstimatorKind::FilteredDifference,
        EstimatorKind::Observer,
        EstimatorKind::Differentiator,
    ];

    /// The configuration spelling.
    pub fn name(self) -> &'static str {
        self.into()
    }
}

impl std::fmt::Display for EstimatorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Largest encoder resolution accepted (counts per joint revolution): 2³⁰, far beyond any
/// absolute encoder (2²⁶ is the best sold today).
pub const MAX_COUNTS_PER_REV: u32 = 1 << 30;
/// Largest command delay (ticks) the observer's model accepts.
pub const MAX_COMMAND_DELAY_TICKS: u32 = 4;

fn default_cutoff_hz() -> f64 {
    100.0
}

fn default_walk() -> [f64; 2] {
    [0.01, 0.01]
}

fn default_lipschitz() -> [f64; 2] {
    [1000.0, 1000.0]
}

fn default_delay() -> u32 {
    1
}

/// `[controller.estimator]`. Every key has a default; the section may be left out (then `kind =
/// "none"`, today's behaviour).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorConfig {
    /// The estimator. Default `"none"`.
    #[serde(default)]
    pub kind: EstimatorKind,
    /// The encoder's resolution, counts per joint revolution; 0 (default) when unknown or
    /// exact. Sets the angle noise the observer and the differentiator expect: a quantisation
    /// step q = 2π / counts is uniform noise of variance q²/12.
    #[serde(default)]
    pub encoder_counts_per_rev: u32,
    /// Standard deviation of any further angle noise (rad), beside the quantisation. Default 0.
    #[serde(default)]
    pub noise_q_rad: f64,
    /// `filtered-difference`: the low-pass cut-off (Hz). Default 100.
    #[serde(default = "default_cutoff_hz")]
    pub cutoff_hz: f64,
    /// `observer`: how fast the torque the identified model misses (coupling, friction, payload)
    /// wanders, per axis: a random walk whose change over τ seconds has standard deviation
    /// `walk · √τ` (N·m/√s). Larger: a faster, noisier observer. Default [0.01, 0.01], the
    /// recommended slow observer (README, "Real sensors").
    #[serde(default = "default_walk")]
    pub disturbance_walk_nm_per_sqrt_s: [f64; 2],
    /// `differentiator`: the bound L on |θ⃛| per axis (rad/s³) the differentiator is exact for.
    /// Larger: faster, noisier. Default [1000, 1000]: in closed loop θ⃛ is set by the law's own
    /// voltage steps (20 mV in one tick is k Δu / J ≈ 0.5 rad/s² on axis 1, 470 rad/s³).
    #[serde(default = "default_lipschitz")]
    pub lipschitz_rad_s3: [f64; 2],
    /// `observer`: ticks from the controller's answer to the tick over which the drive applies
    /// it. 1 in this runtime (the answer to sample k acts from tick k + 1 to k + 2). Default 1.
    #[serde(default = "default_delay")]
    pub command_delay_ticks: u32,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        Self {
            kind: EstimatorKind::None,
            encoder_counts_per_rev: 0,
            noise_q_rad: 0.0,
            cutoff_hz: default_cutoff_hz(),
            disturbance_walk_nm_per_sqrt_s: default_walk(),
            lipschitz_rad_s3: default_lipschitz(),
            command_delay_ticks: default_delay(),
        }
    }
}

impl EstimatorConfig {
    /// The angle noise variance the sensor settings imply (rad²): q²/12 + `noise_q_rad`².
    pub fn angle_noise_variance_rad2(&self) -> f64 {
        let quantisation = if self.encoder_counts_per_rev == 0 {
            0.0
        } else {
            let step_rad = std::f64::consts::TAU / f64::from(self.encoder_counts_per_rev);
            step_rad * step_rad / 12.0
        };
        quantisation + self.noise_q_rad * self.noise_q_rad
    }

    /// Checks every key (whatever the kind); keys relative to `[controller.estimator]`.
    /// `period_s` is the tick period, against which the cut-off is checked.
    pub fn validate(&self, period_s: f64) -> Rule {
        if self.encoder_counts_per_rev != 0 {
            count_in_range(
                "encoder_counts_per_rev",
                self.encoder_counts_per_rev,
                64,
                MAX_COUNTS_PER_REV,
            )?;
        }
        in_range("noise_q_rad", self.noise_q_rad, 0.0, 0.1)?;
        let nyquist_hz = 0.5 / period_s;
        if !(self.cutoff_hz > 0.0 && self.cutoff_hz < nyquist_hz) {
            return Err(InvalidKey::new(
                "cutoff_hz",
                format!(
                    "must lie in (0, {}) Hz, below the Nyquist frequency of the tick (got {})",
                    config_rules::show(nyquist_hz),
                    config_rules::show(self.cutoff_hz)
                ),
            ));
        }
        each_positive_at_most(
            "disturbance_walk_nm_per_sqrt_s",
            &self.disturbance_walk_nm_per_sqrt_s,
            1e4,
        )?;
        each_positive_at_most("lipschitz_rad_s3", &self.lipschitz_rad_s3, 1e7)?;
        count_in_range(
            "command_delay_ticks",
            self.command_delay_ticks,
            0,
            MAX_COMMAND_DELAY_TICKS,
        )?;
        if self.kind == EstimatorKind::Observer && self.angle_noise_variance_rad2() == 0.0 {
            return Err(InvalidKey::new(
                "encoder_counts_per_rev",
                "the observer needs to know the sensor: set encoder_counts_per_rev (or \
                 noise_q_rad) to the encoder's resolution",
            ));
        }
        Ok(())
    }
}
