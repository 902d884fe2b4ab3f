//! URDF import: a serial chain of a URDF, converted exactly into MDH + beta, base and tool.
//!
//! Needs the `urdf` feature (which implies `std`). The URDF is read with
//! [urdf-rs](https://docs.rs/urdf-rs); the chain between two links is converted so that the
//! model's forward kinematics reproduces the URDF's own joint chain, to rounding.
//!
//! ```
//! use calib::urdf::{UrdfChain, UrdfErrorKind, UrdfOptions};
//! use calib::{Kinematics, MdhChain};
//! use nalgebra::SVector;
//!
//! // A two-joint arm: a vertical shoulder 0.3 m up, an elbow axis along y, a 0.25 m forearm.
//! let urdf = r#"<robot name="arm">
//!   <link name="base"/><link name="upper"/><link name="fore"/><link name="flange"/>
//!   <joint name="shoulder" type="revolute">
//!     <parent link="base"/><child link="upper"/>
//!     <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
//!     <limit lower="-3" upper="3" effort="10" velocity="1"/>
//!   </joint>
//!   <joint name="elbow" type="revolute">
//!     <parent link="upper"/><child link="fore"/>
//!     <origin xyz="0 0 0"/><axis xyz="0 1 0"/>
//!     <limit lower="-2" upper="2" effort="10" velocity="1"/>
//!   </joint>
//!   <joint name="tip" type="fixed">
//!     <parent link="fore"/><child link="flange"/><origin xyz="0.25 0 0"/>
//!   </joint>
//! </robot>"#;
//! let chain = UrdfChain::from_urdf_str(urdf, &UrdfOptions::default())?;
//! assert_eq!(chain.joint_names, ["shoulder", "elbow"]);
//! assert_eq!((chain.dof(), chain.param_count()), (2, 14)); // 2 x 4 MDH + 6 tool, no base
//! let kin: MdhChain<2, 14> = chain.to_chain()?;
//! let p = kin.position(&SVector::from([0.0, 0.0])); // mm
//! assert!((p - nalgebra::Vector3::new(250.0, 0.0, 300.0)).norm() < 1e-12);
//! println!("{}", kin.model().table());
//!
//! // Asking for another joint count is an error, not a panic.
//! let e = chain.to_model::<6>().unwrap_err();
//! assert!(matches!(e.kind(), UrdfErrorKind::WrongDof { expected: 6, found: 2 }));
//! # Ok::<(), calib::urdf::UrdfError>(())
//! ```
//!
//! From a file: [`UrdfChain::from_file`]; on trees (a hand with fingers, several tool frames)
//! name the tip: `UrdfOptions::default().with_tip_link("tool0")`.
//!
//! # What is converted, and how
//!
//! - **Chain.** From [`UrdfOptions::base_link`] (default: the root link) to
//!   [`UrdfOptions::tip_link`] (default: the single leaf whose path from the base crosses the most
//!   non-fixed joints; when several leaves tie, the error lists them with their joint counts).
//! - **Joints.** `fixed` joints are folded into their neighbours. `revolute`, `continuous` and
//!   `prismatic` joints become MDH joints, in chain order, keeping their URDF names
//!   ([`UrdfChain::joint_names`]). A joint with `<mimic>` on the chain is held at 0 (treated as
//!   fixed) and noted; joints branching off the chain (fingers, extra frames) are ignored and
//!   noted. `floating`, `planar` (and `spherical`) joints on the chain are errors.
//! - **Axes.** Each joint's axis line (the joint origin and `R * axis`, normalised, with its sign:
//!   `q` turns positively about it) is computed in the base link at `q = 0`. Frame `i` of the MDH
//!   model has `z_i` along axis `i`; `x_i` runs along the common normal to axis `i + 1` (along
//!   `z_i x z_(i+1)` for intersecting axes), its sign chosen so that `theta_i` stays within +-90 deg
//!   (so a URDF already written in MDH form, like the JAKA files, gives `theta = 0`). `a_i` may be
//!   negative. The last frame keeps `x_N` along `x_(N-1)` (`theta_N = 0`) and its origin at the
//!   URDF origin of joint `N`; the tip link's offset and orientation from there are the tool
//!   transform.
//! - **Parallel axes.** Consecutive axes within [`UrdfOptions::parallel_tolerance`] of parallel
//!   (or anti-parallel, or coincident) have no unique common normal: the origin of frame `i`
//!   is the URDF origin of joint `i` (so the file's own split of the offsets along parallel axes
//!   is kept: a URDF written from an MDH table gives that table back), `x_i` points at axis
//!   `i + 1` within the plane normal to axis `i`, and joint `i + 1` gets a beta parameter, in
//!   both placements (for the ZU18 that is beta3 and beta4, as in the paper's Table 2). With
//!   [`BetaPlacement::Hayati`] a residual tilt of the pair (the rounding of `pi` in a file) is
//!   carried exactly by the nominal `beta_(i+1)`; with [`BetaPlacement::Paper`], whose beta acts
//!   on the next axis, a residual tilt up to [`PAPER_TILT_MAX`] rad is dropped (noted, with its
//!   size) and a larger one is an error telling to use `Hayati`.
//! - **Base.** When the base link's x axis meets axis 1 at a right angle, the MDH row 1 expresses
//!   the base and [`UrdfChain::base`] is `None`. Otherwise frame 0 is put on axis 1 (at the foot of
//!   the base origin, `z_0` along axis 1) and the base link to frame 0 transform becomes
//!   [`MdhModel::base`]: **its 6 entries are then parameters** (`base_x ... base_rz`).
//! - **Tool.** Frame `N` to the tip link at `q = 0`, as a [`Pose6`] (`Trans(xyz) Rz Ry Rx`).
//! - **Masses.** The `<inertial>` mass and origin of every link that moves with joint `i` and
//!   not with joint `i + 1` (the chain links after it, links fixed to them, and links hanging
//!   off them, taken at `q = 0`) add up to [`MdhJoint::mass`] of joint `i`, its centre of mass
//!   in MDH frame `i` (for the compliance model of [`MdhModel`]). A joint none of whose links
//!   has a positive mass gets `None`; links before joint 1 carry no joint torque and are left
//!   out.
//! - **Units.** Metres become mm (lengths and prismatic limits), radians stay. Revolute limits
//!   are kept; a `continuous` joint keeps its `<limit lower upper>` when the file gives a non-empty
//!   interval (the JAKA Zu 12 does) and is otherwise unlimited (`[-inf, inf]`, which
//!   [`MdhModel::validate`] accepts).
//!
//! # Accuracy
//!
//! On the 13 vendor files of the test suite (JAKA Zu 3 to 30, UR5e, UR10, Panda, iiwa 14, Jaco2,
//! Gen3) the converted model's tool point, computed by [`MdhChain`], matches the URDF joint
//! chain to below 1e-12 mm and 1e-15 rad at 1000 random configurations each, in both beta
//! placements. Axes that are close to parallel but outside the tolerance are converted with
//! their common normal, whose feet can be far away (a 0.015 rad tilt gave `d` values of 22 m
//! in a test): still exact to 3e-10 mm there, but a poor model to calibrate; raise
//! [`UrdfOptions::parallel_tolerance`] to give such pairs a beta instead.
//!
//! # Input quirks
//!
//! urdf-rs reads every file of the project's vendor set as it is (`world` links, empty material
//! names, CRLF, double spaces in `xyz`, Drake `<frame>` elements and namespaced attributes, no
//! `<?xml ?>` line). The only pre-processing is the removal of a leading UTF-8 byte-order mark.
//! urdf-rs accepts `nan` and `inf` in numbers; they are rejected here with the joint's name.
//! urdf-rs normalises nothing: a non-unit axis is normalised here (noted). A panic inside
//! urdf-rs or its XML crates (none was seen in the mutation tests) is caught and returned as a
//! [`UrdfErrorKind::Parse`] error (with `panic = "abort"` it would still abort).

