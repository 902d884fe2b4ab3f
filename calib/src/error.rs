//! The one error type of the crate.

use core::fmt;

use crate::params::{LayoutNames, ParamName};

/// Everything that can go wrong in `calib`.
///
/// Every variant is a small `Copy` struct of numbers (a bad parameter name and the model's
/// names are held inline too), so errors can be returned from `no_std` real-time code without
/// allocation. `Display` writes a one-line message that says what and where (joint, parameter
/// name, sample field).
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Error {
    /// The const-generic parameter count `P` does not match the model's layout.
    ///
    /// Happens at construction of a chain or when converting a parameter vector. Use
    /// [`MdhModel::param_count`](crate::MdhModel::param_count) to get the right `P`:
    /// `4 N + (number of beta) + 6 (tool) + 6 (base, when present)`.
    ParamCountMismatch {
        /// Count the model's layout has.
        expected: usize,
        /// Count the caller's type asked for.
        got: usize,
    },
    /// A nominal value of joint `joint` (1-based) is NaN or infinite.
    NonFiniteJoint {
        /// 1-based joint number.
        joint: usize,
    },
    /// Joint `joint` (1-based) has a lower limit above its upper limit, or a NaN limit.
    InvalidLimits {
        /// 1-based joint number.
        joint: usize,
        /// Lower limit (rad or mm).
        lower: f64,
        /// Upper limit (rad or mm).
        upper: f64,
    },
    /// Joint `joint` (1-based) is given a compliance term, but it is prismatic (compliance is
    /// an angle per torque).
    PrismaticCompliance {
        /// 1-based joint number.
        joint: usize,
    },
    /// The link mass of joint `joint` (1-based; 0 for the payload or gravity) is negative, or
    /// a mass, centre of mass or the gravity vector is NaN or infinite.
    InvalidMass {
        /// 1-based joint number, 0 for the payload or gravity.
        joint: usize,
    },
    /// Joint `compliant` has a compliance term, but link `joint` beyond it has no mass: its
    /// gravity torque would be unknown (a link of zero mass is written as a zero mass).
    MissingMass {
        /// 1-based joint number of the link without a mass.
        joint: usize,
        /// 1-based number of the first compliant joint.
        compliant: usize,
    },
    /// The tool or base transform has a NaN or infinite entry.
    NonFiniteTransform {
        /// `true` for the base transform, `false` for the tool.
        base: bool,
    },
    /// The model given to [`MdhChain::with_structure`](crate::MdhChain::with_structure) does
    /// not have the structure (joint kinds, which joints have beta, beta placement, base) the
    /// specialised kernel was built for. Use the model the robot type was generated from.
    StructureMismatch,
    /// Entry `index` of a parameter vector is NaN or infinite.
    NonFiniteParam {
        /// 0-based index into the parameter vector.
        index: usize,
    },
    /// Entry `joint` (1-based) of a joint vector handed to a solver (for example the start
    /// configuration of [`compensate`](crate::compensate())) is NaN or infinite.
    ///
    /// Check the joint values read from the trajectory or the controller.
    NonFiniteJointValue {
        /// 1-based joint number.
        joint: usize,
    },
    /// A compensation target (tool position or pose) has a NaN or infinite entry.
    NonFiniteTarget,
    /// The start configuration handed to a compensation puts joint `joint` (1-based) outside
    /// its limits.
    ///
    /// Compensation starts from the nominal command `q_nom`, which must itself be feasible:
    /// fix the trajectory or the limits of the model.
    StartOutsideLimits {
        /// 1-based joint number.
        joint: usize,
        /// The joint value given (rad or mm).
        value: f64,
        /// Lower limit (rad or mm).
        lower: f64,
        /// Upper limit (rad or mm).
        upper: f64,
    },
    /// The calibrated robot reaches the target only with joint `joint` (1-based) outside its
    /// limits: the step that crossed the limit asked for `value` there (a linearised estimate
    /// of what the target needs, exact to second order in the step).
    ///
    /// The target is (close to) a joint limit of the real robot; move the trajectory away from
    /// the limit. For a position target the other joints were tried first: the joint was held
    /// at its limit and the target was still out of reach.
    TargetOutsideLimits {
        /// 1-based joint number.
        joint: usize,
        /// The joint value the crossing step asked for (rad or mm), outside the limits.
        value: f64,
        /// Lower limit (rad or mm).
        lower: f64,
        /// Upper limit (rad or mm).
        upper: f64,
    },
    /// An iterative solver stopped after `iterations` steps with its residual above the
    /// tolerance.
    ///
    /// Raised by [`Compensation::converged_or_err`](crate::Compensation::converged_or_err).
    /// Near a singularity this is expected (the damped step gives a bounded, approximate
    /// answer); elsewhere raise the iteration limit or loosen a tolerance that is below
    /// rounding.
    CompensationNotConverged {
        /// Steps taken.
        iterations: usize,
        /// Position residual left (mm).
        residual_mm: f64,
        /// Orientation residual left (rad; 0 for position targets).
        residual_rad: f64,
    },
    /// A solver or simulation option is out of range (`option` names it and its valid range).
    ///
    /// Fix the option; the defaults ([`IterOptions::default`](crate::IterOptions::default),
    /// [`RidgeOptions::default`](crate::RidgeOptions::default)) are valid.
    InvalidOption {
        /// Which option, with its valid range.
        option: &'static str,
        /// The value given.
        value: f64,
    },
    /// Sample `index` (0-based, in the caller's slice) has a NaN or infinite joint value or
    /// position, or a weight that is not finite and positive: `field` is the first such field
    /// and `value` its value. Remove or repair the sample.
    InvalidSample {
        /// 0-based index into the sample slice.
        index: usize,
        /// The first invalid field.
        field: SampleField,
        /// Its value.
        value: f64,
    },
    /// Fewer samples (poses) than the method needs: `got` poses, `need` at least. Least
    /// squares needs `3 poses >= estimated parameters`; cross-validation needs at least one
    /// pose per fold. Measure more poses, estimate fewer parameters or use fewer folds.
    TooFewSamples {
        /// Poses given.
        got: usize,
        /// Poses needed.
        need: usize,
    },
    /// Least squares on a rank-deficient parameter set: at the nominal model the unit-scaled
    /// identification Jacobian of the estimated parameters has rank `rank` < `expected` (the
    /// number of estimated parameters), so some of them are redundant or unobservable.
    ///
    /// Remove the redundant parameters (estimate an identifiable set from the redundancy
    /// analysis) or use the adaptive ridge, which handles redundancy.
    RankDeficient {
        /// Numerical rank at the nominal model.
        rank: usize,
        /// Number of estimated parameters.
        expected: usize,
    },
    /// The Gauss-Newton loop reached its iteration limit without meeting a stopping rule.
    /// `step` is the last step's RMS change of the predicted positions (mm), `residual` the
    /// training RMS position error (mm). Raise `max_iter` or loosen the tolerances.
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// Last step, RMS predicted position change (mm).
        step: f64,
        /// Training RMS position error (mm).
        residual: f64,
    },
    /// The Gauss-Newton loop diverged at iteration `iteration`: the training RMS position error
    /// became `residual` mm (or non-finite), above the divergence limit relative to the
    /// `initial` RMS at the nominal model. No model is returned. Check the data (units, frame,
    /// joint order) and the parameter set.
    Diverged {
        /// Iteration at which the divergence was detected.
        iteration: usize,
        /// Training RMS position error then (mm).
        residual: f64,
        /// Training RMS position error at the nominal model (mm).
        initial: f64,
    },
    /// The least-squares normal matrix lost positive definiteness at iteration `iteration`,
    /// although the rank check at the nominal model passed. The estimate has moved far from
    /// nominal; check the data or use the adaptive ridge.
    SingularNormalEquations {
        /// Iteration (0 = at the nominal model).
        iteration: usize,
    },
    /// The symmetric eigen-decomposition of a `size x size` matrix did not converge (NaN or
    /// infinite input). Check the data for non-finite values.
    EigenNotConverged {
        /// Matrix size.
        size: usize,
    },
    /// Entry `position` (0-based) of a list of parameter names, `name`, is not a parameter name
    /// (`"a0"`, `"theta6"`, `"z_t"`, ... as printed by [`ParamId`](crate::ParamId)).
    ///
    /// `Display` lists the names of `layout`, the model's. Use one of them.
    UnknownParamName {
        /// 0-based position in the list.
        position: usize,
        /// The entry (cut if long).
        name: ParamName,
        /// The names the model has.
        layout: LayoutNames,
    },
    /// Entry `position` (0-based) of a list of parameter names, `name`, is a valid name that the
    /// model's layout does not have (for example `beta2` on a joint without beta, or `theta7`
    /// on a six-joint arm).
    ///
    /// `Display` lists the names of `layout`, the model's. Use one of them.
    ParamNotInModel {
        /// 0-based position in the list.
        position: usize,
        /// The entry (cut if long).
        name: ParamName,
        /// The names the model has.
        layout: LayoutNames,
    },
    /// Redundancy analysis: fewer configurations than the `P` parameters need
    /// (`3 * got < P`, three position rows per configuration).
    ///
    /// Give at least `need = ceil(P / 3)` configurations (many more in practice: the default
    /// samples 200).
    TooFewConfigurations {
        /// Configurations given.
        got: usize,
        /// The least number that can reach full rank.
        need: usize,
    },
    /// Redundancy analysis: the configurations are not varied enough, fewer than `need`
    /// distinct ones (for example all equal, or every joint range a single value).
    ///
    /// Sample configurations spread over the joint ranges.
    DegenerateConfigurations {
        /// Number of distinct configurations found (counting stops at `need`).
        distinct: usize,
        /// The least number that can reach full rank.
        need: usize,
    },
    /// Redundancy analysis: joint `joint` (1-based) has an infinite limit, so configurations
    /// cannot be sampled inside its range.
    ///
    /// Give finite limits (for a continuous revolute joint, `[-pi, pi]`), or pass explicit
    /// configurations to `redundancy::analyze_at`.
    UnboundedJointLimits {
        /// 1-based joint number.
        joint: usize,
    },
    /// Redundancy analysis: configuration `index` (0-based) has a NaN or infinite entry.
    NonFiniteConfiguration {
        /// 0-based index into the configurations.
        index: usize,
    },
    /// Redundancy analysis: the singular values of the unit-scaled Jacobian decay without a
    /// clear gap, so the numerical rank is not defined.
    ///
    /// Happens with nearly singular geometry or configurations that barely excite some
    /// parameters. Sample more varied configurations, or lower `min_gap` knowingly.
    AmbiguousRank {
        /// Largest ratio between consecutive singular values.
        largest_gap: f64,
        /// Smallest singular value relative to the largest.
        smallest: f64,
    },
    /// Identification refused before fitting: the training RMS position error at the
    /// nominal model, `rms` mm, is above `fraction` of the robot's `reach` (mm; see
    /// [`crate::guard`]). Geometric errors move a tool by millimetres: the data do not
    /// belong to this robot as set up (units, joint columns, measurement frame).
    ImplausibleInitialError {
        /// Training RMS position error at the nominal model (mm).
        rms: f64,
        /// The robot's reach bound (mm).
        reach: f64,
        /// The accepted fraction of the reach.
        fraction: f64,
    },
    /// The identified model is refused: parameter `param` deviates from its nominal value by
    /// `deviation` (mm or rad), beyond the plausibility `bound` (same unit) of
    /// [`Guards`](crate::guard::Guards). The worst parameter relative to its bound is named.
    ImplausibleDeviation {
        /// The parameter.
        param: crate::ParamId,
        /// `identified - nominal` (mm or rad).
        deviation: f64,
        /// The bound (mm or rad).
        bound: f64,
    },
    /// Fewer equations (`3` per pose) than the estimated parameters' structural rank: the
    /// data cannot determine the model. Measure at least `ceil(rank / 3)` poses (many more in
    /// practice), or accept it knowingly
    /// ([`Guards::allow_underdetermined`](crate::guard::Guards::allow_underdetermined)).
    Underdetermined {
        /// Equations given (3 per pose).
        equations: usize,
        /// Rank of the estimated parameters over the workspace.
        rank: usize,
    },
    /// The training poses determine fewer directions (`rank`) than the estimated parameters
    /// have over the workspace (`identifiable`): identical or too similar poses. The
    /// parameters the data cannot determine are listed. Measure more varied poses, or accept
    /// it knowingly ([`Guards::allow_underdetermined`](crate::guard::Guards::allow_underdetermined)).
    DataRankDeficient {
        /// Rank of the training data's Jacobian (see [`crate::guard::DATA_RANK_TOL`]).
        rank: usize,
        /// Structural rank of the estimated parameters.
        identifiable: usize,
        /// The identifiable parameters these poses do not determine.
        undetermined: crate::params::ParamList,
    },
    /// Measurement planning ([`crate::plan`]): `select` poses asked of `candidates`.
    PlanTooManyPoses {
        /// Poses asked for.
        select: usize,
        /// Candidates given.
        candidates: usize,
    },
    /// Measurement planning: `select` poses give `3 select` position rows, fewer than the
    /// `identifiable` parameters.
    PlanTooFewPoses {
        /// Poses asked for.
        select: usize,
        /// Size of the identifiable set.
        identifiable: usize,
    },
    /// Measurement planning: candidate `candidate` (0-based, in the order given) puts joint
    /// `joint` (1-based) outside its limits.
    CandidateOutsideLimits {
        /// 0-based index of the candidate.
        candidate: usize,
        /// 1-based joint number.
        joint: usize,
        /// The joint value (rad or mm).
        value: f64,
        /// Lower limit (rad or mm).
        lower: f64,
        /// Upper limit (rad or mm).
        upper: f64,
    },
    /// Measurement planning: the poses leave some direction of the identifiable set
    /// unmeasured (their information matrix is singular), so no prediction exists.
    PlanSingular {
        /// Poses given.
        poses: usize,
    },
}

