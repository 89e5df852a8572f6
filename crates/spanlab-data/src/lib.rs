//! # spanlab-data
//!
//! Records and tables in and out of files; nothing else. A [`Record`] holds equally
//! sampled, typed channels ([`spanlab_model::Channel`]: name, kind, position, unit,
//! samples in m/s²) and where they came from. Readers: CSV with a header row (a `time_s`
//! column, or a sampling rate), CSV without one (column names given), LabVIEW LVM text (the
//! USC footbridge files) and Parquet (spanlab's own records keep their channel kinds and
//! labels in the file's metadata). Every error names the file, the line or column, and what
//! to do; time columns printed with few digits are accepted (their rounding is measured and
//! reported as jitter), uneven sampling is refused unless resampling is asked. Also: data
//! set manifests, and feature tables as Parquet or CSV.
//!
//! Owns: file formats. May depend on: spanlab-model (the channel and label types),
//! spanlab-identify (the feature row type), spanlab-io, polars, serde. Never on rerun or
//! clap, and it runs no simulation or analysis.

mod csv;
mod error;
mod lvm;
pub mod manifest;
pub mod parquet;
mod parquet_check;
mod read;
mod record;
pub mod table;

pub use csv::{read_csv, write_channels_csv, write_record_csv};
pub use error::{DataError, dotted_key};
pub use lvm::read_lvm;
pub use parquet::{read_parquet, write_parquet, write_record};
pub use read::read_record;
pub use record::{LeftOut, ReadOptions, Record, TimeBase};
