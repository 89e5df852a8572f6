//! Mass-normalised modes of a simply supported Bernoulli–Euler beam.

use std::f64::consts::PI;

use crate::scenario::Beam;

/// The beam's modal basis: φ_i(x) = √(2/(ρAL)) sin(iπx/L), so ∫ρA φ_i φ_j dx = δ_ij,
/// with ω_i = (iπ/L)² √(EI/(ρA)).
#[derive(Debug, Clone)]
pub struct Modes {
    length_m: f64,
    amplitude: f64,
    omega_rad_per_s: Vec<f64>,
    damping_ratios: Vec<f64>,
}

impl Modes {
    /// Builds the first `beam.modes` modes.
    pub fn new(beam: &Beam) -> Self {
        let rho_a = beam.density_kg_per_m3 * beam.area_m2;
        let base = (beam.youngs_modulus_pa * beam.second_moment_m4 / rho_a).sqrt();
        let omega: Vec<f64> = (1..=beam.modes)
            .map(|i| (i as f64 * PI / beam.length_m).powi(2) * base)
            .collect();
        let given = &beam.damping_ratios;
        let damping = (0..beam.modes)
            .map(|i| match given.get(i) {
                Some(z) => *z,
                None => {
                    let last = given.len() - 1;
                    given[last] * omega[i] / omega[last]
                }
            })
            .collect();
        Self {
            length_m: beam.length_m,
            amplitude: (2.0 / (rho_a * beam.length_m)).sqrt(),
            omega_rad_per_s: omega,
            damping_ratios: damping,
        }
    }

    /// Number of modes N.
    pub fn len(&self) -> usize {
        self.omega_rad_per_s.len()
    }

    /// True when no modes are kept (never for a validated scenario).
    pub fn is_empty(&self) -> bool {
        self.omega_rad_per_s.is_empty()
    }

    /// Circular frequencies ω_i in rad/s.
    pub fn omega_rad_per_s(&self) -> &[f64] {
        &self.omega_rad_per_s
    }

    /// Modal damping ratios ξ_i.
    pub fn damping_ratios(&self) -> &[f64] {
        &self.damping_ratios
    }

    /// φ_i(x), φ_i'(x), φ_i''(x) for all modes at `x_m`, written into the three slices.
    #[inline]
    pub fn shapes_at(&self, x_m: f64, phi: &mut [f64], dphi: &mut [f64], ddphi: &mut [f64]) {
        let (s1, c1) = (self.wavenumber_rad_per_m() * x_m).sin_cos();
        self.shapes_from(s1, c1, phi, dphi, ddphi);
    }

    /// π/L in rad/m: mode i has wavenumber i π/L.
    pub fn wavenumber_rad_per_m(&self) -> f64 {
        PI / self.length_m
    }

    /// As [`Modes::shapes_at`], from (sin θ, cos θ) of θ = π x / L.
    #[inline]
    pub fn shapes_from(
        &self,
        s1: f64,
        c1: f64,
        phi: &mut [f64],
        dphi: &mut [f64],
        ddphi: &mut [f64],
    ) {
        // sin(iθ), cos(iθ) by the angle-addition recurrence.
        let k1 = self.wavenumber_rad_per_m();
        let (mut s, mut c) = (s1, c1);
        for i in 0..self.len() {
            let kappa = (i + 1) as f64 * k1;
            phi[i] = self.amplitude * s;
            dphi[i] = self.amplitude * kappa * c;
            ddphi[i] = -self.amplitude * kappa * kappa * s;
            (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
        }
    }

    /// φ_i(x) for all modes.
    pub fn phi_at(&self, x_m: f64) -> Vec<f64> {
        (0..self.len())
            .map(|i| self.amplitude * ((i + 1) as f64 * PI * x_m / self.length_m).sin())
            .collect()
    }
}
