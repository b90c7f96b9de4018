//! Time plots: one panel per axis, one line per run (and the reference where there is one).

use std::path::Path;

use monitor::TickRecord;
use plotters::prelude::*;

use super::style::{Frame, LEGEND_WIDTH_PX, REFERENCE, draw_legend, framed_chart, run_colour};
use super::{ReportError, draw_error};
use recording::run_dir::RunOnDisk;

/// One time plot: what it draws and where.
pub struct TimePlot {
    /// File name in the output directory.
    pub file: &'static str,
    /// Title (the axis number is appended per panel).
    pub title: &'static str,
    /// Label of the y axis.
    pub y_label: &'static str,
    /// The plotted value of a record for an axis (0 or 1), in the label's units.
    pub value: fn(&TickRecord, usize) -> f64,
    /// The reference to draw in grey, if any.
    pub reference: Option<fn(&TickRecord, usize) -> f64>,
}

/// The time plots `report` draws: the paper's Figs. 7-8 and 10-11 (angles, velocities), the
/// control input, and the errors, on whose scale the chattering is visible.
pub const PLOTS: [TimePlot; 5] = [
    TimePlot {
        file: "joint-angles.png",
        title: "Joint angle",
        y_label: "q (rad)",
        value: |r, i| r.q_rad[i],
        reference: Some(|r, i| r.q_ref_rad[i]),
    },
    TimePlot {
        file: "joint-velocities.png",
        title: "Joint velocity",
        y_label: "qd (rad/s)",
        value: |r, i| r.qd_rad_s[i],
        reference: Some(|r, i| r.qd_ref_rad_s[i]),
    },
    TimePlot {
        file: "control-input.png",
        title: "Control input",
        y_label: "u (V)",
        value: |r, i| r.u_v[i],
        reference: None,
    },
    TimePlot {
        file: "velocity-error.png",
        title: "Velocity error (where chattering shows)",
        y_label: "de/dt (mrad/s)",
        value: |r, i| (r.qd_rad_s[i] - r.qd_ref_rad_s[i]) * 1e3,
        reference: None,
    },
    TimePlot {
        file: "tracking-error.png",
        title: "Tracking error",
        y_label: "e (mrad)",
        value: |r, i| r.e_rad[i] * 1e3,
        reference: None,
    },
];

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// Draws `plot` for `runs` into `path`.
pub fn draw(path: &Path, plot: &TimePlot, runs: &[RunOnDisk]) -> Result<(), ReportError> {
    let err = draw_error(path);
    let root = BitMapBackend::new(path, (1200 + LEGEND_WIDTH_PX, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let panels = root.split_evenly((2, 1));
    for (axis, panel) in panels.iter().enumerate() {
        let t_max = runs
            .iter()
            .filter_map(|r| r.trace.records.last().map(|x| x.t_s))
            .fold(0.0, f64::max);
        // 0 for whole runs; where the first tick shown is, for a part of one.
        let t_lo = runs
            .iter()
            .filter_map(|r| r.trace.records.first().map(|x| x.t_s))
            .fold(f64::INFINITY, f64::min)
            .clamp(0.0, t_max);
        let all = runs.iter().flat_map(|r| {
            r.trace.records.iter().flat_map(move |x| {
                let v = (plot.value)(x, axis);
                let rv = plot.reference.map_or(v, |f| f(x, axis));
                [v, rv]
            })
        });
        let (y_lo, y_hi) = range(all);
        let t_hi = t_max.max(t_lo + 1e-3);
        let (plot_area, legend_area) = panel.split_horizontally(1200);
        let mut chart = framed_chart(
            &plot_area,
            Frame {
                caption: format!("{} — axis {}", plot.title, axis + 1),
                caption_px: 22,
                x: t_lo..t_hi,
                y: y_lo..y_hi,
                x_desc: "t (s)",
                y_desc: plot.y_label,
                label_px: 15,
            },
        )
        .map_err(|e| err(e.to_string()))?;
        let mut legend = Vec::new();
        if let (Some(reference), Some(first)) = (plot.reference, runs.first()) {
            chart
                .draw_series(LineSeries::new(
                    first
                        .trace
                        .records
                        .iter()
                        .map(|x| (x.t_s, reference(x, axis))),
                    REFERENCE.stroke_width(1),
                ))
                .map_err(|e| err(e.to_string()))?;
            legend.push(("reference".to_owned(), REFERENCE));
        }
        for (i, run) in runs.iter().enumerate() {
            let colour = run_colour(i);
            chart
                .draw_series(LineSeries::new(
                    run.trace
                        .records
                        .iter()
                        .map(|x| (x.t_s, (plot.value)(x, axis))),
                    colour.stroke_width(1),
                ))
                .map_err(|e| err(e.to_string()))?;
            legend.push((run.info.label.clone(), colour));
        }
        draw_legend(&legend_area, &legend, 15).map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
