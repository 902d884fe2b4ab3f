//! Householder tridiagonalisation `Q^T A Q = T` of the leading `n x n` block of a symmetric
//! `P x P` array, with the reflectors kept, and shifted solves `(T + lambda I) y = r`.
//!
//! This is the first half of [`SymEigen`](super::SymEigen) without the accumulation of `Q` and
//! without the QL iteration: `(4/3) n^3` flops instead of about `9 n^3`. It serves problems that
//! need `(A + lambda I)^-1` for many `lambda` but not the spectrum itself (the ridge
//! cross-validation): after the reduction every `lambda` costs `O(n)` in the basis of `Q`, and
//! vectors move into and out of that basis in `2 n^2` flops each
//! ([`to_basis`](Tridiagonal::to_basis), and its inverse `from_basis` in the tests).
//!
//! Stack: `8 P^2 + 24 P + 8` bytes (the reflectors, diagonal, off-diagonal and their scales)
//! plus one `P x P` work copy while it runs.

use super::{dot, Square};

/// `A = Q T Q^T` with `T` symmetric tridiagonal and `Q = H_0 H_1 ... H_{n-3}` a product of
/// Householder reflectors `H_k = I - tau_k v_k v_k^T` acting on entries `k+1..n`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Tridiagonal<const P: usize> {
    /// Size of the reduced block.
    pub n: usize,
    /// Diagonal of `T` (first `n` entries).
    pub diag: [f64; P],
    /// Off-diagonal of `T`: `off[i] = T[i][i+1] = T[i+1][i]` (first `n - 1` entries).
    pub off: [f64; P],
    /// Row `k` holds `v_k` in entries `k+1..n` (`v_k[k+1] = 1`) where `tau_k != 0`; the other
    /// entries are left-overs of the reduction and never read.
    v: Square<P>,
    tau: [f64; P],
}

impl<const P: usize> Tridiagonal<P> {
    /// Reduces the leading `n x n` block of the symmetric `a` (both triangles are read and must
    /// agree); `n` is clamped to `P`.
    pub(crate) fn new(a: &Square<P>, n: usize) -> Self {
        let n = n.min(P);
        // The work copy; once column `k` is reduced, row `k` of it (entries `k+1..n`) holds
        // `v_k`, so the reflectors need no storage (and no zeroing) of their own.
        let mut w = *a;
        let mut tau = [0.0; P];
        let mut diag = [0.0; P];
        let mut off = [0.0; P];
        let mut q = [0.0; P];
        let mut vk = [0.0; P];
        for k in 0..n.saturating_sub(2) {
            // x = A[k+1.., k] (row k by symmetry, contiguous).
            let x0 = w[k][k + 1];
            let sigma = dot(&w[k][k + 2..n], &w[k][k + 2..n]);
            diag[k] = w[k][k];
            if sigma == 0.0 {
                off[k] = x0;
                continue;
            }
            let mu = crate::float::sqrt(x0 * x0 + sigma);
            let v0 = if x0 <= 0.0 {
                x0 - mu
            } else {
                -sigma / (x0 + mu)
            };
            let t = 2.0 * v0 * v0 / (sigma + v0 * v0);
            vk[k + 1] = 1.0;
            let inv = 1.0 / v0;
            for (vi, xi) in vk[k + 2..n].iter_mut().zip(&w[k][k + 2..n]) {
                *vi = xi * inv;
            }
            w[k][k + 1..n].copy_from_slice(&vk[k + 1..n]);
            tau[k] = t;
            off[k] = mu;
            // p = tau A' v, q = p - (tau p.v / 2) v; A' -= v q^T + q v^T on the trailing block
            // (both triangles: full rows vectorise better than the triangle's short ones).
            for i in k + 1..n {
                q[i] = t * dot(&w[i][k + 1..n], &vk[k + 1..n]);
            }
            let c = 0.5 * t * dot(&q[k + 1..n], &vk[k + 1..n]);
            for i in k + 1..n {
                q[i] -= c * vk[i];
            }
            for i in k + 1..n {
                let (vi, qi) = (vk[i], q[i]);
                for ((wij, vj), qj) in w[i][k + 1..n]
                    .iter_mut()
                    .zip(&vk[k + 1..n])
                    .zip(&q[k + 1..n])
                {
                    *wij -= vi * qj + qi * vj;
                }
            }
        }
        if n >= 2 {
            diag[n - 2] = w[n - 2][n - 2];
            off[n - 2] = w[n - 2][n - 1];
        }
        if n >= 1 {
            diag[n - 1] = w[n - 1][n - 1];
        }
        Tridiagonal {
            n,
            diag,
            off,
            v: w,
            tau,
        }
    }

