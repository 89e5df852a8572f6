//! Record-level feature rows for classifiers: the evidence that needs all of a record's
//! structure channels at once (its modes and their shapes, the blind two-DOF fit and its
//! likelihood ratio, the plateau of the channels' mean PSD around the fundamental), which no
//! per-channel PSD feature can give.
//!
//! Nothing in a row assumes the configured beam: frequencies come from the record's own
//! modes; where an f0 prior was given, `f0_prior_hz` says so. The columns and their order
//! are [`RecordFeatures::cells`]'s (the README's record-level column table).

use serde::Serialize;
use spanlab_modal::{ModalResult, mac};
use spanlab_model::Labels;
use spanlab_signal::{WelchConfig, welch};

use crate::analysis::ChannelAnalysis;
use crate::blind::{Estimate, F0Prior, TmdDecision};
use crate::two_dof::single_mode_shape;

/// The schema of the record-level table (in the Parquet metadata key `spanlab.schema`).
pub const RECORD_SCHEMA: &str = "spanlab.record-features/6";

/// Modes reported per record (ascending in frequency from the lowest in the band).
pub const MODES_PER_RECORD: usize = 4;

/// The tests of the blind decision that get an `llr_<test>` column, in order.
pub const EVIDENCE_TESTS: [&str; 13] = [
    "shape",
    "design",
    "damping",
    "spectrum",
    "trough",
    "structure-damping",
    "prior",
    "psd-split",
    "single-mode",
    "damping-ceiling",
    "relative-damping",
    "merged-pair",
    "modes",
];

/// One identified mode, as a row carries it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModeSummary {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio (None: not identified).
    pub damping_ratio: Option<f64>,
    /// Standard deviation of the frequency over the mode's stable poles, relative to it.
    pub frequency_spread: f64,
}

/// The shape of the channels' mean PSD around the fundamental, at a resolution of 1 % of
/// f0: a lone mode is a narrow peak; a TMD pair two peaks with a dip between; a Den Hartog
/// TMD a wide flat plateau.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Plateau {
    /// The strongest PSD line within [0.7, 1.4] f0, Hz.
    pub peak_hz: f64,
    /// The contiguous width where the mean PSD stays above half its peak, over the peak's
    /// frequency (≈ 2ξ for a lone mode, when the resolution allows).
    pub half_power_width: f64,
    /// The same at -10 dB.
    pub width_10db: f64,
    /// Local maxima within 6 dB of the peak in [0.7, 1.4] f0.
    pub peaks_within_6db: u64,
    /// The deepest dip between the two strongest of those, dB below the lower of them (0:
    /// one peak).
    pub dip_db: f64,
    /// The single mode that fits the plateau best.
    pub single_mode: Option<SingleMode>,
}

/// A single mode fitted to the plateau.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SingleMode {
    /// Its frequency, Hz.
    pub frequency_hz: f64,
    /// Its damping ratio.
    pub damping_ratio: f64,
    /// The RMS misfit over the plateau, dB.
    pub misfit_db: f64,
}

/// One record-level row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordFeatures {
    /// Record identifier.
    pub record: String,
    /// Labels (truth), where known.
    pub labels: Labels,
    /// Structure channels (stations) used.
    pub stations: u64,
    /// Sampling rate, Hz.
    pub fs_hz: f64,
    /// Record length, s.
    pub duration_s: f64,
    /// The f0 prior given (None: blind).
    pub f0_prior_hz: Option<f64>,
    /// The bare fundamental the PSD evidence was scored against, Hz (blind: the record's).
    pub f0_hz: f64,
    /// Modes identified in the band.
    pub modes_in_band: u64,
    /// The lowest modes.
    pub modes: [Option<ModeSummary>; MODES_PER_RECORD],
    /// MAC between the two lowest modes.
    pub mac_modes_1_2: Option<f64>,
    /// The decision.
    pub decision: TmdDecision,
    /// The channels' median free-decay damping ratio at their fundamental.
    pub free_decay_damping_ratio: Option<f64>,
    /// The median r² of those envelope fits.
    pub free_decay_fit_r2: Option<f64>,
    /// The mean PSD's shape around f0.
    pub plateau: Option<Plateau>,
}

