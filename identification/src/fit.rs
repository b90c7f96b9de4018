//! The least-squares fit of the linear axis model (Eq. 1, `J q̈ + B q̇ + F = k u`) to a recorded
//! excitation, one axis per sweep.
//!
//! For the sweep of axis i (the other axis, o, held), every tick of the sweep gives one row of
//!
//! ```text
//! J q̈_i + B q̇_i + Fc sgn(q̇_i) + M_io q̈_o + τ0 = k u_i(t − d)
//! ```
//!
//! - the angles and the voltage pass the same zero-phase low-pass ([`crate::filter`]) and the
//!   derivatives are central differences of the filtered angles: only angles are used, never the
//!   drive's velocity, so an encoder's quantisation is smoothed before it is differentiated;
//! - `M_io q̈_o` takes up what the hold of the other axis lets through (the coupling inertia
//!   `M12`), so J is the inertia of axis i with the other axis held, the linearised diagonal
//!   `M_ii` at the pose; `τ0` is a constant torque (a cable, an offset of the amplifier);
//! - `d` is the transport delay from the recorded command to the torque, searched on a grid of
//!   quarter ticks (by linear interpolation of u) for the least residual: one tick of the loop,
//!   half a tick of the hold, the drive's own lag;
//! - k is not identifiable from voltages and motion alone: it is the drive's torque constant (its
//!   data sheet; `[controller.identified].gain_nm_per_v`), and the fit scales by it: the
//!   controller needs only J/k and B/k;
//! - the Coulomb term is kept when it lowers the residual by at least
//!   [`COULOMB_MIN_GAIN`] and comes out positive; else the model is refitted without it.
//!
//! The fit quality is stated twice: R² of the regression, and the fit of the model-predicted
//! velocity (the identified model simulated from the recorded voltage, free-running over the
//! sweep) to the measured one, `100 (1 − ‖v − v̂‖ / ‖v − mean v‖)` %.

use nalgebra::{DMatrix, DVector};

use crate::excitation::Schedule;
use crate::filter::{LowPass, MIN_SAMPLES};

/// Relative drop of the residual sum of squares that the Coulomb term must bring to be kept.
pub const COULOMB_MIN_GAIN: f64 = 0.01;
/// The grid of the delay search (ticks).
pub const DELAY_STEP_TICKS: f64 = 0.25;
/// Smoothing of `sgn` in the predicted velocity (rad/s), as the simulated arm's `tanh(q̇/v_s)`.
const PREDICTION_SMOOTHING_RAD_S: f64 = 0.01;

/// A recorded excitation: per tick from tick 0, the measured angles and the command sent.
#[derive(Debug, Clone, Copy)]
pub struct Recorded<'a> {
    /// Tick period (s).
    pub period_s: f64,
    /// Measured angles (rad), one per tick.
    pub q_rad: &'a [[f64; 2]],
    /// Commanded voltages (V), one per tick: the answer to that tick's sample.
    pub u_v: &'a [[f64; 2]],
}

/// What the fit needs besides the record.
#[derive(Debug, Clone, Copy)]
pub struct FitOptions {
    /// The low-pass cutoff (Hz).
    pub lowpass_hz: f64,
    /// The largest delay searched (ticks).
    pub max_delay_ticks: f64,
    /// How far each axis may have moved from the pose (rad).
    pub travel_rad: [f64; 2],
    /// The drive's torque constant k per axis (N·m/V).
    pub gain_nm_per_v: [f64; 2],
}

/// Why a record cannot be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// The record is shorter than the excitation.
    #[error(
        "the record holds {got} ticks, the excitation of [identify] {needed}: was it made by `scara identify` with this configuration?"
    )]
    TooShort {
        /// Ticks the schedule needs.
        needed: u64,
        /// Ticks recorded.
        got: usize,
    },
    /// An axis moved beyond its travel.
    #[error("axis {axis} moved {moved_rad:.3} rad from the pose, beyond identify.travel_rad[{index}] = {limit_rad}: lower identify.amplitude_v[{index}] or raise identify.centre_kp_v_per_rad[{index}]", index = axis - 1)]
    Travel {
        /// 1 or 2.
        axis: usize,
        /// The largest distance from the pose (rad).
        moved_rad: f64,
        /// The limit (rad).
        limit_rad: f64,
    },
    /// The fit gave a value that is not positive.
    #[error("axis {axis}: the fit gives {what} = {value:.4e}, not positive: the sweep moved the axis too little (raise identify.amplitude_v[{index}]) or the record is not an excitation", index = axis - 1)]
    NotPositive {
        /// 1 or 2.
        axis: usize,
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// A filter key is unusable.
    #[error("{0}")]
    Filter(#[from] config_rules::InvalidKey),
}

/// The fit of one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisFit {
    /// J (kg·m²): the inertia of this axis with the other held.
    pub inertia_kg_m2: f64,
    /// B (kg·m²/s).
    pub damping_kg_m2_s: f64,
    /// Fc (N·m), when the Coulomb term improved the fit.
    pub coulomb_nm: Option<f64>,
    /// Relative drop of the residual the Coulomb term brought.
    pub coulomb_gain: f64,
    /// M_io (kg·m²): the coupling to the held axis's acceleration.
    pub coupling_kg_m2: f64,
    /// τ0 (N·m).
    pub offset_nm: f64,
    /// The delay found (ticks).
    pub delay_ticks: f64,
    /// R² of the regression.
    pub r_squared: f64,
    /// Fit of the predicted velocity to the measured one (%).
    pub velocity_fit_pct: f64,
    /// The largest distance from the pose during the sweep (rad).
    pub travel_rad: f64,
    /// Time into the sweep (s), measured and predicted velocity (rad/s), every tick of the sweep.
    pub velocity: Vec<[f64; 3]>,
}

