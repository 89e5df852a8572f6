#![allow(missing_docs)] // criterion_group! generates undocumented items
//! The eigen step of SSI-cov (one per model order): the eigenvalues of a state matrix above
//! the real axis with their vectors seen at the channels, at the orders of a stabilisation
//! diagram, on SSI-like matrices (lightly damped rotations mixed by a similarity). Peers in
//! the same run: nalgebra's real Schur form with its vectors and inverse iteration on the
//! quasi-triangular factor (the module's earlier path), and faer's full eigen-decomposition.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use faer::Mat;
use nalgebra::DMatrix;
use spanlab_modal::eigen::{hessenberg_eigenvalues, upper_eigenpairs};

fn ssi_like(n: usize) -> DMatrix<f64> {
    let mut seed = 7u64;
    let mut draw = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut d = DMatrix::<f64>::zeros(n, n);
    for k in 0..n / 2 {
        let w = 0.1 + 2.5 * k as f64 / n as f64;
        let r = 0.999 - 0.05 * draw().abs();
        let (c, s) = (r * w.cos(), r * w.sin());
        d[(2 * k, 2 * k)] = c;
        d[(2 * k, 2 * k + 1)] = -s;
        d[(2 * k + 1, 2 * k)] = s;
        d[(2 * k + 1, 2 * k + 1)] = c;
    }
    let m = DMatrix::<f64>::from_fn(n, n, |i, j| f64::from(i == j) + 0.3 * draw());
    let inv = m.clone().try_inverse().expect("invertible");
    &m * d * inv
}

fn eigen_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("ssi_eigen_step");
    for n in [10usize, 30, 60] {
        let b = ssi_like(n);
        let fb = Mat::<f64>::from_fn(n, n, |i, j| b[(i, j)]);
        let p = DMatrix::<f64>::from_fn(3, n, |i, j| ((i + 1) * (j + 2)) as f64 % 7.0 - 3.0);
        g.bench_with_input(
            BenchmarkId::new("spanlab upper_eigenpairs", n),
            &n,
            |bch, _| {
                bch.iter(|| upper_eigenpairs(std::hint::black_box(&b).clone(), 1e-12, &p, |_| true))
            },
        );
        g.bench_with_input(
            BenchmarkId::new("nalgebra real Schur form with Q", n),
            &n,
            |bch, _| {
                bch.iter(|| {
                    nalgebra::linalg::Schur::try_new(
                        std::hint::black_box(&b).clone(),
                        f64::EPSILON,
                        200 * n,
                    )
                })
            },
        );
        let (_, h) = nalgebra::linalg::Hessenberg::new(b.clone()).unpack();
        let h_rows: Vec<f64> = (0..n * n)
            .map(|k| {
                if k / n > k % n + 1 {
                    0.0
                } else {
                    h[(k / n, k % n)]
                }
            })
            .collect();
        g.bench_with_input(
            BenchmarkId::new("spanlab hessenberg_eigenvalues", n),
            &n,
            |bch, _| bch.iter(|| hessenberg_eigenvalues(std::hint::black_box(&h_rows).clone(), n)),
        );
        g.bench_with_input(BenchmarkId::new("faer full eigen", n), &n, |bch, _| {
            bch.iter(|| std::hint::black_box(&fb).eigen().expect("faer"))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(2));
    targets = eigen_step
}
criterion_main!(benches);
