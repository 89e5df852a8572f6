//! Reading acceleration records from CSV: a header row, an optional `time_s` column as the
//! time base, every other column a channel. Every error names the file, the line and the fix.

use std::path::Path;

use anyhow::{Result, anyhow, bail};

/// A record: equally sampled channels.
#[derive(Debug, Clone)]
pub struct Record {
    /// Sampling rate in Hz.
    pub fs_hz: f64,
    /// (name, samples) per channel.
    pub channels: Vec<(String, Vec<f64>)>,
}

/// Largest tolerated deviation of a time step from the mean step, as a fraction of it: enough
/// for a time column printed with a few digits, far below a dropped sample.
const MAX_JITTER: f64 = 0.02;

/// Reads a CSV record; `fs_hz` is used when the file has no `time_s` column.
pub fn read_csv(path: &Path, fs_hz: Option<f64>) -> Result<Record> {
    let name = path.display();
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow!("{name}: cannot read the file ({e}): check the path"))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or_else(|| anyhow!("{name}: the file is empty: give a CSV with a header row"))?;
    let cols: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
    if cols.iter().any(|c| c.parse::<f64>().is_ok()) {
        bail!(
            "{name}, line 1: the first row holds numbers, not column names: add a header row (e.g. time_s,acc_L1_m_per_s2)"
        );
    }
    for (i, c) in cols.iter().enumerate() {
        if c.is_empty() {
            bail!(
                "{name}, line 1: column {} has no name: name every column",
                i + 1
            );
        }
        if cols[..i].contains(c) {
            bail!("{name}, line 1: column `{c}` appears twice: give each column its own name");
        }
    }
    let time_col = cols.iter().position(|c| c == "time_s");
    let mut data: Vec<Vec<f64>> = vec![Vec::new(); cols.len()];
    for (idx, line) in lines {
        let lineno = idx + 1;
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != cols.len() {
            bail!(
                "{name}, line {lineno}: {} fields where the header has {}: fix the row",
                fields.len(),
                cols.len()
            );
        }
        for (j, f) in fields.iter().enumerate() {
            let v: f64 = f.trim().parse().map_err(|_| {
                anyhow!("{name}, line {lineno}, column `{}`: `{}` is not a number: fix or remove the row", cols[j], f.trim())
            })?;
            if !v.is_finite() {
                bail!(
                    "{name}, line {lineno}, column `{}`: {v} is not a finite number: remove or interpolate the sample",
                    cols[j]
                );
            }
            data[j].push(v);
        }
    }
    let n = data.first().map_or(0, Vec::len);
    if n < 2 {
        bail!("{name}: {n} data rows: a record needs at least two samples");
    }
    let fs = match (time_col, fs_hz) {
        (Some(tc), _) => {
            let t = &data[tc];
            let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
            if dt <= 0.0 {
                bail!("{name}: the time_s column does not increase: sort the rows by time");
            }
            for k in 1..n {
                let step = t[k] - t[k - 1];
                if step <= 0.0 {
                    bail!(
                        "{name}, line {}: time goes backwards or repeats ({} after {}): sort or de-duplicate the rows",
                        k + 2,
                        t[k],
                        t[k - 1]
                    );
                }
                let jitter = (step - dt).abs() / dt;
                if jitter > MAX_JITTER {
                    bail!(
                        "{name}, line {}: uneven time step {step:.6} s against the mean {dt:.6} s ({:.1} % off): \
                         the record must be equally sampled; resample it first",
                        k + 2,
                        100.0 * jitter
                    );
                }
            }
            1.0 / dt
        }
        (None, Some(fs)) if fs.is_finite() && fs > 0.0 => fs,
        (None, Some(fs)) => bail!("--fs {fs}: the sampling rate must be a positive number of Hz"),
        (None, None) => bail!(
            "{name}: no time base: add a `time_s` column or give the sampling rate with --fs HZ"
        ),
    };
    let channels = cols
        .into_iter()
        .zip(data)
        .enumerate()
        .filter(|(i, _)| Some(*i) != time_col)
        .map(|(_, c)| c)
        .collect();
    Ok(Record {
        fs_hz: fs,
        channels,
    })
}
