//! What an ambient record's spectrum, or a hammer test's, could tell at best: the blind
//! decision's `merged-pair` fit ([`spanlab_identify::merged_pair`]) on the record's
//! *expected* first singular value instead of its estimate.
//!
//! The expected cross-spectral matrix at the stations is the closed form H G_FF Hᴴ of the
//! drawn system ([`spanlab_model::frf::ambient_acceleration_csd`]) smoothed by the Welch
//! window's kernel |W(ν)|² (Hann, the record's segment length), plus the sensors' white
//! noise on its diagonal. A Welch estimate of it averages K segments, so at each line it is
//! a complex Wishart matrix with K degrees of freedom about that matrix, and its first
//! eigenvalue is biased upwards where no single direction dominates (on a noise-only line by
//! 23 and 41 % at K = 23 with 2 and 3 stations, 44 and 82 % at K = 6): the expected first
//! singular value is that Wishart's expected first eigenvalue (a seeded Monte Carlo
//! average; exact with one station). Where the fitted band stands well above the noise, as
//! on the development set's records, that bias changes little. It is read at the record's own lines, with the record's own degrees of freedom
//! (its segments' effective number), and fitted as the test fits a lone mode: about the
//! expected spectrum's peak near the first mode, inside the band the drawn structure's other
//! modes leave.
//!
//! Whittle's log-likelihood is linear in the data, so each model's log-likelihood on the
//! expected spectrum is its expected log-likelihood on the record, and the fit's gain there
//! is what the spectrum's shape tells on average at a perfectly identified mode, without the
//! scatter of the estimate. The same fit on the record's own spectrum at that peak and band
//! scatters about it, by the fitted pair's bonus of its three further parameters (about
//! χ²₃/2 on a bare span: the single mode is the pair's limit of no TMD, just outside its
//! mass range, so the χ² is a guide, not exact; and one line per resolution cell overstates
//! the lines' independence, since neighbouring Hann cells correlate: on the development set
//! the bonus is spread 1.3–1.9 times wider).
//!
//! On a hammer test the test reads one spectrum, the whole-record DFT of the free decay from a
//! second before its loudest second ([`spanlab_modal::free_decay_spectrum`]). Its
//! cross-spectral matrix is one outer product (x + n)(x + n)ᴴ of the decay's lines x and the
//! noise's n, so its first singular value is ‖x + n‖², whose expectation is ‖x‖² + L S: the
//! noise-free decay's own s₁ (the solver's accelerations through the sensor without its
//! noise, cut and decimated as the modal analysis cut and decimated the record) plus the L
//! stations' noise density S. Its lines weigh as the test weighs them
//! (`merged_decay_degrees` with two stations or more, 1 with one), and the fit's
//! log-likelihood is again linear in the lines, so the same reading holds.

use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;
use spanlab_identify::DetectionCriteria;
use spanlab_identify::merged_pair::{band_short_of_neighbours, fit_merged_pair};
use spanlab_modal::{
    Excitation, ModalResult, SingularSpectrum, analysis_samples, free_decay_spectrum,
};
use spanlab_model::System;
use spanlab_model::frf::{C64, ambient_acceleration_csd};
use spanlab_signal::SensorModel;

use crate::detection_set::Case;
use crate::error::{Result, invalid};

/// Points of the window kernel's grid per resolution cell (a multiple of every padding the
/// spectra use: 1, 2, 4, 8).
const KERNEL_STEPS_PER_CELL: usize = 16;

/// The kernel's half-width in resolution cells: Hann's |W|² beyond four cells from its
/// centre holds about 1e-5 of its integral.
const KERNEL_HALF_WIDTH_CELLS: usize = 4;

/// Segments drawn per line, over all Monte Carlo draws of the Welch estimate, for its
/// expected first eigenvalue (the draws: this over the record's segments, 8 to 48; the
/// mean's relative scatter about 1/√this, 6 %).
const WISHART_SEGMENTS: usize = 288;

/// The expected spectrum's `merged-pair` fit on one ambient record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpectrumBound {
    /// The fit's statistic on the expected spectrum (None: it declined): the gain less the
    /// Schwarz penalty 1.5 ln n.
    pub statistic: Option<f64>,
    /// The pair's log-likelihood gain over the single mode on the expected spectrum, before
    /// the penalty, nats: the expected gain on the record.
    pub gain: Option<f64>,
    /// Lines fitted (0: declined).
    pub lines: usize,
    /// The best-fitting single mode's damping ratio on the expected spectrum: the damping a
    /// bare span would need to look like the record.
    pub single_damping_ratio: Option<f64>,
    /// Why it declined, or why there is no bound.
    pub declined: Option<String>,
    /// The expected spectrum's peak the fit was centred on, Hz (0: none found).
    pub f_mode_hz: f64,
    /// The same fit's statistic on the record's own spectrum, about the same peak over the
    /// same band (None: it declined there).
    pub record_statistic: Option<f64>,
    /// The median over the fitted band's lines of the record's first singular value over
    /// the expected one: about 1 − 1/(3K) for a Welch estimate of K segments.
    pub record_over_expected: Option<f64>,
}

