//! The paper's JAKA ZU18 experiment (Table 3): preset errors uniform within +-0.5 mm / +-0.1 deg
//! on all 32 parameters, 40 training and 20 validation configurations inside the joint ranges,
//! least squares and adaptive ridge, all parameters and the paper's redundancy-free set.
//! Validation is against the true robot, without noise.

use crate::common::zu18;
use calib::eval::{Evaluation, Table3};
use calib::sim::{preset_errors, ErrorSizes, Simulator};
use calib::{
    adaptive_ridge, least_squares, Error, Identification, IterOptions, JointVector, Kinematics,
    MdhChain, ParamSet, RidgeOptions, Sample,
};
use nalgebra::Vector3;

/// The paper's list of redundant parameters of the ZU18.
pub(crate) const PAPER_REDUNDANT: [&str; 10] = [
    "rx_t", "ry_t", "rz_t", "z_t", "d3", "d4", "alpha5", "a5", "theta5", "theta6",
];

pub(crate) struct Experiment {
    pub(crate) nominal: MdhChain<6, 32>,
    pub(crate) train: Vec<Sample<6>>,
    pub(crate) valid: Vec<Sample<6>>,
}

/// One seeded experiment: errors from `seed`, `n_train` training poses with noise `sigma` mm
/// per axis, 20 noise-free validation poses.
pub(crate) fn experiment(seed: u64, n_train: usize, sigma: f64, sizes: ErrorSizes) -> Experiment {
    let nominal = MdhChain::<6, 32>::new(zu18()).unwrap();
    let truth = preset_errors(&nominal, &sizes, seed);
    let empty = Sample::new(JointVector::<6>::zeros(), Vector3::zeros());
    let mut train = vec![empty; n_train];
    let mut valid = vec![empty; 20];
    Simulator::new(nominal, &truth, 1000 + seed, sigma)
        .unwrap()
        .fill(&mut train);
    Simulator::new(nominal, &truth, 2000 + seed, 0.0)
        .unwrap()
        .fill(&mut valid);
    Experiment {
        nominal,
        train,
        valid,
    }
}

pub(crate) fn reduced(nominal: &MdhChain<6, 32>) -> ParamSet<32> {
    ParamSet::excluding(nominal.layout(), &PAPER_REDUNDANT).unwrap()
}

pub(crate) fn validate(x: &Experiment, id: &Identification<32>) -> Evaluation {
    Evaluation::new(&x.nominal, &id.calibrated(&x.nominal).unwrap(), &x.valid).unwrap()
}

/// The adaptive ridge with default options on the experiment's training poses.
fn try_ridge(x: &Experiment, set: &ParamSet<32>) -> Result<Identification<32>, Error> {
    adaptive_ridge(
        &x.nominal,
        &x.train,
        set,
        &IterOptions::default(),
        &RidgeOptions::default(),
    )
}

fn ridge(x: &Experiment, set: &ParamSet<32>) -> Identification<32> {
    try_ridge(x, set).unwrap()
}

fn ls(x: &Experiment, set: &ParamSet<32>) -> Identification<32> {
    least_squares(&x.nominal, &x.train, set, &IterOptions::default()).unwrap()
}

#[test]
fn noise_free_ridge_with_all_parameters_is_exact() {
    let x = experiment(1, 40, 0.0, ErrorSizes::default());
    let id = ridge(&x, &ParamSet::All);
    let e = validate(&x, &id);
    println!(
        "{}",
        Table3 {
            columns: &[("adaptive ridge, all parameters", &e)]
        }
    );
    println!("{id}");
    // Measured: 1.6e-13 mm (the paper reports 1.8e-5 mm). Before: 1.56 mm.
    assert!(e.before.mean_abs[3] > 0.5, "{}", e.before.mean_abs[3]);
    assert!(
        e.after.mean_abs[3] <= 1e-10,
        "mean validation error {:e} mm",
        e.after.mean_abs[3]
    );
    assert!(id.iterations <= 10);
}

#[test]
fn noise_free_ridge_over_seeds() {
    // Over 20 seeds (errors, configurations): worst and mean validation error.
    let mut worst: f64 = 0.0;
    let mut sum = 0.0;
    for seed in 0..20 {
        let x = experiment(seed, 40, 0.0, ErrorSizes::default());
        let e = validate(&x, &ridge(&x, &ParamSet::All));
        worst = worst.max(e.after.mean_abs[3]);
        sum += e.after.mean_abs[3];
    }
    let mean = sum / 20.0;
    println!("noise-free ridge, all parameters, 20 seeds: mean {mean:e} mm, worst {worst:e} mm");
    // Measured: mean 1.9e-12 mm, worst seed 1.4e-11 mm.
    assert!(mean <= 1e-10, "mean over seeds {mean:e} mm");
    assert!(worst <= 1e-9, "worst seed {worst:e} mm");
}

