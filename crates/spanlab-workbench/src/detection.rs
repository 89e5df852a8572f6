//! The blind TMD decision of a run: the modes of its structure channels (the `[modal]`
//! settings), then [`spanlab_identify::detect_tmd`] with the run's f0 prior, if any; or,
//! with `--trace` on a measured record, the configured TMD updated on the configured
//! crossing ([`spanlab_identify::update_tmd`]).

use spanlab_identify::{
    PsdSplit, RecordResult, StructureSignals, TmdDecision, UpdatingSettings, detect_tmd, update_tmd,
};
use spanlab_modal::ModalResult;

use crate::config::WorkspaceConfig;
use crate::error::{Context, Result};
use crate::modes::record_modes;
use crate::run::Run;

/// The modes of `run`'s structure channels (TMD channels are left out: a field record has
/// none, and the decision must not lean on them).
pub fn structure_modes(cfg: &WorkspaceConfig, run: &Run) -> Result<ModalResult> {
    let mut record = run.record.clone();
    record.channels.retain(|c| c.on_structure());
    let options = cfg.modal.options().map_err(crate::error::invalid)?;
    record_modes(cfg, &record, &options, &[])
        .with_context(|| format!("modes of run `{}`", run.id()))
}

/// The decision on `run` from its structure `modes` and, with a prior, the PSD split test
/// of its identification (the best channel's), with `cfg`'s criteria.
pub fn decide(
    cfg: &WorkspaceConfig,
    run: &Run,
    modes: &ModalResult,
    psd: Option<&RecordResult>,
) -> TmdDecision {
    let stations = run.record.structure_channels().count();
    let split = psd.and_then(|r| {
        r.channels
            .iter()
            .max_by(|a, b| a.split.score.total_cmp(&b.split.score))
            .map(|c| PsdSplit {
                score: c.split.score,
                f_tmd_hz: c.split.f_tmd_est_hz,
                mass_ratio: c.split.mass_ratio_est,
                peaks_hz: c.split.f_low_hz.zip(c.split.f_high_hz),
            })
    });
    let channels: Vec<&[f64]> = run
        .record
        .structure_channels()
        .map(|c| c.samples.as_slice())
        .collect();
    detect_tmd(
        modes,
        Some(StructureSignals {
            channels: &channels,
            fs_hz: run.record.fs_hz,
        }),
        stations,
        run.identify.prior,
        split,
        &cfg.detection_criteria(),
    )
}

/// The decision on a measured `run` of the configured crossing by model updating: the
/// configured scenario's first TMD (at its position) fitted in frequency, damping and mass
/// to the record's station channels, sample by sample.
pub fn update(cfg: &WorkspaceConfig, run: &Run) -> Result<TmdDecision> {
    let channels: Vec<(&str, &[f64])> = run
        .record
        .structure_channels()
        .map(|c| (c.name.as_str(), c.samples.as_slice()))
        .collect();
    let update = update_tmd(
        &cfg.scenario,
        &channels,
        run.record.fs_hz,
        &UpdatingSettings::default(),
    )
    .map_err(|e| crate::error::invalid(format!("model updating (--trace): {e}")))?;
    Ok(update.decision(&cfg.detection_criteria()))
}
