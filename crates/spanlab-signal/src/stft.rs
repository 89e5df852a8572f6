//! Short-time Fourier transform spectrograms (scipy.signal.spectrogram, `mode='psd'`).

use serde::{Deserialize, Serialize};

use crate::error::{SignalError, check_finite};
use crate::spectrum::{SegmentPsd, segment_starts};
use crate::window::{Detrend, Window};

/// A length given in samples or in seconds (rounded to the nearest sample at the record's rate).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Length {
    /// A number of samples.
    Samples(usize),
    /// A duration in seconds.
    Seconds(f64),
}

impl Length {
    /// Samples at `fs_hz`.
    pub fn samples(self, fs_hz: f64) -> usize {
        match self {
            Length::Samples(n) => n,
            Length::Seconds(s) => (s * fs_hz).round().max(0.0) as usize,
        }
    }
}

/// Spectrogram parameters. The defaults are the paper's (Hann, 128 samples with 120 of
/// overlap at 128 Hz), given in seconds so that any sampling rate keeps the paper's 1 s
/// window and 0.9375 s overlap, i.e. its time and frequency resolution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SpectrogramConfig {
    /// Window shape.
    pub window: Window,
    /// Window (segment) length.
    pub segment: Length,
    /// Overlap of consecutive windows.
    pub overlap: Length,
    /// FFT length in samples (≥ the segment); None: the segment length.
    pub nfft: Option<usize>,
    /// Detrending per segment (scipy's default: mean).
    pub detrend: Detrend,
}

impl Default for SpectrogramConfig {
    fn default() -> Self {
        Self {
            window: Window::Hann,
            segment: Length::Seconds(1.0),
            overlap: Length::Seconds(0.9375),
            nfft: None,
            detrend: Detrend::Mean,
        }
    }
}

/// A planned STFT: FFT plan, window and scratch built once, reused for every frame.
#[derive(Debug)]
pub struct Stft {
    fs_hz: f64,
    nperseg: usize,
    noverlap: usize,
    nfft: usize,
    seg: SegmentPsd,
}

impl Stft {
    /// Plans the transform for records sampled at `fs_hz`.
    pub fn new(cfg: &SpectrogramConfig, fs_hz: f64) -> Result<Self, SignalError> {
        let nperseg = cfg.segment.samples(fs_hz);
        let noverlap = cfg.overlap.samples(fs_hz);
        if nperseg < 2 {
            return Err(SignalError::invalid(
                "segment",
                nperseg,
                "the window must span at least 2 samples",
            ));
        }
        if noverlap >= nperseg {
            return Err(SignalError::invalid(
                "overlap",
                noverlap,
                format!("must be shorter than the window ({nperseg} samples)"),
            ));
        }
        let nfft = cfg.nfft.unwrap_or(nperseg);
        Ok(Self {
            fs_hz,
            nperseg,
            noverlap,
            nfft,
            seg: SegmentPsd::new(fs_hz, cfg.window, nperseg, nfft, cfg.detrend)?,
        })
    }

    /// Window length in samples.
    pub fn nperseg(&self) -> usize {
        self.nperseg
    }

    /// Overlap in samples.
    pub fn noverlap(&self) -> usize {
        self.noverlap
    }

    /// Bin frequencies in Hz.
    pub fn freqs_hz(&self) -> Vec<f64> {
        (0..=self.nfft / 2)
            .map(|k| k as f64 * self.fs_hz / self.nfft as f64)
            .collect()
    }

    /// Number of frames for a record of `n` samples.
    pub fn frame_count(&self, n: usize) -> usize {
        segment_starts(n, self.nperseg, self.noverlap).count()
    }

    /// Streams the frames: calls `each(centre_time_s, psd)` per frame, psd one-sided in
    /// units²/Hz; the whole spectrogram is never held in memory.
    pub fn for_each_frame(
        &mut self,
        x: &[f64],
        mut each: impl FnMut(f64, &[f64]),
    ) -> Result<(), SignalError> {
        check_finite(x)?;
        if x.len() < self.nperseg {
            return Err(SignalError::TooShort {
                samples: x.len(),
                window: self.nperseg,
            });
        }
        let half = self.nperseg as f64 / 2.0;
        for s in segment_starts(x.len(), self.nperseg, self.noverlap) {
            let t = (s as f64 + half) / self.fs_hz;
            each(t, self.seg.psd(&x[s..s + self.nperseg]));
        }
        Ok(())
    }

    /// The whole spectrogram.
    pub fn spectrogram(&mut self, x: &[f64]) -> Result<Spectrogram, SignalError> {
        let bins = self.nfft / 2 + 1;
        let frames = self.frame_count(x.len());
        let mut times_s = Vec::with_capacity(frames);
        let mut psd = Vec::with_capacity(frames * bins);
        self.for_each_frame(x, |t, p| {
            times_s.push(t);
            psd.extend_from_slice(p);
        })?;
        Ok(Spectrogram {
            times_s,
            freqs_hz: self.freqs_hz(),
            psd,
        })
    }
}

/// A spectrogram: `psd[frame * bins + bin]`, one-sided density in units²/Hz.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spectrogram {
    /// Frame centre times in seconds (from the first sample).
    pub times_s: Vec<f64>,
    /// Bin frequencies in Hz.
    pub freqs_hz: Vec<f64>,
    /// Row-major frames × bins.
    pub psd: Vec<f64>,
}

impl Spectrogram {
    /// Number of frequency bins.
    pub fn bins(&self) -> usize {
        self.freqs_hz.len()
    }

    /// One frame's PSD.
    pub fn frame(&self, k: usize) -> &[f64] {
        let b = self.bins();
        &self.psd[k * b..(k + 1) * b]
    }

    /// The same in dB (10 log₁₀ of units²/Hz; zero maps to −300 dB).
    pub fn to_db(&self) -> Vec<f64> {
        self.psd.iter().map(|p| to_db(*p)).collect()
    }
}

/// 10 log₁₀(p), with −300 dB for p ≤ 0.
pub fn to_db(p: f64) -> f64 {
    if p > 0.0 { 10.0 * p.log10() } else { -300.0 }
}
