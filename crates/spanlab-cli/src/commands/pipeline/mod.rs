//! `spanlab run`: declarative pipelines of stages (simulate, load, sensor, analyze, identify,
//! features, sweep, log, figures, report) over named runs.

mod claims;
mod figures;
pub mod spec;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result, anyhow, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{Value, json};
use spanlab_data::features::Labels;
use spanlab_identify::{ChannelAnalysis, RecordResult, Trace, identify_record};
use spanlab_model::{Response, Scenario, SolverKind, simulate};
use spanlab_signal::energy::{max_abs, sum_sq};

use super::Context;
use super::inputs::Input;
use crate::args::{RecordArgs, RunArgs, UnitChoice};
use crate::output::{Verbosity, write_atomic};
use spec::{Pipeline, Stage, TmdSpec};

/// One run: a simulation or a measured record, and what the stages made of it.
pub struct Run {
    /// Id.
    pub id: String,
    /// Title.
    pub title: String,
    /// The scenario and its response, for simulated runs.
    pub sim: Option<(Scenario, Response)>,
    /// Sampling rate of the channels in Hz.
    pub fs_hz: f64,
    /// Channels (name, legend, samples in m/s²): stations, then TMDs.
    pub channels: Vec<(String, String, Vec<f64>)>,
    /// Names of the channels on the beam (identification uses these).
    pub beam_channels: Vec<String>,
    /// Labels, for feature tables.
    pub labels: Labels,
    /// The bare fundamental for identification, Hz.
    pub f0_hz: f64,
    /// Tail for the tail test, s.
    pub tail_s: f64,
    /// Source file of measured runs.
    pub source: Option<PathBuf>,
    /// Spectra, after `analyze`.
    pub analysis: Option<Vec<ChannelAnalysis>>,
    /// Identification, after `identify`.
    pub identification: Option<RecordResult>,
    /// Model trace (simulated runs).
    pub trace: Option<Trace>,
}

impl Run {
    fn analysis(&self) -> Result<&[ChannelAnalysis]> {
        self.analysis.as_deref().ok_or_else(|| {
            anyhow!(
                "run `{}` has no spectra: add an analyze stage before this one",
                self.id
            )
        })
    }

    /// The analysed channel `name`.
    pub fn channel(&self, name: &str) -> Result<&ChannelAnalysis> {
        self.analysis()?
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| {
                anyhow!(
                    "run `{}` has no channel `{name}` (it has {})",
                    self.id,
                    self.channels
                        .iter()
                        .map(|c| c.0.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
    }
}

/// What the pipeline wrote, relative to its output folder.
#[derive(Default)]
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

fn select<'a>(runs: &'a [Run], ids: &[String]) -> Vec<&'a Run> {
    if ids.is_empty() {
        runs.iter().collect()
    } else {
        ids.iter()
            .filter_map(|id| runs.iter().find(|r| &r.id == id))
            .collect()
    }
}

fn select_mut<'a>(runs: &'a mut [Run], ids: &[String]) -> Vec<&'a mut Run> {
    runs.iter_mut()
        .filter(|r| ids.is_empty() || ids.contains(&r.id))
        .collect()
}

/// Expands `{real}` and `{paper_reference}` in a path.
fn expand(ctx: &Context, s: &str) -> PathBuf {
    PathBuf::from(
        s.replace("{real}", &ctx.cfg.datasets.real.to_string_lossy())
            .replace(
                "{paper_reference}",
                &ctx.cfg.datasets.paper_reference.to_string_lossy(),
            ),
    )
}

