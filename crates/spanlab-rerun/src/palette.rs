//! Colours shared by the views, chosen to read on the viewer's dark background.

use rerun::Color;
use rerun::datatypes::Rgba32;

/// An opaque colour at compile time (Rgba32 holds 0xRRGGBBAA).
const fn rgb(r: u8, g: u8, b: u8) -> Color {
    Color(Rgba32(u32::from_be_bytes([r, g, b, 255])))
}

/// The beam's deflected shape.
pub const BEAM: Color = rgb(90, 170, 255);
/// The undeformed axis and grids.
pub const GRID: Color = rgb(110, 110, 110);
/// Supports.
pub const SUPPORT: Color = rgb(200, 200, 200);
/// The moving mass.
pub const MASS: Color = rgb(235, 80, 70);
/// TMD masses.
pub const TMD: Color = rgb(250, 190, 40);
/// TMD springs.
pub const SPRING: Color = rgb(170, 220, 120);
/// Detected ridges over a spectrogram.
pub const RIDGE: Color = rgb(255, 255, 255);
/// The model's frequency trace.
pub const MODEL: Color = rgb(255, 130, 30);
/// The spectrogram's time cursor.
pub const CURSOR: Color = rgb(230, 60, 200);
/// Axis labels.
pub const TEXT: Color = rgb(220, 220, 220);

const CHANNELS: [Color; 6] = [
    rgb(90, 170, 255),
    rgb(120, 220, 120),
    rgb(250, 190, 40),
    rgb(230, 110, 200),
    rgb(110, 220, 220),
    rgb(240, 120, 90),
];

/// The i-th channel colour (cycling).
pub fn channel(i: usize) -> Color {
    CHANNELS[i % CHANNELS.len()]
}
