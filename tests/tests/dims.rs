//! One compiled instance per joint count: a robot in the run-time instance
//! `MdhChain<N, capacity(N)>` gives the results of its exact-`P` instance, and its unused
//! parameter slots appear nowhere.

use crate::common::{nine_joints, panda, some_base, with_prismatic, zu18};
use calib::dims::{capacity, MAX_DISPATCH_DOF};
use calib::redundancy::{analyze, RedundancyOptions};
use calib::sim::{preset_errors, ErrorSizes, Simulator};
use calib::{
    adaptive_ridge, least_squares, Error, Identification, IterOptions, JointJacobian, JointVector,
    Kinematics, MdhChain, MdhJoint, MdhModel, ParamSet, PoseJacobian, PositionJacobian,
    RidgeOptions, Sample,
};
use nalgebra::Vector3;

/// Every kernel of the two instances at seeded configurations: the robot's columns equal to
/// the bit, the unused ones zero (also when written into a matrix that held NaN).
fn same_kernels<const N: usize, const P: usize, const C: usize>(model: MdhModel<N>) {
    let exact = MdhChain::<N, P>::new(model).unwrap();
    let wide = MdhChain::<N, C>::new(model).unwrap();
    assert_eq!(C, capacity(N));
    assert_eq!((exact.param_count(), wide.param_count()), (P, P));
    assert_eq!(wide.layout()[..P], exact.layout()[..]);
    assert_eq!(wide.params().as_slice()[..P], exact.params().as_slice()[..]);
    assert!(wide.params().as_slice()[P..].iter().all(|v| *v == 0.0));
    let mut rng = calib::rng::Rng::seed_from_u64(25);
    for _ in 0..20 {
        let q = crate::common::random_q(&mut rng, &exact.joint_limits());
        assert_eq!(wide.position(&q), exact.position(&q));
        assert_eq!(wide.pose(&q), exact.pose(&q));
        let (p0, j0) = exact.position_jacobian(&q);
        let (p1, j1) = wide.position_jacobian(&q);
        assert_eq!(p0, p1);
        let mut into = PositionJacobian::<C>::from_element(f64::NAN);
        assert_eq!(wide.position_jacobian_into(&q, &mut into), p0);
        let (t0, k0) = exact.pose_jacobian(&q);
        let (t1, k1) = wide.pose_jacobian(&q);
        assert_eq!(t0, t1);
        let mut pose_into = PoseJacobian::<C>::from_element(f64::NAN);
        assert_eq!(wide.pose_jacobian_into(&q, &mut pose_into), t0);
        for c in 0..C {
            if c < P {
                assert_eq!(j1.column(c), j0.column(c), "column {c}");
                assert_eq!(into.column(c), j0.column(c), "column {c}");
                assert_eq!(k1.column(c), k0.column(c), "column {c}");
                assert_eq!(pose_into.column(c), k0.column(c), "column {c}");
            } else {
                assert!(j1.column(c).iter().all(|v| *v == 0.0), "column {c}");
                assert!(into.column(c).iter().all(|v| *v == 0.0), "column {c}");
                assert!(k1.column(c).iter().all(|v| *v == 0.0), "column {c}");
                assert!(pose_into.column(c).iter().all(|v| *v == 0.0), "column {c}");
            }
        }
        let mut jj = JointJacobian::<N>::zeros();
        let mut jw = JointJacobian::<N>::zeros();
        assert_eq!(
            exact.joint_jacobian_into(&q, &mut jj),
            wide.joint_jacobian_into(&q, &mut jw)
        );
        assert_eq!(jj, jw);
    }
}

#[test]
fn the_run_time_instance_has_the_exact_kernels() {
    same_kernels::<6, 32, 48>(zu18());
    same_kernels::<6, 38, 48>(zu18().with_base(some_base()));
    same_kernels::<4, 23, 36>(with_prismatic());
    same_kernels::<4, 29, 36>(with_prismatic().with_base(some_base()));
    same_kernels::<7, 34, 54>(panda());
    // A robot with every beta, a base and compliance on every joint fills the instance: the
    // two are the same type.
    let mut full = zu18().with_base(some_base());
    for j in &mut full.joints {
        j.beta = Some(0.0);
        j.compliance = Some(0.0);
        j.mass = Some(calib::MassPoint::new(1.0, [0.0; 3]));
    }
    assert_eq!(full.param_count(), capacity(6));
}

