//! Simulating the configured crossing: the scenario a request asks for, its response, the
//! run that carries it, and its CSV file.

use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use spanlab_data::Record;
use spanlab_data::table::FileFormat;
use spanlab_identify::Trace;
use spanlab_model::{Labels, Scenario, SolverKind, SolverOptions, den_hartog_retune};

use crate::config::WorkspaceConfig;
use crate::error::Result;
use crate::run::{Run, RunIdentify, Simulation};

/// Which TMDs a simulation carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TmdChoice {
    /// The TMDs of the configuration.
    #[default]
    Configured,
    /// A bare span.
    None,
    /// The configured TMDs' masses and positions, tuned by Den Hartog as in the paper's
    /// Table 3.
    DenHartog,
}

/// What to simulate.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimulateRequest {
    /// TMDs.
    pub tmd: TmdChoice,
    /// Solver (None: the configuration's `solver.method`).
    pub solver: Option<SolverKind>,
}

/// The scenario of the configuration with the TMD choice applied.
pub fn scenario_for(cfg: &WorkspaceConfig, tmd: TmdChoice) -> Result<Scenario> {
    let s = cfg.scenario.clone();
    Ok(match tmd {
        TmdChoice::Configured => s,
        TmdChoice::None => Scenario {
            tmds: Vec::new(),
            ..s
        },
        TmdChoice::DenHartog => den_hartog_retune(&s)?,
    })
}

/// The solver options of a request.
pub fn solver_options(cfg: &WorkspaceConfig, req: &SimulateRequest) -> SolverOptions {
    let mut opts = cfg.solver.clone();
    if let Some(m) = req.solver {
        opts.method = m;
    }
    opts
}

/// Simulates the request's scenario.
pub fn simulate(cfg: &WorkspaceConfig, req: &SimulateRequest) -> Result<Simulation> {
    let scenario = scenario_for(cfg, req.tmd)?;
    let response = spanlab_model::simulate(&scenario, &solver_options(cfg, req))?;
    Ok(Simulation { scenario, response })
}

/// What excites a scenario, for titles: the crossing, ambient forces, blows, on the beam or a
/// modal structure.
pub fn excitation_title(s: &Scenario) -> String {
    let mut parts = Vec::new();
    if s.crossing() {
        parts.push(format!(
            "{} kg at {} m/s",
            s.moving_mass.mass_kg, s.moving_mass.speed_m_per_s
        ));
    }
    if s.ambient.is_on() {
        parts.push(format!("ambient, {:.0} s", s.time.duration_s));
    }
    if !s.impulses.is_empty() {
        parts.push(format!(
            "{} blow{}",
            s.impulses.len(),
            if s.impulses.len() == 1 { "" } else { "s" }
        ));
    }
    if parts.is_empty() {
        parts.push("free".into());
    }
    if s.is_modal() {
        parts.push(format!("{} modes", s.structure.modes.len()));
    }
    parts.join(", ")
}

/// A legend for a simulation's TMD choice: `no TMD`, `as-built TMD`, `Den Hartog TMD`.
pub fn tmd_title(s: &Scenario, tmd: TmdChoice) -> &'static str {
    match tmd {
        TmdChoice::Configured if s.tmds.is_empty() => "no TMD",
        TmdChoice::Configured => "as-built TMD",
        TmdChoice::None => "no TMD",
        TmdChoice::DenHartog => "Den Hartog TMD",
    }
}

/// The model's frozen-time trace for a simulated crossing, as the trace test and the
/// recordings use it: this crossing on the bare span and with the run's TMDs, or, for a run
/// without any, with the configured TMDs (the hypothesis the record is tested against).
pub fn crossing_trace(cfg: &WorkspaceConfig, s: &Scenario) -> Result<Trace> {
    let hypothesis = if s.tmds.is_empty() && !cfg.scenario.tmds.is_empty() {
        Scenario {
            tmds: cfg.scenario.tmds.clone(),
            ..s.clone()
        }
    } else {
        s.clone()
    };
    Ok(Trace::from_scenario(&hypothesis, 0.25)?)
}

/// A simulation's channels as a record `id`, at the simulation's rate, with its labels.
fn simulated_record(id: &str, sim: &Simulation) -> Record {
    let mut record = Record::new(id, 1.0 / sim.scenario.time.dt_s, sim.response.channels());
    record.labels = Labels::of(&sim.scenario);
    record
}

/// A simulation as a run with id `id`: its channels (stations, then each TMD's total
/// acceleration, on the output grid), its labels and its trace.
pub fn simulated_run(
    cfg: &WorkspaceConfig,
    id: &str,
    title: String,
    sim: Simulation,
) -> Result<Run> {
    let record = simulated_record(id, &sim);
    let trace = Some(crossing_trace(cfg, &sim.scenario)?);
    Ok(Run {
        title,
        record,
        identify: RunIdentify {
            f0_hz: cfg.f0_hz()?,
            tail_s: cfg.identify.tail_s,
            prior: cfg.f0_prior(),
            f0_from_record: false,
        },
        trace,
        simulation: Some(sim),
        analysis: None,
        identification: None,
        modes: None,
        tmd: None,
        decision_modes: None,
        tmd_decides: false,
    })
}

