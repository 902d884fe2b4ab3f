//! Compensation (issue 9): corrected joint commands from a calibrated model.

use crate::common::*;
use calib::rng::Rng;
use calib::{
    compensate, CompensateOptions, Compensator, Conditioning, Error, FirstOrder, JointJacobian,
    JointVector, Kinematics, MdhChain, MdhModel, ParamId, ParamKind, ParamVector, PoseJacobian,
    PositionJacobian, SigmaMinKind, Target, TargetKind,
};
use nalgebra::{IsometryMatrix3, Matrix3, SMatrix, Vector3};

/// Simulated identification errors: every parameter uniform within +-0.5 mm or +-0.1 deg,
/// times `scale`, seeded.
fn simulated_errors<const N: usize, const P: usize>(
    chain: &impl Kinematics<N, P>,
    seed: u64,
    scale: f64,
) -> ParamVector<P> {
    let mut rng = Rng::seed_from_u64(seed);
    let mut x = chain.params();
    for (k, id) in chain.layout().iter().enumerate() {
        let size = if id.kind.is_angle() {
            0.1f64.to_radians()
        } else {
            0.5
        };
        x[k] += scale * rng.uniform(-size, size);
    }
    x
}

/// The nominal ZU18 and a calibrated ("real") one with simulated errors.
fn zu18_pair(seed: u64, scale: f64) -> (MdhChain<6, 32>, MdhChain<6, 32>) {
    let nominal = MdhChain::<6, 32>::new(zu18()).unwrap();
    let mut calibrated = nominal;
    calibrated
        .set_params(&simulated_errors(&nominal, seed, scale))
        .unwrap();
    (nominal, calibrated)
}

/// Small rotation angle between two orientations (the axial part of `ra rb^T`; accurate for
/// small angles, where `acos` of the trace is not).
fn rotation_error(ra: &Matrix3<f64>, rb: &Matrix3<f64>) -> f64 {
    let d = ra * rb.transpose();
    Vector3::new(
        d[(2, 1)] - d[(1, 2)],
        d[(0, 2)] - d[(2, 0)],
        d[(1, 0)] - d[(0, 1)],
    )
    .norm()
        / 2.0
}

/// Smallest singular value of the nominal joint Jacobian (rotation rows times 1000 mm for a
/// pose, as in the default options), by nalgebra's SVD: an independent singularity measure.
fn sigma_min_svd(j: &JointJacobian<6>, kind: TargetKind) -> f64 {
    match kind {
        TargetKind::Position => j.fixed_rows::<3>(0).into_owned().singular_values().min(),
        TargetKind::Pose => {
            let mut j = *j;
            j.fixed_rows_mut::<3>(3).scale_mut(1000.0);
            j.singular_values().min()
        }
    }
}

/// `count` seeded configurations inside the limits, at least 2 deg from every limit, whose
/// nominal Jacobian's smallest singular value is at least `4 * singular_threshold` (40 mm/rad); also returns how
/// many were rejected.
fn regular_configurations<const P: usize>(
    chain: &MdhChain<6, P>,
    kind: TargetKind,
    seed: u64,
    count: usize,
) -> (Vec<JointVector<6>>, usize) {
    let mut rng = Rng::seed_from_u64(seed);
    let margin = 2f64.to_radians();
    let limits = chain
        .joint_limits()
        .map(|[lo, hi]| [lo + margin, hi - margin]);
    let threshold = 4.0 * CompensateOptions::default().singular_threshold;
    let mut out = Vec::with_capacity(count);
    let mut rejected = 0;
    while out.len() < count {
        let q = random_q(&mut rng, &limits);
        if sigma_min_svd(&chain.joint_jacobian(&q).1, kind) >= threshold {
            out.push(q);
        } else {
            rejected += 1;
        }
    }
    (out, rejected)
}

fn position_of(t: &nalgebra::Matrix4<f64>) -> Vector3<f64> {
    Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)])
}

fn rotation_of(t: &nalgebra::Matrix4<f64>) -> Matrix3<f64> {
    t.fixed_view::<3, 3>(0, 0).into_owned()
}

