//! Errors of the record readers: each names the file, the place and the fix.

use std::path::PathBuf;

/// A reader error.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// The file cannot be read.
    #[error("{}: cannot read the file ({source}): check the path", path.display())]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// Feature extraction failed for a channel.
    #[error("record `{record}`, channel `{channel}`: {message}")]
    Feature {
        /// Record id.
        record: String,
        /// Channel.
        channel: String,
        /// What went wrong.
        message: String,
    },
    /// Writing or reading a table failed.
    #[error("{}: {message}", path.display())]
    Table {
        /// File.
        path: PathBuf,
        /// What went wrong and what to do.
        message: String,
    },
    /// Writing a file failed (nothing was left under its name).
    #[error(transparent)]
    Write(#[from] spanlab_io::IoError),
    /// A problem at a place in the file.
    #[error("{}{}: {message}", path.display(), location(*line, column.as_deref()))]
    At {
        /// File.
        path: PathBuf,
        /// 1-based line, when it applies.
        line: Option<usize>,
        /// Column name, when it applies.
        column: Option<String>,
        /// What is wrong and what to do.
        message: String,
    },
}

fn location(line: Option<usize>, column: Option<&str>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(", line {l}, column `{c}`"),
        (Some(l), None) => format!(", line {l}"),
        (None, Some(c)) => format!(", column `{c}`"),
        (None, None) => String::new(),
    }
}

/// The key of a value as spanlab's messages and `--set` spell it: its path with list indices
/// as dotted numbers (`records.1.labels.tmd_present`, not serde's `records[1]`).
pub fn dotted_key(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    path.iter()
        .map(|s| match s {
            Segment::Seq { index } => index.to_string(),
            Segment::Map { key } => key.clone(),
            Segment::Enum { variant } => variant.clone(),
            Segment::Unknown => "?".to_string(),
        })
        .collect::<Vec<_>>()
        .join(".")
}

impl DataError {
    pub(crate) fn at(
        path: &std::path::Path,
        line: Option<usize>,
        column: Option<&str>,
        message: impl Into<String>,
    ) -> Self {
        Self::At {
            path: path.to_path_buf(),
            line,
            column: column.map(str::to_string),
            message: message.into(),
        }
    }
}