use core::fmt;
use std::borrow::ToOwned;
use std::boxed::Box;
use std::collections::{BTreeMap, BTreeSet};
use std::format;
use std::string::{String, ToString};
use std::vec::Vec;

use nalgebra::{Matrix3, Vector3};

use crate::chain::MdhChain;
use crate::linalg::{rx, ry, rz};
use crate::model::{BetaPlacement, JointKind, MdhJoint, MdhModel, Pose6};
use crate::Error;

/// Largest residual tilt (rad) of a nominally parallel pair that [`BetaPlacement::Paper`] drops.
///
/// Dropping a tilt `t` moves the tool by at most `t` times the distance from the axis, so
/// `1e-9` rad costs at most 1e-6 mm at 1 m. Larger tilts need [`BetaPlacement::Hayati`].
pub const PAPER_TILT_MAX: f64 = 1e-9;

/// Smallest tilt (rad) between consecutive axes that the conversion gives a common normal.
/// The normal's feet move away as `1 / tilt`, and so do the conversion's rounding errors. In
/// the tests' three-joint arm (0.5 m links) they are 4e-10 mm at 1e-3 rad, 2.7e-8 mm at this
/// 1e-4 and 8e-7 mm at 1e-5. Below 3e-6 rad the conversion breaks down. Axes within
/// [`UrdfOptions::parallel_tolerance`] of parallel get a beta instead; the default tolerance
/// is above this value. A pair in between is [`UrdfErrorKind::NearlyParallel`].
pub const COMMON_NORMAL_TILT_MIN: f64 = 1e-4;

/// `|z_1 . x_0|` below which axis 1 counts as perpendicular to the base x axis (no base needed).
const BASE_DIR_EPS: f64 = 1e-14;
/// Distance (mm) between axis 1 and the base x axis below which they count as meeting.
const BASE_DIST_EPS: f64 = 1e-10;
/// Distance (mm) between two parallel axes below which they count as coincident.
const COINCIDENT_EPS: f64 = 1e-9;
/// Ties in the sign choice of `x_i` (cosine).
const SIGN_EPS: f64 = 1e-12;

/// How to choose and convert the chain.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfOptions {
    /// Link the chain starts from (the MDH base); `None`: the root link.
    pub base_link: Option<String>,
    /// Link the chain ends at (the tool frame); `None`: the single leaf with the most non-fixed
    /// joints below the base.
    pub tip_link: Option<String>,
    /// Where beta enters the link transforms of the converted model. Default:
    /// [`BetaPlacement::Hayati`], the placement for real calibration (use
    /// [`BetaPlacement::Paper`] to reproduce the paper).
    pub beta_placement: BetaPlacement,
    /// Angle (rad) below which two consecutive axes count as nominally parallel and the second
    /// joint gets a beta. Default `1e-3` (0.057 deg): well above rounding in files (`1.5708`
    /// for `pi / 2` is 3.7e-6), well below any real design angle. A NaN or infinite value
    /// means the default, a negative one 0 (only exactly parallel axes). Below
    /// [`COMMON_NORMAL_TILT_MIN`], a pair tilted by more than the tolerance is an error
    /// ([`UrdfErrorKind::NearlyParallel`]): no common normal represents it accurately.
    pub parallel_tolerance: f64,
}

impl UrdfOptions {
    /// These options with the chain starting at link `name`.
    pub fn with_base_link(mut self, name: &str) -> Self {
        self.base_link = Some(name.to_owned());
        self
    }

    /// These options with the chain ending at link `name`.
    pub fn with_tip_link(mut self, name: &str) -> Self {
        self.tip_link = Some(name.to_owned());
        self
    }

    /// These options with another beta placement.
    pub fn with_beta_placement(mut self, placement: BetaPlacement) -> Self {
        self.beta_placement = placement;
        self
    }
}

impl Default for UrdfOptions {
    fn default() -> Self {
        UrdfOptions {
            base_link: None,
            tip_link: None,
            beta_placement: BetaPlacement::Hayati,
            parallel_tolerance: 1e-3,
        }
    }
}

/// A serial chain read from a URDF, converted to MDH + beta, base and tool.
///
/// Its joint count is known only at run time; [`to_model`](Self::to_model) gives the
/// const-generic [`MdhModel`] (checked). Lengths in mm, angles in rad.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfChain {
    /// The `<robot name>`.
    pub robot_name: String,
    /// Base link of the chain.
    pub base_link: String,
    /// Tip link of the chain (the tool frame).
    pub tip_link: String,
    /// MDH rows, joint 1 first.
    pub joints: Vec<MdhJoint>,
    /// URDF name of each joint, same order as [`joints`](Self::joints).
    pub joint_names: Vec<String>,
    /// URDF name of each joint's child link, same order as [`joints`](Self::joints).
    pub link_names: Vec<String>,
    /// Frame `N` to the tip link.
    pub tool: Pose6,
    /// Base link to MDH frame 0, when MDH row 1 cannot express it (then 6 parameters).
    pub base: Option<Pose6>,
    /// Where beta enters the link transforms.
    pub beta_placement: BetaPlacement,
    /// What was ignored, held, normalised or dropped, one sentence each.
    pub notes: Vec<String>,
    /// The URDF joints from the base link to the tip link, fixed ones included, as the file
    /// gives them: for tools that edit the file in place (calib's `export --patch`).
    pub path: Vec<UrdfJoint>,
    /// The root link of the file's tree.
    pub root_link: String,
    /// The URDF joints from [`root_link`](Self::root_link) down to the base link (empty when
    /// the base link is the root).
    pub above_base: Vec<UrdfJoint>,
}

