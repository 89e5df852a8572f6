//! The pipeline file: a name and a list of stages with their parameters.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use spanlab_model::{SolverKind, Unit};

use crate::bail;
use crate::error::Result;
use crate::simulate::TmdChoice;

/// A pipeline file (`pipelines/NAME.toml`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pipeline {
    /// Name; outputs go to `output.dir/NAME` unless `--out` says otherwise.
    pub name: String,
    /// What it does, one line.
    #[serde(default)]
    pub description: String,
    /// The stages, run in order.
    #[serde(rename = "stage")]
    pub stages: Vec<Stage>,
}

/// One stage.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Stage {
    /// Simulate a crossing into a named run.
    Simulate(SimulateStage),
    /// Read measured records into runs.
    Load(LoadStage),
    /// Pass the runs' channels through the accelerometer model of `[sensor]`.
    Sensor(SensorStage),
    /// Spectra of every channel (PSD, spectrogram, ridges).
    Analyze(Selection),
    /// TMD identification of each run.
    Identify(IdentifyStage),
    /// Operational modal analysis of each run (SSI-cov, FDD or EFDD).
    Modes(ModesStage),
    /// Feature table of the runs.
    Features(FeaturesStage),
    /// Each run's record as files (CSV, Parquet).
    Export(ExportStage),
    /// A labelled sweep written as Hive-partitioned Parquet features.
    Sweep(SweepStage),
    /// A Rerun recording of the runs.
    Log(LogStage),
    /// PNG figures.
    Figures(FiguresStage),
    /// The JSON summary and the printed report.
    Report(ReportStage),
}

impl Stage {
    /// The stage's kind, as written in the file.
    pub fn kind(&self) -> &'static str {
        match self {
            Stage::Simulate(_) => "simulate",
            Stage::Load(_) => "load",
            Stage::Sensor(_) => "sensor",
            Stage::Analyze(_) => "analyze",
            Stage::Identify(_) => "identify",
            Stage::Modes(_) => "modes",
            Stage::Features(_) => "features",
            Stage::Export(_) => "export",
            Stage::Sweep(_) => "sweep",
            Stage::Log(_) => "log",
            Stage::Figures(_) => "figures",
            Stage::Report(_) => "report",
        }
    }
}

/// Which runs a stage applies to (all so far when empty).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Selection {
    /// Run ids.
    #[serde(default)]
    pub runs: Vec<String>,
}

/// `kind = "simulate"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateStage {
    /// Run id (unique).
    pub id: String,
    /// Title for legends and tabs.
    #[serde(default)]
    pub title: Option<String>,
    /// TMDs.
    #[serde(default)]
    pub tmd: TmdChoice,
    /// Overrides of the workspace configuration, as `--set` takes them.
    #[serde(default)]
    pub set: Vec<String>,
    /// Solver: "default", "zoh" or "paper" (default: the configuration's).
    #[serde(default)]
    pub solver: Option<SolverKind>,
}

/// `kind = "load"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadStage {
    /// Run id.
    pub id: String,
    /// Title.
    #[serde(default)]
    pub title: Option<String>,
    /// The record file; `{real}` and `{paper_reference}` expand to the `[datasets]` folders.
    pub file: String,
    /// Unit of the file's acceleration columns: "m/s2" or "g".
    #[serde(default = "default_unit")]
    pub unit: Unit,
    /// Column names for a CSV file without a header (`time_s` marks time).
    #[serde(default)]
    pub columns: Option<Vec<String>>,
    /// Resample an uneven time base.
    #[serde(default)]
    pub resample: bool,
    /// Sampling rate in Hz of a file without a time column (as `analyze --fs`).
    #[serde(default)]
    pub fs_hz: Option<f64>,
    /// A prior on the bare structure's fundamental f_s, Hz, as `analyze --f0-hz` (default:
    /// `identify.f0_hz`; "auto" there: blind).
    #[serde(default)]
    pub f0_hz: Option<f64>,
    /// Free-vibration tail for the tail test, s (default: the configuration's).
    #[serde(default)]
    pub tail_s: Option<f64>,
}

fn default_unit() -> Unit {
    Unit::MPerS2
}

