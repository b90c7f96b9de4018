//! Plain-text tables and JSON summaries of runs, as `simulate`, `compare` and (later) `launch` print them.

use std::fmt::Write;

use monitor::{AxisMetrics, RunMetrics, Trace};
use serde::Serialize;

use offline::OfflineRun;
use recording::run_dir::RunInfo;

/// One line describing the run.
pub fn run_header(info: &RunInfo, trace: &Trace) -> String {
    let duration = trace.records.len() as f64 * trace.period_s;
    format!(
        "{}: law {}, payload {} kg, {} ticks ({:.3} s at {:.0} Hz), config {}\n",
        info.label,
        info.law,
        info.payload_kg,
        trace.records.len(),
        duration,
        1.0 / trace.period_s,
        info.config
    )
}

type AxisRow = (&'static str, fn(&AxisMetrics) -> Option<f64>);

const AXIS_ROWS: [AxisRow; 8] = [
    ("RMS e (mrad)", |m| Some(m.rms_e_mrad)),
    ("max |e| (mrad)", |m| Some(m.max_e_mrad)),
    ("HP RMS u (mV)", |m| Some(m.hp_rms_u_mv)),
    ("TV u (V/s)", |m| Some(m.tv_u_v_per_s)),
    ("HP RMS qd (mrad/s)", |m| Some(m.hp_rms_qd_mrad_s)),
    ("s sign changes (1/s)", |m| Some(m.s_sign_changes_per_s)),
    ("mean D in dead zone", |m| m.mean_d_in_dead_zone),
    ("ticks in dead zone (%)", |m| {
        Some(m.dead_zone_share * 100.0)
    }),
];

fn cell(v: Option<f64>) -> String {
    match v {
        None => "-".to_owned(),
        Some(0.0) => "0".to_owned(),
        Some(v) if v.abs() >= 1e4 || v.abs() < 1e-3 => format!("{v:.3e}"),
        Some(v) => format!(
            "{:.*}",
            (3 - v.abs().log10().floor() as i32).clamp(0, 6) as usize,
            v
        ),
    }
}

fn ratio(v: Option<f64>, base: Option<f64>) -> String {
    match (v, base) {
        (Some(v), Some(b)) if b != 0.0 => format!("×{}", cell(Some(v / b))),
        _ => "-".to_owned(),
    }
}

/// Metrics of one or more runs side by side: a column per run and, with more than one run, the
/// ratio of each further run to the first.
pub fn metrics_table(columns: &[(&str, &RunMetrics)]) -> String {
    let mut rows: Vec<(String, Vec<Option<f64>>)> = Vec::new();
    for axis in 0..2 {
        for (name, get) in AXIS_ROWS {
            let label = format!("axis {}  {name}", axis + 1);
            rows.push((
                label,
                columns.iter().map(|(_, m)| get(&m.axes[axis])).collect(),
            ));
        }
    }
    rows.push((
        "end-point error, end of move (mm)".to_owned(),
        columns
            .iter()
            .map(|(_, m)| Some(m.end_error_mm_move))
            .collect(),
    ));
    rows.push((
        "end-point error, final (mm)".to_owned(),
        columns
            .iter()
            .map(|(_, m)| Some(m.end_error_mm_final))
            .collect(),
    ));
    let mut header: Vec<String> = columns.iter().map(|(n, _)| (*n).to_owned()).collect();
    for (n, _) in columns.iter().skip(1) {
        header.push(format!("{n} / {}", columns[0].0));
    }
    let body: Vec<(String, Vec<String>)> = rows
        .into_iter()
        .map(|(label, values)| {
            let mut cells: Vec<String> = values.iter().map(|v| cell(*v)).collect();
            for v in values.iter().skip(1) {
                cells.push(ratio(*v, values[0]));
            }
            (label, cells)
        })
        .collect();
    let label_width = body.iter().map(|(l, _)| l.len()).max().unwrap_or(0);
    let widths: Vec<usize> = (0..header.len())
        .map(|c| {
            body.iter()
                .map(|(_, cells)| cells[c].chars().count())
                .chain([header[c].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    let _ = write!(out, "{:label_width$}", "");
    for (h, w) in header.iter().zip(&widths) {
        let _ = write!(out, "  {h:>w$}");
    }
    out.push('\n');
    for (label, cells) in &body {
        let _ = write!(out, "{label:label_width$}");
        for (c, w) in cells.iter().zip(&widths) {
            let _ = write!(out, "  {c:>w$}");
        }
        out.push('\n');
    }
    out
}

#[derive(Serialize)]
struct Summary<'a> {
    #[serde(flatten)]
    metrics: &'a RunMetrics,
    label: &'a str,
    law: &'a str,
    config: &'a str,
    payload_kg: f64,
    ticks: usize,
    period_s: f64,
}

/// The one-object JSON summary of an offline run (`simulate --json`): the metrics' keys plus what
/// produced them.
pub fn summary_json(info: &RunInfo, run: &OfflineRun) -> Result<String, serde_json::Error> {
    serde_json::to_string(&Summary {
        metrics: &run.metrics,
        label: &info.label,
        law: &info.law,
        config: &info.config,
        payload_kg: info.payload_kg,
        ticks: run.trace.records.len(),
        period_s: run.trace.period_s,
    })
}

/// What a row of [`rows_table`] says about the case besides its metrics.
#[derive(Debug, Clone, Copy)]
pub struct CaseRow<'a> {
    /// The file's label.
    pub label: &'a str,
    /// The control law.
    pub law: &'a str,
    /// The simulated encoder's counts per revolution (0: exact), or `None` for a bridge.
    pub encoder_counts_per_rev: Option<u32>,
    /// The controller's estimator.
    pub estimator: &'a str,
    /// The run's metrics.
    pub metrics: &'a RunMetrics,
}

fn encoder_cell(counts: Option<u32>) -> String {
    match counts {
        None => "bridge".to_owned(),
        Some(0) => "exact".to_owned(),
        Some(n) if n.is_power_of_two() => format!("2^{}", n.trailing_zeros()),
        Some(n) => n.to_string(),
    }
}

/// Many runs, one row each, as a Markdown table (`compare --rows`): the case, its law, sensor
/// and estimator, then per axis the RMS error, the high-pass RMS of u, the total variation of u
/// and the share of ticks in a dead zone, each as "axis 1 / axis 2".
pub fn rows_table(rows: &[CaseRow<'_>]) -> String {
    let pair = |m: &RunMetrics, get: fn(&AxisMetrics) -> f64| {
        format!(
            "{} / {}",
            cell(Some(get(&m.axes[0]))),
            cell(Some(get(&m.axes[1])))
        )
    };
    let mut out = String::from(
        "| case | law | encoder (counts/rev) | estimator | RMS e (mrad) | HP RMS u (mV) | TV u (V/s) | in dead zone (%) |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let m = r.metrics;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.label,
            r.law,
            encoder_cell(r.encoder_counts_per_rev),
            r.estimator,
            pair(m, |a| a.rms_e_mrad),
            pair(m, |a| a.hp_rms_u_mv),
            pair(m, |a| a.tv_u_v_per_s),
            pair(m, |a| a.dead_zone_share * 100.0),
        );
    }
    out
}
