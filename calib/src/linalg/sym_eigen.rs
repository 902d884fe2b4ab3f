//! Symmetric eigen-decomposition of the leading `n x n` block of a `P x P` array.
//!
//! Householder tridiagonalisation followed by the implicit QL iteration with Wilkinson-like
//! shifts (the EISPACK `tred2` / `tql2` pair, as published in the public-domain JAMA package,
//! with the transformation stored transposed so that the inner loops run along rows).
//! It is written on plain arrays because the solvers are generic over `P` and work on a
//! leading block whose size `n <= P` is only known at run time (the estimated parameters);
//! nalgebra's fixed-size `SymmetricEigen` needs type-level arithmetic on `P` that generic code
//! cannot state (see the [module docs](super) for its place beside the Jacobi SVD).
//!
//! Cost: about `9 n^3` flops; no heap allocation; stack: two `P x P` arrays of `f64` plus
//! three vectors (`16 P^2 + 24 P` bytes).

use super::{dot, norm2, Square};
use crate::Error;

/// Eigenvalues and eigenvectors of a symmetric matrix `A = sum_i w_i v_i v_i^T`.
///
/// Only the leading `n x n` block is used; entries outside it are zero.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SymEigen<const P: usize> {
    /// Size of the decomposed block.
    pub n: usize,
    /// Eigenvalues `w_0 <= w_1 <= ... <= w_{n-1}` (entries `n..P` are zero).
    pub values: [f64; P],
    /// Row `i` is the unit eigenvector `v_i` of `values[i]` (entries `n..P` are zero).
    pub vectors: Square<P>,
}

impl<const P: usize> SymEigen<P> {
    /// Decomposes the leading `n x n` block of the symmetric `a` (only that block is read; the
    /// upper and lower triangles must agree).
    ///
    /// Fails with [`Error::EigenNotConverged`] if the QL iteration needs more than `30 n`
    /// sweeps in total (not observed on finite input) or meets NaN, and with
    /// [`Error::InvalidOption`] if `n > P`.
    pub(crate) fn new(a: &Square<P>, n: usize) -> Result<Self, Error> {
        if n > P {
            return Err(Error::InvalidOption {
                option: "eigen-decomposition size",
                value: n as f64,
            });
        }
        let mut v = [[0.0; P]; P];
        for (vi, ai) in v.iter_mut().zip(a.iter()).take(n) {
            vi[..n].copy_from_slice(&ai[..n]);
        }
        let mut d = [0.0; P];
        let mut e = [0.0; P];
        // Trailing rows (and columns) that are exactly zero (the tool rotations under position
        // measurements) are eigenvectors `e_k` of eigenvalue 0: decompose only the block before
        // them. The Householder and QL steps leave such rows untouched anyway, so this only
        // skips work (`(m / n)^3` of the cost remains).
        let mut m = n;
        while m > 0 && a[m - 1][..n].iter().all(|&x| x == 0.0) {
            m -= 1;
        }
        if m > 0 {
            // `v` holds the symmetric input, equal to its transpose.
            tred2(&mut v, &mut d, &mut e, m);
            tql2(&mut v, &mut d, &mut e, m)?;
        }
        if m < n {
            for (k, vk) in v.iter_mut().enumerate().take(n).skip(m) {
                vk[k] = 1.0;
            }
            sort_ascending(&mut v, &mut d, n);
        }
        Ok(SymEigen {
            n,
            values: d,
            vectors: v,
        })
    }

    /// The largest eigenvalue (0 for an empty block).
    pub(crate) fn max_value(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            self.values[self.n - 1]
        }
    }

    /// `V x`: the coordinates `v_i . x` of `x` in the eigenbasis (first `n` entries).
    pub(crate) fn project(&self, x: &[f64; P]) -> [f64; P] {
        let mut out = [0.0; P];
        for (o, vi) in out.iter_mut().zip(self.vectors.iter()).take(self.n) {
            *o = dot(&vi[..self.n], &x[..self.n]);
        }
        out
    }

    /// `V^T c = sum_i c_i v_i`: back from eigen-coordinates.
    pub(crate) fn combine(&self, c: &[f64; P]) -> [f64; P] {
        let mut out = [0.0; P];
        let n = self.n;
        for (ci, vi) in c.iter().zip(self.vectors.iter()).take(n) {
            for (o, x) in out[..n].iter_mut().zip(&vi[..n]) {
                *o += ci * x;
            }
        }
        out
    }
}

