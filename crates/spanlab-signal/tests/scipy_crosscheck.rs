//! Cross-check against scipy.signal: the same samples through periodogram, welch and
//! spectrogram with the same parameters must agree to 1e-9 relative.
//!
//! Python comes from `SPANLAB_PYTHON` (set by `.ci/run`, which installs numpy and scipy in a
//! virtual environment), else `python3`. Without scipy the test prints a notice and passes,
//! except under CI (`CI=true`), where it fails.

use std::process::Command;

use serde_json::json;
use spanlab_signal::{
    Average, Detrend, Length, SpectrogramConfig, Stft, WelchConfig, Window, periodogram, welch,
};

mod common;

/// The split pair, noise and a slow drift (to exercise the linear detrend).
fn samples(n: usize, fs: f64) -> Vec<f64> {
    common::record(
        n,
        fs,
        987654321,
        0.0,
        &[(0.02, 7.1, 0.0), (0.01, 14.4, 0.0)],
        0.001,
        0.003,
    )
}

fn scipy_name(w: Window) -> serde_json::Value {
    match w {
        Window::Hann => json!("hann"),
        Window::HannSymmetric => unreachable!("scipy's named windows are periodic"),
        Window::Hamming => json!("hamming"),
        Window::Blackman => json!("blackman"),
        Window::Rectangular => json!("boxcar"),
    }
}

fn detrend_name(d: Detrend) -> serde_json::Value {
    match d {
        Detrend::None => json!(false),
        Detrend::Mean => json!("constant"),
        Detrend::Linear => json!("linear"),
    }
}

#[test]
fn spectra_agree_with_scipy_signal() {
    let python = std::env::var("SPANLAB_PYTHON").unwrap_or_else(|_| "python3".into());
    let has_scipy = Command::new(&python)
        .args(["-c", "import scipy.signal"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !has_scipy {
        let msg = format!(
            "scipy cross-check skipped: `{python}` cannot import scipy.signal (set SPANLAB_PYTHON)"
        );
        assert!(std::env::var("CI").as_deref() != Ok("true"), "{msg}");
        eprintln!("{msg}");
        return;
    }
    let fs = 128.0;
    let x = samples(3001, fs);
    let mut cases = Vec::new();
    for window in [
        Window::Hann,
        Window::Hamming,
        Window::Blackman,
        Window::Rectangular,
    ] {
        for detrend in [Detrend::None, Detrend::Mean, Detrend::Linear] {
            let s = periodogram(&x, fs, window, detrend, None).expect("periodogram");
            cases.push(
                json!({"kind": "periodogram", "name": format!("periodogram {window:?} {detrend:?}"),
                "x": x, "fs": fs, "window": scipy_name(window), "detrend": detrend_name(detrend),
                "freqs": s.freqs_hz, "values": s.values, "tol": 1e-9}),
            );
        }
    }
    let s = periodogram(&x, fs, Window::Hann, Detrend::Mean, Some(4096)).expect("padded");
    cases.push(json!({"kind": "periodogram", "name": "periodogram hann nfft=4096", "x": x, "fs": fs,
        "window": "hann", "detrend": "constant", "nfft": 4096, "freqs": s.freqs_hz, "values": s.values, "tol": 1e-9}));
    for (average, nperseg, noverlap, nfft) in [
        (Average::Mean, 256, 128, None),
        (Average::Median, 256, 128, None),
        (Average::Mean, 500, 375, Some(1024)),
        (Average::Median, 333, 100, None),
    ] {
        let cfg = WelchConfig {
            window: Window::Hann,
            nperseg,
            noverlap: Some(noverlap),
            nfft,
            detrend: Detrend::Mean,
            average,
        };
        let s = welch(&x, fs, &cfg).expect("welch");
        cases.push(json!({"kind": "welch", "name": format!("welch {average:?} {nperseg}/{noverlap}/{nfft:?}"),
            "x": x, "fs": fs, "window": "hann", "nperseg": nperseg, "noverlap": noverlap, "nfft": nfft,
            "detrend": "constant", "average": if average == Average::Mean { "mean" } else { "median" },
            "freqs": s.freqs_hz, "values": s.values, "tol": 1e-9}));
    }
    for (window, nperseg, noverlap, nfft, detrend) in [
        (Window::Hann, 128, 120, None, Detrend::Mean),
        (Window::Hamming, 100, 60, Some(256), Detrend::Linear),
        (Window::Blackman, 64, 0, None, Detrend::None),
    ] {
        let cfg = SpectrogramConfig {
            window,
            segment: Length::Samples(nperseg),
            overlap: Length::Samples(noverlap),
            nfft,
            detrend,
        };
        let s = Stft::new(&cfg, fs)
            .expect("plan")
            .spectrogram(&x)
            .expect("spectrogram");
        cases.push(json!({"kind": "spectrogram", "name": format!("spectrogram {window:?} {nperseg}/{noverlap}/{nfft:?} {detrend:?}"),
            "x": x, "fs": fs, "window": scipy_name(window), "nperseg": nperseg, "noverlap": noverlap, "nfft": nfft,
            "detrend": detrend_name(detrend), "freqs": s.freqs_hz, "times": s.times_s, "values": s.psd, "tol": 1e-9}));
    }
    let dir = std::env::temp_dir().join(format!("spanlab-scipy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let path = dir.join("cases.json");
    std::fs::write(&path, serde_json::to_string(&cases).expect("json")).expect("write cases");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scipy_crosscheck.py");
    let out = Command::new(&python)
        .arg(script)
        .arg(&path)
        .output()
        .expect("run python");
    let text = String::from_utf8_lossy(&out.stdout);
    println!("{text}{}", String::from_utf8_lossy(&out.stderr));
    let _ = std::fs::remove_dir_all(&dir);
    assert!(out.status.success(), "scipy disagrees:\n{text}");
}
