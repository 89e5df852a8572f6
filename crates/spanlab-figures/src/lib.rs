//! # spanlab-figures
//!
//! Publication-style PNG figures, drawn with plotters and an embedded DejaVu Sans font (no
//! system fonts needed): panels of line plots (time histories, PSDs, energy flows) and
//! panels of spectrograms with overlays; stabilisation diagrams of modal analyses. Every figure is rendered in memory and written to
//! a temporary beside its final name, then renamed, so a failure leaves no partial file.
//!
//! Owns: drawing figures. May depend on: plotters, png, spanlab-io. Knows nothing of the
//! model or of records: callers hand it series and images.

mod heat;
mod lines;
mod output;
mod stabilisation;
mod style;

pub use heat::{HeatPanel, draw_heatmaps};
pub use lines::{Figure, Panel, Series, draw_lines};
pub use output::check_figure_path;
pub use stabilisation::{PoleMark, StabilisationDiagram, draw_stabilisation};
pub use style::{COLORS, Rgb};

use std::path::PathBuf;

/// Errors of drawing a figure.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// The file could not be written.
    #[error("{}: {reason}", path.display())]
    File {
        /// The figure file.
        path: PathBuf,
        /// What went wrong and what to do.
        reason: String,
    },
    /// The figure's data cannot be drawn.
    #[error("figure `{figure}`: {reason}")]
    Data {
        /// The figure's title.
        figure: String,
        /// What is wrong with the data.
        reason: String,
    },
    /// The drawing backend failed.
    #[error("drawing: {0}")]
    Draw(String),
}
