//! Whole identifications of the paper's ZU18 experiment (Table 2, tool z = 15 mm, preset
//! errors +-0.5 mm / +-0.1 deg on all 32 parameters): adaptive ridge with 5-fold CV on the
//! default grid to convergence, least squares on the paper's 22-parameter set, and a 1500-pose
//! least squares.
//!
//! Run with `cargo bench -p calib --bench ridge -- --warm-up-time 1 --measurement-time 3`.
//!
//! Medians on the shared 2-core development machine (noisy: other engineers' jobs were running,
//! load average about 7 on 2 cores; `--warm-up-time 1 --measurement-time 3`; two runs each,
//! before = the eigen-decomposition cross-validation, built and run alternately with this one):
//!
//! | bench | before | now | target |
//! |---|---|---|---|
//! | ridge, CV 5 folds, 45-value grid, 32 parameters, 40 poses, sigma 0.02 mm | 4.88 - 5.31 ms | 3.20 - 3.25 ms | 1 ms (not met) |
//! | ridge, same, noise-free | 4.09 - 4.14 ms | 3.99 - 4.04 ms | |
//! | least squares, 22 parameters, 40 poses | 0.33 ms | 0.33 ms | |
//! | least squares, 22 parameters, 1500 poses | 5.11 - 5.61 ms | 4.96 ms | 20 ms |
//!
//! (The least-squares rows were run later, under heavier load than the ridge rows.)
//!
//! (On a quieter machine the same "before" code gave 2.54 - 2.94 ms and 2.02 - 2.16 ms for the
//! two ridge rows; the ratio of the instruction counts below is the load-independent figure.)
//!
//! Quiet re-run on main (one bench at a time, nothing else running, `--measurement-time 5`):
//! ridge sigma 0.02 mm 1.80 ms, noise-free 2.11 ms, least squares 40 poses 0.21 ms, 1500 poses
//! 3.2 ms.
//!
//! Instructions (callgrind, one identification, same inputs): ridge sigma 0.02 mm 37.6 M ->
//! 21.0 M (the same lambdas and dampings, parameters within 2e-7 of before: 6 instead of 8
//! Gauss-Newton iterations, the relative step rule [`IterOptions::step_rel`] ends the loop once
//! the step is below `1e-5` of the training RMS); ridge noise-free 27.4 M -> 24.3 M (4
//! iterations as before).
//!
//! Where the ridge time goes now (callgrind, sigma 0.02 mm, 21.0 M): the cross-validation 53 %
//! (per fold a Householder tridiagonalisation, 29 x 29 after the three exactly zero tool-rotation
//! columns are left out, ~105 k instructions; the prior, right-hand side and ~24 held-out rows
//! moved into its basis, ~4 k each; 27 distinct shifted tridiagonal solves and held-out
//! evaluations), the accumulation of the per-fold normal equations and triangular factors 28 %
//! (Givens rotations ~13 %), the step solves and merges ~13 %. Noise-free, the precise
//! re-validation of the low end of the grid from merged triangular factors takes 42 % (10 M):
//! Givens rotations, bound by the latency of a square root and a division per rotation.
//!
//! Householder factors (this round): the per-fold triangular factors, their merges and the ridge
//! rows folded in by one Householder reflection per column (a pose's three rows, or four rows of
//! another factor, at once: one square root and one division per column instead of one square
//! root and two divisions per row and column), the held-out factor moved into the training basis
//! column-wise. Same lambdas, parameters within 5e-12 (sigma 0.02 mm) of before; noise-free,
//! within 4e-7 along weakly identifiable directions, validation error unchanged (2.0e-12 mm
//! mean over 20 seeds). Instructions (callgrind, one identification): ridge sigma 0.02 mm
//! 21.0 M -> 18.0 M, noise-free 24.3 M -> 19.2 M. Medians (`--warm-up-time 1
//! --measurement-time 4`, load average about 5 on 2 cores from other builds, before and after
//! built from the same tree and run alternately, two rounds):
//!
//! | bench | before | now | target |
//! |---|---|---|---|
//! | ridge, sigma 0.02 mm | 2.91 - 2.97 ms | 2.17 - 2.18 ms | 1 ms (not met) |
//! | ridge, noise-free | 3.72 - 3.76 ms | 2.55 - 2.71 ms | 1 ms (not met) |
//!
//! Where the ridge time goes now (callgrind, sigma 0.02 mm, 18.0 M): the cross-validation 55 %
//! (tridiagonalisations 17 %, ~105 k instructions per fold; the held-out factor moved into their
//! basis 11 %; the ~27 shifted solves and held-out evaluations per fold most of the rest), the
//! accumulation 29 % (the triangular factors 12 %, the Jacobian 3 %), merging the fold factors for
//! the step 7 %. Noise-free (19.2 M): the precise re-validation 36 % (its merged factors 12 %, the
//! ridge solves of 5 picks x 5 folds 21 %), the Gram-based CV 34 %, the accumulation 20 %.
//!
//! Quiet medians on main after this work, on the machine the project now runs on (2-core shared
//! "AMD EPYC" VM, 2.45 GHz, x86-64 baseline target; one bench at a time, nothing else running,
//! `--warm-up-time 1 --measurement-time 5`, two runs): ridge sigma 0.02 mm 1.44-1.52 ms,
//! noise-free 1.70-1.72 ms (target 1 ms: not met), least squares 40 poses 0.20 ms, 1500 poses
//! 2.87-2.94 ms (target 20 ms: met).
//!
//! [`IterOptions::step_rel`]: calib::IterOptions::step_rel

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
