//! Colours and the embedded font.

use std::sync::Once;

use plotters::style::{FontStyle, RGBColor, register_font};

/// An sRGB colour.
pub type Rgb = (u8, u8, u8);

/// The series colours, in order (a colour-blind-safe set).
pub const COLORS: [Rgb; 6] = [
    (0, 114, 178),
    (213, 94, 0),
    (0, 158, 115),
    (204, 121, 167),
    (230, 159, 0),
    (86, 180, 233),
];

pub(crate) fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

pub(crate) const FONT: &str = "sans-serif";

static FONTS: Once = Once::new();

/// Registers DejaVu Sans (regular and bold) as `sans-serif`, once per process.
pub(crate) fn ensure_fonts() {
    FONTS.call_once(|| {
        // The embedded fonts are valid TrueType; a failure here would only lose text.
        let _ = register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
    });
}
