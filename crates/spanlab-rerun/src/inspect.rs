//! Reading a recording back with rerun's own decoder: which entities it holds, with which
//! component types, how many rows, and the values of scalar series. Used by the tests and by
//! anyone who wants to check a recording without a viewer.

use std::collections::{BTreeMap, BTreeSet};
use std::io::BufReader;
use std::path::Path;

use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{Scalars, StoreKind};

use crate::RerunError;

/// One entity of a recording.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct EntitySummary {
    /// Component types logged (e.g. `rerun.components.Scalar`).
    pub component_types: BTreeSet<String>,
    /// Archetypes logged (e.g. `rerun.archetypes.Scalars`).
    pub archetypes: BTreeSet<String>,
    /// Rows on timelines.
    pub temporal_rows: usize,
    /// Static rows.
    pub static_rows: usize,
    /// Timelines the rows are indexed by.
    pub timelines: BTreeSet<String>,
}

/// What a recording file holds.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecordingSummary {
    /// Application ids of the recording stores.
    pub application_ids: BTreeSet<String>,
    /// Entities of the recording stores, by path (`/structure/beam/deflected`).
    pub entities: BTreeMap<String, EntitySummary>,
    /// Chunks in blueprint stores (the default layout).
    pub blueprint_chunks: usize,
    /// Blueprint activation commands.
    pub blueprint_activations: usize,
}

fn decode(path: &Path) -> Result<Vec<LogMsg>, RerunError> {
    let file = std::fs::File::open(path).map_err(|e| RerunError::File {
        path: path.to_path_buf(),
        reason: format!("cannot open: {e}"),
    })?;
    DecoderApp::decode_lazy(BufReader::new(file))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| RerunError::File {
            path: path.to_path_buf(),
            reason: format!("not a readable .rrd recording: {e}"),
        })
}

fn recording_chunks(msgs: &[LogMsg]) -> Result<Vec<Chunk>, RerunError> {
    msgs.iter()
        .filter_map(|m| match m {
            LogMsg::ArrowMsg(id, arrow) if id.kind() == StoreKind::Recording => Some(arrow),
            _ => None,
        })
        .map(|a| Chunk::from_arrow_msg(a).map_err(|e| RerunError::Decode(e.to_string())))
        .collect()
}

/// Decodes `path` and summarises it.
pub fn read_summary(path: &Path) -> Result<RecordingSummary, RerunError> {
    let msgs = decode(path)?;
    let mut out = RecordingSummary::default();
    for m in &msgs {
        match m {
            LogMsg::SetStoreInfo(info) if info.info.store_id.kind() == StoreKind::Recording => {
                out.application_ids
                    .insert(info.info.store_id.application_id().to_string());
            }
            LogMsg::ArrowMsg(id, _) if id.kind() == StoreKind::Blueprint => {
                out.blueprint_chunks += 1;
            }
            LogMsg::BlueprintActivationCommand(_) => out.blueprint_activations += 1,
            _ => {}
        }
    }
    for chunk in recording_chunks(&msgs)? {
        let e = out
            .entities
            .entry(chunk.entity_path().to_string())
            .or_default();
        for d in chunk.component_descriptors() {
            if let Some(t) = &d.component_type {
                e.component_types.insert(t.to_string());
            }
            if let Some(a) = &d.archetype {
                e.archetypes.insert(a.to_string());
            }
        }
        if chunk.is_static() {
            e.static_rows += chunk.num_rows();
        } else {
            e.temporal_rows += chunk.num_rows();
            e.timelines
                .extend(chunk.timelines().keys().map(|t| t.to_string()));
        }
    }
    Ok(out)
}

/// The scalar values logged at `entity` (e.g. `/sensors/L1`), temporal rows in time order
/// then static rows, each row's values in order.
pub fn read_scalars(path: &Path, entity: &str) -> Result<Vec<f64>, RerunError> {
    let msgs = decode(path)?;
    let component = Scalars::descriptor_scalars().component;
    let mut temporal: Vec<(i64, Vec<f64>)> = Vec::new();
    let mut statics = Vec::new();
    for chunk in recording_chunks(&msgs)? {
        if chunk.entity_path().to_string() != entity {
            continue;
        }
        let values: Vec<Vec<f64>> = chunk
            .iter_slices::<f64>(component)
            .map(|s| s.to_vec())
            .collect();
        if chunk.is_static() {
            statics.extend(values.into_iter().flatten());
        } else {
            let times: Vec<i64> = chunk
                .timelines()
                .values()
                .next()
                .map(|c| c.times_raw().to_vec())
                .unwrap_or_default();
            temporal.extend(times.into_iter().zip(values));
        }
    }
    temporal.sort_by_key(|(t, _)| *t);
    let mut out: Vec<f64> = temporal.into_iter().flat_map(|(_, v)| v).collect();
    out.extend(statics);
    Ok(out)
}
