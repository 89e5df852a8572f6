//! A reproducible test record shared by the signal tests.

use std::f64::consts::PI;

/// `offset + Σ a_k sin(2π f_k t + φ_k) + slope·t + noise·u`, u uniform in [−1/2, 1/2) from a
/// seeded linear congruential generator, sampled at `fs` Hz.
pub fn record(
    n: usize,
    fs: f64,
    seed: u64,
    offset: f64,
    sines: &[(f64, f64, f64)],
    slope: f64,
    noise: f64,
) -> Vec<f64> {
    let mut state = seed;
    (0..n)
        .map(|k| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let t = k as f64 / fs;
            let s: f64 = sines
                .iter()
                .map(|(a, f, p)| a * (2.0 * PI * f * t + p).sin())
                .sum();
            offset + s + slope * t + noise * u
        })
        .collect()
}
