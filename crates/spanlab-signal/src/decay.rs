//! Single-mode estimates from a record: the fundamental (lowest prominent spectral peak)
//! and the damping ratio of a mode from its free decay.

use rustfft::num_complex::Complex64;
use serde::Serialize;

use crate::error::{SignalError, check_finite};
use crate::peaks::{PeakOptions, find_peaks};
use crate::spectrum::Spectrum;

/// The lowest peak of a spectrum (e.g. a Welch PSD) in [f_min, f_max] Hz whose prominence
/// is at least `min_prominence_db` and whose level is within 40 dB of the band's strongest
/// peak: a record's fundamental. A peak where a stronger one's Hann side lobes fall (2 to
/// 4.5 `resolution_hz` away, the window's 1/T, wider than the line spacing where the FFT is
/// padded; 25 to 48 dB below it: the lobes lie 2.5 and 3.5 resolutions out at −31.5 and
/// −41 dB) is that peak's window leakage, not a mode: a pure or barely damped tone shows
/// them, a damped mode's skirt hides them. None if the band holds no peak.
pub fn lowest_peak_hz(
    psd: &Spectrum,
    f_min_hz: f64,
    f_max_hz: f64,
    min_prominence_db: f64,
    resolution_hz: f64,
) -> Option<f64> {
    let peaks = find_peaks(
        &psd.freqs_hz,
        &psd.values,
        &PeakOptions {
            f_min_hz,
            f_max_hz,
            min_prominence_db,
            max_peaks: 64,
        },
    );
    let top = peaks.first()?.value;
    let leakage = |f_hz: f64, value: f64| {
        peaks.iter().any(|q| {
            let below_db = 10.0 * (q.value / value).log10();
            let away = (q.freq_hz - f_hz).abs() / resolution_hz;
            (25.0..=48.0).contains(&below_db) && (2.0..=4.5).contains(&away)
        })
    };
    peaks
        .iter()
        .filter(|p| p.value >= top * 1e-4 && !leakage(p.freq_hz, p.value))
        .map(|p| p.freq_hz)
        .fold(None, |m: Option<f64>, f| Some(m.map_or(f, |g| g.min(f))))
}

/// A damping estimate from a free decay.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Decay {
    /// Damping ratio ξ = σ / (2π f).
    pub damping_ratio: f64,
    /// Decay rate σ of the envelope A e^(−σ t), in 1/s.
    pub decay_rate_per_s: f64,
    /// Start and end of the fitted stretch, in s from the first sample.
    pub fit_start_s: f64,
    /// End of the fitted stretch.
    pub fit_end_s: f64,
    /// Coefficient of determination of the log-envelope fit.
    pub r_squared: f64,
}