/// A robot that only has the required `Kinematics` methods: the default `joint_jacobian`.
/// With `hide_theta` set, its layout does not name `theta` of that joint (1-based), so that
/// joint's column comes from the central-difference fallback.
#[derive(Clone, Copy)]
struct Generic<const N: usize, const P: usize> {
    inner: MdhChain<N, P>,
    layout: [ParamId; P],
}

impl<const N: usize, const P: usize> Generic<N, P> {
    fn new(inner: MdhChain<N, P>, hide_theta: Option<u8>) -> Self {
        let mut layout = *inner.layout();
        if let Some(j) = hide_theta {
            for id in &mut layout {
                if *id == ParamId::joint(ParamKind::Theta, j) {
                    *id = ParamId::joint(ParamKind::Theta, 99);
                }
            }
        }
        Generic { inner, layout }
    }
}

impl<const N: usize, const P: usize> Kinematics<N, P> for Generic<N, P> {
    fn layout(&self) -> &[ParamId; P] {
        &self.layout
    }
    fn params(&self) -> ParamVector<P> {
        self.inner.params()
    }
    fn set_params(&mut self, x: &ParamVector<P>) -> Result<(), Error> {
        self.inner.set_params(x)
    }
    fn joint_limits(&self) -> [[f64; 2]; N] {
        self.inner.joint_limits()
    }
    fn position(&self, q: &JointVector<N>) -> Vector3<f64> {
        self.inner.position(q)
    }
    fn pose(&self, q: &JointVector<N>) -> IsometryMatrix3<f64> {
        self.inner.pose(q)
    }
    fn position_jacobian(&self, q: &JointVector<N>) -> (Vector3<f64>, PositionJacobian<P>) {
        self.inner.position_jacobian(q)
    }
    fn pose_jacobian(&self, q: &JointVector<N>) -> (IsometryMatrix3<f64>, PoseJacobian<P>) {
        self.inner.pose_jacobian(q)
    }
}

/// Central differences of the pose in `q` (position rows mm, rotation rows rad).
fn joint_jacobian_fd<const N: usize, const P: usize>(
    k: &impl Kinematics<N, P>,
    q: &JointVector<N>,
) -> SMatrix<f64, 6, N> {
    let mut j = SMatrix::<f64, 6, N>::zeros();
    let h = 1e-6;
    for i in 0..N {
        let (mut qp, mut qm) = (*q, *q);
        qp[i] += h;
        qm[i] -= h;
        let (tp, tm) = (k.pose(&qp), k.pose(&qm));
        let lin = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
        let d = tp.rotation.matrix() * tm.rotation.matrix().transpose();
        let ang = Vector3::new(
            d[(2, 1)] - d[(1, 2)],
            d[(0, 2)] - d[(2, 0)],
            d[(1, 0)] - d[(0, 1)],
        ) / (4.0 * h);
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
    }
    j
}

fn check_joint_jacobian<const N: usize, const P: usize>(model: MdhModel<N>, seed: u64) {
    let mut chain = MdhChain::<N, P>::new(model).unwrap();
    chain
        .set_params(&simulated_errors(&chain, seed, 1.0))
        .unwrap();
    let generic = Generic::new(chain, None);
    let hidden = Generic::new(chain, Some(1));
    let mut rng = Rng::seed_from_u64(seed);
    let limits = chain.joint_limits();
    let (mut fd_err, mut default_err, mut fallback_err) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..50 {
        let q = random_q(&mut rng, &limits);
        let (pose, j) = chain.joint_jacobian(&q);
        let fd = joint_jacobian_fd(&chain, &q);
        let scale = j.abs().max().max(1.0);
        fd_err = fd_err.max((j - fd).abs().max() / scale);
        assert_eq!(pose, chain.pose(&q));
        let (pose_d, jd) = generic.joint_jacobian(&q);
        assert_eq!(pose_d, pose);
        // Written in place, by the chain's kernel and by the default implementation: the same
        // to the bit as returned.
        let mut into = SMatrix::<f64, 6, N>::from_element(f64::NAN);
        assert_eq!(chain.joint_jacobian_into(&q, &mut into), pose);
        assert_eq!(into, j);
        assert_eq!(generic.joint_jacobian_into(&q, &mut into), pose);
        assert_eq!(into, jd);
        // The identification Jacobians' default in-place forms: the returned ones, copied.
        let mut j3 = SMatrix::<f64, 3, P>::from_element(f64::NAN);
        let (p3, r3) = chain.position_jacobian(&q);
        assert_eq!(generic.position_jacobian_into(&q, &mut j3), p3);
        assert_eq!(j3, r3);
        let mut j6 = SMatrix::<f64, 6, P>::from_element(f64::NAN);
        let (p6, r6) = chain.pose_jacobian(&q);
        assert_eq!(generic.pose_jacobian_into(&q, &mut j6), p6);
        assert_eq!(j6, r6);
        default_err = default_err.max((jd - j).abs().max() / scale);
        let (_, jh) = hidden.joint_jacobian(&q);
        fallback_err = fallback_err.max((jh - j).abs().max() / scale);
    }
    println!(
        "joint Jacobian, {N} joints: vs central differences {fd_err:.1e}, default impl {default_err:.1e}, \
         central-difference fallback {fallback_err:.1e} (max abs error / max entry)"
    );
    assert!(
        fd_err < 1e-7,
        "joint Jacobian vs central differences: {fd_err:e}"
    );
    assert!(
        default_err < 1e-14,
        "default joint_jacobian differs: {default_err:e}"
    );
    assert!(
        fallback_err < 1e-7,
        "fallback column differs: {fallback_err:e}"
    );
}

