//! Feature tables as Parquet or CSV (polars), written through a temporary and renamed.

use std::path::Path;

use polars::prelude::*;
use spanlab_identify::{COLUMNS, Cell, FeatureRow, RecordFeatures};

use crate::error::DataError;

/// The feature rows as a polars DataFrame with the columns of [`COLUMNS`], in order.
pub fn feature_frame(rows: &[FeatureRow]) -> Result<DataFrame, PolarsError> {
    let f =
        |g: &dyn Fn(&FeatureRow) -> Option<f64>| rows.iter().map(g).collect::<Vec<Option<f64>>>();
    let cols: Vec<Column> = vec![
        Column::new(
            "record".into(),
            rows.iter().map(|r| r.record.as_str()).collect::<Vec<_>>(),
        ),
        Column::new(
            "channel".into(),
            rows.iter().map(|r| r.channel.as_str()).collect::<Vec<_>>(),
        ),
        Column::new(
            "level".into(),
            rows.iter().map(|r| r.level()).collect::<Vec<_>>(),
        ),
        Column::new("station_m".into(), f(&|r| r.station_m)),
        Column::new("window_start_s".into(), f(&|r| r.window_start_s)),
        Column::new(
            "tmd_present".into(),
            rows.iter()
                .map(|r| r.labels.tmd_present)
                .collect::<Vec<_>>(),
        ),
        Column::new("mass_kg".into(), f(&|r| r.labels.mass_kg)),
        Column::new("speed_m_per_s".into(), f(&|r| r.labels.speed_m_per_s)),
        Column::new("tmd_mass_kg".into(), f(&|r| r.labels.tmd_mass_kg)),
        Column::new("tmd_frequency_hz".into(), f(&|r| r.labels.tmd_frequency_hz)),
        Column::new(
            "tmd_damping_ratio".into(),
            f(&|r| r.labels.tmd_damping_ratio),
        ),
        Column::new("roughness_rms_m".into(), f(&|r| r.labels.roughness_rms_m)),
        Column::new(
            "f0_hz".into(),
            rows.iter().map(|r| r.f0_hz).collect::<Vec<_>>(),
        ),
        Column::new(
            "split_score".into(),
            rows.iter().map(|r| r.split_score).collect::<Vec<_>>(),
        ),
        Column::new(
            "tmd_detected".into(),
            rows.iter().map(|r| r.tmd_detected).collect::<Vec<_>>(),
        ),
        Column::new("f_low_hz".into(), f(&|r| r.f_low_hz)),
        Column::new("f_high_hz".into(), f(&|r| r.f_high_hz)),
        Column::new("trough_depth_db".into(), f(&|r| r.trough_depth_db)),
        Column::new("f_tmd_est_hz".into(), f(&|r| r.f_tmd_est_hz)),
        Column::new("mass_ratio_est".into(), f(&|r| r.mass_ratio_est)),
        Column::new("peak1_hz".into(), f(&|r| r.peaks[0].0)),
        Column::new("peak1_psd_m2_per_s4_per_hz".into(), f(&|r| r.peaks[0].1)),
        Column::new("peak2_hz".into(), f(&|r| r.peaks[1].0)),
        Column::new("peak2_psd_m2_per_s4_per_hz".into(), f(&|r| r.peaks[1].1)),
        Column::new("peak3_hz".into(), f(&|r| r.peaks[2].0)),
        Column::new("peak3_psd_m2_per_s4_per_hz".into(), f(&|r| r.peaks[2].1)),
        Column::new(
            "band_below_f0_m2_per_s4".into(),
            rows.iter().map(|r| r.band_energies[0]).collect::<Vec<_>>(),
        ),
        Column::new(
            "band_at_f0_m2_per_s4".into(),
            rows.iter().map(|r| r.band_energies[1]).collect::<Vec<_>>(),
        ),
        Column::new(
            "band_above_f0_m2_per_s4".into(),
            rows.iter().map(|r| r.band_energies[2]).collect::<Vec<_>>(),
        ),
        Column::new(
            "band_high_m2_per_s4".into(),
            rows.iter().map(|r| r.band_energies[3]).collect::<Vec<_>>(),
        ),
        Column::new(
            "rms_m_per_s2".into(),
            rows.iter().map(|r| r.rms_m_per_s2).collect::<Vec<_>>(),
        ),
        Column::new(
            "max_abs_m_per_s2".into(),
            rows.iter().map(|r| r.max_abs_m_per_s2).collect::<Vec<_>>(),
        ),
        Column::new(
            "sum_sq_m2_per_s4".into(),
            rows.iter().map(|r| r.sum_sq_m2_per_s4).collect::<Vec<_>>(),
        ),
        Column::new(
            "spectral_centroid_hz".into(),
            rows.iter()
                .map(|r| r.spectral_centroid_hz)
                .collect::<Vec<_>>(),
        ),
        Column::new("fundamental_hz".into(), f(&|r| r.fundamental_hz)),
        Column::new(
            "free_decay_damping_ratio".into(),
            f(&|r| r.free_decay_damping_ratio),
        ),
        Column::new("free_decay_fit_r2".into(), f(&|r| r.free_decay_fit_r2)),
        Column::new(
            "fs_hz".into(),
            rows.iter().map(|r| r.fs_hz).collect::<Vec<_>>(),
        ),
    ];
    debug_assert_eq!(cols.len(), COLUMNS.len());
    DataFrame::new(rows.len(), cols)
}