/// One `<joint>` of a URDF chain, as the file gives it (lengths in mm).
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfJoint {
    /// The joint's name.
    pub name: String,
    /// Its parent link.
    pub parent: String,
    /// Its child link.
    pub child: String,
    /// The joint's motion in the model: `None` for a `fixed` joint and for one held at 0 (a
    /// `<mimic>` joint).
    pub kind: Option<JointKind>,
    /// Its `<origin>`: parent link to joint frame at `q = 0` (mm; `rpy` as in the file).
    pub origin: Pose6,
    /// Its `<axis>` in the joint frame, normalised (meaningful when `kind` is `Some`).
    pub axis: [f64; 3],
}

impl UrdfChain {
    /// Reads and converts a URDF file.
    pub fn from_file(
        path: impl AsRef<std::path::Path>,
        opts: &UrdfOptions,
    ) -> Result<Self, UrdfError> {
        let path = path.as_ref();
        let source = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| UrdfError {
            source: source.clone(),
            kind: UrdfErrorKind::Io {
                message: e.to_string(),
            },
        })?;
        Self::convert_text(&text, &source, opts)
    }

    /// Converts URDF text (`source` is only used in error messages as `<string>`).
    pub fn from_urdf_str(text: &str, opts: &UrdfOptions) -> Result<Self, UrdfError> {
        Self::convert_text(text, "<string>", opts)
    }

    /// Converts an already parsed [`urdf_rs::Robot`].
    pub fn from_robot(robot: &urdf_rs::Robot, opts: &UrdfOptions) -> Result<Self, UrdfError> {
        convert(robot, opts).map_err(|kind| UrdfError {
            source: format!("robot `{}`", robot.name),
            kind,
        })
    }

    fn convert_text(text: &str, source: &str, opts: &UrdfOptions) -> Result<Self, UrdfError> {
        let err = |kind| UrdfError {
            source: source.to_owned(),
            kind,
        };
        let robot = parse(text).map_err(err)?;
        convert(&robot, opts).map_err(err)
    }

    /// Number of joints `N`.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Length `P` of the parameter vector of [`to_model`](Self::to_model)'s model:
    /// `4 N + (number of beta) + 6 (tool) + 6 (base, when present)`.
    pub fn param_count(&self) -> usize {
        self.joints.iter().map(MdhJoint::param_count).sum::<usize>()
            + 6
            + if self.base.is_some() { 6 } else { 0 }
    }

    /// Index (0-based) of the joint with this URDF name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joint_names.iter().position(|n| n == name)
    }

    /// The model with `N` joints; an error when the chain has another joint count.
    pub fn to_model<const N: usize>(&self) -> Result<MdhModel<N>, UrdfError> {
        let err = |kind| UrdfError {
            source: format!("chain `{}` -> `{}`", self.base_link, self.tip_link),
            kind,
        };
        if self.joints.len() != N {
            return Err(err(UrdfErrorKind::WrongDof {
                expected: N,
                found: self.joints.len(),
            }));
        }
        let model = MdhModel {
            joints: core::array::from_fn(|i| self.joints[i]),
            tool: self.tool,
            base: self.base,
            beta_placement: self.beta_placement,
            payload: None,
            gravity: [0.0, 0.0, -crate::STANDARD_GRAVITY],
        };
        model.validate().map_err(|e| err(UrdfErrorKind::Model(e)))?;
        Ok(model)
    }

    /// The runtime kinematics with `N` joints and `P` parameters (both checked).
    pub fn to_chain<const N: usize, const P: usize>(&self) -> Result<MdhChain<N, P>, UrdfError> {
        let model = self.to_model::<N>()?;
        MdhChain::new(model).map_err(|e| UrdfError {
            source: format!("chain `{}` -> `{}`", self.base_link, self.tip_link),
            kind: UrdfErrorKind::Model(e),
        })
    }
}

/// A URDF import error: where (`source`: the file, `<string>`, or the chain) and what.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfError {
    source: String,
    kind: UrdfErrorKind,
}

impl UrdfError {
    /// What went wrong.
    pub fn kind(&self) -> &UrdfErrorKind {
        &self.kind
    }

    /// The file path, `<string>`, or the chain the error is about.
    pub fn source_name(&self) -> &str {
        &self.source
    }
}

impl fmt::Display for UrdfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.source, self.kind)
    }
}

impl core::error::Error for UrdfError {}

/// What went wrong in a URDF import. Each variant names the joint or link involved.
#[non_exhaustive]
#[derive(Clone, Debug, PartialEq)]
pub enum UrdfErrorKind {
    /// The file could not be read (missing, unreadable, not UTF-8). Check the path.
    Io {
        /// The operating system's message.
        message: String,
    },
    /// urdf-rs rejected the text (not XML, not a `<robot>`, a malformed element).
    Parse {
        /// urdf-rs's message.
        message: String,
    },
    /// Two links share a name, two joints share a name, a link has two parent joints, a joint
    /// names a link that does not exist, or the joints form a cycle. Fix the file.
    Structure {
        /// What is wrong, naming the links and joints.
        message: String,
    },
    /// A link name passed in [`UrdfOptions`] does not exist.
    UnknownLink {
        /// `"base"` or `"tip"`.
        role: &'static str,
        /// The name asked for.
        link: String,
        /// All link names of the file, in file order.
        available: Vec<String>,
    },
    /// No base link was given and the file has several root links.
    AmbiguousRoot {
        /// The root links.
        roots: Vec<String>,
    },
    /// No tip link was given and several leaves tie for the most non-fixed joints.
    AmbiguousTip {
        /// Base link of the search.
        base: String,
        /// The tied leaves with their non-fixed joint count; pass one as `tip_link`.
        candidates: Vec<(String, usize)>,
    },
    /// The tip link is not below the base link.
    NotBelow {
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
    },
    /// The chain has no revolute, continuous or prismatic joint.
    NoMovableJoint {
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
    },
    /// A `floating`, `planar` or `spherical` joint lies on the chain: not a serial-chain joint.
    UnsupportedJoint {
        /// URDF joint name.
        joint: String,
        /// Its type, as in the file.
        joint_type: String,
    },
    /// A movable joint's axis vector is zero (or too short to normalise).
    ZeroAxis {
        /// URDF joint name.
        joint: String,
    },
    /// A joint's origin, axis or limit holds NaN or infinity.
    NonFinite {
        /// URDF joint name.
        joint: String,
        /// `"origin xyz"`, `"origin rpy"`, `"axis"`, `"limit"`, or a converted value that
        /// overflowed.
        field: &'static str,
    },
    /// A joint's lower limit is above its upper limit.
    InvalidLimits {
        /// URDF joint name.
        joint: String,
        /// Lower limit as in the file (rad or m).
        lower: f64,
        /// Upper limit as in the file (rad or m).
        upper: f64,
    },
    /// A nominally parallel pair is tilted by more than [`PAPER_TILT_MAX`] and the Paper
    /// placement cannot carry the tilt. Use [`BetaPlacement::Hayati`].
    PaperTilt {
        /// URDF name of the first joint of the pair.
        first: String,
        /// URDF name of the second joint.
        second: String,
        /// The tilt (rad).
        tilt: f64,
    },
    /// Two consecutive axes are closer to parallel than a common normal can represent
    /// ([`COMMON_NORMAL_TILT_MIN`]) but outside [`UrdfOptions::parallel_tolerance`]. Raise the
    /// tolerance above the tilt, so that the second joint gets a beta.
    NearlyParallel {
        /// URDF name of the first joint of the pair.
        first: String,
        /// URDF name of the second joint.
        second: String,
        /// The tilt (rad).
        tilt: f64,
        /// The tolerance in use (rad).
        tolerance: f64,
    },
    /// [`UrdfChain::to_model`] was asked for another joint count than the chain has.
    WrongDof {
        /// The `N` asked for.
        expected: usize,
        /// The chain's joint count.
        found: usize,
    },
    /// The converted model was rejected by `calib` (see the inner error).
    Model(Error),
    /// The conversion could not represent a joint exactly (a bug: please report the file).
    Residual {
        /// URDF joint name.
        joint: String,
        /// The residual (mm or rad).
        residual: f64,
    },
}

