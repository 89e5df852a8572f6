//! Labelled scenario sweeps: seeded draws (or a grid) over the moving load, roughness and the
//! TMD, simulated, passed through the sensor model and turned into feature rows.
//!
//! Case i is drawn from its own random stream (ChaCha8, stream i of the seed), so any subset
//! of cases (a shard) is computed exactly as in the whole set, in any order, on any machine:
//! the same seed gives bit-identical rows.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use spanlab_identify::IdentifyConfig;
use spanlab_model::{Scenario, SolverOptions, simulate};
use spanlab_signal::SensorModel;

use crate::error::DataError;
use crate::features::{ChannelInput, FeatureRow, Labels, channel_features};
use crate::record::{Channel, Record, TimeBase, Unit};

/// What to draw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SweepConfig {
    /// Number of cases (random draws); ignored with a grid.
    pub n: usize,
    /// Seed of the draws and of the sensor noise.
    pub seed: u64,
    /// Moving mass range in kg.
    pub mass_kg: (f64, f64),
    /// Speed range in m/s.
    pub speed_m_per_s: (f64, f64),
    /// Share of cases with a TMD.
    pub tmd_fraction: f64,
    /// TMD mass as a multiple of the configured TMD's.
    pub tmd_mass_scale: (f64, f64),
    /// TMD frequency as a multiple of the configured TMD's.
    pub tmd_frequency_scale: (f64, f64),
    /// TMD damping ratio range.
    pub tmd_damping_ratio: (f64, f64),
    /// Roughness RMS range in m.
    pub roughness_rms_m: (f64, f64),
    /// Grid instead of random draws: every combination of these masses, speeds and
    /// TMD presence (the configured TMD), with the configured roughness.
    pub grid: Option<Grid>,
}

/// A full-factorial grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Masses in kg.
    pub mass_kg: Vec<f64>,
    /// Speeds in m/s.
    pub speed_m_per_s: Vec<f64>,
    /// TMD presence values.
    pub tmd_present: Vec<bool>,
}

impl Default for SweepConfig {
    fn default() -> Self {
        Self {
            n: 1000,
            seed: 1,
            mass_kg: (10.0, 50.0),
            speed_m_per_s: (0.2, 0.6),
            tmd_fraction: 0.5,
            tmd_mass_scale: (0.7, 1.3),
            tmd_frequency_scale: (0.7, 1.3),
            tmd_damping_ratio: (0.005, 0.02),
            roughness_rms_m: (0.0, 3e-6),
            grid: None,
        }
    }
}

/// One drawn case.
#[derive(Debug, Clone)]
pub struct Case {
    /// Index in the whole set.
    pub index: usize,
    /// The scenario to simulate.
    pub scenario: Scenario,
    /// Its labels.
    pub labels: Labels,
    /// Noise seed of its sensors.
    pub noise_seed: u64,
}

impl Case {
    /// Record id: `case-<index>`.
    pub fn id(&self) -> String {
        format!("case-{:06}", self.index)
    }
}

fn range(rng: &mut ChaCha8Rng, r: (f64, f64)) -> f64 {
    if r.1 > r.0 {
        rng.random_range(r.0..r.1)
    } else {
        r.0
    }
}

fn labels_of(s: &Scenario) -> Labels {
    let t = s.tmds.first();
    Labels {
        tmd_present: Some(t.is_some()),
        mass_kg: Some(s.moving_mass.mass_kg),
        speed_m_per_s: Some(s.moving_mass.speed_m_per_s),
        tmd_mass_kg: t.map(|t| t.mass_kg),
        tmd_frequency_hz: t.map(|t| t.omega_rad_per_s() / (2.0 * std::f64::consts::PI)),
        tmd_damping_ratio: t.map(|t| t.damping_ratio),
        roughness_rms_m: Some(s.roughness.rms_m),
    }
}

