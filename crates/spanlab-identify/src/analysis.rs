//! Per-channel spectral analysis shared by the recordings, the figures and the pipelines:
//! the PSD, the STFT spectrogram and its ridges of one acceleration channel.

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};
use spanlab_signal::{
    Average, Decay, Detrend, Length, PeakOptions, Ridge, RidgeOptions, SignalError, Spectrogram,
    SpectrogramConfig, Spectrum, Stft, WelchConfig, Window, free_decay_damping, lowest_peak_hz,
    track_ridges, welch,
};

/// Spectral-analysis settings (the `[analysis]` table of `workspace.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnalysisConfig {
    /// STFT window length in seconds (frequency resolution 1/window_s).
    pub window_s: f64,
    /// Overlap of consecutive STFT windows in seconds (< window_s).
    pub overlap_s: f64,
    /// Welch segment length of the PSD in seconds (records shorter than two segments use
    /// half their length).
    pub psd_segment_s: f64,
    /// Lower edge of the band shown and searched for ridges, in Hz.
    pub f_min_hz: f64,
    /// Upper edge of that band in Hz (clipped to 0.45 of the sampling rate).
    pub f_max_hz: f64,
    /// Minimum prominence of a ridge peak in dB.
    pub ridge_prominence_db: f64,
    /// Ridges kept per channel (the longest).
    pub max_ridges: usize,
    /// Most spectrogram frames per channel: a longer record's hop grows (in whole samples)
    /// so that its frames span it in at most this many (at the default 1,024 and hop
    /// 1/16 s, records up to 64 s keep the hop; a 600 s ambient record is seen every
    /// 0.59 s, its 1 s windows still overlapping).
    pub max_frames: usize,
}

impl Default for AnalysisConfig {
    fn default() -> Self {
        Self {
            window_s: 1.0,
            overlap_s: 0.9375,
            psd_segment_s: 4.0,
            f_min_hz: 1.0,
            f_max_hz: 50.0,
            ridge_prominence_db: 10.0,
            max_ridges: 3,
            max_frames: 1024,
        }
    }
}

