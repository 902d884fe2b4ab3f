//! Givens rotations that fold one row into an upper-triangular factor.
//!
//! With `R` upper triangular and `a` a new row, the rotations zero `a` entry by entry from the
//! left against the diagonal of `R`; afterwards `R'^T R' = R^T R + a^T a`. This is a QR
//! factorisation of the stacked rows that never stores them: memory is `P x P` whatever the
//! row count, and, unlike the Gram matrix `J^T J`, it does not square the condition number.
//! Each row costs about `3 n^2` flops (`n` the leading block in use).

use super::{norm2, Square};

/// The rotation `(c, s, r)` with `c x + s y = r`, `c y - s x = 0`; `(1, 0, 0)` for `x = y = 0`.
#[inline]
pub(crate) fn givens(x: f64, y: f64) -> (f64, f64, f64) {
    let r = norm2(x, y);
    if r == 0.0 {
        (1.0, 0.0, 0.0)
    } else {
        (x / r, y / r, r)
    }
}

/// Rotates the row `a` (entries `from..n`; those before `from` must be zero) into the leading
/// `n x n` block of the upper-triangular `r`, leaving `a` zero. Entries of `a` that are already
/// zero cost nothing.
///
/// `also(k, c, s)` is called with every rotation `k` (the pivot row) applied, so that the
/// caller can rotate data that extends the rows, such as a right-hand side `(z[k], b)`:
/// `(z[k], b) <- (c z[k] + s b, c b - s z[k])`.
#[inline]
pub(crate) fn rotate_in<const P: usize>(
    r: &mut Square<P>,
    n: usize,
    a: &mut [f64; P],
    from: usize,
    mut also: impl FnMut(usize, f64, f64),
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
        also(k, c, s);
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn rotated_rows_keep_the_gram_matrix() {
        let mut rng = Rng::seed_from_u64(4);
        let mut r = [[0.0; 5]; 5];
        let mut gram = [[0.0; 5]; 5];
        for _ in 0..9 {
            let mut a: [f64; 5] = core::array::from_fn(|_| rng.normal());
            a[4] = 0.0; // outside the block in use
            for i in 0..4 {
                for k in 0..4 {
                    gram[i][k] += a[i] * a[k];
                }
            }
            rotate_in(&mut r, 4, &mut a, 0, |_, _, _| {});
            assert!(a.iter().all(|&v| v == 0.0));
        }
        for i in 0..4 {
            for k in 0..4 {
                let rtr: f64 = (0..4).map(|l| r[l][i] * r[l][k]).sum();
                assert!((rtr - gram[i][k]).abs() < 1e-12 * gram[i][i]);
                if k < i {
                    assert_eq!(r[i][k], 0.0);
                }
            }
        }
        assert_eq!(givens(0.0, 0.0), (1.0, 0.0, 0.0));
    }
}
