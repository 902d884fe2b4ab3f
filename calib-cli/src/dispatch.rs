//! The one place where a robot known only at run time meets the library's const generics.
//!
//! `MdhModel<N>` and `MdhChain<N, P>` carry the joint count `N` and the parameter count
//! `P = 4 N + betas + 6 (+ 6 with a base)` in their types, but the command line reads the robot
//! from a file. Every command is therefore written once as a generic function
//! `fn cmd<const N: usize, const P: usize>(model: &RobotModel, ...) -> Result<T>` and called
//! through [`with_robot!`](crate::dispatch::with_robot), which hands `(N, P)` of the model to the
//! library's dispatch table [`calib::with_dims!`] (shared with the `robot!` macro) and calls the
//! right instance.
//!
//! Supported: `N` in `1..=7`, `P` in `4 N + 6 ..= 5 N + 12` (every beta count `0..=N`, with or
//! without a base): 77 combinations. A robot outside this range gets a clear error
//! ([`unsupported`]).

use crate::error::CliError;

/// Calls `f::<N, P>(args...)` (`f` a generic function in scope) for the `(N, P)` of `$model`
/// (a `&RobotModel`), through the library's one dispatch table [`calib::with_dims!`].
///
/// ```ignore
/// let out = with_robot!(&model, pose(&model, &q))?;
/// ```
macro_rules! with_robot {
    ($model:expr, $f:ident ( $($arg:expr),* $(,)? )) => {{
        let m: &$crate::model::RobotModel = $model;
        let (n, p) = (m.dof(), m.param_count());
        calib::with_dims!((n, p), $f($($arg),*), Err($crate::dispatch::unsupported(n, p)))
    }};
}

pub(crate) use with_robot;

/// The error for a robot whose sizes have no compiled instance.
pub(crate) fn unsupported(n: usize, p: usize) -> CliError {
    CliError::new(format!(
        "robot with {} and {} is not supported by this build \
         (supported: 1 to 7 joints, 4N+6 to 5N+12 parameters)",
        crate::output::count(n, "joint", "joints"),
        crate::output::count(p, "parameter", "parameters")
    ))
}
