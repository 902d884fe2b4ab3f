//! URDF output: a model written as a URDF ([`to_urdf`]), and a vendor's URDF with the
//! calibrated joint origins written into it ([`patch`]).

use core::fmt::Write as _;
use std::path::Path;

use calib::rng::Rng;
use calib::urdf::{UrdfChain, UrdfJoint, UrdfOptions};
use calib::{BetaPlacement, JointKind, JointVector, Kinematics, MdhJoint, Pose6};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};

use crate::dispatch::with_robot;
use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::xml::{self, escape as esc};

fn rx(a: f64) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::identity(),
        Rotation3::from_axis_angle(&Vector3::x_axis(), a),
    )
}
fn ry(a: f64) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::identity(),
        Rotation3::from_axis_angle(&Vector3::y_axis(), a),
    )
}
fn rz(a: f64) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::identity(),
        Rotation3::from_axis_angle(&Vector3::z_axis(), a),
    )
}
fn tr(x: f64, y: f64, z: f64) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(Translation3::new(x, y, z), Rotation3::identity())
}
pub(crate) fn pose6(p: &Pose6) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

/// Splits the link transform of a joint as `pre * motion(q) * post`, motion being `Rz(q)`
/// (revolute) or `Tz(q)` (prismatic), as the library's chain does.
fn split_link(
    j: &MdhJoint,
    placement: BetaPlacement,
) -> (IsometryMatrix3<f64>, IsometryMatrix3<f64>) {
    let beta = j.beta.unwrap_or(0.0);
    let mut pre = rx(j.alpha) * tr(j.a, 0.0, 0.0);
    if placement == BetaPlacement::Hayati {
        pre *= ry(beta);
    }
    pre *= rz(j.theta);
    let mut post = IsometryMatrix3::identity();
    match j.kind {
        JointKind::Prismatic => pre *= tr(0.0, 0.0, j.d),
        JointKind::Revolute => post = tr(0.0, 0.0, j.d),
    }
    if placement == BetaPlacement::Paper {
        post *= ry(beta);
    }
    (pre, post)
}

/// The `xyz` (m) and `rpy` (rad) attribute values of an origin given in mm, each number in
/// its shortest round-trip form (`1e-7`, `0.51`, `0.0`).
fn origin_values(t: &IsometryMatrix3<f64>) -> (String, String) {
    let p = t.translation.vector / 1000.0;
    let (r, pi, y) = t.rotation.euler_angles();
    // `+ 0.0` writes -0 as 0.
    let (p, r, pi, y) = (p.map(|v| v + 0.0), r + 0.0, pi + 0.0, y + 0.0);
    (
        format!("{:?} {:?} {:?}", p.x, p.y, p.z),
        format!("{r:?} {pi:?} {y:?}"),
    )
}

/// An `<origin>` element of an origin given in mm.
fn origin(t: &IsometryMatrix3<f64>) -> String {
    let (xyz, rpy) = origin_values(t);
    format!("<origin xyz=\"{xyz}\" rpy=\"{rpy}\"/>")
}

