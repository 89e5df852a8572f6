//! `spanlab analyze`: TMD identification on acceleration records.

use anyhow::{Context as _, Result, anyhow, bail};
use serde_json::json;
use spanlab_identify::{IdentifyConfig, identify_record};
use spanlab_signal::sensor::G_M_PER_S2;

use super::{Context, print_json};
use crate::args::{AnalyzeArgs, UnitChoice};
use crate::records::read_csv;

/// Runs the command.
pub fn run(ctx: &Context, a: &AnalyzeArgs) -> Result<()> {
    let f0 = match a.f0_hz {
        Some(f) if f.is_finite() && f > 0.0 => f,
        Some(f) => {
            bail!("--f0-hz {f}: give the bare span's fundamental as a positive number of Hz")
        }
        None => spanlab_model::frozen_modes(&ctx.cfg.scenario(), None, false)?.frequencies_hz[0],
    };
    if !(a.tail_s.is_finite() && a.tail_s >= 0.0) {
        bail!(
            "--tail-s {}: give a non-negative number of seconds",
            a.tail_s
        );
    }
    let cfg = IdentifyConfig {
        f0_hz: f0,
        tail_s: a.tail_s,
        ..IdentifyConfig::default()
    };
    ctx.log
        .debug(format!("expected bare fundamental f_s = {f0:.3} Hz"));
    let trace = if a.trace {
        Some(spanlab_identify::Trace::from_scenario(
            &ctx.cfg.scenario(),
            0.25,
        )?)
    } else {
        None
    };
    let scale = match a.unit {
        UnitChoice::MPerS2 => 1.0,
        UnitChoice::G => G_M_PER_S2,
    };
    let mut records = Vec::new();
    for file in &a.files {
        let rec = read_csv(file, a.fs)?;
        let mut chans: Vec<(String, Vec<f64>)> = rec.channels;
        if !a.channels.is_empty() {
            for want in &a.channels {
                if !chans.iter().any(|(n, _)| n == want) {
                    let have: Vec<&str> = chans.iter().map(|(n, _)| n.as_str()).collect();
                    bail!(
                        "{}: no channel `{want}`: the file has {}",
                        file.display(),
                        have.join(", ")
                    );
                }
            }
            chans.retain(|(n, _)| a.channels.contains(n));
        }
        if chans.is_empty() {
            bail!("{}: no channel columns besides time_s", file.display());
        }
        for (_, x) in &mut chans {
            x.iter_mut().for_each(|v| *v *= scale);
        }
        let refs: Vec<(&str, &[f64])> = chans
            .iter()
            .map(|(n, x)| (n.as_str(), x.as_slice()))
            .collect();
        let window = (rec.fs_hz).round() as usize;
        let n = refs[0].1.len();
        if n < 2 * window.max(8) {
            bail!(
                "{}: {n} samples at {:.3} Hz are fewer than two analysis windows of 1 s: record at least 2 s",
                file.display(),
                rec.fs_hz
            );
        }
        let result = identify_record(&refs, rec.fs_hz, &cfg, trace.as_ref())
            .map_err(|e| anyhow!("{e}"))
            .with_context(|| format!("analysing {}", file.display()))?;
        records.push((file.clone(), rec.fs_hz, result));
    }
    if ctx.json {
        let out: Vec<_> = records
            .iter()
            .map(|(file, fs, r)| {
                json!({
                    "file": file,
                    "fs_hz": fs,
                    "f0_hz": f0,
                    "tmd_present": r.tmd_present,
                    "score": r.score,
                    "channels": r.channels.iter().map(|c| json!({
                        "name": c.name,
                        "peaks_hz": c.peaks_hz,
                        "split": c.split,
                        "upper_ridge_fraction": c.upper_ridge_fraction,
                    })).collect::<Vec<_>>(),
                })
            })
            .collect();
        return print_json(&json!({ "records": out }));
    }
    for (file, fs, r) in &records {
        println!(
            "{}  ({fs:.2} Hz, f_s = {f0:.2} Hz): TMD {} (score {:.2})",
            file.display(),
            if r.tmd_present {
                "present"
            } else {
                "not found"
            },
            r.score
        );
        println!(
            "  {:<22} {:>7} {:>9} {:>9} {:>9} {:>7}  peaks [Hz]",
            "channel", "score", "f_low", "f_high", "f_tmd", "mu_m"
        );
        let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.2}"));
        for c in &r.channels {
            let s = &c.split;
            let peaks: Vec<String> = c
                .peaks_hz
                .iter()
                .take(4)
                .map(|p| format!("{p:.2}"))
                .collect();
            println!(
                "  {:<22} {:>7.2} {:>9} {:>9} {:>9} {:>7}  {}",
                c.name,
                s.score,
                f(s.f_low_hz),
                f(s.f_high_hz),
                f(s.f_tmd_est_hz),
                f(s.mass_ratio_est),
                peaks.join(" ")
            );
        }
    }
    Ok(())
}
