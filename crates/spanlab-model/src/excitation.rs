//! Field excitations besides the moving mass: ambient random forces and hammer blows.
//!
//! **Ambient** (`[ambient]`): stationary Gaussian point forces, each with the one-sided PSD
//! `psd_n2_per_hz` (N²/Hz) white within `band_hz` (or the PSD of `psd_table`), independent
//! or with a uniform correlation between points, seeded. They are synthesised once for the
//! whole record by an inverse FFT with random complex amplitudes on every line in the band,
//! on an input grid of Δt/4, and taken as linearly interpolated between its samples (the
//! first-order hold the exact stepping integrates). Linear interpolation shapes a sampled
//! sequence's spectrum by sinc⁴(f Δt/4); the synthesis divides it out, so that the
//! continuous force has the PSD asked for within the band. (The interpolation's images
//! start near 4/Δt − f_hi, where they are attenuated by sinc⁴ below 1e-3, and the
//! structure's response there is far below its response in the band.)
//!
//! **Impulses** (`[[impulses]]`): a blow of `impulse_n_s` at `at_s`, ideal (a jump of the
//! velocities by M⁻¹ B I at that instant) or, with `duration_s`, a half-sine force
//! F(t) = (π I / 2d) sin(π (t − t₀)/d) over [t₀, t₀ + d], of the same impulse; the solvers
//! split their steps at the blow (and, for a half-sine, into 32 pieces across it).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use realfft::RealFftPlanner;
use realfft::num_complex::Complex;
use serde::{Deserialize, Serialize};

use crate::error::ModelError;

/// The `[ambient]` table: random forces at points of the structure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ambient {
    /// One-sided PSD of each force in N²/Hz, white within `band_hz`; 0 (and no
    /// `psd_table`) turns ambient forcing off.
    pub psd_n2_per_hz: f64,
    /// Band [f_lo, f_hi] in Hz outside which the forces have no power (f_hi below the
    /// Nyquist frequency 1/(2 time.dt_s)).
    pub band_hz: [f64; 2],
    /// Force positions on the beam, m from the entry support.
    pub positions_m: Vec<f64>,
    /// Forces at named points (a modal structure's points, or the beam's stations).
    pub points: Vec<String>,
    /// Also this many forces spread evenly along the beam, at (k + ½) L / n.
    pub spread_points: usize,
    /// Correlation coefficient between any two forces, in [0, 1]: 0 independent, 1 one
    /// force acting at every point in phase.
    pub correlation: f64,
    /// A PSD shape instead of the flat level: [[f_hz, n2_per_hz], ...] ascending in f,
    /// interpolated log-log between the rows and zero outside them (and outside `band_hz`).
    pub psd_table: Vec<[f64; 2]>,
    /// Seed of the random forces.
    pub seed: u64,
}

impl Default for Ambient {
    fn default() -> Self {
        Self {
            psd_n2_per_hz: 0.0,
            band_hz: [1.0, 50.0],
            positions_m: Vec::new(),
            points: Vec::new(),
            spread_points: 0,
            correlation: 0.0,
            psd_table: Vec::new(),
            seed: 1,
        }
    }
}

impl Ambient {
    /// Whether ambient forcing is on.
    pub fn is_on(&self) -> bool {
        self.psd_n2_per_hz > 0.0 || !self.psd_table.is_empty()
    }

    /// The one-sided PSD of each force at `f_hz`, N²/Hz.
    pub fn psd_at(&self, f_hz: f64) -> f64 {
        let [lo, hi] = self.band_hz;
        if !(f_hz >= lo && f_hz <= hi) {
            return 0.0;
        }
        if self.psd_table.is_empty() {
            return self.psd_n2_per_hz;
        }
        let t = &self.psd_table;
        if f_hz < t[0][0] || f_hz > t[t.len() - 1][0] {
            return 0.0;
        }
        let k = t.partition_point(|r| r[0] <= f_hz).clamp(1, t.len() - 1);
        let ([f0, g0], [f1, g1]) = (t[k - 1], t[k]);
        if f1 == f0 || g0 <= 0.0 || g1 <= 0.0 {
            return g0.max(g1) * f64::from(g0 > 0.0 && g1 > 0.0);
        }
        let a = (f_hz / f0).ln() / (f1 / f0).ln();
        (g0.ln() + a * (g1 / g0).ln()).exp()
    }

