//! # spanlab-model
//!
//! The physical model of spanlab: a simply supported Bernoulli–Euler beam in N modes, any
//! number of tuned mass dampers hung on it, and a heavy point mass sliding across it at
//! constant speed (the paper in `shared/seeds/`, sections 3–5 and appendix B, with its
//! misprints corrected as in DESIGN.md §3).
//!
//! Owns: the physics (structures, TMDs, loads, assembly, solvers, eigen-analysis, design
//! rules, the closed-form checks) and the channel and label types every crate shares. May
//! depend on: nalgebra, serde, rand, realfft (the ambient forces' synthesis). Never on
//! polars, rerun or clap.
//!
//! Conventions: SI units, carried in field names; positions x in metres from the support
//! where the mass enters (the mass is at x = v t); displacements positive downwards and
//! measured from static equilibrium; modes mass-normalised (∫ρA φ_i φ_j dx = δ_ij).
//!
//! ```
//! use spanlab_model::{Scenario, SolverOptions, simulate};
//! let response = simulate(&Scenario::default(), &SolverOptions::default()).unwrap();
//! assert_eq!(response.stations.len(), 2);
//! ```

// Dense kernels index several arrays with one loop variable; iterator chains would obscure them.
#![allow(clippy::needless_range_loop)]

pub mod beam;
pub mod channel;
pub mod design;
pub mod eigen;
pub mod error;
pub mod excitation;
pub mod frf;
mod frozen;
pub mod labels;
mod linalg;
pub mod lti;
pub mod response;
pub mod roughness;
pub mod scenario;
pub mod solver;
pub mod structure;
pub mod system;
pub mod validation;

pub use channel::{Channel, ChannelKind, STANDARD_GRAVITY_M_PER_S2, Unit, parse_column_name};
pub use design::{DesignMethod, DesignRow, den_hartog_retune, design_table};
pub use eigen::{FrozenModes, frequency_trace, frozen_modes};
pub use error::ModelError;
pub use excitation::{Ambient, Impulse};
pub use labels::Labels;
pub use lti::{Discrete, Lti, LtiResponse};
pub use response::{ForceResponse, Response, StationResponse, TmdResponse};
pub use scenario::{
    Beam, EntrySide, LoadModel, MovingMass, Roughness, Scenario, Station, TimeGrid, Tmd,
};
pub use solver::{
    InitialState, ResponseFields, SolverKind, SolverOptions, simulate, simulate_from,
};
pub use structure::{ModalMode, Place, Structure, StructureKind};
pub use system::System;