    /// `x <- Q^T x` (first `n` entries): coordinates of `x` in the basis of `T`.
    // By reference: `self` is `8 P^2` bytes.
    #[allow(clippy::wrong_self_convention)]
    pub(crate) fn to_basis(&self, x: &mut [f64]) {
        let n = self.n.min(x.len());
        for k in 0..n.saturating_sub(2) {
            let t = self.tau[k];
            if t != 0.0 {
                let vk = &self.v[k][k + 1..n];
                let s = t * dot(vk, &x[k + 1..n]);
                for (xi, vi) in x[k + 1..n].iter_mut().zip(vk) {
                    *xi -= s * vi;
                }
            }
        }
    }

    /// `x <- Q^T x` for the first `cols` columns of the block `xt` stored transposed (`xt[j][c]`
    /// is entry `j` of column `c`): [`to_basis`](Self::to_basis) of many vectors at once, with
    /// the inner loops running along the columns (no horizontal sums, the same flops).
    // By reference: `self` is `8 P^2` bytes.
    #[allow(clippy::wrong_self_convention)]
    pub(crate) fn to_basis_columns(&self, xt: &mut Square<P>, cols: usize) {
        let n = self.n;
        let cols = cols.min(P);
        for k in 0..n.saturating_sub(2) {
            let t = self.tau[k];
            if t == 0.0 {
                continue;
            }
            let vk = &self.v[k];
            // s = sum_j v_j x_j, eight columns at a time kept in registers over all `j` (the
            // same sums in the same order as column by column).
            const B: usize = 8;
            let mut s = [0.0; P];
            let mut c0 = 0;
            while c0 + B <= cols {
                let mut acc = [0.0; B];
                for (xj, vj) in xt[k + 1..n].iter().zip(&vk[k + 1..n]) {
                    let x: &[f64; B] = xj[c0..c0 + B].try_into().unwrap_or(&[0.0; B]);
                    for (a, xc) in acc.iter_mut().zip(x) {
                        *a += vj * xc;
                    }
                }
                s[c0..c0 + B].copy_from_slice(&acc);
                c0 += B;
            }
            for (xj, vj) in xt[k + 1..n].iter().zip(&vk[k + 1..n]) {
                for (si, x) in s[c0..cols].iter_mut().zip(&xj[c0..cols]) {
                    *si += vj * x;
                }
            }
            for (xj, vj) in xt[k + 1..n].iter_mut().zip(&vk[k + 1..n]) {
                let f = t * vj;
                for (x, si) in xj[..cols].iter_mut().zip(&s[..cols]) {
                    *x -= f * si;
                }
            }
        }
    }

    #[cfg(test)]
    /// `y <- Q y` (first `n` entries): back from the basis of `T`.
    #[allow(clippy::wrong_self_convention)]
    pub(crate) fn from_basis(&self, y: &mut [f64]) {
        let n = self.n.min(y.len());
        for k in (0..n.saturating_sub(2)).rev() {
            let t = self.tau[k];
            if t != 0.0 {
                let vk = &self.v[k][k + 1..n];
                let s = t * dot(vk, &y[k + 1..n]);
                for (yi, vi) in y[k + 1..n].iter_mut().zip(vk) {
                    *yi -= s * vi;
                }
            }
        }
    }