impl fmt::Display for UrdfErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            UrdfErrorKind::Io { message } => write!(f, "cannot read the file: {message}"),
            UrdfErrorKind::Parse { message } => write!(f, "not a readable URDF: {message}"),
            UrdfErrorKind::Structure { message } => write!(f, "{message}"),
            UrdfErrorKind::UnknownLink {
                role,
                link,
                available,
            } => write!(
                f,
                "unknown {role} link `{link}`; the links are: {}",
                available.join(", ")
            ),
            UrdfErrorKind::AmbiguousRoot { roots } => write!(
                f,
                "several root links ({}); choose one as base_link",
                roots.join(", ")
            ),
            UrdfErrorKind::AmbiguousTip { base, candidates } => {
                write!(
                    f,
                    "several leaves below `{base}` tie for the longest chain; choose one as tip_link:"
                )?;
                for (i, (name, n)) in candidates.iter().enumerate() {
                    let sep = if i == 0 { "" } else { "," };
                    write!(f, "{sep} `{name}` ({n} joints)")?;
                }
                Ok(())
            }
            UrdfErrorKind::NotBelow { base, tip } => {
                write!(f, "tip link `{tip}` is not below base link `{base}`")
            }
            UrdfErrorKind::NoMovableJoint { base, tip } => write!(
                f,
                "no revolute, continuous or prismatic joint between `{base}` and `{tip}`"
            ),
            UrdfErrorKind::UnsupportedJoint { joint, joint_type } => write!(
                f,
                "joint `{joint}`: a {joint_type} joint on the chain is not supported (only revolute, continuous, prismatic and fixed)"
            ),
            UrdfErrorKind::ZeroAxis { joint } => {
                write!(f, "joint `{joint}`: the axis vector is zero")
            }
            UrdfErrorKind::NonFinite { joint, field } => {
                write!(f, "joint `{joint}`: {field} holds NaN or infinity")
            }
            UrdfErrorKind::InvalidLimits {
                joint,
                lower,
                upper,
            } => write!(
                f,
                "joint `{joint}`: lower limit {lower} is above upper limit {upper}, or NaN"
            ),
            UrdfErrorKind::PaperTilt {
                first,
                second,
                tilt,
            } => write!(
                f,
                "joints `{first}` and `{second}` are nominally parallel but tilted by {tilt:e} rad; BetaPlacement::Paper cannot carry that tilt, use BetaPlacement::Hayati"
            ),
            UrdfErrorKind::NearlyParallel {
                first,
                second,
                tilt,
                tolerance,
            } => write!(
                f,
                "joints `{first}` and `{second}` are {tilt:e} rad from parallel: too close for a common normal (at least {COMMON_NORMAL_TILT_MIN:e} rad), outside the parallel tolerance {tolerance:e} rad; raise UrdfOptions::parallel_tolerance above the tilt to give `{second}` a beta"
            ),
            UrdfErrorKind::WrongDof { expected, found } => write!(
                f,
                "the chain has {found} joints, the model type was asked for {expected}"
            ),
            UrdfErrorKind::Model(e) => write!(f, "converted model rejected: {e}"),
            UrdfErrorKind::Residual { joint, residual } => write!(
                f,
                "joint `{joint}`: conversion residual {residual:e} (internal error, please report)"
            ),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Parsing.

fn parse(text: &str) -> Result<urdf_rs::Robot, UrdfErrorKind> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    // urdf-rs and its XML crates are third-party code fed user data: a panic in them is turned
    // into an error rather than unwinding through the caller.
    let result = std::panic::catch_unwind(|| urdf_rs::read_from_string(text));
    match result {
        Ok(Ok(robot)) => Ok(robot),
        Ok(Err(e)) => Err(UrdfErrorKind::Parse {
            message: e.to_string(),
        }),
        Err(payload) => Err(UrdfErrorKind::Parse {
            message: format!("the URDF parser panicked: {}", panic_message(&payload)),
        }),
    }
}

fn panic_message(payload: &Box<dyn core::any::Any + Send>) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_owned()
    }
}

// ---------------------------------------------------------------------------------------------
// Rigid transforms (rotation matrix and translation, mm).

#[derive(Clone, Copy, Debug)]
struct Rigid {
    r: Matrix3<f64>,
    p: Vector3<f64>,
}

impl Rigid {
    fn identity() -> Self {
        Rigid {
            r: Matrix3::identity(),
            p: Vector3::zeros(),
        }
    }

    /// URDF origin: `Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll)`, `xyz` in m, returned in mm.
    fn from_urdf(xyz: &[f64; 3], rpy: &[f64; 3]) -> Self {
        Rigid {
            r: rpy_matrix(rpy),
            p: Vector3::new(xyz[0], xyz[1], xyz[2]) * 1000.0,
        }
    }

    fn compose(&self, other: &Rigid) -> Rigid {
        Rigid {
            r: self.r * other.r,
            p: self.p + self.r * other.p,
        }
    }

    /// `self^-1 * other`.
    fn relative(&self, other: &Rigid) -> Rigid {
        let rt = self.r.transpose();
        Rigid {
            r: rt * other.r,
            p: rt * (other.p - self.p),
        }
    }

    fn from_axes(x: Vector3<f64>, z: Vector3<f64>, o: Vector3<f64>) -> Rigid {
        let y = z.cross(&x);
        Rigid {
            r: Matrix3::from_columns(&[x, y, z]),
            p: o,
        }
    }

