//! The paper's own method: per frozen step, the Laplace-domain system of eq. (11),
//!
//!   (M s² + C s + K) Q(s) = s M q₀ + M q̇₀ + C q₀ + F / s,
//!
//! inverted at t = Δt with Talbot's method (the fixed-Talbot contour of Abate and Valkó, as
//! in mpmath's `invertlaplace(..., method='talbot')`), in f64 complex arithmetic. q, q̇ and q̈
//! come from inverting Q, sQ − q₀ and s²Q − s q₀ − q̇₀, as in Algorithm A1. In double
//! precision the last two lose digits to cancellation on the contour, so they are evaluated
//! through exact identities that follow from eq. (11) with Z(s) = M s² + C s + K:
//!
//!   sQ − q₀ = Z⁻¹ (s M q̇₀ + F − K q₀),   s²Q − s q₀ − q̇₀ = Z⁻¹ (s (F − C q̇₀ − K q₀) − K q̇₀),
//!
//! the same functions of s, each obtained with the one factorisation of Z(s) per node.

use nalgebra::Complex;

type Complex64 = Complex<f64>;

use crate::error::ModelError;
use crate::system::System;

use super::Trajectory;
use super::zoh::frozen_position;

/// Nodes used when the caller asks for automatic selection.
const DEFAULT_NODES: usize = 20;
/// Above this many nodes, e^{2M/5} amplifies round-off past about 1e-9 in double precision
/// (measured: 20 nodes agree with `zoh` to 3e-10 in acceleration, 28 to 4e-9).
const MAX_NODES: usize = 28;

/// The Talbot contour: nodes s_k and weights γ_k with f(t) ≈ Re Σ_k γ_k F(s_k).
struct Contour {
    s: Vec<Complex64>,
    gamma: Vec<Complex64>,
}

impl Contour {
    fn new(nodes: usize, t: f64) -> Self {
        let m = nodes as f64;
        let r = 2.0 * m / (5.0 * t);
        let mut s = vec![Complex64::new(r, 0.0)];
        let mut gamma = vec![Complex64::new(0.5 * (r * t).exp() * r / m, 0.0)];
        for k in 1..nodes {
            let theta = k as f64 * std::f64::consts::PI / m;
            let cot = theta.cos() / theta.sin();
            let sk = Complex64::new(r * theta * cot, r * theta);
            let sigma = theta + (theta * cot - 1.0) * cot;
            s.push(sk);
            gamma.push((sk * t).exp() * Complex64::new(1.0, sigma) * (r / m));
        }
        Self { s, gamma }
    }
}

/// Solves the complex n×n system a X = B in place by Gaussian elimination with partial
/// pivoting, for `nrhs` right-hand sides stored one after another in `b` (`a` is destroyed,
/// `b` becomes X).
fn solve_complex(a: &mut [Complex64], b: &mut [Complex64], n: usize, nrhs: usize) {
    for col in 0..n {
        let mut piv = col;
        for r in col + 1..n {
            if a[r * n + col].norm_sqr() > a[piv * n + col].norm_sqr() {
                piv = r;
            }
        }
        if piv != col {
            for c in 0..n {
                a.swap(col * n + c, piv * n + c);
            }
            for k in 0..nrhs {
                b.swap(k * n + col, k * n + piv);
            }
        }
        let d = a[col * n + col];
        for r in col + 1..n {
            let f = a[r * n + col] / d;
            for c in col..n {
                let v = a[col * n + c];
                a[r * n + c] -= f * v;
            }
            for k in 0..nrhs {
                let v = b[k * n + col];
                b[k * n + r] -= f * v;
            }
        }
    }
    for k in 0..nrhs {
        let x = &mut b[k * n..(k + 1) * n];
        for r in (0..n).rev() {
            let mut s = x[r];
            for c in r + 1..n {
                s -= a[r * n + c] * x[c];
            }
            x[r] = s / a[r * n + r];
        }
    }
}

