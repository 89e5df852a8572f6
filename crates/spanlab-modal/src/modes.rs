//! Operational modal analysis of one multi-channel record: the method's modes, each with
//! its frequency, damping ratio, shape, spread and provenance.
//!
//! [`identify_modes`] checks the record, removes each channel's mean, decimates it (an
//! anti-alias FIR, keeping at least four samples per period of the band's top), then:
//! - `Ssi`: SSI-cov over the order sweep, the stabilisation labels, and the modes as the
//!   clusters of stable poles (or, with picks, the stable poles nearest each pick). The
//!   spread of a mode is the standard deviation over its cluster's poles and, for records
//!   long enough to cut into four segments of at least 200 periods of the band's bottom, the
//!   standard deviation of the four segments' estimates.
//! - `Fdd`: the peaks of the first singular value (or the lines nearest the picks).
//! - `Efdd`: as FDD, with each peak's damping and frequency from its SDOF bell.
//!
//! The singular-value spectrum is computed for every method: it is the background of the
//! stabilisation diagram.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::correlation::LagWindow;
use crate::error::ModalError;
use crate::fdd::{
    FddOptions, SingularSpectrum, SpectrumPlan, fdd_mode, fdd_peaks, singular_spectrum,
};
use crate::mac::{C64, complex_unit_max, mac, mpc, mpd_deg, real_unit_max};
use crate::ssi::{SsiOptions, ssi_cov};
use crate::stabilisation::{
    ClusterOptions, Pole, PoleStatus, StabilityCriteria, cluster_stable_poles, label_poles,
};

/// Identification method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Covariance-driven stochastic subspace identification with automatic selection.
    #[default]
    Ssi,
    /// Frequency-domain decomposition (frequencies and shapes).
    Fdd,
    /// Enhanced FDD (frequencies, damping and shapes).
    Efdd,
}

/// What the record's excitation is taken to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Excitation {
    /// Decide from the record's envelope: a free decay when the loudest second lies in the
    /// first half and, from it on, the seconds' RMS falls to under a tenth (the last
    /// quarter's mean) or falls steadily (see `decays_steadily`).
    #[default]
    Auto,
    /// Stationary broadband (ambient) excitation: correlations are the system's free
    /// response to white noise (the SSI-cov and FDD model).
    Ambient,
    /// A transient followed by free decay (a hammer test): the record starts at its loudest
    /// second, and the correlations of a free decay carry the same poles.
    FreeDecay,
}

/// Everything [`identify_modes`] can be told.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModalOptions {
    /// The method.
    pub method: Method,
    /// Frequency band in Hz; None: 0.5 Hz to 0.4 f_s (after no decimation).
    pub band_hz: Option<(f64, f64)>,
    /// SSI settings.
    pub ssi: SsiOptions,
    /// Stability tolerances and physical filters.
    pub criteria: StabilityCriteria,
    /// Clustering of stable poles into modes.
    pub clustering: ClusterOptions,
    /// FDD/EFDD settings.
    pub fdd: FddOptions,
    /// Manual selection: the modes nearest these frequencies (Hz) instead of the automatic
    /// selection.
    pub picks_hz: Vec<f64>,
    /// Excitation model.
    pub excitation: Excitation,
    /// Estimate the spread over segments when the record is long enough.
    pub segments: bool,
}

impl Default for ModalOptions {
    fn default() -> Self {
        Self {
            method: Method::Ssi,
            band_hz: None,
            ssi: SsiOptions::default(),
            criteria: StabilityCriteria::default(),
            clustering: ClusterOptions::default(),
            fdd: FddOptions::default(),
            picks_hz: Vec::new(),
            excitation: Excitation::Auto,
            segments: true,
        }
    }
}

/// Where a mode's spread comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Spread {
    /// Standard deviation over the cluster's poles (orders).
    Poles,
    /// Standard deviation of the estimates from this many segments of the record.
    Segments(usize),
    /// Not estimated (FDD, EFDD).
    None,
}

