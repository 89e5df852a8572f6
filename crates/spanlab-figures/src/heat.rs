//! Panels of spectrograms: dB colour maps against time and frequency, with line overlays
//! (ridges, the model's trace) and a colour bar.

use std::path::Path;

use plotters::prelude::*;

use crate::FigureError;
use crate::lines::Series;
use crate::output::render;
use crate::style::{COLORS, FONT, rgb};

/// One spectrogram panel.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatPanel {
    /// Panel title.
    pub title: String,
    /// Frame centre times in seconds.
    pub times_s: Vec<f64>,
    /// Bin frequencies in Hz (uniform, from 0).
    pub freqs_hz: Vec<f64>,
    /// Row-major frames × bins, in dB.
    pub values_db: Vec<f64>,
    /// Highest frequency shown in Hz.
    pub f_max_hz: f64,
    /// Colour range below the panel's peak in dB.
    pub range_db: f64,
    /// Lines over the map (x in s, y in Hz).
    pub overlays: Vec<Series>,
}

fn draw_heat<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    p: &HeatPanel,
) -> Result<(), FigureError> {
    let err = |e: String| FigureError::Draw(e);
    let nt = p.times_s.len();
    let nb = p.freqs_hz.len();
    if nt < 2 || nb < 2 || p.values_db.len() != nt * nb {
        return Err(FigureError::Data {
            figure: p.title.clone(),
            reason: format!(
                "{nt} frames × {nb} bins do not match {} values (need at least 2 × 2)",
                p.values_db.len()
            ),
        });
    }
    let hop = p.times_s[1] - p.times_s[0];
    let df = p.freqs_hz[1] - p.freqs_hz[0];
    let rows = p
        .freqs_hz
        .iter()
        .take_while(|f| **f <= p.f_max_hz + 1e-9)
        .count()
        .max(2);
    let peak = (0..nt)
        .flat_map(|k| (0..rows).map(move |j| (k, j)))
        .fold(f64::NEG_INFINITY, |m, (k, j)| {
            m.max(p.values_db[k * nb + j])
        });
    let (plot, bar) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(90));
    let t0 = p.times_s[0] - 0.5 * hop;
    let t1 = p.times_s[nt - 1] + 0.5 * hop;
    let f1 = p.freqs_hz[rows - 1] + 0.5 * df;
    let mut chart = ChartBuilder::on(&plot)
        .caption(&p.title, (FONT, 19).into_font().style(FontStyle::Bold))
        .margin(10)
        .x_label_area_size(44)
        .y_label_area_size(62)
        .build_cartesian_2d(t0..t1, 0.0..f1)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("time [s]")
        .y_desc("frequency [Hz]")
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let colour = |db: f64| {
        let v = ((db - peak + p.range_db) / p.range_db).clamp(0.0, 1.0);
        ViridisRGB::get_color(v)
    };
    chart
        .draw_series((0..nt).flat_map(|k| {
            (0..rows).map(move |j| {
                let t = p.times_s[k];
                let f = p.freqs_hz[j];
                Rectangle::new(
                    [
                        (t - 0.5 * hop, (f - 0.5 * df).max(0.0)),
                        (t + 0.5 * hop, f + 0.5 * df),
                    ],
                    colour(p.values_db[k * nb + j]).filled(),
                )
            })
        }))
        .map_err(|e| err(e.to_string()))?;
    for (i, s) in p.overlays.iter().enumerate() {
        let c = rgb(s.color.unwrap_or(COLORS[(i + 1) % COLORS.len()]));
        let pts: Vec<(f64, f64)> =
            s.x.iter()
                .zip(&s.y)
                .filter(|(x, y)| x.is_finite() && y.is_finite() && **y <= f1)
                .map(|(x, y)| (*x, *y))
                .collect();
        let style = c.stroke_width(2);
        let drawn = if s.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 7, 5, style))
        } else {
            chart.draw_series(LineSeries::new(pts, style))
        }
        .map_err(|e| err(e.to_string()))?;
        if !s.label.is_empty() {
            drawn
                .label(s.label.clone())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 22, y)], c.stroke_width(3)));
        }
    }
    if p.overlays.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.8))
            .border_style(RGBColor(190, 190, 190))
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    // Colour bar: dB relative to the panel's peak.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(40)
        .margin_bottom(54)
        .margin_right(8)
        .y_label_area_size(46)
        .build_cartesian_2d(0.0..1.0, -p.range_db..0.0)
        .map_err(|e| err(e.to_string()))?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("dB re peak")
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 13))
        .y_labels(5)
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let steps = 60;
    cb.draw_series((0..steps).map(|i| {
        let lo = -p.range_db + p.range_db * i as f64 / steps as f64;
        let hi = -p.range_db + p.range_db * (i + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, lo), (1.0, hi)], colour(peak + hi).filled())
    }))
    .map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Draws spectrogram panels (`columns` per row) under `title` to the PNG file `path`.
pub fn draw_heatmaps(
    title: &str,
    panels: &[HeatPanel],
    columns: usize,
    size_px: (u32, u32),
    path: &Path,
) -> Result<(), FigureError> {
    if panels.is_empty() {
        return Err(FigureError::Data {
            figure: title.to_string(),
            reason: "a figure needs at least one panel".into(),
        });
    }
    render(path, size_px, |root| {
        let (head, body) = root.split_vertically(40);
        head.draw(&Text::new(
            title.to_string(),
            (12, 10),
            (FONT, 22).into_font().style(FontStyle::Bold),
        ))
        .map_err(|e| FigureError::Draw(e.to_string()))?;
        let cols = columns.clamp(1, panels.len());
        let rows = panels.len().div_ceil(cols);
        let areas = body.split_evenly((rows, cols));
        for (p, a) in panels.iter().zip(areas.iter()) {
            draw_heat(a, p)?;
        }
        Ok(())
    })
}
