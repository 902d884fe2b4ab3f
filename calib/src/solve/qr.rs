//! A triangular factor of the stacked Jacobian, accumulated pose by pose with Householder
//! reflections (one per column for the pose's three rows), and the ridge solve on it.
//!
//! Forming `G = J^T J` squares the condition number: a direction whose singular value is `1e-8`
//! of the largest (third-order effects of "redundant" parameters on the ZU18) has an eigenvalue
//! of `1e-16` of the largest in `G`, at rounding level, and is lost. The factor `R` with
//! `R^T R = J^T W J`, built by orthogonal rotations without forming `G`, keeps it: its singular
//! values are those of `J` to rounding of the largest one. Memory is `8 P^2 + 8 P + 8` bytes,
//! independent of the number of rows; each pose costs about `7 n^2` flops, `n` square roots and
//! `n` divisions (Givens rotations, row by row: `9 n^2` flops, `3 n` square roots and `6 n`
//! divisions, a chain of latencies).

use super::clear_leading;
use crate::linalg::{dot, Square};

/// Rows folded in by one pass of [`fold_rows`] when merging factors or adding the ridge rows.
const ABSORB_ROWS: usize = 4;

/// Folds the `M` rows `a` (right-hand sides `b`), zero before column `from`, into the
/// upper-triangular `(r, z)` on the leading `n` columns, one Householder reflection per column:
/// at column `k` the reflection of row `k` of `r` and the rows of `a` zeroes their entries in
/// column `k`, and `r[k][k]` becomes the (positive) norm of that column. Afterwards
/// `R'^T R' = R^T R + A^T A` (and the same for the right-hand side); `b` holds what the
/// reflections left over (its squares add to the residual).
///
/// Where row `k` of `r` is still empty (`r[k][k] = 0` and the row zero: a pivot that the rows
/// before did not reach), one row of `a` with a non-zero entry there is first moved into it
/// exactly and the reflection runs over the others, so that the block leaves exactly zero rows
/// behind, as Givens rotations do (not rounding-level ones) and a factor of fewer rows than
/// columns keeps exactly zero rows.
///
/// One square root and one division per column for all `M` rows (Givens rotations need one per
/// row and column), and one pass over the column's entries with `2 M + 1` multiply-adds each.
#[inline]
fn fold_rows<const P: usize, const M: usize>(
    r: &mut Square<P>,
    z: &mut [f64; P],
    n: usize,
    a: &mut [[f64; P]; M],
    b: &mut [f64; M],
    from: usize,
) {
    let n = n.min(P);
    let mut live = [true; M];
    for k in from..n {
        let mut sigma = 0.0;
        for row in a.iter() {
            sigma += row[k] * row[k];
        }
        if sigma == 0.0 {
            continue;
        }
        if r[k][k] == 0.0 && r[k][k + 1..n].iter().all(|&x| x == 0.0) {
            // Empty pivot: move the last live row with an entry here into it (exact).
            let Some(t) = (0..M).rev().find(|&t| live[t] && a[t][k] != 0.0) else {
                continue;
            };
            r[k][k..n].copy_from_slice(&a[t][k..n]);
            z[k] = b[t];
            a[t] = [0.0; P];
            b[t] = 0.0;
            live[t] = false;
            sigma = 0.0;
            for row in a.iter() {
                sigma += row[k] * row[k];
            }
            if sigma == 0.0 {
                if r[k][k] < 0.0 {
                    r[k][k..n].iter_mut().for_each(|x| *x = -*x);
                    z[k] = -z[k];
                }
                continue;
            }
        }
        // H = I - tau v v^T with v = (1, a_k / v0), v0 = x0 - mu, tau = 2 v0^2 / (sigma + v0^2)
        // = -v0 / mu; one division gives both 1 / v0 and tau (v0 = -sigma / (x0 + mu) without
        // cancellation for x0 > 0).
        let x0 = r[k][k];
        let mu = crate::float::sqrt(x0 * x0 + sigma);
        let (tau, inv) = if x0 <= 0.0 {
            let v0 = x0 - mu;
            let d = 1.0 / (v0 * mu);
            (-v0 * v0 * d, mu * d)
        } else {
            let s = x0 + mu;
            let d = 1.0 / (s * mu * sigma);
            (sigma * sigma * d, -s * s * mu * d)
        };
        let mut c = [0.0; M];
        let mut f = [0.0; M];
        for i in 0..M {
            c[i] = a[i][k] * inv;
            f[i] = tau * c[i];
            a[i][k] = 0.0;
        }
        r[k][k] = mu;
        let mut wz = z[k];
        for i in 0..M {
            wz += c[i] * b[i];
        }
        z[k] -= tau * wz;
        for i in 0..M {
            b[i] -= f[i] * wz;
        }
        update_columns(&mut r[k][k + 1..n], a, k + 1..n, &c, &f, tau);
    }
}