fn simulate_stage(ctx: &Context, st: &spec::SimulateStage) -> Result<Run> {
    let (cfg, _) = crate::config::load_with(ctx.cfg.clone(), &st.set)
        .with_context(|| format!("simulate stage `{}`", st.id))?;
    let sub = Context {
        cfg,
        json: ctx.json,
        log: ctx.log,
    };
    let tmd = match st.tmd {
        TmdSpec::Configured => crate::args::TmdChoice::Configured,
        TmdSpec::None => crate::args::TmdChoice::None,
        TmdSpec::DenHartog => crate::args::TmdChoice::DenHartog,
    };
    let s = super::simulate::scenario_for(&sub, tmd)?;
    let mut opts = sub.cfg.solver.clone();
    if let Some(m) = &st.solver {
        opts.method = match m.as_str() {
            "default" => SolverKind::Default,
            "zoh" => SolverKind::Zoh,
            "paper" => SolverKind::Paper,
            other => bail!(
                "simulate stage `{}`: solver = \"{other}\": use \"default\", \"zoh\" or \"paper\"",
                st.id
            ),
        };
    }
    let r = simulate(&s, &opts).with_context(|| format!("simulate stage `{}`", st.id))?;
    let channels: Vec<(String, String, Vec<f64>)> = super::record::simulated_channels(&r)
        .into_iter()
        .map(|(n, legend, x)| (n.to_string(), legend, x.to_vec()))
        .collect();
    let tmd0 = s.tmds.first();
    let labels = Labels {
        tmd_present: Some(!s.tmds.is_empty()),
        mass_kg: Some(s.moving_mass.mass_kg),
        speed_m_per_s: Some(s.moving_mass.speed_m_per_s),
        tmd_mass_kg: tmd0.map(|t| t.mass_kg),
        tmd_frequency_hz: tmd0.map(|t| t.omega_rad_per_s() / (2.0 * std::f64::consts::PI)),
        tmd_damping_ratio: tmd0.map(|t| t.damping_ratio),
        roughness_rms_m: Some(s.roughness.rms_m),
    };
    let title = st.title.clone().unwrap_or_else(|| st.id.clone());
    // The trace's two hypotheses: this crossing on the bare span, and with the run's TMD
    // (for a run without one, the configured TMD); none when there is no TMD at all.
    let hypothesis = if s.tmds.is_empty() {
        sub.cfg.scenario()
    } else {
        s.clone()
    };
    let trace = if hypothesis.tmds.is_empty() {
        None
    } else {
        Some(Trace::from_scenario(&hypothesis, 0.25)?)
    };
    Ok(Run {
        id: st.id.clone(),
        title,
        fs_hz: 1.0 / s.time.dt_s,
        beam_channels: r.stations.iter().map(|x| x.name.clone()).collect(),
        channels,
        labels,
        f0_hz: sub.cfg.f0_hz()?,
        tail_s: sub.cfg.identify.tail_s,
        source: None,
        analysis: None,
        identification: None,
        trace,
        sim: Some((s, r)),
    })
}

fn load_stage(ctx: &Context, st: &spec::LoadStage) -> Result<Run> {
    let file = expand(ctx, &st.file);
    if !file.exists() {
        bail!(
            "load stage `{}`: {} does not exist. The measured records are not shipped (CC BY-SA 4.0); \
             point datasets.real at their folder in workspace.toml, or pass --set datasets.real=PATH",
            st.id,
            file.display()
        );
    }
    let unit = match st.unit.as_str() {
        "m/s2" => UnitChoice::MPerS2,
        "g" => UnitChoice::G,
        u => bail!(
            "load stage `{}`: unit = \"{u}\": use \"m/s2\" or \"g\"",
            st.id
        ),
    };
    let args = RecordArgs {
        files: vec![file.clone()],
        channels: Vec::new(),
        f0_hz: st.f0_hz,
        unit,
        fs: None,
        columns: st.columns.as_ref().map(|c| c.join(",")),
        resample: st.resample,
        tail_s: st.tail_s,
    };
    let mut inputs =
        super::inputs::load(ctx, &args).with_context(|| format!("load stage `{}`", st.id))?;
    let inp = inputs
        .pop()
        .ok_or_else(|| anyhow!("load stage `{}`: no record read", st.id))?;
    let cfg = super::inputs::identify_config(ctx, &args)?;
    Ok(Run {
        id: st.id.clone(),
        title: st.title.clone().unwrap_or_else(|| st.id.clone()),
        sim: None,
        fs_hz: inp.fs_hz,
        beam_channels: inp.channels.iter().map(|c| c.0.clone()).collect(),
        channels: inp
            .channels
            .into_iter()
            .map(|(n, x)| (n.clone(), n, x))
            .collect(),
        labels: inp.labels,
        f0_hz: cfg.f0_hz,
        tail_s: cfg.tail_s,
        source: Some(file),
        analysis: None,
        identification: None,
        trace: None,
    })
}

