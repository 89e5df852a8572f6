//! A lone mode read as a TMD pair merged into one peak, by the shape of its spectrum.
//!
//! A light TMD tuned and damped near Den Hartog's optimum turns its mode into two heavily
//! damped modes whose peaks merge into a plateau; system identification then finds one
//! damped mode, or none of the two. The spectrum still tells them apart: a single mode's
//! acceleration PSD is c·ω⁴/((ω_n² − ω²)² + (2ξω_nω)²) about its peak, a merged pair's is
//! the two-DOF structure's |A(ω)|² ([`crate::two_dof::structure_accelerance`]), flat-topped
//! with steeper flanks. Both are fitted, over the first singular value's lines within
//! `merged_band_ratio` of the mode, with a linear background (other modes' flanks, the
//! noise) and the level profiled out.
//!
//! The fit is by Whittle's likelihood: a Welch average of K segments makes every line
//! Gamma-distributed, shape K, about the true spectrum, so −ln L = K Σ (P̂/P + ln P) + const.
//! K is the segments' effective number ([`spanlab_modal::SingularSpectrum::effective_segments`]):
//! where a few segments carry the energy, they weigh as few (a record decided ambient may
//! still hold a transient). On a free decay the detector fits the record's whole-record DFT
//! ([`spanlab_modal::fdd::free_decay_spectrum`]), one segment: its noise floor's lines are
//! Gamma(1), its decay's deterministic but for the noise, so K = 1 understates them. They
//! weigh as `merged_decay_degrees` (8, chosen on the development draw) with two or more
//! stations, as 1 with one station, where the shape check is not available; either way far
//! below what the noise's small scatter would give, so that the model's imperfections do
//! not count as evidence. The test
//! statistic is the log-likelihood gain of the pair over the single mode, less the Schwarz
//! penalty of the pair's three further parameters (1.5 ln n over n lines).
//!
//! The pair is held inside the `merged_*` ranges of [`DetectionCriteria`] (μ, f_t/f_opt,
//! ξ_t/ξ_opt: narrower than the pair test's design ranges), its structure within a factor
//! `merged_structure_ratio` of the peak, and both its roots oscillating (a fitted pair with
//! an overdamped root is no test); and with two or more stations the first singular vectors
//! at the fitted pair's two modes must share one shape (MAC ≥ `merged_min_mac`): two
//! natural modes of different shape inside the band are not a merged pair.

use argmin::core::{CostFunction, Error, Executor, State};
use argmin::solver::neldermead::NelderMead;
use nalgebra::{Complex, Matrix4, Vector4};
use serde::Serialize;
use spanlab_modal::{SingularSpectrum, mac};

use crate::blind::DetectionCriteria;
use crate::two_dof::{TwoDof, den_hartog, structure_accelerance_complex};

/// Why [`fit_merged_pair`] declined a lone mode's spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decline {
    /// Its band holds fewer than `merged_min_lines` lines.
    FewLines,
    /// The fitted single mode's half-power band spans fewer than `merged_min_cells`
    /// resolution cells: the peak is the window's shape.
    NarrowPeak,
    /// The best-fitting pair has an overdamped (real) root: not two modes merged into one
    /// peak.
    Overdamped,
    /// A fit failed (no finite optimum).
    NoFit,
}

impl Decline {
    /// The human wording.
    pub fn text(&self) -> &'static str {
        match self {
            Decline::FewLines => "too few lines in its band",
            Decline::NarrowPeak => "its peak spans fewer resolution cells than the test needs",
            Decline::Overdamped => "the best-fitting pair has an overdamped root",
            Decline::NoFit => "the fit found no finite optimum",
        }
    }
}

/// The two fits of a lone mode's spectrum and what they say.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MergedPairFit {
    /// ln L(pair) − ln L(single mode) less the Schwarz penalty of the pair's 3 further
    /// parameters.
    pub statistic: f64,
    /// ln L(pair) − ln L(single mode) before the Schwarz penalty, nats.
    pub gain: f64,
    /// The fitted structure + TMD.
    pub sys: TwoDof,
    /// The fitted single mode's frequency, Hz.
    pub single_hz: f64,
    /// The fitted single mode's damping ratio.
    pub single_damping: f64,
    /// Lines fitted (one per resolution cell).
    pub lines: usize,
    /// Gamma shape of a line (the segments' effective number times the overlap's gain, or
    /// the value the caller gave: a free decay's).
    pub degrees: f64,
    /// MAC of the first singular vectors at the lines nearest the fitted pair's two modes
    /// (None: one station). A mode outside the fitted band is read where it lies: when the
    /// band was cut short of an identified neighbour, that neighbour may be the pair's
    /// other branch (same shape) or a natural mode (another shape: the check fails).
    pub mac: Option<f64>,
}

