//! # spanlab-identify
//!
//! Decides, with its evidence, whether a tuned mass damper acts on a span, from acceleration
//! records and the bare structure's expected fundamental f_s.
//!
//! A TMD tuned near f_s splits the fundamental into a pair f₋ < f_s < f₊ (the paper: 9.80 Hz
//! into about 7 and 14 Hz). A bare span instead shows one peak near f_s, which a heavy mass
//! on the span can only pull *down* (its inertia lowers the frozen frequency) and which
//! returns to f_s once the mass has left. So the detector looks, in the record's Welch PSD,
//! for an upper branch above f_s, a lower branch at or below it, and a trough between them;
//! the spectrogram's ridges give the same evidence over time.
//!
//! Owns: per-channel spectral analysis, the TMD detectors and their inversion, and feature
//! rows. May depend on: spanlab-model, spanlab-signal, spanlab-modal, nalgebra, rand, serde.
//! Never on polars, rerun or clap.
//!
//! [`two_dof`] holds the structure + TMD pair: its quartic, its poles, its accelerance,
//! and the blind inversion of two identified modes into f_s, f_t, μ and ξ_t with the
//! structural damping accounted for. [`blind`] decides on a record's identified modes
//! without being told the structure.
//!
//! The split is inverted with the two-degree-of-freedom invariants (DESIGN.md §3):
//! f₋ f₊ = f_s f_t and f₋² + f₊² = f_s² + (1 + μ_m) f_t², which give the TMD's frequency
//! f_t = f₋ f₊ / f_s and its modal mass ratio μ_m = (f₋² + f₊² − f_s²)/f_t² − 1.

mod analysis;
pub mod blind;
mod detect;
pub mod drift;
pub mod features;
pub mod merged_pair;
pub mod record_features;
mod trace;
pub mod two_dof;
pub mod updating;

pub use analysis::{AnalysisConfig, ChannelAnalysis, Fundamental, Spectra};
pub use blind::{
    DetectionCriteria, Estimate, Evidence, F0Prior, PsdSplit, TmdDecision, Verdict, detect_tmd,
};
pub use detect::{
    ChannelResult, ChannelSpectra, IdentifyConfig, IdentifyError, RecordResult, Split,
    identify_analysed, identify_channel, identify_record, identify_spectra, invert_split, logistic,
};
pub use drift::{PairDrift, StructureSignals, pair_drift};
pub use features::{
    CHANNEL_SCHEMA, COLUMNS, FeatureRow, MIN_FEATURE_WINDOW_S, analysed_channel_features,
    channel_features, windowed_features,
};
pub use record_features::{Cell, EVIDENCE_TESTS, RECORD_SCHEMA, RecordFeatures, record_features};
pub use trace::{Trace, trace_contrast_db};
pub use two_dof::{PairPoles, TwoDof, den_hartog, fitted_spectrum, invert_pair};
pub use updating::{TmdUpdate, UpdatingError, UpdatingSettings, update_tmd};
