//! The model crate's error type.

/// Everything that can go wrong when building or solving a scenario.
///
/// Each message names the offending field (as its configuration key) and the fix.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A scenario field is outside its physically meaningful range.
    #[error("invalid value for `{key}`: {value} ({reason})")]
    InvalidField {
        /// Configuration key, e.g. `tmds.0.position_m`.
        key: String,
        /// The offending value, printed.
        value: String,
        /// What is allowed and how to fix it.
        reason: String,
    },
    /// The mass matrix lost positive definiteness (should not happen for valid input).
    #[error(
        "the mass matrix is not positive definite at t = {time_s} s: check masses and mode count"
    )]
    SingularMass {
        /// Time of the failure in seconds.
        time_s: f64,
    },
    /// Talbot inversion cannot reach the requested precision in double precision.
    #[error(
        "the `paper` (Talbot) solver cannot resolve {freq_hz:.1} Hz at dt = {dt_s} s in double precision \
         (needs {nodes} contour nodes): use `--solver zoh` (the same physics, exact) or fewer modes (`beam.modes`)"
    )]
    TalbotPrecision {
        /// Highest frozen-system frequency in Hz.
        freq_hz: f64,
        /// Step in seconds.
        dt_s: f64,
        /// Nodes that would be needed.
        nodes: usize,
    },
    /// The eigenvalue iteration did not converge (should not happen for valid input).
    #[error(
        "the frozen-time eigen-analysis did not converge: check the scenario's masses and stiffnesses"
    )]
    EigenNoConvergence,
    /// The initial state has the wrong length.
    #[error("initial state has {got} entries, the system has {expected} degrees of freedom")]
    InitialState {
        /// Expected number of degrees of freedom.
        expected: usize,
        /// Number supplied.
        got: usize,
    },
}

impl ModelError {
    /// Shorthand for [`ModelError::InvalidField`].
    pub fn field(key: impl Into<String>, value: impl ToString, reason: impl Into<String>) -> Self {
        // A float too large or small to print plainly (1e300 has 301 digits) in exponent
        // form: only a long run of digits with a point or sign, as f64's Display writes one,
        // not a name or a count of ordinary length.
        let value = value.to_string();
        let plain_number = value.len() > 24
            && value
                .chars()
                .all(|c| c.is_ascii_digit() || c == '.' || c == '-');
        let value = match value.parse::<f64>() {
            Ok(x) if plain_number && x.is_finite() => format!("{x:e}"),
            _ => value,
        };
        Self::InvalidField {
            key: key.into(),
            value,
            reason: reason.into(),
        }
    }
}
