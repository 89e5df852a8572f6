//! Framed x–y plots in a 2D view: the stabilisation diagram's and the pair spectrum's frame,
//! a box of [`FRAME_W`] × [`FRAME_H`] scene units (y down) with labelled ticks. (A
//! time-series view would put the x quantity on a timeline, and the 0.36 Rust blueprint
//! cannot set such a view's x range.) The module owns the 2D views' ticks: their round steps
//! ([`tick_step`]) and their marks and labels ([`log_ticks`]), also the spectrogram's.

use rerun::{LineStrips2D, Points2D, RecordingStream};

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

/// Round tick spacing for a span: 1, 2 or 5 × 10ᵏ giving 4 to 10 ticks.
pub(crate) fn tick_step(span: f64) -> f64 {
    if !(span.is_finite() && span > 0.0) {
        return 1.0;
    }
    let raw = span / 6.0;
    let decade = 10f64.powf(raw.log10().floor());
    let m = raw / decade;
    decade
        * if m < 1.5 {
            1.0
        } else if m < 3.5 {
            2.0
        } else if m < 7.5 {
            5.0
        } else {
            10.0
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
    let (lo, hi) = a.x_range;
    let step = tick_step(X_TICK_SPAN * (hi - lo));
    let mut x_ticks = Vec::new();
    let mut x = (lo / step).ceil() * step;
    while x <= hi + 1e-9 {
        x_ticks.push((a.x(x), x_label(x)));
        x += step;
    }
    let (y0, y1) = a.y_range;
    let step = tick_step(y1 - y0);
    let mut y_ticks = Vec::new();
    let mut y = (y0 / step).ceil() * step;
    while y <= y1 + 1e-9 {
        y_ticks.push((a.y(y), y_label(y)));
        y += step;
    }
    log_ticks(rec, &format!("{d}/ticks"), (w, h), &x_ticks, &y_ticks)
}

/// A frame's x ticks are the round step of [`tick_step`] for this many times the x range
/// (about 4 ticks instead of 6): labels of a few characters with a unit ("12 Hz") would
/// otherwise touch in a panel a third of the window wide.
const X_TICK_SPAN: f64 = 1.5;

/// Tick marks' length, as a fraction of the frame's height.
const TICK_LENGTH: f32 = 0.03;
/// Rerun draws a point's label centred below the point, its middle about 13 UI points
/// under it whatever the zoom: a y label is anchored this fraction of the frame's height
/// above its tick, which puts its middle within a few points of the tick in the default
/// layout's panels (a frame 120–350 points tall); its tick mark shows the exact height at
/// any zoom…
const Y_LABEL_LIFT: f32 = 0.06;
/// …and this fraction of the frame's width left of it, so that it clears the frame.
const Y_LABEL_LEFT: f32 = 0.09;

/// Logs tick marks at the exact positions of `x_ticks` (scene x, along the bottom edge of a
/// `w` × `h` frame, y down) and `y_ticks` (scene y, along its left edge) under
/// `{path}/marks`, and their labels under `path`: x labels centred below their marks, y
/// labels left of theirs (see [`Y_LABEL_LIFT`]).
pub(crate) fn log_ticks(
    rec: &RecordingStream,
    path: &str,
    (w, h): (f32, f32),
    x_ticks: &[(f32, String)],
    y_ticks: &[(f32, String)],
) -> Result<(), RerunError> {
    let len = TICK_LENGTH * h;
    let marks = x_ticks
        .iter()
        .map(|(x, _)| [[*x, h], [*x, h + len]])
        .chain(y_ticks.iter().map(|(y, _)| [[-len, *y], [0.0, *y]]));
    rec.log_static(
        format!("{path}/marks"),
        &LineStrips2D::new(marks)
            .with_colors([palette::TEXT])
            .with_radii([rerun::components::Radius::new_ui_points(1.0)]),
    )?;
    let pos = x_ticks.iter().map(|(x, _)| [*x, h + len]).chain(
        y_ticks
            .iter()
            .map(|(y, _)| [-len - Y_LABEL_LEFT * w, *y - Y_LABEL_LIFT * h]),
    );
    let lab = x_ticks.iter().chain(y_ticks).map(|(_, l)| l.clone());
    rec.log_static(
        path,
        &Points2D::new(pos)
            .with_labels(lab)
            .with_radii([0.0f32])
            .with_colors([palette::TEXT])
            .with_show_labels(true),
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round() {
        assert_eq!(tick_step(17.7), 2.0);
        assert_eq!(tick_step(50.0), 10.0);
        assert_eq!(tick_step(185.0), 20.0);
        assert_eq!(tick_step(0.0), 1.0);
    }
}