/// The reflection of [`fold_rows`] on the columns `cols` after the pivot: with
/// `w = rk + sum_i c_i a_i`, `rk -= tau w` and `a_i -= f_i w`. One pass; the three- and
/// four-row cases are written as zipped iterators so that the compiler vectorises them.
#[inline]
fn update_columns<const P: usize>(
    rk: &mut [f64],
    a: &mut [[f64; P]],
    cols: core::ops::Range<usize>,
    c: &[f64],
    f: &[f64],
    tau: f64,
) {
    match (a, c, f) {
        ([a0, a1, a2], &[c0, c1, c2], &[f0, f1, f2]) => {
            for (((x, y0), y1), y2) in rk
                .iter_mut()
                .zip(&mut a0[cols.clone()])
                .zip(&mut a1[cols.clone()])
                .zip(&mut a2[cols])
            {
                let w = *x + c0 * *y0 + c1 * *y1 + c2 * *y2;
                *x -= tau * w;
                *y0 -= f0 * w;
                *y1 -= f1 * w;
                *y2 -= f2 * w;
            }
        }
        ([a0, a1, a2, a3], &[c0, c1, c2, c3], &[f0, f1, f2, f3]) => {
            for ((((x, y0), y1), y2), y3) in rk
                .iter_mut()
                .zip(&mut a0[cols.clone()])
                .zip(&mut a1[cols.clone()])
                .zip(&mut a2[cols.clone()])
                .zip(&mut a3[cols])
            {
                let w = *x + c0 * *y0 + c1 * *y1 + c2 * *y2 + c3 * *y3;
                *x -= tau * w;
                *y0 -= f0 * w;
                *y1 -= f1 * w;
                *y2 -= f2 * w;
                *y3 -= f3 * w;
            }
        }
        (a, c, f) => {
            for (j, x) in cols.zip(rk.iter_mut()) {
                let mut w = *x;
                for (ai, ci) in a.iter().zip(c) {
                    w += ci * ai[j];
                }
                *x -= tau * w;
                for (ai, fi) in a.iter_mut().zip(f) {
                    ai[j] -= fi * w;
                }
            }
        }
    }
}

/// `R` (upper triangular, leading `n x n`), `z = Q^T W^(1/2) e` and the squared residual left
/// over after the rotations.
#[derive(Clone, Copy, Debug)]
pub(crate) struct QrAccumulator<const P: usize> {
    /// Number of unknowns in use.
    pub n: usize,
    /// Upper-triangular factor.
    pub r: Square<P>,
    /// Rotated right-hand side.
    pub z: [f64; P],
    /// `|e|^2 - |z|^2`: the residual of the least-squares fit (without regularisation).
    pub rest: f64,
}

impl<const P: usize> QrAccumulator<P> {
    /// Empty factor on the leading `n <= P` unknowns (`n` clamped to `P`).
    pub(crate) const fn zeros(n: usize) -> Self {
        QrAccumulator {
            n: if n > P { P } else { n },
            r: [[0.0; P]; P],
            z: [0.0; P],
            rest: 0.0,
        }
    }

    /// Empties the factor in place on the leading `n <= P` unknowns (`n` clamped to `P`): as
    /// [`zeros`](Self::zeros) for everything that is read (the leading block), without writing
    /// the whole array.
    pub(crate) fn clear(&mut self, n: usize) {
        self.n = clear_leading(&mut self.r, &mut self.z, n);
        self.rest = 0.0;
    }

    /// The factor of the union of the row sets of `parts` (`parts[0]` with the others
    /// absorbed in order; the empty factor for no parts).
    pub(crate) fn merged(parts: &[Self]) -> Self {
        let Some((first, rest)) = parts.split_first() else {
            return Self::zeros(0);
        };
        let mut all = *first;
        for other in rest {
            all.absorb(other);
        }
        all
    }