/// Variance gain of Hann windows overlapping by half, in the limit of many segments:
/// 1/(1 + 2ρ²), ρ = 0.167 the overlap correlation of neighbouring windows (Welch 1967).
/// Applied to every average of more than one segment, also to a long record's display
/// spectrum, whose at most 64 segments are spread and overlap no more (there it understates
/// the degrees of freedom by 5 %: conservative).
const HANN_HALF_OVERLAP_GAIN: f64 = 0.947;

/// The lines one mode's test fits: one per resolution cell, in `band_hz`, positive.
struct Lines {
    f_hz: Vec<f64>,
    p: Vec<f64>,
    /// (f − f_mode) / f_mode, the background's slope regressor.
    x: Vec<f64>,
    degrees: f64,
}

/// The response's complex accelerance at the lines, a model's shape: the profile fits
/// P = a|H|² + b Re H + c₀ + c₁x. The Re H term is the mode's interference with the other
/// modes' quasi-static response at the stations (|aH + r|² = a²|H|² + 2ar Re H + r²), which
/// makes a lone mode's peak lean to one side (a Fano shape); without it, a natural mode
/// with an antiresonance beside it would read as a merged pair.
struct Shape {
    power: Vec<f64>,
    real: Vec<f64>,
}

impl Shape {
    fn of(h: impl Iterator<Item = Complex<f64>>) -> Self {
        let (power, real) = h.map(|h| (h.norm_sqr(), h.re)).unzip();
        Self { power, real }
    }
}

/// The floor a profiled spectrum is held at, relative to the lines' mean.
const PROFILE_FLOOR: f64 = 1e-6;

/// Iterations of the profile's reweighted least squares.
const PROFILE_ITERATIONS: usize = 4;

/// Maximum of the profiled Whittle likelihood over the linear coefficients of P = a|H|² +
/// b Re H + c₀ + c₁x, by Fisher scoring (reweighted least squares, weights 1/P²; lines
/// the fit drives below [`PROFILE_FLOOR`] × the mean held there): the smaller negative
/// log-likelihood K Σ (P̂/P + ln P) of the last two iterations, or None when the normal
/// equations are singular or the level a ≤ 0 before they are scored.
fn profiled_nll(lines: &Lines, shape: &Shape) -> Option<f64> {
    let n = lines.p.len();
    // Start from the data smoothed over three lines (weights from raw lines would chase
    // their scatter).
    let mut model: Vec<f64> = (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            (lines.p[a] + lines.p[k] + lines.p[b]) / 3.0
        })
        .collect();
    let total = lines.p.iter().sum::<f64>();
    let floor = PROFILE_FLOOR * total / n.max(1) as f64;
    let mean = total / n.max(1) as f64;
    let (power, real, x, p) = (
        &shape.power[..n],
        &shape.real[..n],
        &lines.x[..n],
        &lines.p[..n],
    );
    let mut best: Option<f64> = None;
    for iteration in 0..PROFILE_ITERATIONS {
        // The likelihood (a logarithm a line) is taken at the last two iterations only.
        let scored = iteration + 2 >= PROFILE_ITERATIONS;
        // The normal equations' upper triangle, in scalars (the regressors are |H|², Re H,
        // 1 and x; the products with the constant 1 are exact and left out).
        let [mut a00, mut a01, mut a02, mut a03] = [0.0f64; 4];
        let [mut a11, mut a12, mut a13, mut a22, mut a23, mut a33] = [0.0f64; 6];
        let [mut b0, mut b1, mut b2, mut b3] = [0.0f64; 4];
        for k in 0..n {
            let (r0, r1, r3) = (power[k], real[k], x[k]);
            let w = 1.0 / (model[k] * model[k]);
            let (w0, w1, w3) = (w * r0, w * r1, w * r3);
            a00 += w0 * r0;
            a01 += w0 * r1;
            a02 += w0;
            a03 += w0 * r3;
            a11 += w1 * r1;
            a12 += w1;
            a13 += w1 * r3;
            a22 += w;
            a23 += w * r3;
            a33 += w3 * r3;
            b0 += w0 * p[k];
            b1 += w1 * p[k];
            b2 += w * p[k];
            b3 += w3 * p[k];
        }
        let ata = Matrix4::new(
            a00, a01, a02, a03, a01, a11, a12, a13, a02, a12, a22, a23, a03, a13, a23, a33,
        );
        let Some(beta) = ata.lu().solve(&Vector4::new(b0, b1, b2, b3)) else {
            break;
        };
        if beta[0].is_nan() || beta[0] <= 0.0 {
            break;
        }
        // Σ P̂/P and Σ ln P (P̂ the lines, P the model), in the scored iterations.
        let mut ratios = 0.0;
        let mut logs = LogSum::new(mean);
        for k in 0..n {
            // A line the linear fit drives to or below 0 is held at a floor: its weight
            // stays finite and the likelihood charges the misfit (P̂ / floor), so the cost
            // surface has no holes that one model could fall into and the other not.
            // (Summed in the order nalgebra's four-element dot product uses.)
            let v = (power[k] * beta[0] + beta[2]) + (real[k] * beta[1] + x[k] * beta[3]);
            let v = if v > floor { v } else { floor };
            model[k] = v;
            if scored {
                ratios += p[k] / v;
                logs.add(v);
            }
        }
        if !scored {
            continue;
        }
        let nll = lines.degrees * (ratios + logs.total());
        if best.is_some_and(|b| nll >= b - 1e-9 * b.abs()) {
            return best.map(|b| b.min(nll));
        }
        best = Some(nll);
    }
    best
}

