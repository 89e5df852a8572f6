//! Spectral views of one channel: its spectrogram as a colour-mapped image with time and
//! frequency axes marked, the detected ridges and the model's frequency trace drawn over it,
//! a time cursor, and its PSD as a bar chart against frequency.
//!
//! The spectrogram image has one column per STFT frame (time increasing to the right) and
//! one row per frequency bin (frequency increasing upwards, 0 Hz at the bottom row); its
//! colour is 10·log₁₀ of the PSD relative to the image's peak, over 60 dB (viridis: dark is
//! 60 dB or more below the peak, yellow the peak). The PSD bar chart shows
//! 10·log₁₀(P / P_peak) + 80 dB per Welch bin (0 is 80 dB below the channel's peak), against
//! frequency in Hz.

use rerun::{BarChart, Color, Image, LineStrips2D, RecordingStream, TextDocument, TimeColumn};
use spanlab_identify::ChannelAnalysis;

use crate::plot2d::{log_ticks, tick_step};
use crate::{RerunError, TIMELINE, palette};

/// Dynamic range of the spectrogram colours in dB.
pub const SPECTROGRAM_RANGE_DB: f64 = 60.0;
/// Floor of the PSD bars in dB below the channel's peak.
pub const PSD_FLOOR_DB: f64 = 80.0;

/// A frequency over time: a detected ridge or a model trace.
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyTrack {
    /// Name shown in the legend, e.g. `ridge 1` or `model f₋ (with TMD)`.
    pub name: String,
    /// Times in seconds from the record's start.
    pub times_s: Vec<f64>,
    /// Frequencies in Hz.
    pub freqs_hz: Vec<f64>,
}

/// The model's frozen-time trace as tracks: the bare span's fundamental and, when the
/// scenario carries a TMD, the pair it splits into.
pub fn model_tracks(trace: &spanlab_identify::Trace, with_tmd: bool) -> Vec<FrequencyTrack> {
    let mut out = vec![FrequencyTrack {
        name: "model f1, bare span".into(),
        times_s: trace.times_s.clone(),
        freqs_hz: trace.bare_hz.clone(),
    }];
    if with_tmd {
        out.push(FrequencyTrack {
            name: "model f-, with TMD".into(),
            times_s: trace.times_s.clone(),
            freqs_hz: trace.tmd_pair_hz.iter().map(|p| p.0).collect(),
        });
        out.push(FrequencyTrack {
            name: "model f+, with TMD".into(),
            times_s: trace.times_s.clone(),
            freqs_hz: trace.tmd_pair_hz.iter().map(|p| p.1).collect(),
        });
    }
    out
}

/// Maps a spectrogram's (time, frequency) to image pixel coordinates.
#[derive(Debug, Clone, Copy)]
struct PixelMap {
    t0_s: f64,
    hop_s: f64,
    df_hz: f64,
    rows: usize,
    /// Image rows per frequency bin (bins are repeated so the image is about twice as wide
    /// as tall).
    stretch: usize,
}

impl PixelMap {
    fn x(&self, t_s: f64) -> f32 {
        ((t_s - self.t0_s) / self.hop_s + 0.5) as f32
    }
    fn y(&self, f_hz: f64) -> f32 {
        ((self.rows as f64 - 0.5 - f_hz / self.df_hz) * self.stretch as f64) as f32
    }
    fn height(&self) -> f32 {
        (self.rows * self.stretch) as f32
    }
}

/// Logs the spectral views of `a` under `{prefix}/spectra/{name}` and its ridges and the
/// given model tracks under `{prefix}/frequencies/{name}`; `band_hz` is the shown band.
pub fn log_channel_spectra(
    rec: &RecordingStream,
    prefix: &str,
    a: &ChannelAnalysis,
    band_hz: (f64, f64),
    model: &[FrequencyTrack],
    color: Color,
) -> Result<(), RerunError> {
    let base = format!("{prefix}/spectra/{}", a.name);
    if let Some(map) = pixel_map(&a.spectrogram, band_hz.1) {
        log_spectrogram_image(rec, &base, &a.spectrogram, &map)?;
        log_spectrogram_axes(rec, &base, &a.name, &a.spectrogram, &map)?;
        log_spectrogram_overlays(rec, &base, a, model, &map)?;
    }
    log_psd_bars(rec, &base, &a.psd, band_hz, color)?;
    let fbase = format!("{prefix}/frequencies/{}", a.name);
    for (i, r) in a.ridges().iter().enumerate() {
        log_track(
            rec,
            &format!("{fbase}/ridge_{}", i + 1),
            &format!("{} ridge {}", a.name, i + 1),
            &r.times_s,
            &r.freqs_hz,
            color,
        )?;
    }
    Ok(())
}

