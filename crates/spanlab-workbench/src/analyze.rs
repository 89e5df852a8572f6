//! `analyze`: TMD identification of records, with each channel's spectra, fundamental,
//! free-decay damping and ridges, a recording and a feature table on request.

use std::path::PathBuf;

use serde_json::{Value, json};
use spanlab_data::Record;
use spanlab_identify::{F0Prior, Trace};
use spanlab_rerun::Finished;

use crate::analysis::{analyse, identify};
use crate::bail;
use crate::config::WorkspaceConfig;
use crate::error::{Context, Result};
use crate::load::{LoadRequest, check_outputs, load_records};
use crate::log::Log;
use crate::recording::{RecordingRequest, check_streamed, finished_json, log_runs};
use crate::run::{Run, RunIdentify};

/// What to analyse and how.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AnalyzeRequest {
    /// The records.
    pub load: LoadRequest,
    /// A prior on the bare structure's fundamental in Hz (None: `identify.f0_hz`, and with
    /// `"auto"` nothing is assumed about the structure).
    pub f0_hz: Option<f64>,
    /// The prior's relative tolerance (None: `identify.f0_tolerance`).
    pub f0_tolerance: Option<f64>,
    /// The free-vibration tail for the tail test, s (None: `identify.tail_s`).
    pub tail_s: Option<f64>,
    /// Test against the model's frozen-time trace of the configured crossing.
    pub trace: bool,
    /// Also write the feature table here.
    pub features_out: Option<PathBuf>,
    /// The recording.
    pub recording: RecordingRequest,
}

/// The identification settings of a measured record: the request's f0 prior and tail, else
/// the configuration's; without either prior the record is analysed blind.
pub fn run_identify(
    cfg: &WorkspaceConfig,
    f0_hz: Option<f64>,
    f0_tolerance: Option<f64>,
    tail_s: Option<f64>,
) -> Result<RunIdentify> {
    let tail_s = tail_s.unwrap_or(cfg.identify.tail_s);
    if !(tail_s.is_finite() && tail_s >= 0.0) {
        bail!("--tail-s {tail_s}: give a non-negative number of seconds");
    }
    let tolerance = f0_tolerance.unwrap_or(cfg.identify.f0_tolerance);
    if !(tolerance.is_finite() && tolerance > 0.0 && tolerance <= 0.5) {
        bail!("--f0-tolerance {tolerance}: give a fraction of f0 in (0, 0.5], e.g. 0.05");
    }
    let prior = match f0_hz.or(cfg.identify.f0_hz.hz()) {
        Some(f) if f.is_finite() && f > 0.0 => Some(F0Prior {
            f0_hz: f,
            tolerance,
        }),
        Some(f) => {
            bail!("--f0-hz {f}: give the bare span's fundamental as a positive number of Hz")
        }
        None => None,
    };
    Ok(RunIdentify {
        // Blind: a placeholder until the record's modes give f0.
        f0_hz: prior.map_or(f64::NAN, |p| p.f0_hz),
        tail_s,
        prior,
        f0_from_record: prior.is_none(),
    })
}

/// A measured record as a run.
pub fn measured_run(
    record: Record,
    title: String,
    identify: RunIdentify,
    trace: Option<Trace>,
) -> Run {
    Run {
        title,
        record,
        simulation: None,
        identify,
        trace,
        analysis: None,
        identification: None,
        modes: None,
        tmd: None,
        decision_modes: None,
        tmd_decides: false,
    }
}

/// The records of `load` as runs for a feature table; a blind record (no f0 prior) is
/// analysed and identified first, since its PSD features are scored against the bare
/// fundamental its own modes give; with `identify_all` every record is (record-level rows
/// need it).
pub fn feature_runs(
    cfg: &WorkspaceConfig,
    load: &LoadRequest,
    ident: RunIdentify,
    identify_all: bool,
    log: Log,
) -> Result<Vec<Run>> {
    let mut runs = Vec::new();
    for r in load_records(load, log)? {
        let title = r.id.clone();
        let mut run = measured_run(r, title, ident, None);
        if ident.f0_from_record || identify_all {
            analyse(cfg, &mut run)?;
            identify(cfg, &mut run, false).with_context(|| format!("analysing {}", run.title))?;
        }
        runs.push(run);
    }
    Ok(runs)
}

