//! Joint compliance: the gravity torques, the `c_j` Jacobian columns against finite
//! differences, and noise-free round trips through identification.

use crate::common::{random_q, some_base, zu18};
use calib::dims::capacity;
use calib::redundancy::{analyze, RedundancyOptions};
use calib::rng::Rng;
use calib::sim::{preset_errors, ErrorSizes, Simulator};
use calib::{
    adaptive_ridge, least_squares, IterOptions, JointVector, Kinematics, MassPoint, MdhChain,
    MdhModel, ParamId, ParamKind, ParamSet, RidgeOptions,
};
use nalgebra::Vector3;

/// Test masses for the paper's ZU18 (kg; centres of mass in mm in each MDH link frame, half
/// way along the link): round numbers of the right order, not the vendor's.
pub(crate) fn zu18_with_masses() -> MdhModel<6> {
    let mut m = zu18();
    let masses = [
        (8.0, [0.0, 0.0, -40.0]),
        (12.0, [255.0, 0.0, -60.0]),
        (6.0, [200.0, 0.0, 10.0]),
        (2.5, [0.0, 20.0, 30.0]),
        (2.5, [0.0, -15.0, 25.0]),
        (1.0, [0.0, 0.0, -10.0]),
    ];
    for (j, (kg, com)) in m.joints.iter_mut().zip(masses) {
        j.mass = Some(MassPoint::new(kg, com));
    }
    m.with_payload(MassPoint::new(5.0, [10.0, 0.0, 50.0]))
}

/// The ZU18 with compliance terms on joints 2 and 3.
fn zu18_compliant(c2: f64, c3: f64) -> MdhModel<6> {
    let mut m = zu18_with_masses();
    m.joints[1].compliance = Some(c2);
    m.joints[2].compliance = Some(c3);
    m
}

/// The central difference of two poses a step `2 h` apart: translation (mm per unit) and
/// rotation (rad per unit, the small-angle axis of `R+ R-^T`).
fn central_difference(
    tp: &nalgebra::IsometryMatrix3<f64>,
    tm: &nalgebra::IsometryMatrix3<f64>,
    h: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let lin = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
    let r = tp.rotation.matrix() * tm.rotation.matrix().transpose();
    let ang = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) / (4.0 * h);
    (lin, ang)
}

/// The potential-energy check: `tau_j = d/dq_j sum_k m_k g . r_k` (virtual work), by central
/// differences on the rigid model's frames.
#[test]
fn gravity_torques_are_the_derivative_of_the_potential_energy() {
    for model in [
        zu18_compliant(0.0, 0.0),
        zu18_compliant(0.0, 0.0).with_base(some_base()),
        zu18_compliant(0.0, 0.0).with_gravity([3.0, -2.0, -9.0]),
    ] {
        let wide = MdhChain::<6, { capacity(6) }>::new(model).unwrap();
        let mut rigid = model;
        for j in &mut rigid.joints {
            j.compliance = None;
        }
        let rigid = MdhChain::<6, { capacity(6) }>::new(rigid).unwrap();
        // Gravity is given in the robot base frame; the frames are in the measurement frame.
        let base_r = model.base.map_or(nalgebra::Rotation3::identity(), |b| {
            nalgebra::Rotation3::from_euler_angles(b.rpy[0], b.rpy[1], b.rpy[2])
        });
        let g = base_r * Vector3::from(model.gravity);
        let energy = |q: &JointVector<6>| {
            let (frames, _) = rigid.frames(q);
            let mut e = 0.0;
            for (f, j) in frames.iter().zip(&model.joints) {
                let m = j.mass.unwrap();
                e += m.mass * g.dot(&(f * nalgebra::Point3::from(m.com)).coords);
            }
            let p = model.payload.unwrap();
            e + p.mass * g.dot(&(frames[5] * nalgebra::Point3::from(p.com)).coords)
        };
        let mut rng = Rng::seed_from_u64(26);
        for _ in 0..10 {
            let q = random_q(&mut rng, &wide.joint_limits());
            let tau = wide.gravity_torques(&q);
            for j in 0..6 {
                let h = 1e-6;
                let (mut qp, mut qm) = (q, q);
                qp[j] += h;
                qm[j] -= h;
                let fd = (energy(&qp) - energy(&qm)) / (2.0 * h) * 1e-3;
                assert!(
                    (tau[j] - fd).abs() < 1e-6,
                    "joint {}: {} vs {fd}",
                    j + 1,
                    tau[j]
                );
            }
            // Joint 1 of an upright robot carries no gravity torque.
            if model.gravity == [0.0, 0.0, -calib::STANDARD_GRAVITY] && model.base.is_none() {
                assert!(tau[0].abs() < 1e-9, "{}", tau[0]);
            }
        }
    }
}

