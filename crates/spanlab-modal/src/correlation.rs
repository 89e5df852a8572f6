//! Output correlation functions R_j = E[y(k + j) y_ref(k)ᵀ] for lags j = 0 … L, estimated
//! ([`LagWindow`]) without bias for a stationary record as R_j = 1/(N − j)
//! Σ_{k=0}^{N−1−j} y(k + j) y_ref(k)ᵀ, or for a free decay over one window of reference
//! samples for every lag, R_j = 1/(N − L) Σ_{k=0}^{N−1−L} y(k + j) y_ref(k)ᵀ.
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

/// Which reference samples each lag's sum runs over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LagWindow {
    /// Every sample the lag allows, k < N − j, divided by N − j: unbiased for a stationary
    /// (ambient) record.
    #[default]
    Unbiased,
    /// The same reference samples k < N − L for every lag. For a free decay
    /// y(k) = C Aᵏ x₀, R_j = C Aʲ G with G = Σ_k Aᵏ x₀ y_ref(k)ᵀ, exactly the system's
    /// poles. The unbiased window is not: its sum at lag j is shorter, so for a mode of
    /// decay rate σ it carries the factor (1 − e^{−2σ(T−τ)}) / (2σ(T−τ)), which grows with
    /// the lag τ and slows the correlations' decay. A mode damped at 0.3 % at 3 Hz in a 20 s
    /// blow's record reads about a third of its damping.
    Fixed,
}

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
/// 0 … `max_lag` (< N), over the reference samples `window` gives. Channels must share
/// their length.
pub fn correlations(
    channels: &[&[f64]],
    refs: &[usize],
    max_lag: usize,
    window: LagWindow,
) -> Correlations {
    let l = channels.len();
    let r = refs.len();
    let n = channels.first().map_or(0, |c| c.len());
    // The reference samples' end: all of them, or the same N − L for every lag.
    let n_ref = match window {
        LagWindow::Unbiased => n,
        LagWindow::Fixed => n - max_lag,
    };
    let m = fft_size(max_lag);
    let block = m - max_lag;
    let bins = m / 2 + 1;
    let fwd: Arc<dyn RealToComplex<f64>> = spanlab_signal::plans::real_forward(m);
    let inv: Arc<dyn ComplexToReal<f64>> = spanlab_signal::plans::real_inverse(m);
    // The blocks' products are summed per group of blocks in parallel, then added up.
    let starts: Vec<usize> = (0..n_ref).step_by(block).collect();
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
                let end = (start + block).min(n_ref);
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
                let terms = match window {
                    LagWindow::Unbiased => n - j,
                    LagWindow::Fixed => n_ref,
                };
                values[(j * l + a) * r + b] = out[j] / (m as f64 * terms as f64);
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
    fn direct(channels: &[&[f64]], refs: &[usize], max_lag: usize, window: LagWindow) -> Vec<f64> {
        let (l, r, n) = (channels.len(), refs.len(), channels[0].len());
        let mut v = vec![0.0; (max_lag + 1) * l * r];
        for j in 0..=max_lag {
            let terms = match window {
                LagWindow::Unbiased => n - j,
                LagWindow::Fixed => n - max_lag,
            };
            for a in 0..l {
                for (b, &ri) in refs.iter().enumerate() {
                    let s: f64 = (0..terms)
                        .map(|k| channels[a][k + j] * channels[ri][k])
                        .sum();
                    v[(j * l + a) * r + b] = s / terms as f64;
                }
            }
        }
        v
    }

    #[test]
    fn a_decays_correlations_keep_its_decay_rate_over_a_fixed_window_only() {
        // y_k = qᵏ, q = e^{−σΔt}: over the fixed window R_j / R_0 = qʲ exactly (the decay's
        // own rate); the unbiased window's sum Σ_{k<N−j} q^{2k+j} / (N − j) is
        // qʲ (1 − q^{2(N−j)}) / ((1 − q²)(N − j)), which decays more slowly.
        let (n, lag, sigma_dt) = (2560usize, 64usize, 0.0015f64);
        let q = (-sigma_dt).exp();
        let y: Vec<f64> = (0..n).map(|k| q.powi(k as i32)).collect();
        let fixed = correlations(&[&y], &[0], lag, LagWindow::Fixed);
        let unbiased = correlations(&[&y], &[0], lag, LagWindow::Unbiased);
        let sum = |j: usize| {
            q.powi(j as i32) * (1.0 - q.powi(2 * (n - j) as i32)) / ((1.0 - q * q) * (n - j) as f64)
        };
        for j in 0..=lag {
            let r = fixed.at(j, 0, 0) / fixed.at(0, 0, 0);
            assert!(
                (r / q.powi(j as i32) - 1.0).abs() < 1e-10,
                "fixed, lag {j}: {r}"
            );
            let u = unbiased.at(j, 0, 0);
            assert!((u / sum(j) - 1.0).abs() < 1e-10, "unbiased, lag {j}: {u}");
        }
        // The unbiased window's apparent decay rate over the lags, against the truth: here
        // (2σT = 7.7) about 0.74 of it.
        let apparent = -(unbiased.at(lag, 0, 0) / unbiased.at(0, 0, 0)).ln() / lag as f64;
        assert!(apparent < 0.8 * sigma_dt, "{apparent} against {sigma_dt}");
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
                for window in [LagWindow::Unbiased, LagWindow::Fixed] {
                    let got = correlations(&refs, &sel, lag, window);
                    let want = direct(&refs, &sel, lag, window);
                    let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    for (g, w) in got.values.iter().zip(&want) {
                        assert!(
                            (g - w).abs() < 1e-12 * scale,
                            "n {n} {window:?}: {g} vs {w}"
                        );
                    }
                }
            }
        }
    }
}
