//! Feature rows for classifiers: one per (record, channel), and per window when asked.
//!
//! The columns, in this fixed order, with their units in the names (see [`COLUMNS`]):
//! identity and labels, the split features of the detector, the three strongest spectral
//! peaks with their PSD levels, band energies around the expected fundamental f0, RMS,
//! max |a|, Σa², spectral centroid, fundamental and free-decay damping. Every spectral
//! feature comes from the one PSD and spectrogram of [`AnalysisConfig`].

use serde::Serialize;
use spanlab_model::{Channel, Labels};
use spanlab_signal::{PeakOptions, Spectrum, energy, find_peaks};

use crate::analysis::{AnalysisConfig, ChannelAnalysis, Fundamental};
use crate::detect::{
    ChannelResult, ChannelSpectra, IdentifyConfig, IdentifyError, identify_spectra,
};

/// One feature row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeatureRow {
    /// Record identifier (file stem or case id).
    pub record: String,
    /// Channel name.
    pub channel: String,
    /// Station position in m, when known.
    pub station_m: Option<f64>,
    /// Start of the analysed window in s (None: the whole record).
    pub window_start_s: Option<f64>,
    /// Labels.
    pub labels: Labels,
    /// Expected bare fundamental f0 used for the split features, Hz.
    pub f0_hz: f64,
    /// Split score in [0, 1].
    pub split_score: f64,
    /// Split decision.
    pub tmd_detected: bool,
    /// Lower branch in Hz.
    pub f_low_hz: Option<f64>,
    /// Upper branch in Hz.
    pub f_high_hz: Option<f64>,
    /// Trough depth in dB.
    pub trough_depth_db: Option<f64>,
    /// Estimated TMD frequency in Hz.
    pub f_tmd_est_hz: Option<f64>,
    /// Estimated modal mass ratio.
    pub mass_ratio_est: Option<f64>,
    /// Three strongest peaks in [0.5, 2.2] f0: frequency in Hz and PSD in (m/s²)²/Hz.
    pub peaks: [(Option<f64>, Option<f64>); 3],
    /// Band energies in (m/s²)²: [0.5, 0.9) f0, [0.9, 1.1) f0, [1.1, 2.2) f0, [2.2 f0, fs/2].
    pub band_energies: [f64; 4],
    /// RMS in m/s².
    pub rms_m_per_s2: f64,
    /// Max |a| in m/s².
    pub max_abs_m_per_s2: f64,
    /// Σa² in (m/s²)².
    pub sum_sq_m2_per_s4: f64,
    /// Spectral centroid over (0, fs/2] in Hz.
    pub spectral_centroid_hz: f64,
    /// Lowest prominent peak in Hz.
    pub fundamental_hz: Option<f64>,
    /// Free-decay damping ratio at the fundamental.
    pub free_decay_damping_ratio: Option<f64>,
    /// r² of the free-decay envelope fit.
    pub free_decay_fit_r2: Option<f64>,
    /// Sampling rate in Hz.
    pub fs_hz: f64,
}

/// The schema of the channel-level table (in the Parquet metadata key `spanlab.schema`).
pub const CHANNEL_SCHEMA: &str = "spanlab.channel-features/2";

impl FeatureRow {
    /// `window` for a row of one window, `channel` for a whole channel.
    pub fn level(&self) -> &'static str {
        if self.window_start_s.is_some() {
            "window"
        } else {
            "channel"
        }
    }
}

/// The columns of a feature table, in order (the Parquet/CSV schema; documented in the README).
pub const COLUMNS: [&str; 38] = [
    "record",
    "channel",
    "level",
    "station_m",
    "window_start_s",
    "tmd_present",
    "mass_kg",
    "speed_m_per_s",
    "tmd_mass_kg",
    "tmd_frequency_hz",
    "tmd_damping_ratio",
    "roughness_rms_m",
    "f0_hz",
    "split_score",
    "tmd_detected",
    "f_low_hz",
    "f_high_hz",
    "trough_depth_db",
    "f_tmd_est_hz",
    "mass_ratio_est",
    "peak1_hz",
    "peak1_psd_m2_per_s4_per_hz",
    "peak2_hz",
    "peak2_psd_m2_per_s4_per_hz",
    "peak3_hz",
    "peak3_psd_m2_per_s4_per_hz",
    "band_below_f0_m2_per_s4",
    "band_at_f0_m2_per_s4",
    "band_above_f0_m2_per_s4",
    "band_high_m2_per_s4",
    "rms_m_per_s2",
    "max_abs_m_per_s2",
    "sum_sq_m2_per_s4",
    "spectral_centroid_hz",
    "fundamental_hz",
    "free_decay_damping_ratio",
    "free_decay_fit_r2",
    "fs_hz",
];

/// Features of one channel of record `record` (its whole length).
pub fn channel_features(
    record: &str,
    channel: &Channel,
    fs_hz: f64,
    labels: &Labels,
    cfg: &IdentifyConfig,
    analysis: &AnalysisConfig,
) -> Result<FeatureRow, IdentifyError> {
    let x = &channel.samples;
    let err = |source| IdentifyError::Signal {
        channel: channel.name.clone(),
        source,
    };
    let sp = analysis.spectra(x, fs_hz).map_err(err)?;
    let id = identify_spectra(
        &ChannelSpectra::new(&channel.name, x, fs_hz, &sp),
        cfg,
        None,
    )?;
    let resolution_hz = analysis.resolution_hz(fs_hz, x.len());
    let fundamental = Fundamental::of(x, fs_hz, &sp.psd, resolution_hz).map_err(err)?;
    Ok(row(
        record,
        channel,
        fs_hz,
        labels,
        cfg,
        &sp.psd,
        &fundamental,
        &id,
    ))
}

