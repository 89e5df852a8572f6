//! `monitor`: many records of one structure, in time order, each decided blind (or with a
//! prior): a table of the TMD's frequency and damping record by record (Parquet or CSV)
//! and a figure of f_t and ξ_t over the records. A TMD drifting out of tune is the question
//! monitoring asks.
//!
//! Order: a manifest's records in its order (a `time_s` label, when every record has one,
//! sorts them and is the abscissa); loose files in name order, numbered 0, 1, 2, ….

use std::path::PathBuf;

use serde::Serialize;
use spanlab_data::table::{TableColumn, write_columns};
use spanlab_figures::{Figure, Panel, Series as Line, draw_lines};
use spanlab_identify::Estimate;

use crate::analysis::{analyse, identify};
use crate::analyze::{measured_run, run_identify};
use crate::config::WorkspaceConfig;
use crate::error::{Context, Result, invalid};
use crate::load::{LoadRequest, check_outputs, load_records};
use crate::log::Log;

/// What to monitor.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MonitorRequest {
    /// The records (files in name order, or a manifest).
    pub load: LoadRequest,
    /// A prior on the bare fundamental, Hz (None: `identify.f0_hz`).
    pub f0_hz: Option<f64>,
    /// The table (`.parquet` or `.csv`).
    pub out: PathBuf,
    /// The figure (PNG).
    pub figure: Option<PathBuf>,
}

/// One record's row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MonitorRow {
    /// Position in time order.
    pub index: usize,
    /// The abscissa: the record's `time_s` label, else its index.
    pub time: f64,
    /// The record's file.
    pub file: String,
    /// TMD present.
    pub present: bool,
    /// Its probability.
    pub probability: f64,
    /// The verdict (kebab-case).
    pub verdict: String,
    /// f_s, f_t in Hz, μ, ξ_t, f_t/f_opt, ξ_t/ξ_opt, in [`ESTIMATES`]' order.
    pub estimates: [Option<Estimate>; 6],
}

/// The estimate columns, in [`MonitorRow::estimates`]' order.
pub const ESTIMATES: [&str; 6] = [
    "f_structure_hz",
    "f_tmd_hz",
    "modal_mass_ratio",
    "tmd_damping_ratio",
    "tuning_ratio",
    "damping_over_optimal",
];

/// Decides every record and writes the table (and the figure).
pub fn monitor(cfg: &WorkspaceConfig, req: &MonitorRequest, log: Log) -> Result<Vec<MonitorRow>> {
    let ident = run_identify(cfg, req.f0_hz, None, None)?;
    let mut records = load_records(&req.load, log)?;
    if records.is_empty() {
        return Err(invalid("monitor: no records: give files or a manifest"));
    }
    check_outputs(
        &[
            ("--out", Some(req.out.as_path())),
            ("--figure", req.figure.as_deref()),
        ],
        &req.load,
        &records,
    )?;
    spanlab_data::table::check_table_path(&req.out, "--out")?;
    if let Some(f) = &req.figure {
        spanlab_figures::check_figure_path(f)?;
    }
    let timed = records.iter().all(|r| r.labels.time_s.is_some());
    // Some records timed and some not would put the untimed ones at their index, among times
    // of another scale: refused, naming one of each.
    if !timed && let Some(with) = records.iter().find(|r| r.labels.time_s.is_some()) {
        let without = records
            .iter()
            .find(|r| r.labels.time_s.is_none())
            .map_or_else(String::new, |r| r.source.display().to_string());
        return Err(invalid(format!(
            "monitor: {} has labels.time_s and {without} has none: give every record its \
             time, or none (then the records are taken in order)",
            with.source.display()
        )));
    }
    if timed {
        records.sort_by(|a, b| {
            let t = |r: &spanlab_data::Record| r.labels.time_s.unwrap_or(f64::NAN);
            t(a).total_cmp(&t(b))
        });
    } else if !req
        .load
        .files
        .iter()
        .any(|f| spanlab_data::manifest::is_manifest(f))
    {
        records.sort_by(|a, b| a.source.cmp(&b.source));
    }
    let mut rows = Vec::new();
    for (index, rec) in records.into_iter().enumerate() {
        let time = if timed {
            rec.labels.time_s.unwrap_or(index as f64)
        } else {
            index as f64
        };
        let file = rec.source.display().to_string();
        let mut run = measured_run(rec, file.clone(), ident, None);
        analyse(cfg, &mut run)?;
        identify(cfg, &mut run, false).with_context(|| format!("analysing {file}"))?;
        let d = run.tmd.as_ref().expect("identify sets the decision");
        let est = [
            d.f_structure_hz,
            d.f_tmd_hz,
            d.modal_mass_ratio,
            d.tmd_damping_ratio,
            d.tuning_ratio,
            d.damping_over_optimal,
        ];
        rows.push(MonitorRow {
            index,
            time,
            file,
            present: d.present,
            probability: d.probability,
            verdict: serde_json::to_value(d.verdict)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default(),
            estimates: est,
        });
    }
    write_columns(columns(&rows), &req.out)?;
    if let Some(path) = &req.figure {
        draw_lines(&figure(&rows, timed), path)?;
    }
    Ok(rows)
}