impl AnalysisConfig {
    /// Checks the settings; the error names the field and the allowed range.
    pub fn validate(&self) -> Result<(), String> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("analysis.{name} = {v}: must be a positive number"))
            }
        };
        pos("window_s", self.window_s)?;
        pos("psd_segment_s", self.psd_segment_s)?;
        pos("f_max_hz", self.f_max_hz)?;
        if !(self.overlap_s.is_finite() && self.overlap_s >= 0.0 && self.overlap_s < self.window_s)
        {
            return Err(format!(
                "analysis.overlap_s = {}: must lie in [0, window_s = {}) s",
                self.overlap_s, self.window_s
            ));
        }
        if !(self.f_min_hz.is_finite() && self.f_min_hz >= 0.0 && self.f_min_hz < self.f_max_hz) {
            return Err(format!(
                "analysis.f_min_hz = {}: must lie in [0, f_max_hz = {}) Hz",
                self.f_min_hz, self.f_max_hz
            ));
        }
        if self.max_frames < 16 {
            return Err(format!(
                "analysis.max_frames = {}: must be at least 16 (the ridges need frames)",
                self.max_frames
            ));
        }
        if !self.ridge_prominence_db.is_finite() || self.ridge_prominence_db < 0.0 {
            return Err(format!(
                "analysis.ridge_prominence_db = {}: must be ≥ 0 dB",
                self.ridge_prominence_db
            ));
        }
        Ok(())
    }

    /// The band [f_min, f_max] in Hz for a record sampled at `fs_hz`.
    pub fn band_hz(&self, fs_hz: f64) -> (f64, f64) {
        (self.f_min_hz, self.f_max_hz.min(0.45 * fs_hz))
    }

    /// The one Welch set-up of spanlab's PSDs (the figures', the detector's, the features'):
    /// Hann segments of `psd_segment_s` (at most half the record's `n` samples), half
    /// overlapping, zero-padded to twice their length for the peaks' sub-bin interpolation,
    /// mean detrending and averaging.
    pub fn welch(&self, fs_hz: f64, n: usize) -> WelchConfig {
        let want = ((self.psd_segment_s * fs_hz).round() as usize).max(8);
        let nperseg = want.min(n / 2).max(8);
        WelchConfig {
            window: Window::Hann,
            nperseg,
            noverlap: Some(nperseg / 2),
            nfft: Some(2 * nperseg),
            detrend: Detrend::Mean,
            average: Average::Mean,
        }
    }

    /// The frequency resolution of [`AnalysisConfig::psd`] on `n` samples at `fs_hz`: 1/T
    /// of its segments, in Hz (twice its line spacing, the FFT being padded 2×).
    pub fn resolution_hz(&self, fs_hz: f64, n: usize) -> f64 {
        fs_hz / self.welch(fs_hz, n).nperseg as f64
    }

    /// The Welch PSD of `x` sampled at `fs_hz` with [`AnalysisConfig::welch`].
    pub fn psd(&self, x: &[f64], fs_hz: f64) -> Result<Spectrum, SignalError> {
        welch(x, fs_hz, &self.welch(fs_hz, x.len()))
    }

    /// The PSD and the spectrogram of `x` (the spectrogram None when the record is shorter
    /// than one window).
    pub fn spectra(&self, x: &[f64], fs_hz: f64) -> Result<Spectra, SignalError> {
        let psd = self.psd(x, fs_hz)?;
        let mut stft = Stft::new(&self.spectrogram(fs_hz, x.len()), fs_hz)?;
        let spectrogram = if x.len() < stft.nperseg() {
            None
        } else {
            Some(stft.spectrogram(x)?)
        };
        Ok(Spectra {
            psd,
            spectrogram,
            window_s: stft.nperseg() as f64 / fs_hz,
        })
    }

    /// The STFT settings for a record of `n` samples at `fs_hz`: Hann windows of `window_s`
    /// overlapping by `overlap_s`, or by less when that would make more than `max_frames`
    /// frames (the hop the smallest whole number of samples that does not, and never more
    /// than the window: no sample is left out).
    pub fn spectrogram(&self, fs_hz: f64, n: usize) -> SpectrogramConfig {
        let nperseg = Length::Seconds(self.window_s).samples(fs_hz);
        let hop = nperseg.saturating_sub(Length::Seconds(self.overlap_s).samples(fs_hz));
        let frames = |hop: usize| {
            if n < nperseg || hop == 0 {
                1
            } else {
                (n - nperseg) / hop + 1
            }
        };
        let overlap = if hop > 0 && frames(hop) > self.max_frames {
            let wide = (n - nperseg).div_ceil(self.max_frames - 1).max(hop);
            Length::Samples(nperseg.saturating_sub(wide))
        } else {
            Length::Seconds(self.overlap_s)
        };
        SpectrogramConfig {
            segment: Length::Seconds(self.window_s),
            overlap,
            ..SpectrogramConfig::default()
        }
    }

    /// The ridge-tracking settings: peaks in the band of at least `ridge_prominence_db`,
    /// linked across frames within 1.5 Hz, kept when they last 16 frames.
    pub fn ridge_options(&self, fs_hz: f64) -> RidgeOptions {
        let (f_lo, f_hi) = self.band_hz(fs_hz);
        RidgeOptions {
            peaks: PeakOptions {
                f_min_hz: f_lo,
                f_max_hz: f_hi,
                min_prominence_db: self.ridge_prominence_db,
                max_peaks: self.max_ridges.max(1),
            },
            max_jump_hz: 1.5,
            min_frames: 16,
            ..RidgeOptions::default()
        }
    }
}

