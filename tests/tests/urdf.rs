//! URDF import: the converted MDH chain against the URDF's own joint chain.
//!
//! The vendor files are read at run time from `../shared/urdf/` (relative to the workspace
//! root); without it those tests print "skipped: ../shared not found" and return. The synthetic
//! chains and the bad-input tests need no file.

use crate::common::{shared_urdf, UrdfFk};
use calib::rng::Rng;
use calib::urdf::{UrdfChain, UrdfErrorKind, UrdfOptions};
use calib::{BetaPlacement, JointKind, JointVector, Kinematics, MdhChain};
use core::fmt::Write as _;
use nalgebra::{Matrix3, Vector3};

/// Vendor files and the tip link each test uses (`None`: the default tip).
const FILES: &[(&str, Option<&str>, usize)] = &[
    ("jaka_zu3.urdf", None, 6),
    ("jaka_zu5.urdf", None, 6),
    ("jaka_zu7.urdf", None, 6),
    ("jaka_zu12.urdf", None, 6),
    ("jaka_zu18.urdf", None, 6),
    ("jaka_zu20.urdf", None, 6),
    ("jaka_zu30.urdf", None, 6),
    ("ur5e.urdf", Some("tool0"), 6),
    ("ur10.urdf", Some("tool0"), 6),
    ("franka_panda.urdf", Some("panda_hand"), 7),
    ("kuka_iiwa14.urdf", Some("iiwa_link_ee"), 7),
    (
        "kinova_jaco2_j2n6s300.urdf",
        Some("j2n6s300_end_effector"),
        6,
    ),
    ("kinova_gen3_7dof.urdf", None, 7),
];

fn sample_q<const N: usize>(rng: &mut Rng, limits: &[[f64; 2]; N]) -> JointVector<N> {
    JointVector::<N>::from_fn(|i, _| {
        let [lo, hi] = limits[i];
        let lo = if lo.is_finite() {
            lo
        } else {
            -core::f64::consts::PI
        };
        let hi = if hi.is_finite() {
            hi
        } else {
            core::f64::consts::PI
        };
        rng.uniform(lo, hi)
    })
}

/// Largest position (mm) and orientation (rad) error of the converted chain against the URDF FK
/// over `count` seeded configurations, through calib's real `MdhChain` kernels.
fn max_errors<const N: usize, const P: usize>(
    chain: &UrdfChain,
    fk: &UrdfFk,
    seed: u64,
    count: usize,
) -> Option<(f64, f64)> {
    let kin = chain.to_chain::<N, P>().expect("converted model builds");
    let limits = kin.joint_limits();
    let mut rng = Rng::seed_from_u64(seed);
    let (mut pos, mut rot) = (0.0f64, 0.0f64);
    for _ in 0..count {
        let q = sample_q(&mut rng, &limits);
        let t = fk.pose(q.as_slice());
        let p_ref = Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
        pos = pos.max((kin.position(&q) - p_ref).norm());
        let (p_jac, _) = kin.position_jacobian(&q);
        pos = pos.max((p_jac - p_ref).norm());
        let pose = kin.pose(&q);
        pos = pos.max((pose.translation.vector - p_ref).norm());
        let r_ref: Matrix3<f64> = t.fixed_view::<3, 3>(0, 0).into_owned();
        // Entry-wise difference of the rotation matrices (~ the rotation angle, and unlike
        // `Rotation3::angle` not flattened to 0 below 1e-8 rad by `acos`).
        rot = rot.max((pose.rotation.matrix() - r_ref).abs().max());
    }
    Some((pos, rot))
}

fn errors(chain: &UrdfChain, fk: &UrdfFk, seed: u64, count: usize) -> (f64, f64) {
    try_errors(chain, fk, seed, count).unwrap_or_else(|| {
        panic!(
            "no instance for {} joints ({} parameters)",
            chain.dof(),
            chain.param_count()
        )
    })
}

/// `max_errors` in the run-time instance of the chain's joint count, through calib's one
/// dispatch; `None` when there is no instance for it.
fn try_errors(chain: &UrdfChain, fk: &UrdfFk, seed: u64, count: usize) -> Option<(f64, f64)> {
    calib::with_joints!(chain.dof(), max_errors(chain, fk, seed, count), None)
}

