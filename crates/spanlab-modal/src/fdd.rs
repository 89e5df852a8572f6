//! Frequency-domain decomposition (FDD; Brincker, Zhang and Andersen 2001) and its enhanced
//! form (EFDD; Brincker, Ventura and Andersen 2001).
//!
//! FDD: the cross-spectral density matrix G(f) of the channels (Welch), decomposed per
//! frequency line as G = U S Uᴴ (G is Hermitian and non-negative, so its SVD is its
//! eigen-decomposition); the peaks of the first singular value s₁(f) are the modes, and the
//! first singular vector u₁ at a peak its shape.
//!
//! EFDD: around each peak, the lines whose u₁ has MAC ≥ [`FddOptions::mac_threshold`] with
//! the peak's form the mode's "SDOF bell"; s₁ over the bell (zero elsewhere) is taken back
//! to time as a correlation function r(τ) = Σ s₁(f_k) cos 2πf_kτ, corrected for the Welch
//! window's own autocorrelation (which would otherwise add apparent damping), and its
//! decay gives the damping (a log-linear fit of its extrema between 0.9 and 0.25 of r(0))
//! and its zero crossings the damped frequency.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use spanlab_signal::{
    PeakOptions, WelchConfig, Window, cross_spectral_matrix, cross_spectral_matrix_thinned,
    find_peaks,
};

use crate::error::ModalError;
use crate::mac::{C64, mac};

/// FDD and EFDD settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FddOptions {
    /// Welch segment length in seconds; None: the longest power-of-two length giving at
    /// least 24 half-overlapping segments (EFDD needs long segments: the bell's correlation
    /// function spans half a segment and must decay over it; more averages steady s₁).
    pub segment_s: Option<f64>,
    /// MAC with the peak's shape that a line needs to belong to the EFDD bell.
    pub mac_threshold: f64,
    /// Prominence of an s₁ peak taken as a mode, dB.
    pub min_prominence_db: f64,
    /// A peak must be within this many dB of the band's strongest.
    pub dynamic_range_db: f64,
    /// With two or more channels, s₁ must exceed s₂ by this many dB at a peak: one shape
    /// dominates there (spatially incoherent noise gives s₁ ≈ s₂).
    pub min_dominance_db: f64,
}

impl Default for FddOptions {
    fn default() -> Self {
        Self {
            segment_s: None,
            mac_threshold: 0.8,
            min_prominence_db: 6.0,
            dynamic_range_db: 40.0,
            min_dominance_db: 6.0,
        }
    }
}

/// The singular values of the cross-spectral matrix per line, and the first singular vector.
#[derive(Debug, Clone, PartialEq)]
pub struct SingularSpectrum {
    /// Line frequencies in Hz.
    pub freqs_hz: Vec<f64>,
    /// `values[j][k]`: the (j+1)-th singular value at line k, units²/Hz.
    pub values: Vec<Vec<f64>>,
    /// The first singular vector at each line.
    pub first_vectors: Vec<Vec<C64>>,
    /// Welch segment length in samples.
    pub nperseg: usize,
    /// Frequency resolution fs/nperseg in Hz (the lines are `padding` times denser).
    pub resolution_hz: f64,
    /// Lines per resolution cell (the FFT's zero-padding factor).
    pub padding: usize,
    /// Welch segments averaged.
    pub segments: usize,
    /// Their effective number ([`spanlab_signal::CrossSpectra::effective_segments`]): a
    /// line of s₁ is about Gamma-distributed with shape this (times the overlap's gain).
    pub effective_segments: f64,
}

impl SingularSpectrum {
    /// The first singular vector at the line nearest `f_hz` (None: no lines).
    pub fn first_vector_near(&self, f_hz: f64) -> Option<&[C64]> {
        (0..self.freqs_hz.len().min(self.first_vectors.len()))
            .min_by(|&a, &b| {
                (self.freqs_hz[a] - f_hz)
                    .abs()
                    .total_cmp(&(self.freqs_hz[b] - f_hz).abs())
            })
            .map(|k| self.first_vectors[k].as_slice())
    }
}

/// The segments are zero-padded to this many times their length: the lines interpolate the
/// spectrum (for peak picking and display), the resolution stays fs/nperseg.
pub const PADDING: usize = 4;

/// The longest power-of-two segment (at least 64 samples) with at least `segments`
/// half-overlapping segments in `n` samples.
pub fn segment_for(n: usize, segments: usize) -> usize {
    let mut p = 64usize;
    while 2 * p <= n * 2 / (segments + 1) {
        p *= 2;
    }
    p.min(n)
}