/// A channel's PSD and spectrogram, from [`AnalysisConfig::spectra`].
#[derive(Debug, Clone)]
pub struct Spectra {
    /// The Welch PSD.
    pub psd: Spectrum,
    /// The spectrogram (None when the record is shorter than one window).
    pub spectrogram: Option<Spectrogram>,
    /// The spectrogram's window length in seconds.
    pub window_s: f64,
}

/// A channel's fundamental and the damping of its free decay.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fundamental {
    /// The lowest 10 dB prominent PSD peak between 1 Hz and min(100 Hz, 0.4 f_s), within
    /// 40 dB of the strongest, Hz.
    pub frequency_hz: Option<f64>,
    /// The damping of its free decay (envelope of the record band-passed to ±10 %).
    pub free_decay: Option<Decay>,
}

impl Fundamental {
    /// From a record `x` sampled at `fs_hz` and its PSD, whose window resolves
    /// `resolution_hz` (1/T of its segments).
    pub fn of(
        x: &[f64],
        fs_hz: f64,
        psd: &Spectrum,
        resolution_hz: f64,
    ) -> Result<Self, SignalError> {
        let f1 = lowest_peak_hz(psd, 1.0, (0.4 * fs_hz).min(100.0), 10.0, resolution_hz);
        let free_decay = match f1 {
            Some(f) => free_decay_damping(x, fs_hz, f, 0.1)?,
            None => None,
        };
        Ok(Self {
            frequency_hz: f1,
            free_decay,
        })
    }
}

/// The ridge tracking of one channel: its settings, and the tracks once asked for.
#[derive(Debug, Clone)]
struct RidgeTracks {
    options: RidgeOptions,
    keep: usize,
    tracks: OnceLock<Vec<Ridge>>,
}

/// One analysed channel.
#[derive(Debug, Clone)]
pub struct ChannelAnalysis {
    /// Channel name (a station or TMD name).
    pub name: String,
    /// Sampling rate in Hz.
    pub fs_hz: f64,
    /// Acceleration samples in m/s², from t = 0.
    pub samples: Vec<f64>,
    /// One-sided Welch PSD ([`AnalysisConfig::welch`]) in (m/s²)²/Hz.
    pub psd: Spectrum,
    /// STFT spectrogram in (m/s²)²/Hz.
    pub spectrogram: Spectrogram,
    /// The ridge tracking of [`ChannelAnalysis::ridges`], run on first use (the feature
    /// rows and the detectors do not need it; the views and the reports do).
    ridges: RidgeTracks,
    /// The fundamental and its free-decay damping.
    pub fundamental: Fundamental,
    /// The spectrogram's window length in seconds.
    pub window_s: f64,
}

impl ChannelAnalysis {
    /// Analyses `samples` (m/s², sampled at `fs_hz`) with `cfg`.
    pub fn compute(
        name: &str,
        samples: &[f64],
        fs_hz: f64,
        cfg: &AnalysisConfig,
    ) -> Result<Self, SignalError> {
        let psd = cfg.psd(samples, fs_hz)?;
        let mut stft = Stft::new(&cfg.spectrogram(fs_hz, samples.len()), fs_hz)?;
        let window_s = stft.nperseg() as f64 / fs_hz;
        let spectrogram = stft.spectrogram(samples)?;
        let ridges = RidgeTracks {
            options: cfg.ridge_options(fs_hz),
            keep: cfg.max_ridges,
            tracks: OnceLock::new(),
        };
        let resolution_hz = cfg.resolution_hz(fs_hz, samples.len());
        let fundamental = Fundamental::of(samples, fs_hz, &psd, resolution_hz)?;
        Ok(Self {
            name: name.to_string(),
            fs_hz,
            samples: samples.to_vec(),
            psd,
            spectrogram,
            ridges,
            fundamental,
            window_s,
        })
    }

