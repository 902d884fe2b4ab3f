//! `calib evaluate`: position errors of a model on measurements, before and after.

use std::path::PathBuf;

use calib::eval::{ErrorStats, Evaluation};
use calib::rigid::fit_rigid;
use calib::Pose6;
use calib::{JointVector, Kinematics, Sample};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};
use serde_json::{json, Value};

use crate::data::{self, CsvOptions, Measurements};
use crate::dispatch::with_robot;
use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::output::{count, out, outln, print_json};
use crate::registry;

/// Arguments of `calib evaluate`.
#[derive(Clone, Debug, clap::Args)]
pub(crate) struct Args {
    /// The calibrated model (written by `calib identify`).
    #[arg(long, value_name = "FILE")]
    pub(crate) model: PathBuf,
    /// Measurements: joint values and measured positions (CSV).
    #[arg(long, value_name = "FILE.csv")]
    pub(crate) data: PathBuf,
    /// Nominal robot for the 'before' figures, when the model file has no [nominal] section.
    #[arg(long, value_name = "NAME", conflicts_with = "nominal_mdh")]
    pub(crate) robot: Option<String>,
    /// Nominal MDH file for the 'before' figures, when the model file has no [nominal] section.
    #[arg(long = "mdh", value_name = "FILE")]
    pub(crate) nominal_mdh: Option<PathBuf>,
    /// Re-register the measurement frame first: replace the model's base by a rigid fit of its
    /// positions onto these measurements (for data taken from another tracker position).
    #[arg(long)]
    pub(crate) refit_base: bool,
    #[command(flatten)]
    pub(crate) csv: CsvOptions,
    /// Print one JSON object (see the crate docs for the keys).
    #[arg(long)]
    pub(crate) json: bool,
}

/// The JSON object of error statistics (mm).
pub(crate) fn stats_json(s: &ErrorStats) -> Value {
    let axis = |k: usize| json!({"mean_abs_mm": s.mean_abs[k], "max_abs_mm": s.max[k].abs()});
    json!({
        "n": s.poses,
        "rms_mm": s.rms,
        "mean_mm": s.mean_abs[3],
        "max_mm": s.max[3],
        "axes": {"x": axis(0), "y": axis(1), "z": axis(2)},
    })
}

fn stats_n<const N: usize, const P: usize>(
    model: &RobotModel,
    q: &[Vec<f64>],
    p: &[[f64; 3]],
) -> Result<ErrorStats> {
    let chain = model.chain::<N, P>()?;
    let samples = samples::<N>(q, p);
    Ok(ErrorStats::of(&chain, &samples)?)
}

/// Library samples from rows of joint values and positions (all rows have `N` joints).
pub(crate) fn samples<const N: usize>(q: &[Vec<f64>], p: &[[f64; 3]]) -> Vec<Sample<N>> {
    q.iter()
        .zip(p)
        .map(|(qr, pr)| Sample::new(JointVector::<N>::from_column_slice(qr), Vector3::from(*pr)))
        .collect()
}

/// Error statistics (mm) of a run-time model on rows of joint values and measured positions.
pub(crate) fn stats(model: &RobotModel, q: &[Vec<f64>], p: &[[f64; 3]]) -> Result<ErrorStats> {
    with_robot!(model, stats_n(model, q, p))
}

fn positions_n<const N: usize, const P: usize>(
    model: &RobotModel,
    q: &[Vec<f64>],
) -> Result<Vec<[f64; 3]>> {
    let chain = model.chain::<N, P>()?;
    Ok(q.iter()
        .map(|qr| {
            let p = chain.position(&JointVector::<N>::from_column_slice(qr));
            [p.x, p.y, p.z]
        })
        .collect())
}

/// Tool positions (mm) of `model` at every row of `q`.
pub(crate) fn positions(model: &RobotModel, q: &[Vec<f64>]) -> Result<Vec<[f64; 3]>> {
    with_robot!(model, positions_n(model, q))
}

