//! Ridge regression towards a prior through one symmetric eigen-decomposition.
//!
//! Solves, for any `lambda >= 0`,
//!
//! ```text
//! min_u |J u - e|^2_W + lambda |xi + u|^2     <=>     (G + lambda I) u = b - lambda xi
//! ```
//!
//! with `G = J^T W J`, `b = J^T W e` and `xi` the current deviation from the prior mean (the
//! nominal model): the penalty acts on the *total* deviation `xi + u`, not on the increment `u`.
//! With `G = sum_i w_i v_i v_i^T` the solution is `u = sum_i c_i v_i` with
//! `c_i = (v_i.b - lambda v_i.xi) / (w_i + lambda)`. Directions whose eigenvalue is at rounding
//! level (`w_i <= NULL_TOL * w_max`: exact zero columns such as tool rotations, exact
//! redundancies) carry no information from the data; there `c_i = -v_i.xi` (the estimate stays
//! at the prior), whatever `lambda`. Once `G` is decomposed every `lambda` costs `O(n^2)`.

use crate::linalg::SymEigen;

/// Relative eigenvalue threshold below which a direction of the (unit-column-scaled) Gram
/// matrix counts as numerically null in the ridge solve: `w_i <= 1e-12 * w_max`.
///
/// Rounding leaves exact null directions at about `1e-16 .. 1e-14 * w_max`; the weakest
/// genuinely identifiable directions of the ZU18 experiment (second-order effects of the
/// "redundant" parameters) sit near `1e-7 * w_max`. The threshold lies between.
pub(crate) const NULL_TOL: f64 = 1e-12;

/// One eigen-decomposition of `G`, the projections of `b` and `xi`, and the null floor:
/// solves the ridge problem for any `lambda` in `O(n^2)`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RidgeSolve<'a, const P: usize> {
    eig: &'a SymEigen<P>,
    beta: [f64; P],
    zeta: [f64; P],
    floor: f64,
}

impl<'a, const P: usize> RidgeSolve<'a, P> {
    /// Prepares the solve with right-hand side `b = J^T W e` and prior offset `xi` (leading
    /// `eig.n` entries). Eigenvalues `<= null_tol * w_max` are treated as null (pass
    /// [`NULL_TOL`]; pass 0 for a plain least-squares solve of a positive definite `G`).
    pub(crate) fn new(
        eig: &'a SymEigen<P>,
        rhs: &[f64; P],
        prior: &[f64; P],
        null_tol: f64,
    ) -> Self {
        let floor = null_tol * eig.max_value().max(0.0);
        RidgeSolve {
            eig,
            beta: eig.project(rhs),
            zeta: eig.project(prior),
            floor,
        }
    }

    /// Whether eigen-direction `i` carries data (its eigenvalue is above the null floor).
    #[inline]
    fn informative(&self, i: usize) -> bool {
        self.eig.values[i] > self.floor
    }

    /// Eigen-coordinates `c` of the solution at `lambda`.
    pub(crate) fn coefficients(&self, lambda: f64) -> [f64; P] {
        let mut c = [0.0; P];
        for (i, ci) in c.iter_mut().enumerate().take(self.eig.n) {
            *ci = if self.informative(i) {
                (self.beta[i] - lambda * self.zeta[i]) / (self.eig.values[i] + lambda)
            } else {
                -self.zeta[i]
            };
        }
        c
    }

    /// The solution `u` at `lambda`.
    pub(crate) fn solve(&self, lambda: f64) -> [f64; P] {
        self.eig.combine(&self.coefficients(lambda))
    }

    /// `u^T G u` for the solution with eigen-coordinates `c`: the weighted squared change of
    /// the predicted positions that the step makes.
    pub(crate) fn predicted_change_sq(&self, c: &[f64; P]) -> f64 {
        (0..self.eig.n)
            .filter(|&i| self.informative(i))
            .map(|i| self.eig.values[i] * c[i] * c[i])
            .sum()
    }

    /// Effective number of fitted parameters `tr(G (G + lambda I)^-1) = sum w_i / (w_i + lambda)`
    /// over the informative directions.
    pub(crate) fn effective_dof(&self, lambda: f64) -> f64 {
        (0..self.eig.n)
            .filter(|&i| self.informative(i))
            .map(|i| self.eig.values[i] / (self.eig.values[i] + lambda))
            .sum()
    }

    /// Diagonal of `(G + lambda I)^-1 G (G + lambda I)^-1` restricted to the informative
    /// directions: multiplied by the residual variance, the sampling variance of each unknown
    /// around its (biased, for `lambda > 0`) ridge estimate. For `lambda = 0` it is the
    /// diagonal of `G^-1`.
    pub(crate) fn variance_diag(&self, lambda: f64) -> [f64; P] {
        let n = self.eig.n;
        let mut out = [0.0; P];
        for i in (0..n).filter(|&i| self.informative(i)) {
            let w = self.eig.values[i];
            let f = w / ((w + lambda) * (w + lambda));
            for (o, v) in out[..n].iter_mut().zip(&self.eig.vectors[i][..n]) {
                *o += f * v * v;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::super::{dot, NormalEquations};
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn ridge_solution_satisfies_the_regularised_normal_equations() {
        let mut rng = Rng::seed_from_u64(5);
        let mut ne = NormalEquations::<8>::zeros(6);
        for _ in 0..20 {
            // Column 5 is exactly zero: a null direction.
            let (jac, e) = super::super::random_pose::<8>(&mut rng, 5);
            ne.add_pose(&jac, &e, 1.0);
        }
        ne.symmetrize();
        let eig = SymEigen::new(&ne.gram, 6).unwrap();
        let prior = [0.1, -0.2, 0.3, 0.0, 0.05, 0.7, 0.0, 0.0];
        let rs = RidgeSolve::new(&eig, &ne.rhs, &prior, NULL_TOL);
        for lambda in [0.0, 1e-6, 0.5, 10.0] {
            let u = rs.solve(lambda);
            for a in 0..5 {
                let lhs = dot(&ne.gram[a][..6], &u[..6]) + lambda * u[a];
                let rhs = ne.rhs[a] - lambda * prior[a];
                assert!((lhs - rhs).abs() < 1e-10, "lambda {lambda} row {a}");
            }
            // The null direction stays at the prior: xi + u = 0 there.
            assert!((u[5] + prior[5]).abs() < 1e-12);
        }
        assert!((rs.effective_dof(0.0) - 5.0).abs() < 1e-9);
        assert!(rs.effective_dof(1.0) < 5.0);
    }
}
