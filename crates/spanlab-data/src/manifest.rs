//! Data set manifests: `datasets/<name>/manifest.toml` lists a set's records and labels.
//!
//! ```toml
//! name = "paper-reference"
//! description = "..."
//! [[records]]
//! file = "m27_v033_as-built.parquet"   # relative to the manifest
//! [records.labels]
//! tmd_present = true
//! mass_kg = 27.0
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::DataError;
use spanlab_model::Labels;

/// A data set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Name.
    pub name: String,
    /// What it is and how it was made.
    #[serde(default)]
    pub description: String,
    /// Records.
    pub records: Vec<ManifestRecord>,
}

/// One record of a manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManifestRecord {
    /// File, relative to the manifest's folder.
    pub file: PathBuf,
    /// Channels to use (default: all).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub channels: Vec<String>,
    /// Labels.
    #[serde(default)]
    pub labels: Labels,
}

/// Whether `path` names a data set manifest: a `.toml` file (in any case), as a record list
/// and a command line tell manifests from records.
pub fn is_manifest(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
}

/// Reads a manifest; record paths come back resolved against its folder.
pub fn read_manifest(path: &Path) -> Result<Manifest, DataError> {
    let text = std::fs::read_to_string(path).map_err(|source| DataError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| {
        DataError::at(
            path,
            None,
            None,
            format!("not valid TOML: {}", e.to_string().trim_end()),
        )
    })?;
    // The key of a wrong value named as `--set` spells keys (`records.1.labels.tmd_present`).
    let mut m: Manifest =
        serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
            let key = crate::error::dotted_key(e.path());
            let msg = e.inner().message().trim_end().to_string();
            let msg = if key.is_empty() {
                msg
            } else {
                format!("key `{key}`: {msg}")
            };
            DataError::at(path, None, None, format!("{msg}: fix the manifest"))
        })?;
    if let Some((k, r)) = m
        .records
        .iter()
        .enumerate()
        .find(|(_, r)| is_manifest(&r.file))
    {
        return Err(DataError::at(
            path,
            None,
            None,
            format!(
                "key `records.{k}.file`: {} is a TOML file: a manifest lists record files \
                 (CSV, LabVIEW LVM, Parquet), not manifests; give the records themselves",
                r.file.display()
            ),
        ));
    }
    if m.records.is_empty() {
        return Err(DataError::at(
            path,
            None,
            None,
            "no records: list at least one as [[records]] with its `file`",
        ));
    }
    if let Some((k, t)) = m
        .records
        .iter()
        .enumerate()
        .find_map(|(k, r)| r.labels.time_s.filter(|t| !t.is_finite()).map(|t| (k, t)))
    {
        return Err(DataError::at(
            path,
            None,
            None,
            format!(
                "key `records.{k}.labels.time_s`: {t} is not a time: give the record's time in \
                 seconds, or leave it out"
            ),
        ));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    for r in &mut m.records {
        r.file = dir.join(&r.file);
    }
    Ok(m)
}

/// Writes a manifest through a temporary (record paths as given: relative to `path`'s folder).
pub fn write_manifest(m: &Manifest, path: &Path) -> Result<(), DataError> {
    let text =
        toml::to_string_pretty(m).map_err(|e| DataError::at(path, None, None, e.to_string()))?;
    spanlab_io::write_bytes_atomic(path, text.as_bytes())?;
    Ok(())
}
