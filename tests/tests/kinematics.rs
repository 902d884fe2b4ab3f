//! Forward kinematics against an independent product of 4x4 matrices.

use crate::common::*;
use calib::rng::Rng;
use calib::{BetaPlacement, Error, JointVector, Kinematics, MdhChain, MdhModel};
use nalgebra::Vector3;

fn check_fk<const N: usize, const P: usize>(model: MdhModel<N>, seed: u64) {
    let mut chain = MdhChain::<N, P>::new(model).unwrap();
    let mut rng = Rng::seed_from_u64(seed);
    for perturb in [false, true] {
        if perturb {
            let x = perturbed(&chain, seed + 1, 1.0);
            chain.set_params(&x).unwrap();
        }
        let m = *chain.model();
        let limits = chain.joint_limits();
        for _ in 0..500 {
            let q = random_q(&mut rng, &limits);
            let t = reference_pose(&m, &q);
            let p_ref = Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
            let scale = p_ref.norm().max(1.0);
            let p = chain.position(&q);
            assert!(
                (p - p_ref).norm() <= 1e-13 * scale * 10.0,
                "position {p} vs {p_ref}"
            );
            let pose = chain.pose(&q);
            assert!((pose.translation.vector - p_ref).norm() <= 1e-12 * scale);
            let r = pose.rotation.matrix();
            let r_ref = t.fixed_view::<3, 3>(0, 0);
            assert!((r - r_ref).abs().max() <= 1e-14 * 10.0, "rotation");
            let (frames, tool) = chain.frames(&q);
            assert!((tool.translation.vector - p_ref).norm() <= 1e-12 * scale);
            assert_eq!(frames.len(), N);
            let quat = chain.pose_quat(&q);
            assert!(
                (quat.rotation.to_rotation_matrix().matrix() - r_ref)
                    .abs()
                    .max()
                    < 1e-14 * 10.0
            );
        }
    }
}

#[test]
fn zu18_at_zero_matches_hand_computed_position() {
    let chain = MdhChain::<6, 32>::new(zu18()).unwrap();
    let p = chain.position(&JointVector::<6>::zeros());
    // By hand at q = 0: z1 = z0; alpha1 = 90 deg turns z2 = z3 = z4 = -y0; alpha4 = 90 deg
    // turns z5 = -z0; alpha5 = -90 deg turns z6 = -y0. So
    // p = d1 z0 + d2 (-y0) + (a2 + a3) x0 + d4 (-y0) + d5 (-z0) + (d6 + z_t)(-y0)
    //   = (910, 181.65 - 27.65 - 118.5, 142.65 - 115).
    let hand = Vector3::new(910.0, 35.5, 27.65);
    assert!((p - hand).norm() < 1e-12, "{p} vs {hand}");
    let t = reference_pose(&zu18(), &JointVector::<6>::zeros());
    assert!((Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]) - hand).norm() < 1e-12);
}

#[test]
fn zu18_paper_placement_matches_reference() {
    check_fk::<6, 32>(zu18(), 10);
}

#[test]
fn zu18_hayati_placement_matches_reference() {
    check_fk::<6, 32>(zu18().with_beta_placement(BetaPlacement::Hayati), 20);
}

#[test]
fn zu18_with_base_matches_reference() {
    check_fk::<6, 38>(zu18().with_base(some_base()), 30);
    check_fk::<6, 38>(
        zu18()
            .with_base(some_base())
            .with_beta_placement(BetaPlacement::Hayati),
        31,
    );
}

#[test]
fn prismatic_chain_matches_reference() {
    check_fk::<4, 23>(with_prismatic(), 40);
    check_fk::<4, 23>(
        with_prismatic().with_beta_placement(BetaPlacement::Hayati),
        41,
    );
    check_fk::<4, 29>(with_prismatic().with_base(some_base()), 42);
}

#[test]
fn prismatic_last_joint_and_nine_joints_match_reference() {
    check_fk::<3, 19>(prismatic_last(), 43);
    check_fk::<3, 25>(prismatic_last().with_base(some_base()), 44);
    check_fk::<9, 44>(nine_joints(), 45);
    check_fk::<9, 44>(nine_joints().with_beta_placement(BetaPlacement::Hayati), 46);
}

#[test]
fn parameter_vector_round_trip_and_count_check() {
    let m = zu18().with_base(some_base());
    let x = m.to_params::<38>().unwrap();
    let back = m.with_params(&x).unwrap();
    assert_eq!(back, m);
    let names: Vec<String> = m
        .layout::<38>()
        .unwrap()
        .iter()
        .map(|id| id.to_string())
        .collect();
    assert_eq!(
        &names[..9],
        ["a0", "d1", "alpha0", "theta1", "a1", "d2", "alpha1", "theta2", "a2"]
    );
    assert_eq!(names[12], "beta3");
    assert_eq!(names[17], "beta4");
    assert_eq!(
        &names[26..32],
        ["x_t", "y_t", "z_t", "rx_t", "ry_t", "rz_t"]
    );
    assert_eq!(names[37], "base_rz");
    assert_eq!(
        m.to_params::<32>().unwrap_err(),
        Error::ParamCountMismatch {
            expected: 38,
            got: 32
        }
    );
    assert!(MdhChain::<6, 32>::new(m).is_err());
    let msg = MdhChain::<6, 33>::new(zu18()).unwrap_err().to_string();
    assert!(msg.contains("32") && msg.contains("33"), "{msg}");
    // Bad values are rejected and leave the model unchanged.
    let mut bad = x;
    bad[5] = f64::NAN;
    let mut m2 = m;
    assert_eq!(m2.set_params(&bad), Err(Error::NonFiniteParam { index: 5 }));
    assert_eq!(m2, m);
    let mut chain = MdhChain::<6, 38>::new(m).unwrap();
    assert!(chain.set_params(&bad).is_err());
    assert_eq!(chain.params(), x);
}

#[test]
fn invalid_models_are_errors() {
    let mut m = zu18();
    m.joints[2].d = f64::INFINITY;
    assert_eq!(
        MdhChain::<6, 32>::new(m).unwrap_err(),
        Error::NonFiniteJoint { joint: 3 }
    );
    let mut m = zu18();
    m.joints[1].limits = [1.0, -1.0];
    assert!(matches!(
        MdhChain::<6, 32>::new(m),
        Err(Error::InvalidLimits { joint: 2, .. })
    ));
    let mut m = zu18();
    m.tool.rpy[0] = f64::NAN;
    assert_eq!(
        MdhChain::<6, 32>::new(m).unwrap_err(),
        Error::NonFiniteTransform { base: false }
    );
}

#[test]
fn table_prints_degrees() {
    let s = zu18().table().to_string();
    assert!(s.contains("-181.65"), "{s}");
    assert!(s.contains("90.000000"), "{s}");
    assert!(s.contains("z_t = 15.000000 mm"), "{s}");
    assert!(s.contains("paper eq. (1)"), "{s}");
}