/// The URDF of a model: link frames after each joint's motion, lengths in metres.
///
/// Joint `i` has origin `post_(i-1) * pre_i` (the base transform in front of joint 1 when
/// the model has one, as a fixed joint from a `world` link), axis z; the tool is a fixed joint
/// with origin `post_N * tool`. Joint and link names are the model's when it has them.
pub(crate) fn to_urdf(m: &RobotModel) -> String {
    let name = m.robot.as_deref().unwrap_or("calibrated_robot");
    let base_link = m.base_link.clone().unwrap_or_else(|| "base_link".into());
    let tool_link = m.tool_link.clone().unwrap_or_else(|| "tool".into());
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<!-- Written by calib from an MDH model ({} beta placement). Lengths in m, angles in rad. \
         Effort and velocity limits are not part of the model and are written as 0. -->",
        match m.beta_placement {
            BetaPlacement::Paper => "paper",
            BetaPlacement::Hayati => "hayati",
        }
    );
    let _ = writeln!(s, "<robot name=\"{}\">", esc(name));
    if let Some(b) = &m.base {
        let _ = writeln!(s, "  <link name=\"world\"/>");
        let _ = writeln!(
            s,
            "  <joint name=\"world_to_{0}\" type=\"fixed\">\n    <parent link=\"world\"/>\n    <child link=\"{0}\"/>\n    {1}\n  </joint>",
            esc(&base_link),
            origin(&pose6(b))
        );
    }
    let _ = writeln!(s, "  <link name=\"{}\"/>", esc(&base_link));
    let mut parent = base_link;
    let mut carry = IsometryMatrix3::identity();
    for (i, j) in m.joints.iter().enumerate() {
        let (pre, post) = split_link(j, m.beta_placement);
        let jname = m.joint_label(i);
        let child = m
            .link_names
            .get(i)
            .cloned()
            .flatten()
            .unwrap_or_else(|| format!("link{}", i + 1));
        let unlimited = !j.limits[0].is_finite() || !j.limits[1].is_finite();
        let kind = match (j.kind, unlimited) {
            (JointKind::Prismatic, _) => "prismatic",
            (JointKind::Revolute, true) => "continuous",
            (JointKind::Revolute, false) => "revolute",
        };
        let scale = if j.kind == JointKind::Prismatic {
            1e-3
        } else {
            1.0
        };
        let _ = writeln!(s, "  <link name=\"{}\"/>", esc(&child));
        let _ = writeln!(
            s,
            "  <joint name=\"{}\" type=\"{kind}\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    {}\n    <axis xyz=\"0 0 1\"/>",
            esc(&jname),
            esc(&parent),
            esc(&child),
            origin(&(carry * pre))
        );
        if !unlimited || j.kind == JointKind::Prismatic {
            let _ = writeln!(
                s,
                "    <limit lower=\"{}\" upper=\"{}\" effort=\"0\" velocity=\"0\"/>",
                j.limits[0] * scale,
                j.limits[1] * scale
            );
        }
        let _ = writeln!(s, "  </joint>");
        carry = post;
        parent = child;
    }
    let _ = writeln!(s, "  <link name=\"{}\"/>", esc(&tool_link));
    let _ = writeln!(
        s,
        "  <joint name=\"{0}_joint\" type=\"fixed\">\n    <parent link=\"{1}\"/>\n    <child link=\"{0}\"/>\n    {2}\n  </joint>",
        esc(&tool_link),
        esc(&parent),
        origin(&(carry * pose6(&m.tool)))
    );
    let _ = writeln!(s, "</robot>");
    s
}

/// Name of the link (and, with `_joint`, of the fixed joint) [`patch`] adds for an identified
/// tool point.
pub(crate) const TOOL_LINK: &str = "calibrated_tool";
/// Name of the link (and, with `_joint`, of the fixed joint) [`patch`] adds for the model's
/// base frame (the measurement frame of an identified base).
pub(crate) const BASE_LINK: &str = "calibrated_base";

/// Largest tilt (rad) and offset (mm) between a vendor joint axis and the model's nominal
/// axis that [`patch`] takes as the same axis (rounding in the file, e.g. JAKA's `1.5708`);
/// beyond, the file describes another robot (or other frames) than the model.
const AXIS_TILT_MAX: f64 = 1e-3;
const AXIS_OFFSET_MAX_MM: f64 = 0.1;

/// Largest distance (mm, rad) of a model's joint frame from the file's when the model has no
/// nominal section: the default bounds of `calib identify` on a deviation.
const MODEL_OFFSET_MAX_MM: f64 = 20.0;
const MODEL_TILT_MAX: f64 = 3.0 * core::f64::consts::PI / 180.0;

/// A vendor origin is kept byte for byte, and no tool or base element is added, when the
/// calibrated frame is within these of the file's (mm, rad): rounding is not a change.
const SAME_MM: f64 = 1e-10;
const SAME_RAD: f64 = 1e-13;

