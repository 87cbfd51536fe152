//! The `paper` preset, 10 s at 0.1 ms (100 000 RK4 steps), metrics only: one iteration is one
//! whole run. `scripts/bench_scipy.py` runs this and a scipy version of the same scenario and
//! prints the ratio.

use criterion::{criterion_group, criterion_main, Criterion};
use magdamp_core::simulate;
use std::hint::black_box;

fn paper(c: &mut Criterion) {
    let scenario = magdamp_scenario::load("paper").expect("the embedded preset parses");
    c.bench_function("paper_metrics_only", |b| {
        b.iter(|| simulate(black_box(&scenario), &mut ()).expect("the preset runs"))
    });
}

criterion_group!(benches, paper);
criterion_main!(benches);