/// Fits both axes of `rec`, excited as `schedule` says.
pub fn fit(
    rec: &Recorded<'_>,
    schedule: &Schedule,
    opts: &FitOptions,
) -> Result<[AxisFit; 2], FitError> {
    let n = rec.q_rad.len().min(rec.u_v.len());
    let needed = schedule.total_ticks();
    if (n as u64) < needed || n < MIN_SAMPLES {
        return Err(FitError::TooShort { needed, got: n });
    }
    let lp = LowPass::new(opts.lowpass_hz, rec.period_s, "identify.lowpass_hz")?;
    let q: [Vec<f64>; 2] =
        [0, 1].map(|j| lp.apply(&rec.q_rad[..n].iter().map(|q| q[j]).collect::<Vec<_>>()));
    let u: [Vec<f64>; 2] =
        [0, 1].map(|j| lp.apply(&rec.u_v[..n].iter().map(|u| u[j]).collect::<Vec<_>>()));
    let signals = Filtered::new(q, u, rec.period_s, &lp);
    let pose = rec.q_rad[0];
    let axis = |i: usize| -> Result<AxisFit, FitError> {
        let range = schedule.sweep(i);
        let (lo, hi) = (range.start.max(1) as usize, (range.end as usize).min(n - 1));
        let moved_rad = rec.q_rad[lo..hi]
            .iter()
            .map(|q| (q[i] - pose[i]).abs())
            .fold(0.0, f64::max);
        if moved_rad > opts.travel_rad[i] {
            return Err(FitError::Travel {
                axis: i + 1,
                moved_rad,
                limit_rad: opts.travel_rad[i],
            });
        }
        let mut f = signals.fit_axis(i, lo..hi, opts)?;
        f.travel_rad = moved_rad;
        Ok(f)
    };
    Ok([axis(0)?, axis(1)?])
}

/// The filtered signals of the whole record and their derivatives.
struct Filtered {
    period_s: f64,
    qd: [Vec<f64>; 2],
    qdd: [Vec<f64>; 2],
    u: [Vec<f64>; 2],
    /// `sgn(q̇)` of each axis, filtered like the rest.
    sgn: [Vec<f64>; 2],
}

impl Filtered {
    fn new(q: [Vec<f64>; 2], u: [Vec<f64>; 2], period_s: f64, lp: &LowPass) -> Self {
        let n = q[0].len();
        let diff = |x: &[f64], k: usize| -> (f64, f64) {
            if k == 0 || k + 1 >= n {
                return (0.0, 0.0);
            }
            (
                (x[k + 1] - x[k - 1]) / (2.0 * period_s),
                (x[k + 1] - 2.0 * x[k] + x[k - 1]) / (period_s * period_s),
            )
        };
        let qd = [0, 1].map(|j| (0..n).map(|k| diff(&q[j], k).0).collect::<Vec<_>>());
        let qdd = [0, 1].map(|j| (0..n).map(|k| diff(&q[j], k).1).collect::<Vec<_>>());
        let sgn = [0, 1].map(|j| lp.apply(&qd[j].iter().map(|v| sign(*v)).collect::<Vec<_>>()));
        Self {
            period_s,
            qd,
            qdd,
            u,
            sgn,
        }
    }

