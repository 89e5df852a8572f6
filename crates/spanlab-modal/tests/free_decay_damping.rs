//! SSI-cov on a free decay (a hammer test's response) against its closed form: two modes
//! of different shape at two stations, lightly damped as a bare span and the paper's
//! as-built TMD pair are, 20 s at 128 Hz from the blow, white sensor noise. The damping is
//! the modes' own within a few percent; with the stationary records' unbiased lag window,
//! a 0.3 % mode at 3 Hz read about a third of its damping (its correlations' sums shorten
//! with the lag).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use spanlab_modal::{Excitation, ModalOptions, identify_modes};

/// x(t) = Σ_m φ_m e^{−ξ_m ω_m t} cos(ω_m √(1 − ξ_m²) t), t = k / fs, plus white Gaussian
/// noise of standard deviation `noise` (seeded).
fn free_decay(modes: &[(f64, f64, [f64; 2])], fs: f64, seconds: f64, noise: f64) -> Vec<Vec<f64>> {
    let n = (fs * seconds) as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let normal = Normal::new(0.0, noise).expect("normal");
    (0..2)
        .map(|c| {
            (0..n)
                .map(|k| {
                    let t = k as f64 / fs;
                    let x: f64 = modes
                        .iter()
                        .map(|&(f, xi, shape)| {
                            let w = 2.0 * std::f64::consts::PI * f;
                            shape[c] * (-xi * w * t).exp() * (w * (1.0 - xi * xi).sqrt() * t).cos()
                        })
                        .sum();
                    x + normal.sample(&mut rng)
                })
                .collect()
        })
        .collect()
}

#[test]
fn a_free_decays_modes_keep_their_damping() {
    let modes = [(3.0, 0.003, [1.0, 0.6]), (5.0, 0.0075, [0.7, -1.0])];
    let fs = 128.0;
    let data = free_decay(&modes, fs, 20.0, 1e-3);
    let views: Vec<&[f64]> = data.iter().map(Vec::as_slice).collect();
    let r = identify_modes(
        &["a0".to_string(), "a1".to_string()],
        &views,
        fs,
        &ModalOptions {
            band_hz: Some((1.0, 20.0)),
            excitation: Excitation::FreeDecay,
            ..ModalOptions::default()
        },
    )
    .expect("modes");
    assert_eq!(r.excitation, Excitation::FreeDecay);
    for &(f, xi, _) in &modes {
        let m = r.nearest(f).expect("a mode");
        let got = m.damping_ratio.expect("a damping");
        assert!(
            (m.frequency_hz / f - 1.0).abs() < 0.002 && (got / xi - 1.0).abs() < 0.05,
            "{f} Hz at {xi}: got {:.4} Hz at {got:.5} (all: {:?})",
            m.frequency_hz,
            r.modes
                .iter()
                .map(|m| (m.frequency_hz, m.damping_ratio))
                .collect::<Vec<_>>()
        );
    }
}
