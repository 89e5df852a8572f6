//! The summary recording of a sweep: per case (on the `case` sequence timeline) the split
//! score, the decision, the label and the split frequencies, and the confusion matrix.

use rerun::{RecordingStream, Scalars, SeriesPoints, TextDocument, TimeColumn};

use crate::{RerunError, palette};

/// The sweep's case-index timeline.
pub const CASE_TIMELINE: &str = "case";

/// One case of a sweep (one channel's features).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// Case index.
    pub case: i64,
    /// The label: does the case carry a TMD?
    pub tmd_present: Option<bool>,
    /// The detector's decision.
    pub tmd_detected: bool,
    /// The detector's score in [0, 1].
    pub score: f64,
    /// Lower split frequency in Hz, if found.
    pub f_low_hz: Option<f64>,
    /// Upper split frequency in Hz, if found.
    pub f_high_hz: Option<f64>,
}

/// Detection counts against the labels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Confusion {
    /// TMD present and detected.
    pub true_positive: usize,
    /// No TMD, detected anyway.
    pub false_positive: usize,
    /// TMD present, not detected.
    pub false_negative: usize,
    /// No TMD, none detected.
    pub true_negative: usize,
}

impl Confusion {
    /// Counts the labelled points.
    pub fn of(points: &[SweepPoint]) -> Self {
        let mut c = Self::default();
        for p in points {
            match (p.tmd_present, p.tmd_detected) {
                (Some(true), true) => c.true_positive += 1,
                (Some(false), true) => c.false_positive += 1,
                (Some(true), false) => c.false_negative += 1,
                (Some(false), false) => c.true_negative += 1,
                (None, _) => {}
            }
        }
        c
    }

    /// Fraction of labelled points decided right (NaN with none).
    pub fn accuracy(&self) -> f64 {
        let n = self.true_positive + self.false_positive + self.false_negative + self.true_negative;
        (self.true_positive + self.true_negative) as f64 / n as f64
    }
}

/// Logs the sweep summary under `/sweep`.
pub fn log_sweep_summary(rec: &RecordingStream, points: &[SweepPoint]) -> Result<(), RerunError> {
    let cases = || TimeColumn::new_sequence(CASE_TIMELINE, points.iter().map(|p| p.case));
    let series = |path: &str, name: &str, color, values: Vec<f64>| {
        rec.log_static(
            path,
            &SeriesPoints::new()
                .with_names([name])
                .with_colors([color])
                .with_marker_sizes([2.0f32]),
        )?;
        rec.send_columns(
            path,
            [cases()],
            Scalars::new(values).columns_of_unit_batches()?,
        )?;
        Ok::<(), RerunError>(())
    };
    series(
        "/sweep/score/split_score",
        "split score",
        palette::BEAM,
        points.iter().map(|p| p.score).collect(),
    )?;
    series(
        "/sweep/score/label",
        "label: TMD present (1) / absent (0)",
        palette::TMD,
        points
            .iter()
            .map(|p| p.tmd_present.map_or(f64::NAN, |b| f64::from(u8::from(b))))
            .collect(),
    )?;
    series(
        "/sweep/score/detected",
        "decision: TMD detected (1) / not (0)",
        palette::MASS,
        points
            .iter()
            .map(|p| f64::from(u8::from(p.tmd_detected)))
            .collect(),
    )?;
    series(
        "/sweep/frequencies/f_low_hz",
        "f- [Hz]",
        palette::SPRING,
        points
            .iter()
            .map(|p| p.f_low_hz.unwrap_or(f64::NAN))
            .collect(),
    )?;
    series(
        "/sweep/frequencies/f_high_hz",
        "f+ [Hz]",
        palette::MASS,
        points
            .iter()
            .map(|p| p.f_high_hz.unwrap_or(f64::NAN))
            .collect(),
    )?;
    let c = Confusion::of(points);
    rec.log_static(
        "/sweep/summary",
        &TextDocument::from_markdown(format!(
            "## Sweep: {} channel rows\n\n| | detected | not detected |\n|---|---|---|\n\
             | **TMD present** | {} | {} |\n| **no TMD** | {} | {} |\n\n{}",
            points.len(),
            c.true_positive,
            c.false_negative,
            c.false_positive,
            c.true_negative,
            if c.accuracy().is_nan() {
                "No row is labelled.".to_string()
            } else {
                format!(
                    "Accuracy {:.2} % over the labelled rows.",
                    100.0 * c.accuracy()
                )
            }
        )),
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn confusion_counts_labelled_points_only() {
        let p = |l, d| SweepPoint {
            case: 0,
            tmd_present: l,
            tmd_detected: d,
            score: 0.0,
            f_low_hz: None,
            f_high_hz: None,
        };
        let c = Confusion::of(&[
            p(Some(true), true),
            p(Some(false), true),
            p(None, true),
            p(Some(false), false),
        ]);
        assert_eq!(
            (
                c.true_positive,
                c.false_positive,
                c.false_negative,
                c.true_negative
            ),
            (1, 1, 0, 1)
        );
        assert!((c.accuracy() - 2.0 / 3.0).abs() < 1e-12);
    }
}
