//! The identification's picture (`scara identify`): per axis, the measured joint velocity of its
//! sweep and the velocity the identified model predicts from the same voltages, free-running.

use std::path::Path;

use plotters::prelude::*;

use super::style::{Frame, LEGEND_WIDTH_PX, REFERENCE, draw_legend, framed_chart, run_colour};
use super::{ReportError, draw_error};

/// One panel: its caption and its samples `[t (s), measured, predicted]` (rad/s).
pub struct VelocityPanel<'a> {
    /// Caption (axis, estimate, fit).
    pub caption: String,
    /// The samples.
    pub samples: &'a [[f64; 3]],
}

/// Draws the panels, one above the other, into `path` (PNG).
pub fn draw_velocity_fit(path: &Path, panels: &[VelocityPanel<'_>]) -> Result<(), ReportError> {
    super::style::register_font();
    let err = draw_error(path);
    let height = 450 * panels.len().max(1) as u32;
    let root = BitMapBackend::new(path, (1200 + LEGEND_WIDTH_PX, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (panel, area) in panels.iter().zip(&areas) {
        let t_hi = panel.samples.last().map_or(1.0, |s| s[0]).max(1e-3);
        let (lo, hi) = panel
            .samples
            .iter()
            .flat_map(|s| [s[1], s[2]])
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        let (lo, hi) = if lo.is_finite() {
            (lo, hi)
        } else {
            (-1.0, 1.0)
        };
        let pad = ((hi - lo) * 0.05).max(1e-9);
        let (plot_area, legend_area) = area.split_horizontally(1200);
        let mut chart = framed_chart(
            &plot_area,
            Frame {
                caption: panel.caption.clone(),
                caption_px: 20,
                x: 0.0..t_hi,
                y: lo - pad..hi + pad,
                x_desc: "t into the sweep (s)",
                y_desc: "qd (rad/s)",
                label_px: 15,
            },
        )
        .map_err(|e| err(e.to_string()))?;
        let measured = REFERENCE;
        let predicted = run_colour(0);
        for (colour, column, width) in [(measured, 1, 3), (predicted, 2, 1)] {
            chart
                .draw_series(LineSeries::new(
                    panel.samples.iter().map(|s| (s[0], s[column])),
                    colour.stroke_width(width),
                ))
                .map_err(|e| err(e.to_string()))?;
        }
        let legend = [
            ("measured".to_owned(), measured),
            ("model".to_owned(), predicted),
        ];
        draw_legend(&legend_area, &legend, 15).map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
