//! Inverse Cholesky factor `X = L^-1` (`g + shift I = L L^T`) of a small fixed-size symmetric
//! matrix (compensation's `J J^T` and `J^T J`, `3 x 3` to `6 x 6`): `(g + shift I)^-1 = X^T X`,
//! so that every solve with it is two triangular products without a division.
//!
//! The identification has no Cholesky: its ridge solves go through the symmetric
//! eigen-decomposition (every `lambda` from one factorisation) or the triangular factor.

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
/// positive and finite).
///
/// Only the lower triangle of `g` is read. `L` column by column, keeping the reciprocal pivots,
/// then `X` by forward substitution with them (`X_rr = 1 / L_rr`,
/// `X_rc = -X_rr sum_(c <= k < r) L_rk X_kc`): one division per row in all. A fixed-size, fully
/// unrollable loop: for the 3 x 3 and 6 x 6 Gram matrices of compensation it is several times
/// cheaper than `nalgebra::Cholesky` and an inversion (measured with callgrind), and it runs up
/// to `max_iter` times per control cycle.
#[inline(always)]
pub(crate) fn factor<const D: usize>(
    g: &SMatrix<f64, D, D>,
    shift: f64,
    x: &mut SMatrix<f64, D, D>,
) -> Option<f64> {
    // L by columns, keeping the reciprocal pivots.
    let mut l = SMatrix::<f64, D, D>::zeros();
    let mut rinv = [0.0; D];
    let mut pivots = 1.0;
    for c in 0..D {
        let mut d = g[(c, c)] + shift;
        for k in 0..c {
            d -= l[(c, k)] * l[(c, k)];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let lcc = libm::sqrt(d);
        let inv = 1.0 / lcc;
        if inv <= 0.0 {
            // An infinite pivot.
            return None;
        }
        pivots *= lcc;
        rinv[c] = inv;
        for r in c + 1..D {
            let mut v = g[(r, c)];
            for k in 0..c {
                v -= l[(r, k)] * l[(c, k)];
            }
            l[(r, c)] = v * inv;
        }
    }
    // X = L^-1 by forward substitution, multiplying by the reciprocal pivots.
    for c in 0..D {
        for r in 0..c {
            x[(r, c)] = 0.0;
        }
        x[(c, c)] = rinv[c];
        for r in c + 1..D {
            let mut t = 0.0;
            for k in c..r {
                t += l[(r, k)] * x[(k, c)];
            }
            x[(r, c)] = -t * rinv[r];
        }
    }
    Some(pivots)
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
    }
}