/// The table's columns: one row per record, each estimate with its 90 % interval (`_lo`,
/// `_hi`; null without an estimate).
pub fn columns(rows: &[MonitorRow]) -> Vec<(String, TableColumn)> {
    let mut cols = vec![
        (
            "index".to_string(),
            TableColumn::U64(rows.iter().map(|r| r.index as u64).collect()),
        ),
        (
            "time".into(),
            TableColumn::F64(rows.iter().map(|r| Some(r.time)).collect()),
        ),
        (
            "file".into(),
            TableColumn::Text(rows.iter().map(|r| r.file.clone()).collect()),
        ),
        (
            "tmd_present".into(),
            TableColumn::Bool(rows.iter().map(|r| r.present).collect()),
        ),
        (
            "probability".into(),
            TableColumn::F64(rows.iter().map(|r| Some(r.probability)).collect()),
        ),
        (
            "verdict".into(),
            TableColumn::Text(rows.iter().map(|r| r.verdict.clone()).collect()),
        ),
    ];
    for (k, name) in ESTIMATES.iter().enumerate() {
        for (suffix, pick) in [("", 0usize), ("_lo", 1), ("_hi", 2)] {
            cols.push((
                format!("{name}{suffix}"),
                TableColumn::F64(
                    rows.iter()
                        .map(|r| r.estimates[k].map(|e| [e.value, e.lo, e.hi][pick]))
                        .collect(),
                ),
            ));
        }
    }
    cols
}

/// The probability of a TMD, f_t (with f_s) and ξ_t (with Den Hartog's optimum for the
/// estimated μ) over the records. Where no record has an estimate (no TMD found anywhere,
/// a monitoring outcome like any other) the estimates' panels say so over an empty axis.
fn figure(rows: &[MonitorRow], timed: bool) -> Figure {
    let x: Vec<f64> = rows.iter().map(|r| r.time).collect();
    let col = |k: usize, scale: f64| -> Vec<f64> {
        rows.iter()
            .map(|r| r.estimates[k].map_or(f64::NAN, |e| scale * e.value))
            .collect()
    };
    let xi_opt: Vec<f64> = rows
        .iter()
        .map(|r| {
            r.estimates[2].map_or(f64::NAN, |mu| {
                100.0 * spanlab_identify::den_hartog(mu.value).1
            })
        })
        .collect();
    let x_label = if timed {
        "time [s]"
    } else {
        "record (time order)"
    };
    // A panel with nothing to draw says so over an empty axis.
    let empty = |ks: &[usize]| {
        let drawn = |r: &MonitorRow| {
            ks.iter()
                .any(|&k| r.estimates[k].is_some_and(|e| e.value.is_finite()))
        };
        if rows.iter().any(drawn) {
            ("", None)
        } else {
            (" (no record has a TMD estimate)", Some((0.0, 1.0)))
        }
    };
    // f_t and f_s; ξ_t and the optimum from μ.
    let (none_f, empty_f) = empty(&[0, 1]);
    let (none_xi, empty_xi) = empty(&[2, 3]);
    Figure {
        title: "TMD over time: frequency and damping, record by record".into(),
        panels: vec![
            Panel {
                title: "Probability that a TMD acts".into(),
                x_label: x_label.into(),
                y_label: "probability".into(),
                series: vec![Line::new(
                    "probability",
                    x.clone(),
                    rows.iter().map(|r| r.probability).collect(),
                )],
                y_range: Some((0.0, 1.05)),
                ..Panel::default()
            },
            Panel {
                title: format!("TMD frequency f_t and the structure's f_s{none_f}"),
                y_range: empty_f,
                x_label: x_label.into(),
                y_label: "frequency [Hz]".into(),
                series: vec![
                    Line::new("f_t (TMD)", x.clone(), col(1, 1.0)),
                    Line::new("f_s (structure)", x.clone(), col(0, 1.0)),
                ],
                ..Panel::default()
            },
            Panel {
                title: format!("TMD damping ξ_t and Den Hartog's optimum{none_xi}"),
                y_range: empty_xi,
                x_label: x_label.into(),
                y_label: "damping ratio [%]".into(),
                series: vec![
                    Line::new("ξ_t", x.clone(), col(3, 100.0)),
                    Line::new("ξ_opt (Den Hartog, estimated μ)", x, xi_opt),
                ],
                ..Panel::default()
            },
        ],
        columns: 1,
        size_px: (1000, 1100),
    }
}