/// Half-overlapping Welch segments of the FDD/EFDD analysis of a stationary record.
pub const ANALYSIS_SEGMENTS: usize = 24;

/// Segments of a free decay's analysis and of the singular values drawn behind an SSI
/// stabilisation diagram: fewer, for a finer resolution.
pub const DISPLAY_SEGMENTS: usize = 6;

/// Resolution cells across the band that a displayed spectrum needs at most: finer lines
/// than a figure or a viewer can show only cost time (an hour at 128 Hz in 6 segments
/// would be 2¹⁷-sample segments, 2¹⁸ lines each with an eigen-decomposition).
pub const DISPLAY_CELLS: f64 = 512.0;

/// Most segments a displayed spectrum averages (spread over the record): enough for a
/// smooth curve, and a long record's display costs no more than a short one's.
pub const DISPLAY_MAX_SEGMENTS: usize = 64;

/// How a singular-value spectrum is estimated: at least `segments` half-overlapping
/// segments of at most `longest` samples, zero-padded to `padding` times their length,
/// averaging at most `max_segments` of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectrumPlan {
    /// Fewest Welch segments.
    pub segments: usize,
    /// Longest segment, samples (None: no limit).
    pub longest: Option<usize>,
    /// Zero-padding factor of the FFT.
    pub padding: usize,
    /// Most segments averaged, spread evenly over the record (None: all).
    pub max_segments: Option<usize>,
    /// For display: pad short segments further (up to 8 times) until this band holds
    /// [`DISPLAY_CELLS`] lines, so that a short record's curve is drawn smoothly.
    pub smooth_band_hz: Option<(f64, f64)>,
}

impl SpectrumPlan {
    /// For FDD and EFDD: [`ANALYSIS_SEGMENTS`] (a free decay: [`DISPLAY_SEGMENTS`]),
    /// padded [`PADDING`] times for the peaks' interpolation.
    pub fn analysis(free_decay: bool) -> Self {
        Self {
            segments: if free_decay {
                DISPLAY_SEGMENTS
            } else {
                ANALYSIS_SEGMENTS
            },
            longest: None,
            padding: PADDING,
            max_segments: None,
            smooth_band_hz: None,
        }
    }

    /// For display behind a diagram of `band_hz`: [`DISPLAY_SEGMENTS`], no longer than
    /// [`DISPLAY_CELLS`] cells across the band need, unpadded, at most
    /// [`DISPLAY_MAX_SEGMENTS`] averaged.
    pub fn display(fs_hz: f64, band_hz: (f64, f64)) -> Self {
        let width = (band_hz.1 - band_hz.0).max(f64::MIN_POSITIVE);
        Self {
            segments: DISPLAY_SEGMENTS,
            longest: Some(
                ((DISPLAY_CELLS * fs_hz / width).ceil() as usize)
                    .max(64)
                    .next_power_of_two(),
            ),
            padding: 1,
            max_segments: Some(DISPLAY_MAX_SEGMENTS),
            smooth_band_hz: Some(band_hz),
        }
    }
}

/// The singular-value spectrum of `channels` (equally long, sampled at `fs_hz`), with
/// segments of `o.segment_s` or as `plan` says.
pub fn singular_spectrum(
    channels: &[&[f64]],
    fs_hz: f64,
    o: &FddOptions,
    plan: SpectrumPlan,
) -> Result<SingularSpectrum, ModalError> {
    let n = channels.first().map_or(0, |c| c.len());
    let nperseg = match o.segment_s {
        Some(s) => ((s * fs_hz).round() as usize).clamp(16, n),
        None => segment_for(n, plan.segments).min(plan.longest.unwrap_or(usize::MAX)),
    };
    let mut padding = plan.padding.max(1);
    if let Some((lo, hi)) = plan.smooth_band_hz {
        let lines = |p: usize| (hi - lo) * (p * nperseg) as f64 / fs_hz;
        while padding < 8 && lines(padding) < DISPLAY_CELLS {
            padding *= 2;
        }
    }
    let csd = cross_spectral_matrix_thinned(
        channels,
        fs_hz,
        &WelchConfig {
            window: Window::Hann,
            nperseg,
            noverlap: Some(nperseg / 2),
            nfft: Some(padding * nperseg),
            ..WelchConfig::default()
        },
        plan.max_segments,
    )?;
    decompose(
        csd,
        channels.len(),
        nperseg,
        fs_hz / nperseg as f64,
        padding,
    )
}

