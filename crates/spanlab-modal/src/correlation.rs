//! Output correlation functions R_j = E[y(k + j) y_ref(k)ᵀ] for lags j = 0 … L, estimated
//! without bias as R_j = 1/(N − j) Σ_{k=0}^{N−1−j} y(k + j) y_ref(k)ᵀ.
//!
//! The sums are exact and computed with FFTs by overlap-save: the record is cut into blocks
//! of B samples; for each block the reference channels' block (B samples) and every
//! channel's block extended by L samples are zero-padded to M ≥ B + L and transformed; the
//! products Y_a · conj(Y_ref) are accumulated over the blocks in the frequency domain, and
//! one inverse transform per channel pair gives all lags at once (no circular wrap: the
//! padding exceeds the lag range). Cost O(N (l + r) log M + N l r), against O(N l r L) for
//! the direct sum; groups of blocks are summed in parallel (rayon).

use std::sync::Arc;

use rayon::prelude::*;
use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealToComplex};

/// Correlations of `l` channels against `r` reference channels for lags 0 … L.
#[derive(Debug, Clone, PartialEq)]
pub struct Correlations {
    /// Number of channels l.
    pub channels: usize,
    /// Number of reference channels r.
    pub references: usize,
    /// Largest lag L.
    pub max_lag: usize,
    /// `values[(j * l + a) * r + b]` = R_j[a, b].
    pub values: Vec<f64>,
}

impl Correlations {
    /// R_j[a, b]: channel `a` at lag `j` against reference `b`.
    pub fn at(&self, lag: usize, a: usize, b: usize) -> f64 {
        self.values[(lag * self.channels + a) * self.references + b]
    }
}

/// Block length for the overlap-save sums: at least 4 L, a power of two minus L.
fn fft_size(max_lag: usize) -> usize {
    (8 * max_lag.max(32)).next_power_of_two()
}

/// The correlations of `channels` (each of N samples) against `channels[refs[b]]`, lags
/// 0 … `max_lag` (< N). Channels must share their length.
pub fn correlations(channels: &[&[f64]], refs: &[usize], max_lag: usize) -> Correlations {
    let l = channels.len();
    let r = refs.len();
    let n = channels.first().map_or(0, |c| c.len());
    let m = fft_size(max_lag);
    let block = m - max_lag;
    let bins = m / 2 + 1;
    let fwd: Arc<dyn RealToComplex<f64>> = spanlab_signal::plans::real_forward(m);
    let inv: Arc<dyn ComplexToReal<f64>> = spanlab_signal::plans::real_inverse(m);
    // The blocks' products are summed per group of blocks in parallel, then added up.
    let starts: Vec<usize> = (0..n).step_by(block).collect();
    let per_group = starts
        .len()
        .div_ceil(4 * rayon::current_num_threads())
        .max(1);
    let acc = starts
        .par_chunks(per_group)
        .map(|group| {
            let mut input = fwd.make_input_vec();
            let mut scratch = fwd.make_scratch_vec();
            let mut long: Vec<Vec<Complex<f64>>> = vec![fwd.make_output_vec(); l];
            let mut short: Vec<Vec<Complex<f64>>> = vec![fwd.make_output_vec(); r];
            let mut acc = vec![Complex::new(0.0, 0.0); l * r * bins];
            for &start in group {
                let end = (start + block).min(n);
                let ext = (end + max_lag).min(n);
                for (a, x) in channels.iter().enumerate() {
                    input.iter_mut().for_each(|v| *v = 0.0);
                    input[..ext - start].copy_from_slice(&x[start..ext]);
                    // Buffers come from the plan: lengths match, so this cannot fail.
                    let _ = fwd.process_with_scratch(&mut input, &mut long[a], &mut scratch);
                }
                for (b, &ri) in refs.iter().enumerate() {
                    input.iter_mut().for_each(|v| *v = 0.0);
                    input[..end - start].copy_from_slice(&channels[ri][start..end]);
                    let _ = fwd.process_with_scratch(&mut input, &mut short[b], &mut scratch);
                }
                for a in 0..l {
                    for b in 0..r {
                        let dst = &mut acc[(a * r + b) * bins..(a * r + b + 1) * bins];
                        for ((d, x), y) in dst.iter_mut().zip(&long[a]).zip(&short[b]) {
                            *d += x * y.conj();
                        }
                    }
                }
            }
            acc
        })
        .reduce_with(|mut a, b| {
            a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
            a
        })
        .unwrap_or_else(|| vec![Complex::new(0.0, 0.0); l * r * bins]);
    let mut values = vec![0.0; (max_lag + 1) * l * r];
    let mut spec = inv.make_input_vec();
    let mut out = inv.make_output_vec();
    let mut iscratch = inv.make_scratch_vec();
    for a in 0..l {
        for b in 0..r {
            spec.copy_from_slice(&acc[(a * r + b) * bins..(a * r + b + 1) * bins]);
            // A real signal's spectrum: the DC and Nyquist bins are real.
            spec[0].im = 0.0;
            spec[bins - 1].im = 0.0;
            let _ = inv.process_with_scratch(&mut spec, &mut out, &mut iscratch);
            for j in 0..=max_lag {
                values[(j * l + a) * r + b] = out[j] / (m as f64 * (n - j) as f64);
            }
        }
    }
    Correlations {
        channels: l,
        references: r,
        max_lag,
        values,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The direct O(N l r L) sum, as the reference.
    fn direct(channels: &[&[f64]], refs: &[usize], max_lag: usize) -> Vec<f64> {
        let (l, r, n) = (channels.len(), refs.len(), channels[0].len());
        let mut v = vec![0.0; (max_lag + 1) * l * r];
        for j in 0..=max_lag {
            for a in 0..l {
                for (b, &ri) in refs.iter().enumerate() {
                    let s: f64 = (0..n - j)
                        .map(|k| channels[a][k + j] * channels[ri][k])
                        .sum();
                    v[(j * l + a) * r + b] = s / (n - j) as f64;
                }
            }
        }
        v
    }

    #[test]
    fn fft_correlations_equal_the_direct_sums() {
        // Lengths that are and are not multiples of the block, one shorter than a block.
        for n in [300usize, 2000, 5003] {
            let chans: Vec<Vec<f64>> = (0..3)
                .map(|c| {
                    (0..n)
                        .map(|k| {
                            ((k * (7 + c) + 3 * c) as f64 * 0.37).sin()
                                + 0.1 * (k as f64 * 1.9).cos()
                        })
                        .collect()
                })
                .collect();
            let refs: Vec<&[f64]> = chans.iter().map(Vec::as_slice).collect();
            for (sel, lag) in [(vec![0usize, 1, 2], 40usize), (vec![2], 17)] {
                let got = correlations(&refs, &sel, lag);
                let want = direct(&refs, &sel, lag);
                let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (g, w) in got.values.iter().zip(&want) {
                    assert!((g - w).abs() < 1e-12 * scale, "n {n}: {g} vs {w}");
                }
            }
        }
    }
}
