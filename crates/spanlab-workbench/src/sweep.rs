//! Labelled scenario sweeps, simulated, passed through the sensor model and turned into
//! feature rows in parallel, written as Hive-partitioned Parquet: a lab sweep (seeded draws or
//! a grid over the configured beam's moving load, roughness and TMD) or a field sweep (the
//! `[field]` ranges: structures of 3–15 Hz, light to heavy TMDs around Den Hartog's optimum,
//! ambient, hammer and crossing records, 1–3 stations; see [`crate::detection_set`]).
//!
//! Every record is analysed blind, as `analyze` does a measured record: its channel rows are
//! scored against the bare fundamental its own modes give, and its record-level row carries
//! the modes, the blind decision and the PSD plateau.
//!
//! Case i is drawn from its own random stream (ChaCha8, stream i of the seed), and each of
//! its channels gets its own sensor noise (the seed mixed with the case's id and the
//! channel's name), so any subset of cases (a shard) is computed exactly as in the whole
//! set, in any order, on any machine: the same seed gives bit-identical rows.

use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use spanlab_data::Record;
use spanlab_data::table::{write_channel_features, write_record_features};
use spanlab_identify::{FeatureRow, RecordFeatures};
use spanlab_model::{Channel, Labels, ResponseFields, Scenario, SolverOptions, simulate};
use spanlab_signal::{SensorModel, noise_stream};

use crate::analysis::{analyse, identify, identify_config};
use crate::analyze::{measured_run, run_identify};
use crate::bail;
use crate::config::WorkspaceConfig;
use crate::detection_set::FieldRanges;
use crate::error::{Context, Result, invalid};
use crate::features::{record_row, rows_of};
use crate::log::Log;
use crate::recording::{RecordingRequest, check_streamed, finished_json, record};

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
    /// A field sweep over these ranges instead of the lab draws (the mass, speed, TMD and
    /// roughness ranges above are then unused; `n` and `seed` still apply).
    pub field: Option<FieldRanges>,
    /// Overrides of the workspace configuration for every case, as `--set` takes them
    /// (e.g. `["moving_mass.mass_kg=0", "ambient.psd_n2_per_hz=100"]`; with a mass range of
    /// [0, 0] no mass crosses). Each case draws its own ambient seed.
    pub set: Vec<String>,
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
            field: None,
            set: Vec::new(),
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
    /// Its own sensor (field cases draw their noise density), else the sweep's.
    pub sensor: Option<SensorModel>,
    /// Only the structure's stations are measured (a field record: nobody hands you the
    /// TMD mass's own acceleration, and a row of it would give the label away).
    pub stations_only: bool,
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

fn case(index: usize, scenario: Scenario) -> Case {
    Case {
        index,
        labels: Labels::of(&scenario),
        scenario,
        sensor: None,
        stations_only: false,
    }
}

/// The cases of the sweep whose index `keep` accepts: a field sweep's from its ranges, a
/// lab sweep's around the configured scenario (its beam, stations, time grid and TMD).
pub fn draw_cases(
    sc: &SweepConfig,
    cfg: &WorkspaceConfig,
    keep: &dyn Fn(usize) -> bool,
) -> Result<Vec<Case>> {
    let Some(field) = &sc.field else {
        return Ok(draw(sc, &cfg.scenario)
            .into_iter()
            .filter(|c| keep(c.index))
            .collect());
    };
    if sc.grid.is_some() {
        bail!("sweep spec: give [grid] (a lab grid) or [field] (field draws), not both");
    }
    field
        .check()
        .map_err(|m| invalid(format!("sweep spec [field]: {m}")))?;
    (0..sc.n)
        .filter(|&i| keep(i))
        .map(|index| {
            let c = field.case(cfg, "case", sc.seed, index)?;
            Ok(Case {
                index,
                labels: c.labels(),
                scenario: c.scenario,
                sensor: Some(c.sensor),
                stations_only: true,
            })
        })
        .collect()
}

