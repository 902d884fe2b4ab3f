//! Measurement planning (`calib::plan`): the indices against an SVD of the stacked scaled
//! Jacobian, the selection against random sets and against every single swap, the
//! prediction against simulated identifications, and the errors.

use calib::plan::{indices, predict, select, Candidate, Design, PlanOptions};
use calib::redundancy::{analyze_at, RedundancyOptions};
use calib::rng::Rng;
use calib::sim::{preset_errors, random_configuration, ErrorSizes, Simulator};
use calib::{least_squares, Error, IterOptions, JointVector, Kinematics, MdhChain, ParamSet};
use nalgebra::SMatrix;

use crate::common::zu18;

const P: usize = 32;

fn configurations(n: usize, seed: u64, chain: &MdhChain<6, P>) -> Vec<JointVector<6>> {
    let mut rng = Rng::seed_from_u64(seed);
    let limits = chain.joint_limits();
    (0..n)
        .map(|_| random_configuration(&mut rng, &limits))
        .collect()
}

/// The nominal paper ZU18, `count` seeded candidates, and the design of its identifiable set
/// (analysed on the candidates).
fn setup(count: usize) -> (MdhChain<6, P>, Vec<JointVector<6>>, Design<P>) {
    let chain = MdhChain::<6, P>::new(zu18()).unwrap();
    let candidates = configurations(count, 41, &chain);
    let r = analyze_at::<6, P>(&zu18(), &candidates, &RedundancyOptions::default()).unwrap();
    (chain, candidates, Design::new(&r))
}

fn choose(
    chain: &MdhChain<6, P>,
    design: &Design<P>,
    candidates: &[JointVector<6>],
    m: usize,
) -> (Vec<usize>, calib::plan::Selection) {
    let mut work = vec![Candidate::<P>::EMPTY; candidates.len()];
    let mut chosen = vec![0; m];
    let s = select(
        chain,
        design,
        candidates,
        &mut work,
        &mut chosen,
        &mut [],
        &PlanOptions::default(),
    )
    .unwrap();
    (chosen, s)
}

fn picked(candidates: &[JointVector<6>], idx: &[usize]) -> Vec<JointVector<6>> {
    idx.iter().map(|&k| candidates[k]).collect()
}

#[test]
fn indices_are_those_of_the_stacked_scaled_jacobian() {
    let (chain, candidates, design) = setup(200);
    assert_eq!(design.len(), 22, "the paper's identifiable set");
    let set = &candidates[..30];
    let got = indices(&chain, &design, set).unwrap();
    // The same matrix built here, and nalgebra's SVD.
    let r = analyze_at::<6, P>(&zu18(), &candidates, &RedundancyOptions::default()).unwrap();
    let mut a = SMatrix::<f64, 90, 22>::zeros();
    for (i, q) in set.iter().enumerate() {
        let (_, j) = chain.position_jacobian(q);
        for (c, &k) in design.columns().iter().enumerate() {
            for row in 0..3 {
                a[(3 * i + row, c)] = j[(row, k)] / r.column_scale[k];
            }
        }
    }
    let s = a.singular_values();
    let (smax, smin) = (s.max(), s.min());
    let o1 = s.iter().map(|x| x.ln()).sum::<f64>() / s.len() as f64;
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * y.abs();
    assert!(close(got.o1, o1.exp()), "{got:?}");
    assert!(close(got.o3, smin), "{got:?} {smin}");
    assert!(close(got.o4, smin * smin / smax), "{got:?}");
    assert!(close(got.condition_number, smax / smin), "{got:?}");
    // Too few poses to measure every direction: O3 = 0, the condition number infinite.
    let few = indices(&chain, &design, &candidates[..5]).unwrap();
    assert!(
        few.o3 < 1e-6 * got.o3 && few.condition_number > 1e6,
        "{few:?}"
    );
}

/// The selection is deterministic, at least as good as greedy, better than every one of 100
/// random sets of its size, and no single swap of a chosen pose for an unchosen one raises
/// `log det` (the exchange passes ran to the end).
#[test]
fn selection_beats_random_sets_and_no_swap_improves_it() {
    let (chain, candidates, design) = setup(80);
    let m = 12;
    let (chosen, s) = choose(&chain, &design, &candidates, m);
    assert_eq!(choose(&chain, &design, &candidates, m).0, chosen);
    assert!(chosen.windows(2).all(|w| w[0] < w[1]), "{chosen:?}");
    let log_det = |idx: &[usize]| {
        indices(&chain, &design, &picked(&candidates, idx))
            .unwrap()
            .log_det
    };
    let own = log_det(&chosen);
    assert!(
        (own - s.log_det).abs() < 1e-8 * own.abs(),
        "{own} {}",
        s.log_det
    );
    assert!(s.log_det >= s.greedy_log_det, "{s:?}");
    println!(
        "ZU18, 12 of 80: greedy log det {:.4}, after {} exchanges {:.4}",
        s.greedy_log_det, s.exchanges, s.log_det
    );
    let mut rng = Rng::seed_from_u64(3);
    for _ in 0..100 {
        let mut idx: Vec<usize> = (0..candidates.len()).collect();
        for i in 0..m {
            let j = i + rng.below((idx.len() - i) as u64) as usize;
            idx.swap(i, j);
        }
        assert!(log_det(&idx[..m]) < own);
    }
    for i in 0..m {
        for k in 0..candidates.len() {
            if chosen.contains(&k) {
                continue;
            }
            let mut swapped = chosen.clone();
            swapped[i] = k;
            assert!(
                log_det(&swapped) <= own + 1e-9,
                "swapping {} for {k} improves",
                chosen[i]
            );
        }
    }
}

