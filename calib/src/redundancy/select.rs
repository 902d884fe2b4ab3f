//! The numerical check's triangular factor (updated row by row) and its column selection by
//! Gram-Schmidt with a preference order. The dense kernels (Givens rotations, the Jacobi
//! singular values, `dot`) are [`crate::linalg`]'s.

// Dense index arithmetic reads better with index loops here.
#![allow(clippy::needless_range_loop)]

use crate::linalg::{dot, givens};

/// Upper-triangular `R` with `J^T J = R^T R` for all rows `J` pushed so far (row-major), on
/// the first `n` of the `P` columns (a run-time robot's own parameters, see
/// [`crate::dims`]); the others stay zero.
///
/// Updating `R` by Givens rotations is a QR factorisation of the stacked rows that never
/// stores them: memory is `P x P` whatever the row count, and, unlike the Gram matrix
/// `J^T J`, it does not square the condition number.
pub(crate) struct Triangular<const P: usize> {
    pub(crate) r: [[f64; P]; P],
    /// Columns in use (`<= P`).
    pub(crate) n: usize,
}

impl<const P: usize> Triangular<P> {
    pub(crate) fn new(n: usize) -> Self {
        Triangular {
            r: [[0.0; P]; P],
            n: n.min(P),
        }
    }

    /// Adds one row `w` of the stacked matrix (entries from `n` on are ignored).
    pub(crate) fn push_row(&mut self, mut w: [f64; P]) {
        givens::rotate_in(&mut self.r, self.n, &mut w, 0, |_, _, _| {});
    }

    /// Euclidean norm of every column of the stacked matrix (= of `R`).
    pub(crate) fn column_norms(&self) -> [f64; P] {
        core::array::from_fn(|j| {
            let mut s = 0.0;
            for i in 0..=j {
                s += self.r[i][j] * self.r[i][j];
            }
            crate::float::sqrt(s)
        })
    }

    /// The columns of `R` divided by `norms` (zero columns stay zero), column-major:
    /// `out[j]` is column `j`.
    pub(crate) fn scaled_columns(&self, norms: &[f64; P]) -> [[f64; P]; P] {
        let mut out = [[0.0; P]; P];
        for (j, col) in out.iter_mut().enumerate() {
            if norms[j] > 0.0 {
                for (i, v) in col.iter_mut().enumerate().take(j + 1) {
                    *v = self.r[i][j] / norms[j];
                }
            }
        }
        out
    }
}

/// Result of [`select`]: which columns are kept and how the others depend on them.
pub(crate) struct Selection<const P: usize> {
    pub(crate) kept: [bool; P],
    /// Number of kept columns.
    pub(crate) count: usize,
    /// Kept columns in pivot order (first `count` entries).
    pub(crate) pivots: [usize; P],
    /// `coef[j][k]`: coefficient of column `j` on the `k`-th orthonormal vector (pivot order).
    coef: [[f64; P]; P],
    /// Distance of each column to the span of the columns kept before it (unit columns).
    pub(crate) residual: [f64; P],
    /// Orthonormal basis of the kept columns (pivot order).
    q: [[f64; P]; P],
}

impl<const P: usize> Selection<P> {
    fn empty() -> Self {
        Selection {
            kept: [false; P],
            count: 0,
            pivots: [0; P],
            coef: [[0.0; P]; P],
            residual: [0.0; P],
            q: [[0.0; P]; P],
        }
    }

    /// Projects column `a` on the current basis twice (classical Gram-Schmidt, twice is
    /// enough): returns the coefficients and the residual vector.
    fn project(&self, a: &[f64; P]) -> ([f64; P], [f64; P]) {
        let mut w = *a;
        let mut t = [0.0; P];
        for _ in 0..2 {
            for k in 0..self.count {
                let c = dot(&self.q[k], &w);
                t[k] += c;
                for (wi, qi) in w.iter_mut().zip(&self.q[k]) {
                    *wi -= c * qi;
                }
            }
        }
        (t, w)
    }

    fn accept(&mut self, j: usize, t: [f64; P], w: [f64; P], rho: f64) {
        let k = self.count;
        self.coef[j] = t;
        self.coef[j][k] = rho;
        self.q[k] = core::array::from_fn(|i| w[i] / rho);
        self.pivots[k] = j;
        self.kept[j] = true;
        self.residual[j] = rho;
        self.count += 1;
    }

    /// Coefficients `c` (indexed by column) with `column j = sum_k c[k] column k` over the
    /// kept columns, from the projection coefficients of `j` (back substitution).
    pub(crate) fn dependency(&self, j: usize) -> [f64; P] {
        let t = &self.coef[j];
        let mut c_piv = [0.0; P];
        for k in (0..self.count).rev() {
            let mut s = t[k];
            for (l, cl) in c_piv.iter().enumerate().take(self.count).skip(k + 1) {
                s -= self.coef[self.pivots[l]][k] * cl;
            }
            c_piv[k] = s / self.coef[self.pivots[k]][k];
        }
        let mut out = [0.0; P];
        for k in 0..self.count {
            out[self.pivots[k]] = c_piv[k];
        }
        out
    }
}