/// The singular-value spectrum of a free decay (`channels` from before the blow to the
/// record's end, sampled at `fs_hz`): one segment, the whole record, rectangular window,
/// unpadded, so that the lines are the record's DFT at k/T (T the record's length). The DFT
/// of a sum of decaying modes at those lines is the modes' frequency response times the
/// blow's spectrum (a rational function with the same poles; truncation only rescales a
/// lightly damped mode's residue), so s₁ has the structure's response shape without the
/// Welch window's smearing of a decay. One segment: a line of the noise floor is
/// exponentially distributed (`effective_segments` 1); lines of the decay are
/// deterministic, scattered only by the noise.
pub fn free_decay_spectrum(
    channels: &[&[f64]],
    fs_hz: f64,
) -> Result<SingularSpectrum, ModalError> {
    let n = channels.first().map_or(0, |c| c.len());
    let csd = cross_spectral_matrix(
        channels,
        fs_hz,
        &WelchConfig {
            window: Window::Rectangular,
            nperseg: n,
            noverlap: Some(0),
            nfft: Some(n),
            ..WelchConfig::default()
        },
    )?;
    decompose(csd, channels.len(), n, fs_hz / n.max(1) as f64, 1)
}

/// One Hermitian eigen-decomposition of the `l`-channel cross-spectral matrix per line, the
/// lines in parallel (nalgebra's: at the 2–3 channels of a record it costs a fraction of
/// faer's, whose set-up is made for large matrices).
fn decompose(
    csd: spanlab_signal::CrossSpectra,
    l: usize,
    nperseg: usize,
    resolution_hz: f64,
    padding: usize,
) -> Result<SingularSpectrum, ModalError> {
    let bins = csd.freqs_hz.len();
    let per_line: Vec<(Vec<f64>, Vec<C64>)> = (0..bins)
        .into_par_iter()
        .map(|k| {
            let g = csd.matrix(k);
            if l == 1 {
                return Ok((vec![g[0].re.max(0.0)], vec![C64::new(1.0, 0.0)]));
            }
            let m = nalgebra::DMatrix::<C64>::from_fn(l, l, |a, b| g[a * l + b]);
            let e = nalgebra::linalg::SymmetricEigen::try_new(m, f64::EPSILON, 100 * l).ok_or(
                ModalError::NoConvergence("a cross-spectral eigen-decomposition"),
            )?;
            // Descending: s₁ first, its vector the first singular vector.
            let mut order: Vec<usize> = (0..l).collect();
            order.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
            Ok((
                order.iter().map(|&j| e.eigenvalues[j].max(0.0)).collect(),
                (0..l).map(|a| e.eigenvectors[(a, order[0])]).collect(),
            ))
        })
        .collect::<Result<_, ModalError>>()?;
    let mut values = vec![vec![0.0; bins]; l];
    let mut first_vectors = Vec::with_capacity(bins);
    for (k, (s, u)) in per_line.into_iter().enumerate() {
        for j in 0..l {
            values[j][k] = s[j];
        }
        first_vectors.push(u);
    }
    Ok(SingularSpectrum {
        freqs_hz: csd.freqs_hz,
        values,
        first_vectors,
        nperseg,
        resolution_hz,
        padding,
        segments: csd.segments,
        effective_segments: csd.effective_segments,
    })
}

/// A mode found by FDD (and its EFDD estimate).
#[derive(Debug, Clone, PartialEq)]
pub struct FddMode {
    /// Peak frequency of s₁ (parabolic interpolation), Hz; the EFDD frequency when known.
    pub frequency_hz: f64,
    /// EFDD damping ratio (None for plain FDD or when the bell's decay cannot be fitted).
    pub damping_ratio: Option<f64>,
    /// First singular vector at the peak.
    pub shape: Vec<C64>,
    /// Lines in the EFDD bell.
    pub bell_lines: usize,
}

