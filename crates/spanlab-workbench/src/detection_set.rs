//! The labelled development set of the blind TMD decision: a spec (`datasets/tmd-detection.toml`)
//! that spanlab draws records from (seeded, never stored), the decision on each, and the
//! report: accuracy by family, the probability's calibration (expected calibration error
//! and a reliability table), the estimates' errors on detected TMDs, and on ambient records
//! what their expected spectrum could show ([`crate::detectability`]).
//!
//! Ambient and hammer records are of a modal structure: a first bending mode at f1
//! (sin πx at each point, modal mass 1000 kg), a higher bending mode at `higher_mode_ratio`
//! × f1 (2.6–4.2: between a clamped and a pinned span's 2.76 and 4) below 45 Hz (the second,
//! sin 2πx, or the third, sin 3πx, where the close mode is the second), and for the
//! close-mode family a second mode 1.1–2 × f1 of another shape (torsion, y sin πx, with the
//! stations on both sides of the deck, or second bending sin 2πx). The modes beside the
//! first are damped `other_mode_damping_factor` times the first, each drawn, within the
//! `structural_damping` range. A TMD hangs at midspan
//! (φ = 1) with μ = m / M. The ambient forces act at two points, white over the band, at a
//! level that puts the bare first mode's peak `snr_db` above the sensor's noise; the hammer
//! blow's impulse likewise. Crossings are of the paper's beam scaled in length to f1, its
//! second mode moved to `higher_mode_ratio` × f1 (`beam.frequency_factors`), its TMD at
//! 2.70/5.83 of the span.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use spanlab_identify::{DetectionCriteria, Evidence, Verdict, den_hartog, logistic};
use spanlab_model::{
    Ambient, Impulse, Labels, ModalMode, Scenario, Station, Structure, StructureKind, Tmd,
};
use spanlab_signal::SensorModel;

use crate::analysis::{analyse, identify};
use crate::analyze::{measured_run, run_identify};
use crate::config::WorkspaceConfig;
use crate::detectability::{SpectrumBound, expected_decay_bound, expected_spectrum_bound};
use crate::error::{Result, invalid};
use crate::sweep::{measure, measure_channels, simulate_channels};

/// The spec: how many records, and the field's ranges they are drawn over (every other key
/// of the file; an unknown key is an error).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "toml::Table")]
pub struct DetectionSetSpec {
    /// Set name.
    pub name: String,
    /// What it is for.
    pub description: String,
    /// Records to draw.
    pub records: usize,
    /// Seed of the draw (each record's own draws follow from it and its index).
    pub seed: u64,
    /// Decide with a prior on the bare f1 (`--f0-hz`, as a design value or a baseline test
    /// gives it) instead of blind: f1 (1 + e), e uniform within ±`prior_error` (a
    /// fraction), held at identify's `f0_tolerance`. None: blind, the default.
    pub prior_error: Option<f64>,
    /// The ranges (the spec's other keys).
    #[serde(flatten)]
    pub ranges: FieldRanges,
}

/// The spec's own keys.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecHead {
    name: String,
    description: String,
    records: usize,
    seed: u64,
    #[serde(default)]
    prior_error: Option<f64>,
}

impl TryFrom<toml::Table> for DetectionSetSpec {
    type Error = String;

    /// The head's keys, then the ranges from the rest (flattening would let a misspelt key
    /// through).
    fn try_from(mut t: toml::Table) -> std::result::Result<Self, String> {
        let mut head = toml::Table::new();
        for k in ["name", "description", "records", "seed", "prior_error"] {
            if let Some(v) = t.remove(k) {
                head.insert(k.to_string(), v);
            }
        }
        let head: SpecHead = head
            .try_into()
            .map_err(|e: toml::de::Error| e.to_string())?;
        let ranges: FieldRanges = t.try_into().map_err(|e: toml::de::Error| e.to_string())?;
        Ok(Self {
            name: head.name,
            description: head.description,
            records: head.records,
            seed: head.seed,
            prior_error: head.prior_error,
            ranges,
        })
    }
}

/// The field's ranges: structures, TMDs, excitations and sensors that a field draw (the
/// detection set, a field sweep) spans.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldRanges {
    /// Share of records with a TMD.
    pub tmd_fraction: f64,
    /// Weights of the excitations: ambient, hammer, crossing.
    pub excitation_weights: [f64; 3],
    /// Station counts drawn uniformly from this list.
    pub stations: Vec<usize>,
    /// First bending frequency f1, Hz.
    pub f1_hz: [f64; 2],
    /// Structural damping ratio of the first mode (log-uniform).
    pub structural_damping: [f64; 2],
    /// Each other mode's damping over the first's, drawn per mode (log-uniform, within
    /// `structural_damping`; a crossing beam's modes past the second extend from it
    /// stiffness-proportionally).
    pub other_mode_damping_factor: [f64; 2],
    /// The next bending mode's frequency over f1: the pinned beam's 4, a clamped beam's
    /// 2.76, between them a span's end restraint (drawn, so that no record tells its bare
    /// f1 by a fixed ratio).
    pub higher_mode_ratio: [f64; 2],
    /// TMD modal mass ratio μ (log-uniform).
    pub mass_ratio: [f64; 2],
    /// f_t / f_opt.
    pub tuning: [f64; 2],
    /// ξ_t / ξ_opt.
    pub damping_over_optimal: [f64; 2],
    /// Share of TMD records that carry the paper's as-built TMD instead (μ 0.24 of the
    /// structure's mass, f_t / f_s = 10.54 / 9.80, ξ_t = 0.75 %).
    pub as_built_fraction: f64,
    /// Share of records (with or without a TMD) with a close second mode of another shape.
    pub close_mode_fraction: f64,
    /// Its frequency over f1.
    pub close_mode_ratio: [f64; 2],
    /// Ambient record length, s.
    pub ambient_s: [f64; 2],
    /// Hammer record length, s.
    pub hammer_s: [f64; 2],
    /// Free vibration after a crossing, s (0 allowed: none).
    pub crossing_tail_s: [f64; 2],
    /// Sensor noise density, µg/√Hz.
    pub noise_ug_per_sqrt_hz: [f64; 2],
    /// The bare first mode's peak over the noise floor, dB.
    pub snr_db: [f64; 2],
}

