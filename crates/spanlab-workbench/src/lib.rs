//! # spanlab-workbench
//!
//! The workbench as a library: what the `spanlab` binary does, as functions that take a
//! request and return data. The binary maps its command line to these requests and prints;
//! tests, pipelines and other programs call the same functions.
//!
//! - [`config`]: `workspace.toml` (the scenario flattened in, then the workbench's sections),
//!   `--set` overrides, validation;
//! - [`run`]: a run, one record (simulated or measured) and what the stages made of it;
//! - [`simulate`], [`load`], [`analysis`], [`analyze`], [`features`], [`sweep`],
//!   [`dataset`], [`reports`], [`modes`]: the stages and commands;
//! - [`recording`]: a run's Rerun recording, built in one place;
//! - [`pipeline`]: declarative pipelines of those stages, the paper's claims and reports.
//!
//! Owns: the configuration, the run type, the stages, pipelines, sweeps, claims and
//! reports. May depend on: every spanlab crate below it (model, signal, identify, data,
//! rerun, figures, io), serde, toml, rayon, indicatif. Never on clap.

pub mod analysis;
pub mod analyze;
pub mod config;
pub mod dataset;
pub mod detectability;
pub mod detection;
pub mod detection_set;
pub mod error;
pub mod features;
pub mod load;
pub mod log;
pub mod modes;
pub mod monitor;
pub mod pipeline;
pub mod recording;
pub mod reports;
pub mod run;
pub mod simulate;
pub mod spectral_checks;
pub mod sweep;

pub use config::{Source, WorkspaceConfig, load as load_config};
pub use error::{Result, WorkbenchError};
pub use log::{Log, Verbosity};
pub use run::{Run, RunIdentify, Simulation};
