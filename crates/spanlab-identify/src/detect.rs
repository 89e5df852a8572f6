//! The split detector.

use serde::{Deserialize, Serialize};

use crate::analysis::{AnalysisConfig, ChannelAnalysis, Spectra};
use crate::trace::{Trace, trace_contrast_db};
use spanlab_signal::{
    Detrend, PeakOptions, RidgeOptions, SignalError, Spectrogram, Spectrum, Window, find_peaks,
    to_db, track_ridges,
};

/// Errors of the identification step.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    /// The spectral analysis failed (too short, non-finite, …).
    #[error("channel `{channel}`: {source}")]
    Signal {
        /// Channel name.
        channel: String,
        /// Cause.
        source: SignalError,
    },
    /// A feature window is too short.
    #[error(
        "window of {window_s} s: give at least {} s",
        crate::features::MIN_FEATURE_WINDOW_S
    )]
    Window {
        /// Channel name.
        channel: String,
        /// The window asked for, s.
        window_s: f64,
    },
    /// A parameter is out of range.
    #[error("invalid `{name}` = {value}: {reason}")]
    Invalid {
        /// Parameter.
        name: &'static str,
        /// Value.
        value: f64,
        /// Allowed range.
        reason: &'static str,
    },
}

/// Detector settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IdentifyConfig {
    /// The bare span's expected fundamental f_s in Hz.
    pub f0_hz: f64,
    /// Search band, as multiples of f_s.
    pub band_low: f64,
    /// Upper end of the search band, as a multiple of f_s.
    pub band_high: f64,
    /// An upper branch must lie above (1 + this) f_s.
    pub upper_margin: f64,
    /// Minimum peak prominence in dB.
    pub min_prominence_db: f64,
    /// Trough depth (dB below the weaker branch) at which the score's depth term is 1/2.
    pub trough_mid_db: f64,
    /// Upper-branch level (dB relative to the strongest peak in the band) at which the
    /// score's strength term is 1/2.
    pub strength_mid_db: f64,
    /// Upper-branch height above the noise floor (the median PSD over the band, dB) at which
    /// the score's signal-to-noise term is 1/2.
    pub snr_mid_db: f64,
    /// Length in seconds of the record's free-vibration tail (the mass has left): there a
    /// bare span rings at f_s itself while a TMD-equipped one rings at its split pair.
    /// 0 turns the tail test off (records that end with the mass still on the span).
    pub tail_s: f64,
    /// Relative offset |f_tail − f_s| / f_s of the tail's dominant frequency at which the
    /// tail test's score is 1/2 (width 0.015).
    pub tail_offset_mid: f64,
}

impl Default for IdentifyConfig {
    fn default() -> Self {
        Self {
            f0_hz: 9.79,
            band_low: 0.5,
            band_high: 2.2,
            upper_margin: 0.03,
            min_prominence_db: 6.0,
            trough_mid_db: 9.0,
            strength_mid_db: -60.0,
            snr_mid_db: 6.0,
            tail_s: 2.5,
            tail_offset_mid: 0.07,
        }
    }
}