    /// The fit of axis `i` over the ticks `rows`.
    fn fit_axis(
        &self,
        i: usize,
        rows: std::ops::Range<usize>,
        opts: &FitOptions,
    ) -> Result<AxisFit, FitError> {
        let o = 1 - i;
        let columns_with: [&[f64]; 4] = [&self.qdd[i], &self.qd[i], &self.qdd[o], &self.sgn[i]];
        let a_full = design_matrix(&columns_with, rows.clone());
        let a_plain = design_matrix(&columns_with[..3], rows.clone());
        let k = opts.gain_nm_per_v[i];
        let (delay, _) = best_delay(&a_full, &self.u[i], rows.clone(), k, opts.max_delay_ticks);
        let b = target(&self.u[i], rows.clone(), k, delay);
        let (theta_full, rss_full) = solve(&a_full, &b);
        let (theta_plain, rss_plain) = solve(&a_plain, &b);
        let coulomb_gain = 1.0 - rss_full / rss_plain;
        let keep = coulomb_gain >= COULOMB_MIN_GAIN && theta_full[3] > 0.0;
        let (theta, rss) = if keep {
            (theta_full, rss_full)
        } else {
            (theta_plain, rss_plain)
        };
        let mean_b = b.mean();
        let tss: f64 = b.iter().map(|x| (x - mean_b).powi(2)).sum();
        let coulomb_nm = keep.then(|| theta[3]);
        let offset_nm = theta[theta.len() - 1];
        for (what, value) in [("J", theta[0]), ("B", theta[1])] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(FitError::NotPositive {
                    axis: i + 1,
                    what,
                    value,
                });
            }
        }
        let mut fit = AxisFit {
            inertia_kg_m2: theta[0],
            damping_kg_m2_s: theta[1],
            coulomb_nm,
            coulomb_gain,
            coupling_kg_m2: theta[2],
            offset_nm,
            delay_ticks: delay,
            r_squared: 1.0 - rss / tss,
            velocity_fit_pct: 0.0,
            travel_rad: 0.0,
            velocity: Vec::new(),
        };
        self.predict(i, rows, k, &mut fit);
        Ok(fit)
    }

    /// The identified model simulated from the recorded voltage over `rows`, from the measured
    /// velocity at the first row; fills `fit.velocity` and `fit.velocity_fit_pct`.
    fn predict(&self, i: usize, rows: std::ops::Range<usize>, k: f64, fit: &mut AxisFit) {
        let o = 1 - i;
        let t = self.period_s;
        let mut v = self.qd[i][rows.start];
        let mut out = Vec::with_capacity(rows.len());
        for (n, r) in rows.clone().enumerate() {
            out.push([n as f64 * t, self.qd[i][r], v]);
            let torque = k * shifted(&self.u[i], r as f64 - fit.delay_ticks)
                - fit.damping_kg_m2_s * v
                - fit.coulomb_nm.unwrap_or(0.0) * (v / PREDICTION_SMOOTHING_RAD_S).tanh()
                - fit.coupling_kg_m2 * self.qdd[o][r]
                - fit.offset_nm;
            v += t * torque / fit.inertia_kg_m2;
        }
        let mean = out.iter().map(|x| x[1]).sum::<f64>() / out.len().max(1) as f64;
        let err: f64 = out
            .iter()
            .map(|x| (x[1] - x[2]).powi(2))
            .sum::<f64>()
            .sqrt();
        let spread: f64 = out
            .iter()
            .map(|x| (x[1] - mean).powi(2))
            .sum::<f64>()
            .sqrt();
        fit.velocity_fit_pct = 100.0 * (1.0 - err / spread);
        fit.velocity = out;
    }
}

fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// `x` at the fractional index `at`, linearly interpolated, clamped to the ends.
fn shifted(x: &[f64], at: f64) -> f64 {
    let last = x.len() - 1;
    let at = at.clamp(0.0, last as f64);
    let lo = at.floor() as usize;
    let hi = (lo + 1).min(last);
    let w = at - lo as f64;
    (1.0 - w) * x[lo] + w * x[hi]
}

/// The regression's matrix: the given columns over `rows`, then a column of ones (τ0).
fn design_matrix(columns: &[&[f64]], rows: std::ops::Range<usize>) -> DMatrix<f64> {
    let p = columns.len() + 1;
    DMatrix::from_fn(rows.len(), p, |r, c| {
        columns.get(c).map_or(1.0, |col| col[rows.start + r])
    })
}

/// `k u(t − d)` over `rows`.
fn target(u: &[f64], rows: std::ops::Range<usize>, k: f64, delay: f64) -> DVector<f64> {
    DVector::from_iterator(rows.len(), rows.map(|r| k * shifted(u, r as f64 - delay)))
}

