//! Every predefined robot by name, at run time: a static table, usable without `std` or `alloc`.
//!
//! The models differ in their joint count `N`, which is part of the type of
//! [`MdhModel<N>`]; [`AnyModel`] has one variant per joint count. Code that knows its `N` asks
//! for it ([`AnyModel::get`]); code that does not hands `dof` to [`calib::with_joints!`],
//! which calls the instance of a generic function for that joint count:
//!
//! ```
//! use calib::{Kinematics, MdhChain};
//!
//! /// Flange position at q = 0 (mm), for any predefined robot.
//! fn home<const N: usize, const P: usize>(robot: &robots::RobotInfo) -> Option<[f64; 3]> {
//!     let chain = MdhChain::<N, P>::new(robot.model.get::<N>()?).ok()?;
//!     let p = chain.position(&calib::JointVector::<N>::zeros());
//!     Some([p.x, p.y, p.z])
//! }
//!
//! for robot in robots::ROBOTS {
//!     let p = calib::with_joints!(robot.dof, home(robot), None);
//!     assert!(p.is_some(), "{}", robot.name);
//! }
//! let panda = robots::find("panda").expect("registered");
//! assert_eq!((panda.dof, panda.param_count), (7, 34));
//! let p = calib::with_joints!(panda.dof, home(panda), None).unwrap();
//! assert!((p[0] - 88.0).abs() < 1e-9 && (p[2] - 926.0).abs() < 1e-9); // 333 + 316 + 384 - 107
//! ```

use calib::MdhModel;

use crate::{
    Iiwa14, JakaZu12, JakaZu18, JakaZu18Paper, JakaZu20, JakaZu3, JakaZu30, JakaZu5, JakaZu7,
    Panda, Ur10, Ur5e,
};

/// The nominal model of a predefined robot, whatever its joint count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AnyModel {
    /// A 6-joint robot.
    Dof6(MdhModel<6>),
    /// A 7-joint robot.
    Dof7(MdhModel<7>),
}

impl AnyModel {
    /// Number of joints.
    pub const fn dof(&self) -> usize {
        match self {
            AnyModel::Dof6(_) => 6,
            AnyModel::Dof7(_) => 7,
        }
    }

    /// Number of parameters (`4 N` MDH + betas + 6 tool, + 6 with a base).
    pub fn param_count(&self) -> usize {
        match self {
            AnyModel::Dof6(m) => m.param_count(),
            AnyModel::Dof7(m) => m.param_count(),
        }
    }

    /// The model as an `MdhModel<N>`, or `None` when the robot does not have `N` joints.
    pub fn get<const N: usize>(&self) -> Option<MdhModel<N>> {
        fn cast<const M: usize, const N: usize>(m: &MdhModel<M>) -> Option<MdhModel<N>> {
            if M != N {
                return None;
            }
            Some(MdhModel {
                joints: core::array::from_fn(|i| m.joints[i]),
                tool: m.tool,
                base: m.base,
                beta_placement: m.beta_placement,
                payload: m.payload,
                gravity: m.gravity,
            })
        }
        match self {
            AnyModel::Dof6(m) => cast(m),
            AnyModel::Dof7(m) => cast(m),
        }
    }
}

/// One predefined robot: its name, what it is, its sizes and its nominal model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotInfo {
    /// Name used by tools (`calib --robot NAME`), lowercase with dashes.
    pub name: &'static str,
    /// One line: what the robot is, its frames and tool.
    pub description: &'static str,
    /// Where the numbers come from (one line).
    pub source: &'static str,
    /// Number of joints `N`.
    pub dof: usize,
    /// Number of parameters `P`.
    pub param_count: usize,
    /// Joint names, joint 1 first (the robot type's `JOINT_NAMES`: the URDF's joint names, or
    /// for an inline table its `joint_names`, else `joint1`, `joint2`, ...).
    pub joint_names: &'static [&'static str],
    /// The nominal model (the robot type's `MODEL`).
    pub model: AnyModel,
}

macro_rules! entry {
    ($name:literal, $ty:ident, $variant:ident, $desc:literal, $source:literal) => {
        RobotInfo {
            name: $name,
            description: $desc,
            source: $source,
            dof: $ty::DOF,
            param_count: $ty::PARAM_COUNT,
            joint_names: &$ty::JOINT_NAMES,
            model: AnyModel::$variant($ty::MODEL),
        }
    };
}

/// Every predefined robot, in a fixed order (JAKA by payload, the paper's ZU18, then the
/// other arms).
pub static ROBOTS: &[RobotInfo] = &[
    entry!(
        "jaka-zu3",
        JakaZu3,
        Dof6,
        "JAKA Zu 3: world to flange Link_6, no tool, Hayati beta",
        "JAKA's URDF (jaka_ros2), via the project's URDF"
    ),
    entry!(
        "jaka-zu5",
        JakaZu5,
        Dof6,
        "JAKA Zu 5: world to flange Link_6, no tool, Hayati beta",
        "JAKA's URDF (jaka_ros2), via the project's URDF"
    ),
    entry!(
        "jaka-zu7",
        JakaZu7,
        Dof6,
        "JAKA Zu 7: world to flange Link_6, no tool, Hayati beta",
        "JAKA's URDF (jaka_ros2), inline MDH table"
    ),
    entry!(
        "jaka-zu12",
        JakaZu12,
        Dof6,
        "JAKA Zu 12: world to flange Link_6, no tool, Hayati beta",
        "JAKA's URDF (jaka_ros2), inline MDH table"
    ),
    entry!(
        "jaka-zu18",
        JakaZu18,
        Dof6,
        "JAKA Zu 18: world to flange Link_6, no tool, Hayati beta",
        "JAKA's URDF (jaka_ros2), inline MDH table"
    ),
    entry!(
        "jaka-zu20",
        JakaZu20,
        Dof6,
        "JAKA Zu 20: world to flange Link_6, no tool, base transform, Hayati beta",
        "JAKA's URDF (jaka_ros2), via the project's URDF"
    ),
    entry!(
        "jaka-zu30",
        JakaZu30,
        Dof6,
        "JAKA Zu 30: world to flange Link_6, no tool, base transform, Hayati beta",
        "JAKA's URDF (jaka_ros2), via the project's URDF"
    ),
    entry!(
        "jaka-zu18-paper",
        JakaZu18Paper,
        Dof6,
        "JAKA ZU18, Table 2 of the adaptive-ridge paper, tool z = 15 mm, paper beta placement",
        "the paper's Table 2, inline MDH table"
    ),
    entry!(
        "ur5e",
        Ur5e,
        Dof6,
        "Universal Robots UR5e: base_link to tool0, no tool, Hayati beta",
        "UR's published DH parameters, inline MDH table"
    ),
    entry!(
        "ur10",
        Ur10,
        Dof6,
        "Universal Robots UR10 (CB3): base_link to tool0, no tool, Hayati beta",
        "UR's published DH parameters, inline MDH table"
    ),
    entry!(
        "panda",
        Panda,
        Dof7,
        "Franka Emika Panda, arm only: panda_link0 to flange panda_link8, no tool",
        "Franka's published Craig (MDH) table, inline"
    ),
    entry!(
        "iiwa14",
        Iiwa14,
        Dof7,
        "KUKA LBR iiwa 14 R820: iiwa_link_0 to the flange, no tool",
        "KUKA's published dimensions, inline MDH table"
    ),
];

/// The robot called `name` (exact, as in [`RobotInfo::name`]), or `None`.
pub fn find(name: &str) -> Option<&'static RobotInfo> {
    ROBOTS.iter().find(|r| r.name == name)
}
