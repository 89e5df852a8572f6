//! Declarative pipelines: a TOML file of stages (simulate, load, sensor, analyze, identify,
//! modes, features, export, sweep, log, figures, report) run in order over named runs. Each stage is a
//! function of the workbench; none goes through the command line's types.

mod claims;
mod figures;
pub mod spec;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};
use spanlab_signal::noise_stream;

use crate::analysis::{analyse, identify};
use crate::analyze::{measured_run, run_identify};
use crate::bail;
use crate::config::WorkspaceConfig;
use crate::error::{Context, Result};
use crate::load::{LoadRequest, load_records};
use crate::log::Log;
use crate::recording::{RecordingRequest, check_streamed, log_runs};
use crate::run::Run;
use crate::simulate::{SimulateRequest, simulate, simulated_run};
use crate::sweep::{SweepRequest, sweep};
use spec::{Pipeline, Stage};

/// A pipeline to run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PipelineRequest {
    /// The pipeline file.
    pub pipeline: PathBuf,
    /// Output folder (None: `output.dir/NAME`).
    pub out: Option<PathBuf>,
    /// Also stream or copy the first `log` stage's recording.
    pub recording: RecordingRequest,
}

/// What the pipeline wrote, relative to its output folder, by kind.
#[derive(Debug, Default)]
pub struct Outputs {
    /// Files by kind.
    pub files: BTreeMap<String, Vec<String>>,
}

impl Outputs {
    fn add(&mut self, kind: &str, rel: &Path) {
        self.files
            .entry(kind.into())
            .or_default()
            .push(rel.to_string_lossy().replace('\\', "/"));
    }
}

/// What a pipeline did.
pub struct PipelineReport {
    /// The summary (`summary.json` plus `out_dir` and `seconds`).
    pub summary: Value,
    /// The report stage's comparison table, if the pipeline has one.
    pub claims: Option<Value>,
    /// The recordings the log stages made.
    pub recordings: Vec<Option<spanlab_rerun::Finished>>,
}

impl PipelineReport {
    /// Fails when streaming was asked for and did not happen.
    pub fn check_streamed(&self) -> Result<()> {
        for r in &self.recordings {
            check_streamed(r)?;
        }
        Ok(())
    }
}

/// The runs a stage selects (all so far when `ids` is empty).
fn select<'a>(runs: &'a [Run], ids: &[String]) -> Vec<&'a Run> {
    if ids.is_empty() {
        runs.iter().collect()
    } else {
        ids.iter()
            .filter_map(|id| runs.iter().find(|r| r.id() == id))
            .collect()
    }
}

fn select_mut<'a>(runs: &'a mut [Run], ids: &[String]) -> Vec<&'a mut Run> {
    runs.iter_mut()
        .filter(|r| ids.is_empty() || ids.iter().any(|i| i == r.id()))
        .collect()
}

/// Expands `{real}` and `{paper_reference}` in a path.
fn expand(cfg: &WorkspaceConfig, s: &str) -> PathBuf {
    PathBuf::from(
        s.replace("{real}", &cfg.datasets.real.to_string_lossy())
            .replace(
                "{paper_reference}",
                &cfg.datasets.paper_reference.to_string_lossy(),
            ),
    )
}

fn simulate_stage(cfg: &WorkspaceConfig, st: &spec::SimulateStage) -> Result<Run> {
    let sub = cfg
        .with_sets(&st.set)
        .with_context(|| format!("simulate stage `{}`", st.id))?;
    let sim = simulate(
        &sub,
        &SimulateRequest {
            tmd: st.tmd,
            solver: st.solver,
        },
    )
    .with_context(|| format!("simulate stage `{}`", st.id))?;
    let title = st.title.clone().unwrap_or_else(|| st.id.clone());
    simulated_run(&sub, &st.id, title, sim)
}

