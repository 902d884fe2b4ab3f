//! Linear-algebra building blocks of the identification: normal equations accumulated pose by
//! pose, a symmetric eigen-decomposition, a tridiagonal reduction, the ridge solve and k-fold
//! cross-validation.
//!
//! Everything here works on fixed-size arrays on the stack: memory depends on the parameter
//! count `P` (and on the fold count for cross-validation), never on the number of poses.
//! The iterative loop that uses these pieces is [`crate::identify`].
//!
//! | piece | file | stack |
//! |---|---|---|
//! | `NormalEquations` (`J^T W J`, `J^T W e`, `e^T W e`) | `solve/mod.rs` | `8 P^2 + 8 P + 32` bytes |
//! | `SymEigen` | `linalg/sym_eigen.rs` | `8 P^2 + 8 P + 8` bytes (+ the same again while it runs) |
//! | `RidgeSolve` (one eigen-decomposition, any `lambda`) | `solve/ridge.rs` | `16 P` bytes + a reference |
//! | `QrAccumulator` (`R` with `R^T R = J^T W J`, Householder reflections pose by pose; precise ridge solve) | `solve/qr.rs` | `8 P^2 + 8 P + 16` bytes (+ the same while solving) |
//! | `FoldAssignment`, `cross_validate` | `solve/kfold.rs` | a training copy, a `Tridiagonal` reduction and its work copy, the held-out factor in its basis (`8 P^2` bytes each); the caller holds the per-fold `NormalEquations` and `QrAccumulator`s |

// `!(x > 0.0)` rejects NaN as well, on purpose; index loops mirror the matrix formulas.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

mod kfold;
mod qr;
mod ridge;

pub(crate) use crate::linalg::{Square, SymEigen};
pub(crate) use kfold::{cross_validate, cross_validate_precise, FoldAssignment};
pub use kfold::{CvCurve, CvRule, LambdaGrid, CV_TIE, MAX_FOLDS, MAX_LAMBDAS};
pub(crate) use qr::QrAccumulator;
pub(crate) use ridge::{RidgeSolve, NULL_TOL};

#[cfg(test)]
pub(crate) use crate::linalg::dot;

/// Normal equations of a weighted linear least-squares problem `min sum_i w_i |J_i u - e_i|^2`,
/// accumulated one pose (three rows) at a time on the leading `n` unknowns.
///
/// `gram = sum w J^T J`, `rhs = sum w J^T e`, `ee = sum w e^T e`. [`add_pose`](Self::add_pose)
/// fills only the upper triangle of `gram`; call [`symmetrize`](Self::symmetrize) once after the
/// last pose. Sums and differences of accumulators (k-fold cross-validation trains each fold on
/// the total minus that fold) are plain entry-wise operations.
#[derive(Clone, Copy, Debug)]
pub(crate) struct NormalEquations<const P: usize> {
    /// Number of unknowns in use (the leading block).
    pub n: usize,
    /// `J^T W J` (leading `n x n` block).
    pub gram: Square<P>,
    /// `J^T W e` (leading `n` entries).
    pub rhs: [f64; P],
    /// `e^T W e`.
    pub ee: f64,
    /// Sum of the pose weights.
    pub weight: f64,
    /// Number of poses added.
    pub poses: usize,
}

impl<const P: usize> NormalEquations<P> {
    /// Empty equations on the leading `n <= P` unknowns (`n` is clamped to `P`).
    pub(crate) const fn zeros(n: usize) -> Self {
        NormalEquations {
            n: if n > P { P } else { n },
            gram: [[0.0; P]; P],
            rhs: [0.0; P],
            ee: 0.0,
            weight: 0.0,
            poses: 0,
        }
    }

    /// Empties the equations in place on the leading `n <= P` unknowns (`n` clamped to `P`):
    /// as [`zeros`](Self::zeros) for everything that is read (the leading block), without
    /// writing the whole array.
    pub(crate) fn clear(&mut self, n: usize) {
        self.n = clear_leading(&mut self.gram, &mut self.rhs, n);
        self.ee = 0.0;
        self.weight = 0.0;
        self.poses = 0;
    }

    /// Adds one pose: three rows `jac[r][0..n]` with residuals `e[r]`, weight `w`.
    /// Only the upper triangle of `gram` is updated.
    #[inline]
    pub(crate) fn add_pose(&mut self, jac: &[[f64; P]; 3], e: &[f64; 3], w: f64) {
        self.add_rows(jac, e, w);
        self.weight += w;
        self.poses += 1;
    }

    /// Adds three more rows of the last pose added (its orientation rows), weight `w`, without
    /// counting another pose or its weight again.
    #[inline]
    pub(crate) fn add_rows(&mut self, jac: &[[f64; P]; 3], e: &[f64; 3], w: f64) {
        let n = self.n;
        let [j0, j1, j2] = jac;
        for a in 0..n {
            let (x0, x1, x2) = (w * j0[a], w * j1[a], w * j2[a]);
            let row = &mut self.gram[a][a..n];
            for (((g, y0), y1), y2) in row.iter_mut().zip(&j0[a..n]).zip(&j1[a..n]).zip(&j2[a..n]) {
                *g += x0 * y0 + x1 * y1 + x2 * y2;
            }
            self.rhs[a] += x0 * e[0] + x1 * e[1] + x2 * e[2];
        }
        self.ee += w * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    }

