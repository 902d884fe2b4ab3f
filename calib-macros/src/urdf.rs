//! `urdf: "file.urdf";` input: the file is read at expansion time, relative to the crate's
//! manifest directory, converted by calib's URDF import (`calib::urdf`, the same code the
//! run-time path uses), and its numbers checked for plausibility.

use calib::nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};
use calib::urdf::{UrdfChain, UrdfErrorKind, UrdfOptions};
use calib::JointKind;
use calib::{BetaPlacement, Pose6};
use proc_macro2::Span;
use syn::LitStr;

use crate::model::{Errors, Robot};
use crate::plausible::{shown, Guard};

/// The link names given with the URDF, with their literals (for error spans).
pub(crate) struct Links<'a> {
    pub(crate) base: Option<&'a LitStr>,
    pub(crate) tip: Option<&'a LitStr>,
}

/// Loads and converts the URDF named by `path`, and checks the plausibility of its numbers with
/// `guard`; `tool` (if given) is appended after the tip link's frame.
pub(crate) fn load(
    path: &LitStr,
    manifest_dir: Option<&str>,
    links: Links<'_>,
    placement: BetaPlacement,
    tool: Option<Pose6>,
    guard: Guard,
    errors: &mut Errors,
) -> Option<Robot> {
    let rel = path.value();
    let full = match manifest_dir {
        Some(dir) => std::path::Path::new(dir).join(&rel),
        None => std::path::PathBuf::from(&rel),
    };
    if !full.is_file() {
        errors.push(
            path.span(),
            format!("URDF file `{rel}` not found (the path is relative to the directory of the crate's Cargo.toml)"),
        );
        return None;
    }
    let mut opts = UrdfOptions::default().with_beta_placement(placement);
    if let Some(b) = links.base {
        opts = opts.with_base_link(&b.value());
    }
    if let Some(t) = links.tip {
        opts = opts.with_tip_link(&t.value());
    }
    let chain = match UrdfChain::from_file(&full, &opts) {
        Ok(c) => c,
        Err(e) => {
            // Point at the link literal when a link name is wrong, at the path otherwise.
            let span = match e.kind() {
                UrdfErrorKind::UnknownLink { role: "base", .. } => links.base.map(LitStr::span),
                UrdfErrorKind::UnknownLink { role: "tip", .. } => links.tip.map(LitStr::span),
                _ => None,
            }
            .unwrap_or_else(|| path.span());
            errors.push(span, format!("URDF `{rel}`: {e}"));
            return None;
        }
    };
    check_urdf_chain(&chain, &rel, path.span(), guard, errors);
    let tool = match tool {
        Some(extra) => compose(&chain.tool, &extra),
        None => chain.tool,
    };
    Some(Robot {
        joints: chain.joints,
        tool,
        base: chain.base,
        placement: chain.beta_placement,
        joint_names: chain.joint_names,
        source: format!(
            "the URDF `{rel}` (links `{}` to `{}`)",
            chain.base_link, chain.tip_link
        ),
        files: vec![full.display().to_string()],
    })
}

fn iso(p: &Pose6) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

/// `a * b` as a `Pose6` (translation, roll-pitch-yaw).
fn compose(a: &Pose6, b: &Pose6) -> Pose6 {
    let t = iso(a) * iso(b);
    let (r, p, y) = t.rotation.euler_angles();
    let v: Vector3<f64> = t.translation.vector;
    Pose6 {
        xyz: [v.x, v.y, v.z],
        rpy: [r, p, y],
    }
}

/// The plausibility of a URDF's converted chain, in the file's units (m, rad); errors go on
/// `span` (the path literal) and name the URDF joint.
fn check_urdf_chain(chain: &UrdfChain, rel: &str, span: Span, guard: Guard, errors: &mut Errors) {
    let cause = "millimetres in the file, whose lengths are metres? or nearly parallel axes whose common normal lies far away?";
    let length = |place: &str, mm: f64, errors: &mut Errors| {
        let place = format!("URDF `{rel}`, {place}");
        guard.length(
            span,
            &place,
            mm,
            &format!("{} m", shown(mm / 1000.0)),
            cause,
            errors,
        );
    };
    for (i, (j, name)) in chain.joints.iter().zip(&chain.joint_names).enumerate() {
        let row = i + 1;
        length(&format!("joint `{name}` (MDH row {row}), `a`"), j.a, errors);
        length(&format!("joint `{name}` (MDH row {row}), `d`"), j.d, errors);
        if j.kind == JointKind::Revolute {
            for lim in j.limits {
                guard.limit(
                    span,
                    &format!("URDF `{rel}`, joint `{name}`"),
                    lim,
                    "in the file, whose angles are radians",
                    errors,
                );
            }
        }
    }
    let frames = [
        (
            Some(&chain.tool),
            format!("the tool (tip link `{}`)", chain.tip_link),
        ),
        (chain.base.as_ref(), "the base transform".to_string()),
    ];
    for (pose, what) in frames {
        if let Some(p) = pose {
            for (axis, mm) in ["x", "y", "z"].iter().zip(p.xyz) {
                length(&format!("{what}, `{axis}`"), mm, errors);
            }
        }
    }
}
