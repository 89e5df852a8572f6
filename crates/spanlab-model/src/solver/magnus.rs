//! Fourth-order Magnus integrator of the continuously time-varying system.

use crate::error::ModelError;
use crate::linalg::{self, ExpScratch};
use crate::system::{StateWork, System};

use super::Trajectory;

const GAUSS_OFFSET: f64 = 0.288_675_134_594_812_9; // √3/6
const COMMUTATOR_COEF: f64 = 0.144_337_567_297_406_4; // √3/12

/// Picks ⌈ω_max Δt⌉ sub-steps: at most one radian of the fastest mode per sub-step.
pub(crate) fn auto_substeps(system: &System, dt: f64) -> usize {
    let w_max = system.scale.iter().copied().fold(0.0, f64::max);
    ((w_max * dt).ceil() as usize).max(1)
}

struct Work {
    /// State dimension 2n.
    ns: usize,
    /// Augmented dimension 2n + 2 (state, then the two forcing-polynomial slots).
    dim: usize,
    a1: Vec<f64>,
    a2: Vec<f64>,
    g1: Vec<f64>,
    g2: Vec<f64>,
    h_mat: Vec<f64>,
    prod: Vec<f64>,
    exp: ExpScratch,
    state: StateWork,
    mats: crate::system::Matrices,
    zs: Vec<f64>,
    zsd: Vec<f64>,
    zsdd: Vec<f64>,
}

impl Work {
    fn new(system: &System) -> Self {
        let n = system.n_dof();
        let ns = 2 * n;
        let dim = ns + 2;
        Self {
            ns,
            dim,
            a1: vec![0.0; ns * ns],
            a2: vec![0.0; ns * ns],
            g1: vec![0.0; ns],
            g2: vec![0.0; ns],
            h_mat: vec![0.0; dim * dim],
            prod: vec![0.0; ns * ns],
            exp: ExpScratch::new(dim),
            state: StateWork::new(n),
            mats: system.matrices(),
            zs: vec![0.0; n],
            zsd: vec![0.0; n],
            zsdd: vec![0.0; n],
        }
    }

    /// Evaluates the balanced state matrix and forcing at time `t` into (a, g).
    fn eval(
        &mut self,
        system: &System,
        x: Option<f64>,
        t: f64,
        second: bool,
    ) -> Result<(), ModelError> {
        system.assemble(x, &mut self.mats);
        if x.is_some() && system.load.mass_kg > 0.0 {
            // Integrate e = q − z_s instead of q: replace F by the residual
            // r = F − K z_s − C ż_s − M z̈_s, which is tiny for a slow load.
            system.quasi_static(&self.mats, &mut self.zs, &mut self.zsd, &mut self.zsdd);
            let n = self.mats.n;
            for i in 0..n {
                let mut r = self.mats.f[i];
                for j in 0..n {
                    let k = i * n + j;
                    r -= self.mats.k[k] * self.zs[j]
                        + self.mats.c[k] * self.zsd[j]
                        + self.mats.m[k] * self.zsdd[j];
                }
                self.mats.f[i] = r;
            }
        }
        let (a, g) = if second {
            (&mut self.a2, &mut self.g2)
        } else {
            (&mut self.a1, &mut self.g1)
        };
        system.state_matrix(&self.mats, a, g, &mut self.state, t)
    }

    /// Adds `sign` × (z_s, ż_s) with the mass at x = v t (clamped to the span, so that
    /// t = L/v lands exactly on x = L) to the balanced state: converts between q and e.
    fn shift(&mut self, system: &System, t: f64, sign: f64, y: &mut [f64]) {
        if system.load.mass_kg == 0.0 {
            return;
        }
        let x = (system.load.speed_m_per_s * t).min(system.length_m);
        let m = &mut self.mats;
        system
            .modes
            .shapes_at(x, &mut m.phi, &mut m.dphi, &mut m.ddphi);
        system.quasi_static(&self.mats, &mut self.zs, &mut self.zsd, &mut self.zsdd);
        let n = self.mats.n;
        for i in 0..n {
            y[i] += sign * system.scale[i] * self.zs[i];
            y[n + i] += sign * self.zsd[i];
        }
    }

