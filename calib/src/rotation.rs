//! Rotation errors: the rotation vector of a rotation matrix, one implementation for the
//! measurement model of identification and for compensation.

use nalgebra::{Matrix3, Vector3};

/// The rotation vector (rad, measurement frame) of `target * actual^T`: the small rotation
/// that takes `actual` onto `target`. Formed entry by entry, without an intermediate product
/// rounding to an exact identity.
pub(crate) fn rotation_error(target: &Matrix3<f64>, actual: &Matrix3<f64>) -> Vector3<f64> {
    rotation_vector(&Matrix3::from_fn(|a, b| {
        target[(a, 0)] * actual[(b, 0)]
            + target[(a, 1)] * actual[(b, 1)]
            + target[(a, 2)] * actual[(b, 2)]
    }))
}

/// The rotation vector (axis times angle, rad) of the rotation matrix `r`, accurate for every
/// angle in `[0, pi]`.
pub(crate) fn rotation_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    // sin(angle) * axis, from the antisymmetric part.
    let w = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let s = crate::float::norm(&w);
    let c = 0.5 * (r.trace() - 1.0);
    if c > 0.0 && s < 1e-2 * c {
        // Small angles (compensation's residuals): angle = atan(t), t = s / c, by its series
        // atan(t) / t = 1 - t^2/3 + t^4/5 - t^6/7 + t^8/9 (next term below 1e-21).
        let t = s / c;
        let t2 = t * t;
        let ratio = 1.0 - t2 * (1.0 / 3.0 - t2 * (0.2 - t2 * (1.0 / 7.0 - t2 / 9.0)));
        return w * (ratio / c);
    }
    let angle = libm::atan2(s, c);
    if c > 0.0 {
        // Below 90 degrees: w is well conditioned; angle / s -> 1 as s -> 0.
        if s == 0.0 {
            Vector3::zeros()
        } else {
            w * (angle / s)
        }
    } else {
        // Near 180 degrees w vanishes: take the axis from the symmetric part,
        // (r + r^T) / 2 - c I = (1 - c) axis axis^T, through its largest column.
        let b = (r + r.transpose()) * 0.5 - Matrix3::identity() * c;
        let k = (0..3)
            .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
            .unwrap_or(0);
        let col: Vector3<f64> = b.column(k).into_owned();
        let mut axis = col / crate::float::norm(&col);
        if axis.dot(&w) < 0.0 {
            axis = -axis;
        }
        axis * angle
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    #[test]
    fn rotation_vector_inverts_exp_at_all_angles() {
        let axis = Unit::new_normalize(Vector3::new(0.3, -0.8, 0.5));
        for angle in [
            0.0,
            1e-12,
            1e-6,
            0.3,
            1.5,
            1.6,
            3.0,
            core::f64::consts::PI - 1e-5,
            core::f64::consts::PI,
        ] {
            let r = Rotation3::from_axis_angle(&axis, angle);
            let v = rotation_vector(r.matrix());
            let err = (v - axis.into_inner() * angle).norm();
            assert!(err < 1e-15 + 1e-13 * angle, "angle {angle}: error {err}");
        }
    }
}