/// A record's families, for the report.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, PartialOrd, Ord)]
pub struct Family {
    /// `ambient`, `hammer` or `crossing`.
    pub excitation: &'static str,
    /// `light` (μ < 2 %), `optimal` (tuned within 5 %, damping 0.6–1.4 × optimum),
    /// `detuned`, `as-built`, or `bare`.
    pub tmd: &'static str,
    /// With a close second mode of another shape.
    pub close_modes: bool,
    /// Stations.
    pub stations: usize,
}

/// The TMD a record carries.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TmdTruth {
    /// f_s, Hz.
    pub f_structure_hz: f64,
    /// f_t, Hz.
    pub f_tmd_hz: f64,
    /// μ.
    pub mass_ratio: f64,
    /// ξ_t.
    pub damping_ratio: f64,
}

/// One drawn record (its scenario, not its samples).
#[derive(Debug, Clone)]
pub struct Case {
    /// Id, `<set>-<index>`.
    pub id: String,
    /// Families.
    pub family: Family,
    /// The scenario.
    pub scenario: Scenario,
    /// The sensor.
    pub sensor: SensorModel,
    /// The TMD, if any.
    pub truth: Option<TmdTruth>,
    /// The bare structure's first mode, Hz.
    pub f1_hz: f64,
    /// The prior on it the case is decided with (None: blind).
    pub prior_f0_hz: Option<f64>,
}

/// The decision on one case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// Case id.
    pub id: String,
    /// Families.
    pub family: Family,
    /// Whether it carries a TMD.
    pub label: bool,
    /// The decision's log-likelihood ratio.
    pub llr: f64,
    /// Undecided (probability 1/2, no evidence either way).
    pub undecided: bool,
    /// The verdict.
    pub verdict: Verdict,
    /// Estimated f_t, Hz.
    pub f_tmd_hz: Option<f64>,
    /// Estimated μ.
    pub mass_ratio: Option<f64>,
    /// The truth.
    pub truth: Option<TmdTruth>,
    /// The prior on the bare f1 it was decided with, Hz (None: blind).
    pub prior_f0_hz: Option<f64>,
    /// The decision's tests and what each said.
    pub evidence: Vec<Evidence>,
    /// On an ambient record or a hammer test, the `merged-pair` test on its expected
    /// spectrum (the Welch average's, the free decay's whole-record DFT's;
    /// [`crate::detectability`]): what the spectrum's shape could tell at best.
    pub spectrum_bound: Option<SpectrumBound>,
    /// The structure's response over the sensors' noise about its bare first mode, dB
    /// ([`response_over_noise_db`]; truth the detector does not see). None where no station
    /// has a record long enough for one 4 s segment, or the sensor has no noise.
    pub response_over_noise_db: Option<f64>,
}

/// The band about the bare first mode f1 that [`response_over_noise_db`] measures in:
/// f1 / 1.3 to 1.3 f1 (a TMD's pair and its merged plateau lie inside it).
pub const RESPONSE_BAND_RATIO: f64 = 1.3;

/// How far a record's structure moves above its sensors' noise where a TMD would act: the
/// best station's mean PSD of the true acceleration (before the sensor; Welch, Hann, 4 s
/// segments overlapping by half) over the lines within f1 / [`RESPONSE_BAND_RATIO`] to f1 ×
/// [`RESPONSE_BAND_RATIO`], over the sensor noise's (white) density, in dB: the band's
/// power over the noise's there. A tuned TMD lowers it (that is its purpose): a heavy, well
/// damped TMD under the spec's forces can put the structure's response under the noise,
/// where the spectral tests see little of it (SSI-cov, which reads the stations'
/// correlations past lag 0, where independent sensor noise does not enter, can still find
/// its modes). The TMD masses' own channels are not stations and are left out.
pub fn response_over_noise_db(
    channels: &[spanlab_model::Channel],
    fs_sim_hz: f64,
    sensor: &SensorModel,
    f1_hz: f64,
) -> Option<f64> {
    let nperseg = (4.0 * fs_sim_hz).round() as usize;
    let (lo, hi) = (f1_hz / RESPONSE_BAND_RATIO, f1_hz * RESPONSE_BAND_RATIO);
    let noise = sensor.noise_psd_m2_per_s4_per_hz();
    let cfg = spanlab_signal::WelchConfig {
        nperseg,
        ..spanlab_signal::WelchConfig::default()
    };
    let band_mean = |s: &spanlab_signal::Spectrum| {
        let (sum, n) = s
            .freqs_hz
            .iter()
            .zip(&s.values)
            .filter(|(f, _)| (lo..=hi).contains(*f))
            .fold((0.0, 0usize), |(sum, n), (_, v)| (sum + v, n + 1));
        (n > 0).then(|| sum / n as f64)
    };
    channels
        .iter()
        .filter(|c| c.on_structure() && c.samples.len() >= nperseg)
        .filter_map(|c| spanlab_signal::welch(&c.samples, fs_sim_hz, &cfg).ok())
        .filter_map(|s| band_mean(&s))
        .max_by(f64::total_cmp)
        .filter(|p| *p > 0.0 && noise > 0.0)
        .map(|p| 10.0 * (p / noise).log10())
}

