//! `spanlab features`: the feature table of records or data sets.

use anyhow::{Result, anyhow};
use spanlab_data::features::{ChannelInput, FeatureRow, channel_features, windowed_features};
use spanlab_data::table::{feature_frame, write_table};
use spanlab_identify::IdentifyConfig;

use super::Context;
use super::inputs::{Input, identify_config, load};
use crate::args::FeaturesArgs;

/// Feature rows of loaded inputs: one per (record, channel), plus windows when asked.
pub fn rows(
    inputs: &[Input],
    cfg: &IdentifyConfig,
    window_s: Option<f64>,
) -> Result<Vec<FeatureRow>> {
    let mut rows = Vec::new();
    for inp in inputs {
        for (name, x) in &inp.channels {
            let ci = ChannelInput {
                record: &inp.id,
                channel: name,
                station_m: None,
                samples: x,
                fs_hz: inp.fs_hz,
            };
            rows.push(channel_features(ci, &inp.labels, cfg)?);
            if let Some(w) = window_s {
                rows.extend(windowed_features(ci, &inp.labels, cfg, w)?);
            }
        }
    }
    Ok(rows)
}

/// Writes the rows as the table at `out`.
pub fn write(rows: &[FeatureRow], out: &std::path::Path) -> Result<()> {
    let mut df = feature_frame(rows).map_err(|e| anyhow!("building the feature table: {e}"))?;
    write_table(&mut df, out)?;
    Ok(())
}

/// Runs the command.
pub fn run(ctx: &Context, a: &FeaturesArgs) -> Result<()> {
    let cfg = identify_config(ctx, &a.input)?;
    let inputs = load(ctx, &a.input)?;
    let rows = rows(&inputs, &cfg, a.window_s)?;
    write(&rows, &a.out)?;
    ctx.log
        .info(format!("wrote {} rows to {}", rows.len(), a.out.display()));
    if ctx.json {
        super::print_json(
            &serde_json::json!({"out": a.out, "rows": rows.len(), "columns": spanlab_data::features::COLUMNS.as_slice()}),
        )?;
    }
    Ok(())
}
