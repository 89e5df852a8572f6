//! Time series: acceleration per station and per TMD, and each TMD's energy flow and
//! contact force, as whole columns on the `time` timeline.

use rerun::{Color, RecordingStream, Scalars, SeriesLines, TimeColumn};
use spanlab_model::TmdResponse;

use crate::{RerunError, TIMELINE, palette};

/// Logs one series as a single column: `values[k]` at `times_s[k]` seconds, drawn as a
/// line of `width_px` named `name`.
pub fn log_scalars_at(
    rec: &RecordingStream,
    path: &str,
    name: &str,
    color: Color,
    width_px: f32,
    times_s: impl IntoIterator<Item = f64>,
    values: impl IntoIterator<Item = f64>,
) -> Result<(), RerunError> {
    rec.log_static(
        path,
        &SeriesLines::new()
            .with_names([name])
            .with_colors([color])
            .with_widths([width_px]),
    )?;
    rec.send_columns(
        path,
        [TimeColumn::new_duration_secs(TIMELINE, times_s)],
        Scalars::new(values).columns_of_unit_batches()?,
    )?;
    Ok(())
}

/// Logs one series as a single column: `values` at `t0_s + k / fs_hz`.
pub fn log_series(
    rec: &RecordingStream,
    path: &str,
    name: &str,
    color: Color,
    t0_s: f64,
    fs_hz: f64,
    values: &[f64],
) -> Result<(), RerunError> {
    log_scalars_at(
        rec,
        path,
        name,
        color,
        1.0,
        (0..values.len()).map(|k| t0_s + k as f64 / fs_hz),
        values.iter().copied(),
    )
}

/// One acceleration channel for the sensors view.
#[derive(Debug, Clone, Copy)]
pub struct SensorChannel<'a> {
    /// Channel name (station or TMD), the last segment of its entity path.
    pub name: &'a str,
    /// Legend text, e.g. `L1 (x = 2.70 m)`.
    pub legend: &'a str,
    /// Sampling rate in Hz.
    pub fs_hz: f64,
    /// Acceleration in m/s² from t = 0.
    pub samples: &'a [f64],
    /// Colour of the channel in every view.
    pub color: Color,
}

/// Logs acceleration channels under `{prefix}/sensors/{name}` (m/s²).
pub fn log_sensors(
    rec: &RecordingStream,
    prefix: &str,
    channels: &[SensorChannel<'_>],
) -> Result<(), RerunError> {
    for c in channels {
        log_series(
            rec,
            &format!("{prefix}/sensors/{}", c.name),
            &format!("{} [m/s²]", c.legend),
            c.color,
            0.0,
            c.fs_hz,
            c.samples,
        )?;
    }
    Ok(())
}

/// Logs each TMD's energy balance (J) under `{prefix}/tmd_energy/{name}/{flow,stored,
/// dissipated}` and its contact force (N) under `{prefix}/tmd_force/{name}`.
///
/// The energy flow is E(t) = ∫ F ẇ dt with F = c u̇ + k u the spring and dashpot force of the
/// TMD (u its stroke) and ẇ the beam's velocity under it: negative while the TMD draws energy
/// from the span, so −E(t) is the energy it has absorbed (stored plus dissipated).
pub fn log_tmd_energy(
    rec: &RecordingStream,
    prefix: &str,
    tmds: &[TmdResponse],
    dt_s: f64,
) -> Result<(), RerunError> {
    let fs = 1.0 / dt_s;
    for t in tmds {
        let base = format!("{prefix}/tmd_energy/{}", t.name);
        log_series(
            rec,
            &format!("{base}/flow"),
            &format!("{} energy flow E(t) [J]", t.name),
            palette::TMD,
            0.0,
            fs,
            &t.energy_flow_j,
        )?;
        log_series(
            rec,
            &format!("{base}/stored"),
            &format!("{} stored energy [J]", t.name),
            palette::SPRING,
            0.0,
            fs,
            &t.stored_energy_j,
        )?;
        log_series(
            rec,
            &format!("{base}/dissipated"),
            &format!("{} dissipated energy [J]", t.name),
            palette::MASS,
            0.0,
            fs,
            &t.dissipated_energy_j,
        )?;
        log_series(
            rec,
            &format!("{prefix}/tmd_force/{}", t.name),
            &format!("{} contact force [N]", t.name),
            palette::TMD,
            0.0,
            fs,
            &t.contact_force_n,
        )?;
    }
    Ok(())
}
