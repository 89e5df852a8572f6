//! The eigenvalues of a real square matrix in the upper half-plane, with right eigenvectors:
//! what SSI needs of each order's state matrix (one pole per complex-conjugate pair).
//!
//! B = Q H Qᵀ with H upper Hessenberg (nalgebra, Q formed). The eigenvalues come from
//! Francis' implicit double-shift QR iteration on H that updates only the active window and
//! keeps neither the Schur form nor its vectors ([`hessenberg_eigenvalues`]: the
//! eigenvalue-only variant of the algorithm, as in EISPACK's `hqr`, with exceptional shifts
//! after 10 and 20 sweeps without deflation). Each wanted eigenvalue's vector then comes
//! from inverse iteration on H − μI, whose LU costs O(n²), and x = Q y (formed only through
//! the projection the caller wants). At the orders of a stabilisation diagram this costs
//! less than nalgebra's real Schur form with its vectors, the module's earlier path
//! (`cargo bench -p spanlab-modal --bench eigen` prints both); the tests below hold it
//! against faer's full eigen-decomposition.

use nalgebra::{Complex, DMatrix};

/// One eigenvalue μ (Im μ > `im_floor`·|μ|) and its right eigenvector x seen through a
/// projection: P x, with x of unit 2-norm (its phase arbitrary); empty when not wanted.
pub struct EigenPair {
    /// μ.
    pub value: Complex<f64>,
    /// P x, where B x = μ x.
    pub projected: Vec<Complex<f64>>,
}

/// The eigenpairs of `b` whose eigenvalue lies above the real axis by more than
/// `im_floor` × its modulus, each vector through the projection `p` (rows × n; SSI passes
/// the observation matrix, so that only the mode shape at the channels is formed) where
/// `wanted(μ)` holds, else empty. None when `b` is not finite or the QR iteration does not
/// converge.
pub fn upper_eigenpairs(
    b: DMatrix<f64>,
    im_floor: f64,
    p: &DMatrix<f64>,
    wanted: impl Fn(Complex<f64>) -> bool,
) -> Option<Vec<EigenPair>> {
    let n = b.nrows();
    if n == 0 || b.ncols() != n || b.iter().any(|v| !v.is_finite()) || p.ncols() != n {
        return None;
    }
    let (q, h) = nalgebra::linalg::Hessenberg::new(b).unpack();
    // Row-major, exactly Hessenberg (zeros below the subdiagonal).
    let h_rows: Vec<f64> = (0..n * n)
        .map(|k| {
            let (i, j) = (k / n, k % n);
            if i > j + 1 { 0.0 } else { h[(i, j)] }
        })
        .collect();
    let values = hessenberg_eigenvalues(h_rows.clone(), n)?;
    // x = Q y: the projection of x is (P Q) y, and |x| = |y|.
    let pq = p * q;
    let scale = h_rows.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut work = vec![Complex::new(0.0, 0.0); n * n];
    let out = values
        .into_iter()
        .filter(|mu| mu.im > im_floor * mu.norm())
        .map(|mu| {
            if !wanted(mu) {
                return EigenPair {
                    value: mu,
                    projected: Vec::new(),
                };
            }
            let y = inverse_iteration(&h_rows, n, mu, scale.max(f64::MIN_POSITIVE), &mut work);
            let projected = (0..pq.nrows())
                .map(|i| (0..n).map(|j| y[j] * pq[(i, j)]).sum())
                .collect();
            EigenPair {
                value: mu,
                projected,
            }
        })
        .collect();
    Some(out)
}