fn load(
    dir: &std::path::Path,
    file: &str,
    tip: Option<&str>,
    placement: BetaPlacement,
) -> UrdfChain {
    let opts = UrdfOptions {
        tip_link: tip.map(str::to_owned),
        beta_placement: placement,
        ..UrdfOptions::default()
    };
    UrdfChain::from_file(dir.join(file), &opts).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn vendor_files_convert_exactly() {
    let Some(dir) = shared_urdf() else { return };
    let mut report = String::new();
    for (k, &(file, tip, dof)) in FILES.iter().enumerate() {
        let robot = urdf_rs::read_file(dir.join(file)).unwrap();
        for placement in [BetaPlacement::Hayati, BetaPlacement::Paper] {
            let chain = load(&dir, file, tip, placement);
            assert_eq!(chain.dof(), dof, "{file}");
            assert_eq!(chain.joint_names.len(), dof);
            let fk = UrdfFk::new(&robot, &chain.base_link, &chain.tip_link);
            let (pos, rot) = errors(&chain, &fk, 1000 + k as u64, 1000);
            writeln!(
                report,
                "{file:<28} {placement:?}: N = {dof}, P = {}, base = {}, max |dp| = {pos:.2e} mm, max rot = {rot:.2e} rad",
                chain.param_count(),
                chain.base.is_some()
            )
            .unwrap();
            assert!(
                pos <= 1e-9,
                "{file} {placement:?}: position error {pos:e} mm"
            );
            assert!(
                rot <= 1e-12,
                "{file} {placement:?}: orientation error {rot:e} rad"
            );
        }
    }
    println!("{report}");
}

#[test]
fn vendor_files_keep_names_limits_and_structure() {
    let Some(dir) = shared_urdf() else { return };
    // JAKA ZU12: continuous joints with limits keep them; Gen3: continuous without bounds.
    let zu12 = load(&dir, "jaka_zu12.urdf", None, BetaPlacement::Hayati);
    assert_eq!(zu12.base_link, "world");
    assert_eq!(zu12.tip_link, "Link_6");
    assert_eq!(zu12.joints[1].limits, [-1.48, 4.62]);
    assert!(zu12
        .notes
        .iter()
        .any(|n| n.contains("continuous joint `joint_1`")));
    let gen3 = load(&dir, "kinova_gen3_7dof.urdf", None, BetaPlacement::Hayati);
    assert_eq!(gen3.tip_link, "end_effector_link");
    assert_eq!(gen3.joints[0].limits, [f64::NEG_INFINITY, f64::INFINITY]);
    assert_eq!(gen3.joints[1].limits, [-2.24, 2.24]);
    assert_eq!(gen3.joint_index("joint_5"), Some(4));
    // ZU20: the 4.41 mm / -0.28 mm offset of joint_1 needs a base transform.
    let zu20 = load(&dir, "jaka_zu20.urdf", None, BetaPlacement::Hayati);
    let base = zu20.base.expect("ZU20 needs a base transform");
    assert!((base.xyz[0] - 9.4104).abs() < 1e-9 && (base.xyz[1] + 0.27834).abs() < 1e-9);
    assert_eq!(zu20.param_count(), 38);
    // ZU18: MDH expresses everything, betas on the parallel joints 3 and 4, as in Table 2.
    let zu18 = load(&dir, "jaka_zu18.urdf", None, BetaPlacement::Paper);
    assert!(zu18.base.is_none());
    assert_eq!(zu18.param_count(), 32);
    let betas: Vec<bool> = zu18.joints.iter().map(|j| j.beta.is_some()).collect();
    assert_eq!(betas, [false, false, true, true, false, false]);
    // UR: three parallel axes with betas; frame 0 keeps the URDF base_link axes (UR's
    // base_link_inertia is turned by 180 deg about z), so a2 and a3 come out positive here and the
    // tool holds rz = 180 deg.
    let ur5e = load(&dir, "ur5e.urdf", Some("tool0"), BetaPlacement::Hayati);
    assert!(
        (ur5e.joints[2].a - 425.0).abs() < 1e-9,
        "{}",
        ur5e.joints[2].a
    );
    assert!((ur5e.joints[3].a - 392.2).abs() < 1e-9);
    assert!((ur5e.joints[0].d - 162.5).abs() < 1e-9);
    assert!(ur5e.base.is_none() && ur5e.param_count() == 32);
    // Panda: the finger joints branch off the chain, one of them a mimic.
    let panda = load(
        &dir,
        "franka_panda.urdf",
        Some("panda_hand"),
        BetaPlacement::Hayati,
    );
    assert!(panda
        .notes
        .iter()
        .any(|n| n.contains("panda_finger_joint2") && n.contains("mimic")));
    assert!(panda.joints.iter().all(|j| j.kind == JointKind::Revolute));
    // A finger as tip: the prismatic joint comes across in mm; the mimic one is held at 0.
    let left = load(
        &dir,
        "franka_panda.urdf",
        Some("panda_leftfinger"),
        BetaPlacement::Hayati,
    );
    assert_eq!(left.dof(), 8);
    assert_eq!(left.joints[7].kind, JointKind::Prismatic);
    assert_eq!(left.joints[7].limits, [0.0, 40.0]);
    assert_eq!(left.joint_names[7], "panda_finger_joint1");
    let right = load(
        &dir,
        "franka_panda.urdf",
        Some("panda_rightfinger"),
        BetaPlacement::Hayati,
    );
    assert_eq!(right.dof(), 7);
    assert!(right
        .notes
        .iter()
        .any(|n| n.contains("panda_finger_joint2") && n.contains("held at 0")));
    // Jaco2: joints 2 and 3 are parallel up to the file's rounding of pi.
    let jaco = load(
        &dir,
        "kinova_jaco2_j2n6s300.urdf",
        Some("j2n6s300_end_effector"),
        BetaPlacement::Hayati,
    );
    assert!(jaco.joints[2].beta.is_some());
    // The wrong joint count is a clear error.
    let e = zu18.to_model::<7>().unwrap_err();
    assert!(matches!(
        e.kind(),
        UrdfErrorKind::WrongDof {
            expected: 7,
            found: 6
        }
    ));
}

#[test]
fn default_tip_is_ambiguous_on_trees() {
    let Some(dir) = shared_urdf() else { return };
    for (file, leaves) in [
        ("ur5e.urdf", &["tool0", "ft_frame"][..]),
        (
            "franka_panda.urdf",
            &["panda_leftfinger", "panda_rightfinger"][..],
        ),
        (
            "kuka_iiwa14.urdf",
            &["iiwa_link_ee_kuka", "iiwa_link_ee"][..],
        ),
    ] {
        let e = UrdfChain::from_file(dir.join(file), &UrdfOptions::default()).unwrap_err();
        let msg = e.to_string();
        match e.kind() {
            UrdfErrorKind::AmbiguousTip { candidates, .. } => {
                for l in leaves {
                    assert!(candidates.iter().any(|(c, _)| c == l), "{file}: {msg}");
                }
            }
            other => panic!("{file}: {other:?}"),
        }
        assert!(msg.contains(file), "{msg}");
    }
}

/// The ZU18 URDF and the paper's Table 2 give the same flange, although they split the offset
/// of the three parallel axes differently (URDF d2 = 0, d4 = -154; paper d2 = -181.65,
/// d4 = 27.65). Both flanges are frame 6 (the URDF's `Link_6`; the paper's frame 6, d6 =
/// 103.5 mm), so the paper model is used with its tool z = 15 mm set to 0. The URDF writes
/// pi/2 as 1.5708 (3.7e-6 rad off), which moves its flange by a few micrometres: that is the
/// only difference, shown by moving the converted model's d2/d4 split to the paper's
/// (positions unchanged to 1e-9 mm) and comparing the parameters with Table 2.
#[test]
fn zu18_urdf_matches_paper_table_2() {
    let Some(dir) = shared_urdf() else { return };
    let urdf = load(&dir, "jaka_zu18.urdf", None, BetaPlacement::Paper);
    let urdf_model = urdf.to_model::<6>().unwrap();
    let mut paper = robots::jaka_zu18_paper();
    paper.tool.xyz = [0.0; 3];
    // Same layout: 32 parameters, beta on joints 3 and 4, no base.
    let a = MdhChain::<6, 32>::new(urdf_model).unwrap();
    let b = MdhChain::<6, 32>::new(paper).unwrap();
    assert_eq!(a.layout(), b.layout());
    // The converted model with the paper's d2/d4 split.
    let mut resplit = urdf_model;
    let shift = paper.joints[1].d - resplit.joints[1].d;
    resplit.joints[1].d += shift;
    resplit.joints[3].d -= shift;
    let c = MdhChain::<6, 32>::new(resplit).unwrap();
    let limits = b.joint_limits();
    let mut rng = Rng::seed_from_u64(18);
    let (mut flange, mut split, mut rot) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..1000 {
        let q = sample_q(&mut rng, &limits);
        flange = flange.max((a.position(&q) - b.position(&q)).norm());
        split = split.max((a.position(&q) - c.position(&q)).norm());
        let (pa, pb) = (a.pose(&q), b.pose(&q));
        rot = rot.max((pa.rotation.matrix() - pb.rotation.matrix()).abs().max());
    }
    // Parameters of the re-split model against Table 2: lengths within 1e-3 mm, angles within
    // the 1.5708 rounding.
    let (mut dl, mut da) = (0.0f64, 0.0f64);
    for (id, (x, y)) in a
        .layout()
        .iter()
        .zip(c.params().iter().zip(b.params().iter()))
    {
        if id.kind.is_angle() {
            da = da.max((x - y).abs());
        } else {
            dl = dl.max((x - y).abs());
        }
    }
    println!(
        "ZU18 URDF vs Table 2 (flange, tool z = 0): max distance {flange:.3e} mm, orientation {rot:.1e}; URDF d2/d4 re-split to the paper's: FK change {split:.1e} mm, parameters then within {dl:.1e} mm and {da:.1e} rad of Table 2"
    );
    assert!(flange < 0.005, "{flange}");
    assert!(rot < 2e-5, "{rot}");
    assert!(split < 1e-9, "{split}");
    assert!(dl < 1e-3 && da < 4e-6, "{dl} {da}");
    assert!((urdf_model.joints[1].d - paper.joints[1].d).abs() > 100.0);
}

/// The project's own URDF of Table 2 (robots/urdf/, written from the table) converts back to
/// the table itself: same layout, same values (the d2/d4 split of the file is kept), same FK.
#[test]
fn paper_table_urdf_round_trips() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../robots/urdf/jaka_zu18_paper.urdf"
    );
    let opts = UrdfOptions::default().with_beta_placement(BetaPlacement::Paper);
    let chain = UrdfChain::from_file(path, &opts).unwrap();
    assert_eq!(chain.tip_link, "tool");
    assert_eq!(
        chain.joint_names,
        ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"]
    );
    let converted = MdhChain::<6, 32>::new(chain.to_model::<6>().unwrap()).unwrap();
    let paper = MdhChain::<6, 32>::new(robots::jaka_zu18_paper()).unwrap();
    assert_eq!(converted.layout(), paper.layout());
    let dx = (converted.params() - paper.params()).abs().max();
    let dl = converted
        .joint_limits()
        .iter()
        .zip(paper.joint_limits().iter())
        .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
        .fold(0.0, f64::max);
    let mut rng = Rng::seed_from_u64(21);
    let mut dp = 0.0f64;
    for _ in 0..1000 {
        let q = sample_q(&mut rng, &paper.joint_limits());
        dp = dp.max((converted.position(&q) - paper.position(&q)).norm());
    }
    println!("Table 2 URDF round trip: parameters within {dx:.1e}, limits {dl:.1e} rad, positions {dp:.1e} mm");
    assert!(
        dx < 1e-12 && dl < 1e-14 && dp < 1e-9,
        "{dx:e} {dl:e} {dp:e}"
    );
}