/// One identified mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// Natural frequency (median over the cluster), Hz.
    pub frequency_hz: f64,
    /// Its standard deviation, Hz (see `spread`).
    pub frequency_std_hz: f64,
    /// Damping ratio (median), None where the method gives none (FDD).
    pub damping_ratio: Option<f64>,
    /// Its standard deviation.
    pub damping_std: Option<f64>,
    /// Real shape, one entry per channel, scaled to a largest |entry| of 1.
    pub shape: Vec<f64>,
    /// Complex shape scaled so that its largest entry is 1 + 0i, as (re, im) pairs.
    pub shape_complex: Vec<(f64, f64)>,
    /// Modal phase collinearity.
    pub mpc: f64,
    /// Mean phase deviation, degrees.
    pub mpd_deg: f64,
    /// Poles in the cluster (1 for FDD).
    pub n_poles: usize,
    /// Lowest and highest model order of the cluster's poles.
    pub orders: (usize, usize),
    /// Where the standard deviations come from.
    pub spread: Spread,
}

impl Mode {
    /// The complex shape.
    pub fn shape_c64(&self) -> Vec<C64> {
        self.shape_complex
            .iter()
            .map(|(a, b)| C64::new(*a, *b))
            .collect()
    }
}

/// A record's modal analysis.
#[derive(Debug, Clone)]
pub struct ModalResult {
    /// Method used.
    pub method: Method,
    /// Sampling rate of the record, Hz.
    pub fs_hz: f64,
    /// Decimation factor applied before the analysis.
    pub decimation: usize,
    /// Band analysed, Hz.
    pub band_hz: (f64, f64),
    /// The excitation model assumed.
    pub excitation: Excitation,
    /// Model orders tried (SSI), lowest and highest.
    pub orders_tried: (usize, usize),
    /// Block rows used (SSI).
    pub block_rows: Option<usize>,
    /// The modes, ascending in frequency (empty: "no modes found").
    pub modes: Vec<Mode>,
    /// Every pole per order, labelled (SSI; empty otherwise).
    pub diagram: Vec<Vec<Pole>>,
    /// The singular values of the cross-spectral matrix.
    pub spectrum: SingularSpectrum,
    /// A free decay's whole-record spectrum ([`crate::fdd::free_decay_spectrum`]: one
    /// rectangular segment, lines at 1/T), the shape of its response without the Welch
    /// window's smearing; None for an ambient record.
    pub decay_spectrum: Option<SingularSpectrum>,
    /// Where the time went.
    pub timings: Timings,
}

impl ModalResult {
    /// The rate the analysis ran at, Hz: the record's `fs_hz` over the `decimation`.
    pub fn analysis_fs_hz(&self) -> f64 {
        self.fs_hz / self.decimation.max(1) as f64
    }

    /// The mode nearest `f_hz` in frequency (None when no modes were found).
    pub fn nearest(&self, f_hz: f64) -> Option<&Mode> {
        self.modes.iter().min_by(|a, b| {
            (a.frequency_hz - f_hz)
                .abs()
                .total_cmp(&(b.frequency_hz - f_hz).abs())
        })
    }
}

/// Wall time of an analysis' stages, s (the spectrum runs beside the SSI).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Timings {
    /// SSI-cov itself: correlations, the Toeplitz SVD, the poles at every order.
    pub ssi_s: f64,
    /// The stabilisation labels and the selection of modes (clustering or picks).
    pub selection_s: f64,
    /// The singular-value spectrum.
    pub spectrum_s: f64,
    /// The spread over segments.
    pub segments_s: f64,
    /// The whole analysis, from the checks to the result.
    pub total_s: f64,
}