/// All cases of a lab sweep around `base` (its beam, stations, time grid and TMD).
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
                    out.push(case(out.len(), s));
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
            if s.ambient.is_on() {
                s.ambient.seed = rng.random();
            }
            let with_tmd = rng.random::<f64>() < cfg.tmd_fraction;
            let (ms, fs_, z) = (
                range(&mut rng, cfg.tmd_mass_scale),
                range(&mut rng, cfg.tmd_frequency_scale),
                range(&mut rng, cfg.tmd_damping_ratio),
            );
            if with_tmd {
                for t in &mut s.tmds {
                    let f = t.tuned_frequency_hz();
                    t.mass_kg *= ms;
                    t.stiffness_n_per_m = None;
                    t.frequency_hz = Some(f * fs_);
                    t.damping_ratio = z;
                }
            } else {
                s.tmds.clear();
            }
            case(index, s)
        })
        .collect()
}

/// Simulates a scenario and measures its channels with `sensor` (each channel's noise from
/// `sensor.seed` and the stream of (`id`, channel name)): the record as a sensor saw it.
pub fn measure(
    id: &str,
    scenario: &Scenario,
    labels: &Labels,
    sensor: &SensorModel,
) -> Result<Record> {
    let channels = simulate_channels(scenario)?;
    measure_channels(id, channels, 1.0 / scenario.time.dt_s, labels, sensor)
}

/// A scenario's channels as they move: the true accelerations (m/s²) at its stations and
/// TMD masses, sampled every `scenario.time.dt_s`, before any sensor.
pub fn simulate_channels(scenario: &Scenario) -> Result<Vec<Channel>> {
    // Only the channels are formed: the response's other series are not.
    let r = simulate(
        scenario,
        &SolverOptions {
            fields: ResponseFields::Channels,
            ..SolverOptions::default()
        },
    )?;
    Ok(r.channels())
}

/// The record `sensor` makes of true `channels` sampled at `fs_sim_hz` ([`measure`]'s second
/// half).
pub fn measure_channels(
    id: &str,
    channels: Vec<Channel>,
    fs_sim_hz: f64,
    labels: &Labels,
    sensor: &SensorModel,
) -> Result<Record> {
    let description = format!(
        "model: {} ug/sqrt(Hz), {} bit over +-{} g, {} Hz",
        sensor.noise_density_g_per_sqrt_hz * 1e6,
        sensor.resolution_bits,
        sensor.range_g,
        sensor.sample_rate_hz
    );
    let channels = channels
        .into_iter()
        .map(|mut c| {
            c.samples = sensor.measure(&c.samples, fs_sim_hz, noise_stream(id, &c.name))?;
            c.sensor = Some(description.clone());
            Ok(c)
        })
        .collect::<Result<Vec<_>, spanlab_signal::SignalError>>()?;
    let mut rec = Record::new(id, sensor.sample_rate_hz, channels);
    rec.labels = labels.clone();
    Ok(rec)
}

/// One case's output: its feature rows and, when kept, its record.
pub struct CaseOutput {
    /// Index of the case.
    pub index: usize,
    /// Feature rows, one per channel.
    pub rows: Vec<FeatureRow>,
    /// The record-level row.
    pub record_row: RecordFeatures,
    /// The measured record, when asked for.
    pub record: Option<Record>,
}

/// Measures one case and analyses it blind, with the configuration's `[identify]` settings
/// as `spanlab features` does: its channel rows (scored against the record's own
/// fundamental) and its record-level row.
pub fn case_output(
    c: &Case,
    cfg: &WorkspaceConfig,
    sensor: &SensorModel,
    keep_record: bool,
) -> Result<CaseOutput> {
    let id = c.id();
    let mut rec = measure(
        &id,
        &c.scenario,
        &c.labels,
        c.sensor.as_ref().unwrap_or(sensor),
    )?;
    if c.stations_only {
        rec.channels.retain(|ch| ch.on_structure());
    }
    // The configured tail, as `spanlab features` takes a record made elsewhere: training
    // rows and the rows a classifier is later applied to come from the same settings.
    let ident = run_identify(cfg, None, None, None)?;
    let mut run = measured_run(rec, id, ident, None);
    analyse(cfg, &mut run)?;
    identify(cfg, &mut run, false)?;
    let rows = rows_of(cfg, &run, &identify_config(cfg, &run)?, None)?;
    let record_row = record_row(&run)?;
    Ok(CaseOutput {
        index: c.index,
        rows,
        record_row,
        record: keep_record.then_some(run.record),
    })
}

