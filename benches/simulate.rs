//! Criterion benchmark of a whole closed-loop run: `simulate/planar_example` is the paper's 130 s
//! example (Dormand-Prince 5(4), continuous control) with no trace output.

#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use deorbit::sim::{TraceOptions, simulate};

fn bench(c: &mut Criterion) {
    let mut scenario = deorbit::scenario::paper_planar().unwrap().into_scenario();
    scenario.trace = TraceOptions::default();
    let mut group = c.benchmark_group("simulate");
    group.sample_size(30);
    group.bench_function("planar_example", |b| {
        b.iter(|| {
            let r = simulate(&scenario, |_| {}).unwrap();
            assert!(!r.summary.contact_lost);
            r.summary.steps
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
