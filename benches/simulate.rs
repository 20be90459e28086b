//! Criterion benchmark of whole closed-loop runs with no trace output: `simulate/planar_example`
//! is the paper's 130 s example (continuous control), `simulate/ur5_example` the UR5 on its
//! free-floating base (`examples/ur5_spatial.toml`), each with Dormand-Prince 5(4) (the default)
//! and 8(5,3) at the same tolerances.

#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use deorbit::sim::{IntegratorKind, Scenario, TraceOptions, simulate};

/// `s` integrated by Dormand-Prince 8(5,3) at its Dormand-Prince 5(4) settings.
fn with_dop853(s: &Scenario) -> Scenario {
    let mut s = s.clone();
    let IntegratorKind::Dopri5 {
        rtol,
        atol,
        max_step,
    } = s.integrator
    else {
        panic!("the examples run Dormand-Prince 5(4)")
    };
    s.integrator = IntegratorKind::Dop853 {
        rtol,
        atol,
        max_step,
    };
    s
}

fn bench(c: &mut Criterion) {
    let mut planar = deorbit::scenario::paper_planar().unwrap().into_scenario();
    planar.trace = TraceOptions::default();
    let root = env!("CARGO_MANIFEST_DIR");
    let path = std::path::Path::new(root).join("examples/ur5_spatial.toml");
    let mut ur5 = deorbit::scenario::load(&path).unwrap().into_scenario();
    ur5.trace = TraceOptions::default();
    let mut group = c.benchmark_group("simulate");
    group.sample_size(20);
    for (name, s) in [
        ("planar_example", planar.clone()),
        ("planar_example_dop853", with_dop853(&planar)),
        ("ur5_example", ur5.clone()),
        ("ur5_example_dop853", with_dop853(&ur5)),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let r = simulate(&s, |_| {}).unwrap();
                assert!(!r.summary.contact_lost);
                r.summary.steps
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