/// Householder reduction to tridiagonal form (EISPACK `tred2`), written on the transpose
/// `w = V^T` of JAMA's accumulated transformation so that the inner loops run along contiguous
/// rows; on return row `j` of `w` is basis vector `j`. `d` is the diagonal, `e[1..n]` the
/// sub-diagonal.
fn tred2<const P: usize>(w: &mut Square<P>, d: &mut [f64; P], e: &mut [f64; P], n: usize) {
    for j in 0..n {
        d[j] = w[j][n - 1];
    }
    for i in (1..n).rev() {
        let mut scale = 0.0;
        let mut h = 0.0;
        for dk in &d[..i] {
            scale += libm::fabs(*dk);
        }
        if scale == 0.0 {
            e[i] = d[i - 1];
            for j in 0..i {
                d[j] = w[j][i - 1];
                w[j][i] = 0.0;
                w[i][j] = 0.0;
            }
        } else {
            for dk in &mut d[..i] {
                *dk /= scale;
                h += *dk * *dk;
            }
            let mut f = d[i - 1];
            let mut g = crate::float::sqrt(h);
            if f > 0.0 {
                g = -g;
            }
            e[i] = scale * g;
            h -= f * g;
            d[i - 1] = f - g;
            for ej in &mut e[..i] {
                *ej = 0.0;
            }
            for j in 0..i {
                f = d[j];
                w[i][j] = f;
                let row = &w[j];
                g = e[j] + row[j] * f;
                let (dd, ee) = (&d[j + 1..i], &mut e[j + 1..i]);
                for ((wk, dk), ek) in row[j + 1..i].iter().zip(dd).zip(ee.iter_mut()) {
                    g += wk * dk;
                    *ek += wk * f;
                }
                e[j] = g;
            }
            f = 0.0;
            for j in 0..i {
                e[j] /= h;
                f += e[j] * d[j];
            }
            let hh = f / (h + h);
            for j in 0..i {
                e[j] -= hh * d[j];
            }
            for j in 0..i {
                f = d[j];
                g = e[j];
                let row = &mut w[j];
                for ((wk, ek), dk) in row[j..i].iter_mut().zip(&e[j..i]).zip(&d[j..i]) {
                    *wk -= f * ek + g * dk;
                }
                d[j] = row[i - 1];
                row[i] = 0.0;
            }
        }
        d[i] = h;
    }
    for i in 0..n - 1 {
        w[i][n - 1] = w[i][i];
        w[i][i] = 1.0;
        let h = d[i + 1];
        if h != 0.0 {
            for k in 0..=i {
                d[k] = w[i + 1][k] / h;
            }
            for j in 0..=i {
                let g = dot(&w[i + 1][..=i], &w[j][..=i]);
                for (wk, dk) in w[j][..=i].iter_mut().zip(&d[..=i]) {
                    *wk -= g * dk;
                }
            }
        }
        for x in w[i + 1][..=i].iter_mut() {
            *x = 0.0;
        }
    }
    for j in 0..n {
        d[j] = w[j][n - 1];
        w[j][n - 1] = 0.0;
    }
    w[n - 1][n - 1] = 1.0;
    e[0] = 0.0;
}