#[test]
fn joint_jacobian_matches_finite_differences_and_default() {
    check_joint_jacobian::<6, 32>(zu18(), 1);
    check_joint_jacobian::<6, 38>(zu18().with_base(some_base()), 2);
    check_joint_jacobian::<6, 32>(zu18().with_beta_placement(calib::BetaPlacement::Hayati), 3);
    // A prismatic joint: its column is the d column, and the default implementation finds it.
    check_joint_jacobian::<4, 23>(with_prismatic(), 4);
    check_joint_jacobian::<4, 29>(with_prismatic().with_base(some_base()), 5);
}

/// The acceptance test: 1000 random regular configurations, position and pose.
fn reaches_targets(kind: TargetKind, seed: u64) {
    let (nominal, calibrated) = zu18_pair(seed, 1.0);
    let model = *calibrated.model();
    let comp = Compensator::new(&nominal, &calibrated, kind, CompensateOptions::default()).unwrap();
    let (qs, rejected) = regular_configurations(&nominal, kind, seed + 100, 1000);
    let (mut worst_mm, mut worst_rad, mut worst_before, mut worst_dq) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut iterations = [0usize; 11];
    for q in &qs {
        let c = comp.compensate(q).unwrap();
        assert!(c.converged, "{kind:?} at {q:?}: {c:?}");
        assert!(!c.damped(), "damped away from singularities: {c:?}");
        assert!(c.at_limit.iter().all(|l| !l));
        iterations[c.iterations] += 1;
        // Checked on an independent forward kinematics (4x4 products, std trig).
        let reached = reference_pose(&model, &c.q);
        let nominal_t = nominal.pose(q);
        let before = reference_pose(&model, q);
        worst_before =
            worst_before.max((position_of(&before) - nominal_t.translation.vector).norm());
        worst_mm = worst_mm.max((position_of(&reached) - nominal_t.translation.vector).norm());
        if kind == TargetKind::Pose {
            worst_rad = worst_rad.max(rotation_error(
                &rotation_of(&reached),
                nominal_t.rotation.matrix(),
            ));
        }
        worst_dq = worst_dq.max((c.q - q).abs().max());
    }
    println!(
        "{kind:?} targets, 1000 configurations ({rejected} near-singular rejected): error before \
         up to {worst_before:.3} mm, after {worst_mm:.1e} mm / {worst_rad:.1e} rad; largest joint \
         correction {:.4} deg; iterations histogram {iterations:?}",
        worst_dq.to_degrees()
    );
    // Two steps (a second-order one and a Newton one, two Jacobians, then one forward
    // kinematics to check) are the rule away from singularities.
    let within_two: usize = iterations[..=2].iter().sum();
    assert!(within_two >= 950, "{kind:?}: iterations {iterations:?}");
    assert!(worst_mm < 1e-9, "{kind:?}: {worst_mm:e} mm");
    assert!(worst_rad < 1e-12, "{kind:?}: {worst_rad:e} rad");
    assert!(
        worst_before > 0.5,
        "the simulated errors should matter: {worst_before} mm"
    );
}

