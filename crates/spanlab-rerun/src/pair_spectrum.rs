//! The blind decision's pair on the spectrum: the stations' PSDs around the pair, the
//! spectrum the fitted structure + TMD predicts over them (the two-DOF accelerance² of
//! [`spanlab_identify::fitted_spectrum`], at the measured level), and the pair's two
//! frequencies and the TMD's f_t (the structure's anti-resonance) marked. A framed 2D view
//! of its own, as the stabilisation diagram is.
//!
//! The PSDs are drawn at a resolution of a tenth of the pair's split where the record holds
//! [`VIEW_MIN_SEGMENTS`] half-overlapping segments of that length, never coarser than the
//! channels' analysis PSD (`analysis.psd_segment_s`): a low span's pair, 0.4 Hz apart, would
//! otherwise be two or three lines of a 4 s segment's spectrum, and the fitted curve's notch
//! at f_t would stand over nothing the record shows.

use rerun::{Color, LineStrips2D, Points2D, RecordingStream};
use spanlab_identify::{ChannelAnalysis, TmdDecision, fitted_spectrum};

use crate::plot2d::{Axes, FRAME_H, log_axes};
use crate::{RerunError, palette};

/// The PSD's range shown below the stations' peak, dB.
const RANGE_DB: f64 = 45.0;

/// Resolution cells the view asks for across the pair's split f₊ − f₋.
const VIEW_CELLS_PER_SPLIT: f64 = 10.0;

/// Fewest half-overlapping Welch segments a finer view PSD averages.
pub const VIEW_MIN_SEGMENTS: usize = 8;

/// The PSD of `a` the view draws for a pair split by `split_hz`: its analysis PSD, or a
/// Welch PSD (Hann, half-overlapping, power-of-two segments) of the record's samples whose
/// cells are at most `split_hz` / [`VIEW_CELLS_PER_SPLIT`] wide, where the record holds
/// [`VIEW_MIN_SEGMENTS`] such segments and they are finer than the analysis PSD's.
fn view_psd(a: &ChannelAnalysis, split_hz: f64) -> std::borrow::Cow<'_, spanlab_signal::Spectrum> {
    let coarse = std::borrow::Cow::Borrowed(&a.psd);
    let analysis_df = a.psd.df_hz();
    let wanted = split_hz / VIEW_CELLS_PER_SPLIT;
    if !(wanted > 0.0 && a.fs_hz > 0.0) || analysis_df <= wanted {
        return coarse;
    }
    let longest = 2 * a.samples.len() / (VIEW_MIN_SEGMENTS + 1);
    let mut nperseg = ((a.fs_hz / wanted).ceil() as usize).next_power_of_two();
    while nperseg > longest && nperseg > 1 {
        nperseg /= 2;
    }
    if a.fs_hz / nperseg as f64 >= analysis_df {
        return coarse;
    }
    let cfg = spanlab_signal::WelchConfig {
        nperseg,
        ..spanlab_signal::WelchConfig::default()
    };
    spanlab_signal::welch(&a.samples, a.fs_hz, &cfg).map_or(coarse, std::borrow::Cow::Owned)
}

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
    let (Some(sys), Some((f_lo, f_hi)), false) = (d.system(), d.pair_hz, stations.is_empty())
    else {
        return Ok(false);
    };
    let band = (0.6 * f_lo, 1.5 * f_hi);
    let psds: Vec<_> = stations.iter().map(|a| view_psd(a, f_hi - f_lo)).collect();
    let first_psd = &psds[0];
    let lines: Vec<usize> = (0..first_psd.freqs_hz.len())
        .filter(|&k| (band.0..=band.1).contains(&first_psd.freqs_hz[k]))
        .collect();
    if lines.len() < 2 {
        return Ok(false);
    }
    let freqs: Vec<f64> = lines.iter().map(|&k| first_psd.freqs_hz[k]).collect();
    // The stations' mean PSD carries the fitted curve's level (the stations share the
    // Welch set-up, so their lines are the same).
    let shown: Vec<(&str, Vec<f64>)> = stations
        .iter()
        .zip(&psds)
        .filter(|(_, p)| p.freqs_hz.len() == first_psd.freqs_hz.len())
        .map(|(a, p)| {
            let values = lines.iter().map(|&k| p.values[k]).collect();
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

#[cfg(test)]
mod tests {
    use super::*;
    use spanlab_identify::AnalysisConfig;

    /// Two tones `split_hz` apart about 3.4 Hz for `seconds` at 128 Hz, analysed with the
    /// default 4 s PSD.
    fn two_tones(seconds: f64, split_hz: f64) -> ChannelAnalysis {
        let fs = 128.0;
        let x: Vec<f64> = (0..(seconds * fs) as usize)
            .map(|k| {
                let t = k as f64 / fs;
                let w = 2.0 * std::f64::consts::PI;
                (w * 3.4 * t).sin() + 0.5 * (w * (3.4 + split_hz) * t).sin()
            })
            .collect();
        ChannelAnalysis::compute("S1", &x, fs, &AnalysisConfig::default()).expect("analysis")
    }

    /// Local maxima of `s` within `band` standing 10 dB over their band's least line.
    fn peaks(s: &spanlab_signal::Spectrum, band: (f64, f64)) -> usize {
        let k: Vec<usize> = (0..s.freqs_hz.len())
            .filter(|&k| (band.0..=band.1).contains(&s.freqs_hz[k]))
            .collect();
        let floor = k.iter().map(|&j| s.values[j]).fold(f64::MAX, f64::min);
        k.windows(3)
            .filter(|w| {
                let v = s.values[w[1]];
                v > s.values[w[0]] && v >= s.values[w[2]] && v > 10.0 * floor
            })
            .count()
    }

    #[test]
    fn a_close_pair_is_drawn_at_a_resolution_that_resolves_it() {
        // 0.3 Hz apart: one line of the 4 s PSD's 0.25 Hz cells; 300 s hold 8 segments of
        // 32 s, whose cells (0.031 Hz) are a tenth of the split.
        let a = two_tones(300.0, 0.3);
        let band = (3.0, 4.2);
        assert!(
            peaks(&a.psd, band) < 2,
            "the analysis PSD resolves them already"
        );
        let view = view_psd(&a, 0.3);
        assert!(
            view.df_hz() <= 0.3 / VIEW_CELLS_PER_SPLIT + 1e-12,
            "{}",
            view.df_hz()
        );
        assert_eq!(peaks(&view, band), 2);
        // A short record keeps segments it holds 8 half-overlapping of: 60 s, 8 s (16 s
        // would need 72 s), cells of 0.125 Hz.
        let short = two_tones(60.0, 0.3);
        let v = view_psd(&short, 0.3);
        assert!((v.df_hz() - 0.125).abs() < 1e-9, "{}", v.df_hz());
        // A wide pair is drawn from the analysis PSD itself.
        let wide = two_tones(300.0, 7.0);
        assert!(matches!(
            view_psd(&wide, 7.0),
            std::borrow::Cow::Borrowed(_)
        ));
    }
}
