//! Ridge tracking: spectrogram peaks linked across frames into frequency tracks.

use serde::Serialize;

use crate::peaks::{PeakOptions, find_peaks};
use crate::stft::Spectrogram;

/// A frequency track through consecutive frames.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ridge {
    /// Frame centre times in seconds.
    pub times_s: Vec<f64>,
    /// Interpolated peak frequency per frame in Hz.
    pub freqs_hz: Vec<f64>,
    /// Peak PSD per frame (units²/Hz).
    pub power: Vec<f64>,
}

impl Ridge {
    /// Start time in seconds.
    pub fn start_s(&self) -> f64 {
        self.times_s.first().copied().unwrap_or(f64::NAN)
    }
    /// End time in seconds.
    pub fn end_s(&self) -> f64 {
        self.times_s.last().copied().unwrap_or(f64::NAN)
    }
    /// Power-weighted mean frequency in Hz.
    pub fn mean_freq_hz(&self) -> f64 {
        let w: f64 = self.power.iter().sum();
        self.freqs_hz
            .iter()
            .zip(&self.power)
            .map(|(f, p)| f * p)
            .sum::<f64>()
            / w
    }
    /// Lowest and highest frequency along the ridge, Hz.
    pub fn freq_range_hz(&self) -> (f64, f64) {
        self.freqs_hz
            .iter()
            .fold((f64::INFINITY, 0.0f64), |m, f| (m.0.min(*f), m.1.max(*f)))
    }
    /// Summed power (a measure of the ridge's energy).
    pub fn total_power(&self) -> f64 {
        self.power.iter().sum()
    }
}

/// Tracking parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RidgeOptions {
    /// Peaks considered per frame.
    pub peaks: PeakOptions,
    /// Largest frequency change between consecutive frames, in Hz.
    pub max_jump_hz: f64,
    /// Frames a ridge may miss before it ends.
    pub max_gap_frames: usize,
    /// Shortest ridge kept, in frames.
    pub min_frames: usize,
    /// Peaks more than this many dB below the frame's strongest are ignored.
    pub dynamic_range_db: f64,
}

impl Default for RidgeOptions {
    fn default() -> Self {
        Self {
            peaks: PeakOptions {
                max_peaks: 6,
                ..PeakOptions::default()
            },
            max_jump_hz: 0.75,
            max_gap_frames: 2,
            min_frames: 8,
            dynamic_range_db: 40.0,
        }
    }
}

/// Links each frame's peaks to the nearest open ridge within `max_jump_hz`, strongest
/// peaks first; unmatched peaks open new ridges. Ridges longest-lived first.
pub fn track_ridges(s: &Spectrogram, opts: &RidgeOptions) -> Vec<Ridge> {
    struct Open {
        ridge: Ridge,
        last_frame: usize,
    }
    let mut open: Vec<Open> = Vec::new();
    let mut done: Vec<Ridge> = Vec::new();
    let mut taken: Vec<bool> = Vec::new();
    let range = 10f64.powf(-opts.dynamic_range_db / 10.0);
    for (k, &t) in s.times_s.iter().enumerate() {
        let mut peaks = find_peaks(&s.freqs_hz, s.frame(k), &opts.peaks);
        if let Some(top) = peaks.first().map(|p| p.value) {
            let floor = top * range;
            peaks.retain(|p| p.value >= floor);
        }
        taken.clear();
        taken.resize(open.len(), false);
        for p in peaks {
            let best = open
                .iter()
                .enumerate()
                .filter(|(i, o)| o.last_frame < k && !taken[*i])
                .map(|(i, o)| {
                    (
                        i,
                        (o.ridge.freqs_hz.last().copied().unwrap_or(f64::NAN) - p.freq_hz).abs(),
                    )
                })
                .filter(|(_, d)| *d <= opts.max_jump_hz)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match best {
                Some((i, _)) => {
                    taken[i] = true;
                    let o = &mut open[i];
                    o.ridge.times_s.push(t);
                    o.ridge.freqs_hz.push(p.freq_hz);
                    o.ridge.power.push(p.value);
                    o.last_frame = k;
                }
                None => open.push(Open {
                    ridge: Ridge {
                        times_s: vec![t],
                        freqs_hz: vec![p.freq_hz],
                        power: vec![p.value],
                    },
                    last_frame: k,
                }),
            }
        }
        // Ridges that end here: kept when long enough (in closing order, as the sort below
        // is stable).
        let mut i = 0;
        while i < open.len() {
            if k - open[i].last_frame > opts.max_gap_frames {
                let o = open.remove(i);
                if o.ridge.times_s.len() >= opts.min_frames {
                    done.push(o.ridge);
                }
            } else {
                i += 1;
            }
        }
    }
    done.extend(
        open.into_iter()
            .map(|o| o.ridge)
            .filter(|r| r.times_s.len() >= opts.min_frames),
    );
    done.sort_by_key(|r| std::cmp::Reverse(r.times_s.len()));
    done
}
