//! Cross-spectral density matrices by Welch's method: G_ab(f) for every pair of channels,
//! with the same segments, window and one-sided density scaling as [`crate::welch`], so that
//! the diagonal G_aa is each channel's Welch PSD.

use rayon::prelude::*;
use rustfft::num_complex::Complex64;

use crate::error::{SignalError, check_finite};
use crate::spectrum::{WelchConfig, segment_starts};

/// The cross-spectral density matrix of `l` channels on bins k·fs/nfft, k = 0 … nfft/2.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossSpectra {
    /// Bin frequencies in Hz.
    pub freqs_hz: Vec<f64>,
    /// Number of channels l.
    pub channels: usize,
    /// `values[(k * l + a) * l + b]` = G_ab(f_k) in units²/Hz (one-sided; Hermitian in a, b).
    pub values: Vec<Complex64>,
    /// Segments averaged.
    pub segments: usize,
    /// The segments' effective number, (Σ E)² / Σ E² over their windowed energies E (all
    /// channels): the segments when the record is stationary, fewer when a few carry the
    /// energy (a hammer blow's decay). The averaged spectrum's lines are then about
    /// Gamma-distributed with this many degrees of freedom over two.
    pub effective_segments: f64,
}

impl CrossSpectra {
    /// G(f_k) as an l×l row-major slice.
    pub fn matrix(&self, k: usize) -> &[Complex64] {
        let l = self.channels;
        &self.values[k * l * l..(k + 1) * l * l]
    }
}

/// Welch estimate of the cross-spectral density matrix of equally long `channels` sampled at
/// `fs_hz` (mean averaging; `cfg.average` must be `Mean`).
pub fn cross_spectral_matrix(
    channels: &[&[f64]],
    fs_hz: f64,
    cfg: &WelchConfig,
) -> Result<CrossSpectra, SignalError> {
    cross_spectral_matrix_thinned(channels, fs_hz, cfg, None)
}

/// As [`cross_spectral_matrix`], averaging at most `max_segments` of Welch's segments,
/// spread evenly over the record (for displays of long records; None: all of them).
pub fn cross_spectral_matrix_thinned(
    channels: &[&[f64]],
    fs_hz: f64,
    cfg: &WelchConfig,
    max_segments: Option<usize>,
) -> Result<CrossSpectra, SignalError> {
    let l = channels.len();
    if l == 0 {
        return Err(SignalError::invalid(
            "channels",
            0,
            "give at least one channel",
        ));
    }
    let n = channels[0].len();
    for c in channels {
        check_finite(c)?;
        if c.len() != n {
            return Err(SignalError::invalid(
                "channels",
                c.len(),
                format!("every channel must have {n} samples"),
            ));
        }
    }
    if !(fs_hz.is_finite() && fs_hz > 0.0) {
        return Err(SignalError::invalid("fs_hz", fs_hz, "must be > 0"));
    }
    let nperseg = cfg.nperseg;
    let noverlap = cfg.noverlap.unwrap_or(nperseg / 2);
    if nperseg < 2 || noverlap >= nperseg {
        return Err(SignalError::invalid(
            "noverlap",
            noverlap,
            format!("must be < nperseg = {nperseg} (nperseg >= 2)"),
        ));
    }
    if n < nperseg {
        return Err(SignalError::TooShort {
            samples: n,
            window: nperseg,
        });
    }
    let nfft = cfg.nfft.unwrap_or(nperseg).max(nperseg);
    let w = cfg.window.coefficients(nperseg);
    let s2: f64 = w.iter().map(|v| v * v).sum();
    let fft = crate::plans::real_forward(nfft);
    let bins = nfft / 2 + 1;
    // Groups of segments are summed in parallel; each sums the upper triangle (b ≥ a) of
    // the Hermitian matrix, mirrored at the end.
    let mut starts: Vec<usize> = segment_starts(n, nperseg, noverlap).collect();
    if let Some(k) = max_segments.filter(|&k| k >= 1 && k < starts.len()) {
        let all = std::mem::take(&mut starts);
        starts = (0..k)
            .map(|j| all[j * (all.len() - 1) / (k - 1).max(1)])
            .collect();
    }
    let count = starts.len();
    let per_group = count.div_ceil(4 * rayon::current_num_threads()).max(1);
    let (mut acc, energies) = starts
        .par_chunks(per_group)
        .map(|group| {
            let mut input = fft.make_input_vec();
            let mut scratch = fft.make_scratch_vec();
            let mut spectra: Vec<Vec<Complex64>> = vec![fft.make_output_vec(); l];
            let mut acc = vec![Complex64::new(0.0, 0.0); bins * l * l];
            let mut energies = Vec::with_capacity(group.len());
            for &s in group {
                let mut energy = 0.0;
                for (a, c) in channels.iter().enumerate() {
                    let seg = &c[s..s + nperseg];
                    let (m, b, mid) = cfg.detrend.line(seg);
                    for (i, ((inp, x), wv)) in input.iter_mut().zip(seg).zip(&w).enumerate() {
                        *inp = (x - m - b * (i as f64 - mid)) * wv;
                    }
                    energy += input[..nperseg].iter().map(|v| v * v).sum::<f64>();
                    input[nperseg..].iter_mut().for_each(|v| *v = 0.0);
                    // Buffers come from the plan: lengths match, so this cannot fail.
                    let _ = fft.process_with_scratch(&mut input, &mut spectra[a], &mut scratch);
                }
                for k in 0..bins {
                    for a in 0..l {
                        let xa = spectra[a][k];
                        for b in a..l {
                            acc[(k * l + a) * l + b] += xa * spectra[b][k].conj();
                        }
                    }
                }
                energies.push(energy);
            }
            (acc, energies)
        })
        .reduce_with(|(mut x, mut ex), (y, ey)| {
            x.iter_mut().zip(y).for_each(|(a, b)| *a += b);
            ex.extend(ey);
            (x, ex)
        })
        .unwrap_or_else(|| (vec![Complex64::new(0.0, 0.0); bins * l * l], Vec::new()));
    let (sum, sum_sq) = energies
        .iter()
        .fold((0.0, 0.0), |(s, q), e| (s + e, q + e * e));
    let effective_segments = if sum_sq > 0.0 {
        sum * sum / sum_sq
    } else {
        count as f64
    };
    for chunk in acc.chunks_mut(l * l) {
        for a in 0..l {
            for b in 0..a {
                chunk[a * l + b] = chunk[b * l + a].conj();
            }
        }
    }
    let scale = 2.0 / (fs_hz * s2 * count as f64);
    for (k, chunk) in acc.chunks_mut(l * l).enumerate() {
        let edge = k == 0 || (nfft.is_multiple_of(2) && k == bins - 1);
        let f = if edge { 0.5 * scale } else { scale };
        chunk.iter_mut().for_each(|v| *v *= f);
    }
    Ok(CrossSpectra {
        freqs_hz: (0..bins).map(|k| k as f64 * fs_hz / nfft as f64).collect(),
        channels: l,
        values: acc,
        segments: count,
        effective_segments,
    })
}