/// Least squares `a θ ≈ b` by SVD, with the residual sum of squares.
fn solve(a: &DMatrix<f64>, b: &DVector<f64>) -> (DVector<f64>, f64) {
    let svd = a.clone().svd(true, true);
    let theta = svd
        .solve(b, 1e-12)
        .unwrap_or_else(|_| DVector::zeros(a.ncols()));
    let rss = (a * &theta - b).norm_squared();
    (theta, rss)
}

/// The delay on the grid up to `max_ticks` with the least residual, and that residual.
fn best_delay(
    a: &DMatrix<f64>,
    u: &[f64],
    rows: std::ops::Range<usize>,
    k: f64,
    max_ticks: f64,
) -> (f64, f64) {
    let svd = a.clone().svd(true, true);
    let steps = (max_ticks / DELAY_STEP_TICKS).floor() as usize;
    (0..=steps)
        .map(|s| {
            let d = s as f64 * DELAY_STEP_TICKS;
            let b = target(u, rows.clone(), k, d);
            let theta = svd
                .solve(&b, 1e-12)
                .unwrap_or_else(|_| DVector::zeros(a.ncols()));
            (d, (a * &theta - &b).norm_squared())
        })
        .fold(
            (0.0, f64::INFINITY),
            |best, x| if x.1 < best.1 { x } else { best },
        )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::IdentifyConfig;

    fn opts() -> FitOptions {
        FitOptions {
            lowpass_hz: 25.0,
            max_delay_ticks: 4.0,
            travel_rad: [0.5, 0.5],
            gain_nm_per_v: [1.0, 1.0],
        }
    }

    #[test]
    fn a_short_record_or_one_without_motion_is_refused() {
        let schedule = Schedule::new(&IdentifyConfig::default(), 0.001);
        let (q, u) = (vec![[0.0; 2]; 1000], vec![[0.0; 2]; 1000]);
        let rec = Recorded {
            period_s: 0.001,
            q_rad: &q,
            u_v: &u,
        };
        assert_eq!(
            fit(&rec, &schedule, &opts()),
            Err(FitError::TooShort {
                needed: 23_000,
                got: 1000
            })
        );
        let n = schedule.total_ticks() as usize;
        let (q, u) = (vec![[0.0, 1.0]; n], vec![[0.0; 2]; n]);
        let rec = Recorded {
            period_s: 0.001,
            q_rad: &q,
            u_v: &u,
        };
        let e = fit(&rec, &schedule, &opts()).expect_err("no motion");
        assert!(
            matches!(
                e,
                FitError::NotPositive {
                    axis: 1,
                    what: "J",
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("identify.amplitude_v[0]"), "{e}");
    }

    #[test]
    fn a_first_order_axis_is_fitted_exactly_with_its_delay() {
        // J q̈ + B q̇ = k u(t − 2 ticks), integrated finely, sampled at 1 kHz: the fit finds J, B
        // and the delay of two ticks.
        let cfg = IdentifyConfig::default();
        let schedule = Schedule::new(&cfg, 0.001);
        let n = schedule.total_ticks() as usize;
        let (j, b) = ([0.2, 0.05], [1.0, 0.5]);
        let mut q = vec![[0.0; 2]; n];
        let mut u = vec![[0.0; 2]; n];
        let (mut x, mut v) = ([0.0; 2], [0.0; 2]);
        for k in 0..n {
            q[k] = x;
            let t = k as f64 * 1e-3;
            u[k] = [
                (7.0 * t).sin() + (23.0 * t).sin(),
                (11.0 * t).sin() + (31.0 * t).sin(),
            ];
            let applied = if k >= 2 { u[k - 2] } else { [0.0; 2] };
            for _ in 0..100 {
                for i in 0..2 {
                    let a = (applied[i] - b[i] * v[i]) / j[i];
                    v[i] += a * 1e-5;
                    x[i] += v[i] * 1e-5;
                }
            }
        }
        let rec = Recorded {
            period_s: 0.001,
            q_rad: &q,
            u_v: &u,
        };
        let fits = fit(
            &rec,
            &schedule,
            &FitOptions {
                travel_rad: [10.0; 2],
                ..opts()
            },
        )
        .expect("fits");
        for i in 0..2 {
            let f = &fits[i];
            assert!((f.inertia_kg_m2 / j[i] - 1.0).abs() < 0.01, "{i}: {f:?}");
            assert!(
                (f.damping_kg_m2_s / b[i] - 1.0).abs() < 0.01,
                "{i}: J {} B {}",
                f.inertia_kg_m2,
                f.damping_kg_m2_s
            );
            assert!(
                (f.delay_ticks - 2.5).abs() <= 0.5,
                "{i}: delay {}",
                f.delay_ticks
            );
            assert!(f.velocity_fit_pct > 99.0);
        }
    }
}
