//! Robust identification: losses that bound the pull of gross errors (a broken beam, the wrong
//! reflector, a robot that had not settled), the robust scale of the residuals, and the list of
//! the poses a fit treats as outliers.
//!
//! # Conventions
//!
//! The unit is the pose, never a coordinate: an outlier is a pose whose measurement is wrong.
//! A pose's error is `u = sqrt(w) |e| / sigma`, the norm of its residual `e` (mm) in units of
//! the robust scale `sigma` ([`robust_scale`]: a per-axis standard deviation of a pose of
//! weight `w = 1`). For normal noise of standard deviation `sigma` per axis, `u` is the norm of
//! a 3-D standard normal vector: a clean pose exceeds `u = 3` with probability 2.9 %, `u = 5`
//! once in about 64 000 poses. Each target of a pose is its own sample, so a wrong reflector
//! is flagged alone. A full-pose sample's `e` has six components, its rotation's in mm
//! ([`crate::measure`]): with its rows weighted by their noise, a clean one exceeds `u = 3`
//! with probability 17 % and `u = 5` once in about 2 900, so use a higher threshold for them.
//!
//! With a [`Loss`] other than [`Loss::None`], [`crate::least_squares`] and
//! [`crate::adaptive_ridge`] minimise `sum sigma^2 2 rho(u_i)` (plus the ridge penalty) by
//! iteratively reweighted least squares inside the Gauss-Newton loop: at every iteration
//! `sigma` is re-estimated at the current estimate, every pose's weight is multiplied by
//! [`Loss::weight`]`(u)`, and the step must decrease the robust objective at that `sigma`. The
//! cross-validation folds use the same weights, so an outlier held out does not decide
//! `lambda` either.
//!
//! ```
//! use calib::robust::Loss;
//!
//! let huber = Loss::HUBER;
//! assert_eq!(huber.weight(1.0), 1.0); // inside the threshold: full weight
//! assert!((huber.weight(30.7) - 0.1).abs() < 1e-12); // 10 thresholds out: a tenth
//! assert!(Loss::CAUCHY.weight(100.0) < 3e-3); // Cauchy's influence falls back to zero
//! ```

// `!(x > 0.0)` rejects NaN as well, on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::{Error, Kinematics, Sample};

/// How strongly a pose's error is penalised: the `rho` of an M-estimator, applied to the pose's
/// error `u` in robust sigmas (see the [module docs](self)).
///
/// The thresholds `c` are in robust sigmas. The defaults [`Loss::HUBER`] and [`Loss::CAUCHY`]
/// are the 1-D constants of 95 % efficiency under normal noise (1.345 and 2.385) scaled by
/// 2.28, the ratio of the median norm of a 3-D standard normal vector (1.538) to the median of
/// `|N(0, 1)|` (0.674), since `u` is a norm in three dimensions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Loss {
    /// Least squares: `2 rho(u) = u^2`, every pose at full weight (the default).
    #[default]
    None,
    /// Huber: quadratic up to `c`, linear beyond (`weight = min(1, c / u)`). Bounds the pull of
    /// a gross error to that of a pose at `c` sigmas; convex, so the fit is unique.
    Huber(f64),
    /// Cauchy (Lorentzian): `2 rho(u) = c^2 ln(1 + u^2 / c^2)`, `weight = 1 / (1 + u^2 / c^2)`.
    /// A gross error's pull falls back to zero; not convex, so it relies on a good start (the
    /// nominal model usually is one).
    Cauchy(f64),
}

impl Loss {
    /// Huber with `c = 3.07` robust sigmas (97 % of clean poses keep full weight).
    pub const HUBER: Loss = Loss::Huber(3.07);
    /// Cauchy with `c = 5.44` robust sigmas.
    pub const CAUCHY: Loss = Loss::Cauchy(5.44);

