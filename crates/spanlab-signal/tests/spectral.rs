//! Spectral estimates against independent references: a naive DFT, Parseval's theorem, a sine
//! of known amplitude, closed-form frame layouts, and the sensor model's own definitions.

use std::f64::consts::PI;

use spanlab_signal::sensor::decimate;
use spanlab_signal::{
    Average, Detrend, Length, PeakOptions, RidgeOptions, SensorModel, SignalError,
    SpectrogramConfig, Stft, WelchConfig, Window, energy, find_peaks, paper_psd, periodogram,
    track_ridges, welch,
};

mod common;

/// Two sines (the split pair) on an offset, with a little noise.
fn signal(n: usize, fs: f64) -> Vec<f64> {
    common::record(
        n,
        fs,
        12345,
        0.3,
        &[(0.01, 7.1, 0.0), (0.004, 14.4, 0.3 + PI / 2.0)],
        0.0,
        0.002,
    )
}

fn rel_max(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn periodogram_matches_a_naive_dft() {
    let fs = 128.0;
    let x = signal(250, fs);
    let got = periodogram(&x, fs, Window::Hann, Detrend::Mean, None).expect("psd");
    // The naive reference: detrend, window, O(n²) DFT, density scaling, one-sided doubling.
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let w: Vec<f64> = (0..n)
        .map(|k| 0.5 - 0.5 * (2.0 * PI * k as f64 / n as f64).cos())
        .collect();
    let s2: f64 = w.iter().map(|v| v * v).sum();
    let want: Vec<f64> = (0..=n / 2)
        .map(|k| {
            let (mut re, mut im) = (0.0, 0.0);
            for (j, (xv, wv)) in x.iter().zip(&w).enumerate() {
                let a = -2.0 * PI * (k * j) as f64 / n as f64;
                re += (xv - mean) * wv * a.cos();
                im += (xv - mean) * wv * a.sin();
            }
            let p = (re * re + im * im) / (fs * s2);
            if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                p
            } else {
                2.0 * p
            }
        })
        .collect();
    assert!(rel_max(&got.values, &want) < 1e-12);
    assert!((got.freqs_hz[1] - fs / n as f64).abs() < 1e-12);
}

#[test]
fn parseval_holds_for_the_density_and_the_papers_psd() {
    let fs = 128.0;
    for n in [256usize, 255] {
        let x = signal(n, fs);
        let s = periodogram(&x, fs, Window::Rectangular, Detrend::None, None).expect("psd");
        let mean_sq = x.iter().map(|v| v * v).sum::<f64>() / n as f64;
        let total: f64 = s.values.iter().sum::<f64>() * s.df_hz();
        assert!((total - mean_sq).abs() < 1e-12 * mean_sq, "n = {n}");
        // The paper's |F|²/N over all N bins sums to Σx²: fold the one-sided half back.
        let p = paper_psd(&x, fs).expect("paper psd");
        let folded: f64 = p
            .values
            .iter()
            .enumerate()
            .map(|(k, v)| {
                if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                    *v
                } else {
                    2.0 * v
                }
            })
            .sum();
        let sum_sq = energy::sum_sq(&x);
        assert!((folded - sum_sq).abs() < 1e-12 * sum_sq);
    }
}

#[test]
fn a_sine_of_amplitude_a_carries_a_squared_over_two() {
    let fs = 128.0;
    let a = 0.03;
    for f0 in [7.0, 7.13, 14.4] {
        let x: Vec<f64> = (0..128 * 64)
            .map(|k| a * (2.0 * PI * f0 * k as f64 / fs).sin())
            .collect();
        for window in [Window::Hann, Window::Hamming, Window::Blackman] {
            let s = welch(
                &x,
                fs,
                &WelchConfig {
                    window,
                    nperseg: 1024,
                    ..WelchConfig::default()
                },
            )
            .expect("welch");
            let power = energy::band_power(&s, f0 - 1.0, f0 + 1.0);
            assert!(
                (power / (a * a / 2.0) - 1.0).abs() < 0.01,
                "{f0} Hz {window:?}: {power}"
            );
            let peak = find_peaks(&s.freqs_hz, &s.values, &PeakOptions::default())[0];
            assert!(
                (peak.freq_hz - f0).abs() < 0.01,
                "{f0} Hz: peak at {}",
                peak.freq_hz
            );
        }
    }
}

