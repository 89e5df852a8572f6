//! The record type, read options and what every reader shares: the time-base check and
//! the assembly of typed channels from parsed columns. (The readers themselves are in
//! `csv`, `lvm` and `parquet`; [`crate::read_record`] picks one.)

use std::path::{Path, PathBuf};

use serde::Serialize;
use spanlab_model::{Channel, ChannelKind, Labels, Unit, parse_column_name};

use crate::error::DataError;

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

/// An equally sampled, multi-channel acceleration record: the one record type of spanlab,
/// whether read from a file or simulated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Record {
    /// Identifier: the file's stem, or a simulated case's id.
    pub id: String,
    /// Where it was read from (or the id, for a simulated record).
    pub source: PathBuf,
    /// Sampling rate in Hz.
    pub fs_hz: f64,
    /// How the rate was found.
    pub time_base: TimeBase,
    /// Channels, in file order.
    pub channels: Vec<Channel>,
    /// Labels, where known (simulated records; a manifest's for files).
    pub labels: Labels,
    /// The file's columns that were not read as channels, with why: a unit that is neither
    /// g nor m/s² (an LVM file's force or voltage channel beside its accelerometers), or
    /// integers in constant steps (a row index, as pandas writes one); empty for most files.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub left_out: Vec<LeftOut>,
}

/// A column of a file that was not read as a channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeftOut {
    /// Its column name (empty for a file's unnamed first column).
    pub name: String,
    /// Its unit as the file writes it (`N`, `V`, ...), where the file gives one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// Why it was not read, for messages ("the file gives it in `N`, not in g or m/s2").
    pub reason: String,
}

/// Rows a column needs before it can be told a counter ([`is_counter`]): a few samples of a
/// toy record may count by chance; a record's accelerations over this many never do.
const COUNTER_MIN_ROWS: usize = 16;

/// Whether `v` counts: integers rising by one constant step (0, 1, 2, ... or 10, 20, ...)
/// over at least [`COUNTER_MIN_ROWS`] rows, as a row index or a sample counter does and no
/// accelerometer's samples do.
fn is_counter(v: &[f64]) -> bool {
    if v.len() < COUNTER_MIN_ROWS {
        return false;
    }
    let step = v[1] - v[0];
    step >= 1.0
        && step.fract() == 0.0
        && v[0].fract() == 0.0
        && v.windows(2).all(|w| w[1] - w[0] == step)
}

/// Takes the counters ([`is_counter`]) out of a reader's columns (the time column stays),
/// listing them as left out, each with how it counts (`counts (0, 1, 2, ...)`, for the
/// messages that name it); an unnamed column that is not one is an error.
fn drop_counters(
    path: &Path,
    names: &mut Vec<String>,
    data: &mut Vec<Vec<f64>>,
    units: &mut Vec<Unit>,
    time_col: &mut Option<usize>,
) -> Result<Vec<(LeftOut, String)>, DataError> {
    let mut left_out = Vec::new();
    let mut k = 0;
    while k < names.len() {
        if Some(k) != *time_col && is_counter(&data[k]) {
            let v = &data[k];
            let counts = format!("counts ({}, {}, {}, ...)", v[0], v[1], v[2]);
            left_out.push((
                LeftOut {
                    name: names.remove(k),
                    unit: None,
                    reason: format!("it {counts}: a row index, not an acceleration"),
                },
                counts,
            ));
            data.remove(k);
            units.remove(k);
            if let Some(t) = time_col.as_mut().filter(|t| **t > k) {
                *t -= 1;
            }
        } else if names[k].is_empty() {
            return Err(DataError::at(
                path,
                None,
                None,
                format!(
                    "column {} has no name: name every column (an unnamed first column that \
                     counts 0, 1, 2, ..., as pandas writes its index, is left out)",
                    k + 1 + left_out.len()
                ),
            ));
        } else {
            k += 1;
        }
    }
    Ok(left_out)
}

impl Record {
    /// A record of channels sampled at `fs_hz`, with no labels.
    pub fn new(id: impl Into<String>, fs_hz: f64, channels: Vec<Channel>) -> Self {
        let id = id.into();
        Self {
            source: PathBuf::from(&id),
            id,
            fs_hz,
            time_base: TimeBase::Given,
            channels,
            labels: Labels::default(),
            left_out: Vec::new(),
        }
    }

