//! An accelerometer model: anti-alias decimation from a finer grid, white noise of a given
//! density, clipping at the range and quantisation to the ADC resolution.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::error::SignalError;

/// Standard gravity in m/s².
pub const G_M_PER_S2: f64 = 9.80665;

/// Sensor parameters. The default is the paper's MicroStrain G-Link-200: 25 µg/√Hz noise
/// density, 20 bits over ±8 g, 128 Hz. (The paper's Table 4 prints 25 mg/√Hz, which would
/// bury its 0.03 m/s² signal; the data sheet's figure is µg.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorModel {
    /// Noise density in g/√Hz (0: no noise).
    pub noise_density_g_per_sqrt_hz: f64,
    /// ADC resolution in bits over the full range (0: no quantisation).
    pub resolution_bits: u32,
    /// Measurement range ±range in g.
    pub range_g: f64,
    /// Output sampling rate in Hz.
    pub sample_rate_hz: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for SensorModel {
    fn default() -> Self {
        Self {
            noise_density_g_per_sqrt_hz: 25e-6,
            resolution_bits: 20,
            range_g: 8.0,
            sample_rate_hz: 128.0,
            seed: 0,
        }
    }
}

/// The noise stream of one channel of one record: a stable 64-bit hash (FNV-1a) of
/// `record` and `channel`, so that every channel of every record gets its own noise,
/// whatever order or subset they are measured in, on any machine. Mixed with
/// [`SensorModel::seed`] by [`SensorModel::measure`].
pub fn noise_stream(record: &str, channel: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in record.bytes().chain([0u8]).chain(channel.bytes()) {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl SensorModel {
    /// Checks the model's own fields; the error names the key (`sensor.…`) and the range.
    pub fn validate(&self) -> Result<(), SignalError> {
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0) {
            return Err(SignalError::invalid(
                "sensor.sample_rate_hz",
                self.sample_rate_hz,
                "must be a positive number of Hz",
            ));
        }
        if !(self.noise_density_g_per_sqrt_hz.is_finite()
            && self.noise_density_g_per_sqrt_hz >= 0.0)
        {
            return Err(SignalError::invalid(
                "sensor.noise_density_g_per_sqrt_hz",
                self.noise_density_g_per_sqrt_hz,
                "must be ≥ 0 (0: no noise)",
            ));
        }
        if !(self.range_g.is_finite() && self.range_g > 0.0) || self.resolution_bits > 32 {
            return Err(SignalError::invalid(
                "sensor.range_g / sensor.resolution_bits",
                format!("{} / {}", self.range_g, self.resolution_bits),
                "the range must be > 0 g and the resolution 0 (none) to 32 bits",
            ));
        }
        Ok(())
    }

    /// Checks that the sensor can sample a record given at `fs_in_hz`: its rate must divide
    /// the input rate (decimation by a whole factor).
    pub fn check_input_rate(&self, fs_in_hz: f64) -> Result<usize, SignalError> {
        let ratio = fs_in_hz / self.sample_rate_hz;
        let factor = ratio.round();
        if !(ratio.is_finite()) || factor < 1.0 || (ratio - factor).abs() > 1e-6 * ratio.max(1.0) {
            return Err(SignalError::invalid(
                "sensor.sample_rate_hz",
                self.sample_rate_hz,
                format!(
                    "must divide the simulation rate {fs_in_hz} Hz (e.g. {fs_in_hz} or {} Hz)",
                    fs_in_hz / 2.0
                ),
            ));
        }
        Ok(factor as usize)
    }

    /// Noise standard deviation in m/s² at the output rate: density·g·√(fs/2).
    pub fn noise_rms_m_per_s2(&self) -> f64 {
        self.noise_density_g_per_sqrt_hz * G_M_PER_S2 * (self.sample_rate_hz / 2.0).sqrt()
    }

    /// One-sided noise PSD in m²/s⁴/Hz: (density·g)², white up to the output's Nyquist
    /// frequency (the noise is added after the anti-alias filter).
    pub fn noise_psd_m2_per_s4_per_hz(&self) -> f64 {
        (self.noise_density_g_per_sqrt_hz * G_M_PER_S2).powi(2)
    }

    /// Quantisation step in m/s².
    pub fn lsb_m_per_s2(&self) -> f64 {
        2.0 * self.range_g * G_M_PER_S2 / 2f64.powi(self.resolution_bits as i32)
    }

    /// What the sensor records of the true acceleration `x` (m/s²) sampled at `fs_in_hz`,
    /// which must be an integer multiple of the sensor's rate. The noise is drawn from
    /// [`SensorModel::seed`] mixed with `stream` (one per channel: [`noise_stream`]).
    pub fn measure(&self, x: &[f64], fs_in_hz: f64, stream: u64) -> Result<Vec<f64>, SignalError> {
        let factor = self.check_input_rate(fs_in_hz)?;
        let mut y = if factor == 1 {
            x.to_vec()
        } else {
            decimate(x, factor)
        };
        let sigma = self.noise_rms_m_per_s2();
        if sigma > 0.0 {
            let mut rng =
                ChaCha8Rng::seed_from_u64(self.seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let normal = Normal::new(0.0, sigma).map_err(|e| {
                SignalError::invalid("noise_density_g_per_sqrt_hz", sigma, e.to_string())
            })?;
            y.iter_mut().for_each(|v| *v += normal.sample(&mut rng));
        }
        let limit = self.range_g * G_M_PER_S2;
        let lsb = if self.resolution_bits > 0 {
            self.lsb_m_per_s2()
        } else {
            0.0
        };
        for v in &mut y {
            *v = v.clamp(-limit, limit);
            if lsb > 0.0 {
                *v = (*v / lsb).round() * lsb;
            }
        }
        Ok(y)
    }
}

/// Low-pass (windowed-sinc FIR, Hamming, cut-off at 0.8 of the new Nyquist, zero phase) and
/// keep every `factor`-th sample.
pub fn decimate(x: &[f64], factor: usize) -> Vec<f64> {
    let half = 10 * factor;
    let fc = 0.8 * 0.5 / factor as f64; // cycles per input sample
    let taps: Vec<f64> = (0..=2 * half)
        .map(|i| {
            let m = i as f64 - half as f64;
            let sinc = if m == 0.0 {
                2.0 * fc
            } else {
                (2.0 * std::f64::consts::PI * fc * m).sin() / (std::f64::consts::PI * m)
            };
            let w = 0.54 - 0.46 * (2.0 * std::f64::consts::PI * i as f64 / (2 * half) as f64).cos();
            sinc * w
        })
        .collect();
    let norm: f64 = taps.iter().sum();
    (0..x.len().div_ceil(factor))
        .map(|k| {
            let c = k * factor;
            let mut acc = 0.0;
            for (i, t) in taps.iter().enumerate() {
                let j = c as isize + i as isize - half as isize;
                if j >= 0 && (j as usize) < x.len() {
                    acc += t * x[j as usize];
                }
            }
            acc / norm
        })
        .collect()
}