fn uniform(rng: &mut ChaCha8Rng, [lo, hi]: [f64; 2]) -> f64 {
    if hi > lo {
        rng.random_range(lo..hi)
    } else {
        lo
    }
}

fn log_uniform(rng: &mut ChaCha8Rng, [lo, hi]: [f64; 2]) -> f64 {
    uniform(rng, [lo.ln(), hi.ln()]).exp()
}

/// Case `index`'s stream of a draw's `seed`: the case's own draws (`salt` 0), or another
/// set of them (`salt`: [`MODES_STREAM`], [`PRIOR_STREAM`]) that leaves those as they were.
fn case_stream(seed: u64, salt: u64, index: usize) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(
        (seed ^ salt)
            .wrapping_mul(0x9e37_79b9_7f4a_7c15)
            .wrapping_add(index as u64),
    )
}

/// The salt of the stream the modes beside the first are drawn from.
const MODES_STREAM: u64 = 0x6d6f_6465_7321;
/// The salt of the stream a case's prior on f1 is drawn from.
const PRIOR_STREAM: u64 = 0x0070_7269_6f72;

const MODAL_MASS_KG: f64 = 1000.0;
const DT_S: f64 = 1.0 / 128.0;
/// The shortest ambient or hammer record a spec may ask for, s.
const MIN_RECORD_S: f64 = 2.0;

impl DetectionSetSpec {
    /// Reads a spec file.
    pub fn read(path: &std::path::Path) -> Result<Self> {
        let spec: Self = crate::config::read_toml(path, "detection-set spec", "")?;
        spec.ranges
            .check()
            .and_then(|()| spec.check_prior())
            .map_err(|m| invalid(format!("{}: {m}", path.display())))?;
        Ok(spec)
    }

    /// Checks `prior_error`; the message names the key and the fix.
    pub fn check_prior(&self) -> std::result::Result<(), String> {
        match self.prior_error {
            Some(e) if !(e.is_finite() && (0.0..0.5).contains(&e)) => Err(format!(
                "prior_error = {e}: give the prior's error as a fraction of f1 in [0, 0.5), \
                 e.g. 0.02, or leave it out for blind decisions"
            )),
            _ => Ok(()),
        }
    }

    /// Draws case `index` of the set (its own stream of the seed), with its prior on the
    /// bare f1 where the spec asks for one (from a stream of its own).
    pub fn case(&self, cfg: &WorkspaceConfig, index: usize) -> Result<Case> {
        let mut case = self.ranges.case(cfg, &self.name, self.seed, index)?;
        if let Some(e) = self.prior_error {
            let mut rng = case_stream(self.seed, PRIOR_STREAM, index);
            case.prior_f0_hz = Some(case.f1_hz * (1.0 + uniform(&mut rng, [-e, e])));
        }
        Ok(case)
    }

    /// Writes the first `records` cases as Parquet records (`<id>.parquet`) into `dir`.
    pub fn write_records(
        &self,
        cfg: &WorkspaceConfig,
        records: usize,
        dir: &std::path::Path,
    ) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(|e| {
            invalid(format!(
                "{}: {e}: give a folder that can be created",
                dir.display()
            ))
        })?;
        for k in 0..records {
            let case = self.case(cfg, k)?;
            let rec = case_record(&case)?;
            spanlab_data::write_record(&rec, &dir.join(format!("{}.parquet", case.id)))?;
        }
        Ok(())
    }

    /// Draws and decides every case (in parallel), blind or with the spec's prior.
    pub fn evaluate(&self, cfg: &WorkspaceConfig, records: usize) -> Result<Vec<Outcome>> {
        (0..records)
            .into_par_iter()
            .map(|k| {
                let case = self.case(cfg, k)?;
                decide_case(cfg, &case)
            })
            .collect()
    }
}

