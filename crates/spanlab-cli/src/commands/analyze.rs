//! `spanlab analyze`: TMD identification on acceleration records.

use anyhow::{Context as _, Result, anyhow};
use serde_json::{Value, json};
use spanlab_identify::identify_record;
use spanlab_signal::{
    Decay, PeakOptions, RidgeOptions, SpectrogramConfig, Stft, free_decay_damping, fundamental_hz,
    track_ridges,
};

use super::inputs::{identify_config, load};
use super::{Context, print_json};
use crate::args::AnalyzeArgs;

/// A channel's fundamental (the lowest 10 dB prominent peak between 1 Hz and
/// min(100 Hz, 0.4 fs)) and the damping of its free decay, where found.
pub fn fundamental_and_decay(x: &[f64], fs: f64) -> Result<(Option<f64>, Option<Decay>)> {
    let f1 = fundamental_hz(x, fs, 1.0, (0.4 * fs).min(100.0), 10.0)?;
    let decay = match f1 {
        Some(f) => free_decay_damping(x, fs, f, 0.1)?,
        None => None,
    };
    Ok((f1, decay))
}

/// Modal summary of one channel: its fundamental, the damping of its free decay, and the
/// three longest spectrogram ridges (the paper's window) between 1 Hz and min(100 Hz, 0.4 fs).
fn modal_summary(x: &[f64], fs: f64) -> Result<Value> {
    let f_max = (0.4 * fs).min(100.0);
    let (f1, decay) = fundamental_and_decay(x, fs)?;
    let mut stft = Stft::new(&SpectrogramConfig::default(), fs)?;
    let s = stft.spectrogram(x)?;
    let ridges = track_ridges(
        &s,
        &RidgeOptions {
            peaks: PeakOptions {
                f_min_hz: 1.0,
                f_max_hz: f_max,
                min_prominence_db: 10.0,
                max_peaks: 3,
            },
            max_jump_hz: 1.5,
            min_frames: 16,
            ..RidgeOptions::default()
        },
    );
    let ridges: Vec<Value> = ridges
        .iter()
        .take(3)
        .map(|r| {
            let (lo, hi) = r
                .freqs_hz
                .iter()
                .fold((f64::INFINITY, 0.0f64), |m, f| (m.0.min(*f), m.1.max(*f)));
            json!({"start_s": r.start_s(), "end_s": r.end_s(), "f_min_hz": lo, "f_max_hz": hi,
                   "mean_hz": r.mean_freq_hz(), "frames": r.times_s.len()})
        })
        .collect();
    Ok(json!({"fundamental_hz": f1, "free_decay": decay, "ridges": ridges}))
}

/// Runs the command.
pub fn run(ctx: &Context, a: &AnalyzeArgs) -> Result<()> {
    let cfg = identify_config(ctx, &a.input)?;
    let f0 = cfg.f0_hz;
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
    let inputs = load(ctx, &a.input)?;
    let mut records = Vec::new();
    for inp in &inputs {
        let (file, chans) = (&inp.path, &inp.channels);
        let rec_fs = inp.fs_hz;
        let refs: Vec<(&str, &[f64])> = chans
            .iter()
            .map(|(n, x)| (n.as_str(), x.as_slice()))
            .collect();
        let result = identify_record(&refs, rec_fs, &cfg, trace.as_ref())
            .map_err(|e| anyhow!("{e}"))
            .with_context(|| format!("analysing {}", file.display()))?;
        let modal = chans
            .iter()
            .map(|(_, x)| modal_summary(x, rec_fs))
            .collect::<Result<Vec<_>>>()
            .with_context(|| format!("modal summary of {}", file.display()))?;
        records.push((file.clone(), rec_fs, result, modal));
    }
    let sinks = super::record::sinks(&a.recording);
    let recorded = if sinks.is_empty() {
        None
    } else {
        let analyses: Vec<Vec<spanlab_identify::ChannelAnalysis>> = inputs
            .iter()
            .map(|inp| {
                inp.channels
                    .iter()
                    .map(|(n, x)| {
                        spanlab_identify::ChannelAnalysis::compute(
                            n,
                            x,
                            inp.fs_hz,
                            &ctx.cfg.analysis,
                        )
                    })
                    .collect::<Result<Vec<_>, _>>()
                    .with_context(|| format!("spectra of {}", inp.path.display()))
            })
            .collect::<Result<_>>()?;
        let tracks = trace
            .as_ref()
            .map(|t| spanlab_rerun::model_tracks(t, !ctx.cfg.tmds.is_empty()))
            .unwrap_or_default();
        let name = if inputs.len() == 1 {
            format!("analyze: {}", inputs[0].path.display())
        } else {
            format!("analyze: {} records", inputs.len())
        };
        super::record::record(ctx, &sinks, &name, |rec| {
            let mut layouts = Vec::new();
            for (i, (inp, chans)) in inputs.iter().zip(&analyses).enumerate() {
                let prefix = if inputs.len() == 1 {
                    String::new()
                } else {
                    format!("/records/{}", inp.id)
                };
                let d = spanlab_rerun::RunData {
                    prefix,
                    title: inp.path.display().to_string(),
                    simulation: None,
                    channels: chans,
                    legends: chans.iter().map(|c| c.name.clone()).collect(),
                    band_hz: ctx.cfg.analysis.band_hz(inp.fs_hz),
                    model: tracks.clone(),
                    identification: Some((f0, &records[i].2)),
                    scene: ctx.cfg.scene_options(),
                };
                layouts.push(spanlab_rerun::log_run(rec, &d)?.0);
            }
            Ok(spanlab_rerun::Layout::Runs(layouts))
        })?
    };
    if let Some(path) = &a.out {
        let rows = super::features::rows(&inputs, &cfg, None)?;
        super::features::write(&rows, path)?;
        ctx.log.info(format!(
            "wrote {} feature rows to {}",
            rows.len(),
            path.display()
        ));
    }
    if ctx.json {
        let out: Vec<_> = records
            .iter()
            .map(|(file, fs, r, modal)| {
                json!({
                    "file": file,
                    "fs_hz": fs,
                    "f0_hz": f0,
                    "tmd_present": r.tmd_present,
                    "score": r.score,
                    "channels": r.channels.iter().zip(modal).map(|(c, m)| json!({
                        "name": c.name,
                        "peaks_hz": c.peaks_hz,
                        "split": c.split,
                        "upper_ridge_fraction": c.upper_ridge_fraction,
                        "fundamental_hz": m["fundamental_hz"],
                        "free_decay": m["free_decay"],
                        "ridges": m["ridges"],
                    })).collect::<Vec<_>>(),
                })
            })
            .collect();
        print_json(
            &json!({ "records": out, "recording": super::record::finished_json(&recorded) }),
        )?;
        return super::record::check_streamed(&recorded);
    }
    for (file, fs, r, modal) in &records {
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
        for (c, m) in r.channels.iter().zip(modal) {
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
            let xi = m["free_decay"]["damping_ratio"].as_f64();
            println!(
                "  {:<22} fundamental {} Hz, free-decay damping {}",
                "",
                f(m["fundamental_hz"].as_f64()),
                xi.map_or("-".to_string(), |v| format!("{:.2} %", 100.0 * v))
            );
        }
    }
    super::record::check_streamed(&recorded)
}