/// Picks independent columns of `cols` (column-major, unit or zero columns).
///
/// Visits the columns in `order` and keeps a column when its distance to the span of the
/// columns kept so far exceeds `tau` (a column-pivoted Gram-Schmidt whose pivot is the next
/// column in the preference order rather than the largest one). If that does not give exactly
/// `rank` columns, falls back to the classical largest-residual pivoting for `rank` steps and
/// returns `false` as the second value.
pub(crate) fn select<const P: usize>(
    cols: &[[f64; P]; P],
    order: &[usize],
    tau: f64,
    rank: usize,
) -> (Selection<P>, bool) {
    let mut sel = Selection::empty();
    for &j in order {
        let (t, w) = sel.project(&cols[j]);
        let rho = crate::float::sqrt(dot(&w, &w));
        if rho > tau && sel.count < rank {
            sel.accept(j, t, w, rho);
        } else {
            sel.coef[j] = t;
            sel.residual[j] = rho;
        }
    }
    if sel.count == rank {
        return (sel, true);
    }
    // Fallback: largest residual first.
    let mut sel = Selection::empty();
    for _ in 0..rank {
        let mut best: Option<(usize, f64)> = None;
        for (j, col) in cols.iter().enumerate() {
            if sel.kept[j] {
                continue;
            }
            let (_, w) = sel.project(col);
            let rho = crate::float::sqrt(dot(&w, &w));
            if best.is_none_or(|(_, b)| rho > b) {
                best = Some((j, rho));
            }
        }
        if let Some((j, _)) = best {
            let (t, w) = sel.project(&cols[j]);
            let rho = crate::float::sqrt(dot(&w, &w));
            if rho == 0.0 {
                break;
            }
            sel.accept(j, t, w, rho);
        }
    }
    for (j, col) in cols.iter().enumerate() {
        if !sel.kept[j] {
            let (t, w) = sel.project(col);
            sel.coef[j] = t;
            sel.residual[j] = crate::float::sqrt(dot(&w, &w));
        }
    }
    (sel, false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::jacobi::singular_values;
    use crate::rng::Rng;

    #[test]
    fn triangular_matches_gram_and_svd_matches_known_values() {
        // Rows of a 40 x 4 matrix with column 3 = 2 * column 0 - column 1.
        let mut rng = Rng::seed_from_u64(7);
        let mut tri = Triangular::<4>::new(4);
        let mut gram = [[0.0; 4]; 4];
        for _ in 0..40 {
            let (a, b, c) = (rng.normal(), rng.normal(), rng.normal());
            let row = [a, b, c, 2.0 * a - b];
            for i in 0..4 {
                for k in 0..4 {
                    gram[i][k] += row[i] * row[k];
                }
            }
            tri.push_row(row);
        }
        for i in 0..4 {
            for k in 0..4 {
                let rtr: f64 = (0..4).map(|l| tri.r[l][i] * tri.r[l][k]).sum();
                assert!((rtr - gram[i][k]).abs() < 1e-12 * gram[i][i].max(1.0));
            }
        }
        let norms = tri.column_norms();
        let cols = tri.scaled_columns(&norms);
        let sv = singular_values(cols, 4);
        assert!(sv[0] >= sv[1] && sv[1] >= sv[2] && sv[2] > 0.1, "{sv:?}");
        assert!(sv[3] < 1e-14, "{sv:?}");
        let order = [0, 1, 2, 3];
        let (sel, honoured) = select(&cols, &order, 1e-8, 3);
        assert!(honoured);
        assert_eq!(sel.kept, [true, true, true, false]);
        // Unscale: column 3 = sum c_k n_3 / n_k column k = 2 col0 - col1.
        let c = sel.dependency(3);
        let back: [f64; 4] = core::array::from_fn(|k| c[k] * norms[3] / norms[k].max(1e-300));
        assert!(
            (back[0] - 2.0).abs() < 1e-12 && (back[1] + 1.0).abs() < 1e-12,
            "{back:?}"
        );
        assert!(back[2].abs() < 1e-12);
    }

    #[test]
    fn fallback_pivoting_when_preference_miscounts() {
        let cols = [[1.0, 0.0], [1.0, 1e-12]];
        // tau above the tiny residual: preference keeps 1 column; asking for 2 falls back.
        let (sel, honoured) = select(&cols, &[0, 1], 1e-6, 2);
        assert!(!honoured);
        assert_eq!(sel.count, 2);
    }
}
