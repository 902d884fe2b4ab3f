//! The redundancy analysis of the ZU18 (paper Table 2, 32 parameters, nominal values), as the
//! macro would run it at compile time: 200 sampled configurations, rules, Givens
//! accumulation, Jacobi SVD, preference-ordered selection and dependencies; and the rules
//! alone.
//!
//! Run with `cargo bench -p calib --bench redundancy`.

use calib::redundancy::{analyze, rules, RedundancyOptions};
use core::hint::black_box;
use criterion::{criterion_group, criterion_main, Criterion};

#[path = "support/zu18.rs"]
#[allow(dead_code)]
mod zu18;

fn redundancy(c: &mut Criterion) {
    let model = zu18::model();
    let opts = RedundancyOptions::default();
    let mut g = c.benchmark_group("zu18_redundancy");
    g.sample_size(20);
    g.bench_function("analyze_200_configurations", |b| {
        b.iter(|| analyze::<6, 32>(black_box(&model), black_box(&opts)))
    });
    g.bench_function("rules_only", |b| {
        b.iter(|| rules::<6, 32>(black_box(&model), black_box(&opts)))
    });
    g.finish();
}

criterion_group!(benches, redundancy);
criterion_main!(benches);