    fn to_pose6(self) -> Pose6 {
        Pose6 {
            xyz: [self.p.x, self.p.y, self.p.z],
            rpy: matrix_rpy(&self.r),
        }
    }
}

/// `Rz(rpy[2]) Ry(rpy[1]) Rx(rpy[0])`.
fn rpy_matrix(rpy: &[f64; 3]) -> Matrix3<f64> {
    rz(rpy[2]) * ry(rpy[1]) * rx(rpy[0])
}

/// Roll, pitch, yaw of `r = Rz(yaw) Ry(pitch) Rx(roll)`, accurate near pitch = +-90 deg too:
/// yaw from the first column, then roll from the rest of the matrix with that yaw, so that
/// any error of yaw near the singularity is compensated by roll.
fn matrix_rpy(r: &Matrix3<f64>) -> [f64; 3] {
    let pitch = libm::atan2(-r[(2, 0)], libm::hypot(r[(0, 0)], r[(1, 0)]));
    let yaw = if r[(1, 0)] == 0.0 && r[(0, 0)] == 0.0 {
        0.0
    } else {
        libm::atan2(r[(1, 0)], r[(0, 0)])
    };
    let m = ry(pitch).transpose() * rz(yaw).transpose() * r;
    let roll = libm::atan2(m[(2, 1)], m[(1, 1)]);
    [roll, pitch, yaw]
}

fn normalize(v: Vector3<f64>) -> Vector3<f64> {
    v / crate::float::norm(&v)
}

/// `v` with its component along the unit vector `z` removed, normalised; `None` if too short.
fn perp_unit(v: &Vector3<f64>, z: &Vector3<f64>) -> Option<Vector3<f64>> {
    let w = v - z * v.dot(z);
    let n = crate::float::norm(&w);
    (n > 1e-6).then(|| w / n)
}

// ---------------------------------------------------------------------------------------------
// The chain.

/// One movable joint of the chain at `q = 0`, in the base link (mm).
#[derive(Clone, Debug)]
struct AxisLine {
    name: String,
    /// The joint's child link.
    link: String,
    kind: JointKind,
    /// A point of the axis line (the URDF joint frame origin).
    p: Vector3<f64>,
    /// Unit direction: `q` turns positively about it, or translates along it.
    z: Vector3<f64>,
    limits: [f64; 2],
}

fn joint_type_name(t: &urdf_rs::JointType) -> &'static str {
    match t {
        urdf_rs::JointType::Revolute => "revolute",
        urdf_rs::JointType::Continuous => "continuous",
        urdf_rs::JointType::Prismatic => "prismatic",
        urdf_rs::JointType::Fixed => "fixed",
        urdf_rs::JointType::Floating => "floating",
        urdf_rs::JointType::Planar => "planar",
        urdf_rs::JointType::Spherical => "spherical",
    }
}

fn structure(message: String) -> UrdfErrorKind {
    UrdfErrorKind::Structure { message }
}

/// The tree of a robot: link names, parent joint of each link, child joints of each link.
struct Tree<'a> {
    robot: &'a urdf_rs::Robot,
    links: Vec<&'a str>,
    /// link name -> index of its parent joint.
    parent: BTreeMap<&'a str, usize>,
    /// link name -> indices of its child joints, in file order.
    children: BTreeMap<&'a str, Vec<usize>>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a urdf_rs::Robot) -> Result<Self, UrdfErrorKind> {
        let mut links: Vec<&str> = Vec::with_capacity(robot.links.len());
        let mut known = BTreeMap::new();
        for l in &robot.links {
            if known.insert(l.name.as_str(), ()).is_some() {
                return Err(structure(format!("two links are named `{}`", l.name)));
            }
            links.push(&l.name);
        }
        let mut joint_names = BTreeMap::new();
        let mut parent = BTreeMap::new();
        let mut children: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
        for (k, j) in robot.joints.iter().enumerate() {
            if joint_names.insert(j.name.as_str(), ()).is_some() {
                return Err(structure(format!("two joints are named `{}`", j.name)));
            }
            for (role, l) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !known.contains_key(l.as_str()) {
                    return Err(structure(format!(
                        "joint `{}`: its {role} link `{l}` is not defined",
                        j.name
                    )));
                }
            }
            if let Some(&other) = parent.get(j.child.link.as_str()) {
                let other: &urdf_rs::Joint = &robot.joints[other];
                return Err(structure(format!(
                    "link `{}` is the child of two joints, `{}` and `{}`",
                    j.child.link, other.name, j.name
                )));
            }
            parent.insert(j.child.link.as_str(), k);
            children.entry(j.parent.link.as_str()).or_default().push(k);
        }
        let tree = Tree {
            robot,
            links,
            parent,
            children,
        };
        tree.check_acyclic()?;
        Ok(tree)
    }

    /// Every link reaches a root going up (no cycle); linear in the number of links.
    fn check_acyclic(&self) -> Result<(), UrdfErrorKind> {
        // Links known to reach a root, and links on the current walk.
        let mut done: BTreeSet<&str> = BTreeSet::new();
        let mut walk: BTreeSet<&str> = BTreeSet::new();
        for &start in &self.links {
            walk.clear();
            let mut cur = start;
            while !done.contains(cur) {
                if !walk.insert(cur) {
                    return Err(structure(format!(
                        "the joints above link `{cur}` form a cycle"
                    )));
                }
                match self.parent.get(cur) {
                    Some(&k) => cur = self.robot.joints[k].parent.link.as_str(),
                    None => break,
                }
            }
            done.extend(walk.iter().copied());
        }
        Ok(())
    }

    fn check_link(&self, role: &'static str, name: &str) -> Result<(), UrdfErrorKind> {
        if self.links.contains(&name) {
            Ok(())
        } else {
            Err(UrdfErrorKind::UnknownLink {
                role,
                link: name.to_owned(),
                available: self.links.iter().map(|s| (*s).to_owned()).collect(),
            })
        }
    }

    fn root(&self) -> Result<&'a str, UrdfErrorKind> {
        let roots: Vec<&str> = self
            .links
            .iter()
            .copied()
            .filter(|l| !self.parent.contains_key(l))
            .collect();
        match roots.as_slice() {
            [one] => Ok(one),
            [] => Err(structure("the file has no link".to_owned())),
            _ => Err(UrdfErrorKind::AmbiguousRoot {
                roots: roots.iter().map(|s| (*s).to_owned()).collect(),
            }),
        }
    }

    /// The leaf below `base` with the most non-fixed joints on its path.
    fn default_tip(&self, base: &str) -> Result<&'a str, UrdfErrorKind> {
        let mut leaves: Vec<(&str, usize)> = Vec::new();
        let base_ref = self
            .links
            .iter()
            .copied()
            .find(|l| *l == base)
            .unwrap_or_default();
        let mut stack = std::vec![(base_ref, 0usize)];
        while let Some((link, n)) = stack.pop() {
            match self.children.get(link) {
                Some(ks) if !ks.is_empty() => {
                    for &k in ks.iter().rev() {
                        let j = &self.robot.joints[k];
                        let m = n + usize::from(j.joint_type != urdf_rs::JointType::Fixed);
                        stack.push((j.child.link.as_str(), m));
                    }
                }
                _ => leaves.push((link, n)),
            }
        }
        let best = leaves.iter().map(|l| l.1).max().unwrap_or(0);
        let tied: Vec<(&str, usize)> = leaves.into_iter().filter(|l| l.1 == best).collect();
        match tied.as_slice() {
            [(one, _)] => Ok(one),
            _ => Err(UrdfErrorKind::AmbiguousTip {
                base: base.to_owned(),
                candidates: tied.iter().map(|(l, n)| ((*l).to_owned(), *n)).collect(),
            }),
        }
    }
}