/// `kind = "sensor"`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorStage {
    /// Runs.
    #[serde(default)]
    pub runs: Vec<String>,
    /// Seed of the noise (default: the configuration's sensor.seed).
    #[serde(default)]
    pub seed: Option<u64>,
}

/// `kind = "identify"`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentifyStage {
    /// Runs.
    #[serde(default)]
    pub runs: Vec<String>,
    /// Also test against the model's frozen-time trace (simulated runs only).
    #[serde(default)]
    pub trace: bool,
}

/// `kind = "modes"`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModesStage {
    /// Runs.
    #[serde(default)]
    pub runs: Vec<String>,
    /// Overrides of the `[modal]` settings, as `spanlab modes` takes them:
    /// `{ method, band_hz, orders, block_rows, picks_hz, excitation, references, segments }`.
    #[serde(default)]
    pub options: crate::modes::ModalOverrides,
    /// The stabilisation diagram (PNG) relative to the output folder; with several runs,
    /// one per run with `-<id>` before the extension.
    #[serde(default)]
    pub figure: Option<PathBuf>,
}

/// `kind = "features"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeaturesStage {
    /// Runs.
    #[serde(default)]
    pub runs: Vec<String>,
    /// Output table, relative to the output folder: .parquet or .csv.
    pub file: PathBuf,
    /// Also the record-level table (runs identified by an earlier stage), relative to the
    /// output folder.
    #[serde(default)]
    pub record_file: Option<PathBuf>,
}

/// A record file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RecordFormat {
    /// `time_s,acc_<name>_m_per_s2,...` with a header row.
    Csv,
    /// Parquet with the channels' kinds, positions and labels in its metadata.
    Parquet,
}

/// `kind = "export"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExportStage {
    /// Runs.
    #[serde(default)]
    pub runs: Vec<String>,
    /// Folder relative to the output folder: `DIR/<run id>.csv`, `DIR/<run id>.parquet`.
    pub dir: PathBuf,
    /// Formats (default both).
    #[serde(default = "both_formats")]
    pub formats: Vec<RecordFormat>,
}

fn both_formats() -> Vec<RecordFormat> {
    vec![RecordFormat::Csv, RecordFormat::Parquet]
}

/// `kind = "sweep"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepStage {
    /// Output folder relative to the output folder.
    pub dir: PathBuf,
    /// Cases.
    pub n: usize,
    /// Seed.
    #[serde(default)]
    pub seed: u64,
    /// Sweep ranges (the `spanlab sweep --spec` table), relative to the pipeline file.
    #[serde(default)]
    pub spec: Option<PathBuf>,
    /// Also write each measured record.
    #[serde(default)]
    pub records: bool,
}

/// `kind = "log"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogStage {
    /// Runs.
    #[serde(default)]
    pub runs: Vec<String>,
    /// The .rrd file relative to the output folder.
    pub file: PathBuf,
}

/// What a figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FigureKind {
    /// Acceleration time histories.
    TimeHistory,
    /// Welch PSDs in dB.
    Psd,
    /// Spectrograms with ridges and the model trace.
    Spectrogram,
    /// The TMD's energy flow E(t).
    Energy,
}

/// One panel: some runs' channel.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PanelSpec {
    /// Panel title.
    pub title: String,
    /// Runs drawn in it (one series each; a spectrogram takes the first).
    pub runs: Vec<String>,
    /// Channel (station or TMD name); energy panels use the run's first TMD.
    #[serde(default)]
    pub channel: Option<String>,
}

/// One figure.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureSpec {
    /// Kind.
    pub kind: FigureKind,
    /// PNG file relative to the output folder.
    pub file: PathBuf,
    /// Title.
    pub title: String,
    /// Panels.
    pub panels: Vec<PanelSpec>,
    /// Panels per row.
    #[serde(default = "default_columns")]
    pub columns: usize,
    /// Upper frequency shown, Hz (PSD, spectrogram).
    #[serde(default)]
    pub f_max_hz: Option<f64>,
    /// Time range shown, s.
    #[serde(default)]
    pub t_range_s: Option<[f64; 2]>,
}

fn default_columns() -> usize {
    1
}

/// `kind = "figures"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FiguresStage {
    /// The figures.
    #[serde(rename = "figure")]
    pub figures: Vec<FigureSpec>,
}

