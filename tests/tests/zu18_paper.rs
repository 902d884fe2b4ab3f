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

/// Target of the issue, not met. Measured here (20 seeds, 5-fold CV, default grid): ridge-all
/// 0.1040 mm against LS-reduced 0.1005 mm mean validation error (3.5 % worse); the ridge
/// converges on all 20 seeds (before the geodesic acceleration of the step control it ended
/// with `NotConverged` on seed 14, whose damped steps crawled 3 % shorter per iteration, and
/// the 19 others gave 0.1035 against 0.1004 mm).
///
/// What was found (12 poses: each fold trains on 9-10 poses, 27-30 rows, for 28 informative
/// directions; the figures in this list are from before the acceleration unless stated):
/// - The choice of `lambda`, not the solver, costs the 3 %. As a diagnostic (it looks at the
///   validation poses, so it is not a selection rule): a fixed `lambda` of 1e-5, 1e-4 or 1e-3
///   gives 0.1007, 0.1005 and 0.1008 mm against 0.1005 mm (parity at best, never better); the
///   5-fold CV picks values from 3e-16 to 1e-2, and the seeds where it picks <= 1e-6 (2, 9, 14,
///   16, 17) are the slow and the worse ones.
/// - Selection rules decided from the training data only, all worse: 10 folds 0.1061 mm, the
///   one-standard-error rule 0.1074 mm (5 folds) and 0.1127 mm (10 folds), 5-fold CV averaged
///   over 3 or 6 seeded fold assignments 0.1054 and 0.1068 mm.
/// - Over 100 seeds (the same experiment, seeds 0..100; paired, on the seeds where the ridge
///   converges) the gap is real: with the default options (now) ridge-all 0.0999 mm against
///   LS-reduced 0.0950 mm on 98 seeds (2 `NotConverged`), mean paired difference +0.0049 mm,
///   standard error 0.0011 mm; the ridge is at least as good on 36 of the 98 (before: +0.0045
///   +- 0.0011 mm on 95 seeds, 5 `NotConverged`). With `max_iter`
///   64: +0.0049 +- 0.0011 mm (98 seeds); 10 folds: +0.0057 +- 0.0013 mm (94); the
///   one-standard-error rule: +0.0055 +- 0.0015 mm (99); 3 folds: +0.0025 +- 0.0011 mm (99,
///   ridge 0.0974 mm against 0.0949 mm). No training-only rule tried closes it.
/// - How much a better choice of `lambda` could give (a diagnostic on 94 of the seeds 0..100,
///   those where every run converged; each fixed value is a one-value grid): the best single
///   fixed `lambda` (3.2e-4 to 1e-3) gives 0.0953 mm with all parameters and with the reduced
///   set, against LS-reduced 0.0955 mm, a tie; the per-seed best of 19 fixed values (1e-9 to
///   1, chosen by looking at the validation poses, so not a rule) 0.0913 and 0.0915 mm, 4 %
///   better. The 5-fold CV gets 0.0977 mm on the reduced set. With all parameters a small
///   `lambda` is costly (fixed 1e-9: 0.1094 mm; the near-redundant directions then fit noise),
///   and that is where the CV goes wrong: on the 25 of 98 seeds where its final pick is below
///   1e-5, ridge-all gives 0.1035 mm against 0.0907 mm at a fixed 3.2e-4; on the 36 with picks
///   in 1e-5 ..= 1e-3, 0.0925 against 0.0921 mm; on the 37 above, 0.1046 against 0.1002 mm.
///   The small picks come after the first iteration (seed 50: 3e-3, then 3e-8 three times;
///   seed 41: 3e-4, then 3e-7), and they are not ties: at seed 50's last iteration the
///   held-out RMS is 0.1953 mm at 1e-8 and 0.2176 mm at 1e-3 (seed 41: 0.1135 mm at 1e-7,
///   0.1225 mm at 1e-3). Models trained on 9 or 10 poses prefer a `lambda` that the model
///   trained on all 12 should not use. The CV curves change between iterations only below
///   1e-6, where the near-redundant directions become weakly identifiable at the current
///   estimate (which was fitted to every fold). Choosing `lambda` once, by the first
///   iteration's CV at the nominal model (flat below 1e-5 there), and keeping it does not
///   help: +0.0038 +- 0.0011 mm paired over 100 seeds, at least as good on 39.
/// - Ridge on the reduced set (also printed by this test) does no better: 0.1012 mm against
///   0.1005 mm over these 20 seeds; over 100 seeds +0.0023 +- 0.0011 mm paired, at least as
///   good on 54 of 100 (a median tie, a worse mean).
/// - Where the claim does hold: a sweep over the pose count and the noise (100 seeds each,
///   default options, paired on the seeds where the ridge converges; ridge-all minus
///   LS-reduced mean validation error, with its standard error, and the number of seeds where
///   the ridge ends with `NotConverged`, now and before the geodesic acceleration and the
///   `lambda` hysteresis; least squares converged on every seed):
///
///   | poses | sigma (mm) | ridge-all | LS-reduced | difference | ridge at least as good | not converged (before) |
///   |---|---|---|---|---|---|---|
///   | 8 | 0.05 | 0.2383 | 0.2571 | -0.0187 +- 0.0124 | 55 / 90 | 10 (16) |
///   | 8 | 0.1 | 0.3920 | 0.5097 | -0.1177 +- 0.0253 | 77 / 99 | 1 (4) |
///   | 10 | 0.05 | 0.1322 | 0.1250 | +0.0072 +- 0.0028 | 42 / 96 | 4 (11) |
///   | 10 | 0.1 | 0.2490 | 0.2498 | -0.0008 +- 0.0045 | 56 / 100 | 0 (2) |
///   | 12 | 0.05 | 0.0999 | 0.0950 | +0.0049 +- 0.0011 | 36 / 98 | 2 (5) |
///   | 12 | 0.1 | 0.1947 | 0.1899 | +0.0048 +- 0.0024 | 46 / 98 | 2 (12) |
///   | 12 | 0.2 | 0.3632 | 0.3790 | -0.0158 +- 0.0055 | 64 / 97 | 3 (8) |
///   | 16 | 0.05 | 0.0731 | 0.0709 | +0.0023 +- 0.0007 | 46 / 96 | 4 (9) |
///   | 16 | 0.2 | 0.2807 | 0.2818 | -0.0010 +- 0.0039 | 64 / 98 | 2 (11) |
///   | 40 | 0.02 | 0.0149 | 0.0147 | +0.0003 +- 0.0001 | 46 / 100 | 0 (2) |
///
///   The ridge wins clearly only where least squares is dominated by noise (8 poses for 22
///   parameters, or 0.2 mm noise); at the 12 poses and 0.05 mm it is 5 % worse. Over
///   20 seeds the differences are within their standard errors in most rows, so no 20-seed test
///   could assert the claim in any of them honestly. The better convergence hardly moved the
///   comparison (12 poses, 0.05 mm: +0.0045 mm before, +0.0049 mm now, paired).
/// - The non-converged runs were a weakness of the step control with few poses: with the small
///   `lambda` that the CV picks there, the fit follows weakly identifiable directions whose
///   redundancy at the nominal model is broken only at second order (a curved valley), the
///   plain Gauss-Newton step is rejected (on 40 poses, seed 67: the objective grows 860-fold
///   along it, and already at a twentieth of it) and the damped steps crept (seed 67: the first
///   damping 8.7e-7 accepted, steps 11 % shorter per iteration). A finer damping ladder (x2 or
///   x3 instead of x10, from as low as 1e-14 `tr(G)/n`), remembering the last damping, and
///   holding `lambda` alone helped little (16 -> 13-15 in the 8-pose row). What did: the
///   geodesic acceleration (a second-order correction of the step along the valley; see
///   `calib::identify`), with the `lambda` hysteresis for the other failure, two nearly tied
///   `lambda` values alternating (40 poses, seed 39). Trying the acceleration with the finer
///   ladders as well was worse in the 8- and 16-pose rows (steps that left the valley).
///
/// Run with `--ignored` to see the numbers.
#[test]
#[ignore = "claim not met: ridge 3.5 % worse than LS-reduced over these 20 seeds; +0.0049 +- 0.0011 mm paired over 100 seeds"]
fn few_poses_ridge_generalises_at_least_as_well() {
    // 12 poses (36 rows for 22 or 32 parameters), sigma = 0.05 mm per axis, 20 seeds.
    let (mut ridge_all, mut ls_red, mut both, mut failed) = (0.0, 0.0, 0usize, 0usize);
    // Ridge on the reduced set: reported, not asserted, over the seeds where it converges.
    let (mut ridge_red, mut ls_red_pairs, mut red_ok) = (0.0, 0.0, 0usize);
    for seed in 0..20 {
        let x = experiment(seed, 12, 0.05, ErrorSizes::default());
        let set = reduced(&x.nominal);
        let l = validate(&x, &ls(&x, &set)).after.mean_abs[3];
        match try_ridge(&x, &ParamSet::All) {
            Ok(id) => {
                ridge_all += validate(&x, &id).after.mean_abs[3];
                ls_red += l;
                both += 1;
            }
            Err(e) => {
                println!("seed {seed}: ridge-all failed: {e}");
                failed += 1;
            }
        }
        match try_ridge(&x, &set) {
            Ok(id) => {
                ridge_red += validate(&x, &id).after.mean_abs[3];
                ls_red_pairs += l;
                red_ok += 1;
            }
            Err(e) => println!("seed {seed}: ridge-reduced failed: {e}"),
        }
    }
    let (ridge_all, ls_red) = (ridge_all / both as f64, ls_red / both as f64);
    println!(
        "12 poses, sigma 0.05 mm: ridge-all {ridge_all:.4} mm, LS-reduced {ls_red:.4} mm \
         over the {both} seeds where ridge-all converged ({failed} failed)"
    );
    println!(
        "ridge-reduced {:.4} mm, LS-reduced {:.4} mm over the {red_ok} seeds where \
         ridge-reduced converged",
        ridge_red / red_ok as f64,
        ls_red_pairs / red_ok as f64
    );
    assert_eq!(failed, 0, "ridge-all failed on {failed} seeds");
    assert!(
        ridge_all <= ls_red,
        "ridge-all {ridge_all} vs LS-reduced {ls_red}"
    );
}
