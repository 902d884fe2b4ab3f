//! Whole identifications of the paper's ZU18 experiment (Table 2, tool z = 15 mm, preset
//! errors +-0.5 mm / +-0.1 deg on all 32 parameters): adaptive ridge with 5-fold CV on the
//! default grid to convergence, least squares on the paper's 22-parameter set, and a 1500-pose
//! least squares.
//!
//! Run with `cargo bench -p calib --bench ridge -- --warm-up-time 1 --measurement-time 3`.
//! The group `zu18_identification_compliance` times ridge-CV with joint compliance on joints 2
//! and 3 against the same robot rigid; `RIDGE_COMPLIANCE=<rounds>` prints that pair's ratio
//! from one interleaved run. The group `zu18_identification_robust` times ridge-CV with the
//! Huber and Cauchy losses against none, on clean poses and with two gross errors. Results in
//! `calib/RESULTS.md`.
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
//! Issue 4's target, this round (callgrind, one identification, same inputs; before = main
//! as above):
//!
//! | change | ridge sigma 0.02 mm | noise-free |
//! |---|---|---|
//! | before | 17.91 M | 19.13 M |
//! | stopping on the predicted remaining change (`step_rel` `1e-5` -> `1e-3`): 5 iterations instead of 6 with noise; the exactly zero tool-rotation columns left out of the accumulation, merges and precise solves (29 of 32 columns); grid logarithms once; tridiagonal reflectors kept in the work copy | 14.40 M | 17.41 M |
//! | accumulators emptied in place (leading block only), one held-out buffer for all folds, leave-one-out merges of the precise re-validation by divide and conquer (10 merges for 5 folds instead of 15) | 13.75 M | 16.18 M |
//! | pivot check of the shifted tridiagonal solve by the smallest pivot and the pivot sum (a dozen integer instructions per pivot before) | 13.41 M | 15.90 M |
//! | the step's factor of all folds from the precise re-validation's two halves (1 merge instead of 4) | 13.46 M | 15.63 M |
//! | four shifted tridiagonal solves at once (their chains of divisions interleave) | 13.38 M | 15.57 M |
//!
//! That is -25 % with noise and -19 % noise-free: short of the third asked for. Part of the
//! memset/memcpy counts are `rep stos`/`rep movs` of whole `P x P` arrays, which callgrind
//! counts per element and the CPU does far faster. Cycles (`perf record`) tell more than
//! instructions about the tridiagonal solves: a chain of dependent divisions, 16 % of the
//! cycles and 2 % of the instructions with one solve at a time, 6 % of the cycles with four
//! interleaved.
//!
//! Same lambdas in every iteration; sigma 0.02 mm: parameters within `1e-4` of their
//! standard errors of before (the skipped sixth step; the largest change 2e-5 mm on a
//! parameter with a 0.84 mm standard error); noise-free: within 1.3e-7 mm along weakly
//! identifiable directions (the merge order of the triangular factors), training RMS
//! 3.8e-13 mm (3.6e-13 before). The paper's tests over 20 seeds (`tests/tests/zu18_paper.rs`):
//! noise-free ridge-all mean validation error 1.9e-12 mm, worst seed 1.4e-11 mm (2.0e-12 and
//! 1.4e-11 before); sigma 0.02 mm ridge-all 0.01541 mm, LS-reduced 0.01530 mm (unchanged).
//!
//! Where the time goes now (callgrind, sigma 0.02 mm, 13.4 M): the cross-validation 55 %
//! (tridiagonalisations 18 %, the held-out factors moved into their bases 13 %, the shifted
//! solves 4 %, the held-out evaluations most of the rest), the accumulation 28 % (triangular
//! factors 13 %), the step evaluations 7 %, the step's merges 6 %. Noise-free (15.6 M): the
//! Gram-based CV 38 %, the precise re-validation 34 % (its ridge solves 23 %, its merges
//! about 10 %), the accumulation 20 %.
//!
//! Tried and dropped: the tridiagonal reduction on the upper triangle only (+0.4 M: the
//! triangle's short rows vectorise worse than full ones); the per-fold normal equations from
//! the triangular factors (`R^T R`) instead of from the poses (no gain: the short rows of the
//! triangle again); two poses (six rows) per Householder pass into the fold factors (half
//! the square-root and division chains, no measurable change in cycles); a finer
//! Levenberg-Marquardt damping ladder (`sqrt(10)` steps: still 5 iterations); eight rows
//! instead of four per Householder pass in the merges and ridge solves (same instructions,
//! no measurable change in cycles).
//!
//! Medians (criterion's median, `--warm-up-time 1 --measurement-time 4`, load average about
//! 1 on 2 cores from another job; before = main, both built the same way and run alternately,
//! two rounds):
//!
//! | bench | before | now | target |
//! |---|---|---|---|
//! | ridge, sigma 0.02 mm | 1.43 - 1.46 ms | 1.04 - 1.06 ms | 1 ms (not met) |
//! | ridge, noise-free | 1.70 ms | 1.39 - 1.40 ms | 1 ms (not met) |
//! | least squares, 22 parameters, 40 poses | 0.20 ms | 0.20 - 0.21 ms | |
//! | least squares, 22 parameters, 1500 poses | 2.86 - 2.93 ms | 2.85 - 2.90 ms | 20 ms |
//!
//! Second commit of this round: the held-out evaluation and the first pass of the basis change
//! keep eight rows (columns) of their sums in registers over all the columns (rows) instead of
//! loading and storing the whole vector once per column; the same sums in the same order, so
//! every result is bit for bit the same. Instructions: ridge sigma 0.02 mm 13.38 M -> 12.58 M,
//! noise-free 15.57 M -> 14.93 M (-30 % and -22 % from the 17.91 M and 19.13 M of main).
//! Where the time goes (sigma 0.02 mm, 12.6 M): the cross-validation 53 % (tridiagonalisations
//! 19 %, held-out factors into their bases 12 %, shifted solves 5 %), the accumulation 29 %
//! (triangular factors 14 %), the step evaluations 8 %, the step's merges 7 %; noise-free
//! (14.9 M): the precise re-validation 36 % (ridge solves 24 %), the Gram-based CV 35 %, the
//! accumulation 21 %.
//!
//! Medians after it (criterion's median, `--warm-up-time 1 --measurement-time 4`, load average
//! 0.6 - 0.9 on 2 cores; before = main, run alternately, two rounds, the first round's "before"
//! under a passing load):
//!
//! | bench | before | now | target |
//! |---|---|---|---|
//! | ridge, sigma 0.02 mm | 1.49 - 1.51 ms | 1.01 - 1.03 ms | 1 ms (not met, 1-3 % over) |
//! | ridge, noise-free | 1.74 - 1.85 ms | 1.37 - 1.43 ms | 1 ms (not met) |
//! | least squares, 22 parameters, 40 poses | 0.20 - 0.22 ms | 0.21 ms | |
//! | least squares, 22 parameters, 1500 poses | 2.85 - 3.13 ms | 3.02 - 3.04 ms | 20 ms |
//!
//! (The least-squares code did not change; its spread is the machine's.)
//!
//! Quiet medians on main after the merge (one bench at a time, nothing else running,
//! `--warm-up-time 1 --measurement-time 5`, two runs): ridge sigma 0.02 mm 1.01-1.05 ms,
//! noise-free 1.39-1.46 ms (target 1 ms: not met, by 1-5 % with noise), least squares 40 poses
//! 0.20-0.21 ms, 1500 poses 2.85-2.94 ms.
//!
//! Step control with the geodesic acceleration (after a rejected plain step, the step bent
//! with the valley by a second-order correction; see `calib::identify`) and the `lambda`
//! hysteresis: the sigma 0.02 mm case takes 3 Gauss-Newton iterations instead of 5 (its second
//! step, rejected plain and damped twice before, is an undamped accelerated one; training RMS
//! 0.026536 mm against 0.026538 mm); noise-free nothing changes (4 plain steps). Instructions
//! (callgrind, one identification): sigma 0.02 mm 12.6 M -> 7.10 M (7.08 M after the review
//! reused the plain step's solve for the first accelerated attempt), noise-free 14.93 M ->
//! 14.90 M. Medians (criterion's median, `--warm-up-time 1 --measurement-time 4`; before =
//! main, both bench binaries built the same way and run alternately, three rounds, load
//! average about 1 on 2 cores):
//!
//! | bench | before | now | target |
//! |---|---|---|---|
//! | ridge, sigma 0.02 mm | 1.00 - 1.02 ms | 0.66 - 0.70 ms | 1 ms (met) |
//! | ridge, noise-free | 1.40 - 1.43 ms | 1.35 - 1.44 ms | |
//! | least squares, 22 parameters, 40 poses | 0.20 ms | 0.20 ms | |
//! | least squares, 22 parameters, 1500 poses | 2.87 ms | 2.90 ms | 20 ms (met) |
//!
//! [`IterOptions::step_rel`]: calib::IterOptions::step_rel