/// The damping ratio of the mode at `freq_hz` from the free decay in `x`: the record is
/// band-passed to ±`rel_band` of the frequency (zero-phase, a raised-cosine mask in the
/// frequency domain), its
/// envelope is the modulus of the analytic signal (taken at every D-th sample, D a power of
/// two that leaves at least four envelope samples per 1/bandwidth), and ln(envelope) is
/// fitted with a line
/// from where the envelope has fallen to 80 % of its peak until it reaches ten times the
/// envelope's 10th percentile after the peak (the noise) or the record ends. ξ = σ / (2π f).
pub fn free_decay_damping(
    x: &[f64],
    fs_hz: f64,
    freq_hz: f64,
    rel_band: f64,
) -> Result<Option<Decay>, SignalError> {
    check_finite(x)?;
    let n = x.len();
    if n < 16 {
        return Err(SignalError::TooShort {
            samples: n,
            window: 16,
        });
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    // Zero-padded to at least twice the length: the band-pass is a linear, not a circular,
    // filter.
    let nfft = crate::plans::fft_length(2 * n);
    // The real signal's spectrum (bins 0..=nfft/2; the negative frequencies are masked
    // out below in any case).
    let fwd = crate::plans::real_forward(nfft);
    let mut real = fwd.make_input_vec();
    for (r, v) in real.iter_mut().zip(x) {
        *r = v - mean;
    }
    let mut half = fwd.make_output_vec();
    // Buffers come from the plan: lengths match, so this cannot fail.
    let _ = fwd.process(&mut real, &mut half);
    // Analytic signal of the band: positive frequencies only, doubled, under a raised-cosine
    // window centred on the mode (a smooth mask: no ringing in time). Its lines lie within
    // `span` bins: shifted down to 0 (which leaves the modulus as it is), an inverse FFT of
    // nfft/D points gives the envelope exactly at every D-th sample, D the largest power of
    // two that keeps 4 points a line of the band (the envelope is smooth over 1/bandwidth).
    let half_width = rel_band * freq_hz;
    let df = fs_hz / nfft as f64;
    let k_lo = (((freq_hz - half_width) / df).floor().max(1.0)) as usize;
    let k_hi = (((freq_hz + half_width) / df).ceil() as usize).min(nfft / 2 - 1);
    if k_hi < k_lo {
        return Ok(None);
    }
    let span = k_hi - k_lo + 1;
    let mut dec = 1;
    while nfft.is_multiple_of(2 * dec) && nfft / (2 * dec) >= 4 * span && 2 * dec <= n / 16 {
        dec *= 2;
    }
    let len = nfft / dec;
    let mut buf = vec![Complex64::new(0.0, 0.0); len];
    for k in k_lo..=k_hi {
        let d = (k as f64 * df - freq_hz) / half_width;
        if d.abs() < 1.0 {
            buf[k - k_lo] = half[k] * (1.0 + (std::f64::consts::PI * d).cos());
        }
    }
    crate::plans::complex_inverse(len).process(&mut buf);
    // env[j] is the envelope at sample j·dec.
    let env: Vec<f64> = buf[..n.div_ceil(dec)]
        .iter()
        .map(|c| c.norm() / nfft as f64)
        .collect();
    let m_env = env.len();
    let (k_peak, peak) = env
        .iter()
        .enumerate()
        .fold((0, 0.0f64), |m, (k, v)| if *v > m.1 { (k, *v) } else { m });
    if peak <= 0.0 {
        return Ok(None);
    }
    // The 10th percentile of the envelope after the peak (the element a sort would put
    // there, found in linear time).
    let mut after: Vec<f64> = env[k_peak..].to_vec();
    let tenth = after.len() / 10;
    let floor = 10.0 * *after.select_nth_unstable_by(tenth, f64::total_cmp).1;
    let Some(drop) = env[k_peak..].iter().position(|v| *v <= 0.8 * peak) else {
        return Ok(None);
    };
    let start = k_peak + drop.max(1);
    let stop = start
        + env[start..]
            .iter()
            .position(|v| *v <= floor.max(peak * 1e-6))
            .unwrap_or(m_env - start);
    // Leave the band-pass filter's time spread, 1/bandwidth, at each end.
    let guard = (fs_hz / (2.0 * rel_band * freq_hz) / dec as f64) as usize;
    let (a, b) = (start + guard, stop.saturating_sub(guard));
    if b <= a + 8 {
        return Ok(None);
    }
    let fs_env = fs_hz / dec as f64;
    let fit = line_fit(
        env.iter()
            .enumerate()
            .take(b)
            .skip(a)
            .map(|(k, e)| (k as f64 / fs_env, e.ln())),
    );
    let (sigma, r2) = (-fit.slope, fit.r_squared);
    Ok(Some(Decay {
        damping_ratio: sigma / (2.0 * std::f64::consts::PI * freq_hz),
        decay_rate_per_s: sigma,
        fit_start_s: a as f64 / fs_env,
        fit_end_s: b as f64 / fs_env,
        r_squared: r2,
    }))
}

/// A straight line fitted by least squares to points (t, y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    /// dy/dt.
    pub slope: f64,
    /// The share of y's variance the line explains (NaN where y or t does not vary).
    pub r_squared: f64,
}

/// The least-squares line through `points` (t, y): a decay's ln envelope or ln RMS against
/// time, whose slope is minus its decay rate.
pub fn line_fit(points: impl IntoIterator<Item = (f64, f64)>) -> LineFit {
    let (mut m, mut st, mut sy, mut stt, mut sty, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (t, y) in points {
        m += 1.0;
        st += t;
        sy += y;
        stt += t * t;
        sty += t * y;
        syy += y * y;
    }
    LineFit {
        slope: (m * sty - st * sy) / (m * stt - st * st),
        r_squared: (m * sty - st * sy).powi(2) / ((m * stt - st * st) * (m * syy - sy * sy)),
    }
}
