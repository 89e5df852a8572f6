//! What an ambient record's spectrum could tell at best: the blind decision's `merged-pair`
//! statistic ([`spanlab_identify::merged_pair`]) on the record's *expected* first singular
//! value instead of its Welch estimate.
//!
//! The expected cross-spectral matrix at the stations is the closed form H G_FF Hᴴ of the
//! drawn system ([`spanlab_model::frf::ambient_acceleration_csd`]) smoothed by the Welch
//! window's kernel |W(ν)|² (Hann, the record's segment length), plus the sensors' white
//! noise on its diagonal. Its first eigenvalue is read at the record's own lines, with the
//! record's own degrees of freedom (its segments' effective number), and fitted as the test
//! fits a lone mode: about the expected spectrum's peak near the first mode, inside the band
//! the drawn structure's other modes leave. Whittle's log-likelihood is linear in the data,
//! so each model's log-likelihood on the expected spectrum is its expected log-likelihood on
//! the record, and the statistic is what the test reads on average, at a perfectly
//! identified mode, without the scatter of the estimate. A TMD whose statistic is ≤ 0 there
//! leaves its mode's spectrum as one mode's: the shape test cannot find it on any draw but
//! by chance. (The first eigenvalue of the expected matrix is a little below the expected
//! first eigenvalue of the estimate where noise dominates: the bound ignores that bias.)

use nalgebra::DMatrix;
use serde::Serialize;
use spanlab_identify::DetectionCriteria;
use spanlab_identify::merged_pair::fit_merged_pair;
use spanlab_modal::{ModalResult, SingularSpectrum};
use spanlab_model::System;
use spanlab_model::frf::{C64, ambient_acceleration_csd};
use spanlab_signal::sensor::G_M_PER_S2;

use crate::detection_set::Case;
use crate::error::{Result, invalid};

/// Points of the window kernel's grid per resolution cell.
const KERNEL_STEPS_PER_CELL: usize = 16;

/// The kernel's half-width in resolution cells: Hann's |W|² beyond four cells from its
/// centre holds less than 1e-4 of its integral.
const KERNEL_HALF_WIDTH_CELLS: usize = 4;

/// The expected spectrum's `merged-pair` test on one ambient record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpectrumBound {
    /// The test's statistic on the expected spectrum (None: it declined): the gain less
    /// the Schwarz penalty 1.5 ln n.
    pub statistic: Option<f64>,
    /// The pair's log-likelihood gain over the single mode on the expected spectrum,
    /// before the penalty: the expected log-likelihood ratio of the best-fitting pair
    /// against the best-fitting single mode (a Kullback–Leibler divergence, nats).
    pub gain: Option<f64>,
    /// Lines fitted.
    pub lines: usize,
    /// The best-fitting single mode's damping ratio on the expected spectrum: the
    /// damping a bare span would need to look like the record (None: declined).
    pub single_damping_ratio: Option<f64>,
    /// Why it declined.
    pub declined: Option<String>,
    /// The expected spectrum's peak the test was centred on, Hz.
    pub f_mode_hz: f64,
    /// The same test on the record's own spectrum, about the same peak over the same lines
    /// (None: it declined there): it scatters about `statistic` plus the fit's bonus of its
    /// three further parameters (a χ²₃/2 variable, mean 1.5, under a bare span).
    pub record_statistic: Option<f64>,
}

