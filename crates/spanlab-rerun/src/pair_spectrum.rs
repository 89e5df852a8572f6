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

/// The PSDs of `stations` the view draws for a pair split by `split_hz`: their analysis
/// PSDs, or Welch PSDs of their samples (Hann, half-overlapping, padded 2× as the analysis
/// PSD is, one power-of-two segment length for all) whose cells, fs / segment, are at most
/// `split_hz` / [`VIEW_CELLS_PER_SPLIT`] wide, or as fine as the shortest station holds
/// [`VIEW_MIN_SEGMENTS`] of, where that is finer than the analysis PSD (its lines compared,
/// both being padded alike).
fn view_psds<'a>(
    stations: &[&'a ChannelAnalysis],
    split_hz: f64,
) -> Vec<std::borrow::Cow<'a, spanlab_signal::Spectrum>> {
    let coarse = || {
        stations
            .iter()
            .map(|a| std::borrow::Cow::Borrowed(&a.psd))
            .collect()
    };
    let (Some(first), Some(n)) = (
        stations.first(),
        stations.iter().map(|a| a.samples.len()).min(),
    ) else {
        return Vec::new();
    };
    let fs_hz = first.fs_hz;
    let wanted_cell_hz = split_hz / VIEW_CELLS_PER_SPLIT;
    if !(wanted_cell_hz > 0.0 && fs_hz > 0.0) {
        return coarse();
    }
    // The wanted segment, at most the record (so that no power of two overflows), and at
    // most the longest the shortest station holds the fewest segments of.
    let wanted = ((fs_hz / wanted_cell_hz).ceil().min(n as f64) as usize).next_power_of_two();
    let nperseg = wanted.min(spanlab_modal::fdd::segment_for(n, VIEW_MIN_SEGMENTS));
    let view_line_hz = fs_hz / (2 * nperseg) as f64;
    if n < nperseg || view_line_hz >= first.psd.df_hz() {
        return coarse();
    }
    let cfg = spanlab_signal::WelchConfig {
        nperseg,
        nfft: Some(2 * nperseg),
        ..spanlab_signal::WelchConfig::default()
    };
    let fine: Option<Vec<_>> = stations
        .iter()
        .map(|a| {
            spanlab_signal::welch(&a.samples, a.fs_hz, &cfg)
                .ok()
                .map(std::borrow::Cow::Owned)
        })
        .collect();
    fine.unwrap_or_else(coarse)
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
    let psds = view_psds(stations, f_hi - f_lo);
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
    use std::borrow::Cow;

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

    /// Local maxima of `s` within `band` within 20 dB of its strongest line there (Hann's
    /// side lobes stand 31 dB down).
    fn peaks(s: &spanlab_signal::Spectrum, band: (f64, f64)) -> usize {
        let k: Vec<usize> = (0..s.freqs_hz.len())
            .filter(|&k| (band.0..=band.1).contains(&s.freqs_hz[k]))
            .collect();
        let top = k.iter().map(|&j| s.values[j]).fold(0.0, f64::max);
        k.windows(3)
            .filter(|w| {
                let v = s.values[w[1]];
                v > s.values[w[0]] && v >= s.values[w[2]] && v > 0.01 * top
            })
            .count()
    }

    #[test]
    fn a_close_pair_is_drawn_at_a_resolution_that_resolves_it() {
        // 0.3 Hz apart: a little over one cell of the 4 s PSD (0.25 Hz), which shows one
        // peak. A tenth of the split asks for 0.03 Hz cells: 64 s segments (0.0156 Hz),
        // which 300 s hold 8 of (half-overlapping: 288 s).
        let a = two_tones(300.0, 0.3);
        let band = (3.0, 4.2);
        assert!(
            peaks(&a.psd, band) < 2,
            "the analysis PSD resolves them already"
        );
        let view = view_psds(&[&a], 0.3).remove(0);
        assert!(matches!(view, Cow::Owned(_)));
        assert!(
            (view.df_hz() - 128.0 / 16384.0).abs() < 1e-12,
            "{}",
            view.df_hz()
        );
        assert_eq!(peaks(&view, band), 2);
        // A short record keeps the segments it holds 8 half-overlapping of: 60 s, 8 s (16 s
        // would need 72 s), lines of 1/16 Hz (cells of 0.125 Hz, padded 2x).
        let short = two_tones(60.0, 0.3);
        let v = view_psds(&[&short], 0.3).remove(0);
        assert!(matches!(v, Cow::Owned(_)));
        assert!((v.df_hz() - 0.0625).abs() < 1e-9, "{}", v.df_hz());
        // Stations of different lengths share the shortest one's segments.
        let both = view_psds(&[&a, &short], 0.3);
        assert_eq!(both[0].freqs_hz.len(), both[1].freqs_hz.len());
        // A wide pair (7 Hz: cells of 0.7 Hz wanted) is drawn from the analysis PSDs.
        let wide = two_tones(300.0, 7.0);
        assert!(matches!(view_psds(&[&wide], 7.0)[0], Cow::Borrowed(_)));
        // So is a split of 2 Hz, whose 0.2 Hz cells the analysis PSD's 0.25 Hz do not
        // reach: 8 s segments, 0.125 Hz cells.
        let v = view_psds(&[&wide], 2.0).remove(0);
        assert!(matches!(v, Cow::Owned(_)));
        assert!((v.df_hz() - 0.0625).abs() < 1e-9, "{}", v.df_hz());
    }
}
