//! The signal crate's error type.

/// What can go wrong in spectral analysis; each message says what to change.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SignalError {
    /// The record is shorter than one analysis window.
    #[error(
        "{samples} samples are fewer than one window of {window} samples: use a shorter window or a longer record"
    )]
    TooShort {
        /// Samples available.
        samples: usize,
        /// Window length needed.
        window: usize,
    },
    /// A parameter is out of range.
    #[error("invalid `{name}` = {value}: {reason}")]
    Invalid {
        /// Parameter name.
        name: &'static str,
        /// Its value, printed.
        value: String,
        /// The allowed range.
        reason: String,
    },
    /// A sample is NaN or infinite.
    #[error("sample {index} is not finite ({value}): remove or interpolate it")]
    NonFinite {
        /// Index of the sample.
        index: usize,
        /// Its value.
        value: f64,
    },
}

impl SignalError {
    pub(crate) fn invalid(
        name: &'static str,
        value: impl ToString,
        reason: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            name,
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// Checks that every sample is finite.
pub fn check_finite(x: &[f64]) -> Result<(), SignalError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SignalError::NonFinite {
            index,
            value: x[index],
        }),
        None => Ok(()),
    }
}
