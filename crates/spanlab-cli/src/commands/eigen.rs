//! `spanlab eigen`: frozen-time frequencies and damping with and without the TMDs.

use anyhow::Result;
use serde_json::json;
use spanlab_model::frozen_modes;

use super::{Context, print_json};
use crate::args::EigenArgs;

/// Runs the command.
pub fn run(ctx: &Context, a: &EigenArgs) -> Result<()> {
    let s = ctx.cfg.scenario();
    let without = frozen_modes(&s, a.mass_at_m, false)?;
    let with = frozen_modes(&s, a.mass_at_m, true)?;
    if ctx.json {
        return print_json(&json!({
            "mass_at_m": a.mass_at_m,
            "without_tmd": without,
            "with_tmd": with,
        }));
    }
    match a.mass_at_m {
        Some(x) => println!(
            "frozen system with the {} kg mass at x = {x} m",
            s.moving_mass.mass_kg
        ),
        None => println!("frozen system without the moving mass"),
    }
    for (label, m) in [("without TMD", &without), ("with TMD", &with)] {
        println!("{label}:");
        for (f, z) in m.frequencies_hz.iter().zip(&m.damping_ratios) {
            println!("  {f:>9.3} Hz   xi = {z:.5}");
        }
    }
    Ok(())
}
