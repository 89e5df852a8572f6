//! The figures stage: time histories, PSDs, spectrograms and energy flows of runs, like the
//! paper's Figures 4–7.

use std::path::Path;

use spanlab_figures::{Figure, HeatPanel, Panel, Series, draw_heatmaps, draw_lines};

use super::spec::{FigureKind, FigureSpec, PanelSpec};
use crate::error::{Result, invalid};
use crate::run::Run;

fn run<'a>(runs: &'a [Run], id: &str) -> Result<&'a Run> {
    runs.iter()
        .find(|r| r.id() == id)
        .ok_or_else(|| invalid(format!("no run `{id}`")))
}

fn channel_of<'a>(p: &'a PanelSpec, r: &'a Run) -> Result<&'a str> {
    p.channel
        .as_deref()
        .or_else(|| r.structure_channels().first().copied())
        .ok_or_else(|| invalid(format!("panel `{}`: give a channel", p.title)))
}

fn size(spec: &FigureSpec) -> (u32, u32) {
    let cols = spec.columns.clamp(1, spec.panels.len().max(1)) as u32;
    let rows = spec.panels.len().div_ceil(cols as usize).max(1) as u32;
    let width = if cols == 1 { 900 } else { 620 * cols + 40 };
    (width, 300 * rows + 60)
}

fn lines(runs: &[Run], spec: &FigureSpec, f_max_hz: f64) -> Result<Figure> {
    let mut panels = Vec::new();
    for p in &spec.panels {
        let mut series = Vec::new();
        let mut markers = Vec::new();
        for id in &p.runs {
            let r = run(runs, id)?;
            match spec.kind {
                FigureKind::TimeHistory => {
                    let c = r.channel(channel_of(p, r)?)?;
                    let t: Vec<f64> = (0..c.samples.len()).map(|k| k as f64 / c.fs_hz).collect();
                    series.push(Series::new(r.title.clone(), t, c.samples.clone()));
                }
                FigureKind::Psd => {
                    let c = r.channel(channel_of(p, r)?)?;
                    let db: Vec<f64> = c
                        .psd
                        .values
                        .iter()
                        .map(|v| spanlab_signal::to_db(*v))
                        .collect();
                    series.push(Series::new(r.title.clone(), c.psd.freqs_hz.clone(), db));
                    if markers.is_empty() {
                        let f0 = r.identify.f0_hz;
                        markers.push((f0, format!("f_s {f0:.2} Hz")));
                    }
                }
                FigureKind::Energy => {
                    let resp = &r
                        .simulation
                        .as_ref()
                        .ok_or_else(|| {
                            invalid(format!(
                                "energy panel `{}`: run `{id}` is not simulated",
                                p.title
                            ))
                        })?
                        .response;
                    let t = resp.tmds.first().ok_or_else(|| {
                        invalid(format!("energy panel `{}`: run `{id}` has no TMD", p.title))
                    })?;
                    let absorbed: Vec<f64> = t.energy_flow_j.iter().map(|e| -1e6 * e).collect();
                    series.push(Series::new(r.title.clone(), resp.time_s.clone(), absorbed));
                    markers.push((resp.crossing_time_s, "mass leaves".into()));
                }
                FigureKind::Spectrogram => unreachable!("drawn as heat maps"),
            }
        }
        markers.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-9);
        // A time range that holds none of the panel's samples is the spec's key to fix.
        if let (Some([a, b]), false) = (spec.t_range_s, spec.kind == FigureKind::Psd) {
            let xs = || series.iter().flat_map(|s| s.x.iter().copied());
            if !xs().any(|x| (a..=b).contains(&x)) {
                let (lo, hi) = xs().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                    (l.min(x), h.max(x))
                });
                return Err(invalid(format!(
                    "figure `{}`, panel `{}`: t_range_s = [{a}, {b}] holds none of its samples \
                     (its runs span {lo:.2}-{hi:.2} s): give a range within them",
                    spec.title, p.title
                )));
            }
        }
        let (x_label, y_label) = match spec.kind {
            FigureKind::TimeHistory => ("time [s]", "acceleration [m/s²]"),
            FigureKind::Psd => ("frequency [Hz]", "PSD [dB re 1 (m/s²)²/Hz]"),
            _ => ("time [s]", "energy absorbed by the TMD, −E(t) [µJ]"),
        };
        let x_range = match spec.kind {
            FigureKind::Psd => Some((0.0, spec.f_max_hz.unwrap_or(f_max_hz))),
            _ => spec.t_range_s.map(|[a, b]| (a, b)),
        };
        panels.push(Panel {
            title: p.title.clone(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series,
            x_range,
            y_range: None,
            markers,
        });
    }
    Ok(Figure {
        title: spec.title.clone(),
        panels,
        columns: spec.columns,
        size_px: size(spec),
    })
}

fn heat(runs: &[Run], spec: &FigureSpec, f_max_hz: f64) -> Result<Vec<HeatPanel>> {
    let mut out = Vec::new();
    for p in &spec.panels {
        let id = p
            .runs
            .first()
            .ok_or_else(|| invalid(format!("panel `{}`: name a run", p.title)))?;
        let r = run(runs, id)?;
        let c = r.channel(channel_of(p, r)?)?;
        let s = &c.spectrogram;
        let mut overlays: Vec<Series> = c
            .ridges()
            .iter()
            .enumerate()
            .map(|(i, rg)| Series {
                label: if i == 0 {
                    "ridges".into()
                } else {
                    String::new()
                },
                x: rg.times_s.clone(),
                y: rg.freqs_hz.clone(),
                color: Some((255, 255, 255)),
                dashed: false,
            })
            .collect();
        if let (Some(t), Some(sim)) = (&r.trace, &r.simulation) {
            let sc = &sim.scenario;
            let mut push = |label: &str, y: Vec<f64>| {
                overlays.push(Series {
                    label: label.into(),
                    x: t.times_s.clone(),
                    y,
                    color: Some((255, 120, 40)),
                    dashed: true,
                });
            };
            if sc.tmds.is_empty() {
                push("model f1 (frozen)", t.bare_hz.clone());
            } else {
                push(
                    "model f-, f+ (frozen)",
                    t.tmd_pair_hz.iter().map(|q| q.0).collect(),
                );
                push("", t.tmd_pair_hz.iter().map(|q| q.1).collect());
            }
        }
        out.push(HeatPanel {
            title: p.title.clone(),
            times_s: s.times_s.clone(),
            freqs_hz: s.freqs_hz.clone(),
            values_db: s.to_db(),
            f_max_hz: spec.f_max_hz.unwrap_or(f_max_hz).min(0.45 * c.fs_hz),
            range_db: 60.0,
            overlays,
        });
    }
    Ok(out)
}

/// Draws one figure to `path`; `f_max_hz` (the `[analysis]` band's top) is the default
/// upper frequency of PSDs and spectrograms.
pub fn draw(runs: &[Run], spec: &FigureSpec, f_max_hz: f64, path: &Path) -> Result<()> {
    match spec.kind {
        FigureKind::Spectrogram => {
            let panels = heat(runs, spec, f_max_hz)?;
            draw_heatmaps(&spec.title, &panels, spec.columns, size(spec), path)?;
        }
        _ => draw_lines(&lines(runs, spec, f_max_hz)?, path)?,
    }
    Ok(())
}