/// Peaks of s₁ in `band_hz`, strongest first (at most 16), one per bell: a weaker peak
/// inside a stronger one's bell (the same shape, MAC ≥ the threshold) is the same mode. A
/// peak is a mode only if one shape dominates it (s₁ over s₂ by `min_dominance_db`) over a
/// bell of at least [`MIN_BELL_CELLS`] resolution cells; a bump of the noise floor has
/// neither.
pub fn fdd_peaks(s: &SingularSpectrum, band_hz: (f64, f64), o: &FddOptions) -> Vec<usize> {
    let peaks = find_peaks(
        &s.freqs_hz,
        &s.values[0],
        &PeakOptions {
            f_min_hz: band_hz.0,
            f_max_hz: band_hz.1,
            min_prominence_db: o.min_prominence_db,
            max_peaks: 16,
        },
    );
    let hills = peak_bins(s, o);
    let Some(top) = peaks.first().map(|p| p.value) else {
        return Vec::new();
    };
    let floor = top * 10f64.powf(-o.dynamic_range_db / 10.0);
    let mut kept: Vec<(usize, (usize, usize))> = Vec::new();
    let dominant = |k: usize| {
        s.values.len() < 2
            || s.values[0][k] >= s.values[1][k] * 10f64.powf(o.min_dominance_db / 10.0)
    };
    for p in peaks.iter().filter(|p| p.value >= floor && dominant(p.bin)) {
        if kept
            .iter()
            .any(|(_, (lo, hi))| (*lo..=*hi).contains(&p.bin))
        {
            continue;
        }
        let b = bell(s, p.bin, &hills, o);
        if (b.1 - b.0 + 1) as f64 >= MIN_BELL_CELLS * s.padding as f64 {
            kept.push((p.bin, b));
        }
    }
    kept.into_iter().map(|(b, _)| b).collect()
}

/// The lines of every prominent peak of s₁ over the whole spectrum, ascending: the hills
/// that bound each other's bells.
pub fn peak_bins(s: &SingularSpectrum, o: &FddOptions) -> Vec<usize> {
    let mut bins: Vec<usize> = find_peaks(
        &s.freqs_hz,
        &s.values[0],
        &PeakOptions {
            f_min_hz: 0.0,
            f_max_hz: f64::INFINITY,
            min_prominence_db: o.min_prominence_db,
            max_peaks: usize::MAX,
        },
    )
    .iter()
    .map(|p| p.bin)
    .collect();
    bins.sort_unstable();
    bins
}

