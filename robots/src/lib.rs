//! Predefined robot models for `calib`, written with the `robot!` macro.
//!
//! | name | type | joints | parameters | numbers from | macro input |
//! |---|---|---|---|---|---|
//! | `jaka-zu3` | [`JakaZu3`] | 6 | 32 | JAKA's URDF | project URDF `urdf/jaka_zu3.urdf` |
//! | `jaka-zu5` | [`JakaZu5`] | 6 | 32 | JAKA's URDF | project URDF `urdf/jaka_zu5.urdf` |
//! | `jaka-zu7` | [`JakaZu7`] | 6 | 32 | JAKA's URDF | inline table |
//! | `jaka-zu12` | [`JakaZu12`] | 6 | 32 | JAKA's URDF | inline table |
//! | `jaka-zu18` | [`JakaZu18`] | 6 | 32 | JAKA's URDF | inline table |
//! | `jaka-zu20` | [`JakaZu20`] | 6 | 38 (with base) | JAKA's URDF | project URDF `urdf/jaka_zu20.urdf` |
//! | `jaka-zu30` | [`JakaZu30`] | 6 | 38 (with base) | JAKA's URDF | project URDF `urdf/jaka_zu30.urdf` |
//! | `jaka-zu18-paper` | [`JakaZu18Paper`] | 6 | 32 | the paper's Table 2, tool z = 15 mm | inline table (and [`JakaZu18PaperUrdf`]) |
//! | `ur5e` | [`Ur5e`] | 6 | 32 | UR's DH parameters | inline table |
//! | `ur10` | [`Ur10`] | 6 | 32 | UR's DH parameters | inline table |
//! | `panda` | [`Panda`] | 7 | 34 | Franka's Craig table | inline table |
//! | `iiwa14` | [`Iiwa14`] | 7 | 34 | KUKA's dimensions | inline table |
//!
//! Every type states its source numbers, units and joint limits; the macro adds the MDH table,
//! the parameter list and the redundancy analysis to its docs. Lengths in mm, angles in rad
//! inside the models.
//!
//! **Joint names** (`JOINT_NAMES`, [`RobotInfo::joint_names`]): every JAKA robot, the paper's
//! ZU18 included, has the vendor's `joint_1` .. `joint_6`, as JAKA's URDFs name them; the UR,
//! Panda and iiwa tables have `joint1` .. `jointN`.
//!
//! **Frames.** A robot that has a vendor URDF uses that URDF's base link as its base frame and
//! its flange link as its tip, with no tool offset (JAKA: `world` to `Link_6`, named `Link_06`
//! in the vendor's Zu 20 file and `Empty_Link6` in its Zu 30 file; UR: `base_link`
//! to `tool0`; Panda: `panda_link0` to `panda_link8`; iiwa: `iiwa_link_0` to the flange
//! `iiwa_link_ee_kuka`), so forward kinematics compares with ROS tools directly. The
//! workspace tests check the flange pose against the vendor URDFs' own joint chains at 1000
//! random configurations. JAKA's files write 90 deg as `1.5708` (3.7e-6 rad too large), these
//! models use exact 90 deg: against the files as they are, flange positions differ by up to
//! 2.4 (Zu 3) to 6.7 (Zu 20) micrometres and rotations by 1.1e-5; against the same files with
//! `1.5708` read as exact pi/2 they agree to below 1e-12 mm. The UR, Panda and iiwa files
//! agree as they are (UR: 2.9e-7 mm, from its `1.570796327`; Panda 6.7e-9 mm; iiwa 1e-12 mm).
//!
//! **Registry.** [`ROBOTS`] lists them all and [`find`] looks one up by name, for tools that
//! choose the robot at run time (see [`registry`] for the generic path). For a robot known at
//! compile time use its type, whose sizes are constants:
//!
//! ```
//! use calib::Kinematics;
//! use robots::Ur10;
//!
//! let ur10 = Ur10::new();
//! let p = ur10.position(&calib::JointVector::<6>::zeros()); // mm, in base_link
//! // Arm stretched along -x of base_link_inertia, i.e. +x of base_link.
//! assert!((p - calib::nalgebra::Vector3::new(1184.3, 256.141, 11.6)).norm() < 1e-9);
//! assert_eq!(Ur10::PARAM_COUNT, 32);
//! ```

#![no_std]
#![deny(missing_docs)]

use calib::MdhModel;

mod arms;
mod jaka;
pub mod registry;

pub use arms::{Iiwa14, Panda, Ur10, Ur5e};
pub use jaka::{
    JakaZu12, JakaZu18, JakaZu18Paper, JakaZu18PaperUrdf, JakaZu20, JakaZu3, JakaZu30, JakaZu5,
    JakaZu7,
};
pub use registry::{find, AnyModel, RobotInfo, ROBOTS};

/// Number of parameters of [`jaka_zu18_paper`] (6 x 4 MDH + beta3 + beta4 + 6 tool).
pub const JAKA_ZU18_PAPER_P: usize = JakaZu18Paper::PARAM_COUNT;

/// The model of [`JakaZu18Paper`] (Table 2 of the paper, tool z = 15 mm, paper beta placement),
/// for the generic runtime path (`calib::MdhChain`).
pub fn jaka_zu18_paper() -> MdhModel<6> {
    JakaZu18Paper::MODEL
}