#[test]
fn welch_mean_and_median_estimate_white_noise_level() {
    let fs = 128.0;
    let model = SensorModel {
        resolution_bits: 0,
        ..SensorModel::default()
    };
    let x = model.measure(&vec![0.0; 128 * 600], fs, 7).expect("noise");
    let sigma = model.noise_rms_m_per_s2();
    let level = 2.0 * sigma * sigma / fs;
    for average in [Average::Mean, Average::Median] {
        let s = welch(
            &x,
            fs,
            &WelchConfig {
                nperseg: 256,
                average,
                ..WelchConfig::default()
            },
        )
        .expect("welch");
        let interior = &s.values[5..s.values.len() - 5];
        let mean = interior.iter().sum::<f64>() / interior.len() as f64;
        assert!(
            (mean / level - 1.0).abs() < 0.03,
            "{average:?}: {mean} vs {level}"
        );
    }
}

#[test]
fn spectrogram_keeps_the_papers_resolution_at_any_rate() {
    for (fs, nperseg, noverlap) in [
        (128.0, 128, 120),
        (51200.0 / 7.0, 7314, 6857),
        (400.0, 400, 375),
    ] {
        let stft = Stft::new(&SpectrogramConfig::default(), fs).expect("plan");
        assert_eq!(
            (stft.nperseg(), stft.noverlap()),
            (nperseg, noverlap),
            "fs {fs}"
        );
    }
    let cfg = SpectrogramConfig {
        segment: Length::Samples(128),
        overlap: Length::Samples(120),
        ..SpectrogramConfig::default()
    };
    let mut stft = Stft::new(&cfg, 128.0).expect("plan");
    let x = signal(2560, 128.0);
    let s = stft.spectrogram(&x).expect("spectrogram");
    // scipy: (n − noverlap) / step frames, centred at (nperseg/2 + k·step)/fs.
    assert_eq!(s.times_s.len(), (2560 - 120) / 8);
    assert!(
        (s.times_s[0] - 0.5).abs() < 1e-12
            && (s.times_s[1] - s.times_s[0] - 8.0 / 128.0).abs() < 1e-12
    );
    // Streaming gives the same frames.
    let mut rows = Vec::new();
    stft.for_each_frame(&x, |_, p| rows.extend_from_slice(p))
        .expect("stream");
    assert_eq!(rows, s.psd);
}

#[test]
fn ridges_follow_a_stepped_sine() {
    let fs = 128.0;
    let steps = [6.0, 8.0, 10.0, 12.0];
    let x: Vec<f64> = (0..(128 * 40))
        .map(|k| {
            let t = k as f64 / fs;
            let f = steps[((t / 10.0) as usize).min(3)];
            (2.0 * PI * f * t).sin()
        })
        .collect();
    let mut stft = Stft::new(&SpectrogramConfig::default(), fs).expect("plan");
    let s = stft.spectrogram(&x).expect("spectrogram");
    let ridges = track_ridges(&s, &RidgeOptions::default());
    // One ridge follows the drive through its steps; nothing else lives long.
    let main = &ridges[0];
    assert!(main.start_s() < 1.0 && main.end_s() > 39.0);
    for (i, f) in steps.iter().enumerate() {
        let t_mid = 10.0 * i as f64 + 5.0;
        let k = main
            .times_s
            .iter()
            .position(|t| *t >= t_mid)
            .expect("frame");
        assert!(
            (main.freqs_hz[k] - f).abs() < 0.05,
            "at {t_mid} s: {} vs {f}",
            main.freqs_hz[k]
        );
    }
    assert!(
        ridges[1..]
            .iter()
            .all(|r| r.times_s.len() < main.times_s.len() / 4)
    );
}

