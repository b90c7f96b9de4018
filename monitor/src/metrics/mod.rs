//! Every tracking and chattering metric of a run (docs/model.md, "Metrics"), defined once.
//!
//! The offline simulation, the live monitor (over sliding windows) and the reports all compute
//! their figures here, from the same slices, so they agree by construction:
//!
//! | metric | definition | unit |
//! |---|---|---|
//! | `rms_e_mrad`, `max_e_mrad` | RMS and max of \|e\| | mrad |
//! | `hp_rms_u_mv` | RMS of u after the zero-phase Butterworth high-pass | mV |
//! | `tv_u_v_per_s` | Σ\|u_(k+1) − u_k\| / T_total, T_total = n × period | V/s |
//! | `hp_rms_qd_mrad_s` | RMS of the measured joint velocity after the same high-pass | mrad/s |
//! | `s_sign_changes_per_s` | sign changes of s (exact zeros skipped) / T_total | 1/s |
//! | `mean_d_in_dead_zone` | mean D (Eq. 10) over the ticks in a dead zone; none if none | D |
//! | `dead_zone_share`, `region_shares` | share of ticks in the dead zone, in each region | 1 |
//! | `end_error_mm_move`, `end_error_mm_final` | \|xy − xy_ref\| at the move's end tick, at the last tick | mm |

pub mod accumulate;
pub mod chattering;
pub mod config;
pub mod highpass;
pub mod stats;
pub mod tracking;

use config_rules::InvalidKey;
use serde::{Deserialize, Serialize};

use crate::trace::{TickRecord, Trace};
use chattering::{
    RegionShare, dead_zone_share, mean_in_dead_zone, region_shares, sign_changes_per_s,
    total_variation_per_s,
};
use config::MetricsConfig;
use highpass::HighPass;
use stats::{max_abs, rms};
use tracking::{end_error_mm_at_move_end, end_error_mm_final};

/// The metrics of one axis over a run or a window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AxisMetrics {
    /// RMS of the tracking error e, mrad.
    pub rms_e_mrad: f64,
    /// Largest |e|, mrad.
    pub max_e_mrad: f64,
    /// RMS of the high-passed command u, mV.
    pub hp_rms_u_mv: f64,
    /// Total variation of u per second, V/s.
    pub tv_u_v_per_s: f64,
    /// RMS of the high-passed measured joint velocity, mrad/s.
    pub hp_rms_qd_mrad_s: f64,
    /// Sign changes of s per second.
    pub s_sign_changes_per_s: f64,
    /// Mean D (Eq. 10) over the ticks inside the dead zone; `None` (JSON `null`) when there are
    /// none.
    pub mean_d_in_dead_zone: Option<f64>,
    /// Share of the ticks inside the dead zone, in [0, 1].
    pub dead_zone_share: f64,
}

/// The metrics of a whole run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    /// Axis 1, axis 2.
    pub axes: [AxisMetrics; 2],
    /// End-point error at the end of the move (`Trace::move_end_tick`), mm.
    pub end_error_mm_move: f64,
    /// End-point error at the last tick of the run, mm.
    pub end_error_mm_final: f64,
    /// Per axis, the share of ticks in each controller region visited (ascending codes).
    #[serde(default)]
    pub region_shares: [Vec<RegionShare>; 2],
}

/// One axis over a window: one element per tick, oldest first, all slices the same length.
///
/// Each metric reads only its own slices; mismatched lengths are not an error (the metrics stay
/// defined: each rate uses its own slice's length, the dead-zone mean pairs `d` and `in_dead_zone`
/// up to the shorter one).
#[derive(Debug, Clone, Copy)]
pub struct AxisSeries<'a> {
    /// Tracking error e, rad.
    pub e_rad: &'a [f64],
    /// Command u, V.
    pub u_v: &'a [f64],
    /// Measured joint velocity, rad/s.
    pub qd_rad_s: &'a [f64],
    /// Switching line s.
    pub s: &'a [f64],
    /// Distance D (Eq. 10).
    pub d: &'a [f64],
    /// Whether the tick was inside a dead zone.
    pub in_dead_zone: &'a [bool],
}