/// One column of a plain table.
#[derive(Debug, Clone, PartialEq)]
pub enum TableColumn {
    /// Numbers (null where None).
    F64(Vec<Option<f64>>),
    /// Counts.
    U64(Vec<u64>),
    /// Flags.
    Bool(Vec<bool>),
    /// Text.
    Text(Vec<String>),
}

/// Writes named columns (all equally long) as Parquet or CSV by [`write_table`].
pub fn write_columns(columns: Vec<(String, TableColumn)>, path: &Path) -> Result<(), DataError> {
    let height = columns.first().map_or(0, |(_, c)| match c {
        TableColumn::F64(v) => v.len(),
        TableColumn::U64(v) => v.len(),
        TableColumn::Bool(v) => v.len(),
        TableColumn::Text(v) => v.len(),
    });
    let cols: Vec<Column> = columns
        .into_iter()
        .map(|(name, c)| match c {
            TableColumn::F64(v) => Column::new(name.into(), v),
            TableColumn::U64(v) => Column::new(name.into(), v),
            TableColumn::Bool(v) => Column::new(name.into(), v),
            TableColumn::Text(v) => Column::new(name.into(), v),
        })
        .collect();
    let mut df = DataFrame::new(height, cols).map_err(|e| DataError::Table {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    write_table(&mut df, path)
}

/// The Parquet metadata key of a feature table's schema version.
pub const SCHEMA_KEY: &str = "spanlab.schema";

/// Writes record-level feature rows (columns: [`RecordFeatures::cells`]) as Parquet, with
/// [`spanlab_identify::RECORD_SCHEMA`] under [`SCHEMA_KEY`], or as CSV.
pub fn write_record_features(rows: &[RecordFeatures], path: &Path) -> Result<(), DataError> {
    let fail = |m: String| DataError::Table {
        path: path.to_path_buf(),
        message: m,
    };
    let cells: Vec<Vec<(String, Cell)>> = rows.iter().map(|r| r.cells()).collect();
    // The column names and kinds: an empty table still has them.
    let template = cells
        .first()
        .cloned()
        .unwrap_or_else(RecordFeatures::empty_cells);
    let mut cols = Vec::with_capacity(template.len());
    for (k, (name, kind)) in template.iter().enumerate() {
        // Column k of every row, as the template's kind (a cell of another kind is null).
        macro_rules! column {
            ($kind:ident, $missing:expr) => {
                Column::new(
                    name.into(),
                    cells
                        .iter()
                        .map(|r| match &r[k].1 {
                            Cell::$kind(v) => v.clone(),
                            _ => $missing,
                        })
                        .collect::<Vec<_>>(),
                )
            };
        }
        let col = match kind {
            Cell::Num(_) => column!(Num, None),
            Cell::Count(_) => column!(Count, 0),
            Cell::Flag(_) => column!(Flag, None),
            Cell::Text(_) => column!(Text, None),
        };
        cols.push(col);
    }
    let mut df = DataFrame::new(rows.len(), cols).map_err(|e| fail(e.to_string()))?;
    write_table_with_schema(&mut df, path, Some(spanlab_identify::RECORD_SCHEMA))
}

/// Writes channel-level feature rows ([`feature_frame`]) as Parquet, with
/// [`spanlab_identify::CHANNEL_SCHEMA`] under [`SCHEMA_KEY`], or as CSV.
pub fn write_channel_features(rows: &[FeatureRow], path: &Path) -> Result<(), DataError> {
    let mut df = feature_frame(rows).map_err(|e| DataError::Table {
        path: path.to_path_buf(),
        message: format!("building the feature table: {e}"),
    })?;
    write_table_with_schema(&mut df, path, Some(spanlab_identify::CHANNEL_SCHEMA))
}

/// The file formats of spanlab's tables and records, told by a path's extension in any
/// case (`f.parquet`, `F.CSV`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileFormat {
    /// Apache Parquet (`.parquet`).
    Parquet,
    /// Comma-separated text with a header row (`.csv`).
    Csv,
}

impl FileFormat {
    /// The format `path`'s extension names; None for any other extension, or none.
    pub fn of(path: &Path) -> Option<FileFormat> {
        let ext = path.extension()?.to_str()?;
        if ext.eq_ignore_ascii_case("parquet") {
            Some(FileFormat::Parquet)
        } else if ext.eq_ignore_ascii_case("csv") {
            Some(FileFormat::Csv)
        } else {
            None
        }
    }
}

/// Checks that `path` names a table format spanlab writes (`.parquet` or `.csv`), before
/// any work: `flag` is the option or key that gave it.
pub fn check_table_path(path: &Path, flag: &str) -> Result<(), DataError> {
    match FileFormat::of(path) {
        Some(_) => Ok(()),
        None => Err(DataError::Table {
            path: path.to_path_buf(),
            message: format!(
                "{flag}: unknown table format: name the output FILE.parquet or FILE.csv"
            ),
        }),
    }
}

/// Writes a DataFrame as Parquet (`.parquet`) or CSV (`.csv`), through a temporary in the
/// same folder that is renamed on success: a failed write leaves no file behind.
pub fn write_table(df: &mut DataFrame, path: &Path) -> Result<(), DataError> {
    write_table_with_schema(df, path, None)
}

/// [`write_table`] with `schema` under [`SCHEMA_KEY`] in the Parquet metadata (CSV has none).
fn write_table_with_schema(
    df: &mut DataFrame,
    path: &Path,
    schema: Option<&str>,
) -> Result<(), DataError> {
    match FileFormat::of(path) {
        Some(FileFormat::Parquet) => crate::parquet::write_parquet(
            df,
            path,
            schema
                .map(|s| (SCHEMA_KEY.to_string(), s.to_string()))
                .into_iter()
                .collect(),
        ),
        Some(FileFormat::Csv) => {
            spanlab_io::write_atomic(path, |w| CsvWriter::new(w).include_header(true).finish(df))?;
            Ok(())
        }
        None => Err(DataError::Table {
            path: path.to_path_buf(),
            message: "unknown table format: name the output FILE.parquet or FILE.csv".into(),
        }),
    }
}

/// Reads a Parquet or CSV table back.
pub fn read_table(path: &Path) -> Result<DataFrame, DataError> {
    let fail = |m: String| DataError::Table {
        path: path.to_path_buf(),
        message: m,
    };
    match FileFormat::of(path) {
        Some(FileFormat::Parquet) => crate::parquet::read_parquet(path).map(|(df, _)| df),
        Some(FileFormat::Csv) => {
            let file = std::fs::File::open(path).map_err(|e| fail(format!("cannot open ({e})")))?;
            CsvReader::new(file)
                .finish()
                .map_err(|e| fail(e.to_string()))
        }
        _ => Err(fail("unknown table format: .parquet or .csv".into())),
    }
}