// ---------------------------------------------------------------------------------------------
// Synthetic chains: axes off z, arbitrary rpy, prismatic joints, (anti)parallel, coincident and
// intersecting axes, fixed joints in between.

fn fmt3(v: [f64; 3]) -> String {
    format!("{:e} {:e} {:e}", v[0], v[1], v[2])
}

/// A seeded random serial chain as URDF text, with its number of movable joints.
fn random_urdf(rng: &mut Rng, n: usize) -> String {
    let mut s = String::from("<robot name=\"random\">\n  <link name=\"l0\"/>\n");
    let mut axis = [0.0, 0.0, 1.0];
    let mut link = 0;
    let mut movable = 0;
    while movable < n {
        let kind = rng.below(10);
        let fixed = kind == 0;
        // Geometry relative to the previous joint frame.
        let (xyz, rpy, new_axis) = match rng.below(6) {
            // parallel: same axis, no rotation, offset anywhere
            0 => (
                [
                    rng.uniform(-0.5, 0.5),
                    rng.uniform(-0.5, 0.5),
                    rng.uniform(-0.2, 0.2),
                ],
                [0.0; 3],
                axis,
            ),
            // anti-parallel
            1 => (
                [rng.uniform(-0.5, 0.5), 0.0, rng.uniform(-0.2, 0.2)],
                [0.0; 3],
                [-axis[0], -axis[1], -axis[2]],
            ),
            // coincident: offset along the axis only
            2 => {
                let t = rng.uniform(-0.3, 0.3);
                ([axis[0] * t, axis[1] * t, axis[2] * t], [0.0; 3], axis)
            }
            // intersecting, axis along a coordinate axis
            3 => {
                let mut a = [0.0; 3];
                a[rng.below(3) as usize] = if rng.below(2) == 0 { 1.0 } else { -1.0 };
                (
                    [0.0; 3],
                    [
                        rng.uniform(-3.0, 3.0),
                        rng.uniform(-1.5, 1.5),
                        rng.uniform(-3.0, 3.0),
                    ],
                    a,
                )
            }
            // anything, unnormalised axis
            _ => (
                [
                    rng.uniform(-0.5, 0.5),
                    rng.uniform(-0.5, 0.5),
                    rng.uniform(-0.5, 0.5),
                ],
                [
                    rng.uniform(-3.0, 3.0),
                    rng.uniform(-1.5, 1.5),
                    rng.uniform(-3.0, 3.0),
                ],
                [
                    rng.uniform(-2.0, 2.0),
                    rng.uniform(-2.0, 2.0),
                    rng.uniform(-2.0, 2.0),
                ],
            ),
        };
        link += 1;
        let (jtype, limit) = if fixed {
            ("fixed", String::new())
        } else {
            movable += 1;
            match kind {
                1 | 2 => (
                    "prismatic",
                    "<limit lower=\"-0.2\" upper=\"0.3\" effort=\"1\" velocity=\"1\"/>".to_owned(),
                ),
                3 => ("continuous", String::new()),
                _ => (
                    "revolute",
                    "<limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/>".to_owned(),
                ),
            }
        };
        write!(
            s,
            "  <link name=\"l{link}\"/>\n  <joint name=\"j{link}\" type=\"{jtype}\">\n    <parent link=\"l{}\"/><child link=\"l{link}\"/>\n    <origin xyz=\"{}\" rpy=\"{}\"/>\n    <axis xyz=\"{}\"/>{limit}\n  </joint>\n",
            link - 1,
            fmt3(xyz),
            fmt3(rpy),
            fmt3(new_axis)
        )
        .unwrap();
        if !fixed {
            axis = new_axis;
        }
    }
    // A tool link with an arbitrary offset.
    write!(
        s,
        "  <link name=\"tool\"/>\n  <joint name=\"tool_joint\" type=\"fixed\">\n    <parent link=\"l{link}\"/><child link=\"tool\"/>\n    <origin xyz=\"{}\" rpy=\"{}\"/>\n  </joint>\n</robot>\n",
        fmt3([rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(0.0, 0.3)]),
        fmt3([rng.uniform(-3.0, 3.0), rng.uniform(-1.5, 1.5), rng.uniform(-3.0, 3.0)])
    )
    .unwrap();
    s
}