    /// Adds one pose: three rows `jac[r][0..n]` with residuals `e[r]`, weight `w`.
    pub(crate) fn add_pose(&mut self, jac: &[[f64; P]; 3], e: &[f64; 3], w: f64) {
        let n = self.n;
        let sw = crate::float::sqrt(w);
        let mut a = [[0.0; P]; 3];
        for (ar, row) in a.iter_mut().zip(jac) {
            for (x, y) in ar[..n].iter_mut().zip(&row[..n]) {
                *x = sw * y;
            }
        }
        let mut b = [sw * e[0], sw * e[1], sw * e[2]];
        fold_rows(&mut self.r, &mut self.z, n, &mut a, &mut b, 0);
        self.rest += b[0] * b[0] + b[1] * b[1] + b[2] * b[2];
    }

    /// Adds the rows of another factor (the same problem's other poses): afterwards `self`
    /// is the factor of the union of both row sets.
    pub(crate) fn absorb(&mut self, other: &Self) {
        let n = self.n;
        // The non-empty rows of `other` (row `i` is zero before column `i`), folded in four
        // at a time; an empty row only adds its right-hand side to the residual.
        let mut a = [[0.0; P]; ABSORB_ROWS];
        let mut b = [0.0; ABSORB_ROWS];
        let (mut m, mut from) = (0, 0);
        for i in 0..n {
            let row = &other.r[i][i..n];
            if row.iter().all(|&x| x == 0.0) {
                self.rest += other.z[i] * other.z[i];
                continue;
            }
            if m == 0 {
                from = i;
            }
            a[m][i..n].copy_from_slice(row);
            b[m] = other.z[i];
            m += 1;
            if m == ABSORB_ROWS || i + 1 == n {
                fold_rows(&mut self.r, &mut self.z, n, &mut a, &mut b, from);
                self.rest += dot(&b, &b);
                a = [[0.0; P]; ABSORB_ROWS];
                b = [0.0; ABSORB_ROWS];
                m = 0;
            }
        }
        if m > 0 {
            fold_rows(&mut self.r, &mut self.z, n, &mut a, &mut b, from);
            self.rest += dot(&b, &b);
        }
        self.rest += other.rest;
    }

    /// `|z - R u|^2 + rest = sum w |e - J u|^2`: the weighted squared residual of these rows
    /// after the linear step `u` (used for held-out folds).
    pub(crate) fn residual_after(&self, u: &[f64; P]) -> f64 {
        let n = self.n;
        let mut s = self.rest;
        for k in 0..n {
            let d = self.z[k] - dot(&self.r[k][k..n], &u[k..n]);
            s += d * d;
        }
        s
    }

    /// `|R u|^2 = u^T J^T W J u`.
    pub(crate) fn predicted_change_sq(&self, u: &[f64; P]) -> f64 {
        let n = self.n;
        (0..n)
            .map(|k| {
                let v = dot(&self.r[k][k..n], &u[k..n]);
                v * v
            })
            .sum()
    }

    /// The ridge solution `min |R u - z|^2 + lambda |prior + u|^2` (`lambda >= 0`), by
    /// folding the rows `sqrt(lambda) (e_i, -prior_i)` into a copy of `(R, z)` (Householder
    /// reflections, four rows at a time) and back-substituting. Unknowns whose diagonal stays
    /// exactly zero (only possible for `lambda = 0`) are set to 0.
    pub(crate) fn ridge_solve(&self, prior: &[f64; P], lambda: f64) -> [f64; P] {
        self.ridge_solve_damped(prior, lambda, 0.0)
    }

    /// [`ridge_solve`](Self::ridge_solve) with an extra damping `mu |u|^2` of the increment
    /// (`mu >= 0`; Levenberg-Marquardt step control).
    pub(crate) fn ridge_solve_damped(&self, prior: &[f64; P], lambda: f64, mu: f64) -> [f64; P] {
        // The rows `sqrt(lambda) (e_i, -prior_i)` and `sqrt(mu) (e_i, 0)` together add
        // `(lambda + mu) I` to `R^T R` and `-lambda prior` to `R^T z`: so does the one row
        // `s (e_i, -lambda prior_i / s^2)` with `s^2 = lambda + mu` (the residual is not needed).
        let (lambda, mu) = (lambda.max(0.0), mu.max(0.0));
        let s2 = lambda + mu;
        let t = if s2 > 0.0 {
            -crate::float::sqrt(s2) * (lambda / s2)
        } else {
            0.0
        };
        let (mut r, mut z) = (self.r, self.z);
        self.fold_shift(&mut r, &mut z, s2, t, prior);
        let mut u = [0.0; P];
        for k in (0..self.n).rev() {
            let s = dot(&r[k][k + 1..self.n], &u[k + 1..self.n]);
            u[k] = if r[k][k] != 0.0 {
                (z[k] - s) / r[k][k]
            } else {
                0.0
            };
        }
        u
    }

