//! State estimators between the encoder and the law (`[controller.estimator]`).
//!
//! A drive reports the angle on a count grid and the velocity as a difference of counts; the
//! paper's laws were derived for the exact state. The estimator turns what the drive reports into
//! the state the law sees: the angle θ̂, the velocity θ̂̇ and the acceleration θ̂̈, from which the
//! fuzzy input ṡ_f is taken ([`Estimate::qdd_rad_s2`]). Four kinds ([`EstimatorKind`]):
//!
//! | kind | θ̂ | θ̂̇ | θ̂̈ | delay | noise |
//! |---|---|---|---|---|---|
//! | `none` | measured | measured | — (ṡ_f from Δs) | none | the sensor's |
//! | `filtered-difference` | measured | low-passed difference | low-passed difference of θ̂̇ | T/2 + 1/(2π f_c) | σ α √(2/(2−α))/T ([`filtered_difference`]) |
//! | `observer` | model-based | model-based | model + d̂ | none for what the model explains; d̂ lags by its bandwidth | set by σ_w against r ([`observer`]) |
//! | `differentiator` | z₀ | z₁ | z₂ | finite-time convergence | ∝ L^(1/3) ε^(2/3) ([`differentiator`]) |
//!
//! Each is a plain step over plain data, allocation-free, one per axis; the controller calls
//! [`Estimator::update`] once per tick before the law and [`Estimator::record_command`] after it.

pub mod config;
pub mod differentiator;
pub mod filtered_difference;
pub mod kalman;
pub mod observer;

use config_rules::InvalidKey;
use nalgebra::Vector2;

pub use config::{EstimatorConfig, EstimatorKind};
use differentiator::Differentiator;
use filtered_difference::FilteredDifference;
use observer::{AxisModel, AxisObserver};

use crate::config::IdentifiedModel;

/// What the law sees at a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// θ̂ (rad).
    pub q_rad: Vector2<f64>,
    /// θ̂̇ (rad/s).
    pub qd_rad_s: Vector2<f64>,
    /// θ̂̈ (rad/s²); `None` under `"none"`, where the fuzzy input is the per-sample change of s.
    pub qdd_rad_s2: Option<Vector2<f64>>,
}

/// The estimator of both axes.
// The controller holds exactly one, built once and never moved in the loop: the observer's size
// costs nothing, and a box would only add an indirection to every tick.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Estimator {
    /// `"none"`.
    None,
    /// `"filtered-difference"`.
    FilteredDifference([FilteredDifference; 2]),
    /// `"observer"`, with the voltages the controller answered, newest first.
    Observer {
        /// One observer per axis.
        axes: [AxisObserver; 2],
        /// `commands[j]` is the answer of j + 1 ticks ago (0 V before the first).
        commands: [Vector2<f64>; config::MAX_COMMAND_DELAY_TICKS as usize + 1],
        /// Ticks from an answer to the tick over which it is applied.
        delay_ticks: usize,
    },
    /// `"differentiator"`.
    Differentiator([Differentiator; 2]),
}

impl Estimator {
    /// The estimator of `cfg` (validated here; keys relative to `[controller.estimator]`) on the
    /// identified model `model`, at tick `period_s`.
    pub fn new(
        cfg: &EstimatorConfig,
        model: &IdentifiedModel,
        period_s: f64,
    ) -> Result<Self, InvalidKey> {
        cfg.validate(period_s)?;
        Ok(match cfg.kind {
            EstimatorKind::None => Estimator::None,
            EstimatorKind::FilteredDifference => Estimator::FilteredDifference(
                [0, 1].map(|_| FilteredDifference::new(cfg.cutoff_hz, period_s)),
            ),
            EstimatorKind::Differentiator => Estimator::Differentiator(
                [0, 1].map(|i| Differentiator::new(cfg.lipschitz_rad_s3[i], period_s)),
            ),
            EstimatorKind::Observer => {
                let r = cfg.angle_noise_variance_rad2();
                let axis = |i: usize| {
                    let m = AxisModel {
                        inertia_kg_m2: model.inertia_kg_m2[i],
                        damping_kg_m2_s: model.damping_kg_m2_s[i],
                        gain_nm_per_v: model.gain_nm_per_v[i],
                    };
                    AxisObserver::new(m, cfg.disturbance_walk_nm_per_sqrt_s[i], r, period_s)
                        .map_err(|e| InvalidKey::new(format!("{}[{i}]", e.key), e.rule))
                };
                Estimator::Observer {
                    axes: [axis(0)?, axis(1)?],
                    commands: [Vector2::zeros(); config::MAX_COMMAND_DELAY_TICKS as usize + 1],
                    delay_ticks: cfg.command_delay_ticks as usize,
                }
            }
        })
    }