/// A table cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A number (null: None).
    Num(Option<f64>),
    /// A count.
    Count(u64),
    /// A flag (null: None).
    Flag(Option<bool>),
    /// Text (null: None).
    Text(Option<String>),
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// The record-level row of one record.
///
/// `structure` are the analyses of its structure channels, `modes` its modal analysis
/// (None: none was possible), `decision` the blind decision on them, `f0_hz` the bare
/// fundamental its PSD evidence used and `prior` the f0 prior, if any.
#[allow(clippy::too_many_arguments)]
pub fn record_features(
    record: &str,
    labels: &Labels,
    fs_hz: f64,
    structure: &[&ChannelAnalysis],
    modes: Option<&ModalResult>,
    decision: &TmdDecision,
    f0_hz: f64,
    prior: Option<F0Prior>,
) -> RecordFeatures {
    let duration_s = structure
        .first()
        .map_or(0.0, |a| a.samples.len() as f64 / fs_hz);
    let found = modes.map_or(&[][..], |m| &m.modes[..]);
    let mut slots = [None; MODES_PER_RECORD];
    for (slot, m) in slots.iter_mut().zip(found) {
        *slot = Some(ModeSummary {
            frequency_hz: m.frequency_hz,
            damping_ratio: m.damping_ratio,
            frequency_spread: m.frequency_std_hz / m.frequency_hz,
        });
    }
    let mac_modes_1_2 = match found {
        [a, b, ..] => Some(mac(&a.shape_c64(), &b.shape_c64())),
        _ => None,
    };
    let decays: Vec<_> = structure
        .iter()
        .filter_map(|a| a.fundamental.free_decay)
        .collect();
    RecordFeatures {
        record: record.to_string(),
        labels: labels.clone(),
        stations: structure.len() as u64,
        fs_hz,
        duration_s,
        f0_prior_hz: prior.map(|p| p.f0_hz),
        f0_hz,
        modes_in_band: found.len() as u64,
        modes: slots,
        mac_modes_1_2,
        decision: decision.clone(),
        free_decay_damping_ratio: median(decays.iter().map(|d| d.damping_ratio).collect()),
        free_decay_fit_r2: median(decays.iter().map(|d| d.r_squared).collect()),
        plateau: plateau(structure, f0_hz),
    }
}

/// Frequency resolution of the plateau's PSD, as a fraction of f0 (a light TMD's pair is
/// f0·√μ apart: 7 % at μ = 0.005).
const FINE_RESOLUTION: f64 = 0.01;

/// The channels' mean PSD around f0 at a resolution of [`FINE_RESOLUTION`]·f0 or finer (Welch,
/// Hann, half overlap, segments of the next power of two of samples, so that a sweep plans a
/// few FFT lengths; coarser when the record is shorter than four such segments), each
/// channel scaled to its own peak in [0.7, 1.4] f0. Returns the band's frequencies and
/// values.
fn fine_mean_psd(structure: &[&ChannelAnalysis], f0_hz: f64) -> Option<(Vec<f64>, Vec<f64>)> {
    let first = structure.first()?;
    let fs = first.fs_hz;
    if !(f0_hz.is_finite() && f0_hz > 0.0 && 1.4 * f0_hz < 0.5 * fs) {
        return None;
    }
    let n = first.samples.len();
    let want = ((fs / (FINE_RESOLUTION * f0_hz)).ceil() as usize).next_power_of_two();
    // The largest power of two that still gives four segments.
    let quarter = (n / 4).max(1);
    let fits = 1usize << (usize::BITS - 1 - quarter.leading_zeros());
    let nperseg = want.min(fits).max(16);
    if n < nperseg {
        return None;
    }
    let cfg = WelchConfig {
        nperseg,
        ..WelchConfig::default()
    };
    let (lo, hi) = (0.7 * f0_hz, 1.4 * f0_hz);
    let mut freqs = Vec::new();
    let mut mean: Vec<f64> = Vec::new();
    for a in structure {
        let psd = welch(&a.samples, fs, &cfg).ok()?;
        let band: Vec<usize> = (0..psd.freqs_hz.len())
            .filter(|&k| (lo..=hi).contains(&psd.freqs_hz[k]))
            .collect();
        if band.len() < 5 {
            return None;
        }
        let top = band.iter().map(|&k| psd.values[k]).fold(0.0, f64::max);
        if top <= 0.0 {
            continue;
        }
        if mean.is_empty() {
            freqs = band.iter().map(|&k| psd.freqs_hz[k]).collect();
            mean = vec![0.0; band.len()];
        }
        for (m, &k) in mean.iter_mut().zip(&band) {
            *m += psd.values[k] / top;
        }
    }
    (!mean.is_empty()).then_some((freqs, mean))
}

