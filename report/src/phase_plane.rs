//! The phase plane (e, ė) of each axis, as in the paper's Figs. 2-3: the trajectory of the error
//! state, the switching line s = c e + ė = 0 (line o-o) and, for each dead zone of the law, the
//! two lines at distance D = ε from it (lines a-a and b-b).

use std::path::Path;

use plotters::prelude::*;

use super::style::{Chart, Frame, LEGEND_WIDTH_PX, draw_legend, framed_chart, run_colour};
use super::{ReportError, draw_error};
use recording::run_dir::{PhasePlaneLines, RunOnDisk};

/// A chart of one panel: e (mrad) along x, ė (mrad/s) along y.
type PhaseChart<'a, 'b> = Chart<'a, BitMapBackend<'b>>;

/// Draws a panel per (run, axis): rows are runs, columns are axes.
pub fn draw(path: &Path, runs: &[RunOnDisk]) -> Result<(), ReportError> {
    let err = draw_error(path);
    let height = 520 * runs.len() as u32;
    let root = BitMapBackend::new(path, (2 * (600 + LEGEND_WIDTH_PX), height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let panels = root.split_evenly((runs.len(), 2));
    for (n, panel) in panels.iter().enumerate() {
        draw_panel(panel, &runs[n / 2], n % 2, run_colour(n / 2)).map_err(&err)?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// The error state (e, ė) of `axis` in mrad and mrad/s: the switching line keeps its slope
/// under a common scale.
fn phase_points(run: &RunOnDisk, axis: usize) -> Vec<(f64, f64)> {
    let c = run.info.phase_plane[axis].c_per_s;
    run.trace
        .records
        .iter()
        .map(|r| {
            let ed = r.s[axis] - c * r.e_rad[axis];
            (r.e_rad[axis] * 1e3, ed * 1e3)
        })
        .collect()
}

/// Half the ranges of e and ė shown: the points with a margin, the widest dead zone in view.
/// Over the finite points only: one infinite or NaN sample (a recording may hold them) must not
/// make the axis range infinite.
fn spans(points: &[(f64, f64)], lines: &PhasePlaneLines) -> (f64, f64) {
    let abs_max = |f: fn(&(f64, f64)) -> f64| {
        points
            .iter()
            .map(f)
            .filter(|v| v.is_finite())
            .fold(0.0, |m: f64, v| m.max(v.abs()))
    };
    let (e_abs, ed_abs) = (abs_max(|p| p.0), abs_max(|p| p.1));
    let widest = lines.dead_zone_d.iter().cloned().fold(0.0, f64::max) * 1e3;
    let ed_span = ed_abs.max(1.3 * widest * (1.0 + lines.c_per_s)).max(1e-6);
    (e_abs.max(1e-6) * 1.1, ed_span * 1.1)
}

/// One (run, axis) panel: the plane, its lines, the trajectory in `colour`, the legend.
fn draw_panel(
    panel: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    run: &RunOnDisk,
    axis: usize,
    colour: RGBColor,
) -> Result<(), String> {
    let lines = &run.info.phase_plane[axis];
    let points = phase_points(run, axis);
    let (e_span, ed_span) = spans(&points, lines);
    let (plot_area, legend_area) = panel.split_horizontally(600);
    let mut chart = framed_chart(
        &plot_area,
        Frame {
            caption: format!("{} — axis {}: phase plane", run.info.label, axis + 1),
            caption_px: 20,
            x: -e_span..e_span,
            y: -ed_span..ed_span,
            x_desc: "e (mrad)",
            y_desc: "de/dt (mrad/s)",
            label_px: 14,
        },
    )
    .map_err(|e| e.to_string())?;
    let mut legend = draw_lines(&mut chart, lines, e_span)?;
    chart
        .draw_series(LineSeries::new(
            points
                .iter()
                .copied()
                .filter(|(e, ed)| e.is_finite() && ed.is_finite()),
            colour.stroke_width(1),
        ))
        .map_err(|e| e.to_string())?;
    legend.push(("error state (e, de/dt)".to_owned(), colour));
    draw_legend(&legend_area, &legend, 14).map_err(|e| e.to_string())
}

/// The switching line s = 0 and each dead zone's two lines D = ε across ±`e_span`; their
/// legend entries.
fn draw_lines(
    chart: &mut PhaseChart<'_, '_>,
    lines: &PhasePlaneLines,
    e_span: f64,
) -> Result<Vec<(String, RGBColor)>, String> {
    let c = lines.c_per_s;
    let line = |offset: f64| {
        [
            (-e_span, -c * -e_span + offset),
            (e_span, -c * e_span + offset),
        ]
    };
    chart
        .draw_series(std::iter::once(PathElement::new(
            line(0.0),
            BLACK.stroke_width(2),
        )))
        .map_err(|e| e.to_string())?;
    let mut legend = vec![("switching line s = 0".to_owned(), BLACK)];
    for (k, eps) in lines.dead_zone_d.iter().enumerate() {
        // D = |s|/sqrt(c²+1) = ε  ⇔  ė = −c e ± ε sqrt(c²+1)   (Eq. 10)
        let offset = eps * 1e3 * (c * c + 1.0).sqrt();
        let style = if k == 0 {
            RGBColor(0x99, 0x99, 0x99)
        } else {
            RGBColor(0xcc, 0x99, 0x33)
        };
        for sign in [1.0, -1.0] {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    line(sign * offset),
                    style.stroke_width(1),
                )))
                .map_err(|e| e.to_string())?;
        }
        // D in the axes' milli-units: the lines' distance from s = 0 on this plane.
        legend.push((format!("dead zone D = {:.2} mrad", eps * 1e3), style));
    }
    Ok(legend)
}
