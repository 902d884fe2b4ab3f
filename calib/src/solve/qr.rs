//! A triangular factor of the stacked Jacobian, accumulated row by row with Givens rotations,
//! and the ridge solve on it.
//!
//! Forming `G = J^T J` squares the condition number: a direction whose singular value is `1e-8`
//! of the largest (third-order effects of "redundant" parameters on the ZU18) has an eigenvalue
//! of `1e-16` of the largest in `G`, at rounding level, and is lost. The factor `R` with
//! `R^T R = J^T W J`, built by orthogonal rotations without forming `G`, keeps it: its singular
//! values are those of `J` to rounding of the largest one. Memory is `8 P^2 + 8 P + 8` bytes,
//! independent of the number of rows; each row costs about `3 n^2` flops.

use super::eigen::Square;

/// `R` (upper triangular, leading `n x n`), `z = Q^T W^(1/2) e` and the squared residual left
/// over after the rotations.
#[derive(Clone, Copy, Debug)]
pub struct QrAccumulator<const P: usize> {
    /// Number of unknowns in use.
    pub n: usize,
    /// Upper-triangular factor.
    pub r: Square<P>,
    /// Rotated right-hand side.
    pub z: [f64; P],
    /// `|e|^2 - |z|^2`: the residual of the least-squares fit (without regularisation).
    pub rest: f64,
}

#[inline]
fn givens(x: f64, y: f64) -> (f64, f64, f64) {
    let r = super::eigen::norm2(x, y);
    if r == 0.0 {
        (1.0, 0.0, 0.0)
    } else {
        (x / r, y / r, r)
    }
}

impl<const P: usize> QrAccumulator<P> {
    /// Empty factor on the leading `n <= P` unknowns (`n` clamped to `P`).
    pub const fn zeros(n: usize) -> Self {
        QrAccumulator {
            n: if n > P { P } else { n },
            r: [[0.0; P]; P],
            z: [0.0; P],
            rest: 0.0,
        }
    }

    /// Rotates the row `(a, b)` (`a` the Jacobian row from column `from` on, `b` its residual)
    /// into `(r, z)`.
    #[inline]
    fn rotate_in(
        r: &mut Square<P>,
        z: &mut [f64; P],
        n: usize,
        a: &mut [f64; P],
        b: &mut f64,
        from: usize,
    ) {
        for k in from..n {
            if a[k] == 0.0 {
                continue;
            }
            let (c, s, rr) = givens(r[k][k], a[k]);
            r[k][k] = rr;
            a[k] = 0.0;
            for (rkj, aj) in r[k][k + 1..n].iter_mut().zip(a[k + 1..n].iter_mut()) {
                let (x, y) = (*rkj, *aj);
                *rkj = c * x + s * y;
                *aj = c * y - s * x;
            }
            let (x, y) = (z[k], *b);
            z[k] = c * x + s * y;
            *b = c * y - s * x;
        }
    }

    /// Adds one pose: three rows `jac[r][0..n]` with residuals `e[r]`, weight `w`.
    pub fn add_pose(&mut self, jac: &[[f64; P]; 3], e: &[f64; 3], w: f64) {
        let sw = libm::sqrt(w);
        for (row, &er) in jac.iter().zip(e) {
            let mut a = [0.0; P];
            for (x, y) in a[..self.n].iter_mut().zip(&row[..self.n]) {
                *x = sw * y;
            }
            let mut b = sw * er;
            Self::rotate_in(&mut self.r, &mut self.z, self.n, &mut a, &mut b, 0);
            self.rest += b * b;
        }
    }

    /// Adds the rows of another factor (the same problem's other poses): afterwards `self`
    /// is the factor of the union of both row sets.
    pub fn absorb(&mut self, other: &Self) {
        let n = self.n;
        for i in 0..n {
            let mut a = [0.0; P];
            a[i..n].copy_from_slice(&other.r[i][i..n]);
            let mut b = other.z[i];
            Self::rotate_in(&mut self.r, &mut self.z, n, &mut a, &mut b, i);
            self.rest += b * b;
        }
        self.rest += other.rest;
    }

    /// `|z - R u|^2 + rest = sum w |e - J u|^2`: the weighted squared residual of these rows
    /// after the linear step `u` (used for held-out folds).
    pub fn residual_after(&self, u: &[f64; P]) -> f64 {
        let n = self.n;
        let mut s = self.rest;
        for k in 0..n {
            let v: f64 = self.r[k][k..n]
                .iter()
                .zip(&u[k..n])
                .map(|(a, b)| a * b)
                .sum();
            let d = self.z[k] - v;
            s += d * d;
        }
        s
    }

    /// `|R u|^2 = u^T J^T W J u`.
    pub fn predicted_change_sq(&self, u: &[f64; P]) -> f64 {
        let n = self.n;
        (0..n)
            .map(|k| {
                let v: f64 = self.r[k][k..n]
                    .iter()
                    .zip(&u[k..n])
                    .map(|(a, b)| a * b)
                    .sum();
                v * v
            })
            .sum()
    }

    /// The ridge solution `min |R u - z|^2 + lambda |prior + u|^2` (`lambda >= 0`), by
    /// rotating the rows `sqrt(lambda) (e_i, -prior_i)` into a copy of `(R, z)` and
    /// back-substituting. Unknowns whose diagonal stays exactly zero (only possible for
    /// `lambda = 0`) are set to 0.
    pub fn ridge_solve(&self, prior: &[f64; P], lambda: f64) -> [f64; P] {
        self.ridge_solve_damped(prior, lambda, 0.0)
    }

    /// [`ridge_solve`](Self::ridge_solve) with an extra damping `mu |u|^2` of the increment
    /// (`mu >= 0`; Levenberg-Marquardt step control).
    pub fn ridge_solve_damped(&self, prior: &[f64; P], lambda: f64, mu: f64) -> [f64; P] {
        let n = self.n;
        let mut r = self.r;
        let mut z = self.z;
        for (s, with_prior) in [
            (libm::sqrt(lambda.max(0.0)), true),
            (libm::sqrt(mu.max(0.0)), false),
        ] {
            if s > 0.0 {
                for i in 0..n {
                    let mut a = [0.0; P];
                    a[i] = s;
                    let mut b = if with_prior { -s * prior[i] } else { 0.0 };
                    Self::rotate_in(&mut r, &mut z, n, &mut a, &mut b, i);
                }
            }
        }
        let mut u = [0.0; P];
        for k in (0..n).rev() {
            let s: f64 = r[k][k + 1..n]
                .iter()
                .zip(&u[k + 1..n])
                .map(|(a, b)| a * b)
                .sum();
            u[k] = if r[k][k] != 0.0 {
                (z[k] - s) / r[k][k]
            } else {
                0.0
            };
        }
        u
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
            let mut jac = [[0.0; 6]; 3];
            for row in &mut jac {
                for x in row.iter_mut().take(5) {
                    *x = rng.uniform(-1.0, 1.0);
                }
            }
            let e = [rng.normal(), rng.normal(), rng.normal()];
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
            let mut jac = [[0.0; 6]; 3];
            for row in &mut jac {
                for x in row.iter_mut().take(5) {
                    *x = rng.uniform(-1.0, 1.0);
                }
            }
            let e = [rng.normal(), rng.normal(), rng.normal()];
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
}