#[test]
fn position_targets_reached_to_1e_9_mm() {
    reaches_targets(TargetKind::Position, 11);
}

#[test]
fn pose_targets_reached_to_1e_9_mm_and_1e_12_rad() {
    reaches_targets(TargetKind::Pose, 12);
}

#[test]
fn hayati_placement_base_and_prismatic_joints() {
    // Hayati beta placement with a base transform: pose targets.
    let nominal = MdhChain::<6, 38>::new(
        zu18()
            .with_beta_placement(calib::BetaPlacement::Hayati)
            .with_base(some_base()),
    )
    .unwrap();
    let mut calibrated = nominal;
    calibrated
        .set_params(&simulated_errors(&nominal, 21, 1.0))
        .unwrap();
    let comp = Compensator::new(
        &nominal,
        &calibrated,
        TargetKind::Pose,
        CompensateOptions::default(),
    )
    .unwrap();
    let mut rng = Rng::seed_from_u64(22);
    let mut worst = 0.0f64;
    for q in &regular_configurations(&nominal, TargetKind::Pose, 22, 200).0 {
        let c = comp.compensate(q).unwrap().converged_or_err().unwrap();
        let t = nominal.pose(q);
        worst = worst.max((calibrated.pose(&c.q).translation.vector - t.translation.vector).norm());
    }
    assert!(worst < 1e-9, "Hayati + base: {worst:e} mm");

    // A cylindrical arm (revolute, two prismatic joints): position targets, 3 equations for 3
    // joints. (The shared `with_prismatic` arm has a rank-2 position Jacobian everywhere.)
    let nominal = MdhChain::<3, 18>::new(cylindrical()).unwrap();
    let mut calibrated = nominal;
    calibrated
        .set_params(&simulated_errors(&nominal, 23, 1.0))
        .unwrap();
    let comp = Compensator::new(
        &nominal,
        &calibrated,
        TargetKind::Position,
        CompensateOptions::default(),
    )
    .unwrap();
    let limits = nominal.joint_limits();
    let threshold = CompensateOptions::default().singular_threshold;
    let (mut worst, mut converged, mut n, mut tries) = (0.0f64, 0, 0, 0);
    while n < 200 {
        tries += 1;
        assert!(tries < 100_000, "no regular configuration found");
        let q = random_q(&mut rng, &limits);
        let mut j = nominal.joint_jacobian(&q).1.fixed_rows::<3>(0).into_owned();
        // The prismatic columns counted per metre, as the solver does (rotation_scale_mm).
        j.column_mut(1).scale_mut(1000.0);
        j.column_mut(2).scale_mut(1000.0);
        if j.singular_values().min() < 2.0 * threshold {
            continue;
        }
        n += 1;
        match comp.compensate(&q) {
            Ok(c) if c.converged => {
                converged += 1;
                worst = worst.max((calibrated.position(&c.q) - nominal.position(&q)).norm());
            }
            // Near the prismatic joint's limits the target can be out of reach.
            Err(Error::TargetOutsideLimits { .. }) => {}
            other => panic!("cylindrical arm at {q:?}: {other:?}"),
        }
    }
    println!("cylindrical arm: {converged}/200 converged, worst {worst:.1e} mm");
    assert!(converged >= 190 && worst < 1e-9, "{converged}, {worst:e}");

    // Pose targets on 3 joints: least squares, reported as not converged, not an error.
    let comp = Compensator::new(
        &nominal,
        &calibrated,
        TargetKind::Pose,
        CompensateOptions::default(),
    )
    .unwrap();
    let q = JointVector::<3>::from([0.3, 150.0, 300.0]);
    let c = comp.compensate(&q).unwrap();
    assert!(!c.converged && c.residual_mm.is_finite());
    assert!(matches!(
        c.converged_or_err(),
        Err(Error::CompensationNotConverged { .. })
    ));
}

