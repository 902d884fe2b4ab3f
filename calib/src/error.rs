//! The one error type of the crate.

use core::fmt;

/// Everything that can go wrong in `calib`.
///
/// Every variant is a small `Copy` struct of numbers, so errors can be returned from `no_std`
/// real-time code without allocation. `Display` writes a one-line message that says what and
/// where (joint, parameter index).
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
    /// The tool or base transform has a NaN or infinite entry.
    NonFiniteTransform {
        /// `true` for the base transform, `false` for the tool.
        base: bool,
    },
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
    NotConverged {
        /// Steps taken.
        iterations: usize,
        /// Position residual left (mm).
        residual_mm: f64,
        /// Orientation residual left (rad; 0 for position targets).
        residual_rad: f64,
    },
    /// A solver option is out of range (NaN, negative, or zero where it must be positive).
    ///
    /// `option` names the field of the options struct; see its documentation for the range.
    InvalidOption {
        /// Name of the option field.
        option: &'static str,
        /// The value given.
        value: f64,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::ParamCountMismatch { expected, got } => write!(
                f,
                "parameter count mismatch: the model has {expected} parameters, the type was built for {got}"
            ),
            Error::NonFiniteJoint { joint } => {
                write!(f, "joint {joint}: a nominal MDH value is NaN or infinite")
            }
            Error::InvalidLimits { joint, lower, upper } => write!(
                f,
                "joint {joint}: invalid joint limits [{lower}, {upper}] (lower must be <= upper, both finite)"
            ),
            Error::NonFiniteTransform { base } => write!(
                f,
                "{} transform has a NaN or infinite entry",
                if base { "base" } else { "tool" }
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
            Error::NotConverged {
                iterations,
                residual_mm,
                residual_rad,
            } => write!(
                f,
                "not converged after {iterations} iterations: residual {residual_mm:e} mm, {residual_rad:e} rad"
            ),
            Error::InvalidOption { option, value } => {
                write!(f, "option `{option}` = {value} is out of range")
            }
        }
    }
}

impl core::error::Error for Error {}
