//! `spanlab simulate`: one crossing, written as CSV acceleration channels.

use anyhow::Result;
use serde_json::json;
use spanlab_model::{DesignMethod, Scenario, SolverKind, simulate};

use super::{Context, print_json};
use crate::args::{SimulateArgs, SolverChoice, TmdChoice};
use crate::output::write_atomic;

/// The scenario with the TMD choice applied.
pub fn scenario_for(ctx: &Context, tmd: TmdChoice) -> Result<Scenario> {
    let mut s = ctx.cfg.scenario();
    match tmd {
        TmdChoice::Configured => {}
        TmdChoice::None => s.tmds.clear(),
        TmdChoice::DenHartog => {
            let beam_mass = s.beam.density_kg_per_m3 * s.beam.area_m2 * s.beam.length_m;
            let f1 = spanlab_model::frozen_modes(&s, None, false)?.frequencies_hz[0];
            for t in &mut s.tmds {
                let (fr, xi) = DesignMethod::DenHartogPaper.ratios(t.mass_kg / beam_mass, 0.0);
                t.frequency_hz = Some(fr * f1);
                t.stiffness_n_per_m = None;
                t.damping_ratio = xi;
            }
        }
    }
    Ok(s)
}

/// Runs the command.
pub fn run(ctx: &Context, a: &SimulateArgs) -> Result<()> {
    let s = scenario_for(ctx, a.tmd)?;
    let mut opts = ctx.cfg.solver.clone();
    if let Some(c) = a.solver {
        opts.method = match c {
            SolverChoice::Default => SolverKind::Default,
            SolverChoice::Zoh => SolverKind::Zoh,
            SolverChoice::Paper => SolverKind::Paper,
        };
    }
    let t0 = std::time::Instant::now();
    let r = simulate(&s, &opts)?;
    ctx.log.info(format!(
        "simulated {:.2} s ({} samples) with the {:?} solver in {:.1} ms",
        r.time_s.last().copied().unwrap_or(0.0),
        r.time_s.len(),
        opts.method,
        t0.elapsed().as_secs_f64() * 1e3
    ));
    let channels = r.acceleration_channels();
    if let Some(out) = &a.out {
        write_csv(out, &r, &channels)?;
        ctx.log.info(format!("wrote {}", out.display()));
    }
    let sinks = super::record::sinks(&a.recording);
    let recorded = if sinks.is_empty() {
        None
    } else {
        let analysed = super::record::analyse_simulation(ctx, &s, &r)?;
        let tmd = match a.tmd {
            TmdChoice::Configured if s.tmds.is_empty() => "no TMD",
            TmdChoice::Configured => "as-built TMD",
            TmdChoice::None => "no TMD",
            TmdChoice::DenHartog => "Den Hartog TMD",
        };
        let title = format!(
            "{} kg at {} m/s, {tmd}",
            s.moving_mass.mass_kg, s.moving_mass.speed_m_per_s
        );
        super::record::record(ctx, &sinks, &format!("simulate: {title}"), |rec| {
            let d = super::record::simulation_run_data(
                ctx,
                String::new(),
                title.clone(),
                &s,
                &r,
                &analysed,
            );
            let (layout, _) = spanlab_rerun::log_run(rec, &d)?;
            Ok(spanlab_rerun::Layout::Runs(vec![layout]))
        })?
    };
    let outcome = report(ctx, a, &s, &r, &opts, &recorded);
    outcome.and(super::record::check_streamed(&recorded))
}

/// Writes the channels as CSV through a temporary.
fn write_csv(
    out: &std::path::Path,
    r: &spanlab_model::Response,
    channels: &[(String, &[f64])],
) -> Result<()> {
    write_atomic(out, |w| {
        write!(w, "time_s")?;
        for (name, _) in channels {
            write!(w, ",{name}")?;
        }
        writeln!(w)?;
        for (k, t) in r.time_s.iter().enumerate() {
            write!(w, "{t}")?;
            for (_, data) in channels {
                write!(w, ",{}", data[k])?;
            }
            writeln!(w)?;
        }
        Ok(())
    })
}

/// Prints the summary (a table, or JSON with --json).
fn report(
    ctx: &Context,
    a: &SimulateArgs,
    s: &Scenario,
    r: &spanlab_model::Response,
    opts: &spanlab_model::SolverOptions,
    recorded: &Option<spanlab_rerun::Finished>,
) -> Result<()> {
    if ctx.json {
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
                    "max_abs_acc_m_per_s2": a.iter().fold(0.0f64, |m, x| m.max(x.abs())),
                    "sum_sq_acc_m2_per_s4": a.iter().map(|x| x * x).sum::<f64>(),
                    "max_abs_contact_force_n": t.contact_force_n.iter().fold(0.0f64, |m, x| m.max(x.abs())),
                    "energy_flow_end_j": t.energy_flow_j.last(),
                    "dissipated_energy_j": t.dissipated_energy_j.last(),
                })
            })
            .collect();
        return print_json(&json!({
            "out": a.out,
            "recording": super::record::finished_json(recorded),
            "solver": opts.method,
            "samples": r.time_s.len(),
            "dt_s": s.time.dt_s,
            "crossing_time_s": r.crossing_time_s,
            "stations": stations,
            "tmds": tmds,
        }));
    }
    println!(
        "{:<10} {:>10} {:>16} {:>16}",
        "channel", "x [m]", "max|a| [m/s2]", "sum a^2"
    );
    for st in &r.stations {
        println!(
            "{:<10} {:>10.3} {:>16.5e} {:>16.5e}",
            st.name,
            st.position_m,
            st.max_abs_acceleration(),
            st.energy_metric()
        );
    }
    for t in &r.tmds {
        let a = &t.total_acceleration_m_per_s2;
        println!(
            "{:<10} {:>10.3} {:>16.5e} {:>16.5e}",
            t.name,
            t.position_m,
            a.iter().fold(0.0f64, |m, x| m.max(x.abs())),
            a.iter().map(|x| x * x).sum::<f64>()
        );
    }
    Ok(())
}
