//! Power spectral densities: the paper's |F|²/N, the periodogram and Welch's method, with
//! scipy.signal's one-sided density scaling (units²/Hz).

use std::sync::Arc;

use realfft::RealToComplex;
use rustfft::num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{SignalError, check_finite};
use crate::window::{Detrend, Window};

/// A one-sided spectrum on bins k·fs/nfft, k = 0 … nfft/2.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spectrum {
    /// Bin frequencies in Hz.
    pub freqs_hz: Vec<f64>,
    /// Values per bin (density in units²/Hz unless stated otherwise).
    pub values: Vec<f64>,
}

impl Spectrum {
    /// Bin spacing in Hz.
    pub fn df_hz(&self) -> f64 {
        if self.freqs_hz.len() > 1 {
            self.freqs_hz[1] - self.freqs_hz[0]
        } else {
            0.0
        }
    }
}

/// One windowed, detrended segment → one-sided PSD, with its FFT plan and scratch built once.
pub struct SegmentPsd {
    nperseg: usize,
    nfft: usize,
    window: Vec<f64>,
    detrend: Detrend,
    scale: f64,
    fft: Arc<dyn RealToComplex<f64>>,
    input: Vec<f64>,
    spectrum: Vec<Complex64>,
    scratch: Vec<Complex64>,
    out: Vec<f64>,
}

impl std::fmt::Debug for SegmentPsd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SegmentPsd")
            .field("nperseg", &self.nperseg)
            .field("nfft", &self.nfft)
            .finish()
    }
}

impl SegmentPsd {
    /// Plans a transform of `nperseg`-sample segments, zero-padded to `nfft` (≥ nperseg).
    pub fn new(
        fs_hz: f64,
        window: Window,
        nperseg: usize,
        nfft: usize,
        detrend: Detrend,
    ) -> Result<Self, SignalError> {
        if !(fs_hz.is_finite() && fs_hz > 0.0) {
            return Err(SignalError::invalid("fs_hz", fs_hz, "must be > 0"));
        }
        if nperseg == 0 {
            return Err(SignalError::invalid("nperseg", 0, "must be >= 1"));
        }
        if nfft < nperseg {
            return Err(SignalError::invalid(
                "nfft",
                nfft,
                format!("must be >= nperseg = {nperseg}"),
            ));
        }
        let w = window.coefficients(nperseg);
        let s2: f64 = w.iter().map(|v| v * v).sum();
        let fft = crate::plans::real_forward(nfft);
        let scratch = fft.make_scratch_vec();
        Ok(Self {
            nperseg,
            nfft,
            window: w,
            detrend,
            scale: 1.0 / (fs_hz * s2),
            input: fft.make_input_vec(),
            spectrum: fft.make_output_vec(),
            fft,
            scratch,
            out: vec![0.0; nfft / 2 + 1],
        })
    }

    /// Number of one-sided bins, nfft/2 + 1.
    pub fn bins(&self) -> usize {
        self.nfft / 2 + 1
    }

    /// The one-sided density of one segment (`x.len() == nperseg`), in units²/Hz.
    pub fn psd(&mut self, x: &[f64]) -> &[f64] {
        let x = &x[..self.nperseg];
        // Trend a + b (i − i_mid), removed while windowing in one pass.
        let (a, b, mid) = self.detrend.line(x);
        for (i, ((inp, xv), w)) in self.input.iter_mut().zip(x).zip(&self.window).enumerate() {
            *inp = (xv - a - b * (i as f64 - mid)) * w;
        }
        self.input[self.nperseg..].iter_mut().for_each(|v| *v = 0.0);
        // The buffers come from the plan, so their lengths match and this cannot fail.
        let _ =
            self.fft
                .process_with_scratch(&mut self.input, &mut self.spectrum, &mut self.scratch);
        // One-sided: double all but DC and (for even nfft) the Nyquist bin.
        let two = 2.0 * self.scale;
        for (o, c) in self.out.iter_mut().zip(&self.spectrum) {
            *o = c.norm_sqr() * two;
        }
        self.out[0] *= 0.5;
        if self.nfft.is_multiple_of(2) {
            let last = self.nfft / 2;
            self.out[last] *= 0.5;
        }
        &self.out
    }
}

fn freqs(nfft: usize, fs_hz: f64) -> Vec<f64> {
    (0..=nfft / 2)
        .map(|k| k as f64 * fs_hz / nfft as f64)
        .collect()
}

/// The paper's PSD: F(f_k)·conj(F(f_k))/N for k = 0 … N/2, from the plain DFT of the whole
/// record (no window, no detrending), in units² per bin. The one-sided density is
/// 2·PSD/fs for 0 < k < N/2.
pub fn paper_psd(x: &[f64], fs_hz: f64) -> Result<Spectrum, SignalError> {
    check_finite(x)?;
    let n = x.len();
    if n == 0 {
        return Err(SignalError::TooShort {
            samples: 0,
            window: 1,
        });
    }
    let fft = crate::plans::complex_forward(n);
    let mut buf: Vec<Complex64> = x.iter().map(|v| Complex64::new(*v, 0.0)).collect();
    fft.process(&mut buf);
    Ok(Spectrum {
        freqs_hz: freqs(n, fs_hz),
        values: buf[..=n / 2]
            .iter()
            .map(|c| c.norm_sqr() / n as f64)
            .collect(),
    })
}