impl FieldRanges {
    /// Checks the ranges; the message names the key and the fix.
    pub fn check(&self) -> std::result::Result<(), String> {
        let frac = |k: &str, v: f64| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("{k} = {v}: must lie in [0, 1]"))
            }
        };
        frac("tmd_fraction", self.tmd_fraction)?;
        frac("as_built_fraction", self.as_built_fraction)?;
        frac("close_mode_fraction", self.close_mode_fraction)?;
        if self.stations.is_empty() || self.stations.iter().any(|s| !(1..=3).contains(s)) {
            return Err("stations: give a list of counts from 1 to 3, e.g. [1, 2, 3]".into());
        }
        if self.excitation_weights.iter().any(|w| *w < 0.0)
            || self.excitation_weights.iter().sum::<f64>() <= 0.0
        {
            return Err("excitation_weights: three non-negative weights (ambient, hammer, crossing), not all 0".into());
        }
        for (k, [lo, hi]) in [
            ("f1_hz", self.f1_hz),
            ("structural_damping", self.structural_damping),
            ("other_mode_damping_factor", self.other_mode_damping_factor),
            ("higher_mode_ratio", self.higher_mode_ratio),
            ("mass_ratio", self.mass_ratio),
            ("tuning", self.tuning),
            ("damping_over_optimal", self.damping_over_optimal),
            ("close_mode_ratio", self.close_mode_ratio),
            ("ambient_s", self.ambient_s),
            ("hammer_s", self.hammer_s),
            ("noise_ug_per_sqrt_hz", self.noise_ug_per_sqrt_hz),
        ] {
            if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi >= lo) {
                return Err(format!("{k} = [{lo}, {hi}]: give 0 < low <= high"));
            }
        }
        for (k, [lo, _], field) in [
            ("ambient_s", self.ambient_s, "ambient records are 60-600 s"),
            ("hammer_s", self.hammer_s, "hammer tests 10-30 s"),
        ] {
            if lo < MIN_RECORD_S {
                return Err(format!(
                    "{k} = [{lo}, ..]: give records of at least {MIN_RECORD_S} s (the spectra \
                     need two analysis windows; in the field, {field})"
                ));
            }
        }
        let [lo, hi] = self.crossing_tail_s;
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi >= lo && hi <= 60.0) {
            return Err(format!(
                "crossing_tail_s = [{lo}, {hi}]: give 0 <= low <= high <= 60 s (0: no free \
                 vibration after the crossing)"
            ));
        }
        let [lo, hi] = self.snr_db;
        if !(lo.is_finite() && hi.is_finite() && lo >= -20.0 && hi >= lo && hi <= 80.0) {
            return Err(format!(
                "snr_db = [{lo}, {hi}]: give -20 <= low <= high <= 80 dB, e.g. [20, 40]"
            ));
        }
        if self.structural_damping[1] >= 0.2 {
            return Err(format!(
                "structural_damping = {:?}: give damping ratios (fractions, not percent) below \
                 0.2, e.g. [0.002, 0.02]",
                self.structural_damping
            ));
        }
        if self.f1_hz[1] > 15.0 || self.f1_hz[0] < 1.0 {
            return Err("f1_hz: keep within [1, 15] Hz (the records are sampled at 128 Hz)".into());
        }
        if self.higher_mode_ratio[0] <= self.close_mode_ratio[1]
            || self.higher_mode_ratio[1] >= 9.0
            || self.higher_mode_ratio[1] * self.f1_hz[1] >= 0.5 / DT_S
        {
            return Err(format!(
                "higher_mode_ratio = {:?}: keep it above close_mode_ratio's top ({}), below 9 \
                 (the third bending mode's 9 f1) and its top times f1_hz's top below the \
                 Nyquist frequency {} Hz, e.g. [2.6, 4.2]",
                self.higher_mode_ratio,
                self.close_mode_ratio[1],
                0.5 / DT_S
            ));
        }
        Ok(())
    }

    /// Draws case `index` of a field set called `name` with `seed` (the case's own stream
    /// of the seed: any subset of cases is drawn as in the whole set).
    pub fn case(&self, cfg: &WorkspaceConfig, name: &str, seed: u64, index: usize) -> Result<Case> {
        let mut rng = case_stream(seed, 0, index);
        let with_tmd = rng.random_bool(self.tmd_fraction);
        let w = self.excitation_weights;
        let u = rng.random_range(0.0..w.iter().sum::<f64>());
        let excitation = if u < w[0] {
            "ambient"
        } else if u < w[0] + w[1] {
            "hammer"
        } else {
            "crossing"
        };
        let stations = self.stations[rng.random_range(0..self.stations.len())];
        let f1 = uniform(&mut rng, self.f1_hz);
        let xi_s = log_uniform(&mut rng, self.structural_damping);
        let noise_ug = uniform(&mut rng, self.noise_ug_per_sqrt_hz);
        let snr_db = uniform(&mut rng, self.snr_db);
        let close = excitation != "crossing" && rng.random_bool(self.close_mode_fraction);
        // The TMD, in terms of the structure's first mode.
        let (tmd_family, truth) = if with_tmd {
            if rng.random_bool(self.as_built_fraction) {
                let mu = 0.24;
                ("as-built", Some((mu, 10.54 / 9.80 * f1, 0.0075)))
            } else {
                let mu = log_uniform(&mut rng, self.mass_ratio);
                let q = uniform(&mut rng, self.tuning);
                let d = uniform(&mut rng, self.damping_over_optimal);
                let (f_opt, xi_opt) = den_hartog(mu);
                let fam = if mu < 0.02 {
                    "light"
                } else if (q - 1.0).abs() <= 0.05 && (0.6..=1.4).contains(&d) {
                    "optimal"
                } else {
                    "detuned"
                };
                (fam, Some((mu, q * f_opt * f1, d * xi_opt)))
            }
        } else {
            ("bare", None)
        };
        let sensor = SensorModel {
            noise_density_g_per_sqrt_hz: noise_ug * 1e-6,
            seed: seed ^ 0x5eed,
            ..SensorModel::default()
        };
        let id = format!("{name}-{index:05}");
        // The other modes' frequency and damping, from a stream of their own (the records'
        // other draws as before these were drawn).
        let mut modes_rng = case_stream(seed, MODES_STREAM, index);
        let others = OtherModes {
            higher_ratio: uniform(&mut modes_rng, self.higher_mode_ratio),
            higher_damping_ratio: self.other_mode_damping(&mut modes_rng, xi_s),
            close_damping_ratio: self.other_mode_damping(&mut modes_rng, xi_s),
        };
        let scenario = if excitation == "crossing" {
            self.crossing(cfg, &mut rng, f1, xi_s, others, stations, truth)?
        } else {
            let close_ratio = uniform(&mut rng, self.close_mode_ratio);
            let torsion = rng.random_bool(0.5);
            let s = ModalSpan {
                f1_hz: f1,
                xi_s,
                others,
                stations,
                close: close.then_some((close_ratio, torsion)),
                tmd: truth,
            };
            let duration = if excitation == "ambient" {
                uniform(&mut rng, self.ambient_s)
            } else {
                uniform(&mut rng, self.hammer_s)
            };
            s.scenario(
                &mut rng,
                excitation,
                duration,
                sensor.noise_psd_m2_per_s4_per_hz(),
                snr_db,
            )
        };
        Ok(Case {
            id,
            family: Family {
                excitation,
                tmd: tmd_family,
                close_modes: close,
                stations,
            },
            truth: truth.map(|(mu, f_t, xi)| TmdTruth {
                f_structure_hz: f1,
                f_tmd_hz: f_t,
                mass_ratio: mu,
                damping_ratio: xi,
            }),
            scenario,
            sensor,
            f1_hz: f1,
            prior_f0_hz: None,
        })
    }

    /// Another mode's damping ratio beside a first mode damped `xi_s`: `xi_s` times
    /// `other_mode_damping_factor`, log-uniform, kept within `structural_damping`.
    fn other_mode_damping(&self, rng: &mut ChaCha8Rng, xi_s: f64) -> f64 {
        let [lo, hi] = self.structural_damping;
        let [a, b] = self.other_mode_damping_factor;
        let (from, to) = ((a * xi_s).clamp(lo, hi), (b * xi_s).clamp(lo, hi));
        log_uniform(rng, [from, to])
    }

    /// A crossing of the paper's beam, its length scaled to put the first mode at `f1`, its
    /// second mode at `others.higher_ratio` × f1.
    #[allow(clippy::too_many_arguments)]
    fn crossing(
        &self,
        cfg: &WorkspaceConfig,
        rng: &mut ChaCha8Rng,
        f1: f64,
        xi_s: f64,
        others: OtherModes,
        stations: usize,
        tmd: Option<(f64, f64, f64)>,
    ) -> Result<Scenario> {
        let mut s = cfg.scenario.clone();
        // The pinned beam's modes: the crossing's own factors are set below.
        s.beam.frequency_factors.clear();
        let f_ref = spanlab_model::frozen_modes(
            &Scenario {
                tmds: Vec::new(),
                ..s.clone()
            },
            None,
            false,
        )?
        .frequencies_hz[0];
        let l = s.beam.length_m * (f_ref / f1).sqrt();
        s.beam.length_m = l;
        s.beam.damping_ratios = vec![xi_s, others.higher_damping_ratio];
        // (A configured beam of one mode has no second to move.)
        s.beam.frequency_factors = [1.0, others.higher_ratio / 4.0]
            .into_iter()
            .take(s.beam.modes)
            .collect();
        s.stations = (0..stations)
            .map(|k| Station {
                name: format!("S{}", k + 1),
                position_m: Some(l * uniform(rng, [0.2, 0.8]).max(0.05 + 0.1 * k as f64)),
            })
            .collect();
        s.moving_mass.mass_kg = 27.0 * l / 5.83;
        s.moving_mass.speed_m_per_s = uniform(rng, [0.2, 0.6]);
        s.time.free_vibration_s = uniform(rng, self.crossing_tail_s);
        s.time.dt_s = DT_S;
        s.tmds = match tmd {
            Some((mu, f_t, xi_t)) => {
                let x = l * 2.70 / 5.83;
                let phi = (std::f64::consts::PI * x / l).sin();
                vec![Tmd {
                    name: "tmd1".into(),
                    position_m: Some(x),
                    point: None,
                    mass_kg: mu * s.beam.mass_kg() / 2.0 / (phi * phi),
                    stiffness_n_per_m: None,
                    frequency_hz: Some(f_t),
                    damping_ratio: xi_t,
                }]
            }
            None => Vec::new(),
        };
        Ok(s)
    }
}