#[test]
fn other_sizes_are_still_a_count_mismatch() {
    for got in [31, 33, 41, 43] {
        let err = match got {
            31 => MdhChain::<6, 31>::new(zu18()).err(),
            33 => MdhChain::<6, 33>::new(zu18()).err(),
            41 => MdhChain::<6, 41>::new(zu18()).err(),
            _ => MdhChain::<6, 43>::new(zu18()).err(),
        };
        assert_eq!(
            err,
            Some(Error::ParamCountMismatch { expected: 32, got }),
            "P = {got}"
        );
    }
}

/// Seeded training poses of `model` with preset errors (the paper's sizes) and noise.
fn training<const N: usize, const P: usize>(
    model: MdhModel<N>,
    poses: usize,
    seed: u64,
) -> Vec<Sample<N>> {
    let nominal = MdhChain::<N, P>::new(model).unwrap();
    let truth = preset_errors(&nominal, &ErrorSizes::default(), seed);
    let mut out = vec![Sample::new(JointVector::<N>::zeros(), Vector3::zeros()); poses];
    Simulator::new(nominal, &truth, seed + 1, 0.01)
        .unwrap()
        .fill(&mut out);
    out
}

/// The estimate and every diagnostic agree to rounding, and the reports print the same.
fn same_identification<const P: usize, const C: usize>(
    exact: &Identification<P>,
    wide: &Identification<C>,
) {
    assert_eq!(wide.param_count, P);
    assert_eq!(exact.to_string(), wide.to_string());
    for (a, b) in exact.parameters().zip(wide.parameters()) {
        assert_eq!(a.id, b.id);
        assert_eq!(
            (a.estimated, a.redundant, a.undetermined),
            (b.estimated, b.redundant, b.undetermined)
        );
        assert!(
            (a.value - b.value).abs() <= 1e-9 * a.value.abs().max(1.0),
            "{}: {} vs {}",
            a.id,
            a.value,
            b.value
        );
    }
    assert_eq!(exact.parameters().count(), wide.parameters().count());
    assert_eq!(
        (exact.iterations, exact.rank, exact.poses),
        (wide.iterations, wide.rank, wide.poses)
    );
    for (a, b) in [
        (exact.rms, wide.rms),
        (exact.lambda, wide.lambda),
        (exact.sigma, wide.sigma),
    ] {
        assert!((a - b).abs() <= 1e-9 * a.abs(), "{a} vs {b}");
    }
    assert!(wide.params.as_slice()[P..].iter().all(|v| *v == 0.0));
    assert!(!wide.estimated[P..].contains(&true));
}

#[test]
fn the_run_time_instance_identifies_as_the_exact_one() {
    let train = training::<6, 32>(zu18(), 40, 7);
    let (iter, ridge) = (IterOptions::default(), RidgeOptions::default());
    let exact = MdhChain::<6, 32>::new(zu18()).unwrap();
    let wide = MdhChain::<6, 48>::new(zu18()).unwrap();
    let a = adaptive_ridge(&exact, &train, &ParamSet::All, &iter, &ridge).unwrap();
    let b = adaptive_ridge(&wide, &train, &ParamSet::All, &iter, &ridge).unwrap();
    same_identification(&a, &b);

    // Least squares on the paper's identifiable set, named the same in both instances.
    let names = crate::zu18_paper::PAPER_REDUNDANT;
    let set_a = ParamSet::excluding(exact.layout(), &names).unwrap();
    let set_b = ParamSet::excluding(wide.layout(), &names).unwrap();
    let a = least_squares(&exact, &train, &set_a, &iter).unwrap();
    let b = least_squares(&wide, &train, &set_b, &iter).unwrap();
    same_identification(&a, &b);

    // A base and a prismatic joint.
    let model = with_prismatic().with_base(some_base());
    let train = training::<4, 29>(model, 60, 8);
    let exact = MdhChain::<4, 29>::new(model).unwrap();
    let wide = MdhChain::<4, 36>::new(model).unwrap();
    let a = adaptive_ridge(&exact, &train, &ParamSet::All, &iter, &ridge).unwrap();
    let b = adaptive_ridge(&wide, &train, &ParamSet::All, &iter, &ridge).unwrap();
    same_identification(&a, &b);
}