fn load_stage(cfg: &WorkspaceConfig, st: &spec::LoadStage, log: Log) -> Result<Run> {
    let file = expand(cfg, &st.file);
    if !file.exists() {
        let fix = if st.file.contains("{real}") {
            "The measured records are not shipped (CC BY-SA 4.0); point datasets.real at their \
             folder in workspace.toml, or pass --set datasets.real=PATH"
        } else if st.file.contains("{paper_reference}") {
            "Generate the paper's data set with `spanlab dataset paper-reference --out DIR` and \
             point datasets.paper_reference at DIR"
        } else {
            "Check the path (a relative one is read from the folder spanlab runs in)"
        };
        bail!(
            "load stage `{}`: {} does not exist. {fix}",
            st.id,
            file.display()
        );
    }
    let req = LoadRequest {
        files: vec![file.clone()],
        unit: st.unit,
        columns: st.columns.clone(),
        resample: st.resample,
        fs_hz: st.fs_hz,
        ..LoadRequest::default()
    };
    let mut records = load_records(&req, log).with_context(|| format!("load stage `{}`", st.id))?;
    let mut rec = records
        .pop()
        .ok_or_else(|| crate::error::invalid(format!("load stage `{}`: no record read", st.id)))?;
    rec.id = st.id.clone();
    let ident = run_identify(cfg, st.f0_hz, None, st.tail_s)?;
    let title = st.title.clone().unwrap_or_else(|| st.id.clone());
    Ok(measured_run(rec, title, ident, None))
}

/// Passes the runs' channels through the `[sensor]` model; each channel's noise comes from
/// the stage's (or the configuration's) seed and the stream of its run's id and its name.
fn sensor_stage(cfg: &WorkspaceConfig, runs: &mut [Run], st: &spec::SensorStage) -> Result<()> {
    let mut model = cfg.sensor.clone();
    if let Some(s) = st.seed {
        model.seed = s;
    }
    for run in select_mut(runs, &st.runs) {
        let fs_in = run.record.fs_hz;
        let id = run.record.id.clone();
        for c in &mut run.record.channels {
            c.samples = model
                .measure(&c.samples, fs_in, noise_stream(&id, &c.name))
                .with_context(|| format!("sensor stage on run `{id}`"))?;
        }
        run.record.fs_hz = model.sample_rate_hz;
        // Everything computed from the old samples goes.
        run.analysis = None;
        run.identification = None;
        run.modes = None;
        run.tmd = None;
        run.decision_modes = None;
        run.tmd_decides = false;
    }
    Ok(())
}

/// Where a pipeline writes.
fn out_dir(cfg: &WorkspaceConfig, p: &Pipeline, req: &PipelineRequest) -> PathBuf {
    req.out
        .clone()
        .unwrap_or_else(|| cfg.output.dir.join(&p.name))
}

/// State a pipeline carries from stage to stage.
struct State<'a> {
    cfg: &'a WorkspaceConfig,
    log: Log,
    out: PathBuf,
    base: PathBuf,
    runs: Vec<Run>,
    outputs: Outputs,
    recordings: Vec<Option<spanlab_rerun::Finished>>,
    report: Option<(spec::ReportStage, Value)>,
    sweeps: Vec<Value>,
    /// `run --rrd/--connect/--spawn`: taken by the first log stage.
    extra_recording: Option<RecordingRequest>,
}