/// The pixel layout of a spectrogram shown up to `f_top_hz`: one column per frame, the bins
/// up to the band's top repeated so that the image is about twice as wide as tall. None when
/// there is nothing to show.
fn pixel_map(s: &spanlab_signal::Spectrogram, f_top_hz: f64) -> Option<PixelMap> {
    let frames = s.times_s.len();
    let df = if s.freqs_hz.len() > 1 {
        s.freqs_hz[1] - s.freqs_hz[0]
    } else {
        1.0
    };
    let rows = s
        .freqs_hz
        .iter()
        .take_while(|f| **f <= f_top_hz + 1e-9)
        .count();
    if frames == 0 || rows == 0 {
        return None;
    }
    let hop = if frames > 1 {
        s.times_s[1] - s.times_s[0]
    } else {
        1.0
    };
    Some(PixelMap {
        t0_s: s.times_s[0],
        hop_s: hop,
        df_hz: df,
        rows,
        stretch: (frames / (2 * rows)).clamp(1, 16),
    })
}

/// The colour-mapped image: dB relative to the shown peak over [`SPECTROGRAM_RANGE_DB`].
fn log_spectrogram_image(
    rec: &RecordingStream,
    base: &str,
    s: &spanlab_signal::Spectrogram,
    map: &PixelMap,
) -> Result<(), RerunError> {
    let (frames, rows, stretch) = (s.times_s.len(), map.rows, map.stretch);
    let bins = s.bins();
    let db = |k: usize, j: usize| spanlab_signal::to_db(s.psd[k * bins + j]);
    let mut peak = f64::NEG_INFINITY;
    for k in 0..frames {
        for j in 0..rows {
            peak = peak.max(db(k, j));
        }
    }
    let height = rows * stretch;
    let mut rgb = vec![0u8; frames * height * 3];
    for r in 0..height {
        let j = rows - 1 - r / stretch;
        for k in 0..frames {
            let v =
                ((db(k, j) - peak + SPECTROGRAM_RANGE_DB) / SPECTROGRAM_RANGE_DB).clamp(0.0, 1.0);
            let c = colorous::VIRIDIS.eval_continuous(v);
            let i = 3 * (r * frames + k);
            rgb[i..i + 3].copy_from_slice(&[c.r, c.g, c.b]);
        }
    }
    rec.log_static(
        format!("{base}/spectrogram"),
        &Image::from_rgb24(rgb, [frames as u32, height as u32]),
    )?;
    Ok(())
}

/// The axes: a text document stating them, and labelled ticks outside the image.
fn log_spectrogram_axes(
    rec: &RecordingStream,
    base: &str,
    name: &str,
    s: &spanlab_signal::Spectrogram,
    map: &PixelMap,
) -> Result<(), RerunError> {
    let (frames, rows, stretch, hop, df) =
        (s.times_s.len(), map.rows, map.stretch, map.hop_s, map.df_hz);
    rec.log_static(
        format!("{base}/spectrogram/axes"),
        &TextDocument::from_markdown(format!(
            "**Spectrogram of `{name}`**: x = time, {hop:.4} s per column (STFT hop), first column at \
             t = {:.3} s; y = frequency, {df:.3} Hz per {stretch} rows, 0 Hz at the bottom, {:.1} Hz at the top. \
             Colour: 10·log₁₀ PSD relative to the peak over {SPECTROGRAM_RANGE_DB} dB (viridis). \
             Lines: detected ridges (white), the model's frozen-time trace (orange), the time cursor (magenta).",
            s.times_s[0],
            (rows - 1) as f64 * df
        )),
    )?;
    let t_end = s.times_s[frames - 1];
    let dt_tick = tick_step(t_end - s.times_s[0] + hop);
    let df_tick = tick_step((rows - 1) as f64 * df) * if stretch < 3 { 2.0 } else { 1.0 };
    let mut x_ticks = Vec::new();
    let mut t = 0.0;
    while t <= t_end + 1e-9 {
        if t >= s.times_s[0] - 0.5 * hop {
            x_ticks.push((map.x(t), format!("{t:.0} s")));
        }
        t += dt_tick;
    }
    let mut y_ticks = Vec::new();
    let mut f = 0.0;
    while f <= (rows - 1) as f64 * df + 1e-9 {
        y_ticks.push((map.y(f), format!("{f:.0} Hz")));
        f += df_tick;
    }
    log_ticks(
        rec,
        &format!("{base}/spectrogram/ticks"),
        (frames as f32, map.height()),
        &x_ticks,
        &y_ticks,
    )
}