#[test]
fn the_run_time_instance_analyses_as_the_exact_one() {
    let o = RedundancyOptions::default();
    let pairs = [
        (
            analyze::<6, 32>(&zu18(), &o).unwrap().to_string(),
            analyze::<6, 48>(&zu18(), &o).unwrap().to_string(),
        ),
        (
            analyze::<4, 29>(&with_prismatic().with_base(some_base()), &o)
                .unwrap()
                .to_string(),
            analyze::<4, 36>(&with_prismatic().with_base(some_base()), &o)
                .unwrap()
                .to_string(),
        ),
        (
            analyze::<7, 34>(&panda(), &o).unwrap().to_string(),
            analyze::<7, 54>(&panda(), &o).unwrap().to_string(),
        ),
    ];
    for (exact, wide) in pairs {
        assert_eq!(exact, wide);
    }
    let r = analyze::<6, 48>(&zu18(), &o).unwrap();
    assert_eq!((r.param_count, r.rank, r.redundant_count()), (32, 22, 10));
    assert!(r.rules_agree());
    assert!(!r.kept[32..].contains(&true));
    assert!(r.redundant[32..].iter().all(Option::is_none));
}

/// The ZU18 without its betas: no beta and no base parameter anywhere.
#[test]
fn a_robot_without_beta_or_base_reports_none() {
    let mut model = zu18();
    for j in &mut model.joints {
        j.beta = None;
    }
    let chain = MdhChain::<6, 48>::new(model).unwrap();
    assert_eq!(chain.param_count(), 30);
    let absent = |text: &str| !text.contains("beta") && !text.contains("base");
    let r = analyze::<6, 48>(&model, &RedundancyOptions::default()).unwrap();
    assert_eq!(r.names().len(), 30);
    assert!(absent(&r.to_string()), "{r}");
    assert!(r.names().iter().all(|id| absent(&id.to_string())));

    let train = training::<6, 48>(model, 40, 9);
    let id = adaptive_ridge(
        &chain,
        &train,
        &ParamSet::All,
        &IterOptions::default(),
        &RidgeOptions::default(),
    )
    .unwrap();
    assert_eq!(id.parameters().count(), 30);
    assert!(absent(&id.to_string()), "{id}");
    assert!(id.parameters().all(|p| absent(&p.id.to_string())));
    let calibrated = *id.calibrated(&chain).unwrap().model();
    assert!(calibrated.joints.iter().all(|j| j.beta.is_none()) && calibrated.base.is_none());
    assert_eq!(calibrated.param_count(), 30);
    // Naming an absent parameter is an error that lists the robot's own names.
    let err = ParamSet::only(chain.layout(), &["beta3"]).unwrap_err();
    assert!(matches!(err, Error::ParamNotInModel { .. }), "{err}");
    assert!(absent(&err.to_string().replace("beta3", "")), "{err}");
}

/// Eight joints (a 7-axis arm on a linear track), the largest count with an instance: analysis
/// and identification through the dispatch, end to end.
fn eight<const N: usize, const P: usize>(joints: &[MdhJoint]) -> Option<(usize, usize, f64)> {
    let model = MdhModel::new(joints.try_into().ok()?, nine_joints().tool);
    let chain = MdhChain::<N, P>::new(model).ok()?;
    let r = analyze::<N, P>(&model, &RedundancyOptions::default()).ok()?;
    let train = training::<N, P>(model, 80, 10);
    let kept: Vec<String> = r
        .names()
        .iter()
        .zip(&r.kept)
        .filter(|(_, k)| **k)
        .map(|(id, _)| id.to_string())
        .collect();
    let names: Vec<&str> = kept.iter().map(String::as_str).collect();
    let set = ParamSet::only(chain.layout(), &names).ok()?;
    let id = least_squares(&chain, &train, &set, &IterOptions::default()).ok()?;
    // The ridge too (in the largest instance, on the test thread's default stack).
    let ridge = adaptive_ridge(
        &chain,
        &train,
        &set,
        &IterOptions::default(),
        &RidgeOptions::default(),
    )
    .map_err(|e| println!("ridge: {e}"))
    .ok()?;
    Some((chain.param_count(), r.rank, id.rms.max(ridge.rms)))
}

#[test]
fn eight_joints_run_in_their_instance_and_nine_get_none() {
    assert_eq!(MAX_DISPATCH_DOF, 8);
    let joints = nine_joints().joints;
    let (count, rank, rms) =
        calib::with_joints!(8, eight(&joints[1..]), None).expect("8 joints dispatched");
    // 8 joints, betas on two of them, tool: 4 * 8 + 2 + 6.
    assert_eq!(count, 40);
    assert!(rank > 20 && rank < count, "rank {rank}");
    assert!(rms < 0.03, "training RMS {rms} mm at 0.01 mm noise");
    assert_eq!(calib::with_joints!(9, eight(&joints), None), None);
    assert_eq!(calib::with_joints!(0, eight(&joints[..0]), None), None);
}
