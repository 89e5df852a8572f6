//! # spanlab-data
//!
//! Acceleration records in and out of files. A [`Record`] holds equally sampled channels
//! (name, unit, samples in m/s²) and where they came from. Readers: CSV with a header row
//! (a `time_s` column, or a sampling rate), CSV without one (column names given), and
//! LabVIEW LVM text (the USC footbridge files). Every error names the file, the line or
//! column, and what to do; time columns printed with few digits are accepted (their rounding
//! is measured and reported as jitter), uneven sampling is refused unless resampling is asked.

mod csv;
mod error;
pub mod features;
mod lvm;
pub mod manifest;
mod parquet_check;
mod record;
pub mod sweep;
pub mod table;

pub use csv::read_csv;
pub use error::DataError;
pub use lvm::read_lvm;
pub use record::{Channel, ReadOptions, Record, TimeBase, Unit, read_record};
