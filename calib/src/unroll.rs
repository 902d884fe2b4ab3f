//! Loops written out at compile time (see [`unrolled`]).

/// Runs `$body` for `$i` in `0..$n`, written out for the first eight values so that the
/// compiler sees straight-line code for up to eight (joints of a robot, columns of a matrix),
/// and as a loop after that. LLVM does not fully unroll such loops by itself when their bodies are large: the link
/// loops of the kinematic kernels (`chain`), and the column loops of the Cholesky factor
/// (`linalg::cholesky`), whose inner loops have a trip count that depends on the column.
/// `$n` must be a constant (a const generic parameter). Each guard is an inline `const`
/// block, so the copies past `$n` (and the loop, for up to eight joints) are dropped when the
/// function is instantiated, before code generation: with a plain `if $k < $n` every copy
/// and the loop would go to LLVM in every instance, for it to remove them.
macro_rules! unrolled {
    ($n:expr, |$i:ident| $body:block) => {{
        unrolled!(@each $n, $i, $body, 0 1 2 3 4 5 6 7);
        if const { $n > 8 } {
            #[allow(clippy::needless_range_loop)]
            for $i in 8..$n $body
        }
    }};
    (@each $n:expr, $i:ident, $body:block, $($k:literal)*) => {
        $(
            if const { $k < $n } {
                let $i: usize = $k;
                $body
            }
        )*
    };
}
pub(crate) use unrolled;
