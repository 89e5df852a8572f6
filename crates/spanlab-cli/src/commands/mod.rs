//! What each command does, apart from its clap grammar.

pub mod analyze;
pub mod dataset;
pub mod design;
pub mod eigen;
pub mod features;
pub mod inputs;
pub mod pipeline;
pub mod record;
pub mod simulate;
pub mod sweep;
pub mod validate;

use crate::config::WorkspaceConfig;
use crate::output::Log;

/// What every command receives.
pub struct Context {
    /// The loaded, validated configuration.
    pub cfg: WorkspaceConfig,
    /// `--json` was given.
    pub json: bool,
    /// stderr logger.
    pub log: Log,
}

/// Prints a JSON value on stdout.
pub fn print_json(v: &serde_json::Value) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}