/// The split found in one channel (fields None when no pair straddles f_s).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Split {
    /// The decision: score ≥ 0.5.
    pub tmd_present: bool,
    /// Score in [0, 1], the larger of two tests, each a confidence that the fundamental is
    /// split. The PSD test (`psd_score`) is the product of three logistic terms: of the
    /// trough depth D between the branches (dB below the weaker branch; 1/2 at
    /// `trough_mid_db`, width 2 dB), of the upper branch's level R relative to the strongest
    /// peak (1/2 at `strength_mid_db`, width 3 dB) and of its height S above the noise floor
    /// (1/2 at `snr_mid_db`, width 2 dB); it is 0 when no pair straddles f_s. The tail test
    /// (`tail_score`) is the product of a logistic term of the tail's dominant-frequency
    /// offset from f_s (1/2 at `tail_offset_mid`) and one of that peak's height above the
    /// tail's noise floor (1/2 at 6 dB, width 2 dB). With the model's frozen-time trace, the
    /// trace test (`trace_score`) joins them: the score is the largest of the three.
    pub score: f64,
    /// The PSD test's score.
    pub psd_score: f64,
    /// The tail test's score (0 when the tail test is off or the tail is silent).
    pub tail_score: f64,
    /// Dominant frequency in the free-vibration tail, in Hz.
    pub f_tail_hz: Option<f64>,
    /// The trace test's score, σ(C/2) with C the spectrogram's contrast (dB) between the
    /// model's TMD pair and its bare fundamental over the crossing ([`trace_contrast_db`]);
    /// None without a trace.
    pub trace_score: Option<f64>,
    /// Lower branch f₋ in Hz.
    pub f_low_hz: Option<f64>,
    /// Upper branch f₊ in Hz.
    pub f_high_hz: Option<f64>,
    /// Trough depth D in dB.
    pub trough_depth_db: Option<f64>,
    /// Upper-branch level R in dB relative to the strongest peak.
    pub upper_level_db: Option<f64>,
    /// Upper-branch height S in dB above the band's median PSD (the noise floor).
    pub upper_snr_db: Option<f64>,
    /// Estimated TMD frequency f₋ f₊ / f_s in Hz.
    pub f_tmd_est_hz: Option<f64>,
    /// Estimated modal mass ratio μ_m.
    pub mass_ratio_est: Option<f64>,
    /// Where the pair used for the inversion comes from: `tail` (the free-vibration tail,
    /// where the frequencies are the free system's) or `record` (the whole record's PSD,
    /// whose peaks the mass on the span pulls down). None without a pair.
    pub inversion_source: Option<&'static str>,
}

/// One channel's analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelResult {
    /// Channel name.
    pub name: String,
    /// Peaks in the search band, strongest first, in Hz.
    pub peaks_hz: Vec<f64>,
    /// The split evidence.
    pub split: Split,
    /// Fraction of spectrogram frames (with a ridge in the band) that also carry a ridge
    /// above (1 + upper_margin) f_s: the split over time.
    pub upper_ridge_fraction: f64,
}

impl ChannelResult {
    /// The strongest `n` peaks, in Hz to two decimals, separated by `sep`.
    pub fn peaks_text(&self, n: usize, sep: &str) -> String {
        self.peaks_hz
            .iter()
            .take(n)
            .map(|p| format!("{p:.2}"))
            .collect::<Vec<_>>()
            .join(sep)
    }
}

/// A record's decision: the highest of its channels' scores (a TMD shows best where its
/// modes have the largest amplitude, which differs between stations).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordResult {
    /// Record score ≥ 0.5.
    pub tmd_present: bool,
    /// The highest channel score.
    pub score: f64,
    /// Per channel.
    pub channels: Vec<ChannelResult>,
    /// Whether the model's trace joined the channels' tests (their splits are then not the
    /// PSD evidence alone).
    #[serde(skip)]
    pub with_trace: bool,
    /// The settings the channels' tests used.
    #[serde(skip)]
    pub settings: IdentifyConfig,
}

impl Split {
    /// No evidence: score 0, every frequency unknown.
    fn none() -> Self {
        Self {
            tmd_present: false,
            score: 0.0,
            psd_score: 0.0,
            tail_score: 0.0,
            f_tail_hz: None,
            trace_score: None,
            f_low_hz: None,
            f_high_hz: None,
            trough_depth_db: None,
            upper_level_db: None,
            upper_snr_db: None,
            f_tmd_est_hz: None,
            mass_ratio_est: None,
            inversion_source: None,
        }
    }
}

/// The median of `values` over the bins of `freqs_hz` within [lo, hi] Hz: the noise floor.
fn median_in_band(freqs_hz: &[f64], values: &[f64], lo: f64, hi: f64) -> Option<f64> {
    let mut band: Vec<f64> = freqs_hz
        .iter()
        .zip(values)
        .filter(|(f, _)| **f >= lo && **f <= hi)
        .map(|(_, v)| *v)
        .collect();
    band.sort_by(f64::total_cmp);
    band.get(band.len() / 2).copied()
}

/// (f_t, μ_m) from a split pair and the bare frequency, by the two-DOF invariants.
pub fn invert_split(f_low_hz: f64, f_high_hz: f64, f0_hz: f64) -> (f64, f64) {
    let ft = f_low_hz * f_high_hz / f0_hz;
    let mu = (f_low_hz * f_low_hz + f_high_hz * f_high_hz - f0_hz * f0_hz) / (ft * ft) - 1.0;
    (ft, mu)
}