/// One axis of a run copied out of its records into contiguous columns, to lend as an
/// [`AxisSeries`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AxisColumns {
    /// Tracking error e, rad.
    pub e_rad: Vec<f64>,
    /// Command u, V.
    pub u_v: Vec<f64>,
    /// Measured joint velocity, rad/s.
    pub qd_rad_s: Vec<f64>,
    /// Switching line s.
    pub s: Vec<f64>,
    /// Distance D (Eq. 10).
    pub d: Vec<f64>,
    /// Whether the tick was inside a dead zone.
    pub in_dead_zone: Vec<bool>,
    /// Controller region code.
    pub region: Vec<u8>,
}

impl AxisColumns {
    /// Both axes of `records`: `[axis 1, axis 2]`.
    pub fn from_records(records: &[TickRecord]) -> [Self; 2] {
        [0, 1].map(|axis| Self {
            e_rad: records.iter().map(|r| r.e_rad[axis]).collect(),
            u_v: records.iter().map(|r| r.u_v[axis]).collect(),
            qd_rad_s: records.iter().map(|r| r.qd_rad_s[axis]).collect(),
            s: records.iter().map(|r| r.s[axis]).collect(),
            d: records.iter().map(|r| r.d[axis]).collect(),
            in_dead_zone: records.iter().map(|r| r.in_dead_zone[axis]).collect(),
            region: records.iter().map(|r| r.region[axis]).collect(),
        })
    }

    /// The columns as an [`AxisSeries`].
    pub fn series(&self) -> AxisSeries<'_> {
        AxisSeries {
            e_rad: &self.e_rad,
            u_v: &self.u_v,
            qd_rad_s: &self.qd_rad_s,
            s: &self.s,
            d: &self.d,
            in_dead_zone: &self.in_dead_zone,
        }
    }
}

/// The metrics of one axis over `series`, sampled every `period_s`, high-passed by `hp` (designed
/// for the same `period_s`). An empty series gives zeros and `mean_d_in_dead_zone: None`.
pub fn axis_metrics(series: &AxisSeries, period_s: f64, hp: &HighPass) -> AxisMetrics {
    axis_metrics_with(series, period_s, Some(hp))
}

/// [`axis_metrics`]; without a high-pass, its two metrics are NaN.
fn axis_metrics_with(series: &AxisSeries, period_s: f64, hp: Option<&HighPass>) -> AxisMetrics {
    let hp_rms = |x: &[f64]| hp.map_or(f64::NAN, |hp| hp.zero_phase_rms(x));
    AxisMetrics {
        rms_e_mrad: rms(series.e_rad) * 1000.0,
        max_e_mrad: max_abs(series.e_rad) * 1000.0,
        hp_rms_u_mv: hp_rms(series.u_v) * 1000.0,
        tv_u_v_per_s: total_variation_per_s(series.u_v, period_s),
        hp_rms_qd_mrad_s: hp_rms(series.qd_rad_s) * 1000.0,
        s_sign_changes_per_s: sign_changes_per_s(series.s, period_s),
        mean_d_in_dead_zone: mean_in_dead_zone(series.d, series.in_dead_zone),
        dead_zone_share: dead_zone_share(series.in_dead_zone),
    }
}

/// The metrics of a run, with the high-pass of `cfg`; errors when `cfg` fails
/// [`MetricsConfig::validate_for_period`] for `trace.period_s` (keys relative to `[metrics]`).
///
/// Records are expected in tick order, one per tick. An empty trace gives zeros, no dead-zone mean,
/// no region shares and NaN end-point errors (no tick to measure at; JSON `null`).
pub fn try_run_metrics(trace: &Trace, cfg: &MetricsConfig) -> Result<RunMetrics, InvalidKey> {
    let hp = HighPass::new(cfg, trace.period_s)?;
    Ok(run_metrics_with(trace, Some(&hp)))
}

/// The metrics of a run, with the high-pass of `cfg`, which the caller has validated
/// ([`MetricsConfig::validate_for_period`] with `trace.period_s`, as the config loader does). If it
/// is nevertheless invalid, the two high-pass metrics are NaN (never a panic); use
/// [`try_run_metrics`] to get the error instead. See [`try_run_metrics`] for empty traces.
pub fn run_metrics(trace: &Trace, cfg: &MetricsConfig) -> RunMetrics {
    let hp = HighPass::new(cfg, trace.period_s).ok();
    run_metrics_with(trace, hp.as_ref())
}