#[test]
fn sensor_model_noise_quantisation_clipping_and_decimation() {
    let m = SensorModel::default();
    assert!((m.noise_rms_m_per_s2() - 25e-6 * 9.80665 * 8.0).abs() < 1e-15);
    assert!((m.lsb_m_per_s2() - 16.0 * 9.80665 / 1048576.0).abs() < 1e-18);
    let y = m.measure(&[1000.0, -1000.0, 0.0], 128.0, 0).expect("clip");
    assert!(
        (y[0] - 8.0 * 9.80665).abs() < m.lsb_m_per_s2()
            && (y[1] + 8.0 * 9.80665).abs() < m.lsb_m_per_s2()
    );
    for v in &y {
        assert!(((v / m.lsb_m_per_s2()).round() * m.lsb_m_per_s2() - v).abs() < 1e-12);
    }
    // Decimating 1024 Hz → 128 Hz keeps a 10 Hz sine and removes a 100 Hz one (aliasing to 28 Hz).
    let fine: Vec<f64> = (0..1024 * 8)
        .map(|k| {
            let t = k as f64 / 1024.0;
            (2.0 * PI * 10.0 * t).sin() + (2.0 * PI * 100.0 * t).sin()
        })
        .collect();
    let coarse = decimate(&fine, 8);
    let s = periodogram(&coarse[64..960], 128.0, Window::Hann, Detrend::Mean, None).expect("psd");
    let keep = energy::band_power(&s, 9.0, 11.0);
    let alias = energy::band_power(&s, 27.0, 29.0);
    assert!(
        (keep / 0.5 - 1.0).abs() < 0.02 && alias < 1e-6 * keep,
        "{keep} {alias}"
    );
    assert!(m.measure(&fine, 1000.0, 0).is_err());
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    assert_eq!(
        welch(&[0.0; 100], 128.0, &WelchConfig::default()),
        Err(SignalError::TooShort {
            samples: 100,
            window: 256
        })
    );
    assert!(matches!(
        periodogram(
            &[0.0, f64::NAN, 1.0],
            128.0,
            Window::Hann,
            Detrend::Mean,
            None
        ),
        Err(SignalError::NonFinite { index: 1, .. })
    ));
    let cfg = SpectrogramConfig {
        overlap: Length::Seconds(2.0),
        ..SpectrogramConfig::default()
    };
    assert!(Stft::new(&cfg, 128.0).is_err());
}

/// A Welch PSD of Hann segments of `nperseg`, padded 2× (as the analysis takes it).
fn padded_psd(x: &[f64], fs: f64, nperseg: usize) -> spanlab_signal::Spectrum {
    welch(
        x,
        fs,
        &WelchConfig {
            nperseg,
            nfft: Some(2 * nperseg),
            ..WelchConfig::default()
        },
    )
    .expect("psd")
}

#[test]
fn free_decay_gives_back_the_damping_of_a_decaying_mode() {
    use spanlab_signal::{free_decay_damping, lowest_peak_hz};
    let fs = 1000.0;
    for (f, xi) in [(12.05, 0.01), (5.0, 0.02), (40.0, 0.005)] {
        let w = 2.0 * PI * f;
        let wd = w * (1.0f64 - xi * xi).sqrt();
        // Rest, an impact at 1 s, then the decay of two modes with a little noise.
        let x: Vec<f64> = (0..(fs as usize * 12))
            .enumerate()
            .map(|(k, _)| {
                let t = k as f64 / fs - 1.0;
                let noise = 1e-4 * (((k * 7919) % 1000) as f64 / 1000.0 - 0.5);
                if t < 0.0 {
                    noise
                } else {
                    (-xi * w * t).exp() * (wd * t).sin()
                        + 0.3 * (-0.01 * 6.0 * w * t).exp() * (6.0 * wd * t).sin()
                        + noise
                }
            })
            .collect();
        let d = free_decay_damping(&x, fs, f, 0.15)
            .expect("decay")
            .expect("fit");
        assert!(
            (d.damping_ratio / xi - 1.0).abs() < 0.05,
            "{f} Hz: {} vs {xi} ({d:?})",
            d.damping_ratio
        );
        assert!(d.r_squared > 0.99, "{f} Hz: r² {}", d.r_squared);
        let nperseg = 4 * fs as usize;
        let psd = padded_psd(&x, fs, nperseg);
        let f0 = lowest_peak_hz(&psd, 1.0, 400.0, 10.0, fs / nperseg as f64).expect("peak");
        assert!((f0 - f).abs() < 0.1, "fundamental {f0} vs {f}");
    }
}