/// Tolerance of the read-back check of the patched file (mm over the tool position, rad over
/// its orientation).
pub(crate) const CHECK_MM: f64 = 1e-9;
pub(crate) const CHECK_RAD: f64 = 1e-9;

/// Axes within this (rad) of parallel are read back as parallel pairs.
const READ_BACK_PARALLEL: f64 = 0.05;

/// Configurations of the read-back check.
const CHECK_POSES: usize = 1000;

/// What [`patch`] made.
pub(crate) struct Patched {
    /// The patched file.
    pub(crate) text: String,
    /// The joints whose origin was rewritten.
    pub(crate) changed: Vec<String>,
    /// The links added ([`TOOL_LINK`], [`BASE_LINK`]).
    pub(crate) added: Vec<&'static str>,
    /// Largest tool position (mm) and orientation (rad) difference between the patched file,
    /// read back with calib's URDF import, and the model, over the check's configurations.
    pub(crate) check: (f64, f64),
    /// Largest tilt (rad) and offset (mm) between a vendor axis and the model's nominal one.
    pub(crate) axis_mismatch: (f64, f64),
}

/// The angle (rad) of a rotation, accurate near 0 too (`acos` of the trace, as
/// `Rotation3::angle`, resolves only about 1e-8 there).
fn angle(r: &Rotation3<f64>) -> f64 {
    let m = r.matrix();
    let s = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    );
    (0.5 * s.norm()).atan2(0.5 * (m.trace() - 1.0))
}

/// The angle (rad) between two vectors, accurate near 0 too.
fn between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// The position (mm) and rotation (rad) differences of two frames.
fn difference(a: &IsometryMatrix3<f64>, b: &IsometryMatrix3<f64>) -> (f64, f64) {
    let d = a.inverse() * b;
    (d.translation.vector.norm(), angle(&d.rotation))
}

fn same(a: &IsometryMatrix3<f64>, b: &IsometryMatrix3<f64>, mm: f64, rad: f64) -> bool {
    let (p, r) = difference(a, b);
    p <= mm && r <= rad
}

/// Frame of each joint's motion at `q = 0` (MDH frame `i` before `Rz(q)` / `Tz(q)`, base not
/// included), and the last joint's `post` (what follows its motion).
fn motion_frames(m: &RobotModel) -> (Vec<IsometryMatrix3<f64>>, IsometryMatrix3<f64>) {
    let mut t = IsometryMatrix3::identity();
    let mut frames = Vec::with_capacity(m.joints.len());
    let mut last = IsometryMatrix3::identity();
    for j in &m.joints {
        let (pre, post) = split_link(j, m.beta_placement);
        t *= pre;
        frames.push(t);
        t *= post;
        last = post;
    }
    (frames, last)
}

/// `e` (a vendor joint frame in the model's frame of its motion) made to turn exactly about
/// the model's axis: its rotation takes `axis` onto z, and for a revolute joint its origin
/// lies on z. Returns the corrected frame with the tilt (rad) and offset (mm) removed.
fn onto_axis(
    e: &IsometryMatrix3<f64>,
    axis: &[f64; 3],
    kind: JointKind,
) -> (IsometryMatrix3<f64>, f64, f64) {
    let v = e.rotation * Vector3::from(*axis);
    let z = Vector3::z();
    let tilt = between(&v, &z);
    let fix = Rotation3::rotation_between(&v, &z).unwrap_or_else(Rotation3::identity);
    let mut p = e.translation.vector;
    let offset = match kind {
        JointKind::Revolute => {
            let o = p.xy().norm();
            p.x = 0.0;
            p.y = 0.0;
            o
        }
        JointKind::Prismatic => 0.0,
    };
    (
        IsometryMatrix3::from_parts(Translation3::from(p), fix * e.rotation),
        tilt,
        offset,
    )
}