fn plateau(structure: &[&ChannelAnalysis], f0_hz: f64) -> Option<Plateau> {
    let (f, mean) = fine_mean_psd(structure, f0_hz)?;
    let df = f[1] - f[0];
    let k0 = (0..mean.len()).max_by(|a, b| mean[*a].total_cmp(&mean[*b]))?;
    let top = mean[k0];
    if top <= 0.0 {
        return None;
    }
    let width = |level: f64| {
        let (mut a, mut b) = (k0, k0);
        while a > 0 && mean[a - 1] >= level * top {
            a -= 1;
        }
        while b + 1 < mean.len() && mean[b + 1] >= level * top {
            b += 1;
        }
        // One bin more than the span: a lone bin is one bin wide.
        (f[b] - f[a] + df) / f[k0]
    };
    let maxima: Vec<usize> = (1..mean.len().saturating_sub(1))
        .filter(|&k| mean[k] > mean[k - 1] && mean[k] >= mean[k + 1])
        .filter(|&k| mean[k] >= top * 10f64.powf(-0.6))
        .collect();
    let mut strongest = maxima.clone();
    strongest.sort_by(|a, b| mean[*b].total_cmp(&mean[*a]));
    let dip_db = match strongest[..] {
        [a, b, ..] => {
            let (l, r) = (a.min(b), a.max(b));
            let floor = mean[l..=r].iter().copied().fold(f64::INFINITY, f64::min);
            10.0 * (mean[a].min(mean[b]) / floor.max(f64::MIN_POSITIVE)).log10()
        }
        _ => 0.0,
    };
    let single = single_mode_fit(&f, &mean, f[k0]);
    Some(Plateau {
        peak_hz: f[k0],
        half_power_width: width(0.5),
        width_10db: width(0.1),
        peaks_within_6db: maxima.len() as u64,
        dip_db,
        single_mode: single,
    })
}