pub(crate) fn run(
    system: &System,
    dt: f64,
    steps: usize,
    nodes: usize,
    traj: &mut Trajectory,
) -> Result<(), ModelError> {
    let n = system.n_dof();
    // The contour must enclose the poles: r = 2M/(5Δt) above the fastest |λ| ≈ ω_max.
    let w_max = system.scale.iter().copied().fold(0.0, f64::max) * 1.1;
    let needed = (2.5 * w_max * dt).ceil() as usize;
    let nodes = if nodes == 0 {
        DEFAULT_NODES.max(needed)
    } else {
        nodes
    };
    if needed > MAX_NODES {
        return Err(ModelError::TalbotPrecision {
            freq_hz: w_max / (2.0 * std::f64::consts::PI),
            dt_s: dt,
            nodes: needed,
        });
    }
    if nodes < needed || nodes > MAX_NODES.max(DEFAULT_NODES) {
        return Err(ModelError::field(
            "solver.talbot_nodes",
            nodes,
            format!(
                "must lie in {needed}..={MAX_NODES} for this system and step (0 picks automatically)"
            ),
        ));
    }
    let contour = Contour::new(nodes, dt);
    let mut mats = system.matrices();
    let mut z = vec![Complex64::new(0.0, 0.0); n * n];
    let mut rhs = vec![Complex64::new(0.0, 0.0); 3 * n];
    let (mut base_q, mut mq0, mut base_v, mut mqd0, mut ma0, mut kqd0) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    );
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for k in 0..steps {
        let t = (k + 1) as f64 * dt;
        system.assemble(frozen_position(system, t), &mut mats);
        let prev = k * n;
        let q0 = &traj.q[prev..prev + n];
        let qd0 = &traj.qd[prev..prev + n];
        // Right-hand sides, as polynomials in s and 1/s with real coefficients:
        //   Q: s·(M q₀) + (M q̇₀ + C q₀) + F/s
        //   V: s·(M q̇₀) + (F − K q₀)
        //   A: s·(F − C q̇₀ − K q₀) − K q̇₀
        for i in 0..n {
            let (mut mq, mut mqd, mut cq, mut cqd, mut kq, mut kqd) =
                (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
            for j in 0..n {
                let idx = i * n + j;
                mq += mats.m[idx] * q0[j];
                mqd += mats.m[idx] * qd0[j];
                cq += mats.c[idx] * q0[j];
                cqd += mats.c[idx] * qd0[j];
                kq += mats.k[idx] * q0[j];
                kqd += mats.k[idx] * qd0[j];
            }
            mq0[i] = mq;
            base_q[i] = mqd + cq;
            mqd0[i] = mqd;
            base_v[i] = mats.f[i] - kq;
            ma0[i] = mats.f[i] - cqd - kq;
            kqd0[i] = kqd;
        }
        q.iter_mut().for_each(|v| *v = 0.0);
        qd.iter_mut().for_each(|v| *v = 0.0);
        qdd.iter_mut().for_each(|v| *v = 0.0);
        for (s, g) in contour.s.iter().zip(&contour.gamma) {
            let s2 = s * s;
            let inv_s = 1.0 / s;
            for idx in 0..n * n {
                z[idx] = s2 * mats.m[idx] + s * mats.c[idx] + mats.k[idx];
            }
            for i in 0..n {
                rhs[i] = s * mq0[i] + base_q[i] + mats.f[i] * inv_s;
                rhs[n + i] = s * mqd0[i] + base_v[i];
                rhs[2 * n + i] = s * ma0[i] - kqd0[i];
            }
            solve_complex(&mut z, &mut rhs, n, 3);
            for i in 0..n {
                q[i] += (g * rhs[i]).re;
                qd[i] += (g * rhs[n + i]).re;
                qdd[i] += (g * rhs[2 * n + i]).re;
            }
        }
        let row = (k + 1) * n;
        traj.q[row..row + n].copy_from_slice(&q);
        traj.qd[row..row + n].copy_from_slice(&qd);
        traj.qdd[row..row + n].copy_from_slice(&qdd);
    }
    Ok(())
}