/// Implicit QL on the tridiagonal `(d, e)`; `v` rows are the basis vectors, rotated along.
/// Sorts the eigenvalues ascending (with their vectors).
fn tql2<const P: usize>(
    v: &mut Square<P>,
    d: &mut [f64; P],
    e: &mut [f64; P],
    n: usize,
) -> Result<(), Error> {
    for i in 1..n {
        e[i - 1] = e[i];
    }
    e[n - 1] = 0.0;
    let mut f = 0.0;
    let mut tst1: f64 = 0.0;
    let eps = f64::EPSILON;
    let mut sweeps = 0usize;
    // The rotations of one QL sweep, applied to the rows of `v` after it (two at a time).
    let mut rot = [(1.0, 0.0); P];
    for l in 0..n {
        tst1 = tst1.max(libm::fabs(d[l]) + libm::fabs(e[l]));
        let mut m = l;
        while m < n - 1 {
            if libm::fabs(e[m]) <= eps * tst1 {
                break;
            }
            m += 1;
        }
        if m > l {
            loop {
                sweeps += 1;
                if sweeps > 30 * n || !tst1.is_finite() {
                    return Err(Error::EigenNotConverged { size: n });
                }
                let mut g = d[l];
                let mut p = (d[l + 1] - g) / (2.0 * e[l]);
                let mut r = norm2(p, 1.0);
                if p < 0.0 {
                    r = -r;
                }
                d[l] = e[l] / (p + r);
                d[l + 1] = e[l] * (p + r);
                let dl1 = d[l + 1];
                let mut h = g - d[l];
                for di in &mut d[l + 2..n] {
                    *di -= h;
                }
                f += h;
                p = d[m];
                let mut c = 1.0;
                let mut c2 = c;
                let mut c3 = c;
                let el1 = e[l + 1];
                let mut s = 0.0;
                let mut s2 = 0.0;
                for i in (l..m).rev() {
                    c3 = c2;
                    c2 = c;
                    s2 = s;
                    g = c * e[i];
                    h = c * p;
                    r = norm2(p, e[i]);
                    e[i + 1] = s * r;
                    s = e[i] / r;
                    c = p / r;
                    p = c * d[i] - s * g;
                    d[i + 1] = h + s * (c * g + s * d[i]);
                    rot[i] = (c, s);
                }
                rotate_rows(v, &rot, l, m, n);
                p = -s * s2 * c3 * el1 * e[l] / dl1;
                e[l] = s * p;
                d[l] = c * p;
                if libm::fabs(e[l]) <= eps * tst1 {
                    break;
                }
            }
        }
        d[l] += f;
        e[l] = 0.0;
    }
    sort_ascending(v, d, n);
    Ok(())
}

/// Applies the rotations `rot[k] = (c, s)`, `k = m - 1` down to `l`, to the row pairs
/// `(k, k + 1)` of `v` (entries `..n`): `(v_k, v_k+1) <- (c v_k - s v_k+1, s v_k + c v_k+1)`.
/// Two consecutive rotations share one pass over three rows (fewer loads and stores; the
/// arithmetic per entry is the same as one rotation at a time).
fn rotate_rows<const P: usize>(
    v: &mut Square<P>,
    rot: &[(f64, f64); P],
    l: usize,
    m: usize,
    n: usize,
) {
    let mut i = m;
    while i >= l + 2 {
        let ((c1, s1), (c0, s0)) = (rot[i - 1], rot[i - 2]);
        let (lo, hi) = v.split_at_mut(i);
        let (lo, mid) = lo.split_at_mut(i - 1);
        let (r0, r1, r2) = (&mut lo[i - 2], &mut mid[0], &mut hi[0]);
        for ((a0, a1), a2) in r0[..n]
            .iter_mut()
            .zip(r1[..n].iter_mut())
            .zip(r2[..n].iter_mut())
        {
            let h = *a2;
            *a2 = s1 * *a1 + c1 * h;
            let t = c1 * *a1 - s1 * h;
            *a1 = s0 * *a0 + c0 * t;
            *a0 = c0 * *a0 - s0 * t;
        }
        i -= 2;
    }
    if i > l {
        let (c, s) = rot[i - 1];
        let (lo, hi) = v.split_at_mut(i);
        let (a, b) = (&mut lo[i - 1], &mut hi[0]);
        for (a, b) in a[..n].iter_mut().zip(b[..n].iter_mut()) {
            let h = *b;
            *b = s * *a + c * h;
            *a = c * *a - s * h;
        }
    }
}

