//! # spanlab-modal
//!
//! Output-only (operational) modal identification of multi-channel records: frequencies,
//! damping ratios and mode shapes of a structure under ambient excitation or in free decay.
//!
//! - [`ssi`]: covariance-driven stochastic subspace identification over a sweep of model
//!   orders (one SVD of the block Toeplitz matrix, faer; each order's poles from nalgebra's
//!   real Schur form and inverse iteration), with reference channels and channel scaling;
//! - [`stabilisation`]: the stabilisation diagram's labels and the automatic selection of
//!   modes by clustering stable poles (kodama);
//! - [`fdd`]: FDD and EFDD from the cross-spectral density matrix;
//! - [`mac`]: MAC, MPC and MPD;
//! - [`modes`]: the whole analysis of one record ([`identify_modes`]).
//!
//! Owns: the modal-identification algorithms and their result types. May depend on:
//! spanlab-signal (spectra, decimation), nalgebra, faer, kodama, serde. Never on polars,
//! rerun or clap.

// Dense kernels index several arrays with one loop variable; iterator chains would obscure them.
#![allow(clippy::needless_range_loop)]

pub mod correlation;
#[doc(hidden)]
pub mod eigen;
pub mod error;
pub mod fdd;
pub mod mac;
pub mod modes;
pub mod ssi;
pub mod stabilisation;

pub use error::ModalError;
pub use fdd::{FddOptions, SingularSpectrum, free_decay_spectrum};
pub use mac::{C64, mac, mac_matrix, mac_real, mpc, mpd_deg};
pub use modes::{
    Excitation, Method, ModalOptions, ModalResult, Mode, Spread, Timings, analysis_samples,
    identify_modes,
};
pub use ssi::{OrderRange, SsiModel, SsiOptions, ssi_cov};
pub use stabilisation::{ClusterOptions, Pole, PoleStatus, StabilityCriteria};
