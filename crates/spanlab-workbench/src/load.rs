//! Reading the records a request names: files in any format the readers know, and data set
//! manifests (which expand into their records, with labels and channel lists).

use std::path::{Path, PathBuf};

use spanlab_data::manifest::read_manifest;
use spanlab_data::{ReadOptions, Record, TimeBase, read_record};
use spanlab_model::{Labels, Unit};

use crate::bail;
use crate::error::Result;
use crate::log::Log;

/// Channels beyond which loading a record says that the analysis will be slow.
const MANY_CHANNELS: usize = 32;

/// The lowest sampling rate a record is analysed at, Hz: a second's window holds 8 samples.
pub const MIN_RATE_HZ: f64 = 8.0;

/// Which records to read and how.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadRequest {
    /// Record files or manifests (`.toml`).
    pub files: Vec<PathBuf>,
    /// Keep only these channels (empty: every channel, or the manifest's list).
    pub channels: Vec<String>,
    /// Unit of the channels whose file does not give one.
    pub unit: Unit,
    /// Sampling rate for files without a time column, Hz.
    pub fs_hz: Option<f64>,
    /// Column names for CSV files without a header row.
    pub columns: Option<Vec<String>>,
    /// Resample unevenly sampled records instead of refusing them.
    pub resample: bool,
}

impl Default for LoadRequest {
    fn default() -> Self {
        Self {
            files: Vec::new(),
            channels: Vec::new(),
            unit: Unit::MPerS2,
            fs_hz: None,
            columns: None,
            resample: false,
        }
    }
}

/// Checks a command's outputs (flag, path; None where not asked for) before it writes any
/// ([`spanlab_io::check_outputs`]): none the same file as another, as a file `req` names or
/// as a record read (`records`: each one's `source`, a manifest's records among them),
/// each writable.
pub fn check_outputs<'a>(
    outputs: &[(&str, Option<&Path>)],
    req: &LoadRequest,
    records: impl IntoIterator<Item = &'a Record>,
) -> Result<()> {
    let inputs: Vec<&Path> = req
        .files
        .iter()
        .map(PathBuf::as_path)
        .chain(records.into_iter().map(|r| r.source.as_path()))
        .collect();
    spanlab_io::check_outputs(outputs, &inputs)?;
    Ok(())
}

/// Reads every input (a manifest expands into its records), keeping the asked channels.
/// Each record must hold at least two seconds (two analysis windows of 1 s).
pub fn load_records(req: &LoadRequest, log: Log) -> Result<Vec<Record>> {
    let opts = ReadOptions {
        fs_hz: req.fs_hz,
        columns: req.columns.clone(),
        unit: Some(req.unit),
        resample: req.resample,
    };
    let mut files: Vec<(PathBuf, Option<Labels>, Vec<String>)> = Vec::new();
    for f in &req.files {
        if spanlab_data::manifest::is_manifest(f) {
            let m = read_manifest(f)?;
            log.debug(format!(
                "{}: data set `{}`, {} records",
                f.display(),
                m.name,
                m.records.len()
            ));
            files.extend(
                m.records
                    .into_iter()
                    .map(|r| (r.file, Some(r.labels), r.channels)),
            );
        } else {
            files.push((f.clone(), None, Vec::new()));
        }
    }
    let mut out = Vec::new();
    for (path, labels, manifest_channels) in files {
        let mut rec = read_record(&path, &opts)?;
        for l in &rec.left_out {
            let column = if l.name.is_empty() {
                "an unnamed column".to_string()
            } else {
                format!("column `{}`", l.name)
            };
            log.info(format!(
                "{}: {column} not read as a channel: {}",
                path.display(),
                l.reason
            ));
        }
        if let TimeBase::Column { jitter, resampled } = rec.time_base {
            log.debug(format!(
                "{}: {:.4} Hz from the time column, step jitter {:.2} %{}",
                path.display(),
                rec.fs_hz,
                100.0 * jitter,
                if resampled { ", resampled" } else { "" }
            ));
        }
        if let Some(l) = labels {
            rec.labels = l;
        }
        let wanted = if req.channels.is_empty() {
            manifest_channels
        } else {
            req.channels.clone()
        };
        rec.select(&wanted)?;
        if rec.channels.len() > MANY_CHANNELS {
            log.info(format!(
                "{}: {} channels: the modal analysis' cost grows with their number (120 channels \
                 of 4 s take about a minute and 1.5 GB); name the stations to use with --channel \
                 (or a manifest's channels)",
                path.display(),
                rec.channels.len()
            ));
        }
        // The analysis works in windows of a second: a rate of a few hertz is a time column
        // in other units (milliseconds) more often than a record.
        if rec.fs_hz < MIN_RATE_HZ {
            bail!(
                "{}: {} Hz from the time base: spanlab analyses records sampled at {MIN_RATE_HZ} Hz \
                 or more; if the time column is in milliseconds, convert it to seconds (time_s), \
                 or give the rate with --fs",
                path.display(),
                rec.fs_hz
            );
        }
        let window = rec.fs_hz.round() as usize;
        let n = rec.samples();
        if n < 2 * window.max(8) {
            bail!(
                "{}: {n} samples at {:.3} Hz are fewer than two analysis windows of 1 s: record at least 2 s",
                path.display(),
                rec.fs_hz
            );
        }
        // Tables, figures and recordings name a record by its id (the file's stem).
        if let Some(other) = out.iter().find(|r: &&Record| r.id == rec.id) {
            bail!(
                "{} and {} are both the record `{}` (tables, figures and recordings name a \
                 record by its file name, less the extension): rename one",
                other.source.display(),
                path.display(),
                rec.id
            );
        }
        out.push(rec);
    }
    Ok(out)
}