fn run_metrics_with(trace: &Trace, hp: Option<&HighPass>) -> RunMetrics {
    let columns = AxisColumns::from_records(&trace.records);
    RunMetrics {
        axes: [0, 1].map(|axis| axis_metrics_with(&columns[axis].series(), trace.period_s, hp)),
        end_error_mm_move: end_error_mm_at_move_end(&trace.records, trace.move_end_tick),
        end_error_mm_final: end_error_mm_final(&trace.records),
        region_shares: [0, 1].map(|axis| region_shares(&columns[axis].region)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const PERIOD_S: f64 = 0.001;

    /// 3001 ticks (3 s at 1 kHz) with known figures per axis:
    /// - e: axis 1 alternates ±2 mrad (RMS = max = 2 mrad); axis 2 is 0.5 mrad except −3 mrad at
    ///   tick 1234 (max 3 mrad).
    /// - u: axis 1 a constant 1.5 V plus a 250 Hz, 10 mV-amplitude sine (high-pass RMS
    ///   10/√2 mV · |H(250 Hz)|², TV 4 × 10 mV per 4-tick period); axis 2 a slow 1 Hz, 2 V sine.
    /// - qd: axis 1 a slow 0.5 Hz sine (high-pass RMS ≈ 0); axis 2 a 200 Hz, 4 mrad/s sine.
    /// - s: axis 1 alternates sign every 100 ticks with zeros between; axis 2 never changes sign.
    /// - dead zone: axis 1 every 4th tick, D = 0.001 there (0.01 outside); axis 2 never.
    /// - the end point is 3 mm off at the move's end (tick 2000) and 0.5 mm at the last tick.
    fn synthetic_trace() -> Trace {
        let records = (0..3001_u64)
            .map(|tick| {
                let k = tick as f64;
                let t_s = k * PERIOD_S;
                let e1 = if tick % 2 == 0 { 0.002 } else { -0.002 };
                let e2 = if tick == 1234 { -0.003 } else { 0.0005 };
                let u1 = 1.5 + 0.01 * (2.0 * PI * 250.0 * t_s).sin();
                let u2 = 2.0 * (2.0 * PI * 1.0 * t_s).sin();
                let qd1 = 0.3 * (2.0 * PI * 0.5 * t_s).sin();
                let qd2 = 0.004 * (2.0 * PI * 200.0 * t_s + 0.3).sin();
                let s1 = match tick % 200 {
                    0 => 0.0,
                    1..100 => 0.05,
                    100 => 0.0,
                    _ => -0.05,
                };
                let in_dz1 = tick % 4 == 0;
                let end_error_m = match tick {
                    2000 => 0.003,
                    3000 => 0.0005,
                    _ => 0.1,
                };
                TickRecord {
                    tick,
                    t_s,
                    e_rad: [e1, e2],
                    u_v: [u1, u2],
                    qd_rad_s: [qd1, qd2],
                    s: [s1, 0.2],
                    d: [if in_dz1 { 0.001 } else { 0.01 }, 0.5],
                    region: [if in_dz1 { 2 } else { 0 }, 1],
                    in_dead_zone: [in_dz1, false],
                    xy_m: [0.4, -0.15 + end_error_m],
                    xy_ref_m: [0.4, -0.15],
                    ..TickRecord::default()
                }
            })
            .collect();
        Trace {
            period_s: PERIOD_S,
            move_end_tick: 2000,
            records,
        }
    }

    fn close(got: f64, expected: f64, rel: f64) -> bool {
        (got - expected).abs() <= rel * expected.abs()
    }

    #[test]
    fn run_metrics_of_a_synthetic_trace() {
        let m = run_metrics(&synthetic_trace(), &MetricsConfig::default());
        let [a1, a2] = m.axes;

        assert!(close(a1.rms_e_mrad, 2.0, 1e-12), "{a1:?}");
        assert!(close(a1.max_e_mrad, 2.0, 1e-12));
        assert!(close(a2.max_e_mrad, 3.0, 1e-12), "{a2:?}");
        // 3000 ticks at 0.5 mrad and one at 3 mrad.
        let rms2 = ((3000.0 * 0.25 + 9.0) / 3001.0_f64).sqrt();
        assert!(close(a2.rms_e_mrad, rms2, 1e-12));

        // 250 Hz is sampled at 0, +1, 0, −1 (× 10 mV): |Δu| = 10 mV every tick, 3000 of them in
        // 3.001 s. |H(250 Hz)|² = 1 − 4e-7 at 50 Hz, so the high-pass keeps 10/√2 mV; the edges
        // of a steady sine add little (odd padding continues it), 1 % is room for them.
        assert!(
            close(a1.tv_u_v_per_s, 3000.0 * 0.01 / 3.001, 1e-9),
            "{a1:?}"
        );
        assert!(close(a1.hp_rms_u_mv, 10.0 / 2.0_f64.sqrt(), 0.01), "{a1:?}");
        // A 1 Hz, 2 V sine: TV = 4 × 2 V per second (its extremes fall on ticks); the high-pass
        // leaves < 1e-3 of its 1414 mV RMS.
        assert!(close(a2.tv_u_v_per_s, 8.0 * 3.0 / 3.001, 1e-9), "{a2:?}");
        assert!(a2.hp_rms_u_mv < 1.0, "{a2:?}");

        // 0.5 Hz velocity (212 mrad/s RMS) is removed to < 1e-4 of it (|H|² ≈ 1e-16; the rest is
        // edge residue); 200 Hz at 4 mrad/s amplitude passes (|H|² = 0.999995).
        assert!(a1.hp_rms_qd_mrad_s < 0.02, "{a1:?}");
        assert!(
            close(a2.hp_rms_qd_mrad_s, 4.0 / 2.0_f64.sqrt(), 0.01),
            "{a2:?}"
        );

        // s changes sign at ticks 101, 201, ... 2901: 29 changes in 3.001 s.
        assert!(
            close(a1.s_sign_changes_per_s, 29.0 / 3.001, 1e-12),
            "{a1:?}"
        );
        assert_eq!(a2.s_sign_changes_per_s, 0.0);

        // Ticks 0, 4, ..., 3000 are in the dead zone: 751 of 3001.
        let mean_d = a1.mean_d_in_dead_zone.expect("axis 1 visits the dead zone");
        assert!(close(mean_d, 0.001, 1e-12), "{a1:?}");
        assert!(close(a1.dead_zone_share, 751.0 / 3001.0, 1e-12));
        assert_eq!(a2.mean_d_in_dead_zone, None);
        assert_eq!(a2.dead_zone_share, 0.0);

        assert!(close(m.end_error_mm_move, 3.0, 1e-9), "{m:?}");
        assert!(close(m.end_error_mm_final, 0.5, 1e-9), "{m:?}");

        assert_eq!(m.region_shares[0].len(), 2);
        assert_eq!(m.region_shares[0][0].region, 0);
        assert!(close(m.region_shares[0][0].share, 2250.0 / 3001.0, 1e-12));
        assert_eq!(m.region_shares[0][1].region, 2);
        assert_eq!(
            m.region_shares[1],
            vec![RegionShare {
                region: 1,
                share: 1.0
            }]
        );

        assert_eq!(
            try_run_metrics(&synthetic_trace(), &MetricsConfig::default()),
            Ok(m)
        );
    }

    #[test]
    fn axis_metrics_on_a_window_equals_the_run_over_that_window() {
        // The live monitor's path (slices of a window) and the offline one agree.
        let trace = synthetic_trace();
        let window = &trace.records[1000..2000];
        let columns = AxisColumns::from_records(window);
        let hp = HighPass::new(&MetricsConfig::default(), PERIOD_S).expect("paper filter");
        let live = axis_metrics(&columns[1].series(), PERIOD_S, &hp);
        let offline = run_metrics(
            &Trace {
                period_s: PERIOD_S,
                move_end_tick: 2000,
                records: window.to_vec(),
            },
            &MetricsConfig::default(),
        );
        assert_eq!(live, offline.axes[1]);
        assert!(close(live.max_e_mrad, 3.0, 1e-12));
    }

    #[test]
    fn json_has_the_agreed_shape() {
        let m = run_metrics(&synthetic_trace(), &MetricsConfig::default());
        let json = serde_json::to_string(&m).expect("metrics serialise");
        assert!(json.starts_with(r#"{"axes":[{"rms_e_mrad":"#), "{json}");
        let axis_keys = [
            "rms_e_mrad",
            "max_e_mrad",
            "hp_rms_u_mv",
            "tv_u_v_per_s",
            "hp_rms_qd_mrad_s",
            "s_sign_changes_per_s",
            "mean_d_in_dead_zone",
            "dead_zone_share",
        ];
        let value: serde_json::Value = serde_json::from_str(&json).expect("valid JSON");
        let axes = value["axes"].as_array().expect("axes is an array");
        assert_eq!(axes.len(), 2);
        for axis in axes {
            let obj = axis.as_object().expect("an axis is an object");
            assert_eq!(obj.len(), axis_keys.len());
            for key in axis_keys {
                assert!(obj.contains_key(key), "missing {key} in {json}");
            }
        }
        assert!(axes[0]["mean_d_in_dead_zone"].is_f64());
        assert!(axes[1]["mean_d_in_dead_zone"].is_null());
        assert!(value["end_error_mm_move"].is_f64());
        assert!(value["end_error_mm_final"].is_f64());
        // Keys in the agreed order within the first axis, then the run-level keys.
        let mut last = 0;
        for key in axis_keys
            .iter()
            .chain(&["end_error_mm_move", "end_error_mm_final"])
        {
            let at = json[last..]
                .find(&format!("\"{key}\":"))
                .map(|i| i + last)
                .unwrap_or_else(|| panic!("{key} out of order in {json}"));
            last = at;
        }
        // Exact round trip (serde_json's `float_roundtrip`, enabled for the tests).
        let back: RunMetrics = serde_json::from_str(&json).expect("round trip");
        assert_eq!(back, m);
        // Extra keys are allowed: JSON without `region_shares` still reads.
        let mut without = value.clone();
        without
            .as_object_mut()
            .expect("object")
            .remove("region_shares");
        let back: RunMetrics = serde_json::from_value(without).expect("no region_shares");
        assert_eq!(back.axes, m.axes);
    }

    #[test]
    fn empty_and_tiny_traces_do_not_panic() {
        let cfg = MetricsConfig::default();
        let empty = Trace {
            period_s: PERIOD_S,
            move_end_tick: 2000,
            records: Vec::new(),
        };
        let m = run_metrics(&empty, &cfg);
        assert_eq!(m.axes, [empty_axis(), empty_axis()]);
        assert!(m.end_error_mm_move.is_nan());
        assert!(m.end_error_mm_final.is_nan());
        assert!(m.region_shares.iter().all(Vec::is_empty));

        let trace = synthetic_trace();
        for n in 1..=20 {
            let tiny = Trace {
                records: trace.records[..n].to_vec(),
                ..trace.clone()
            };
            let m = run_metrics(&tiny, &cfg);
            for a in m.axes {
                assert!(
                    a.hp_rms_u_mv.is_finite() && a.hp_rms_qd_mrad_s.is_finite(),
                    "{n}"
                );
            }
            // The run stops before the move's end: its last tick, 0.1 m off.
            assert!(close(m.end_error_mm_move, 100.0, 1e-9));
        }
        let hp = HighPass::new(&cfg, PERIOD_S).expect("paper filter");
        let none: &[f64] = &[];
        let series = AxisSeries {
            e_rad: none,
            u_v: none,
            qd_rad_s: none,
            s: none,
            d: none,
            in_dead_zone: &[],
        };
        assert_eq!(axis_metrics(&series, PERIOD_S, &hp), empty_axis());
    }

    /// The documented metrics of an empty window.
    fn empty_axis() -> AxisMetrics {
        AxisMetrics {
            rms_e_mrad: 0.0,
            max_e_mrad: 0.0,
            hp_rms_u_mv: 0.0,
            tv_u_v_per_s: 0.0,
            hp_rms_qd_mrad_s: 0.0,
            s_sign_changes_per_s: 0.0,
            mean_d_in_dead_zone: None,
            dead_zone_share: 0.0,
        }
    }

    #[test]
    fn invalid_config_gives_an_error_or_nan_never_a_panic() {
        let above_nyquist = MetricsConfig {
            highpass_cutoff_hz: 800.0,
            ..MetricsConfig::default()
        };
        let trace = synthetic_trace();
        let err = try_run_metrics(&trace, &above_nyquist).expect_err("800 Hz at 1 kHz");
        assert_eq!(err.key, "highpass_cutoff_hz");
        let m = run_metrics(&trace, &above_nyquist);
        assert!(m.axes[0].hp_rms_u_mv.is_nan());
        assert!(m.axes[0].hp_rms_qd_mrad_s.is_nan());
        // The other metrics do not need the filter.
        assert!(close(m.axes[0].rms_e_mrad, 2.0, 1e-12));
    }
}
