//! The one place where a robot known only at run time meets the library's const generics.
//!
//! `MdhModel<N>` and `MdhChain<N, P>` carry the joint count `N` and the parameter vector length
//! `P` in their types, but the command line reads the robot from a file. Every command is
//! therefore written once as a generic function
//! `fn cmd<const N: usize, const P: usize>(model: &RobotModel, ...) -> Result<T>` and called
//! through [`with_robot!`](crate::dispatch::with_robot), which hands the model's joint count to
//! the library's dispatch table [`calib::with_joints!`] (shared with the `robot!` macro): one
//! instance per joint count, `P = calib::dims::capacity(N)`, whatever betas and base the robot
//! has (see [`calib::dims`]).
//!
//! Supported: 1 to [`calib::dims::MAX_DISPATCH_DOF`] joints. Another count gets a clear error
//! ([`unsupported`]).

use crate::error::CliError;

/// Calls `f::<N, P>(args...)` (`f` a generic function in scope) for the joint count `N` of
/// `$model` (a `&RobotModel`), through the library's one dispatch table [`calib::with_joints!`].
///
/// ```ignore
/// let out = with_robot!(&model, pose(&model, &q))?;
/// ```
macro_rules! with_robot {
    ($model:expr, $f:ident ( $($arg:expr),* $(,)? )) => {{
        let m: &$crate::model::RobotModel = $model;
        let n = m.dof();
        calib::with_joints!(n, $f($($arg),*), Err($crate::dispatch::unsupported(n)))
    }};
}

pub(crate) use with_robot;

/// The error for a robot whose joint count has no compiled instance.
pub(crate) fn unsupported(n: usize) -> CliError {
    CliError::new(format!(
        "robot with {} is not supported by this build (supported: 1 to {} joints)",
        crate::output::count(n, "joint", "joints"),
        calib::dims::MAX_DISPATCH_DOF
    ))
}
