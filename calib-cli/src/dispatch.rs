//! The one place where a robot known only at run time meets the library's const generics.
//!
//! `MdhModel<N>` and `MdhChain<N, P>` carry the joint count `N` and the parameter count
//! `P = 4 N + betas + 6 (+ 6 with a base)` in their types, but the command line reads the robot
//! from a file. Every command is therefore written once as a generic function
//! `fn cmd<const N: usize, const P: usize>(model: &RobotModel, ...) -> Result<T>` and called
//! through [`with_robot!`](crate::dispatch::with_robot), which matches `(N, P)` of the model against the
//! supported combinations and calls the right instance.
//!
//! Supported: `N` in `1..=7`, `P` in `4 N + 6 ..= 5 N + 12` (every beta count `0..=N`, with or
//! without a base): 77 combinations. A robot outside this range gets a clear error
//! ([`unsupported`]).

use crate::error::CliError;

/// Calls `f::<N, P>(args...)` (`f` a generic function in scope) for the `(N, P)` of `$model` (a `&RobotModel`).
///
/// ```ignore
/// let out = with_robot!(&model, pose(&model, &q))?;
/// ```
macro_rules! with_robot {
    ($model:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        $crate::dispatch::with_robot!(@table $model, $f, ($($arg),*);
            1 => [10 11 12 13 14 15 16 17],
            2 => [14 15 16 17 18 19 20 21 22],
            3 => [18 19 20 21 22 23 24 25 26 27],
            4 => [22 23 24 25 26 27 28 29 30 31 32],
            5 => [26 27 28 29 30 31 32 33 34 35 36 37],
            6 => [30 31 32 33 34 35 36 37 38 39 40 41 42],
            7 => [34 35 36 37 38 39 40 41 42 43 44 45 46 47]
        )
    };
    (@table $model:expr, $f:ident, $args:tt; $($n:literal => [$($p:literal)*]),*) => {{
        let m: &$crate::model::RobotModel = $model;
        match (m.dof(), m.param_count()) {
            $($( ($n, $p) => $f::<$n, $p> $args, )*)*
            (n, p) => Err($crate::dispatch::unsupported(n, p)),
        }
    }};
}

pub(crate) use with_robot;

/// The error for a robot whose sizes have no compiled instance.
pub(crate) fn unsupported(n: usize, p: usize) -> CliError {
    CliError::new(format!(
        "robot with {n} joints and {p} parameters is not supported by this build \
         (supported: 1 to 7 joints, 4N+6 to 5N+12 parameters)"
    ))
}
