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
    /// (cos θ_k, sin θ_k).
    phase_cs: Vec<(f64, f64)>,
    /// Spacing of the (evenly spaced) wavenumbers, rad/m.
    dk_rad_per_m: f64,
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
        let phases: Vec<f64> = (0..k)
            .map(|_| rng.random::<f64>() * 2.0 * std::f64::consts::PI)
            .collect();
        Self {
            amplitude_m: cfg.rms_m * (2.0 / k as f64).sqrt(),
            phase_cs: phases.iter().map(|p| (p.cos(), p.sin())).collect(),
            dk_rad_per_m: if k > 1 {
                (hi - lo) / (k - 1) as f64
            } else {
                0.0
            },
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

    /// r''(x) in 1/m. The wavenumbers are evenly spaced, so e^{iκ_k x} follows from two
    /// sin_cos calls by repeated rotation (the time-step loops call this twice a sub-step).
    pub fn r_dd(&self, x_m: f64) -> f64 {
        let Some(&k0) = self.wavenumbers_rad_per_m.first() else {
            return 0.0;
        };
        let (s0, c0) = (k0 * x_m).sin_cos();
        let (sd, cd) = (self.dk_rad_per_m * x_m).sin_cos();
        let (mut zr, mut zi) = (c0, s0);
        let mut sum = 0.0;
        for (k, (cp, sp)) in self.wavenumbers_rad_per_m.iter().zip(&self.phase_cs) {
            // cos(κx + θ) = Re(e^{iκx} e^{iθ}).
            sum += k * k * (zr * cp - zi * sp);
            (zr, zi) = (zr * cd - zi * sd, zr * sd + zi * cd);
        }
        -sum * self.amplitude_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotated_second_derivative_matches_the_direct_sum() {
        let p = Profile::new(&Roughness {
            rms_m: 1e-5,
            ..Roughness::default()
        });
        for x in [0.0, 0.37, 2.9, 5.83] {
            let direct: f64 = -p
                .wavenumbers_rad_per_m
                .iter()
                .zip(&p.phases_rad)
                .map(|(k, ph)| k * k * (k * x + ph).cos())
                .sum::<f64>()
                * p.amplitude_m;
            assert!(
                (p.r_dd(x) - direct).abs() < 1e-10 * direct.abs().max(1e-3),
                "{x}"
            );
        }
    }
}
