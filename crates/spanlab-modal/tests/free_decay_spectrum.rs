//! The free decay's whole-record spectrum against the closed form of a damped sinusoid's
//! DFT (a geometric series), and its first singular vector against the channels' shape.

use spanlab_modal::{C64, free_decay_spectrum, mac};

/// DFT at line k of x_n = e^{−σ n Δt} cos(ω n Δt), n = 0..N−1: with a = e^{(−σ + iω)Δt},
/// ½ Σ (a zₖ)ⁿ + ½ Σ (ā zₖ)ⁿ, zₖ = e^{−2πik/N}, each sum (1 − (a zₖ)^N) / (1 − a zₖ).
fn closed_form(k: usize, n: usize, sigma: f64, omega: f64, dt: f64) -> C64 {
    let z = C64::from_polar(1.0, -2.0 * std::f64::consts::PI * k as f64 / n as f64);
    let geometric = |a: C64| {
        let r = a * z;
        (C64::new(1.0, 0.0) - r.powu(n as u32)) / (C64::new(1.0, 0.0) - r)
    };
    let a = C64::from_polar((-sigma * dt).exp(), omega * dt);
    0.5 * (geometric(a) + geometric(a.conj()))
}

#[test]
fn lines_are_the_decays_dft_at_k_over_t() {
    // 1000 samples at 50 Hz (not a power of two): 4.3 Hz, 3 % damping.
    let (fs, n) = (50.0, 1000usize);
    let dt = 1.0 / fs;
    let (f, xi) = (4.3, 0.03);
    let omega_n = 2.0 * std::f64::consts::PI * f;
    let sigma = xi * omega_n;
    let omega = omega_n * (1.0 - xi * xi).sqrt();
    let x: Vec<f64> = (0..n)
        .map(|j| (-sigma * j as f64 * dt).exp() * (omega * j as f64 * dt).cos())
        .collect();
    let s = free_decay_spectrum(&[&x], fs).expect("a spectrum");
    assert_eq!(s.segments, 1);
    assert!((s.effective_segments - 1.0).abs() < 1e-12);
    assert!((s.resolution_hz - fs / n as f64).abs() < 1e-12);
    assert_eq!(s.freqs_hz.len(), n / 2 + 1);
    let peak = s.values[0]
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(k, _)| k)
        .expect("lines");
    assert!(
        (s.freqs_hz[peak] - f).abs() <= s.resolution_hz,
        "peak at line {peak}"
    );
    // Line 0 is left out: the spectrum removes the record's mean, which changes only it.
    for k in 1..n / 2 {
        assert!((s.freqs_hz[k] - k as f64 * fs / n as f64).abs() < 1e-9);
        // One-sided density of a rectangular window: 2 |X|² / (fs N).
        let want = 2.0 * closed_form(k, n, sigma, omega, dt).norm_sqr() / (fs * n as f64);
        let got = s.values[0][k];
        assert!(
            (got - want).abs() <= 1e-9 * want.max(1e-12),
            "line {k}: {got} against {want}"
        );
    }
}

#[test]
fn two_channels_of_one_shape_give_that_shape_and_the_summed_power() {
    let (fs, n) = (64.0, 640usize);
    let dt = 1.0 / fs;
    let omega = 2.0 * std::f64::consts::PI * 6.0;
    let sigma = 0.02 * omega;
    let x: Vec<f64> = (0..n)
        .map(|j| (-sigma * j as f64 * dt).exp() * (omega * j as f64 * dt).sin())
        .collect();
    let (a, b) = (1.0, -0.4);
    let c1: Vec<f64> = x.iter().map(|v| a * v).collect();
    let c2: Vec<f64> = x.iter().map(|v| b * v).collect();
    let s = free_decay_spectrum(&[&c1, &c2], fs).expect("a spectrum");
    let single = free_decay_spectrum(&[&x], fs).expect("a spectrum");
    let shape = [C64::new(a, 0.0), C64::new(b, 0.0)];
    for k in 1..n / 2 {
        // Rank one: s₁ is the channels' summed power, s₂ nothing, u₁ the shape.
        let want = (a * a + b * b) * single.values[0][k];
        assert!((s.values[0][k] - want).abs() <= 1e-9 * want, "line {k}");
        assert!(
            s.values[1][k] <= 1e-9 * want,
            "line {k}: s₂ {}",
            s.values[1][k]
        );
        assert!(mac(&s.first_vectors[k], &shape) > 1.0 - 1e-9, "line {k}");
    }
}
