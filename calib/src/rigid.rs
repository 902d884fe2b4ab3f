//! Rigid registration (Kabsch): the rotation and translation that best map one point set onto
//! another in the least-squares sense.
//!
//! Real measurements are taken in the tracker's frame. Before a calibration, the nominal
//! model's tool positions (robot base frame) are registered onto the measured ones: the result
//! is the starting value of the base transform (measurement frame to robot base), and its
//! residual is the accuracy of the uncalibrated robot.
//!
//! ```
//! use calib::rigid::fit_rigid;
//! use nalgebra::{Rotation3, Vector3};
//!
//! let r = Rotation3::from_euler_angles(0.1, -0.4, 2.0);
//! let t = Vector3::new(1500.0, -700.0, 250.0);
//! let a = [
//!     Vector3::new(0.0, 0.0, 0.0),
//!     Vector3::new(500.0, 0.0, 0.0),
//!     Vector3::new(0.0, 400.0, 0.0),
//!     Vector3::new(0.0, 0.0, 300.0),
//! ];
//! let b = a.map(|p| r * p + t);
//! let fit = fit_rigid(&a, &b).expect("four points in general position");
//! assert!(fit.rms < 1e-9);
//! assert!((fit.translation - t).norm() < 1e-9);
//! ```

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::model::Pose6;

/// The result of [`fit_rigid`]: `b ≈ rotation * a + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidFit {
    /// Rotation (proper: determinant +1).
    pub rotation: Rotation3<f64>,
    /// Translation (mm).
    pub translation: Vector3<f64>,
    /// RMS of the Euclidean residual `|rotation * a_k + translation - b_k|` (mm).
    pub rms: f64,
}

impl RigidFit {
    /// The transform as a [`Pose6`] (`Trans(xyz) Rz Ry Rx`, rad), e.g. for
    /// [`MdhModel::base`](crate::MdhModel::base).
    pub fn pose6(&self) -> Pose6 {
        let (r, p, y) = self.rotation.euler_angles();
        Pose6 {
            xyz: [self.translation.x, self.translation.y, self.translation.z],
            rpy: [r, p, y],
        }
    }

    /// Maps a point of the first set's frame into the second's.
    pub fn apply(&self, a: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * a + self.translation
    }
}

