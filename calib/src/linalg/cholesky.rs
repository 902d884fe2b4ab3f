//! Cholesky factorisation `g + shift I = L L^T` of a small fixed-size symmetric matrix, and the
//! solve with it (compensation's `J J^T` and `J^T J`, `3 x 3` to `6 x 6`).
//!
//! The identification has no Cholesky: its ridge solves go through the symmetric
//! eigen-decomposition (every `lambda` from one factorisation) or the Givens triangular factor.

use nalgebra::SMatrix;
#[cfg(test)]
use nalgebra::SVector;

/// The lower Cholesky factor `L` (`g = L L^T`) of a small symmetric matrix `g` plus
/// `shift * I`; `None` unless positive definite.
///
/// A fixed-size, fully unrollable loop: for the 3 x 3 and 6 x 6 Gram matrices of compensation it
/// is several times cheaper than `nalgebra::Cholesky` (measured with callgrind), and it runs up
/// to `max_iter` times per control cycle.
#[inline(always)]
pub(crate) fn factor<const D: usize>(
    g: &SMatrix<f64, D, D>,
    shift: f64,
) -> Option<SMatrix<f64, D, D>> {
    let mut l = SMatrix::<f64, D, D>::zeros();
    for c in 0..D {
        let mut d = g[(c, c)] + shift;
        for k in 0..c {
            d -= l[(c, k)] * l[(c, k)];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let lcc = libm::sqrt(d);
        l[(c, c)] = lcc;
        let inv = 1.0 / lcc;
        for r in c + 1..D {
            let mut v = g[(r, c)];
            for k in 0..c {
                v -= l[(r, k)] * l[(c, k)];
            }
            l[(r, c)] = v * inv;
        }
    }
    Some(l)
}

/// Solves `L L^T x = b` with the factor `l` of [`factor`] (compensation applies the inverse
/// factor instead; kept for the tests).
#[cfg(test)]
pub(crate) fn solve<const D: usize>(
    l: &SMatrix<f64, D, D>,
    b: &SVector<f64, D>,
) -> SVector<f64, D> {
    let mut y = *b;
    for r in 0..D {
        let mut v = y[r];
        for k in 0..r {
            v -= l[(r, k)] * y[k];
        }
        y[r] = v / l[(r, r)];
    }
    for r in (0..D).rev() {
        let mut v = y[r];
        for k in r + 1..D {
            v -= l[(k, r)] * y[k];
        }
        y[r] = v / l[(r, r)];
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factor_solves_and_rejects_indefinite() {
        let g = SMatrix::<f64, 3, 3>::new(4.0, 2.0, 0.4, 2.0, 5.0, 1.0, 0.4, 1.0, 3.0);
        let l = factor(&g, 0.5).expect("positive definite");
        let shifted = g + SMatrix::<f64, 3, 3>::identity() * 0.5;
        assert!((l * l.transpose() - shifted).norm() < 1e-14);
        let b = SVector::<f64, 3>::new(1.0, -2.0, 0.5);
        let x = solve(&l, &b);
        assert!((shifted * x - b).norm() < 1e-14);
        assert!(factor(&g, -10.0).is_none());
        assert!(factor(&(g * f64::NAN), 0.0).is_none());
    }
}
