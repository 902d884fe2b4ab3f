//! `calib ik`: joint values that reach a tool position or pose, from a start configuration.

use calib::compensate::{CompensateOptions, Target};
use calib::ik::ik;
use calib::JointVector;
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};
use serde_json::json;

use crate::dispatch::with_robot;
use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::output::{count, outln, print_json};
use crate::source::{Overrides, RobotSource};

/// Arguments of `calib ik`.
#[derive(Clone, Debug, clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    pub(crate) source: RobotSource,
    #[command(flatten)]
    pub(crate) overrides: Overrides,
    /// The tool target: `X,Y,Z` (mm) for a position, `X,Y,Z,ROLL,PITCH,YAW` for a pose
    /// (degrees, `R = Rz(yaw) Ry(pitch) Rx(roll)`, as `calib fk` prints it).
    #[arg(
        long,
        value_delimiter = ',',
        required = true,
        allow_hyphen_values = true,
        value_name = "X,Y,Z[,ROLL,PITCH,YAW]"
    )]
    pub(crate) target: Vec<f64>,
    /// Start configuration, joint 1 first (rad, or deg with --deg; prismatic joints in mm):
    /// the solver finds the solution it leads to.
    #[arg(
        long,
        value_delimiter = ',',
        required = true,
        allow_hyphen_values = true
    )]
    pub(crate) start: Vec<f64>,
    /// Revolute joint values (--start and the printed answer) are in degrees.
    #[arg(long)]
    pub(crate) deg: bool,
    /// Print one JSON object (see the crate docs for the keys).
    #[arg(long)]
    pub(crate) json: bool,
}

/// What `calib::ik::ik` found, without const sizes.
struct Solved {
    q: Vec<f64>,
    iterations: usize,
    residual_mm: f64,
    residual_rad: f64,
    converged: bool,
    max_damping: f64,
    sigma_min: f64,
    /// 1-based joints held at a limit.
    at_limit: Vec<usize>,
}

fn solve_n<const N: usize, const P: usize>(
    model: &RobotModel,
    target: &Target,
    start: &[f64],
) -> Result<Solved> {
    let chain = model.chain::<N, P>()?;
    let sol = ik(
        &chain,
        target,
        &JointVector::<N>::from_column_slice(start),
        &CompensateOptions::IK,
    )?;
    Ok(Solved {
        q: sol.q.iter().copied().collect(),
        iterations: sol.iterations,
        residual_mm: sol.residual_mm,
        residual_rad: sol.residual_rad,
        converged: sol.converged,
        max_damping: sol.max_damping,
        sigma_min: sol.conditioning.sigma_min,
        at_limit: (0..N).filter(|&i| sol.at_limit[i]).map(|i| i + 1).collect(),
    })
}

/// The target of `--target`: 3 values a position, 6 a pose.
fn parse_target(v: &[f64]) -> Result<Target> {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(CliError::new(format!(
            "--target: value {} is not finite",
            i + 1
        )));
    }
    match v.len() {
        3 => Ok(Target::Position(Vector3::new(v[0], v[1], v[2]))),
        6 => {
            let r = Rotation3::from_euler_angles(
                v[3].to_radians(),
                v[4].to_radians(),
                v[5].to_radians(),
            );
            Ok(Target::Pose(IsometryMatrix3::from_parts(
                Translation3::new(v[0], v[1], v[2]),
                r,
            )))
        }
        n => Err(CliError::new(format!(
            "--target: expected 3 values (X,Y,Z in mm) or 6 (X,Y,Z,ROLL,PITCH,YAW, mm and deg), got {n}"
        ))),
    }
}

/// Runs `calib ik`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let mut model = args.source.load()?;
    args.overrides.apply(&mut model)?;
    let target = parse_target(&args.target)?;
    let start = model.joint_values(&args.start, args.deg, "--start")?;
    let solved = with_robot!(&model, solve_n(&model, &target, &start));
    let sol = match solved {
        Ok(sol) => sol,
        Err(e) => return Err(CliError::new(format!("ik: {e}"))),
    };
    // The answer in the units of --start.
    let shown = |q: &[f64]| -> Vec<f64> {
        q.iter()
            .zip(&model.joints)
            .map(|(v, j)| {
                if args.deg && j.kind == calib::JointKind::Revolute {
                    v.to_degrees()
                } else {
                    *v
                }
            })
            .collect()
    };
    let (q, at_limit) = (&sol.q, &sol.at_limit);
    if !sol.converged {
        return Err(CliError::new(format!(
            "ik: not reached from --start after {}: residual {:.3e} mm, {:.3e} rad at the best point{} (a target out of reach, or a path across a singularity: try a start nearer the answer)",
            count(sol.iterations, "step", "steps"),
            sol.residual_mm,
            sol.residual_rad,
            if at_limit.is_empty() {
                String::new()
            } else {
                format!(", joints {at_limit:?} held at a limit")
            }
        )));
    }
    if args.json {
        return print_json(&json!({
            "q": q,
            "q_deg": args.deg.then(|| shown(q)),
            "converged": sol.converged,
            "iterations": sol.iterations,
            "residual_mm": sol.residual_mm,
            "residual_rad": sol.residual_rad,
            "max_damping": sol.max_damping,
            "sigma_min": sol.sigma_min,
            "at_limit": at_limit,
        }));
    }
    let unit = if args.deg {
        "deg (mm if prismatic)"
    } else {
        "rad (mm if prismatic)"
    };
    outln!(
        "q = {} {unit}",
        shown(q)
            .iter()
            .map(|v| format!("{v:.9}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let rotation = match target {
        Target::Pose(_) => format!(", {:.2e} rad", sol.residual_rad),
        Target::Position(_) => String::new(),
    };
    outln!(
        "reached in {}: residual {:.2e} mm{rotation}; smallest singular value {:.3} mm/rad{}",
        count(sol.iterations, "step", "steps"),
        sol.residual_mm,
        sol.sigma_min,
        if sol.max_damping > 0.0 {
            format!(
                " (damped, up to {:.3} mm/rad: near a singularity)",
                sol.max_damping
            )
        } else {
            String::new()
        }
    );
    if !at_limit.is_empty() {
        outln!("joints held at a limit: {at_limit:?}");
    }
    Ok(())
}