    /// Checks the table against the output step `dt_s`; errors name the key and the fix.
    pub fn validate(&self, dt_s: f64) -> Result<(), ModelError> {
        if !(self.psd_n2_per_hz.is_finite() && self.psd_n2_per_hz >= 0.0) {
            return Err(ModelError::field(
                "ambient.psd_n2_per_hz",
                self.psd_n2_per_hz,
                "must be a finite PSD level >= 0 in N²/Hz (0: no ambient forcing)",
            ));
        }
        if !self.is_on() {
            return Ok(());
        }
        let nyquist = 0.5 / dt_s;
        let [lo, hi] = self.band_hz;
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi && hi < nyquist) {
            return Err(ModelError::field(
                "ambient.band_hz",
                format!("[{lo}, {hi}]"),
                format!(
                    "need 0 <= f_lo < f_hi below the Nyquist frequency {nyquist:.1} Hz of time.dt_s"
                ),
            ));
        }
        for (i, r) in self.psd_table.iter().enumerate() {
            if !(r[0].is_finite() && r[0] >= 0.0 && r[1].is_finite() && r[1] >= 0.0) {
                return Err(ModelError::field(
                    format!("ambient.psd_table.{i}"),
                    format!("[{}, {}]", r[0], r[1]),
                    "rows are [f_hz >= 0, n2_per_hz >= 0], finite",
                ));
            }
            if i > 0 && r[0] <= self.psd_table[i - 1][0] {
                return Err(ModelError::field(
                    format!("ambient.psd_table.{i}"),
                    r[0],
                    "the table's frequencies must ascend",
                ));
            }
        }
        if !(self.correlation.is_finite() && (0.0..=1.0).contains(&self.correlation)) {
            return Err(ModelError::field(
                "ambient.correlation",
                self.correlation,
                "must be in [0, 1]",
            ));
        }
        if self.positions_m.is_empty() && self.points.is_empty() && self.spread_points == 0 {
            return Err(ModelError::field(
                "ambient.positions_m",
                "[]",
                "say where the forces act: positions_m (m, on the beam), points (named \
                 points) or spread_points (a count along the beam)",
            ));
        }
        if self.spread_points > 1000 {
            return Err(ModelError::field(
                "ambient.spread_points",
                self.spread_points,
                "at most 1000 forces",
            ));
        }
        Ok(())
    }
}

/// A hammer blow.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Impulse {
    /// Position on the beam, m from the entry support (or `point`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_m: Option<f64>,
    /// A named point (a modal structure's point, or the beam's station).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<String>,
    /// Impulse ∫F dt in N·s (positive downwards, as the displacements).
    pub impulse_n_s: f64,
    /// Time of the blow (of its start, for a half-sine) in s.
    pub at_s: f64,
    /// Duration of a half-sine blow in s; absent: an ideal impulse.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
}

impl Impulse {
    /// Checks the blow against the record's length `record_s`.
    pub fn validate(&self, k: usize, record_s: f64) -> Result<(), ModelError> {
        let key = |f: &str| format!("impulses.{k}.{f}");
        if !(self.impulse_n_s.is_finite() && self.impulse_n_s != 0.0) {
            return Err(ModelError::field(
                key("impulse_n_s"),
                self.impulse_n_s,
                "must be a finite, non-zero impulse in N·s",
            ));
        }
        let end = self.at_s + self.duration_s.unwrap_or(0.0);
        if !(self.at_s.is_finite() && self.at_s >= 0.0 && end < record_s) {
            return Err(ModelError::field(
                key("at_s"),
                self.at_s,
                format!(
                    "the blow must fall inside the record: 0 <= at_s (+ duration_s) < {record_s} s"
                ),
            ));
        }
        if let Some(d) = self.duration_s
            && !(d.is_finite() && d > 0.0)
        {
            return Err(ModelError::field(
                key("duration_s"),
                d,
                "must be a duration > 0 s (or absent: an ideal impulse)",
            ));
        }
        Ok(())
    }
}