#[test]
fn random_chains_convert_exactly() {
    let mut rng = Rng::seed_from_u64(7);
    let mut worst = (0.0f64, 0.0f64);
    let mut with_base = 0;
    let mut betas = 0;
    for case in 0..300 {
        let n = 1 + rng.below(7) as usize;
        let text = random_urdf(&mut rng, n);
        let robot = urdf_rs::read_from_string(&text).unwrap();
        for placement in [BetaPlacement::Hayati, BetaPlacement::Paper] {
            let opts = UrdfOptions {
                beta_placement: placement,
                ..UrdfOptions::default()
            };
            let chain =
                UrdfChain::from_urdf_str(&text, &opts).unwrap_or_else(|e| panic!("{e}\n{text}"));
            assert_eq!(chain.dof(), n);
            assert_eq!(chain.tip_link, "tool");
            with_base += usize::from(chain.base.is_some());
            betas += chain.joints.iter().filter(|j| j.beta.is_some()).count();
            let fk = UrdfFk::new(&robot, &chain.base_link, &chain.tip_link);
            let (pos, rot) = errors(&chain, &fk, case, 200);
            assert!(pos <= 1e-9, "case {case} {placement:?}: {pos:e} mm\n{text}");
            assert!(
                rot <= 1e-12,
                "case {case} {placement:?}: {rot:e} rad\n{text}"
            );
            worst = (worst.0.max(pos), worst.1.max(rot));
        }
    }
    println!(
        "300 random chains x 2 placements x 200 configurations: max |dp| = {:.2e} mm, max rot = {:.2e} rad ({with_base} with a base, {betas} betas)",
        worst.0, worst.1
    );
    assert!(with_base > 0 && betas > 0);
}

