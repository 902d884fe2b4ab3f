//! Every identification Jacobian column against central finite differences.

use crate::common::*;
use calib::rng::Rng;
use calib::{BetaPlacement, Kinematics, MdhChain, MdhModel, ParamKind};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// Small rotation vector `w` with `Ra = exp([w]x) Rb`: the axial part of `Ra Rb^T`, which is
/// `sin|w| w / |w|`, exact to third order in `|w|` (`acos` of the trace is not accurate here).
fn rotation_difference(ra: &Matrix3<f64>, rb: &Matrix3<f64>) -> Vector3<f64> {
    let d = ra * rb.transpose();
    Vector3::new(
        d[(2, 1)] - d[(1, 2)],
        d[(0, 2)] - d[(2, 0)],
        d[(1, 0)] - d[(0, 1)],
    ) / 2.0
}

fn check_jacobian<const N: usize, const P: usize>(model: MdhModel<N>, seed: u64) {
    let mut chain = MdhChain::<N, P>::new(model).unwrap();
    let mut rng = Rng::seed_from_u64(seed);
    let mut worst = 0.0f64;
    for perturb in [false, true] {
        if perturb {
            let x = perturbed(&chain, seed + 1, 1.0);
            chain.set_params(&x).unwrap();
        }
        let x0 = chain.params();
        let limits = chain.joint_limits();
        for _ in 0..40 {
            let q = random_q(&mut rng, &limits);
            let (p, jac) = chain.position_jacobian(&q);
            let (pose, jpose) = chain.pose_jacobian(&q);
            // The in-place forms write every entry (over NaN), with the same bits.
            let mut jac_in = SMatrix::<f64, 3, P>::from_element(f64::NAN);
            assert_eq!(chain.position_jacobian_into(&q, &mut jac_in), p);
            assert_eq!(jac_in, jac);
            let mut jpose_in = SMatrix::<f64, 6, P>::from_element(f64::NAN);
            assert_eq!(chain.pose_jacobian_into(&q, &mut jpose_in), pose);
            assert_eq!(jpose_in, jpose);
            assert!((p - chain.position(&q)).norm() < 1e-9);
            assert!((pose.translation.vector - p).norm() < 1e-9);
            let mut probe = chain;
            for k in 0..P {
                let id = chain.layout()[k];
                let h = if id.kind.is_angle() { 1e-6 } else { 1e-5 };
                let mut xp = x0;
                xp[k] += h;
                probe.set_params(&xp).unwrap();
                let (pp, rp) = {
                    let t = probe.pose(&q);
                    (t.translation.vector, *t.rotation.matrix())
                };
                let mut xm = x0;
                xm[k] -= h;
                probe.set_params(&xm).unwrap();
                let (pm, rm) = {
                    let t = probe.pose(&q);
                    (t.translation.vector, *t.rotation.matrix())
                };
                let fd_lin = (pp - pm) / (2.0 * h);
                let fd_ang = rotation_difference(&rp, &rm) / (2.0 * h);
                let an_lin: Vector3<f64> = jac.fixed_view::<3, 1>(0, k).into();
                let an_lin6: Vector3<f64> = jpose.fixed_view::<3, 1>(0, k).into();
                let an_ang: Vector3<f64> = jpose.fixed_view::<3, 1>(3, k).into();
                let e_lin = (fd_lin - an_lin).norm() / an_lin.norm().max(1.0);
                let e_ang = (fd_ang - an_ang).norm() / an_ang.norm().max(1.0);
                assert!(
                    e_lin <= 1e-6,
                    "{id}: position column {an_lin} vs fd {fd_lin} (rel {e_lin})"
                );
                assert!(
                    e_ang <= 1e-6,
                    "{id}: rotation column {an_ang} vs fd {fd_ang} (rel {e_ang})"
                );
                assert_eq!(an_lin, an_lin6, "{id}: 3xP and 6xP position rows differ");
                worst = worst.max(e_lin).max(e_ang);
                if matches!(
                    id.kind,
                    ParamKind::ToolRx | ParamKind::ToolRy | ParamKind::ToolRz
                ) {
                    assert_eq!(
                        an_lin,
                        Vector3::zeros(),
                        "{id} must be a zero position column"
                    );
                }
            }
        }
        chain.set_params(&x0).unwrap();
    }
    assert!(worst < 1e-6, "worst relative error {worst}");
}

#[test]
fn zu18_paper_placement() {
    check_jacobian::<6, 32>(zu18(), 100);
}

#[test]
fn zu18_hayati_placement() {
    check_jacobian::<6, 32>(zu18().with_beta_placement(BetaPlacement::Hayati), 200);
}

#[test]
fn zu18_with_base_both_placements() {
    check_jacobian::<6, 38>(zu18().with_base(some_base()), 300);
    check_jacobian::<6, 38>(
        zu18()
            .with_base(some_base())
            .with_beta_placement(BetaPlacement::Hayati),
        301,
    );
}

#[test]
fn prismatic_last_joint_and_nine_joints() {
    check_jacobian::<3, 19>(prismatic_last(), 410);
    check_jacobian::<3, 25>(prismatic_last().with_base(some_base()), 411);
    check_jacobian::<9, 44>(nine_joints(), 412);
    check_jacobian::<9, 50>(
        nine_joints()
            .with_base(some_base())
            .with_beta_placement(BetaPlacement::Hayati),
        413,
    );
}

#[test]
fn prismatic_chain_both_placements_with_and_without_base() {
    check_jacobian::<4, 23>(with_prismatic(), 400);
    check_jacobian::<4, 23>(
        with_prismatic().with_beta_placement(BetaPlacement::Hayati),
        401,
    );
    check_jacobian::<4, 29>(with_prismatic().with_base(some_base()), 402);
    check_jacobian::<4, 29>(
        with_prismatic()
            .with_base(some_base())
            .with_beta_placement(BetaPlacement::Hayati),
        403,
    );
}

#[test]
fn columns_of_absent_beta_do_not_exist() {
    let chain = MdhChain::<6, 32>::new(zu18()).unwrap();
    let betas: Vec<String> = chain
        .layout()
        .iter()
        .filter(|id| id.kind == ParamKind::Beta)
        .map(|id| id.to_string())
        .collect();
    assert_eq!(betas, ["beta3", "beta4"]);
}