/// Runs `cases` in parallel (rayon), calling `done` after each; outputs keep the cases' order.
pub fn run_cases(
    cases: &[Case],
    cfg: &WorkspaceConfig,
    sensor: &SensorModel,
    keep_records: bool,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<CaseOutput>> {
    cases
        .par_iter()
        .map(|c| {
            let out = case_output(c, cfg, sensor, keep_records)
                .with_context(|| format!("sweep case {}", c.id()))?;
            done();
            Ok(out)
        })
        .collect()
}

/// Parses `i/n` with 0 ≤ i < n.
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| invalid(format!("--shard {s}: write it as i/n, e.g. --shard 3/16")))?;
    let (i, n): (usize, usize) = (
        i.trim()
            .parse()
            .map_err(|_| invalid(format!("--shard {s}: i must be a whole number")))?,
        n.trim()
            .parse()
            .map_err(|_| invalid(format!("--shard {s}: n must be a whole number")))?,
    );
    if n == 0 || i >= n {
        bail!("--shard {s}: need 0 <= i < n");
    }
    Ok((i, n))
}

/// A sweep to run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SweepRequest {
    /// Output folder.
    pub out: PathBuf,
    /// Sweep specification file (TOML); None: the defaults.
    pub spec: Option<PathBuf>,
    /// Number of cases (overrides the spec's).
    pub n: Option<usize>,
    /// Seed (overrides the spec's).
    pub seed: Option<u64>,
    /// This shard (i, n) of the cases.
    pub shard: (usize, usize),
    /// Also write each measured record.
    pub records: bool,
    /// The summary recording.
    pub recording: RecordingRequest,
}

/// What a sweep did.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// Cases run (this shard's).
    pub scenarios: usize,
    /// Feature rows written.
    pub rows: usize,
    /// Seed of the draws.
    pub seed: u64,
    /// Wall time, s.
    pub seconds: f64,
    /// The channel-level feature file.
    pub features: PathBuf,
    /// The record-level feature file.
    pub record_features: PathBuf,
    /// The records' blind decisions against their labels.
    pub confusion: spanlab_rerun::Confusion,
    /// The summary recording, if asked for.
    pub recorded: Option<spanlab_rerun::Finished>,
}

/// Reads a sweep specification and checks it ([`SweepConfig::check`]).
pub fn read_spec(path: &Path) -> Result<SweepConfig> {
    let sc: SweepConfig = crate::config::read_toml(path, "sweep spec", "")?;
    sc.check()
        .map_err(|m| invalid(format!("{}: {m}", path.display())))?;
    Ok(sc)
}