/// Every column of the pose Jacobian of a compliant robot, `d p / d c_j` included, against
/// central differences.
#[test]
fn compliance_columns_match_finite_differences() {
    let model = zu18_compliant(1.5e-5, 3e-5).with_base(some_base());
    const P: usize = capacity(6);
    let chain = MdhChain::<6, P>::new(model).unwrap();
    assert_eq!(chain.param_count(), 38 + 2);
    let c2 = chain
        .layout()
        .iter()
        .position(|id| *id == ParamId::joint(ParamKind::Compliance, 2));
    let c3 = chain
        .layout()
        .iter()
        .position(|id| *id == ParamId::joint(ParamKind::Compliance, 3));
    assert_eq!((c2, c3), (Some(38), Some(39)));
    let x0 = chain.params();
    let mut rng = Rng::seed_from_u64(27);
    let mut worst_geometric: f64 = 0.0;
    for _ in 0..20 {
        let q = random_q(&mut rng, &chain.joint_limits());
        let (_, jac) = chain.pose_jacobian(&q);
        let (_, pjac) = chain.position_jacobian(&q);
        for k in 0..chain.param_count() {
            let h = if k >= 38 { 1e-7 } else { 1e-6 };
            let (mut xp, mut xm) = (x0, x0);
            xp[k] += h;
            xm[k] -= h;
            let (mut cp, mut cm) = (chain, chain);
            cp.set_params(&xp).unwrap();
            cm.set_params(&xm).unwrap();
            let (lin, ang) = central_difference(&cp.pose(&q), &cm.pose(&q), h);
            let col = jac.column(k);
            let (an_lin, an_ang) = (col.fixed_rows::<3>(0), col.fixed_rows::<3>(3));
            assert_eq!(pjac.column(k), an_lin, "column {k}");
            // Relative to the largest column of the same unit (mm/mm or mm/rad).
            let angle = chain.layout()[k].kind.is_angle();
            let scale = (0..38)
                .filter(|&c| chain.layout()[c].kind.is_angle() == angle)
                .map(|c| pjac.column(c).norm())
                .fold(0.0, f64::max);
            let err = (an_lin - lin).norm() / if k >= 38 { lin.norm() } else { scale };
            if k >= 38 {
                // c_j: exact (the torques do not depend on c).
                assert!(err < 1e-7, "column {k}: {an_lin} vs {lin}");
                assert!(
                    (an_ang - ang).norm() < 1e-7 * ang.norm().max(1.0),
                    "column {k}"
                );
            } else {
                worst_geometric = worst_geometric.max(err);
            }
        }
    }
    // The torques do not depend on the parameters: every column is exact.
    // (Central differences with steps of 1e-6 mm or rad round at about 1e-7 of a column.)
    assert!(worst_geometric < 1e-6, "{worst_geometric}");
    println!(
        "geometric columns: worst relative difference to finite differences {worst_geometric:.1e}"
    );
}

/// Without compliance terms nothing changes: the masses are not even read.
#[test]
fn masses_alone_change_nothing() {
    let plain = MdhChain::<6, 32>::new(zu18()).unwrap();
    let massive = MdhChain::<6, 32>::new(zu18_with_masses()).unwrap();
    let mut rng = Rng::seed_from_u64(28);
    for _ in 0..5 {
        let q = random_q(&mut rng, &plain.joint_limits());
        assert_eq!(plain.position(&q), massive.position(&q));
        assert_eq!(plain.pose_jacobian(&q), massive.pose_jacobian(&q));
        assert_eq!(massive.gravity_torques(&q), [0.0; 6]);
    }
}

