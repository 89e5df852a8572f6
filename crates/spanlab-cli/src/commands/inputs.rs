//! Reading the records a command analyses: files or data set manifests.

use std::path::PathBuf;

use anyhow::{Result, bail};
use spanlab_data::features::Labels;
use spanlab_data::manifest::read_manifest;
use spanlab_data::{ReadOptions, Unit, read_record};
use spanlab_identify::IdentifyConfig;

use super::Context;
use crate::args::{RecordArgs, UnitChoice};

/// One record to analyse.
pub struct Input {
    /// File.
    pub path: PathBuf,
    /// Record id (the file stem).
    pub id: String,
    /// Sampling rate in Hz.
    pub fs_hz: f64,
    /// (name, samples in m/s²).
    pub channels: Vec<(String, Vec<f64>)>,
    /// Labels from the manifest (empty for plain files).
    pub labels: Labels,
}

/// Identification settings: the configuration's, with `--f0-hz` (else the configured or
/// model's bare fundamental) and `--tail-s`.
pub fn identify_config(ctx: &Context, a: &RecordArgs) -> Result<IdentifyConfig> {
    let tail_s = a.tail_s.unwrap_or(ctx.cfg.identify.tail_s);
    if !(tail_s.is_finite() && tail_s >= 0.0) {
        bail!("--tail-s {tail_s}: give a non-negative number of seconds");
    }
    let base = ctx.cfg.identify_config()?;
    let f0_hz = match a.f0_hz {
        Some(f) if f.is_finite() && f > 0.0 => f,
        Some(f) => {
            bail!("--f0-hz {f}: give the bare span's fundamental as a positive number of Hz")
        }
        None => base.f0_hz,
    };
    Ok(IdentifyConfig {
        f0_hz,
        tail_s,
        ..base
    })
}

/// Reads every input (a manifest expands into its records), keeping the asked channels.
pub fn load(ctx: &Context, a: &RecordArgs) -> Result<Vec<Input>> {
    let opts = ReadOptions {
        fs_hz: a.fs,
        columns: a
            .columns
            .as_ref()
            .map(|c| c.split(',').map(|s| s.trim().to_string()).collect()),
        unit: Some(match a.unit {
            UnitChoice::MPerS2 => Unit::MPerS2,
            UnitChoice::G => Unit::G,
        }),
        resample: a.resample,
    };
    let mut files: Vec<(PathBuf, Labels, Vec<String>)> = Vec::new();
    for f in &a.files {
        if f.extension().and_then(|e| e.to_str()) == Some("toml") {
            let m = read_manifest(f)?;
            ctx.log.debug(format!(
                "{}: data set `{}`, {} records",
                f.display(),
                m.name,
                m.records.len()
            ));
            files.extend(
                m.records
                    .into_iter()
                    .map(|r| (r.file, r.labels, r.channels)),
            );
        } else {
            files.push((f.clone(), Labels::default(), Vec::new()));
        }
    }
    let mut out = Vec::new();
    for (path, labels, manifest_channels) in files {
        let rec = read_record(&path, &opts)?;
        if let spanlab_data::TimeBase::Column { jitter, resampled } = rec.time_base {
            ctx.log.debug(format!(
                "{}: {:.4} Hz from the time column, step jitter {:.2} %{}",
                path.display(),
                rec.fs_hz,
                100.0 * jitter,
                if resampled { ", resampled" } else { "" }
            ));
        }
        let mut chans: Vec<(String, Vec<f64>)> = rec
            .channels
            .into_iter()
            .map(|c| (c.name, c.samples))
            .collect();
        let wanted: Vec<String> = if a.channels.is_empty() {
            manifest_channels
        } else {
            a.channels.clone()
        };
        if !wanted.is_empty() {
            for w in &wanted {
                if !chans.iter().any(|(n, _)| n == w) {
                    let have: Vec<&str> = chans.iter().map(|(n, _)| n.as_str()).collect();
                    bail!(
                        "{}: no channel `{w}`: the file has {}",
                        path.display(),
                        have.join(", ")
                    );
                }
            }
            chans.retain(|(n, _)| wanted.contains(n));
        }
        let window = rec.fs_hz.round() as usize;
        let n = chans.first().map_or(0, |c| c.1.len());
        if n < 2 * window.max(8) {
            bail!(
                "{}: {n} samples at {:.3} Hz are fewer than two analysis windows of 1 s: record at least 2 s",
                path.display(),
                rec.fs_hz
            );
        }
        out.push(Input {
            id: path
                .file_stem()
                .map_or_else(|| "record".into(), |s| s.to_string_lossy().to_string()),
            path,
            fs_hz: rec.fs_hz,
            channels: chans,
            labels,
        });
    }
    Ok(out)
}
