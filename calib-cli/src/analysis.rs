//! What the commands compute about a model and its measurements: position error statistics,
//! per-pose errors, the rigid registration of the measurement frame, the redundancy analysis.
//! Shared by the commands and the report, so that every `cmd/*` file is a leaf.

use calib::eval::{ErrorStats, Evaluation};
use calib::redundancy::{analyze, RedundancyOptions};
use calib::rigid::fit_rigid;
use calib::JointKind;
use calib::Pose6;
use calib::{JointVector, Kinematics, Sample};
use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector3};
use serde_json::{json, Value};

use crate::data::Measurements;
use crate::dispatch::with_robot;
use crate::error::{CliError, Result};
use crate::model::{RedundancySection, RobotModel};
use crate::output::{count, out, outln};

/// The JSON object of error statistics (mm), with `rotation` (deg) for full-pose data.
pub(crate) fn stats_json(s: &ErrorStats) -> Value {
    let axis = |k: usize| json!({"mean_abs_mm": s.mean_abs[k], "max_abs_mm": s.max[k].abs()});
    let mut v = json!({
        "n": s.poses,
        "rms_mm": s.rms,
        "mean_mm": s.mean_abs[3],
        "max_mm": s.max[3],
        "axes": {"x": axis(0), "y": axis(1), "z": axis(2)},
    });
    if let Some(r) = &s.rotation {
        v["rotation"] = json!({
            "n": r.poses,
            "rms_deg": r.rms.to_degrees(),
            "mean_deg": r.mean.to_degrees(),
            "max_deg": r.max.to_degrees(),
        });
    }
    v
}

/// The library samples of `meas` for `model`: per row, one sample per target in order (the
/// model's `targets`; the first carries the row's orientation), with the row's weight. The one
/// place where CSV rows become samples: sample `i` is row, target
/// [`Measurements::sample_row`]`(i)`.
pub(crate) fn samples_of<const N: usize>(
    model: &RobotModel,
    meas: &Measurements,
) -> Vec<Sample<N>> {
    let targets = meas.targets();
    let mut out = Vec::with_capacity(meas.len() * targets);
    for r in 0..meas.len() {
        let q = JointVector::<N>::from_column_slice(&meas.q[r]);
        for k in 0..targets {
            let p = if k == 0 {
                meas.p[r]
            } else {
                meas.more[r][k - 1]
            };
            let mut s = Sample::new(q, Vector3::from(p));
            if targets > 1 {
                s = s.with_target(Vector3::from(model.targets[k]));
            }
            if let Some(w) = meas.weights.get(r) {
                s.weight = *w;
            }
            if k == 0 && meas.has_orientation() {
                s = s.with_orientation(meas.rotations[r], meas.mm_per_rad[r]);
            }
            out.push(s);
        }
    }
    out
}

fn sample_stats_n<const N: usize, const P: usize>(
    model: &RobotModel,
    meas: &Measurements,
) -> Result<(ErrorStats, Vec<ErrorStats>)> {
    let chain = model.chain::<N, P>()?;
    let samples = samples_of::<N>(model, meas);
    let all = ErrorStats::of(&chain, &samples)?;
    let k = meas.targets();
    let mut per = Vec::new();
    if k > 1 {
        for t in 0..k {
            let mine: Vec<Sample<N>> = samples.iter().skip(t).step_by(k).copied().collect();
            per.push(ErrorStats::of(&chain, &mine)?);
        }
    }
    Ok((all, per))
}

/// Error statistics of `model` on every sample of `meas` (positions in mm, orientations when
/// the data have them), and per target when there are several (else empty).
pub(crate) fn sample_stats(
    model: &RobotModel,
    meas: &Measurements,
) -> Result<(ErrorStats, Vec<ErrorStats>)> {
    with_robot!(model, sample_stats_n(model, meas))
}

/// [`sample_stats`] over all targets only.
pub(crate) fn stats_of(model: &RobotModel, meas: &Measurements) -> Result<ErrorStats> {
    Ok(sample_stats(model, meas)?.0)
}

/// The JSON of `after` with `before` under `"before"` (`registered` added when given) and,
/// with several targets, `"targets"`: the same per target, target 1 first.
pub(crate) fn evaluation_json(
    after: &(ErrorStats, Vec<ErrorStats>),
    before: Option<&(ErrorStats, Vec<ErrorStats>)>,
    registered: Option<bool>,
) -> Value {
    let one = |a: &ErrorStats, b: Option<&ErrorStats>| {
        let mut v = stats_json(a);
        v["before"] = b.map_or(Value::Null, |b| {
            let mut b = stats_json(b);
            if let Some(r) = registered {
                b["registered"] = Value::Bool(r);
            }
            b
        });
        v
    };
    let mut v = one(&after.0, before.map(|b| &b.0));
    if !after.1.is_empty() {
        v["targets"] = json!(after
            .1
            .iter()
            .enumerate()
            .map(|(k, a)| {
                let mut t = one(a, before.and_then(|b| b.1.get(k)));
                t["target"] = json!(k + 1);
                t
            })
            .collect::<Vec<_>>());
    }
    v
}