/// `model` with the measurement frame registered by a rigid fit (Kabsch) of its tool positions
/// onto the measurements: the new base is the fit composed with the model's base (identity when
/// it has none), so a base the model needs (e.g. from a URDF) is kept inside it.
pub(crate) fn register(model: &RobotModel, meas: &Measurements) -> Result<RobotModel> {
    let a: Vec<Vector3<f64>> = positions(model, &meas.q)?
        .iter()
        .map(|p| Vector3::from(*p))
        .collect();
    let b: Vec<Vector3<f64>> = meas.p.iter().map(|p| Vector3::from(*p)).collect();
    let fit = fit_rigid(&a, &b).ok_or_else(|| {
        CliError::new(format!(
            "{}: cannot register the measurement frame: the tool positions of these {} are collinear or too few (3 needed)",
            meas.path,
            count(meas.len(), "pose", "poses")
        ))
    })?;
    let iso = |p: &Pose6| {
        IsometryMatrix3::from_parts(
            Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
            Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
        )
    };
    let base = match &model.base {
        Some(b) => iso(&fit.pose6()) * iso(b),
        None => iso(&fit.pose6()),
    };
    let (r, pi, y) = base.rotation.euler_angles();
    let t = base.translation.vector;
    let mut m = model.clone();
    m.base = Some(Pose6 {
        xyz: [t.x, t.y, t.z],
        rpy: [r, pi, y],
    });
    Ok(m)
}

/// The nominal model for the 'before' figures: the model file's own [nominal] section, or the
/// one given on the command line (which must have the model's structure).
fn nominal(args: &Args, model: &RobotModel) -> Result<Option<RobotModel>> {
    let given = match (&args.robot, &args.nominal_mdh) {
        (Some(name), _) => Some((format!("--robot {name}"), registry::find(name)?)),
        (None, Some(p)) => Some((p.display().to_string(), RobotModel::load(p)?)),
        (None, None) => None,
    };
    if let Some((what, mut n)) = given {
        if !model.same_structure(&n) {
            return Err(CliError::new(format!(
                "{}: model is for another robot than {what} ({} vs {}, or other joint kinds or beta)",
                args.model.display(),
                count(model.dof(), "joint", "joints"),
                n.dof()
            )));
        }
        if n.base.is_none() {
            n.base = model.base;
        }
        return Ok(Some(n));
    }
    Ok(model.nominal.as_deref().cloned())
}

/// Runs `calib evaluate`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let mut model = RobotModel::load(&args.model)?;
    let nominal = nominal(args, &model)?;
    let meas: Measurements = data::read(&args.data, &model, &args.csv, true)?;
    if args.refit_base {
        model = register(&model, &meas)?;
    }
    let after = stats(&model, &meas.q, &meas.p)?;
    // Measurements in another frame than the robot's (the model has a base): the nominal model
    // is registered onto them by a rigid fit, so that 'before' is its accuracy, not the frame
    // offset.
    let registered = model.base.is_some();
    let before = match &nominal {
        Some(n) => {
            let n = if registered {
                register(n, &meas)?
            } else {
                n.clone()
            };
            Some(stats(&n, &meas.q, &meas.p)?)
        }
        None => None,
    };
    if args.json {
        let mut v = stats_json(&after);
        v["before"] = before.map_or(Value::Null, |b| {
            let mut b = stats_json(&b);
            b["registered"] = Value::Bool(registered);
            b
        });
        return print_json(&v);
    }
    outln!("{} poses from {}", meas.len(), meas.path);
    if registered && before.is_some() {
        outln!("before: nominal model registered onto the measurements by a rigid fit");
    }
    print_table(before, after)
}

/// Prints before / after in the layout of the paper's Table 3 (mm), plus the RMS.
pub(crate) fn print_table(before: Option<ErrorStats>, after: ErrorStats) -> Result<()> {
    match before {
        Some(b) => out!("{}", Evaluation { before: b, after }),
        None => {
            outln!("{:<10} {:>12} {:>12}", "[mm]", "max", "mean |.|");
            for (k, name) in ["dx", "dy", "dz", "|d|"].iter().enumerate() {
                outln!(
                    "{name:<10} {:>12.4e} {:>12.4e}",
                    after.max[k],
                    after.mean_abs[k]
                );
            }
            outln!("{:<10} {:>12.4e}", "RMS |d|", after.rms);
        }
    }
    Ok(())
}
