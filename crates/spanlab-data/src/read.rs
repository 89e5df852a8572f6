//! Choosing a reader for a record file.

use std::path::Path;

use crate::error::DataError;
use crate::record::{ReadOptions, Record};

/// Reads a record, choosing the reader by extension and content: Parquet (`.parquet`),
/// LabVIEW LVM text (first line `LabVIEW Measurement`), else CSV.
pub fn read_record(path: &Path, opts: &ReadOptions) -> Result<Record, DataError> {
    if crate::table::FileFormat::of(path) == Some(crate::table::FileFormat::Parquet) {
        return crate::parquet::read_record_parquet(path, opts);
    }
    let text = std::fs::read_to_string(path).map_err(|source| DataError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    // (A UTF-8 byte-order mark, as Windows editors write one, is not text.)
    let body = text.strip_prefix('\u{feff}').unwrap_or(&text);
    if body.trim_start().starts_with("LabVIEW Measurement") {
        crate::lvm::parse_lvm(path, body, opts)
    } else {
        crate::csv::parse_csv(path, &text, opts)
    }
}