/// `n` and a noun in the singular or plural that `n` needs ("1 pose", "3 poses").
struct Count(usize, &'static str, &'static str);

impl fmt::Display for Count {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Count(n, one, many) = *self;
        write!(f, "{n} {}", if n == 1 { one } else { many })
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::ParamCountMismatch { expected, got } => write!(
                f,
                "parameter count mismatch: the model has {}, the type was built for {got}",
                Count(expected, "parameter", "parameters")
            ),
            Error::NonFiniteJoint { joint } => {
                write!(f, "joint {joint}: a nominal MDH value is NaN or infinite")
            }
            Error::InvalidLimits { joint, lower, upper } => write!(
                f,
                "joint {joint}: invalid joint limits [{lower}, {upper}] (lower must be <= upper, neither NaN)"
            ),
            Error::PrismaticCompliance { joint } => write!(
                f,
                "joint {joint}: a compliance term needs a revolute joint (this one is prismatic)"
            ),
            Error::InvalidMass { joint: 0 } => write!(
                f,
                "the payload or the gravity vector has a negative mass or a NaN or infinite entry"
            ),
            Error::InvalidMass { joint } => write!(
                f,
                "link {joint}: the mass is negative or the mass or centre of mass is NaN or infinite"
            ),
            Error::MissingMass { joint, compliant } => write!(
                f,
                "link {joint} has no mass, but joint {compliant} has a compliance term: the gravity torques need the mass and centre of mass of every link from joint {compliant} on"
            ),
            Error::NonFiniteTransform { base } => write!(
                f,
                "{} transform has a NaN or infinite entry",
                if base { "base" } else { "tool" }
            ),
            Error::StructureMismatch => write!(
                f,
                "the model's structure (joint kinds, beta joints, beta placement, base) differs from the one the kernel was built for"
            ),
            Error::NonFiniteParam { index } => {
                write!(f, "parameter vector entry {index} is NaN or infinite")
            }
            Error::NonFiniteJointValue { joint } => {
                write!(f, "joint {joint}: the joint value is NaN or infinite")
            }
            Error::NonFiniteTarget => {
                write!(f, "the compensation target has a NaN or infinite entry")
            }
            Error::StartOutsideLimits {
                joint,
                value,
                lower,
                upper,
            } => write!(
                f,
                "joint {joint}: the start configuration has {value}, outside the limits [{lower}, {upper}]"
            ),
            Error::TargetOutsideLimits {
                joint,
                value,
                lower,
                upper,
            } => write!(
                f,
                "joint {joint}: the target needs {value}, outside the limits [{lower}, {upper}]"
            ),
            Error::CompensationNotConverged {
                iterations,
                residual_mm,
                residual_rad,
            } => write!(
                f,
                "compensation did not converge after {}: residual {residual_mm:e} mm, {residual_rad:e} rad",
                Count(iterations, "iteration", "iterations")
            ),
            Error::InvalidOption { option, value } => {
                write!(f, "invalid option {option}: {value}")
            }
            Error::InvalidSample {
                index,
                field,
                value,
            } => {
                let rule = match field {
                    SampleField::Joint(_) => "joint values must be finite",
                    SampleField::Position(_) => "positions must be finite",
                    SampleField::Weight => "weights must be finite and positive",
                    SampleField::Target(_) => "target points must be finite",
                    SampleField::Orientation => "orientations must be finite",
                    SampleField::RotationWeight => {
                        "rotation weights (mm per rad) must be finite and positive"
                    }
                };
                write!(f, "samples[{index}]: {field} is {value}; {rule}")
            }
            Error::TooFewSamples { got, need } => write!(
                f,
                "too few samples: {} given, at least {need} needed",
                Count(got, "pose", "poses")
            ),
            Error::RankDeficient { rank, expected } => write!(
                f,
                "least squares: the {} {} rank {rank} at the nominal model \
                 ({} redundant or unobservable); remove {} using the redundancy analysis, or use the adaptive ridge",
                Count(expected, "estimated parameter", "estimated parameters"),
                if expected == 1 { "has" } else { "have" },
                expected - rank.min(expected),
                if expected - rank.min(expected) == 1 { "it" } else { "them" }
            ),
            Error::NotConverged {
                iterations,
                step,
                residual,
            } => write!(
                f,
                "identification did not converge in {} (last step {step:e} mm RMS, training RMS {residual:e} mm)",
                Count(iterations, "iteration", "iterations")
            ),
            Error::Diverged {
                iteration,
                residual,
                initial,
            } => write!(
                f,
                "identification diverged at iteration {iteration}: training RMS {residual:e} mm (nominal model: {initial:e} mm)"
            ),
            Error::SingularNormalEquations { iteration } => write!(
                f,
                "least squares: the normal matrix became singular at iteration {iteration}"
            ),
            Error::EigenNotConverged { size } => write!(
                f,
                "eigen-decomposition of a {size}x{size} matrix did not converge (non-finite input?)"
            ),
            Error::UnknownParamName {
                position,
                name,
                layout,
            } => write!(
                f,
                "names[{position}] = `{name}` is not a parameter name (names look like a0, d1, alpha0, theta1, beta1, x_t, rx_t, base_x); \
                 this model has {layout}"
            ),
            Error::ParamNotInModel {
                position,
                name,
                layout,
            } => write!(
                f,
                "names[{position}] = `{name}` is not in this model's parameter layout; it has {layout}"
            ),
            Error::TooFewConfigurations { got, need } => write!(
                f,
                "redundancy analysis: {} {} {}, fewer than the parameters need (at least {})",
                Count(got, "configuration", "configurations"),
                if got == 1 { "gives" } else { "give" },
                Count(got.saturating_mul(3), "position row", "position rows"),
                Count(need, "configuration", "configurations")
            ),
            Error::DegenerateConfigurations { distinct, need } => write!(
                f,
                "redundancy analysis: only {}, at least {need} needed (are all configurations equal?)",
                Count(distinct, "distinct configuration", "distinct configurations")
            ),
            Error::UnboundedJointLimits { joint } => write!(
                f,
                "redundancy analysis: joint {joint} has an infinite limit; give finite limits to sample configurations"
            ),
            Error::NonFiniteConfiguration { index } => {
                write!(f, "configuration {index} has a NaN or infinite joint value")
            }
            Error::AmbiguousRank {
                largest_gap,
                smallest,
            } => write!(
                f,
                "redundancy analysis: no clear gap in the singular values (largest ratio {largest_gap:.3e}, smallest/largest {smallest:.3e}); the rank is ambiguous"
            ),
            Error::ImplausibleInitialError {
                rms,
                reach,
                fraction,
            } => write!(
                f,
                "implausible data: the training RMS position error at the nominal model is {rms:.1} mm, \
                 more than {:.0} % of the robot's reach ({reach:.0} mm); geometric errors are millimetres. \
                 Likely causes: positions in metres read as millimetres (or the reverse), joint values in \
                 degrees read as radians, swapped joint columns, or measurements in another frame than the \
                 robot base (register the base first)",
                fraction * 100.0
            ),
            Error::ImplausibleDeviation {
                param,
                deviation,
                bound,
            } => write!(
                f,
                "implausible result: {param} deviates from nominal by {:.4} {unit}, beyond the bound of {:.4} {unit}; \
                 likely causes: {} (raise the bound only if such an error is real)",
                param.to_display_unit(deviation),
                param.to_display_unit(bound),
                if param.kind.is_compliance() {
                    "a joint whose gravity torque hardly varies over the poses, so that its compliance \
                     absorbs geometry (keep the terms of joints that carry large, varied torques), or link \
                     masses in the wrong unit (kg, centres of mass in mm)"
                } else {
                    "positions in metres read as millimetres, joint values in degrees read as radians, \
                     or swapped joint columns"
                },
                unit = param.display_unit()
            ),
            Error::Underdetermined { equations, rank } => write!(
                f,
                "underdetermined: {} give {equations} equations for {rank} identifiable parameters; \
                 measure at least {} poses (many more in practice)",
                Count(equations / 3, "pose", "poses"),
                rank.div_ceil(3)
            ),
            Error::DataRankDeficient {
                rank,
                identifiable,
                undetermined,
            } => write!(
                f,
                "the poses determine only {rank} of {identifiable} identifiable directions (identical or too similar poses?); \
                 they cannot determine {}: {undetermined}",
                Count(undetermined.total(), "parameter", "parameters"),
            ),
            Error::PlanTooManyPoses { select, candidates } => write!(
                f,
                "planning: cannot select {} from {}",
                Count(select, "pose", "poses"),
                Count(candidates, "candidate", "candidates")
            ),
            Error::PlanTooFewPoses {
                select,
                identifiable,
            } => write!(
                f,
                "planning: {} give {} position rows, fewer than the {identifiable} identifiable parameters; select at least {}",
                Count(select, "pose", "poses"),
                3 * select,
                identifiable.div_ceil(3)
            ),
            Error::CandidateOutsideLimits {
                candidate,
                joint,
                value,
                lower,
                upper,
            } => write!(
                f,
                "planning: candidate {} has joint {joint} at {value}, outside its limits [{lower}, {upper}]",
                candidate + 1
            ),
            Error::PlanSingular { poses } => write!(
                f,
                "planning: the {} leave a direction of the identifiable set unmeasured (singular information matrix)",
                Count(poses, "pose", "poses")
            ),
        }
    }
}

