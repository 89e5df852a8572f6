//! `spanlab validate`: the model's closed-form and cross-method checks as a table.

use anyhow::{Result, bail};
use indicatif::ProgressBar;

use super::{Context, print_json};
use crate::args::ValidateArgs;
use crate::output::{Verbosity, write_atomic};

/// Runs the command.
pub fn run(ctx: &Context, a: &ValidateArgs) -> Result<()> {
    let spinner = if ctx.log.0 == Verbosity::Quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new_spinner()
    };
    spinner.set_message("running the closed-form checks");
    spinner.enable_steady_tick(std::time::Duration::from_millis(120));
    let checks = spanlab_model::validation::all_checks();
    spinner.finish_and_clear();
    let checks = checks?;
    let failed = checks.iter().filter(|c| !c.pass).count();
    if let Some(out) = &a.out {
        let text = serde_json::to_string_pretty(&checks)?;
        write_atomic(out, |w| Ok(writeln!(w, "{text}")?))?;
        ctx.log.info(format!("wrote {}", out.display()));
    }
    if ctx.json {
        print_json(&serde_json::json!({ "checks": checks, "failed": failed }))?;
    } else {
        println!(
            "{:<42} {:>13} {:>13} {:>10} {:<6} {:<5} reference",
            "check", "expected", "obtained", "tolerance", "unit", "pass"
        );
        for c in &checks {
            println!(
                "{:<42} {:>13.6e} {:>13.6e} {:>10.1e} {:<6} {:<5} {}",
                c.name,
                c.expected,
                c.obtained,
                c.tolerance,
                c.unit,
                if c.pass { "pass" } else { "FAIL" },
                c.reference
            );
        }
        println!(
            "{} checks, {} passed, {failed} failed",
            checks.len(),
            checks.len() - failed
        );
    }
    if failed > 0 {
        bail!("{failed} of {} checks failed", checks.len());
    }
    Ok(())
}