    /// y ← y(b) over [a, b] (the mass on or off throughout): the homogeneous part by the
    /// fourth-order Magnus generator Ω = h/2 (A₁ + A₂) + (√3/12) h² [A₂, A₁] from the two
    /// Gauss points; the forcing g(τ) = [0; M⁻¹F], interpolated linearly through its Gauss
    /// values, integrated exactly against exp((b−τ) Ω/h) by the φ-function augmentation
    /// y(b) = e^Ω y(a) + h φ₁(Ω) u₀ + h² φ₂(Ω) u₁ (Al-Mohy and Higham 2011, Thm 2.1).
    fn step(
        &mut self,
        system: &System,
        a: f64,
        b: f64,
        on_span: bool,
        y: &mut [f64],
    ) -> Result<(), ModelError> {
        let h = b - a;
        let (ns, dim) = (self.ns, self.dim);
        let s1 = (0.5 - GAUSS_OFFSET) * h;
        let s2 = (0.5 + GAUSS_OFFSET) * h;
        let v = system.load.speed_m_per_s;
        let x = |t: f64| on_span.then_some((v * t).min(system.length_m));
        self.eval(system, x(a + s1), a + s1, false)?;
        self.eval(system, x(a + s2), a + s2, true)?;
        // Rows ns.. of h_mat are constant ([0 … 0 h] and zeros): set once in `new`, along
        // with the zeros; every step rewrites the first ns rows in full.
        let hm = &mut self.h_mat;
        if on_span {
            linalg::matmul(&self.a2[..ns * ns], &self.a1[..ns * ns], &mut self.prod, ns);
            let c = COMMUTATOR_COEF * h * h;
            for i in 0..ns {
                for j in 0..ns {
                    let k = i * ns + j;
                    hm[i * dim + j] = 0.5 * h * (self.a1[k] + self.a2[k]) + c * self.prod[k];
                }
            }
            linalg::matmul(&self.a1[..ns * ns], &self.a2[..ns * ns], &mut self.prod, ns);
            for i in 0..ns {
                for j in 0..ns {
                    hm[i * dim + j] -= c * self.prod[i * ns + j];
                }
            }
        } else {
            for i in 0..ns {
                for j in 0..ns {
                    hm[i * dim + j] = h * self.a1[i * ns + j];
                }
            }
        }
        // g(a + s) ≈ u0 + u1 s through the Gauss values.
        let inv = 1.0 / (s2 - s1);
        for i in 0..ns {
            let u1 = (self.g2[i] - self.g1[i]) * inv;
            let u0 = self.g1[i] - u1 * s1;
            hm[i * dim + ns] = h * u1;
            hm[i * dim + ns + 1] = h * u0;
        }
        hm[ns * dim + ns + 1] = h;
        y[ns] = 0.0;
        y[ns + 1] = 1.0;
        linalg::expm_action(hm, dim, y, &mut self.exp);
        Ok(())
    }
}

pub(crate) fn run(
    system: &System,
    dt: f64,
    steps: usize,
    substeps: usize,
    traj: &mut Trajectory,
) -> Result<(), ModelError> {
    let n = system.n_dof();
    let p = if substeps == 0 {
        auto_substeps(system, dt)
    } else {
        substeps
    };
    let h = dt / p as f64;
    let t_b = system.crossing_time_s();
    let load_on = system.load.mass_kg > 0.0;
    let mut w = Work::new(system);
    let (ns, dim) = (w.ns, w.dim);

    // Balanced state y = [s ⊙ q; q̇], then the two forcing slots.
    let mut y = vec![0.0; dim];
    system.balance(&traj.q[..n], &traj.qd[..n], &mut y);
    // While the mass is on the span the state holds e = q − z_s (see `Work::eval`).
    if load_on {
        w.shift(system, 0.0, -1.0, &mut y);
    }

    // Once the span is free the system is constant and unforced: one propagator, once.
    let free_prop = {
        w.eval(system, None, t_b, false)?;
        let om: Vec<f64> = w.a1[..ns * ns].iter().map(|v| h * v).collect();
        linalg::expm(&om, ns)
    };
    let mut tmp = vec![0.0; ns];
    let mut out = vec![0.0; ns];
    let mut qdd = vec![0.0; n];

    for k in 0..steps {
        for s in 0..p {
            let a = k as f64 * dt + s as f64 * h;
            let b = a + h;
            if !load_on || a >= t_b {
                linalg::matvec(&free_prop, &y[..ns], &mut tmp, ns);
                y[..ns].copy_from_slice(&tmp);
            } else if b <= t_b {
                w.step(system, a, b, true, &mut y)?;
            } else {
                // The mass leaves inside this sub-step: split it at t_b, where e turns to q.
                w.step(system, a, t_b, true, &mut y)?;
                w.shift(system, t_b, 1.0, &mut y);
                w.step(system, t_b, b, false, &mut y)?;
            }
            if load_on && b == t_b {
                w.shift(system, t_b, 1.0, &mut y);
            }
        }
        let t = (k + 1) as f64 * dt;
        let row = (k + 1) * n;
        // On the span the state holds e: the output is q = e + z_s.
        out.copy_from_slice(&y[..ns]);
        if load_on && t < t_b {
            w.shift(system, t, 1.0, &mut out);
        }
        for i in 0..n {
            traj.q[row + i] = out[i] / system.scale[i];
            traj.qd[row + i] = out[n + i];
        }
        let x = if load_on {
            system.mass_position_m(t)
        } else {
            None
        };
        system.assemble(x, &mut w.mats);
        system.acceleration(
            &w.mats,
            &traj.q[row..row + n],
            &traj.qd[row..row + n],
            &mut qdd,
            &mut w.state,
            t,
        )?;
        traj.qdd[row..row + n].copy_from_slice(&qdd);
    }
    Ok(())
}
