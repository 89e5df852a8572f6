//! The known truth of a simulated record, for feature tables and data-set manifests.

use serde::{Deserialize, Serialize};

use crate::scenario::Scenario;

/// Known labels of a record (None: unknown).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Labels {
    /// Whether a TMD is on the span.
    pub tmd_present: Option<bool>,
    /// Moving mass in kg.
    pub mass_kg: Option<f64>,
    /// Its speed in m/s.
    pub speed_m_per_s: Option<f64>,
    /// TMD mass in kg (the first TMD).
    pub tmd_mass_kg: Option<f64>,
    /// TMD frequency in Hz.
    pub tmd_frequency_hz: Option<f64>,
    /// TMD damping ratio.
    pub tmd_damping_ratio: Option<f64>,
    /// Roughness RMS in m.
    pub roughness_rms_m: Option<f64>,
    /// When the record was taken, s on the monitoring's clock (a manifest's time column:
    /// `monitor` sorts by it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_s: Option<f64>,
    /// The bare structure's frequency f_s the TMD acts on, Hz (field draws).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub structure_frequency_hz: Option<f64>,
    /// The TMD's modal mass ratio μ = m_t φ_t² / M_s (field draws).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tmd_mass_ratio: Option<f64>,
    /// f_t / f_opt with Den Hartog's f_opt = f_s / (1 + μ) (field draws).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tmd_tuning_ratio: Option<f64>,
    /// ξ_t / ξ_opt with ξ_opt = √(3μ / (8(1 + μ))) (field draws).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tmd_damping_over_optimal: Option<f64>,
    /// The TMD family: `light`, `optimal`, `detuned`, `as-built` or `bare` (field draws).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub family: Option<String>,
    /// The excitation: `ambient`, `hammer` or `crossing` (field draws).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub excitation: Option<String>,
    /// Whether the bare structure has a close second mode of another shape (field draws).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub close_modes: Option<bool>,
}

impl Labels {
    /// The labels of a scenario: its moving load, roughness and first TMD.
    pub fn of(s: &Scenario) -> Self {
        let t = s.tmds.first();
        Self {
            tmd_present: Some(t.is_some()),
            mass_kg: Some(s.moving_mass.mass_kg),
            speed_m_per_s: Some(s.moving_mass.speed_m_per_s),
            tmd_mass_kg: t.map(|t| t.mass_kg),
            tmd_frequency_hz: t.map(|t| t.tuned_frequency_hz()),
            tmd_damping_ratio: t.map(|t| t.damping_ratio),
            roughness_rms_m: Some(s.roughness.rms_m),
            ..Self::default()
        }
    }
}
