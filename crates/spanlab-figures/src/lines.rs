//! Panels of line plots: time histories, PSDs, energy flows, comparisons.

use std::path::Path;

use plotters::prelude::*;

use crate::FigureError;
use crate::output::render;
use crate::style::{COLORS, FONT, Rgb, rgb};

/// One line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (non-finite values break the line).
    pub y: Vec<f64>,
    /// Colour; None takes the next of [`COLORS`].
    pub color: Option<Rgb>,
    /// Dashed (drawn as short segments) instead of solid.
    pub dashed: bool,
}

impl Series {
    /// A solid line in the panel's next colour.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            color: None,
            dashed: false,
        }
    }
}

/// One panel (axes) of a figure.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// x-axis label with its unit, e.g. `time [s]`.
    pub x_label: String,
    /// y-axis label with its unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Fixed x range; None fits the data.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; None fits the data (with 5 % margins).
    pub y_range: Option<(f64, f64)>,
    /// Vertical reference lines with their labels (e.g. `f_s = 9.80 Hz`).
    pub markers: Vec<(f64, String)>,
}

/// A figure: panels on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title across the top.
    pub title: String,
    /// The panels, row by row.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
    /// Size in pixels.
    pub size_px: (u32, u32),
}

fn data_range(vals: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = vals
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |m, v| {
            (m.0.min(v), m.1.max(v))
        });
    (lo <= hi).then_some((lo, hi))
}

fn padded((lo, hi): (f64, f64)) -> (f64, f64) {
    let span = hi - lo;
    if span <= 0.0 {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - d, hi + d)
    } else {
        (lo - 0.05 * span, hi + 0.05 * span)
    }
}

/// Splits a series into runs of finite points.
fn finite_runs(x: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![Vec::new()];
    for (a, b) in x.iter().zip(y) {
        if a.is_finite() && b.is_finite() {
            if let Some(last) = out.last_mut() {
                last.push((*a, *b));
            }
        } else if out.last().is_some_and(|l| !l.is_empty()) {
            out.push(Vec::new());
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    p: &Panel,
) -> Result<(), FigureError> {
    let err = |e: String| FigureError::Draw(e);
    let xr = p
        .x_range
        .or_else(|| data_range(p.series.iter().flat_map(|s| s.x.iter().copied())))
        .ok_or_else(|| FigureError::Data {
            figure: p.title.clone(),
            reason: "no finite x values to draw".into(),
        })?;
    let in_x = |x: f64| x >= xr.0 && x <= xr.1;
    let yr = p
        .y_range
        .or_else(|| {
            data_range(p.series.iter().flat_map(|s| {
                s.x.iter()
                    .zip(&s.y)
                    .filter(|(x, _)| in_x(**x))
                    .map(|(_, y)| *y)
            }))
            .map(padded)
        })
        .ok_or_else(|| FigureError::Data {
            figure: p.title.clone(),
            reason: "no finite y values in the x range".into(),
        })?;
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 19).into_font().style(FontStyle::Bold))
        .margin(10)
        .margin_right(28)
        .x_label_area_size(44)
        .y_label_area_size(72)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .x_labels(8)
        .y_labels(6)
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (x, label) in &p.markers {
        if !in_x(*x) {
            continue;
        }
        let c = RGBColor(120, 120, 120);
        chart
            .draw_series(DashedLineSeries::new(
                [(*x, yr.0), (*x, yr.1)],
                6,
                4,
                c.stroke_width(1),
            ))
            .map_err(|e| err(e.to_string()))?;
        chart
            .draw_series([Text::new(
                label.clone(),
                (*x, yr.0 + 0.06 * (yr.1 - yr.0)),
                (FONT, 13).into_font().color(&c),
            )])
            .map_err(|e| err(e.to_string()))?;
    }
    for (i, s) in p.series.iter().enumerate() {
        let c = rgb(s.color.unwrap_or(COLORS[i % COLORS.len()]));
        let style = c.stroke_width(2);
        let mut first = true;
        for run in finite_runs(&s.x, &s.y) {
            let run: Vec<(f64, f64)> = run.into_iter().filter(|(x, _)| in_x(*x)).collect();
            // A lone finite point between gaps makes no line: draw it as a dot.
            if let [point] = run[..] {
                chart
                    .draw_series([Circle::new(point, 3, c.filled())])
                    .map_err(|e| err(e.to_string()))?;
            }
            let drawn = if s.dashed {
                chart.draw_series(DashedLineSeries::new(run, 8, 5, style))
            } else {
                chart.draw_series(LineSeries::new(run, style))
            }
            .map_err(|e| err(e.to_string()))?;
            if first && !s.label.is_empty() {
                drawn.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 22, y)], c.stroke_width(3))
                });
                first = false;
            }
        }
    }
    let drawn = |s: &Series| s.x.iter().zip(&s.y).any(|(x, y)| y.is_finite() && in_x(*x));
    if p.series.iter().any(|s| !s.label.is_empty() && drawn(s)) {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(190, 190, 190))
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    Ok(())
}

/// Draws `fig` to the PNG file `path`.
pub fn draw_lines(fig: &Figure, path: &Path) -> Result<(), FigureError> {
    if fig.panels.is_empty() {
        return Err(FigureError::Data {
            figure: fig.title.clone(),
            reason: "a figure needs at least one panel".into(),
        });
    }
    render(path, fig.size_px, |root| {
        let body = if fig.title.is_empty() {
            root.clone()
        } else {
            let (head, body) = root.split_vertically(40);
            head.draw(&Text::new(
                fig.title.clone(),
                (12, 10),
                (FONT, 22).into_font().style(FontStyle::Bold),
            ))
            .map_err(|e| FigureError::Draw(e.to_string()))?;
            body
        };
        let cols = fig.columns.clamp(1, fig.panels.len());
        let rows = fig.panels.len().div_ceil(cols);
        let areas = body.split_evenly((rows, cols));
        for (p, a) in fig.panels.iter().zip(areas.iter()) {
            draw_panel(a, p)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_split_at_gaps() {
        let r = finite_runs(
            &[0.0, 1.0, 2.0, 3.0, 4.0],
            &[1.0, f64::NAN, 2.0, 3.0, f64::NAN],
        );
        assert_eq!(r, vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
    }

    #[test]
    fn ranges_pad_and_survive_constants() {
        assert_eq!(padded((0.0, 0.0)), (-1.0, 1.0));
        let (lo, hi) = padded((0.0, 10.0));
        assert!((lo + 0.5).abs() < 1e-12 && (hi - 10.5).abs() < 1e-12);
        assert_eq!(
            data_range([f64::NAN, 2.0, -1.0].into_iter()),
            Some((-1.0, 2.0))
        );
    }
}