/// The run-time model of a converted URDF chain.
pub(crate) fn model_of_chain(c: &UrdfChain) -> RobotModel {
    RobotModel {
        robot: Some(c.robot_name.clone()),
        joint_names: c.joint_names.iter().cloned().map(Some).collect(),
        link_names: vec![None; c.joints.len()],
        base_link: Some(c.base_link.clone()),
        tool_link: Some(c.tip_link.clone()),
        joints: c.joints.clone(),
        tool: c.tool,
        targets: Vec::new(),
        base: c.base,
        beta_placement: c.beta_placement,
        payload: None,
        gravity: [0.0, 0.0, -calib::STANDARD_GRAVITY],
        mass_source: None,
        mass_links: c.link_names.clone(),
        identification: None,
        nominal: None,
    }
}

fn pose_difference_n<const N: usize, const P: usize>(
    a: &RobotModel,
    b: &RobotModel,
    poses: usize,
) -> Result<(f64, f64)> {
    let (ca, cb) = (a.chain::<N, P>()?, b.chain::<N, P>()?);
    let mut rng = Rng::seed_from_u64(29);
    let mut worst = (0.0f64, 0.0f64);
    for _ in 0..poses {
        let q = JointVector::<N>::from_fn(|i, _| {
            let [lo, hi] = a.joints[i].limits;
            let (lo, hi) = if lo.is_finite() && hi.is_finite() {
                (lo, hi)
            } else {
                (-core::f64::consts::PI, core::f64::consts::PI)
            };
            rng.uniform(lo, hi)
        });
        let (p, r) = difference(&ca.pose(&q), &cb.pose(&q));
        worst = (worst.0.max(p), worst.1.max(r));
    }
    Ok(worst)
}

/// The largest tool position (mm) and orientation (rad) difference between two models of the
/// same structure over `poses` seeded random configurations inside `a`'s limits.
fn pose_difference(a: &RobotModel, b: &RobotModel, poses: usize) -> Result<(f64, f64)> {
    with_robot!(a, pose_difference_n(a, b, poses))
}

/// Joint frames at `q = 0` along a URDF path, starting from `start`: for each movable joint,
/// the product of the fixed origins before it (since the previous movable joint's child) and
/// its frame; then the fixed origins after the last one.
struct PathFrames {
    fixed_before: Vec<IsometryMatrix3<f64>>,
    frames: Vec<IsometryMatrix3<f64>>,
    fixed_after: IsometryMatrix3<f64>,
}

fn path_frames(path: &[UrdfJoint]) -> PathFrames {
    let mut t = IsometryMatrix3::identity();
    let mut since = IsometryMatrix3::identity();
    let mut out = PathFrames {
        fixed_before: Vec::new(),
        frames: Vec::new(),
        fixed_after: IsometryMatrix3::identity(),
    };
    for j in path {
        let o = pose6(&j.origin);
        t *= o;
        if j.kind.is_some() {
            out.fixed_before.push(since);
            out.frames.push(t);
            since = IsometryMatrix3::identity();
        } else {
            since *= o;
        }
    }
    out.fixed_after = since;
    out
}