use calib::sim::Simulator;
use calib::{
    adaptive_ridge, least_squares, Guards, IterOptions, JointVector, Kinematics, Loss, MdhChain,
    ParamSet, RidgeOptions, Sample,
};
use core::hint::black_box;
use criterion::{criterion_group, Criterion};
use nalgebra::Vector3;

#[path = "support/zu18.rs"]
#[allow(dead_code)]
mod zu18;

/// The paper's redundant parameters of the ZU18: the others are its 22-parameter set.
const PAPER_REDUNDANT: [&str; 10] = [
    "rx_t", "ry_t", "rz_t", "z_t", "d3", "d4", "alpha5", "a5", "theta5", "theta6",
];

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
    let reduced = ParamSet::excluding(nom.layout(), &PAPER_REDUNDANT).expect("valid names");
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
    // The same without the guard rails (`Guards::OFF`): what their analysis costs.
    let off = IterOptions {
        guards: Guards::OFF,
        ..it
    };
    g.bench_function("ridge_cv_all32_40poses_sigma0.02_guards_off", |b| {
        b.iter(|| adaptive_ridge(&nom, black_box(&noisy), &ParamSet::All, &off, &ro).expect("ok"))
    });
    g.bench_function("ls_reduced22_40poses_sigma0.02_guards_off", |b| {
        b.iter(|| least_squares(&nom, black_box(&noisy), &reduced, &off).expect("ok"))
    });
    g.sample_size(20);
    g.bench_function("ls_reduced22_1500poses_sigma0.02", |b| {
        b.iter(|| least_squares(&nom, black_box(&big), &reduced, &it).expect("ok"))
    });
    g.finish();

    // The same robot in the run-time instance of 6 joints (`calib::dims`, 42 slots), as the
    // command line runs every 6-joint robot: the cost of one instance per joint count.
    let wide = MdhChain::<6, { calib::dims::capacity(6) }>::new(zu18::model()).expect("6 joints");
    let wide_reduced = ParamSet::excluding(wide.layout(), &PAPER_REDUNDANT).expect("valid names");
    let mut g = c.benchmark_group("zu18_identification_run_time_instance");
    g.bench_function("ridge_cv_all32_40poses_sigma0.02", |b| {
        b.iter(|| adaptive_ridge(&wide, black_box(&noisy), &ParamSet::All, &it, &ro).expect("ok"))
    });
    g.bench_function("ls_reduced22_40poses_sigma0.02", |b| {
        b.iter(|| least_squares(&wide, black_box(&noisy), &wide_reduced, &it).expect("ok"))
    });
    g.sample_size(20);
    g.bench_function("ls_reduced22_1500poses_sigma0.02", |b| {
        b.iter(|| least_squares(&wide, black_box(&big), &wide_reduced, &it).expect("ok"))
    });
    g.finish();
}

