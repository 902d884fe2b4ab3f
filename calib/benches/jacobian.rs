//! The 3 x 32 identification Jacobian (and the 6 x 32 pose variant) of the ZU18 (paper
//! Table 2) at perturbed parameters.
//!
//! Run with `cargo bench -p calib --bench jacobian`.

use calib::Kinematics;
use core::hint::black_box;
use criterion::{criterion_group, criterion_main, Criterion};

#[path = "support/zu18.rs"]
#[allow(dead_code)]
mod zu18;

fn jacobian(c: &mut Criterion) {
    let chain = zu18::chain();
    let qs = zu18::configurations(64);
    let mut g = c.benchmark_group("zu18_jacobian");
    g.bench_function("position_3x32", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(&chain).position_jacobian(black_box(&qs[i]))
        })
    });
    g.bench_function("pose_6x32", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(&chain).pose_jacobian(black_box(&qs[i]))
        })
    });
    g.finish();
}

criterion_group!(benches, jacobian);
criterion_main!(benches);