/// Checks the channels: equal lengths, finite samples, not constant. Returns the length and
/// each channel's mean.
pub fn check_channels(
    names: &[String],
    channels: &[&[f64]],
) -> Result<(usize, Vec<f64>), ModalError> {
    let Some(first) = channels.first() else {
        return Err(ModalError::Option {
            option: "--channel".into(),
            value: "(none)".into(),
            fix: "give at least one channel".into(),
        });
    };
    let n = first.len();
    // Each channel checked on its own task; the first failing channel (in order) reported.
    let means = names
        .par_iter()
        .zip(channels)
        .map(|(name, c)| {
            let bad = |problem: String, fix: &str| ModalError::Channel {
                channel: name.clone(),
                problem,
                fix: fix.into(),
            };
            if c.len() != n {
                return Err(bad(
                    format!("{} samples where the first channel has {n}", c.len()),
                    "give channels of one record",
                ));
            }
            // One pass: the sums of x and x² (non-finite if any sample is), and the range.
            let (s1, s2, lo, hi) = c.iter().fold(
                (0.0f64, 0.0f64, f64::INFINITY, f64::NEG_INFINITY),
                |(a, b, lo, hi), v| (a + v, b + v * v, lo.min(*v), hi.max(*v)),
            );
            if !(s1.is_finite() && s2.is_finite())
                && let Some(k) = c.iter().position(|v| !v.is_finite())
            {
                return Err(bad(
                    format!("sample {k} (counting from 0) is {}", c[k]),
                    "remove or interpolate non-finite samples",
                ));
            }
            // Finite samples whose squares overflow (|x| beyond 1e154): no accelerometer
            // reads that, and the spectra would be infinite.
            if !(s1.is_finite() && s2.is_finite()) {
                let k = (0..c.len())
                    .max_by(|&i, &j| c[i].abs().total_cmp(&c[j].abs()))
                    .unwrap_or(0);
                return Err(bad(
                    format!(
                        "sample {k} (counting from 0) is {:e}, beyond any sensor's range",
                        c[k]
                    ),
                    "check the file's unit and that sample (a corrupt value or a wrong column)",
                ));
            }
            let mean = s1 / n.max(1) as f64;
            let spread = hi - lo;
            if spread <= 1e-12 * mean.abs().max(1e-300) || spread == 0.0 {
                return Err(bad(
                    "is constant (or all zero): it carries no vibration".into(),
                    "leave it out with --channel, or check the sensor",
                ));
            }
            Ok(mean)
        })
        .collect::<Result<Vec<f64>, ModalError>>()?;
    Ok((n, means))
}

/// A channel's samples as [`identify_modes`] analyses them: less `mean` (the channel's
/// mean), decimated by `q` (`spanlab_signal::sensor::decimate`; 1: not decimated).
pub fn analysis_samples(x: &[f64], mean: f64, q: usize) -> Vec<f64> {
    let x: Vec<f64> = x.iter().map(|v| v - mean).collect();
    if q > 1 {
        spanlab_signal::sensor::decimate(&x, q)
    } else {
        x
    }
}

/// Whether the windows' RMS from the loudest on falls as a free decay's does, though not yet
/// to a tenth (a lightly damped low mode: 3 Hz at 0.3 % keeps a third of its amplitude after
/// 20 s): ln RMS against time falls by at least ln 2 over the windows on a straight-line
/// fit that explains at least `DECAY_MIN_R2` of its variance. A stationary record's RMS
/// has no such trend.
fn decays_steadily(rms: &[f64]) -> bool {
    let n = rms.len();
    if n < 4 || !rms.iter().all(|v| v.is_finite() && *v > 0.0) {
        return false;
    }
    let fit = spanlab_signal::line_fit(rms.iter().enumerate().map(|(k, v)| (k as f64, v.ln())));
    fit.slope * (n - 1) as f64 <= -std::f64::consts::LN_2 && fit.r_squared >= DECAY_MIN_R2
}

/// Share of ln RMS's variance a free decay's straight-line fall explains (see
/// [`decays_steadily`]).
const DECAY_MIN_R2: f64 = 0.8;