/// The run-time instance (`capacity(6)` slots) of the ZU18 rigid (32 parameters) and with
/// compliance on joints 2 and 3 (34 parameters), with 40 poses each from the same
/// configurations and geometric errors (true c2 = 15, c3 = 12 urad/Nm), sigma 0.02 mm.
#[allow(clippy::type_complexity)]
fn compliance_inputs() -> [(MdhChain<6, WIDE>, Vec<Sample<6>>); 2] {
    let geometry = zu18::chain().params();
    let pair = |model, compliance: [f64; 2]| {
        let nominal = MdhChain::<6, WIDE>::new(model).expect("6 joints");
        let mut truth = nominal.params();
        truth.rows_mut(0, 32).copy_from(&geometry);
        if nominal.param_count() > 32 {
            (truth[32], truth[33]) = (compliance[0], compliance[1]);
        }
        let mut sim = Simulator::new(nominal, &truth, 3, 0.02).expect("valid");
        let mut out = vec![Sample::new(JointVector::<6>::zeros(), Vector3::zeros()); 40];
        sim.fill(&mut out);
        (nominal, out)
    };
    [
        pair(zu18::model(), [0.0; 2]),
        pair(zu18::compliant_model(), [15e-6, 12e-6]),
    ]
}

/// Width of the run-time instance of a 6-joint robot.
const WIDE: usize = calib::dims::capacity(6);

