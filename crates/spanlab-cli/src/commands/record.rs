//! Recording a command's run to Rerun: sinks from the flags, the analysis of simulated
//! channels, and the report of what was written or streamed.

use anyhow::{Result, anyhow, bail};
use serde_json::{Value, json};
use spanlab_identify::{ChannelAnalysis, RecordResult, Trace, identify_record};
use spanlab_model::{Response, Scenario};
use spanlab_rerun::{Finished, Layout, Recorder, RunData, Sinks, model_tracks, send_layout};

use super::Context;
use crate::args::RecordingArgs;

/// The application id of every spanlab recording.
pub const APP_ID: &str = "spanlab";

/// The sinks the flags ask for.
pub fn sinks(a: &RecordingArgs) -> Sinks {
    Sinks {
        rrd: a.rrd.clone(),
        connect: a.connect.clone(),
        spawn: a.spawn,
    }
}

/// Opens a recording on `sinks`, lets `log` fill it (returning its layout), sends the
/// layout and finishes. Returns None when no sink was asked for. A viewer that could not be
/// reached is reported in [`Finished::stream_error`]; [`check_streamed`] turns it into the
/// command's error once every output is complete.
pub fn record(
    ctx: &Context,
    sinks: &Sinks,
    name: &str,
    log: impl FnOnce(&spanlab_rerun::RecordingStream) -> Result<Layout>,
) -> Result<Option<Finished>> {
    if sinks.is_empty() {
        return Ok(None);
    }
    let recorder = Recorder::open(APP_ID, name, sinks)?;
    let layouts = match log(recorder.stream()) {
        Ok(l) => l,
        Err(e) => {
            recorder.abandon();
            return Err(e);
        }
    };
    if let Err(e) = send_layout(recorder.stream(), &layouts) {
        recorder.abandon();
        return Err(e.into());
    }
    let done = recorder.finish()?;
    if let Some((p, bytes)) = &done.rrd {
        ctx.log.info(format!(
            "wrote recording {} ({:.1} MB, {:.0} ms); open it with `rerun {}`",
            p.display(),
            *bytes as f64 / 1e6,
            done.elapsed_s * 1e3,
            p.display()
        ));
    }
    if let Some(url) = &done.streamed_to {
        ctx.log.info(format!("streamed the recording to {url}"));
    }
    Ok(Some(done))
}

/// Fails with the viewer's message when streaming was asked for and did not happen.
pub fn check_streamed(done: &Option<Finished>) -> Result<()> {
    if let Some(Finished {
        stream_error: Some(e),
        rrd,
        ..
    }) = done
    {
        match rrd {
            Some((p, _)) => bail!("{e} (the recording {} is complete)", p.display()),
            None => bail!("{e}"),
        }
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

/// A simulated run, analysed: each station's and TMD's channel, the identification on the
/// beam stations, and the model's frozen-time trace.
pub struct AnalysedRun {
    /// Channels: stations, then TMDs.
    pub channels: Vec<ChannelAnalysis>,
    /// Legends of the channels.
    pub legends: Vec<String>,
    /// Identification from the beam stations.
    pub identification: RecordResult,
    /// The bare fundamental assumed, in Hz.
    pub f0_hz: f64,
    /// The model's trace of the crossing.
    pub trace: Trace,
}

/// A simulation's acceleration channels as (name, legend, samples in m/s²): the stations,
/// then each TMD's total acceleration.
pub fn simulated_channels(r: &Response) -> Vec<(&str, String, &[f64])> {
    let stations = r.stations.iter().map(|st| {
        (
            st.name.as_str(),
            format!("{} (x = {:.2} m)", st.name, st.position_m),
            st.acceleration_m_per_s2.as_slice(),
        )
    });
    let tmds = r.tmds.iter().map(|t| {
        (
            t.name.as_str(),
            format!("{} mass (x = {:.2} m)", t.name, t.position_m),
            t.total_acceleration_m_per_s2.as_slice(),
        )
    });
    stations.chain(tmds).collect()
}

/// Analyses the channels of `r` (sampled at 1/dt) with the workspace's settings.
pub fn analyse_simulation(ctx: &Context, s: &Scenario, r: &Response) -> Result<AnalysedRun> {
    let fs = 1.0 / s.time.dt_s;
    let mut channels = Vec::new();
    let mut legends = Vec::new();
    for (name, legend, x) in simulated_channels(r) {
        channels.push(ChannelAnalysis::compute(name, x, fs, &ctx.cfg.analysis)?);
        legends.push(legend);
    }
    let id = ctx.cfg.identify_config()?;
    let trace = Trace::from_scenario(s, 0.25)?;
    let beam: Vec<(&str, &[f64])> = r
        .stations
        .iter()
        .map(|st| (st.name.as_str(), st.acceleration_m_per_s2.as_slice()))
        .collect();
    let identification = identify_record(&beam, fs, &id, None).map_err(|e| anyhow!("{e}"))?;
    Ok(AnalysedRun {
        channels,
        legends,
        identification,
        f0_hz: id.f0_hz,
        trace,
    })
}

/// The recording data of an analysed simulation under `prefix`.
pub fn simulation_run_data<'a>(
    ctx: &Context,
    prefix: String,
    title: String,
    s: &'a Scenario,
    r: &'a Response,
    a: &'a AnalysedRun,
) -> RunData<'a> {
    RunData {
        prefix,
        title,
        simulation: Some((s, r)),
        channels: &a.channels,
        legends: a.legends.clone(),
        band_hz: ctx.cfg.analysis.band_hz(1.0 / s.time.dt_s),
        model: model_tracks(&a.trace, !s.tmds.is_empty()),
        identification: Some((a.f0_hz, &a.identification)),
        scene: ctx.cfg.scene_options(),
    }
}