impl SpectrumBound {
    fn declined(why: impl Into<String>, f_mode_hz: f64) -> Self {
        Self {
            statistic: None,
            gain: None,
            lines: 0,
            single_damping_ratio: None,
            declined: Some(why.into()),
            f_mode_hz,
            record_statistic: None,
            record_over_expected: None,
        }
    }
}

/// The Hann window's spectral kernel |W(ν)|², normalised to unit sum, at ν = m·cell /
/// [`KERNEL_STEPS_PER_CELL`] for |m| up to the half-width, for a window of `nperseg`
/// samples (the cell fs/nperseg). In closed form: the periodic Hann window
/// ½ − ½ cos(2πk/N) is three complex exponentials, so its transform is three Dirichlet
/// kernels D(θ) = Σₖ e^(−iθk) = e^(−iθ(N−1)/2) sin(Nθ/2)/sin(θ/2), at θ and θ ∓ 2π/N.
fn hann_kernel(nperseg: usize) -> Vec<f64> {
    use std::f64::consts::PI;
    let n = nperseg as f64;
    // sin(Nθ/2)/sin(θ/2), N at θ = 0 (mod 2π).
    let dirichlet = |theta: f64| {
        let s = (theta / 2.0).sin();
        if s.abs() < 1e-12 {
            n
        } else {
            (n * theta / 2.0).sin() / s
        }
    };
    // The side kernels' phase relative to the centre's, e^(±iπ(N−1)/N).
    let phase = PI * (n - 1.0) / n;
    let half = (KERNEL_HALF_WIDTH_CELLS * KERNEL_STEPS_PER_CELL) as i64;
    let raw: Vec<f64> = (-half..=half)
        .map(|m| {
            let theta = 2.0 * PI * m as f64 / (KERNEL_STEPS_PER_CELL as f64 * n);
            let (lower, upper) = (
                dirichlet(theta - 2.0 * PI / n),
                dirichlet(theta + 2.0 * PI / n),
            );
            let re = 0.5 * dirichlet(theta) - 0.25 * (lower + upper) * phase.cos();
            let im = -0.25 * (lower - upper) * phase.sin();
            re * re + im * im
        })
        .collect();
    let total: f64 = raw.iter().sum();
    raw.into_iter().map(|v| v / total).collect()
}

/// The largest eigenvalue of a Hermitian matrix.
fn first_eigenvalue(g: DMatrix<C64>) -> f64 {
    g.symmetric_eigenvalues()
        .iter()
        .copied()
        .fold(0.0, f64::max)
}

/// E[λ₁] of the average of `k` outer products z zᴴ of complex Gaussian vectors with
/// covariance `g` (a Welch estimate of `k` segments), over `draws` seeded draws; λ₁(g)
/// itself for one channel, where the average is unbiased.
fn expected_first_eigenvalue(
    g: &DMatrix<C64>,
    k: usize,
    draws: usize,
    rng: &mut ChaCha8Rng,
) -> f64 {
    let l = g.nrows();
    if l == 1 {
        return g[(0, 0)].re;
    }
    let Some(chol) = g.clone().cholesky() else {
        return first_eigenvalue(g.clone());
    };
    let factor = chol.l();
    let one = C64::new(1.0, 0.0);
    // Buffers for the draws: z, y = L z, and the running sum of y yᴴ.
    let mut z = nalgebra::DVector::<C64>::zeros(l);
    let mut y = nalgebra::DVector::<C64>::zeros(l);
    let mut avg = DMatrix::<C64>::zeros(l, l);
    let mut sum = 0.0;
    for _ in 0..draws {
        avg.fill(C64::new(0.0, 0.0));
        for _ in 0..k {
            // E[z zᴴ] = I: real and imaginary parts of variance 1/2.
            for v in z.iter_mut() {
                let (a, b): (f64, f64) = (StandardNormal.sample(rng), StandardNormal.sample(rng));
                *v = C64::new(a, b) * std::f64::consts::FRAC_1_SQRT_2;
            }
            y.gemv(one, &factor, &z, C64::new(0.0, 0.0));
            avg.gerc(one, &y, &y, one);
        }
        sum += first_eigenvalue(&avg / C64::new(k as f64, 0.0));
    }
    sum / draws as f64
}