/// What [`analyze`] found.
pub struct AnalyzeReport {
    /// The records, analysed and identified.
    pub runs: Vec<Run>,
    /// The recording, if one was asked for.
    pub recorded: Option<Finished>,
}

/// Analyses the request's records.
pub fn analyze(cfg: &WorkspaceConfig, req: &AnalyzeRequest, log: Log) -> Result<AnalyzeReport> {
    let ident = run_identify(cfg, req.f0_hz, req.f0_tolerance, req.tail_s)?;
    match ident.prior {
        Some(p) => log.debug(format!(
            "prior on the bare fundamental: {:.3} Hz ± {:.0} %",
            p.f0_hz,
            100.0 * p.tolerance
        )),
        None => log.debug("blind: nothing assumed about the structure"),
    }
    let trace = if req.trace {
        Some(Trace::from_scenario(&cfg.scenario, 0.25)?)
    } else {
        None
    };
    let records = load_records(&req.load, log)?;
    check_outputs(
        &[
            ("--out", req.features_out.as_deref()),
            ("--rrd", req.recording.rrd.as_deref()),
        ],
        &req.load,
        &records,
    )?;
    if let Some(p) = &req.features_out {
        spanlab_data::table::check_table_path(p, "--out")?;
    }
    let mut runs = Vec::new();
    for rec in records {
        let title = rec.source.display().to_string();
        let mut run = measured_run(rec, title, ident, trace.clone());
        analyse(cfg, &mut run)?;
        identify(cfg, &mut run, req.trace).with_context(|| format!("analysing {}", run.title))?;
        runs.push(run);
    }
    let refs: Vec<&Run> = runs.iter().collect();
    let name = if runs.len() == 1 {
        format!("analyze: {}", runs[0].title)
    } else {
        format!("analyze: {} records", runs.len())
    };
    let recorded = log_runs(cfg, log, &req.recording, &name, "/records", &refs)?;
    if let Some(path) = &req.features_out {
        let rows = crate::features::rows(cfg, &refs, None)?;
        crate::features::write(&rows, path)?;
        log.info(format!(
            "wrote {} feature rows to {}",
            rows.len(),
            path.display()
        ));
    }
    Ok(AnalyzeReport { runs, recorded })
}

impl AnalyzeReport {
    /// The `analyze --json` document.
    pub fn json(&self) -> Value {
        let records: Vec<Value> = self
            .runs
            .iter()
            .map(|run| {
                let (Some(id), Some(an)) = (&run.identification, &run.analysis) else {
                    return Value::Null;
                };
                json!({
                    "file": run.record.source,
                    "fs_hz": run.record.fs_hz,
                    "f0_hz": run.identify.f0_hz,
                    "f0_prior_hz": run.identify.prior.map(|p| p.f0_hz),
                    "tmd_present": id.tmd_present,
                    "score": id.score,
                    "tmd": run.tmd,
                    "channels_not_read": run.record.left_out,
                    "channels": id.channels.iter().filter_map(|c| {
                        let a = an.iter().find(|a| a.name == c.name)?;
                        Some(json!({
                            "name": c.name,
                            "peaks_hz": c.peaks_hz,
                            "split": c.split,
                            "upper_ridge_fraction": c.upper_ridge_fraction,
                            "fundamental_hz": a.fundamental.frequency_hz,
                            "free_decay": a.fundamental.free_decay,
                            "ridges": a.ridges().iter().map(ridge_json).collect::<Vec<_>>(),
                        }))
                    }).collect::<Vec<_>>(),
                })
            })
            .collect();
        json!({ "records": records, "recording": finished_json(&self.recorded) })
    }

    /// Fails when streaming was asked for and did not happen (after every output is done).
    pub fn check_streamed(&self) -> Result<()> {
        check_streamed(&self.recorded)
    }
}

/// A ridge's summary: its span in time and frequency.
pub fn ridge_json(r: &spanlab_signal::Ridge) -> Value {
    let (lo, hi) = r.freq_range_hz();
    json!({"start_s": r.start_s(), "end_s": r.end_s(), "f_min_hz": lo, "f_max_hz": hi,
           "mean_hz": r.mean_freq_hz(), "frames": r.times_s.len()})
}
