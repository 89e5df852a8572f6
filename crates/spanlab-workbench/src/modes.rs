//! `modes`: operational modal analysis of records (SSI-cov with automatic selection, FDD or
//! EFDD), with a stabilisation diagram figure and a recording on request.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde_json::{Value, json};
use spanlab_data::Record;
use spanlab_figures::{PoleMark, StabilisationDiagram, draw_stabilisation};
use spanlab_modal::{
    ModalOptions, ModalResult, OrderRange, PoleStatus, identify_modes, mac_matrix,
};
use spanlab_rerun::Finished;

pub use spanlab_modal::{Excitation, Method};

use crate::bail;
use crate::config::WorkspaceConfig;
use crate::error::{Context, Result, invalid};
use crate::load::{LoadRequest, check_outputs, load_records};
use crate::log::Log;
use crate::recording::{RecordingRequest, check_streamed, finished_json, record};

/// Overrides of the `[modal]` settings: what the options of `spanlab modes` and the
/// `options` table of a pipeline's `modes` stage give. Absent fields keep the settings'.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModalOverrides {
    /// Method.
    pub method: Option<Method>,
    /// Band [F1, F2] in Hz; absent: the `[analysis]` band.
    pub band_hz: Option<[f64; 2]>,
    /// SSI model orders `MIN:MAX:STEP`.
    pub orders: Option<String>,
    /// SSI block rows.
    pub block_rows: Option<usize>,
    /// Manual selection: the modes nearest these frequencies, Hz.
    pub picks_hz: Vec<f64>,
    /// Excitation model.
    pub excitation: Option<Excitation>,
    /// Reference (projection) channels by name; empty: every channel.
    pub references: Vec<String>,
    /// Spread over segments of long records.
    pub segments: Option<bool>,
}

impl ModalOverrides {
    /// The analysis options: `[modal]` with these overrides; errors name the option.
    pub fn options(&self, cfg: &WorkspaceConfig) -> Result<ModalOptions> {
        let mut o = cfg.modal.options().map_err(invalid)?;
        if let Some(m) = self.method {
            o.method = m;
        }
        if let Some([lo, hi]) = self.band_hz {
            if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
                bail!("band {lo}:{hi}: need 0 <= F1 < F2 in Hz, e.g. 5:25");
            }
            o.band_hz = Some((lo, hi));
        }
        if let Some(s) = &self.orders {
            o.ssi.orders = parse_orders(s)?;
        }
        if let Some(i) = self.block_rows {
            if i == 0 {
                bail!("block rows 0: give at least 1, or leave the option out (automatic)");
            }
            o.ssi.block_rows = Some(i);
        }
        if let Some(f) = self.picks_hz.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
            bail!("pick {f} Hz: picks are positive frequencies in Hz, e.g. 11.9,17.4");
        }
        o.picks_hz = self.picks_hz.clone();
        if let Some(e) = self.excitation {
            o.excitation = e;
        }
        if let Some(seg) = self.segments {
            o.segments = seg;
        }
        Ok(o)
    }
}

/// What to identify and how.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModesRequest {
    /// The records.
    pub load: LoadRequest,
    /// Overrides of the configuration's `[modal]` settings.
    pub overrides: ModalOverrides,
    /// Write the stabilisation diagram (PNG) here; several records get `-<id>` suffixes.
    pub figure: Option<PathBuf>,
    /// The recording.
    pub recording: RecordingRequest,
}

/// Parses `F1:F2` (Hz) as a band.
pub fn parse_band(s: &str) -> Result<[f64; 2]> {
    let bad = || {
        invalid(format!(
            "--band {s}: write it as F1:F2 in Hz, e.g. --band 5:25"
        ))
    };
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let (lo, hi): (f64, f64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
        bail!("--band {s}: need 0 <= F1 < F2");
    }
    Ok([lo, hi])
}

/// Parses `--orders MIN:MAX:STEP`.
pub fn parse_orders(s: &str) -> Result<OrderRange> {
    OrderRange::parse(s).map_err(|e| invalid(e.to_string()))
}

/// One record's modal analysis.
pub struct RecordModes {
    /// The record.
    pub record: Record,
    /// The result.
    pub result: ModalResult,
    /// Wall time of the analysis, s.
    pub seconds: f64,
}