/// The lines after the Table 3 layout for multi-target and full-pose data: the RMS per target,
/// and the orientation RMS and maximum (deg).
pub(crate) fn print_extra(
    before: Option<&(ErrorStats, Vec<ErrorStats>)>,
    after: &(ErrorStats, Vec<ErrorStats>),
) -> Result<()> {
    let deg = |s: &ErrorStats, f: fn(&calib::eval::AngleStats) -> f64| {
        s.rotation.as_ref().map(|r| f(r).to_degrees())
    };
    if let Some(a) = deg(&after.0, |r| r.rms) {
        let amax = deg(&after.0, |r| r.max).unwrap_or(f64::NAN);
        match before.and_then(|b| deg(&b.0, |r| r.rms).zip(deg(&b.0, |r| r.max))) {
            Some((b, bmax)) => outln!(
                "orientation (deg): RMS {b:.4} before, {a:.4} after; max {bmax:.4} before, {amax:.4} after"
            ),
            None => outln!("orientation (deg): RMS {a:.4}, max {amax:.4}"),
        }
    }
    for (k, a) in after.1.iter().enumerate() {
        match before.and_then(|b| b.1.get(k)) {
            Some(b) => outln!(
                "target {}: RMS |d| {:.4e} mm before, {:.4e} mm after ({} samples)",
                k + 1,
                b.rms,
                a.rms,
                a.poses
            ),
            None => outln!(
                "target {}: RMS |d| {:.4e} mm ({} samples)",
                k + 1,
                a.rms,
                a.poses
            ),
        }
    }
    Ok(())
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

fn predicted_points_n<const N: usize, const P: usize>(
    model: &RobotModel,
    meas: &Measurements,
) -> Result<Vec<Vector3<f64>>> {
    let chain = model.chain::<N, P>()?;
    let k = meas.targets();
    let mut out = Vec::with_capacity(meas.len() * k);
    for qr in &meas.q {
        let q = JointVector::<N>::from_column_slice(qr);
        if k == 1 {
            out.push(chain.position(&q));
            continue;
        }
        let pose = chain.pose(&q);
        for t in &model.targets[..k] {
            out.push(pose.translation.vector + pose.rotation * Vector3::from(*t));
        }
    }
    Ok(out)
}

/// `model` with the measurement frame registered by a rigid fit (Kabsch) of its predicted
/// points (every target of every row) onto the measured ones: the new base is the fit composed
/// with the model's base (identity when it has none), so a base the model needs (e.g. from a
/// URDF) is kept inside it. With orientations, the tool rotation is registered after it
/// ([`register_tool_rotation`]).
pub(crate) fn register(model: &RobotModel, meas: &Measurements) -> Result<RobotModel> {
    let a: Vec<Vector3<f64>> = with_robot!(model, predicted_points_n(model, meas))?;
    let b: Vec<Vector3<f64>> = (0..meas.len())
        .flat_map(|r| {
            core::iter::once(meas.p[r])
                .chain(meas.more.get(r).into_iter().flatten().copied())
                .map(Vector3::from)
        })
        .collect();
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
    register_tool_rotation(&m, meas)
}

fn predicted_rotations_n<const N: usize, const P: usize>(
    model: &RobotModel,
    meas: &Measurements,
) -> Result<Vec<Rotation3<f64>>> {
    let chain = model.chain::<N, P>()?;
    Ok(meas
        .q
        .iter()
        .map(|qr| {
            chain
                .pose(&JointVector::<N>::from_column_slice(qr))
                .rotation
        })
        .collect())
}

/// The constant rotation `R_t` that best maps `model`'s predicted tool rotations onto the
/// measured ones of `meas` (chordal mean: `sum R_predicted^T R_measured` projected onto SO(3)
/// by an SVD), composed into the model's tool rotation: the measured frame (a probe mounted
/// at an unknown rotation) becomes the model's tool frame. The targets are points of that
/// frame (their offsets keep their values, now in the measured frame's axes), as the
/// identification models them: fixed in the tool frame whose orientation is measured.
/// `model` unchanged without orientations.
pub(crate) fn register_tool_rotation(
    model: &RobotModel,
    meas: &Measurements,
) -> Result<RobotModel> {
    if !meas.has_orientation() {
        return Ok(model.clone());
    }
    let predicted = with_robot!(model, predicted_rotations_n(model, meas))?;
    let mut sum = Matrix3::<f64>::zeros();
    for (p, m) in predicted.iter().zip(&meas.rotations) {
        sum += p.matrix().transpose() * m.matrix();
    }
    let Some(rt) =
        calib::rigid::nearest_rotation(&sum).filter(|r| r.matrix().iter().all(|v| v.is_finite()))
    else {
        return Err(CliError::new(format!(
            "{}: cannot register the tool rotation (non-finite orientations)",
            meas.path
        )));
    };
    let mut m = model.clone();
    let tool = Rotation3::from_euler_angles(m.tool.rpy[0], m.tool.rpy[1], m.tool.rpy[2]) * rt;
    let (r, p, y) = tool.euler_angles();
    m.tool.rpy = [r, p, y];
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
