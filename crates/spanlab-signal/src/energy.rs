//! Energy metrics of a record and of a spectrum.

use crate::spectrum::Spectrum;

/// The paper's energy metric Σ x² (units²).
pub fn sum_sq(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

/// Root mean square (units).
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        (sum_sq(x) / x.len() as f64).sqrt()
    }
}

/// Largest |x| (units).
pub fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Power of a one-sided density within [f_lo, f_hi] Hz (units²): Σ density·Δf over the bins
/// whose centres fall in the band.
pub fn band_power(s: &Spectrum, f_lo_hz: f64, f_hi_hz: f64) -> f64 {
    let df = s.df_hz();
    s.freqs_hz
        .iter()
        .zip(&s.values)
        .filter(|(f, _)| **f >= f_lo_hz && **f <= f_hi_hz)
        .map(|(_, v)| v * df)
        .sum()
}

/// Spectral centroid Σ f·P / Σ P in Hz over [f_lo, f_hi].
pub fn spectral_centroid(s: &Spectrum, f_lo_hz: f64, f_hi_hz: f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (f, v) in s.freqs_hz.iter().zip(&s.values) {
        if *f >= f_lo_hz && *f <= f_hi_hz {
            num += f * v;
            den += v;
        }
    }
    if den > 0.0 { num / den } else { f64::NAN }
}
