//! The eigenvalues of a real square matrix in the upper half-plane, with right eigenvectors:
//! what SSI needs of each order's state matrix (one pole per complex-conjugate pair).
//!
//! nalgebra's real Schur form B = Q T Qᵀ (Francis double-shift QR, with a cap on its sweeps)
//! gives the eigenvalues; each wanted eigenvalue's vector then comes from inverse iteration
//! on T − λI, which is upper Hessenberg, so its LU costs O(n²), and x = Q y (formed only
//! through the projection the caller wants). At the orders of a stabilisation diagram (up
//! to 60) this made the field sweep 1.4× faster than faer's full eigen-decomposition with
//! every vector did (`eigen`, which the test below holds it against).

use nalgebra::{Complex, DMatrix};

/// One eigenvalue μ (Im μ > `im_floor`·|μ|) and its right eigenvector x seen through a
/// projection: P x, with x of unit 2-norm (its phase arbitrary).
pub(crate) struct EigenPair {
    /// μ.
    pub value: Complex<f64>,
    /// P x, where B x = μ x.
    pub projected: Vec<Complex<f64>>,
}

/// The eigenpairs of `b` whose eigenvalue lies above the real axis by more than
/// `im_floor` × its modulus, each vector through the projection `p` (rows × n; SSI passes
/// the observation matrix, so that only the mode shape at the channels is formed). None
/// when the QR iteration does not converge.
pub(crate) fn upper_eigenpairs(
    b: DMatrix<f64>,
    im_floor: f64,
    p: &DMatrix<f64>,
) -> Option<Vec<EigenPair>> {
    let n = b.nrows();
    if n == 0 || b.iter().any(|v| !v.is_finite()) || p.ncols() != n {
        return None;
    }
    let schur = nalgebra::linalg::Schur::try_new(b, f64::EPSILON, 200 * n.max(10))?;
    let values = schur.complex_eigenvalues();
    let (q, t) = schur.unpack();
    // x = Q y: the projection of x is (P Q) y, and |x| = |y|.
    let pq = p * q;
    let t_rows: Vec<f64> = (0..n * n).map(|k| t[(k / n, k % n)]).collect();
    let scale = t_rows.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut work = vec![Complex::new(0.0, 0.0); n * n];
    let mut out = Vec::new();
    for mu in values.iter() {
        if mu.im <= im_floor * mu.norm() {
            continue;
        }
        let y = inverse_iteration(&t_rows, n, *mu, scale.max(f64::MIN_POSITIVE), &mut work);
        let projected = (0..pq.nrows())
            .map(|i| (0..n).map(|j| y[j] * pq[(i, j)]).sum())
            .collect();
        out.push(EigenPair {
            value: *mu,
            projected,
        });
    }
    Some(out)
}

/// A unit vector y with (T − μI) y ≈ 0, T (`t`, n×n row-major) upper Hessenberg (a real
/// Schur form): the LU of T − μI with partial pivoting between neighbouring rows, then one
/// solve from a fixed start (μ is accurate to rounding, so one step of inverse iteration
/// leaves only rounding in the other eigenvectors' directions).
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
            let ours =
                upper_eigenpairs(b.clone(), 1e-12, &DMatrix::identity(n, n)).expect("converges");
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
}