/// Pieces a half-sine blow is cut into by the solvers.
pub const PULSE_PIECES: usize = 32;

/// Input samples per output step when ambient forces act.
pub const INPUT_OVERSAMPLING: usize = 4;

/// A blow within this fraction of a step of a step's boundary falls on that boundary (the
/// boundaries are multiples of the step, computed in floating point).
pub const EVENT_TOLERANCE: f64 = 1e-9;

/// A blow resolved onto an input column.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Blow {
    /// Force point (input column).
    pub col: usize,
    pub impulse_n_s: f64,
    pub at_s: f64,
    pub duration_s: Option<f64>,
}

impl Blow {
    /// The half-sine's force at t (0 outside it, and for an ideal impulse).
    #[inline]
    fn force_n(&self, t: f64) -> f64 {
        match self.duration_s {
            Some(d) if t >= self.at_s && t <= self.at_s + d => {
                std::f64::consts::PI * self.impulse_n_s / (2.0 * d)
                    * (std::f64::consts::PI * (t - self.at_s) / d).sin()
            }
            _ => 0.0,
        }
    }
}

/// The point forces u(t) acting on a structure: synthesised ambient samples on an input grid
/// (linearly interpolated) and blows.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct InputSignal {
    /// Number of force points P (input columns).
    pub points: usize,
    /// Input grid step for the ambient samples, s.
    pub dt_s: f64,
    /// Ambient columns (indices into the P points) and their samples, `[sample][force]`.
    pub ambient_cols: Vec<usize>,
    pub ambient: Vec<f64>,
    /// The blows.
    pub blows: Vec<Blow>,
}

impl InputSignal {
    /// Whether any force acts.
    pub fn is_active(&self) -> bool {
        !self.ambient_cols.is_empty() || !self.blows.is_empty()
    }

    /// u(t): the force at every point (N), ideal impulses excluded.
    pub fn at(&self, t: f64, u: &mut [f64]) {
        u.iter_mut().for_each(|v| *v = 0.0);
        let na = self.ambient_cols.len();
        if na > 0 && !self.ambient.is_empty() {
            let s = (t / self.dt_s).max(0.0);
            let last = self.ambient.len() / na - 1;
            let k = (s.floor() as usize).min(last);
            let frac = if k < last { s - k as f64 } else { 0.0 };
            let k1 = (k + 1).min(last);
            for (j, &c) in self.ambient_cols.iter().enumerate() {
                let (a, b) = (self.ambient[k * na + j], self.ambient[k1 * na + j]);
                u[c] += a + frac * (b - a);
            }
        }
        for b in &self.blows {
            u[b.col] += b.force_n(t);
        }
    }

    /// u at the input grid's node `node` (time `node` × `dt_s`, given as `t_s`): the ambient
    /// samples of that node as they are (what [`InputSignal::at`] interpolates to there)
    /// and the blows at `t_s`.
    #[inline]
    pub fn at_node(&self, node: usize, t_s: f64, u: &mut [f64]) {
        u.iter_mut().for_each(|v| *v = 0.0);
        let na = self.ambient_cols.len();
        if na > 0 && !self.ambient.is_empty() {
            let k = node.min(self.ambient.len() / na - 1);
            for (j, &c) in self.ambient_cols.iter().enumerate() {
                u[c] += self.ambient[k * na + j];
            }
        }
        for b in &self.blows {
            u[b.col] += b.force_n(t_s);
        }
    }

