//! The report stage's comparison tables: spanlab's results beside the paper's statements,
//! or a modal summary of measured records.

use serde_json::{Value, json};
use spanlab_model::validation::rel_acc_diff;
use spanlab_model::{Scenario, SolverKind, SolverOptions, simulate};

use super::spec::{Claims, ReportStage};
use crate::config::WorkspaceConfig;
use crate::error::{Result, invalid};
use crate::run::Run;

fn role<'a>(runs: &'a [Run], st: &ReportStage, key: &str) -> Result<&'a Run> {
    let id = st.roles.get(key).ok_or_else(|| {
        invalid(format!(
            "report stage: roles.{key} is missing: name the run that plays it"
        ))
    })?;
    runs.iter()
        .find(|r| r.id() == id)
        .ok_or_else(|| invalid(format!("report stage: roles.{key} = `{id}` is not a run")))
}

/// Largest PSD value (and its frequency) of a run's channel within [lo, hi] Hz.
fn psd_peak(r: &Run, channel: &str, lo: f64, hi: f64) -> Result<(f64, f64)> {
    let c = r.channel(channel)?;
    Ok(c.psd
        .freqs_hz
        .iter()
        .zip(&c.psd.values)
        .filter(|(f, _)| **f >= lo && **f <= hi)
        .fold(
            (f64::NAN, 0.0),
            |m, (f, v)| if *v > m.1 { (*f, *v) } else { m },
        ))
}

fn row(claim: &str, paper: &str, spanlab: String, verdict: &str) -> Value {
    json!({"claim": claim, "paper": paper, "spanlab": spanlab, "agrees": verdict})
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// The simulated scenario of a run playing a role.
fn simulated<'a>(r: &'a Run, role: &str) -> Result<&'a Scenario> {
    r.simulation
        .as_ref()
        .map(|s| &s.scenario)
        .ok_or_else(|| invalid(format!("report stage: {role} must be simulated")))
}

/// Row 1: the split of the fundamental, in the PSD and in the frozen modes.
fn split_row(built: &Run, ch: &str) -> Result<Value> {
    let split = built
        .identification
        .as_ref()
        .and_then(|i| i.channels.iter().find(|c| c.name == ch))
        .map(|c| (c.split.f_low_hz, c.split.f_high_hz));
    let frozen = spanlab_model::frozen_modes(simulated(built, "as_built")?, None, true)?;
    let (lo, hi) = split.unwrap_or((None, None));
    let ok =
        matches!((lo, hi), (Some(a), Some(b)) if (a - 7.0).abs() < 1.0 && (b - 14.0).abs() < 1.5);
    Ok(row(
        "the TMD splits the 9.8 Hz fundamental",
        "into about 7 and 14 Hz",
        format!(
            "{} and {} Hz in the PSD at {ch} (frozen modes {:.2} and {:.2} Hz)",
            lo.map_or("–".into(), |v| format!("{v:.2}")),
            hi.map_or("–".into(), |v| format!("{v:.2}")),
            frozen.frequencies_hz.first().copied().unwrap_or(f64::NAN),
            frozen.frequencies_hz.get(1).copied().unwrap_or(f64::NAN)
        ),
        yes(ok),
    ))
}

/// Rows 2 to 4: no TMD, one peak at f_s; the optimal TMD flattens the first peak; the
/// second mode is untouched.
fn psd_rows(bare: &Run, built: &Run, dh: &Run, ch: &str) -> Result<Vec<Value>> {
    let f0 = bare.identify.f0_hz;
    let (fb, _) = psd_peak(bare, ch, 0.5 * f0, 2.2 * f0)?;
    let bare_split = bare.identification.as_ref().is_some_and(|i| i.tmd_present);
    let level = |r: &Run| psd_peak(r, ch, 0.5 * f0, 2.2 * f0).map(|p| spanlab_signal::to_db(p.1));
    let (lb, la, ld) = (level(bare)?, level(built)?, level(dh)?);
    let (f2b, _) = psd_peak(bare, ch, 30.0, 48.0)?;
    let (f2a, _) = psd_peak(built, ch, 30.0, 48.0)?;
    Ok(vec![
        row(
            "without a TMD the fundamental stays",
            "one peak near 9.8 Hz",
            format!(
                "PSD peak at {fb:.2} Hz; split detected: {}",
                yes(bare_split)
            ),
            yes((fb - f0).abs() < 0.6 && !bare_split),
        ),
        row(
            "an optimal (Den Hartog) TMD makes the first peak vanish",
            "no distinct first-mode peak left",
            format!(
                "largest first-mode PSD peak {:+.1} dB as built, {:+.1} dB Den Hartog, vs no TMD",
                la - lb,
                ld - lb
            ),
            yes(ld < la && ld < lb - 6.0),
        ),
        row(
            "the 39 Hz mode is untouched by the TMD",
            "39 Hz with and without",
            format!("{f2b:.2} Hz without, {f2a:.2} Hz with the TMD"),
            yes((f2a - f2b).abs() < 0.5),
        ),
    ])
}