    /// Gershgorin bound `max_i |t_ii| + |t_i,i-1| + |t_i,i+1|` on the spectral radius of `T`
    /// (and of `A`): at least the largest `|eigenvalue|`, at most three times it.
    pub(crate) fn spectral_bound(&self) -> f64 {
        let n = self.n;
        let mut g: f64 = 0.0;
        for i in 0..n {
            let lo = if i > 0 {
                libm::fabs(self.off[i - 1])
            } else {
                0.0
            };
            let hi = if i + 1 < n {
                libm::fabs(self.off[i])
            } else {
                0.0
            };
            g = g.max(libm::fabs(self.diag[i]) + lo + hi);
        }
        g
    }

    #[cfg(test)]
    /// Solves `(T + lambda I) y = r` (first `n` entries) by the `L D L^T` factorisation of the
    /// tridiagonal matrix, `8 n` flops. Returns `None` when a pivot is not positive (`T + lambda
    /// I` is not positive definite to working precision) or not finite (or the pivots add up to
    /// more than `f64::MAX`).
    pub(crate) fn solve_shifted(&self, lambda: f64, r: &[f64; P]) -> Option<[f64; P]> {
        self.solve_shifted_difference(lambda, r, &[0.0; P], 0.0)
    }

    #[cfg(test)]
    /// Solves `(T + lambda I) y = a - t b` (first `n` entries), as
    /// [`solve_shifted`](Self::solve_shifted) without forming the right-hand side.
    pub(crate) fn solve_shifted_difference(
        &self,
        lambda: f64,
        a: &[f64; P],
        b: &[f64; P],
        t: f64,
    ) -> Option<[f64; P]> {
        let [y] = self.solve_shifted_differences(&[lambda], a, b, &[t]);
        y
    }

