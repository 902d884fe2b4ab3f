//! The identification solvers: bad input, allocation, stack, weights, other robots, and the
//! regression test against a minimum-norm least squares that re-decides the rank each iteration.

use crate::alloc_free::allocations_in;
use crate::common::with_prismatic;
use crate::zu18_paper::{experiment, reduced, validate};
use calib::identify::SampleField;
use calib::sim::{preset_errors, ErrorSizes, Simulator};
use calib::solve::LambdaGrid;
use calib::{
    adaptive_ridge, least_squares, Error, Guards, IterOptions, JointVector, Kinematics, Loss,
    MdhChain, ParamSet, RidgeOptions, Sample,
};
use nalgebra::{SMatrix, SVector, Vector3};

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let x = experiment(3, 40, 0.0, ErrorSizes::default());
    let it = IterOptions::default();
    let ro = RidgeOptions::default();
    let all = ParamSet::All;
    let mut bad = x.train.clone();
    bad[3].q[2] = f64::NAN;
    let e = adaptive_ridge(&x.nominal, &bad, &all, &it, &ro).unwrap_err();
    assert!(
        matches!(e, Error::InvalidSample { index: 3, field: SampleField::Joint(3), value } if value.is_nan()),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "samples[3]: joint 3 is NaN; joint values must be finite"
    );
    let mut bad = x.train.clone();
    bad[7].weight = 0.0;
    assert_eq!(
        least_squares(&x.nominal, &bad, &reduced(&x.nominal), &it).unwrap_err(),
        Error::InvalidSample {
            index: 7,
            field: SampleField::Weight,
            value: 0.0
        }
    );
    let e = adaptive_ridge(&x.nominal, &x.train[..3], &all, &it, &ro).unwrap_err();
    assert_eq!(e, Error::TooFewSamples { got: 3, need: 5 });
    let e = least_squares(&x.nominal, &x.train[..5], &reduced(&x.nominal), &it).unwrap_err();
    assert_eq!(e, Error::TooFewSamples { got: 5, need: 8 });
    // An empty parameter set would return the nominal model as if identified.
    let none = ParamSet::Mask([false; 32]);
    let empty = Error::InvalidOption {
        option: "parameter set (at least 1 parameter)",
        value: 0.0,
    };
    assert_eq!(
        least_squares(&x.nominal, &x.train, &none, &it).unwrap_err(),
        empty
    );
    assert_eq!(
        adaptive_ridge(&x.nominal, &x.train, &none, &it, &ro).unwrap_err(),
        empty
    );
    for folds in [0, 1, 11] {
        let e = adaptive_ridge(
            &x.nominal,
            &x.train,
            &all,
            &it,
            &RidgeOptions { folds, ..ro },
        );
        assert!(
            matches!(e, Err(Error::InvalidOption { .. })),
            "folds {folds}: {e:?}"
        );
    }
    let grid = LambdaGrid {
        count: 65,
        ..LambdaGrid::default()
    };
    let e = adaptive_ridge(
        &x.nominal,
        &x.train,
        &all,
        &it,
        &RidgeOptions {
            lambdas: grid,
            ..ro
        },
    );
    assert!(matches!(e, Err(Error::InvalidOption { .. })));
    let e = least_squares(
        &x.nominal,
        &x.train,
        &all,
        &IterOptions { max_iter: 0, ..it },
    );
    assert!(matches!(e, Err(Error::InvalidOption { .. })));
    let e = least_squares(
        &x.nominal,
        &x.train,
        &all,
        &IterOptions {
            step_tol: f64::NAN,
            ..it
        },
    );
    assert!(matches!(e, Err(Error::InvalidOption { .. })));
    let layout = x.nominal.layout();
    let e = ParamSet::excluding(layout, &["d3", "q7"]).unwrap_err();
    assert!(
        matches!(e, Error::UnknownParamName { position: 1, name, .. } if name.as_str() == "q7"),
        "{e:?}"
    );
    let e = ParamSet::only(layout, &["beta2"]).unwrap_err();
    assert!(
        matches!(e, Error::ParamNotInModel { position: 0, name, .. } if name.as_str() == "beta2"),
        "{e:?}"
    );
    assert!(e.to_string().contains("it has a0-a5, d1-d6"), "{e}");
    // Every message says what went wrong.
    for e in [
        Error::InvalidSample {
            index: 3,
            field: SampleField::Position(2),
            value: f64::INFINITY,
        },
        Error::TooFewSamples { got: 3, need: 5 },
        Error::RankDeficient {
            rank: 22,
            expected: 32,
        },
        Error::NotConverged {
            iterations: 30,
            step: 1e-3,
            residual: 0.1,
        },
        Error::Diverged {
            iteration: 2,
            residual: 800.0,
            initial: 1.5,
        },
    ] {
        assert!(!e.to_string().is_empty());
    }
}

