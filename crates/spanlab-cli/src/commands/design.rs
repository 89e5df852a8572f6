//! `spanlab design`: the paper's Table 1 rules for the configured beam and TMD mass (Table 3).

use anyhow::{Result, bail};
use serde_json::json;
use spanlab_model::{DesignMethod, design_table, frozen_modes};

use super::{Context, print_json};

/// Inputs of the design rules for the configured scenario: (μ = m/(ρAL), modal μ_m = m φ₁(x)²,
/// f₁ in Hz, ξ₁, m in kg) for the first TMD.
pub fn design_inputs(ctx: &Context) -> Result<(f64, f64, f64, f64, f64)> {
    let s = ctx.cfg.scenario();
    let Some(tmd) = s.tmds.first() else {
        bail!("the configuration has no [[tmds]] entry: the design rules need a TMD mass");
    };
    let beam_mass = s.beam.density_kg_per_m3 * s.beam.area_m2 * s.beam.length_m;
    let bare = frozen_modes(&s, None, false)?;
    let f1 = bare.frequencies_hz[0];
    let phi1 =
        (2.0 / beam_mass).sqrt() * (std::f64::consts::PI * tmd.position_m / s.beam.length_m).sin();
    Ok((
        tmd.mass_kg / beam_mass,
        tmd.mass_kg * phi1 * phi1,
        f1,
        s.beam.damping_ratios[0],
        tmd.mass_kg,
    ))
}

/// Runs the command.
pub fn run(ctx: &Context) -> Result<()> {
    let (mu, mu_modal, f1, xi1, m) = design_inputs(ctx)?;
    let rows = design_table(mu, f1, xi1, m);
    if ctx.json {
        return print_json(&json!({
            "mass_ratio": mu,
            "modal_mass_ratio": mu_modal,
            "primary_frequency_hz": f1,
            "primary_damping_ratio": xi1,
            "tmd_mass_kg": m,
            "reproduces_paper_table3": DesignMethod::DenHartogPaper,
            "rows": rows,
        }));
    }
    println!(
        "TMD design for m = {m} kg, mu = m/(rho A L) = {mu:.4} (modal {mu_modal:.4}), f1 = {f1:.3} Hz, xi1 = {xi1}"
    );
    println!(
        "{:<22} {:>10} {:>10} {:>12}",
        "method", "f [Hz]", "xi", "k [kN/m]"
    );
    for r in rows {
        let name = serde_json::to_value(r.method)?;
        println!(
            "{:<22} {:>10.3} {:>10.4} {:>12.2}",
            name.as_str().unwrap_or("?"),
            r.frequency_hz,
            r.damping_ratio,
            r.stiffness_n_per_m / 1e3
        );
    }
    println!(
        "den-hartog-paper (the paper's printed form) reproduces its Table 3: 7.90 Hz, 0.2692, 68.53 kN/m"
    );
    Ok(())
}
