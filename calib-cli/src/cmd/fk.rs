//! `calib fk`: the tool pose at given joint values.

use calib::{JointVector, Kinematics};
use nalgebra::IsometryMatrix3;
use serde_json::json;

use crate::dispatch::with_robot;
use crate::error::Result;
use crate::model::RobotModel;
use crate::output::{count, outln, print_json, warn};
use crate::source::{Overrides, RobotSource};

/// Arguments of `calib fk`.
#[derive(Clone, Debug, clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    pub(crate) source: RobotSource,
    #[command(flatten)]
    pub(crate) overrides: Overrides,
    /// Joint values, joint 1 first (rad, or deg with --deg; prismatic joints in mm).
    #[arg(
        long,
        value_delimiter = ',',
        required = true,
        allow_hyphen_values = true
    )]
    pub(crate) q: Vec<f64>,
    /// Revolute joint values are in degrees.
    #[arg(long)]
    pub(crate) deg: bool,
    /// Print one JSON object: `position_mm` [x, y, z], `rotation` (3x3, row-major),
    /// `rpy_deg` [roll, pitch, yaw], `q` (rad / mm).
    #[arg(long)]
    pub(crate) json: bool,
}

/// The tool pose of `model` at `q` (rad / mm).
fn pose<const N: usize, const P: usize>(
    model: &RobotModel,
    q: &[f64],
) -> Result<IsometryMatrix3<f64>> {
    let chain = model.chain::<N, P>()?;
    Ok(chain.pose(&JointVector::<N>::from_column_slice(q)))
}

/// The tool pose of a run-time model (dispatched to the compiled sizes).
pub(crate) fn tool_pose(model: &RobotModel, q: &[f64]) -> Result<IsometryMatrix3<f64>> {
    with_robot!(model, pose(model, q))
}

/// Runs `calib fk`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let mut model = args.source.load()?;
    args.overrides.apply(&mut model)?;
    let q = model.joint_values(&args.q, args.deg, "--q")?;
    let hint = (!args.deg)
        .then(|| crate::hints::joint_unit(&model, core::slice::from_ref(&q), "--deg"))
        .flatten()
        .map(|h| format!("; {h}"))
        .unwrap_or_default();
    for (i, (v, j)) in q.iter().zip(&model.joints).enumerate() {
        if *v < j.limits[0] || *v > j.limits[1] {
            warn(&format!(
                "--q: joint {} ({}) value outside its limits{hint}",
                i + 1,
                model.joint_label(i)
            ));
        }
    }
    let t = tool_pose(&model, &q)?;
    let p = t.translation.vector;
    let r = t.rotation.matrix();
    let (roll, pitch, yaw) = t.rotation.euler_angles();
    let rpy = [roll.to_degrees(), pitch.to_degrees(), yaw.to_degrees()];
    if args.json {
        let rows: Vec<[f64; 3]> = (0..3).map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]).collect();
        return print_json(&json!({
            "position_mm": [p.x, p.y, p.z],
            "rotation": rows,
            "rpy_deg": rpy,
            "q": q,
        }));
    }
    outln!(
        "robot: {} ({}, {})",
        model.robot.as_deref().unwrap_or("(unnamed)"),
        count(model.dof(), "joint", "joints"),
        count(model.param_count(), "parameter", "parameters")
    );
    outln!(
        "position: x = {:.6} mm, y = {:.6} mm, z = {:.6} mm",
        p.x,
        p.y,
        p.z
    );
    outln!(
        "rpy (Rz Ry Rx): roll = {:.6} deg, pitch = {:.6} deg, yaw = {:.6} deg",
        rpy[0],
        rpy[1],
        rpy[2]
    );
    outln!("rotation:");
    for i in 0..3 {
        outln!(
            "  {:>12.9} {:>12.9} {:>12.9}",
            r[(i, 0)],
            r[(i, 1)],
            r[(i, 2)]
        );
    }
    Ok(())
}