/// Which comparison table a report prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Claims {
    /// None: the runs' table only.
    None,
    /// The paper's statements against spanlab's results.
    Paper,
    /// Modal summary of measured records (fundamental, damping, ridges).
    Modal,
}

/// `kind = "report"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportStage {
    /// JSON summary relative to the output folder.
    pub file: PathBuf,
    /// The comparison table.
    #[serde(default = "default_claims")]
    pub claims: Claims,
    /// Runs the paper claims are measured on: keys `bare`, `as_built`, `den_hartog`.
    #[serde(default)]
    pub roles: std::collections::BTreeMap<String, String>,
}

fn default_claims() -> Claims {
    Claims::None
}

impl Pipeline {
    /// The files its stages name, relative to the output folder, each with the stage and
    /// key that name it (`stage 3 (features) file`): a features stage's tables, a log stage's
    /// recording, the figures, the report's summary, a sweep's recording. (The files an
    /// export or modes stage writes per run are named after the runs.)
    pub fn output_files(&self) -> Vec<(String, PathBuf)> {
        let mut out = Vec::new();
        for (i, s) in self.stages.iter().enumerate() {
            let key = |k: &str| format!("stage {} ({}) {k}", i + 1, s.kind());
            match s {
                Stage::Features(x) => {
                    out.push((key("file"), x.file.clone()));
                    if let Some(r) = &x.record_file {
                        out.push((key("record_file"), r.clone()));
                    }
                }
                Stage::Log(x) => out.push((key("file"), x.file.clone())),
                Stage::Figures(x) => {
                    for f in &x.figures {
                        out.push((key(&format!("figure `{}` file", f.title)), f.file.clone()));
                    }
                }
                Stage::Report(x) => out.push((key("file"), x.file.clone())),
                Stage::Sweep(x) => out.push((key("dir"), x.dir.join("sweep.rrd"))),
                _ => {}
            }
        }
        out
    }
}

