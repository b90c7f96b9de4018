//! The phase plane (e, ė) of each axis, as in the paper's Figs. 2-3: the trajectory of the error
//! state, the switching line s = c e + ė = 0 (line o-o) and, for each dead zone of the law, the
//! two lines at distance D = ε from it (lines a-a and b-b).

use std::path::Path;

use plotters::prelude::*;

use super::style::{Frame, LEGEND_WIDTH_PX, draw_legend, framed_chart, run_colour};
use super::{ReportError, draw_error};
use recording::run_dir::RunOnDisk;

/// Draws a panel per (run, axis): rows are runs, columns are axes.
pub fn draw(path: &Path, runs: &[RunOnDisk]) -> Result<(), ReportError> {
    let err = draw_error(path);
    let height = 520 * runs.len() as u32;
    let root = BitMapBackend::new(path, (2 * (600 + LEGEND_WIDTH_PX), height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let panels = root.split_evenly((runs.len(), 2));
    for (n, panel) in panels.iter().enumerate() {
        let (run, axis) = (&runs[n / 2], n % 2);
        let lines = &run.info.phase_plane[axis];
        // mrad and mrad/s: the switching line keeps its slope under a common scale.
        let points: Vec<(f64, f64)> = run
            .trace
            .records
            .iter()
            .map(|r| {
                let ed = r.s[axis] - lines.c_per_s * r.e_rad[axis];
                (r.e_rad[axis] * 1e3, ed * 1e3)
            })
            .collect();
        // Spans over the finite points only: one infinite or NaN sample (a recording may hold
        // them) must not make the axis range infinite.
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
        let e_span = e_abs.max(1e-6) * 1.1;
        let ed_span = ed_span * 1.1;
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
        .map_err(|e| err(e.to_string()))?;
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
            .map_err(|e| err(e.to_string()))?;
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
                    .map_err(|e| err(e.to_string()))?;
            }
            // D in the axes' milli-units: the lines' distance from s = 0 on this plane.
            legend.push((format!("dead zone D = {:.2} mrad", eps * 1e3), style));
        }
        let colour = run_colour(n / 2);
        chart
            .draw_series(LineSeries::new(
                points
                    .iter()
                    .copied()
                    .filter(|(e, ed)| e.is_finite() && ed.is_finite()),
                colour.stroke_width(1),
            ))
            .map_err(|e| err(e.to_string()))?;
        legend.push(("error state (e, de/dt)".to_owned(), colour));
        draw_legend(&legend_area, &legend, 14).map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
