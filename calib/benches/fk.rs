//! Forward kinematics of the ZU18 (paper Table 2) at perturbed parameters.
//!
//! Run with `cargo bench -p calib --bench fk`. Medians are in the README's performance table,
//! with the machine they were measured on.

use calib::Kinematics;
use core::hint::black_box;
use criterion::{criterion_group, criterion_main, Criterion};

#[path = "support/zu18.rs"]
#[allow(dead_code)]
mod zu18;

fn fk(c: &mut Criterion) {
    let chain = zu18::chain();
    let qs = zu18::configurations(64);
    let mut g = c.benchmark_group("zu18_fk");
    g.bench_function("position", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(&chain).position(black_box(&qs[i]))
        })
    });
    g.bench_function("pose", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(&chain).pose(black_box(&qs[i]))
        })
    });
    g.finish();
}

criterion_group!(benches, fk);
criterion_main!(benches);
