//! The model's frozen-time frequency trace as a test: does the spectrogram follow the bare
//! span's fundamental or the TMD system's split pair over the crossing?

use serde::{Deserialize, Serialize};
use spanlab_signal::{Spectrogram, to_db};

/// Frozen-time frequencies over a crossing, on the record's clock (t = 0 when the mass
/// enters), for the two hypotheses: the bare span's fundamental and the TMD system's pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Sample times in seconds, increasing.
    pub times_s: Vec<f64>,
    /// Bare span's fundamental in Hz at each time.
    pub bare_hz: Vec<f64>,
    /// The TMD system's (f₋, f₊) in Hz at each time.
    pub tmd_pair_hz: Vec<(f64, f64)>,
}

impl Trace {
    /// The model's trace for a scenario, sampled every `step_s` seconds over the crossing and
    /// its tail: the bare span's lowest frozen frequency and the TMD system's lowest two.
    pub fn from_scenario(
        scenario: &spanlab_model::Scenario,
        step_s: f64,
    ) -> Result<Self, spanlab_model::ModelError> {
        let bare = spanlab_model::frequency_trace(scenario, false, step_s)?;
        let with = spanlab_model::frequency_trace(scenario, true, step_s)?;
        let pair = |f: &[f64]| (f[0], f.get(1).copied().unwrap_or(f[0]));
        Ok(Self {
            times_s: bare.iter().map(|p| p.time_s).collect(),
            bare_hz: bare.iter().map(|p| p.frequencies_hz[0]).collect(),
            tmd_pair_hz: with.iter().map(|p| pair(&p.frequencies_hz)).collect(),
        })
    }

    fn at(&self, t: f64) -> Option<(f64, f64, f64)> {
        let n = self.times_s.len();
        if n == 0 || t < self.times_s[0] || t > self.times_s[n - 1] {
            return None;
        }
        let k = self.times_s.partition_point(|v| *v < t).min(n - 1);
        let j = k.saturating_sub(1);
        let (t0, t1) = (self.times_s[j], self.times_s[k]);
        let w = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
        let lerp = |a: f64, b: f64| a + w * (b - a);
        Some((
            lerp(self.bare_hz[j], self.bare_hz[k]),
            lerp(self.tmd_pair_hz[j].0, self.tmd_pair_hz[k].0),
            lerp(self.tmd_pair_hz[j].1, self.tmd_pair_hz[k].1),
        ))
    }
}

/// Mean over the frames that carry signal (a frame maximum 10 dB above the frame's median)
/// of max(P(f₋), P(f₊)) − P(f_bare) in dB, P the frame's largest value within ±0.5 Hz of the
/// frequency. Positive: the record follows the TMD system; negative: the bare span.
pub fn trace_contrast_db(s: &Spectrogram, trace: &Trace, band_hz: (f64, f64)) -> Option<f64> {
    let df = s.freqs_hz.get(1).copied()? - s.freqs_hz[0];
    let power_near = |frame: &[f64], f: f64| -> f64 {
        let lo = ((f - 0.5) / df).floor().max(0.0) as usize;
        let hi = (((f + 0.5) / df).ceil() as usize).min(frame.len() - 1);
        to_db(frame[lo..=hi].iter().copied().fold(0.0, f64::max))
    };
    let (b0, b1) = (
        (band_hz.0 / df) as usize,
        ((band_hz.1 / df) as usize).min(s.bins() - 1),
    );
    let (mut sum, mut n) = (0.0, 0usize);
    for (k, t) in s.times_s.iter().enumerate() {
        let Some((bare, lo, hi)) = trace.at(*t) else {
            continue;
        };
        let frame = s.frame(k);
        let mut band: Vec<f64> = frame[b0..=b1].to_vec();
        band.sort_by(f64::total_cmp);
        let (median, top) = (band[band.len() / 2], band[band.len() - 1]);
        if to_db(top) - to_db(median) < 10.0 {
            continue;
        }
        sum += power_near(frame, lo).max(power_near(frame, hi)) - power_near(frame, bare);
        n += 1;
    }
    (n > 0).then(|| sum / n as f64)
}