#[test]
fn least_squares_with_all_parameters_refuses() {
    let x = experiment(1, 40, 0.0, ErrorSizes::default());
    let err = least_squares(
        &x.nominal,
        &x.train,
        &ParamSet::All,
        &IterOptions::default(),
    )
    .unwrap_err();
    // The paper's beta placement spans 22 directions (its list of 10 redundant parameters).
    assert_eq!(
        err,
        Error::RankDeficient {
            rank: 22,
            expected: 32
        }
    );
    let msg = err.to_string();
    assert!(
        msg.contains("rank 22") && msg.contains("redundancy analysis"),
        "{msg}"
    );
}

#[test]
fn redundancy_removed_reaches_the_second_order_floor() {
    let x = experiment(1, 40, 0.0, ErrorSizes::default());
    let set = reduced(&x.nominal);
    assert_eq!(set.count(), 22);
    let (l, r) = (ls(&x, &set), ridge(&x, &set));
    let (el, er) = (validate(&x, &l), validate(&x, &r));
    println!(
        "{}",
        Table3 {
            columns: &[
                ("least squares, reduced", &el),
                ("adaptive ridge, reduced", &er)
            ],
        }
    );
    // The reduced model cannot represent errors on the removed parameters exactly: its
    // noise-free floor. Measured (seed 1): 1.10e-3 mm mean for both methods; it
    // depends on the preset errors (6e-5 .. 1.3e-3 mm over 20 seeds).
    for e in [&el, &er] {
        let m = e.after.mean_abs[3];
        assert!((1e-5..5e-3).contains(&m), "reduced floor {m:e} mm");
    }
    let rel = (el.after.mean_abs[3] - er.after.mean_abs[3]).abs() / el.after.mean_abs[3];
    assert!(
        rel < 0.05,
        "LS and ridge on the reduced set differ by {rel}"
    );
    assert!(l.iterations <= 10 && r.iterations <= 10);
    assert_eq!(l.rank, 22);

    // Second order: halving every preset error divides the floor by about four.
    let half = experiment(1, 40, 0.0, ErrorSizes::default().scaled(0.5));
    let eh = validate(&half, &ls(&half, &reduced(&half.nominal)));
    let ratio = eh.after.mean_abs[3] / el.after.mean_abs[3];
    println!("floor ratio for half-size errors: {ratio:.3}");
    // Measured: 0.25.
    assert!((0.15..0.35).contains(&ratio), "floor ratio {ratio}");
}

#[test]
fn noisy_ridge_all_matches_least_squares_reduced() {
    // sigma = 0.02 mm per axis, 20 seeds.
    let (mut ridge_all, mut ls_red) = (0.0, 0.0);
    for seed in 0..20 {
        let x = experiment(seed, 40, 0.02, ErrorSizes::default());
        let set = reduced(&x.nominal);
        ridge_all += validate(&x, &ridge(&x, &ParamSet::All)).after.mean_abs[3] / 20.0;
        ls_red += validate(&x, &ls(&x, &set)).after.mean_abs[3] / 20.0;
    }
    println!("sigma 0.02 mm, 20 seeds: ridge-all {ridge_all:.5} mm, LS-reduced {ls_red:.5} mm");
    // Measured: ridge-all 0.01541 mm, LS-reduced 0.01530 mm (ratio 1.007).
    assert!(ridge_all <= 0.016, "ridge-all {ridge_all} mm");
    assert!(
        ridge_all <= 1.05 * ls_red,
        "ridge-all {ridge_all} vs LS-reduced {ls_red}"
    );
}

