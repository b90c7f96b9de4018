//! Colours, sizes and the compiled-in font shared by every plot.

use plotters::style::{FontStyle, RGBColor};

/// The family name plots ask for; registered from the compiled-in font.
pub const FONT: &str = "sans-serif";

/// Registers the compiled-in font under [`FONT`] (idempotent).
pub fn register_font() {
    // A second registration replaces the first with the same bytes: harmless.
    let _ =
        plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::HACK_REGULAR);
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
