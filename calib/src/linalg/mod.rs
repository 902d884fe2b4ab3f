//! The dense kernels shared by the analysis, the solvers and compensation: one implementation
//! of each, on fixed-size stack values, no heap, no panics.
//!
//! | kernel | file | used by |
//! |---|---|---|
//! | [`dot`], [`norm2`] | `linalg/mod.rs` | everywhere below |
//! | Givens rotation of a row into an upper-triangular factor ([`givens::rotate_in`]) | `linalg/givens.rs` | the redundancy analysis's triangular factor (identification's [`crate::solve::QrAccumulator`] folds rows in by Householder reflections) |
//! | symmetric eigen-decomposition, Householder + implicit QL ([`SymEigen`]) | `linalg/sym_eigen.rs` | identification: rank check, the least-squares solve, statistics |
//! | Householder tridiagonalisation with kept reflectors and shifted tridiagonal solves ([`Tridiagonal`]) | `linalg/tridiag.rs` | the ridge cross-validation (every `lambda` in `O(n)` per fold) |
//! | singular values by one-sided Jacobi ([`jacobi::singular_values`]) | `linalg/jacobi.rs` | the redundancy analysis's rank decision |
//! | small fixed-size Cholesky factorisation returning the inverse lower factor ([`cholesky::factor`]) | `linalg/cholesky.rs` | compensation (`3 x 3` and `6 x 6` Gram matrices) |
//!
//! # Why both a symmetric eigen-decomposition and a Jacobi SVD
//!
//! They answer different questions at different costs.
//!
//! - The **redundancy analysis** decides a numerical rank from singular values spread over
//!   14 orders of magnitude (exact redundancies at rounding level, genuine second-order
//!   effects near `1e-7` of the largest). It runs the one-sided Jacobi method on the columns
//!   of the triangular factor `R` of the stacked Jacobian: it never forms `J^T J`, and it
//!   computes small singular values with high *relative* accuracy. It runs once per model and
//!   needs no singular vectors; its cost (several sweeps of `6 n^3` flops) does not matter.
//! - The **identification** needs the eigenbasis of the `n x n` Gram matrix `G = J^T W J`
//!   itself for the rank check and the statistics (once per run): the cheapest dense method
//!   with eigenvectors (tridiagonalisation and QL, about `9 n^3` flops). Its eigenvalues are
//!   accurate to rounding of the *largest* one; the directions it cannot resolve are handled
//!   by the triangular factor (see [`crate::identify`]). The cross-validation, which runs `k`
//!   times per Gauss-Newton iteration, needs `(G_train + lambda I)^-1` for every `lambda` of
//!   the grid but not the spectrum: it stops after the tridiagonalisation ([`Tridiagonal`],
//!   `(4/3) n^3` flops), and each `lambda` is then an `O(n)` tridiagonal solve.
//!
//! nalgebra's fixed-size decompositions would need type-level arithmetic bounds on `P`
//! (`Const<P>: DimMin<..>`, `DimSub<..>`) that would leak into every generic caller, and the
//! solvers work on a leading block whose size is only known at run time; hence these kernels
//! on plain `[[f64; P]; P]` arrays. Compensation's Cholesky works on nalgebra's `SMatrix`,
//! whose sizes are known, and is several times cheaper than `nalgebra::Cholesky` at `3 x 3`
//! and `6 x 6`.

pub(crate) mod cholesky;
pub(crate) mod givens;
pub(crate) mod jacobi;
mod sym_eigen;
mod tridiag;

pub(crate) use sym_eigen::SymEigen;
pub(crate) use tridiag::Tridiagonal;

/// A `P x P` row-major matrix on the stack.
pub(crate) type Square<const P: usize> = [[f64; P]; P];

/// Dot product of two slices (over the shorter length).
///
/// Four interleaved partial sums (`k mod 4`), added pairwise at the end, then the remainder
/// left to right: the compiler vectorises the loop, and the additions do not wait on one
/// another (a single running sum is bound by the latency of one addition per element).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    let mut acc = [0.0; 4];
    for (x, y) in ca.zip(cb) {
        for ((s, xi), yi) in acc.iter_mut().zip(x).zip(y) {
            *s += xi * yi;
        }
    }
    let mut s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// `sqrt(x^2 + y^2)` without `hypot`'s overflow and underflow protection, at a fraction of its
/// cost. The callers' entries are unit-scaled or in mm and rad, far from `1e+-154`.
#[inline(always)]
pub(crate) fn norm2(x: f64, y: f64) -> f64 {
    crate::float::sqrt(x * x + y * y)
}

/// Rotation matrix about x by `a` (rad).
pub(crate) fn rx(a: f64) -> nalgebra::Matrix3<f64> {
    let (s, c) = crate::trig::sin_cos(a);
    nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation matrix about y by `a` (rad).
pub(crate) fn ry(a: f64) -> nalgebra::Matrix3<f64> {
    let (s, c) = crate::trig::sin_cos(a);
    nalgebra::Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation matrix about z by `a` (rad).
pub(crate) fn rz(a: f64) -> nalgebra::Matrix3<f64> {
    let (s, c) = crate::trig::sin_cos(a);
    nalgebra::Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}