    /// Samples per channel.
    pub fn samples(&self) -> usize {
        self.channels.first().map_or(0, |c| c.samples.len())
    }

    /// The channel named `name`.
    pub fn channel(&self, name: &str) -> Option<&Channel> {
        self.channels.iter().find(|c| c.name == name)
    }

    /// The channels on the structure (stations and measured channels, not TMD masses).
    pub fn structure_channels(&self) -> impl Iterator<Item = &Channel> {
        self.channels.iter().filter(|c| c.on_structure())
    }

    /// Keeps only the channels named in `wanted` (all when empty); an unknown name is an
    /// error that lists the channels there are.
    pub fn select(&mut self, wanted: &[String]) -> Result<(), DataError> {
        if wanted.is_empty() {
            return Ok(());
        }
        for w in wanted {
            if let Some(l) = self.left_out.iter().find(|l| &l.name == w)
                && self.channel(w).is_none()
            {
                return Err(DataError::at(
                    &self.source,
                    None,
                    Some(w),
                    format!(
                        "this column was not read as a channel ({}): leave it out of \
                         --channel (or the manifest's channels){}",
                        l.reason,
                        if l.unit.is_some() {
                            ", or fix its unit label if it is an acceleration"
                        } else {
                            ""
                        }
                    ),
                ));
            }
            if self.channel(w).is_none() {
                let have: Vec<&str> = self.channels.iter().map(|c| c.name.as_str()).collect();
                return Err(DataError::at(
                    &self.source,
                    None,
                    None,
                    format!("no channel `{w}`: the file has {}", have.join(", ")),
                ));
            }
        }
        self.channels.retain(|c| wanted.contains(&c.name));
        Ok(())
    }
}

/// Reader options.
#[derive(Debug, Clone, Default)]
pub struct ReadOptions {
    /// Sampling rate in Hz for files without a time column.
    pub fs_hz: Option<f64>,
    /// Column names for CSV files without a header row (`time_s` marks the time column).
    pub columns: Option<Vec<String>>,
    /// Unit of the channels whose file does not give one (default m/s²).
    pub unit: Option<Unit>,
    /// Resample an unevenly sampled record onto a uniform grid (linear interpolation)
    /// instead of refusing it.
    pub resample: bool,
}

/// The largest tolerated step deviation: enough for a time column printed with a few digits
/// (the footbridge files: 0.4 % and 0.5 %), far below a dropped sample (100 %).
pub(crate) const MAX_JITTER: f64 = 0.02;

