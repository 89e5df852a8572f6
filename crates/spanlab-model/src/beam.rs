//! The modal basis of the structure: the mass-normalised modes of a simply supported
//! Bernoulli–Euler beam, or the given modes of a modal structure at its named points.

use std::f64::consts::PI;

use crate::error::ModelError;
use crate::scenario::Beam;
use crate::structure::{Place, Structure};

/// The modal basis: circular frequencies, damping ratios and the mode shapes. For the beam
/// φ_i(x) = √(2/(ρAL)) sin(iπx/L), so ∫ρA φ_i φ_j dx = δ_ij, with ω_i = (iπ/L)² √(EI/(ρA))
/// (times the beam's `frequency_factors`), anywhere on the span; for a modal structure the
/// mass-normalised shapes at its points.
#[derive(Debug, Clone)]
pub struct Modes {
    omega_rad_per_s: Vec<f64>,
    damping_ratios: Vec<f64>,
    shapes: Shapes,
}

#[derive(Debug, Clone)]
enum Shapes {
    /// Sine modes of a span of `length_m`, amplitude √(2/(ρAL)).
    Beam { length_m: f64, amplitude: f64 },
    /// Mass-normalised values `[point][mode]` at the named points.
    Points {
        names: Vec<String>,
        phi: Vec<Vec<f64>>,
    },
}

impl Modes {
    /// Builds the first `beam.modes` modes.
    pub fn new(beam: &Beam) -> Self {
        let rho_a = beam.density_kg_per_m3 * beam.area_m2;
        let base = (beam.youngs_modulus_pa * beam.second_moment_m4 / rho_a).sqrt();
        let omega: Vec<f64> = (1..=beam.modes)
            .map(|i| (i as f64 * PI / beam.length_m).powi(2) * base * beam.frequency_factor(i))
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
            omega_rad_per_s: omega,
            damping_ratios: damping,
            shapes: Shapes::Beam {
                length_m: beam.length_m,
                amplitude: (2.0 / (rho_a * beam.length_m)).sqrt(),
            },
        }
    }

    /// The modes of a (validated) modal structure.
    pub fn modal(structure: &Structure) -> Self {
        Self {
            omega_rad_per_s: structure
                .modes
                .iter()
                .map(|m| 2.0 * PI * m.frequency_hz)
                .collect(),
            damping_ratios: structure.modes.iter().map(|m| m.damping_ratio).collect(),
            shapes: Shapes::Points {
                names: structure.points.clone(),
                phi: structure.normalised_shapes(),
            },
        }
    }

    /// Whether these are the beam's sine modes (defined anywhere on the span).
    pub fn is_beam(&self) -> bool {
        matches!(self.shapes, Shapes::Beam { .. })
    }

    /// φ_i at `place` for all modes: a position on the beam, or a named point of a modal
    /// structure (`key` names the configuration entry for the error).
    pub fn phi_of(&self, key: &str, place: &Place) -> Result<Vec<f64>, ModelError> {
        match (&self.shapes, place) {
            (Shapes::Beam { .. }, Place::At(x)) => Ok(self.phi_at(*x)),
            (Shapes::Points { names, phi }, Place::Point(p)) => names
                .iter()
                .position(|n| n == p)
                .map(|i| phi[i].clone())
                .ok_or_else(|| {
                    ModelError::field(
                        format!("{key}.point"),
                        format!("\"{p}\""),
                        format!(
                            "not a point of the modal structure: use one of {}",
                            names.join(", ")
                        ),
                    )
                }),
            (Shapes::Points { .. }, Place::At(_)) => Err(ModelError::field(
                format!("{key}.position_m"),
                "a position",
                "a modal structure is known at its named points only: give `point` instead",
            )),
            (Shapes::Beam { .. }, Place::Point(p)) => Err(ModelError::field(
                format!("{key}.point"),
                format!("\"{p}\""),
                "not a station of the beam: give `position_m` or a station's name",
            )),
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

    /// φ_i(x), φ_i'(x), φ_i''(x) for all modes at `x_m`, written into the three slices
    /// (the beam's; zeros for a modal structure, which has no shapes between its points and
    /// carries no moving mass).
    #[inline]
    pub fn shapes_at(&self, x_m: f64, phi: &mut [f64], dphi: &mut [f64], ddphi: &mut [f64]) {
        let (s1, c1) = (self.wavenumber_rad_per_m() * x_m).sin_cos();
        self.shapes_from(s1, c1, phi, dphi, ddphi);
    }

    /// π/L in rad/m: mode i has wavenumber i π/L (the beam's; 0 for a modal structure).
    pub fn wavenumber_rad_per_m(&self) -> f64 {
        match self.shapes {
            Shapes::Beam { length_m, .. } => PI / length_m,
            Shapes::Points { .. } => 0.0,
        }
    }

    /// The beam's sine amplitude √(2/(ρAL)) (0 for a modal structure).
    fn amplitude(&self) -> f64 {
        match self.shapes {
            Shapes::Beam { amplitude, .. } => amplitude,
            Shapes::Points { .. } => 0.0,
        }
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
        let (k1, amp) = (self.wavenumber_rad_per_m(), self.amplitude());
        let (mut s, mut c) = (s1, c1);
        for i in 0..self.len() {
            let kappa = (i + 1) as f64 * k1;
            phi[i] = amp * s;
            dphi[i] = amp * kappa * c;
            ddphi[i] = -amp * kappa * kappa * s;
            (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
        }
    }

    /// φ_i(x) for all modes on the beam (zeros for a modal structure: use [`Modes::phi_of`]).
    pub fn phi_at(&self, x_m: f64) -> Vec<f64> {
        match self.shapes {
            Shapes::Beam {
                length_m,
                amplitude,
            } => (0..self.len())
                .map(|i| amplitude * ((i + 1) as f64 * PI * x_m / length_m).sin())
                .collect(),
            Shapes::Points { .. } => vec![0.0; self.len()],
        }
    }
}