/// A record's modes beside the first: the next bending mode's frequency over f1, and the
/// other modes' damping ratios.
#[derive(Clone, Copy)]
struct OtherModes {
    higher_ratio: f64,
    higher_damping_ratio: f64,
    close_damping_ratio: f64,
}

/// A simply supported span as a modal structure: its points and modes.
struct ModalSpan {
    f1_hz: f64,
    xi_s: f64,
    others: OtherModes,
    stations: usize,
    /// (f2 / f1, torsion rather than second bending).
    close: Option<(f64, bool)>,
    /// (μ, f_t, ξ_t).
    tmd: Option<(f64, f64, f64)>,
}

impl ModalSpan {
    fn scenario(
        &self,
        rng: &mut ChaCha8Rng,
        excitation: &str,
        duration_s: f64,
        noise_psd_m2_per_s4_per_hz: f64,
        snr_db: f64,
    ) -> Scenario {
        use std::f64::consts::PI;
        // Points: stations (x along the span, y ±1 across the deck), two force points, T.
        let mut points: Vec<(String, f64, f64)> = (0..self.stations)
            .map(|k| {
                let y = if k % 2 == 0 { 1.0 } else { -1.0 };
                (format!("S{}", k + 1), uniform(rng, [0.2, 0.8]), y)
            })
            .collect();
        points.push(("F1".into(), uniform(rng, [0.15, 0.45]), 0.7));
        points.push(("F2".into(), uniform(rng, [0.55, 0.85]), -0.7));
        points.push(("T".into(), 0.5, 0.0));
        let shape =
            |f: &dyn Fn(f64, f64) -> f64| points.iter().map(|(_, x, y)| f(*x, *y)).collect();
        let mut modes = vec![ModalMode {
            frequency_hz: self.f1_hz,
            damping_ratio: self.xi_s,
            shape: shape(&|x, _| (PI * x).sin()),
            modal_mass_kg: Some(MODAL_MASS_KG),
        }];
        if let Some((ratio, torsion)) = self.close {
            modes.push(ModalMode {
                frequency_hz: ratio * self.f1_hz,
                damping_ratio: self.others.close_damping_ratio,
                shape: if torsion {
                    shape(&|x, y| y * (PI * x).sin())
                } else {
                    shape(&|x, _| (2.0 * PI * x).sin())
                },
                modal_mass_kg: Some(MODAL_MASS_KG),
            });
        }
        // The next bending mode: the second (sin 2πx), or the third (sin 3πx) where the close
        // mode is the second bending already (two modes of one structure never share one
        // shape).
        let f3 = self.others.higher_ratio * self.f1_hz;
        let second_bending_taken = matches!(self.close, Some((_, false)));
        if f3 < 45.0 {
            modes.push(ModalMode {
                frequency_hz: f3,
                damping_ratio: self.others.higher_damping_ratio,
                shape: if second_bending_taken {
                    shape(&|x, _| (3.0 * PI * x).sin())
                } else {
                    shape(&|x, _| (2.0 * PI * x).sin())
                },
                modal_mass_kg: Some(MODAL_MASS_KG),
            });
        }
        // The force level that puts the bare first mode's acceleration peak snr_db above the
        // noise floor: |A| = φ_s φ_F / (2 ξ M) at resonance, two forces.
        let noise_psd = noise_psd_m2_per_s4_per_hz;
        let phi_f = (PI * points[self.stations].1).sin();
        let accelerance = phi_f / (2.0 * self.xi_s * MODAL_MASS_KG);
        let target_psd = noise_psd * 10f64.powf(snr_db / 10.0);
        let mut s = Scenario {
            structure: Structure {
                kind: StructureKind::Modal,
                points: points.iter().map(|p| p.0.clone()).collect(),
                positions_m: Vec::new(),
                modes,
            },
            stations: points[..self.stations]
                .iter()
                .map(|p| Station {
                    name: p.0.clone(),
                    position_m: None,
                })
                .collect(),
            tmds: self
                .tmd
                .map(|(mu, f_t, xi_t)| Tmd {
                    name: "tmd1".into(),
                    position_m: None,
                    point: Some("T".into()),
                    mass_kg: mu * MODAL_MASS_KG,
                    stiffness_n_per_m: None,
                    frequency_hz: Some(f_t),
                    damping_ratio: xi_t,
                })
                .into_iter()
                .collect(),
            ..Scenario::default()
        };
        s.moving_mass.mass_kg = 0.0;
        s.time.dt_s = DT_S;
        s.time.duration_s = duration_s;
        if excitation == "ambient" {
            s.ambient = Ambient {
                psd_n2_per_hz: target_psd / (2.0 * accelerance * accelerance),
                band_hz: [0.5, 50.0],
                points: vec!["F1".into(), "F2".into()],
                seed: rng.random(),
                ..Ambient::default()
            };
        } else {
            // A blow whose first-mode peak acceleration, I φ_F φ_s ω / M, stands snr_db above
            // the noise's RMS over the band.
            let noise_rms = noise_psd.sqrt() * 50f64.sqrt();
            let w = 2.0 * PI * self.f1_hz;
            s.impulses = vec![Impulse {
                position_m: None,
                point: Some("F1".into()),
                impulse_n_s: noise_rms * 10f64.powf(snr_db / 20.0) * MODAL_MASS_KG / (phi_f * w),
                at_s: 0.5,
                duration_s: Some(0.004),
            }];
        }
        s
    }
}

