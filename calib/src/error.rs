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
    /// The model given to [`MdhChain::with_structure`](crate::MdhChain::with_structure) does
    /// not have the structure (joint kinds, which joints have beta, beta placement, base) the
    /// specialised kernel was built for. Use the model the robot type was generated from.
    StructureMismatch,
    /// Entry `index` of a parameter vector is NaN or infinite.
    NonFiniteParam {
        /// 0-based index into the parameter vector.
        index: usize,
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
            Error::StructureMismatch => write!(
                f,
                "the model's structure (joint kinds, beta joints, beta placement, base) differs from the one the kernel was built for"
            ),
            Error::NonFiniteParam { index } => {
                write!(f, "parameter vector entry {index} is NaN or infinite")
            }
        }
    }
}

impl core::error::Error for Error {}
