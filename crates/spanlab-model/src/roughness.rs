//! Band-limited random roughness profile r(x) with exact derivatives.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::scenario::Roughness;

/// A seeded sum-of-cosines roughness profile (see [`Roughness`] for its spectrum).
#[derive(Debug, Clone, Default)]
pub struct Profile {
    amplitude_m: f64,
    wavenumbers_rad_per_m: Vec<f64>,
    phases_rad: Vec<f64>,
}

impl Profile {
    /// Draws the profile; with `rms_m == 0` the profile is identically zero.
    pub fn new(cfg: &Roughness) -> Self {
        if cfg.rms_m <= 0.0 || cfg.components == 0 {
            return Self::default();
        }
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let k = cfg.components;
        let lo = 2.0 * std::f64::consts::PI / cfg.wavelength_max_m;
        let hi = 2.0 * std::f64::consts::PI / cfg.wavelength_min_m;
        let wavenumbers = (0..k)
            .map(|i| {
                if k == 1 {
                    lo
                } else {
                    lo + (hi - lo) * i as f64 / (k - 1) as f64
                }
            })
            .collect();
        let phases = (0..k)
            .map(|_| rng.random::<f64>() * 2.0 * std::f64::consts::PI)
            .collect();
        Self {
            amplitude_m: cfg.rms_m * (2.0 / k as f64).sqrt(),
            wavenumbers_rad_per_m: wavenumbers,
            phases_rad: phases,
        }
    }

    /// True when the profile is identically zero.
    pub fn is_off(&self) -> bool {
        self.wavenumbers_rad_per_m.is_empty()
    }

    /// r(x) in metres.
    pub fn r(&self, x_m: f64) -> f64 {
        self.wavenumbers_rad_per_m
            .iter()
            .zip(&self.phases_rad)
            .map(|(k, p)| (k * x_m + p).cos())
            .sum::<f64>()
            * self.amplitude_m
    }

    /// r''(x) in 1/m.
    pub fn r_dd(&self, x_m: f64) -> f64 {
        -self
            .wavenumbers_rad_per_m
            .iter()
            .zip(&self.phases_rad)
            .map(|(k, p)| k * k * (k * x_m + p).cos())
            .sum::<f64>()
            * self.amplitude_m
    }
}