/// The n eigenvalues of the upper Hessenberg matrix `h` (n×n, row-major; entries below the
/// subdiagonal zero), in no particular order, by Francis' implicit double-shift QR on the
/// active window only. None when an eigenvalue has not deflated after 30 × max(n, 10)
/// sweeps.
pub fn hessenberg_eigenvalues(mut h: Vec<f64>, n: usize) -> Option<Vec<Complex<f64>>> {
    let at = |i: usize, j: usize| i * n + j;
    let norm: f64 = (0..n)
        .flat_map(|i| (i.saturating_sub(1)..n).map(move |j| (i, j)))
        .map(|(i, j)| h[at(i, j)].abs())
        .sum();
    let mut out = vec![Complex::new(0.0, 0.0); n];
    if norm == 0.0 {
        return Some(out);
    }
    let max_sweeps = 30 * n.max(10);
    // `hi` is the bottom row of the active block; `shift` accumulates exceptional shifts.
    let mut hi = n as isize - 1;
    let mut shift = 0.0;
    let mut sweeps = 0usize;
    while hi >= 0 {
        let e = hi as usize;
        // The active block starts below the last negligible subdiagonal entry.
        let mut lo = e;
        while lo > 0 {
            let mut s = h[at(lo - 1, lo - 1)].abs() + h[at(lo, lo)].abs();
            if s == 0.0 {
                s = norm;
            }
            if h[at(lo, lo - 1)].abs() + s == s {
                h[at(lo, lo - 1)] = 0.0;
                break;
            }
            lo -= 1;
        }
        let x = h[at(e, e)];
        if lo == e {
            // A 1×1 block deflated: a real eigenvalue.
            out[e] = Complex::new(x + shift, 0.0);
            hi -= 1;
            sweeps = 0;
            continue;
        }
        let y = h[at(e - 1, e - 1)];
        let w = h[at(e, e - 1)] * h[at(e - 1, e)];
        if lo == e - 1 {
            // A 2×2 block deflated: its two eigenvalues.
            let p = 0.5 * (y - x);
            let d = p * p + w;
            let z = d.abs().sqrt();
            let x = x + shift;
            if d >= 0.0 {
                let z = p + z.copysign(p);
                out[e - 1] = Complex::new(x + z, 0.0);
                out[e] = Complex::new(if z != 0.0 { x - w / z } else { x + z }, 0.0);
            } else {
                out[e - 1] = Complex::new(x + p, z);
                out[e] = Complex::new(x + p, -z);
            }
            hi -= 2;
            sweeps = 0;
            continue;
        }
        if sweeps == max_sweeps {
            return None;
        }
        let (mut x, mut y, mut w) = (x, y, w);
        if sweeps == 10 || sweeps == 20 {
            // An exceptional shift breaks a cycle the standard shifts can fall into.
            shift += x;
            for i in 0..=e {
                h[at(i, i)] -= x;
            }
            let s = h[at(e, e - 1)].abs() + h[at(e - 1, e - 2)].abs();
            x = 0.75 * s;
            y = x;
            w = -0.4375 * s * s;
        }
        sweeps += 1;
        // The double shift's first column, and where the bulge may start: the lowest row m
        // whose subdiagonal entry is small enough for the bulge to be chased from there.
        let mut m = e - 2;
        let (mut p, mut q, mut r);
        loop {
            let z = h[at(m, m)];
            let (rr, ss) = (x - z, y - z);
            p = (rr * ss - w) / h[at(m + 1, m)] + h[at(m, m + 1)];
            q = h[at(m + 1, m + 1)] - z - rr - ss;
            r = h[at(m + 2, m + 1)];
            // (Never 0 in exact arithmetic, since h[m + 2][m + 1] ≠ 0 in the active block.)
            let s = (p.abs() + q.abs() + r.abs()).max(f64::MIN_POSITIVE);
            p /= s;
            q /= s;
            r /= s;
            if m == lo {
                break;
            }
            let u = h[at(m, m - 1)].abs() * (q.abs() + r.abs());
            let v = p.abs() * (h[at(m - 1, m - 1)].abs() + z.abs() + h[at(m + 1, m + 1)].abs());
            if u + v == v {
                break;
            }
            m -= 1;
        }
        for i in m + 2..=e {
            h[at(i, i - 2)] = 0.0;
            if i != m + 2 {
                h[at(i, i - 3)] = 0.0;
            }
        }
        // Chase the bulge down the active block with 3×3 (last: 2×2) reflections.
        for k in m..e {
            let last = k == e - 1;
            let mut scale = 1.0;
            if k != m {
                p = h[at(k, k - 1)];
                q = h[at(k + 1, k - 1)];
                r = if last { 0.0 } else { h[at(k + 2, k - 1)] };
                scale = p.abs() + q.abs() + r.abs();
                if scale != 0.0 {
                    p /= scale;
                    q /= scale;
                    r /= scale;
                }
            }
            let s = (p * p + q * q + r * r).sqrt().copysign(p);
            if s == 0.0 {
                continue;
            }
            if k == m {
                if lo != m {
                    h[at(k, k - 1)] = -h[at(k, k - 1)];
                }
            } else {
                h[at(k, k - 1)] = -s * scale;
            }
            p += s;
            let (vx, vy, vz) = (p / s, q / s, r / s);
            let (q, r) = (q / p, r / p);
            // Rows k, k + 1 (and k + 2), columns k..=e, as slices.
            let (row0, rest) = h[k * n..].split_at_mut(n);
            let (row1, rest) = rest.split_at_mut(n);
            let (row0, row1) = (&mut row0[k..=e], &mut row1[k..=e]);
            if last {
                for (a0, a1) in row0.iter_mut().zip(row1.iter_mut()) {
                    let t = *a0 + q * *a1;
                    *a1 -= t * vy;
                    *a0 -= t * vx;
                }
            } else {
                let row2 = &mut rest[k..=e];
                for ((a0, a1), a2) in row0.iter_mut().zip(row1.iter_mut()).zip(row2.iter_mut()) {
                    let t = *a0 + q * *a1 + r * *a2;
                    *a2 -= t * vz;
                    *a1 -= t * vy;
                    *a0 -= t * vx;
                }
            }
            for i in lo..=e.min(k + 3) {
                let mut t = vx * h[at(i, k)] + vy * h[at(i, k + 1)];
                if !last {
                    t += vz * h[at(i, k + 2)];
                    h[at(i, k + 2)] -= t * r;
                }
                h[at(i, k + 1)] -= t * q;
                h[at(i, k)] -= t;
            }
        }
    }
    Some(out)
}