/// The logistic function 1 / (1 + e^−x): every score and probability of the detectors.
pub fn logistic(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// Analyses one channel sampled at `fs_hz` (its PSD and spectrogram by `analysis`);
/// `trace`, when given, is the model's frozen-time frequency trace on the record's clock.
pub fn identify_channel(
    name: &str,
    x: &[f64],
    fs_hz: f64,
    cfg: &IdentifyConfig,
    analysis: &AnalysisConfig,
    trace: Option<&Trace>,
) -> Result<ChannelResult, IdentifyError> {
    let sp = analysis
        .spectra(x, fs_hz)
        .map_err(|source| IdentifyError::Signal {
            channel: name.to_string(),
            source,
        })?;
    identify_spectra(&ChannelSpectra::new(name, x, fs_hz, &sp), cfg, trace)
}

/// A channel with its spectra already computed (by [`AnalysisConfig`]).
#[derive(Debug, Clone, Copy)]
pub struct ChannelSpectra<'a> {
    /// Channel name.
    pub name: &'a str,
    /// Samples in m/s².
    pub x: &'a [f64],
    /// Sampling rate in Hz.
    pub fs_hz: f64,
    /// Its Welch PSD.
    pub psd: &'a Spectrum,
    /// Its spectrogram (None when the record is shorter than one window).
    pub spectrogram: Option<&'a Spectrogram>,
    /// The spectrogram's window length in seconds.
    pub window_s: f64,
}

impl<'a> ChannelSpectra<'a> {
    /// A channel with its [`Spectra`].
    pub fn new(name: &'a str, x: &'a [f64], fs_hz: f64, sp: &'a Spectra) -> Self {
        Self {
            name,
            x,
            fs_hz,
            psd: &sp.psd,
            spectrogram: sp.spectrogram.as_ref(),
            window_s: sp.window_s,
        }
    }
}

/// The split evidence of one channel from its spectra.
pub fn identify_spectra(
    c: &ChannelSpectra<'_>,
    cfg: &IdentifyConfig,
    trace: Option<&Trace>,
) -> Result<ChannelResult, IdentifyError> {
    let (name, x, fs_hz, psd) = (c.name, c.x, c.fs_hz, c.psd);
    if !(cfg.f0_hz.is_finite() && cfg.f0_hz > 0.0 && cfg.f0_hz * cfg.band_high < fs_hz / 2.0) {
        return Err(IdentifyError::Invalid {
            name: "f0_hz",
            value: cfg.f0_hz,
            reason: "must be > 0 with band_high·f0 below the Nyquist frequency",
        });
    }
    let f0 = cfg.f0_hz;
    let opts = PeakOptions {
        f_min_hz: cfg.band_low * f0,
        f_max_hz: cfg.band_high * f0,
        min_prominence_db: cfg.min_prominence_db,
        max_peaks: 8,
    };
    let peaks = find_peaks(&psd.freqs_hz, &psd.values, &opts);
    let upper_edge = (1.0 + cfg.upper_margin) * f0;
    let strongest = peaks.first().map(|p| p.value);
    let high = peaks.iter().find(|p| p.freq_hz > upper_edge);
    let low = peaks
        .iter()
        .find(|p| p.freq_hz <= f0 * (1.0 + 0.5 * cfg.upper_margin));
    let mut split = Split::none();
    if let (Some(hi), Some(lo), Some(top)) = (high, low, strongest) {
        let trough = psd
            .freqs_hz
            .iter()
            .zip(&psd.values)
            .filter(|(f, _)| **f > lo.freq_hz && **f < hi.freq_hz)
            .map(|(_, v)| *v)
            .fold(f64::INFINITY, f64::min);
        let depth = to_db(lo.value.min(hi.value)) - to_db(trough);
        let level = to_db(hi.value) - to_db(top);
        let floor = median_in_band(&psd.freqs_hz, &psd.values, opts.f_min_hz, opts.f_max_hz)
            .unwrap_or(f64::NAN);
        let snr = to_db(hi.value) - to_db(floor);
        let score = logistic((depth - cfg.trough_mid_db) / 2.0)
            * logistic((level - cfg.strength_mid_db) / 3.0)
            * logistic((snr - cfg.snr_mid_db) / 2.0);
        let (ft, mu) = invert_split(lo.freq_hz, hi.freq_hz, f0);
        split = Split {
            tmd_present: score >= 0.5,
            score,
            psd_score: score,
            f_low_hz: Some(lo.freq_hz),
            f_high_hz: Some(hi.freq_hz),
            trough_depth_db: Some(depth),
            upper_level_db: Some(level),
            upper_snr_db: Some(snr),
            f_tmd_est_hz: Some(ft),
            mass_ratio_est: Some(mu),
            inversion_source: Some("record"),
            ..Split::none()
        };
    }
    let (upper_ridge_fraction, tail, contrast) = match c.spectrogram {
        Some(s) => spectrogram_evidence(
            s,
            x.len() as f64 / fs_hz,
            c.window_s,
            cfg,
            upper_edge,
            trace,
        ),
        None => (0.0, None, None),
    };
    if let Some((f_tail, tail_snr)) = tail {
        let offset = (f_tail - f0).abs() / f0;
        let tail_score =
            logistic((offset - cfg.tail_offset_mid) / 0.015) * logistic((tail_snr - 6.0) / 2.0);
        split.f_tail_hz = Some(f_tail);
        split.tail_score = tail_score;
        split.score = split.psd_score.max(tail_score);
        split.tmd_present = split.score >= 0.5;
        if split.f_low_hz.is_none() && tail_score >= 0.5 && f_tail < f0 {
            split.f_low_hz = Some(f_tail);
        }
    }
    if let Some(c) = contrast {
        let t = logistic(c / 2.0);
        split.trace_score = Some(t);
        split.score = split.score.max(t);
        split.tmd_present = split.score >= 0.5;
    }
    if split.tmd_present
        && let Some((lo, hi)) = tail_pair(x, fs_hz, cfg)
    {
        let (ft, mu) = invert_split(lo, hi, f0);
        split.f_low_hz = Some(lo);
        split.f_high_hz = Some(hi);
        split.f_tmd_est_hz = Some(ft);
        split.mass_ratio_est = Some(mu);
        split.inversion_source = Some("tail");
    }
    Ok(ChannelResult {
        name: name.to_string(),
        peaks_hz: peaks.iter().map(|p| p.freq_hz).collect(),
        split,
        upper_ridge_fraction,
    })
}