impl SweepConfig {
    /// Checks the lab draws' ranges, the share of TMDs, the grid and the number of cases;
    /// the message names the key and the fix. (A `[field]` table is checked by
    /// [`FieldRanges::check`].)
    pub fn check(&self) -> std::result::Result<(), String> {
        if self.grid.is_none() && self.n == 0 {
            return Err("n = 0: give at least 1 case".into());
        }
        if !(0.0..=1.0).contains(&self.tmd_fraction) {
            return Err(format!(
                "tmd_fraction = {}: must lie in [0, 1]",
                self.tmd_fraction
            ));
        }
        // (key, range, the least value allowed, whether it may be that value)
        for (k, (lo, hi), least, inclusive) in [
            ("mass_kg", self.mass_kg, 0.0, true),
            ("speed_m_per_s", self.speed_m_per_s, 0.0, false),
            ("tmd_mass_scale", self.tmd_mass_scale, 0.0, false),
            ("tmd_frequency_scale", self.tmd_frequency_scale, 0.0, false),
            ("tmd_damping_ratio", self.tmd_damping_ratio, 0.0, true),
            ("roughness_rms_m", self.roughness_rms_m, 0.0, true),
        ] {
            let above = if inclusive { lo >= least } else { lo > least };
            if !(lo.is_finite() && hi.is_finite() && above && hi >= lo) {
                let op = if inclusive { "<=" } else { "<" };
                return Err(format!(
                    "{k} = [{lo}, {hi}]: give {least} {op} low <= high (a range, low first)"
                ));
            }
        }
        if self.tmd_damping_ratio.1 >= 1.0 {
            return Err(format!(
                "tmd_damping_ratio = {:?}: give damping ratios below 1 (fractions, not percent)",
                self.tmd_damping_ratio
            ));
        }
        if let Some(g) = &self.grid {
            if g.mass_kg.is_empty() || g.speed_m_per_s.is_empty() || g.tmd_present.is_empty() {
                return Err(
                    "[grid]: give at least one value in each of mass_kg, speed_m_per_s and \
                     tmd_present"
                        .into(),
                );
            }
            if let Some(m) = g.mass_kg.iter().find(|m| !(m.is_finite() && **m >= 0.0)) {
                return Err(format!("[grid] mass_kg: {m} is not a mass >= 0 kg"));
            }
            if let Some(v) = g
                .speed_m_per_s
                .iter()
                .find(|v| !(v.is_finite() && **v > 0.0))
            {
                return Err(format!("[grid] speed_m_per_s: {v} is not a speed > 0 m/s"));
            }
        }
        Ok(())
    }
}