/// The paper's setup (40 poses, sigma 0.02 mm) over 100 seeds: the ridge converges on every
/// one. Before the geodesic acceleration and the `lambda` hysteresis of the step control, two
/// ended with `NotConverged` (seed 39: two nearly tied `lambda` values alternating; seed 67:
/// the plain step rejected and the damped steps creeping along a curved valley) and three
/// stopped as stalled (seeds 15, 26, 36, after 3, 22 and 10 iterations); now seed 15 still
/// stops as stalled after 3 iterations (a damped, accelerated step that changed the training
/// RMS by `9.7e-5` relative, below the stall threshold `1e-4`), the others converge. 376
/// iterations in all on the 98 seeds that converged before, 340 on the 100 now.
#[test]
fn ridge_converges_on_a_hundred_seeds_of_the_paper_setup() {
    let (mut iterations, mut stalled) = (0, 0);
    for seed in 0..100 {
        let x = experiment(seed, 40, 0.02, ErrorSizes::default());
        let id = try_ridge(&x, &ParamSet::All).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        if id.stalled {
            let last = id.history()[id.iterations - 1];
            println!(
                "seed {seed}: stalled after {} iterations, last step {:e} mm, damping {:e}, rms {:e} -> {:e} mm",
                id.iterations, last.step, last.damping, last.rms, id.rms
            );
            stalled += 1;
        }
        iterations += id.iterations;
        // Converged to the noise floor, not merely stopped.
        let err = validate(&x, &id).after.mean_abs[3];
        assert!(err < 0.03, "seed {seed}: validation error {err} mm");
    }
    println!(
        "40 poses, sigma 0.02 mm, 100 seeds: {iterations} iterations in all, {stalled} stalled"
    );
    // Measured: 340 iterations, 1 stalled.
    assert!(iterations <= 360, "{iterations} iterations");
    assert!(stalled <= 1, "{stalled} stalled");
}

/// The two seeds that used to fail, and how they converge now.
#[test]
fn ridge_converges_where_lambda_alternated_or_steps_crept() {
    let run = |seed| {
        let x = experiment(seed, 40, 0.02, ErrorSizes::default());
        try_ridge(&x, &ParamSet::All).unwrap_or_else(|e| panic!("seed {seed}: {e}"))
    };
    // Seed 39: the CV errors of lambda = 3.2e-6 and 1e-5 differ by 5e-6 relative, and each
    // iteration's step made the other one the smallest; the previous lambda now stays.
    let id = run(39);
    let h = id.history();
    println!(
        "seed 39: {} iterations, lambda {:e}",
        id.iterations, id.lambda
    );
    assert!(id.iterations <= 6, "{} iterations", id.iterations);
    assert!(h
        .windows(3)
        .all(|w| !(w[0].lambda == w[2].lambda && w[0].lambda != w[1].lambda)));
    // Seed 67: the plain step is rejected (the objective grows 860-fold along it) and the first
    // damping crept, 11 % shorter steps per iteration; the accelerated steps reach the fixed
    // point, slowly (measured: 25 iterations, 23 of them accelerated; the limit is 30).
    let id = run(67);
    println!("{id}");
    let accelerated = id.history().iter().filter(|r| r.accelerated).count();
    println!(
        "seed 67: {} iterations, {accelerated} accelerated",
        id.iterations
    );
    assert!(accelerated > 0);
    assert!(id.iterations <= 27, "{} iterations", id.iterations);
}

/// The paired validation error `ridge-all - LS-reduced` (mean norm over the 20 validation
/// poses, mm) over `seeds` seeds of the paper's setup with `poses` training poses of noise
/// `sigma`: its mean, standard error and the seeds where both fits succeeded.
fn paired_difference(poses: usize, sigma: f64, seeds: u64) -> (f64, f64, usize) {
    let mut d = Vec::new();
    for seed in 0..seeds {
        let x = experiment(seed, poses, sigma, ErrorSizes::default());
        let set = reduced(&x.nominal);
        let l = least_squares(&x.nominal, &x.train, &set, &IterOptions::default());
        if let (Ok(r), Ok(l)) = (try_ridge(&x, &ParamSet::All), l) {
            d.push(validate(&x, &r).after.mean_abs[3] - validate(&x, &l).after.mean_abs[3]);
        }
    }
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let var = d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt(), d.len())
}

/// Where least squares is noise-dominated, the adaptive ridge on all 32 parameters generalises
/// better than least squares on the paper's 22: with 8 poses (24 equations for 22 unknowns) of
/// 0.1 mm noise, the paired difference is negative by more than three standard errors over
/// 100 seeds (measured: 4.6; with 12 poses of 0.2 mm the gain is smaller, 2.9 standard errors,
/// and not asserted). (At the paper's 40 poses and 0.02 mm the two are close, the ridge slightly worse:
/// see the README and `calib/RESULTS.md`; `cargo run --release -p calib-tests --example
/// ridge_sweep` prints the comparison over poses and noise.)
#[test]
fn ridge_wins_where_least_squares_is_noise_dominated() {
    let (mean, se, n) = paired_difference(8, 0.1, 100);
    println!(
        "8 poses, sigma 0.1 mm: ridge-all - LS-reduced = {mean:+.4} +- {se:.4} mm ({n} seeds)"
    );
    assert!(n >= 90, "only {n} of 100 seeds fitted by both");
    assert!(mean + 3.0 * se < 0.0, "{mean:+.4} +- {se:.4} mm");
}
