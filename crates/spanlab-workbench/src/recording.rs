//! Recording runs to Rerun: the sinks a request asks for, a run's recording data (built in
//! this one place), and the report of what was written or streamed.

use serde_json::{Value, json};
use spanlab_rerun::{Finished, Layout, Recorder, RunData, Sinks, model_tracks, send_layout};

use crate::config::WorkspaceConfig;
use crate::error::{Result, invalid};
use crate::log::Log;
use crate::run::Run;

/// The application id of every spanlab recording.
pub const APP_ID: &str = "spanlab";

/// Where a command's recording goes: an `.rrd` file, a live viewer, a spawned viewer
/// (the recorder's own [`Sinks`]).
pub type RecordingRequest = Sinks;

/// Opens a recording on `sinks`, lets `fill` log into it (returning its layout), sends the
/// layout and finishes. None when no sink was asked for. A viewer that could not be reached
/// is reported in [`Finished::stream_error`]; [`check_streamed`] turns it into an error
/// once every output is complete.
pub fn record(
    log: Log,
    sinks: &Sinks,
    name: &str,
    fill: impl FnOnce(&spanlab_rerun::RecordingStream) -> Result<Layout>,
) -> Result<Option<Finished>> {
    if sinks.is_empty() {
        return Ok(None);
    }
    let recorder = Recorder::open(APP_ID, name, sinks)?;
    let layout = match fill(recorder.stream()) {
        Ok(l) => l,
        Err(e) => {
            recorder.abandon();
            return Err(e);
        }
    };
    if let Err(e) = send_layout(recorder.stream(), &layout) {
        recorder.abandon();
        return Err(e.into());
    }
    let done = recorder.finish()?;
    if let Some((p, bytes)) = &done.rrd {
        log.info(format!(
            "wrote recording {} ({:.1} MB, {:.0} ms); open it with `rerun {}`",
            p.display(),
            *bytes as f64 / 1e6,
            done.elapsed_s * 1e3,
            p.display()
        ));
    }
    if let Some(url) = &done.streamed_to {
        log.info(format!("streamed the recording to {url}"));
    }
    Ok(Some(done))
}

/// A viewer URL as `--connect` takes it, its form checked before any work (for a command
/// line parser: the URL back, or the message).
pub fn viewer_url(url: &str) -> std::result::Result<String, String> {
    spanlab_rerun::check_viewer_url(url).map(|()| url.to_string())
}

/// Fails with the viewer's message when streaming was asked for and did not happen.
pub fn check_streamed(done: &Option<Finished>) -> Result<()> {
    if let Some(Finished {
        stream_error: Some(e),
        rrd,
        ..
    }) = done
    {
        return Err(match rrd {
            Some((p, _)) => invalid(format!("{e} (the recording {} is complete)", p.display())),
            None => invalid(e.clone()),
        });
    }
    Ok(())
}

/// JSON of a finished recording.
pub fn finished_json(done: &Option<Finished>) -> Value {
    match done {
        None => Value::Null,
        Some(d) => json!({
            "rrd": d.rrd.as_ref().map(|(p, _)| p),
            "rrd_bytes": d.rrd.as_ref().map(|(_, b)| b),
            "streamed_to": d.streamed_to,
            "seconds": d.elapsed_s,
        }),
    }
}

/// The recording data of an analysed run under `prefix`: its scene (simulations), sensors,
/// spectra with the model's tracks, identification and TMD energy.
pub fn run_data<'a>(cfg: &WorkspaceConfig, run: &'a Run, prefix: String) -> Result<RunData<'a>> {
    // The model's pair is drawn for runs with a TMD: a simulated run's own, or, for a
    // measured run tested against the model, the configured one.
    let has_tmd = match &run.simulation {
        Some(s) => !s.scenario.tmds.is_empty(),
        None => !cfg.scenario.tmds.is_empty(),
    };
    Ok(RunData {
        prefix,
        title: run.title.clone(),
        simulation: run.simulation.as_ref().map(|s| (&s.scenario, &s.response)),
        channels: run.analysis()?,
        legends: run.record.channels.iter().map(|c| c.legend()).collect(),
        tmd_channels: run
            .record
            .channels
            .iter()
            .filter(|c| !c.on_structure())
            .map(|c| c.name.clone())
            .collect(),
        band_hz: cfg.analysis.band_hz(run.record.fs_hz),
        model: run
            .trace
            .as_ref()
            .map(|t| model_tracks(t, has_tmd))
            .unwrap_or_default(),
        identification: run.identification.as_ref().map(|i| (run.identify.f0_hz, i)),
        tmd: run.tmd.as_ref().map(|d| (d, run.tmd_decides)),
        scene: cfg.scene_options(),
        modes: run
            .modes
            .as_ref()
            .map(|m| crate::modes::modes_view(&run.record, m)),
    })
}

/// Logs `runs` (analysed) into one recording: one run at the root, several under
/// `{group}/{id}` as tabs.
pub fn log_runs(
    cfg: &WorkspaceConfig,
    log: Log,
    sinks: &Sinks,
    name: &str,
    group: &str,
    runs: &[&Run],
) -> Result<Option<Finished>> {
    record(log, sinks, name, |rec| {
        let mut layouts = Vec::new();
        for r in runs {
            let prefix = if runs.len() == 1 {
                String::new()
            } else {
                format!("{group}/{}", r.id())
            };
            let d = run_data(cfg, r, prefix)?;
            layouts.push(spanlab_rerun::log_run(rec, &d)?.0);
        }
        Ok(Layout::Runs(layouts))
    })
}
