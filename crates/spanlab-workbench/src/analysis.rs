//! The spectra and the identification of a run, with the workspace's `[analysis]` and
//! `[identify]` settings.

use spanlab_identify::{
    ChannelAnalysis, IdentifyConfig, TmdDecision, identify_analysed, identify_record,
};

use crate::config::WorkspaceConfig;
use crate::error::{Context, Result};
use crate::run::Run;

/// Computes the spectra (PSD, spectrogram, ridges, fundamental) of every channel of `run`.
pub fn analyse(cfg: &WorkspaceConfig, run: &mut Run) -> Result<()> {
    let fs = run.record.fs_hz;
    // A dead channel (constant or all zero) has no spectrum to read: say so, as `modes` does,
    // instead of finding a fundamental in rounding noise.
    let names: Vec<String> = run.record.channels.iter().map(|c| c.name.clone()).collect();
    let samples: Vec<&[f64]> = run.record.channels.iter().map(|c| &c.samples[..]).collect();
    // Errors name the record once: its file, or the run of a record made in memory (its
    // source is its id).
    let what = || {
        if run.record.source.as_os_str() == run.record.id.as_str() {
            format!("spectra of run `{}`", run.id())
        } else {
            format!("spectra of {}", run.record.source.display())
        }
    };
    spanlab_modal::modes::check_channels(&names, &samples)
        .map_err(|e| crate::error::invalid(format!("{}: {e}", what())))?;
    let an = run
        .record
        .channels
        .iter()
        .map(|c| ChannelAnalysis::compute(&c.name, &c.samples, fs, &cfg.analysis))
        .collect::<Result<Vec<_>, _>>()
        .with_context(what)?;
    run.analysis = Some(an);
    Ok(())
}

/// The identification settings of a run: the configuration's, with the run's own bare
/// fundamental and tail.
pub fn identify_config(cfg: &WorkspaceConfig, run: &Run) -> Result<IdentifyConfig> {
    Ok(IdentifyConfig {
        f0_hz: run.identify.f0_hz,
        tail_s: run.identify.tail_s,
        ..cfg.identify_config()?
    })
}

/// Identifies `run` from its channels on the structure: the TMD decision (`run.tmd`) and
/// the per-channel PSD evidence (`run.identification`). A measured record's decision is
/// the blind one on its modes; with `use_trace`, a record of the configured crossing on
/// the model's clock, it is the configured TMD's model updating
/// ([`crate::detection::update`]), and the run's trace joins the per-channel tests. A
/// measured record's `tmd_present` and `score` are the decision's; a simulated run's stay
/// the per-channel tests' against the model's f_s.
pub fn identify(cfg: &WorkspaceConfig, run: &mut Run, use_trace: bool) -> Result<()> {
    // A record the modal analysis cannot take (too short for its lags, say) is undecided,
    // not an error: its PSD evidence is still computed.
    let modes = match crate::detection::structure_modes(cfg, run) {
        Ok(m) => Ok(m),
        Err(e) => Err(TmdDecision::undecided(
            format!(
                "no modal analysis possible ({e}): the record is too short or too noisy for a decision"
            ),
            Vec::new(),
        )),
    };
    // Without a prior the decision comes first (a blind record's f0 is the f_s it finds);
    // with one it waits for the PSD split test scored against the prior.
    let blind = match &modes {
        Ok(m) if run.identify.prior.is_none() => Some(crate::detection::decide(cfg, run, m, None)),
        Ok(_) => None,
        Err(d) => Some(d.clone()),
    };
    let band_high = cfg.identify.band[1];
    if run.identify.f0_from_record {
        run.identify.f0_hz = blind_f0(run, modes.as_ref().ok(), blind.as_ref(), band_high)
            .ok_or_else(|| {
                crate::error::invalid(format!(
                    "run `{}`: no modes and no spectral peak to score the PSD evidence against: \
                 give --f0-hz",
                    run.id()
                ))
            })?;
    }
    let id_cfg = identify_config(cfg, run)?;
    let trace = if use_trace { run.trace.as_ref() } else { None };
    let mut result = match run.structure_analyses() {
        // The spectra `analyse` computed.
        Some(structure) => identify_analysed(&structure, &id_cfg, trace),
        None => {
            let channels: Vec<(&str, &[f64])> = run
                .record
                .structure_channels()
                .map(|c| (c.name.as_str(), c.samples.as_slice()))
                .collect();
            identify_record(&channels, run.record.fs_hz, &id_cfg, &cfg.analysis, trace)
        }
    }
    .with_context(|| format!("identifying run `{}`", run.id()))?;
    let decision = match (blind, &modes) {
        // A measured record of the configured crossing: the configured TMD updated on it.
        _ if use_trace && run.simulation.is_none() => crate::detection::update(cfg, run)?,
        (Some(d), _) => d,
        (None, Ok(m)) => crate::detection::decide(cfg, run, m, Some(&result)),
        (None, Err(d)) => d.clone(),
    };
    // A simulated run's record-level decision stays the PSD tests' against the model's f_s
    // (the workbench knows that structure); a measured record's is the TMD decision (blind,
    // or with the trace the model updating).
    run.tmd_decides = run.simulation.is_none();
    if run.tmd_decides {
        result.tmd_present = decision.present;
        result.score = decision.probability;
    }
    run.identification = Some(result);
    run.tmd = Some(decision);
    run.decision_modes = modes.ok();
    Ok(())
}

/// The bare fundamental a blind record's PSD evidence is scored against: the structure
/// frequency the decision inverted, else the lowest well-identified mode, else the
/// channels' median PSD fundamental.
fn blind_f0(
    run: &Run,
    modes: Option<&spanlab_modal::ModalResult>,
    decision: Option<&TmdDecision>,
    band_high: f64,
) -> Option<f64> {
    // The PSD evidence searches up to band_high · f0, which must stay below Nyquist.
    let fits = |f: f64| f > 0.0 && f * band_high < 0.5 * run.record.fs_hz;
    if let Some(e) = decision
        .and_then(|d| d.f_structure_hz)
        .filter(|e| fits(e.value))
    {
        return Some(e.value);
    }
    if let Some(m) = modes
        .into_iter()
        .flat_map(|m| &m.modes)
        .find(|m| fits(m.frequency_hz))
    {
        return Some(m.frequency_hz);
    }
    let mut f: Vec<f64> = run
        .analysis
        .as_deref()?
        .iter()
        .filter_map(|a| a.fundamental.frequency_hz)
        .collect();
    f.retain(|v| fits(*v));
    f.sort_by(f64::total_cmp);
    if let Some(v) = f.get(f.len() / 2) {
        return Some(*v);
    }
    // Last: the strongest PSD line of the first channel where the search band fits.
    let a = run.analysis.as_deref()?.first()?;
    a.psd
        .freqs_hz
        .iter()
        .zip(&a.psd.values)
        .filter(|(f, _)| **f >= 1.0 && fits(**f))
        .max_by(|x, y| x.1.total_cmp(y.1))
        .map(|(f, _)| *f)
}