/// A cylindrical arm: revolute base, vertical and radial prismatic joints, tool off the last
/// axis (3 * 4 + 6 = 18 parameters).
fn cylindrical() -> MdhModel<3> {
    MdhModel::new(
        [
            calib::MdhJoint::revolute_deg(0.0, 300.0, 0.0, 0.0, None, [-170.0, 170.0]),
            calib::MdhJoint::prismatic_deg(0.0, 50.0, 0.0, 0.0, None, [0.0, 500.0]),
            calib::MdhJoint::prismatic_deg(20.0, 100.0, -90.0, 0.0, None, [100.0, 600.0]),
        ],
        calib::Pose6::translation(10.0, 30.0, 40.0),
    )
}

#[test]
fn default_joint_jacobian_serves_any_kinematics() {
    let (nominal, calibrated) = zu18_pair(31, 1.0);
    let generic = Generic::new(calibrated, None);
    let opts = CompensateOptions::default();
    let comp = Compensator::new(&nominal, &generic, TargetKind::Pose, opts).unwrap();
    let (qs, _) = regular_configurations(&nominal, TargetKind::Pose, 32, 50);
    for q in &qs {
        let c = comp.compensate(q).unwrap();
        let direct = compensate(&calibrated, &Target::Pose(nominal.pose(q)), q, &opts).unwrap();
        assert!(c.converged && (c.q - direct.q).abs().max() < 1e-12);
    }
}

#[test]
fn wrist_singularity_degrades_gracefully() {
    let (nominal, calibrated) = zu18_pair(41, 1.0);
    let opts = CompensateOptions::default();
    let comp = Compensator::new(&nominal, &calibrated, TargetKind::Pose, opts).unwrap();
    let undamped = Compensator::new(
        &nominal,
        &calibrated,
        TargetKind::Pose,
        CompensateOptions {
            damping: 0.0,
            ..opts
        },
    )
    .unwrap();
    let base = [0.4, 1.1, -0.9, 0.6, 0.0, -0.3];
    println!("q5 [rad]  sigma_min [mm/rad] (kind)  damping  iterations  residual [mm]  [rad]  |dq| [deg]  (undamped |dq| [deg], residual [mm])");
    for q5 in [0.3, 0.1, 0.03, 1e-2, 3e-3, 1e-3, 1e-4, 0.0] {
        let mut q = JointVector::<6>::from(base);
        q[4] = q5;
        let start = comp.compensate(&q).unwrap();
        let c = start;
        let dq = (c.q - q).abs().max().to_degrees();
        let u = match undamped.compensate(&q) {
            Ok(u) => format!(
                "{:.4}, {:.1e}",
                (u.q - q).abs().max().to_degrees(),
                u.residual_mm
            ),
            Err(e) => e.to_string(),
        };
        println!(
            "{q5:8.0e}  {:11.3e} {:12}  {:7.3}  {:10}  {:13.1e}  {:6.1e}  {dq:10.4}  ({u})",
            c.conditioning.sigma_min,
            format!("({:?})", c.conditioning.sigma_min_kind),
            c.max_damping,
            c.iterations,
            c.residual_mm,
            c.residual_rad,
        );
        assert!(c.q.iter().all(|v| v.is_finite()) && c.residual_mm.is_finite());
        if q5 >= 0.03 {
            assert!(c.converged && !c.damped(), "q5 = {q5}: {c:?}");
        }
        if q5 <= 1e-3 {
            // Reported: close to singular, damped; and the command stays bounded.
            assert!(c.damped() && !c.converged, "q5 = {q5}: {c:?}");
            assert!(c.conditioning.sigma_min < opts.singular_threshold);
            assert!(dq < 5.0, "q5 = {q5}: joint correction {dq} deg");
        }
        // Damping never leaves the tool worse off than the uncompensated command.
        let t = nominal.pose(&q);
        let before = (calibrated.pose(&q).translation.vector - t.translation.vector).norm();
        assert!(
            c.residual_mm < before,
            "q5 = {q5}: {} mm, before {before} mm",
            c.residual_mm
        );
    }
}