    /// Solves `(T + lambda_j I) y_j = a - t_j b` for `K` shifts at once (first `n` entries;
    /// `None` for a shift where [`solve_shifted`](Self::solve_shifted) would give `None`).
    ///
    /// Each solve is a chain of dependent divisions (`d_{i+1} = t_{i+1,i+1} + lambda -
    /// t_{i,i+1}^2 / d_i`), so one solve waits on the latency of a division per entry; `K`
    /// interleaved solves fill those waits, and the results are bit for bit those of `K` single
    /// solves.
    pub(crate) fn solve_shifted_differences<const K: usize>(
        &self,
        lambdas: &[f64; K],
        a: &[f64; P],
        b: &[f64; P],
        t: &[f64; K],
    ) -> [Option<[f64; P]>; K] {
        let n = self.n;
        let mut y = [[0.0; P]; K];
        if n == 0 {
            return y.map(Some);
        }
        // Forward: pivots d_i of L D L^T (multipliers off_i / d_i), L z = a - t b into `y`.
        let (diag, off, a, b) = (&self.diag[..n], &self.off[..n], &a[..n], &b[..n]);
        let mut inv_d = [[0.0; P]; K];
        let mut d: [f64; K] = core::array::from_fn(|j| diag[0] + lambdas[j]);
        let mut z: [f64; K] = core::array::from_fn(|j| a[0] - t[j] * b[0]);
        // The pivots are checked once at the end: a pivot that is not positive and finite makes
        // every later one and the result meaningless, but not the loop unsafe. Their smallest
        // value and their sum (NaN or infinite when one is) are all the check needs: two
        // instructions per pivot, where testing each one for a positive finite value costs a
        // dozen.
        let (mut d_min, mut d_sum) = (d, [0.0; K]);
        for i in 0..n {
            for j in 0..K {
                let dj = d[j];
                d_min[j] = if dj < d_min[j] { dj } else { d_min[j] };
                d_sum[j] += dj;
                let id = 1.0 / dj;
                inv_d[j][i] = id;
                y[j][i] = z[j];
                if i + 1 < n {
                    let li = off[i] * id;
                    d[j] = diag[i + 1] + lambdas[j] - li * off[i];
                    z[j] = a[i + 1] - t[j] * b[i + 1] - li * z[j];
                }
            }
        }
        // Back: D L^T y = z, i.e. y_i = (z_i - off_i y_{i+1}) / d_i.
        let mut next: [f64; K] = core::array::from_fn(|j| y[j][n - 1] * inv_d[j][n - 1]);
        for j in 0..K {
            y[j][n - 1] = next[j];
        }
        for i in (0..n - 1).rev() {
            for j in 0..K {
                next[j] = (y[j][i] - off[i] * next[j]) * inv_d[j][i];
                y[j][i] = next[j];
            }
        }
        let mut out = [None; K];
        for (o, (yj, (lo, sum))) in out.iter_mut().zip(y.iter().zip(d_min.iter().zip(&d_sum))) {
            if *lo > 0.0 && *sum < f64::INFINITY {
                *o = Some(*yj);
            }
        }
        out
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn reduces_and_solves() {
        let mut rng = Rng::seed_from_u64(21);
        for n in [0usize, 1, 2, 3, 7, 12] {
            // SPD A = B B^T + I.
            let mut b = [[0.0; 12]; 12];
            for row in b.iter_mut().take(n) {
                for x in row.iter_mut().take(n) {
                    *x = rng.uniform(-1.0, 1.0);
                }
            }
            let mut a = [[0.0; 12]; 12];
            for i in 0..n {
                for j in 0..n {
                    a[i][j] = dot(&b[i][..n], &b[j][..n]) + if i == j { 1.0 } else { 0.0 };
                }
            }
            let t = Tridiagonal::new(&a, n);
            // Q T Q^T e_j reproduces column j of A.
            for j in 0..n {
                let mut e = [0.0; 12];
                e[j] = 1.0;
                t.to_basis(&mut e);
                let mut te = [0.0; 12];
                for i in 0..n {
                    te[i] = t.diag[i] * e[i];
                    if i > 0 {
                        te[i] += t.off[i - 1] * e[i - 1];
                    }
                    if i + 1 < n {
                        te[i] += t.off[i] * e[i + 1];
                    }
                }
                t.from_basis(&mut te);
                for i in 0..n {
                    assert!((te[i] - a[i][j]).abs() < 1e-12, "n {n} ({i},{j})");
                }
            }
            // (A + lambda I) x = r through the basis of T.
            let mut r = [0.0; 12];
            for x in r.iter_mut().take(n) {
                *x = rng.normal();
            }
            for lambda in [0.0, 1e-3, 2.0] {
                let mut rb = r;
                t.to_basis(&mut rb);
                let mut x = t.solve_shifted(lambda, &rb).unwrap();
                t.from_basis(&mut x);
                for i in 0..n {
                    let lhs = dot(&a[i][..n], &x[..n]) + lambda * x[i];
                    assert!((lhs - r[i]).abs() < 1e-10, "n {n} lambda {lambda}");
                }
            }
            assert!(n == 0 || t.spectral_bound() >= 1.0);
        }
        // Several shifts at once: bit for bit the single solves, `None` where a single one is.
        let mut a = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in 0..6 {
                a[i][j] = 1.0 / (1 + i + j) as f64 + if i == j { 0.5 } else { 0.0 };
            }
        }
        let t = Tridiagonal::new(&a, 6);
        let (r, b) = (
            [1.0, -2.0, 0.5, 3.0, 0.0, 1.5],
            [0.3, 0.1, -0.7, 0.2, 0.9, -0.4],
        );
        let lambdas = [0.0, 1e-3, -10.0, 2.0];
        let many = t.solve_shifted_differences(&lambdas, &r, &b, &[0.5, 0.0, 1.0, 2.0]);
        for (j, y) in many.iter().enumerate() {
            let single = t.solve_shifted_difference(lambdas[j], &r, &b, [0.5, 0.0, 1.0, 2.0][j]);
            assert_eq!(*y, single, "shift {j}");
        }
        assert!(many[2].is_none() && many[0].is_some());
        // Not positive definite: refused.
        let mut a = [[0.0; 3]; 3];
        a[0][0] = -1.0;
        let t = Tridiagonal::new(&a, 3);
        assert!(t.solve_shifted(0.5, &[1.0, 0.0, 0.0]).is_none());
    }
}