#[test]
fn solvers_allocate_nothing() {
    let x = experiment(4, 40, 0.02, ErrorSizes::default());
    let set = reduced(&x.nominal);
    let (it, ro) = (IterOptions::default(), RidgeOptions::default());
    let (n, r) = allocations_in(|| least_squares(&x.nominal, &x.train, &set, &it));
    assert!(r.is_ok());
    assert_eq!(n, 0, "least squares allocated {n} times");
    let (n, r) = allocations_in(|| adaptive_ridge(&x.nominal, &x.train, &ParamSet::All, &it, &ro));
    assert!(r.is_ok());
    assert_eq!(n, 0, "adaptive ridge allocated {n} times");
    let (n, r) = allocations_in(|| least_squares(&x.nominal, &x.train, &ParamSet::All, &it));
    assert!(r.is_err());
    assert_eq!(n, 0, "the rank check allocated {n} times");
    // The robust losses (scale, weights, outlier list) too.
    for loss in [Loss::HUBER, Loss::CAUCHY] {
        let it = IterOptions { loss, ..it };
        let (n, r) = allocations_in(|| least_squares(&x.nominal, &x.train, &set, &it));
        assert!(r.is_ok());
        assert_eq!(n, 0, "{loss:?} least squares allocated {n} times");
        let (n, r) =
            allocations_in(|| adaptive_ridge(&x.nominal, &x.train, &ParamSet::All, &it, &ro));
        let id = r.unwrap();
        assert_eq!(n, 0, "{loss:?} ridge allocated {n} times");
        let cal = id.calibrated(&x.nominal).unwrap();
        let (n, count) = allocations_in(|| id.outliers(&cal, &x.train, 2.0).count());
        assert!(count > 0);
        assert_eq!(n, 0, "the outlier list allocated {n} times");
    }
}

#[test]
fn ridge_with_32_parameters_runs_on_a_small_stack() {
    // The whole solver state is on the stack (see `calib::identify`, "Memory"): run the
    // P = 32, 5-fold ridge on a thread with 256 KiB of stack.
    let x = experiment(5, 40, 0.02, ErrorSizes::default());
    let r = std::thread::Builder::new()
        .stack_size(256 * 1024)
        .spawn(move || {
            let huber = IterOptions {
                loss: Loss::HUBER,
                ..IterOptions::default()
            };
            [IterOptions::default(), huber].map(|it| {
                adaptive_ridge(
                    &x.nominal,
                    &x.train,
                    &ParamSet::All,
                    &it,
                    &RidgeOptions::default(),
                )
                .map(|id| id.rms)
            })
        })
        .unwrap()
        .join()
        .unwrap();
    for r in r {
        assert!(r.unwrap() < 0.05);
    }
}

