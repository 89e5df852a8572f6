//! A run: one record (simulated or measured) and what the stages made of it.

use serde_json::{Value, json};
use spanlab_data::Record;
use spanlab_identify::{ChannelAnalysis, RecordResult, Trace};
use spanlab_model::{Response, Scenario};
use spanlab_signal::energy::{max_abs, sum_sq};

use crate::error::{Result, invalid};

/// A simulated crossing: the scenario and its response.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The scenario simulated.
    pub scenario: Scenario,
    /// Its response.
    pub response: Response,
}

/// How a run is identified: its bare fundamental and free-vibration tail.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunIdentify {
    /// The bare structure's fundamental f_s in Hz that the per-channel PSD evidence is
    /// scored against: the prior's, the model's for simulated runs, or, for a blind
    /// measured record, the one its modes give (set by the identification).
    pub f0_hz: f64,
    /// The tail for the tail test, s.
    pub tail_s: f64,
    /// A prior on the bare fundamental (`--f0-hz`, `identify.f0_hz`); None: blind.
    pub prior: Option<spanlab_identify::F0Prior>,
    /// The record's own modes give f0 (a measured record without a prior).
    pub f0_from_record: bool,
}

/// One run of a pipeline or command.
#[derive(Debug, Clone)]
pub struct Run {
    /// Title for legends, tabs and reports.
    pub title: String,
    /// The record: typed channels (stations, then TMDs, for simulations), labels.
    pub record: Record,
    /// The simulation, for simulated runs.
    pub simulation: Option<Simulation>,
    /// Identification settings of this run.
    pub identify: RunIdentify,
    /// The model's frozen-time trace of the crossing (simulated runs with a TMD hypothesis).
    pub trace: Option<Trace>,
    /// Spectra of every channel, after an analysis.
    pub analysis: Option<Vec<ChannelAnalysis>>,
    /// The identification, after one.
    pub identification: Option<RecordResult>,
    /// The operational modal analysis, after a `modes` stage.
    pub modes: Option<spanlab_modal::ModalResult>,
    /// The TMD decision, after an identification: the blind decision on the structure's
    /// modes, or with `--trace` on a measured record the configured TMD's model updating.
    pub tmd: Option<spanlab_identify::TmdDecision>,
    /// The structure channels' modes the blind decision used (None: none was possible).
    pub decision_modes: Option<spanlab_modal::ModalResult>,
    /// Whether `tmd` is the record's decision (`identification.tmd_present`, `score`).
    pub tmd_decides: bool,
}

impl Run {
    /// The analyses of the structure channels, in the record's order (None before
    /// [`crate::analysis::analyse`]).
    pub fn structure_analyses(&self) -> Option<Vec<&ChannelAnalysis>> {
        let an = self.analysis.as_deref()?;
        Some(
            self.record
                .channels
                .iter()
                .zip(an)
                .filter(|(c, _)| c.on_structure())
                .map(|(_, a)| a)
                .collect(),
        )
    }

    /// The run's id (its record's).
    pub fn id(&self) -> &str {
        &self.record.id
    }

    /// The spectra, or an error asking for an analysis first.
    pub fn analysis(&self) -> Result<&[ChannelAnalysis]> {
        self.analysis.as_deref().ok_or_else(|| {
            invalid(format!(
                "run `{}` has no spectra: add an analyze stage before this one",
                self.id()
            ))
        })
    }

    /// The analysed channel `name`.
    pub fn channel(&self, name: &str) -> Result<&ChannelAnalysis> {
        self.analysis()?
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| {
                invalid(format!(
                    "run `{}` has no channel `{name}` (it has {})",
                    self.id(),
                    self.record
                        .channels
                        .iter()
                        .map(|c| c.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })
    }

    /// The names of the channels on the structure (identification uses these).
    pub fn structure_channels(&self) -> Vec<&str> {
        self.record
            .structure_channels()
            .map(|c| c.name.as_str())
            .collect()
    }

    /// The run's summary for `summary.json`.
    pub fn summary_json(&self) -> Value {
        let acc: Vec<Value> = self
            .record
            .channels
            .iter()
            .map(|c| {
                json!({
                    "channel": c.name,
                    "max_abs_acc_m_per_s2": max_abs(&c.samples),
                    "sum_sq_acc_m2_per_s4": sum_sq(&c.samples),
                })
            })
            .collect();
        let id = self.identification.as_ref().map(|i| {
            json!({
                "tmd_present": i.tmd_present,
                "score": i.score,
                "channels": i.channels.iter().map(|c| json!({
                    "name": c.name,
                    "score": c.split.score,
                    "f_low_hz": c.split.f_low_hz,
                    "f_high_hz": c.split.f_high_hz,
                    "f_tmd_est_hz": c.split.f_tmd_est_hz,
                    "mass_ratio_est": c.split.mass_ratio_est,
                })).collect::<Vec<_>>(),
            })
        });
        let tmd = self
            .simulation
            .as_ref()
            .and_then(|s| s.response.tmds.first())
            .map(|t| {
                json!({
                    "name": t.name,
                    "energy_flow_end_j": t.energy_flow_j.last(),
                    "dissipated_energy_j": t.dissipated_energy_j.last(),
                    "max_abs_contact_force_n": max_abs(&t.contact_force_n),
                })
            });
        let scenario = self.simulation.as_ref().map(|s| {
            let s = &s.scenario;
            json!({
                "mass_kg": s.moving_mass.mass_kg,
                "speed_m_per_s": s.moving_mass.speed_m_per_s,
                "tmds": s.tmds.iter().map(|t| json!({
                    "position_m": t.position_m,
                    "mass_kg": t.mass_kg,
                    "frequency_hz": t.tuned_frequency_hz(),
                    "damping_ratio": t.damping_ratio,
                })).collect::<Vec<_>>(),
            })
        });
        json!({
            "id": self.id(),
            "title": self.title,
            "fs_hz": self.record.fs_hz,
            "samples": self.record.samples(),
            "scenario": scenario,
            "channels": acc,
            "identification": id,
            "tmd": tmd,
            "modes": self.modes.as_ref().map(|m| crate::modes::result_json(&self.record, m, None)),
        })
    }
}
