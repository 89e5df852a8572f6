//! Prints the solver-accuracy and mode-convergence tables quoted in the README:
//! `cargo run --release -p spanlab-model --example solver_report`.

use spanlab_model::{Response, Scenario, SolverKind, SolverOptions, simulate};

fn peak(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn rel(a: &Response, b: &Response) -> f64 {
    a.stations
        .iter()
        .zip(&b.stations)
        .map(|(p, q)| {
            let d = p
                .acceleration_m_per_s2
                .iter()
                .zip(&q.acceleration_m_per_s2)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            d / peak(&q.acceleration_m_per_s2)
        })
        .fold(0.0, f64::max)
}

fn main() -> Result<(), spanlab_model::ModelError> {
    let mut s = Scenario::default();
    s.time.free_vibration_s = 1.5;
    let reference = simulate(&s, &SolverOptions::with_substeps(16))?;
    println!("| solver | max |Δa| / peak vs converged (16 substeps) | max|a| L1 [m/s²] | Σa² L1 |");
    println!("|---|---|---|---|");
    for (label, o) in [
        ("default, 1 substep", SolverOptions::with_substeps(1)),
        ("default (auto, 2 substeps)", SolverOptions::default()),
        ("default, 4 substeps", SolverOptions::with_substeps(4)),
        (
            "zoh (paper's scheme, exact)",
            SolverOptions::with_method(SolverKind::Zoh),
        ),
        (
            "paper (Talbot, 20 nodes)",
            SolverOptions::with_method(SolverKind::Paper),
        ),
    ] {
        let r = simulate(&s, &o)?;
        println!(
            "| {label} | {:.2e} | {:.5} | {:.5} |",
            rel(&r, &reference),
            r.stations[0].max_abs_acceleration(),
            r.stations[0].energy_metric()
        );
    }
    println!();
    println!("| modes N | f_N [Hz] | max|a| L1 | Σa² L1 | max|a| Q3 | Σa² Q3 | TMD max|a| |");
    println!("|---|---|---|---|---|---|---|");
    for n in [2usize, 4, 8] {
        let mut sn = s.clone();
        sn.beam.modes = n;
        let r = simulate(&sn, &SolverOptions::default())?;
        let fm = spanlab_model::frozen_modes(&sn, None, false)?;
        println!(
            "| {n} | {:.1} | {:.5} | {:.5} | {:.5} | {:.5} | {:.5} |",
            fm.frequencies_hz[n - 1],
            r.stations[0].max_abs_acceleration(),
            r.stations[0].energy_metric(),
            r.stations[1].max_abs_acceleration(),
            r.stations[1].energy_metric(),
            peak(&r.tmds[0].total_acceleration_m_per_s2)
        );
    }
    Ok(())
}