fn sensor_stage(ctx: &Context, runs: &mut [Run], st: &spec::SensorStage) -> Result<()> {
    let mut model = ctx.cfg.sensor.clone();
    if let Some(s) = st.seed {
        model.seed = s;
    }
    for (k, run) in runs.iter_mut().enumerate() {
        if !(st.runs.is_empty() || st.runs.contains(&run.id)) {
            continue;
        }
        let fs_in = run.fs_hz;
        for (i, ch) in run.channels.iter_mut().enumerate() {
            ch.2 = model
                .measure(&ch.2, fs_in, ((k as u64) << 16) + i as u64)
                .with_context(|| format!("sensor stage on run `{}`", run.id))?;
        }
        run.fs_hz = model.sample_rate_hz;
        run.analysis = None;
        run.identification = None;
    }
    Ok(())
}

fn identify_stage(ctx: &Context, runs: &mut [Run], st: &spec::IdentifyStage) -> Result<()> {
    let base = ctx.cfg.identify_config()?;
    for run in select_mut(runs, &st.runs) {
        let cfg = spanlab_identify::IdentifyConfig {
            f0_hz: run.f0_hz,
            tail_s: run.tail_s,
            ..base.clone()
        };
        let beam: Vec<(&str, &[f64])> = run
            .channels
            .iter()
            .filter(|c| run.beam_channels.contains(&c.0))
            .map(|c| (c.0.as_str(), c.2.as_slice()))
            .collect();
        let trace = if st.trace { run.trace.as_ref() } else { None };
        run.identification = Some(
            identify_record(&beam, run.fs_hz, &cfg, trace)
                .map_err(|e| anyhow!("identify stage on run `{}`: {e}", run.id))?,
        );
    }
    Ok(())
}

fn as_inputs(runs: &[&Run]) -> Vec<Input> {
    runs.iter()
        .map(|r| Input {
            path: r.source.clone().unwrap_or_else(|| PathBuf::from(&r.id)),
            id: r.id.clone(),
            fs_hz: r.fs_hz,
            channels: r
                .channels
                .iter()
                .map(|c| (c.0.clone(), c.2.clone()))
                .collect(),
            labels: r.labels.clone(),
        })
        .collect()
}

fn log_stage(
    ctx: &Context,
    runs: &[Run],
    st: &spec::LogStage,
    file: &Path,
    extra: Option<&crate::args::RecordingArgs>,
) -> Result<Option<spanlab_rerun::Finished>> {
    // The stage's file, and the live viewer of `run --connect/--spawn`; `run --rrd` gets a
    // copy of the finished file (see `copy_atomic`).
    let mut sinks = extra.map(super::record::sinks).unwrap_or_default();
    sinks.rrd = Some(file.to_path_buf());
    let chosen = select(runs, &st.runs);
    for r in &chosen {
        r.analysis()?;
    }
    super::record::record(
        ctx,
        &sinks,
        &format!("pipeline: {}", file.display()),
        |rec| {
            let mut layouts = Vec::new();
            for r in &chosen {
                let model = match (&r.trace, &r.sim) {
                    (Some(t), Some((s, _))) => spanlab_rerun::model_tracks(t, !s.tmds.is_empty()),
                    _ => Vec::new(),
                };
                let d = spanlab_rerun::RunData {
                    prefix: if chosen.len() == 1 {
                        String::new()
                    } else {
                        format!("/runs/{}", r.id)
                    },
                    title: r.title.clone(),
                    simulation: r.sim.as_ref().map(|(s, resp)| (s, resp)),
                    channels: r.analysis()?,
                    legends: r.channels.iter().map(|c| c.1.clone()).collect(),
                    band_hz: ctx.cfg.analysis.band_hz(r.fs_hz),
                    model,
                    identification: r.identification.as_ref().map(|i| (r.f0_hz, i)),
                    scene: ctx.cfg.scene_options(),
                };
                layouts.push(spanlab_rerun::log_run(rec, &d)?.0);
            }
            Ok(spanlab_rerun::Layout::Runs(layouts))
        },
    )
}

/// Copies a finished file to `to` through a temporary beside it.
fn copy_atomic(from: &Path, to: &Path) -> Result<()> {
    let bytes = std::fs::read(from).with_context(|| format!("reading {}", from.display()))?;
    write_atomic(to, |w| Ok(w.write_all(&bytes)?))
}