/// [`channel_features`] of a channel already analysed (`analysis`: its spectra and
/// fundamental), with its split evidence `split` when the identification computed it with
/// `cfg` and no trace (else computed here).
pub fn analysed_channel_features(
    record: &str,
    channel: &Channel,
    analysis: &ChannelAnalysis,
    split: Option<&ChannelResult>,
    labels: &Labels,
    cfg: &IdentifyConfig,
) -> Result<FeatureRow, IdentifyError> {
    let fresh;
    let id = match split {
        Some(r) => r,
        None => {
            fresh = identify_spectra(&analysis.spectra(), cfg, None)?;
            &fresh
        }
    };
    Ok(row(
        record,
        channel,
        analysis.fs_hz,
        labels,
        cfg,
        &analysis.psd,
        &analysis.fundamental,
        id,
    ))
}

/// The row from a channel's PSD, fundamental and split evidence.
#[allow(clippy::too_many_arguments)]
fn row(
    record: &str,
    channel: &Channel,
    fs: f64,
    labels: &Labels,
    cfg: &IdentifyConfig,
    psd: &Spectrum,
    fundamental: &Fundamental,
    id: &ChannelResult,
) -> FeatureRow {
    let x = &channel.samples;
    let f0 = cfg.f0_hz;
    let top = find_peaks(
        &psd.freqs_hz,
        &psd.values,
        &PeakOptions {
            f_min_hz: 0.5 * f0,
            f_max_hz: 2.2 * f0,
            min_prominence_db: 3.0,
            max_peaks: 3,
        },
    );
    let mut peaks = [(None, None); 3];
    for (slot, p) in peaks.iter_mut().zip(&top) {
        *slot = (Some(p.freq_hz), Some(p.value));
    }
    let nyq = fs / 2.0;
    let band = |lo: f64, hi: f64| energy::band_power(psd, lo, hi);
    let band_energies = [
        band(0.5 * f0, 0.9 * f0),
        band(0.9 * f0, 1.1 * f0),
        band(1.1 * f0, 2.2 * f0),
        band(2.2 * f0, nyq),
    ];
    let decay = fundamental.free_decay;
    let s = &id.split;
    FeatureRow {
        record: record.to_string(),
        channel: channel.name.clone(),
        station_m: channel.position_m,
        window_start_s: None,
        labels: labels.clone(),
        f0_hz: f0,
        split_score: s.score,
        tmd_detected: s.tmd_present,
        f_low_hz: s.f_low_hz,
        f_high_hz: s.f_high_hz,
        trough_depth_db: s.trough_depth_db,
        f_tmd_est_hz: s.f_tmd_est_hz,
        mass_ratio_est: s.mass_ratio_est,
        peaks,
        band_energies,
        rms_m_per_s2: energy::rms(x),
        max_abs_m_per_s2: energy::max_abs(x),
        sum_sq_m2_per_s4: energy::sum_sq(x),
        spectral_centroid_hz: energy::spectral_centroid(psd, 0.0, nyq),
        fundamental_hz: fundamental.frequency_hz,
        free_decay_damping_ratio: decay.map(|d| d.damping_ratio),
        free_decay_fit_r2: decay.map(|d| d.r_squared),
        fs_hz: fs,
    }
}

/// The shortest feature window, s: the split features need 4 s of record.
pub const MIN_FEATURE_WINDOW_S: f64 = 4.0;

/// Features of consecutive windows of `window_s` seconds (hop: half a window), each row with
/// its `window_start_s`. Windows shorter than [`MIN_FEATURE_WINDOW_S`] are refused.
pub fn windowed_features(
    record: &str,
    channel: &Channel,
    fs_hz: f64,
    labels: &Labels,
    cfg: &IdentifyConfig,
    analysis: &AnalysisConfig,
    window_s: f64,
) -> Result<Vec<FeatureRow>, IdentifyError> {
    if !(window_s.is_finite() && window_s >= MIN_FEATURE_WINDOW_S) {
        return Err(IdentifyError::Window {
            channel: channel.name.clone(),
            window_s,
        });
    }
    let m = (window_s * fs_hz).round() as usize;
    let hop = (m / 2).max(1);
    // Windows see no free-vibration tail of their own.
    let cfg = IdentifyConfig {
        tail_s: 0.0,
        ..cfg.clone()
    };
    let mut rows = Vec::new();
    let mut start = 0;
    while start + m <= channel.samples.len() {
        let part = Channel {
            samples: channel.samples[start..start + m].to_vec(),
            ..channel.clone()
        };
        let mut row = channel_features(record, &part, fs_hz, labels, &cfg, analysis)?;
        row.window_start_s = Some(start as f64 / fs_hz);
        rows.push(row);
        start += hop;
    }
    Ok(rows)
}
