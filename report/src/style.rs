//! Colours, sizes, the compiled-in font, tick labels and legends shared by every plot.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::FontStyle;

/// The family name plots ask for; registered from the compiled-in font.
pub const FONT: &str = "sans-serif";

/// Registers the compiled-in font under [`FONT`] (idempotent). A proportional font: plotters
/// places each glyph at its advance without its left side bearing, which in a monospaced font
/// leaves a wide gap after a narrow glyph (`0. 5`, `(e, de/dt)`).
pub fn register_font() {
    // A second registration replaces the first with the same bytes: harmless.
    let _ =
        plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT);
}

/// One colour per run, then per reference.
pub const RUN_COLOURS: [RGBColor; 6] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x8c, 0x56, 0x4b),
];

/// The reference trajectory's colour.
pub const REFERENCE: RGBColor = RGBColor(0x40, 0x40, 0x40);

/// Colour of run `i`.
pub fn run_colour(i: usize) -> RGBColor {
    RUN_COLOURS[i % RUN_COLOURS.len()]
}

/// Labelled ticks each axis asks for (plotters places at most this many).
pub const TICKS: usize = 10;

/// Right margin of a chart (px): room for the half of the last x label past the axis's end.
pub const MARGIN_RIGHT_PX: u32 = 30;

/// Width of the strip beside a chart that holds its legend (px).
pub const LEGEND_WIDTH_PX: u32 = 230;

/// Most decimals a tick label shows.
const MAX_DECIMALS: usize = 9;

/// The labels of the [`TICKS`] ticks plotters places on an axis spanning `lo..hi`: every label
/// with the decimals of the ticks' step (`0.0 0.5 1.0`, not `0 0.5 1`, nor the float noise of
/// `0.6000000001`), and zero without a sign.
pub fn tick_formatter(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let ticks = RangedCoordf64::from(lo..hi).key_points(TICKS);
    let step = match ticks.as_slice() {
        [a, b, ..] => b - a,
        _ => hi - lo,
    };
    let decimals = step_decimals(step);
    move |v| tick_label(*v, decimals)
}

/// The decimals a step of 1, 2 or 5 × 10^k needs (plotters' steps): `max(0, -k)`.
fn step_decimals(step: f64) -> usize {
    if !(step.is_finite() && step > 0.0) {
        return 0;
    }
    // The margin absorbs the float noise of a step such as 0.1 computed as a difference.
    (-step.log10() - 1e-6)
        .ceil()
        .clamp(0.0, MAX_DECIMALS as f64) as usize
}

/// `v` with `decimals` decimals; a value that rounds to zero is `0`, never `-0`.
pub fn tick_label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(unsigned) if unsigned.chars().all(|c| c == '0' || c == '.') => unsigned.to_owned(),
        _ => s,
    }
}

/// What a chart says around its data: its caption, its axes' spans and descriptions, and the
/// size of its labels.
pub struct Frame<'a> {
    /// Caption above the chart.
    pub caption: String,
    /// Caption font size (px).
    pub caption_px: u32,
    /// Span of the x axis.
    pub x: Range<f64>,
    /// Span of the y axis.
    pub y: Range<f64>,
    /// Description of the x axis, with its unit.
    pub x_desc: &'a str,
    /// Description of the y axis, with its unit.
    pub y_desc: &'a str,
    /// Tick label font size (px).
    pub label_px: u32,
}

/// A chart of the plots: f64 on both axes.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A chart on `area` framed as every plot is: the shared margins and label areas, [`TICKS`]
/// ticks per axis labelled by [`tick_formatter`], and the mesh drawn.
pub fn framed_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    frame: Frame<'_>,
) -> Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let x_label = tick_formatter(frame.x.start, frame.x.end);
    let y_label = tick_formatter(frame.y.start, frame.y.end);
    let mut chart = ChartBuilder::on(area)
        .caption(frame.caption, (FONT, frame.caption_px))
        .margin(12)
        .margin_right(MARGIN_RIGHT_PX)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(frame.x, frame.y)?;
    chart
        .configure_mesh()
        .x_labels(TICKS)
        .y_labels(TICKS)
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .x_desc(frame.x_desc)
        .y_desc(frame.y_desc)
        .label_style((FONT, frame.label_px))
        .draw()?;
    Ok(chart)
}

/// Draws `entries` (label, colour), one line each, into `area`: the strip beside the chart,
/// so that a legend never hides a trace.
pub fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, RGBColor)],
    font_px: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let line_px = font_px as i32 + 8;
    for (k, (label, colour)) in entries.iter().enumerate() {
        let y = 50 + line_px * k as i32;
        area.draw(&PathElement::new([(4, y), (28, y)], colour.stroke_width(2)))?;
        area.draw(&Text::new(
            label.clone(),
            (34, y - font_px as i32 / 2),
            (FONT, font_px),
        ))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(lo: f64, hi: f64) -> Vec<String> {
        let f = tick_formatter(lo, hi);
        RangedCoordf64::from(lo..hi)
            .key_points(TICKS)
            .iter()
            .map(&f)
            .collect()
    }

    #[test]
    fn tick_labels_share_their_decimals_and_have_no_gap() {
        assert_eq!(
            labels(0.0, 3.0),
            ["0.0", "0.5", "1.0", "1.5", "2.0", "2.5", "3.0"]
        );
        assert_eq!(
            labels(0.0, 40.0),
            ["0", "5", "10", "15", "20", "25", "30", "35", "40"]
        );
        // Steps of 0.2 over 0..1.8: one decimal, not the float noise of 3 × 0.2.
        assert_eq!(
            labels(-0.09, 1.88),
            [
                "0.0", "0.2", "0.4", "0.6", "0.8", "1.0", "1.2", "1.4", "1.6", "1.8"
            ]
        );
        for l in labels(-0.0021, 0.0021) {
            let decimals = l.split('.').nth(1).map_or(0, str::len);
            assert_eq!(decimals, 4, "{l}: the decimals of a 0.0005 step");
        }
    }

    #[test]
    fn zero_has_no_sign() {
        assert_eq!(tick_label(-0.0, 1), "0.0");
        assert_eq!(tick_label(-0.00001, 2), "0.00");
        assert_eq!(tick_label(-0.5, 1), "-0.5");
        assert_eq!(tick_label(-10.0, 0), "-10");
        for (lo, hi) in [(-43.0, 43.0), (-2.07, 2.07), (-1.5, 1.5), (-0.9, 0.9)] {
            let l = labels(lo, hi);
            let zero = |s: &&String| {
                s.trim_start_matches('-')
                    .chars()
                    .all(|c| c == '0' || c == '.')
            };
            assert_eq!(l.iter().filter(zero).count(), 1, "{l:?}: one zero tick");
            assert!(l.iter().filter(zero).all(|s| !s.starts_with('-')), "{l:?}");
        }
    }
}
