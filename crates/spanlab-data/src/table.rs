//! Feature tables as Parquet or CSV (polars), written through a temporary and renamed.

use std::path::Path;

use polars::prelude::*;

use crate::error::DataError;
use crate::features::{COLUMNS, FeatureRow};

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

/// Writes a DataFrame as Parquet (`.parquet`) or CSV (`.csv`), through a temporary in the
/// same folder that is renamed on success: a failed write leaves no file behind.
pub fn write_table(df: &mut DataFrame, path: &Path) -> Result<(), DataError> {
    let fail = |m: String| DataError::Table {
        path: path.to_path_buf(),
        message: m,
    };
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if ext != "parquet" && ext != "csv" {
        return Err(fail(
            "unknown table format: name the output FILE.parquet or FILE.csv".into(),
        ));
    }
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| fail(format!("cannot create the folder ({e})")))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| -> Result<(), String> {
        let file =
            std::fs::File::create(&tmp).map_err(|e| format!("cannot create a temporary ({e})"))?;
        if ext == "parquet" {
            ParquetWriter::new(file)
                .finish(df)
                .map_err(|e| e.to_string())?;
        } else {
            CsvWriter::new(file)
                .include_header(true)
                .finish(df)
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    })();
    match result {
        Ok(()) => std::fs::rename(&tmp, path)
            .map_err(|e| fail(format!("cannot move the output into place ({e})"))),
        Err(m) => {
            let _ = std::fs::remove_file(&tmp);
            Err(fail(m))
        }
    }
}

/// Reads a Parquet or CSV table back.
pub fn read_table(path: &Path) -> Result<DataFrame, DataError> {
    let fail = |m: String| DataError::Table {
        path: path.to_path_buf(),
        message: m,
    };
    match path.extension().and_then(|e| e.to_str()) {
        // polars-parquet 0.55 panics on some corrupted metadata and can abort the process
        // on corrupted page headers (found by the fuzz tests): check the file's structure
        // first, contain any panic, and report a corrupt file instead.
        Some("parquet") => {
            let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot open ({e})")))?;
            crate::parquet_check::check(&bytes)
                .map_err(|e| fail(format!("the Parquet file is corrupt: {e}; re-export it")))?;
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                ParquetReader::new(std::io::Cursor::new(bytes)).finish()
            }))
            .map_err(|_| {
                fail(
                    "the Parquet file is corrupt (its metadata cannot be decoded): re-export it"
                        .into(),
                )
            })?
            .map_err(|e| fail(e.to_string()))
        }
        Some("csv") => {
            let file = std::fs::File::open(path).map_err(|e| fail(format!("cannot open ({e})")))?;
            CsvReader::new(file)
                .finish()
                .map_err(|e| fail(e.to_string()))
        }
        _ => Err(fail("unknown table format: .parquet or .csv".into())),
    }
}

/// A record as a table: `time_s`, then one column per channel in m/s².
pub fn record_frame(record: &crate::record::Record) -> Result<DataFrame, PolarsError> {
    let n = record.channels.first().map_or(0, |c| c.samples.len());
    let mut cols = vec![Column::new(
        "time_s".into(),
        (0..n)
            .map(|k| k as f64 / record.fs_hz)
            .collect::<Vec<f64>>(),
    )];
    cols.extend(
        record
            .channels
            .iter()
            .map(|c| Column::new(c.name.as_str().into(), c.samples.clone())),
    );
    DataFrame::new(n, cols)
}

/// Reads a record written by [`record_frame`] to Parquet (or any Parquet file with a
/// `time_s` column and numeric channel columns in m/s²).
pub(crate) fn read_record_parquet(
    path: &Path,
    opts: &crate::record::ReadOptions,
) -> Result<crate::record::Record, DataError> {
    let df = read_table(path)?;
    let mut names = Vec::new();
    let mut data = Vec::new();
    for col in df.columns() {
        let name = col.name().to_string();
        let s = col.cast(&DataType::Float64).map_err(|e| {
            DataError::at(
                path,
                None,
                Some(&name),
                format!("not numeric ({e}): keep only numeric columns"),
            )
        })?;
        let v: Vec<f64> = s
            .f64()
            .map_err(|e| DataError::at(path, None, Some(&name), e.to_string()))?
            .iter()
            .enumerate()
            .map(|(i, x)| {
                x.ok_or_else(|| {
                    DataError::at(
                        path,
                        Some(i + 1),
                        Some(&name),
                        "missing value: fill or remove the row",
                    )
                })
            })
            .collect::<Result<_, _>>()?;
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(DataError::at(
                path,
                Some(i + 1),
                Some(&name),
                "not a finite number: remove or interpolate the sample",
            ));
        }
        names.push(name);
        data.push(v);
    }
    let time_col = names.iter().position(|c| c == "time_s");
    crate::record::finish(
        path,
        names,
        data,
        time_col,
        1,
        opts.unit.unwrap_or(crate::record::Unit::MPerS2),
        opts,
    )
}