/// The split pair in the free-vibration tail: the strongest peaks below and above f_s of the
/// tail's periodogram (Hann, zero-padded 8×), each at least 6 dB above the tail's median level
/// in the band and 6 dB prominent. None when the tail is off, too short or lacks either branch.
fn tail_pair(x: &[f64], fs_hz: f64, cfg: &IdentifyConfig) -> Option<(f64, f64)> {
    let m = (cfg.tail_s * fs_hz).round() as usize;
    if cfg.tail_s <= 0.0 || m < 16 || m > x.len() {
        return None;
    }
    let tail = &x[x.len() - m..];
    let nfft = (8 * m).next_power_of_two();
    let p =
        spanlab_signal::periodogram(tail, fs_hz, Window::Hann, Detrend::Mean, Some(nfft)).ok()?;
    let (lo_f, hi_f) = (cfg.band_low * cfg.f0_hz, cfg.band_high * cfg.f0_hz);
    let peaks = find_peaks(
        &p.freqs_hz,
        &p.values,
        &PeakOptions {
            f_min_hz: lo_f,
            f_max_hz: hi_f,
            min_prominence_db: 6.0,
            max_peaks: 8,
        },
    );
    let floor = to_db(median_in_band(&p.freqs_hz, &p.values, lo_f, hi_f)?);
    let strong = |v: f64| to_db(v) - floor >= 6.0;
    let f0 = cfg.f0_hz;
    let lo = peaks
        .iter()
        .find(|q| q.freq_hz < f0 * (1.0 + 0.5 * cfg.upper_margin) && strong(q.value))?;
    let hi = peaks
        .iter()
        .find(|q| q.freq_hz > f0 * (1.0 + cfg.upper_margin) && strong(q.value))?;
    Some((lo.freq_hz, hi.freq_hz))
}

/// From the spectrogram (the paper's settings): the fraction of frames with a ridge in the
/// band that also hold one above `upper_edge`, and the free-vibration tail's dominant
/// frequency with its height in dB above the tail's median level in the band.
type Evidence = (f64, Option<(f64, f64)>, Option<f64>);

