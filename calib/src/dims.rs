//! From run-time sizes to const generics.
//!
//! The kernels and solvers are const-generic in the number of joints `N` and parameters `P`,
//! but a robot read from a file at run time (a URDF, a model file) has its sizes only then.
//! [`with_dims!`](crate::with_dims) is the one place that maps `(n, p)` to a compiled instance;
//! the `robot!` macro (at expansion time) and the command line use it.

/// The largest number of joints [`with_dims!`](crate::with_dims) has instances for.
pub const MAX_DISPATCH_DOF: usize = 7;

/// Calls the generic function `f::<N, P>(args...)` whose const sizes equal the run-time values
/// `(n, p)`, or evaluates `fallback` when no instance exists (`n` above
/// [`MAX_DISPATCH_DOF`], or `p` outside `4 n + 6 ..= 5 n + 12`).
///
/// ```
/// fn count<const N: usize, const P: usize>(scale: usize) -> usize {
///     (N + P) * scale
/// }
/// let (n, p) = (6, 32); // known only at run time
/// assert_eq!(calib::with_dims!((n, p), count(2), 0), 76);
/// assert_eq!(calib::with_dims!((9, 50), count(2), 0), 0);
/// ```
#[macro_export]
macro_rules! with_dims {
    (($n:expr, $p:expr), $f:ident ( $($arg:expr),* $(,)? ), $fallback:expr) => {
        $crate::with_dims!(@table ($n, $p), $f, ($($arg),*), $fallback;
            1 => [10 11 12 13 14 15 16 17],
            2 => [14 15 16 17 18 19 20 21 22],
            3 => [18 19 20 21 22 23 24 25 26 27],
            4 => [22 23 24 25 26 27 28 29 30 31 32],
            5 => [26 27 28 29 30 31 32 33 34 35 36 37],
            6 => [30 31 32 33 34 35 36 37 38 39 40 41 42],
            7 => [34 35 36 37 38 39 40 41 42 43 44 45 46 47]
        )
    };
    (@table ($n:expr, $p:expr), $f:ident, $args:tt, $fallback:expr; $($dof:literal => [$($pc:literal)*]),*) => {
        match ($n, $p) {
            $($( ($dof, $pc) => $f::<$dof, $pc> $args, )*)*
            _ => $fallback,
        }
    };
}
