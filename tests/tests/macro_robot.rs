//! The macro-generated robot type against calib's generic runtime path.

use crate::common::*;
use calib::rng::Rng;
use calib::{BetaPlacement, Kinematics, MdhChain, MdhModel};
use nalgebra::SMatrix;
use robots::JakaZu18Paper;

calib_macros::robot! {
    /// A 4-joint arm with a prismatic joint and Hayati's beta (the `with_prismatic` model of
    /// `common.rs`, written as a table).
    struct PrismaticArm;
    units: mm, deg;
    beta: hayati;
    table {
        type, a,   d,   alpha, theta, beta, range;
        R,    0,   300, 0,     0,     _,    -170..170;
        P,    50,  100, 90,    0,     _,    0..400;
        R,    200, 0,   -90,   10,    _,    -120..120;
        R,    250, 20,  0,     0,     0,    -150..150;
    }
    tool: 30, -10, 60, 5.729577951308232, -11.459155902616464, 17.188733853924695;
}

calib_macros::robot! {
    /// Eight joints (the `nine_joints` model of `common.rs` without its first joint): the
    /// largest count the expansion-time analysis has an instance for.
    struct EightJoints;
    units: mm, deg;
    table {
        type, a,   d,   alpha, theta, beta, range;
        R,    0,   0,   90,    0,     _,    -170..170;
        R,    400, 0,   0,     0,     0,    -170..170;
        R,    300, 50,  0,     0,     0,    -170..170;
        R,    0,   200, 90,    0,     _,    -170..170;
        R,    0,   150, -90,   0,     _,    -170..170;
        R,    0,   100, 90,    0,     _,    -170..170;
        P,    20,  50,  -90,   10,    _,    0..200;
        R,    0,   80,  90,    0,     _,    -170..170;
    }
    tool: 10, -20, 60, 5.729577951308232, 11.459155902616464, 17.188733853924695;
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

fn agree<const N: usize, const P: usize>(
    generated: &mut impl Kinematics<N, P>,
    generic: &mut MdhChain<N, P>,
    seed: u64,
) {
    let mut rng = Rng::seed_from_u64(seed);
    let mut worst: f64 = 0.0;
    for round in 0..2 {
        if round == 1 {
            let x = perturbed(generic, seed + 1, 1.0);
            generic.set_params(&x).unwrap();
            generated.set_params(&x).unwrap();
        }
        assert_eq!(generated.params(), generic.params());
        assert_eq!(generated.layout(), generic.layout());
        let limits = generic.joint_limits();
        for _ in 0..1000 {
            let q = random_q(&mut rng, &limits);
            let (p1, j1) = generated.position_jacobian(&q);
            let (p2, j2) = generic.position_jacobian(&q);
            let scale = p2.norm().max(1.0);
            for k in 0..3 {
                worst = worst.max(rel(p1[k], p2[k], scale));
                worst = worst.max(rel(generated.position(&q)[k], p2[k], scale));
            }
            let jscale = j2.abs().max().max(1.0);
            worst = worst.max((j1 - j2).abs().max() / jscale);
            let (g6_pose, g6) = generated.pose_jacobian(&q);
            let (_, r6) = generic.pose_jacobian(&q);
            worst = worst.max((g6 - r6).abs().max() / jscale);
            // The identification Jacobians written in place: the same to the bit.
            let mut j3 = SMatrix::<f64, 3, P>::from_element(f64::NAN);
            assert_eq!(generated.position_jacobian_into(&q, &mut j3), p1);
            assert_eq!(j3, j1);
            let mut j6 = SMatrix::<f64, 6, P>::from_element(f64::NAN);
            assert_eq!(generated.pose_jacobian_into(&q, &mut j6), g6_pose);
            assert_eq!(j6, g6);
            // The joint Jacobian, returned and written in place: the same to the bit.
            let (pose, jj) = generated.joint_jacobian(&q);
            let mut into = SMatrix::<f64, 6, N>::from_element(f64::NAN);
            assert_eq!(generated.joint_jacobian_into(&q, &mut into), pose);
            assert_eq!(into, jj);
            let (_, rj) = generic.joint_jacobian(&q);
            worst = worst.max((jj - rj).abs().max() / jscale);
        }
    }
    assert!(
        worst <= 1e-12,
        "generated and generic kernels differ by {worst:e} (relative)"
    );
}

#[test]
fn zu18_from_table_matches_generic_path() {
    let mut generated = JakaZu18Paper::new();
    let mut generic = MdhChain::<6, 32>::new(zu18()).unwrap();
    agree(&mut generated, &mut generic, 11);
}

#[test]
fn prismatic_hayati_arm_matches_generic_path() {
    let mut generated = PrismaticArm::new();
    let model = with_prismatic().with_beta_placement(BetaPlacement::Hayati);
    let mut generic = MdhChain::<4, 23>::new(model).unwrap();
    agree(&mut generated, &mut generic, 12);
}

#[test]
fn generated_constants() {
    assert_eq!(JakaZu18Paper::DOF, 6);
    assert_eq!(JakaZu18Paper::PARAM_COUNT, 32);
    let names: Vec<String> = zu18()
        .layout::<32>()
        .unwrap()
        .iter()
        .map(|i| i.to_string())
        .collect();
    assert_eq!(JakaZu18Paper::PARAM_NAMES.to_vec(), names);
    assert_eq!(
        JakaZu18Paper::NOMINAL.to_vec(),
        zu18()
            .to_params::<32>()
            .unwrap()
            .iter()
            .copied()
            .collect::<Vec<_>>()
    );
    assert_eq!(
        JakaZu18Paper::JOINT_LIMITS[1],
        [(-85f64).to_radians(), 265f64.to_radians()]
    );
    // `joint_names` in the table (JAKA's names); without it, `joint1`, `joint2`, ...
    assert_eq!(JakaZu18Paper::JOINT_NAMES[0], "joint_1");
    assert_eq!(
        PrismaticArm::JOINT_NAMES,
        ["joint1", "joint2", "joint3", "joint4"]
    );
    assert_eq!(
        PrismaticArm::MODEL.joints[1].kind,
        calib::JointKind::Prismatic
    );
    assert_eq!(PrismaticArm::MODEL.beta_placement, BetaPlacement::Hayati);
    // Bad parameter vectors are errors.
    let mut x = calib::ParamVector::<32>::from(JakaZu18Paper::NOMINAL);
    x[3] = f64::NAN;
    assert!(JakaZu18Paper::with_params(&x).is_err());
}

#[test]
fn compile_time_redundancy_equals_runtime_analysis() {
    use calib::redundancy::{analyze, RedundancyOptions};
    let runtime = analyze::<6, 32>(&zu18(), &RedundancyOptions::default()).unwrap();
    assert_eq!(JakaZu18Paper::RANK, runtime.rank);
    assert_eq!(JakaZu18Paper::RANK, 22);
    assert_eq!(JakaZu18Paper::IDENTIFIABLE, runtime.kept);
    let names: Vec<(String, String)> = runtime
        .redundant_params()
        .map(|(id, r)| (id.to_string(), r.reason.to_string()))
        .collect();
    let consts: Vec<(String, String)> = JakaZu18Paper::REDUNDANT
        .iter()
        .map(|(n, r)| (n.to_string(), r.to_string()))
        .collect();
    assert_eq!(consts, names);
    assert_eq!(JakaZu18Paper::CONDITION_NUMBER, runtime.condition_number);
    let mut paper: Vec<&str> = vec![
        "rx_t", "ry_t", "rz_t", "z_t", "d3", "d4", "alpha5", "a5", "theta5", "theta6",
    ];
    let mut got: Vec<&str> = JakaZu18Paper::REDUNDANT.iter().map(|(n, _)| *n).collect();
    paper.sort_unstable();
    got.sort_unstable();
    assert_eq!(got, paper);

    // The reduced Jacobian is the identifiable columns of the full one.
    let robot = JakaZu18Paper::new();
    let q = calib::JointVector::<6>::from([0.3, 1.1, -0.5, 0.9, 0.7, -1.3]);
    let (p, full) = robot.position_jacobian(&q);
    let (p2, reduced) = robot.identifiable_jacobian(&q);
    assert_eq!(p, p2);
    for (c, &k) in JakaZu18Paper::IDENTIFIABLE_INDICES.iter().enumerate() {
        assert_eq!(reduced.column(c), full.column(k));
    }

    let hayati = analyze::<4, 23>(
        &with_prismatic().with_beta_placement(BetaPlacement::Hayati),
        &RedundancyOptions::default(),
    )
    .unwrap();
    assert_eq!(PrismaticArm::RANK, hayati.rank);
    assert_eq!(PrismaticArm::IDENTIFIABLE, hayati.kept);

    // Eight joints: the exact type (40 parameters) and the run-time instance agree.
    let mut model = nine_joints();
    model.joints.rotate_left(1);
    let eight = MdhModel::new(
        core::array::from_fn::<_, 8, _>(|i| model.joints[i]),
        model.tool,
    );
    let runtime =
        analyze::<8, { calib::dims::capacity(8) }>(&eight, &RedundancyOptions::default()).unwrap();
    assert_eq!(EightJoints::PARAM_COUNT, 40);
    assert_eq!(EightJoints::RANK, runtime.rank);
    assert_eq!(EightJoints::IDENTIFIABLE[..], runtime.kept[..40]);
    let mut generated = EightJoints::new();
    let mut generic = MdhChain::<8, 40>::new(eight).unwrap();
    agree(&mut generated, &mut generic, 808);
}

#[test]
fn zu18_from_urdf_matches_generic_path_and_table() {
    use robots::JakaZu18PaperUrdf;
    // Same structure and parameter layout as the Table 2 type.
    assert_eq!(JakaZu18PaperUrdf::PARAM_NAMES, JakaZu18Paper::PARAM_NAMES);
    assert_eq!(JakaZu18PaperUrdf::RANK, 22);
    assert_eq!(JakaZu18PaperUrdf::JOINT_NAMES, JakaZu18Paper::JOINT_NAMES);
    for (a, b) in JakaZu18PaperUrdf::NOMINAL
        .iter()
        .zip(JakaZu18Paper::NOMINAL)
    {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    let mut generated = JakaZu18PaperUrdf::new();
    let mut generic = MdhChain::<6, 32>::new(JakaZu18PaperUrdf::MODEL).unwrap();
    agree(&mut generated, &mut generic, 13);
    // And the URDF robot reaches the Table 2 robot's positions.
    let table = JakaZu18Paper::new();
    let urdf = JakaZu18PaperUrdf::new();
    let mut rng = Rng::seed_from_u64(14);
    let limits = table.joint_limits();
    for _ in 0..1000 {
        let q = random_q(&mut rng, &limits);
        assert!((table.position(&q) - urdf.position(&q)).norm() < 1e-9);
    }
}

// Each unit plausibility check of `robot!`, turned off by its `allow:` name: the numbers are
// kept as written (the failing cases are `tests/ui/length_in_mm_under_m.rs`,
// `radians_under_deg.rs`, `degree_limits_under_rad.rs` and `urdf_lengths_in_mm.rs`).

calib_macros::robot! {
    /// A 25 m gantry-like reach, meant.
    struct LongArm;
    units: m, deg;
    allow: long_lengths;
    table {
        a,  d,   alpha, theta, range;
        0,  0.5, 0,     0,     -170..170;
        25, 0,   90,    0,     -170..170;
    }
    tool: 0, 0, 21, 0, 0, 0;
}

calib_macros::robot! {
    /// An axis tilted by 1.5708 deg, meant.
    struct SmallTilt;
    units: mm, deg;
    allow: radian_like_angles;
    table {
        a,   d,   alpha,  theta, range;
        0,   300, 0,      0,     -170..170;
        200, 0,   1.5708, 0,     -170..170;
    }
}

calib_macros::robot! {
    /// A multi-turn joint of +-20 rad, meant.
    struct MultiTurn;
    units: mm, rad;
    allow: degree_like_limits;
    table {
        a,   d,   alpha,              theta, range;
        0,   300, 0,                  0,     -20..20;
        200, 0,   1.5707963267948966, 0,     -2..2;
    }
}

calib_macros::robot! {
    /// A URDF written in millimetres, meant as metres (the path is relative to this crate).
    struct MillimetreUrdf;
    urdf: "fixtures/arm_in_millimetres.urdf";
    allow: long_lengths;
}

#[test]
fn allow_keeps_implausible_numbers_as_written() {
    assert_eq!(LongArm::MODEL.joints[1].a, 25_000.0);
    assert_eq!(LongArm::MODEL.tool.xyz[2], 21_000.0);
    #[allow(clippy::approx_constant)] // 1.5708 deg, as written
    let written = 1.5708_f64;
    assert_eq!(SmallTilt::MODEL.joints[1].alpha, written.to_radians());
    assert_eq!(MultiTurn::JOINT_LIMITS[0], [-20.0, 20.0]);
    assert_eq!(MillimetreUrdf::MODEL.joints[0].d, 142_650.0);
    assert_eq!(MillimetreUrdf::MODEL.joints[1].a, 510_000.0);
}