    /// One tick: what the drive reported (angle, velocity) turned into what the law sees.
    pub fn update(&mut self, q_rad: Vector2<f64>, qd_rad_s: Vector2<f64>) -> Estimate {
        let mut out = [(0.0, 0.0, 0.0); 2];
        match self {
            Estimator::None => {
                return Estimate {
                    q_rad,
                    qd_rad_s,
                    qdd_rad_s2: None,
                };
            }
            Estimator::FilteredDifference(axes) => {
                for (i, f) in axes.iter_mut().enumerate() {
                    out[i] = f.update(q_rad[i], qd_rad_s[i]);
                }
            }
            Estimator::Differentiator(axes) => {
                for (i, f) in axes.iter_mut().enumerate() {
                    out[i] = f.update(q_rad[i], qd_rad_s[i]);
                }
            }
            Estimator::Observer {
                axes,
                commands,
                delay_ticks,
            } => {
                // Over the last tick the drive applied the answer of delay + 1 ticks ago; over
                // the coming one it applies the answer of `delay` ticks ago (with no delay that
                // is the answer not yet computed: the last one stands in for it).
                let u_last = commands[*delay_ticks];
                let u_next = commands[delay_ticks.saturating_sub(1)];
                for (i, o) in axes.iter_mut().enumerate() {
                    out[i] = o.update(q_rad[i], qd_rad_s[i], u_last[i], u_next[i]);
                }
            }
        }
        Estimate {
            q_rad: Vector2::new(out[0].0, out[1].0),
            qd_rad_s: Vector2::new(out[0].1, out[1].1),
            qdd_rad_s2: Some(Vector2::new(out[0].2, out[1].2)),
        }
    }

    /// The answer of this tick (after the clamp), for the observer's model of what is applied.
    pub fn record_command(&mut self, u_v: Vector2<f64>) {
        if let Estimator::Observer { commands, .. } = self {
            let n = commands.len();
            commands.copy_within(0..n - 1, 1);
            commands[0] = u_v;
        }
    }

    /// Back to the state right after construction.
    pub fn reset(&mut self) {
        match self {
            Estimator::None => {}
            Estimator::FilteredDifference(axes) => axes.iter_mut().for_each(|a| a.reset()),
            Estimator::Differentiator(axes) => axes.iter_mut().for_each(|a| a.reset()),
            Estimator::Observer { axes, commands, .. } => {
                axes.iter_mut().for_each(|a| a.reset());
                *commands = [Vector2::zeros(); config::MAX_COMMAND_DELAY_TICKS as usize + 1];
            }
        }
    }

    /// The two axis observers, under `"observer"`.
    pub fn observers(&self) -> Option<&[AxisObserver; 2]> {
        match self {
            Estimator::Observer { axes, .. } => Some(axes),
            _ => None,
        }
    }

    /// The kind of estimator.
    pub fn kind(&self) -> EstimatorKind {
        match self {
            Estimator::None => EstimatorKind::None,
            Estimator::FilteredDifference(_) => EstimatorKind::FilteredDifference,
            Estimator::Observer { .. } => EstimatorKind::Observer,
            Estimator::Differentiator(_) => EstimatorKind::Differentiator,
        }
    }
}

#[cfg(test)]
mod tests;
