//! Do a pair's two modes share the record's time, or take turns in it?
//!
//! A structure + TMD is a linear, time-invariant system: under stationary excitation its
//! two modes ring together, and the share of the response power between them does not
//! follow the clock. A mass crossing the span instead pulls one mode down and lets it
//! back (the frozen frequency falls towards mid-span), and SSI resolves the two ends of
//! that drift as two modes of one shape: a "pair" that a TMD did not make (or the merged-pair
//! fit reads the smear as a structure + TMD, whose fitted pair is tested alike). In the record
//! the two take turns: the lower one rings while the mass is near mid-span, the upper one
//! near the supports and after the mass has left.
//!
//! The test: half-overlapping Hann segments resolve the two frequencies (their spacing is
//! at least two resolution cells, at or just past Hann's first null; the powers of
//! neighbouring segments correlate by only (1/6)² at that overlap), the stations' power at
//! each frequency per segment gives y = ln(P₋ / P₊) (nepers of a power ratio), and a
//! quadratic in time is fitted to y. Under a stationary pair y scatters about a constant;
//! the F test of the trend's two terms then has the exact tail P(R² ≥ ρ) = (1 − ρ)^((n −
//! 3)/2) for independent Gaussian scatter (n segments). A drift shows as a small tail
//! probability *and* a large turn of the fitted
//! trend: the lower mode's share rises many-fold from both ends of the record towards its
//! middle (both thresholds in [`crate::DetectionCriteria`]). A free decay whose two modes
//! die out at different rates also moves the share, but one way only: it does not turn.

use std::f64::consts::PI;

use spanlab_signal::Window;

/// A record's structure channels (equally long, in m/s²) and their sampling rate, Hz.
#[derive(Debug, Clone, Copy)]
pub struct StructureSignals<'a> {
    /// The channels.
    pub channels: &'a [&'a [f64]],
    /// Sampling rate, Hz.
    pub fs_hz: f64,
}

/// How the power of a pair's two modes shares out over the record's time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairDrift {
    /// Segments used.
    pub segments: usize,
    /// Segment length, s.
    pub segment_s: f64,
    /// Fraction of y's variance (y = ln(P₋ / P₊) per segment) the quadratic trend in time
    /// explains.
    pub r_squared: f64,
    /// Its tail probability under a stationary pair, (1 − R²)^((n − 3)/2).
    pub p_value: f64,
    /// Range of the fitted trend over the record, nepers (ln of a power ratio).
    pub swing_np: f64,
    /// How far the fitted trend rises to its highest value from both ends of the record,
    /// the lesser of the two, nepers: the lower mode ringing mid-record and the upper at
    /// both ends, as under a crossing (0 for a trend that only rises or only falls, as in
    /// a free decay whose modes die out at different rates).
    pub turn_np: f64,
}

/// The drift test of the pair `f_low_hz` < `f_high_hz` on `signals`; None when the record
/// holds fewer than `min_segments` (at least 4) segments that resolve the pair with 8
/// samples or more, when the channels are empty or not equally long, when `fs_hz` or the
/// pair's spacing is not positive, or when y does not vary.
pub fn pair_drift(
    signals: StructureSignals<'_>,
    f_low_hz: f64,
    f_high_hz: f64,
    min_segments: usize,
) -> Option<PairDrift> {
    let n = signals.channels.first().map_or(0, |c| c.len());
    if signals.channels.iter().any(|c| c.len() != n) {
        return None;
    }
    let gap_hz = f_high_hz - f_low_hz;
    let positive = |x: f64| x > 0.0; // false for NaN too
    if n == 0 || !positive(gap_hz) || !positive(signals.fs_hz) {
        return None;
    }
    // Resolution at most gap / 2: the other frequency sits at or just past Hann's first null.
    let m = (2.0 * signals.fs_hz / gap_hz).ceil() as usize;
    let hop = m / 2;
    if m < 8 || n < m {
        return None;
    }
    let count = (n - m) / hop + 1;
    if count < min_segments.max(4) {
        return None;
    }
    let window = Window::Hann.coefficients(m);
    let mut times = Vec::with_capacity(count);
    let mut ratio = Vec::with_capacity(count);
    for k in 0..count {
        let (mut p_low, mut p_high) = (0.0, 0.0);
        for c in signals.channels {
            let [low, high] = windowed_powers(
                &c[k * hop..k * hop + m],
                &window,
                [f_low_hz / signals.fs_hz, f_high_hz / signals.fs_hz],
            );
            p_low += low;
            p_high += high;
        }
        if p_low > 0.0 && p_high > 0.0 && (p_low / p_high).is_finite() {
            times.push((k * hop) as f64 / signals.fs_hz + 0.5 * m as f64 / signals.fs_hz);
            ratio.push((p_low / p_high).ln());
        }
    }
    let (r_squared, swing_np, turn_np) = quadratic_trend(&times, &ratio)?;
    let segments = ratio.len();
    if segments < min_segments.max(4) {
        return None;
    }
    Some(PairDrift {
        segments,
        segment_s: m as f64 / signals.fs_hz,
        r_squared,
        p_value: trend_tail_probability(r_squared, segments),
        swing_np,
        turn_np,
    })
}