impl Case {
    /// The case's labels: its scenario's, with the field truth (f_s, μ, tuning and damping
    /// over Den Hartog's optimum, the families).
    pub fn labels(&self) -> Labels {
        let mut l = Labels::of(&self.scenario);
        l.family = Some(self.family.tmd.to_string());
        l.excitation = Some(self.family.excitation.to_string());
        l.close_modes = Some(self.family.close_modes);
        if let Some(t) = &self.truth {
            let (f_opt, xi_opt) = den_hartog(t.mass_ratio);
            l.structure_frequency_hz = Some(t.f_structure_hz);
            l.tmd_mass_ratio = Some(t.mass_ratio);
            l.tmd_tuning_ratio = Some(t.f_tmd_hz / (f_opt * t.f_structure_hz));
            l.tmd_damping_over_optimal = Some(t.damping_ratio / xi_opt);
        }
        l
    }
}

/// The record of a case as its sensors saw it, with the case's labels.
pub fn case_record(case: &Case) -> Result<spanlab_data::Record> {
    measure(&case.id, &case.scenario, &case.labels(), &case.sensor)
}

/// Simulates, measures and decides one case, blind or with its prior.
pub fn decide_case(cfg: &WorkspaceConfig, case: &Case) -> Result<Outcome> {
    let channels = simulate_channels(&case.scenario)?;
    let fs_sim_hz = 1.0 / case.scenario.time.dt_s;
    // A hammer test's structure channels before the sensor, for its decay's bound.
    let clean: Vec<Vec<f64>> = if case.family.excitation == "hammer" {
        channels
            .iter()
            .filter(|c| c.on_structure())
            .map(|c| c.samples.clone())
            .collect()
    } else {
        Vec::new()
    };
    let response_over_noise_db =
        response_over_noise_db(&channels, fs_sim_hz, &case.sensor, case.f1_hz);
    let record = measure_channels(&case.id, channels, fs_sim_hz, &case.labels(), &case.sensor)?;
    let ident = run_identify(
        cfg,
        case.prior_f0_hz,
        None,
        Some(if case.family.excitation == "crossing" {
            case.scenario.time.free_vibration_s
        } else {
            0.0
        }),
    )?;
    let mut run = measured_run(record, case.id.clone(), ident, None);
    analyse(cfg, &mut run)?;
    identify(cfg, &mut run, false)?;
    let d = run.tmd.expect("identify sets the decision");
    let criteria = cfg.detection_criteria();
    let spectrum_bound = run.decision_modes.as_ref().and_then(|modal| {
        expected_spectrum_bound(case, modal, &criteria)
            .or_else(|| expected_decay_bound(case, modal, &clean, fs_sim_hz, &criteria))
    });
    Ok(Outcome {
        id: case.id.clone(),
        family: case.family.clone(),
        label: case.truth.is_some(),
        llr: d.log_likelihood_ratio,
        undecided: d.verdict == Verdict::Undecided,
        verdict: d.verdict,
        f_tmd_hz: d.f_tmd_hz.map(|e| e.value),
        mass_ratio: d.modal_mass_ratio.map(|e| e.value),
        truth: case.truth,
        prior_f0_hz: case.prior_f0_hz,
        evidence: d.evidence,
        spectrum_bound,
        response_over_noise_db,
    })
}