/// Ridge-CV, rigid against compliant (see [`compliance_inputs`]).
fn compliance(c: &mut Criterion) {
    let [(rigid, rigid_data), (compliant, compliant_data)] = compliance_inputs();
    let (it, ro) = (IterOptions::default(), RidgeOptions::default());
    let mut g = c.benchmark_group("zu18_identification_compliance");
    g.bench_function("ridge_cv_rigid32_40poses_sigma0.02", |b| {
        b.iter(|| {
            adaptive_ridge(&rigid, black_box(&rigid_data), &ParamSet::All, &it, &ro).expect("ok")
        })
    });
    g.bench_function("ridge_cv_compliant34_40poses_sigma0.02", |b| {
        b.iter(|| {
            adaptive_ridge(
                &compliant,
                black_box(&compliant_data),
                &ParamSet::All,
                &it,
                &ro,
            )
            .expect("ok")
        })
    });
    g.finish();
}

/// `RIDGE_COMPLIANCE=<rounds>`: the compliance pair without criterion, interleaved (the
/// median of 15 identifications of each per round), printing the median time of each and the
/// median of the per-round ratios: a ratio from one run, which the machine's drift between
/// two criterion benches does not bias.
fn time_compliance(rounds: &str) {
    let rounds: usize = rounds.parse().expect("RIDGE_COMPLIANCE=<rounds>");
    let inputs = compliance_inputs();
    let (it, ro) = (IterOptions::default(), RidgeOptions::default());
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mut ms = [Vec::new(), Vec::new()];
    let mut ratio = Vec::new();
    for _ in 0..rounds {
        let mut t = [0.0; 2];
        for (k, (chain, data)) in inputs.iter().enumerate() {
            let mut each: Vec<f64> = (0..15)
                .map(|_| {
                    let start = std::time::Instant::now();
                    let id = adaptive_ridge(chain, black_box(data), &ParamSet::All, &it, &ro);
                    black_box(id.expect("ok"));
                    start.elapsed().as_secs_f64() * 1e3
                })
                .collect();
            t[k] = median(&mut each);
            ms[k].push(t[k]);
        }
        ratio.push(t[1] / t[0]);
    }
    let [mut a, mut b] = ms;
    println!(
        "ridge_cv_40poses: rigid {:.3} ms, compliant {:.3} ms, ratio {:.3} (medians of {rounds} rounds)",
        median(&mut a),
        median(&mut b),
        median(&mut ratio)
    );
}

/// Ridge-CV on the 40 noisy poses with each loss, clean and with 2 gross errors (5 and 10 mm).
fn robust(c: &mut Criterion) {
    let nom = nominal();
    let clean = samples(40, 0.02);
    let mut gross = clean.clone();
    gross[5].position.x += 5.0;
    gross[23].position.z -= 10.0;
    let ro = RidgeOptions::default();
    let mut g = c.benchmark_group("zu18_identification_robust");
    for (name, loss) in [
        ("none", Loss::None),
        ("huber", Loss::HUBER),
        ("cauchy", Loss::CAUCHY),
    ] {
        let it = IterOptions {
            loss,
            ..IterOptions::default()
        };
        for (data, what) in [(&clean, "clean"), (&gross, "2_gross_errors")] {
            g.bench_function(format!("ridge_cv_all32_40poses_{what}_{name}"), |b| {
                b.iter(|| {
                    adaptive_ridge(&nom, black_box(data), &ParamSet::All, &it, &ro).expect("ok")
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, identification, compliance, robust);

fn main() {
    if let Ok(rounds) = std::env::var("RIDGE_COMPLIANCE") {
        time_compliance(&rounds);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