fn spectrogram_evidence(
    s: &Spectrogram,
    duration_s: f64,
    window_s: f64,
    cfg: &IdentifyConfig,
    upper_edge: f64,
    trace: Option<&Trace>,
) -> Evidence {
    let band = (cfg.band_low * cfg.f0_hz, cfg.band_high * cfg.f0_hz);
    let contrast = trace.and_then(|t| trace_contrast_db(s, t, band));
    let tail = tail_peak(s, duration_s, window_s, cfg);
    let ridges = track_ridges(
        s,
        &RidgeOptions {
            peaks: PeakOptions {
                f_min_hz: cfg.band_low * cfg.f0_hz,
                f_max_hz: cfg.band_high * cfg.f0_hz,
                min_prominence_db: cfg.min_prominence_db,
                max_peaks: 4,
            },
            ..RidgeOptions::default()
        },
    );
    let frames = s.times_s.len();
    let mut any = vec![false; frames];
    let mut upper = vec![false; frames];
    for r in &ridges {
        for (t, f) in r.times_s.iter().zip(&r.freqs_hz) {
            let k = s.times_s.partition_point(|v| v < t);
            if k < frames {
                any[k] = true;
                if *f > upper_edge {
                    upper[k] = true;
                }
            }
        }
    }
    let n_any = any.iter().filter(|v| **v).count();
    let n_up = upper.iter().zip(&any).filter(|(u, a)| **u && **a).count();
    let fraction = if n_any == 0 {
        0.0
    } else {
        n_up as f64 / n_any as f64
    };
    (fraction, tail, contrast)
}

/// The mean PSD of the frames lying wholly in the last `cfg.tail_s` seconds: its strongest
/// peak in the band and that peak's height above the band's median level (dB).
fn tail_peak(
    s: &spanlab_signal::Spectrogram,
    duration_s: f64,
    window_s: f64,
    cfg: &IdentifyConfig,
) -> Option<(f64, f64)> {
    if cfg.tail_s <= 0.0 {
        return None;
    }
    let start = duration_s - cfg.tail_s + window_s / 2.0;
    let bins = s.bins();
    let mut mean = vec![0.0; bins];
    let mut count = 0usize;
    for (k, t) in s.times_s.iter().enumerate() {
        if *t >= start {
            for (m, p) in mean.iter_mut().zip(s.frame(k)) {
                *m += p;
            }
            count += 1;
        }
    }
    if count == 0 {
        return None;
    }
    mean.iter_mut().for_each(|m| *m /= count as f64);
    let (lo, hi) = (cfg.band_low * cfg.f0_hz, cfg.band_high * cfg.f0_hz);
    let peak = find_peaks(
        &s.freqs_hz,
        &mean,
        &PeakOptions {
            f_min_hz: lo,
            f_max_hz: hi,
            min_prominence_db: 3.0,
            max_peaks: 1,
        },
    )
    .into_iter()
    .next()?;
    let floor = median_in_band(&s.freqs_hz, &mean, lo, hi)?;
    Some((peak.freq_hz, to_db(peak.value) - to_db(floor)))
}

/// Analyses every channel of a record; the record's score is the highest channel score.
pub fn identify_record(
    channels: &[(&str, &[f64])],
    fs_hz: f64,
    cfg: &IdentifyConfig,
    analysis: &AnalysisConfig,
    trace: Option<&Trace>,
) -> Result<RecordResult, IdentifyError> {
    let results = channels
        .iter()
        .map(|(n, x)| identify_channel(n, x, fs_hz, cfg, analysis, trace))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(RecordResult::of(results, cfg, trace.is_some()))
}

/// [`identify_record`] on channels already analysed (their PSDs and spectrograms reused).
pub fn identify_analysed(
    channels: &[&ChannelAnalysis],
    cfg: &IdentifyConfig,
    trace: Option<&Trace>,
) -> Result<RecordResult, IdentifyError> {
    let results = channels
        .iter()
        .map(|a| identify_spectra(&a.spectra(), cfg, trace))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(RecordResult::of(results, cfg, trace.is_some()))
}

impl RecordResult {
    /// The record's decision from its channels': the highest score.
    fn of(channels: Vec<ChannelResult>, settings: &IdentifyConfig, with_trace: bool) -> Self {
        let score = channels.iter().map(|c| c.split.score).fold(0.0, f64::max);
        Self {
            tmd_present: score >= 0.5,
            score,
            channels,
            with_trace,
            settings: settings.clone(),
        }
    }
}