/// The FDD mode at line `bin`, with its EFDD frequency and damping when `enhanced`;
/// `hills` are the prominent peaks' lines ([`peak_bins`]).
pub fn fdd_mode(
    s: &SingularSpectrum,
    bin: usize,
    hills: &[usize],
    fs_hz: f64,
    enhanced: bool,
    o: &FddOptions,
) -> FddMode {
    let f = &s.freqs_hz;
    let v = &s.values[0];
    // Parabolic interpolation of the peak on the dB scale.
    let fk = if bin > 0 && bin + 1 < v.len() && v[bin - 1] > 0.0 && v[bin + 1] > 0.0 {
        let (a, b, c) = (v[bin - 1].ln(), v[bin].ln(), v[bin + 1].ln());
        let den = a - 2.0 * b + c;
        let d = if den < 0.0 {
            (0.5 * (a - c) / den).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        f[bin] + d * (f[1] - f[0])
    } else {
        f[bin]
    };
    let shape = s.first_vectors[bin].clone();
    let mut mode = FddMode {
        frequency_hz: fk,
        damping_ratio: None,
        shape,
        bell_lines: 0,
    };
    if !enhanced {
        return mode;
    }
    let (lo, hi) = bell(s, bin, hills, o);
    mode.bell_lines = hi - lo + 1;
    if mode.bell_lines < 3 * s.padding {
        return mode;
    }
    // Back to time: r(τ_m) = Σ_k s₁(f_k) cos(2π f_k τ_m), τ_m = m / fs, over half a segment,
    // divided by the Hann window's normalised autocorrelation.
    let m_len = s.nperseg / 2;
    let w = Window::Hann.coefficients(s.nperseg);
    let w2: f64 = w.iter().map(|x| x * x).sum();
    let r: Vec<f64> = (0..m_len)
        .map(|m| {
            let tau = m as f64 / fs_hz;
            let raw: f64 = (lo..=hi)
                .map(|k| v[k] * (2.0 * std::f64::consts::PI * f[k] * tau).cos())
                .sum();
            let ww: f64 = (0..s.nperseg - m).map(|i| w[i] * w[i + m]).sum::<f64>() / w2;
            raw / ww.max(1e-3)
        })
        .collect();
    let r0 = r[0];
    if r0 <= 0.0 {
        return mode;
    }
    // Extrema of r (alternating peaks and troughs) and zero crossings.
    let mut ext: Vec<(f64, f64)> = Vec::new();
    let mut zeros: Vec<f64> = Vec::new();
    for m in 1..m_len - 1 {
        let (a, b, c) = (r[m - 1], r[m], r[m + 1]);
        if (b > a && b >= c) || (b < a && b <= c) {
            ext.push((m as f64 / fs_hz, (b / r0).abs()));
        }
        if a.signum() != b.signum() && a != 0.0 {
            // Linear interpolation of the crossing between m − 1 and m.
            zeros.push((m as f64 - 1.0 + a / (a - b)) / fs_hz);
        }
    }
    // Fit the decay over the extrema between 0.9 and 0.25 of r(0), up to the first that
    // falls below 0.25 (further out the estimate's noise dominates).
    let cut = ext.iter().position(|e| e.1 < 0.25).unwrap_or(ext.len());
    let fit: Vec<(f64, f64)> = ext[..cut]
        .iter()
        .filter(|e| e.1 <= 0.9)
        .map(|e| (e.0, e.1.ln()))
        .collect();
    let zc: Vec<f64> = zeros
        .iter()
        .copied()
        .filter(|t| ext[..cut].last().is_some_and(|e| *t <= e.0))
        .collect();
    if fit.len() < 3 || zc.len() < 3 {
        return mode;
    }
    let slope = |pts: &[(f64, f64)]| {
        let n = pts.len() as f64;
        let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
        let (mx, my) = (sx / n, sy / n);
        let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |a, p| {
            (a.0 + (p.0 - mx) * (p.1 - my), a.1 + (p.0 - mx) * (p.0 - mx))
        });
        sxy / sxx
    };
    let sigma = -slope(&fit);
    let half_period = slope(
        &zc.iter()
            .enumerate()
            .map(|(i, t)| (i as f64, *t))
            .collect::<Vec<_>>(),
    );
    if !(sigma > 0.0 && half_period > 0.0) {
        return mode;
    }
    let wd = std::f64::consts::PI / half_period;
    let wn = (wd * wd + sigma * sigma).sqrt();
    mode.frequency_hz = wn / (2.0 * std::f64::consts::PI);
    // A damping estimate needs the half-power bandwidth 2ξf (= σ/π) to span a few lines of
    // the spectrum; narrower bells are too coarse to be taken back to time reliably.
    let bandwidth_cells = sigma / std::f64::consts::PI / s.resolution_hz;
    if bandwidth_cells >= MIN_BANDWIDTH_CELLS {
        mode.damping_ratio = Some(sigma / wn);
    }
    mode
}

/// Resolution cells (fs/nperseg) a peak's bell must span for the peak to be a mode: more
/// than the Hann window's main lobe above its half-power points (about 1.5 cells), which is
/// what a lone spectral line's bell would be, and than a ripple of the noise floor.
pub const MIN_BELL_CELLS: f64 = 2.5;

/// Resolution cells the half-power bandwidth must span for an EFDD damping estimate.
pub const MIN_BANDWIDTH_CELLS: f64 = 4.0;

/// The lines of the EFDD bell around `bin`: contiguous lines whose first singular vector has
/// MAC ≥ the threshold with the one at `bin`, and which stay on the peak's own hill: never
/// past the valley (s₁'s minimum) towards the neighbouring prominent peaks of `hills`. With
/// few channels two modes' shapes can be alike, and the bell of the weaker would otherwise
/// run over the stronger and take its frequency.
pub fn bell(s: &SingularSpectrum, bin: usize, hills: &[usize], o: &FddOptions) -> (usize, usize) {
    let v = &s.values[0];
    let valley = |a: usize, b: usize| (a..=b).min_by(|&i, &j| v[i].total_cmp(&v[j])).unwrap_or(a);
    let floor = hills
        .iter()
        .rev()
        .find(|&&h| h < bin)
        .map_or(1, |&h| valley(h, bin));
    let ceiling = hills
        .iter()
        .find(|&&h| h > bin)
        .map_or(s.freqs_hz.len() - 2, |&h| valley(bin, h));
    let shape = &s.first_vectors[bin];
    let inside = |k: usize| mac(&s.first_vectors[k], shape) >= o.mac_threshold;
    let mut lo = bin;
    while lo > floor.max(1) && inside(lo - 1) {
        lo -= 1;
    }
    let mut hi = bin;
    while hi < ceiling && hi + 2 < s.freqs_hz.len() && inside(hi + 1) {
        hi += 1;
    }
    (lo, hi)
}
