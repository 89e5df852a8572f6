//! A modal analysis in a recording: the stabilisation diagram (each pole at its frequency
//! and model order, coloured by stability, the first singular value of the cross-spectral
//! matrix behind them, the chosen modes as vertical lines), the mode shapes drawn on the
//! structure's stations, and a table of the modes with the MAC between them.
//!
//! The diagram is a 2D view of its own, static and framed with labelled ticks
//! ([`crate::plot2d`]), as users know it from pyOMA2 and KOMA.

use rerun::{Color, LineStrips2D, Points2D, RecordingStream, TextDocument};
use spanlab_modal::{ModalResult, PoleStatus, mac_matrix};

use crate::plot2d::{Axes, FRAME_H, FRAME_W, log_axes};
use crate::{RerunError, palette};

/// What to draw of one record's modal analysis.
pub struct ModesView<'a> {
    /// Channel names and positions along the span (m), in the result's channel order.
    pub channels: Vec<(&'a str, Option<f64>)>,
    /// The analysis.
    pub result: &'a ModalResult,
}

/// What one modal recording holds, for its layout.
#[derive(Debug, Clone, PartialEq)]
pub struct ModesLayout {
    /// Entity prefix.
    pub prefix: String,
    /// Tab title.
    pub title: String,
    /// Whether a stabilisation diagram was logged (SSI); otherwise the view shows the
    /// singular values alone (FDD, EFDD).
    pub diagram: bool,
}

/// Dynamic range of the singular-value curve below its peak, dB.
const SPECTRUM_RANGE_DB: f64 = 80.0;

/// The diagram's mapping from (frequency, order or dB) to scene coordinates (y down).
struct Frame {
    band_hz: (f64, f64),
    /// The y quantity's range: orders (SSI) or dB (FDD).
    y_range: (f64, f64),
    /// The singular values' dB range, mapped onto the frame's height.
    db_range: (f64, f64),
}

impl Frame {
    fn x(&self, f_hz: f64) -> f32 {
        ((f_hz - self.band_hz.0) / (self.band_hz.1 - self.band_hz.0) * FRAME_W) as f32
    }
    fn y(&self, v: f64) -> f32 {
        (FRAME_H * (1.0 - (v - self.y_range.0) / (self.y_range.1 - self.y_range.0))) as f32
    }
    fn y_db(&self, db: f64) -> f32 {
        let t = ((db - self.db_range.0) / (self.db_range.1 - self.db_range.0)).clamp(0.0, 1.0);
        (FRAME_H * (1.0 - t)) as f32
    }
}

/// Logs `v` under `{prefix}/modes/…`, titled `title`.
pub fn log_modes(
    rec: &RecordingStream,
    prefix: &str,
    title: &str,
    v: &ModesView<'_>,
) -> Result<ModesLayout, RerunError> {
    let r = v.result;
    let base = format!("{prefix}/modes");
    let diagram = !r.diagram.is_empty();
    let s = &r.spectrum;
    let (lo, hi) = r.band_hz;
    let first_db: Vec<(f64, f64)> = s
        .values
        .first()
        .map(|v1| {
            s.freqs_hz
                .iter()
                .zip(v1)
                .filter(|(f, _)| **f >= lo && **f <= hi)
                .map(|(f, x)| (*f, spanlab_signal::to_db(*x)))
                .filter(|(_, db)| db.is_finite())
                .collect()
        })
        .unwrap_or_default();
    let db_hi = first_db
        .iter()
        .map(|p| p.1)
        .fold(f64::NEG_INFINITY, f64::max);
    let db_range = if db_hi.is_finite() {
        let db_lo = first_db.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        (db_lo.max(db_hi - SPECTRUM_RANGE_DB) - 1.0, db_hi + 3.0)
    } else {
        (-1.0, 1.0)
    };
    let frame = Frame {
        band_hz: r.band_hz,
        y_range: if diagram {
            (0.0, (r.orders_tried.1 + 2) as f64)
        } else {
            db_range
        },
        db_range,
    };
    let d = format!("{base}/diagram");
    log_frame(rec, &d, &frame, diagram)?;
    log_singular_values(rec, &d, &frame, r, diagram)?;
    if diagram {
        log_poles(rec, &d, &frame, r)?;
    }
    log_mode_lines(rec, &d, &frame, r)?;
    log_shapes(rec, &base, v)?;
    rec.log_static(
        format!("{base}/table"),
        &TextDocument::from_markdown(table(title, v, &frame)),
    )?;
    Ok(ModesLayout {
        prefix: prefix.to_string(),
        title: title.to_string(),
        diagram,
    })
}