/// A few gross errors among the ZU18's training poses: least squares is pulled everywhere
/// (held-out error x67), the robust losses are not, and `robust::outliers` names exactly the
/// corrupted poses. Huber keeps each gross error's pull at that of a pose at `c` sigmas, a bias
/// (measured: 1.12 times the clean fit's held-out error; 6.4e-4 mm on exact data); Cauchy's
/// pull falls back to zero (0.996 times; exact on exact data).
#[test]
fn robust_losses_resist_gross_errors() {
    let ro = RidgeOptions::default();
    for sigma in [0.02, 0.0] {
        let x = experiment(31, 80, sigma, ErrorSizes::default());
        let clean = adaptive_ridge(
            &x.nominal,
            &x.train,
            &ParamSet::All,
            &IterOptions::default(),
            &ro,
        )
        .unwrap();
        let reference = validate(&x, &clean).after.rms;
        // 4 of 80 poses (5 %) moved by 5, 10, 15 and 20 mm.
        let mut bad = x.train.clone();
        let corrupted = [3usize, 22, 47, 71];
        for (k, &i) in corrupted.iter().enumerate() {
            let d = Vector3::new(1.0, -2.0, 2.0).normalize() * (5.0 * (k + 1) as f64);
            bad[i].position += d;
        }
        let with = |loss: Loss, x: &crate::zu18_paper::Experiment| {
            let it = IterOptions {
                loss,
                ..IterOptions::default()
            };
            let id = adaptive_ridge(&x.nominal, &bad, &ParamSet::All, &it, &ro).unwrap();
            let rms = validate(x, &id).after.rms;
            (id, rms)
        };
        let (plain, plain_rms) = with(Loss::None, &x);
        assert_eq!(plain.loss, Loss::None);
        println!("ZU18, sigma {sigma} mm, 4 gross errors: held out {reference:.3e} mm clean, {plain_rms:.3e} mm least squares");
        assert!(
            plain_rms > 10.0 * reference.max(1e-3),
            "{plain_rms} vs {reference}"
        );
        for loss in [Loss::HUBER, Loss::CAUCHY] {
            let (id, rms) = with(loss, &x);
            let cal = id.calibrated(&x.nominal).unwrap();
            let found: Vec<usize> = id.outliers(&cal, &bad, 5.0).map(|o| o.index).collect();
            println!(
                "  {}: held out {rms:.3e} mm, robust sigma {:.3e} mm, outliers {found:?}",
                loss.name(),
                id.scale
            );
            assert_eq!(found, corrupted, "{loss:?}");
            for o in id.outliers(&cal, &bad, 5.0) {
                // Huber's weight is c sigma / |e| (about 0.014 at 5 mm), Cauchy's its square.
                assert!(o.weight < 0.02, "{loss:?}: {o:?}");
                assert!(o.residual_mm > 4.0, "{o:?}");
            }
            if sigma > 0.0 {
                let bound = if loss == Loss::HUBER { 1.15 } else { 1.03 };
                assert!(rms <= bound * reference, "{loss:?}: {rms} vs {reference}");
                assert!((id.scale / sigma - 1.0).abs() < 0.25, "{}", id.scale);
            } else {
                // Exact data: Cauchy fits the clean poses exactly; Huber's bias shrinks with
                // the scale, linearly over the iterations, until the step rules stop it.
                let bound = if loss == Loss::HUBER { 1e-3 } else { 1e-9 };
                assert!(rms < bound, "{loss:?}: {rms}");
            }
        }
    }
}

#[test]
fn invalid_loss_thresholds_are_refused() {
    let x = experiment(3, 40, 0.0, ErrorSizes::default());
    for loss in [Loss::Huber(0.0), Loss::Cauchy(f64::NAN), Loss::Huber(-1.0)] {
        let it = IterOptions {
            loss,
            ..IterOptions::default()
        };
        let e = adaptive_ridge(
            &x.nominal,
            &x.train,
            &ParamSet::All,
            &it,
            &RidgeOptions::default(),
        )
        .unwrap_err();
        assert!(matches!(e, Error::InvalidOption { .. }), "{e:?}");
        assert!(e.to_string().contains("threshold c"), "{e}");
    }
}

#[test]
fn report_is_complete() {
    let x = experiment(6, 40, 0.02, ErrorSizes::default());
    let id = adaptive_ridge(
        &x.nominal,
        &x.train,
        &ParamSet::All,
        &IterOptions::default(),
        &RidgeOptions::default(),
    )
    .unwrap();
    assert_eq!(id.history().len(), id.iterations);
    assert!(id
        .history()
        .iter()
        .all(|r| r.lambda > 0.0 && r.cv_rms > 0.0));
    assert_eq!(id.lambda, id.cv.lambda());
    assert!(id.cv.len == LambdaGrid::default().count);
    assert!(
        id.rms < id.initial_rms && id.sigma > 0.01 && id.sigma < 0.03,
        "sigma {}",
        id.sigma
    );
    // Standard errors: positive on the informative parameters, zero on tool rotations.
    let p = |name: &str| {
        let k = x
            .nominal
            .layout()
            .iter()
            .position(|l| l.to_string() == name)
            .unwrap();
        id.parameter(k).unwrap()
    };
    assert!(p("a2").std_error > 0.0 && p("a2").std_error < 0.05);
    assert!(!p("a2").redundant && !p("a2").undetermined);
    // No standard error where positions cannot determine a parameter by itself: the tool
    // rotations (no effect), and d2, d3, d4, of which only the sum is identifiable.
    for name in ["rx_t", "d2", "d3", "d4", "z_t", "d6"] {
        assert!(p(name).redundant && p(name).std_error.is_nan(), "{name}");
    }
    assert_eq!(p("rx_t").deviation, 0.0);
    assert!(!id.undetermined.contains(&true));
    let text = id.to_string();
    assert!(text.contains("redundant: "), "{text}");
    assert!(text.contains("adaptive ridge") && text.contains("alpha1") && text.contains("deg"));
    println!("{text}");
}