impl State<'_> {
    fn stage(&mut self, stage: &Stage, bar: &indicatif::ProgressBar) -> Result<()> {
        let cfg = self.cfg;
        match stage {
            Stage::Simulate(st) => self.runs.push(simulate_stage(cfg, st)?),
            Stage::Load(st) => self.runs.push(load_stage(cfg, st, self.log)?),
            Stage::Sensor(st) => sensor_stage(cfg, &mut self.runs, st)?,
            Stage::Analyze(sel) => {
                for r in select_mut(&mut self.runs, &sel.runs) {
                    analyse(cfg, r)?;
                }
            }
            Stage::Identify(st) => {
                for r in select_mut(&mut self.runs, &st.runs) {
                    identify(cfg, r, st.trace)?;
                }
            }
            Stage::Modes(st) => self.modes_stage(st)?,
            Stage::Features(st) => {
                // A blind run's f0 is the record's own, found by identifying it (as
                // `spanlab features` does): a load stage without `f0_hz` needs no identify
                // stage before its features.
                for r in select_mut(&mut self.runs, &st.runs) {
                    if r.identify.f0_from_record && r.identification.is_none() {
                        if r.analysis.is_none() {
                            analyse(cfg, r)?;
                        }
                        identify(cfg, r, false)?;
                    }
                }
                let rows = crate::features::rows(cfg, &select(&self.runs, &st.runs), None)?;
                crate::features::write(&rows, &self.out.join(&st.file))?;
                self.outputs.add("features", &st.file);
                if let Some(file) = &st.record_file {
                    let rows = select(&self.runs, &st.runs)
                        .into_iter()
                        .map(|r| {
                            crate::features::record_row(r).with_context(|| {
                                "the features stage's record_file: add analyze and identify stages before it"
                                    .to_string()
                            })
                        })
                        .collect::<Result<Vec<_>>>()?;
                    crate::features::write_records(&rows, &self.out.join(file))?;
                    self.outputs.add("record_features", file);
                }
            }
            Stage::Export(st) => {
                for r in select(&self.runs, &st.runs) {
                    for f in &st.formats {
                        let rel = st.dir.join(format!(
                            "{}.{}",
                            r.id(),
                            match f {
                                spec::RecordFormat::Csv => "csv",
                                spec::RecordFormat::Parquet => "parquet",
                            }
                        ));
                        let path = self.out.join(&rel);
                        match f {
                            spec::RecordFormat::Csv => {
                                spanlab_data::write_record_csv(&r.record, &path)?
                            }
                            spec::RecordFormat::Parquet => {
                                spanlab_data::write_record(&r.record, &path)?
                            }
                        }
                        self.outputs.add("records", &rel);
                    }
                }
            }
            Stage::Sweep(st) => {
                let dir = self.out.join(&st.dir);
                let req = SweepRequest {
                    out: dir.clone(),
                    spec: st.spec.as_ref().map(|s| self.base.join(s)),
                    n: Some(st.n),
                    seed: Some(st.seed),
                    shard: (0, 1),
                    records: st.records,
                    recording: RecordingRequest {
                        rrd: Some(dir.join("sweep.rrd")),
                        ..RecordingRequest::default()
                    },
                };
                let log = self.log;
                let report = bar.suspend(|| sweep(cfg, &req, log))?;
                report.check_streamed()?;
                self.sweeps.push(report.summary(&req));
                self.outputs.add("sweep", &st.dir.join("features"));
                self.outputs.add("sweep", &st.dir.join("record_features"));
                self.outputs.add("rrd", &st.dir.join("sweep.rrd"));
            }
            Stage::Log(st) => self.log_stage(st)?,
            Stage::Figures(st) => {
                for f in &st.figures {
                    figures::draw(
                        &self.runs,
                        f,
                        cfg.analysis.f_max_hz,
                        &self.out.join(&f.file),
                    )
                    .with_context(|| format!("figure {}", f.file.display()))?;
                    self.outputs.add("figures", &f.file);
                }
            }
            Stage::Report(st) => {
                let table = claims::table(cfg, &self.runs, st)?;
                self.report = Some((st.clone(), table));
            }
        }
        Ok(())
    }

    /// The modal analysis of each selected run, and its diagram when asked for.
    fn modes_stage(&mut self, st: &spec::ModesStage) -> Result<()> {
        let options = st.options.options(self.cfg)?;
        let runs = select_mut(&mut self.runs, &st.runs);
        let several = runs.len() > 1;
        for run in runs {
            let t0 = std::time::Instant::now();
            let result =
                crate::modes::record_modes(self.cfg, &run.record, &options, &st.options.references)
                    .with_context(|| format!("run `{}`", run.id()))?;
            self.log.info(format!(
                "run `{}`: {} modes ({:?}, {:.0} ms)",
                run.id(),
                result.modes.len(),
                result.method,
                t0.elapsed().as_secs_f64() * 1e3
            ));
            if let Some(file) = &st.figure {
                let rel = if several {
                    crate::modes::suffixed(file, run.id())
                } else {
                    file.clone()
                };
                crate::modes::draw_figure(&run.record, &result, &self.out.join(&rel))?;
                self.outputs.add("figures", &rel);
            }
            run.modes = Some(result);
        }
        Ok(())
    }

    /// The stage's file, and the live viewer of `run --connect/--spawn`; `run --rrd` gets a
    /// copy of the finished file.
    fn log_stage(&mut self, st: &spec::LogStage) -> Result<()> {
        let extra = self.extra_recording.take();
        let file = self.out.join(&st.file);
        let mut sinks = extra.clone().unwrap_or_default();
        sinks.rrd = Some(file.clone());
        let chosen = select(&self.runs, &st.runs);
        for r in &chosen {
            r.analysis()?;
        }
        let done = log_runs(
            self.cfg,
            self.log,
            &sinks,
            &format!("pipeline: {}", file.display()),
            "/runs",
            &chosen,
        )?;
        self.outputs.add("rrd", &st.file);
        if let Some(copy) = extra.as_ref().and_then(|r| r.rrd.as_ref()) {
            let bytes = std::fs::read(&file)
                .map_err(|e| crate::error::invalid(format!("reading {}: {e}", file.display())))?;
            spanlab_io::write_bytes_atomic(copy, &bytes)?;
            self.log
                .info(format!("copied the recording to {}", copy.display()));
        }
        self.recordings.push(done);
        Ok(())
    }
}

