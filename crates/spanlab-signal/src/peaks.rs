//! Peak picking with prominence and sub-bin interpolation.

use serde::Serialize;

/// A spectral peak.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// Interpolated frequency in Hz.
    pub freq_hz: f64,
    /// Interpolated value (same unit as the input values).
    pub value: f64,
    /// Prominence in dB: the peak's height above the higher of its two bases, as
    /// scipy.signal.peak_prominences defines it, on the 10 log₁₀ scale.
    pub prominence_db: f64,
    /// Index of the bin holding the local maximum.
    pub bin: usize,
}

/// Which peaks to keep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakOptions {
    /// Lowest frequency in Hz.
    pub f_min_hz: f64,
    /// Highest frequency in Hz.
    pub f_max_hz: f64,
    /// Minimum prominence in dB.
    pub min_prominence_db: f64,
    /// At most this many peaks (strongest first).
    pub max_peaks: usize,
}

impl Default for PeakOptions {
    fn default() -> Self {
        Self {
            f_min_hz: 0.0,
            f_max_hz: f64::INFINITY,
            min_prominence_db: 6.0,
            max_peaks: 16,
        }
    }
}

fn db(v: f64) -> f64 {
    crate::stft::to_db(v)
}

/// Local maxima of a non-negative spectrum (e.g. a PSD), strongest first. Frequencies and
/// values are refined by a parabola through the bin and its neighbours on the dB scale
/// (exact for a Gaussian-shaped peak, which a Hann-windowed line nearly is).
pub fn find_peaks(freqs_hz: &[f64], values: &[f64], opts: &PeakOptions) -> Vec<Peak> {
    let n = values.len().min(freqs_hz.len());
    if n < 3 {
        return Vec::new();
    }
    let d: Vec<f64> = values[..n].iter().map(|v| db(*v)).collect();
    let df = freqs_hz[1] - freqs_hz[0];
    let mut peaks = Vec::new();
    for i in 1..n - 1 {
        if !(d[i] > d[i - 1] && d[i] >= d[i + 1]) {
            continue;
        }
        let f = freqs_hz[i];
        if f < opts.f_min_hz || f > opts.f_max_hz {
            continue;
        }
        // Prominence: lowest point on each side before a higher sample (or the edge).
        let mut left = d[i];
        let mut j = i;
        while j > 0 {
            j -= 1;
            if d[j] > d[i] {
                break;
            }
            left = left.min(d[j]);
        }
        let mut right = d[i];
        let mut j = i;
        while j + 1 < n {
            j += 1;
            if d[j] > d[i] {
                break;
            }
            right = right.min(d[j]);
        }
        let prominence = d[i] - left.max(right);
        if prominence < opts.min_prominence_db {
            continue;
        }
        let (a, b, c) = (d[i - 1], d[i], d[i + 1]);
        let den = a - 2.0 * b + c;
        let delta = if den < 0.0 {
            (0.5 * (a - c) / den).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        let peak_db = b - 0.25 * (a - c) * delta;
        peaks.push(Peak {
            freq_hz: f + delta * df,
            value: 10f64.powf(peak_db / 10.0),
            prominence_db: prominence,
            bin: i,
        });
    }
    peaks.sort_by(|p, q| q.value.total_cmp(&p.value));
    peaks.truncate(opts.max_peaks);
    peaks
}