/// Periodogram: one segment spanning the record (scipy.signal.periodogram with
/// `scaling='density'`), in units²/Hz.
pub fn periodogram(
    x: &[f64],
    fs_hz: f64,
    window: Window,
    detrend: Detrend,
    nfft: Option<usize>,
) -> Result<Spectrum, SignalError> {
    check_finite(x)?;
    if x.is_empty() {
        return Err(SignalError::TooShort {
            samples: 0,
            window: 1,
        });
    }
    let nfft = nfft.unwrap_or(x.len());
    let mut seg = SegmentPsd::new(fs_hz, window, x.len(), nfft, detrend)?;
    Ok(Spectrum {
        freqs_hz: freqs(nfft, fs_hz),
        values: seg.psd(x).to_vec(),
    })
}

/// How Welch's method combines segment spectra.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Average {
    /// Arithmetic mean (scipy's default).
    #[default]
    Mean,
    /// Median, divided by its bias for χ²₂ segments (as scipy does).
    Median,
}

/// Welch's method parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WelchConfig {
    /// Window.
    pub window: Window,
    /// Segment length in samples.
    pub nperseg: usize,
    /// Overlap in samples (< nperseg); None: nperseg/2.
    pub noverlap: Option<usize>,
    /// FFT length (≥ nperseg); None: nperseg.
    pub nfft: Option<usize>,
    /// Detrending per segment.
    pub detrend: Detrend,
    /// Averaging.
    pub average: Average,
}

impl Default for WelchConfig {
    fn default() -> Self {
        Self {
            window: Window::Hann,
            nperseg: 256,
            noverlap: None,
            nfft: None,
            detrend: Detrend::Mean,
            average: Average::Mean,
        }
    }
}

/// scipy's bias of the median of χ²₂ periodogram segments.
fn median_bias(n: usize) -> f64 {
    let mut b = 1.0;
    let mut k = 2;
    while k <= n.saturating_sub(1) {
        b += 1.0 / (k as f64 + 1.0) - 1.0 / k as f64;
        k += 2;
    }
    b
}

/// Segment starts for a record of `n` samples: k·step for k < (n − noverlap)/step.
pub(crate) fn segment_starts(
    n: usize,
    nperseg: usize,
    noverlap: usize,
) -> impl Iterator<Item = usize> {
    let step = nperseg - noverlap;
    let count = if n >= nperseg {
        (n - noverlap) / step
    } else {
        0
    };
    (0..count).map(move |k| k * step)
}

/// Welch's averaged periodogram (scipy.signal.welch with `scaling='density'`), in units²/Hz.
pub fn welch(x: &[f64], fs_hz: f64, cfg: &WelchConfig) -> Result<Spectrum, SignalError> {
    check_finite(x)?;
    let nperseg = cfg.nperseg;
    let noverlap = cfg.noverlap.unwrap_or(nperseg / 2);
    if noverlap >= nperseg {
        return Err(SignalError::invalid(
            "noverlap",
            noverlap,
            format!("must be < nperseg = {nperseg}"),
        ));
    }
    if x.len() < nperseg {
        return Err(SignalError::TooShort {
            samples: x.len(),
            window: nperseg,
        });
    }
    let nfft = cfg.nfft.unwrap_or(nperseg);
    let mut seg = SegmentPsd::new(fs_hz, cfg.window, nperseg, nfft, cfg.detrend)?;
    let bins = seg.bins();
    let values = match cfg.average {
        Average::Mean => {
            let mut acc = vec![0.0; bins];
            let mut count = 0usize;
            for s in segment_starts(x.len(), nperseg, noverlap) {
                for (a, p) in acc.iter_mut().zip(seg.psd(&x[s..s + nperseg])) {
                    *a += p;
                }
                count += 1;
            }
            acc.iter_mut().for_each(|a| *a /= count as f64);
            acc
        }
        Average::Median => {
            let rows: Vec<Vec<f64>> = segment_starts(x.len(), nperseg, noverlap)
                .map(|s| seg.psd(&x[s..s + nperseg]).to_vec())
                .collect();
            let bias = median_bias(rows.len());
            let mut col = vec![0.0; rows.len()];
            (0..bins)
                .map(|k| {
                    for (c, r) in col.iter_mut().zip(&rows) {
                        *c = r[k];
                    }
                    col.sort_by(f64::total_cmp);
                    let m = col.len();
                    let med = if m % 2 == 1 {
                        col[m / 2]
                    } else {
                        0.5 * (col[m / 2 - 1] + col[m / 2])
                    };
                    med / bias
                })
                .collect()
        }
    };
    Ok(Spectrum {
        freqs_hz: freqs(nfft, fs_hz),
        values,
    })
}
