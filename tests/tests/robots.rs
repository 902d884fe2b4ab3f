//! The predefined robots of the `robots` crate: forward kinematics against the vendor URDFs,
//! redundancy analysis, and the identification round trip, for every robot of the registry.
//!
//! The vendor URDFs are read at run time from `../shared/urdf/` (relative to the workspace
//! root); without it those tests print "skipped: ../shared not found" and return. The
//! reference forward kinematics is computed here, independently of calib's URDF-to-MDH
//! conversion: a product of 4x4 matrices over the URDF joint origins and axes.

use ::robots::{
    Iiwa14, JakaZu12, JakaZu18, JakaZu18Paper, JakaZu18PaperUrdf, JakaZu20, JakaZu3, JakaZu30,
    JakaZu5, JakaZu7, Panda, Ur10, Ur5e,
};
use calib::dims::capacity;
use calib::identify::{adaptive_ridge, IterOptions, ParamSet, RidgeOptions, Sample};
use calib::redundancy::{analyze, RedundancyOptions};
use calib::rng::Rng;
use calib::sim::{preset_errors, random_configuration, ErrorSizes, Simulator};
use calib::urdf::{UrdfChain, UrdfOptions};
use calib::{JointVector, Kinematics, MdhChain, MdhModel};
use nalgebra::Vector3;

use crate::common::{shared_urdf, UrdfFk};

/// Text of a vendor URDF, or `None` (with the notice) when `../shared` is absent.
fn vendor_text(file: &str) -> Option<String> {
    let dir = shared_urdf()?;
    Some(std::fs::read_to_string(dir.join(file)).expect("vendor URDF readable"))
}

/// Largest flange position difference (mm) and rotation difference (rad) of `robot` against
/// the URDF `text` at 1000 seeded configurations inside the robot's joint limits.
fn compare<K: Kinematics<N, P>, const N: usize, const P: usize>(
    robot: &K,
    text: &str,
    base: &str,
    tip: &str,
) -> (f64, f64) {
    let robot_urdf = urdf_rs::read_from_string(text).expect("URDF parses");
    let reference = UrdfFk::new(&robot_urdf, base, tip);
    assert_eq!(reference.movable(), N, "movable joints on the chain");
    let limits = robot.joint_limits();
    let mut rng = Rng::seed_from_u64(7);
    let (mut dp, mut dr) = (0.0f64, 0.0f64);
    for _ in 0..1000 {
        let q = random_configuration(&mut rng, &limits);
        let t = reference.pose(q.as_slice());
        let ours = robot.pose(&q);
        let p_ref = Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
        dp = dp.max((ours.translation.vector - p_ref).norm());
        let r_ref = t.fixed_view::<3, 3>(0, 0).into_owned();
        dr = dr.max((ours.rotation.matrix() - r_ref).abs().max());
    }
    (dp, dr)
}

/// `text` with every `1.5708` that is a whole number (not the start of a longer one) replaced
/// by pi/2 written in full: the vendor file as it would read with exact right angles.
fn exact_right_angles(text: &str) -> String {
    let pat = "1.5708";
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find(pat) {
        let after = &rest[i + pat.len()..];
        out.push_str(&rest[..i]);
        if after.starts_with(|c: char| c.is_ascii_digit()) {
            out.push_str(pat);
        } else {
            out.push_str("1.5707963267948966");
        }
        rest = after;
    }
    out.push_str(rest);
    out
}

/// Position agreement with the URDF's own chain (1e-6 mm) and rotation agreement (1e-9).
const FK_TOL_MM: f64 = 1e-6;
const ROT_TOL: f64 = 1e-9;

fn check_vendor<K: Kinematics<N, P>, const N: usize, const P: usize>(
    name: &str,
    robot: &K,
    file: &str,
    base: &str,
    tip: &str,
) {
    let Some(text) = vendor_text(file) else {
        return;
    };
    let (dp, dr) = compare(robot, &text, base, tip);
    println!("{name}: vendor {file} ({base} to {tip}): max |dp| {dp:.3e} mm, max |dR| {dr:.3e}");
    assert!(dp <= FK_TOL_MM, "{name}: {dp:e} mm");
    assert!(dr <= ROT_TOL, "{name}: {dr:e}");
}