/// Writes a simulation's channels as CSV: `time_s`, then `acc_<name>_m_per_s2` per channel.
pub fn write_csv(path: &Path, sim: &Simulation) -> Result<()> {
    spanlab_data::write_channels_csv(path, &sim.response.time_s, &sim.response.channels())?;
    Ok(())
}

/// Writes the simulated record as `--out` names it: CSV (`.csv`: names only, so a TMD
/// mass's channel reads back as measured), or spanlab's Parquet record (`.parquet`: the
/// channels' kinds and positions and the labels kept). Another name is refused before any
/// work ([`check_record_path`]).
pub fn write_record_file(path: &Path, sim: &Simulation) -> Result<()> {
    if FileFormat::of(path) == Some(FileFormat::Parquet) {
        spanlab_data::write_record(&simulated_record("simulated", sim), path)?;
        Ok(())
    } else {
        write_csv(path, sim)
    }
}

/// Checks that a simulated record's path names a format spanlab writes it in (`.csv` or
/// `.parquet`), before the simulation runs.
pub fn check_record_path(path: &Path) -> Result<()> {
    match FileFormat::of(path) {
        Some(_) => Ok(()),
        None => Err(crate::error::invalid(format!(
            "{}: --out writes the record as CSV or Parquet: name it FILE.csv or FILE.parquet",
            path.display()
        ))),
    }
}

/// The `simulate --json` summary.
pub fn summary_json(
    sim: &Simulation,
    opts: &SolverOptions,
    out: Option<&Path>,
    recording: Value,
) -> Value {
    let (s, r) = (&sim.scenario, &sim.response);
    use spanlab_signal::energy::{max_abs, sum_sq};
    let stations: Vec<_> = r
        .stations
        .iter()
        .map(|st| {
            json!({
                "name": st.name,
                "position_m": st.position_m,
                "max_abs_acc_m_per_s2": st.max_abs_acceleration(),
                "sum_sq_acc_m2_per_s4": st.energy_metric(),
            })
        })
        .collect();
    let tmds: Vec<_> = r
        .tmds
        .iter()
        .map(|t| {
            let a = &t.total_acceleration_m_per_s2;
            json!({
                "name": t.name,
                "position_m": t.position_m,
                "max_abs_acc_m_per_s2": max_abs(a),
                "sum_sq_acc_m2_per_s4": sum_sq(a),
                "max_abs_contact_force_n": max_abs(&t.contact_force_n),
                "energy_flow_end_j": t.energy_flow_j.last(),
                "dissipated_energy_j": t.dissipated_energy_j.last(),
            })
        })
        .collect();
    json!({
        "out": out,
        "recording": recording,
        "solver": opts.method,
        "samples": r.time_s.len(),
        "dt_s": s.time.dt_s,
        "crossing_time_s": r.crossing_time_s,
        "stations": stations,
        "tmds": tmds,
    })
}

/// What `simulate` did.
pub struct SimulateReport {
    /// The simulation.
    pub simulation: Simulation,
    /// The solver options used.
    pub options: SolverOptions,
    /// The recording, if one was asked for.
    pub recorded: Option<spanlab_rerun::Finished>,
}

/// `simulate`: one crossing, its CSV (when `out` is given) and its recording (when asked
/// for: the scene, the channels' spectra and the identification on the beam stations).
pub fn simulate_command(
    cfg: &WorkspaceConfig,
    req: &SimulateRequest,
    out: Option<&Path>,
    recording: &crate::recording::RecordingRequest,
    log: crate::log::Log,
) -> Result<SimulateReport> {
    let options = solver_options(cfg, req);
    spanlab_io::check_outputs(&[("--out", out), ("--rrd", recording.rrd.as_deref())], &[])?;
    if let Some(out) = out {
        check_record_path(out)?;
    }
    let t0 = std::time::Instant::now();
    let simulation = simulate(cfg, req)?;
    let r = &simulation.response;
    log.info(format!(
        "simulated {:.2} s ({} samples) with the {:?} solver in {:.1} ms",
        r.time_s.last().copied().unwrap_or(0.0),
        r.time_s.len(),
        options.method,
        t0.elapsed().as_secs_f64() * 1e3
    ));
    if let Some(out) = out {
        write_record_file(out, &simulation)?;
        log.info(format!("wrote {}", out.display()));
    }
    if recording.is_empty() {
        return Ok(SimulateReport {
            simulation,
            options,
            recorded: None,
        });
    }
    let s = &simulation.scenario;
    let title = format!("{}, {}", excitation_title(s), tmd_title(s, req.tmd));
    let mut run = simulated_run(cfg, "", title.clone(), simulation)?;
    crate::analysis::analyse(cfg, &mut run)?;
    crate::analysis::identify(cfg, &mut run, false)?;
    let recorded = crate::recording::log_runs(
        cfg,
        log,
        recording,
        &format!("simulate: {title}"),
        "",
        &[&run],
    )?;
    let simulation = run
        .simulation
        .take()
        .ok_or_else(|| crate::error::invalid("the simulated run lost its simulation"))?;
    Ok(SimulateReport {
        simulation,
        options,
        recorded,
    })
}
