//! The blind decision's pair on the spectrum: the stations' PSDs around the pair, the
//! spectrum the fitted structure + TMD predicts over them (the two-DOF accelerance² of
//! [`spanlab_identify::fitted_spectrum`], at the measured level), and the pair's two
//! frequencies and the TMD's f_t (the structure's anti-resonance) marked. A framed 2D view
//! of its own, as the stabilisation diagram is.

use rerun::{Color, LineStrips2D, Points2D, RecordingStream};
use spanlab_identify::{ChannelAnalysis, TmdDecision, fitted_spectrum};

use crate::plot2d::{Axes, FRAME_H, log_axes};
use crate::{RerunError, palette};

/// The PSD's range shown below the stations' peak, dB.
const RANGE_DB: f64 = 45.0;

/// Logs the pair of `d` on the PSDs of the structure's `stations` under
/// `{prefix}/identification/spectrum/{frame, ticks, psd/{channel}, two_dof, pair, labels}`
/// (static), over [0.6 f₋, 1.5 f₊] in dB re the stations' peak there (from 45 dB below it
/// up to the model's peak, at most 30 dB above). Nothing is logged,
/// and false returned, when the decision has no fitted pair or no PSD line lies there.
pub fn log_pair_spectrum(
    rec: &RecordingStream,
    prefix: &str,
    stations: &[&ChannelAnalysis],
    d: &TmdDecision,
) -> Result<bool, RerunError> {
    let (Some(sys), Some((f_lo, f_hi)), Some(first)) = (d.system(), d.pair_hz, stations.first())
    else {
        return Ok(false);
    };
    let band = (0.6 * f_lo, 1.5 * f_hi);
    let lines: Vec<usize> = (0..first.psd.freqs_hz.len())
        .filter(|&k| (band.0..=band.1).contains(&first.psd.freqs_hz[k]))
        .collect();
    if lines.len() < 2 {
        return Ok(false);
    }
    let freqs: Vec<f64> = lines.iter().map(|&k| first.psd.freqs_hz[k]).collect();
    // The stations' mean PSD carries the fitted curve's level (the stations share the
    // Welch set-up, so their lines are the same).
    let shown: Vec<(&str, Vec<f64>)> = stations
        .iter()
        .filter(|a| a.psd.freqs_hz.len() == first.psd.freqs_hz.len())
        .map(|a| {
            let values = lines.iter().map(|&k| a.psd.values[k]).collect();
            (a.name.as_str(), values)
        })
        .collect();
    let mean: Vec<f64> = (0..freqs.len())
        .map(|j| shown.iter().map(|(_, p)| p[j]).sum::<f64>() / shown.len() as f64)
        .collect();
    // Its level from the lines within 5 % of the pair's two peaks.
    let peaks = [(0.95 * f_lo, 1.05 * f_lo), (0.95 * f_hi, 1.05 * f_hi)];
    let Some(model) = fitted_spectrum(&sys, &freqs, &mean, &peaks) else {
        return Ok(false);
    };
    let top = shown
        .iter()
        .flat_map(|(_, p)| p.iter())
        .copied()
        .fold(f64::MIN_POSITIVE, f64::max);
    // The model's peaks stand above the measured ones where the Welch lines smear a lightly
    // damped pair: the frame reaches up to them (at most 30 dB over the stations' peak).
    let model_top = spanlab_signal::to_db(model.iter().copied().fold(0.0, f64::max) / top);
    let y_top = (model_top + 2.0).clamp(3.0, 30.0);
    let rel = |v: f64| spanlab_signal::to_db(v / top).clamp(-RANGE_DB, y_top);
    let axes = Axes {
        x_range: band,
        y_range: (-RANGE_DB, y_top),
    };
    let base = format!("{prefix}/identification/spectrum");
    log_axes(
        rec,
        &base,
        &axes,
        |x| format!("{x} Hz"),
        |y| format!("{y} dB"),
    )?;
    let curve = |values: &[f64]| -> Vec<[f32; 2]> {
        freqs
            .iter()
            .zip(values)
            .map(|(f, v)| [axes.x(*f), axes.y(rel(*v))])
            .collect()
    };
    for (i, (name, p)) in shown.iter().enumerate() {
        rec.log_static(
            format!("{base}/psd/{name}"),
            &LineStrips2D::new([curve(p)])
                .with_colors([palette::channel(i)])
                .with_radii([0.25f32])
                .with_labels([format!("PSD {name}")])
                .with_show_labels(false),
        )?;
    }
    rec.log_static(
        format!("{base}/two_dof"),
        &LineStrips2D::new([curve(&model)])
            .with_colors([palette::MODEL])
            .with_radii([0.45f32])
            .with_labels(["fitted structure + TMD"])
            .with_show_labels(false),
    )?;
    // The pair (f₋, f₊) and the TMD's own frequency, where the structure stands still.
    let marks = [
        (f_lo, format!("f_lo {f_lo:.2} Hz"), palette::TEXT),
        (f_hi, format!("f_hi {f_hi:.2} Hz"), palette::TEXT),
        (
            sys.f_tmd_hz,
            format!("f_t {:.2} Hz", sys.f_tmd_hz),
            palette::TMD,
        ),
    ];
    let marks: Vec<_> = marks
        .into_iter()
        .filter(|m| (band.0..=band.1).contains(&m.0))
        .collect();
    rec.log_static(
        format!("{base}/pair"),
        &LineStrips2D::new(
            marks
                .iter()
                .map(|m| [[axes.x(m.0), 0.0], [axes.x(m.0), FRAME_H as f32]]),
        )
        .with_colors(marks.iter().map(|m| dim(m.2)))
        .with_radii([0.12f32]),
    )?;
    rec.log_static(
        format!("{base}/labels"),
        &Points2D::new(
            marks
                .iter()
                .enumerate()
                .map(|(i, m)| [axes.x(m.0), 4.0 + 10.0 * i as f32]),
        )
        .with_labels(marks.iter().map(|m| m.1.clone()))
        .with_colors(marks.iter().map(|m| m.2))
        .with_radii([0.4f32])
        .with_show_labels(true),
    )?;
    Ok(true)
}

/// `c` at two thirds of its opacity (marker lines behind the curves).
fn dim(c: Color) -> Color {
    let [r, g, b, _] = c.to_array();
    Color::from_unmultiplied_rgba(r, g, b, 170)
}