#[test]
fn joint_limits_are_respected() {
    let nominal = MdhChain::<6, 32>::new(zu18()).unwrap();
    let limits = nominal.joint_limits();
    let opts = CompensateOptions::default();
    // The real robot's joint 2 is 0.1 deg off: the target of a command at joint 2's lower limit
    // needs joint 2 0.1 deg below it.
    let delta = 0.1f64.to_radians();
    let theta2 = nominal
        .layout()
        .iter()
        .position(|p| *p == ParamId::joint(ParamKind::Theta, 2))
        .unwrap();
    let mut x = nominal.params();
    x[theta2] += delta;
    let mut calibrated = nominal;
    calibrated.set_params(&x).unwrap();
    let mut q = JointVector::<6>::from([0.4, 0.0, -0.9, 0.6, 0.8, -0.3]);
    q[1] = limits[1][0];

    // Pose target, 6 joints: no freedom left, a clear error naming joint 2.
    let comp = Compensator::new(&nominal, &calibrated, TargetKind::Pose, opts).unwrap();
    let err = comp.compensate(&q).unwrap_err();
    match err {
        Error::TargetOutsideLimits {
            joint: 2,
            value,
            lower,
            ..
        } => {
            // The first step's (linearised) request: within second order of the exact need.
            assert!((value - (lower - delta)).abs() < 1e-4, "{err}");
        }
        other => panic!("expected TargetOutsideLimits on joint 2, got {other:?}"),
    }
    println!("pose target at the joint-2 limit: {err}");
    let fo = FirstOrder::new(&nominal, &x, TargetKind::Pose, opts).unwrap();
    assert!(matches!(
        fo.compensate(&q),
        Err(Error::TargetOutsideLimits { joint: 2, .. })
    ));

    // Position target: joint 2 is held at its limit and the other joints reach the target.
    let comp = Compensator::new(&nominal, &calibrated, TargetKind::Position, opts).unwrap();
    let c = comp.compensate(&q).unwrap();
    assert!(c.converged && c.at_limit[1], "{c:?}");
    assert_eq!(c.q[1], limits[1][0]);
    assert!(c
        .q
        .iter()
        .zip(&limits)
        .all(|(v, l)| *v >= l[0] && *v <= l[1]));
    assert!((calibrated.position(&c.q) - nominal.position(&q)).norm() < 1e-9);

    // A start outside the limits is bad input.
    let mut out = q;
    out[1] = limits[1][0] - 1e-3;
    let err = comp.compensate(&out).unwrap_err();
    assert!(
        matches!(err, Error::StartOutsideLimits { joint: 2, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("joint 2"));
    assert!(matches!(
        fo.compensate(&out),
        Err(Error::StartOutsideLimits { joint: 2, .. })
    ));
}

#[test]
fn bad_input_is_an_error() {
    let (nominal, calibrated) = zu18_pair(51, 1.0);
    let opts = CompensateOptions::default();
    let comp = Compensator::new(&nominal, &calibrated, TargetKind::Pose, opts).unwrap();
    let mut q = JointVector::<6>::from([0.4, 1.1, -0.9, 0.6, 0.8, -0.3]);
    q[3] = f64::NAN;
    assert_eq!(
        comp.compensate(&q),
        Err(Error::NonFiniteJointValue { joint: 4 })
    );
    q[3] = 0.6;
    let bad = Target::Position(Vector3::new(1.0, f64::INFINITY, 0.0));
    assert_eq!(
        compensate(&calibrated, &bad, &q, &opts),
        Err(Error::NonFiniteTarget)
    );
    let bad_opts = CompensateOptions {
        rotation_scale_mm: 0.0,
        ..opts
    };
    let err = Compensator::new(&nominal, &calibrated, TargetKind::Pose, bad_opts).unwrap_err();
    assert_eq!(
        err,
        Error::InvalidOption {
            option: "rotation_scale_mm",
            value: 0.0
        }
    );
    assert!(err.to_string().contains("rotation_scale_mm"));
    let mut x = nominal.params();
    x[5] = f64::NAN;
    assert!(matches!(
        FirstOrder::new(&nominal, &x, TargetKind::Pose, opts),
        Err(Error::NonFiniteParam { index: 5 })
    ));
}

#[test]
fn first_order_error_is_second_order() {
    let opts = CompensateOptions::default();
    println!(
        "scale  kind      first-order position error [mm]: max, 99 %, median; rotation max [rad]; Newton max [mm]"
    );
    for kind in [TargetKind::Position, TargetKind::Pose] {
        let mut previous: Option<(f64, f64)> = None;
        let nominal = MdhChain::<6, 32>::new(zu18()).unwrap();
        let (qs, _) = regular_configurations(&nominal, kind, 61, 1000);
        for scale in [0.01, 0.1, 0.3, 1.0, 3.0] {
            let (nominal, calibrated) = zu18_pair(62, scale);
            let fo = FirstOrder::new(&nominal, &calibrated.params(), kind, opts).unwrap();
            let comp = Compensator::new(&nominal, &calibrated, kind, opts).unwrap();
            let (mut errors, mut rot, mut newton) = (Vec::with_capacity(qs.len()), 0.0f64, 0.0f64);
            for q in &qs {
                let target = nominal.pose(q);
                let q1 = fo.compensate(q).unwrap().q;
                let reached = calibrated.pose(&q1);
                errors.push((reached.translation.vector - target.translation.vector).norm());
                if kind == TargetKind::Pose {
                    rot = rot.max(rotation_error(
                        reached.rotation.matrix(),
                        target.rotation.matrix(),
                    ));
                }
                let c = comp.compensate(q).unwrap();
                newton = newton.max((calibrated.position(&c.q) - target.translation.vector).norm());
            }
            errors.sort_by(f64::total_cmp);
            let worst = errors[errors.len() - 1];
            let median = errors[errors.len() / 2];
            let p99 = errors[errors.len() * 99 / 100];
            println!(
                "{scale:5}  {kind:8?}  {worst:10.2e}  {p99:10.2e}  {median:10.2e}  {rot:10.2e}  {newton:15.1e}"
            );
            if scale <= 1.0 {
                assert!(newton < 1e-9, "Newton at scale {scale}: {newton:e}");
            }
            // Second order: the median error grows as the square of the error size.
            if let Some((p_scale, p_median)) = previous {
                let ratio = median / p_median;
                let expected = (scale / p_scale).powi(2);
                assert!(
                    ratio > 0.5 * expected && ratio < 2.0 * expected,
                    "{kind:?} scale {scale}: ratio {ratio}, expected ~{expected}"
                );
            }
            previous = Some((scale, median));
            if scale == 1.0 {
                // At the error sizes: micrometres typically, far from exact.
                assert!(
                    median < 1e-2 && median > 1e-6,
                    "{kind:?}: median {median:e} mm"
                );
            }
        }
    }
}

#[test]
fn compensation_runs_on_a_small_stack() {
    let handle = std::thread::Builder::new()
        .stack_size(40 * 1024)
        .spawn(|| {
            let (nominal, calibrated) = zu18_pair(71, 1.0);
            let q = JointVector::<6>::from([0.4, 1.1, -0.9, 0.6, 0.8, -0.3]);
            let mut acc = 0.0;
            // With and without the power iteration for the reported sigma_min.
            for estimate_sigma_min in [false, true] {
                let opts = CompensateOptions {
                    estimate_sigma_min,
                    ..Default::default()
                };
                for kind in [TargetKind::Position, TargetKind::Pose] {
                    let comp = Compensator::new(&nominal, &calibrated, kind, opts).unwrap();
                    acc += comp.compensate(&q).unwrap().q[0];
                    let fo = FirstOrder::new(&nominal, &calibrated.params(), kind, opts).unwrap();
                    acc += fo.compensate(&q).unwrap().q[0];
                    let generic = Generic::new(calibrated, None);
                    let comp = Compensator::new(&nominal, &generic, kind, opts).unwrap();
                    acc += comp.compensate(&q).unwrap().q[0];
                }
            }
            acc
        })
        .unwrap();
    assert!(handle.join().unwrap().is_finite());
}

/// Tally of [`check_report`]: the worst relative error of the estimate, the range of bound /
/// SVD value over the lower-bound reports, and how many reports of each kind.
#[derive(Default)]
struct ReportTally {
    worst: f64,
    low: f64,
    high: f64,
    bounds: usize,
    estimates: usize,
}

/// Checks the default report `c` and the `estimate_sigma_min` report `e` of the same
/// Jacobian, whose smallest singular value by SVD is `exact`, for a task of `rows` rows.
fn check_report(
    c: &Conditioning,
    e: &Conditioning,
    exact: f64,
    rows: f64,
    threshold: f64,
    t: &mut ReportTally,
) {
    assert_eq!(e.sigma_min_kind, SigmaMinKind::Estimate);
    // The option changes only the report's sigma_min, never the damping.
    assert_eq!((c.manipulability, c.damping), (e.manipulability, e.damping));
    t.worst = t.worst.max((e.sigma_min - exact).abs() / exact.max(1e-3));
    match c.sigma_min_kind {
        SigmaMinKind::LowerBound => {
            t.bounds += 1;
            let b = c.sigma_min;
            assert!(b >= threshold && c.damping == 0.0, "{c:?}");
            // bound <= sigma <= sqrt(M) bound, up to rounding.
            assert!(b <= exact * (1.0 + 1e-9), "{b} > {exact}");
            assert!(exact <= b * rows.sqrt() * (1.0 + 1e-9), "{exact} vs {b}");
            t.low = t.low.min(b / exact);
            t.high = t.high.max(b / exact);
        }
        SigmaMinKind::Estimate => {
            t.estimates += 1;
            // Only where the bound is below the threshold: the same estimate.
            assert_eq!(c.sigma_min, e.sigma_min);
        }
        other => panic!("unexpected kind {other:?}"),
    }
    if exact < threshold {
        assert_eq!(c.sigma_min_kind, SigmaMinKind::Estimate);
    }
}

#[test]
fn reported_sigma_min_matches_svd() {
    // What `Conditioning::sigma_min` reports against nalgebra's SVD, at regular and
    // near-singular configurations (q5 small: the wrist), for Newton (one step: the calibrated
    // Jacobian at q) and first-order compensation (the nominal one at q): with
    // `estimate_sigma_min`, the power-iteration estimate everywhere; by default, the certified
    // lower bound where it clears the threshold, and the same estimate elsewhere.
    let (nominal, calibrated) = zu18_pair(81, 1.0);
    let opts = CompensateOptions::default();
    let one = CompensateOptions {
        max_iter: 1,
        ..opts
    };
    let estimated = CompensateOptions {
        estimate_sigma_min: true,
        ..one
    };
    let mut rng = Rng::seed_from_u64(82);
    let limits = nominal.joint_limits();
    let mut newton = ReportTally {
        low: f64::INFINITY,
        ..Default::default()
    };
    let mut first = ReportTally {
        low: f64::INFINITY,
        ..Default::default()
    };
    let threshold = opts.singular_threshold;
    for k in 0..300 {
        let mut q = random_q(&mut rng, &limits);
        if k % 3 == 0 {
            q[4] = rng.uniform(-0.02, 0.02);
        }
        for kind in [TargetKind::Position, TargetKind::Pose] {
            let rows = if kind == TargetKind::Pose { 6.0 } else { 3.0 };
            let target = Target::reached_by(&nominal, &q, kind);
            if let (Ok(c), Ok(e)) = (
                compensate(&calibrated, &target, &q, &one),
                compensate(&calibrated, &target, &q, &estimated),
            ) {
                let exact = sigma_min_svd(&calibrated.joint_jacobian(&q).1, kind);
                check_report(
                    &c.conditioning,
                    &e.conditioning,
                    exact,
                    rows,
                    threshold,
                    &mut newton,
                );
                // The same step either way.
                assert_eq!((c.q, c.max_damping), (e.q, e.max_damping));
            }
            let x = calibrated.params();
            let fo = FirstOrder::new(&nominal, &x, kind, one).unwrap();
            let fe = FirstOrder::new(&nominal, &x, kind, estimated).unwrap();
            if let (Ok(c), Ok(e)) = (fo.compensate(&q), fe.compensate(&q)) {
                let exact = sigma_min_svd(&nominal.joint_jacobian(&q).1, kind);
                check_report(
                    &c.conditioning,
                    &e.conditioning,
                    exact,
                    rows,
                    threshold,
                    &mut first,
                );
                assert_eq!(c.q, e.q);
            }
        }
    }
    for (name, t) in [("Newton", &newton), ("first-order", &first)] {
        println!(
            "{name}: sigma_min estimate vs SVD: worst relative error {:.1e}; default report: {} \
             lower bounds (bound / SVD value {:.3}..{:.3}), {} estimates",
            t.worst, t.bounds, t.low, t.high, t.estimates
        );
        // An estimate for the damping decision: a few per cent is what it needs.
        assert!(t.worst < 3e-2, "{name}: {:e}", t.worst);
        assert!(t.bounds > 0 && t.estimates > 0, "{name}");
    }
}
