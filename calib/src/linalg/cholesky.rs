//! Inverse Cholesky factor `X = L^-1` (`g + shift I = L L^T`) of a small fixed-size symmetric
//! matrix (compensation's `J J^T` and `J^T J`, `3 x 3` to `6 x 6`): `(g + shift I)^-1 = X^T X`,
//! so that every solve with it is two triangular products without a division.
//!
//! The identification has no Cholesky: its ridge solves go through the symmetric
//! eigen-decomposition (every `lambda` from one factorisation) or the triangular factor.

use crate::unroll::unrolled;
use nalgebra::SMatrix;

/// [`factor`] returning `X` by value (the tests').
#[cfg(test)]
pub(crate) fn factor_owned<const D: usize>(
    g: &SMatrix<f64, D, D>,
    shift: f64,
) -> Option<(SMatrix<f64, D, D>, f64)> {
    let mut x = SMatrix::<f64, D, D>::zeros();
    factor(g, shift, &mut x).map(|pivots| (x, pivots))
}

/// The inverse `X = L^-1` of the lower Cholesky factor `L` of `g + shift I` (lower
/// triangular), written into `x` (every entry, zero above the diagonal: callers keep it in
/// place, without copies; unspecified when `None`), and the product of the pivots of `L`,
/// `sqrt(det(g + shift I))`; `None` unless positive definite (numerically: every pivot
/// positive, finite, and with a finite reciprocal).
///
/// Only the lower triangle of `g` is read. The factorisation is the square-root-free
/// `g + shift I = L1 D L1^T` (`L1` unit lower triangular), column by column with the reciprocal
/// pivots `1 / D_cc`; then `L1^-1` by forward substitution, and `X = D^-1/2 L1^-1`, so that
/// `L = L1 D^1/2`. One division per row, and the square roots are off the dependency chain:
/// each pivot waits for a division, two multiplications and a subtraction, not for a square
/// root as well. A fixed-size loop, written out column by column ([`unrolled`]: left to
/// itself, LLVM keeps the factorisation's column loop as a loop for `D = 6`, with its inner
/// loops' trip counts tested at run time, and a pose compensation, which factors twice, takes
/// more instructions). For the 3 x 3 and 6 x 6 Gram matrices of compensation it is several
/// times cheaper than `nalgebra::Cholesky` and an inversion (callgrind), and it runs up to
/// `max_iter` times per control cycle.
#[inline(always)]
pub(crate) fn factor<const D: usize>(
    g: &SMatrix<f64, D, D>,
    shift: f64,
    x: &mut SMatrix<f64, D, D>,
) -> Option<f64> {
    // L1 by columns, with `w = L1 D` (the products the next pivots subtract) and the
    // reciprocal pivots. `w` and `L1` are kept in `x` itself, which needs no other storage (nor
    // its zeroing) and whose entries on entry are never read: `w` in the strict lower triangle,
    // `L1` transposed in the strict upper one (`L1[(r, c)]` at `x[(c, r)]`).
    let mut scale = [0.0; D];
    let mut inv_pivots = 1.0;
    // Written out: see above.
    unrolled!(D, |c| {
        let mut d = g[(c, c)] + shift;
        for k in 0..c {
            d -= x[(c, k)] * x[(k, c)];
        }
        // Not positive, NaN, infinite, or so small (subnormal) that its reciprocal overflows.
        if !(f64::MIN_POSITIVE..f64::INFINITY).contains(&d) {
            return None;
        }
        let inv = 1.0 / d;
        // 1 / L_cc: off the chain of pivots.
        scale[c] = crate::float::sqrt(inv);
        inv_pivots *= scale[c];
        for r in c + 1..D {
            let mut v = g[(r, c)];
            for k in 0..c {
                v -= x[(r, k)] * x[(k, c)];
            }
            x[(r, c)] = v;
            x[(c, r)] = v * inv;
        }
    });
    // L1^-1 by forward substitution (unit diagonal), each row scaled by 1 / L_rr, column by
    // column into the lower triangle (over `w`, no longer needed). Column `c` reads the columns
    // of `L1` from `c` on; the upper entries it zeroes held `L1`'s row `c` left of `c`, whose
    // columns are done.
    for c in 0..D {
        for r in 0..c {
            x[(r, c)] = 0.0;
        }
        x[(c, c)] = scale[c];
        let mut col = [0.0; D];
        for r in c + 1..D {
            let mut t = x[(c, r)];
            for k in c + 1..r {
                t += x[(k, r)] * col[k];
            }
            col[r] = -t;
            x[(r, c)] = -t * scale[r];
        }
    }
    Some(1.0 / inv_pivots)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factor_inverts_and_rejects_indefinite() {
        // Lower triangle only: the upper one is garbage and must not be read.
        let g = SMatrix::<f64, 3, 3>::new(4.0, 9.0, 9.0, 2.0, 5.0, 9.0, 0.4, 1.0, 3.0);
        let (x, pivots) = factor_owned(&g, 0.5).expect("positive definite");
        let sym = SMatrix::<f64, 3, 3>::new(4.0, 2.0, 0.4, 2.0, 5.0, 1.0, 0.4, 1.0, 3.0);
        let shifted = sym + SMatrix::<f64, 3, 3>::identity() * 0.5;
        assert!((x.transpose() * x * shifted - SMatrix::<f64, 3, 3>::identity()).norm() < 1e-14);
        assert!(x[(0, 1)] == 0.0 && x[(0, 2)] == 0.0 && x[(1, 2)] == 0.0);
        assert!((pivots * pivots - shifted.determinant()).abs() < 1e-12 * shifted.determinant());
        assert!(factor_owned(&g, -10.0).is_none());
        assert!(factor_owned(&(g * f64::NAN), 0.0).is_none());
        assert!(factor_owned(&(g * f64::INFINITY), 0.0).is_none());
        // A last pivot whose reciprocal overflows: rejected, not an infinite `X`.
        let tiny = SMatrix::<f64, 2, 2>::new(1.0, 0.0, 0.0, 1e-310);
        assert!(factor_owned(&tiny, 0.0).is_none());
    }

    /// 6 x 6 Gram matrices of seeded random Jacobians, from well to badly conditioned: `X` is
    /// the inverse of `nalgebra`'s Cholesky factor, and the pivot product its diagonal's.
    /// Largest differences measured over the 200: 1.8e-11 relative in both (the square-root
    /// Cholesky this replaced: 1.0e-11); they follow the condition number, not the method.
    #[test]
    fn factor_matches_nalgebra_cholesky() {
        let mut rng = crate::rng::Rng::seed_from_u64(5);
        for n in 0..200 {
            let mut j = SMatrix::<f64, 6, 6>::from_fn(|_, _| rng.uniform(-1.0, 1.0));
            // Shrink one row: condition numbers of g up to about 1e12.
            let weak = 10f64.powi(-(n % 7));
            for c in 0..6 {
                j[(5, c)] *= weak;
            }
            let g = j * j.transpose();
            let shift = if n % 2 == 0 { 0.0 } else { 1e-3 };
            let (x, pivots) = factor_owned(&g, shift).expect("positive definite");
            let shifted = g + SMatrix::<f64, 6, 6>::identity() * shift;
            let l = nalgebra::Cholesky::new(shifted)
                .expect("positive definite")
                .unpack();
            let reference = l.try_inverse().expect("regular");
            // Relative to the entry sizes of L^-1 (its largest, about 1 / sqrt(lambda_min)).
            let size = reference.amax();
            let err = (x - reference).amax() / size;
            assert!(err <= 1e-9, "{n}: {err:e}");
            assert!((0..6).all(|r| (r + 1..6).all(|c| x[(r, c)] == 0.0)));
            // The smallest pivot carries a relative rounding error of up to about eps times the
            // condition number in either implementation.
            let det = l.diagonal().product();
            assert!((pivots - det).abs() <= 1e-9 * det, "{n}: {pivots} {det}");
            // `x` is also the factorisation's scratch space: what it held before is never read
            // (bit for bit the same result from a NaN-filled `x`).
            let mut dirty = SMatrix::<f64, 6, 6>::from_element(f64::NAN);
            assert_eq!(factor(&g, shift, &mut dirty), Some(pivots));
            assert_eq!(dirty, x);
        }
    }
}
