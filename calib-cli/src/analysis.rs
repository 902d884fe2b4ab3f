//! What the commands compute about a model and its measurements: position error statistics,
//! per-pose errors, the rigid registration of the measurement frame, the redundancy analysis.
//! Shared by the commands and the report, so that every `cmd/*` file is a leaf.

use calib::eval::{ErrorStats, Evaluation};
use calib::redundancy::{analyze, RedundancyOptions};
use calib::rigid::fit_rigid;
use calib::JointKind;
use calib::Pose6;
use calib::{JointVector, Kinematics, Sample};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};
use serde_json::{json, Value};

use crate::data::Measurements;
use crate::dispatch::with_robot;
use crate::error::{CliError, Result};
use crate::model::{RedundancySection, RobotModel};
use crate::output::{count, out, outln};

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

/// The Euclidean position error (mm) of `model` at every row: `|p - position(q)|`.
pub(crate) fn pose_errors(model: &RobotModel, q: &[Vec<f64>], p: &[[f64; 3]]) -> Result<Vec<f64>> {
    Ok(positions(model, q)?
        .iter()
        .zip(p)
        .map(|(a, b)| (Vector3::from(*b) - Vector3::from(*a)).norm())
        .collect())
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

/// The redundancy analysis of a model, without its const sizes.
#[derive(Clone, Debug)]
pub(crate) struct RedundancyReport {
    /// The numbers for files and JSON.
    pub(crate) section: RedundancySection,
    /// `(name, reason)` of each redundant parameter.
    pub(crate) reasons: Vec<(String, String)>,
    /// Condition number of the kept set.
    pub(crate) condition_number: f64,
    /// Singular values of the unit-scaled Jacobian, descending.
    pub(crate) singular_values: Vec<f64>,
    /// The library's table.
    pub(crate) text: String,
}

fn analyze_n<const N: usize, const P: usize>(
    model: &RobotModel,
    opts: &RedundancyOptions,
) -> Result<RedundancyReport> {
    let mut fixed = model.fixed::<N>()?;
    // A continuous revolute joint (no finite limits, as URDF `continuous` joints have) is
    // sampled over one turn, which holds every configuration it can take.
    for j in &mut fixed.joints {
        let [lo, hi] = j.limits;
        if j.kind == JointKind::Revolute && !(hi - lo).is_finite() {
            j.limits = [-core::f64::consts::PI, core::f64::consts::PI];
        }
    }
    let r = analyze::<N, P>(&fixed, opts)?;
    let names = |keep: bool| -> Vec<String> {
        r.names()
            .iter()
            .zip(&r.kept)
            .filter(|(_, k)| **k == keep)
            .map(|(id, _)| id.to_string())
            .collect()
    };
    Ok(RedundancyReport {
        section: RedundancySection {
            parameters: r.param_count,
            rank: r.rank,
            identifiable: names(true),
            redundant: names(false),
        },
        reasons: r
            .redundant_params()
            .map(|(id, d)| (id.to_string(), d.reason.to_string()))
            .collect(),
        condition_number: r.condition_number,
        singular_values: r.singular_values[..r.param_count].to_vec(),
        text: r.to_string(),
    })
}

/// The redundancy analysis of a run-time model.
pub(crate) fn redundancy_report(
    model: &RobotModel,
    opts: &RedundancyOptions,
) -> Result<RedundancyReport> {
    with_robot!(model, analyze_n(model, opts))
}