#[test]
fn weight_two_equals_a_duplicated_pose() {
    let x = experiment(7, 30, 0.02, ErrorSizes::default());
    let set = reduced(&x.nominal);
    let mut weighted = x.train.clone();
    weighted[0].weight = 2.0;
    let mut duplicated = x.train.clone();
    duplicated.push(x.train[0]);
    let it = IterOptions::default();
    let a = least_squares(&x.nominal, &weighted, &set, &it).unwrap();
    let b = least_squares(&x.nominal, &duplicated, &set, &it).unwrap();
    assert!((a.params - b.params).amax() < 1e-9);
}

#[test]
fn prismatic_robot_noise_free() {
    // 4 joints, one prismatic, beta on a parallel pair, tool off the last axis: 23 parameters.
    let nominal = MdhChain::<4, 23>::new(with_prismatic()).unwrap();
    let truth = preset_errors(&nominal, &ErrorSizes::default(), 11);
    let empty = Sample::new(JointVector::<4>::zeros(), Vector3::zeros());
    let (mut train, mut valid) = ([empty; 40], [empty; 20]);
    Simulator::new(nominal, &truth, 12, 0.0)
        .unwrap()
        .fill(&mut train);
    Simulator::new(nominal, &truth, 13, 0.0)
        .unwrap()
        .fill(&mut valid);
    let id = adaptive_ridge(
        &nominal,
        &train,
        &ParamSet::All,
        &IterOptions::default(),
        &RidgeOptions::default(),
    )
    .unwrap();
    let e =
        calib::eval::Evaluation::new(&nominal, &id.calibrated(&nominal).unwrap(), &valid).unwrap();
    println!(
        "prismatic robot, ridge: {:e} mm mean validation error",
        e.after.mean_abs[3]
    );
    assert!(e.before.mean_abs[3] > 0.3);
    assert!(e.after.mean_abs[3] < 1e-9, "{:e}", e.after.mean_abs[3]);
}

/// The counter-example to a re-decided rank: Gauss-Newton with a minimum-norm least-squares step whose
/// rank is re-decided at every iteration (SVD of the stacked Jacobian at the current estimate,
/// columns scaled to unit norm there, singular values below `rcond * sigma_max` dropped).
/// Returns the mean validation error after `iters` iterations (infinity once the estimate has
/// run away).
fn naive_min_norm_ls(x: &crate::zu18_paper::Experiment, iters: usize, rcond: f64) -> f64 {
    let mut chain = x.nominal;
    let mut params = chain.params();
    for _ in 0..iters {
        let mut j = SMatrix::<f64, 120, 32>::zeros();
        let mut e = SVector::<f64, 120>::zeros();
        for (i, s) in x.train.iter().enumerate() {
            let (p, jac) = chain.position_jacobian(&s.q);
            for a in 0..3 {
                e[3 * i + a] = s.position[a] - p[a];
                for c in 0..32 {
                    j[(3 * i + a, c)] = jac[(a, c)];
                }
            }
        }
        let mut scale = [1.0; 32];
        for (c, sc) in scale.iter_mut().enumerate() {
            let n = j.column(c).norm();
            if n > 0.0 {
                *sc = n;
                j.column_mut(c).scale_mut(1.0 / n);
            }
        }
        let svd = j.svd(true, true);
        let tol = rcond * svd.singular_values.max();
        let u = svd.solve(&e, tol).unwrap();
        for c in 0..32 {
            params[c] += u[c] / scale[c];
        }
        if params.iter().any(|v| !v.is_finite()) || chain.set_params(&params).is_err() {
            return f64::INFINITY;
        }
    }
    validate_chain(x, &chain)
}