/// Checks a time column (`lines[k]`: the 1-based file line, or row, of sample k) and returns
/// the rate, the time base and, when resampling, the channels moved onto a uniform grid.
pub(crate) fn time_base(
    path: &Path,
    t: &[f64],
    lines: &[usize],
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
                lines.get(k).copied(),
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
    // A gap (a step over 5 times the median: more than 4 samples missing in a row) is not
    // jitter: resampling would invent the samples in it, and the mean step it distorts
    // would alias the record. (A wireless sensor's dropped sample or four are resampled; a
    // lost packet longer than that is refused, --resample or not: split the record.)
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    // (A selection, not a sort: a long record has millions of steps.)
    let mid = steps.len() / 2;
    let median = *steps.select_nth_unstable_by(mid, f64::total_cmp).1;
    if let Some(k) = (1..n).find(|&k| t[k] - t[k - 1] > 5.0 * median) {
        return Err(DataError::at(
            path,
            lines.get(k).copied(),
            Some("time_s"),
            format!(
                "a gap of {:.6} s (from {} to {}) against the median step {median:.6} s: split \
                 the record at the gap (resampling would invent the samples in it)",
                t[k] - t[k - 1],
                t[k - 1],
                t[k]
            ),
        ));
    }
    if worst.0 > MAX_JITTER && !resample {
        let k = worst.1;
        return Err(DataError::at(
            path,
            lines.get(k).copied(),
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
    // Resampled onto the median step: dropped samples lengthen the mean one.
    let dt = if resampled { median } else { dt };
    if resampled {
        // (A span of a whole number of steps, printed in decimals, is not one step short.)
        let m = ((t[n - 1] - t[0]) / dt + 1e-6).floor() as usize + 1;
        for ch in channels.iter_mut() {
            let mut out = Vec::with_capacity(m);
            let mut j = 0;
            for k in 0..m {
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

/// Builds the record from parsed columns: checks values, converts units (`units[i]` is
/// column i's, unless its name gives one; the time column's entry is not used).
pub(crate) fn finish(
    path: &Path,
    mut names: Vec<String>,
    mut data: Vec<Vec<f64>>,
    mut time_col: Option<usize>,
    lines: &[usize],
    mut units: Vec<Unit>,
    opts: &ReadOptions,
) -> Result<Record, DataError> {
    let left_out = drop_counters(path, &mut names, &mut data, &mut units, &mut time_col)?;
    let counted = |(c, counts): &(LeftOut, String)| {
        if c.name.is_empty() {
            format!("the unnamed first column {counts}")
        } else {
            format!("`{}` {counts}", c.name)
        }
    };
    // A named counter may be a clock in other units; an unnamed one is pandas' index.
    if time_col.is_none()
        && opts.fs_hz.is_none()
        && let Some(c) = left_out
            .iter()
            .find(|(c, _)| !c.name.is_empty())
            .or(left_out.first())
    {
        return Err(DataError::at(
            path,
            None,
            None,
            format!(
                "no time base: {}, and is not read as a channel; if it is the time, write it \
                 in seconds as a `time_s` column, or give the sampling rate with --fs HZ",
                counted(c)
            ),
        ));
    }
    if names.len() == usize::from(time_col.is_some()) && !left_out.is_empty() {
        let listed: Vec<String> = left_out.iter().map(counted).collect();
        return Err(DataError::at(
            path,
            None,
            None,
            format!(
                "no channel: {} (row indices, not accelerations): add the acceleration columns",
                listed.join(", ")
            ),
        ));
    }
    let mut record = finish_columns(path, names, data, time_col, lines, units, opts)?;
    record.left_out = left_out.into_iter().map(|(c, _)| c).collect();
    Ok(record)
}

/// [`finish`] on the columns left once the counters are out: the time base, then the record.
fn finish_columns(
    path: &Path,
    names: Vec<String>,
    mut data: Vec<Vec<f64>>,
    time_col: Option<usize>,
    lines: &[usize],
    mut units: Vec<Unit>,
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
        (Some(tc), given) => {
            let t = data.remove(tc);
            let mut names = names.clone();
            names.remove(tc);
            units.remove(tc);
            let r = time_base(path, &t, lines, opts.resample, &mut data)?;
            if let Some(fs) = given
                && (!fs.is_finite() || (fs / r.0 - 1.0).abs() > 0.01)
            {
                return Err(DataError::at(
                    path,
                    None,
                    Some("time_s"),
                    format!(
                        "the time column gives {:.4} Hz, but --fs says {fs} Hz: drop --fs (it is \
                         for files without a time column) or fix the time column",
                        r.0
                    ),
                ));
            }
            return build(path, names, data, r.0, r.1, &units);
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
    build(path, names, data, fs, time_base, &units)
}

fn build(
    path: &Path,
    names: Vec<String>,
    data: Vec<Vec<f64>>,
    fs: f64,
    time_base: TimeBase,
    units: &[Unit],
) -> Result<Record, DataError> {
    if names.is_empty() {
        return Err(DataError::at(
            path,
            None,
            None,
            "no channel columns besides the time: add at least one",
        ));
    }
    let channels = names
        .into_iter()
        .zip(data)
        .zip(units)
        .map(|((column, samples), &unit)| {
            // `acc_<name>_m_per_s2` columns name their unit; others take the file's.
            let (name, given) = parse_column_name(&column);
            let unit = given.unwrap_or(unit);
            let k = unit.to_m_per_s2();
            Channel {
                name,
                kind: ChannelKind::Measured,
                position_m: None,
                unit,
                sensor: None,
                samples: samples.into_iter().map(|v| v * k).collect(),
            }
        })
        .collect::<Vec<_>>();
    for (i, c) in channels.iter().enumerate() {
        if channels[..i].iter().any(|d| d.name == c.name) {
            return Err(DataError::at(
                path,
                None,
                Some(&c.name),
                "two columns name this channel: give each column its own name",
            ));
        }
    }
    Ok(Record {
        id: record_id(path),
        source: path.to_path_buf(),
        fs_hz: fs,
        time_base,
        labels: Labels::default(),
        channels,
        left_out: Vec::new(),
    })
}

/// A file's record id: its stem.
pub(crate) fn record_id(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| "record".into(), |s| s.to_string_lossy().to_string())
}