    /// The loss's name: `none`, `huber` or `cauchy`.
    pub fn name(&self) -> &'static str {
        match self {
            Loss::None => "none",
            Loss::Huber(_) => "huber",
            Loss::Cauchy(_) => "cauchy",
        }
    }

    /// The factor (in `(0, 1]`) by which IRLS multiplies the weight of a pose whose error is
    /// `u` robust sigmas (`rho'(u) / u`); 1 for [`Loss::None`].
    #[inline]
    pub fn weight(&self, u: f64) -> f64 {
        match *self {
            Loss::None => 1.0,
            Loss::Huber(c) => {
                if u <= c {
                    1.0
                } else {
                    c / u
                }
            }
            Loss::Cauchy(c) => 1.0 / (1.0 + (u / c) * (u / c)),
        }
    }

    /// `2 rho(u)`: the pose's share of the objective in units of `sigma^2` (`u^2` for
    /// [`Loss::None`] and for Huber below `c`).
    #[inline]
    pub fn rho2(&self, u: f64) -> f64 {
        match *self {
            Loss::None => u * u,
            Loss::Huber(c) => {
                if u <= c {
                    u * u
                } else {
                    2.0 * c * u - c * c
                }
            }
            Loss::Cauchy(c) => c * c * libm::log1p((u / c) * (u / c)),
        }
    }

    pub(crate) fn validate(&self) -> Result<(), Error> {
        let (c, option) = match *self {
            Loss::None => return Ok(()),
            Loss::Huber(c) => (c, "Huber threshold c (finite, > 0 robust sigmas)"),
            Loss::Cauchy(c) => (c, "Cauchy threshold c (finite, > 0 robust sigmas)"),
        };
        if c.is_finite() && c > 0.0 {
            Ok(())
        } else {
            Err(Error::InvalidOption { option, value: c })
        }
    }
}

/// The robust scale is never taken below this (mm): on exact data the residuals, and with
/// them the median, tend to zero, and every pose's `u` would then be rounding noise divided by
/// rounding noise. Far below any measurement system's noise.
pub const SCALE_FLOOR: f64 = 1e-9;

/// The scale uses at most this many poses (evenly strided beyond it): its median then comes
/// from a fixed-size array on the stack (`3 * 1024` doubles, 24 KiB), with a sampling spread
/// of about 2 % of the scale.
pub const MAX_SCALE_POSES: usize = 1024;

/// `1 / Phi^-1(3/4)`: the median of `|N(0, sigma^2)|` is `sigma / 1.4826`.
const MAD_TO_SIGMA: f64 = 1.482_602_218_505_602;

/// The robust scale of the residuals of `samples` under `robot` (mm per axis, for a pose of
/// weight 1): `1.4826` times the median of the absolute residual components `sqrt(w) |e_r|`
/// (the median absolute deviation about zero, which a least-squares fit's residuals are
/// centred on), at least [`SCALE_FLOOR`]. For normal noise it is the standard deviation per
/// axis; a few gross errors do not move it. NaN when `samples` is empty or a residual is not
/// finite. Allocates nothing.
pub fn robust_scale<K, const N: usize, const P: usize>(robot: &K, samples: &[Sample<N>]) -> f64
where
    K: Kinematics<N, P> + ?Sized,
{
    if samples.is_empty() {
        return f64::NAN;
    }
    // Full poses have six components (the rotation's in mm, see `crate::measure`): half as
    // many of them fit.
    let per = if samples.iter().any(|s| s.orientation.is_some()) {
        2
    } else {
        1
    };
    let stride = samples.len().div_ceil(MAX_SCALE_POSES / per);
    let mut comps = [0.0f64; 3 * MAX_SCALE_POSES];
    let mut n = 0;
    for s in samples.iter().step_by(stride) {
        let e = s.error(robot);
        let r = e.rotation.unwrap_or_default() * e.mm_per_rad;
        let sw = crate::float::sqrt(s.weight);
        let rows = s.rows();
        for v in e.position.iter().chain(r.iter()).take(rows) {
            let c = libm::fabs(sw * v);
            if !c.is_finite() {
                return f64::NAN;
            }
            comps[n] = c;
            n += 1;
        }
    }
    let comps = &mut comps[..n];
    let (_, median, _) = comps.select_nth_unstable_by(n / 2, f64::total_cmp);
    (MAD_TO_SIGMA * *median).max(SCALE_FLOOR)
}

/// A pose that a fit treats as an outlier ([`Identification::outliers`](crate::Identification::outliers)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outlier {
    /// Index in the caller's slice of samples.
    pub index: usize,
    /// Norm of the residual `measured - predicted` (mm).
    pub residual_mm: f64,
    /// The pose's error `u` in robust sigmas (see the [module docs](self)).
    pub sigmas: f64,
    /// The loss's weight factor at the fit ([`Loss::weight`]`(u)`; 1 without a loss).
    pub weight: f64,
}

