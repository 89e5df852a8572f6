//! Small dense kernels on row-major slices, allocation-free for the time-step loops.

/// In-place Cholesky factorisation A = L Lᵀ of an n×n SPD matrix (lower triangle kept).
/// Returns false when A is not positive definite.
pub(crate) fn cholesky(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    true
}

/// Solves L Lᵀ x = b in place, with `l` from [`cholesky`].
pub(crate) fn chol_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// out = A x for an n×n matrix.
#[inline]
pub(crate) fn matvec(a: &[f64], x: &[f64], out: &mut [f64], n: usize) {
    for (i, o) in out.iter_mut().enumerate().take(n) {
        let row = &a[i * n..(i + 1) * n];
        *o = row.iter().zip(x).map(|(p, q)| p * q).sum();
    }
}

/// out = A B for n×n matrices (fixed-size kernels up to 16).
pub(crate) fn matmul(a: &[f64], b: &[f64], out: &mut [f64], n: usize) {
    macro_rules! fixed {
        ($($d:literal)*) => {
            match n {
                $($d => matmul_fixed::<$d>(a, b, out),)*
                _ => matmul_dyn(a, b, out, n),
            }
        };
    }
    fixed!(2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
}

#[inline(always)]
fn matmul_fixed<const D: usize>(a: &[f64], b: &[f64], out: &mut [f64]) {
    let (a, b, out) = (&a[..D * D], &b[..D * D], &mut out[..D * D]);
    for i in 0..D {
        let mut row = [0.0f64; D];
        for k in 0..D {
            let aik = a[i * D + k];
            for j in 0..D {
                row[j] += aik * b[k * D + j];
            }
        }
        out[i * D..i * D + D].copy_from_slice(&row);
    }
}

fn matmul_dyn(a: &[f64], b: &[f64], out: &mut [f64], n: usize) {
    out[..n * n].iter_mut().for_each(|v| *v = 0.0);
    for i in 0..n {
        for k in 0..n {
            let aik = a[i * n + k];
            if aik == 0.0 {
                continue;
            }
            let brow = &b[k * n..(k + 1) * n];
            let orow = &mut out[i * n..(i + 1) * n];
            for (o, bv) in orow.iter_mut().zip(brow) {
                *o += aik * bv;
            }
        }
    }
}

/// Maximum absolute row sum ‖A‖∞.
pub(crate) fn norm_inf(a: &[f64], n: usize) -> f64 {
    (0..n)
        .map(|i| a[i * n..(i + 1) * n].iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Scratch and tolerance for [`expm_action`].
#[derive(Debug, Clone)]
pub(crate) struct ExpScratch {
    term: Vec<f64>,
    next: Vec<f64>,
    tol: f64,
}

impl ExpScratch {
    /// Full double precision: the series runs until its terms fall below 1e-16 of the sum.
    pub(crate) fn new(n: usize) -> Self {
        Self::with_tolerance(n, 1e-16)
    }

    /// The series stops once a term falls below `tol` of the partial sum.
    pub(crate) fn with_tolerance(n: usize, tol: f64) -> Self {
        Self {
            term: vec![0.0; n],
            next: vec![0.0; n],
            tol,
        }
    }
}

/// v ← exp(Ω) v by a truncated Taylor series, split into p = ⌈‖Ω‖∞/2⌉ equal sub-steps so that
/// no term grows large (no cancellation), each series run until its terms fall below the
/// scratch's tolerance of the partial sum. `omega` is n×n. Sizes up to 16 run on fixed-size
/// kernels.
pub(crate) fn expm_action(omega: &[f64], n: usize, v: &mut [f64], ws: &mut ExpScratch) {
    macro_rules! fixed {
        ($($d:literal)*) => {
            match n {
                $($d => expm_action_fixed::<$d>(omega, v, ws.tol),)*
                _ => expm_action_dyn(omega, n, v, ws),
            }
        };
    }
    fixed!(2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
}

const TAYLOR_MAX_TERMS: usize = 60;

fn sub_steps(omega: &[f64], n: usize) -> usize {
    (norm_inf(omega, n) / 2.0).ceil().max(1.0) as usize
}

/// Fixed-size kernel: Ω is copied once, transposed and scaled by 1/p, so each term is a sweep
/// of columns with two independent partial sums (shorter dependency chains, vectorisable
/// over rows); the stopping test compares the term with the vector's size at the start of
/// the sub-step (the balanced state's exponential neither grows nor shrinks it much).
#[inline(always)]
fn expm_action_fixed<const D: usize>(omega: &[f64], v: &mut [f64], tol: f64) {
    let a: &[f64] = &omega[..D * D];
    let p = sub_steps(a, D);
    let inv_p = 1.0 / p as f64;
    let mut cols = [[0.0f64; D]; D];
    for i in 0..D {
        for j in 0..D {
            cols[j][i] = a[i * D + j] * inv_p;
        }
    }
    let mut acc = [0.0f64; D];
    acc.copy_from_slice(&v[..D]);
    for _ in 0..p {
        let scale = acc.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let mut term = acc;
        let mut k = 1usize;
        loop {
            let mut even = [0.0f64; D];
            let mut odd = [0.0f64; D];
            let mut j = 0;
            while j + 1 < D {
                let (t0, t1) = (term[j], term[j + 1]);
                for i in 0..D {
                    even[i] += cols[j][i] * t0;
                    odd[i] += cols[j + 1][i] * t1;
                }
                j += 2;
            }
            if j < D {
                let t0 = term[j];
                for i in 0..D {
                    even[i] += cols[j][i] * t0;
                }
            }
            let c = 1.0 / k as f64;
            let mut tn = 0.0f64;
            for i in 0..D {
                let t = (even[i] + odd[i]) * c;
                term[i] = t;
                acc[i] += t;
                tn = tn.max(t.abs());
            }
            k += 1;
            if tn <= tol * scale || k > TAYLOR_MAX_TERMS {
                break;
            }
        }
    }
    v[..D].copy_from_slice(&acc);
}

fn expm_action_dyn(omega: &[f64], n: usize, v: &mut [f64], ws: &mut ExpScratch) {
    let p = sub_steps(omega, n);
    let inv_p = 1.0 / p as f64;
    for _ in 0..p {
        ws.term[..n].copy_from_slice(&v[..n]);
        let mut k = 1usize;
        loop {
            matvec(omega, &ws.term, &mut ws.next, n);
            let c = inv_p / k as f64;
            let mut tn = 0.0f64;
            let mut vn = 0.0f64;
            for i in 0..n {
                let t = ws.next[i] * c;
                ws.term[i] = t;
                v[i] += t;
                tn = tn.max(t.abs());
                vn = vn.max(v[i].abs());
            }
            k += 1;
            if tn <= ws.tol * vn || k > TAYLOR_MAX_TERMS {
                break;
            }
        }
    }
}

/// The full matrix exponential exp(Ω), as columns of the action on the unit vectors.
pub(crate) fn expm(omega: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n * n];
    let mut col = vec![0.0; n];
    let mut ws = ExpScratch::new(n);
    for j in 0..n {
        col.iter_mut().for_each(|v| *v = 0.0);
        col[j] = 1.0;
        expm_action(omega, n, &mut col, &mut ws);
        for i in 0..n {
            out[i * n + j] = col[i];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_rotation_generator_is_rotation() {
        // Ω = [[0, θ], [-θ, 0]] → exp Ω = [[cos θ, sin θ], [-sin θ, cos θ]] for large θ too.
        for theta in [0.3, 2.0, 7.5, 31.0] {
            let e = expm(&[0.0, theta, -theta, 0.0], 2);
            let (s, c) = f64::sin_cos(theta);
            for (got, want) in e.iter().zip([c, s, -s, c]) {
                assert!((got - want).abs() < 1e-13, "θ={theta}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn cholesky_solves_spd_system() {
        let mut a = vec![4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0];
        let orig = a.clone();
        assert!(cholesky(&mut a, 3));
        let mut x = vec![1.0, -2.0, 0.5];
        let b = x.clone();
        chol_solve(&a, 3, &mut x);
        let mut ax = vec![0.0; 3];
        matvec(&orig, &x, &mut ax, 3);
        for (p, q) in ax.iter().zip(&b) {
            assert!((p - q).abs() < 1e-14);
        }
    }
}