/// The `merged-pair` fit on the expected spectrum of an ambient `case`, read at the lines
/// and degrees of freedom of `modal` (the record's decision modes); None for a record that
/// is not drawn ambient. Where it cannot be formed (the record not read as ambient, no
/// peak near f1, a model error), the bound says so in `declined`.
pub fn expected_spectrum_bound(
    case: &Case,
    modal: &ModalResult,
    c: &DetectionCriteria,
) -> Option<SpectrumBound> {
    if case.family.excitation != "ambient" {
        return None;
    }
    if modal.excitation != Excitation::Ambient {
        return Some(SpectrumBound::declined(
            "the record was not read as ambient (the test fits another spectrum)",
            0.0,
        ));
    }
    Some(bound(case, modal, c).unwrap_or_else(|e| SpectrumBound::declined(e.to_string(), 0.0)))
}

fn bound(case: &Case, modal: &ModalResult, c: &DetectionCriteria) -> Result<SpectrumBound> {
    let scenario = &case.scenario;
    let system = System::new(scenario)?;
    let phis: Vec<Vec<f64>> = scenario
        .output_stations()
        .iter()
        .map(|(_, place, _)| system.modes.phi_of("stations", place))
        .collect::<std::result::Result<_, _>>()?;
    let phis: Vec<&[f64]> = phis.iter().map(Vec::as_slice).collect();
    let DrawnBand {
        f1,
        free: (below, above),
        lines: (lo, hi),
    } = drawn_band(case, modal, c)?;
    let sp = &modal.spectrum;
    let step_hz = sp.resolution_hz / KERNEL_STEPS_PER_CELL as f64;
    if !(step_hz.is_finite() && step_hz > 0.0 && sp.padding >= 1) {
        return Ok(SpectrumBound::declined(
            "the spectrum has no resolution",
            0.0,
        ));
    }
    let half = (KERNEL_HALF_WIDTH_CELLS * KERNEL_STEPS_PER_CELL) as i64;
    let j0 = (lo / step_hz).floor() as i64 - half;
    let j1 = (hi / step_hz).ceil() as i64 + half;
    let grid: Vec<DMatrix<C64>> = (j0..=j1)
        .map(|j| ambient_acceleration_csd(&system, &scenario.ambient, j as f64 * step_hz, &phis))
        .collect::<std::result::Result<_, _>>()?;
    let kernel = hann_kernel(sp.nperseg);
    let noise = C64::new(case.sensor.noise_psd_m2_per_s4_per_hz(), 0.0);
    let l = phis.len();
    let segments = (sp.effective_segments.round() as usize).max(1);
    let draws = WISHART_SEGMENTS.div_ceil(segments).clamp(8, 48);
    let mut rng = ChaCha8Rng::seed_from_u64(0x5bec_7a11);
    // The fit reads one line per resolution cell, from the first.
    let s1: Vec<f64> = (0..sp.freqs_hz.len())
        .map(|k| {
            let f = sp.freqs_hz[k];
            if k % sp.padding != 0 || f < lo || f > hi {
                return 0.0;
            }
            let centre = (f / step_hz).round() as i64 - j0;
            let mut g = DMatrix::<C64>::identity(l, l) * noise;
            for (m, w) in kernel.iter().enumerate() {
                g += &grid[(centre + m as i64 - half) as usize] * C64::new(*w, 0.0);
            }
            expected_first_eigenvalue(&g, segments, draws, &mut rng)
        })
        .collect();
    Ok(fit_expected(sp, s1, f1, (below, above), None, c))
}

/// Where a bound fits, from the drawn structure, Hz.
struct DrawnBand {
    /// The first mode f1.
    f1: f64,
    /// The band its other modes leave about it within the modal analysis's band (the test
    /// cuts it at the identified ones).
    free: (f64, f64),
    /// Within that, the lines the expected spectrum is formed at: wide enough for a fit
    /// about any peak within `merged_structure_ratio` of f1.
    lines: (f64, f64),
}