/// The flange link of a vendor JAKA file (the predefined robots' tip link).
fn jaka_tip(file: &str) -> &'static str {
    if file.contains("zu20") {
        "Link_06"
    } else if file.contains("zu30") {
        "Empty_Link6"
    } else {
        "Link_6"
    }
}

/// The JAKA files round 90 deg to `1.5708`; the models use exact 90 deg. Against the file as
/// it is the difference is that rounding (`max_raw_mm`, measured); against the same text with
/// exact right angles it is rounding of f64.
fn check_jaka<K: Kinematics<6, P>, const P: usize>(
    name: &str,
    robot: &K,
    file: &str,
    max_raw_mm: f64,
) {
    let Some(text) = vendor_text(file) else {
        return;
    };
    let tip = jaka_tip(file);
    let (raw_p, raw_r) = compare(robot, &text, "world", tip);
    let exact = exact_right_angles(&text);
    assert!(exact.len() > text.len(), "{file}: no 1.5708 found");
    let (dp, dr) = compare(robot, &exact, "world", tip);
    println!(
        "{name}: vendor {file} as is: max |dp| {raw_p:.3e} mm, |dR| {raw_r:.3e}; \
         with exact pi/2: max |dp| {dp:.3e} mm, |dR| {dr:.3e}"
    );
    assert!(dp <= FK_TOL_MM, "{name}: {dp:e} mm");
    assert!(dr <= ROT_TOL, "{name}: {dr:e}");
    // The rounding's effect (3.7e-6 rad on three axes): measured, bounded here.
    assert!(
        raw_p <= max_raw_mm,
        "{name}: {raw_p:e} mm against the file as is"
    );
    assert!(
        raw_p > 1e-5,
        "{name}: the 1.5708 rounding should show ({raw_p:e} mm)"
    );
}

#[test]
fn jaka_flange_matches_vendor_urdfs() {
    // Tolerances against the unmodified files: the measured maxima rounded up (mm).
    check_jaka("jaka-zu3", &JakaZu3::new(), "jaka_zu3.urdf", 3e-3);
    check_jaka("jaka-zu5", &JakaZu5::new(), "jaka_zu5.urdf", 4e-3);
    check_jaka("jaka-zu7", &JakaZu7::new(), "jaka_zu7.urdf", 4e-3);
    check_jaka("jaka-zu12", &JakaZu12::new(), "jaka_zu12.urdf", 6e-3);
    check_jaka("jaka-zu18", &JakaZu18::new(), "jaka_zu18.urdf", 5e-3);
    check_jaka("jaka-zu20", &JakaZu20::new(), "jaka_zu20.urdf", 8e-3);
    check_jaka("jaka-zu30", &JakaZu30::new(), "jaka_zu30.urdf", 6e-3);
}

/// Every JAKA robot has the vendor's joint names, `joint_1` .. `joint_6`, so that the files
/// written for it line up with JAKA's tools; with `../shared`, they are the names of the movable
/// joints of the vendor URDF (the paper's ZU18: JAKA's ZU18 file).
#[test]
fn jaka_joint_names_are_the_vendors() {
    const VENDOR: [&str; 6] = [
        "joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6",
    ];
    let robots: [(&str, [&str; 6], &str); 9] = [
        ("JakaZu3", JakaZu3::JOINT_NAMES, "jaka_zu3.urdf"),
        ("JakaZu5", JakaZu5::JOINT_NAMES, "jaka_zu5.urdf"),
        ("JakaZu7", JakaZu7::JOINT_NAMES, "jaka_zu7.urdf"),
        ("JakaZu12", JakaZu12::JOINT_NAMES, "jaka_zu12.urdf"),
        ("JakaZu18", JakaZu18::JOINT_NAMES, "jaka_zu18.urdf"),
        ("JakaZu20", JakaZu20::JOINT_NAMES, "jaka_zu20.urdf"),
        ("JakaZu30", JakaZu30::JOINT_NAMES, "jaka_zu30.urdf"),
        (
            "JakaZu18Paper",
            JakaZu18Paper::JOINT_NAMES,
            "jaka_zu18.urdf",
        ),
        (
            "JakaZu18PaperUrdf",
            JakaZu18PaperUrdf::JOINT_NAMES,
            "jaka_zu18.urdf",
        ),
    ];
    for (name, names, _) in &robots {
        assert_eq!(*names, VENDOR, "{name}");
    }
    let registry: Vec<_> = ::robots::ROBOTS
        .iter()
        .filter(|r| r.name.starts_with("jaka-"))
        .collect();
    assert_eq!(registry.len(), 8);
    for info in registry {
        assert_eq!(info.joint_names, VENDOR, "{}", info.name);
    }
    let Some(dir) = shared_urdf() else {
        return;
    };
    for (name, names, file) in robots {
        let opts = UrdfOptions::default()
            .with_base_link("world")
            .with_tip_link(jaka_tip(file));
        let vendor =
            UrdfChain::from_file(dir.join(file), &opts).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(vendor.joint_names, names, "{name} against {file}");
    }
}

