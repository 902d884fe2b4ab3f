//! `calib export`: a model as an MDH file (TOML / JSON) or a URDF.

use core::fmt::Write as _;
use std::path::{Path, PathBuf};

use calib::{BetaPlacement, JointKind, MdhJoint, Pose6};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};
use serde_json::json;

use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::output::{outln, print_json, write_all_atomic};
use crate::registry;

/// Arguments of `calib export`.
#[derive(Clone, Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("input").required(true).args(["model", "robot"])))]
pub(crate) struct Args {
    /// The model to export (a file written by `calib identify`, or any MDH model file).
    #[arg(long, value_name = "FILE")]
    pub(crate) model: Option<PathBuf>,
    /// Export a predefined robot instead.
    #[arg(long, value_name = "NAME")]
    pub(crate) robot: Option<String>,
    /// Write the MDH model file here (TOML, or JSON if it ends in .json).
    #[arg(long, value_name = "OUT", required_unless_present = "urdf")]
    pub(crate) mdh: Option<PathBuf>,
    /// Write a URDF here: one revolute/prismatic joint per MDH row, origins from the table.
    #[arg(long, value_name = "OUT")]
    pub(crate) urdf: Option<PathBuf>,
    /// Print one JSON object: `written` (list of paths).
    #[arg(long)]
    pub(crate) json: bool,
}

/// Runs `calib export`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let model = match (&args.model, &args.robot) {
        (Some(p), _) => RobotModel::load(p)?,
        (None, Some(name)) => registry::find(name)?,
        (None, None) => return Err(CliError::new("give --model FILE or --robot NAME")),
    };
    // Everything is produced before anything is written.
    let mut files: Vec<(&Path, String)> = Vec::new();
    if let Some(path) = &args.mdh {
        files.push((path, model.encode(path)?));
    }
    if let Some(path) = &args.urdf {
        let compliant = model.compliant_joints();
        if !compliant.is_empty() {
            crate::output::warn(&format!(
                "{}: a URDF cannot hold joint compliance: it gets the geometric part only (the compliance of joints {:?} is left out; the model file keeps it)",
                path.display(),
                compliant
            ));
        }
        files.push((path, to_urdf(&model)));
    }
    let refs: Vec<(&Path, &[u8])> = files.iter().map(|(p, t)| (*p, t.as_bytes())).collect();
    write_all_atomic(&refs)?;
    let written: Vec<String> = files.iter().map(|(p, _)| p.display().to_string()).collect();
    if args.json {
        return print_json(&json!({ "written": written }));
    }
    for w in written {
        outln!("wrote {w}");
    }
    Ok(())
}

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
fn pose6(p: &Pose6) -> IsometryMatrix3<f64> {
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

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `xyz` (m) and `rpy` (rad) attributes of an origin given in mm.
fn origin(t: &IsometryMatrix3<f64>) -> String {
    let p = t.translation.vector / 1000.0;
    let (r, pi, y) = t.rotation.euler_angles();
    // `+ 0.0` writes -0 as 0.
    let (p, r, pi, y) = (p.map(|v| v + 0.0), r + 0.0, pi + 0.0, y + 0.0);
    format!(
        "<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>",
        p.x, p.y, p.z, r, pi, y
    )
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