fn check_finite(v: &[f64; 3], joint: &str, field: &'static str) -> Result<(), UrdfErrorKind> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(UrdfErrorKind::NonFinite {
            joint: joint.to_owned(),
            field,
        })
    }
}

fn convert(robot: &urdf_rs::Robot, opts: &UrdfOptions) -> Result<UrdfChain, UrdfErrorKind> {
    let tree = Tree::new(robot)?;
    let base = match &opts.base_link {
        Some(b) => {
            tree.check_link("base", b)?;
            b.as_str()
        }
        None => tree.root()?,
    };
    let tip = match &opts.tip_link {
        Some(t) => {
            tree.check_link("tip", t)?;
            t.as_str()
        }
        None => tree.default_tip(base)?,
    };
    // Joints from base to tip.
    let mut path = Vec::new();
    let mut cur = tip;
    while cur != base {
        match tree.parent.get(cur) {
            Some(&k) => {
                path.push(k);
                cur = robot.joints[k].parent.link.as_str();
            }
            None => {
                return Err(UrdfErrorKind::NotBelow {
                    base: base.to_owned(),
                    tip: tip.to_owned(),
                })
            }
        }
    }
    path.reverse();
    // Joints from the root down to the base.
    let mut above = Vec::new();
    let mut root = base;
    while let Some(&k) = tree.parent.get(root) {
        above.push(k);
        root = robot.joints[k].parent.link.as_str();
        if above.len() > robot.joints.len() {
            break; // a cycle; `Tree::new` rejects them
        }
    }
    above.reverse();

    let mut notes = Vec::new();
    // Branches off the chain.
    let chain_joints: BTreeSet<usize> = path.iter().copied().collect();
    let on_chain = |k: usize| chain_joints.contains(&k);
    let mut chain_links = std::vec![base];
    chain_links.extend(path.iter().map(|&k| robot.joints[k].child.link.as_str()));
    for link in &chain_links {
        for &k in tree.children.get(link).map(Vec::as_slice).unwrap_or(&[]) {
            if !on_chain(k) {
                let j = &robot.joints[k];
                let mimic = if j.mimic.is_some() { ", mimic" } else { "" };
                notes.push(format!(
                    "joint `{}` ({}{mimic}, from `{link}` to `{}`) branches off the chain: ignored",
                    j.name,
                    joint_type_name(&j.joint_type),
                    j.child.link
                ));
            }
        }
    }

    // World frames at q = 0 and the axis lines.
    let mut t = Rigid::identity();
    let mut axes: Vec<AxisLine> = Vec::new();
    let mut link_frames: Vec<(usize, &str, Rigid)> = Vec::new();
    for &k in &path {
        let j = &robot.joints[k];
        check_finite(&j.origin.xyz, &j.name, "origin xyz")?;
        check_finite(&j.origin.rpy, &j.name, "origin rpy")?;
        t = t.compose(&Rigid::from_urdf(&j.origin.xyz, &j.origin.rpy));
        // The child link moves with the last movable joint up to here (this one if movable).
        let movable = !matches!(j.joint_type, urdf_rs::JointType::Fixed) && j.mimic.is_none();
        let segment = if movable {
            Some(axes.len())
        } else {
            axes.len().checked_sub(1)
        };
        if let Some(seg) = segment {
            link_frames.push((seg, j.child.link.as_str(), t));
        }
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => continue,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            _ => {
                return Err(UrdfErrorKind::UnsupportedJoint {
                    joint: j.name.clone(),
                    joint_type: joint_type_name(&j.joint_type).to_owned(),
                })
            }
        };
        if let Some(m) = &j.mimic {
            notes.push(format!(
                "joint `{}` mimics `{}`: held at 0 (treated as fixed)",
                j.name, m.joint
            ));
            continue;
        }
        check_finite(&j.axis.xyz, &j.name, "axis")?;
        let axis = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
        // Scaled by the largest entry first, so that huge entries cannot overflow the norm.
        let largest = axis.amax();
        if largest <= 1e-12 {
            return Err(UrdfErrorKind::ZeroAxis {
                joint: j.name.clone(),
            });
        }
        let scaled = axis / largest;
        let unit = normalize(scaled);
        let norm = largest * crate::float::norm(&scaled);
        if (norm - 1.0).abs() > 1e-9 {
            notes.push(format!(
                "joint `{}`: axis ({}, {}, {}) normalised (length {norm})",
                j.name, axis.x, axis.y, axis.z
            ));
        }
        let (lo, hi) = (j.limit.lower, j.limit.upper);
        let limits = match j.joint_type {
            urdf_rs::JointType::Continuous => {
                if lo.is_finite() && hi.is_finite() && lo < hi {
                    notes.push(format!(
                        "continuous joint `{}`: its limits [{lo}, {hi}] rad are kept",
                        j.name
                    ));
                    [lo, hi]
                } else if lo.is_nan() || hi.is_nan() {
                    return Err(UrdfErrorKind::NonFinite {
                        joint: j.name.clone(),
                        field: "limit",
                    });
                } else {
                    [f64::NEG_INFINITY, f64::INFINITY]
                }
            }
            _ => {
                if lo.is_nan() || hi.is_nan() || lo > hi {
                    return Err(UrdfErrorKind::InvalidLimits {
                        joint: j.name.clone(),
                        lower: lo,
                        upper: hi,
                    });
                }
                if lo == 0.0 && hi == 0.0 {
                    notes.push(format!(
                        "joint `{}`: limits [0, 0] (no lower/upper in the file?) kept as they are",
                        j.name
                    ));
                }
                match kind {
                    JointKind::Revolute => [lo, hi],
                    JointKind::Prismatic => [lo * 1000.0, hi * 1000.0],
                }
            }
        };
        axes.push(AxisLine {
            name: j.name.clone(),
            link: j.child.link.clone(),
            kind,
            p: t.p,
            z: t.r * unit,
            limits,
        });
    }
    if axes.is_empty() {
        return Err(UrdfErrorKind::NoMovableJoint {
            base: base.to_owned(),
            tip: tip.to_owned(),
        });
    }
    let tip_frame = t;

    let mut mdh = to_mdh(&mut axes, &tip_frame, opts, &mut notes)?;
    // Link masses: the `<inertial>`s of the links moving with each joint, in its MDH frame.
    let mut acc = std::vec![(0.0, Vector3::zeros(), false); axes.len()];
    for (seg, link, frame) in &link_frames {
        add_inertials(&tree, link, frame, &on_chain, &mut acc[*seg]);
    }
    for ((joint, frame), (m, moment, any)) in mdh.joints.iter_mut().zip(&mdh.frames).zip(&acc) {
        if *any {
            let c = frame.r.transpose() * (moment / *m - frame.p);
            joint.mass = Some(crate::MassPoint::new(*m, [c.x, c.y, c.z]));
        }
    }
    // Values that overflowed (lengths near 1e305 m in the file) are rejected here, naming the
    // joint, rather than later by `MdhModel::validate`.
    for (j, axis) in mdh.joints.iter().zip(&axes) {
        if ![j.a, j.d, j.alpha, j.theta, j.beta.unwrap_or(0.0)]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(UrdfErrorKind::NonFinite {
                joint: axis.name.clone(),
                field: "converted MDH row (overflow)",
            });
        }
    }
    let finite = |p: &Pose6| p.xyz.iter().chain(&p.rpy).all(|v| v.is_finite());
    if !finite(&mdh.tool) || !mdh.base.as_ref().is_none_or(finite) {
        return Err(UrdfErrorKind::NonFinite {
            joint: axes[axes.len() - 1].name.clone(),
            field: "converted tool or base transform (overflow)",
        });
    }
    Ok(UrdfChain {
        robot_name: robot.name.clone(),
        base_link: base.to_owned(),
        tip_link: tip.to_owned(),
        joint_names: axes.iter().map(|a| a.name.clone()).collect(),
        link_names: axes.iter().map(|a| a.link.clone()).collect(),
        joints: mdh.joints,
        tool: mdh.tool,
        base: mdh.base,
        beta_placement: opts.beta_placement,
        notes,
        path: path.iter().map(|&k| urdf_joint(&robot.joints[k])).collect(),
        root_link: root.to_owned(),
        above_base: above
            .iter()
            .map(|&k| urdf_joint(&robot.joints[k]))
            .collect(),
    })
}