/// The frame and its labelled ticks: frequency along x; model order (SSI) or the first
/// singular value in dB (FDD) along y.
fn log_frame(rec: &RecordingStream, d: &str, f: &Frame, diagram: bool) -> Result<(), RerunError> {
    let axes = Axes {
        x_range: f.band_hz,
        y_range: f.y_range,
    };
    log_axes(
        rec,
        d,
        &axes,
        |x| format!("{x} Hz"),
        |y| {
            if diagram {
                format!("order {y}")
            } else {
                format!("{y} dB")
            }
        },
    )
}

/// The first singular values (at most three) as lines in dB, mapped onto the frame's
/// height; behind the poles of an SSI diagram only the first, dimmed.
fn log_singular_values(
    rec: &RecordingStream,
    d: &str,
    f: &Frame,
    r: &ModalResult,
    diagram: bool,
) -> Result<(), RerunError> {
    let s = &r.spectrum;
    let shown = if diagram { 1 } else { 3 };
    for (j, values) in s.values.iter().take(shown).enumerate() {
        let pts: Vec<[f32; 2]> = s
            .freqs_hz
            .iter()
            .zip(values)
            .filter(|(fr, _)| **fr >= f.band_hz.0 && **fr <= f.band_hz.1)
            .map(|(fr, x)| (*fr, spanlab_signal::to_db(*x)))
            .filter(|(_, db)| db.is_finite())
            .map(|(fr, db)| [f.x(fr), f.y_db(db)])
            .collect();
        if pts.len() < 2 {
            continue;
        }
        let color = if diagram {
            Color::from_unmultiplied_rgba(150, 150, 150, 160)
        } else {
            palette::channel(j)
        };
        rec.log_static(
            format!("{d}/singular_value_{}", j + 1),
            &LineStrips2D::new([pts])
                .with_colors([color])
                .with_radii([0.25f32]),
        )?;
    }
    Ok(())
}

/// Which statuses a group of poles in the diagram holds.
type PoleGroup = fn(PoleStatus) -> bool;

/// The poles in the band by status, each with a hover label (frequency, damping, order).
fn log_poles(rec: &RecordingStream, d: &str, f: &Frame, r: &ModalResult) -> Result<(), RerunError> {
    let (lo, hi) = r.band_hz;
    // Drawn in this order: the stable poles on top.
    let groups: [(&str, Color, f32, PoleGroup); 3] = [
        ("unstable", palette::GRID, 0.35, |s| {
            s == PoleStatus::Unstable
        }),
        ("stable_frequency", palette::BEAM, 0.6, |s| {
            matches!(s, PoleStatus::StableFrequency | PoleStatus::StableShape)
        }),
        ("stable", palette::MODEL, 0.9, |s| s == PoleStatus::Stable),
    ];
    for (name, color, radius, pick) in groups {
        let poles: Vec<_> = r
            .diagram
            .iter()
            .flatten()
            .filter(|p| pick(p.status) && p.frequency_hz >= lo && p.frequency_hz <= hi)
            .collect();
        if poles.is_empty() {
            continue;
        }
        rec.log_static(
            format!("{d}/poles/{name}"),
            &Points2D::new(
                poles
                    .iter()
                    .map(|p| [f.x(p.frequency_hz), f.y(p.order as f64)]),
            )
            .with_colors([color])
            .with_radii([radius])
            .with_labels(poles.iter().map(|p| {
                format!(
                    "{:.3} Hz, ξ {:.2} %, order {}",
                    p.frequency_hz,
                    100.0 * p.damping_ratio,
                    p.order
                )
            }))
            .with_show_labels(false),
        )?;
    }
    Ok(())
}