/// What [`modes`] found.
pub struct ModesReport {
    /// Per record.
    pub records: Vec<RecordModes>,
    /// The recording, if asked for.
    pub recorded: Option<Finished>,
    /// The figures written.
    pub figures: Vec<PathBuf>,
}

/// The modal analysis of one record with `options` (the band defaulting to `[analysis]`'s).
pub fn record_modes(
    cfg: &WorkspaceConfig,
    record: &Record,
    options: &ModalOptions,
    references: &[String],
) -> Result<ModalResult> {
    let names: Vec<String> = record.channels.iter().map(|c| c.name.clone()).collect();
    let data: Vec<&[f64]> = record
        .channels
        .iter()
        .map(|c| c.samples.as_slice())
        .collect();
    let mut o = options.clone();
    if o.band_hz.is_none() {
        o.band_hz = Some(cfg.analysis.band_hz(record.fs_hz));
    }
    if !references.is_empty() {
        let idx = references
            .iter()
            .map(|r| {
                names.iter().position(|n| n == r).ok_or_else(|| {
                    invalid(format!(
                        "{}: no channel `{r}` to use as a reference (--ref): the record has {}",
                        record.source.display(),
                        names.join(", ")
                    ))
                })
            })
            .collect::<Result<Vec<_>>>()?;
        o.ssi.references = Some(idx);
    }
    identify_modes(&names, &data, record.fs_hz, &o)
        .with_context(|| record.source.display().to_string())
}

/// Identifies the modes of every record of the request.
pub fn modes(cfg: &WorkspaceConfig, req: &ModesRequest, log: Log) -> Result<ModesReport> {
    let options = req.overrides.options(cfg)?;
    let records = load_records(&req.load, log)?;
    check_outputs(
        &[
            ("--out", req.figure.as_deref()),
            ("--rrd", req.recording.rrd.as_deref()),
        ],
        &req.load,
        &records,
    )?;
    if let Some(f) = &req.figure {
        spanlab_figures::check_figure_path(f)?;
    }
    let mut out = Vec::new();
    for record in records {
        let t0 = std::time::Instant::now();
        let result = record_modes(cfg, &record, &options, &req.overrides.references)?;
        let seconds = t0.elapsed().as_secs_f64();
        log.info(format!(
            "{}: {} modes ({:?}, {:.0} ms)",
            record.source.display(),
            result.modes.len(),
            result.method,
            seconds * 1e3
        ));
        out.push(RecordModes {
            record,
            result,
            seconds,
        });
    }
    let mut figures = Vec::new();
    if let Some(path) = &req.figure {
        for r in &out {
            let file = if out.len() == 1 {
                path.clone()
            } else {
                suffixed(path, &r.record.id)
            };
            draw_figure(&r.record, &r.result, &file)?;
            log.info(format!("wrote {}", file.display()));
            figures.push(file);
        }
    }
    let name = if out.len() == 1 {
        format!("modes: {}", out[0].record.source.display())
    } else {
        format!("modes: {} records", out.len())
    };
    let recorded = record(log, &req.recording, &name, |rec| {
        let mut layouts = Vec::new();
        for r in &out {
            let prefix = if out.len() == 1 {
                String::new()
            } else {
                format!("/records/{}", r.record.id)
            };
            layouts.push(spanlab_rerun::log_modes(
                rec,
                &prefix,
                &r.record.source.display().to_string(),
                &modes_view(&r.record, &r.result),
            )?);
        }
        Ok(spanlab_rerun::Layout::Modes(layouts))
    })?;
    Ok(ModesReport {
        records: out,
        recorded,
        figures,
    })
}

/// Writes the stabilisation diagram (SSI) or the singular values (FDD, EFDD) of `r`.
pub fn draw_figure(record: &Record, r: &ModalResult, file: &Path) -> Result<()> {
    Ok(draw_stabilisation(&diagram(record, r), (1300, 760), file)?)
}

/// `path` with `-id` before its extension (one figure per record).
pub fn suffixed(path: &Path, id: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_string())
        .unwrap_or_else(|| "png".into());
    path.with_file_name(format!("{stem}-{id}.{ext}"))
}