/// The weighting of one Gauss-Newton iteration: the loss and the scale it was estimated with.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Weighting {
    pub(crate) loss: Loss,
    pub(crate) sigma: f64,
}

impl Weighting {
    /// Plain least squares.
    pub(crate) const PLAIN: Weighting = Weighting {
        loss: Loss::None,
        sigma: 1.0,
    };

    /// The weighting at `robot`'s current estimate (the scale is only computed for a loss).
    pub(crate) fn at<K, const N: usize, const P: usize>(
        loss: Loss,
        robot: &K,
        samples: &[Sample<N>],
    ) -> Weighting
    where
        K: Kinematics<N, P>,
    {
        match loss {
            Loss::None => Weighting::PLAIN,
            _ => Weighting {
                loss,
                sigma: robust_scale(robot, samples),
            },
        }
    }

    /// The IRLS weight of a pose of weight `w` whose residual has squared norm `e2`: `w`
    /// itself, to the bit, without a loss.
    #[inline]
    pub(crate) fn weight(&self, w: f64, e2: f64) -> f64 {
        match self.loss {
            Loss::None => w,
            loss => w * loss.weight(self.u(w, e2)),
        }
    }

    /// The pose's share of the objective, `sigma^2 2 rho(u)`: `w e2` without a loss.
    #[inline]
    pub(crate) fn objective(&self, w: f64, e2: f64) -> f64 {
        match self.loss {
            Loss::None => w * e2,
            loss => self.sigma * self.sigma * loss.rho2(self.u(w, e2)),
        }
    }

    #[inline]
    fn u(&self, w: f64, e2: f64) -> f64 {
        sigmas(w, e2, self.sigma)
    }
}

/// A pose's error `u` in robust sigmas: weight `w`, squared residual norm `e2` (mm^2).
#[inline]
pub(crate) fn sigmas(w: f64, e2: f64, sigma: f64) -> f64 {
    crate::float::sqrt(w * e2) / sigma
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_the_derivative_of_the_loss_over_u() {
        for loss in [Loss::None, Loss::HUBER, Loss::CAUCHY, Loss::Huber(0.5)] {
            // (Not at Huber's kink c, where the second derivative jumps.)
            for &u in &[0.1, 1.0, 3.0, 3.1, 3.5, 10.0, 1e3] {
                // d(2 rho)/du = 2 u weight(u): check against a central difference.
                let h = 1e-6 * u;
                let fd = (loss.rho2(u + h) - loss.rho2(u - h)) / (2.0 * h);
                let exact = 2.0 * u * loss.weight(u);
                assert!(
                    (fd - exact).abs() <= 1e-7 * exact.abs().max(1.0),
                    "{loss:?} at {u}: {fd} vs {exact}"
                );
                assert!(loss.weight(u) > 0.0 && loss.weight(u) <= 1.0);
            }
        }
    }

    #[test]
    fn invalid_thresholds_are_refused() {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(Loss::Huber(bad).validate().is_err());
            assert!(Loss::Cauchy(bad).validate().is_err());
        }
        assert!(Loss::None.validate().is_ok());
        assert!(Loss::HUBER.validate().is_ok());
    }

    #[test]
    fn plain_weighting_is_the_weight_itself() {
        let w = Weighting::PLAIN;
        assert_eq!(w.weight(0.7, 12.5), 0.7);
        assert_eq!(w.objective(0.7, 12.5), 0.7 * 12.5);
        let h = Weighting {
            loss: Loss::Huber(2.0),
            sigma: 0.5,
        };
        // |e| = 3 mm at sigma 0.5: u = 6, weight 2 / 6.
        assert!((h.weight(1.0, 9.0) - 1.0 / 3.0).abs() < 1e-15);
        assert!((h.objective(1.0, 9.0) - 0.25 * (2.0 * 2.0 * 6.0 - 4.0)).abs() < 1e-12);
        // Below the threshold the objective is the plain one.
        assert!((h.objective(1.0, 0.25) - 0.25).abs() < 1e-15);
    }
}
