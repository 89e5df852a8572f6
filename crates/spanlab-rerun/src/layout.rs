//! The default layout (blueprint) of a recording: for each run, the 3D scene beside the
//! accelerations, a row of spectrograms, and a row with the frequency tracks, the PSDs, the
//! identification and the TMD's energy and force. Several runs become tabs.

use rerun::RecordingStream;
use rerun::blueprint::{
    BarChartView, Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal,
    SelectionPanel, Spatial2DView, Spatial3DView, Tabs, TextDocumentView, TimePanel,
    TimeSeriesView, Vertical,
};

use crate::RerunError;

/// What one run logged, for its layout.
#[derive(Debug, Clone, PartialEq)]
pub struct RunLayout {
    /// Entity prefix of the run (`""` for a single run).
    pub prefix: String,
    /// Tab title.
    pub title: String,
    /// Whether the 3D scene was logged.
    pub structure: bool,
    /// Channels with spectra, in display order.
    pub channels: Vec<String>,
    /// Those of `channels` measured on a TMD mass rather than on the beam (shown apart, so
    /// that their larger motion does not hide the beam's).
    pub tmd_channels: Vec<String>,
    /// Whether TMD energy and force series were logged.
    pub tmd: bool,
    /// Whether an identification was logged.
    pub identification: bool,
    /// Whether the blind decision's pair was drawn on the spectrum.
    pub pair_spectrum: bool,
    /// The 3D scene's deflection exaggeration, for the view's title.
    pub exaggeration: Option<f64>,
    /// (last animated time, record length) in s when the animation stops before the record
    /// ends, for the view's title.
    pub animated_part_s: Option<(f64, f64)>,
    /// The run's modal analysis, if one was logged: a tab of its own beside the run's.
    pub modes: Option<crate::ModesLayout>,
}

fn path(prefix: &str, rest: &str) -> String {
    format!("{prefix}/{rest}")
}

/// The container of one run.
pub fn run_container(r: &RunLayout) -> ContainerLike {
    let p = r.prefix.as_str();
    let mut top: Vec<ContainerLike> = Vec::new();
    if r.structure {
        top.push(
            Spatial3DView::new(format!(
                "Beam, TMD and moving mass (deflection ×{}{})",
                r.exaggeration.unwrap_or(1.0),
                r.animated_part_s
                    .map(|(a, t)| format!("; animated 0–{a:.0} s of {t:.0} s"))
                    .unwrap_or_default()
            ))
            .with_origin(path(p, "structure"))
            .into(),
        );
    }
    let beam: Vec<String> = r
        .channels
        .iter()
        .filter(|c| !r.tmd_channels.contains(c))
        .map(|c| format!("+ $origin/{c}"))
        .collect();
    let beam_view: ContainerLike = TimeSeriesView::new("Accelerations at the stations [m/s²]")
        .with_origin(path(p, "sensors"))
        .with_contents(beam)
        .into();
    if r.tmd_channels.is_empty() {
        top.push(beam_view);
    } else {
        let tmd: Vec<String> = r
            .tmd_channels
            .iter()
            .map(|c| format!("+ $origin/{c}"))
            .collect();
        top.push(
            Vertical::new([
                beam_view,
                TimeSeriesView::new("Accelerations of the TMD masses [m/s²]")
                    .with_origin(path(p, "sensors"))
                    .with_contents(tmd)
                    .into(),
            ])
            .into(),
        );
    }
    let spectrograms: Vec<ContainerLike> = r
        .channels
        .iter()
        .map(|c| {
            Spatial2DView::new(format!("Spectrogram {c} (time →, frequency ↑)"))
                .with_origin(path(p, &format!("spectra/{c}/spectrogram")))
                .into()
        })
        .collect();
    let mut bottom: Vec<ContainerLike> = vec![
        TimeSeriesView::new("Frequencies over time: ridges and model trace [Hz]")
            .with_origin(path(p, "frequencies"))
            .into(),
    ];
    if !r.channels.is_empty() {
        // The blind decision's pair on the stations' spectrum first, when there is one.
        let pair = r.pair_spectrum.then(|| {
            Spatial2DView::new(
                "Pair on the spectrum: stations' PSD [dB re peak] vs Hz, fitted structure + TMD (orange)",
            )
            .with_origin(path(p, "identification/spectrum"))
            .into()
        });
        bottom.push(
            Tabs::new(pair.into_iter().chain(r.channels.iter().map(|c| {
                BarChartView::new(format!("PSD {c} [dB re peak − 80 dB] vs Hz"))
                    .with_origin(path(p, &format!("spectra/{c}/psd")))
                    .into()
            })))
            .into(),
        );
    }
    if r.identification {
        bottom.push(
            TextDocumentView::new("Identification")
                .with_origin(path(p, "identification/summary"))
                .into(),
        );
    }
    if r.tmd {
        bottom.push(
            Tabs::new([
                TimeSeriesView::new("TMD energy [J]")
                    .with_origin(path(p, "tmd_energy"))
                    .into(),
                TimeSeriesView::new("TMD contact force [N]")
                    .with_origin(path(p, "tmd_force"))
                    .into(),
            ])
            .into(),
        );
    }
    let mut rows: Vec<ContainerLike> = vec![Horizontal::new(top).into()];
    let mut shares = vec![1.25f32];
    if !spectrograms.is_empty() {
        rows.push(Horizontal::new(spectrograms).into());
        shares.push(1.0);
    }
    rows.push(Horizontal::new(bottom).into());
    shares.push(1.0);
    Vertical::new(rows)
        .with_row_shares(shares)
        .with_name(r.title.clone())
        .into()
}