/// `criteria` with its two calibrations (one station; two or more) fitted on `outcomes`
/// by [`calibrate`], each freely on its own station class (a class without decided
/// outcomes keeps its calibration). A diagnostic: the shipped two-station calibration is
/// fitted with its threshold held (see `DetectionCriteria::calibration_slope`).
pub fn calibrated(outcomes: &[Outcome], criteria: &DetectionCriteria) -> DetectionCriteria {
    let fit = |one: bool| {
        let mut class = outcomes
            .iter()
            .filter(|o| (o.family.stations < 2) == one && !o.undecided)
            .peekable();
        class.peek().is_some().then(|| calibrate(class))
    };
    let mut c = criteria.clone();
    if let Some((a, b)) = fit(true) {
        c.calibration_slope_one_station = a;
        c.calibration_offset_one_station = b;
    }
    if let Some((a, b)) = fit(false) {
        c.calibration_slope = a;
        c.calibration_offset = b;
    }
    c
}

/// Platt calibration σ(a·LLR + b) fitted by Newton's method on decided outcomes.
pub fn calibrate<'a>(outcomes: impl IntoIterator<Item = &'a Outcome>) -> (f64, f64) {
    let data: Vec<(f64, f64)> = outcomes
        .into_iter()
        .filter(|o| !o.undecided)
        .map(|o| (o.llr.clamp(-30.0, 30.0), f64::from(u8::from(o.label))))
        .collect();
    let (mut a, mut b) = (1.0, 0.0);
    for _ in 0..100 {
        // A weak Gaussian prior (σ = 10) on a and b keeps the fit finite.
        let (mut ga, mut gb, mut haa, mut hab, mut hbb) = (a / 100.0, b / 100.0, 0.01, 0.0, 0.01);
        for (x, y) in &data {
            let p = logistic(a * x + b);
            let r = p - y;
            let w = p * (1.0 - p);
            ga += r * x;
            gb += r;
            haa += w * x * x;
            hab += w * x;
            hbb += w;
        }
        let det = haa * hbb - hab * hab;
        if det.abs() < 1e-12 {
            break;
        }
        let (mut da, mut db) = ((hbb * ga - hab * gb) / det, (haa * gb - hab * ga) / det);
        // Damped: at most a unit step (separable draws would run off to infinity).
        let step = da.hypot(db);
        if step > 1.0 {
            da /= step;
            db /= step;
        }
        a -= da;
        b -= db;
        if da.abs() + db.abs() < 1e-10 {
            break;
        }
    }
    (a, b)
}

/// One row of the accuracy table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccuracyRow {
    /// What the row groups.
    pub group: String,
    /// Records.
    pub records: usize,
    /// Right decisions.
    pub correct: usize,
    /// Undecided records (counted as "no TMD").
    pub undecided: usize,
}

/// One bin of the reliability table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReliabilityBin {
    /// Probability range.
    pub p_range: (f64, f64),
    /// Records in it.
    pub records: usize,
    /// Their mean probability.
    pub mean_probability: f64,
    /// The share of them with a TMD.
    pub observed: f64,
}

/// One row of the spectrum bound's table: ambient records or hammer tests of a family with
/// 2–3 stations, split by whether the `merged-pair` statistic on their expected spectrum is
/// positive ([`crate::detectability`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoundRow {
    /// `ambient` or `hammer`.
    pub excitation: String,
    /// The TMD family (`bare` for none).
    pub family: String,
    /// Records.
    pub records: usize,
    /// Records whose expected spectrum gives a positive statistic.
    pub positive: usize,
    /// Of those, the records whose own spectrum gives a positive statistic at the same peak.
    pub positive_on_record: usize,
    /// Of those, decided right.
    pub positive_correct: usize,
    /// Records where it is ≤ 0 or the test declined.
    pub not_positive: usize,
    /// Of those, decided right.
    pub not_positive_correct: usize,
    /// The median statistic over the records where the test ran.
    pub median_statistic: Option<f64>,
}

/// The report on a draw.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DetectionReport {
    /// Records.
    pub records: usize,
    /// Calibration used (a, b), records with two stations or more (the JSON key
    /// `calibration`; before per-class calibrations, every record's).
    pub calibration: (f64, f64),
    /// Calibration used (a, b), one-station records.
    pub calibration_one_station: (f64, f64),
    /// Accuracy by family, by station count, and (TMD and bare records with 2-3 stations)
    /// by [`Outcome::response_over_noise_db`].
    pub accuracy: Vec<AccuracyRow>,
    /// Expected calibration error over 10 bins.
    pub expected_calibration_error: f64,
    /// The reliability table.
    pub reliability: Vec<ReliabilityBin>,
    /// Median |f_t error| / f_t over detected TMD records with an estimate.
    pub f_tmd_median_abs_error: Option<f64>,
    /// Median |μ error| / μ.
    pub mass_ratio_median_abs_error: Option<f64>,
    /// Detected TMD records with estimates.
    pub estimated: usize,
    /// The spectrum bound by excitation (ambient records, then hammer tests) and TMD family,
    /// 2–3 stations.
    pub spectrum_bound: Vec<BoundRow>,
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// The report's classes of [`Outcome::response_over_noise_db`]: name, from, to (dB).
const RESPONSE_CLASSES_DB: [(&str, f64, f64); 3] = [
    ("< 0 dB", f64::NEG_INFINITY, 0.0),
    ("0-10 dB", 0.0, 10.0),
    (">= 10 dB", 10.0, f64::INFINITY),
];

/// The TMD families the report's rows are by (`bare`: no TMD), as [`Family::tmd`] names them.
const TMD_FAMILIES: [&str; 5] = ["light", "optimal", "detuned", "as-built", "bare"];

