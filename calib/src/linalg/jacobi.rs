//! Singular values by the one-sided Jacobi method (Hestenes).
//!
//! Used by the redundancy analysis on the columns of the triangular factor of the stacked
//! Jacobian; see the [module docs](super) for why it sits beside the symmetric
//! eigen-decomposition. Each sweep costs about `6 n^3` flops; a handful of sweeps converge.

// Index loops mirror the formulas (two columns updated together).
#![allow(clippy::needless_range_loop)]

use super::dot;

/// Singular values of the matrix whose columns are `cols`, in descending order, for the
/// leading `n x n` block (`n <= P`; the other entries are zero and come out zero).
///
/// One-sided Jacobi (Hestenes): rotate pairs of columns until all are orthogonal; the column
/// norms are then the singular values. Small singular values come out with high relative
/// accuracy, which is what the rank decision needs.
pub(crate) fn singular_values<const P: usize>(mut cols: [[f64; P]; P], n: usize) -> [f64; P] {
    const MAX_SWEEPS: usize = 60;
    let n = n.min(P);
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for p in 0..n {
            for q in p + 1..n {
                let (cp, cq) = (&cols[p][..n], &cols[q][..n]);
                let (alpha, beta, gamma) = (dot(cp, cp), dot(cq, cq), dot(cp, cq));
                if gamma == 0.0 || gamma.abs() <= 1e-15 * crate::float::sqrt(alpha * beta) {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + libm::hypot(1.0, zeta));
                let c = 1.0 / crate::float::sqrt(1.0 + t * t);
                let s = c * t;
                for i in 0..n {
                    let (ap, aq) = (cols[p][i], cols[q][i]);
                    cols[p][i] = c * ap - s * aq;
                    cols[q][i] = s * ap + c * aq;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let mut sv: [f64; P] =
        core::array::from_fn(|j| crate::float::sqrt(dot(&cols[j][..n], &cols[j][..n])));
    sv.sort_unstable_by(|a, b| b.total_cmp(a));
    sv
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_on_diagonal_and_rotated() {
        // Columns of diag(3, 2, 1) rotated: singular values 3, 2, 1.
        let (s, c) = (0.6, 0.8);
        let cols = [
            [3.0 * c, 3.0 * s, 0.0],
            [-2.0 * s, 2.0 * c, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let sv = singular_values(cols, 3);
        for (a, b) in sv.iter().zip([3.0, 2.0, 1.0]) {
            assert!((a - b).abs() < 1e-14);
        }
    }

    /// Graded singular values 1 ... 1e-12 (one decade apart): exact, to high relative
    /// accuracy, for orthogonal columns scaled by them, and as nalgebra's SVD (to its absolute
    /// accuracy) for a general matrix with those singular values.
    #[test]
    fn graded_singular_values() {
        const P: usize = 13;
        let mut rng = crate::rng::Rng::seed_from_u64(21);
        let random = |rng: &mut crate::rng::Rng| {
            nalgebra::SMatrix::<f64, P, P>::from_fn(|_, _| rng.uniform(-1.0, 1.0))
        };
        let d: [f64; P] = core::array::from_fn(|k| libm::pow(10.0, -(k as f64)));
        let q = random(&mut rng).qr().q();
        let v = random(&mut rng).qr().q();
        // Q D: column j is q_j d_j.
        let cols: [[f64; P]; P] =
            core::array::from_fn(|j| core::array::from_fn(|i| q[(i, j)] * d[j]));
        let sv = singular_values(cols, P);
        for k in 0..P {
            assert!(
                (sv[k] - d[k]).abs() <= 1e-13 * d[k],
                "{k}: {} vs {}",
                sv[k],
                d[k]
            );
        }
        // Q D V^T against nalgebra.
        let a = q
            * nalgebra::SMatrix::<f64, P, P>::from_diagonal(&nalgebra::SVector::from(d))
            * v.transpose();
        let cols: [[f64; P]; P] = core::array::from_fn(|j| core::array::from_fn(|i| a[(i, j)]));
        let sv = singular_values(cols, P);
        let mut want: [f64; P] = a.singular_values().into();
        want.sort_unstable_by(|x, y| y.total_cmp(x));
        for k in 0..P {
            assert!(
                (sv[k] - want[k]).abs() <= 1e-14,
                "{k}: {} vs {}",
                sv[k],
                want[k]
            );
            assert!((sv[k] - d[k]).abs() <= 1e-14, "{k}: {} vs {}", sv[k], d[k]);
        }
    }
}
