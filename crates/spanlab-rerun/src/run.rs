//! One run's complete recording: the scene (for simulations), the sensors, the spectra, the
//! identification, the TMD energy and the modal analysis, with the layout entry that shows them.

use rerun::RecordingStream;
use spanlab_identify::{ChannelAnalysis, RecordResult};
use spanlab_model::{Response, Scenario};

use crate::{
    FrequencyTrack, RerunError, RunLayout, SceneOptions, SceneSummary, SensorChannel,
    log_channel_spectra, log_identification, log_model_tracks, log_scene, log_sensors,
    log_tmd_energy, pair_spectrum::log_pair_spectrum,
};

/// What to log for one run.
pub struct RunData<'a> {
    /// Entity prefix (`""`, or `/runs/{id}`).
    pub prefix: String,
    /// Title of the run (tab name, identification heading).
    pub title: String,
    /// The simulated crossing, when the run is a simulation.
    pub simulation: Option<(&'a Scenario, &'a Response)>,
    /// Analysed channels (sensors and spectra), in display order.
    pub channels: &'a [ChannelAnalysis],
    /// Legend per channel (same order), e.g. `L1 (x = 2.70 m)`.
    pub legends: Vec<String>,
    /// Those of `channels` measured on a TMD mass, not on the structure (by their kind).
    pub tmd_channels: Vec<String>,
    /// Shown frequency band in Hz.
    pub band_hz: (f64, f64),
    /// The model's frequency tracks to draw (may be empty).
    pub model: Vec<FrequencyTrack>,
    /// The identification and the bare fundamental f_s it assumed, in Hz.
    pub identification: Option<(f64, &'a RecordResult)>,
    /// The blind decision on the record's modes, and whether it is the record's decision.
    pub tmd: Option<(&'a spanlab_identify::TmdDecision, bool)>,
    /// 3D scene settings.
    pub scene: SceneOptions,
    /// The run's modal analysis, shown in a tab of its own.
    pub modes: Option<crate::ModesView<'a>>,
}

/// Logs `d` and returns its layout entry (and the scene summary, for simulations).
pub fn log_run(
    rec: &RecordingStream,
    d: &RunData<'_>,
) -> Result<(RunLayout, Option<SceneSummary>), RerunError> {
    let p = d.prefix.as_str();
    let mut scene = None;
    let mut tmd = false;
    if let Some((s, r)) = d.simulation {
        // The 3D scene draws the beam; a modal structure has no shape between its points.
        if r.is_beam() {
            scene = Some(log_scene(rec, p, s, r, &d.scene)?);
        }
        if !r.tmds.is_empty() {
            log_tmd_energy(rec, p, &r.tmds, s.time.dt_s)?;
            tmd = true;
        }
    }
    let sensors: Vec<SensorChannel<'_>> = d
        .channels
        .iter()
        .enumerate()
        .map(|(i, c)| SensorChannel {
            name: &c.name,
            legend: d.legends.get(i).map_or(c.name.as_str(), String::as_str),
            fs_hz: c.fs_hz,
            samples: &c.samples,
            color: crate::palette::channel(i),
        })
        .collect();
    log_sensors(rec, p, &sensors)?;
    for (i, c) in d.channels.iter().enumerate() {
        log_channel_spectra(rec, p, c, d.band_hz, &d.model, crate::palette::channel(i))?;
    }
    log_model_tracks(rec, p, &d.model)?;
    if let Some((f0, r)) = d.identification {
        log_identification(rec, p, &d.title, f0, r, d.tmd)?;
    }
    // In the channels' order, only those the run has.
    let tmd_channels: Vec<String> = d
        .channels
        .iter()
        .map(|a| a.name.clone())
        .filter(|c| d.tmd_channels.contains(c))
        .collect();
    let stations: Vec<&ChannelAnalysis> = d
        .channels
        .iter()
        .filter(|c| !tmd_channels.contains(&c.name))
        .collect();
    let pair_spectrum = match d.tmd {
        Some((decision, _)) => log_pair_spectrum(rec, p, &stations, decision)?,
        None => false,
    };
    let modes = match &d.modes {
        Some(v) => Some(crate::log_modes(rec, p, &format!("{}: modes", d.title), v)?),
        None => None,
    };
    Ok((
        RunLayout {
            prefix: d.prefix.clone(),
            title: d.title.clone(),
            structure: scene.is_some(),
            channels: d.channels.iter().map(|c| c.name.clone()).collect(),
            tmd_channels,
            tmd,
            identification: d.identification.is_some(),
            pair_spectrum,
            exaggeration: scene.as_ref().map(|s| s.exaggeration),
            animated_part_s: scene.as_ref().zip(d.simulation).and_then(|(s, (_, r))| {
                let end = r.time_s.last().copied().unwrap_or(0.0);
                (s.animated_until_s < end).then_some((s.animated_until_s, end))
            }),
            modes,
        },
        scene,
    ))
}