/// A row of the report: its name and which outcomes it holds.
type Group = (String, Box<dyn Fn(&Outcome) -> bool>);

/// The report on `outcomes` with the calibrations of `criteria`.
pub fn report(outcomes: &[Outcome], criteria: &DetectionCriteria) -> DetectionReport {
    let p = |o: &Outcome| {
        if o.undecided {
            0.5
        } else {
            criteria.probability(o.llr, o.family.stations)
        }
    };
    let right = |o: &Outcome| (p(o) > 0.5) == o.label;
    let mut groups: Vec<Group> = vec![
        ("all".into(), Box::new(|_| true)),
        (
            "2 or 3 stations".into(),
            Box::new(|o| o.family.stations >= 2),
        ),
    ];
    for e in ["ambient", "hammer", "crossing"] {
        groups.push((
            format!("{e}, 2-3 stations"),
            Box::new(move |o| o.family.excitation == e && o.family.stations >= 2),
        ));
    }
    for t in TMD_FAMILIES {
        groups.push((
            format!("TMD {t}, 2-3 stations"),
            Box::new(move |o| o.family.tmd == t && o.family.stations >= 2),
        ));
    }
    groups.push((
        "bare with close modes, 2-3 stations".into(),
        Box::new(|o| !o.label && o.family.close_modes && o.family.stations >= 2),
    ));
    for n in 1..=3 {
        groups.push((
            format!("{n} station{}", if n > 1 { "s" } else { "" }),
            Box::new(move |o| o.family.stations == n),
        ));
    }
    // By how far the structure moves above the sensors' noise about f1 (truth the detector
    // does not see): where a TMD's own work puts the response under the noise.
    for label in [true, false] {
        for (name, lo, hi) in RESPONSE_CLASSES_DB {
            groups.push((
                format!(
                    "{}, response {name}, 2-3 stations",
                    if label { "TMD" } else { "bare" }
                ),
                Box::new(move |o| {
                    o.label == label
                        && o.family.stations >= 2
                        && o.response_over_noise_db.is_some_and(|r| r >= lo && r < hi)
                }),
            ));
        }
    }
    let accuracy = groups
        .iter()
        .map(|(g, f)| {
            let sel: Vec<&Outcome> = outcomes.iter().filter(|o| f(o)).collect();
            AccuracyRow {
                group: g.clone(),
                records: sel.len(),
                correct: sel.iter().filter(|o| right(o)).count(),
                undecided: sel.iter().filter(|o| o.undecided).count(),
            }
        })
        .collect();
    let mut reliability = Vec::new();
    let mut ece = 0.0;
    for k in 0..10 {
        let (lo, hi) = (k as f64 / 10.0, (k + 1) as f64 / 10.0);
        let sel: Vec<&Outcome> = outcomes
            .iter()
            .filter(|o| {
                let v = p(o);
                v >= lo && (v < hi || (k == 9 && v <= hi))
            })
            .collect();
        if sel.is_empty() {
            continue;
        }
        let mean = sel.iter().map(|o| p(o)).sum::<f64>() / sel.len() as f64;
        let observed = sel.iter().filter(|o| o.label).count() as f64 / sel.len() as f64;
        ece += sel.len() as f64 / outcomes.len().max(1) as f64 * (mean - observed).abs();
        reliability.push(ReliabilityBin {
            p_range: (lo, hi),
            records: sel.len(),
            mean_probability: mean,
            observed,
        });
    }
    let detected: Vec<(&Outcome, TmdTruth)> = outcomes
        .iter()
        .filter(|o| p(o) > 0.5)
        .filter_map(|o| o.truth.map(|t| (o, t)))
        .filter(|(o, _)| o.f_tmd_hz.is_some())
        .collect();
    DetectionReport {
        records: outcomes.len(),
        calibration: criteria.calibration(2),
        calibration_one_station: criteria.calibration(1),
        accuracy,
        expected_calibration_error: ece,
        reliability,
        f_tmd_median_abs_error: median(
            detected
                .iter()
                .filter_map(|(o, t)| o.f_tmd_hz.map(|f| (f / t.f_tmd_hz - 1.0).abs()))
                .collect(),
        ),
        mass_ratio_median_abs_error: median(
            detected
                .iter()
                .filter_map(|(o, t)| o.mass_ratio.map(|m| (m / t.mass_ratio - 1.0).abs()))
                .collect(),
        ),
        estimated: detected.len(),
        spectrum_bound: ["ambient", "hammer"]
            .iter()
            .flat_map(|e| TMD_FAMILIES.iter().map(move |t| (*e, *t)))
            .map(|(e, t)| {
                let sel: Vec<(&Outcome, &SpectrumBound)> = outcomes
                    .iter()
                    .filter(|o| {
                        o.family.excitation == e && o.family.tmd == t && o.family.stations >= 2
                    })
                    .filter_map(|o| o.spectrum_bound.as_ref().map(|b| (o, b)))
                    .collect();
                let (pos, neg): (Vec<_>, Vec<_>) = sel
                    .iter()
                    .partition(|(_, b)| b.statistic.is_some_and(|v| v > 0.0));
                BoundRow {
                    excitation: e.to_string(),
                    family: t.to_string(),
                    records: sel.len(),
                    positive: pos.len(),
                    positive_on_record: pos
                        .iter()
                        .filter(|(_, b)| b.record_statistic.is_some_and(|v| v > 0.0))
                        .count(),
                    positive_correct: pos.iter().filter(|(o, _)| right(o)).count(),
                    not_positive: neg.len(),
                    not_positive_correct: neg.iter().filter(|(o, _)| right(o)).count(),
                    median_statistic: median(sel.iter().filter_map(|(_, b)| b.statistic).collect()),
                }
            })
            .collect(),
    }
}