/// A `<joint>` as [`UrdfJoint`] (its values were checked finite by the conversion, or are off
/// the chain and only carried).
fn urdf_joint(j: &urdf_rs::Joint) -> UrdfJoint {
    let kind = match j.joint_type {
        _ if j.mimic.is_some() => None,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => Some(JointKind::Revolute),
        urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
        _ => None,
    };
    let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
    let largest = a.amax();
    let unit = if largest > 0.0 {
        normalize(a / largest)
    } else {
        a
    };
    UrdfJoint {
        name: j.name.clone(),
        parent: j.parent.link.clone(),
        child: j.child.link.clone(),
        kind,
        origin: Pose6 {
            xyz: [
                j.origin.xyz[0] * 1000.0,
                j.origin.xyz[1] * 1000.0,
                j.origin.xyz[2] * 1000.0,
            ],
            rpy: j.origin.rpy.0,
        },
        axis: [unit.x, unit.y, unit.z],
    }
}

struct Mdh {
    joints: Vec<MdhJoint>,
    tool: Pose6,
    base: Option<Pose6>,
    /// MDH frame `i` of every joint at `q = 0`, in the base link.
    frames: Vec<Rigid>,
}

/// Adds the `<inertial>` of link `link` (its frame `frame` in the base link, at `q = 0`) and,
/// through joints off the chain (`on_chain` false), of the links hanging from it, to `acc`:
/// (mass in kg, first moment in kg mm, whether some link had a positive mass).
fn add_inertials(
    tree: &Tree<'_>,
    link: &str,
    frame: &Rigid,
    on_chain: &dyn Fn(usize) -> bool,
    acc: &mut (f64, Vector3<f64>, bool),
) {
    if let Some(l) = tree.robot.links.iter().find(|l| l.name == link) {
        let m = l.inertial.mass.value;
        let xyz = &l.inertial.origin.xyz;
        if m.is_finite() && m > 0.0 && xyz.iter().all(|v| v.is_finite()) {
            let c = frame.compose(&Rigid::from_urdf(xyz, &[0.0; 3])).p;
            acc.0 += m;
            acc.1 += c * m;
            acc.2 = true;
        }
    }
    for &k in tree.children.get(link).map(Vec::as_slice).unwrap_or(&[]) {
        if !on_chain(k) {
            let j = &tree.robot.joints[k];
            if j.origin
                .xyz
                .iter()
                .chain(j.origin.rpy.iter())
                .all(|v| v.is_finite())
            {
                let f = frame.compose(&Rigid::from_urdf(&j.origin.xyz, &j.origin.rpy));
                add_inertials(tree, &j.child.link, &f, on_chain, acc);
            }
        }
    }
}