    /// The longest ridges (peak tracks) of the spectrogram within the band
    /// ([`AnalysisConfig::ridge_options`]), at most [`AnalysisConfig::max_ridges`],
    /// longest first. Tracked on the first call, then kept.
    pub fn ridges(&self) -> &[Ridge] {
        self.ridges.tracks.get_or_init(|| {
            let mut ridges = track_ridges(&self.spectrogram, &self.ridges.options);
            ridges.sort_by_key(|r| std::cmp::Reverse(r.times_s.len()));
            ridges.truncate(self.ridges.keep);
            ridges
        })
    }

    /// The channel with its spectra, for the split evidence.
    pub fn spectra(&self) -> crate::detect::ChannelSpectra<'_> {
        crate::detect::ChannelSpectra {
            name: &self.name,
            x: &self.samples,
            fs_hz: self.fs_hz,
            psd: &self.psd,
            spectrogram: Some(&self.spectrogram),
            window_s: self.window_s,
        }
    }

    /// Duration of the record in seconds.
    pub fn duration_s(&self) -> f64 {
        self.samples.len() as f64 / self.fs_hz
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sine_gives_one_ridge_at_its_frequency_and_a_psd_peak_there() {
        let fs = 128.0;
        let x: Vec<f64> = (0..(30.0 * fs) as usize)
            .map(|k| (2.0 * std::f64::consts::PI * 12.25 * k as f64 / fs).sin())
            .collect();
        let a = ChannelAnalysis::compute("s", &x, fs, &AnalysisConfig::default()).expect("ok");
        let (k, _) = a
            .psd
            .values
            .iter()
            .enumerate()
            .fold((0, 0.0), |m, (k, v)| if *v > m.1 { (k, *v) } else { m });
        assert!((a.psd.freqs_hz[k] - 12.25).abs() <= 0.25 + 1e-9);
        assert_eq!(a.ridges().len(), 1, "{:?}", a.ridges().len());
        let f = a.ridges()[0].mean_freq_hz();
        assert!((f - 12.25).abs() < 0.05, "{f}");
        assert!((a.duration_s() - 30.0).abs() < 1e-9);
    }

    #[test]
    fn long_records_keep_at_most_max_frames_with_the_smallest_hop_that_does() {
        let cfg = AnalysisConfig::default();
        let fs = 128.0;
        let frames = |n: usize| {
            Stft::new(&cfg.spectrogram(fs, n), fs)
                .expect("settings")
                .frame_count(n)
        };
        let hop = |n: usize| {
            let s = Stft::new(&cfg.spectrogram(fs, n), fs).expect("settings");
            s.nperseg() - s.noverlap()
        };
        // Up to 1,023 hops of 8 samples past the first window: the configured hop.
        let edge = 128 + 1023 * 8;
        assert_eq!((hop(edge), frames(edge)), (8, 1024));
        assert_eq!(hop(30 * 128), 8);
        // One hop more (1,025 frames at 8): 8,192 samples over 1,023 hops is 8.008, so a
        // hop of 9 and 911 frames; 600 s: 76,672 samples after the first window over
        // 1,023 hops is 74.95 samples, so 75, and 1,023 frames.
        assert_eq!((hop(edge + 7), frames(edge + 7)), (8, 1024));
        assert_eq!((hop(edge + 8), frames(edge + 8)), (9, 911));
        assert_eq!((hop(600 * 128), frames(600 * 128)), (75, 1023));
        // Beyond max_frames windows of 1 s (1,024 s), they abut.
        assert_eq!(hop(3000 * 128), 128);
    }

    #[test]
    fn bad_settings_are_named() {
        let c = AnalysisConfig {
            overlap_s: 2.0,
            ..AnalysisConfig::default()
        };
        assert!(
            c.validate()
                .expect_err("refused")
                .contains("analysis.overlap_s")
        );
        let c = AnalysisConfig {
            f_min_hz: 60.0,
            ..AnalysisConfig::default()
        };
        assert!(
            c.validate()
                .expect_err("refused")
                .contains("analysis.f_min_hz")
        );
        assert!(AnalysisConfig::default().validate().is_ok());
    }
}
