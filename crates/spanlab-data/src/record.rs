//! The record type, units, read options and the shared time-base check.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::DataError;

/// Standard gravity in m/s².
const G: f64 = 9.80665;

/// Unit of an acceleration column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Unit {
    /// m/s².
    MPerS2,
    /// Standard gravity g = 9.80665 m/s².
    G,
}

impl Unit {
    /// Factor to m/s².
    pub fn to_m_per_s2(self) -> f64 {
        match self {
            Unit::MPerS2 => 1.0,
            Unit::G => G,
        }
    }

    /// Parses `m/s2`, `m/s^2`, `m/s²` or `g`; None for anything else.
    pub fn parse(s: &str) -> Option<Self> {
        match s.trim() {
            "m/s2" | "m/s^2" | "m/s²" | "m s-2" => Some(Unit::MPerS2),
            "g" | "G" => Some(Unit::G),
            _ => None,
        }
    }
}

/// One channel, in m/s².
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Channel {
    /// Column name.
    pub name: String,
    /// Unit the file gave the samples in (they are stored converted to m/s²).
    pub unit: Unit,
    /// Station position on the span in m, when known.
    pub station_m: Option<f64>,
    /// Sensor description, when known.
    pub sensor: Option<String>,
    /// Samples in m/s².
    pub samples: Vec<f64>,
}

/// How the sampling rate was found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum TimeBase {
    /// From a time column: its whole span over the sample count, with the largest deviation
    /// of one step from the mean step, as a fraction of it.
    Column {
        /// Largest relative step deviation (the printed column's rounding, or jitter).
        jitter: f64,
        /// Whether the samples were resampled onto a uniform grid.
        resampled: bool,
    },
    /// Given by the caller (`--fs`).
    Given,
}

/// An equally sampled, multi-channel acceleration record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Record {
    /// Where it was read from.
    pub source: PathBuf,
    /// Sampling rate in Hz.
    pub fs_hz: f64,
    /// How the rate was found.
    pub time_base: TimeBase,
    /// Channels, in file order.
    pub channels: Vec<Channel>,
    /// Labels, where known (simulated records; a manifest's for files).
    pub labels: crate::features::Labels,
}

/// Reader options.
#[derive(Debug, Clone, Default)]
pub struct ReadOptions {
    /// Sampling rate in Hz for files without a time column.
    pub fs_hz: Option<f64>,
    /// Column names for CSV files without a header row (`time_s` marks the time column).
    pub columns: Option<Vec<String>>,
    /// Unit of files that do not declare one (default m/s²).
    pub unit: Option<Unit>,
    /// Resample an unevenly sampled record onto a uniform grid (linear interpolation)
    /// instead of refusing it.
    pub resample: bool,
}

/// The largest tolerated step deviation: enough for a time column printed with a few digits
/// (the footbridge files: 0.4 % and 0.5 %), far below a dropped sample (100 %).
pub(crate) const MAX_JITTER: f64 = 0.02;