/// JSON of one run for the summary.
fn run_json(r: &Run) -> Value {
    let acc: Vec<Value> = r
        .channels
        .iter()
        .map(|(n, _, x)| {
            json!({
                "channel": n,
                "max_abs_acc_m_per_s2": max_abs(x),
                "sum_sq_acc_m2_per_s4": sum_sq(x),
            })
        })
        .collect();
    let id = r.identification.as_ref().map(|i| {
        json!({
            "tmd_present": i.tmd_present,
            "score": i.score,
            "channels": i.channels.iter().map(|c| json!({
                "name": c.name,
                "score": c.split.score,
                "f_low_hz": c.split.f_low_hz,
                "f_high_hz": c.split.f_high_hz,
                "f_tmd_est_hz": c.split.f_tmd_est_hz,
                "mass_ratio_est": c.split.mass_ratio_est,
            })).collect::<Vec<_>>(),
        })
    });
    let tmd = r
        .sim
        .as_ref()
        .and_then(|(_, resp)| resp.tmds.first())
        .map(|t| {
            json!({
                "name": t.name,
                "energy_flow_end_j": t.energy_flow_j.last(),
                "dissipated_energy_j": t.dissipated_energy_j.last(),
                "max_abs_contact_force_n": max_abs(&t.contact_force_n),
            })
        });
    let scenario = r.sim.as_ref().map(|(s, _)| {
        json!({
            "mass_kg": s.moving_mass.mass_kg,
            "speed_m_per_s": s.moving_mass.speed_m_per_s,
            "tmds": s.tmds.iter().map(|t| json!({
                "position_m": t.position_m,
                "mass_kg": t.mass_kg,
                "frequency_hz": t.omega_rad_per_s() / (2.0 * std::f64::consts::PI),
                "damping_ratio": t.damping_ratio,
            })).collect::<Vec<_>>(),
        })
    });
    json!({
        "id": r.id,
        "title": r.title,
        "fs_hz": r.fs_hz,
        "samples": r.channels.first().map_or(0, |c| c.2.len()),
        "scenario": scenario,
        "channels": acc,
        "identification": id,
        "tmd": tmd,
    })
}

