//! Inverse kinematics (`calib::ik`): forward-kinematics round trips on every predefined robot,
//! bad input, and no allocation.

use crate::alloc_free::allocations_in;
use calib::compensate::{CompensateOptions, Target};
use calib::ik::ik;
use calib::rng::Rng;
use calib::{Error, JointVector, Kinematics, MdhChain};

/// Round trips from starts within `spread` rad of a random goal configuration: `(position
/// targets reached, pose targets reached, trials)`; every reached answer is checked against
/// the forward kinematics.
fn round_trips<const N: usize, const P: usize>(
    info: &::robots::RobotInfo,
    spread: f64,
    trials: usize,
) -> (usize, usize, usize) {
    let chain = MdhChain::<N, P>::new(info.model.get::<N>().expect("joint count")).unwrap();
    let limits = chain.joint_limits();
    let mut rng = Rng::seed_from_u64(31 + N as u64);
    let range = |j: usize| {
        let (lo, hi) = (limits[j][0].max(-3.0), limits[j][1].min(3.0));
        (lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
    };
    let (mut position, mut pose) = (0, 0);
    for _ in 0..trials {
        // A goal away from singularities (where a pose target is ill-posed): the smallest
        // singular value of its joint Jacobian, rotation rows in mm at 1 m, at least 50 mm/rad.
        let goal = loop {
            let g = JointVector::<N>::from_fn(|j, _| {
                let (lo, hi) = range(j);
                rng.uniform(lo, hi)
            });
            let (_, mut jj) = chain.joint_jacobian(&g);
            for r in 3..6 {
                for c in 0..N {
                    jj[(r, c)] *= 1000.0;
                }
            }
            // (Every predefined robot has at least 6 joints: J J^T is 6 x 6.)
            let gram: nalgebra::Matrix6<f64> = jj * jj.transpose();
            if gram.symmetric_eigenvalues().min() >= 50.0 * 50.0 {
                break g;
            }
        };
        let start = JointVector::<N>::from_fn(|j, _| {
            let (lo, hi) = range(j);
            (goal[j] + rng.uniform(-spread, spread)).clamp(lo, hi)
        });
        let want = chain.pose(&goal);
        for (target, count) in [
            (Target::Position(want.translation.vector), &mut position),
            (Target::Pose(want), &mut pose),
        ] {
            let Ok(sol) = ik(&chain, &target, &start, &CompensateOptions::IK) else {
                continue;
            };
            if !sol.converged {
                continue;
            }
            let got = chain.pose(&sol.q);
            let dp = (got.translation.vector - want.translation.vector).norm();
            assert!(dp < 1e-9, "{}: {dp} mm", info.name);
            if let Target::Pose(_) = target {
                let r = got.rotation.matrix().transpose() * want.rotation.matrix();
                // atan2 of sine and cosine: exact near 0, where acos of the trace is not.
                let sin = nalgebra::Vector3::new(
                    r[(2, 1)] - r[(1, 2)],
                    r[(0, 2)] - r[(2, 0)],
                    r[(1, 0)] - r[(0, 1)],
                )
                .norm()
                    / 2.0;
                let angle = sin.atan2((r.trace() - 1.0) / 2.0);
                assert!(angle < 1e-9, "{}: {angle} rad", info.name);
            }
            for (j, v) in sol.q.iter().enumerate() {
                assert!(*v >= limits[j][0] && *v <= limits[j][1], "{}", info.name);
            }
            *count += 1;
        }
    }
    (position, pose, trials)
}

/// Every predefined robot, 500 seeded goal configurations (inside the limits less a tenth of
/// their range, within +-3 rad, and away from singularities), position and pose targets, from starts within `spread`
/// rad per joint of the goal. Every answer reported as converged reaches the target to 1e-9 mm
/// and 1e-9 rad inside the limits. From starts within 0.05 rad every target is reached; the
/// rates from farther starts are printed and bounded below (measured: within 0.3 rad 100 % of
/// position and 98.6-100 % of pose targets; within 1.5 rad 74.6-100 % and 76.0-93.8 %). A
/// local solver misses where its path crosses a singularity (the wrist's `q5 = 0`, where a
/// pose target drives joints 4 and 6 into a limit) or ends on another branch or at a limit.
#[test]
fn ik_round_trips_on_every_predefined_robot() {
    for info in ::robots::ROBOTS {
        let rates = [0.05, 0.3, 1.5]
            .map(|spread| calib::with_joints!(info.dof, round_trips(info, spread, 500), (0, 0, 1)));
        let pct = |k: usize, n: usize| 100.0 * k as f64 / n as f64;
        println!(
            "ik {}: within 0.05 / 0.3 / 1.5 rad: position {:.1} / {:.1} / {:.1} %, pose {:.1} / {:.1} / {:.1} %",
            info.name,
            pct(rates[0].0, rates[0].2),
            pct(rates[1].0, rates[1].2),
            pct(rates[2].0, rates[2].2),
            pct(rates[0].1, rates[0].2),
            pct(rates[1].1, rates[1].2),
            pct(rates[2].1, rates[2].2),
        );
        let [close, near, far] = rates;
        assert_eq!((close.0, close.1), (close.2, close.2), "{}", info.name);
        assert_eq!(near.0, near.2, "{}", info.name);
        assert!(pct(near.1, near.2) >= 97.0, "{}: {near:?}", info.name);
        assert!(pct(far.0, far.2) >= 70.0, "{}: {far:?}", info.name);
        assert!(pct(far.1, far.2) >= 70.0, "{}: {far:?}", info.name);
    }
}

#[test]
fn ik_errors_and_allocation() {
    let chain = MdhChain::<6, 32>::new(::robots::jaka_zu18_paper()).unwrap();
    let start = JointVector::<6>::from([0.1, 1.5, -0.5, 0.2, 1.4, 0.2]);
    let goal = JointVector::<6>::from([0.4, 1.2, -0.9, 0.6, 1.0, -0.3]);
    let target = Target::Pose(chain.pose(&goal));
    let (n, r) = allocations_in(|| ik(&chain, &target, &start, &CompensateOptions::IK));
    assert!(r.unwrap().converged);
    assert_eq!(n, 0, "ik allocated {n} times");
    // A target out of reach: not converged, not an error; far beyond, the best point found.
    let far = Target::Position(nalgebra::Vector3::new(5000.0, 0.0, 0.0));
    let sol = ik(&chain, &far, &start, &CompensateOptions::IK);
    match sol {
        Ok(s) => assert!(!s.converged && s.converged_or_err().is_err()),
        Err(e) => assert!(matches!(e, Error::TargetOutsideLimits { .. }), "{e:?}"),
    }
    let bad = Target::Position(nalgebra::Vector3::new(f64::NAN, 0.0, 0.0));
    assert_eq!(
        ik(&chain, &bad, &start, &CompensateOptions::IK).unwrap_err(),
        Error::NonFiniteTarget
    );
    let mut outside = start;
    outside[1] = 10.0;
    assert!(matches!(
        ik(&chain, &target, &outside, &CompensateOptions::IK).unwrap_err(),
        Error::StartOutsideLimits { .. }
    ));
    let zero_step = CompensateOptions {
        max_step: 0.0,
        ..CompensateOptions::IK
    };
    assert!(matches!(
        ik(&chain, &target, &start, &zero_step).unwrap_err(),
        Error::InvalidOption {
            option: "max_step",
            ..
        }
    ));
}
