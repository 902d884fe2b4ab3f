//! The redundancy analysis of the ZU18 (paper Table 2, 32 parameters, nominal values), as the
//! macro would run it at compile time: 200 sampled configurations, rules, Givens
//! accumulation, Jacobi SVD, preference-ordered selection and dependencies; and the rules
//! alone.
//!
//! Run with `cargo bench -p calib --bench redundancy`.

use calib::redundancy::{analyze, rules, RedundancyOptions};
use calib::{MdhJoint, MdhModel, Pose6};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn zu18() -> MdhModel<6> {
    let r = |a, d, alpha, beta, lo, hi| MdhJoint::revolute_deg(a, d, alpha, 0.0, beta, [lo, hi]);
    MdhModel::new(
        [
            r(0.0, 142.65, 0.0, None, -360.0, 360.0),
            r(0.0, -181.65, 90.0, None, -85.0, 265.0),
            r(510.0, 0.0, 0.0, Some(0.0), -175.0, 175.0),
            r(400.0, 27.65, 0.0, Some(0.0), -85.0, 265.0),
            r(0.0, 115.0, 90.0, None, -360.0, 360.0),
            r(0.0, 103.5, -90.0, None, -360.0, 360.0),
        ],
        Pose6::translation(0.0, 0.0, 15.0),
    )
}

fn redundancy(c: &mut Criterion) {
    let model = zu18();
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