/// Σ ln vₖ of positive values near a scale s, as n ln s + Σ ln Πⱼ (vⱼ/s) over blocks of
/// [`LOG_BLOCK`] values: one logarithm a block instead of one a value. A block whose
/// product leaves the normal range of f64 is summed value by value.
struct LogSum {
    inv_scale: f64,
    ln_scale: f64,
    block: [f64; LOG_BLOCK],
    filled: usize,
    count: usize,
    sum: f64,
}

/// Values a [`LogSum`] multiplies before it takes a logarithm. The profile holds them at or
/// above 10⁻⁶ of the lines' mean, so a block cannot underflow; one that overflows is
/// summed value by value.
const LOG_BLOCK: usize = 8;

impl LogSum {
    fn new(scale: f64) -> Self {
        let scale = if scale.is_normal() { scale.abs() } else { 1.0 };
        Self {
            inv_scale: 1.0 / scale,
            ln_scale: scale.ln(),
            block: [0.0; LOG_BLOCK],
            filled: 0,
            count: 0,
            sum: 0.0,
        }
    }

    fn add(&mut self, v: f64) {
        self.block[self.filled] = v * self.inv_scale;
        self.filled += 1;
        self.count += 1;
        if self.filled == LOG_BLOCK {
            self.flush();
        }
    }

    fn flush(&mut self) {
        let block = &self.block[..self.filled];
        let product: f64 = block.iter().product();
        self.sum += if product.is_normal() {
            product.ln()
        } else {
            block.iter().map(|v| v.ln()).sum()
        };
        self.filled = 0;
    }

    fn total(mut self) -> f64 {
        self.flush();
        self.sum + self.count as f64 * self.ln_scale
    }
}

/// A parameter held in (lo, hi) through a logistic map of an unbounded one.
#[derive(Clone, Copy)]
struct Bounded {
    lo: f64,
    hi: f64,
}

impl Bounded {
    fn value(self, u: f64) -> f64 {
        self.lo + (self.hi - self.lo) / (1.0 + (-u).exp())
    }
    fn unbounded(self, v: f64) -> f64 {
        let t = ((v - self.lo) / (self.hi - self.lo)).clamp(1e-6, 1.0 - 1e-6);
        (t / (1.0 - t)).ln()
    }
}

/// The single mode: (f_n Hz, ln ξ).
struct Single<'a> {
    lines: &'a Lines,
    bounds: [Bounded; 2],
}

impl Single<'_> {
    fn mode(&self, u: &[f64]) -> (f64, f64) {
        (self.bounds[0].value(u[0]), self.bounds[1].value(u[1]).exp())
    }
}

impl CostFunction for Single<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Self::Param) -> Result<f64, Error> {
        let (f_n, xi) = self.mode(u);
        // −ω²/(ω_n² − ω² + 2iξω_nω), the two-DOF accelerance's limit as μ → 0, in Hz (the
        // scale is the level's).
        let h = self.lines.f_hz.iter().map(|&f| {
            Complex::new(-f * f, 0.0) / Complex::new(f_n * f_n - f * f, 2.0 * xi * f_n * f)
        });
        Ok(profiled_nll(self.lines, &Shape::of(h)).unwrap_or(f64::INFINITY))
    }
}

/// The merged pair: (f_s Hz, ln ξ_s, ln μ, f_t/f_opt, ξ_t/ξ_opt).
struct Pair<'a> {
    lines: &'a Lines,
    bounds: [Bounded; 5],
}