/// Noise-free data of `model` (compliance terms on joints 2 and 3) with true compliance and
/// geometric errors: the adaptive ridge on every parameter, and least squares on the
/// identifiable set (with errors only on that set: dropping the redundant ones has a
/// second-order floor of its own), find `c_2`, `c_3` to 1e-9 relative and fit held-out poses
/// to the 1e-10 mm level.
fn round_trip(name: &str, model: MdhModel<6>) {
    const P: usize = capacity(6);
    let nominal = MdhChain::<6, P>::new(model).unwrap();
    let index = |j| {
        nominal
            .layout()
            .iter()
            .position(|id| *id == ParamId::joint(ParamKind::Compliance, j))
            .unwrap()
    };
    let (i2, i3) = (index(2), index(3));
    let r = analyze::<6, P>(nominal.model(), &RedundancyOptions::default()).unwrap();
    // The compliance terms are identifiable: not redundant with the geometry.
    assert!(r.kept[i2] && r.kept[i3], "{r}");
    let all_errors = preset_errors(&nominal, &ErrorSizes::default(), 31);
    let x0 = nominal.params();
    let kept_errors =
        nalgebra::SVector::<f64, P>::from_fn(|k, _| if r.kept[k] { all_errors[k] } else { x0[k] });
    let iter = IterOptions::default();
    let runs = [
        (kept_errors, ParamSet::Mask(r.kept), false),
        (kept_errors, ParamSet::All, true),
        (all_errors, ParamSet::All, true),
    ];
    for (truth_x, set, ridge) in runs {
        let (c2, c3) = (truth_x[i2], truth_x[i3]);
        assert!(c2 > 1e-7 && c3 > 1e-7, "{c2} {c3}");
        let mut sim = Simulator::new(nominal, &truth_x, 32, 0.0).unwrap();
        let train: Vec<_> = (0..60).map(|_| sim.sample()).collect();
        let valid: Vec<_> = (0..30).map(|_| sim.sample()).collect();
        let id = if ridge {
            adaptive_ridge(&nominal, &train, &set, &iter, &RidgeOptions::default()).unwrap()
        } else {
            least_squares(&nominal, &train, &set, &iter).unwrap()
        };
        let got = (id.params[i2], id.params[i3]);
        assert!((got.0 - c2).abs() <= 1e-9 * c2, "{name}: {got:?} vs {c2}");
        assert!((got.1 - c3).abs() <= 1e-9 * c3, "{name}: {got:?} vs {c3}");
        let mut fitted = nominal;
        fitted.set_params(&id.params).unwrap();
        let worst = valid
            .iter()
            .map(|s| (fitted.position(&s.q) - s.position).norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "{name}: {worst}");
        println!(
            "{name} {:?}: c2 {:.6e} (true {c2:.6e}), c3 {:.6e} (true {c3:.6e}), {} iterations, worst validation error {worst:.1e} mm",
            id.method, got.0, got.1, id.iterations
        );
    }
}

/// The round trip on the ZU18 (test masses and a payload).
#[test]
fn noise_free_round_trip_finds_the_compliance() {
    round_trip("ZU18", zu18_compliant(0.0, 0.0));
}

/// The round trip on the UR10 as the laser-tracker data has it: UR's published masses, the
/// tool point 109 mm along the flange axis, a base transform (the tracker's frame).
#[test]
fn noise_free_round_trip_on_the_ur10() {
    let mut m = robots::Ur10::MODEL
        .with_base(some_base())
        .with_payload(MassPoint::new(1.0, [0.0, 0.0, 40.0]));
    m.tool = calib::Pose6::translation(0.0, 0.0, 109.0);
    m.joints[1].compliance = Some(0.0);
    m.joints[2].compliance = Some(0.0);
    round_trip("UR10", m);
}

/// A link without a mass beyond a compliant joint is an error naming it.
#[test]
fn missing_masses_are_an_error() {
    let mut m = zu18_compliant(1e-5, 1e-5);
    m.joints[4].mass = None;
    let e = MdhChain::<6, { capacity(6) }>::new(m).unwrap_err();
    assert_eq!(
        e,
        calib::Error::MissingMass {
            joint: 5,
            compliant: 2
        }
    );
    assert!(e.to_string().contains("link 5 has no mass"), "{e}");
    // Link 1, before the first compliant joint, may lack one.
    let mut m = zu18_compliant(1e-5, 1e-5);
    m.joints[0].mass = None;
    assert!(MdhChain::<6, { capacity(6) }>::new(m).is_ok());
}

/// With compliance on every joint, the rules name c1 (axis 1 parallel to gravity: zero
/// torque) and c6 (the tool point on axis 6), the numerical check agrees, and c2 to c5 are
/// kept. Gravity not along axis 1 makes c1 identifiable.
#[test]
fn redundancy_rules_cover_compliance() {
    const P: usize = capacity(6);
    let mut all = zu18_with_masses();
    for j in &mut all.joints {
        j.compliance = Some(0.0);
    }
    let r = analyze::<6, P>(&all, &RedundancyOptions::default()).unwrap();
    assert!(r.rules_agree(), "{r}");
    let c = |j| ParamId::joint(ParamKind::Compliance, j);
    assert_eq!(
        r.reason(c(1)),
        Some(calib::redundancy::Reason::Rule(
            calib::redundancy::Rule::ComplianceVerticalAxis
        ))
    );
    assert_eq!(
        r.reason(c(6)),
        Some(calib::redundancy::Reason::Rule(
            calib::redundancy::Rule::ComplianceOnLastAxis { last: 6 }
        ))
    );
    for j in 2..=5 {
        assert_eq!(r.reason(c(j)), None, "c{j}: {r}");
    }
    let tilted = analyze::<6, P>(
        &all.with_gravity([5.0, 0.0, -8.0]),
        &RedundancyOptions::default(),
    )
    .unwrap();
    assert!(tilted.rules_agree(), "{tilted}");
    assert_eq!(tilted.reason(c(1)), None, "{tilted}");
}