/// Simulated ZU18 (preset errors, sigma 0.02 mm): the predicted RMS against the measured one
/// of least squares on the identifiable set, over 10 noise draws, on 300 validation
/// configurations: the model error (against the true positions) and the total (against
/// measurements with the same noise), within 20 %.
#[test]
fn prediction_matches_simulated_identification() {
    let (chain, candidates, design) = setup(600);
    let validation = configurations(300, 43, &chain);
    let r = analyze_at::<6, P>(&zu18(), &candidates, &RedundancyOptions::default()).unwrap();
    let truth_x = preset_errors(&chain, &ErrorSizes::default(), 5);
    let sigma = 0.02;
    for m in [15, 30, 60] {
        let (chosen, _) = choose(&chain, &design, &candidates, m);
        let set = picked(&candidates, &chosen);
        let pred = predict(&chain, &design, &set, &validation, sigma).unwrap();
        let (mut model_ms, mut total_ms) = (0.0, 0.0);
        let draws = 10;
        for draw in 0..draws {
            let mut sim = Simulator::new(chain, &truth_x, 100 + draw, sigma).unwrap();
            let train: Vec<_> = set.iter().map(|q| sim.measure(q)).collect();
            let id = least_squares(
                &chain,
                &train,
                &ParamSet::Mask(r.kept),
                &IterOptions::default(),
            )
            .unwrap();
            let mut fitted = chain;
            fitted.set_params(&id.params).unwrap();
            for q in &validation {
                let truth = sim.truth().position(q);
                let measured = sim.measure(q).position;
                model_ms += (fitted.position(q) - truth).norm_squared();
                total_ms += (fitted.position(q) - measured).norm_squared();
            }
        }
        let n = (draws as usize * validation.len()) as f64;
        let (model, total) = ((model_ms / n).sqrt(), (total_ms / n).sqrt());
        println!(
            "ZU18 M = {m}: predicted model {:.5} mm, measured {model:.5}; predicted total {:.5} mm, measured {total:.5}",
            pred.model_rms_mm, pred.total_rms_mm
        );
        assert!((pred.model_rms_mm / model - 1.0).abs() <= 0.2, "M = {m}");
        assert!((pred.total_rms_mm / total - 1.0).abs() <= 0.2, "M = {m}");
        // The standard errors are those of the covariance's diagonal, zero off the set.
        for k in 0..P {
            assert_eq!(pred.std_errors[k] > 0.0, r.kept[k], "parameter {k}");
        }
    }
}

#[test]
fn planning_errors_say_what_is_wrong() {
    let (chain, candidates, design) = setup(20);
    let mut work = vec![Candidate::<P>::EMPTY; candidates.len()];
    let opts = PlanOptions::default();
    let mut run = |cands: &[JointVector<6>], m: usize| {
        let mut chosen = vec![0; m];
        select(
            &chain,
            &design,
            cands,
            &mut work[..cands.len()],
            &mut chosen,
            &mut [],
            &opts,
        )
        .unwrap_err()
    };
    assert_eq!(
        run(&candidates, 21),
        Error::PlanTooManyPoses {
            select: 21,
            candidates: 20
        }
    );
    let e = run(&candidates, 7);
    assert_eq!(
        e,
        Error::PlanTooFewPoses {
            select: 7,
            identifiable: 22
        }
    );
    assert!(e.to_string().contains("select at least 8"), "{e}");
    let mut outside = candidates.clone();
    outside[4][2] = 4.0;
    let e = run(&outside, 10);
    assert!(
        matches!(
            e,
            Error::CandidateOutsideLimits {
                candidate: 4,
                joint: 3,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("candidate 5 has joint 3"), "{e}");
    let same = vec![candidates[0]; 10];
    assert!(matches!(
        predict(&chain, &design, &same, &candidates, 0.02),
        Err(Error::PlanSingular { poses: 10 })
    ));
}