impl core::error::Error for Error {}

impl Error {
    /// `true` for the refusals of the guard rails ([`crate::guard`]): data or a result that
    /// do not fit the robot (units, joint columns, too few or too similar poses).
    pub fn is_guard(&self) -> bool {
        matches!(
            self,
            Error::ImplausibleInitialError { .. }
                | Error::ImplausibleDeviation { .. }
                | Error::Underdetermined { .. }
                | Error::DataRankDeficient { .. }
        )
    }
}

/// A field of a [`Sample`](crate::Sample), as named by [`Error::InvalidSample`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SampleField {
    /// Joint value `q_j` of joint `j` (1-based).
    Joint(usize),
    /// Coordinate of the measured position: 0 = x, 1 = y, 2 = z.
    Position(usize),
    /// The weight.
    Weight,
    /// Coordinate of the target point in the tool frame: 0 = x, 1 = y, 2 = z.
    Target(usize),
    /// An entry of the measured orientation's rotation matrix.
    Orientation,
    /// The orientation's weight, [`Orientation::mm_per_rad`](crate::Orientation::mm_per_rad).
    RotationWeight,
}

impl fmt::Display for SampleField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SampleField::Joint(j) => write!(f, "joint {j}"),
            SampleField::Position(a) => {
                let axis = ["x", "y", "z"].get(a).copied().unwrap_or("?");
                write!(f, "position {axis}")
            }
            SampleField::Weight => f.write_str("weight"),
            SampleField::Target(a) => {
                let axis = ["x", "y", "z"].get(a).copied().unwrap_or("?");
                write!(f, "target {axis}")
            }
            SampleField::Orientation => f.write_str("orientation"),
            SampleField::RotationWeight => f.write_str("rotation weight (mm per rad)"),
        }
    }
}

