//! The structure with no mass on it, under point forces: M₀ q̈ + C₀ q̇ + K₀ q = B u(t), stepped
//! exactly ([`crate::lti`]: the input linearly interpolated between its samples, a first-order
//! hold) on the input grid (Δt, or Δt/4 with ambient forces), with the steps cut at the
//! blows (an ideal impulse adds M₀⁻¹ B I to the velocities at its instant; a half-sine is
//! followed through 32 pieces, each interpolated linearly). Outputs are every Δt; the
//! accelerations are exact at the samples, q̈ = M₀⁻¹ (B u − C₀ q̇ − K₀ q).
//! An output step with no cut and its input on the grid is its four steps composed into
//! one (x ← Φ⁴ x plus the five nodes' inputs, each through its own matrix).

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

/// `sub` whole steps of the same size in one, for an input known at their `sub + 1` nodes:
/// x ← Φ^s x + Σⱼ Gⱼ uⱼ with G₀ = Φ^(s−1) (Γ₀ − Γ₁), Gⱼ = Φ^(s−1−j) (Φ Γ₁ + Γ₀ − Γ₁) for
/// 0 < j < s and G_s = Γ₁ (the single step x ← Φ x + (Γ₀ − Γ₁) u₀ + Γ₁ u₁, composed).
struct Composite {
    phi: Vec<f64>,
    /// `[state][node][input]`: each state's row over all the nodes' inputs, contiguous.
    g: Vec<f64>,
    nodes: usize,
}

impl Composite {
    fn of(d: &Discrete, sub: usize) -> Self {
        let a = &d.gamma0 - &d.gamma1;
        let b = &d.gamma1;
        let mid = &d.phi * b + &a;
        let mut per_node = vec![b.clone(); sub + 1];
        let mut power = d.phi.clone_owned();
        power.fill_with_identity();
        for j in (0..sub).rev() {
            // power = Φ^(sub−1−j)
            per_node[j] = if j == 0 { &power * &a } else { &power * &mid };
            power = &power * &d.phi;
        }
        let (ns, p) = (b.nrows(), b.ncols());
        Self {
            phi: rows(&power),
            g: (0..ns)
                .flat_map(|i| {
                    let per_node = &per_node;
                    (0..=sub).flat_map(move |j| (0..p).map(move |c| per_node[j][(i, c)]))
                })
                .collect(),
            nodes: sub + 1,
        }
    }

    /// x ← Φ^s x + Σⱼ Gⱼ uⱼ, `u` the nodes' inputs `[node][input]`.
    #[inline]
    fn apply(&self, x: &mut [f64], next: &mut [f64], u: &[f64]) {
        // The field sets' systems (one to three degrees of freedom: a bare mode, a mode and
        // its TMD, two modes and a TMD; two forces; the oversampled input's nodes) with
        // constant sizes, which the always-inlined body unrolls; the same sums in the same
        // order as any other size.
        const NODES: usize = crate::excitation::INPUT_OVERSAMPLING + 1;
        const M: usize = 2 * NODES;
        match (x.len(), u.len(), self.nodes) {
            (2, M, NODES) => self.apply_sized(2, M, NODES, x, next, u),
            (4, M, NODES) => self.apply_sized(4, M, NODES, x, next, u),
            (6, M, NODES) => self.apply_sized(6, M, NODES, x, next, u),
            (ns, m, nodes) => self.apply_sized(ns, m, nodes, x, next, u),
        }
    }

    /// [`Composite::apply`] for `ns` states, `m` inputs over `nodes` nodes.
    #[inline(always)]
    fn apply_sized(
        &self,
        ns: usize,
        m: usize,
        nodes: usize,
        x: &mut [f64],
        next: &mut [f64],
        u: &[f64],
    ) {
        let (x, next, u) = (&mut x[..ns], &mut next[..ns], &u[..m]);
        let (phi, g) = (&self.phi[..ns * ns], &self.g[..ns * m]);
        let p = m / nodes;
        for i in 0..ns {
            let row = &phi[i * ns..(i + 1) * ns];
            let mut acc: f64 = row.iter().zip(x.iter()).map(|(r, v)| r * v).sum();
            let g = &g[i * m..(i + 1) * m];
            if p == 2 {
                // Two forces (the field sets' case), unrolled: node by node, the same sums.
                for (gj, uj) in g.chunks_exact(2).zip(u.chunks_exact(2)) {
                    acc += gj[0] * uj[0] + gj[1] * uj[1];
                }
            } else {
                for (gj, uj) in g.chunks_exact(p).zip(u.chunks_exact(p)) {
                    acc += gj.iter().zip(uj).map(|(a, b)| a * b).sum::<f64>();
                }
            }
            next[i] = acc;
        }
        x.copy_from_slice(next);
    }
}