/// The ridges and model tracks over the image, and the time cursor (one line per frame).
fn log_spectrogram_overlays(
    rec: &RecordingStream,
    base: &str,
    a: &ChannelAnalysis,
    model: &[FrequencyTrack],
    map: &PixelMap,
) -> Result<(), RerunError> {
    let s = &a.spectrogram;
    let top_hz = (map.rows - 1) as f64 * map.df_hz;
    let to_px = |ts: &[f64], fs: &[f64]| -> Vec<[f32; 2]> {
        ts.iter()
            .zip(fs)
            .filter(|(t, f)| {
                f.is_finite() && **f <= top_hz && **t >= s.times_s[0] - 0.5 * map.hop_s
            })
            .map(|(t, f)| [map.x(*t), map.y(*f)])
            .collect()
    };
    if !a.ridges().is_empty() {
        rec.log_static(
            format!("{base}/spectrogram/ridges"),
            &LineStrips2D::new(a.ridges().iter().map(|r| to_px(&r.times_s, &r.freqs_hz)))
                .with_colors([palette::RIDGE])
                .with_radii([0.6f32])
                .with_draw_order(2.0),
        )?;
    }
    if !model.is_empty() {
        rec.log_static(
            format!("{base}/spectrogram/model_trace"),
            &LineStrips2D::new(model.iter().map(|m| to_px(&m.times_s, &m.freqs_hz)))
                .with_colors([palette::MODEL])
                .with_radii([0.45f32])
                .with_draw_order(1.5),
        )?;
    }
    rec.log_static(
        format!("{base}/spectrogram/cursor"),
        &LineStrips2D::update_fields()
            .with_colors([palette::CURSOR])
            .with_radii([0.5f32])
            .with_draw_order(3.0),
    )?;
    rec.send_columns(
        format!("{base}/spectrogram/cursor"),
        [TimeColumn::new_duration_secs(
            TIMELINE,
            s.times_s.iter().copied(),
        )],
        LineStrips2D::update_fields()
            .with_strips(
                s.times_s
                    .iter()
                    .map(|t| vec![[map.x(*t), 0.0], [map.x(*t), map.height()]]),
            )
            .columns_of_unit_batches()?,
    )?;
    Ok(())
}

/// The PSD as bars of 10·log₁₀(P / P_peak) + [`PSD_FLOOR_DB`] against frequency.
fn log_psd_bars(
    rec: &RecordingStream,
    base: &str,
    psd: &spanlab_signal::Spectrum,
    band_hz: (f64, f64),
    color: Color,
) -> Result<(), RerunError> {
    let keep: Vec<usize> = (0..psd.freqs_hz.len())
        .filter(|&i| psd.freqs_hz[i] >= band_hz.0 && psd.freqs_hz[i] <= band_hz.1)
        .collect();
    if keep.is_empty() {
        return Ok(());
    }
    let p_peak = keep.iter().fold(0.0f64, |m, &i| m.max(psd.values[i]));
    let bars: Vec<f64> = keep
        .iter()
        .map(|&i| (spanlab_signal::to_db(psd.values[i] / p_peak) + PSD_FLOOR_DB).max(0.0))
        .collect();
    let freqs: Vec<f64> = keep.iter().map(|&i| psd.freqs_hz[i]).collect();
    rec.log_static(
        format!("{base}/psd"),
        &BarChart::new(bars)
            .with_abscissa(freqs)
            .with_widths(vec![psd.df_hz() as f32; keep.len()])
            .with_color(color),
    )?;
    Ok(())
}

/// Logs the model's tracks once per run under `{prefix}/frequencies/model/...`.
pub fn log_model_tracks(
    rec: &RecordingStream,
    prefix: &str,
    model: &[FrequencyTrack],
) -> Result<(), RerunError> {
    for (i, m) in model.iter().enumerate() {
        log_track(
            rec,
            &format!("{prefix}/frequencies/model/track_{}", i + 1),
            &m.name,
            &m.times_s,
            &m.freqs_hz,
            palette::MODEL,
        )?;
    }
    Ok(())
}

fn log_track(
    rec: &RecordingStream,
    path: &str,
    name: &str,
    times_s: &[f64],
    freqs_hz: &[f64],
    color: Color,
) -> Result<(), RerunError> {
    let (t, f): (Vec<f64>, Vec<f64>) = times_s
        .iter()
        .zip(freqs_hz)
        .filter(|(_, f)| f.is_finite())
        .map(|(t, f)| (*t, *f))
        .unzip();
    crate::series::log_scalars_at(rec, path, name, color, 2.0, t, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixels_put_zero_hz_on_the_bottom_row() {
        let m = PixelMap {
            t0_s: 0.5,
            hop_s: 0.0625,
            df_hz: 1.0,
            rows: 51,
            stretch: 2,
        };
        assert_eq!(m.y(0.0), 101.0);
        assert_eq!(m.y(50.0), 1.0);
        assert_eq!(m.height(), 102.0);
        assert_eq!(m.x(0.5), 0.5);
        assert_eq!(m.x(0.5625), 1.5);
    }
}