#[test]
fn arms_flange_matches_vendor_urdfs() {
    check_vendor("ur5e", &Ur5e::new(), "ur5e.urdf", "base_link", "tool0");
    check_vendor("ur10", &Ur10::new(), "ur10.urdf", "base_link", "tool0");
    check_vendor(
        "panda",
        &Panda::new(),
        "franka_panda.urdf",
        "panda_link0",
        "panda_link8",
    );
    check_vendor(
        "iiwa14",
        &Iiwa14::new(),
        "kuka_iiwa14.urdf",
        "iiwa_link_0",
        "iiwa_link_ee_kuka",
    );
}

/// Largest difference (N m) of the gravity torques of `model` (compliance on every joint,
/// masses as predefined) against the model calib imports from the vendor URDF with its
/// `<inertial>`s, at 200 seeded configurations, and the largest torque (`P`: the capacity).
fn torque_gap<const N: usize, const P: usize>(
    model: MdhModel<N>,
    file: &str,
    base: &str,
    tip: &str,
) -> (f64, f64) {
    let dir = shared_urdf().expect("checked by the caller");
    let opts = UrdfOptions::default()
        .with_base_link(base)
        .with_tip_link(tip);
    let vendor = UrdfChain::from_file(dir.join(file), &opts).expect("vendor URDF imports");
    let compliant = |mut m: MdhModel<N>| {
        for j in &mut m.joints {
            j.compliance = Some(0.0);
        }
        MdhChain::<N, P>::new(m).expect("a valid model")
    };
    let ours = compliant(model);
    let theirs = compliant(vendor.to_model::<N>().expect("N joints"));
    let mut rng = Rng::seed_from_u64(26);
    let (mut gap, mut largest) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let q = random_configuration(&mut rng, &ours.joint_limits());
        let (a, b) = (ours.gravity_torques(&q), theirs.gravity_torques(&q));
        for j in 0..N {
            gap = gap.max((a[j] - b[j]).abs());
            largest = largest.max(b[j].abs());
        }
    }
    (gap, largest)
}