/// The MDH frames of the axis lines, and the rows read off them.
fn to_mdh(
    axes: &mut [AxisLine],
    tip: &Rigid,
    opts: &UrdfOptions,
    notes: &mut Vec<String>,
) -> Result<Mdh, UrdfErrorKind> {
    let n = axes.len();
    let hayati = opts.beta_placement == BetaPlacement::Hayati;
    let tol = if opts.parallel_tolerance.is_finite() {
        opts.parallel_tolerance.max(0.0)
    } else {
        1e-3
    };

    // Frame 0: the base link itself when axis 1 is normal to its x axis and meets it.
    let (z1, p1) = (axes[0].z, axes[0].p);
    let meets = z1.x.abs() <= BASE_DIR_EPS && (p1.z * z1.y - p1.y * z1.z).abs() <= BASE_DIST_EPS;
    let (frame0, base) = if meets {
        (Rigid::identity(), None)
    } else {
        let o = p1 - z1 * p1.dot(&z1);
        let x = perp_unit(&Vector3::x(), &z1)
            .or_else(|| perp_unit(&Vector3::y(), &z1))
            .unwrap_or_else(Vector3::x);
        let f = Rigid::from_axes(x, z1, o);
        notes.push(format!(
            "base: the base link x axis does not meet axis 1 (`{}`) at a right angle, so MDH row 1 cannot express it; frame 0 is put on axis 1 and the base transform (6 parameters) holds the rest",
            axes[0].name
        ));
        (f, Some(f.to_pose6()))
    };

    let mut frames: Vec<Rigid> = Vec::with_capacity(n + 1);
    frames.push(frame0);
    let mut beta = std::vec![false; n];
    for i in 0..n {
        let x_ref = frames[i].r.column(0).into_owned();
        let zi = axes[i].z;
        let (o, x) = if i + 1 < n {
            let (zn, pn) = (axes[i + 1].z, axes[i + 1].p);
            let cross = zi.cross(&zn);
            let dot = zi.dot(&zn);
            let tilt = libm::atan2(crate::float::norm(&cross), dot.abs());
            if tilt <= tol {
                // Nominally parallel: o_i at the URDF joint origin (the file's own split of the
                // offsets along the parallel axes is kept), x_i towards axis i+1.
                beta[i + 1] = true;
                let o = axes[i].p;
                let t = (o - pn).dot(&zi) / zn.dot(&zi);
                let q = pn + zn * t;
                let w = q - o;
                let w = w - zi * w.dot(&zi);
                let mut x = if crate::float::norm(&w) > COINCIDENT_EPS {
                    normalize(w)
                } else {
                    perp_unit(&x_ref, &zi).unwrap_or(x_ref)
                };
                if x.dot(&x_ref) < -SIGN_EPS {
                    x = -x;
                }
                if tilt > 0.0 {
                    if hayati {
                        notes.push(format!(
                            "joints `{}` and `{}` are parallel to within {tilt:e} rad: the nominal beta of joint {} carries the tilt",
                            axes[i].name, axes[i + 1].name, i + 2
                        ));
                    } else if tilt <= PAPER_TILT_MAX {
                        // Without a beta in front of joint i+1, axis i+1 must be normal to x_i.
                        let z_model = normalize(zn - x * zn.dot(&x));
                        notes.push(format!(
                            "joints `{}` and `{}` are parallel to within {tilt:e} rad: BetaPlacement::Paper cannot carry the tilt; dropped (axis of `{}` turned by {:e} rad)",
                            axes[i].name,
                            axes[i + 1].name,
                            axes[i + 1].name,
                            libm::atan2(crate::float::norm(&z_model.cross(&zn)), z_model.dot(&zn))
                        ));
                        axes[i + 1].z = z_model;
                        // The model's axis i+1 passes through q, on the true one.
                        axes[i + 1].p = q;
                    } else {
                        return Err(UrdfErrorKind::PaperTilt {
                            first: axes[i].name.clone(),
                            second: axes[i + 1].name.clone(),
                            tilt,
                        });
                    }
                }
                (o, x)
            } else {
                if tilt < COMMON_NORMAL_TILT_MIN {
                    return Err(UrdfErrorKind::NearlyParallel {
                        first: axes[i].name.clone(),
                        second: axes[i + 1].name.clone(),
                        tilt,
                        tolerance: tol,
                    });
                }
                // Common normal between the two lines.
                let w0 = axes[i].p - pn;
                let (d, e) = (zi.dot(&w0), zn.dot(&w0));
                let den = 1.0 - dot * dot;
                let s = (dot * e - d) / den;
                let u = (e - dot * d) / den;
                let o = axes[i].p + zi * s;
                let foot = pn + zn * u;
                let mut x = normalize(cross);
                let c = x.dot(&x_ref);
                if c < -SIGN_EPS || (c.abs() <= SIGN_EPS && (foot - o).dot(&x) < 0.0) {
                    x = -x;
                }
                (o, x)
            }
        } else {
            // Last joint: origin at the URDF joint origin, x_N along x_(N-1); the rest of the tip
            // pose is the tool.
            let o = axes[i].p;
            let x = perp_unit(&x_ref, &zi)
                .or_else(|| perp_unit(&Vector3::x(), &zi))
                .or_else(|| perp_unit(&Vector3::y(), &zi))
                .unwrap_or(x_ref);
            (o, x)
        };
        frames.push(Rigid::from_axes(x, zi, o));
    }

    let mut joints = Vec::with_capacity(n);
    for i in 0..n {
        let rel = frames[i].relative(&frames[i + 1]);
        let with_beta = beta[i];
        let j = read_row(&rel, with_beta && hayati, &axes[i].name)?;
        let (a, alpha, beta_v, theta, d) = j;
        joints.push(MdhJoint {
            kind: axes[i].kind,
            a,
            d,
            alpha,
            theta,
            beta: with_beta.then_some(beta_v),
            limits: axes[i].limits,
            mass: None,
            compliance: None,
        });
    }
    let tool = frames[n].relative(tip).to_pose6();
    frames.remove(0);
    Ok(Mdh {
        joints,
        tool,
        base,
        frames,
    })
}

/// `(a, alpha, beta, theta, d)` of `rel = Rx(alpha) Tx(a) [Ry(beta)] Rz(theta) Tz(d)`
/// (the Hayati form when `hayati_beta`, else beta = 0), with a check that `rel` has that form.
fn read_row(
    rel: &Rigid,
    hayati_beta: bool,
    name: &str,
) -> Result<(f64, f64, f64, f64, f64), UrdfErrorKind> {
    let z = rel.r.column(2).into_owned();
    let p = rel.p;
    let alpha = libm::atan2(-z.y, z.z);
    let beta = if hayati_beta {
        libm::atan2(z.x, libm::hypot(z.y, z.z))
    } else {
        0.0
    };
    let residual_dir = if hayati_beta { 0.0 } else { z.x.abs() };
    let zyz = z.y * z.y + z.z * z.z;
    let d = (p.y * z.y + p.z * z.z) / zyz;
    let a = p.x - d * z.x;
    let residual_pos = (p.y * z.z - p.z * z.y).abs() / crate::float::sqrt(zyz);
    let m = ry(beta).transpose() * rx(alpha).transpose() * rel.r;
    let theta = libm::atan2(m[(1, 0)], m[(0, 0)]);
    let scale = 1.0 + crate::float::norm(&p);
    let residual = residual_dir.max(residual_pos / scale);
    // NaN (from overflowing input) fails too.
    if residual.is_nan() || residual > 1e-12 {
        return Err(UrdfErrorKind::Residual {
            joint: name.to_owned(),
            residual: residual_dir.max(residual_pos),
        });
    }
    Ok((a, alpha, beta, theta, d))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_round_trip_near_gimbal() {
        for rpy in [
            [0.3, 0.2, -1.0],
            [0.3, core::f64::consts::FRAC_PI_2, -1.0],
            [0.3, -core::f64::consts::FRAC_PI_2 + 1e-9, 2.0],
            [3.0, core::f64::consts::FRAC_PI_2 - 3e-8, -3.0],
        ] {
            let r = rpy_matrix(&rpy);
            let back = rpy_matrix(&matrix_rpy(&r));
            assert!(
                (r - back).abs().max() < 1e-15,
                "{rpy:?}: {}",
                (r - back).abs().max()
            );
        }
    }
}