/// The [`DrawnBand`] of `case` in `modal`'s band.
fn drawn_band(case: &Case, modal: &ModalResult, c: &DetectionCriteria) -> Result<DrawnBand> {
    let f_modes: Vec<f64> = case
        .scenario
        .structure
        .modes
        .iter()
        .map(|m| m.frequency_hz)
        .collect();
    let f1 = *f_modes
        .first()
        .ok_or_else(|| invalid(format!("{}: the structure has no mode", case.id)))?;
    let (below, above) = band_short_of_neighbours(f1, f_modes[1..].iter().copied(), modal.band_hz);
    let lo = below.max(f1 / c.merged_band_ratio / c.merged_structure_ratio);
    let hi = above.min(f1 * c.merged_band_ratio * c.merged_structure_ratio);
    Ok(DrawnBand {
        f1,
        free: (below, above),
        lines: (lo, hi),
    })
}

/// The expected spectrum's `merged-pair` fit and the record's at the same peak: `s1` is the
/// expected first singular value at the lines of the record's spectrum `sp` (0 outside the
/// fitted band), `f1` the drawn first mode, `(below, above)` the band its drawn neighbours
/// leave, `degrees` what a line weighs (None: `sp`'s segments).
fn fit_expected(
    sp: &SingularSpectrum,
    s1: Vec<f64>,
    f1: f64,
    (below, above): (f64, f64),
    degrees: Option<f64>,
    c: &DetectionCriteria,
) -> SpectrumBound {
    // The peak near the first mode, a local maximum (not a neighbour's rising skirt at the
    // window's edge), and its half-power width.
    let near: Vec<usize> = (0..s1.len())
        .filter(|&k| {
            let f = sp.freqs_hz[k];
            s1[k] > 0.0 && f >= f1 / c.merged_structure_ratio && f <= f1 * c.merged_structure_ratio
        })
        .collect();
    let Some(&k_peak) = near.iter().max_by(|&&a, &&b| s1[a].total_cmp(&s1[b])) else {
        return SpectrumBound::declined("no line near the first mode", 0.0);
    };
    let f_mode_hz = sp.freqs_hz[k_peak];
    if Some(&k_peak) == near.first() || Some(&k_peak) == near.last() {
        return SpectrumBound::declined(
            "no peak near the first mode (the spectrum rises to the window's edge)",
            f_mode_hz,
        );
    }
    let fit_lines: Vec<usize> = (0..s1.len()).filter(|&k| s1[k] > 0.0).collect();
    let half_power = |dir: i64| {
        let pos = fit_lines.iter().position(|&k| k == k_peak).unwrap_or(0) as i64;
        let mut i = pos;
        while i + dir >= 0
            && ((i + dir) as usize) < fit_lines.len()
            && s1[fit_lines[(i + dir) as usize]] > 0.5 * s1[k_peak]
        {
            i += dir;
        }
        sp.freqs_hz[fit_lines[i as usize]]
    };
    let xi_mode = ((half_power(1) - half_power(-1)) / (2.0 * f_mode_hz)).max(1e-3);
    let record = sp.values.first();
    let band = (
        below.max(f_mode_hz / c.merged_band_ratio),
        above.min(f_mode_hz * c.merged_band_ratio),
    );
    let mut ratios: Vec<f64> = fit_lines
        .iter()
        .filter(|&&k| (band.0..=band.1).contains(&sp.freqs_hz[k]))
        .filter_map(|&k| record.map(|r| r[k] / s1[k]))
        .collect();
    ratios.sort_by(f64::total_cmp);
    let record_over_expected = ratios.get(ratios.len() / 2).copied();
    let expected = SingularSpectrum {
        freqs_hz: sp.freqs_hz.clone(),
        values: vec![s1],
        first_vectors: Vec::new(),
        nperseg: sp.nperseg,
        resolution_hz: sp.resolution_hz,
        padding: sp.padding,
        segments: sp.segments,
        effective_segments: sp.effective_segments,
    };
    // One station: the shapes' check is not the spectrum's (a TMD's pair has one shape).
    let fit = |s: &SingularSpectrum| {
        fit_merged_pair(s, f_mode_hz, xi_mode, (below, above), 1, degrees, c)
    };
    let record_statistic = fit(sp).ok().map(|f| f.statistic);
    match fit(&expected) {
        Ok(f) => SpectrumBound {
            statistic: Some(f.statistic),
            gain: Some(f.gain),
            lines: f.lines,
            single_damping_ratio: Some(f.single_damping),
            declined: None,
            f_mode_hz,
            record_statistic,
            record_over_expected,
        },
        Err(d) => SpectrumBound {
            record_statistic,
            record_over_expected,
            ..SpectrumBound::declined(d.text(), f_mode_hz)
        },
    }
}