/// The stabilisation diagram of a result.
pub fn diagram(record: &Record, r: &ModalResult) -> StabilisationDiagram {
    let poles = r
        .diagram
        .iter()
        .flatten()
        .filter_map(|p| {
            let mark = match p.status {
                PoleStatus::Stable => PoleMark::Stable,
                PoleStatus::StableShape | PoleStatus::StableFrequency => PoleMark::StableFrequency,
                PoleStatus::Unstable => PoleMark::Unstable,
                PoleStatus::Spurious => return None,
            };
            Some((p.frequency_hz, p.order, mark))
        })
        .collect();
    let s1 = &r.spectrum.values[0];
    StabilisationDiagram {
        title: format!(
            "{}: {} ({} modes)",
            record.id,
            method_title(r.method),
            r.modes.len()
        ),
        poles,
        spectrum: (
            r.spectrum.freqs_hz.clone(),
            s1.iter().map(|v| spanlab_signal::to_db(*v)).collect(),
        ),
        modes: r
            .modes
            .iter()
            .map(|m| (m.frequency_hz, format!("{:.2} Hz", m.frequency_hz)))
            .collect(),
        band_hz: r.band_hz,
        max_order: r.orders_tried.1,
    }
}

fn method_title(m: Method) -> &'static str {
    match m {
        Method::Ssi => "SSI-cov stabilisation diagram",
        Method::Fdd => "FDD",
        Method::Efdd => "EFDD",
    }
}

/// The data a recording of a modal analysis shows.
pub fn modes_view<'a>(record: &'a Record, r: &'a ModalResult) -> spanlab_rerun::ModesView<'a> {
    spanlab_rerun::ModesView {
        channels: record
            .channels
            .iter()
            .map(|c| (c.name.as_str(), c.position_m))
            .collect(),
        result: r,
    }
}

/// What to say when a record gave no modes: the orders tried (SSI), or that no peak of the
/// first singular value passed (FDD, EFDD). It is a result, not an error.
pub fn no_modes_text(r: &ModalResult) -> String {
    match r.method {
        Method::Ssi => format!(
            "no modes found: no cluster of stable poles at orders {}-{}",
            r.orders_tried.0, r.orders_tried.1
        ),
        Method::Fdd | Method::Efdd => "no modes found: no peak of the first singular value \
             is prominent, dominant and wide enough"
            .into(),
    }
}

/// The description of an excitation model.
pub fn excitation_text(e: Excitation) -> &'static str {
    match e {
        Excitation::Ambient | Excitation::Auto => {
            "ambient: stationary broadband input, correlations are free responses"
        }
        Excitation::FreeDecay => "free decay: a transient, analysed from its loudest second",
    }
}

/// One record's modal analysis as JSON: the `records` entries of `modes --json` and the
/// `modes` of a pipeline run's summary.
pub fn result_json(record: &Record, res: &ModalResult, seconds: Option<f64>) -> Value {
    let shapes: Vec<_> = res.modes.iter().map(|m| m.shape_c64()).collect();
    json!({
        "file": record.source,
        "fs_hz": record.fs_hz,
        "method": res.method,
        "channels": record.channels.iter().map(|c| &c.name).collect::<Vec<_>>(),
        "band_hz": [res.band_hz.0, res.band_hz.1],
        "decimation": res.decimation,
        "excitation": res.excitation,
        "excitation_model": excitation_text(res.excitation),
        "block_rows": res.block_rows,
        "orders_tried": [res.orders_tried.0, res.orders_tried.1],
        "seconds": seconds,
        "timings": seconds.map(|_| res.timings),
        "modes": res.modes.iter().map(|m| json!({
            "frequency_hz": m.frequency_hz,
            "frequency_std_hz": m.frequency_std_hz,
            "damping_ratio": m.damping_ratio,
            "damping_std": m.damping_std,
            "shape": m.shape,
            "shape_complex": m.shape_complex.iter().map(|(a, b)| [*a, *b]).collect::<Vec<_>>(),
            "mpc": m.mpc,
            "mpd_deg": m.mpd_deg,
            "n_poles": m.n_poles,
            "orders": [m.orders.0, m.orders.1],
            "spread": m.spread,
        })).collect::<Vec<_>>(),
        "mac": mac_matrix(&shapes, &shapes),
    })
}

impl ModesReport {
    /// The `modes --json` document.
    pub fn json(&self) -> Value {
        let records: Vec<Value> = self
            .records
            .iter()
            .map(|r| result_json(&r.record, &r.result, Some(r.seconds)))
            .collect();
        json!({ "records": records, "recording": finished_json(&self.recorded), "figures": self.figures })
    }

    /// Fails when streaming was asked for and did not happen.
    pub fn check_streamed(&self) -> Result<()> {
        check_streamed(&self.recorded)
    }
}