/// Selection sort of the first `n` eigenvalues, ascending, with their vectors (n is small).
fn sort_ascending<const P: usize>(v: &mut Square<P>, d: &mut [f64; P], n: usize) {
    for i in 0..n.saturating_sub(1) {
        let mut k = i;
        for j in i + 1..n {
            if d[j] < d[k] {
                k = j;
            }
        }
        if k != i {
            d.swap(i, k);
            v.swap(i, k);
        }
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn random_sym<const P: usize>(rng: &mut Rng, n: usize, rank: usize) -> Square<P> {
        // A = B B^T with B n x rank: rank-deficient for rank < n.
        let mut b = [[0.0; P]; P];
        for row in b.iter_mut().take(n) {
            for x in row.iter_mut().take(rank) {
                *x = rng.uniform(-1.0, 1.0);
            }
        }
        let mut a = [[0.0; P]; P];
        for i in 0..n {
            for j in 0..n {
                a[i][j] = dot(&b[i][..rank], &b[j][..rank]);
            }
        }
        a
    }

    #[test]
    fn reconstructs_and_is_orthonormal() {
        let mut rng = Rng::seed_from_u64(3);
        for (n, rank) in [(1, 1), (2, 1), (5, 5), (12, 7), (16, 16), (16, 3)] {
            let a = random_sym::<16>(&mut rng, n, rank);
            let eig = SymEigen::new(&a, n).unwrap();
            let scale = eig.max_value();
            for i in 0..n {
                for j in 0..n {
                    let r: f64 = (0..n)
                        .map(|k| eig.values[k] * eig.vectors[k][i] * eig.vectors[k][j])
                        .sum();
                    assert!((r - a[i][j]).abs() < 1e-13 * scale, "n {n} ({i},{j})");
                    let o = dot(&eig.vectors[i][..n], &eig.vectors[j][..n]);
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((o - want).abs() < 1e-13, "orthonormality n {n}");
                }
            }
            for k in 1..n {
                assert!(eig.values[k - 1] <= eig.values[k]);
            }
            // Rank deficiency shows as n - rank eigenvalues at rounding level.
            let small = (0..n).filter(|&k| eig.values[k] < 1e-12 * scale).count();
            assert_eq!(small, n - rank.min(n), "n {n} rank {rank}");
        }
    }

    #[test]
    fn zero_and_diagonal_blocks() {
        let a = [[0.0; 4]; 4];
        let eig = SymEigen::new(&a, 4).unwrap();
        assert!(eig.values.iter().all(|&w| w == 0.0));
        let mut a = [[0.0; 4]; 4];
        a[0][0] = 3.0;
        a[2][2] = -1.0;
        let eig = SymEigen::new(&a, 3).unwrap();
        assert_eq!(&eig.values[..3], &[-1.0, 0.0, 3.0]);
        assert!(SymEigen::new(&a, 5).is_err());
    }

    /// A graded symmetric matrix, eigenvalues 1 ... 1e-12: the same values as nalgebra's
    /// symmetric eigen-decomposition, to the absolute accuracy `1e-14` of the largest.
    #[test]
    fn graded_eigenvalues_match_nalgebra() {
        const P: usize = 13;
        let mut rng = Rng::seed_from_u64(22);
        let q = nalgebra::SMatrix::<f64, P, P>::from_fn(|_, _| rng.uniform(-1.0, 1.0))
            .qr()
            .q();
        let d = nalgebra::SVector::<f64, P>::from_fn(|k, _| libm::pow(10.0, -(k as f64)));
        let a = q * nalgebra::SMatrix::<f64, P, P>::from_diagonal(&d) * q.transpose();
        let a = (a + a.transpose()) * 0.5;
        let rows: Square<P> = core::array::from_fn(|i| core::array::from_fn(|j| a[(i, j)]));
        let eig = SymEigen::new(&rows, P).unwrap();
        let mut want: [f64; P] = a.symmetric_eigenvalues().into();
        want.sort_unstable_by(f64::total_cmp);
        for k in 0..P {
            assert!(
                (eig.values[k] - want[k]).abs() <= 1e-14,
                "{k}: {} vs {}",
                eig.values[k],
                want[k]
            );
        }
    }
}
