//! Rendering into memory and writing the PNG through a temporary.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, IntoDrawingArea, WHITE};

use crate::FigureError;

/// Checks that `path` names a PNG file (`.png`, any case): the figures are PNG only, and a
/// `.jpg` or `.svg` name would hold a PNG under a name that says otherwise.
pub fn check_figure_path(path: &Path) -> Result<(), FigureError> {
    let png = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if png {
        Ok(())
    } else {
        Err(FigureError::File {
            path: path.to_path_buf(),
            reason: "figures are written as PNG: give a .png path".into(),
        })
    }
}

/// Renders `draw` on a white `w`×`h` canvas and writes it to `path` (PNG) atomically.
pub(crate) fn render(
    path: &Path,
    (w, h): (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), FigureError>,
) -> Result<(), FigureError> {
    check_figure_path(path)?;
    crate::style::ensure_fonts();
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| FigureError::Draw(e.to_string()))?;
        draw(&root)?;
        root.present()
            .map_err(|e| FigureError::Draw(e.to_string()))?;
    }
    spanlab_io::write_atomic(path, |out| -> Result<(), png::EncodingError> {
        let mut enc = png::Encoder::new(out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(&buf)?;
        writer.finish()
    })
    .map_err(|e| FigureError::File {
        path: path.to_path_buf(),
        reason: format!("cannot write the PNG: {}", e.reason),
    })
}