/// Reads and checks a pipeline file; errors name the file, the field and the fix.
pub fn read(path: &Path) -> Result<Pipeline> {
    let p: Pipeline = crate::config::read_toml(
        path,
        "pipeline",
        " (stage kinds: simulate, load, sensor, analyze, identify, modes, features, export, sweep, log, figures, report)",
    )?;
    if p.name.trim().is_empty() || p.name.contains(['/', '\\']) {
        bail!(
            "{}: `name` must be a plain, non-empty folder name",
            path.display()
        );
    }
    // Runs are defined by simulate and load stages; a stage may use only runs defined before it.
    let mut ids = std::collections::BTreeSet::new();
    for (i, s) in p.stages.iter().enumerate() {
        let sel: Vec<&String> = match s {
            Stage::Sensor(x) => x.runs.iter().collect(),
            Stage::Analyze(x) => x.runs.iter().collect(),
            Stage::Identify(x) => x.runs.iter().collect(),
            Stage::Modes(x) => x.runs.iter().collect(),
            Stage::Features(x) => x.runs.iter().collect(),
            Stage::Export(x) => x.runs.iter().collect(),
            Stage::Log(x) => x.runs.iter().collect(),
            Stage::Figures(x) => x
                .figures
                .iter()
                .flat_map(|f| f.panels.iter().flat_map(|p| &p.runs))
                .collect(),
            Stage::Report(x) => x.roles.values().collect(),
            _ => Vec::new(),
        };
        for r in sel {
            if !ids.contains(r) {
                bail!(
                    "{}: stage {} refers to the run `{r}`, which no earlier simulate or load stage defines (runs so far: {})",
                    path.display(),
                    i + 1,
                    ids.iter().cloned().collect::<Vec<_>>().join(", ")
                );
            }
        }
        // A figure's file, frequency and time range, checked before any stage writes.
        if let Stage::Figures(x) = s {
            for f in &x.figures {
                let at = |what: String| {
                    crate::error::invalid(format!(
                        "{}: stage {} (figures), figure `{}`: {what}",
                        path.display(),
                        i + 1,
                        f.title
                    ))
                };
                if spanlab_figures::check_figure_path(&f.file).is_err() {
                    return Err(at(format!(
                        "file = {:?}: figures are written as PNG: give a .png name",
                        f.file
                    )));
                }
                if let Some(v) = f.f_max_hz.filter(|v| !(v.is_finite() && *v > 0.0)) {
                    return Err(at(format!("f_max_hz = {v}: give a frequency > 0 Hz")));
                }
                if let Some([a, b]) = f
                    .t_range_s
                    .filter(|[a, b]| !(a.is_finite() && b.is_finite() && b > a))
                {
                    return Err(at(format!(
                        "t_range_s = [{a}, {b}]: give [start, end] in s, start first"
                    )));
                }
            }
        }
        // A features stage's tables: a format spanlab writes, named before any stage runs.
        if let Stage::Features(x) = s {
            for (key, file) in [
                ("file", Some(&x.file)),
                ("record_file", x.record_file.as_ref()),
            ] {
                if let Some(file) = file {
                    spanlab_data::table::check_table_path(file, key).map_err(|e| {
                        crate::error::invalid(format!(
                            "{}: stage {} (features): {e}",
                            path.display(),
                            i + 1
                        ))
                    })?;
                }
            }
        }
        // A load stage's identification keys, checked before any stage writes and named as
        // the pipeline spells them (not as `analyze`'s flags).
        if let Stage::Load(l) = s {
            let at = |what: String| {
                crate::error::invalid(format!(
                    "{}: stage {} (load `{}`): {what}",
                    path.display(),
                    i + 1,
                    l.id
                ))
            };
            if let Some(f) = l.f0_hz.filter(|f| !(f.is_finite() && *f > 0.0)) {
                return Err(at(format!(
                    "f0_hz = {f}: give the bare structure's fundamental as a positive number \
                     of Hz, or leave the key out for identify.f0_hz (\"auto\": blind)"
                )));
            }
            if let Some(f) = l.fs_hz.filter(|f| !(f.is_finite() && *f > 0.0)) {
                return Err(at(format!(
                    "fs_hz = {f}: give the sampling rate of a file without a time column as a \
                     positive number of Hz"
                )));
            }
            if let Some(t) = l.tail_s.filter(|t| !(t.is_finite() && *t >= 0.0)) {
                return Err(at(format!(
                    "tail_s = {t}: give a non-negative number of seconds (0: no tail test)"
                )));
            }
        }
        // The paper's claims are measured on three runs: named before any stage writes.
        if let Stage::Report(r) = s
            && matches!(r.claims, Claims::Paper)
            && let Some(key) = ["bare", "as_built", "den_hartog"]
                .into_iter()
                .find(|k| !r.roles.contains_key(*k))
        {
            bail!(
                "{}: stage {} (report, claims = \"paper\") has no roles.{key}: name the runs \
                 that play bare, as_built and den_hartog, e.g. roles = {{ bare = \"bare\", \
                 as_built = \"as-built\", den_hartog = \"den-hartog\" }}",
                path.display(),
                i + 1
            );
        }
        let id = match s {
            Stage::Simulate(s) => Some(&s.id),
            Stage::Load(s) => Some(&s.id),
            _ => None,
        };
        if let Some(id) = id {
            if id.is_empty()
                || !id
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                bail!(
                    "{}: stage {} has id `{id}`: use letters, digits, - and _ only",
                    path.display(),
                    i + 1
                );
            }
            if !ids.insert(id.clone()) {
                bail!(
                    "{}: stage {} repeats the run id `{id}`: ids must be unique",
                    path.display(),
                    i + 1
                );
            }
        }
    }
    // Outputs stay in the output folder, and no two stages write one file.
    let files = p.output_files();
    for (k, (key, file)) in files.iter().enumerate() {
        if file.is_absolute()
            || file
                .components()
                .any(|c| matches!(c, std::path::Component::ParentDir))
        {
            bail!(
                "{}: {key} = {:?}: give a path inside the pipeline's output folder (no `..`, \
                 not absolute)",
                path.display(),
                file
            );
        }
        if let Some((other, _)) = files[..k].iter().find(|(_, f)| f == file) {
            bail!(
                "{}: {key} = {:?} is also {other}: give each output its own file",
                path.display(),
                file
            );
        }
    }
    Ok(p)
}