fn decide_excitation(x: &[&[f64]], fs_hz: f64, asked: Excitation) -> (Excitation, usize) {
    let n = x[0].len();
    let win = (fs_hz.round() as usize).clamp(1, n);
    let count = n / win;
    if count < 4 {
        return (
            if asked == Excitation::Auto {
                Excitation::Ambient
            } else {
                asked
            },
            0,
        );
    }
    let rms: Vec<f64> = (0..count)
        .map(|w| {
            x.iter()
                .map(|c| c[w * win..(w + 1) * win].iter().map(|v| v * v).sum::<f64>())
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let (k_max, max) = rms
        .iter()
        .enumerate()
        .fold((0, 0.0f64), |m, (k, v)| if *v > m.1 { (k, *v) } else { m });
    let tail = &rms[count * 3 / 4..];
    let tail_mean = tail.iter().sum::<f64>() / tail.len() as f64;
    let decays = k_max < count / 2 && (tail_mean < 0.1 * max || decays_steadily(&rms[k_max..]));
    let chosen = match asked {
        Excitation::Auto if decays => Excitation::FreeDecay,
        Excitation::Auto => Excitation::Ambient,
        other => other,
    };
    let start = if chosen == Excitation::FreeDecay {
        k_max * win
    } else {
        0
    };
    (chosen, start)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn std_dev(v: &[f64]) -> f64 {
    let n = v.len();
    if n < 2 {
        return 0.0;
    }
    let m = v.iter().sum::<f64>() / n as f64;
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64).sqrt()
}

/// The shapes of `poles` rotated onto the first's phase and averaged.
fn mean_shape(poles: &[&Pole]) -> Vec<C64> {
    let reference = &poles[0].shape;
    let l = reference.len();
    let mut acc = vec![C64::new(0.0, 0.0); l];
    for p in poles {
        let dot: C64 = p
            .shape
            .iter()
            .zip(reference)
            .map(|(a, b)| a.conj() * b)
            .sum();
        let norm: f64 = p.shape.iter().map(|a| a.norm_sqr()).sum::<f64>().sqrt();
        if dot.norm() == 0.0 || norm == 0.0 {
            continue;
        }
        let rot = dot / dot.norm() / norm;
        for (a, s) in acc.iter_mut().zip(&p.shape) {
            *a += s * rot;
        }
    }
    acc
}

fn mode_of(poles: &[&Pole]) -> Mode {
    let mut f: Vec<f64> = poles.iter().map(|p| p.frequency_hz).collect();
    let mut z: Vec<f64> = poles.iter().map(|p| p.damping_ratio).collect();
    let (fs, zs) = (std_dev(&f), std_dev(&z));
    let shape = mean_shape(poles);
    let orders = poles
        .iter()
        .fold((usize::MAX, 0), |m, p| (m.0.min(p.order), m.1.max(p.order)));
    Mode {
        frequency_hz: median(&mut f),
        frequency_std_hz: fs,
        damping_ratio: Some(median(&mut z)),
        damping_std: Some(zs),
        shape: real_unit_max(&shape),
        shape_complex: complex_unit_max(&shape)
            .iter()
            .map(|c| (c.re, c.im))
            .collect(),
        mpc: mpc(&shape),
        mpd_deg: mpd_deg(&shape),
        n_poles: poles.len(),
        orders,
        spread: Spread::Poles,
    }
}

/// What SSI gives for one record segment.
struct SsiOutcome {
    modes: Vec<Mode>,
    diagram: Vec<Vec<Pole>>,
    block_rows: usize,
    /// Seconds in SSI-cov and in the selection.
    seconds: (f64, f64),
}

/// The SSI modes of one (decimated) record segment, its correlations over `window`.
fn ssi_modes(
    x: &[&[f64]],
    fs: f64,
    band: (f64, f64),
    o: &ModalOptions,
    window: LagWindow,
) -> Result<SsiOutcome, ModalError> {
    let t0 = std::time::Instant::now();
    // Shapes only for the poles the stabilisation's physical filter can keep.
    let c = &o.criteria;
    let physical =
        |f: f64, xi: f64| xi > 0.0 && xi <= c.max_damping_ratio && f >= band.0 && f <= band.1;
    let model = ssi_cov(x, fs, &o.ssi, window, band.0, &physical)?;
    let ssi_s = t0.elapsed().as_secs_f64();
    let mut poles = model.poles;
    label_poles(&mut poles, band, &o.criteria);
    let modes = if o.picks_hz.is_empty() {
        cluster_stable_poles(&poles, &o.clustering)
            .iter()
            .map(|c| {
                let members: Vec<&Pole> = c.members.iter().map(|&(k, j)| &poles[k][j]).collect();
                mode_of(&members)
            })
            .collect()
    } else {
        // Per pick: per order, the physical pole nearest the pick within 5 %, its stability
        // preferred.
        o.picks_hz
            .iter()
            .filter_map(|&pick| {
                let chosen: Vec<&Pole> = poles
                    .iter()
                    .filter_map(|ps| {
                        ps.iter()
                            .filter(|p| {
                                p.status != PoleStatus::Spurious
                                    && (p.frequency_hz / pick - 1.0).abs() <= 0.05
                            })
                            .min_by(|a, b| {
                                let key = |p: &Pole| {
                                    (
                                        p.status != PoleStatus::Stable,
                                        (p.frequency_hz - pick).abs(),
                                    )
                                };
                                key(a)
                                    .partial_cmp(&key(b))
                                    .unwrap_or(std::cmp::Ordering::Equal)
                            })
                    })
                    .collect();
                (!chosen.is_empty()).then(|| mode_of(&chosen))
            })
            .collect()
    };
    Ok(SsiOutcome {
        modes,
        diagram: poles,
        block_rows: model.block_rows,
        seconds: (ssi_s, t0.elapsed().as_secs_f64() - ssi_s),
    })
}

/// Identifies the modes of one record: `names` and `channels` (equally long, in the same
/// unit, e.g. m/s²) sampled at `fs_hz`.
pub fn identify_modes(
    names: &[String],
    channels: &[&[f64]],
    fs_hz: f64,
    o: &ModalOptions,
) -> Result<ModalResult, ModalError> {
    let started = std::time::Instant::now();
    let (_, means) = check_channels(names, channels)?;
    let nyquist = fs_hz / 2.0;
    let band = o
        .band_hz
        .unwrap_or((0.5_f64.min(0.01 * fs_hz), 0.4 * fs_hz));
    if !(band.0.is_finite()
        && band.1.is_finite()
        && band.0 >= 0.0
        && band.0 < band.1
        && band.1 <= nyquist)
    {
        return Err(ModalError::Band {
            lo_hz: band.0,
            hi_hz: band.1,
            nyquist_hz: nyquist,
        });
    }
    if let Some(p) = o
        .picks_hz
        .iter()
        .find(|p| !(p.is_finite() && **p >= band.0 && **p <= band.1))
    {
        return Err(ModalError::Option {
            option: "--pick (picks_hz)".into(),
            value: p.to_string(),
            fix: format!(
                "pick frequencies inside the analysed band {:.2}–{:.2} Hz (--band, band_hz; \
                 the Nyquist frequency is {nyquist:.2} Hz)",
                band.0, band.1
            ),
        });
    }
    // Decimate so that the band's top keeps ≥ 4 samples per period (and ≥ 1.25 × the band
    // below the new Nyquist, the anti-alias filter's pass band being 0.8 of it).
    let q = ((fs_hz / (4.0 * band.1) * (1.0 + crate::ssi::RATE_TOLERANCE)).floor() as usize).max(1);
    let fs = fs_hz / q as f64;
    let data: Vec<Vec<f64>> = channels
        .par_iter()
        .zip(&means)
        .map(|(c, &m)| analysis_samples(c, m, q))
        .collect();
    let views0: Vec<&[f64]> = data.iter().map(Vec::as_slice).collect();
    let (excitation, start) = decide_excitation(&views0, fs, o.excitation);
    let views: Vec<&[f64]> = data.iter().map(|c| &c[start..]).collect();
    // Behind an SSI diagram the spectrum is only shown: no finer than the display needs. A
    // free decay is one transient, not a stationary process: averaging many short segments
    // would only coarsen the resolution, so FDD takes few long ones.
    let plan = match o.method {
        Method::Ssi => SpectrumPlan::display(fs, band),
        Method::Fdd | Method::Efdd => SpectrumPlan::analysis(excitation == Excitation::FreeDecay),
    };
    // A free decay's correlations over one window of reference samples: its poles exactly
    // (the unbiased window reads a lightly damped mode's damping low).
    let window = match excitation {
        Excitation::FreeDecay => LagWindow::Fixed,
        _ => LagWindow::Unbiased,
    };
    // The spectrum and the SSI are independent: side by side (the SSI's symmetric
    // eigen-decomposition runs on one core).
    let (spectrum, ssi) = rayon::join(
        || {
            let t0 = std::time::Instant::now();
            singular_spectrum(&views, fs, &o.fdd, plan).map(|s| (s, t0.elapsed().as_secs_f64()))
        },
        || (o.method == Method::Ssi).then(|| ssi_modes(&views, fs, band, o, window)),
    );
    let (spectrum, spectrum_s) = spectrum?;
    // From a second before the loudest one, so that the blow itself is inside: the response
    // from the blow on is the structure's impulse response, whose modes' amplitudes keep
    // the ratio the structure (and a TMD) gives them.
    let decay_spectrum = match excitation {
        Excitation::FreeDecay => {
            let from = start.saturating_sub(fs.round() as usize);
            let whole: Vec<&[f64]> = data.iter().map(|c| &c[from..]).collect();
            Some(crate::fdd::free_decay_spectrum(&whole, fs)?)
        }
        _ => None,
    };
    let mut result = ModalResult {
        method: o.method,
        fs_hz,
        decimation: q,
        band_hz: band,
        excitation,
        orders_tried: (o.ssi.orders.min, o.ssi.orders.max),
        block_rows: None,
        modes: Vec::new(),
        diagram: Vec::new(),
        spectrum,
        decay_spectrum,
        timings: Timings {
            spectrum_s,
            ..Timings::default()
        },
    };
    match o.method {
        Method::Ssi => {
            let SsiOutcome {
                mut modes,
                diagram,
                block_rows,
                seconds,
            } = ssi.ok_or(ModalError::NoConvergence("the SSI"))??;
            result.block_rows = Some(block_rows);
            (result.timings.ssi_s, result.timings.selection_s) = seconds;
            if o.segments {
                let t0 = std::time::Instant::now();
                segment_spread(&views, fs, band, o, window, block_rows, &mut modes);
                result.timings.segments_s = t0.elapsed().as_secs_f64();
            }
            result.modes = modes;
            result.diagram = diagram;
        }
        Method::Fdd | Method::Efdd => {
            let s = &result.spectrum;
            let bins: Vec<usize> = if o.picks_hz.is_empty() {
                fdd_peaks(s, band, &o.fdd)
            } else {
                o.picks_hz.iter().map(|&p| nearest_peak_bin(s, p)).collect()
            };
            let hills = crate::fdd::peak_bins(s, &o.fdd);
            let mut modes: Vec<Mode> = bins
                .into_iter()
                .map(|b| {
                    let m = fdd_mode(s, b, &hills, fs, o.method == Method::Efdd, &o.fdd);
                    Mode {
                        frequency_hz: m.frequency_hz,
                        frequency_std_hz: 0.0,
                        damping_ratio: m.damping_ratio,
                        damping_std: None,
                        shape: real_unit_max(&m.shape),
                        shape_complex: complex_unit_max(&m.shape)
                            .iter()
                            .map(|c| (c.re, c.im))
                            .collect(),
                        mpc: mpc(&m.shape),
                        mpd_deg: mpd_deg(&m.shape),
                        n_poles: 1,
                        orders: (0, 0),
                        spread: Spread::None,
                    }
                })
                .collect();
            modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
            result.modes = modes;
        }
    }
    result.timings.total_s = started.elapsed().as_secs_f64();
    Ok(result)
}

/// The line of the local maximum of s₁ nearest `pick_hz` (within ±5 %), else the pick's line.
fn nearest_peak_bin(s: &SingularSpectrum, pick_hz: f64) -> usize {
    let df = s.freqs_hz[1] - s.freqs_hz[0];
    let k0 = ((pick_hz / df).round() as usize).min(s.freqs_hz.len() - 1);
    let span = ((0.05 * pick_hz / df).ceil() as usize).max(1);
    let lo = k0.saturating_sub(span).max(1);
    let hi = (k0 + span).min(s.freqs_hz.len() - 2);
    (lo..=hi)
        .filter(|&k| s.values[0][k] >= s.values[0][k - 1] && s.values[0][k] >= s.values[0][k + 1])
        .min_by_key(|&k| k.abs_diff(k0))
        .unwrap_or(k0)
}

/// Replaces the modes' spread by the standard deviation over four segments when each
/// segment holds ≥ 200 periods of the band's bottom and ≥ 16 × the correlation lags.
fn segment_spread(
    x: &[&[f64]],
    fs: f64,
    band: (f64, f64),
    o: &ModalOptions,
    window: LagWindow,
    block_rows: usize,
    modes: &mut [Mode],
) {
    const SEGMENTS: usize = 4;
    let n = x[0].len();
    let seg = n / SEGMENTS;
    let periods = if band.0 > 0.0 {
        seg as f64 * band.0 / fs
    } else {
        0.0
    };
    if modes.is_empty() || periods < 200.0 || seg < 16 * 2 * block_rows {
        return;
    }
    let opts = ModalOptions {
        ssi: SsiOptions {
            block_rows: Some(block_rows),
            ..o.ssi.clone()
        },
        ..o.clone()
    };
    let mut found: Vec<Vec<(f64, f64)>> = vec![Vec::new(); modes.len()];
    for s in 0..SEGMENTS {
        let part: Vec<&[f64]> = x.iter().map(|c| &c[s * seg..(s + 1) * seg]).collect();
        let Ok(SsiOutcome {
            modes: seg_modes, ..
        }) = ssi_modes(&part, fs, band, &opts, window)
        else {
            continue;
        };
        for (m, acc) in modes.iter().zip(found.iter_mut()) {
            let shape = m.shape_c64();
            if let Some(best) = seg_modes
                .iter()
                .filter(|q| {
                    (q.frequency_hz / m.frequency_hz - 1.0).abs() < 0.03
                        && mac(&q.shape_c64(), &shape) > 0.8
                })
                .min_by(|a, b| {
                    (a.frequency_hz - m.frequency_hz)
                        .abs()
                        .total_cmp(&(b.frequency_hz - m.frequency_hz).abs())
                })
            {
                acc.push((best.frequency_hz, best.damping_ratio.unwrap_or(f64::NAN)));
            }
        }
    }
    for (m, acc) in modes.iter_mut().zip(found) {
        if acc.len() >= 3 {
            let f: Vec<f64> = acc.iter().map(|a| a.0).collect();
            let z: Vec<f64> = acc.iter().map(|a| a.1).collect();
            m.frequency_std_hz = std_dev(&f);
            m.damping_std = Some(std_dev(&z));
            m.spread = Spread::Segments(acc.len());
        }
    }
}