/// The vendor URDF `vendor` (its text `text`) with the joint origins of `model`, a calibrated
/// model of the robot it describes, and a [`TOOL_LINK`] / [`BASE_LINK`] where the model's tool
/// point / base frame differs from the file's.
///
/// The model's frames are mapped onto the file's through its nominal model (its [nominal]
/// section, else the file's own conversion): each vendor joint frame keeps its place relative
/// to the nominal MDH frame of its joint, which the calibration then moves. Everything but the
/// rewritten `xyz` / `rpy` values and the added elements is kept byte for byte. The result is
/// read back with calib's URDF import and checked against the model (geometry only: a URDF
/// cannot hold compliance) to [`CHECK_MM`] / [`CHECK_RAD`] over 1000 configurations.
pub(crate) fn patch(model: &RobotModel, vendor: &Path, text: &str) -> Result<Patched> {
    let source = vendor.display().to_string();
    let fail = |msg: String| CliError::new(format!("{source}: {msg}"));
    let opts = UrdfOptions {
        base_link: model.base_link.clone(),
        tip_link: model.tool_link.clone(),
        ..UrdfOptions::default()
    }
    .with_beta_placement(model.beta_placement);
    let chain = UrdfChain::from_urdf_str(text.trim_start_matches('\u{feff}'), &opts)
        .map_err(|e| fail(e.to_string().replacen("<string>: ", "", 1)))?;
    let n = model.dof();
    let chain_desc = format!(
        "the chain from `{}` to `{}`",
        chain.base_link, chain.tip_link
    );
    if chain.dof() != n {
        return Err(fail(format!(
            "{chain_desc} has {} movable joints, the model {n}: not this model's robot (name its links with the model's base_link / tool_link)",
            chain.dof()
        )));
    }
    for (i, (mj, vj)) in model.joints.iter().zip(&chain.joints).enumerate() {
        let name = &chain.joint_names[i];
        if let Some(Some(own)) = model.joint_names.get(i) {
            if own != name {
                return Err(fail(format!(
                    "joint {} is `{name}` in {chain_desc}, `{own}` in the model (file: {}; model: {})",
                    i + 1,
                    chain.joint_names.join(", "),
                    (0..n).map(|k| model.joint_label(k)).collect::<Vec<_>>().join(", ")
                )));
            }
        }
        if mj.kind != vj.kind {
            return Err(fail(format!(
                "joint {} (`{name}`) is {:?} in the file, {:?} in the model",
                i + 1,
                vj.kind,
                mj.kind
            )));
        }
    }
    // The file's elements, and no calibrated link already there.
    let body_start = text.len() - text.trim_start_matches('\u{feff}').len();
    let elements = xml::scan(&text[body_start..], &source)?;
    let at = |r: &core::ops::Range<usize>| r.start + body_start..r.end + body_start;
    let robot = elements
        .iter()
        .position(|e| e.parent.is_none() && e.name == "robot")
        .ok_or_else(|| fail("no <robot> element".into()))?;
    let body = &text[body_start..];
    for link in [TOOL_LINK, BASE_LINK] {
        let joint = format!("{link}_joint");
        if elements.iter().any(|e| {
            e.parent == Some(robot)
                && matches!(e.name.as_str(), "link" | "joint")
                && e.attr(body, "name")
                    .is_some_and(|n| n == link || n == joint)
        }) {
            return Err(fail(format!(
                "it already has a `{link}`: patch the vendor's original file"
            )));
        }
    }
    // Frames, all in the vendor's base link at q = 0 (mm).
    let vendor_model = model_of_chain(&chain);
    let nominal = model.nominal.as_deref().unwrap_or(&vendor_model);
    if !nominal.same_structure(model) {
        return Err(fail(
            "the model's [nominal] section has another structure than the model".into(),
        ));
    }
    let b_v = chain
        .base
        .as_ref()
        .map_or_else(IsometryMatrix3::identity, pose6);
    let (lam_nom, _) = motion_frames(nominal);
    let (lam_cal, post_cal) = motion_frames(model);
    // Without its nominal model, a model is taken as a calibration of the file's robot only
    // when its frames are near the file's.
    if model.nominal.is_none() {
        for (i, (a, b)) in lam_nom.iter().zip(&lam_cal).enumerate() {
            let (mm, rad) = difference(a, b);
            if mm > MODEL_OFFSET_MAX_MM || rad > MODEL_TILT_MAX {
                return Err(fail(format!(
                    "joint {} (`{}`): the model's frame is {mm:.3} mm and {:.3} deg from the file's: not a calibration of this robot (a model written by `calib identify` carries its nominal model, which is then used)",
                    i + 1,
                    chain.joint_names[i],
                    rad.to_degrees()
                )));
            }
        }
    }
    let pf = path_frames(&chain.path);
    let movable: Vec<&UrdfJoint> = chain.path.iter().filter(|j| j.kind.is_some()).collect();
    let mut h = Vec::with_capacity(n);
    let mut mismatch = (0.0f64, 0.0f64);
    for i in 0..n {
        let raw = lam_nom[i].inverse() * b_v.inverse() * pf.frames[i];
        let (e, tilt, offset) = onto_axis(&raw, &movable[i].axis, model.joints[i].kind);
        if tilt > AXIS_TILT_MAX || offset > AXIS_OFFSET_MAX_MM {
            return Err(fail(format!(
                "joint {} (`{}`): the file's axis is {:.4} deg and {:.4} mm away from the model's nominal axis: the file describes another robot, or other frames, than the model's nominal one (identify with --urdf on this file to use its frames)",
                i + 1,
                movable[i].name,
                tilt.to_degrees(),
                offset
            )));
        }
        mismatch = (mismatch.0.max(tilt), mismatch.1.max(offset));
        h.push(b_v * lam_cal[i] * e);
    }
    // New origins of the movable joints.
    let mut origins = Vec::with_capacity(n);
    for i in 0..n {
        let parent = if i == 0 {
            IsometryMatrix3::identity()
        } else {
            h[i - 1]
        };
        origins.push(pf.fixed_before[i].inverse() * parent.inverse() * h[i]);
    }
    // The tool point, relative to the last movable joint's child link.
    let tool = h[n - 1].inverse() * b_v * lam_cal[n - 1] * post_cal * pose6(&model.tool);
    let add_tool = !same(&tool, &pf.fixed_after, SAME_MM, SAME_RAD);
    // The model's base frame, relative to the file's root link.
    let b_cal = model
        .base
        .as_ref()
        .map_or_else(IsometryMatrix3::identity, pose6);
    let k = b_cal * b_v.inverse();
    let add_base = !same(&k, &IsometryMatrix3::identity(), SAME_MM, SAME_RAD);
    let mut above = IsometryMatrix3::identity();
    if add_base {
        if let Some(j) = chain.above_base.iter().find(|j| j.kind.is_some()) {
            return Err(fail(format!(
                "the model has its own base frame, but joint `{}` between the root `{}` and the base link `{}` moves: no fixed frame can be put above the base",
                j.name, chain.root_link, chain.base_link
            )));
        }
        for j in &chain.above_base {
            above *= pose6(&j.origin);
        }
    }

    // Edits of the text: (range, replacement), applied back to front.
    let mut edits: Vec<(core::ops::Range<usize>, String)> = Vec::new();
    let mut changed = Vec::new();
    for (vj, o) in movable.iter().zip(&origins) {
        if same(o, &pose6(&vj.origin), SAME_MM, SAME_RAD) {
            continue;
        }
        let Some(ji) = elements.iter().position(|e| {
            e.parent == Some(robot) && e.name == "joint" && e.attr(body, "name") == Some(&vj.name)
        }) else {
            return Err(fail(format!(
                "no <joint name=\"{}\"> element found",
                vj.name
            )));
        };
        let (xyz, rpy) = origin_values(o);
        let joint = &elements[ji];
        match elements
            .iter()
            .position(|e| e.parent == Some(ji) && e.name == "origin")
        {
            Some(oi) => {
                let e = &elements[oi];
                for (name, value) in [("xyz", &xyz), ("rpy", &rpy)] {
                    match e.attrs.iter().find(|a| a.name == name) {
                        Some(a) => edits.push((at(&a.value), value.clone())),
                        None => {
                            let after_name = e.start_tag.start + 1 + "origin".len();
                            edits.push((
                                at(&(after_name..after_name)),
                                format!(" {name}=\"{value}\""),
                            ));
                        }
                    }
                }
            }
            None => {
                let pos = joint.start_tag.end;
                let indent = indent_of(body, joint.start_tag.start);
                edits.push((
                    at(&(pos..pos)),
                    format!(
                        "{}{indent}  <origin xyz=\"{xyz}\" rpy=\"{rpy}\"/>",
                        newline(body)
                    ),
                ));
            }
        }
        changed.push(vj.name.clone());
    }
    let mut added = Vec::new();
    let mut block = String::new();
    let nl = newline(body);
    let mut element = |link: &str,
                       parent: &str,
                       child: &str,
                       what: &str,
                       t: &IsometryMatrix3<f64>| {
        let (xyz, rpy) = origin_values(t);
        let _ = write!(
            block,
            "  <!-- calib: {what} -->{nl}  <link name=\"{link}\"/>{nl}  <joint name=\"{link}_joint\" type=\"fixed\">{nl}    <parent link=\"{}\"/>{nl}    <child link=\"{}\"/>{nl}    <origin xyz=\"{xyz}\" rpy=\"{rpy}\"/>{nl}  </joint>{nl}",
            esc(parent),
            esc(child)
        );
    };
    if add_base {
        element(
            BASE_LINK,
            BASE_LINK,
            &chain.root_link,
            "the model's base frame (the measurement frame of an identified base), parent of the root link",
            &(k * above.inverse()),
        );
        added.push(BASE_LINK);
    }
    if add_tool {
        let last = &movable[n - 1].child;
        element(
            TOOL_LINK,
            last,
            TOOL_LINK,
            "the calibrated tool point",
            &tool,
        );
        added.push(TOOL_LINK);
    }
    if !block.is_empty() {
        let r = &elements[robot];
        let close = body[..r.end]
            .rfind("</")
            .filter(|_| !r.empty)
            .ok_or_else(|| fail("<robot/> is empty: nothing to patch".into()))?;
        // At the start of the end tag's line when only blanks precede it there.
        let line_start = body[..close].rfind('\n').map_or(0, |p| p + 1);
        let pos = if body[line_start..close].trim().is_empty() {
            line_start
        } else {
            block.insert_str(0, nl);
            close
        };
        edits.push((at(&(pos..pos)), block));
    }
    edits.sort_by_key(|(r, _)| core::cmp::Reverse(r.start));
    let mut out = text.to_owned();
    for (r, s) in edits {
        out.replace_range(r, &s);
    }

    // Read back and check against the model's geometry.
    let check_opts = UrdfOptions {
        base_link: Some(if add_base {
            BASE_LINK.to_owned()
        } else {
            chain.base_link.clone()
        }),
        tip_link: Some(if add_tool {
            TOOL_LINK.to_owned()
        } else {
            chain.tip_link.clone()
        }),
        // Calibrated axes that were parallel are a little tilted: read as parallel pairs with a
        // Hayati beta (exact), not through their far-away common normal (which loses 1e-8 mm).
        parallel_tolerance: READ_BACK_PARALLEL,
        ..UrdfOptions::default()
    }
    .with_beta_placement(BetaPlacement::Hayati);
    let back =
        UrdfChain::from_urdf_str(out.trim_start_matches('\u{feff}'), &check_opts).map_err(|e| {
            fail(format!(
                "internal: the patched file does not read back: {e}"
            ))
        })?;
    let mut geometric = model.clone();
    for j in &mut geometric.joints {
        j.compliance = None;
    }
    geometric.nominal = None;
    let check = pose_difference(&geometric, &model_of_chain(&back), CHECK_POSES)?;
    if !(check.0 <= CHECK_MM && check.1 <= CHECK_RAD) {
        return Err(fail(format!(
            "internal: the patched file's tool pose differs from the model's by {:.3e} mm and {:.3e} rad (tolerance {CHECK_MM} mm, {CHECK_RAD} rad)",
            check.0, check.1
        )));
    }
    Ok(Patched {
        text: out,
        changed,
        added,
        check,
        axis_mismatch: mismatch,
    })
}

/// The file's line ending (`\r\n` when it has one).
fn newline(text: &str) -> &'static str {
    if text.contains("\r\n") {
        "\r\n"
    } else {
        "\n"
    }
}

/// The blanks at the start of the line holding byte `at`.
fn indent_of(text: &str, at: usize) -> &str {
    let start = text[..at].rfind('\n').map_or(0, |p| p + 1);
    let line = &text[start..at];
    &line[..line.len() - line.trim_start().len()]
}