    /// The times in (a, b) where a step must be cut: ideal impulses, and the start, end and
    /// 31 interior points of each half-sine, ascending; times within [`EVENT_TOLERANCE`] of
    /// `a` or `b` belong to those ends (see [`InputSignal::jumps_near`]).
    pub fn cuts_in(&self, a: f64, b: f64, out: &mut Vec<f64>) {
        out.clear();
        for bl in &self.blows {
            match bl.duration_s {
                None => out.push(bl.at_s),
                Some(d) => {
                    if bl.at_s + d <= a || bl.at_s >= b {
                        continue;
                    }
                    out.extend(
                        (0..=PULSE_PIECES).map(|i| bl.at_s + d * i as f64 / PULSE_PIECES as f64),
                    );
                }
            }
        }
        let eps = EVENT_TOLERANCE * (b - a).abs().max(f64::MIN_POSITIVE);
        out.retain(|t| *t > a + eps && *t < b - eps);
        out.sort_by(f64::total_cmp);
        out.dedup();
    }

    /// The ideal impulses within [`EVENT_TOLERANCE`] × `step` of `t`, as (column, impulse
    /// in N·s): the blows a step boundary at `t` (or a cut at `t`) carries.
    pub fn jumps_near(&self, t: f64, step: f64) -> impl Iterator<Item = (usize, f64)> + '_ {
        let eps = EVENT_TOLERANCE * step.abs();
        self.blows
            .iter()
            .filter(move |b| b.duration_s.is_none() && (b.at_s - t).abs() <= eps)
            .map(|b| (b.col, b.impulse_n_s))
    }
}

/// sinc(x) = sin(πx)/(πx).
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-12 {
        1.0
    } else {
        let px = std::f64::consts::PI * x;
        px.sin() / px
    }
}

thread_local! {
    /// The synthesis's FFT plans, kept per thread: a sweep synthesises thousands of records
    /// of few distinct lengths (planning each anew had been 2.5 % of a field sweep's
    /// instructions). The model keeps its own: it depends on no other spanlab crate, so not
    /// on `spanlab_signal::plans`.
    static PLANNER: std::cell::RefCell<RealFftPlanner<f64>> =
        std::cell::RefCell::new(RealFftPlanner::new());
}

/// The FFT length for `n` samples: the smallest 2^k, 3·2^k or 5·2^k at or above `n` (at
/// least 2). The rule of `spanlab_signal::plans::fft_length`, which the model may not call
/// (it depends on no other spanlab crate).
fn fft_length(n: usize) -> usize {
    let n = n.max(2);
    [1usize, 3, 5]
        .iter()
        .map(|&f| {
            let mut m = f;
            while m < n {
                m *= 2;
            }
            m
        })
        .min()
        .unwrap_or(n)
}