    /// Copies the upper triangle of `gram` into the lower one.
    pub(crate) fn symmetrize(&mut self) {
        for a in 0..self.n {
            for b in 0..a {
                self.gram[a][b] = self.gram[b][a];
            }
        }
    }

    #[cfg(test)]
    /// `self + other` (both symmetric, same `n`).
    pub(crate) fn plus(&self, other: &Self) -> Self {
        self.combine(other, 1.0)
    }

    #[cfg(test)]
    /// `self - other` (both symmetric, same `n`): the equations of the poses in `self` that are
    /// not in `other`.
    pub(crate) fn minus(&self, other: &Self) -> Self {
        self.combine(other, -1.0)
    }

    #[cfg(test)]
    fn combine(&self, other: &Self, sign: f64) -> Self {
        let mut out = *self;
        out.add_scaled(other, sign);
        out
    }

    /// `self += sign * other` in place (`sign` is `1` or `-1`), without the copies of
    /// [`plus`](Self::plus) and [`minus`](Self::minus).
    pub(crate) fn add_scaled(&mut self, other: &Self, sign: f64) {
        let n = self.n;
        for (o, b) in self.gram.iter_mut().zip(&other.gram).take(n) {
            for (x, y) in o[..n].iter_mut().zip(&b[..n]) {
                *x += sign * y;
            }
        }
        for (x, y) in self.rhs[..n].iter_mut().zip(&other.rhs[..n]) {
            *x += sign * y;
        }
        self.ee += sign * other.ee;
        self.weight += sign * other.weight;
        self.poses = if sign > 0.0 {
            self.poses + other.poses
        } else {
            self.poses.saturating_sub(other.poses)
        };
    }

    #[cfg(test)]
    /// `u^T G u - 2 rhs^T u + ee`: the weighted squared residual `sum w |e - J u|^2` of these
    /// poses after the linear step `u` (used for held-out folds).
    pub(crate) fn residual_after(&self, u: &[f64; P]) -> f64 {
        let n = self.n;
        let mut quad = 0.0;
        for (ua, row) in u[..n].iter().zip(&self.gram) {
            quad += ua * dot(&row[..n], &u[..n]);
        }
        quad - 2.0 * dot(&self.rhs[..n], &u[..n]) + self.ee
    }
}

/// A random pose for the solver unit tests: three Jacobian rows uniform in `[-1, 1]` on the
/// first `cols` columns (the rest exactly zero) and three standard normal residuals, drawn in
/// that order from `rng`.
#[cfg(test)]
pub(crate) fn random_pose<const P: usize>(
    rng: &mut crate::rng::Rng,
    cols: usize,
) -> ([[f64; P]; 3], [f64; 3]) {
    let mut jac = [[0.0; P]; 3];
    for row in &mut jac {
        for x in row.iter_mut().take(cols) {
            *x = rng.uniform(-1.0, 1.0);
        }
    }
    (jac, [rng.normal(), rng.normal(), rng.normal()])
}

/// Zeroes the leading `n x n` block of `m` and the first `n` entries of `v` (`n` clamped to
/// `P`), and returns the clamped `n`: the in-place emptying shared by [`NormalEquations`] and
/// [`QrAccumulator`].
pub(crate) fn clear_leading<const P: usize>(
    m: &mut Square<P>,
    v: &mut [f64; P],
    n: usize,
) -> usize {
    let n = n.min(P);
    for row in &mut m[..n] {
        row[..n].fill(0.0);
    }
    v[..n].fill(0.0);
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn accumulation_matches_dense_products() {
        let mut rng = Rng::seed_from_u64(11);
        let mut all = NormalEquations::<6>::zeros(5);
        let mut half = NormalEquations::<6>::zeros(5);
        let mut rows = [[0.0; 6]; 30];
        let mut es = [0.0; 30];
        for pose in 0..10 {
            let mut jac = [[0.0; 6]; 3];
            let mut e = [0.0; 3];
            for r in 0..3 {
                for c in 0..5 {
                    jac[r][c] = rng.uniform(-1.0, 1.0);
                }
                e[r] = rng.uniform(-1.0, 1.0);
                rows[3 * pose + r] = jac[r];
                es[3 * pose + r] = e[r];
            }
            all.add_pose(&jac, &e, 1.0);
            if pose < 5 {
                half.add_pose(&jac, &e, 1.0);
            }
        }
        all.symmetrize();
        half.symmetrize();
        for a in 0..5 {
            for b in 0..5 {
                let want: f64 = rows.iter().map(|r| r[a] * r[b]).sum();
                assert!((all.gram[a][b] - want).abs() < 1e-12);
            }
        }
        // Residual after a step, two ways.
        let u = [0.3, -0.2, 0.1, 0.5, -0.4, 0.0];
        let direct: f64 = rows
            .iter()
            .zip(&es)
            .map(|(r, e)| (e - dot(&r[..5], &u[..5])).powi(2))
            .sum();
        assert!((all.residual_after(&u) - direct).abs() < 1e-12);
        let rest = all.minus(&half);
        assert_eq!(rest.poses, 5);
        let back = rest.plus(&half);
        assert!((back.ee - all.ee).abs() < 1e-12);
    }
}