/// Compensation pre-deflects: the command it finds for a compliant calibrated robot reaches the
/// nominal pose once the joints deflect under gravity. With a pose target (a unique
/// solution), the command deflected, `q + c tau(q)`, is the command for the same robot
/// without compliance.
#[test]
fn compensation_pre_deflects() {
    use calib::{CompensateOptions, Compensator, TargetKind};
    const P: usize = capacity(6);
    let (c2, c3) = (2e-5, 3e-5);
    let nominal = MdhChain::<6, P>::new(zu18_compliant(0.0, 0.0)).unwrap();
    let mut x = preset_errors(&nominal, &ErrorSizes::default(), 7);
    (x[32], x[33]) = (c2, c3);
    let mut compliant = nominal;
    compliant.set_params(&x).unwrap();
    (x[32], x[33]) = (0.0, 0.0);
    let mut rigid = nominal;
    rigid.set_params(&x).unwrap();
    let opts = CompensateOptions::default();
    let with = Compensator::new(&nominal, &compliant, TargetKind::Pose, opts).unwrap();
    let without = Compensator::new(&nominal, &rigid, TargetKind::Pose, opts).unwrap();
    let mut rng = Rng::seed_from_u64(27);
    let mut checked = 0;
    for _ in 0..50 {
        let q = random_q(&mut rng, &nominal.joint_limits());
        // Targets a joint limit keeps out of reach (for both robots alike) do not count.
        let (Ok(a), Ok(b)) = (with.compensate(&q), without.compensate(&q)) else {
            continue;
        };
        if !(a.converged && b.converged) {
            continue;
        }
        let target = nominal.position(&q);
        assert!((compliant.position(&a.q) - target).norm() < 1e-6, "{q}");
        let tau = compliant.gravity_torques(&a.q);
        let c = [0.0, c2, c3, 0.0, 0.0, 0.0];
        for j in 0..6 {
            let deflected = a.q[j] + c[j] * tau[j];
            assert!(
                (deflected - b.q[j]).abs() <= 1e-9,
                "joint {}: {deflected} against {} (pre-deflection {:e})",
                j + 1,
                b.q[j],
                -c[j] * tau[j]
            );
        }
        assert!((a.q[1] - b.q[1]).abs() > 1e-6, "a visible pre-deflection");
        checked += 1;
    }
    assert!(checked >= 40, "{checked}");
}

/// The joint Jacobian of a compliant chain is the derivative of the deflected pose
/// `pose(q + c tau(q))` by `q`, torques' own change included: against central differences,
/// with a base and tilted gravity, and with compliance large enough (2e-4, 5e-4 rad/Nm on
/// joints 2 and 3) that leaving `c dtau/dq` out would show.
#[test]
fn joint_jacobian_includes_the_torque_derivative() {
    let model = zu18_compliant(2e-4, 5e-4)
        .with_base(some_base())
        .with_gravity([2.0, -1.0, -9.0]);
    let chain = MdhChain::<6, { capacity(6) }>::new(model).unwrap();
    let mut rigid_model = model;
    for j in &mut rigid_model.joints {
        j.compliance = None;
    }
    let mut rng = Rng::seed_from_u64(28);
    let (mut worst, mut left_out) = (0.0f64, 0.0f64);
    for _ in 0..20 {
        let q = random_q(&mut rng, &chain.joint_limits());
        let (_, jac) = chain.joint_jacobian(&q);
        let (_, jac_into) = {
            let mut j = calib::JointJacobian::<6>::zeros();
            let pose = chain.joint_jacobian_into(&q, &mut j);
            (pose, j)
        };
        assert_eq!(jac, jac_into);
        let h = 1e-6;
        for k in 0..6 {
            let (mut qp, mut qm) = (q, q);
            qp[k] += h;
            qm[k] -= h;
            let (lin, ang) = central_difference(&chain.pose(&qp), &chain.pose(&qm), h);
            let col = jac.column(k);
            worst = worst
                .max((col.fixed_rows::<3>(0) - lin).norm() / 1000.0)
                .max((col.fixed_rows::<3>(3) - ang).norm());
        }
        // What the torque derivative contributes: the Jacobian at the deflected joints alone.
        let tau = chain.gravity_torques(&q);
        let mut qd = q;
        qd[1] += 2e-4 * tau[1];
        qd[2] += 5e-4 * tau[2];
        let rigid = MdhChain::<6, { capacity(6) }>::new(rigid_model).unwrap();
        let (_, at_deflected) = rigid.joint_jacobian(&qd);
        left_out = left_out.max((at_deflected - jac).abs().max());
    }
    println!("joint Jacobian: worst FD gap {worst:e} (mm/1000 or rad per rad); the torque term is up to {left_out:e}");
    assert!(worst < 1e-7, "{worst:e}");
    assert!(
        left_out > 1e3 * worst,
        "the torque term must be visible: {left_out:e}"
    );
}