/// The rigid transform minimising `sum_k |R a_k + t - b_k|^2` (Kabsch's method, with the sign
/// correction that excludes reflections).
///
/// Returns `None` when the sets have different lengths, fewer than 3 points, a non-finite
/// coordinate, or when the points of `a` or `b` are (numerically) collinear, so that the
/// rotation is not determined. Allocates nothing; `O(n)` time.
pub fn fit_rigid(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> Option<RigidFit> {
    let n = a.len();
    if n != b.len() || n < 3 {
        return None;
    }
    if !a.iter().chain(b).all(|p| p.iter().all(|v| v.is_finite())) {
        return None;
    }
    let nf = n as f64;
    let ca = a.iter().sum::<Vector3<f64>>() / nf;
    let cb = b.iter().sum::<Vector3<f64>>() / nf;
    let mut h = Matrix3::<f64>::zeros();
    for (pa, pb) in a.iter().zip(b) {
        h += (pa - ca) * (pb - cb).transpose();
    }
    // Spread of each set: collinear sets have one non-zero singular value of their scatter.
    let spread = |pts: &[Vector3<f64>], c: &Vector3<f64>| {
        let mut s = Matrix3::<f64>::zeros();
        for p in pts {
            s += (p - c) * (p - c).transpose();
        }
        let ev = s.symmetric_eigenvalues();
        let mut v = [ev[0], ev[1], ev[2]];
        v.sort_unstable_by(|x, y| y.total_cmp(x));
        v
    };
    for ev in [spread(a, &ca), spread(b, &cb)] {
        if ev[0].is_nan() || ev[0] <= 0.0 || ev[1] <= ev[0] * 1e-20 {
            return None;
        }
    }
    // `h = U S V^T`: the rotation is `V D U^T`, the transpose of the rotation nearest `h`.
    let rotation = nearest_rotation(&h)?.inverse();
    let translation = cb - rotation * ca;
    let mut ss = 0.0;
    for (pa, pb) in a.iter().zip(b) {
        ss += (rotation * pa + translation - pb).norm_squared();
    }
    Some(RigidFit {
        rotation,
        translation,
        rms: crate::float::sqrt(ss / nf),
    })
}

/// The rotation nearest `m` in the Frobenius norm, the one that maximises `tr(R^T m)`:
/// `U D V^T` for the singular value decomposition `m = U S V^T`, with `D = diag(1, 1, d)` and
/// `d = det(U V^T)` (no reflection). `None` when the decomposition fails (a non-finite entry).
///
/// The chordal mean of rotations `R_i` is the rotation nearest their sum; the constant
/// rotation `X` that best maps rotations `A_i` onto `B_i` (`A_i X ~ B_i`) is the rotation
/// nearest `sum A_i^T B_i`.
pub fn nearest_rotation(m: &Matrix3<f64>) -> Option<Rotation3<f64>> {
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = m.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let d = (u * v_t).determinant().signum();
    let r = u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * v_t;
    Some(Rotation3::from_matrix_unchecked(r))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn cloud(rng: &mut Rng) -> [Vector3<f64>; 30] {
        core::array::from_fn(|_| {
            Vector3::new(
                rng.uniform(-800.0, 800.0),
                rng.uniform(-800.0, 800.0),
                rng.uniform(0.0, 1200.0),
            )
        })
    }

    #[test]
    fn recovers_a_transform_exactly() {
        let mut rng = Rng::seed_from_u64(5);
        for _ in 0..50 {
            let a = cloud(&mut rng);
            let r = Rotation3::from_euler_angles(
                rng.uniform(-3.0, 3.0),
                rng.uniform(-1.5, 1.5),
                rng.uniform(-3.0, 3.0),
            );
            let t = Vector3::new(rng.uniform(-2e3, 2e3), rng.uniform(-2e3, 2e3), 300.0);
            let b = a.map(|p| r * p + t);
            let fit = fit_rigid(&a, &b).unwrap();
            assert!(fit.rms < 1e-9, "{}", fit.rms);
            assert!((fit.rotation.matrix() - r.matrix()).norm() < 1e-12);
            assert!((fit.translation - t).norm() < 1e-9);
            // The Pose6 form is the same transform.
            let p = fit.pose6();
            let r2 = Rotation3::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
            assert!((r2.matrix() - r.matrix()).norm() < 1e-12);
        }
    }

    #[test]
    fn residual_of_noisy_points_is_not_beaten_by_the_truth() {
        let mut rng = Rng::seed_from_u64(9);
        let a = cloud(&mut rng);
        let r = Rotation3::from_euler_angles(0.3, 0.2, -1.0);
        let t = Vector3::new(10.0, 20.0, 30.0);
        let b = a.map(|p| r * p + t + Vector3::new(rng.normal(), rng.normal(), rng.normal()));
        let fit = fit_rigid(&a, &b).unwrap();
        let truth = (a
            .iter()
            .zip(&b)
            .map(|(p, q)| (r * p + t - q).norm_squared())
            .sum::<f64>()
            / 30.0)
            .sqrt();
        assert!(
            fit.rms <= truth + 1e-12 && fit.rms > 0.5,
            "{} {truth}",
            fit.rms
        );
        // Never a reflection.
        assert!((fit.rotation.matrix().determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_input_is_none() {
        let p = |x: f64| Vector3::new(x, 2.0 * x, -x);
        let line = [p(0.0), p(1.0), p(2.0), p(5.0)];
        let ok = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.0, 0.0, 1.0),
        ];
        assert!(fit_rigid(&line, &line).is_none());
        assert!(fit_rigid(&ok[..2], &ok[..2]).is_none());
        assert!(fit_rigid(&ok, &ok[..3]).is_none());
        let mut nan = ok;
        nan[1].x = f64::NAN;
        assert!(fit_rigid(&ok, &nan).is_none());
        assert!(fit_rigid(&[ok[0]; 4], &ok).is_none());
        // Three points in a plane are enough.
        assert!(fit_rigid(&ok[..3], &ok[..3]).is_some_and(|f| f.rms < 1e-12));
    }
}