#[cfg(all(test, feature = "alloc"))]
mod tests {
    extern crate alloc;
    use alloc::string::{String, ToString};

    use super::*;
    use crate::params::{ParamId, ParamKind};
    use crate::{Kinematics, MdhChain, MdhJoint, MdhModel, ParamSet, Pose6, Sample};
    use nalgebra::{SVector, Vector3};

    /// The ZU18 layout: six joints, beta on joints 3 and 4, no base.
    fn zu18() -> MdhChain<6, 32> {
        let r = |a, d, alpha, beta| MdhJoint::revolute_deg(a, d, alpha, 0.0, beta, [-360.0, 360.0]);
        let model = MdhModel::new(
            [
                r(0.0, 142.65, 0.0, None),
                r(0.0, -181.65, 90.0, None),
                r(510.0, 0.0, 0.0, Some(0.0)),
                r(400.0, 27.65, 0.0, Some(0.0)),
                r(0.0, 115.0, 90.0, None),
                r(0.0, 103.5, -90.0, None),
            ],
            Pose6::translation(0.0, 0.0, 15.0),
        );
        MdhChain::new(model).unwrap()
    }

    const ZU18_NAMES: &str = "a0-a5, d1-d6, alpha0-alpha5, theta1-theta6, beta3, beta4, \
                              x_t, y_t, z_t, rx_t, ry_t, rz_t";