/// The chosen modes as vertical lines across the frame, labelled above it (alternating
/// heights, so close modes stay readable).
fn log_mode_lines(
    rec: &RecordingStream,
    d: &str,
    f: &Frame,
    r: &ModalResult,
) -> Result<(), RerunError> {
    if r.modes.is_empty() {
        return Ok(());
    }
    let colors: Vec<Color> = (0..r.modes.len()).map(palette::channel).collect();
    rec.log_static(
        format!("{d}/modes"),
        &LineStrips2D::new(r.modes.iter().map(|m| {
            let x = f.x(m.frequency_hz);
            [[x, 0.0], [x, FRAME_H as f32]]
        }))
        .with_colors(colors.clone())
        .with_radii([0.2f32]),
    )?;
    rec.log_static(
        format!("{d}/modes/labels"),
        &Points2D::new(
            r.modes
                .iter()
                .enumerate()
                .map(|(k, m)| [f.x(m.frequency_hz), -3.0 - 4.0 * (k % 2) as f32]),
        )
        .with_colors(colors)
        .with_radii([0.5f32])
        .with_labels(
            r.modes
                .iter()
                .enumerate()
                .map(|(k, m)| format!("{}: {:.2} Hz", k + 1, m.frequency_hz)),
        )
        .with_show_labels(true),
    )?;
    Ok(())
}

/// Each mode's real shape drawn over the stations (by position when known, else evenly
/// spaced) in a 2D view, one strip per mode stacked downwards (2D views point y down, so
/// a positive shape value is drawn upwards), labelled at its left with its frequency and
/// damping; the station names above the first strip.
fn log_shapes(rec: &RecordingStream, base: &str, v: &ModesView<'_>) -> Result<(), RerunError> {
    let n = v.channels.len();
    let xs: Vec<f32> = match v.channels.iter().map(|c| c.1).collect::<Option<Vec<f64>>>() {
        Some(pos) if n > 1 => pos.iter().map(|&x| x as f32).collect(),
        _ => (0..n).map(|i| i as f32).collect(),
    };
    let (x_lo, x_hi) = xs
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let span = (x_hi - x_lo).max(1.0);
    let gap = 0.5 * span;
    let amp = 0.18 * span;
    let modes = &v.result.modes;
    for (k, m) in modes.iter().enumerate() {
        let y0 = k as f32 * gap;
        let pts: Vec<[f32; 2]> = xs
            .iter()
            .zip(&m.shape)
            .map(|(x, s)| [*x, y0 - amp * *s as f32])
            .collect();
        let path = format!("{base}/shapes/mode_{}", k + 1);
        rec.log_static(
            format!("{path}/axis"),
            &LineStrips2D::new([[[x_lo, y0], [x_hi, y0]]])
                .with_colors([palette::GRID])
                .with_radii([0.003 * span]),
        )?;
        rec.log_static(
            format!("{path}/label"),
            &Points2D::new([[x_lo - 0.35 * span, y0]])
                .with_radii([0.001 * span])
                .with_colors([palette::channel(k)])
                .with_labels([format!(
                    "mode {}: {:.3} Hz, ξ {}",
                    k + 1,
                    m.frequency_hz,
                    m.damping_ratio
                        .map_or("–".to_string(), |z| format!("{:.2} %", 100.0 * z))
                )])
                .with_show_labels(true),
        )?;
        rec.log_static(
            path.as_str(),
            &LineStrips2D::new([pts.clone()])
                .with_colors([palette::channel(k)])
                .with_radii([0.008 * span]),
        )?;
        rec.log_static(
            format!("{path}/stations"),
            &Points2D::new(pts)
                .with_radii([0.018 * span])
                .with_colors([palette::channel(k)]),
        )?;
    }
    if !modes.is_empty() {
        let y = -amp - 0.12 * span;
        rec.log_static(
            format!("{base}/shapes/stations"),
            // Alternating heights: long names of close stations stay apart.
            &Points2D::new(
                xs.iter()
                    .enumerate()
                    .map(|(i, &x)| [x, y - (i % 2) as f32 * 0.1 * span]),
            )
            .with_radii([0.004 * span])
            .with_colors([palette::TEXT])
            .with_labels(v.channels.iter().map(|c| c.0.to_string()))
            .with_show_labels(true),
        )?;
    }
    Ok(())
}