/// Runs a pipeline.
pub fn run(cfg: &WorkspaceConfig, req: &PipelineRequest, log: Log) -> Result<PipelineReport> {
    let p: Pipeline = spec::read(&req.pipeline)?;
    let out = out_dir(cfg, &p, req);
    log.info(format!(
        "pipeline `{}`: {} stages into {}",
        p.name,
        p.stages.len(),
        out.display()
    ));
    if !req.recording.is_empty() && !p.stages.iter().any(|s| matches!(s, Stage::Log(_))) {
        bail!(
            "{}: --rrd, --connect and --spawn record the pipeline's log stage, and it has none: \
             add a [[stage]] with kind = \"log\"",
            req.pipeline.display()
        );
    }
    // Every output the stages name, and `--rrd`, checked before stage 1 writes: none the
    // pipeline file or another output, each writable.
    let declared: Vec<(String, PathBuf)> = p
        .output_files()
        .into_iter()
        .map(|(key, rel)| (key, out.join(rel)))
        .collect();
    let mut outputs: Vec<(&str, Option<&Path>)> = declared
        .iter()
        .map(|(key, path)| (key.as_str(), Some(path.as_path())))
        .collect();
    outputs.push(("--rrd", req.recording.rrd.as_deref()));
    spanlab_io::check_outputs(&outputs, &[&req.pipeline])
        .with_context(|| format!("{}", req.pipeline.display()))?;
    // Each simulate stage's `set`, applied to the configuration before stage 1 runs.
    for (i, stage) in p.stages.iter().enumerate() {
        if let Stage::Simulate(st) = stage {
            cfg.with_sets(&st.set).with_context(|| {
                format!(
                    "{}: stage {} (simulate `{}`)",
                    req.pipeline.display(),
                    i + 1,
                    st.id
                )
            })?;
        }
    }
    let bar = log.bar(
        p.stages.len() as u64,
        "{elapsed_precise} [{bar:30}] {pos}/{len} stages: {msg}",
    );
    let t0 = std::time::Instant::now();
    let mut state = State {
        cfg,
        log,
        base: req
            .pipeline
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default(),
        out: out.clone(),
        runs: Vec::new(),
        outputs: Outputs::default(),
        recordings: Vec::new(),
        report: None,
        sweeps: Vec::new(),
        extra_recording: Some(req.recording.clone()),
    };
    for (i, stage) in p.stages.iter().enumerate() {
        let kind = stage.kind();
        bar.set_message(kind);
        state
            .stage(stage, &bar)
            .with_context(|| format!("{}: stage {} ({kind})", req.pipeline.display(), i + 1))?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    let secs = t0.elapsed().as_secs_f64();
    let mut summary = json!({
        "pipeline": p.name,
        "description": p.description,
        "runs": state.runs.iter().map(Run::summary_json).collect::<Vec<_>>(),
    });
    if !state.sweeps.is_empty() {
        summary["sweeps"] = Value::Array(std::mem::take(&mut state.sweeps));
    }
    let claims = match &state.report {
        Some((st, table)) => {
            state.outputs.add("summary", &st.file);
            summary["claims"] = table.clone();
            summary["outputs"] = serde_json::to_value(&state.outputs.files)?;
            let text = serde_json::to_string_pretty(&summary)?;
            spanlab_io::write_atomic(&out.join(&st.file), |w| writeln!(w, "{text}"))?;
            Some(table.clone())
        }
        None => None,
    };
    summary["outputs"] = serde_json::to_value(&state.outputs.files)?;
    summary["out_dir"] = json!(out);
    summary["seconds"] = json!(secs);
    log.info(format!(
        "pipeline `{}` done in {secs:.1} s: {}",
        p.name,
        state
            .outputs
            .files
            .iter()
            .map(|(k, v)| format!("{} {k}", v.len()))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    Ok(PipelineReport {
        summary,
        claims,
        recordings: state.recordings,
    })
}
