//! The redundancy analysis of calib, run while the user's crate compiles.

use calib::redundancy::{analyze, RedundancyOptions};
use calib::{JointKind, MdhJoint, MdhModel};

use crate::model::Robot;

/// What the generated type carries of the analysis.
pub(crate) struct Analysis {
    pub(crate) rank: usize,
    /// Layout order, `true` = identifiable (kept).
    pub(crate) kept: Vec<bool>,
    /// Redundant parameters: name and reason, layout order.
    pub(crate) redundant: Vec<(String, String)>,
    /// The report as `Display` prints it.
    pub(crate) report: String,
    /// Condition number of the kept set (unit-scaled columns).
    pub(crate) condition_number: f64,
}

/// Runs [`calib::redundancy::analyze`] on the nominal model with its default options.
///
/// Revolute joints without finite limits are sampled over one turn `[-pi, pi]`, which covers
/// every configuration of such a joint.
///
/// The analysis runs in calib's run-time instance of the joint count; what it reports covers
/// the robot's own `params` parameters, in the generated type's layout.
pub(crate) fn run(robot: &Robot, params: usize) -> Result<Analysis, String> {
    let n = robot.joints.len();
    let a = calib::with_joints!(
        n,
        run_sized(robot),
        Err(format!(
            "no compiled analysis for {n} joints (1 to {} are)",
            calib::dims::MAX_DISPATCH_DOF
        ))
    )?;
    if a.kept.len() != params {
        return Err(format!(
            "internal: the analysis has {} parameters, the robot {params}",
            a.kept.len()
        ));
    }
    Ok(a)
}

fn run_sized<const N: usize, const P: usize>(robot: &Robot) -> Result<Analysis, String> {
    let mut joints: Vec<MdhJoint> = robot.joints.clone();
    for (i, j) in joints.iter_mut().enumerate() {
        if j.limits.iter().any(|l| !l.is_finite()) {
            match j.kind {
                JointKind::Revolute => {
                    j.limits = [-core::f64::consts::PI, core::f64::consts::PI];
                }
                JointKind::Prismatic => {
                    return Err(format!(
                    "joint {}: a prismatic joint needs finite limits for the redundancy analysis",
                    i + 1
                ))
                }
            }
        }
    }
    let joints: [MdhJoint; N] = joints
        .try_into()
        .map_err(|_| format!("internal: expected {N} joints"))?;
    let model = MdhModel {
        joints,
        tool: robot.tool,
        base: robot.base,
        beta_placement: robot.placement,
        payload: None,
        gravity: [0.0, 0.0, -calib::STANDARD_GRAVITY],
    };
    let r = analyze::<N, P>(&model, &RedundancyOptions::default()).map_err(|e| e.to_string())?;
    let redundant = r
        .redundant_params()
        .map(|(id, red)| (id.to_string(), red.reason.to_string()))
        .collect();
    Ok(Analysis {
        rank: r.rank,
        kept: r.kept[..r.param_count].to_vec(),
        redundant,
        report: r.to_string(),
        condition_number: r.condition_number,
    })
}