/// P(R² ≥ `r_squared`) of a quadratic trend's two terms fitted to `n` points of independent
/// Gaussian scatter about a constant: the F(2, n − 3) tail, (1 − R²)^((n − 3)/2).
fn trend_tail_probability(r_squared: f64, n: usize) -> f64 {
    (1.0 - r_squared)
        .clamp(0.0, 1.0)
        .powf((n as f64 - 3.0) / 2.0)
}

/// |Σ w x e^{−2πi ν j}|² of the mean-removed segment `x` at each of `nu` (cycles per
/// sample), in one pass over the segment.
fn windowed_powers(x: &[f64], w: &[f64], nu: [f64; 2]) -> [f64; 2] {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    // The phasors e^{−2πi ν j} by rotation (|·| stays 1 to rounding over a segment).
    let step = nu.map(|v| ((2.0 * PI * v).cos(), -(2.0 * PI * v).sin()));
    let mut phasor = [(1.0, 0.0); 2];
    let mut sum = [(0.0, 0.0); 2];
    for (v, wj) in x.iter().zip(w) {
        let a = (v - mean) * wj;
        for ((re, im), ((pr, pi), (c, s))) in sum.iter_mut().zip(phasor.iter_mut().zip(step)) {
            *re += a * *pr;
            *im += a * *pi;
            (*pr, *pi) = (*pr * c - *pi * s, *pr * s + *pi * c);
        }
    }
    sum.map(|(re, im)| re * re + im * im)
}