#[test]
fn a_pure_tones_fundamental_is_the_tone_not_its_windows_side_lobe() {
    use spanlab_signal::lowest_peak_hz;
    // 7 Hz for 12 s at 100 Hz; 4 s Hann segments (0.25 Hz) on a 2× padded FFT (0.125 Hz
    // lines): the first side lobe, 2.5 resolutions below at −31.5 dB, is a peak 10 dB
    // prominent and within 40 dB of the tone (before: the fundamental read 6.37 Hz).
    let fs = 100.0;
    let x: Vec<f64> = (0..1200)
        .map(|k| (2.0 * PI * 7.0 * k as f64 / fs).sin())
        .collect();
    let nperseg = 400;
    let psd = padded_psd(&x, fs, nperseg);
    let f0 = lowest_peak_hz(&psd, 1.0, 40.0, 10.0, fs / nperseg as f64).expect("peak");
    assert!((f0 - 7.0).abs() < 0.01, "{f0}");
    // Read on the lines alone (resolution 0: nothing is leakage) it is the side lobe.
    let lobe = lowest_peak_hz(&psd, 1.0, 40.0, 10.0, 0.0).expect("peak");
    assert!((lobe - 6.375).abs() < 0.05, "{lobe}");
}

#[test]
fn cross_spectra_hold_each_welch_psd_on_the_diagonal_and_scale_exactly() {
    use spanlab_signal::cross_spectral_matrix;
    let fs = 128.0;
    let x = signal(4096, fs);
    // y = −2 x delayed by nothing plus an independent tone: G_yx = −2 G_xx exactly.
    let tone: Vec<f64> = (0..x.len())
        .map(|k| (2.0 * PI * 31.0 * k as f64 / fs).sin())
        .collect();
    let y: Vec<f64> = x.iter().zip(&tone).map(|(a, t)| -2.0 * a + t).collect();
    let cfg = WelchConfig {
        nperseg: 512,
        ..WelchConfig::default()
    };
    let g = cross_spectral_matrix(&[&x, &y], fs, &cfg).expect("csd");
    let px = welch(&x, fs, &cfg).expect("welch");
    let py = welch(&y, fs, &cfg).expect("welch");
    assert_eq!(g.freqs_hz, px.freqs_hz);
    let scale = px.values.iter().fold(0.0f64, |m, v| m.max(*v));
    for k in 0..g.freqs_hz.len() {
        let m = g.matrix(k);
        assert!((m[0].re - px.values[k]).abs() < 1e-12 * scale && m[0].im.abs() < 1e-15 * scale);
        assert!((m[3].re - py.values[k]).abs() < 1e-11 * scale);
        // Hermitian.
        assert!((m[1] - m[2].conj()).norm() < 1e-12 * scale);
    }
    // Away from the tone the cross-spectrum is −2 G_xx (the tone is orthogonal there).
    let k = (7.1 / fs * 512.0).round() as usize;
    let m = g.matrix(k);
    assert!((m[2].re / m[0].re + 2.0).abs() < 1e-3, "{:?}", m[2]);
}

#[test]
fn the_effective_segment_count_is_the_count_when_stationary_and_one_for_a_lone_burst() {
    use spanlab_signal::cross_spectral_matrix;
    let fs = 128.0;
    let cfg = WelchConfig {
        nperseg: 256,
        ..WelchConfig::default()
    };
    // 4096 samples in half-overlapping 256-sample segments: (4096 − 256)/128 + 1 = 31.
    let x = signal(4096, fs);
    let g = cross_spectral_matrix(&[&x], fs, &cfg).expect("csd");
    assert_eq!(g.segments, 31);
    assert!(g.effective_segments > 0.9 * 31.0 && g.effective_segments <= 31.0 + 1e-9);
    // One 64-sample burst at the middle of segment 10 (its window's peak), silence elsewhere:
    // the segments 9 and 11 see its edges through their windows' tails, so the count is
    // (Σ E)² / Σ E² of three energies, the middle one dominant.
    let mut burst = vec![0.0; 4096];
    for (k, v) in burst[10 * 128 + 96..10 * 128 + 160].iter_mut().enumerate() {
        *v = (2.0 * PI * 9.0 * k as f64 / fs).sin();
    }
    let g = cross_spectral_matrix(&[&burst], fs, &cfg).expect("csd");
    assert!(
        g.effective_segments >= 1.0 && g.effective_segments < 1.2,
        "{}",
        g.effective_segments
    );
}

#[test]
fn noise_streams_are_a_stable_hash_of_record_and_channel() {
    use spanlab_signal::noise_stream;
    // FNV-1a 64 of "case-000001\0L1", computed independently (Python).
    assert_eq!(noise_stream("case-000001", "L1"), 10524159128488990478);
    assert_ne!(
        noise_stream("case-000001", "L1"),
        noise_stream("case-000001", "Q3")
    );
    assert_ne!(noise_stream("a", "bc"), noise_stream("ab", "c"));
}