/// The predefined link masses give the gravity torques of the vendor URDF's `<inertial>`s:
/// the centres of mass were moved into the MDH frames correctly. Panda's description has no
/// inertials, and the predefined Panda no masses.
#[test]
fn masses_match_vendor_urdfs() {
    if shared_urdf().is_none() {
        return;
    }
    let cases: [(&str, f64, f64); 7] = [
        (
            "ur5e",
            torque_gap::<6, { capacity(6) }>(Ur5e::MODEL, "ur5e.urdf", "base_link", "tool0"),
        ),
        (
            "ur10",
            torque_gap::<6, { capacity(6) }>(Ur10::MODEL, "ur10.urdf", "base_link", "tool0"),
        ),
        (
            "iiwa14",
            torque_gap::<7, { capacity(7) }>(
                Iiwa14::MODEL,
                "kuka_iiwa14.urdf",
                "iiwa_link_0",
                "iiwa_link_ee_kuka",
            ),
        ),
        (
            "jaka-zu7",
            torque_gap::<6, { capacity(6) }>(JakaZu7::MODEL, "jaka_zu7.urdf", "world", "Link_6"),
        ),
        (
            "jaka-zu12",
            torque_gap::<6, { capacity(6) }>(JakaZu12::MODEL, "jaka_zu12.urdf", "world", "Link_6"),
        ),
        (
            "jaka-zu18",
            torque_gap::<6, { capacity(6) }>(JakaZu18::MODEL, "jaka_zu18.urdf", "world", "Link_6"),
        ),
        (
            "zu18-paper",
            torque_gap::<6, { capacity(6) }>(
                JakaZu18Paper::MODEL,
                "jaka_zu18.urdf",
                "world",
                "Link_6",
            ),
        ),
    ]
    .map(|(name, (gap, largest))| (name, gap, largest));
    for (name, gap, largest) in cases {
        println!("{name}: torque gap {gap:.2e} N m of {largest:.1} N m");
        // 1e-4 mm rounding of the centres of mass and the vendor's 1.5708 for pi/2 (3.7e-6
        // rad over about a metre of arm): a few 1e-4 N m.
        assert!(
            largest > 10.0 && gap < 2e-3,
            "{name}: {gap:e} of {largest} N m"
        );
    }
    assert!(Panda::MODEL.joints.iter().all(|j| j.mass.is_none()));
}

