//! Whole identifications of the paper's ZU18 experiment (Table 2, tool z = 15 mm, preset
//! errors +-0.5 mm / +-0.1 deg on all 32 parameters): adaptive ridge with 5-fold CV on the
//! default grid to convergence, least squares on the paper's 22-parameter set, and a 1500-pose
//! least squares.
//!
//! Run with `cargo bench -p calib --bench ridge -- --warm-up-time 1 --measurement-time 3`.
//!
//! Medians on the shared 2-core development machine (noisy: other engineers' jobs were
//! running; `--warm-up-time 1 --measurement-time 3`):
//!
//! | bench | median | target |
//! |---|---|---|
//! | ridge, CV 5 folds, 45-value grid, 32 parameters, 40 poses, sigma 0.02 mm | 7.2 - 8.5 ms | 1 ms (not met) |
//! | ridge, same, noise-free | 5.0 - 5.9 ms | |
//! | least squares, 22 parameters, 40 poses | 0.35 - 0.36 ms | |
//! | least squares, 22 parameters, 1500 poses | 7.1 - 7.6 ms | 20 ms |
//!
//! (two runs each; the spread is the machine's load.)
//!
//! Where the ridge time goes (perf): the per-fold eigen-decompositions (~110 us each for
//! 32 x 32, ~37 %), the lambda loop of the cross-validation (~29 %), the Givens rotations of the
//! triangular factors (~17 %).

use calib::sim::Simulator;
use calib::{
    adaptive_ridge, least_squares, IterOptions, JointVector, Kinematics, MdhChain, ParamSet,
    RidgeOptions, Sample,
};
use core::hint::black_box;
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;

#[path = "support/zu18.rs"]
#[allow(dead_code)]
mod zu18;

/// The nominal ZU18 of Table 2.
fn nominal() -> MdhChain<6, 32> {
    MdhChain::new(zu18::model()).expect("32 parameters")
}

fn samples(n: usize, sigma: f64) -> Vec<Sample<6>> {
    // zu18::chain() is the ZU18 at seeded preset errors (+-0.5 mm, +-0.1 deg).
    let truth = zu18::chain().params();
    let mut sim = Simulator::new(nominal(), &truth, 3, sigma).expect("valid");
    let mut out = vec![Sample::new(JointVector::<6>::zeros(), Vector3::zeros()); n];
    sim.fill(&mut out);
    out
}

fn identification(c: &mut Criterion) {
    let nom = nominal();
    let reduced = ParamSet::excluding(
        nom.layout(),
        &[
            "rx_t", "ry_t", "rz_t", "z_t", "d3", "d4", "alpha5", "a5", "theta5", "theta6",
        ],
    )
    .expect("valid names");
    let it = IterOptions::default();
    let ro = RidgeOptions::default();
    let noisy = samples(40, 0.02);
    let clean = samples(40, 0.0);
    let big = samples(1500, 0.02);
    let mut g = c.benchmark_group("zu18_identification");
    g.bench_function("ridge_cv_all32_40poses_sigma0.02", |b| {
        b.iter(|| adaptive_ridge(&nom, black_box(&noisy), &ParamSet::All, &it, &ro).expect("ok"))
    });
    g.bench_function("ridge_cv_all32_40poses_noise_free", |b| {
        b.iter(|| adaptive_ridge(&nom, black_box(&clean), &ParamSet::All, &it, &ro).expect("ok"))
    });
    g.bench_function("ls_reduced22_40poses_sigma0.02", |b| {
        b.iter(|| least_squares(&nom, black_box(&noisy), &reduced, &it).expect("ok"))
    });
    g.sample_size(20);
    g.bench_function("ls_reduced22_1500poses_sigma0.02", |b| {
        b.iter(|| least_squares(&nom, black_box(&big), &reduced, &it).expect("ok"))
    });
    g.finish();
}

criterion_group!(benches, identification);
criterion_main!(benches);