/// Row 5: energy absorbed by the TMD, the optimal one more.
fn energy_row(built: &Run, dh: &Run) -> Value {
    let absorbed = |r: &Run| {
        r.simulation
            .as_ref()
            .and_then(|s| s.response.tmds.first())
            .and_then(|t| t.energy_flow_j.last())
            .map(|e| -e)
            .unwrap_or(f64::NAN)
    };
    let (ea, ed) = (absorbed(built), absorbed(dh));
    row(
        "the TMD absorbs energy; the optimal one more",
        "energy flow into the TMD",
        format!(
            "absorbed over the record: {:.2} µJ as built, {:.2} µJ Den Hartog",
            1e6 * ea,
            1e6 * ed
        ),
        yes(ea > 0.0 && ed > ea),
    )
}

/// Row 6: the paper's frozen-step scheme against the converged solution, at three steps.
fn scheme_row(cfg: &WorkspaceConfig, s: &Scenario) -> Result<Value> {
    let err_at = |factor: f64| -> Result<f64> {
        let mut fine = s.clone();
        fine.time.dt_s = s.time.dt_s / factor;
        let z = simulate(
            &fine,
            &SolverOptions {
                method: SolverKind::Zoh,
                ..cfg.solver.clone()
            },
        )?;
        let c = simulate(&fine, &SolverOptions::with_substeps(4))?;
        Ok(rel_acc_diff(&c, &z))
    };
    let (e1, e2, e4) = (err_at(1.0)?, err_at(2.0)?, err_at(4.0)?);
    let rate = 1.0 / s.time.dt_s;
    let step = if (rate - rate.round()).abs() < 1e-9 {
        format!("1/{} s", rate.round())
    } else {
        format!("{} s", s.time.dt_s)
    };
    Ok(row(
        &format!("the paper's frozen-time scheme (Algorithm A1) at dt = {step}"),
        "used as the solution",
        format!(
            "accelerations {:.0} % of their peak off the converged solution; halving dt divides the error by {:.2}, then {:.2}: first order",
            100.0 * e1,
            e1 / e2,
            e2 / e4
        ),
        "finding",
    ))
}

/// The paper's statements measured on the runs playing `bare`, `as_built` and `den_hartog`.
fn paper(cfg: &WorkspaceConfig, runs: &[Run], st: &ReportStage) -> Result<Value> {
    let bare = role(runs, st, "bare")?;
    let built = role(runs, st, "as_built")?;
    let dh = role(runs, st, "den_hartog")?;
    let ch = bare
        .structure_channels()
        .first()
        .map(|c| c.to_string())
        .ok_or_else(|| {
            invalid(format!(
                "report stage: run `{}` has no beam channel",
                bare.id()
            ))
        })?;
    let mut rows = vec![split_row(built, &ch)?];
    rows.extend(psd_rows(bare, built, dh, &ch)?);
    rows.push(energy_row(built, dh));
    rows.push(scheme_row(cfg, simulated(built, "as_built")?)?);
    Ok(Value::Array(rows))
}

/// Fundamental, free-decay damping and ridges of each measured channel; then the modes of
/// the runs a `modes` stage analysed (frequency, damping, MPC, shape).
fn modal(runs: &[Run]) -> Result<Value> {
    let mut rows = Vec::new();
    for r in runs {
        for c in r.analysis.as_deref().unwrap_or(&[]) {
            let (f1, decay) = (c.fundamental.frequency_hz, c.fundamental.free_decay);
            rows.push(json!({
                "run": r.id(),
                "channel": c.name,
                "fs_hz": c.fs_hz,
                "fundamental_hz": f1,
                "damping_ratio": decay.as_ref().map(|d| d.damping_ratio),
                "fit_r2": decay.as_ref().map(|d| d.r_squared),
                "ridges": c.ridges().iter().map(|rg| {
                    let (lo, hi) = rg.freq_range_hz();
                    json!({"start_s": rg.start_s(), "end_s": rg.end_s(), "f_min_hz": lo, "f_max_hz": hi})
                }).collect::<Vec<_>>(),
            }));
        }
        for (k, m) in r.modes.iter().flat_map(|res| res.modes.iter()).enumerate() {
            rows.push(json!({
                "run": r.id(),
                "mode": k + 1,
                "frequency_hz": m.frequency_hz,
                "damping_ratio": m.damping_ratio,
                "mpc": m.mpc,
                "shape": m.shape,
            }));
        }
    }
    Ok(Value::Array(rows))
}

/// The report's table.
pub fn table(cfg: &WorkspaceConfig, runs: &[Run], st: &ReportStage) -> Result<Value> {
    match st.claims {
        Claims::Paper => paper(cfg, runs, st),
        Claims::Modal => modal(runs),
        Claims::None => Ok(Value::Array(Vec::new())),
    }
}