fn validate_chain(x: &crate::zu18_paper::Experiment, chain: &MdhChain<6, 32>) -> f64 {
    calib::eval::Evaluation::new(&x.nominal, chain, &x.valid)
        .unwrap()
        .after
        .mean_abs[3]
}

/// Measured here (10 iterations, seeds 1-3 of the paper experiment): with `rcond >= 1e-12` the
/// naive method stays at LS-like accuracy (0.012-0.021 mm with noise, ~4e-8 mm without); with
/// `rcond = 1e-14` it runs away even without noise (170-5000 mm); at `rcond = 1e-13` it is
/// accurate without noise (3.3e-8 mm) and runs away with 0.02 mm noise on seed 2 (1.9e12 mm).
/// That last case is kept as the regression: re-deciding the rank at each iterate lets rounding-
/// and noise-level directions into the step. Ours decide at nominal (least squares) or do not
/// decide at all (ridge) and converge on the same data.
#[test]
fn minimum_norm_ls_that_redecides_rank_diverges_with_noise() {
    const RCOND: f64 = 1e-13;
    let clean = experiment(2, 40, 0.0, ErrorSizes::default());
    let naive_clean = naive_min_norm_ls(&clean, 10, RCOND);
    println!("naive minimum-norm LS, noise-free: {naive_clean:e} mm");
    assert!(naive_clean < 1e-6, "{naive_clean:e}");
    let noisy = experiment(2, 40, 0.02, ErrorSizes::default());
    let naive = naive_min_norm_ls(&noisy, 10, RCOND);
    let it = IterOptions::default();
    let ls = least_squares(&noisy.nominal, &noisy.train, &reduced(&noisy.nominal), &it).unwrap();
    let ridge = adaptive_ridge(
        &noisy.nominal,
        &noisy.train,
        &ParamSet::All,
        &it,
        &RidgeOptions::default(),
    )
    .unwrap();
    let (e_ls, e_ridge) = (validate(&noisy, &ls), validate(&noisy, &ridge));
    println!(
        "sigma 0.02 mm: naive {naive:e} mm, LS-reduced {:.4} mm, ridge-all {:.4} mm",
        e_ls.after.mean_abs[3], e_ridge.after.mean_abs[3]
    );
    assert!(
        naive > 100.0,
        "the naive method did not diverge: {naive} mm"
    );
    assert!(e_ls.after.mean_abs[3] < 0.03 && e_ridge.after.mean_abs[3] < 0.03);
}