/// A residual tilt of a parallel pair: exact with Hayati (nominal beta), dropped with Paper
/// when tiny, refused with Paper when larger.
#[test]
fn tilted_parallel_pair() {
    let urdf = |tilt: f64| {
        format!(
            r#"<robot name="tilt">
  <link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="c"/><child link="d"/>
    <origin xyz="0.5 0.01 0.1" rpy="{tilt:e} 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"#
        )
    };
    let paper = UrdfOptions {
        beta_placement: BetaPlacement::Paper,
        ..UrdfOptions::default()
    };
    let text = urdf(1e-5);
    let robot = urdf_rs::read_from_string(&text).unwrap();
    let hayati = UrdfChain::from_urdf_str(&text, &UrdfOptions::default()).unwrap();
    let (alpha, beta) = (hayati.joints[2].alpha, hayati.joints[2].beta.unwrap());
    // The 1e-5 rad tilt about x of the file splits into alpha and beta (x_2 points at axis 3,
    // 0.5 mm x and 0.01 mm y away in the frame of `c`).
    assert!(
        (alpha.hypot(beta) - 1e-5).abs() < 1e-12,
        "{alpha:e} {beta:e}"
    );
    assert!(beta.abs() > 1e-8);
    let fk = UrdfFk::new(&robot, "a", "d");
    let (pos, rot) = errors(&hayati, &fk, 3, 1000);
    assert!(pos <= 1e-9 && rot <= 1e-12, "{pos:e} {rot:e}");
    let e = UrdfChain::from_urdf_str(&text, &paper).unwrap_err();
    assert!(matches!(e.kind(), UrdfErrorKind::PaperTilt { .. }), "{e}");
    assert!(
        e.to_string().contains("j2") && e.to_string().contains("j3"),
        "{e}"
    );
    let tiny = UrdfChain::from_urdf_str(&urdf(1e-13), &paper).unwrap();
    assert!(
        tiny.notes.iter().any(|n| n.contains("dropped")),
        "{:?}",
        tiny.notes
    );
    // With no parallel tolerance, a pair too close to parallel for a common normal is an error
    // that says what to raise (it was an overflow, or a residual "internal error", before);
    // from COMMON_NORMAL_TILT_MIN on the common normal converts exactly.
    let strict = UrdfOptions {
        parallel_tolerance: 0.0,
        ..UrdfOptions::default()
    };
    for tilt in [1e-15, 1e-9, 1e-7, 3e-6, 5e-5] {
        let e = err_of(&urdf(tilt), &strict);
        assert!(
            matches!(e.kind(), UrdfErrorKind::NearlyParallel { .. }),
            "{tilt:e}: {e}"
        );
        assert!(
            e.to_string().contains("`j2` and `j3`")
                && e.to_string()
                    .contains("raise UrdfOptions::parallel_tolerance"),
            "{e}"
        );
    }
    let text = urdf(calib::urdf::COMMON_NORMAL_TILT_MIN);
    let normal = UrdfChain::from_urdf_str(&text, &strict).unwrap();
    assert!(normal.joints[2].beta.is_none());
    let fk = UrdfFk::new(&urdf_rs::read_from_string(&text).unwrap(), "a", "d");
    let (pos, rot) = errors(&normal, &fk, 4, 200);
    // Measured: 2.7e-8 mm (4e-10 mm at 1e-3 rad, 8e-7 mm at 1e-5 rad).
    assert!(pos <= 1e-7 && rot <= 1e-12, "{pos:e} {rot:e}");
}

// ---------------------------------------------------------------------------------------------
// Bad input: a clear error naming the joint or link, never a panic.

const SMALL: &str = r#"<?xml version="1.0"?>
<robot name="small">
  <link name="world"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <joint name="base_fixed" type="fixed"><parent link="world"/><child link="l1"/></joint>
  <joint name="shoulder" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.3 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
</robot>"#;

fn err_of(text: &str, opts: &UrdfOptions) -> calib::urdf::UrdfError {
    match UrdfChain::from_urdf_str(text, opts) {
        Ok(c) => panic!("expected an error, got a chain with {} joints", c.dof()),
        Err(e) => e,
    }
}