impl Pair<'_> {
    fn system(&self, u: &[f64]) -> TwoDof {
        // Called at every cost evaluation: no allocation.
        let v: [f64; 5] = std::array::from_fn(|k| self.bounds[k].value(u[k]));
        let mu = v[2].exp();
        let (f_opt, xi_opt) = den_hartog(mu);
        TwoDof {
            f_structure_hz: v[0],
            structure_damping_ratio: v[1].exp(),
            f_tmd_hz: v[3] * f_opt * v[0],
            tmd_damping_ratio: v[4] * xi_opt,
            mass_ratio: mu,
        }
    }
}

impl CostFunction for Pair<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Self::Param) -> Result<f64, Error> {
        let sys = self.system(u);
        let h = self
            .lines
            .f_hz
            .iter()
            .map(|&f| structure_accelerance_complex(&sys, f));
        Ok(profiled_nll(self.lines, &Shape::of(h)).unwrap_or(f64::INFINITY))
    }
}

/// The single mode's frequency stays within this ratio of the identified mode's…
const SINGLE_FREQUENCY_RATIO: f64 = 1.05;
/// …and its damping ratio in this range.
const SINGLE_DAMPING_RANGE: (f64, f64) = (1e-4, 0.3);

/// The pair's start grid: f_s over the peak's frequency…
const PAIR_GRID_STRUCTURE: [f64; 3] = [0.93, 1.0, 1.07];
/// …μ…
const PAIR_GRID_MASS_RATIO: [f64; 6] = [0.004, 0.008, 0.016, 0.032, 0.064, 0.12];
/// …f_t / f_opt…
const PAIR_GRID_TUNING: [f64; 5] = [0.88, 0.94, 1.0, 1.06, 1.12];
/// …and ξ_t / ξ_opt.
const PAIR_GRID_DAMPING: [f64; 3] = [0.4, 0.8, 1.5];
/// Nelder–Mead runs from the grid's best points.
const PAIR_STARTS: usize = 4;

/// Nelder–Mead stops when its simplex's costs (negative log-likelihoods) spread by less than
/// this: the statistic is used to about 0.1.
const NM_COST_TOLERANCE: f64 = 1e-3;