    /// The solution `a` of `(R^T R + shift I) a = g` (`shift >= 0`) on the leading `n` unknowns:
    /// the rows `sqrt(shift) e_i` folded into a copy of `R`, then one forward and one back
    /// substitution. Unknowns whose diagonal stays exactly zero (only possible for `shift = 0`)
    /// are set to 0.
    pub(crate) fn shifted_normal_solve(&self, g: &[f64; P], shift: f64) -> [f64; P] {
        let n = self.n;
        let (mut r, mut z) = (self.r, self.z);
        self.fold_shift(&mut r, &mut z, shift.max(0.0), 0.0, &[0.0; P]);
        // R^T y = g.
        let mut y = [0.0; P];
        for k in 0..n {
            let mut s = g[k];
            for i in 0..k {
                s -= r[i][k] * y[i];
            }
            y[k] = if r[k][k] != 0.0 { s / r[k][k] } else { 0.0 };
        }
        let mut a = [0.0; P];
        for k in (0..n).rev() {
            let s = dot(&r[k][k + 1..n], &a[k + 1..n]);
            a[k] = if r[k][k] != 0.0 {
                (y[k] - s) / r[k][k]
            } else {
                0.0
            };
        }
        a
    }

    /// Folds the rows `(s e_i, t prior_i)`, `s = sqrt(s2)` (right-hand side `t prior_i`), into
    /// `(r, z)`, a copy of this factor (nothing for `s2 = 0`).
    fn fold_shift(&self, r: &mut Square<P>, z: &mut [f64; P], s2: f64, t: f64, prior: &[f64; P]) {
        let n = self.n;
        if s2 > 0.0 {
            let s = crate::float::sqrt(s2);
            for i0 in (0..n).step_by(ABSORB_ROWS) {
                let mut a = [[0.0; P]; ABSORB_ROWS];
                let mut b = [0.0; ABSORB_ROWS];
                for (d, (ad, bd)) in a.iter_mut().zip(b.iter_mut()).enumerate() {
                    if i0 + d < n {
                        ad[i0 + d] = s;
                        *bd = t * prior[i0 + d];
                    }
                }
                fold_rows(r, z, n, &mut a, &mut b, i0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{NormalEquations, RidgeSolve, SymEigen};
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn matches_the_normal_equations_on_a_well_conditioned_problem() {
        let mut rng = Rng::seed_from_u64(9);
        let mut qr = QrAccumulator::<6>::zeros(5);
        let mut ne = NormalEquations::<6>::zeros(5);
        for _ in 0..12 {
            let (jac, e) = super::super::random_pose::<6>(&mut rng, 5);
            let w = rng.uniform(0.5, 2.0);
            qr.add_pose(&jac, &e, w);
            ne.add_pose(&jac, &e, w);
        }
        ne.symmetrize();
        let eig = SymEigen::new(&ne.gram, 5).unwrap();
        let prior = [0.3, -0.1, 0.2, 0.0, 0.4, 0.0];
        let rs = RidgeSolve::new(&eig, &ne.rhs, &prior, 0.0);
        for lambda in [0.0, 1e-3, 1.0] {
            let a = qr.ridge_solve(&prior, lambda);
            let b = rs.solve(lambda);
            for k in 0..5 {
                assert!(
                    (a[k] - b[k]).abs() < 1e-10,
                    "lambda {lambda}: {a:?} vs {b:?}"
                );
            }
            let c = rs.coefficients(lambda);
            assert!((qr.predicted_change_sq(&a) - rs.predicted_change_sq(&c)).abs() < 1e-9);
        }
        // Residual bookkeeping: |e|^2 = |z|^2 + rest.
        let z2: f64 = qr.z.iter().map(|v| v * v).sum();
        assert!((z2 + qr.rest - ne.ee).abs() < 1e-10);
        let u = [0.1, 0.2, -0.3, 0.05, 0.0, 0.0];
        assert!((qr.residual_after(&u) - ne.residual_after(&u)).abs() < 1e-10);
        // Merging two halves gives the factor of the whole.
        let mut rng = Rng::seed_from_u64(10);
        let (mut a, mut b, mut all) = (
            QrAccumulator::<6>::zeros(5),
            QrAccumulator::<6>::zeros(5),
            QrAccumulator::<6>::zeros(5),
        );
        for pose in 0..10 {
            let (jac, e) = super::super::random_pose::<6>(&mut rng, 5);
            if pose % 2 == 0 { &mut a } else { &mut b }.add_pose(&jac, &e, 1.0);
            all.add_pose(&jac, &e, 1.0);
        }
        a.absorb(&b);
        for lambda in [0.0, 0.1] {
            let (x, y) = (
                a.ridge_solve(&prior, lambda),
                all.ridge_solve(&prior, lambda),
            );
            for k in 0..5 {
                assert!((x[k] - y[k]).abs() < 1e-10);
            }
        }
        assert!((a.residual_after(&u) - all.residual_after(&u)).abs() < 1e-10);
    }

    #[test]
    fn few_rows_leave_exactly_zero_rows_and_damping_adds_to_lambda() {
        // Two poses (6 rows) on 9 unknowns: R^T R = G, and rows 6.. of R exactly zero.
        let mut rng = Rng::seed_from_u64(12);
        let mut qr = QrAccumulator::<10>::zeros(9);
        let mut ne = NormalEquations::<10>::zeros(9);
        for _ in 0..2 {
            let (jac, e) = super::super::random_pose::<10>(&mut rng, 9);
            qr.add_pose(&jac, &e, 1.5);
            ne.add_pose(&jac, &e, 1.5);
        }
        ne.symmetrize();
        for k in 0..9 {
            assert_eq!(qr.r[k][k] > 0.0, k < 6, "pivot {k}");
            if k >= 6 {
                assert!(qr.r[k].iter().all(|&x| x == 0.0) && qr.z[k] == 0.0);
            }
            for j in 0..9 {
                let rtr: f64 = (0..9).map(|l| qr.r[l][k] * qr.r[l][j]).sum();
                assert!((rtr - ne.gram[k][j]).abs() < 1e-12, "({k},{j})");
            }
        }
        // Six rows fit nine unknowns exactly: nothing is left over.
        assert!(qr.rest.abs() < 1e-12);
        // (G + (lambda + mu) I) u = b - lambda prior.
        let prior = [0.3, -0.1, 0.2, 0.0, 0.4, 0.1, -0.2, 0.05, 0.0, 0.0];
        let (lambda, mu) = (0.3, 0.05);
        let u = qr.ridge_solve_damped(&prior, lambda, mu);
        for a in 0..9 {
            let lhs = dot(&ne.gram[a][..9], &u[..9]) + (lambda + mu) * u[a];
            assert!(
                (lhs - ne.rhs[a] + lambda * prior[a]).abs() < 1e-12,
                "row {a}"
            );
        }
        // (G + shift I) a = g for any g, also on the rank-deficient G itself (shift 0: the
        // unknowns without a pivot are 0, the others solve their block).
        let g = [0.7, -0.3, 0.1, 0.5, -0.2, 0.9, 0.4, -0.6, 0.2, 0.0];
        let a = qr.shifted_normal_solve(&g, lambda + mu);
        for r in 0..9 {
            let lhs = dot(&ne.gram[r][..9], &a[..9]) + (lambda + mu) * a[r];
            assert!(
                (lhs - g[r]).abs() < 1e-12,
                "row {r}: {lhs} against {}",
                g[r]
            );
        }
        let a = qr.shifted_normal_solve(&g, 0.0);
        assert!(a[6..9].iter().all(|&x| x == 0.0));
        // R^T R a = g on the pivots' block: R_11^T R_11 a_1 = g_1.
        for r in 0..6 {
            let lhs: f64 = (0..6)
                .map(|l| qr.r[l][r] * dot(&qr.r[l][..9], &a[..9]))
                .sum();
            assert!(
                (lhs - g[r]).abs() < 1e-10,
                "row {r}: {lhs} against {}",
                g[r]
            );
        }
    }
}