#[test]
fn bad_input_gives_clear_errors() {
    let opts = UrdfOptions::default();
    let small = UrdfChain::from_urdf_str(SMALL, &opts).unwrap();
    assert_eq!(small.dof(), 2);
    // Quirks that change nothing: CRLF, a byte-order mark, no XML declaration, double spaces.
    let quirky = format!(
        "\u{feff}{}",
        SMALL
            .replace("<?xml version=\"1.0\"?>\n", "")
            .replace("0.3 0 0", "0.3  0   0")
            .replace('\n', "\r\n")
    );
    assert_eq!(UrdfChain::from_urdf_str(&quirky, &opts).unwrap(), small);

    let e = UrdfChain::from_file("no/such/file.urdf", &opts).unwrap_err();
    assert!(matches!(e.kind(), UrdfErrorKind::Io { .. }));
    assert!(e.to_string().contains("no/such/file.urdf"), "{e}");

    let e = err_of("this is not XML <<", &opts);
    assert!(matches!(e.kind(), UrdfErrorKind::Parse { .. }), "{e}");
    let e = err_of("", &opts);
    assert!(matches!(e.kind(), UrdfErrorKind::Parse { .. }), "{e}");

    for (role, opts) in [
        ("base", UrdfOptions::default().with_base_link("nope")),
        ("tip", UrdfOptions::default().with_tip_link("nope")),
    ] {
        let e = err_of(SMALL, &opts);
        let msg = e.to_string();
        assert!(
            matches!(e.kind(), UrdfErrorKind::UnknownLink { .. }),
            "{msg}"
        );
        assert!(
            msg.contains(role) && msg.contains("`nope`") && msg.contains("l2, l3"),
            "{msg}"
        );
    }

    let e = err_of(
        SMALL,
        &UrdfOptions {
            base_link: Some("l3".into()),
            tip_link: Some("l1".into()),
            ..UrdfOptions::default()
        },
    );
    assert!(matches!(e.kind(), UrdfErrorKind::NotBelow { .. }), "{e}");

    let floating = SMALL.replace("type=\"fixed\"", "type=\"floating\"");
    let e = err_of(&floating, &opts);
    assert!(
        matches!(e.kind(), UrdfErrorKind::UnsupportedJoint { joint, .. } if joint == "base_fixed"),
        "{e}"
    );
    assert!(e.to_string().contains("floating"));
    let planar = SMALL.replace(
        "name=\"elbow\" type=\"revolute\"",
        "name=\"elbow\" type=\"planar\"",
    );
    let e = err_of(&planar, &opts);
    assert!(
        matches!(e.kind(), UrdfErrorKind::UnsupportedJoint { joint, .. } if joint == "elbow"),
        "{e}"
    );

    let zero_axis = SMALL.replacen("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>", 1);
    let e = err_of(&zero_axis, &opts);
    assert!(
        matches!(e.kind(), UrdfErrorKind::ZeroAxis { joint } if joint == "shoulder"),
        "{e}"
    );

    let nan_origin = SMALL.replace("xyz=\"0.3 0 0\"", "xyz=\"0.3 NaN 0\"");
    let e = err_of(&nan_origin, &opts);
    assert!(
        matches!(e.kind(), UrdfErrorKind::NonFinite { joint, field: "origin xyz" } if joint == "elbow"),
        "{e}"
    );
    let inf_rpy = SMALL.replace("rpy=\"1.5707963267948966 0 0\"", "rpy=\"inf 0 0\"");
    let e = err_of(&inf_rpy, &opts);
    assert!(
        matches!(
            e.kind(),
            UrdfErrorKind::NonFinite {
                field: "origin rpy",
                ..
            }
        ),
        "{e}"
    );
    let nan_axis = SMALL.replacen("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 nan 1\"/>", 1);
    let e = err_of(&nan_axis, &opts);
    assert!(
        matches!(e.kind(), UrdfErrorKind::NonFinite { field: "axis", .. }),
        "{e}"
    );

    let bad_limits = SMALL.replace("lower=\"-2\" upper=\"2\"", "lower=\"2\" upper=\"-2\"");
    let e = err_of(&bad_limits, &opts);
    assert!(
        matches!(e.kind(), UrdfErrorKind::InvalidLimits { joint, .. } if joint == "elbow"),
        "{e}"
    );

    let missing_link = SMALL.replace("<child link=\"l3\"/>", "<child link=\"l9\"/>");
    let e = err_of(&missing_link, &opts);
    assert!(
        e.to_string().contains("`l9`") && e.to_string().contains("elbow"),
        "{e}"
    );

    let cycle = SMALL.replace("<parent link=\"world\"/>", "<parent link=\"l3\"/>");
    let e = err_of(&cycle, &opts);
    assert!(matches!(e.kind(), UrdfErrorKind::Structure { .. }), "{e}");

    let all_fixed = SMALL.replace("type=\"revolute\"", "type=\"fixed\"");
    let e = err_of(&all_fixed, &opts);
    assert!(
        matches!(e.kind(), UrdfErrorKind::NoMovableJoint { .. }),
        "{e}"
    );
}

