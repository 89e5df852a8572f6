#![allow(missing_docs)] // criterion_group! generates undocumented items
//! One paper run (M = 27 kg, v = 0.33 m/s, 2 modes, 1 TMD, the 17.7 s crossing plus 1.5 s of
//! free vibration at 128 Hz, smooth) per solver, and the default solver at other accuracies.

use criterion::{Criterion, criterion_group, criterion_main};
use spanlab_model::{Scenario, SolverKind, SolverOptions, simulate};

fn paper_run(c: &mut Criterion) {
    let mut s = Scenario::default();
    s.time.free_vibration_s = 1.5;
    let mut g = c.benchmark_group("paper_run");
    for (label, opts) in [
        ("default (auto: 2 substeps)", SolverOptions::default()),
        ("default, 1 substep", SolverOptions::with_substeps(1)),
        ("default, 4 substeps", SolverOptions::with_substeps(4)),
        ("zoh", SolverOptions::with_method(SolverKind::Zoh)),
        (
            "paper (Talbot)",
            SolverOptions::with_method(SolverKind::Paper),
        ),
    ] {
        g.bench_function(label, |b| {
            b.iter(|| simulate(std::hint::black_box(&s), &opts).expect("simulate"))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = paper_run
}
criterion_main!(benches);