/// Nelder–Mead from `start` (unbounded coordinates), steps of `step` along each axis: the
/// best point and its cost.
pub(crate) fn minimise<C>(cost: C, start: &[f64], step: f64, iters: u64) -> Option<(Vec<f64>, f64)>
where
    C: CostFunction<Param = Vec<f64>, Output = f64>,
{
    let mut simplex = vec![start.to_vec()];
    for k in 0..start.len() {
        let mut v = start.to_vec();
        v[k] += step;
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(NM_COST_TOLERANCE)
        .ok()?;
    let res = Executor::new(cost, solver)
        .configure(|s| s.max_iters(iters))
        .run()
        .ok()?;
    let state = res.state();
    let best = state.get_best_param()?.clone();
    let c = state.get_best_cost();
    c.is_finite().then_some((best, c))
}

/// The band a lone mode at `f_hz` is fitted over: `band_hz`, stopped at the geometric
/// mean of `f_hz` and each neighbouring mode's frequency (`neighbours_hz`), so that no
/// neighbour's peak is read as part of the mode's.
pub fn band_short_of_neighbours(
    f_hz: f64,
    neighbours_hz: impl IntoIterator<Item = f64>,
    band_hz: (f64, f64),
) -> (f64, f64) {
    neighbours_hz
        .into_iter()
        .fold(band_hz, |(lo, hi), g| match g.partial_cmp(&f_hz) {
            Some(std::cmp::Ordering::Less) => (lo.max((g * f_hz).sqrt()), hi),
            Some(std::cmp::Ordering::Greater) => (lo, hi.min((g * f_hz).sqrt())),
            _ => (lo, hi),
        })
}

/// Fits a single mode and a merged pair to the first singular value of `s` within
/// `c.merged_band_ratio` of `f_mode_hz` (and inside `band_hz`, which excludes the other
/// identified modes), starting the single mode at damping `xi_mode`, every line weighing
/// `line_degrees` (None: the spectrum's effective segments times the overlap's gain). Declined
/// ([`Decline`]) when the band holds fewer than `c.merged_min_lines` lines, when the single
/// mode's half-power band spans fewer than `c.merged_min_cells` resolution cells, when the
/// fitted pair has an overdamped root, or when a fit fails.
pub fn fit_merged_pair(
    s: &SingularSpectrum,
    f_mode_hz: f64,
    xi_mode: f64,
    band_hz: (f64, f64),
    stations: usize,
    line_degrees: Option<f64>,
    c: &DetectionCriteria,
) -> Result<MergedPairFit, Decline> {
    let s1 = s.values.first().ok_or(Decline::FewLines)?;
    let lo = band_hz.0.max(f_mode_hz / c.merged_band_ratio);
    let hi = band_hz.1.min(f_mode_hz * c.merged_band_ratio);
    let step = s.padding.max(1);
    let mut lines = Lines {
        f_hz: Vec::new(),
        p: Vec::new(),
        x: Vec::new(),
        degrees: line_degrees.unwrap_or(
            (s.effective_segments
                * if s.segments > 1 {
                    HANN_HALF_OVERLAP_GAIN
                } else {
                    1.0
                })
            .max(1.0),
        ),
    };
    for k in (0..s.freqs_hz.len()).step_by(step) {
        let f = s.freqs_hz[k];
        if f >= lo && f <= hi && s1[k] > 0.0 {
            lines.f_hz.push(f);
            lines.p.push(s1[k]);
            lines.x.push((f - f_mode_hz) / f_mode_hz);
        }
    }
    let n = lines.p.len();
    if n < c.merged_min_lines {
        return Err(Decline::FewLines);
    }
    let single = Single {
        lines: &lines,
        bounds: [
            Bounded {
                lo: lo.max(f_mode_hz / SINGLE_FREQUENCY_RATIO),
                hi: hi.min(f_mode_hz * SINGLE_FREQUENCY_RATIO),
            },
            Bounded {
                lo: SINGLE_DAMPING_RANGE.0.ln(),
                hi: SINGLE_DAMPING_RANGE.1.ln(),
            },
        ],
    };
    let start = |xi: f64| {
        vec![
            single.bounds[0].unbounded(f_mode_hz),
            single.bounds[1].unbounded(xi.clamp(2e-4, 0.25).ln()),
        ]
    };
    let (u0, nll0) = [xi_mode, 2.0 * xi_mode, 0.5 * xi_mode]
        .iter()
        .filter_map(|&xi| minimise(Single { ..single }, &start(xi), 0.5, 200))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or(Decline::NoFit)?;
    let (single_hz, single_damping) = single.mode(&u0);
    // A peak narrower than a few resolution cells is the window's shape, not the mode's: the
    // spectrum cannot tell one mode from a merged pair there (a merged pair is broad).
    if 2.0 * single_damping * single_hz < c.merged_min_cells * s.resolution_hz {
        return Err(Decline::NarrowPeak);
    }
    let ln = |(a, b): (f64, f64)| Bounded {
        lo: a.ln(),
        hi: b.ln(),
    };
    let pair = Pair {
        lines: &lines,
        bounds: [
            Bounded {
                lo: f_mode_hz / c.merged_structure_ratio,
                hi: f_mode_hz * c.merged_structure_ratio,
            },
            ln(c.structure_damping_range),
            ln(c.merged_mass_ratio_range),
            Bounded {
                lo: c.merged_tuning_range.0,
                hi: c.merged_tuning_range.1,
            },
            Bounded {
                lo: c.merged_damping_over_optimal_range.0,
                hi: c.merged_damping_over_optimal_range.1,
            },
        ],
    };
    // A coarse grid first (the identified peak may be the lower branch, the upper one or the
    // merged plateau), then Nelder–Mead from the best few of its points.
    let xi_s0 = xi_mode.min(0.006).max(c.structure_damping_range.0);
    let mut grid: Vec<(f64, Vec<f64>)> = Vec::new();
    for fs in PAIR_GRID_STRUCTURE {
        for mu in PAIR_GRID_MASS_RATIO {
            for q in PAIR_GRID_TUNING {
                for r in PAIR_GRID_DAMPING {
                    let u: Vec<f64> = pair
                        .bounds
                        .iter()
                        .zip([fs * f_mode_hz, xi_s0.ln(), f64::ln(mu), q, r])
                        .map(|(b, v)| b.unbounded(v))
                        .collect();
                    if let Ok(cost) = pair.cost(&u)
                        && cost.is_finite()
                    {
                        grid.push((cost, u));
                    }
                }
            }
        }
    }
    grid.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (u1, nll1) = grid
        .iter()
        .take(PAIR_STARTS)
        .filter_map(|(_, u)| minimise(Pair { ..pair }, u, 0.3, 300))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or(Decline::NoFit)?;
    let sys = pair.system(&u1);
    // A fitted pair with an overdamped (real) root is not two modes merged into one peak.
    let poles = sys.poles().ok_or(Decline::Overdamped)?;
    let gain = nll0 - nll1;
    let statistic = gain - 1.5 * (n as f64).ln();
    let mac = (stations >= 2)
        .then(|| {
            Some(mac(
                s.first_vector_near(poles.f_low_hz)?,
                s.first_vector_near(poles.f_high_hz)?,
            ))
        })
        .flatten();
    Ok(MergedPairFit {
        statistic,
        gain,
        sys,
        single_hz,
        single_damping,
        lines: n,
        degrees: lines.degrees,
        mac,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Gamma};
    use spanlab_modal::C64;

    const K: f64 = 40.0;
    const DF_HZ: f64 = 0.0625;

    /// The blocked sum of logarithms equals the sum of the values' own logarithms: values
    /// spread over twelve decades about the scale, a partial last block, and blocks whose
    /// product overflows or underflows f64 (summed value by value).
    #[test]
    fn the_blocked_log_sum_is_the_sum_of_logs() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let scale = 3.7e-9;
        for n in [0usize, 1, 7, 8, 9, 61, 130] {
            let v: Vec<f64> = (0..n)
                .map(|_| scale * 10f64.powf(rng.random_range(-6.0..6.0)))
                .collect();
            let mut s = LogSum::new(scale);
            v.iter().for_each(|&x| s.add(x));
            let want: f64 = v.iter().map(|x| x.ln()).sum();
            assert!(
                (s.total() - want).abs() <= 1e-12 * want.abs().max(1.0),
                "n {n}"
            );
        }
        for x in [1e200, 1e-200] {
            let mut s = LogSum::new(1.0);
            (0..8).for_each(|_| s.add(x));
            let want = 8.0 * f64::ln(x);
            assert!((s.total() - want).abs() <= 1e-12 * want.abs(), "{x}");
        }
    }

    /// The structure's acceleration per unit force from the 2×2 equations of motion
    /// (M, C, K of structure + TMD, solved directly), |ẍ_s|².
    fn two_dof_power(f_hz: f64, fs: f64, xs: f64, ft: f64, xt: f64, mu: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let (ws, wt) = (
            2.0 * std::f64::consts::PI * fs,
            2.0 * std::f64::consts::PI * ft,
        );
        // Unit structural mass; TMD mass μ.
        let (k1, c1) = (ws * ws, 2.0 * xs * ws);
        let (k2, c2) = (mu * wt * wt, 2.0 * xt * mu * wt);
        let i = Complex::new(0.0, w);
        let a11 = Complex::new(k1 + k2 - w * w, 0.0) + i * (c1 + c2);
        let a12 = -(Complex::new(k2, 0.0) + i * c2);
        let a22 = Complex::new(k2 - mu * w * w, 0.0) + i * c2;
        let x1 = a22 / (a11 * a22 - a12 * a12);
        (x1 * w * w).norm_sqr()
    }

    /// A spectrum of Gamma(K)-scattered lines about `truth` on a 0.0625 Hz grid, its first
    /// singular vector `shape(f)`.
    fn spectrum(truth: impl Fn(f64) -> f64, shape: impl Fn(f64) -> Vec<C64>) -> SingularSpectrum {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let gamma = Gamma::new(K, 1.0 / K).expect("shape > 0");
        let freqs_hz: Vec<f64> = (0..480).map(|k| k as f64 * DF_HZ).collect();
        let s1: Vec<f64> = freqs_hz
            .iter()
            .map(|&f| truth(f) * gamma.sample(&mut rng))
            .collect();
        SingularSpectrum {
            first_vectors: freqs_hz.iter().map(|&f| shape(f)).collect(),
            values: vec![s1],
            freqs_hz,
            nperseg: 2048,
            resolution_hz: DF_HZ,
            padding: 1,
            segments: 1,
            effective_segments: K,
        }
    }

    fn one_shape(_: f64) -> Vec<C64> {
        vec![C64::new(1.0, 0.0), C64::new(0.6, 0.0)]
    }

    #[test]
    fn a_den_hartog_pair_merged_into_one_peak_is_recognised_and_inverted() {
        let (fs, mu) = (8.0, 0.02);
        let (f_opt, xi_opt) = den_hartog(mu);
        let ft = f_opt * fs;
        let floor = 1e-3 * two_dof_power(fs, fs, 0.005, ft, xi_opt, mu);
        let s = spectrum(
            |f| two_dof_power(f, fs, 0.005, ft, xi_opt, mu) + floor,
            one_shape,
        );
        let c = DetectionCriteria::default();
        let fit = fit_merged_pair(&s, 8.0, 0.04, (1.0, 29.0), 2, None, &c).expect("a fit");
        assert!(fit.statistic > 20.0, "{fit:?}");
        assert!((fit.sys.f_tmd_hz / ft - 1.0).abs() < 0.03, "{fit:?}");
        assert!((fit.sys.mass_ratio / mu - 1.0).abs() < 0.5, "{fit:?}");
        // One shape everywhere: this only shows that the MAC is read (the other-shape case
        // is a test below).
        assert!(fit.mac.is_some_and(|m| m > 0.99), "{fit:?}");
        assert_eq!(fit.degrees, K);
        // Averaged over overlapping segments, a line weighs Welch's 0.947 of a segment.
        let overlapped = SingularSpectrum { segments: 40, ..s };
        let fit = fit_merged_pair(&overlapped, 8.0, 0.04, (1.0, 29.0), 2, None, &c).expect("a fit");
        assert!((fit.degrees - 0.947 * K).abs() < 1e-12, "{}", fit.degrees);
    }

    #[test]
    fn a_single_mode_leaning_on_another_modes_flank_is_not_a_pair() {
        // |aH + r|² + floor: a natural mode (1.5 %) beside the quasi-static response of the
        // others, an asymmetric peak.
        let (fn_hz, xi) = (8.0, 0.015);
        let truth = |f: f64| {
            let h = Complex::new(-f * f, 0.0)
                / Complex::new(fn_hz * fn_hz - f * f, 2.0 * xi * fn_hz * f);
            (h + 4.0).norm_sqr() + 1.0
        };
        let s = spectrum(truth, one_shape);
        let c = DetectionCriteria::default();
        let fit = fit_merged_pair(&s, 8.0, 0.015, (1.0, 29.0), 2, None, &c).expect("a fit");
        assert!(fit.statistic < 0.0, "{fit:?}");
        assert!((fit.single_hz / fn_hz - 1.0).abs() < 0.005, "{fit:?}");
        assert!((fit.single_damping / xi - 1.0).abs() < 0.2, "{fit:?}");
    }

    #[test]
    fn two_natural_modes_of_different_shape_fail_the_shape_check() {
        // Modes at 8 and 9 Hz, each with its own shape: the singular vector turns between
        // them.
        let sdof = |f: f64, fn_hz: f64, xi: f64| {
            (Complex::new(-f * f, 0.0) / Complex::new(fn_hz * fn_hz - f * f, 2.0 * xi * fn_hz * f))
                .norm_sqr()
        };
        let truth = |f: f64| sdof(f, 8.0, 0.02) + 0.7 * sdof(f, 9.0, 0.02) + 0.5;
        let shape = |f: f64| {
            if sdof(f, 8.0, 0.02) >= 0.7 * sdof(f, 9.0, 0.02) {
                vec![C64::new(1.0, 0.0), C64::new(1.0, 0.0)]
            } else {
                vec![C64::new(1.0, 0.0), C64::new(-1.0, 0.0)]
            }
        };
        let s = spectrum(truth, shape);
        let c = DetectionCriteria::default();
        let fit = fit_merged_pair(&s, 8.4, 0.03, (1.0, 29.0), 2, None, &c).expect("a fit");
        assert!(fit.mac.is_some_and(|m| m < c.merged_min_mac), "{fit:?}");
    }

    /// The structure's acceleration after a blow (unit impulse at 0.5 s, unit structural
    /// mass) of structure + TMD (μ = 0 for the bare structure), by RK4 on the 2×2 equations
    /// of motion at 64 substeps a sample, sampled at `fs_hz` for `seconds`.
    fn blow_response(fs_hz: f64, seconds: f64, sys: &TwoDof) -> Vec<f64> {
        let tau = 2.0 * std::f64::consts::PI;
        let (ws, wt) = (tau * sys.f_structure_hz, tau * sys.f_tmd_hz);
        let mu = sys.mass_ratio;
        let (k1, c1) = (ws * ws, 2.0 * sys.structure_damping_ratio * ws);
        let (k2, c2) = (mu * wt * wt, 2.0 * sys.tmd_damping_ratio * mu * wt);
        let accel = |y: [f64; 4]| {
            let [x1, v1, x2, v2] = y;
            let f = k2 * (x2 - x1) + c2 * (v2 - v1);
            let a1 = -k1 * x1 - c1 * v1 + f;
            let a2 = if mu > 0.0 { -f / mu } else { 0.0 };
            (a1, a2)
        };
        let deriv = |y: [f64; 4]| {
            let (a1, a2) = accel(y);
            [y[1], a1, y[3], a2]
        };
        let h = 1.0 / (64.0 * fs_hz);
        let n = (seconds * fs_hz) as usize;
        let blow = (0.5 * fs_hz) as usize;
        let mut y = [0.0; 4];
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            if k == blow {
                y[1] += 1.0;
            }
            out.push(accel(y).0);
            for _ in 0..64 {
                let add =
                    |a: [f64; 4], b: [f64; 4], s: f64| std::array::from_fn(|i| a[i] + s * b[i]);
                let k1v = deriv(y);
                let k2v = deriv(add(y, k1v, 0.5 * h));
                let k3v = deriv(add(y, k2v, 0.5 * h));
                let k4v = deriv(add(y, k3v, h));
                y = std::array::from_fn(|i| {
                    y[i] + h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i])
                });
            }
        }
        out
    }

    /// Two stations of one shape (1, 0.6) seeing `a`, each with white noise of 1e-3 of the
    /// response's peak: the free decay's whole-record spectrum.
    fn decay_spectrum(a: &[f64], fs_hz: f64) -> SingularSpectrum {
        let mut rng = ChaCha8Rng::seed_from_u64(23);
        let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let noise = rand_distr::Normal::new(0.0, 1e-3 * peak).expect("a spread");
        let c1: Vec<f64> = a.iter().map(|v| v + noise.sample(&mut rng)).collect();
        let c2: Vec<f64> = a.iter().map(|v| 0.6 * v + noise.sample(&mut rng)).collect();
        spanlab_modal::free_decay_spectrum(&[&c1, &c2], fs_hz).expect("a spectrum")
    }

    #[test]
    fn a_blows_decay_tells_a_merged_pair_from_one_mode() {
        // 20 s at 64 Hz after a blow: a Den Hartog TMD of μ = 0.02 on an 8 Hz mode (0.5 %),
        // and the bare mode at 1.5 %, simulated in time, independently of the fit's
        // frequency-domain model.
        let (fs_hz, seconds) = (64.0, 20.0);
        let mu = 0.02;
        let (f_opt, xi_opt) = den_hartog(mu);
        let tuned = TwoDof {
            f_structure_hz: 8.0,
            structure_damping_ratio: 0.005,
            f_tmd_hz: f_opt * 8.0,
            tmd_damping_ratio: xi_opt,
            mass_ratio: mu,
        };
        let c = DetectionCriteria::default();
        let k = Some(c.merged_decay_degrees);
        let s = decay_spectrum(&blow_response(fs_hz, seconds, &tuned), fs_hz);
        let fit = fit_merged_pair(&s, 8.0, 0.04, (1.0, 31.0), 2, k, &c).expect("a fit");
        assert!(fit.statistic > 0.0, "{fit:?}");
        assert!(
            (fit.sys.f_tmd_hz / tuned.f_tmd_hz - 1.0).abs() < 0.03,
            "{fit:?}"
        );
        assert!((fit.sys.mass_ratio / mu - 1.0).abs() < 0.5, "{fit:?}");
        assert!(fit.mac.is_some_and(|m| m > c.merged_min_mac), "{fit:?}");
        assert_eq!(fit.degrees, c.merged_decay_degrees);
        let bare = TwoDof {
            structure_damping_ratio: 0.015,
            mass_ratio: 0.0,
            ..tuned
        };
        let s = decay_spectrum(&blow_response(fs_hz, seconds, &bare), fs_hz);
        let fit = fit_merged_pair(&s, 8.0, 0.015, (1.0, 31.0), 2, k, &c).expect("a fit");
        assert!(fit.statistic < 0.0, "{fit:?}");
        assert!((fit.single_hz / 8.0 - 1.0).abs() < 0.005, "{fit:?}");
        assert!((fit.single_damping / 0.015 - 1.0).abs() < 0.2, "{fit:?}");
    }

    #[test]
    fn a_peak_narrower_than_the_resolution_is_not_tested() {
        let truth = |f: f64| {
            (Complex::new(-f * f, 0.0) / Complex::new(64.0 - f * f, 2.0 * 0.001 * 8.0 * f))
                .norm_sqr()
                + 1.0
        };
        let s = spectrum(truth, one_shape);
        let c = DetectionCriteria::default();
        assert_eq!(
            fit_merged_pair(&s, 8.0, 0.001, (1.0, 29.0), 2, None, &c).err(),
            Some(Decline::NarrowPeak)
        );
        // The same spectrum is fitted once the resolution rule is lifted: it is that rule
        // which declines it.
        let lifted = DetectionCriteria {
            merged_min_cells: 0.0,
            ..DetectionCriteria::default()
        };
        assert!(fit_merged_pair(&s, 8.0, 0.001, (1.0, 29.0), 2, None, &lifted).is_ok());
    }
}
