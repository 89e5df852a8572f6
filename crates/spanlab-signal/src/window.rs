//! Tapering windows and detrending, with scipy.signal's definitions.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

/// A window shape. `periodic` windows (the default, scipy's `fftbins=True`) are the first n
/// points of an (n+1)-point symmetric window, the right choice for spectral analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Window {
    /// Hann (raised cosine), periodic.
    #[default]
    Hann,
    /// Hann, symmetric (both end points zero).
    HannSymmetric,
    /// Hamming (0.54 − 0.46 cos), periodic.
    Hamming,
    /// Blackman (0.42 − 0.5 cos + 0.08 cos 2·), periodic.
    Blackman,
    /// Rectangular (boxcar).
    Rectangular,
}

impl Window {
    /// The n window coefficients.
    pub fn coefficients(self, n: usize) -> Vec<f64> {
        if n == 1 {
            return vec![1.0];
        }
        let (symmetric, a) = match self {
            Window::Hann => (false, [0.5, 0.5, 0.0]),
            Window::HannSymmetric => (true, [0.5, 0.5, 0.0]),
            Window::Hamming => (false, [0.54, 0.46, 0.0]),
            Window::Blackman => (false, [0.42, 0.5, 0.08]),
            Window::Rectangular => return vec![1.0; n],
        };
        let m = if symmetric { n - 1 } else { n } as f64;
        (0..n)
            .map(|k| {
                let x = 2.0 * PI * k as f64 / m;
                a[0] - a[1] * x.cos() + a[2] * (2.0 * x).cos()
            })
            .collect()
    }
}

/// Trend removed from each segment before its transform.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Detrend {
    /// Keep the data as it is.
    None,
    /// Subtract the mean (scipy's `'constant'`, its default).
    #[default]
    Mean,
    /// Subtract the least-squares straight line.
    Linear,
}

/// Σx with eight independent partial sums (no serial dependency chain; also a little more
/// accurate than one running sum).
fn sum(x: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let chunks = x.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v;
        }
    }
    acc.iter().sum::<f64>() + rest.iter().sum::<f64>()
}

impl Detrend {
    /// The trend of `x` as (a, b, i_mid): x_i ≈ a + b (i − i_mid).
    pub fn line(self, x: &[f64]) -> (f64, f64, f64) {
        let n = x.len();
        let mid = (n as f64 - 1.0) / 2.0;
        match self {
            Detrend::None => (0.0, 0.0, mid),
            Detrend::Mean => (sum(x) / n.max(1) as f64, 0.0, mid),
            Detrend::Linear => {
                let ym = sum(x) / n.max(1) as f64;
                let (mut sxy, mut sxx) = (0.0, 0.0);
                for (i, y) in x.iter().enumerate() {
                    let d = i as f64 - mid;
                    sxy += d * (y - ym);
                    sxx += d * d;
                }
                (ym, if sxx > 0.0 { sxy / sxx } else { 0.0 }, mid)
            }
        }
    }

    /// Removes the trend from `x` in place.
    pub fn apply(self, x: &mut [f64]) {
        let (a, b, mid) = self.line(x);
        for (i, v) in x.iter_mut().enumerate() {
            *v -= a + b * (i as f64 - mid);
        }
    }
}
