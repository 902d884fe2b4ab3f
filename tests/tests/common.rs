//! Shared test models and helpers.

use calib::rng::Rng;
use calib::{BetaPlacement, JointVector, Kinematics, MdhJoint, MdhModel, ParamVector, Pose6};
use nalgebra::{Matrix4, Rotation3, Unit, Vector3};

/// The ZU18 of the paper's Table 2 with tool z = 15 mm (32 parameters).
pub(crate) fn zu18() -> MdhModel<6> {
    robots::jaka_zu18_paper()
}

/// A 4-joint arm with a prismatic joint, beta on a parallel pair and a tool off the last axis.
/// Parameters: 4 * 4 + 1 (beta) + 6 = 23 (29 with a base).
pub(crate) fn with_prismatic() -> MdhModel<4> {
    MdhModel::new(
        [
            MdhJoint::revolute_deg(0.0, 300.0, 0.0, 0.0, None, [-170.0, 170.0]),
            MdhJoint::prismatic_deg(50.0, 100.0, 90.0, 0.0, None, [0.0, 400.0]),
            MdhJoint::revolute_deg(200.0, 0.0, -90.0, 10.0, None, [-120.0, 120.0]),
            MdhJoint::revolute_deg(250.0, 20.0, 0.0, 0.0, Some(0.0), [-150.0, 150.0]),
        ],
        Pose6 {
            xyz: [30.0, -10.0, 60.0],
            rpy: [0.1, -0.2, 0.3],
        },
    )
}

/// Three joints, the last one prismatic: the position kernel's last step is then a
/// translation (`Tz(q)`), not a rotation.
pub(crate) fn prismatic_last() -> MdhModel<3> {
    MdhModel::new(
        [
            MdhJoint::revolute_deg(0.0, 200.0, 0.0, 5.0, None, [-170.0, 170.0]),
            MdhJoint::revolute_deg(300.0, 10.0, 0.0, 0.0, Some(0.0), [-150.0, 150.0]),
            MdhJoint::prismatic_deg(250.0, 40.0, 180.0, 30.0, None, [0.0, 300.0]),
        ],
        Pose6 {
            xyz: [20.0, 5.0, 40.0],
            rpy: [0.2, 0.1, -0.3],
        },
    )
}

/// Nine joints (one prismatic, two with beta): more joints than the kernels write out one by
/// one (eight), so their loop after the eighth joint runs too.
pub(crate) fn nine_joints() -> MdhModel<9> {
    let r = |a, d, alpha, beta| MdhJoint::revolute_deg(a, d, alpha, 0.0, beta, [-170.0, 170.0]);
    MdhModel::new(
        [
            r(0.0, 300.0, 0.0, None),
            r(0.0, 0.0, 90.0, None),
            r(400.0, 0.0, 0.0, Some(0.0)),
            r(300.0, 50.0, 0.0, Some(0.0)),
            r(0.0, 200.0, 90.0, None),
            r(0.0, 150.0, -90.0, None),
            r(0.0, 100.0, 90.0, None),
            MdhJoint::prismatic_deg(20.0, 50.0, -90.0, 10.0, None, [0.0, 200.0]),
            r(0.0, 80.0, 90.0, None),
        ],
        Pose6 {
            xyz: [10.0, -20.0, 60.0],
            rpy: [0.1, 0.2, 0.3],
        },
    )
}

/// A base transform far from identity (mm, rad).
pub(crate) fn some_base() -> Pose6 {
    Pose6 {
        xyz: [1500.0, -700.0, 250.0],
        rpy: [0.3, -0.5, 2.0],
    }
}

/// Seeded perturbation of every parameter: lengths +-0.5 mm, angles +-0.1 deg... times `scale`,
/// beta set visibly non-zero.
pub(crate) fn perturbed<const N: usize, const P: usize>(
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
        if id.kind == calib::ParamKind::Beta {
            x[k] += 0.02;
        }
    }
    x
}

/// Seeded configuration inside the joint limits.
pub(crate) fn random_q<const N: usize>(rng: &mut Rng, limits: &[[f64; 2]; N]) -> JointVector<N> {
    JointVector::<N>::from_fn(|i, _| rng.uniform(limits[i][0], limits[i][1]))
}

fn rx(a: f64) -> Matrix4<f64> {
    Rotation3::from_axis_angle(&Vector3::x_axis(), a).to_homogeneous()
}
fn ry(a: f64) -> Matrix4<f64> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), a).to_homogeneous()
}
fn rz(a: f64) -> Matrix4<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), a).to_homogeneous()
}
fn tr(x: f64, y: f64, z: f64) -> Matrix4<f64> {
    Matrix4::new_translation(&Vector3::new(x, y, z))
}
fn pose6(p: &Pose6) -> Matrix4<f64> {
    tr(p.xyz[0], p.xyz[1], p.xyz[2])
        * Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]).to_homogeneous()
}

/// Independent reference: the plain product of 4x4 homogeneous matrices, with `std` trig.
pub(crate) fn reference_pose<const N: usize>(m: &MdhModel<N>, q: &JointVector<N>) -> Matrix4<f64> {
    let mut t = m.base.as_ref().map(pose6).unwrap_or_else(Matrix4::identity);
    for (i, j) in m.joints.iter().enumerate() {
        let (theta, d) = match j.kind {
            calib::JointKind::Revolute => (j.theta + q[i], j.d),
            calib::JointKind::Prismatic => (j.theta, j.d + q[i]),
        };
        let beta = j.beta.map(ry).unwrap_or_else(Matrix4::identity);
        let link = match m.beta_placement {
            BetaPlacement::Paper => {
                rx(j.alpha) * tr(j.a, 0.0, 0.0) * rz(theta) * tr(0.0, 0.0, d) * beta
            }
            BetaPlacement::Hayati => {
                rx(j.alpha) * tr(j.a, 0.0, 0.0) * beta * rz(theta) * tr(0.0, 0.0, d)
            }
        };
        t *= link;
    }
    t * pose6(&m.tool)
}

