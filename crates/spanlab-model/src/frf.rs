//! Frequency-response functions of the structure with no mass on it, in closed form from its
//! matrices: the harmonic response q̂(ω) = (K₀ − ω² M₀ + iω C₀)⁻¹ b to a generalised force
//! b e^{iωt}, and from it receptances and accelerances between points, and the PSD of the
//! stations' accelerations under the ambient forces, G_yy = H G_FF Hᴴ.

use nalgebra::{Complex, DMatrix, DVector};

use crate::error::ModelError;
use crate::system::System;

/// Complex numbers of the FRFs.
pub type C64 = Complex<f64>;

/// q̂(ω) for the generalised force `b` (n): all degrees of freedom, complex amplitudes.
pub fn harmonic_response(
    system: &System,
    omega_rad_per_s: f64,
    b: &[f64],
) -> Result<Vec<C64>, ModelError> {
    let n = system.n_dof();
    let fr = &system.free;
    let w = omega_rad_per_s;
    let z = DMatrix::<C64>::from_fn(n, n, |i, j| {
        let k = i * n + j;
        C64::new(fr.k[k] - w * w * fr.m[k], w * fr.c[k])
    });
    let rhs = DVector::<C64>::from_iterator(n, b.iter().map(|v| C64::new(*v, 0.0)));
    z.lu()
        .solve(&rhs)
        .map(|x| x.iter().copied().collect())
        .ok_or(ModelError::field(
            "frequency",
            omega_rad_per_s,
            "the dynamic stiffness is singular there (an undamped resonance): move off it",
        ))
}

/// The displacement at the point with mode shapes `phi_out` per unit force at the point
/// with shapes `phi_in` (m/N), at `f_hz`: the receptance Σ_i φ_i(out) q̂_i.
pub fn receptance(
    system: &System,
    f_hz: f64,
    phi_in: &[f64],
    phi_out: &[f64],
) -> Result<C64, ModelError> {
    let q = harmonic_response(
        system,
        2.0 * std::f64::consts::PI * f_hz,
        &point_force(system, phi_in),
    )?;
    Ok(phi_out.iter().zip(&q).map(|(p, x)| x * *p).sum())
}

/// The generalised force (all degrees of freedom) of a unit force at the point with mode
/// shapes `phi_in`: the shapes on the modes, 0 on the TMDs.
fn point_force(system: &System, phi_in: &[f64]) -> Vec<f64> {
    let mut b = vec![0.0; system.n_dof()];
    b[..phi_in.len()].copy_from_slice(phi_in);
    b
}

/// The accelerance (m/s² per N) between two points at `f_hz`: −ω² times the receptance.
pub fn accelerance(
    system: &System,
    f_hz: f64,
    phi_in: &[f64],
    phi_out: &[f64],
) -> Result<C64, ModelError> {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    Ok(receptance(system, f_hz, phi_in, phi_out)? * (-w * w))
}

/// The one-sided PSD (m²/s⁴/Hz) at `f_hz` of the acceleration of the point with shapes
/// `phi_out` under the system's ambient forces: Σ_pq H_p G_pq H_q*, G_pq the forces' cross
/// PSD (G(f) on the diagonal, ρ G(f) off it).
pub fn ambient_acceleration_psd(
    system: &System,
    ambient: &crate::excitation::Ambient,
    f_hz: f64,
    phi_out: &[f64],
) -> Result<f64, ModelError> {
    Ok(ambient_acceleration_csd(system, ambient, f_hz, &[phi_out])?[(0, 0)].re)
}

/// The one-sided cross-spectral matrix (m²/s⁴/Hz) at `f_hz` of the accelerations of the
/// points with shapes `phis_out` under the system's ambient forces, G_yy = H G_FF Hᴴ:
/// entry (i, j) is Σ_pq H_ip G_pq H_jq*, with G_pq as in [`ambient_acceleration_psd`]
/// (Hermitian; its diagonal the points' PSDs).
pub fn ambient_acceleration_csd(
    system: &System,
    ambient: &crate::excitation::Ambient,
    f_hz: f64,
    phis_out: &[&[f64]],
) -> Result<DMatrix<C64>, ModelError> {
    let l = phis_out.len();
    let g = ambient.psd_at(f_hz);
    if g == 0.0 {
        return Ok(DMatrix::zeros(l, l));
    }
    let cols = &system.forcing.input.ambient_cols;
    // h[(i, p)]: the accelerance from force p to point i, −ω² Σ_k φ_k(i) q̂_k.
    let w = 2.0 * std::f64::consts::PI * f_hz;
    let mut h = DMatrix::<C64>::zeros(l, cols.len());
    for (p, &c) in cols.iter().enumerate() {
        let b = point_force(system, &system.forcing.points[c].phi);
        let q = harmonic_response(system, w, &b)?;
        for (i, phi) in phis_out.iter().enumerate() {
            h[(i, p)] = phi.iter().zip(&q).map(|(a, x)| x * *a).sum::<C64>() * (-w * w);
        }
    }
    let rho = ambient.correlation;
    let gff = DMatrix::<C64>::from_fn(cols.len(), cols.len(), |p, q| {
        C64::new(if p == q { g } else { rho * g }, 0.0)
    });
    Ok(&h * gff * h.adjoint())
}