/// The Hann window's spectral kernel |W(ν)|², normalised to unit sum, at ν = m·cell /
/// [`KERNEL_STEPS_PER_CELL`] for |m| up to the half-width, for a window of `nperseg`
/// samples (the cell fs/nperseg).
fn hann_kernel(nperseg: usize) -> Vec<f64> {
    use std::f64::consts::PI;
    let n = nperseg as f64;
    let half = (KERNEL_HALF_WIDTH_CELLS * KERNEL_STEPS_PER_CELL) as i64;
    let w: Vec<f64> = (0..nperseg)
        .map(|k| 0.5 * (1.0 - (2.0 * PI * k as f64 / n).cos()))
        .collect();
    let raw: Vec<f64> = (-half..=half)
        .map(|m| {
            // ν / fs in cycles per sample.
            let nu = m as f64 / (KERNEL_STEPS_PER_CELL as f64 * n);
            let (re, im) = w.iter().enumerate().fold((0.0, 0.0), |(re, im), (k, v)| {
                let a = 2.0 * PI * nu * k as f64;
                (re + v * a.cos(), im - v * a.sin())
            });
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

/// The `merged-pair` test on the expected spectrum of an ambient `case`, read at the lines
/// and degrees of freedom of `modal` (the record's decision modes); None for a record that
/// is not ambient.
pub fn expected_spectrum_bound(
    case: &Case,
    modal: &ModalResult,
    c: &DetectionCriteria,
) -> Result<Option<SpectrumBound>> {
    if case.family.excitation != "ambient" {
        return Ok(None);
    }
    let scenario = &case.scenario;
    let system = System::new(scenario)?;
    let phis: Vec<Vec<f64>> = scenario
        .output_stations()
        .iter()
        .map(|(_, place, _)| system.modes.phi_of("stations", place))
        .collect::<std::result::Result<_, _>>()?;
    let phis: Vec<&[f64]> = phis.iter().map(Vec::as_slice).collect();
    let f_modes: Vec<f64> = scenario
        .structure
        .modes
        .iter()
        .map(|m| m.frequency_hz)
        .collect();
    let f1 = *f_modes
        .first()
        .ok_or_else(|| invalid(format!("{}: the structure has no mode", case.id)))?;
    // The band the other modes leave, as the test cuts it at identified neighbours.
    let below = f_modes
        .iter()
        .filter(|&&g| g < f1)
        .fold(modal.band_hz.0, |a, g| a.max((g * f1).sqrt()));
    let above = f_modes
        .iter()
        .filter(|&&g| g > f1)
        .fold(modal.band_hz.1, |a, g| a.min((g * f1).sqrt()));
    let sp = &modal.spectrum;
    let lo = below.max(f1 / c.merged_band_ratio / c.merged_structure_ratio);
    let hi = above.min(f1 * c.merged_band_ratio * c.merged_structure_ratio);
    let step_hz = sp.resolution_hz / KERNEL_STEPS_PER_CELL as f64;
    let half = (KERNEL_HALF_WIDTH_CELLS * KERNEL_STEPS_PER_CELL) as i64;
    let j0 = (lo / step_hz).floor() as i64 - half;
    let j1 = (hi / step_hz).ceil() as i64 + half;
    let grid: Vec<DMatrix<C64>> = (j0..=j1)
        .map(|j| ambient_acceleration_csd(&system, &scenario.ambient, j as f64 * step_hz, &phis))
        .collect::<std::result::Result<_, _>>()?;
    let kernel = hann_kernel(sp.nperseg);
    let noise_psd = (case.sensor.noise_density_g_per_sqrt_hz * G_M_PER_S2).powi(2);
    let l = phis.len();
    let s1: Vec<f64> = sp
        .freqs_hz
        .iter()
        .map(|&f| {
            if f < lo || f > hi {
                return 0.0;
            }
            let centre = (f / step_hz).round() as i64 - j0;
            let mut g = DMatrix::<C64>::identity(l, l) * C64::new(noise_psd, 0.0);
            for (m, w) in kernel.iter().enumerate() {
                g += &grid[(centre + m as i64 - half) as usize] * C64::new(*w, 0.0);
            }
            first_eigenvalue(g)
        })
        .collect();
    // The peak near the first mode and its half-power width.
    let near = |f: f64| f >= f1 / c.merged_structure_ratio && f <= f1 * c.merged_structure_ratio;
    let Some(k_peak) = (0..s1.len())
        .filter(|&k| near(sp.freqs_hz[k]) && s1[k] > 0.0)
        .max_by(|&a, &b| s1[a].total_cmp(&s1[b]))
    else {
        return Ok(None);
    };
    let f_mode_hz = sp.freqs_hz[k_peak];
    let half_power = |dir: i64| {
        let mut k = k_peak as i64;
        while k + dir >= 0
            && ((k + dir) as usize) < s1.len()
            && s1[(k + dir) as usize] > 0.5 * s1[k_peak]
        {
            k += dir;
        }
        sp.freqs_hz[k as usize]
    };
    let xi_mode = ((half_power(1) - half_power(-1)) / (2.0 * f_mode_hz)).max(1e-3);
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
    let fit =
        |s: &SingularSpectrum| fit_merged_pair(s, f_mode_hz, xi_mode, (below, above), 1, None, c);
    let record_statistic = fit(sp).ok().map(|f| f.statistic);
    Ok(Some(match fit(&expected) {
        Ok(f) => SpectrumBound {
            statistic: Some(f.statistic),
            gain: Some(f.gain),
            lines: f.lines,
            single_damping_ratio: Some(f.single_damping),
            declined: None,
            f_mode_hz,
            record_statistic,
        },
        Err(d) => SpectrumBound {
            statistic: None,
            gain: None,
            lines: 0,
            single_damping_ratio: None,
            declined: Some(d.text().to_string()),
            f_mode_hz,
            record_statistic,
        },
    }))
}
