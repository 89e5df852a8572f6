//! The structure with no mass on it, under point forces: M₀ q̈ + C₀ q̇ + K₀ q = B u(t), stepped
//! exactly ([`crate::lti`]: the input linearly interpolated between its samples, a first-order
//! hold) on the input grid (Δt, or Δt/4 with ambient forces), with the steps cut at the
//! blows (an ideal impulse adds M₀⁻¹ B I to the velocities at its instant; a half-sine is
//! followed through 32 pieces, each interpolated linearly). Outputs are every Δt; the
//! accelerations are exact at the samples, q̈ = M₀⁻¹ (B u − C₀ q̇ − K₀ q).

use std::collections::HashMap;

use crate::error::ModelError;
use crate::lti::{Discrete, Lti, rows};
use crate::system::System;

use super::Trajectory;

/// A discrete step as row-major arrays.
struct Step {
    phi: Vec<f64>,
    g0: Vec<f64>,
    g1: Vec<f64>,
}

impl Step {
    fn of(d: &Discrete) -> Self {
        Self {
            phi: rows(&d.phi),
            g0: rows(&d.gamma0),
            g1: rows(&d.gamma1),
        }
    }

    /// x ← Φ x + Γ₀ u₀ + Γ₁ (u₁ − u₀).
    #[inline]
    fn apply(&self, x: &mut [f64], next: &mut [f64], u0: &[f64], u1: &[f64]) {
        let (ns, p) = (x.len(), u0.len());
        for i in 0..ns {
            let mut a = 0.0;
            let row = &self.phi[i * ns..(i + 1) * ns];
            for j in 0..ns {
                a += row[j] * x[j];
            }
            for j in 0..p {
                a += self.g0[i * p + j] * u0[j] + self.g1[i * p + j] * (u1[j] - u0[j]);
            }
            next[i] = a;
        }
        x.copy_from_slice(next);
    }
}

/// Runs the forced, mass-free structure over `steps` output steps of `dt` into `traj`
/// (whose first row holds the initial state).
pub(crate) fn run(
    system: &System,
    dt: f64,
    steps: usize,
    traj: &mut Trajectory,
) -> Result<(), ModelError> {
    let n = system.n_dof();
    let ns = 2 * n;
    let f = &system.forcing;
    let p = f.points.len().max(1);
    // B padded to one zero column when no force acts (a free decay from a given state).
    let mut b = vec![0.0; n * p];
    if !f.points.is_empty() {
        b.copy_from_slice(&f.b);
    }
    let fr = &system.free;
    let lti = Lti::new(n, &fr.m, &fr.c, &fr.k, &b, p)?;
    let sub = if f.input.ambient_cols.is_empty() {
        1
    } else {
        crate::excitation::INPUT_OVERSAMPLING
    };
    let h = dt / sub as f64;
    let regular = Step::of(&lti.discretize(h));
    let mut cache: HashMap<u64, Step> = HashMap::new();
    let minv = &system.free_m_inv;
    // M₀⁻¹ B (n × p) for the jumps and the accelerations.
    let bref = &b;
    let mb: Vec<f64> = (0..n)
        .flat_map(|i| (0..p).map(move |j| (0..n).map(|k| minv[i * n + k] * bref[k * p + j]).sum()))
        .collect();
    let (mut u0, mut u1) = (vec![0.0; p], vec![0.0; p]);
    let mut x = vec![0.0; ns];
    let mut next = vec![0.0; ns];
    x[..n].copy_from_slice(&traj.q[..n]);
    x[n..].copy_from_slice(&traj.qd[..n]);
    let jump = |x: &mut [f64], col: usize, imp: f64| {
        for i in 0..n {
            x[n + i] += mb[i * p + col] * imp;
        }
    };
    for (col, imp) in f.input.jumps_near(0.0, h) {
        jump(&mut x, col, imp);
    }
    // M₀⁻¹K₀ and M₀⁻¹C₀ for the accelerations at the samples.
    let times = |m: &[f64]| -> Vec<f64> {
        (0..n)
            .flat_map(|i| (0..n).map(move |j| (0..n).map(|k| minv[i * n + k] * m[k * n + j]).sum()))
            .collect()
    };
    let (mk, mc) = (times(&fr.k), times(&fr.c));
    let write = |k: usize, x: &[f64], t: f64, traj: &mut Trajectory, u: &mut [f64]| {
        let row = k * n;
        traj.q[row..row + n].copy_from_slice(&x[..n]);
        traj.qd[row..row + n].copy_from_slice(&x[n..]);
        f.input.at(t, u);
        for i in 0..n {
            let mut a: f64 = (0..p).map(|j| mb[i * p + j] * u[j]).sum();
            for j in 0..n {
                a -= mk[i * n + j] * x[j] + mc[i * n + j] * x[n + j];
            }
            traj.qdd[row + i] = a;
        }
    };
    // The start's sample (after any blow at t = 0).
    write(0, &x, 0.0, traj, &mut u0);
    let mut cuts = Vec::new();
    let active = f.is_active();
    // Whether `u1` holds the input at the coming step's start (the last step's end, the
    // same time to the bit: both are the step's index times h).
    let mut have_start = false;
    for k in 0..steps {
        for s in 0..sub {
            let a = (k * sub + s) as f64 * h;
            let bnd = (k * sub + s + 1) as f64 * h;
            if !active {
                regular.apply(&mut x, &mut next, &u0, &u0);
                continue;
            }
            f.input.cuts_in(a, bnd, &mut cuts);
            if cuts.is_empty() {
                if have_start {
                    std::mem::swap(&mut u0, &mut u1);
                } else {
                    f.input.at(a, &mut u0);
                }
                f.input.at(bnd, &mut u1);
                regular.apply(&mut x, &mut next, &u0, &u1);
                have_start = true;
            } else {
                have_start = false;
                let mut t0 = a;
                for &t1 in cuts.iter().chain(std::iter::once(&bnd)) {
                    let tau = t1 - t0;
                    let step = cache
                        .entry(tau.to_bits())
                        .or_insert_with(|| Step::of(&lti.discretize(tau)));
                    f.input.at(t0, &mut u0);
                    f.input.at(t1, &mut u1);
                    step.apply(&mut x, &mut next, &u0, &u1);
                    if t1 < bnd {
                        for (col, imp) in f.input.jumps_near(t1, h) {
                            jump(&mut x, col, imp);
                        }
                    }
                    t0 = t1;
                }
            }
            for (col, imp) in f.input.jumps_near(bnd, h) {
                jump(&mut x, col, imp);
            }
        }
        let t = (k + 1) as f64 * dt;
        write(k + 1, &x, t, traj, &mut u0);
    }
    Ok(())
}
