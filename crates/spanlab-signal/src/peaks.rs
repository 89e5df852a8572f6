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

/// The parabola through a peak's bin `b` and its neighbours `a`, `c` (dB): its vertex's
/// offset from the bin (in bins, within ±½) and its height (dB).
fn parabola(a: f64, b: f64, c: f64) -> (f64, f64) {
    let den = a - 2.0 * b + c;
    let delta = if den < 0.0 {
        (0.5 * (a - c) / den).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    (delta, b - 0.25 * (a - c) * delta)
}

/// Local maxima of a non-negative spectrum (e.g. a PSD), strongest first. Frequencies and
/// values are refined by a parabola through the bin and its neighbours on the dB scale
/// (exact for a Gaussian-shaped peak, which a Hann-windowed line nearly is).
///
/// `freqs_hz` ascend. The comparisons run on the values themselves (the dB scale is
/// monotonic in them, with every value ≤ 0 at −300 dB): logarithms are taken only for the
/// peaks found, so a spectrogram's many frames cost a pass each.
pub fn find_peaks(freqs_hz: &[f64], values: &[f64], opts: &PeakOptions) -> Vec<Peak> {
    let n = values.len().min(freqs_hz.len());
    if n < 3 || opts.max_peaks == 0 {
        return Vec::new();
    }
    // Ordered as their dB values are: ≤ 0 sits with 1e-30 (−300 dB).
    let key = |v: f64| if v > 0.0 { v } else { 1e-30 };
    let v = &values[..n];
    let df = freqs_hz[1] - freqs_hz[0];
    // Candidate bins: 1..n-1 within [f_min, f_max].
    let first = freqs_hz[..n].partition_point(|f| *f < opts.f_min_hz).max(1);
    let last = freqs_hz[..n]
        .partition_point(|f| *f <= opts.f_max_hz)
        .min(n - 1);
    // The prominence as a ratio of values, a little either side of the limit: clearly
    // below fails, clearly above passes, and only the few between take the dB test.
    let ratio = 10f64.powf(opts.min_prominence_db / 10.0);
    let (fail_below, pass_from) = (ratio * (1.0 - 1e-9), ratio * (1.0 + 1e-9));
    // The local maxima prominent enough: (bin, its base).
    let mut found: Vec<(usize, usize)> = Vec::new();
    for i in first..last {
        let c = key(v[i]);
        if !(c > key(v[i - 1]) && c >= key(v[i + 1])) {
            continue;
        }
        // Prominence: lowest point on each side before a higher sample (or the edge).
        let mut left = i;
        let mut j = i;
        while j > 0 {
            j -= 1;
            let kj = key(v[j]);
            if kj > c {
                break;
            }
            if kj < key(v[left]) {
                left = j;
            }
        }
        let mut right = i;
        let mut j = i;
        while j + 1 < n {
            j += 1;
            let kj = key(v[j]);
            if kj > c {
                break;
            }
            if kj < key(v[right]) {
                right = j;
            }
        }
        let base = if key(v[left]) >= key(v[right]) {
            left
        } else {
            right
        };
        let kb = key(v[base]);
        if c < kb * fail_below
            || (c < kb * pass_from && db(v[i]) - db(v[base]) < opts.min_prominence_db)
        {
            continue;
        }
        found.push((i, base));
    }
    // Only the strongest `max_peaks` are kept: a peak's interpolated value lies between its
    // bin's value and that value times (value / lower neighbour)^(1/8) (the parabola adds
    // at most an eighth of the bin's height over its lower neighbour, in dB), so a peak
    // whose upper bound is below the max_peaks-th largest lower bound cannot be among them.
    let lower = |i: usize| key(v[i]) * (1.0 - 1e-12);
    let upper = |i: usize| {
        let r = key(v[i]) / key(v[i - 1]).min(key(v[i + 1]));
        key(v[i]) * r.sqrt().sqrt().sqrt() * (1.0 + 1e-12)
    };
    if found.len() > opts.max_peaks {
        let mut lows: Vec<f64> = found.iter().map(|&(i, _)| lower(i)).collect();
        let k = opts.max_peaks - 1;
        let threshold = *lows.select_nth_unstable_by(k, |a, b| b.total_cmp(a)).1;
        found.retain(|&(i, _)| upper(i) >= threshold);
    }
    let mut peaks: Vec<Peak> = found
        .into_iter()
        .map(|(i, base)| {
            // The neighbours' levels relative to the bin and the prominence, in dB, from
            // ratios: three logarithms a peak, not five.
            let c = key(v[i]);
            let rel = |u: f64| 10.0 * (key(u) / c).log10();
            let (delta, rise_db) = parabola(rel(v[i - 1]), 0.0, rel(v[i + 1]));
            Peak {
                freq_hz: freqs_hz[i] + delta * df,
                value: c * 10f64.powf(rise_db / 10.0),
                prominence_db: -rel(v[base]),
                bin: i,
            }
        })
        .collect();
    peaks.sort_by(|p, q| q.value.total_cmp(&p.value));
    peaks.truncate(opts.max_peaks);
    peaks
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The definition, naively: every bin in dB, each local maximum's walks on that scale
    /// (the same parabola: the search, not the interpolation, is under test).
    fn naive(freqs_hz: &[f64], values: &[f64], opts: &PeakOptions) -> Vec<Peak> {
        let n = values.len();
        let d: Vec<f64> = values.iter().map(|v| db(*v)).collect();
        let df = freqs_hz[1] - freqs_hz[0];
        let mut peaks = Vec::new();
        for i in 1..n - 1 {
            let f = freqs_hz[i];
            if !(d[i] > d[i - 1] && d[i] >= d[i + 1]) || f < opts.f_min_hz || f > opts.f_max_hz {
                continue;
            }
            let walk = |step: &dyn Fn(usize) -> Option<usize>| {
                let (mut low, mut j) = (d[i], i);
                while let Some(k) = step(j) {
                    if d[k] > d[i] {
                        break;
                    }
                    low = low.min(d[k]);
                    j = k;
                }
                low
            };
            let left = walk(&|j| j.checked_sub(1));
            let right = walk(&|j| (j + 1 < n).then_some(j + 1));
            let prominence = d[i] - left.max(right);
            if prominence < opts.min_prominence_db {
                continue;
            }
            let (delta, peak_db) = parabola(d[i - 1], d[i], d[i + 1]);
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

    #[test]
    fn the_value_scale_search_finds_what_the_db_walk_finds() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for case in 0..2000 {
            let n = rng.random_range(3..200);
            let freqs: Vec<f64> = (0..n).map(|k| 0.25 * k as f64).collect();
            // Noise over a few lines, with zeros, ties and plateaus now and then.
            let values: Vec<f64> = (0..n)
                .map(|k| {
                    let f = 0.25 * k as f64;
                    let lines = 1e3 / (1.0 + (f - 7.0).powi(2)) + 1e2 / (1.0 + (f - 21.0).powi(2));
                    match rng.random_range(0..20) {
                        0 => 0.0,
                        1 => 1.0,
                        _ => lines * rng.random_range(0.2..5.0),
                    }
                })
                .collect();
            let opts = PeakOptions {
                f_min_hz: rng.random_range(0.0..10.0),
                f_max_hz: rng.random_range(10.0..60.0),
                min_prominence_db: rng.random_range(0.0..12.0),
                max_peaks: rng.random_range(1..10),
            };
            // The same peaks, in the same order; their numbers to rounding (the search takes
            // its logarithms of ratios, the reference of each value).
            let (got, want) = (
                find_peaks(&freqs, &values, &opts),
                naive(&freqs, &values, &opts),
            );
            assert_eq!(got.len(), want.len(), "case {case}");
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    g.bin == w.bin
                        && close(g.freq_hz, w.freq_hz)
                        && close(g.value, w.value)
                        && close(g.prominence_db, w.prominence_db),
                    "case {case}: {g:?} against {w:?}"
                );
            }
        }
    }
}