/// Runs a sweep: draws, simulates and featurises this shard's cases, writes
/// `out/features/shard=I/part-0.parquet` (and the records with `records`), and records its
/// summary when asked.
pub fn sweep(cfg: &WorkspaceConfig, req: &SweepRequest, log: Log) -> Result<SweepReport> {
    if req.out.is_file() {
        bail!(
            "--out {}: names a file: give a folder for the sweep's tables",
            req.out.display()
        );
    }
    spanlab_io::check_outputs(&[("--rrd", req.recording.rrd.as_deref())], &[])?;
    let mut sc = match &req.spec {
        Some(p) => read_spec(p)?,
        None => SweepConfig::default(),
    };
    if let Some(n) = req.n {
        if n == 0 {
            bail!("--n 0: give at least 1 case");
        }
        if let (Some(_), Some(spec)) = (&sc.grid, &req.spec) {
            bail!(
                "--n {n}: the [grid] of {} fixes the cases (every combination of its values): \
                 drop --n, or give random draws instead of the grid",
                spec.display()
            );
        }
        sc.n = n;
    }
    if let Some(s) = req.seed {
        sc.seed = s;
    }
    let (shard, shards) = req.shard;
    let owned_cfg;
    let cfg = if sc.set.is_empty() {
        cfg
    } else {
        owned_cfg = cfg
            .with_sets(&sc.set)
            .with_context(|| "the sweep spec's `set`".to_string())?;
        &owned_cfg
    };
    let sensor = SensorModel {
        seed: sc.seed,
        ..cfg.sensor_for_simulation()?
    };
    let mine = draw_cases(&sc, cfg, &|i| i % shards == shard)?;
    let bar = log.bar(
        mine.len() as u64,
        "{elapsed_precise} [{bar:40}] {pos}/{len} scenarios ({per_sec}, eta {eta})",
    );
    let t0 = std::time::Instant::now();
    let outputs = run_cases(&mine, cfg, &sensor, req.records, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let seconds = t0.elapsed().as_secs_f64();
    let part_of = |table: &str| {
        req.out
            .join(table)
            .join(format!("shard={shard}"))
            .join("part-0.parquet")
    };
    let part = part_of("features");
    let record_part = part_of("record_features");
    let rows: Vec<FeatureRow> = outputs.iter().flat_map(|o| o.rows.clone()).collect();
    write_channel_features(&rows, &part)?;
    let record_rows: Vec<RecordFeatures> = outputs.iter().map(|o| o.record_row.clone()).collect();
    write_record_features(&record_rows, &record_part)?;
    if req.records {
        let dir = req.out.join("records").join(format!("shard={shard}"));
        for rec in outputs.iter().filter_map(|o| o.record.as_ref()) {
            spanlab_data::write_record(rec, &dir.join(format!("{}.parquet", rec.id)))?;
        }
    }
    log.info(format!(
        "{} scenarios ({} rows) in {seconds:.1} s, {:.0} scenarios/s; wrote {}, {}{}",
        mine.len(),
        rows.len(),
        mine.len() as f64 / seconds,
        part.display(),
        record_part.display(),
        if req.records {
            format!(
                " and the records in {}",
                req.out
                    .join("records")
                    .join(format!("shard={shard}"))
                    .display()
            )
        } else {
            String::new()
        }
    ));
    let points: Vec<spanlab_rerun::SweepPoint> = outputs
        .iter()
        .flat_map(|o| {
            o.rows.iter().map(move |r| spanlab_rerun::SweepPoint {
                case: o.index as i64,
                tmd_present: r.labels.tmd_present,
                tmd_detected: r.tmd_detected,
                score: r.split_score,
                f_low_hz: r.f_low_hz,
                f_high_hz: r.f_high_hz,
            })
        })
        .collect();
    let recorded = record(
        log,
        &req.recording,
        &format!("sweep: {} scenarios, seed {}", mine.len(), sc.seed),
        |rec| {
            spanlab_rerun::log_sweep_summary(rec, &points)?;
            Ok(spanlab_rerun::Layout::Sweep)
        },
    )?;
    Ok(SweepReport {
        scenarios: mine.len(),
        rows: rows.len(),
        seed: sc.seed,
        seconds,
        features: part,
        record_features: record_part,
        // The record-level blind decision against the labels.
        confusion: spanlab_rerun::Confusion::of(
            &outputs
                .iter()
                .map(|o| spanlab_rerun::SweepPoint {
                    case: o.index as i64,
                    tmd_present: o.record_row.labels.tmd_present,
                    tmd_detected: o.record_row.decision.present,
                    score: o.record_row.decision.probability,
                    f_low_hz: None,
                    f_high_hz: None,
                })
                .collect::<Vec<_>>(),
        ),
        recorded,
    })
}

impl SweepReport {
    /// The `sweep --json` document: the run's files and speed, and the records' blind
    /// decisions against the labels (as in [`SweepReport::summary`]).
    pub fn json(&self, req: &SweepRequest) -> Value {
        json!({
            "recording": finished_json(&self.recorded),
            "scenarios": self.scenarios,
            "rows": self.rows,
            "seed": self.seed,
            "detection": self.detection(),
            "shard": req.shard.0,
            "shards": req.shard.1,
            "seconds": self.seconds,
            "scenarios_per_s": self.scenarios as f64 / self.seconds,
            "features": self.features,
            "record_features": self.record_features,
            "records": req.records.then(|| req.out.join("records")),
        })
    }

    /// The deterministic summary (counts, and the records' blind decisions against the
    /// labels).
    pub fn summary(&self, req: &SweepRequest) -> Value {
        json!({
            "scenarios": self.scenarios,
            "rows": self.rows,
            "seed": self.seed,
            "shard": req.shard.0,
            "shards": req.shard.1,
            "detection": self.detection(),
        })
    }

    /// The records' blind decisions against their labels: the confusion counts and the
    /// accuracy.
    fn detection(&self) -> Value {
        let c = &self.confusion;
        json!({
            "true_positive": c.true_positive,
            "false_positive": c.false_positive,
            "false_negative": c.false_negative,
            "true_negative": c.true_negative,
            "accuracy": c.accuracy(),
        })
    }

    /// Fails when streaming was asked for and did not happen.
    pub fn check_streamed(&self) -> Result<()> {
        check_streamed(&self.recorded)
    }
}