/// The modes as a Markdown table, and the MAC between them.
fn table(title: &str, v: &ModesView<'_>, f: &Frame) -> String {
    let r = v.result;
    let mut md = format!(
        "## {title}\n\n{:?}, band {:.2}–{:.2} Hz, decimation {}, excitation {:?}{}.\n\n",
        r.method,
        r.band_hz.0,
        r.band_hz.1,
        r.decimation,
        r.excitation,
        r.block_rows.map_or(String::new(), |i| format!(
            ", {i} block rows, orders {}–{}",
            r.orders_tried.0, r.orders_tried.1
        ))
    );
    md.push_str(&if r.diagram.is_empty() {
        "Diagram: the first three singular values of the cross-spectral matrix in dB over \
         frequency; the chosen modes as vertical lines.\n\n"
            .to_string()
    } else {
        format!(
            "Diagram: model order over frequency; orange dots are poles stable in frequency, \
             damping and shape, blue ones stable in frequency, grey ones unstable (hover a \
             pole for its frequency, damping and order). Grey line: the first singular value \
             of the cross-spectral matrix, {:.0} dB at the bottom, {:.0} dB at the top. \
             Vertical lines: the chosen modes.\n\n",
            f.db_range.0, f.db_range.1
        )
    });
    if r.modes.is_empty() {
        md.push_str(&if r.diagram.is_empty() {
            "**No modes found**: no peak of the first singular value passed.\n".to_string()
        } else {
            format!(
                "**No modes found**: no cluster of stable poles at orders {}–{}.\n",
                r.orders_tried.0, r.orders_tried.1
            )
        });
        return md;
    }
    md.push_str("| mode | f [Hz] | σ_f [Hz] | ξ [%] | σ_ξ [%] | MPC | poles | orders |\n|---|---|---|---|---|---|---|---|\n");
    for (k, m) in r.modes.iter().enumerate() {
        let pct = |x: Option<f64>| x.map_or("–".into(), |z| format!("{:.2}", 100.0 * z));
        md.push_str(&format!(
            "| {} | {:.3} | {:.3} | {} | {} | {:.3} | {} | {}–{} |\n",
            k + 1,
            m.frequency_hz,
            m.frequency_std_hz,
            pct(m.damping_ratio),
            pct(m.damping_std),
            m.mpc,
            m.n_poles,
            m.orders.0,
            m.orders.1
        ));
    }
    let shapes: Vec<_> = r.modes.iter().map(|m| m.shape_c64()).collect();
    let mac = mac_matrix(&shapes, &shapes);
    md.push_str("\n**MAC between the modes**\n\n|  |");
    for k in 0..mac.len() {
        md.push_str(&format!(" {} |", k + 1));
    }
    md.push_str("\n|---|");
    md.push_str(&"---|".repeat(mac.len()));
    md.push('\n');
    for (k, row) in mac.iter().enumerate() {
        md.push_str(&format!("| {} |", k + 1));
        for v in row {
            md.push_str(&format!(" {v:.2} |"));
        }
        md.push('\n');
    }
    md
}