/// The best single mode over the plateau: A·r⁴/((1 − r²)² + (2ξr)²) + N (a mode's
/// acceleration under white force, over a flat floor), r = f/f_n, by a grid over f_n
/// (±15 % of the peak) and ξ (0.1–30 %, log-spaced) with A, N ≥ 0 by weighted least squares
/// (relative errors). A TMD's merged pair is flatter on top and steeper on the skirts than
/// any single mode: its misfit is larger.
fn single_mode_fit(f: &[f64], s: &[f64], peak_hz: f64) -> Option<SingleMode> {
    // The best point: its misfit, its sum of squared log ratios, the mode.
    let mut best: Option<(f64, f64, SingleMode)> = None;
    // One buffer for the shape at every grid point; the spectrum's logarithms once.
    let mut g = vec![0.0; f.len()];
    let ln_s: Vec<f64> = s.iter().map(|v| v.max(f64::MIN_POSITIVE).ln()).collect();
    // The weights of the relative errors, 1/S², once.
    let weights: Vec<f64> = s
        .iter()
        .map(|sk| 1.0 / (sk * sk).max(f64::MIN_POSITIVE))
        .collect();
    let db_per_neper = 10.0 / std::f64::consts::LN_10;
    for i in 0..=60 {
        let fn_hz = peak_hz * (0.85 + 0.3 * i as f64 / 60.0);
        for j in 0..=40 {
            let xi = 0.001 * 300f64.powf(j as f64 / 40.0);
            for (gk, &fk) in g.iter_mut().zip(f) {
                *gk = single_mode_shape(fk / fn_hz, xi);
            }
            // Minimise Σ ((A g + N − S)/S)²: normal equations in (A, N).
            let (mut gg, mut gn, mut nn, mut gs, mut ns) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for ((gk, sk), &w) in g.iter().zip(s).zip(&weights) {
                gg += w * gk * gk;
                gn += w * gk;
                nn += w;
                gs += w * gk * sk;
                ns += w * sk;
            }
            let det = gg * nn - gn * gn;
            let (mut amp, mut floor) = if det.abs() > 1e-300 {
                ((gs * nn - gn * ns) / det, (gg * ns - gn * gs) / det)
            } else {
                (0.0, 0.0)
            };
            if floor < 0.0 || amp < 0.0 {
                floor = 0.0;
                amp = (gs / gg).max(0.0);
            }
            // The squared log misfit, line by line; a point whose partial sum already
            // exceeds the best point's whole sum cannot win (the terms are not negative),
            // and is left there.
            let mut sum = 0.0f64;
            let mut beaten = false;
            for (gk, lk) in g.iter().zip(&ln_s) {
                sum += ((amp * gk + floor).max(f64::MIN_POSITIVE).ln() - lk).powi(2);
                if best.as_ref().is_some_and(|(_, b, _)| sum > *b) {
                    beaten = true;
                    break;
                }
            }
            if beaten {
                continue;
            }
            let misfit = db_per_neper * (sum / g.len() as f64).sqrt();
            if best.as_ref().is_none_or(|(m, _, _)| misfit < *m) {
                best = Some((
                    misfit,
                    sum,
                    SingleMode {
                        frequency_hz: fn_hz,
                        damping_ratio: xi,
                        misfit_db: misfit,
                    },
                ));
            }
        }
    }
    best.map(|(_, _, m)| m)
}

fn value(e: &Option<Estimate>) -> Cell {
    Cell::Num(e.map(|e| e.value))
}

fn interval(e: &Option<Estimate>) -> [Cell; 2] {
    [Cell::Num(e.map(|e| e.lo)), Cell::Num(e.map(|e| e.hi))]
}

impl RecordFeatures {
    /// The cells of a row with nothing found: the table's columns and kinds.
    pub fn empty_cells() -> Vec<(String, Cell)> {
        let none = TmdDecision::undecided(String::new(), Vec::new());
        record_features(
            "",
            &Labels::default(),
            1.0,
            &[],
            None,
            &none,
            f64::NAN,
            None,
        )
        .cells()
    }