/// What a recording shows.
#[derive(Debug, Clone, PartialEq)]
pub enum Layout {
    /// Runs (simulations or analysed records), a tab per run when there are several.
    Runs(Vec<RunLayout>),
    /// A sweep summary.
    Sweep,
    /// Modal analyses, a tab per record when there are several.
    Modes(Vec<crate::ModesLayout>),
}

/// The container of one record's modal analysis: the stabilisation diagram (or, for FDD,
/// the singular values) beside the mode shapes over the table of modes.
fn modes_container(m: &crate::ModesLayout) -> ContainerLike {
    let p = m.prefix.as_str();
    let diagram = if m.diagram {
        "Stabilisation diagram: model order over frequency, first singular value behind"
    } else {
        "Singular values of the cross-spectral matrix over frequency"
    };
    Horizontal::new([
        Spatial2DView::new(diagram)
            .with_origin(path(p, "modes/diagram"))
            .into(),
        Vertical::new([
            Spatial2DView::new("Mode shapes on the stations (real parts, unit maximum)")
                .with_origin(path(p, "modes/shapes"))
                .into(),
            TextDocumentView::new("Modes")
                .with_origin(path(p, "modes/table"))
                .into(),
        ])
        .into(),
    ])
    .with_column_shares([1.5f32, 1.0])
    .with_name(m.title.clone())
    .into()
}

fn sweep_container() -> ContainerLike {
    Vertical::new([
        Horizontal::new([
            TimeSeriesView::new("Split score and label per case")
                .with_origin("/sweep/score")
                .into(),
            TextDocumentView::new("Detection against the labels")
                .with_origin("/sweep/summary")
                .into(),
        ])
        .with_column_shares([2.0f32, 1.0])
        .into(),
        TimeSeriesView::new("Split frequencies per case [Hz]")
            .with_origin("/sweep/frequencies")
            .into(),
    ])
    .into()
}

/// Sends `layout` as the recording's default blueprint, with the side panels and the time
/// panel collapsed (the views get the room; both open with one click).
pub fn send_layout(rec: &RecordingStream, layout: &Layout) -> Result<(), RerunError> {
    let root: ContainerLike = match layout {
        Layout::Runs(runs) => {
            let mut tabs: Vec<ContainerLike> = Vec::new();
            for r in runs {
                tabs.push(run_container(r));
                if let Some(m) = &r.modes {
                    tabs.push(modes_container(m));
                }
            }
            if tabs.len() == 1 {
                tabs.remove(0)
            } else {
                Tabs::new(tabs).into()
            }
        }
        Layout::Sweep => sweep_container(),
        Layout::Modes(m) if m.len() == 1 => modes_container(&m[0]),
        Layout::Modes(m) => Tabs::new(m.iter().map(modes_container)).into(),
    };
    Blueprint::new(root)
        .with_auto_views(false)
        .with_blueprint_panel(
            BlueprintPanel::new().with_state(rerun::blueprint::components::PanelState::Collapsed),
        )
        .with_selection_panel(
            SelectionPanel::new().with_state(rerun::blueprint::components::PanelState::Collapsed),
        )
        .with_time_panel(
            TimePanel::new().with_state(rerun::blueprint::components::PanelState::Collapsed),
        )
        .send(rec, BlueprintActivation::default())?;
    Ok(())
}