/// Synthesises `forces` ambient forces of `a` on a grid of `dt_s` for `len` samples,
/// `[sample][force]` row-major: over a period of n ≥ `len` samples (n from
/// [`fft_length`]), each line k/(n Δt) in the band (and only those lines draw
/// numbers) gets a complex Gaussian amplitude of variance
/// G(f_k)/sinc⁴(f_k Δt) · n/(2Δt) (G the one-sided PSD), a common part √ρ and an own part
/// √(1 − ρ) for the correlation ρ; an inverse real FFT (realfft, divided by n) gives each
/// force, of which the first `len` samples are kept.
pub(crate) fn synthesise(a: &Ambient, forces: usize, len: usize, dt_s: f64) -> Vec<f64> {
    let mut out = vec![0.0; len * forces];
    if len < 2 || forces == 0 {
        return out;
    }
    let n = fft_length(len);
    let inv = PLANNER.with(|p| p.borrow_mut().plan_fft_inverse(n));
    let bins = n / 2 + 1;
    let mut rng = ChaCha8Rng::seed_from_u64(a.seed);
    let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
    let scale: Vec<f64> = (0..bins)
        .map(|k| {
            let f = k as f64 / (n as f64 * dt_s);
            // The DC and Nyquist lines are real: they carry no power here.
            if k == 0 || (n.is_multiple_of(2) && k == bins - 1) {
                return 0.0;
            }
            let g = a.psd_at(f);
            if g <= 0.0 {
                return 0.0;
            }
            (g / sinc(f * dt_s).powi(4) * n as f64 / (2.0 * dt_s) / 2.0).sqrt()
        })
        .collect();
    let (rho_c, rho_o) = (a.correlation.sqrt(), (1.0 - a.correlation).sqrt());
    // Amplitudes are drawn for the lines that carry power only (the band's), in line order:
    // the common part's, then each force's own.
    let lines: Vec<usize> = (0..bins).filter(|&k| scale[k] > 0.0).collect();
    let common: Vec<Complex<f64>> = lines
        .iter()
        .map(|&k| Complex::new(scale[k] * normal(), scale[k] * normal()))
        .collect();
    let mut spec = inv.make_input_vec();
    let mut x = inv.make_output_vec();
    let mut scratch = inv.make_scratch_vec();
    for j in 0..forces {
        spec.iter_mut().for_each(|c| *c = Complex::new(0.0, 0.0));
        for (&k, c) in lines.iter().zip(&common) {
            let own = Complex::new(scale[k] * normal(), scale[k] * normal());
            spec[k] = c * rho_c + own * rho_o;
        }
        spec[0].im = 0.0;
        spec[bins - 1].im = 0.0;
        // Buffers come from the plan: lengths match, so this cannot fail.
        let _ = inv.process_with_scratch(&mut spec, &mut x, &mut scratch);
        for i in 0..len {
            out[i * forces + j] = x[i] / n as f64;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The synthesised force's variance is the PSD's integral over the band (the sinc⁴
    /// compensation included, since the samples are the interpolation's nodes); two forces
    /// with ρ = 0.6 correlate by 0.6.
    #[test]
    fn synthesised_forces_have_the_power_and_correlation_asked_for() {
        let a = Ambient {
            psd_n2_per_hz: 2.0,
            band_hz: [5.0, 40.0],
            correlation: 0.6,
            positions_m: vec![1.0],
            seed: 9,
            ..Ambient::default()
        };
        let (n, dt) = (1 << 18, 1.0 / 512.0);
        let x = synthesise(&a, 2, n, dt);
        let var = |j: usize| (0..n).map(|i| x[i * 2 + j].powi(2)).sum::<f64>() / n as f64;
        let cov = (0..n).map(|i| x[i * 2] * x[i * 2 + 1]).sum::<f64>() / n as f64;
        // Σ G/sinc⁴ over the band's lines, /(n Δt).
        let df = 1.0 / (n as f64 * dt);
        let want: f64 = (1..n / 2)
            .map(|k| k as f64 * df)
            .map(|f| a.psd_at(f) / sinc(f * dt).powi(4) * df)
            .sum();
        for j in 0..2 {
            assert!((var(j) / want - 1.0).abs() < 0.02, "{} vs {want}", var(j));
        }
        let r = cov / (var(0) * var(1)).sqrt();
        assert!((r - 0.6).abs() < 0.02, "correlation {r}");
    }

    #[test]
    fn the_psd_table_interpolates_log_log_and_is_zero_outside() {
        let a = Ambient {
            psd_table: vec![[1.0, 1.0], [10.0, 100.0]],
            band_hz: [0.5, 50.0],
            ..Ambient::default()
        };
        assert!((a.psd_at(10f64.sqrt()) - 10.0).abs() < 1e-9);
        assert_eq!(a.psd_at(0.7), 0.0);
        assert_eq!(a.psd_at(20.0), 0.0);
    }
}