/// All cases of the sweep around `base` (its beam, stations, time grid and TMD).
pub fn draw(cfg: &SweepConfig, base: &Scenario) -> Vec<Case> {
    if let Some(g) = &cfg.grid {
        let mut out = Vec::new();
        for &m in &g.mass_kg {
            for &v in &g.speed_m_per_s {
                for &tmd in &g.tmd_present {
                    let mut s = base.clone();
                    s.moving_mass.mass_kg = m;
                    s.moving_mass.speed_m_per_s = v;
                    if !tmd {
                        s.tmds.clear();
                    }
                    let index = out.len();
                    out.push(Case {
                        index,
                        labels: labels_of(&s),
                        scenario: s,
                        noise_seed: cfg.seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
                    });
                }
            }
        }
        return out;
    }
    (0..cfg.n)
        .map(|index| {
            let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
            rng.set_stream(index as u64);
            let mut s = base.clone();
            s.moving_mass.mass_kg = range(&mut rng, cfg.mass_kg);
            s.moving_mass.speed_m_per_s = range(&mut rng, cfg.speed_m_per_s);
            s.roughness.rms_m = range(&mut rng, cfg.roughness_rms_m);
            s.roughness.seed = rng.random();
            let with_tmd = rng.random::<f64>() < cfg.tmd_fraction;
            let (ms, fs_, z) = (
                range(&mut rng, cfg.tmd_mass_scale),
                range(&mut rng, cfg.tmd_frequency_scale),
                range(&mut rng, cfg.tmd_damping_ratio),
            );
            if with_tmd {
                for t in &mut s.tmds {
                    let f = t.omega_rad_per_s() / (2.0 * std::f64::consts::PI);
                    t.mass_kg *= ms;
                    t.stiffness_n_per_m = None;
                    t.frequency_hz = Some(f * fs_);
                    t.damping_ratio = z;
                }
            } else {
                s.tmds.clear();
            }
            Case {
                index,
                labels: labels_of(&s),
                scenario: s,
                noise_seed: rng.random(),
            }
        })
        .collect()
}

/// Simulates a case, measures it with the sensor model and returns the record.
pub fn measure(case: &Case, sensor: &SensorModel) -> Result<Record, DataError> {
    let fail = |m: String| DataError::Feature {
        record: case.id(),
        channel: "*".into(),
        message: m,
    };
    let r = simulate(&case.scenario, &SolverOptions::default()).map_err(|e| fail(e.to_string()))?;
    let fs_sim = 1.0 / case.scenario.time.dt_s;
    let sensor = SensorModel {
        seed: case.noise_seed,
        ..sensor.clone()
    };
    let channels = r
        .acceleration_channels()
        .into_iter()
        .enumerate()
        .map(|(i, (name, a))| {
            let samples = sensor
                .measure(a, fs_sim, i as u64)
                .map_err(|e| fail(e.to_string()))?;
            let station_m = case
                .scenario
                .stations
                .iter()
                .find(|s| name == format!("acc_{}_m_per_s2", s.name))
                .map(|s| s.position_m)
                .or_else(|| {
                    case.scenario
                        .tmds
                        .iter()
                        .find(|t| name == format!("acc_{}_m_per_s2", t.name))
                        .map(|t| t.position_m)
                });
            Ok(Channel {
                name,
                unit: Unit::MPerS2,
                station_m,
                sensor: Some(format!(
                    "model: {} ug/sqrt(Hz), {} bit over +-{} g, {} Hz",
                    sensor.noise_density_g_per_sqrt_hz * 1e6,
                    sensor.resolution_bits,
                    sensor.range_g,
                    sensor.sample_rate_hz
                )),
                samples,
            })
        })
        .collect::<Result<Vec<_>, DataError>>()?;
    Ok(Record {
        source: case.id().into(),
        fs_hz: sensor.sample_rate_hz,
        time_base: TimeBase::Given,
        channels,
        labels: case.labels.clone(),
    })
}

/// Feature rows of every channel of a measured case.
pub fn case_features(
    case: &Case,
    record: &Record,
    cfg: &IdentifyConfig,
) -> Result<Vec<FeatureRow>, DataError> {
    record
        .channels
        .iter()
        .map(|c| {
            channel_features(
                ChannelInput {
                    record: &case.id(),
                    channel: &c.name,
                    station_m: c.station_m,
                    samples: &c.samples,
                    fs_hz: record.fs_hz,
                },
                &case.labels,
                cfg,
            )
        })
        .collect()
}

/// A measured record with its id.
pub type NamedRecord = (String, Record);

/// What [`run`] gives back: the feature rows, and the records when kept.
pub type SweepOutput = (Vec<FeatureRow>, Vec<NamedRecord>);

/// Runs `cases` in parallel (rayon), calling `done` after each; rows keep the cases' order.
/// With `keep_records`, the measured records come back too.
pub fn run(
    cases: &[Case],
    sensor: &SensorModel,
    cfg: &IdentifyConfig,
    keep_records: bool,
    done: &(dyn Fn() + Sync),
) -> Result<SweepOutput, DataError> {
    let per_case: Vec<(Vec<FeatureRow>, Option<NamedRecord>)> = cases
        .par_iter()
        .map(|c| {
            let rec = measure(c, sensor)?;
            let rows = case_features(c, &rec, cfg)?;
            done();
            Ok((rows, keep_records.then(|| (c.id(), rec))))
        })
        .collect::<Result<Vec<_>, DataError>>()?;
    let mut rows = Vec::new();
    let mut records = Vec::new();
    for (r, rec) in per_case {
        rows.extend(r);
        records.extend(rec);
    }
    Ok((rows, records))
}