/// Universal Robots UR5e, MDH (Craig) rows from the published DH table (d1 = 162.5,
/// a2 = -425, a3 = -392.2, d4 = 133.3, d5 = 99.7, d6 = 99.6 mm; alpha1 = 90, alpha4 = 90,
/// alpha5 = -90 deg), no beta, tool point at the flange. 30 parameters.
pub(crate) fn ur5e() -> MdhModel<6> {
    let r = |a, d, alpha, lo, hi| MdhJoint::revolute_deg(a, d, alpha, 0.0, None, [lo, hi]);
    MdhModel::new(
        [
            r(0.0, 162.5, 0.0, -360.0, 360.0),
            r(0.0, 0.0, 90.0, -360.0, 360.0),
            r(-425.0, 0.0, 0.0, -180.0, 180.0),
            r(-392.2, 133.3, 0.0, -360.0, 360.0),
            r(0.0, 99.7, 90.0, -360.0, 360.0),
            r(0.0, 99.6, -90.0, -360.0, 360.0),
        ],
        Pose6::translation(0.0, 0.0, 0.0),
    )
}

/// Franka Emika Panda (7 joints), its published MDH (Craig) table in mm and degrees, tool
/// point at the flange (d = 107 mm along axis 7). 34 parameters.
pub(crate) fn panda() -> MdhModel<7> {
    let r = |a, d, alpha, lo, hi| MdhJoint::revolute_deg(a, d, alpha, 0.0, None, [lo, hi]);
    MdhModel::new(
        [
            r(0.0, 333.0, 0.0, -166.0, 166.0),
            r(0.0, 0.0, -90.0, -101.0, 101.0),
            r(0.0, 316.0, 90.0, -166.0, 166.0),
            r(82.5, 0.0, 90.0, -176.0, -4.0),
            r(-82.5, 384.0, -90.0, -166.0, 166.0),
            r(0.0, 0.0, 90.0, -1.0, 215.0),
            r(88.0, 0.0, 90.0, -166.0, 166.0),
        ],
        Pose6::translation(0.0, 0.0, 107.0),
    )
}

/// The ZU18 with a tool off the last axis (mm), so that theta6 moves the tool point.
pub(crate) fn zu18_offset_tool() -> MdhModel<6> {
    let mut m = zu18();
    m.tool = Pose6::translation(40.0, -25.0, 120.0);
    m
}

/// The directory of the vendor URDFs (`../shared/urdf` beside the workspace, or
/// `$CALIB_SHARED_DIR/urdf`), or `None` after printing "skipped: ../shared not found". With
/// `CALIB_REQUIRE_SHARED` set (as CI sets it), a missing directory fails the test instead.
pub(crate) fn shared_urdf() -> Option<std::path::PathBuf> {
    let root = std::env::var_os("CALIB_SHARED_DIR").map_or_else(
        || std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared")),
        std::path::PathBuf::from,
    );
    let dir = root.join("urdf");
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(
        std::env::var_os("CALIB_REQUIRE_SHARED").is_none(),
        "{} not found, and CALIB_REQUIRE_SHARED asks for the data",
        dir.display()
    );
    println!("skipped: ../shared not found");
    None
}

// ---------------------------------------------------------------------------------------------
// The independent reference: the URDF joint chain as a plain product of 4x4 matrices (mm).

/// One joint of the reference chain: its origin, and for a movable joint its unit axis and
/// whether it is prismatic.
pub(crate) type Step = (Matrix4<f64>, Option<(Vector3<f64>, bool)>);

pub(crate) struct UrdfFk {
    /// Joints from base to tip.
    steps: Vec<Step>,
}

impl UrdfFk {
    pub(crate) fn new(robot: &urdf_rs::Robot, base: &str, tip: &str) -> Self {
        let mut path = Vec::new();
        let mut cur = tip.to_owned();
        while cur != base {
            let j = robot
                .joints
                .iter()
                .find(|j| j.child.link == cur)
                .expect("tip below base");
            path.push(j.clone());
            cur = j.parent.link.clone();
        }
        path.reverse();
        let steps = path
            .iter()
            .map(|j| {
                let o = &j.origin;
                let origin = Matrix4::new_translation(&(Vector3::from(o.xyz.0) * 1000.0))
                    * Rotation3::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]).to_homogeneous();
                let axis = Vector3::from(j.axis.xyz.0).normalize();
                let motion = match j.joint_type {
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                        Some((axis, false))
                    }
                    urdf_rs::JointType::Prismatic => Some((axis, true)),
                    _ => None,
                };
                (origin, if j.mimic.is_some() { None } else { motion })
            })
            .collect();
        UrdfFk { steps }
    }

    /// Number of moving joints (the length of `q` for [`pose`](Self::pose)).
    pub(crate) fn movable(&self) -> usize {
        self.steps.iter().filter(|(_, m)| m.is_some()).count()
    }

    pub(crate) fn pose(&self, q: &[f64]) -> Matrix4<f64> {
        let mut t = Matrix4::identity();
        let mut k = 0;
        for (origin, motion) in &self.steps {
            t *= origin;
            if let Some((axis, prismatic)) = motion {
                t *= if *prismatic {
                    Matrix4::new_translation(&(axis * q[k]))
                } else {
                    Rotation3::from_axis_angle(&Unit::new_unchecked(*axis), q[k]).to_homogeneous()
                };
                k += 1;
            }
        }
        t
    }
}