/// Runs the command.
pub fn run(ctx: &Context, a: &RunArgs) -> Result<()> {
    let p: Pipeline = spec::read(&a.pipeline)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| ctx.cfg.output.dir.join(&p.name));
    let base = a
        .pipeline
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    ctx.log.info(format!(
        "pipeline `{}`: {} stages into {}",
        p.name,
        p.stages.len(),
        out.display()
    ));
    let bar = if ctx.log.0 == Verbosity::Quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(p.stages.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} stages: {msg}")
            .map_err(|e| anyhow!("{e}"))?,
    );
    let t0 = std::time::Instant::now();
    let mut runs: Vec<Run> = Vec::new();
    let mut outputs = Outputs::default();
    let mut recordings = Vec::new();
    let mut report: Option<(spec::ReportStage, Value)> = None;
    let mut extra_recording = Some(&a.recording);
    if !super::record::sinks(&a.recording).is_empty()
        && !p.stages.iter().any(|s| matches!(s, Stage::Log(_)))
    {
        bail!(
            "{}: --rrd, --connect and --spawn record the pipeline's log stage, and it has none: \
             add a [[stage]] with kind = \"log\"",
            a.pipeline.display()
        );
    }
    let mut sweeps: Vec<Value> = Vec::new();
    for (i, stage) in p.stages.iter().enumerate() {
        let what = |s: &Stage| {
            format!("{s:?}")
                .split('(')
                .next()
                .unwrap_or("")
                .to_lowercase()
        };
        bar.set_message(what(stage));
        let fail = |e: anyhow::Error| {
            e.context(format!(
                "{}: stage {} ({})",
                a.pipeline.display(),
                i + 1,
                what(stage)
            ))
        };
        (|| -> Result<()> {
            match stage {
                Stage::Simulate(st) => runs.push(simulate_stage(ctx, st)?),
                Stage::Load(st) => runs.push(load_stage(ctx, st)?),
                Stage::Sensor(st) => sensor_stage(ctx, &mut runs, st)?,
                Stage::Analyze(sel) => {
                    for r in select_mut(&mut runs, &sel.runs) {
                        let an = r
                            .channels
                            .iter()
                            .map(|(n, _, x)| {
                                ChannelAnalysis::compute(n, x, r.fs_hz, &ctx.cfg.analysis)
                            })
                            .collect::<Result<Vec<_>, _>>()
                            .with_context(|| format!("spectra of run `{}`", r.id))?;
                        r.analysis = Some(an);
                    }
                }
                Stage::Identify(st) => identify_stage(ctx, &mut runs, st)?,
                Stage::Features(st) => {
                    let base_cfg = ctx.cfg.identify_config()?;
                    let mut rows = Vec::new();
                    for r in select(&runs, &st.runs) {
                        // Each run's own f_s and tail (a measured structure's, say).
                        let cfg = spanlab_identify::IdentifyConfig {
                            f0_hz: r.f0_hz,
                            tail_s: r.tail_s,
                            ..base_cfg.clone()
                        };
                        rows.extend(super::features::rows(&as_inputs(&[r]), &cfg, None)?);
                    }
                    super::features::write(&rows, &out.join(&st.file))?;
                    outputs.add("features", &st.file);
                }
                Stage::Sweep(st) => {
                    let args = crate::args::SweepArgs {
                        out: out.join(&st.dir),
                        spec: st.spec.as_ref().map(|s| base.join(s)),
                        n: Some(st.n),
                        seed: Some(st.seed),
                        shard: None,
                        records: st.records,
                        recording: crate::args::RecordingArgs {
                            rrd: Some(out.join(&st.dir).join("sweep.rrd")),
                            ..Default::default()
                        },
                    };
                    let quiet = Context {
                        cfg: ctx.cfg.clone(),
                        json: false,
                        log: ctx.log,
                    };
                    let summary = bar.suspend(|| super::sweep::run_summary(&quiet, &args))?;
                    sweeps.push(summary);
                    outputs.add("sweep", &st.dir.join("features"));
                    outputs.add("rrd", &st.dir.join("sweep.rrd"));
                }
                Stage::Log(st) => {
                    let extra = extra_recording.take();
                    let file = out.join(&st.file);
                    let done = log_stage(ctx, &runs, st, &file, extra)?;
                    outputs.add("rrd", &st.file);
                    if let Some(copy) = extra.and_then(|r| r.rrd.as_ref()) {
                        copy_atomic(&file, copy)?;
                        ctx.log
                            .info(format!("copied the recording to {}", copy.display()));
                    }
                    recordings.push(done);
                }
                Stage::Figures(st) => {
                    for f in &st.figures {
                        figures::draw(&runs, f, ctx.cfg.analysis.f_max_hz, &out.join(&f.file))
                            .with_context(|| format!("figure {}", f.file.display()))?;
                        outputs.add("figures", &f.file);
                    }
                }
                Stage::Report(st) => {
                    let table = claims::table(ctx, &runs, st)?;
                    report = Some((st.clone(), table));
                }
            }
            Ok(())
        })()
        .map_err(fail)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    let secs = t0.elapsed().as_secs_f64();
    let mut summary = json!({
        "pipeline": p.name,
        "description": p.description,
        "runs": runs.iter().map(run_json).collect::<Vec<_>>(),
    });
    if !sweeps.is_empty() {
        summary["sweeps"] = Value::Array(sweeps);
    }
    if let Some((st, table)) = &report {
        outputs.add("summary", &st.file);
        summary["claims"] = table.clone();
        summary["outputs"] = serde_json::to_value(&outputs.files)?;
        let text = serde_json::to_string_pretty(&summary)?;
        write_atomic(&out.join(&st.file), |w| Ok(writeln!(w, "{text}")?))?;
        if !ctx.json {
            claims::print(table);
        }
    }
    summary["outputs"] = serde_json::to_value(&outputs.files)?;
    summary["out_dir"] = json!(out);
    summary["seconds"] = json!(secs);
    ctx.log.info(format!(
        "pipeline `{}` done in {secs:.1} s: {}",
        p.name,
        outputs
            .files
            .iter()
            .map(|(k, v)| format!("{} {k}", v.len()))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    if ctx.json {
        super::print_json(&summary)?;
    }
    for r in &recordings {
        super::record::check_streamed(r)?;
    }
    Ok(())
}
