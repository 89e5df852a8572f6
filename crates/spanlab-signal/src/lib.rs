//! # spanlab-signal
//!
//! Signal processing for acceleration records: windows and detrending, the paper's PSD,
//! periodograms and Welch PSDs, STFT spectrograms (planned once, streamed frame by frame),
//! cross-spectral density matrices, peak picking with prominence and sub-bin interpolation,
//! ridge tracking, free-decay damping, energy metrics and an accelerometer model. Definitions and scaling follow scipy.signal, against which
//! the test suite cross-checks to 1e-9 (see `tests/scipy_crosscheck.rs`).
//!
//! Owns: signal processing of equally sampled series. May depend on: rustfft, realfft,
//! rand, serde. Never on polars, rerun or clap, nor on the model.
//!
//! Conventions: samples in SI units (m/s²), sampling rate `fs_hz`, one-sided densities in
//! units²/Hz on bins k·fs/nfft, frame times at segment centres measured from the first sample.

pub mod cross;
pub mod decay;
pub mod energy;
pub mod error;
pub mod peaks;
pub mod plans;
pub mod ridges;
pub mod sensor;
pub mod spectrum;
pub mod stft;
pub mod window;

pub use cross::{CrossSpectra, cross_spectral_matrix, cross_spectral_matrix_thinned};
pub use decay::{Decay, LineFit, free_decay_damping, line_fit, lowest_peak_hz};
pub use error::SignalError;
pub use peaks::{Peak, PeakOptions, find_peaks};
pub use ridges::{Ridge, RidgeOptions, track_ridges};
pub use sensor::{SensorModel, noise_stream};
pub use spectrum::{Average, Spectrum, WelchConfig, paper_psd, periodogram, welch};
pub use stft::{Length, Spectrogram, SpectrogramConfig, Stft, to_db};
pub use window::{Detrend, Window};