/// Reads a record, choosing the reader by extension and content: Parquet (`.parquet`),
/// LabVIEW LVM text (first line `LabVIEW Measurement`), else CSV.
pub fn read_record(path: &Path, opts: &ReadOptions) -> Result<Record, DataError> {
    if path.extension().and_then(|e| e.to_str()) == Some("parquet") {
        return crate::table::read_record_parquet(path, opts);
    }
    let text = std::fs::read_to_string(path).map_err(|source| DataError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if text.trim_start().starts_with("LabVIEW Measurement") {
        crate::lvm::parse_lvm(path, &text, opts)
    } else {
        crate::csv::parse_csv(path, &text, opts)
    }
}

/// Checks a time column (1-based file line of its first sample in `first_line`) and returns
/// the rate, the time base and, when resampling, the channels moved onto a uniform grid.
pub(crate) fn time_base(
    path: &Path,
    t: &[f64],
    first_line: usize,
    resample: bool,
    channels: &mut [Vec<f64>],
) -> Result<(f64, TimeBase), DataError> {
    let n = t.len();
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    if dt.is_nan() || dt <= 0.0 {
        return Err(DataError::at(
            path,
            None,
            Some("time_s"),
            "the time column does not increase: sort the rows by time",
        ));
    }
    let mut worst = (0.0f64, 0usize);
    for k in 1..n {
        let step = t[k] - t[k - 1];
        if step <= 0.0 {
            return Err(DataError::at(
                path,
                Some(first_line + k),
                Some("time_s"),
                format!(
                    "time goes backwards or repeats ({} after {}): sort or de-duplicate the rows",
                    t[k],
                    t[k - 1]
                ),
            ));
        }
        let dev = (step - dt).abs() / dt;
        if dev > worst.0 {
            worst = (dev, k);
        }
    }
    if worst.0 > MAX_JITTER && !resample {
        let k = worst.1;
        return Err(DataError::at(
            path,
            Some(first_line + k),
            Some("time_s"),
            format!(
                "uneven time step {:.6} s against the mean {dt:.6} s ({:.1} % off; {:.1} % is tolerated): \
                 resample the record (--resample) or fix the time column",
                t[k] - t[k - 1],
                100.0 * worst.0,
                100.0 * MAX_JITTER
            ),
        ));
    }
    let resampled = worst.0 > MAX_JITTER;
    if resampled {
        for ch in channels.iter_mut() {
            let mut out = Vec::with_capacity(n);
            let mut j = 0;
            for k in 0..n {
                let tk = t[0] + k as f64 * dt;
                while j + 2 < n && t[j + 1] < tk {
                    j += 1;
                }
                let w = ((tk - t[j]) / (t[j + 1] - t[j])).clamp(0.0, 1.0);
                out.push(ch[j] + w * (ch[j + 1] - ch[j]));
            }
            *ch = out;
        }
    }
    Ok((
        1.0 / dt,
        TimeBase::Column {
            jitter: worst.0,
            resampled,
        },
    ))
}

/// Builds the record from parsed columns: checks values, converts units.
pub(crate) fn finish(
    path: &Path,
    names: Vec<String>,
    mut data: Vec<Vec<f64>>,
    time_col: Option<usize>,
    first_line: usize,
    unit: Unit,
    opts: &ReadOptions,
) -> Result<Record, DataError> {
    let n = data.first().map_or(0, Vec::len);
    if n < 2 {
        return Err(DataError::at(
            path,
            None,
            None,
            format!("{n} data rows: a record needs at least two samples"),
        ));
    }
    let (fs, time_base) = match (time_col, opts.fs_hz) {
        (Some(tc), _) => {
            let t = data.remove(tc);
            let mut names = names.clone();
            names.remove(tc);
            let r = time_base(path, &t, first_line, opts.resample, &mut data)?;
            return build(path, names, data, r.0, r.1, unit);
        }
        (None, Some(fs)) if fs.is_finite() && fs > 0.0 => (fs, TimeBase::Given),
        (None, Some(fs)) => {
            return Err(DataError::at(
                path,
                None,
                None,
                format!("--fs {fs}: the sampling rate must be a positive number of Hz"),
            ));
        }
        (None, None) => {
            return Err(DataError::at(
                path,
                None,
                None,
                "no time base: add a `time_s` column or give the sampling rate with --fs HZ",
            ));
        }
    };
    build(path, names, data, fs, time_base, unit)
}

fn build(
    path: &Path,
    names: Vec<String>,
    data: Vec<Vec<f64>>,
    fs: f64,
    time_base: TimeBase,
    unit: Unit,
) -> Result<Record, DataError> {
    if names.is_empty() {
        return Err(DataError::at(
            path,
            None,
            None,
            "no channel columns besides the time: add at least one",
        ));
    }
    let k = unit.to_m_per_s2();
    Ok(Record {
        source: path.to_path_buf(),
        fs_hz: fs,
        time_base,
        labels: crate::features::Labels::default(),
        channels: names
            .into_iter()
            .zip(data)
            .map(|(name, samples)| Channel {
                name,
                unit,
                station_m: None,
                sensor: None,
                samples: samples.into_iter().map(|v| v * k).collect(),
            })
            .collect(),
    })
}