/// Seeded mutations of URDF text (deletions, insertions, duplicated spans, numbers replaced by
/// NaN, infinities and huge values, changed joint types, truncation): every call returns an
/// error or a chain, and converting a chain to a model with a wrong or right `N` returns too.
#[test]
fn mutated_urdf_never_panics() {
    let mut seeds: Vec<String> = vec![
        SMALL.to_owned(),
        random_urdf(&mut Rng::seed_from_u64(99), 6),
    ];
    if let Some(dir) = shared_urdf() {
        for f in [
            "jaka_zu20.urdf",
            "franka_panda.urdf",
            "kinova_gen3_7dof.urdf",
        ] {
            seeds.push(std::fs::read_to_string(dir.join(f)).unwrap());
        }
    }
    const TOKENS: &[&str] = &[
        "nan",
        "-inf",
        "1e308",
        "-1e-320",
        "0",
        "\"",
        "<",
        ">",
        "/>",
        "</joint>",
        "<joint>",
        "type=\"floating\"",
        "type=\"prismatic\"",
        "type=\"continuous\"",
        "<mimic joint=\"x\"/>",
        "<axis xyz=\"0 0 0\"/>",
        "&amp;",
        "&bogus;",
        "<!--",
        "-->",
        "\u{feff}",
        "\r\n",
        "é",
        " ",
    ];
    let mut rng = Rng::seed_from_u64(2024);
    let (mut ok, mut errs, mut caught) = (0usize, 0usize, 0usize);
    for round in 0..1500 {
        let base = &seeds[round % seeds.len()];
        let mut bytes: Vec<char> = base.chars().collect();
        for _ in 0..1 + rng.below(4) {
            let len = bytes.len().max(1) as u64;
            let at = rng.below(len) as usize;
            match rng.below(5) {
                0 => {
                    let n = (1 + rng.below(40) as usize).min(bytes.len().saturating_sub(at));
                    bytes.drain(at..at + n);
                }
                1 => {
                    let tok = TOKENS[rng.below(TOKENS.len() as u64) as usize];
                    let at = at.min(bytes.len());
                    bytes.splice(at..at, tok.chars());
                }
                2 => {
                    let n = (1 + rng.below(200) as usize).min(bytes.len().saturating_sub(at));
                    let span: Vec<char> = bytes[at..at + n].to_vec();
                    let to = rng.below(len) as usize;
                    let to = to.min(bytes.len());
                    bytes.splice(to..to, span);
                }
                3 => {
                    // Replace the number starting near `at` by a nasty one.
                    if let Some(start) = (at..bytes.len()).find(|&k| bytes[k].is_ascii_digit()) {
                        let end = (start..bytes.len())
                            .find(|&k| {
                                !(bytes[k].is_ascii_digit() || bytes[k] == '.' || bytes[k] == 'e')
                            })
                            .unwrap_or(bytes.len());
                        let tok = ["nan", "inf", "-inf", "1e300", "0", "-0", "1e-300", "x"]
                            [rng.below(8) as usize];
                        bytes.splice(start..end, tok.chars());
                    }
                }
                _ => bytes.truncate(at),
            }
        }
        let text: String = bytes.into_iter().collect();
        for opts in [
            UrdfOptions::default(),
            UrdfOptions {
                beta_placement: BetaPlacement::Paper,
                ..UrdfOptions::default()
            },
        ] {
            match UrdfChain::from_urdf_str(&text, &opts) {
                Ok(chain) => {
                    ok += 1;
                    let _ = chain.to_model::<6>().map(|m| m.param_count());
                    let _ = chain.to_model::<2>();
                    assert_eq!(chain.joints.len(), chain.joint_names.len());
                }
                Err(e) => {
                    errs += 1;
                    caught += usize::from(e.to_string().contains("parser panicked"));
                    assert!(!e.to_string().is_empty());
                }
            }
        }
    }
    println!(
        "mutated URDFs: {ok} converted, {errs} rejected with an error ({caught} of them panics inside the URDF parser, caught), no panic reached the caller"
    );
    assert!(ok > 0 && errs > 0);
}