/// The least-squares fit of y = a + b t + c t² (t centred and scaled): the fraction of y's
/// variance it explains, the range of the fitted values and their rise to the highest from
/// both ends (the lesser); None for fewer than 4 points or a constant y.
fn quadratic_trend(t: &[f64], y: &[f64]) -> Option<(f64, f64, f64)> {
    let n = y.len();
    if n < 4 {
        return None;
    }
    let t_mean = t.iter().sum::<f64>() / n as f64;
    let t_scale = t
        .iter()
        .map(|v| (v - t_mean).abs())
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    let u: Vec<f64> = t.iter().map(|v| (v - t_mean) / t_scale).collect();
    let x = nalgebra::DMatrix::from_fn(n, 3, |i, j| u[i].powi(j as i32));
    let yv = nalgebra::DVector::from_column_slice(y);
    let coef = x.clone().svd(true, true).solve(&yv, 1e-12).ok()?;
    let fitted = &x * coef;
    let y_mean = y.iter().sum::<f64>() / n as f64;
    let total: f64 = y.iter().map(|v| (v - y_mean).powi(2)).sum();
    if total.is_nan() || total <= 0.0 {
        return None;
    }
    let residual: f64 = y
        .iter()
        .zip(fitted.iter())
        .map(|(a, b)| (a - b).powi(2))
        .sum();
    let (lo, hi) = fitted
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    let turn = (hi - fitted[0]).min(hi - fitted[n - 1]);
    Some(((1.0 - residual / total).clamp(0.0, 1.0), hi - lo, turn))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// White noise through a lightly damped resonator at `f_hz` (the AR(2) recursion of a
    /// sampled single-degree-of-freedom mode).
    fn resonator(e: &[f64], f_hz: f64, xi: f64, fs: f64) -> Vec<f64> {
        let w = 2.0 * PI * f_hz / fs;
        let r = (-xi * w).exp();
        let (a1, a2) = (2.0 * r * (w * (1.0 - xi * xi).sqrt()).cos(), -r * r);
        let mut y = vec![0.0; e.len()];
        for j in 0..e.len() {
            y[j] = e[j]
                + if j >= 1 { a1 * y[j - 1] } else { 0.0 }
                + if j >= 2 { a2 * y[j - 2] } else { 0.0 };
        }
        y
    }

    fn signals(ch: &[&[f64]]) -> Option<PairDrift> {
        pair_drift(
            StructureSignals {
                channels: ch,
                fs_hz: 128.0,
            },
            9.0,
            10.5,
            8,
        )
    }

    /// Under a stationary pair (two modes driven by independent white noise, lightly damped
    /// and not, at several levels) the share never turns by half the detector's threshold.
    /// (The tail probability is only nominal there: a mode damped at 1 % remembers its
    /// response for about 1/(2πξf) = 1.8 s, longer than a segment, so neighbouring
    /// segments' powers correlate and more than 5 % of draws fall below 0.05; which is why
    /// the decision leans on the turn.)
    #[test]
    fn a_stationary_pair_does_not_turn() {
        let fs = 128.0;
        let n = (120.0 * fs) as usize;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let c = crate::DetectionCriteria::default();
        let mut worst: f64 = 0.0;
        for k in 0..120 {
            let xi = [0.005, 0.01, 0.02, 0.05][k % 4];
            let level = [0.1, 0.7, 3.0][k % 3];
            let mut noise =
                || -> Vec<f64> { (0..n).map(|_| StandardNormal.sample(&mut rng)).collect() };
            let (e1, e2) = (noise(), noise());
            let a = resonator(&e1, 9.0, xi, fs);
            let b = resonator(&e2, 10.5, xi, fs);
            let x: Vec<f64> = a.iter().zip(&b).map(|(u, v)| u + level * v).collect();
            let d = signals(&[x.as_slice()]).expect("segments");
            assert_eq!(d.segments, 179, "{d:?}");
            worst = worst.max(d.turn_np);
        }
        assert!(worst < 0.5 * c.drift_min_turn_np, "turn {worst:.2} nepers");
    }

    /// The trend against closed forms: an exact parabola peaking mid-record is explained
    /// entirely and turns by its height over its ends; a straight line (a free decay's
    /// share, its modes dying out at different rates) does not turn.
    #[test]
    fn the_trend_turns_for_a_hump_and_not_for_a_line() {
        let t: Vec<f64> = (0..21).map(|k| k as f64).collect();
        let hump: Vec<f64> = t.iter().map(|&x| 5.0 - 0.02 * (x - 10.0).powi(2)).collect();
        let (r2, swing, turn) = quadratic_trend(&t, &hump).expect("a trend");
        assert!((r2 - 1.0).abs() < 1e-12, "{r2}");
        assert!(
            (swing - 2.0).abs() < 1e-9 && (turn - 2.0).abs() < 1e-9,
            "{swing} {turn}"
        );
        let line: Vec<f64> = t.iter().map(|&x| 1.0 - 0.3 * x).collect();
        let (r2, swing, turn) = quadratic_trend(&t, &line).expect("a trend");
        assert!(
            (r2 - 1.0).abs() < 1e-12 && (swing - 6.0).abs() < 1e-9,
            "{r2} {swing}"
        );
        assert!(turn.abs() < 1e-9, "{turn}");
    }

    /// The closed-form tail against a simulation: under independent Gaussian scatter about
    /// a constant, 5 % of draws have a tail probability below 0.05 (4,000 draws of 12
    /// points: 200 ± 14 expected).
    #[test]
    fn the_trend_tail_probability_is_uniform_under_white_scatter() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let t: Vec<f64> = (0..12).map(|k| k as f64).collect();
        let below = (0..4000)
            .filter(|_| {
                let y: Vec<f64> = t.iter().map(|_| StandardNormal.sample(&mut rng)).collect();
                let (r2, _, _) = quadratic_trend(&t, &y).expect("a trend");
                trend_tail_probability(r2, t.len()) < 0.05
            })
            .count();
        assert!((158..=242).contains(&below), "{below} of 4000 below 0.05");
    }

    /// A free decay's pair (two modes ringing down from a blow at different rates, into
    /// white noise that they reach within the record or not) bends its share, but does not
    /// turn by the free-decay threshold: the share moves one way, then flattens at the noise
    /// (measured: at most 3.2 nepers over these 12 records).
    #[test]
    fn a_free_decays_pair_does_not_turn_by_the_free_decay_threshold() {
        let fs = 128.0;
        let n = (20.0 * fs) as usize;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(10);
        let c = crate::DetectionCriteria::default();
        let mut worst: f64 = 0.0;
        for (xi_lo, xi_hi) in [(0.003, 0.0075), (0.0075, 0.003), (0.01, 0.03), (0.03, 0.01)] {
            for noise in [1e-3, 1e-2, 1e-1] {
                let x: Vec<f64> = (0..n)
                    .map(|j| {
                        let t = j as f64 / fs;
                        let decay = |f: f64, xi: f64| {
                            let w = 2.0 * PI * f;
                            (-xi * w * t).exp() * (w * t).sin()
                        };
                        let e: f64 = StandardNormal.sample(&mut rng);
                        decay(9.0, xi_lo) + decay(10.5, xi_hi) + noise * e
                    })
                    .collect();
                if let Some(d) = signals(&[x.as_slice()]) {
                    worst = worst.max(d.turn_np);
                }
            }
        }
        assert!(
            worst < c.drift_min_turn_free_decay_np,
            "turn {worst:.2} nepers"
        );
    }

    /// One mode whose frequency falls from 10.5 to 9 Hz towards mid-record and returns (a
    /// mass crossing the span) takes turns at the two frequencies: a tiny tail probability
    /// and a share that moves many-fold.
    #[test]
    fn a_swept_mode_drifts() {
        let fs = 128.0;
        let n = (60.0 * fs) as usize;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        let mut phase = 0.0;
        let swept: Vec<f64> = (0..n)
            .map(|j| {
                let t = j as f64 / n as f64;
                let f = 10.5 - 1.5 * (PI * t).sin().powi(2);
                phase += 2.0 * PI * f / fs;
                let e: f64 = StandardNormal.sample(&mut rng);
                phase.sin() + 0.05 * e
            })
            .collect();
        let d = signals(&[swept.as_slice()]).expect("segments");
        assert!(d.p_value < 1e-6 && d.turn_np > 3.0, "{d:?}");
    }
}