#[test]
fn exact_right_angles_replaces_whole_numbers_only() {
    let s = exact_right_angles(r#"rpy="1.5708 0 0" x="-1.5708" y="1.57085""#);
    assert_eq!(
        s,
        r#"rpy="1.5707963267948966 0 0" x="-1.5707963267948966" y="1.57085""#
    );
}

// ---------------------------------------------------------------------------------------------
// Redundancy and identification, every robot.

/// What the round trip measured for one robot.
struct RoundTrip {
    rank: usize,
    before_mm: f64,
    after_mm: f64,
}

/// Redundancy: the macro's constants equal the run-time analysis, the identifiable columns have
/// full rank while all columns have rank `RANK`, and each redundant parameter moved along its
/// compensation leaves the flange where it was (to second order).
/// Identification: preset errors on every parameter, `3 P` noise-free training poses,
/// adaptive ridge with all parameters, then the largest error on 50 other poses.
fn round_trip<K, const N: usize, const P: usize>(
    name: &str,
    robot: K,
    model: MdhModel<N>,
    rank: usize,
    identifiable: [bool; P],
) -> RoundTrip
where
    K: Kinematics<N, P> + Clone,
{
    // Redundancy.
    let analysis = analyze::<N, P>(&model, &RedundancyOptions::default()).expect("analysis");
    assert_eq!(analysis.rank, rank, "{name}: macro RANK vs run time");
    assert_eq!(analysis.kept, identifiable, "{name}: IDENTIFIABLE");
    assert!(analysis.rules_agree(), "{name}: rules and numbers disagree");
    let limits = robot.joint_limits();
    let mut rng = Rng::seed_from_u64(11);
    let configs: Vec<JointVector<N>> = (0..60)
        .map(|_| random_configuration(&mut rng, &limits))
        .collect();
    // Columns of the stacked Jacobian, each scaled to unit norm; columns of rounding size
    // (below 1e-9 of the largest: a joint angle that cannot move the flange) are zero.
    let mut cols = vec![vec![0.0; 3 * configs.len()]; P];
    for (i, q) in configs.iter().enumerate() {
        let (_, j) = robot.position_jacobian(q);
        for (c, col) in cols.iter_mut().enumerate() {
            for r in 0..3 {
                col[3 * i + r] = j[(r, c)];
            }
        }
    }
    let norms: Vec<f64> = cols
        .iter()
        .map(|c| c.iter().map(|v| v * v).sum::<f64>().sqrt())
        .collect();
    let largest = norms.iter().copied().fold(0.0, f64::max);
    for (col, &n) in cols.iter_mut().zip(&norms) {
        let f = if n > 1e-9 * largest { 1.0 / n } else { 0.0 };
        col.iter_mut().for_each(|v| *v *= f);
    }
    assert_eq!(pivoted_rank(&cols), rank, "{name}: rank of all columns");
    let kept: Vec<Vec<f64>> = (0..P)
        .filter(|&c| identifiable[c])
        .map(|c| cols[c].clone())
        .collect();
    assert_eq!(
        pivoted_rank(&kept),
        rank,
        "{name}: identifiable set not of full rank"
    );
    let x0 = robot.params();
    for (id, red) in analysis.redundant_params() {
        let k = analysis.index_of(id).expect("in layout");
        let h = 1e-6;
        let mut x = x0;
        x[k] += h;
        for (c, &w) in red.compensation.iter().enumerate() {
            x[c] += w * h;
        }
        let mut moved = robot.clone();
        moved.set_params(&x).expect("set");
        for q in &configs {
            let d = (moved.position(q) - robot.position(q)).norm();
            assert!(
                d <= 1e-8,
                "{name}: moving {id} along its compensation: {d:e} mm"
            );
        }
    }

    // Identification round trip.
    let truth = preset_errors(&robot, &ErrorSizes::default(), 3);
    let empty = Sample::new(JointVector::<N>::zeros(), Vector3::zeros());
    let mut train = vec![empty; 3 * P];
    let mut valid = vec![empty; 50];
    Simulator::new(robot.clone(), &truth, 100, 0.0)
        .expect("simulator")
        .fill(&mut train);
    Simulator::new(robot.clone(), &truth, 200, 0.0)
        .expect("simulator")
        .fill(&mut valid);
    let id = adaptive_ridge(
        &robot,
        &train,
        &ParamSet::All,
        &IterOptions::default(),
        &RidgeOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{name}: identification failed: {e}"));
    let calibrated = id.calibrated(&robot).expect("calibrated");
    let worst = |k: &K| {
        valid
            .iter()
            .map(|s| (k.position(&s.q) - s.position).norm())
            .fold(0.0f64, f64::max)
    };
    let (before, after) = (worst(&robot), worst(&calibrated));
    println!(
        "{name}: P = {P}, rank {rank}, {} training poses, {} iterations, lambda {:.1e}: \
         validation max error {before:.3} mm before, {after:.3e} mm after",
        train.len(),
        id.iterations,
        id.lambda
    );
    assert!(
        before > 0.1,
        "{name}: preset errors too small ({before} mm)"
    );
    assert!(after <= 1e-9, "{name}: validation error {after:e} mm");
    RoundTrip {
        rank,
        before_mm: before,
        after_mm: after,
    }
}

/// Rank of unit columns by Gram-Schmidt with pivoting on the largest remaining norm: a
/// column counts while its distance to the span of the chosen ones exceeds 1e-8 (exact
/// redundancies leave rounding, ~1e-14; the weakest identifiable column of these robots
/// leaves more than 1e-3).
fn pivoted_rank(cols: &[Vec<f64>]) -> usize {
    let mut rest: Vec<Vec<f64>> = cols.to_vec();
    let mut rank = 0;
    loop {
        let norm = |v: &Vec<f64>| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let Some((k, n)) = rest
            .iter()
            .map(norm)
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
        else {
            return rank;
        };
        if n <= 1e-8 {
            return rank;
        }
        let u: Vec<f64> = rest.swap_remove(k).iter().map(|x| x / n).collect();
        for v in &mut rest {
            let d: f64 = v.iter().zip(&u).map(|(a, b)| a * b).sum();
            v.iter_mut().zip(&u).for_each(|(a, b)| *a -= d * b);
        }
        rank += 1;
    }
}

macro_rules! round_trip {
    ($name:literal, $ty:ident) => {
        round_trip($name, $ty::new(), $ty::MODEL, $ty::RANK, $ty::IDENTIFIABLE)
    };
}

#[test]
fn every_robot_passes_redundancy_and_identification_round_trip() {
    let results = [
        ("jaka-zu3", round_trip!("jaka-zu3", JakaZu3)),
        ("jaka-zu5", round_trip!("jaka-zu5", JakaZu5)),
        ("jaka-zu7", round_trip!("jaka-zu7", JakaZu7)),
        ("jaka-zu12", round_trip!("jaka-zu12", JakaZu12)),
        ("jaka-zu18", round_trip!("jaka-zu18", JakaZu18)),
        ("jaka-zu20", round_trip!("jaka-zu20", JakaZu20)),
        ("jaka-zu30", round_trip!("jaka-zu30", JakaZu30)),
        (
            "jaka-zu18-paper",
            round_trip!("jaka-zu18-paper", JakaZu18Paper),
        ),
        ("ur5e", round_trip!("ur5e", Ur5e)),
        ("ur10", round_trip!("ur10", Ur10)),
        ("panda", round_trip!("panda", Panda)),
        ("iiwa14", round_trip!("iiwa14", Iiwa14)),
    ];
    // Every registered robot was checked, and only those.
    let names: Vec<&str> = ::robots::ROBOTS.iter().map(|r| r.name).collect();
    assert_eq!(names, results.iter().map(|r| r.0).collect::<Vec<_>>());
    // Ranks: 23 for the 6-joint arms with Hayati beta (the DESIGN figure for the ZU18), 22 with
    // the paper's placement, 25 with a base transform, 27 for the 7-joint arms.
    let ranks: Vec<usize> = results.iter().map(|r| r.1.rank).collect();
    assert_eq!(ranks, [23, 23, 23, 23, 23, 25, 25, 22, 23, 23, 27, 27]);
    for (name, r) in &results {
        println!(
            "{name:<16} rank {:>2}  before {:.3} mm  after {:.2e} mm",
            r.rank, r.before_mm, r.after_mm
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The registry.

#[test]
fn registry_models_are_the_robot_types() {
    fn same<K: Kinematics<N, P>, const N: usize, const P: usize>(
        info: &::robots::RobotInfo,
        robot: &K,
        model: MdhModel<N>,
    ) {
        assert_eq!(Some(robot.params()), model.to_params::<P>().ok());
        assert_eq!((info.dof, info.param_count), (N, P), "{}", info.name);
        assert_eq!(info.model.dof(), N);
        assert_eq!(info.model.param_count(), P);
        assert_eq!(info.model.get::<N>(), Some(model), "{}", info.name);
        if N == 6 {
            assert!(info.model.get::<7>().is_none());
        } else {
            assert!(info.model.get::<6>().is_none());
        }
        assert!(!info.description.is_empty() && !info.source.is_empty());
    }
    macro_rules! check {
        ($name:literal, $ty:ident) => {{
            let info = ::robots::find($name).expect($name);
            same::<$ty, { $ty::DOF }, { $ty::PARAM_COUNT }>(info, &$ty::new(), $ty::MODEL);
            assert_eq!(info.joint_names, &$ty::JOINT_NAMES[..], $name);
        }};
    }
    check!("jaka-zu3", JakaZu3);
    check!("jaka-zu5", JakaZu5);
    check!("jaka-zu7", JakaZu7);
    check!("jaka-zu12", JakaZu12);
    check!("jaka-zu18", JakaZu18);
    check!("jaka-zu20", JakaZu20);
    check!("jaka-zu30", JakaZu30);
    check!("jaka-zu18-paper", JakaZu18Paper);
    check!("ur5e", Ur5e);
    check!("ur10", Ur10);
    check!("panda", Panda);
    check!("iiwa14", Iiwa14);
    assert_eq!(::robots::ROBOTS.len(), 12);
    assert!(::robots::find("jaka-zu99").is_none());
    // Every joint count has an instance in calib's run-time dispatch table, which takes the
    // robot's model with its own parameter count.
    fn one<const N: usize, const P: usize>(r: &::robots::RobotInfo) -> bool {
        let Some(model) = r.model.get::<N>() else {
            return false;
        };
        MdhChain::<N, P>::new(model).is_ok_and(|c| c.param_count() == r.param_count)
    }
    for r in ::robots::ROBOTS {
        assert!(
            calib::with_joints!(r.dof, one(r), false),
            "{}: {} joints not dispatched",
            r.name,
            r.dof
        );
    }
}