/// Seeded mutations of the numbers in `<origin>` and `<axis>` (the XML stays valid, so the
/// conversion itself is exercised): every result is an error or a chain, and every chain built
/// from finite values reproduces the mutated URDF's own forward kinematics.
#[test]
fn mutated_geometry_stays_exact() {
    let mut seeds: Vec<String> = vec![SMALL.to_owned()];
    let mut rng = Rng::seed_from_u64(5);
    for n in [3, 6, 7] {
        seeds.push(random_urdf(&mut rng, n));
    }
    if let Some(dir) = shared_urdf() {
        for f in ["jaka_zu18.urdf", "jaka_zu20.urdf", "kinova_gen3_7dof.urdf"] {
            seeds.push(std::fs::read_to_string(dir.join(f)).unwrap());
        }
    }
    let (mut exact, mut rejected, mut nasty_ok) = (0usize, 0usize, 0usize);
    let mut worst = 0.0f64;
    for round in 0..600 {
        let mut text = seeds[round % seeds.len()].clone();
        let mut nasty = false;
        for _ in 0..1 + rng.below(3) {
            // The value ranges of all xyz="..." and rpy="..." attributes.
            let spans: Vec<(usize, usize)> = ["xyz=\"", "rpy=\""]
                .iter()
                .flat_map(|key| {
                    text.match_indices(key)
                        .map(move |(i, _)| i + key.len())
                        .collect::<Vec<_>>()
                })
                .filter_map(|start| text[start..].find('"').map(|len| (start, start + len)))
                .collect();
            if spans.is_empty() {
                break;
            }
            let (start, end) = spans[rng.below(spans.len() as u64) as usize];
            let mut parts: Vec<String> = text[start..end]
                .split_whitespace()
                .map(str::to_owned)
                .collect();
            if parts.is_empty() {
                continue;
            }
            let k = rng.below(parts.len() as u64) as usize;
            parts[k] = match rng.below(12) {
                0 => {
                    nasty = true;
                    ["nan", "inf", "-inf", "1e300", "-1e-300", "1e-320"][rng.below(6) as usize]
                        .to_owned()
                }
                1 | 2 => "0".to_owned(),
                3 => "1.5707963267948966".to_owned(),
                _ => format!("{:e}", rng.uniform(-2.0, 2.0)),
            };
            text.replace_range(start..end, &parts.join(" "));
        }
        let robot = match urdf_rs::read_from_string(&text) {
            Ok(r) => r,
            Err(_) => {
                // urdf-rs itself refuses (e.g. a NaN it checks); ours must refuse too.
                assert!(UrdfChain::from_urdf_str(&text, &UrdfOptions::default()).is_err());
                rejected += 1;
                continue;
            }
        };
        match UrdfChain::from_urdf_str(&text, &UrdfOptions::default()) {
            Err(e) => {
                rejected += 1;
                assert!(!e.to_string().is_empty());
            }
            Ok(chain) if nasty => {
                nasty_ok += 1;
                let _ = chain.to_model::<6>();
            }
            Ok(chain) => {
                let fk = UrdfFk::new(&robot, &chain.base_link, &chain.tip_link);
                if let Some((pos, rot)) = try_errors(&chain, &fk, round as u64, 50) {
                    // Rounding grows with the lengths the chain computes with: nearly parallel
                    // axes put their common normal metres away (d = +-78 m in one case), and
                    // the positions are then exact to about 3e-14 of the total length.
                    let length: f64 = chain.joints.iter().map(|j| j.a.abs() + j.d.abs()).sum();
                    let tol = 1e-9f64.max(1e-13 * length);
                    assert!(
                        pos <= tol && rot <= 1e-12,
                        "round {round}: {pos:e} mm (allowed {tol:e} for {length:.0} mm of links), {rot:e}\n{text}"
                    );
                    worst = worst.max(pos);
                    exact += 1;
                }
            }
        }
    }
    println!(
        "mutated geometry: {exact} chains exact (max |dp| = {worst:.2e} mm), {rejected} rejected, {nasty_ok} with extreme values converted without panic"
    );
    assert!(exact > 100);
}

/// The vendor Zu 7 writes pi/2 as `1.5708`: the redundancy rules take such angles as the right
/// angles they stand for, the report says so, and rules and numbers agree (before, the rounding
/// made the report cry "DISAGREE ... no rule covers it" for `a5` and `alpha5`).
#[test]
fn vendor_rounding_is_taken_as_the_right_angle_and_reported() {
    use calib::redundancy::{analyze, RedundancyOptions};
    let Some(dir) = shared_urdf() else { return };
    let chain = load(&dir, "jaka_zu7.urdf", None, BetaPlacement::Paper);
    assert_eq!(chain.param_count(), 32);
    let model = chain.to_model::<6>().unwrap();
    let r = analyze::<6, 32>(&model, &RedundancyOptions::default()).unwrap();
    let text = r.to_string();
    println!("{text}");
    assert!(r.rules_agree(), "{text}");
    assert!(!text.contains("DISAGREE"), "{text}");
    let rounded: Vec<String> = r
        .layout
        .iter()
        .zip(&r.rounded)
        .filter(|(_, x)| x.is_some())
        .map(|(id, _)| id.to_string())
        .collect();
    assert!(!rounded.is_empty());
    for (id, x) in r.layout.iter().zip(&r.rounded) {
        if let Some((v, target)) = x {
            assert!(
                (v - target).abs() < 1e-5 && (v - target).abs() > 0.0,
                "{id}"
            );
            assert!(
                text.contains(&format!("vendor rounding: {id} = ")),
                "{id}: {text}"
            );
        }
    }
    assert!(
        text.contains("vendor rounding: alpha4 = 90.0002 deg treated as 90 deg by the rules"),
        "{text}"
    );
    for (id, x) in r.layout.iter().zip(&r.rounded) {
        if x.is_some() {
            assert!(id.kind.is_angle(), "{id}");
        }
    }
    // Tables print such an angle to four decimals, so the rounding shows without false digits.
    let table = model.table().to_string();
    assert!(
        table.contains("90.0002") && !table.contains("90.000210"),
        "{table}"
    );
    // The exact model: same rank, nothing rounded.
    let mut exact = model;
    for j in exact.joints.iter_mut() {
        let q = core::f64::consts::FRAC_PI_2;
        j.alpha = (j.alpha / q).round() * q;
    }
    let e = analyze::<6, 32>(&exact, &RedundancyOptions::default()).unwrap();
    assert_eq!(e.rank, r.rank);
    assert!(e.rounded.iter().all(Option::is_none));
}