/// q̈ = M₀⁻¹B u − Σⱼ (M₀⁻¹K₀ qⱼ + M₀⁻¹C₀ q̇ⱼ) for `n` dofs and `p` inputs (`x` = [q, q̇]).
/// Always inlined, so that a call with literal sizes is unrolled on sizes the compiler
/// knows (the same sums in the same order).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn accelerations(
    n: usize,
    p: usize,
    mb: &[f64],
    mk: &[f64],
    mc: &[f64],
    x: &[f64],
    u: &[f64],
    out: &mut [f64],
) {
    let (mb, mk, mc, u) = (&mb[..n * p], &mk[..n * n], &mc[..n * n], &u[..p]);
    let (q, qd) = (&x[..n], &x[n..2 * n]);
    for (i, qdd) in out[..n].iter_mut().enumerate() {
        let mut a: f64 = (0..p).map(|j| mb[i * p + j] * u[j]).sum();
        for j in 0..n {
            a -= mk[i * n + j] * q[j] + mc[i * n + j] * qd[j];
        }
        *qdd = a;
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
    let on_grid = (f.input.dt_s - h).abs() <= 1e-12 * h;
    let discrete = lti.discretize(h);
    let regular = Step::of(&discrete);
    // Output steps with no cut and the input on the grid: their `sub` steps in one.
    let whole = (sub > 1).then(|| Composite::of(&discrete, sub));
    let mut nodes = vec![0.0; (sub + 1) * p];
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
    // The input at output sample k (time t).
    let input_at = |k: usize, t: f64, u: &mut [f64]| {
        if on_grid {
            f.input.at_node(k * sub, t, u);
        } else {
            f.input.at(t, u);
        }
    };
    // Sample k's state and accelerations, `u` the input at its time.
    let write = |k: usize, x: &[f64], traj: &mut Trajectory, u: &[f64]| {
        let row = k * n;
        traj.q[row..row + n].copy_from_slice(&x[..n]);
        traj.qd[row..row + n].copy_from_slice(&x[n..]);
        let out = &mut traj.qdd[row..row + n];
        match (n, p) {
            (1, 2) => accelerations(1, 2, &mb, &mk, &mc, x, u, out),
            (2, 2) => accelerations(2, 2, &mb, &mk, &mc, x, u, out),
            (3, 2) => accelerations(3, 2, &mb, &mk, &mc, x, u, out),
            _ => accelerations(n, p, &mb, &mk, &mc, x, u, out),
        }
    };
    // The start's sample (after any blow at t = 0).
    input_at(0, 0.0, &mut u0);
    write(0, &x, traj, &u0);
    let mut cuts = Vec::new();
    let active = f.is_active();
    // Whether `u1` holds the input at the coming step's start (the last step's end, the
    // same time to the bit: both are the step's index times h).
    let mut have_start = false;
    for k in 0..steps {
        if let Some(w) = whole.as_ref().filter(|_| active && on_grid) {
            let (a, bnd) = (k as f64 * dt, (k + 1) as f64 * dt);
            f.input.cuts_in(a, bnd, &mut cuts);
            if cuts.is_empty() {
                if have_start {
                    nodes[..p].copy_from_slice(&u1);
                } else {
                    f.input.at_node(k * sub, a, &mut nodes[..p]);
                }
                for j in 1..=sub {
                    let t = (k * sub + j) as f64 * h;
                    f.input
                        .at_node(k * sub + j, t, &mut nodes[j * p..(j + 1) * p]);
                }
                w.apply(&mut x, &mut next, &nodes);
                u1.copy_from_slice(&nodes[sub * p..]);
                have_start = true;
                for (col, imp) in f.input.jumps_near(bnd, h) {
                    jump(&mut x, col, imp);
                }
                // The step's last node is the input at the sample.
                write(k + 1, &x, traj, &u1);
                continue;
            }
        }
        for s in 0..sub {
            let a = (k * sub + s) as f64 * h;
            let bnd = (k * sub + s + 1) as f64 * h;
            if !active {
                regular.apply(&mut x, &mut next, &u0, &u0);
                continue;
            }
            f.input.cuts_in(a, bnd, &mut cuts);
            if cuts.is_empty() {
                // Whole steps end on the input grid's nodes when its step is h.
                let node = k * sub + s;
                if have_start {
                    std::mem::swap(&mut u0, &mut u1);
                } else if on_grid {
                    f.input.at_node(node, a, &mut u0);
                } else {
                    f.input.at(a, &mut u0);
                }
                if on_grid {
                    f.input.at_node(node + 1, bnd, &mut u1);
                } else {
                    f.input.at(bnd, &mut u1);
                }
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
        input_at(k + 1, t, &mut u0);
        write(k + 1, &x, traj, &u0);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The composite of four steps against the four steps taken one by one (the naive
    /// reference), on a two-dof structure with one, two (the unrolled case) and three
    /// inputs and a random input at the nodes.
    #[test]
    fn a_composite_step_is_its_steps_taken_one_by_one() {
        let (m, c, k) = (
            [2.0, 0.3, 0.3, 1.0],
            [0.4, -0.1, -0.1, 0.2],
            [900.0, -300.0, -300.0, 500.0],
        );
        let b_all = [1.0, 0.5, -0.2, 1.0, 0.3, -0.7];
        let mut seed = 7u64;
        let mut draw = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for p in 1..=3 {
            // B is 2 × p, row-major.
            let b: Vec<f64> = (0..2)
                .flat_map(|i| (0..p).map(move |j| b_all[i * 3 + j]))
                .collect();
            let lti = Lti::new(2, &m, &c, &k, &b, p).expect("lti");
            let d = lti.discretize(1.0 / 512.0);
            let (single, whole) = (Step::of(&d), Composite::of(&d, 4));
            let nodes: Vec<f64> = (0..5 * p).map(|_| 100.0 * draw()).collect();
            let x0: Vec<f64> = (0..4).map(|_| draw()).collect();
            let (mut x, mut next) = (x0.clone(), vec![0.0; 4]);
            for j in 0..4 {
                single.apply(
                    &mut x,
                    &mut next,
                    &nodes[p * j..p * (j + 1)],
                    &nodes[p * (j + 1)..p * (j + 2)],
                );
            }
            let mut y = x0;
            whole.apply(&mut y, &mut next, &nodes);
            let scale = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for (a, b) in x.iter().zip(&y) {
                assert!((a - b).abs() <= 1e-12 * scale, "p {p}: {x:?} against {y:?}");
            }
        }
    }
}
