//! Framed x–y plots in a 2D view: the stabilisation diagram's and the pair spectrum's frame,
//! a box of [`FRAME_W`] × [`FRAME_H`] scene units (y down) with labelled ticks. (A
//! time-series view would put the x quantity on a timeline, and the 0.36 Rust blueprint
//! cannot set such a view's x range.)

use rerun::{LineStrips2D, Points2D, RecordingStream};

use crate::spectra::tick_step;
use crate::{RerunError, palette};

/// Width and height of a frame, in scene units.
pub(crate) const FRAME_W: f64 = 160.0;
pub(crate) const FRAME_H: f64 = 100.0;

/// A frame's mapping from (x, y) to scene coordinates: `x_range` left to right, `y_range`
/// bottom to top.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Axes {
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
}

impl Axes {
    pub(crate) fn x(&self, v: f64) -> f32 {
        ((v - self.x_range.0) / (self.x_range.1 - self.x_range.0) * FRAME_W) as f32
    }
    pub(crate) fn y(&self, v: f64) -> f32 {
        (FRAME_H * (1.0 - (v - self.y_range.0) / (self.y_range.1 - self.y_range.0))) as f32
    }
}

/// Logs the frame under `{d}/frame` and its round ticks, labelled by `x_label` and
/// `y_label`, under `{d}/ticks`.
pub(crate) fn log_axes(
    rec: &RecordingStream,
    d: &str,
    a: &Axes,
    x_label: impl Fn(f64) -> String,
    y_label: impl Fn(f64) -> String,
) -> Result<(), RerunError> {
    let (w, h) = (FRAME_W as f32, FRAME_H as f32);
    rec.log_static(
        format!("{d}/frame"),
        &LineStrips2D::new([[[0.0, 0.0], [w, 0.0], [w, h], [0.0, h], [0.0, 0.0]]])
            .with_colors([palette::GRID])
            .with_radii([0.15f32]),
    )?;
    let mut pos = Vec::new();
    let mut lab = Vec::new();
    let (lo, hi) = a.x_range;
    let step = tick_step(hi - lo);
    let mut x = (lo / step).ceil() * step;
    while x <= hi + 1e-9 {
        pos.push([a.x(x), h + 4.0]);
        lab.push(x_label(x));
        x += step;
    }
    let (y0, y1) = a.y_range;
    let step = tick_step(y1 - y0);
    let mut y = (y0 / step).ceil() * step;
    while y <= y1 + 1e-9 {
        pos.push([-7.0, a.y(y)]);
        lab.push(y_label(y));
        y += step;
    }
    rec.log_static(
        format!("{d}/ticks"),
        &Points2D::new(pos)
            .with_labels(lab)
            .with_radii([0.4f32])
            .with_colors([palette::TEXT])
            .with_show_labels(true),
    )?;
    Ok(())
}