/// A unit vector y with (H − μI) y ≈ 0, H (`t`, n×n row-major) upper Hessenberg: the LU
/// of H − μI with partial pivoting between neighbouring rows, then one solve from a fixed
/// start (μ is accurate to rounding, so one step of inverse iteration leaves only rounding
/// in the other eigenvectors' directions).
fn inverse_iteration(
    t: &[f64],
    n: usize,
    mu: Complex<f64>,
    scale: f64,
    a: &mut [Complex<f64>],
) -> Vec<Complex<f64>> {
    // T − μI on and above the subdiagonal (the LU touches nothing else).
    for i in 0..n {
        for j in i.saturating_sub(1)..n {
            a[i * n + j] = Complex::new(t[i * n + j], 0.0);
        }
        a[i * n + i] -= mu;
    }
    // A zero pivot (μ exact) is replaced by a tiny one: the solve then blows up along the
    // eigenvector, as inverse iteration wants.
    let tiny = f64::EPSILON * scale;
    let mut y: Vec<Complex<f64>> = (0..n)
        .map(|i| Complex::new(1.0 + 0.37 * (i as f64).sin(), 0.0))
        .collect();
    // Forward elimination, the right-hand side along.
    for k in 0..n.saturating_sub(1) {
        let (head, tail) = a.split_at_mut((k + 1) * n);
        let (row, next) = (&mut head[k * n..], &mut tail[..n]);
        if next[k].norm_sqr() > row[k].norm_sqr() {
            row[k..].swap_with_slice(&mut next[k..]);
            y.swap(k, k + 1);
        }
        if row[k].norm() < tiny {
            row[k] = Complex::new(tiny, 0.0);
        }
        let l = next[k] / row[k];
        for (x, r) in next[k..].iter_mut().zip(&row[k..]) {
            *x -= l * r;
        }
        let v = y[k];
        y[k + 1] -= l * v;
    }
    if n > 0 && a[n * n - 1].norm() < tiny {
        a[n * n - 1] = Complex::new(tiny, 0.0);
    }
    for i in (0..n).rev() {
        let row = &a[i * n..(i + 1) * n];
        let s: Complex<f64> = row[i + 1..]
            .iter()
            .zip(&y[i + 1..])
            .map(|(r, v)| r * v)
            .sum();
        y[i] = (y[i] - s) / row[i];
    }
    let norm = y.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
    if norm > 0.0 && norm.is_finite() {
        y.iter_mut().for_each(|c| *c /= norm);
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    /// Against faer's full eigen-decomposition (a peer library): the same eigenvalues above
    /// the real axis, and each vector an eigenvector (B x = μ x to rounding), on random
    /// matrices and on SSI-like ones (eigenvalues near the unit circle, close pairs).
    #[test]
    fn the_upper_eigenpairs_are_faers() {
        let mut seed = 11u64;
        let mut draw = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for case in 0..60 {
            let n = 2 + (case % 30) * 2;
            let mut b = DMatrix::<f64>::from_fn(n, n, |_, _| draw());
            if case % 2 == 1 {
                // Lightly damped rotations (SSI's poles), one close pair, mixed by a similarity.
                let mut d = DMatrix::<f64>::zeros(n, n);
                for k in 0..n / 2 {
                    let w = 0.1 + 0.5 * k as f64 / n as f64 + if k == 1 { 0.098 } else { 0.0 };
                    let r = 0.999 - 0.01 * draw().abs();
                    let (c, s) = (r * w.cos(), r * w.sin());
                    d[(2 * k, 2 * k)] = c;
                    d[(2 * k, 2 * k + 1)] = -s;
                    d[(2 * k + 1, 2 * k)] = s;
                    d[(2 * k + 1, 2 * k + 1)] = c;
                }
                let m = DMatrix::<f64>::from_fn(n, n, |i, j| f64::from(i == j) + 0.3 * draw());
                let inv = m.clone().try_inverse().expect("invertible");
                b = &m * d * inv;
            }
            let ours = upper_eigenpairs(b.clone(), 1e-12, &DMatrix::identity(n, n), |_| true)
                .expect("converges");
            let fm = Mat::<f64>::from_fn(n, n, |i, j| b[(i, j)]);
            let peer = fm.eigen().expect("faer");
            let mut want: Vec<Complex<f64>> = peer
                .S()
                .column_vector()
                .iter()
                .map(|c| Complex::new(c.re, c.im))
                .filter(|c| c.im > 1e-12 * c.norm())
                .collect();
            let mut got: Vec<Complex<f64>> = ours.iter().map(|p| p.value).collect();
            let key = |c: &Complex<f64>| (c.arg(), c.norm());
            want.sort_by(|a, b| key(a).partial_cmp(&key(b)).expect("finite"));
            got.sort_by(|a, b| key(a).partial_cmp(&key(b)).expect("finite"));
            assert_eq!(got.len(), want.len(), "case {case}");
            let bn = b.norm();
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).norm() <= 1e-9 * bn, "case {case}: {g} against {w}");
            }
            for p in &ours {
                let residual: f64 = (0..n)
                    .map(|i| {
                        let bx: Complex<f64> = (0..n).map(|j| p.projected[j] * b[(i, j)]).sum();
                        (bx - p.value * p.projected[i]).norm_sqr()
                    })
                    .sum::<f64>()
                    .sqrt();
                assert!(residual <= 1e-9 * bn, "case {case}: |Bx - μx| {residual}");
            }
        }
    }

    /// The eigenvalue-only QR on the cases that trouble it: a cyclic permutation (the
    /// standard shifts stall on it until an exceptional shift), a block that has already
    /// split, repeated eigenvalues, a triangular matrix and the zero matrix; against faer.
    #[test]
    fn the_hessenberg_eigenvalues_hold_on_hard_cases() {
        let n = 6;
        let cyclic = DMatrix::<f64>::from_fn(n, n, |i, j| f64::from(i == (j + 1) % n));
        let mut split = DMatrix::<f64>::from_fn(n, n, |i, j| {
            if i > j + 1 {
                0.0
            } else {
                1.0 + (i * n + j) as f64 % 5.0
            }
        });
        split[(3, 2)] = 0.0;
        // Three copies of one lightly damped rotation, mixed by a similarity.
        let (c, sn) = (0.99 * 0.3f64.cos(), 0.99 * 0.3f64.sin());
        let d = DMatrix::<f64>::from_fn(n, n, |i, j| match (i / 2 == j / 2, i % 2, j % 2) {
            (true, 0, 0) | (true, 1, 1) => c,
            (true, 0, 1) => -sn,
            (true, 1, 0) => sn,
            _ => 0.0,
        });
        let m = DMatrix::<f64>::from_fn(n, n, |i, j| {
            f64::from(i == j) + 0.1 * ((3 * i + j) % 4) as f64
        });
        let repeated = &m * d * m.clone().try_inverse().expect("invertible");
        let triangular =
            DMatrix::<f64>::from_fn(
                n,
                n,
                |i, j| if i > j { 0.0 } else { (1 + i + 2 * j) as f64 },
            );
        let zero = DMatrix::<f64>::zeros(n, n);
        for (name, b) in [
            ("cyclic", cyclic),
            ("split", split),
            ("repeated", repeated),
            ("triangular", triangular),
            ("zero", zero),
        ] {
            let (_, h) = nalgebra::linalg::Hessenberg::new(b.clone()).unpack();
            let rows = (0..n * n)
                .map(|k| {
                    if k / n > k % n + 1 {
                        0.0
                    } else {
                        h[(k / n, k % n)]
                    }
                })
                .collect();
            let got = hessenberg_eigenvalues(rows, n).expect("converges");
            let fm = Mat::<f64>::from_fn(n, n, |i, j| b[(i, j)]);
            let want: Vec<Complex<f64>> = fm
                .eigenvalues()
                .expect("faer")
                .iter()
                .map(|c| Complex::new(c.re, c.im))
                .collect();
            assert_eq!(got.len(), want.len(), "{name}");
            // Each of faer's eigenvalues matched by one of ours (repeated ones in any order).
            let tol = 1e-9 * (1.0 + b.norm());
            let mut unused = got.clone();
            for w in &want {
                let k = (0..unused.len())
                    .min_by(|&i, &j| (unused[i] - w).norm().total_cmp(&(unused[j] - w).norm()))
                    .expect("as many eigenvalues");
                assert!(
                    (unused[k] - w).norm() <= tol,
                    "{name}: {} against {w}",
                    unused[k]
                );
                unused.swap_remove(k);
            }
        }
    }
}