    /// The row's cells, named, in the table's column order.
    pub fn cells(&self) -> Vec<(String, Cell)> {
        let l = &self.labels;
        let d = &self.decision;
        let mut c: Vec<(String, Cell)> = vec![
            ("record".into(), Cell::Text(Some(self.record.clone()))),
            ("level".into(), Cell::Text(Some("record".into()))),
            ("tmd_present".into(), Cell::Flag(l.tmd_present)),
            ("family".into(), Cell::Text(l.family.clone())),
            ("excitation".into(), Cell::Text(l.excitation.clone())),
            ("close_modes".into(), Cell::Flag(l.close_modes)),
            (
                "structure_frequency_hz".into(),
                Cell::Num(l.structure_frequency_hz),
            ),
            ("tmd_frequency_hz".into(), Cell::Num(l.tmd_frequency_hz)),
            ("tmd_mass_ratio".into(), Cell::Num(l.tmd_mass_ratio)),
            ("tmd_tuning_ratio".into(), Cell::Num(l.tmd_tuning_ratio)),
            (
                "tmd_damping_over_optimal".into(),
                Cell::Num(l.tmd_damping_over_optimal),
            ),
            ("tmd_damping_ratio".into(), Cell::Num(l.tmd_damping_ratio)),
            ("stations".into(), Cell::Count(self.stations)),
            ("fs_hz".into(), Cell::Num(Some(self.fs_hz))),
            ("duration_s".into(), Cell::Num(Some(self.duration_s))),
            ("f0_prior_hz".into(), Cell::Num(self.f0_prior_hz)),
            ("f0_hz".into(), Cell::Num(Some(self.f0_hz))),
            ("modes_in_band".into(), Cell::Count(self.modes_in_band)),
        ];
        for (k, m) in self.modes.iter().enumerate() {
            let n = k + 1;
            c.push((format!("mode{n}_hz"), Cell::Num(m.map(|m| m.frequency_hz))));
            c.push((
                format!("mode{n}_damping_ratio"),
                Cell::Num(m.and_then(|m| m.damping_ratio)),
            ));
            c.push((
                format!("mode{n}_frequency_spread"),
                Cell::Num(m.map(|m| m.frequency_spread)),
            ));
        }
        let ratio = match (self.modes[0], self.modes[1]) {
            (Some(a), Some(b)) => Some(b.frequency_hz / a.frequency_hz),
            _ => None,
        };
        c.push(("mode2_over_mode1".into(), Cell::Num(ratio)));
        c.push(("mac_modes_1_2".into(), Cell::Num(self.mac_modes_1_2)));
        c.push(("pair_low_hz".into(), Cell::Num(d.pair_hz.map(|p| p.0))));
        c.push(("pair_high_hz".into(), Cell::Num(d.pair_hz.map(|p| p.1))));
        c.push(("pair_mac".into(), Cell::Num(d.mac)));
        for (name, e) in [
            ("fit_f_structure_hz", &d.f_structure_hz),
            ("fit_f_tmd_hz", &d.f_tmd_hz),
            ("fit_mass_ratio", &d.modal_mass_ratio),
            ("fit_tmd_damping_ratio", &d.tmd_damping_ratio),
            ("fit_tuning_ratio", &d.tuning_ratio),
            ("fit_damping_over_optimal", &d.damping_over_optimal),
        ] {
            let [lo, hi] = interval(e);
            c.push((name.into(), value(e)));
            c.push((format!("{name}_lo"), lo));
            c.push((format!("{name}_hi"), hi));
        }
        c.push((
            "fit_structure_damping_ratio".into(),
            Cell::Num(d.structure_damping_ratio),
        ));
        c.push((
            "log_likelihood_ratio".into(),
            Cell::Num(Some(d.log_likelihood_ratio)),
        ));
        for t in EVIDENCE_TESTS {
            let llr: Vec<f64> = d
                .evidence
                .iter()
                .filter(|e| e.test == t)
                .map(|e| e.llr)
                .collect();
            c.push((
                format!("llr_{}", t.replace('-', "_")),
                Cell::Num((!llr.is_empty()).then(|| llr.iter().sum())),
            ));
        }
        let merged = d.merged_pair;
        c.push((
            "merged_pair_statistic".into(),
            Cell::Num(merged.map(|m| m.statistic)),
        ));
        c.push((
            "merged_pair_mac".into(),
            Cell::Num(merged.and_then(|m| m.mac)),
        ));
        c.push((
            "merged_pair_mass_ratio".into(),
            Cell::Num(merged.map(|m| m.sys.mass_ratio)),
        ));
        c.push(("tmd_probability".into(), Cell::Num(Some(d.probability))));
        c.push(("tmd_detected".into(), Cell::Flag(Some(d.present))));
        c.push(("verdict".into(), Cell::Text(Some(d.verdict.key().into()))));
        c.push((
            "free_decay_damping_ratio".into(),
            Cell::Num(self.free_decay_damping_ratio),
        ));
        c.push((
            "free_decay_fit_r2".into(),
            Cell::Num(self.free_decay_fit_r2),
        ));
        let p = self.plateau;
        c.push((
            "psd_peak_over_f0".into(),
            Cell::Num(p.map(|p| p.peak_hz / self.f0_hz)),
        ));
        c.push((
            "psd_half_power_width".into(),
            Cell::Num(p.map(|p| p.half_power_width)),
        ));
        c.push(("psd_width_10db".into(), Cell::Num(p.map(|p| p.width_10db))));
        c.push((
            "psd_peaks_within_6db".into(),
            Cell::Num(p.map(|p| p.peaks_within_6db as f64)),
        ));
        c.push(("psd_dip_db".into(), Cell::Num(p.map(|p| p.dip_db))));
        let m = p.and_then(|p| p.single_mode);
        c.push((
            "single_mode_over_f0".into(),
            Cell::Num(m.map(|m| m.frequency_hz / self.f0_hz)),
        ));
        c.push((
            "single_mode_damping_ratio".into(),
            Cell::Num(m.map(|m| m.damping_ratio)),
        ));
        c.push((
            "single_mode_misfit_db".into(),
            Cell::Num(m.map(|m| m.misfit_db)),
        ));
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::two_dof::{TwoDof, den_hartog, structure_accelerance};

    /// The plateau band [0.7, 1.4] f0 at a resolution of f0/100.
    fn band(f0: f64) -> Vec<f64> {
        (0..=70).map(|k| f0 * (0.7 + 0.01 * k as f64)).collect()
    }

    fn single_mode(f: &[f64], fn_hz: f64, xi: f64) -> Vec<f64> {
        f.iter()
            .map(|&fk| single_mode_shape(fk / fn_hz, xi))
            .collect()
    }

    fn peak(f: &[f64], s: &[f64]) -> f64 {
        let k = (0..s.len())
            .max_by(|a, b| s[*a].total_cmp(&s[*b]))
            .expect("bins");
        f[k]
    }

    #[test]
    fn a_lone_mode_is_fitted_by_its_own_frequency_and_damping() {
        let f = band(10.0);
        for xi in [0.005, 0.02, 0.05] {
            let s = single_mode(&f, 10.0, xi);
            let m = single_mode_fit(&f, &s, peak(&f, &s)).expect("fit");
            assert!((m.frequency_hz / 10.0 - 1.0).abs() < 0.006, "{m:?}");
            // The damping grid's steps are 15 % apart.
            assert!((m.damping_ratio / xi - 1.0).abs() < 0.1, "xi {xi}: {m:?}");
            assert!(m.misfit_db < 0.3, "xi {xi}: {m:?}");
        }
    }

    #[test]
    fn a_den_hartog_pair_misfits_any_single_mode() {
        let f = band(10.0);
        for mu in [0.01, 0.05] {
            let (q, xi_opt) = den_hartog(mu);
            let sys = TwoDof {
                f_structure_hz: 10.0,
                structure_damping_ratio: 0.01,
                f_tmd_hz: 10.0 * q,
                tmd_damping_ratio: xi_opt,
                mass_ratio: mu,
            };
            let s: Vec<f64> = f
                .iter()
                .map(|&fk| structure_accelerance(&sys, fk).powi(2))
                .collect();
            let pair = single_mode_fit(&f, &s, peak(&f, &s)).expect("fit");
            // The same structure without its TMD: one mode, fitted closely.
            let bare = single_mode(&f, 10.0, 0.01);
            let lone = single_mode_fit(&f, &bare, peak(&f, &bare)).expect("fit");
            assert!(pair.misfit_db > 1.0, "mu {mu}: {pair:?}");
            assert!(
                pair.misfit_db > 4.0 * lone.misfit_db,
                "mu {mu}: {pair:?} vs {lone:?}"
            );
        }
    }
}