/// The guard rails of `calib::guard` in the library: each mistake of the CLI tests, through
/// `adaptive_ridge` and `least_squares` directly.
#[test]
fn guard_rails_refuse_implausible_data_and_results() {
    let x = experiment(8, 40, 0.02, ErrorSizes::default());
    let (it, ro, all) = (
        IterOptions::default(),
        RidgeOptions::default(),
        ParamSet::All,
    );
    // Positions in metres.
    let metres: Vec<Sample<6>> = x
        .train
        .iter()
        .map(|s| Sample::new(s.q, s.position / 1000.0))
        .collect();
    match adaptive_ridge(&x.nominal, &metres, &all, &it, &ro) {
        Err(Error::ImplausibleInitialError { rms, reach, .. }) => {
            assert!(rms > 0.3 * reach && rms < reach, "{rms} {reach}");
        }
        other => panic!("{other:?}"),
    }
    // With the initial check off, the deviation check still refuses the result.
    let loose = IterOptions {
        guards: Guards {
            max_initial_rms_fraction: f64::INFINITY,
            ..Guards::default()
        },
        ..it
    };
    let e = adaptive_ridge(&x.nominal, &metres, &all, &loose, &ro).unwrap_err();
    assert!(
        matches!(e, Error::ImplausibleDeviation { bound, .. } if bound == 20.0),
        "{e}"
    );
    assert!(e.to_string().contains("metres read as millimetres"), "{e}");
    // Without any guard the ridge returns the wrong model: what the guards are for.
    let off = IterOptions {
        guards: Guards::OFF,
        ..it
    };
    let id = adaptive_ridge(&x.nominal, &metres, &all, &off, &ro).unwrap();
    assert!(id.deviation().amax() > 100.0);
    assert!(!id.redundant.contains(&true));
    // 5 poses: 15 equations for 22 identifiable parameters.
    let e = adaptive_ridge(&x.nominal, &x.train[..5], &all, &it, &ro).unwrap_err();
    assert_eq!(
        e,
        Error::Underdetermined {
            equations: 15,
            rank: 22
        }
    );
    assert!(e
        .to_string()
        .starts_with("underdetermined: 5 poses give 15 equations"));
    // Accepted knowingly: 7 identifiable parameters stay at the prior and are listed.
    let allow = IterOptions {
        guards: Guards {
            allow_underdetermined: true,
            ..Guards::default()
        },
        ..it
    };
    let id = adaptive_ridge(&x.nominal, &x.train[..5], &all, &allow, &ro).unwrap();
    assert_eq!(id.undetermined.iter().filter(|u| **u).count(), 7);
    for p in id.parameters().filter(|p| p.undetermined) {
        assert!(p.std_error.is_nan(), "{:?}", p.id);
    }
    assert!(id
        .to_string()
        .contains("undetermined: these poses do not determine"));
    // 40 measurements at one configuration: rank 3, for ridge and least squares alike.
    let same: Vec<Sample<6>> = (0..40)
        .map(|k| {
            Sample::new(
                x.train[0].q,
                x.train[0].position.add_scalar(1e-3 * k as f64),
            )
        })
        .collect();
    for e in [
        adaptive_ridge(&x.nominal, &same, &all, &it, &ro).unwrap_err(),
        least_squares(&x.nominal, &same, &reduced(&x.nominal), &it).unwrap_err(),
    ] {
        match e {
            Error::DataRankDeficient {
                rank,
                identifiable,
                undetermined,
            } => {
                assert_eq!((rank, identifiable, undetermined.total()), (3, 22, 19));
                assert_eq!(undetermined.ids().len(), 6);
                assert!(e.to_string().contains("and 13 more"), "{e}");
            }
            other => panic!("{other:?}"),
        }
    }
    // The happy path is untouched: the same data, read right, identify as before.
    let id = adaptive_ridge(&x.nominal, &x.train, &all, &it, &ro).unwrap();
    let off = adaptive_ridge(&x.nominal, &x.train, &all, &off, &ro).unwrap();
    assert_eq!(id.params, off.params);
    // Invalid bounds are option errors.
    let bad = IterOptions {
        guards: Guards {
            max_deviation_mm: 0.0,
            ..Guards::default()
        },
        ..it
    };
    assert!(matches!(
        adaptive_ridge(&x.nominal, &x.train, &all, &bad, &ro),
        Err(Error::InvalidOption { .. })
    ));
}

#[test]
fn a_callers_workspace_gives_the_same_identification() {
    // The per-fold scratch in a workspace the caller keeps (on the heap here; a `static` in a
    // controller), used twice: the results are those of the entry points, to the bit.
    let x = experiment(6, 40, 0.02, ErrorSizes::default());
    let (it, ro) = (IterOptions::default(), RidgeOptions::default());
    let mut ws = Box::new(calib::IdentifyWorkspace::<32, 5>::new());
    for _ in 0..2 {
        let a = calib::adaptive_ridge_in(&mut ws, &x.nominal, &x.train, &ParamSet::All, &it, &ro)
            .unwrap();
        let b = adaptive_ridge(&x.nominal, &x.train, &ParamSet::All, &it, &ro).unwrap();
        assert_eq!((a.params, a.rms.to_bits()), (b.params, b.rms.to_bits()));
        let set = reduced(&x.nominal);
        let a = calib::least_squares_in(&mut ws, &x.nominal, &x.train, &set, &it).unwrap();
        let b = least_squares(&x.nominal, &x.train, &set, &it).unwrap();
        assert_eq!((a.params, a.rms.to_bits()), (b.params, b.rms.to_bits()));
    }
    // More folds than the workspace holds is an option error, not a panic.
    let ten = RidgeOptions {
        folds: 10,
        ..RidgeOptions::default()
    };
    let err = calib::adaptive_ridge_in(&mut ws, &x.nominal, &x.train, &ParamSet::All, &it, &ten)
        .unwrap_err();
    assert!(matches!(err, Error::InvalidOption { .. }), "{err}");
    // Ten folds through the entry point, which makes a workspace for them.
    assert!(adaptive_ridge(&x.nominal, &x.train, &ParamSet::All, &it, &ten).is_ok());
}