/// The `merged-pair` fit on the expected whole-record spectrum of a hammer `case`'s free
/// decay, read at the lines of `modal`'s decay spectrum (the record's decision modes); None
/// for a record that is not drawn as a hammer test. `clean`: the record's structure
/// channels before the sensor (the solver's accelerations, m/s², at `fs_sim_hz`). Where it
/// cannot be formed (the record not read as a free decay, no peak near f1, a model error),
/// the bound says so in `declined`.
pub fn expected_decay_bound(
    case: &Case,
    modal: &ModalResult,
    clean: &[Vec<f64>],
    fs_sim_hz: f64,
    c: &DetectionCriteria,
) -> Option<SpectrumBound> {
    if case.family.excitation != "hammer" {
        return None;
    }
    let Some(sp) = modal
        .decay_spectrum
        .as_ref()
        .filter(|_| modal.excitation == Excitation::FreeDecay)
    else {
        return Some(SpectrumBound::declined(
            "the record was not read as a free decay (the test fits another spectrum)",
            0.0,
        ));
    };
    Some(
        decay_bound(case, modal, sp, clean, fs_sim_hz, c)
            .unwrap_or_else(|e| SpectrumBound::declined(e.to_string(), 0.0)),
    )
}

fn decay_bound(
    case: &Case,
    modal: &ModalResult,
    sp: &SingularSpectrum,
    clean: &[Vec<f64>],
    fs_sim_hz: f64,
    c: &DetectionCriteria,
) -> Result<SpectrumBound> {
    let DrawnBand {
        f1,
        free: (below, above),
        lines: (lo, hi),
    } = drawn_band(case, modal, c)?;
    // The sensor without its noise and quantisation: its decimation and range alone.
    let quiet = SensorModel {
        noise_density_g_per_sqrt_hz: 0.0,
        resolution_bits: 0,
        ..case.sensor.clone()
    };
    let n = sp.nperseg;
    let channels: Vec<Vec<f64>> = clean
        .iter()
        .map(|x| {
            let y = quiet.measure(x, fs_sim_hz, 0)?;
            let mean = y.iter().sum::<f64>() / y.len().max(1) as f64;
            let y = analysis_samples(&y, mean, modal.decimation);
            if y.len() < n {
                return Err(invalid(format!(
                    "{}: the noise-free channel has {} samples, the decay spectrum {n}",
                    case.id,
                    y.len()
                )));
            }
            Ok(y[y.len() - n..].to_vec())
        })
        .collect::<Result<_>>()?;
    let views: Vec<&[f64]> = channels.iter().map(Vec::as_slice).collect();
    let decay = free_decay_spectrum(&views, modal.analysis_fs_hz())?;
    let noise = views.len() as f64 * case.sensor.noise_psd_m2_per_s4_per_hz();
    let s1: Vec<f64> = decay.values[0]
        .iter()
        .zip(&sp.freqs_hz)
        .map(|(v, f)| {
            if (lo..=hi).contains(f) {
                v + noise
            } else {
                0.0
            }
        })
        .collect();
    let degrees = c.decay_line_degrees(views.len());
    Ok(fit_expected(sp, s1, f1, (below, above), Some(degrees), c))
}

#[cfg(test)]
mod tests {
    use super::*;
    use spanlab_signal::Window;

    /// The closed-form kernel against the window's transform summed sample by sample, and
    /// its half-power width: 1.44 cells for Hann.
    #[test]
    fn the_hann_kernel_is_the_windows_transform() {
        for n in [64usize, 1000, 4096] {
            let w = Window::Hann.coefficients(n);
            let half = (KERNEL_HALF_WIDTH_CELLS * KERNEL_STEPS_PER_CELL) as i64;
            let naive: Vec<f64> = (-half..=half)
                .map(|m| {
                    let nu = m as f64 / (KERNEL_STEPS_PER_CELL * n) as f64;
                    let (re, im) = w.iter().enumerate().fold((0.0, 0.0), |(re, im), (k, v)| {
                        let a = 2.0 * std::f64::consts::PI * nu * k as f64;
                        (re + v * a.cos(), im - v * a.sin())
                    });
                    re * re + im * im
                })
                .collect();
            let total: f64 = naive.iter().sum();
            let kernel = hann_kernel(n);
            for (k, (a, b)) in kernel.iter().zip(&naive).enumerate() {
                assert!(
                    (a - b / total).abs() < 1e-9 * kernel[half as usize],
                    "N {n}, {k}: {a} {b}"
                );
            }
            let peak = kernel[half as usize];
            let above = kernel.iter().filter(|v| **v >= 0.5 * peak).count();
            let cells = above as f64 / KERNEL_STEPS_PER_CELL as f64;
            assert!(
                (cells - 1.44).abs() < 0.1,
                "N {n}: half-power width {cells} cells"
            );
        }
    }
}
