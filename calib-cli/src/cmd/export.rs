//! `calib export`: a model as an MDH file (TOML / JSON) or a URDF.

use std::path::{Path, PathBuf};

use serde_json::json;

use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::output::{outln, print_json, warn, write_all_atomic};
use crate::registry;
use crate::urdf_out;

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
    /// Write a URDF here: one revolute/prismatic joint per MDH row, origins from the table
    /// (or, with --patch, the vendor's file with the calibrated origins).
    #[arg(long, value_name = "OUT")]
    pub(crate) urdf: Option<PathBuf>,
    /// Start the URDF from this vendor file and change only what the calibration changes: the
    /// origins of the chain's joints, plus a `calibrated_tool` link (fixed joint
    /// `calibrated_tool_joint`, on the last joint's link) when the model's tool point differs
    /// from the file's tip, and a `calibrated_base` root link (joint `calibrated_base_joint`)
    /// when the model's base frame differs from the file's base link. Names, meshes,
    /// inertials, limits, transmissions, comments: all kept byte for byte.
    #[arg(long, value_name = "VENDOR.urdf", requires = "urdf")]
    pub(crate) patch: Option<PathBuf>,
    /// With --patch: the chain's base link in the vendor file (default: the model's, else the
    /// file's root).
    #[arg(long, value_name = "LINK", requires = "patch")]
    pub(crate) base_link: Option<String>,
    /// With --patch: the chain's tip link in the vendor file (default: the model's, else the
    /// file's deepest leaf).
    #[arg(long, value_name = "LINK", requires = "patch")]
    pub(crate) tip_link: Option<String>,
    /// Print one JSON object: `written` (list of paths), and with --patch `patch`: `changed`
    /// (joints whose origin was rewritten), `added` (links), `check_mm` / `check_rad` (largest
    /// tool pose difference of the patched file, read back, from the model over 1000
    /// configurations), `axis_tilt_rad` / `axis_offset_mm` (largest distance of a vendor axis
    /// from the model's nominal one).
    #[arg(long)]
    pub(crate) json: bool,
}

/// Runs `calib export`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let mut model = match (&args.model, &args.robot) {
        (Some(p), _) => RobotModel::load(p)?,
        (None, Some(name)) => registry::find(name)?,
        (None, None) => return Err(CliError::new("give --model FILE or --robot NAME")),
    };
    // Everything is produced before anything is written.
    let mut files: Vec<(&Path, String)> = Vec::new();
    if let Some(path) = &args.mdh {
        files.push((path, model.encode(path)?));
    }
    let mut patched = None;
    if let Some(path) = &args.urdf {
        let compliant = model.compliant_joints();
        if !compliant.is_empty() {
            warn(&format!(
                "{}: a URDF cannot hold joint compliance: it gets the geometric part only (the compliance of joints {:?} is left out; the model file keeps it)",
                path.display(),
                compliant
            ));
        }
        match &args.patch {
            Some(vendor) => {
                if args.base_link.is_some() {
                    model.base_link.clone_from(&args.base_link);
                }
                if args.tip_link.is_some() {
                    model.tool_link.clone_from(&args.tip_link);
                }
                let text = std::fs::read_to_string(vendor).map_err(|e| {
                    CliError::new(format!("{}: cannot read: {e}", vendor.display()))
                })?;
                let p = urdf_out::patch(&model, vendor, &text)?;
                files.push((path, p.text.clone()));
                patched = Some(p);
            }
            None => files.push((path, urdf_out::to_urdf(&model))),
        }
    }
    let refs: Vec<(&Path, &[u8])> = files.iter().map(|(p, t)| (*p, t.as_bytes())).collect();
    write_all_atomic(&refs)?;
    let written: Vec<String> = files.iter().map(|(p, _)| p.display().to_string()).collect();
    if args.json {
        let patch = patched.as_ref().map(|p| {
            json!({
                "changed": p.changed,
                "added": p.added,
                "check_mm": p.check.0,
                "check_rad": p.check.1,
                "axis_tilt_rad": p.axis_mismatch.0,
                "axis_offset_mm": p.axis_mismatch.1,
            })
        });
        return print_json(&json!({ "written": written, "patch": patch }));
    }
    if let Some(p) = &patched {
        outln!(
            "patched {}: origins of {} rewritten ({}){}; read back, its tool pose is within {:.1e} mm and {:.1e} rad of the model over 1000 configurations",
            args.patch.as_deref().map(Path::display).map(|d| d.to_string()).unwrap_or_default(),
            crate::output::count(p.changed.len(), "joint", "joints"),
            p.changed.join(", "),
            if p.added.is_empty() {
                String::new()
            } else {
                format!(", added {}", p.added.join(" and "))
            },
            p.check.0,
            p.check.1
        );
    }
    for w in written {
        outln!("wrote {w}");
    }
    Ok(())
}