    #[test]
    fn a_name_not_in_the_model_is_named_with_the_valid_names() {
        let chain = zu18();
        let e = ParamSet::excluding(chain.layout(), &["d3", "theta7"]).unwrap_err();
        assert_eq!(
            e.to_string(),
            String::from("names[1] = `theta7` is not in this model's parameter layout; it has ")
                + ZU18_NAMES
        );
        let e = ParamSet::only(chain.layout(), &["beta2"]).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("names[0] = `beta2` is not in this model's parameter layout;"),
            "{e}"
        );
    }

    #[test]
    fn an_unparseable_name_is_named_with_what_names_look_like() {
        let chain = zu18();
        let e = ParamSet::excluding(chain.layout(), &["d3", "q7"]).unwrap_err();
        assert_eq!(
            e.to_string(),
            String::from(
                "names[1] = `q7` is not a parameter name (names look like a0, d1, alpha0, theta1, \
                 beta1, x_t, rx_t, base_x); this model has "
            ) + ZU18_NAMES
        );
        // A long name is cut at a character boundary and marked.
        let e = ParamSet::only(
            chain.layout(),
            &["x\u{e4}\u{e4}\u{e4}\u{e4}\u{e4}\u{e4}\u{e4}\u{e4}"],
        )
        .unwrap_err();
        let Error::UnknownParamName { name, .. } = e else {
            panic!("{e:?}");
        };
        assert_eq!(name.as_str(), "x\u{e4}\u{e4}\u{e4}\u{e4}\u{e4}\u{e4}");
        assert!(name.is_truncated());
        assert!(
            e.to_string()
                .contains("`x\u{e4}\u{e4}\u{e4}\u{e4}\u{e4}\u{e4}...`"),
            "{e}"
        );
    }

    #[test]
    fn layout_names_list_any_layout() {
        let id = |s| ParamId::parse(s).unwrap();
        // Two joints: no ranges; a base; a layout that is not an MDH chain's.
        let two = [
            "a0", "d1", "alpha0", "theta1", "a1", "d2", "alpha1", "theta2", "beta2", "base_x",
            "base_rz",
        ]
        .map(id);
        let names = LayoutNames::from_layout(&two);
        assert_eq!(
            names.to_string(),
            "a0, a1, d1, d2, alpha0, alpha1, theta1, theta2, beta2, base_x, base_rz"
        );
        assert!(names.contains(id("beta2")) && !names.contains(id("beta1")));
        assert!(!names.contains(id("x_t")));
        let toy = LayoutNames::from_layout(&["a0", "d1", "x_t"].map(id));
        assert_eq!(toy.to_string(), "a0, d1, x_t");
        assert_eq!(LayoutNames::from_layout(&[]).to_string(), "none");
        // Joints beyond the kept range are mentioned, not listed.
        let far = [ParamId::joint(ParamKind::D, 40), id("d2")];
        assert_eq!(
            LayoutNames::from_layout(&far).to_string(),
            "d2, entries of joints above 32"
        );
    }

    #[test]
    fn an_invalid_sample_names_its_field_and_value() {
        let q = SVector::<f64, 6>::from([0.1, 0.2, f64::NAN, 0.4, 0.5, 0.6]);
        let s = Sample::new(q, Vector3::new(1.0, 2.0, 3.0));
        assert_eq!(
            s.invalid(4).to_string(),
            "samples[4]: joint 3 is NaN; joint values must be finite"
        );
        let q = SVector::<f64, 6>::zeros();
        let s = Sample::new(q, Vector3::new(1.0, f64::INFINITY, 3.0));
        assert_eq!(
            s.invalid(0).to_string(),
            "samples[0]: position y is inf; positions must be finite"
        );
        let s = Sample::new(q, Vector3::zeros()).with_weight(-2.5);
        assert_eq!(s.invalid_field(), Some((SampleField::Weight, -2.5)));
        assert_eq!(
            s.invalid(7).to_string(),
            "samples[7]: weight is -2.5; weights must be finite and positive"
        );
        assert_eq!(Sample::new(q, Vector3::zeros()).invalid_field(), None);
    }

    #[test]
    fn counts_are_singular_or_plural() {
        let cases = [
            (
                Error::TooFewSamples { got: 1, need: 8 },
                "too few samples: 1 pose given, at least 8 needed",
            ),
            (
                Error::TooFewSamples { got: 5, need: 8 },
                "too few samples: 5 poses given, at least 8 needed",
            ),
            (
                Error::NotConverged {
                    iterations: 1,
                    step: 1.0,
                    residual: 2.0,
                },
                "identification did not converge in 1 iteration (last step 1e0 mm RMS, training RMS 2e0 mm)",
            ),
            (
                Error::CompensationNotConverged {
                    iterations: 1,
                    residual_mm: 1.0,
                    residual_rad: 0.0,
                },
                "compensation did not converge after 1 iteration: residual 1e0 mm, 0e0 rad",
            ),
            (
                Error::RankDeficient {
                    rank: 0,
                    expected: 1,
                },
                "least squares: the 1 estimated parameter has rank 0 at the nominal model (1 redundant or \
                 unobservable); remove it using the redundancy analysis, or use the adaptive ridge",
            ),
            (
                Error::RankDeficient {
                    rank: 22,
                    expected: 32,
                },
                "least squares: the 32 estimated parameters have rank 22 at the nominal model (10 redundant \
                 or unobservable); remove them using the redundancy analysis, or use the adaptive ridge",
            ),
            (
                Error::TooFewConfigurations { got: 1, need: 11 },
                "redundancy analysis: 1 configuration gives 3 position rows, fewer than the parameters \
                 need (at least 11 configurations)",
            ),
            (
                Error::TooFewConfigurations { got: 2, need: 1 },
                "redundancy analysis: 2 configurations give 6 position rows, fewer than the parameters \
                 need (at least 1 configuration)",
            ),
            (
                Error::DegenerateConfigurations {
                    distinct: 1,
                    need: 11,
                },
                "redundancy analysis: only 1 distinct configuration, at least 11 needed (are all \
                 configurations equal?)",
            ),
            (
                Error::ParamCountMismatch {
                    expected: 32,
                    got: 1,
                },
                "parameter count mismatch: the model has 32 parameters, the type was built for 1",
            ),
        ];
        for (e, text) in cases {
            assert_eq!(e.to_string(), text);
        }
    }

    #[test]
    fn errors_stay_small_and_copy() {
        fn copy<T: Copy>() {}
        copy::<Error>();
        assert!(
            core::mem::size_of::<Error>() <= 56,
            "{}",
            core::mem::size_of::<Error>()
        );
    }
}
