//! # spanlab-rerun
//!
//! Rerun recordings of spanlab runs, for later viewing (`.rrd` files) or live in a viewer:
//!
//! | entity path | what | archetype |
//! |---|---|---|
//! | `{run}/structure/beam/deflected` | deflected shape per frame (≥ 30 frames/s); the exaggeration is in the view's title | `LineStrips3D` |
//! | `{run}/structure/{supports, beam/undeformed}` | pin and roller, the undeformed axis | `LineStrips3D` (static) |
//! | `{run}/structure/moving_mass` | the mass on the deflected beam | `Boxes3D` |
//! | `{run}/structure/tmds/{name}/{mass, spring}` | each TMD hanging under the beam | `Boxes3D`, `LineStrips3D` |
//! | `{run}/structure/stations` | the sensor stations on the beam | `Points3D` |
//! | `{run}/sensors/{channel}` | acceleration in m/s² | `Scalars` |
//! | `{run}/spectra/{channel}/spectrogram` | colour-mapped STFT, axes in its `axes` document, tick labels in `ticks` and tick marks in `ticks/marks` | `Image` |
//! | `{run}/spectra/{channel}/spectrogram/{ridges, model_trace, cursor}` | overlays | `LineStrips2D` |
//! | `{run}/spectra/{channel}/psd` | Welch PSD, dB re peak − 80 dB, against Hz | `BarChart` |
//! | `{run}/frequencies/{channel}/ridge_{k}`, `{run}/frequencies/model/track_{k}` | Hz over time | `Scalars` |
//! | `{run}/identification/summary`, `.../score`, `.../{channel}/f_low_hz` … | decision and estimates | `TextDocument`, `Scalars` |
//! | `{run}/identification/spectrum/{frame, ticks, psd/{channel}, two_dof, pair, labels}` | the blind decision's pair on the stations' PSDs (dB re peak against Hz), the fitted structure + TMD's spectrum over them, f₋, f₊ and f_t marked | `LineStrips2D`, `Points2D` (static) |
//! | `{run}/tmd_energy/{name}/{flow, stored, dissipated}`, `{run}/tmd_force/{name}` | J and N | `Scalars` |
//! | `{rec}/modes/diagram/{frame, ticks, singular_value_k, modes}` | stabilisation diagram's frame, labelled ticks, first singular value(s) in dB, chosen modes | `LineStrips2D`, `Points2D` (static) |
//! | `{rec}/modes/diagram/poles/{stable, stable_frequency, unstable}` | poles at (frequency, model order), hover label with ξ | `Points2D` (static) |
//! | `{rec}/modes/shapes/mode_{k}`, `{rec}/modes/table` | mode shapes on the stations; the modes and their MAC | `LineStrips2D`, `Points2D`, `TextDocument` (static) |
//!
//! Everything else is on the `time` timeline in seconds from the start of the record (t = 0 when
//! the mass enters the span); whole arrays go out with `send_columns`. `{run}` is empty for
//! a single run, `/runs/{id}` in a pipeline's recording and `/records/{id}` for several
//! analysed files.
//!
//! Owns: the recordings' layout and sinks. May depend on: rerun (the `sdk` feature only),
//! spanlab-model, spanlab-signal, spanlab-identify, spanlab-modal (the data it draws), spanlab-io. Never
//! on polars or clap.

pub mod identification;
pub mod inspect;
pub mod layout;
pub mod modes;
pub mod pair_spectrum;
pub mod palette;
mod plot2d;
pub mod run;
pub mod scene;
pub mod series;
pub mod sink;
pub mod spectra;
pub mod sweep;

use std::path::PathBuf;

pub use identification::log_identification;
pub use inspect::{EntitySummary, RecordingSummary, read_scalars, read_summary};
pub use layout::{Layout, RunLayout, send_layout};
pub use modes::{ModesLayout, ModesView, log_modes};
/// The SDK stream recordings are logged to.
pub use rerun::RecordingStream;
pub use run::{RunData, log_run};
pub use scene::{SceneOptions, SceneSummary, log_scene};
pub use series::{SensorChannel, log_sensors, log_series, log_tmd_energy};
pub use sink::{DEFAULT_CONNECT_URL, Finished, Recorder, Sinks, check_viewer_url};
pub use spectra::{FrequencyTrack, log_channel_spectra, log_model_tracks, model_tracks};
pub use sweep::{Confusion, SweepPoint, log_sweep_summary};

/// The timeline everything is logged on, in seconds.
pub const TIMELINE: &str = "time";

/// Errors of recording.
#[derive(Debug, thiserror::Error)]
pub enum RerunError {
    /// The recording file could not be written or read.
    #[error("{}: {reason}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong and what to do.
        reason: String,
    },
    /// The SDK refused a stream operation.
    #[error("rerun: {0}")]
    Stream(#[from] rerun::RecordingStreamError),
    /// Data could not be serialised for the SDK.
    #[error("rerun serialisation: {0}")]
    Serialize(#[from] rerun::SerializationError),
    /// A recording could not be decoded.
    #[error("decoding a recording: {0}")]
    Decode(String),
}
