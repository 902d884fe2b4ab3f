//! Iterative identification of the geometric parameters from measured tool positions:
//! least squares on a chosen parameter set, and the adaptive ridge whose `lambda` is chosen by
//! k-fold cross-validation at every iteration (the paper's eq. 13 and fig. 2).
//!
//! A [`Sample`] measures the tool point, another point of the tool (one of several targets of
//! a pose), or a full pose; [`crate::measure`] gives each its rows. Below, "pose" means a
//! sample's three position rows (six with an orientation), and the folds of the
//! cross-validation are by pose, never splitting the targets of one.
//!
//! # The loop (both methods)
//!
//! Gauss-Newton, re-linearised at the current estimate `x`: for every pose, the residual
//! `e = measured - position(x)` and the identification Jacobian `J(x)` restricted to the
//! estimated parameters, in unit-scaled columns (`J_s = J D^-1`, `D = diag(s)`, `s_j` the norm of
//! column `j` over the training poses **at the nominal model**, fixed for the whole run). The
//! normal equations `G = J_s^T W J_s`, `b = J_s^T W e` are accumulated pose by pose
//! (`NormalEquations`), so memory does not grow with the number of poses.
//!
//! - **Least squares** ([`least_squares`]): the rank of the estimated set is decided **once**, at
//!   the nominal model: eigenvalues of the unit-scaled Gram matrix above [`RANK_TOL`]` * w_max`.
//!   A deficient set is an [`Error::RankDeficient`], never a silently returned model. Each
//!   iteration then solves `G u = b` on the full set.
//! - **Adaptive ridge** ([`adaptive_ridge`]): each iteration solves
//!   `min |J_s u - e|^2 + lambda |xi + u|^2`, where `xi = D (x - x_nominal)` is the current
//!   total deviation from nominal: the penalty is a zero-mean prior on the parameter errors,
//!   not a damping of the increment (damping the increment lets weakly identifiable directions
//!   drift from one iteration to the next). `lambda` is chosen on a log grid ([`LambdaGrid`],
//!   default `1e-20 ..= 1e2`, two per decade) by k-fold cross-validation over poses
//!   (`cross_validate`: one Householder tridiagonalisation of the training Gram matrix per
//!   fold, then every `lambda` in `O(P)` for the tridiagonal solve plus `O(P^2)` for the
//!   held-out error, which comes from the fold's triangular factor rotated into that basis).
//!   Directions that the data do not determine (tool rotations under position measurements,
//!   exact redundancies) stay at the nominal model. Forming
//!   `J^T J` squares the condition number, and the weakest identifiable direction of the ZU18
//!   (singular value ~`2e-8` of the largest, a third-order effect of the "redundant"
//!   parameters) is lost in it; so the step itself is solved on a triangular factor `R`
//!   accumulated by Householder reflections (`QrAccumulator`), and when the Gram-based choice
//!   falls at or below `1e-8 tr(G)` the low end of the curve is re-validated from per-fold factors
//!   (`cross_validate_precise`). Noise-free data are then fitted to ~`1e-12` mm instead of
//!   ~`1e-7` mm.
//!
//! Step control: a step that increases the regularised objective `sum w |e|^2 + lambda |xi|^2`
//! (the linearisation failed along a weak direction) is retried with the **geodesic
//! acceleration** of Transtrum and Sethna (2012): the second directional derivative `p_vv` of
//! the predicted positions along the step `v` (one-sided finite difference, one more forward
//! kinematics and joint-parameter Jacobian per pose) gives the correction
//! `a = (J_s^T W J_s + (lambda + mu) I)^-1 J_s^T W p_vv`, and the step becomes `v - a / 2`,
//! which bends with the valley instead of leaving it; it is used when `2 |a| <= 0.75 |v|`. The
//! accelerated step is tried undamped, then with Levenberg-Marquardt damping `mu` of the
//! increment, increased tenfold until the objective does not grow. The plain step is always
//! tried first, so the fixed point is the undamped one. On the ZU18 with all 32 parameters
//! the "redundant" directions, whose redundancy is broken only at second order, form such
//! valleys: along the plain step the objective can grow 860-fold (40 poses, sigma 0.02 mm,
//! seed 67), and the damped steps alone crept towards the minimum, 11 % per iteration, until
//! the iteration limit. Over 100 seeds of the paper's setup the acceleration took the failures
//! from 2 to 0 (with the `lambda` hysteresis below), and the iterations from 376 over the 98
//! seeds that converged before to 340 over all 100; on the bench case from 5 to 3. An
//! accelerated step with `mu = 0` counts as undamped for the stopping rules below (its fixed
//! point is the plain one).
//!
//! `lambda` hysteresis ([`CvRule::Min`] only): from the second iteration on, the previous
//! `lambda` is kept while its held-out error is within `1e-3` (relative) of the chosen one's,
//! both on the same kind of values (Gram-based above the re-validation threshold, or both
//! re-validated), and a previous `lambda` above the re-validation threshold is kept in the
//! same way against a Gram-based choice below it, before that choice is re-validated (else the
//! two alternate, the low one re-validated and the high one not: seen with a Cauchy loss on
//! the real UR10); [`Identification::cv`]'s `best` is then the kept one. Without it two nearly
//! tied values can alternate for ever (seed 39 of the same setup: CV errors `5e-6` apart,
//! relative, each step making the other one the smallest).
//!
//! Gross errors ([`IterOptions::loss`], [`crate::robust`]): with a Huber or Cauchy loss the
//! loop is iteratively reweighted. At the start of every iteration the robust scale of the
//! residuals is re-estimated at the current estimate, every pose's weight (in the normal
//! equations, the fold factors, hence the CV, and the acceleration) is multiplied by the
//! loss's weight of its error, and the step control compares the robust objective
//! `sum sigma^2 2 rho(u)` at that scale. Without a loss every value is as without the option,
//! to the bit.
//!
//! The loop stops when the last step moved the predicted positions by at most
//! `max(`[`IterOptions::step_tol`]`, `[`IterOptions::step_rel`]` * rms)` mm RMS (a change
//! of the predictions far below the training residual cannot matter statistically), or when
//! the last two steps (not counting the first) were undamped, shrank by
//! `rho = last / previous < 1`, and the steps still to come under that linear convergence,
//! `last * rho / (1 - rho)`, are within `step_rel * rms`, or the training RMS changed by at
//! most [`IterOptions::residual_tol`] (relative), or Gauss-Newton stalled
//! ([`Identification::stalled`]). It fails with [`Error::Diverged`] when the training
//! RMS exceeds [`IterOptions::divergence`] times its nominal value (or is not finite), and with
//! [`Error::NotConverged`] at the iteration limit.
//!
//! # Memory
//!
//! No heap allocation (checked with a counting allocator in the workspace tests). Memory is
//! fixed by `P` and the number of folds, never by the number of poses. The per-fold state, one
//! `NormalEquations` and one `QrAccumulator` per fold (`8 P^2` bytes apiece), is an
//! [`IdentifyWorkspace`]: [`least_squares`] (one fold) and [`adaptive_ridge`] (5 folds when 5
//! or fewer are asked for, else [`MAX_FOLDS`]) make it on their stack after the guards'
//! analysis has returned, so the two never add up; [`least_squares_in`] and
//! [`adaptive_ridge_in`] take the caller's. The rest is on the stack: about a dozen more
//! `P x P` arrays at the deepest point (the total, a training copy, the tridiagonal reduction
//! and its work copy, the held-out fold's factor in its basis, merged and augmented triangular
//! factors, `log2 k` more in the divide-and-conquer merges of `cross_validate_precise`), the
//! loop's state (a total and a copy of the robot) and the report (about 5 kB). In bytes,
//! roughly `16 P^2 F + 8 P^2 13 + 16 kB` for `F` folds of workspace: for the ZU18 (`P = 32`)
//! with 5 folds about 200 kB, with 10 about 280 kB. The stack the paper's experiment needs is
//! measured in the crate's `RESULTS.md`; the workspace test runs it (with a Huber loss too) on
//! a 256 KiB thread. On a small embedded stack, run it on a dedicated thread or task, or keep
//! the workspace in a `static`. A [`Loss`] adds the robust scale's array (24 KiB,
//! [`robust::MAX_SCALE_POSES`]) while the scale is computed, outside the deepest point.
//!
//! # Cost
//!
//! Before the loop, the guard rails ([`crate::guard`]) analyse the estimated set over the
//! workspace; their cost is in the crate's `RESULTS.md`. The loop itself:
//!
//! One identification of the paper's experiment (40 poses, 32 parameters, 5 folds, the default
//! grid; the criterion bench `calib/benches/ridge.rs`, its figures in `calib/RESULTS.md`) takes
//! 3 iterations with sigma 0.02 mm (the second one accelerated) and 4 noise-free. Per
//! iteration (profiled without the acceleration), with noise the cross-validation takes about
//! half of the instructions (per fold and iteration a tridiagonalisation, the held-out factor
//! moved into its basis, about 27 shifted solves and held-out evaluations), the accumulation
//! of the fold factors and normal equations under a third; noise-free the precise
//! re-validation takes another third. An accelerated attempt costs, besides the trial
//! evaluation that every attempt has, a pass of Jacobians and one of forward kinematics over
//! the poses and a shifted solve (a damped one also its own ridge solve): about 5 % of an
//! iteration on the ZU18 (40 poses).

// `!(x > 0.0)` rejects NaN as well, on purpose; index loops mirror the matrix formulas.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use core::fmt;

use nalgebra::Vector3;

use crate::guard::{self, Determinacy, Guards};
use crate::linalg::dot;
use crate::measure;
use crate::robust::{self, Loss, Outlier, Weighting};
use crate::solve::{
    cross_validate, cross_validate_precise, CvCurve, CvRule, FoldAssignment, LambdaGrid,
    NormalEquations, QrAccumulator, RidgeSolve, SymEigen, MAX_FOLDS, MAX_LAMBDAS, NULL_TOL,
};
use crate::{Error, Kinematics, ParamId, ParamVector, PoseJacobian};

/// The low end of the CV curve is re-validated from the triangular factors when the Gram-based
/// choice is at most `1e-8 tr(G)`: the Gram-based errors there are distorted by the rounding of
/// directions with eigenvalues near `NULL_TOL w_max` (measured on the ZU18: spurious minima at
/// `lambda` = 3e-11 .. 3e-10 on noise-free data).
const PRECISE_BELOW: f64 = 1e-8;

/// A damped step that changes the training RMS by at most this fraction of itself ends the loop
/// ([`Identification::stalled`]).
const STALL_TOL: f64 = 1e-4;

/// Number of increases (x10) of the step damping before the loop stops at the current estimate.
const MAX_DAMPING: usize = 12;

/// Geodesic acceleration (see [`curvature_rhs`]) is used only when the correction is at most
/// this fraction of the step: `2 |a| <= ACCEL_RATIO |v|` in unit-scaled coordinates (the value
/// Transtrum and Sethna recommend; a larger correction means the second-order model of the path
/// does not hold over the step, which is then damped instead).
const ACCEL_RATIO: f64 = 0.75;

/// Relative step of the finite difference along the step `v` that estimates the second
/// directional derivative of the predictions (Transtrum and Sethna's `h`).
const ACCEL_H: f64 = 0.1;

/// The `lambda` of the previous iteration is kept while its held-out error is within this
/// relative tolerance of the chosen one's: two nearly tied values (measured on the ZU18, 40
/// poses, sigma 0.02 mm, seed 39: CV errors `5e-6` apart, relative) would otherwise alternate
/// from one iteration to the next and the loop would never converge. Far below the sampling
/// uncertainty of a CV error (several per cent).
const LAMBDA_HOLD: f64 = 1e-3;

/// Grid stride of the precise re-validation of the low end of the CV curve (every 4th value:
/// two decades on the default grid).
const PRECISE_STRIDE: usize = 4;

/// Capacity of the per-iteration history (and the largest accepted [`IterOptions::max_iter`]).
pub const MAX_ITER: usize = 64;

/// Relative eigenvalue threshold of the least-squares rank check: at the nominal model, an
/// eigenvalue `w` of the unit-column-scaled Gram matrix of the estimated parameters counts
/// towards the rank when `w > 1e-10 * w_max` (singular values of the scaled Jacobian above
/// `1e-5` of the largest).
///
/// On the ZU18 of the paper the exact redundancies sit at rounding level (`< 1e-14 w_max`) and
/// the smallest identifiable eigenvalue of the paper's 22-parameter set near `1e-4 w_max`.
pub const RANK_TOL: f64 = 1e-10;

/// A column whose norm over the training poses at the nominal model is at most this fraction of
/// the largest column norm is treated as exactly zero there (rank loss for least squares).
const ZERO_COLUMN_TOL: f64 = 1e-12;

pub use crate::measure::{Sample, SampleField};

/// Which parameters to estimate; the others stay at their nominal values.
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamSet<const P: usize> {
    /// Every parameter of the layout.
    All,
    /// `true` = estimated, in layout order.
    Mask([bool; P]),
}

impl<const P: usize> ParamSet<P> {
    /// The mask: `true` for each estimated parameter.
    pub fn mask(&self) -> [bool; P] {
        match self {
            ParamSet::All => [true; P],
            ParamSet::Mask(m) => *m,
        }
    }

    /// Number of estimated parameters.
    pub fn count(&self) -> usize {
        self.mask().iter().filter(|&&b| b).count()
    }

    /// Every parameter except the named ones (names as printed by [`ParamId`]).
    ///
    /// ```
    /// use calib::{MdhChain, Kinematics, ParamSet};
    /// # let model = calib::MdhModel::new(
    /// #     [calib::MdhJoint::revolute_deg(0.0, 100.0, 0.0, 0.0, None, [-90.0, 90.0])],
    /// #     calib::Pose6::translation(0.0, 0.0, 15.0));
    /// let chain = MdhChain::<1, 10>::new(model)?;
    /// let set = ParamSet::excluding(chain.layout(), &["rx_t", "ry_t", "rz_t"])?;
    /// assert_eq!(set.count(), 7);
    /// assert!(ParamSet::excluding(chain.layout(), &["beta1"]).is_err());
    /// # Ok::<(), calib::Error>(())
    /// ```
    ///
    /// Fails with [`Error::UnknownParamName`] or [`Error::ParamNotInModel`], which name the
    /// bad entry of `names` and its position, and list the layout's names.
    pub fn excluding(layout: &[ParamId; P], names: &[&str]) -> Result<Self, Error> {
        let mut mask = [true; P];
        for (position, name) in names.iter().enumerate() {
            mask[find(layout, name, position)?] = false;
        }
        Ok(ParamSet::Mask(mask))
    }

    /// Only the named parameters.
    pub fn only(layout: &[ParamId; P], names: &[&str]) -> Result<Self, Error> {
        let mut mask = [false; P];
        for (position, name) in names.iter().enumerate() {
            mask[find(layout, name, position)?] = true;
        }
        Ok(ParamSet::Mask(mask))
    }
}

/// The index of `name` in `layout`; the errors name it and carry the layout's names.
fn find<const P: usize>(
    layout: &[ParamId; P],
    name: &str,
    position: usize,
) -> Result<usize, Error> {
    // The names are gathered only on the error path.
    let Some(id) = ParamId::parse(name) else {
        return Err(Error::UnknownParamName {
            position,
            name: crate::params::ParamName::new(name),
            layout: crate::params::LayoutNames::from_layout(layout),
        });
    };
    layout
        .iter()
        .position(|l| *l == id)
        .ok_or_else(|| Error::ParamNotInModel {
            position,
            name: crate::params::ParamName::new(name),
            layout: crate::params::LayoutNames::from_layout(layout),
        })
}

/// Stopping rules of the Gauss-Newton loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterOptions {
    /// Iteration limit (`1 ..= MAX_ITER`). Default 30.
    pub max_iter: usize,
    /// Stop when the last step changed the predicted training positions by at most this RMS
    /// (mm). Default `1e-10` mm.
    pub step_tol: f64,
    /// Stop as well when the last step changed the predicted training positions by at most this
    /// fraction of the training RMS, when that step was not damped; or when the last two steps
    /// (the first one, from the nominal model, not counted) were undamped and shrank by
    /// `rho = last / previous < 1`, and the remaining steps of that linear convergence,
    /// `last * rho / (1 - rho)`, are within this fraction. Default `1e-3`:
    /// with noisy data Gauss-Newton converges linearly, and the standard error of the
    /// predicted positions is a sizeable fraction of the residual (about half of it for the
    /// paper's 40 poses and 32 parameters), so changes of `1e-3` of the residual are far below
    /// it; with exact data the RMS tends to 0 with the remaining steps and
    /// [`step_tol`](Self::step_tol) decides. 0 disables the rule.
    ///
    /// (Measured on the paper's experiment with sigma 0.02 mm: 5 iterations instead of 6 with
    /// the earlier default `1e-5`; the skipped step moved the predictions by `5e-8` mm RMS and
    /// no parameter by more than `1e-4` of its standard error. Noise-free: 4 iterations either
    /// way. The geodesic acceleration of the step control later took the noisy case to 3.)
    pub step_rel: f64,
    /// Stop when the training RMS changed by at most this fraction of itself. Default `1e-10`.
    pub residual_tol: f64,
    /// Fail with [`Error::Diverged`] when the training RMS exceeds this multiple of its value at
    /// the nominal model. Default 100.
    pub divergence: f64,
    /// Plausibility bounds and the data checks ([`crate::guard`]): a result outside them is an
    /// error, never a model. Default [`Guards::default`].
    pub guards: Guards,
    /// The loss on each pose's error ([`crate::robust`]): [`Loss::None`] (the default) is least
    /// squares; [`Loss::HUBER`] or [`Loss::CAUCHY`] bound the pull of gross errors by
    /// iteratively reweighted least squares.
    pub loss: Loss,
}

impl Default for IterOptions {
    fn default() -> Self {
        IterOptions {
            max_iter: 30,
            step_tol: 1e-10,
            step_rel: 1e-3,
            residual_tol: 1e-10,
            divergence: 100.0,
            guards: Guards::default(),
            loss: Loss::None,
        }
    }
}

impl IterOptions {
    fn validate(&self) -> Result<(), Error> {
        if !(1..=MAX_ITER).contains(&self.max_iter) {
            return Err(Error::InvalidOption {
                option: "max_iter (1 ..= 64)",
                value: self.max_iter as f64,
            });
        }
        for (v, option) in [
            (self.step_tol, "step_tol (>= 0)"),
            (self.step_rel, "step_rel (>= 0)"),
            (self.residual_tol, "residual_tol (>= 0)"),
        ] {
            if !(v >= 0.0) {
                return Err(Error::InvalidOption { option, value: v });
            }
        }
        if !(self.divergence > 1.0) {
            return Err(Error::InvalidOption {
                option: "divergence (> 1)",
                value: self.divergence,
            });
        }
        self.loss.validate()?;
        self.guards.validate()
    }
}

/// Cross-validation settings of the adaptive ridge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RidgeOptions {
    /// Number of folds (`2 ..= MAX_FOLDS`). Default 5.
    pub folds: usize,
    /// The `lambda` grid. Default [`LambdaGrid::default`]: `1e-20 ..= 1e2`, two per decade.
    pub lambdas: LambdaGrid,
    /// Seed of the assignment of poses to folds. Default 0.
    pub seed: u64,
    /// How `lambda` is picked from the CV curve. Default [`CvRule::Min`].
    pub rule: CvRule,
}

impl Default for RidgeOptions {
    fn default() -> Self {
        RidgeOptions {
            folds: 5,
            lambdas: LambdaGrid::default(),
            seed: 0,
            rule: CvRule::default(),
        }
    }
}

/// Which solver produced an [`Identification`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Gauss-Newton least squares on a full-rank parameter set.
    LeastSquares,
    /// Gauss-Newton with the cross-validated ridge towards the nominal model.
    AdaptiveRidge,
}

/// One Gauss-Newton iteration.
///
/// A record to read, not to build: `#[non_exhaustive]`, so that fields can be added (as
/// `accelerated` was) without breaking callers.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct IterRecord {
    /// Training RMS position error (mm) at the estimate this iteration started from.
    pub rms: f64,
    /// RMS change of the predicted training positions made by the step (mm).
    pub step: f64,
    /// The `lambda` chosen by cross-validation (0 for least squares).
    pub lambda: f64,
    /// Held-out RMS position error (mm) at that `lambda` (0 for least squares).
    pub cv_rms: f64,
    /// Levenberg-Marquardt damping `mu` the step needed to decrease the objective (0 for the
    /// plain Gauss-Newton step and for an undamped accelerated one; in unit-scaled units like
    /// `lambda`).
    pub damping: f64,
    /// Whether the step carried the geodesic acceleration (second-order) correction: only
    /// after the plain step was rejected.
    pub accelerated: bool,
}

impl IterRecord {
    const ZERO: IterRecord = IterRecord {
        rms: 0.0,
        step: 0.0,
        lambda: 0.0,
        cv_rms: 0.0,
        damping: 0.0,
        accelerated: false,
    };
}

/// One identified parameter, in stored units (mm, rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdentifiedParam {
    /// Name.
    pub id: ParamId,
    /// Nominal value.
    pub nominal: f64,
    /// Identified value.
    pub value: f64,
    /// `value - nominal`.
    pub deviation: f64,
    /// Standard error of `value` (see [`Identification::std_errors`]); 0 when not estimated,
    /// NaN when `redundant` or `undetermined`.
    pub std_error: f64,
    /// Whether the parameter was estimated (otherwise it stayed at its nominal value).
    pub estimated: bool,
    /// See [`Identification::redundant`].
    pub redundant: bool,
    /// See [`Identification::undetermined`].
    pub undetermined: bool,
}

/// The result of an identification: parameters, their standard errors and the diagnostics.
#[derive(Clone, Copy, Debug)]
pub struct Identification<const P: usize> {
    /// The solver.
    pub method: Method,
    /// Parameter names, in layout order.
    pub layout: [ParamId; P],
    /// The robot's own parameters: the first `param_count` entries of every array and vector
    /// here ([`Kinematics::param_count`]); the others are unused slots of a run-time robot's
    /// instance (see [`crate::dims`]), never estimated and never listed.
    pub param_count: usize,
    /// Nominal parameter vector (mm, rad).
    pub nominal: ParamVector<P>,
    /// Identified parameter vector (mm, rad).
    pub params: ParamVector<P>,
    /// Standard errors of the identified values (mm, rad), from the residual variance
    /// `sigma^2` and the normal matrix at the final estimate: least squares,
    /// `sigma sqrt(diag(G^-1))`; ridge, `sigma sqrt(diag((G + lambda I)^-1 G (G + lambda I)^-1))`,
    /// the spread of the ridge estimate under measurement noise **around its biased mean**: it
    /// does not include the regularisation bias. 0 for parameters not estimated; NaN for the
    /// [`redundant`](Self::redundant) and [`undetermined`](Self::undetermined) ones, whose
    /// estimates are shares of a combination or the prior.
    pub std_errors: ParamVector<P>,
    /// `true` for each estimated parameter.
    pub estimated: [bool; P],
    /// `true` for each estimated parameter that position measurements cannot determine one by
    /// one, over the whole workspace: a redundant parameter of the structural analysis, or a
    /// kept one it combines with (the ZU18's `d2, d3, d4`, of which only the sum is
    /// identifiable). Its estimate is a share of that combination: its standard error is NaN.
    /// Empty (all `false`) for least squares on an identifiable set, and with
    /// [`Guards::analyse`] off. See [`crate::guard`].
    pub redundant: [bool; P],
    /// `true` for each estimated parameter that is identifiable over the workspace but that
    /// these training poses do not determine; it stays at its prior (nominal) value, with a
    /// NaN standard error. Only ever set with [`Guards::allow_underdetermined`]: otherwise such
    /// data are an [`Error::DataRankDeficient`].
    pub undetermined: [bool; P],
    /// Gauss-Newton iterations done (steps applied).
    pub iterations: usize,
    /// Training RMS position error at the nominal model (mm).
    pub initial_rms: f64,
    /// Training RMS position error at the identified model (mm). Under a [`Loss`], weighted by
    /// the loss's weights of the last iteration (outliers count with their small weight).
    pub rms: f64,
    /// Residual standard deviation per axis (mm) of a pose of average weight:
    /// `sqrt(sum w |e|^2 / (3 poses - dof) / mean w)` (NaN without residual degrees of freedom).
    pub sigma: f64,
    /// Degrees of freedom used by the fit: the estimated count for least squares,
    /// `tr(G (G + lambda I)^-1)` for the ridge.
    pub dof: f64,
    /// The final `lambda` (0 for least squares).
    pub lambda: f64,
    /// The loss the fit used ([`IterOptions::loss`]).
    pub loss: Loss,
    /// The robust scale of the training residuals at the identified model
    /// ([`robust::robust_scale`], mm per axis for a pose of weight 1), whatever the loss: the
    /// sigma of [`outliers`](Self::outliers).
    pub scale: f64,
    /// Numerical rank: least squares, the checked rank at the nominal model (= estimated
    /// count); ridge, the informative directions of the final normal matrix. Not the
    /// structural rank of the redundancy analysis ([`crate::redundancy`], [`crate::guard`]):
    /// directions that only second-order effects determine count here (on the real UR10, 27
    /// against a structural 25).
    pub rank: usize,
    /// Number of training poses (the targets of one pose count once, see
    /// [`crate::measure::pose_count`]).
    pub poses: usize,
    /// Number of training samples (one per target and pose).
    pub samples: usize,
    /// `true` when the loop ended because Gauss-Newton stalled rather than on a tolerance: a
    /// step needed damping to decrease the objective and changed the training RMS by less than
    /// `1e-4` of itself, or no damped step decreased it at all although the plain step was not
    /// at rounding level (above `max(step_tol, 1e-8 rms)`). The estimate is then the last
    /// accepted one (further steps would only creep along a weakly identifiable, curved valley
    /// of the objective). Seen with the ridge on few poses (12 ZU18 poses, 0.05 mm noise).
    pub stalled: bool,
    /// Cross-validation curve of the last iteration (empty for least squares). Its `best` is
    /// the `lambda` used, which the hysteresis of the loop (module docs) may have kept from the
    /// previous iteration instead of the rule's own choice.
    pub cv: CvCurve,
    history: [IterRecord; MAX_ITER],
}

impl<const P: usize> Identification<P> {
    /// One record per iteration.
    pub fn history(&self) -> &[IterRecord] {
        &self.history[..self.iterations.min(MAX_ITER)]
    }

    /// `params - nominal` (mm, rad).
    pub fn deviation(&self) -> ParamVector<P> {
        self.params - self.nominal
    }

    /// Parameter `k` of the layout with its nominal value, estimate and standard error.
    pub fn parameter(&self, k: usize) -> Option<IdentifiedParam> {
        (k < self.param_count.min(P)).then(|| IdentifiedParam {
            id: self.layout[k],
            nominal: self.nominal[k],
            value: self.params[k],
            deviation: self.params[k] - self.nominal[k],
            std_error: self.std_errors[k],
            estimated: self.estimated[k],
            redundant: self.redundant[k],
            undetermined: self.undetermined[k],
        })
    }

    /// All parameters of the robot in layout order.
    pub fn parameters(&self) -> impl Iterator<Item = IdentifiedParam> + '_ {
        (0..self.param_count.min(P)).filter_map(|k| self.parameter(k))
    }

    /// The poses of `samples` whose error under `calibrated` exceeds `threshold` robust sigmas, in
    /// sample order, with the weight factor the fit's loss gives them; [`scale`](Self::scale) is
    /// the sigma. Use the training samples of the fit and the model
    /// [`calibrated`](Self::calibrated) returns.
    /// Allocates nothing (an iterator over `samples`).
    ///
    /// ```
    /// # use calib::sim::{preset_errors, ErrorSizes, Simulator};
    /// # use calib::{adaptive_ridge, IterOptions, MdhChain, ParamSet, RidgeOptions, Sample};
    /// # let r = |a, d, alpha, beta, lo, hi| calib::MdhJoint::revolute_deg(a, d, alpha, 0.0, beta, [lo, hi]);
    /// # let model = calib::MdhModel::new(
    /// #     [r(0.0, 142.65, 0.0, None, -360.0, 360.0), r(0.0, -181.65, 90.0, None, -85.0, 265.0),
    /// #      r(510.0, 0.0, 0.0, Some(0.0), -175.0, 175.0), r(400.0, 27.65, 0.0, Some(0.0), -85.0, 265.0),
    /// #      r(0.0, 115.0, 90.0, None, -360.0, 360.0), r(0.0, 103.5, -90.0, None, -360.0, 360.0)],
    /// #     calib::Pose6::translation(0.0, 0.0, 15.0));
    /// use calib::robust::Loss;
    ///
    /// let nominal = MdhChain::<6, 32>::new(model)?; // the ZU18 of the paper's Table 2
    /// let truth = preset_errors(&nominal, &ErrorSizes::default(), 1);
    /// let mut sim = Simulator::new(nominal.clone(), &truth, 2, 0.02)?; // 0.02 mm noise
    /// let mut train = [Sample::new(calib::JointVector::zeros(), nalgebra::Vector3::zeros()); 60];
    /// sim.fill(&mut train);
    /// train[7].position.x += 5.0; // a wrong reflector
    /// let opts = IterOptions { loss: Loss::HUBER, ..IterOptions::default() };
    /// let id = adaptive_ridge(&nominal, &train, &ParamSet::All, &opts, &RidgeOptions::default())?;
    /// let cal = id.calibrated(&nominal)?;
    /// let found: Vec<_> = id.outliers(&cal, &train, 5.0).collect();
    /// assert_eq!(found.len(), 1);
    /// assert_eq!(found[0].index, 7);
    /// assert!(found[0].weight < 0.05);
    /// # Ok::<(), calib::Error>(())
    /// ```
    pub fn outliers<'a, K, const N: usize>(
        &self,
        calibrated: &'a K,
        samples: &'a [Sample<N>],
        threshold: f64,
    ) -> impl Iterator<Item = Outlier> + 'a
    where
        K: Kinematics<N, P>,
    {
        let (loss, sigma) = (self.loss, self.scale);
        samples.iter().enumerate().filter_map(move |(index, s)| {
            let e2 = s.error(calibrated).norm_squared();
            let u = robust::sigmas(s.weight, e2, sigma);
            (u > threshold).then(|| Outlier {
                index,
                residual_mm: crate::float::sqrt(e2),
                sigmas: u,
                weight: loss.weight(u),
            })
        })
    }

    /// A copy of `robot` moved to the identified parameters.
    pub fn calibrated<K: Kinematics<N, P> + Clone, const N: usize>(
        &self,
        robot: &K,
    ) -> Result<K, Error> {
        let mut out = robot.clone();
        out.set_params(&self.params)?;
        Ok(out)
    }
}

impl<const P: usize> fmt::Display for Identification<P> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self.method {
            Method::LeastSquares => "least squares",
            Method::AdaptiveRidge => "adaptive ridge",
        };
        let estimated = self.estimated.iter().filter(|&&b| b).count();
        writeln!(
            f,
            "{name}: {estimated} of {} parameters estimated, {} poses, {} iterations{}, rank {}",
            self.param_count,
            self.poses,
            self.iterations,
            if self.stalled { " (stalled)" } else { "" },
            self.rank
        )?;
        writeln!(
            f,
            "training RMS {:.3e} mm -> {:.3e} mm, sigma {:.3e} mm, dof {:.2}",
            self.initial_rms, self.rms, self.sigma, self.dof
        )?;
        match self.loss {
            Loss::None => {}
            Loss::Huber(c) | Loss::Cauchy(c) => writeln!(
                f,
                "loss {} (c = {c} robust sigmas), robust sigma {:.3e} mm",
                self.loss.name(),
                self.scale
            )?,
        }
        writeln!(
            f,
            " iter    RMS [mm]    step [mm]      lambda   CV RMS [mm]   damping"
        )?;
        for (i, r) in self.history().iter().enumerate() {
            writeln!(
                f,
                "{:>5} {:>11.3e} {:>12.3e} {:>11.1e} {:>13.3e} {:>9.1e}{}",
                i,
                r.rms,
                r.step,
                r.lambda,
                r.cv_rms,
                r.damping,
                if r.accelerated { " (accelerated)" } else { "" }
            )?;
        }
        writeln!(
            f,
            "{:>9} {:>4} {:>14} {:>14} {:>13} {:>12}",
            "param", "unit", "nominal", "identified", "deviation", "std error"
        )?;
        for p in self.parameters() {
            let u = |v: f64| p.id.to_display_unit(v);
            if p.estimated {
                write!(
                    f,
                    "{:>9} {:>4} {:>14.6} {:>14.6} {:>13.6} ",
                    p.id,
                    p.id.display_unit(),
                    u(p.nominal),
                    u(p.value),
                    u(p.deviation),
                )?;
                if p.redundant {
                    writeln!(f, "{:>12}", "redundant")?;
                } else if p.undetermined {
                    writeln!(f, "{:>12}", "undetermined")?;
                } else {
                    writeln!(f, "{:>12.2e}", u(p.std_error))?;
                }
            } else {
                writeln!(
                    f,
                    "{:>9} {:>4} {:>14.6} {:>14} {:>13} {:>12}",
                    p.id,
                    p.id.display_unit(),
                    u(p.nominal),
                    "fixed",
                    "-",
                    "-"
                )?;
            }
        }
        let list = |mask: &[bool; P]| crate::guard::ParamList::of(&self.layout, mask);
        if self.redundant.contains(&true) {
            write!(
                f,
                "\nredundant: {} cannot be determined one by one from positions (only combinations of \
                 them are, or they have no effect): their values are shares of a combination, not \
                 identified values",
                list(&self.redundant)
            )?;
        }
        if self.undetermined.contains(&true) {
            write!(
                f,
                "\nundetermined: these poses do not determine {}; kept at the prior (nominal)",
                list(&self.undetermined)
            )?;
        }
        Ok(())
    }
}

/// Least-squares identification (Gauss-Newton) of the parameters in `set`.
///
/// The rank of `set` is checked once at the nominal model ([`RANK_TOL`]); a rank-deficient set
/// fails with [`Error::RankDeficient`] (estimate an identifiable set from the redundancy
/// analysis, or use [`adaptive_ridge`]). Needs at least `ceil(count / 3)` poses, and a `set`
/// of at least one parameter ([`Error::InvalidOption`] otherwise, as in [`adaptive_ridge`]).
/// Implausible data and results are refused by the guard rails of [`IterOptions::guards`]
/// ([`crate::guard`]). See the [module docs](self) for the loop and the memory used.
pub fn least_squares<K, const N: usize, const P: usize>(
    robot: &K,
    samples: &[Sample<N>],
    set: &ParamSet<P>,
    opts: &IterOptions,
) -> Result<Identification<P>, Error>
where
    K: Kinematics<N, P> + Clone,
{
    let prepared = prepare(robot, samples, set, opts, None)?;
    // The workspace is made after the guards' analysis, whose stack is then released.
    with_workspace::<K, N, P, 1>(robot, samples, opts, None, prepared)
}

/// [`run`] over a workspace for `F` folds made on this frame, after [`prepare`] returned.
#[inline(never)]
fn with_workspace<K, const N: usize, const P: usize, const F: usize>(
    robot: &K,
    samples: &[Sample<N>],
    opts: &IterOptions,
    ridge: Option<&RidgeOptions>,
    prepared: Prepared<P>,
) -> Result<Identification<P>, Error>
where
    K: Kinematics<N, P> + Clone,
{
    let mut ws = IdentifyWorkspace::<P, F>::new();
    run(
        robot,
        samples,
        opts,
        ridge,
        prepared,
        (&mut ws.acc, &mut ws.qr),
    )
}

/// [`least_squares`] over a caller's [`IdentifyWorkspace`] (any `F >= 1`), with the same
/// results.
pub fn least_squares_in<K, const N: usize, const P: usize, const F: usize>(
    workspace: &mut IdentifyWorkspace<P, F>,
    robot: &K,
    samples: &[Sample<N>],
    set: &ParamSet<P>,
    opts: &IterOptions,
) -> Result<Identification<P>, Error>
where
    K: Kinematics<N, P> + Clone,
{
    if F == 0 {
        return Err(Error::InvalidOption {
            option: "workspace folds F (>= 1)",
            value: 0.0,
        });
    }
    let prepared = prepare(robot, samples, set, opts, None)?;
    let ws = workspace;
    run(
        robot,
        samples,
        opts,
        None,
        prepared,
        (&mut ws.acc, &mut ws.qr),
    )
}

/// Adaptive-ridge identification (Gauss-Newton, `lambda` chosen by k-fold cross-validation at
/// every iteration) of the parameters in `set`, usually [`ParamSet::All`].
///
/// Works on rank-deficient sets: directions that the data do not determine stay at the nominal
/// model. Needs at least `ridge.folds` poses and a `set` of at least one parameter
/// ([`Error::InvalidOption`] otherwise). The guard rails of [`IterOptions::guards`]
/// ([`crate::guard`]) refuse implausible data and results, and poses that cannot determine the
/// identifiable parameters; [`Identification::redundant`] marks what positions cannot determine
/// one by one. See the [module docs](self).
///
/// ```
/// use calib::sim::{preset_errors, ErrorSizes, Simulator};
/// use calib::{adaptive_ridge, IterOptions, Kinematics, MdhChain, ParamSet, RidgeOptions, Sample};
/// # let r = |a, d, alpha, beta, lo, hi| calib::MdhJoint::revolute_deg(a, d, alpha, 0.0, beta, [lo, hi]);
/// # let model = calib::MdhModel::new(
/// #     [r(0.0, 142.65, 0.0, None, -360.0, 360.0), r(0.0, -181.65, 90.0, None, -85.0, 265.0),
/// #      r(510.0, 0.0, 0.0, Some(0.0), -175.0, 175.0), r(400.0, 27.65, 0.0, Some(0.0), -85.0, 265.0),
/// #      r(0.0, 115.0, 90.0, None, -360.0, 360.0), r(0.0, 103.5, -90.0, None, -360.0, 360.0)],
/// #     calib::Pose6::translation(0.0, 0.0, 15.0));
/// let nominal = MdhChain::<6, 32>::new(model)?; // the ZU18 of the paper's Table 2
/// let truth_x = preset_errors(&nominal, &ErrorSizes::default(), 1);
/// let mut sim = Simulator::new(nominal.clone(), &truth_x, 2, 0.0)?;
/// let mut train = [Sample::new(calib::JointVector::zeros(), nalgebra::Vector3::zeros()); 40];
/// sim.fill(&mut train);
/// let id = adaptive_ridge(&nominal, &train, &ParamSet::All, &IterOptions::default(),
///                         &RidgeOptions::default())?;
/// assert!(id.rms < 1e-6); // mm, noise-free training data
/// assert!(id.initial_rms > 0.5);
/// # Ok::<(), calib::Error>(())
/// ```
pub fn adaptive_ridge<K, const N: usize, const P: usize>(
    robot: &K,
    samples: &[Sample<N>],
    set: &ParamSet<P>,
    opts: &IterOptions,
    ridge: &RidgeOptions,
) -> Result<Identification<P>, Error>
where
    K: Kinematics<N, P> + Clone,
{
    let prepared = prepare(robot, samples, set, opts, Some(ridge))?;
    // The scratch for the folds asked for: 5 or fewer (the default), or up to MAX_FOLDS.
    if ridge.folds <= 5 {
        with_workspace::<K, N, P, 5>(robot, samples, opts, Some(ridge), prepared)
    } else {
        with_workspace::<K, N, P, MAX_FOLDS>(robot, samples, opts, Some(ridge), prepared)
    }
}

/// [`adaptive_ridge`] over a caller's [`IdentifyWorkspace`], with the same results. Fails with
/// [`Error::InvalidOption`] when `ridge.folds` exceeds the workspace's `F`.
pub fn adaptive_ridge_in<K, const N: usize, const P: usize, const F: usize>(
    workspace: &mut IdentifyWorkspace<P, F>,
    robot: &K,
    samples: &[Sample<N>],
    set: &ParamSet<P>,
    opts: &IterOptions,
    ridge: &RidgeOptions,
) -> Result<Identification<P>, Error>
where
    K: Kinematics<N, P> + Clone,
{
    let prepared = prepare(robot, samples, set, opts, Some(ridge))?;
    if ridge.folds > F {
        return Err(Error::InvalidOption {
            option: "folds (at most the workspace's F)",
            value: ridge.folds as f64,
        });
    }
    let ws = workspace;
    run(
        robot,
        samples,
        opts,
        Some(ridge),
        prepared,
        (&mut ws.acc, &mut ws.qr),
    )
}

/// Accumulates the scaled, compacted normal equations of every pose into its fold, on the
/// first `live` of the `m` estimated columns, with the weights of `wt`. Returns whether the
/// Jacobian entries of the other columns (`live..m`, exactly zero at the nominal model) were
/// all exactly zero, and the objective `sum sigma^2 2 rho(u)` of `wt` (`sum w |e|^2` without a
/// loss).
#[allow(clippy::too_many_arguments)]
fn accumulate<K, const N: usize, const P: usize>(
    chain: &K,
    samples: &[Sample<N>],
    wt: &Weighting,
    idx: &[usize; P],
    (live, m): (usize, usize),
    scale: &[f64; P],
    folds: Option<&FoldAssignment>,
    acc: &mut [NormalEquations<P>],
    qr: &mut [QrAccumulator<P>],
) -> (bool, f64)
where
    K: Kinematics<N, P>,
{
    let mut objective = 0.0;
    for a in acc.iter_mut() {
        a.clear(live);
    }
    for q in qr.iter_mut() {
        q.clear(live);
    }
    let mut tail_zero = true;
    let mut jc = [[0.0; P]; 3];
    let mut jac = PoseJacobian::<P>::zeros();
    let mut inv_scale = [0.0; P];
    for (v, &sc) in inv_scale[..m].iter_mut().zip(&scale[..m]) {
        *v = 1.0 / sc;
    }
    // Folds are by pose: consecutive samples with the same joint values are one pose.
    let mut poses = measure::PoseIndex::default();
    for (i, s) in samples.iter().enumerate() {
        let pose = poses.of(samples, i);
        let (e, rows) = measure::rows(chain, s, &mut jac);
        let f = folds.map_or(0, |fa| fa.fold_of(pose));
        let e2 = Vector3::new(e[0], e[1], e[2]).norm_squared()
            + Vector3::new(e[3], e[4], e[5]).norm_squared();
        let w = wt.weight(s.weight, e2);
        objective += wt.objective(s.weight, e2);
        for block in (0..rows).step_by(3) {
            for (k, (&c, &inv)) in idx[..live].iter().zip(&inv_scale[..live]).enumerate() {
                jc[0][k] = jac[(block, c)] * inv;
                jc[1][k] = jac[(block + 1, c)] * inv;
                jc[2][k] = jac[(block + 2, c)] * inv;
            }
            for &c in &idx[live..m] {
                tail_zero &= jac[(block, c)] == 0.0
                    && jac[(block + 1, c)] == 0.0
                    && jac[(block + 2, c)] == 0.0;
            }
            let eb = [e[block], e[block + 1], e[block + 2]];
            if block == 0 {
                acc[f].add_pose(&jc, &eb, w);
            } else {
                acc[f].add_rows(&jc, &eb, w);
            }
            if let Some(q) = qr.get_mut(f) {
                q.add_pose(&jc, &eb, w);
            }
        }
    }
    for a in acc.iter_mut() {
        a.symmetrize();
    }
    (tail_zero, objective)
}

/// What [`prepare`] checked and found, for [`run`].
struct Prepared<const P: usize> {
    folds: Option<FoldAssignment>,
    mask: [bool; P],
    determinacy: Determinacy<P>,
}

/// The checks of the inputs and the guard rails before fitting. Not inlined, and called before
/// [`run`]: the guards' analysis (about `5 P^2` doubles of stack) is released before the loop's
/// state is allocated, so it does not add to the peak.
#[inline(never)]
fn prepare<K, const N: usize, const P: usize>(
    robot: &K,
    samples: &[Sample<N>],
    set: &ParamSet<P>,
    opts: &IterOptions,
    ridge: Option<&RidgeOptions>,
) -> Result<Prepared<P>, Error>
where
    K: Kinematics<N, P>,
{
    opts.validate()?;
    if let Some(index) = samples.iter().position(|s| !s.is_valid()) {
        return Err(samples[index].invalid(index));
    }
    let folds = match ridge {
        Some(r) => {
            r.lambdas.validate()?;
            Some(FoldAssignment::new(
                measure::pose_count(samples),
                r.folds,
                r.seed,
            )?)
        }
        None => None,
    };
    let mut mask = set.mask();
    // A run-time robot's unused slots are never estimated.
    for m in mask.iter_mut().skip(robot.param_count()) {
        *m = false;
    }
    let wanted = mask.iter().filter(|&&b| b).count();
    if wanted == 0 {
        // Nothing to estimate: the result would be the nominal model, silently.
        return Err(Error::InvalidOption {
            option: "parameter set (at least 1 parameter)",
            value: 0.0,
        });
    }
    // Equations: three per position, six per full pose; counted in poses of three rows.
    let rows = measure::row_count(samples);
    let need = wanted.div_ceil(3).max(1);
    if folds.is_none() && rows.div_ceil(3) < need {
        return Err(Error::TooFewSamples {
            got: rows.div_ceil(3),
            need,
        });
    }
    if samples.is_empty() {
        return Err(Error::TooFewSamples { got: 0, need: 1 });
    }
    guard::check_initial(robot, samples, &opts.guards)?;
    let shape = measure::Shape::of(samples);
    let determinacy = guard::determinacy(robot, rows, &shape, &mask, &opts.guards)?;
    Ok(Prepared {
        folds,
        mask,
        determinacy,
    })
}

/// The scratch of an identification that grows with the number of cross-validation folds: per
/// fold one `NormalEquations` and one `QrAccumulator` (`16 P^2` bytes and a little more),
/// for at most `F` folds ([`MAX_FOLDS`] by default; least squares uses one).
///
/// [`least_squares`] and [`adaptive_ridge`] make one on their stack, sized for the folds asked
/// for (5 or fewer, else [`MAX_FOLDS`]); [`least_squares_in`] and [`adaptive_ridge_in`] take
/// yours, for example a `static` of an embedded controller:
///
/// ```
/// use calib::identify::IdentifyWorkspace;
/// static mut WS: IdentifyWorkspace<32, 5> = IdentifyWorkspace::new(); // the ZU18, 5 folds
/// assert!(IdentifyWorkspace::<32, 5>::BYTES < 90_000);
/// ```
///
/// Everything else the loop needs (about `13 P^2` doubles at its deepest point, see the
/// [module docs](self)) stays on the stack of the call.
#[derive(Clone, Debug)]
pub struct IdentifyWorkspace<const P: usize, const F: usize = MAX_FOLDS> {
    acc: [NormalEquations<P>; F],
    qr: [QrAccumulator<P>; F],
}

impl<const P: usize, const F: usize> IdentifyWorkspace<P, F> {
    /// Size in bytes.
    pub const BYTES: usize = core::mem::size_of::<Self>();

    /// An empty workspace (usable in a `static`).
    pub const fn new() -> Self {
        IdentifyWorkspace {
            acc: [NormalEquations::zeros(0); F],
            qr: [QrAccumulator::zeros(0); F],
        }
    }
}

impl<const P: usize, const F: usize> Default for IdentifyWorkspace<P, F> {
    fn default() -> Self {
        Self::new()
    }
}

/// What one linearisation gave: the training RMS at the estimate and the objective the step
/// control compares (the robust one under a loss).
#[derive(Clone, Copy, Debug)]
struct Linearised {
    rms: f64,
    objective: f64,
}

/// A step that decreased the objective: the new estimate, the squared prediction change, the
/// damping it needed and whether it carried the acceleration.
#[derive(Clone, Copy, Debug)]
struct Step<const P: usize> {
    x: ParamVector<P>,
    predicted: f64,
    mu: f64,
    accelerated: bool,
}

/// The Gauss-Newton loop of both methods (module docs), as its phases: [`new`](Self::new)
/// (column order and scales at the nominal model), [`decide_rank`](Self::decide_rank),
/// [`linearise`](Self::linearise), [`converged`](Self::converged),
/// [`choose_lambda`](Self::choose_lambda), [`step`](Self::step) and
/// [`statistics`](Self::statistics). [`run`] strings them together.
#[derive(Clone)]
struct GaussNewton<'a, K, const N: usize, const P: usize> {
    samples: &'a [Sample<N>],
    opts: &'a IterOptions,
    ridge: Option<&'a RidgeOptions>,
    folds: Option<FoldAssignment>,
    n_folds: usize,
    determinacy: Determinacy<P>,
    method: Method,
    layout: [ParamId; P],
    nominal: ParamVector<P>,
    /// The robot at the current estimate (or at a trial one inside [`step`](Self::step)).
    chain: K,
    /// The robot at `x + h v`, for the geodesic acceleration.
    probe: K,
    /// Compact index of the estimated parameters (`m` of them; the first `live` are solved for).
    idx: [usize; P],
    m: usize,
    live: usize,
    /// Column scales at the nominal model, and which columns were zero there.
    scale: [f64; P],
    zero: [bool; P],
    undetermined: [bool; P],
    x: ParamVector<P>,
    history: [IterRecord; MAX_ITER],
    iterations: usize,
    initial_rms: f64,
    prev_rms: f64,
    last_step: f64,
    /// The step before the last one, when both were undamped and neither was the first (NaN
    /// otherwise).
    prev_step: f64,
    last_mu: f64,
    stalled: bool,
    cv: CvCurve,
    lambda: f64,
    /// The equations of all folds at the last linearisation.
    total: NormalEquations<P>,
}

impl<'a, K, const N: usize, const P: usize> GaussNewton<'a, K, N, P>
where
    K: Kinematics<N, P> + Clone,
{
    /// Preparation: the estimated columns, in the order the solvers use, and their scales at
    /// the nominal model (from one accumulation into `acc[0]`).
    #[inline(never)]
    fn new(
        robot: &K,
        samples: &'a [Sample<N>],
        opts: &'a IterOptions,
        ridge: Option<&'a RidgeOptions>,
        prepared: Prepared<P>,
        acc: &mut [NormalEquations<P>],
    ) -> Self {
        let Prepared {
            folds,
            mask,
            determinacy,
        } = prepared;
        let nominal = robot.params();
        let layout = *robot.layout();
        let chain = robot.clone();

        // Compact index of the estimated parameters; column scales at the nominal model.
        let mut idx = [0usize; P];
        let mut m = 0;
        for (k, _) in mask.iter().enumerate().filter(|(_, &b)| b) {
            idx[m] = k;
            m += 1;
        }
        let mut scale = [1.0; P];
        accumulate(
            &chain,
            samples,
            &Weighting::PLAIN,
            &idx,
            (m, m),
            &scale,
            None,
            &mut acc[..1],
            &mut [],
        );
        // Columns that are exactly zero on every pose at the nominal model (tool rotations
        // under position measurements) go last, and the solvers work on the `live` columns
        // before them while they stay exactly zero (checked on every accumulation): the
        // solution leaves them at the prior anyway, and they would only cost time (`(29/32)^3`
        // on the ZU18). Where a column is already in place (the ZU18's tool rotations end the
        // layout) nothing is reordered.
        let mut order = [0usize; P];
        let (mut count, mut live) = (0, 0);
        for nonzero in [true, false] {
            for k in 0..m {
                if (acc[0].gram[k][k] != 0.0) == nonzero {
                    order[count] = k;
                    count += 1;
                }
            }
            if nonzero {
                live = count;
            }
        }
        if order[..m].iter().enumerate().any(|(k, &o)| k != o) {
            let (old_idx, old) = (idx, acc[0]);
            for a in 0..m {
                idx[a] = old_idx[order[a]];
                for b in 0..m {
                    acc[0].gram[a][b] = old.gram[order[a]][order[b]];
                }
            }
        }
        let mut s_max: f64 = 0.0;
        for k in 0..m {
            scale[k] = crate::float::sqrt(acc[0].gram[k][k].max(0.0));
            s_max = s_max.max(scale[k]);
        }
        // Columns that vanish at the nominal model (tool rotations; theta6 with the tool point
        // on axis 6): rounding-level entries, treated as exactly zero there. They keep a
        // typical scale (the RMS scale of the non-zero columns of the same unit) for the later
        // iterations.
        let mut zero = [false; P];
        let (mut typ, mut cnt) = ([0.0f64; 3], [0usize; 3]);
        // Unit classes: lengths, angles, compliance terms.
        let unit = |k: usize| {
            let kind = layout[idx[k]].kind;
            if kind.is_compliance() {
                2
            } else {
                usize::from(kind.is_angle())
            }
        };
        for k in 0..m {
            zero[k] = !(scale[k] > ZERO_COLUMN_TOL * s_max);
            if !zero[k] {
                let u = unit(k);
                typ[u] += scale[k] * scale[k];
                cnt[u] += 1;
            }
        }
        for k in 0..m {
            if zero[k] {
                let u = unit(k);
                scale[k] = if cnt[u] > 0 {
                    crate::float::sqrt(typ[u] / cnt[u] as f64)
                } else {
                    1.0
                };
            }
        }
        let method = if folds.is_some() {
            Method::AdaptiveRidge
        } else {
            Method::LeastSquares
        };
        GaussNewton {
            samples,
            opts,
            ridge,
            folds,
            n_folds: folds.map_or(1, |f| f.folds()),
            determinacy,
            method,
            layout,
            nominal,
            probe: robot.clone(),
            chain,
            idx,
            m,
            live,
            scale,
            zero,
            undetermined: [false; P],
            x: nominal,
            history: [IterRecord::ZERO; MAX_ITER],
            iterations: 0,
            initial_rms: 0.0,
            prev_rms: f64::NAN,
            last_step: f64::INFINITY,
            prev_step: f64::NAN,
            last_mu: 0.0,
            stalled: false,
            cv: CvCurve::EMPTY,
            lambda: 0.0,
            total: NormalEquations::zeros(0),
        }
    }

    /// Rank decision, once, at the nominal model, from the normal equations
    /// [`new`](Self::new) left in `nominal`: least squares needs the estimated set at full rank
    /// ([`RANK_TOL`]), and the guards compare it with the rank over the workspace (the
    /// parameters these poses cannot determine, [`guard::undetermined`]).
    #[inline(never)]
    fn decide_rank(&mut self, nominal: &NormalEquations<P>) -> Result<(), Error> {
        let (m, scale, zero) = (self.m, &self.scale, &self.zero);
        if self.method == Method::LeastSquares || self.opts.guards.analyse {
            let mut g = nominal.gram;
            for a in 0..m {
                for b in 0..m {
                    g[a][b] = if zero[a] || zero[b] {
                        0.0
                    } else {
                        g[a][b] / (scale[a] * scale[b])
                    };
                }
            }
            let eig = SymEigen::new(&g, m)?;
            self.undetermined = guard::undetermined(
                &self.determinacy,
                &eig,
                (&self.idx, m),
                &self.layout,
                &self.opts.guards,
            )?;
            let tol = RANK_TOL * eig.max_value();
            let rank = eig.values[..m].iter().filter(|&&w| w > tol).count();
            if self.method == Method::LeastSquares && rank < m {
                return Err(Error::RankDeficient { rank, expected: m });
            }
        }
        Ok(())
    }

    /// Linearisation at the current estimate: the loss's weights (IRLS), the per-fold normal
    /// equations and factors, their total, and the divergence check.
    #[inline(never)]
    fn linearise(
        &mut self,
        acc: &mut [NormalEquations<P>],
        qr: &mut [QrAccumulator<P>],
    ) -> Result<(Linearised, Weighting), Error> {
        let n = self.n_folds;
        // IRLS: the loss's weights at this estimate, from the robust scale of its residuals.
        let wt = Weighting::at(self.opts.loss, &self.chain, self.samples);
        let mut accumulated = false;
        let mut objective = 0.0;
        while !accumulated {
            (accumulated, objective) = accumulate(
                &self.chain,
                self.samples,
                &wt,
                &self.idx,
                (self.live, self.m),
                &self.scale,
                self.folds.as_ref(),
                &mut acc[..n],
                if self.method == Method::AdaptiveRidge {
                    &mut qr[..n]
                } else {
                    &mut []
                },
            );
            // A column that was exactly zero at the nominal model no longer is: solve on all
            // columns from here on.
            if !accumulated {
                self.live = self.m;
            }
        }
        self.total = acc[0];
        for a in &acc[1..n] {
            self.total.add_scaled(a, 1.0);
        }
        let rms = crate::float::sqrt(self.total.ee / self.total.weight);
        if self.iterations == 0 {
            self.initial_rms = rms;
        }
        if !rms.is_finite() || rms > self.opts.divergence * self.initial_rms.max(1e-9) {
            return Err(Error::Diverged {
                iteration: self.iterations,
                residual: rms,
                initial: self.initial_rms,
            });
        }
        Ok((Linearised { rms, objective }, wt))
    }

    /// The stopping rules of the module docs at training RMS `rms`: `Ok(true)` when the loop
    /// ends (converged, or [`stalled`](Identification::stalled), which it records), an error at
    /// the iteration limit.
    fn converged(&mut self, rms: f64) -> Result<bool, Error> {
        let (opts, last_step, last_mu) = (self.opts, self.last_step, self.last_mu);
        let change = libm::fabs(self.prev_rms - rms);
        // The relative rule only for an undamped step: a heavily damped step is small without
        // being near the fixed point.
        let rel = if last_mu == 0.0 {
            opts.step_rel * rms
        } else {
            0.0
        };
        let step_limit = opts.step_tol.max(rel);
        // Two undamped steps that shrink by `rho = last / previous` converge linearly (or
        // faster): the steps still to come move the predictions by about
        // `last * rho / (1 - rho)`, which the relative rule may judge in place of the last step.
        let ahead = if last_mu == 0.0 && last_step < self.prev_step {
            let rho = last_step / self.prev_step;
            last_step * rho / (1.0 - rho)
        } else {
            f64::INFINITY
        };
        let converged = self.iterations > 0
            && (last_step <= step_limit || ahead <= rel || change <= opts.residual_tol * rms);
        if self.iterations > 0 && !converged && last_mu > 0.0 && change <= STALL_TOL * rms {
            self.stalled = true;
        }
        if converged || self.stalled {
            return Ok(true);
        }
        if self.iterations == opts.max_iter {
            return Err(Error::NotConverged {
                iterations: self.iterations,
                step: last_step,
                residual: rms,
            });
        }
        Ok(false)
    }

    /// `xi = D (x - x_nominal)` at the current estimate (zero for least squares).
    fn prior(&self) -> [f64; P] {
        scaled_deviation(
            &self.x,
            &self.nominal,
            &self.idx,
            &self.scale,
            self.m,
            self.method,
        )
    }

    /// Lambda choice (ridge only): the CV curve of this linearisation, its low end re-validated
    /// from the fold factors below [`PRECISE_BELOW`], and the hysteresis of the module docs.
    /// Returns the merged factor of all folds when the re-validation made one.
    #[inline(never)]
    fn choose_lambda(
        &mut self,
        acc: &[NormalEquations<P>],
        qr: &[QrAccumulator<P>],
        prior: &[f64; P],
    ) -> Result<Option<QrAccumulator<P>>, Error> {
        let Some(r) = self.ridge else {
            return Ok(None);
        };
        let n = self.n_folds;
        let total = &self.total;
        let mut merged = None;
        let mut cv = cross_validate(&acc[..n], &qr[..n], total, prior, &r.lambdas, r.rule)?;
        // Below the Gram matrix's resolution the curve above is blind to the weakest
        // directions: re-validate the low end from the triangular factors.
        let trace: f64 = (0..self.m).map(|k| total.gram[k][k]).sum();
        // The Gram-based choice, where the re-validated values (every PRECISE_STRIDE-th below
        // it) start.
        let mut precise_top = None;
        // The previous lambda's place on this curve, for the hysteresis (module docs).
        let previous = (self.iterations > 0 && r.rule == CvRule::Min)
            .then(|| (0..cv.len).find(|&k| cv.lambdas[k] == self.lambda))
            .flatten();
        // A previous lambda that Gram-based values resolve stays against a Gram-based choice
        // below the threshold: without this, the two can alternate, the low one re-validated,
        // the high one not (seen with a Cauchy loss on the UR10, whose weights move with the
        // estimate).
        if cv.lambda() <= PRECISE_BELOW * trace {
            hold_previous(&mut cv, previous, |cv, k| {
                cv.lambdas[k] > PRECISE_BELOW * trace
            });
        }
        if cv.lambda() <= PRECISE_BELOW * trace {
            let top = cv.best;
            let mut picks = [0usize; MAX_LAMBDAS];
            let mut count = 0;
            let mut k = cv.best as isize;
            while k >= 0 {
                picks[count] = k as usize;
                count += 1;
                k -= PRECISE_STRIDE as isize;
            }
            picks[..count].reverse();
            merged =
                cross_validate_precise(&qr[..n], prior, total.weight, &mut cv, &picks[..count]);
            if merged.is_some() {
                precise_top = Some(top);
            }
        }
        // The previous lambda stays while it is as good as the best within LAMBDA_HOLD
        // (compared on the same curve: both Gram-based, or both re-validated). Gram-based
        // values below the re-validation threshold are distorted (see PRECISE_BELOW): never
        // compared.
        hold_previous(&mut cv, previous, |cv, k| match precise_top {
            None => cv.lambdas[k] > PRECISE_BELOW * trace,
            Some(top) => k <= top && (top - k) % PRECISE_STRIDE == 0,
        });
        self.lambda = cv.lambda();
        self.cv = cv;
        Ok(merged)
    }

    /// The step of this linearisation under the step control of the module docs: the plain
    /// Gauss-Newton (or ridge) step, else the accelerated one, undamped then damped. `None`
    /// when no step decreases the objective (the loop then stops; [`stalled`] is set unless the
    /// plain step was at rounding level). `chain` is back at the current estimate on return.
    ///
    /// [`stalled`]: Identification::stalled
    #[inline(never)]
    fn step(
        &mut self,
        qr: &[QrAccumulator<P>],
        merged: Option<QrAccumulator<P>>,
        prior: &[f64; P],
        lin: Linearised,
        wt: &Weighting,
    ) -> Result<Option<Step<P>>, Error> {
        let (m, live, lambda, method) = (self.m, self.live, self.lambda, self.method);
        let (samples, total) = (self.samples, &self.total);
        // Solvers of this linearisation. Least squares: eigen-decomposition of the Gram
        // matrix (full rank, checked at nominal). Ridge: the triangular factor, which resolves
        // directions that the Gram matrix has lost to rounding (see `solve::QrAccumulator`).
        let eig = if method == Method::LeastSquares {
            let eig = SymEigen::new(&total.gram, m)?;
            if m > 0 && !(eig.values[0] > 0.0) {
                return Err(Error::SingularNormalEquations {
                    iteration: self.iterations,
                });
            }
            Some(eig)
        } else {
            None
        };
        // (Least squares has one fold, whose factor is not used.)
        let all = merged.unwrap_or_else(|| QrAccumulator::merged(&qr[..self.n_folds]));
        let solve = |mu: f64| -> ([f64; P], f64) {
            match &eig {
                Some(eig) => {
                    // Least squares has no prior: `lambda = mu` damps the increment.
                    let rs = RidgeSolve::new(eig, &total.rhs, prior, 0.0);
                    let c = rs.coefficients(mu);
                    (eig.combine(&c), rs.predicted_change_sq(&c))
                }
                None => {
                    let u = all.ridge_solve_damped(prior, lambda, mu);
                    (u, all.predicted_change_sq(&u))
                }
            }
        };
        // Step control: the regularised objective `sum w |e|^2 + lambda |xi|^2` must not grow.
        // A plain step that makes it grow (the linearisation failed along a weak direction) is
        // retried with the geodesic acceleration correction, first undamped, then with
        // Levenberg-Marquardt damping `mu |u|^2` of the increment, increased tenfold. `mu` is 0
        // whenever the plain step is accepted, so the fixed point is the undamped one.
        let objective =
            |ee: f64, xi: &[f64; P]| ee + lambda * xi[..m].iter().map(|v| v * v).sum::<f64>();
        let f_old = match self.opts.loss {
            Loss::None => objective(total.ee, prior),
            _ => objective(lin.objective, prior),
        };
        let trace: f64 = (0..m).map(|k| total.gram[k][k]).sum();
        // `|J_s u|^2`, and `(J_s^T W J_s + shift I)^-1 g`, on this linearisation.
        let predicted = |u: &[f64; P]| match &eig {
            Some(_) => quadratic_form(&total.gram, u, m),
            None => all.predicted_change_sq(u),
        };
        let shifted_solve = |g: &[f64; P], shift: f64| match &eig {
            Some(eig) => RidgeSolve::new(eig, g, &[0.0; P], 0.0).solve(shift),
            None => all.shifted_normal_solve(g, shift),
        };
        let (x, idx, scale) = (self.x, self.idx, self.scale);
        let mut probe_x = self.nominal;
        let mut mu = 0.0;
        let mut accelerate = false;
        let mut accepted = None;
        let mut attempts = 0;
        let mut plain = ([0.0; P], 0.0);
        while attempts <= MAX_DAMPING + 1 {
            attempts += 1;
            let (v, pred_v) = if attempts == 2 { plain } else { solve(mu) };
            if attempts == 1 {
                plain = (v, pred_v);
            }
            let mut u = v;
            if accelerate {
                for k in 0..m {
                    probe_x[idx[k]] = x[idx[k]] + ACCEL_H * v[k] / scale[k];
                }
                self.chain.set_params(&x)?;
                self.probe.set_params(&probe_x)?;
                let g = curvature_rhs(
                    &self.chain,
                    &self.probe,
                    samples,
                    wt,
                    &idx,
                    live,
                    &scale,
                    &v,
                );
                let a = shifted_solve(&g, lambda + mu);
                let norm = |w: &[f64; P]| crate::float::sqrt(dot(&w[..m], &w[..m]));
                if 2.0 * norm(&a) <= ACCEL_RATIO * norm(&v) {
                    for k in 0..m {
                        u[k] -= 0.5 * a[k];
                    }
                } else {
                    // The path bends too much over this step: damp it (no evaluation).
                    mu = next_damping(mu, trace, m);
                    continue;
                }
            }
            let mut x_new = x;
            let mut xi_new = *prior;
            for k in 0..m {
                x_new[idx[k]] += u[k] / scale[k];
                xi_new[k] += u[k];
            }
            self.chain.set_params(&x_new)?;
            let ee: f64 = samples
                .iter()
                .map(|s| wt.objective(s.weight, s.error(&self.chain).norm_squared()))
                .sum();
            let xi_term = if method == Method::AdaptiveRidge {
                xi_new
            } else {
                [0.0; P]
            };
            let f_new = objective(ee, &xi_term);
            if f_new.is_finite() && f_new <= f_old * (1.0 + 1e-12) {
                let pred = if accelerate { predicted(&u) } else { pred_v };
                accepted = Some(Step {
                    x: x_new,
                    predicted: pred,
                    mu,
                    accelerated: accelerate,
                });
                break;
            }
            if accelerate {
                mu = next_damping(mu, trace, m);
            } else {
                accelerate = true;
            }
        }
        if accepted.is_none() {
            // No step decreases the objective: a minimum within what the linear model can
            // find. Stop at the current estimate.
            self.chain.set_params(&x)?;
            // At rounding level (a tiny plain step that cannot decrease the objective) this is
            // convergence, otherwise a stall.
            self.stalled = !(crate::float::sqrt(plain.1 / total.weight)
                <= self.opts.step_tol.max(1e-8 * lin.rms));
        }
        Ok(accepted)
    }

    /// Records an accepted step taken from the estimate whose training RMS was `rms`, and moves
    /// the estimate to it (`chain` is there already).
    fn accept(&mut self, step: Step<P>, rms: f64) {
        let size = crate::float::sqrt(step.predicted / self.total.weight);
        self.history[self.iterations] = IterRecord {
            rms,
            step: size,
            lambda: self.lambda,
            cv_rms: self.cv.best_rms(),
            damping: step.mu,
            accelerated: step.accelerated,
        };
        self.x = step.x;
        self.prev_rms = rms;
        // The first step (from the nominal model) is not part of the convergence: its size is
        // that of the preset errors, and its ratio to the second one says nothing about the
        // steps to come.
        self.prev_step = if self.iterations > 1 && self.last_mu == 0.0 && step.mu == 0.0 {
            self.last_step
        } else {
            f64::NAN
        };
        self.last_step = size;
        self.last_mu = step.mu;
        self.iterations += 1;
    }

    /// Statistics at the final estimate (the last linearisation): the deviation guard, the
    /// standard errors, the degrees of freedom, the rank and the report.
    #[inline(never)]
    fn statistics(&self, param_count: usize) -> Result<Identification<P>, Error> {
        let (m, idx, scale, method, lambda) =
            (self.m, self.idx, self.scale, self.method, self.lambda);
        let (total, samples, x) = (&self.total, self.samples, self.x);
        let redundant = self.determinacy.redundant;
        let undetermined = self.undetermined;
        guard::check_deviation(
            &self.layout,
            &self.nominal,
            &x,
            &redundant,
            &self.opts.guards,
        )?;

        let prior = self.prior();
        // On the live columns; the others are null directions (standard error 0).
        let eig = SymEigen::new(&total.gram, total.n)?;
        let null_tol = if method == Method::LeastSquares {
            0.0
        } else {
            NULL_TOL
        };
        let rs = RidgeSolve::new(&eig, &total.rhs, &prior, null_tol);
        let (dof, rank) = match method {
            Method::LeastSquares => (m as f64, m),
            Method::AdaptiveRidge => (
                rs.effective_dof(lambda),
                eig.values[..eig.n]
                    .iter()
                    .filter(|&&w| w > NULL_TOL * eig.max_value())
                    .count(),
            ),
        };
        let redundancy = measure::row_count(samples) as f64 - dof;
        // Variance of unit weight; the weights are relative inverse variances of the poses.
        let sigma2 = if redundancy > 0.0 {
            total.ee / redundancy
        } else {
            f64::NAN
        };
        let mean_w = total.weight / samples.len() as f64;
        let var = rs.variance_diag(lambda);
        let mut std_errors = ParamVector::<P>::zeros();
        for k in 0..m {
            std_errors[idx[k]] = if redundant[idx[k]] || undetermined[idx[k]] {
                f64::NAN
            } else {
                crate::float::sqrt(sigma2 * var[k]) / scale[k]
            };
        }
        let mut estimated = [false; P];
        for &k in &idx[..m] {
            estimated[k] = true;
        }
        Ok(Identification {
            method,
            layout: self.layout,
            param_count,
            nominal: self.nominal,
            params: x,
            std_errors,
            estimated,
            redundant,
            undetermined,
            iterations: self.iterations,
            initial_rms: self.initial_rms,
            rms: crate::float::sqrt(total.ee / total.weight),
            sigma: crate::float::sqrt(sigma2 / mean_w),
            dof,
            lambda,
            loss: self.opts.loss,
            scale: robust::robust_scale(&self.chain, samples),
            rank,
            poses: measure::pose_count(samples),
            samples: samples.len(),
            stalled: self.stalled,
            cv: self.cv,
            history: self.history,
        })
    }
}

/// The identification loop on inputs [`prepare`] checked, over the per-fold scratch of `acc`
/// and `qr` (at least as many as the folds). Not inlined either, so that its state and the
/// guards' analysis never share a frame.
#[inline(never)]
fn run<K, const N: usize, const P: usize>(
    robot: &K,
    samples: &[Sample<N>],
    opts: &IterOptions,
    ridge: Option<&RidgeOptions>,
    prepared: Prepared<P>,
    (acc, qr): (&mut [NormalEquations<P>], &mut [QrAccumulator<P>]),
) -> Result<Identification<P>, Error>
where
    K: Kinematics<N, P> + Clone,
{
    let mut gn = GaussNewton::new(robot, samples, opts, ridge, prepared, acc);
    gn.decide_rank(&acc[0])?;
    loop {
        let (lin, wt) = gn.linearise(acc, qr)?;
        if gn.converged(lin.rms)? {
            break;
        }
        let prior = gn.prior();
        let merged = gn.choose_lambda(acc, qr, &prior)?;
        match gn.step(qr, merged, &prior, lin, &wt)? {
            Some(step) => gn.accept(step, lin.rms),
            None => break,
        }
    }
    gn.statistics(robot.param_count())
}

/// The `lambda` hysteresis: the previous `lambda` (its index on `cv`, when there is one to
/// keep) becomes the choice when `comparable` says its value and the best's are of the same
/// kind and its held-out error is within [`LAMBDA_HOLD`] of the best's.
fn hold_previous(
    cv: &mut CvCurve,
    previous: Option<usize>,
    comparable: impl Fn(&CvCurve, usize) -> bool,
) {
    if let Some(k) = previous {
        if k != cv.best && comparable(cv, k) && cv.rms[k] <= cv.rms[cv.best] * (1.0 + LAMBDA_HOLD) {
            cv.best = k;
        }
    }
}

/// The next Levenberg-Marquardt damping of the increment: `1e-6 tr(G) / m` first, then ten
/// times the last.
fn next_damping(mu: f64, trace: f64, m: usize) -> f64 {
    if mu == 0.0 {
        1e-6 * trace / m.max(1) as f64
    } else {
        mu * 10.0
    }
}

/// `u^T G u` on the leading `m` entries.
fn quadratic_form<const P: usize>(g: &[[f64; P]; P], u: &[f64; P], m: usize) -> f64 {
    (0..m).map(|a| u[a] * dot(&g[a][..m], &u[..m])).sum()
}

/// The right-hand side of the geodesic acceleration (Transtrum and Sethna, "Improvements to the
/// Levenberg-Marquardt algorithm for nonlinear least-squares minimization", 2012) of the
/// unit-scaled step `v`: `J_s^T W p_vv` on the first `live` columns, where
/// `p_vv ~ (2 / h) ((p(x + h v) - p(x)) / h - J_s v)` is the second directional derivative of each
/// predicted position along `v` by a one-sided finite difference (`h` = [`ACCEL_H`]; `chain` at
/// `x`, `probe` at `x + h v`). The acceleration, `a = (J_s^T W J_s + shift I)^-1` times this,
/// corrects the step to `v - a / 2`, which follows a curved valley (the "redundant" directions of
/// the ZU18, whose redundancy is broken only at second order) where the straight step `v`
/// leaves it.
#[allow(clippy::too_many_arguments)]
fn curvature_rhs<K, const N: usize, const P: usize>(
    chain: &K,
    probe: &K,
    samples: &[Sample<N>],
    wt: &Weighting,
    idx: &[usize; P],
    live: usize,
    scale: &[f64; P],
    v: &[f64; P],
) -> [f64; P]
where
    K: Kinematics<N, P>,
{
    let mut g = [0.0; P];
    let mut jac = PoseJacobian::<P>::zeros();
    for s in samples {
        // The change of the predicted rows from `x` to `x + h v`, and the sample's squared
        // error at `x`.
        let (change, rows, e2) = if s.is_tool_point() {
            let (p0, j) = chain.position_jacobian(&s.q);
            jac.fixed_rows_mut::<3>(0).copy_from(&j);
            let ph = probe.position(&s.q);
            let d = ph - p0;
            let e2 = (s.position - p0).norm_squared();
            ([d.x, d.y, d.z, 0.0, 0.0, 0.0], 3, e2)
        } else {
            let (e0, rows) = measure::rows(chain, s, &mut jac);
            let eh = s.error(probe);
            let k = eh.mm_per_rad;
            let rh = eh.rotation.unwrap_or_default() * k;
            let eh = [
                eh.position.x,
                eh.position.y,
                eh.position.z,
                rh.x,
                rh.y,
                rh.z,
            ];
            let e2: f64 = e0.iter().map(|v| v * v).sum();
            (core::array::from_fn(|r| e0[r] - eh[r]), rows, e2)
        };
        let w = wt.weight(s.weight, e2);
        let mut jv = [0.0; 6];
        for k in 0..live {
            let c = v[k] / scale[k];
            for (r, t) in jv[..rows].iter_mut().enumerate() {
                *t += jac[(r, idx[k])] * c;
            }
        }
        let mut pvv = [0.0; 6];
        for (r, t) in pvv[..rows].iter_mut().enumerate() {
            *t = w * (2.0 / ACCEL_H) * (change[r] / ACCEL_H - jv[r]);
        }
        for k in 0..live {
            let c = idx[k];
            for block in (0..rows).step_by(3) {
                g[k] += (jac[(block, c)] * pvv[block]
                    + jac[(block + 1, c)] * pvv[block + 1]
                    + jac[(block + 2, c)] * pvv[block + 2])
                    / scale[k];
            }
        }
    }
    g
}

/// `xi = D (x - x_nominal)` on the estimated parameters (zero for least squares, which has no
/// prior).
fn scaled_deviation<const P: usize>(
    x: &ParamVector<P>,
    nominal: &ParamVector<P>,
    idx: &[usize; P],
    scale: &[f64; P],
    m: usize,
    method: Method,
) -> [f64; P] {
    let mut xi = [0.0; P];
    if method == Method::AdaptiveRidge {
        for k in 0..m {
            xi[k] = (x[idx[k]] - nominal[idx[k]]) * scale[k];
        }
    }
    xi
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::JointVector;
    use nalgebra::{IsometryMatrix3, Translation3};

    use crate::chain::{PoseJacobian, PositionJacobian};

    /// A one-joint toy whose third parameter `c` enters only through `(a - 1) c`: its Jacobian
    /// column is exactly zero at the nominal `a = 1` and not once `a` has moved.
    /// `at` places `(a, b, c)` in the parameter vector.
    #[derive(Clone)]
    struct Toy {
        layout: [ParamId; 3],
        x: ParamVector<3>,
        at: [usize; 3],
    }

    impl Toy {
        fn new(abc: [f64; 3], at: [usize; 3]) -> Self {
            let id = |s: &str| ParamId::parse(s).expect("name");
            let mut x = ParamVector::<3>::zeros();
            for (v, &k) in abc.iter().zip(&at) {
                x[k] = *v;
            }
            Toy {
                layout: [id("a0"), id("d1"), id("x_t")],
                x,
                at,
            }
        }
    }

    impl Kinematics<1, 3> for Toy {
        fn layout(&self) -> &[ParamId; 3] {
            &self.layout
        }
        fn params(&self) -> ParamVector<3> {
            self.x
        }
        fn set_params(&mut self, x: &ParamVector<3>) -> Result<(), Error> {
            self.x = *x;
            Ok(())
        }
        fn joint_limits(&self) -> [[f64; 2]; 1] {
            [[-3.0, 3.0]]
        }
        fn position(&self, q: &JointVector<1>) -> Vector3<f64> {
            self.position_jacobian(q).0
        }
        fn pose(&self, q: &JointVector<1>) -> IsometryMatrix3<f64> {
            IsometryMatrix3::from_parts(Translation3::from(self.position(q)), Default::default())
        }
        fn position_jacobian(&self, q: &JointVector<1>) -> (Vector3<f64>, PositionJacobian<3>) {
            let [ka, kb, kc] = self.at;
            let (a, b, c) = (self.x[ka], self.x[kb], self.x[kc]);
            let (s, co) = (libm::sin(q[0]), libm::cos(q[0]));
            let p = Vector3::new(a * co, a * s + b, b * co + (a - 1.0) * c * s);
            let mut j = PositionJacobian::<3>::zeros();
            j[(0, ka)] = co;
            j[(1, ka)] = s;
            j[(2, ka)] = c * s;
            j[(1, kb)] = 1.0;
            j[(2, kb)] = co;
            j[(2, kc)] = (a - 1.0) * s;
            (p, j)
        }
        fn pose_jacobian(&self, q: &JointVector<1>) -> (IsometryMatrix3<f64>, PoseJacobian<3>) {
            let (_, jp) = self.position_jacobian(q);
            let mut j = PoseJacobian::<3>::zeros();
            j.fixed_view_mut::<3, 3>(0, 0).copy_from(&jp);
            (self.pose(q), j)
        }
    }

    #[test]
    fn curvature_rhs_is_exact_on_a_bilinear_model() {
        // The toy is bilinear in (a, c): the one-sided difference of the acceleration is exact,
        // p_vv = (0, 0, 2 da dc sin q) for the parameter step (da, db, dc) = v / scale.
        let at = [0, 1, 2];
        let x = Toy::new([1.2, 2.1, 0.5], at);
        let scale = [1.3, 0.7, 2.0];
        let v = [0.3, -0.2, 0.4];
        let mut probe = x.clone();
        let mut xh = x.params();
        for k in 0..3 {
            xh[k] += ACCEL_H * v[k] / scale[k];
        }
        probe.set_params(&xh).unwrap();
        let samples: [Sample<1>; 5] = core::array::from_fn(|i| {
            let q = JointVector::<1>::new(-1.9 + 0.8 * i as f64);
            Sample::new(q, Vector3::zeros()).with_weight(0.5 + 0.25 * i as f64)
        });
        let g = curvature_rhs(
            &x,
            &probe,
            &samples,
            &Weighting::PLAIN,
            &[0, 1, 2],
            3,
            &scale,
            &v,
        );
        let mut want = [0.0; 3];
        for s in &samples {
            let (_, j) = x.position_jacobian(&s.q);
            let pvv_z = 2.0 * (v[0] / scale[0]) * (v[2] / scale[2]) * libm::sin(s.q[0]);
            for k in 0..3 {
                want[k] += s.weight * j[(2, k)] / scale[k] * pvv_z;
            }
        }
        for k in 0..3 {
            assert!(
                (g[k] - want[k]).abs() < 1e-12,
                "{k}: {g:?} against {want:?}"
            );
        }
        // With two live columns `J_s v` leaves out column 2 (whose step still moved the probe),
        // and only the two live entries are filled.
        let g = curvature_rhs(
            &x,
            &probe,
            &samples,
            &Weighting::PLAIN,
            &[0, 1, 2],
            2,
            &scale,
            &v,
        );
        let mut want = [0.0; 3];
        for s in &samples {
            let (_, j) = x.position_jacobian(&s.q);
            let pvv_z = 2.0 * (v[0] / scale[0]) * (v[2] / scale[2]) * libm::sin(s.q[0]);
            let left_out = |r: usize| (2.0 / ACCEL_H) * j[(r, 2)] * v[2] / scale[2];
            let pvv = [left_out(0), left_out(1), pvv_z + left_out(2)];
            for k in 0..2 {
                want[k] += s.weight * (0..3).map(|r| j[(r, k)] * pvv[r]).sum::<f64>() / scale[k];
            }
        }
        for k in 0..2 {
            assert!(
                (g[k] - want[k]).abs() < 1e-11 * want[k].abs().max(1.0),
                "{k}: {g:?} against {want:?}"
            );
        }
        assert_eq!(g[2], 0.0);
    }

    #[test]
    fn a_column_zero_at_nominal_is_solved_for_once_it_is_not() {
        // `c` last (left in place) and first (moved behind the others).
        for at in [[0, 1, 2], [1, 2, 0]] {
            let truth = Toy::new([1.2, 2.1, 0.5], at);
            let samples: [Sample<1>; 12] = core::array::from_fn(|i| {
                let q = JointVector::<1>::new(-2.5 + 0.45 * i as f64);
                Sample::new(q, truth.position(&q))
            });
            let nominal = Toy::new([1.0, 2.0, 0.0], at);
            // At the nominal model the `c` column is exactly zero: it starts out of the solves.
            let (_, j) = nominal.position_jacobian(&samples[3].q);
            assert_eq!(j.column(at[2]).norm(), 0.0);
            let ridge = RidgeOptions {
                folds: 3,
                ..RidgeOptions::default()
            };
            let id = adaptive_ridge(
                &nominal,
                &samples,
                &ParamSet::All,
                &IterOptions::default(),
                &ridge,
            )
            .expect("converges");
            // Had `c` stayed out, the fit could not reach the exact data.
            assert!(id.rms < 1e-9, "{at:?}: rms {:e}", id.rms);
            let got = [id.params[at[0]], id.params[at[1]], id.params[at[2]]];
            for (g, want) in got.iter().zip([1.2, 2.1, 0.5]) {
                assert!((g - want).abs() < 1e-8, "{at:?}: {got:?}");
            }
        }
    }

    /// Rosenbrock's valley as a "robot": the position `(10 (a^2 - b), a - 1, 0)` at every
    /// joint value, so that a measurement at the origin has the residuals
    /// `(10 (b - a^2), 1 - a)`, whose sum of squares is Rosenbrock's function. From
    /// `(-1.2, 1)` the plain Gauss-Newton step lands at `(1, -3.84)`, where the objective is
    /// about a hundred times larger: a curved valley that only the accelerated, damped step
    /// follows.
    #[derive(Clone)]
    struct Valley {
        layout: [ParamId; 2],
        x: ParamVector<2>,
    }

    impl Valley {
        fn new(a: f64, b: f64) -> Self {
            let id = |s: &str| ParamId::parse(s).expect("name");
            Valley {
                layout: [id("a0"), id("d1")],
                x: ParamVector::<2>::new(a, b),
            }
        }
    }

    impl Kinematics<1, 2> for Valley {
        fn layout(&self) -> &[ParamId; 2] {
            &self.layout
        }
        fn params(&self) -> ParamVector<2> {
            self.x
        }
        fn set_params(&mut self, x: &ParamVector<2>) -> Result<(), Error> {
            self.x = *x;
            Ok(())
        }
        fn joint_limits(&self) -> [[f64; 2]; 1] {
            [[-1.0, 1.0]]
        }
        fn position(&self, q: &JointVector<1>) -> Vector3<f64> {
            self.position_jacobian(q).0
        }
        fn pose(&self, q: &JointVector<1>) -> IsometryMatrix3<f64> {
            IsometryMatrix3::from_parts(Translation3::from(self.position(q)), Default::default())
        }
        fn position_jacobian(&self, _: &JointVector<1>) -> (Vector3<f64>, PositionJacobian<2>) {
            let (a, b) = (self.x[0], self.x[1]);
            let p = Vector3::new(10.0 * (a * a - b), a - 1.0, 0.0);
            let mut j = PositionJacobian::<2>::zeros();
            j[(0, 0)] = 20.0 * a;
            j[(0, 1)] = -10.0;
            j[(1, 0)] = 1.0;
            (p, j)
        }
        fn pose_jacobian(&self, q: &JointVector<1>) -> (IsometryMatrix3<f64>, PoseJacobian<2>) {
            let (_, jp) = self.position_jacobian(q);
            let mut j = PoseJacobian::<2>::zeros();
            j.fixed_view_mut::<3, 2>(0, 0).copy_from(&jp);
            (self.pose(q), j)
        }
    }

    fn valley_options() -> IterOptions {
        IterOptions {
            max_iter: MAX_ITER,
            guards: Guards::OFF,
            ..IterOptions::default()
        }
    }

    #[test]
    fn the_step_control_follows_a_curved_valley() {
        let start = Valley::new(-1.2, 1.0);
        let samples = [Sample::new(JointVector::<1>::new(0.0), Vector3::zeros())];
        let opts = valley_options();
        // The plain step alone: it increases the objective about a hundredfold.
        let mut ws = IdentifyWorkspace::<2, 1>::new();
        let prepared = prepare(&start, &samples, &ParamSet::All, &opts, None).unwrap();
        let mut gn = GaussNewton::new(&start, &samples, &opts, None, prepared, &mut ws.acc);
        let (lin, wt) = gn.linearise(&mut ws.acc, &mut ws.qr).unwrap();
        assert!((lin.rms - libm::sqrt(4.4 * 4.4 + 2.2 * 2.2)).abs() < 1e-12);
        let step = gn
            .step(&ws.qr, None, &gn.prior(), lin, &wt)
            .unwrap()
            .expect("a step that decreases the objective");
        assert!(step.accelerated && step.mu > 0.0, "{step:?}");
        let (a, b) = (step.x[0], step.x[1]);
        let rosenbrock = |a: f64, b: f64| 100.0 * (b - a * a).powi(2) + (1.0 - a).powi(2);
        assert!(rosenbrock(a, b) < rosenbrock(-1.2, 1.0));
        assert!(rosenbrock(1.0, -3.84) > 90.0 * rosenbrock(-1.2, 1.0));
        // The whole fit reaches the minimum (1, 1), through accelerated steps.
        let id = least_squares(&start, &samples, &ParamSet::All, &opts).unwrap();
        assert!(id.history()[0].accelerated, "{id}");
        assert!(
            (id.params[0] - 1.0).abs() < 1e-8 && (id.params[1] - 1.0).abs() < 1e-8,
            "{id}"
        );
        assert!(id.rms < 1e-8, "{id}");
    }

    #[test]
    fn preparation_orders_and_scales_the_columns() {
        // `c` (zero at the nominal model) goes behind the others and gets the typical scale of
        // the other lengths; the others get their column norms over the poses.
        let at = [1, 2, 0];
        let nominal = Toy::new([1.0, 2.0, 0.0], at);
        let samples: [Sample<1>; 4] = core::array::from_fn(|i| {
            Sample::new(
                JointVector::<1>::new(0.3 + 0.7 * i as f64),
                Vector3::zeros(),
            )
        });
        let opts = IterOptions {
            guards: Guards::OFF,
            ..IterOptions::default()
        };
        let mut ws = IdentifyWorkspace::<3, 1>::new();
        let prepared = prepare(&nominal, &samples, &ParamSet::All, &opts, None).unwrap();
        let gn = GaussNewton::new(&nominal, &samples, &opts, None, prepared, &mut ws.acc);
        assert_eq!((gn.m, gn.live), (3, 2));
        assert_eq!(gn.idx, [1, 2, 0]);
        assert_eq!(gn.zero, [false, false, true]);
        let norm = |k: usize| {
            let ss: f64 = samples
                .iter()
                .map(|s| nominal.position_jacobian(&s.q).1.column(k).norm_squared())
                .sum();
            libm::sqrt(ss)
        };
        let (sa, sb) = (norm(1), norm(2));
        assert!((gn.scale[0] - sa).abs() < 1e-12 && (gn.scale[1] - sb).abs() < 1e-12);
        assert!((gn.scale[2] - libm::sqrt((sa * sa + sb * sb) / 2.0)).abs() < 1e-12);
    }

    #[test]
    fn rank_decision_refuses_a_deficient_least_squares_set() {
        // `c` has a zero column at the nominal model: least squares on all three is rank 2.
        let nominal = Toy::new([1.0, 2.0, 0.0], [0, 1, 2]);
        let samples: [Sample<1>; 4] = core::array::from_fn(|i| {
            Sample::new(
                JointVector::<1>::new(0.3 + 0.7 * i as f64),
                Vector3::zeros(),
            )
        });
        let opts = IterOptions {
            guards: Guards::OFF,
            ..IterOptions::default()
        };
        let err = least_squares(&nominal, &samples, &ParamSet::All, &opts).unwrap_err();
        assert!(
            matches!(
                err,
                Error::RankDeficient {
                    rank: 2,
                    expected: 3
                }
            ),
            "{err}"
        );
    }

    #[test]
    fn stopping_rules() {
        let start = Valley::new(-1.2, 1.0);
        let samples = [Sample::new(JointVector::<1>::new(0.0), Vector3::zeros())];
        let opts = valley_options();
        let mut ws = IdentifyWorkspace::<2, 1>::new();
        let prepared = prepare(&start, &samples, &ParamSet::All, &opts, None).unwrap();
        let fresh = GaussNewton::new(&start, &samples, &opts, None, prepared, &mut ws.acc);
        let rms = 1.0;
        // Never before the first step; the iteration limit is an error.
        let mut gn = fresh.clone();
        assert!(!gn.converged(rms).unwrap());
        gn.iterations = MAX_ITER;
        gn.last_step = 1.0;
        assert!(matches!(
            gn.converged(rms),
            Err(Error::NotConverged {
                iterations: MAX_ITER,
                ..
            })
        ));
        // An undamped step below step_rel * rms converges.
        let mut gn = fresh.clone();
        gn.iterations = 2;
        gn.last_step = 0.9e-3 * rms;
        assert!(gn.converged(rms).unwrap() && !gn.stalled);
        // ... a damped one of that size does not: it is small without being near the fixed
        // point; with the RMS unchanged (within 1e-4) it stalls.
        gn.last_mu = 1.0;
        gn.prev_rms = 0.5;
        assert!(!gn.converged(rms).unwrap());
        gn.prev_rms = rms * (1.0 + 0.5e-4);
        assert!(gn.converged(rms).unwrap() && gn.stalled);
        // Two undamped steps shrinking by rho: the steps to come, last rho / (1 - rho).
        let mut gn = fresh.clone();
        gn.iterations = 3;
        gn.prev_step = 4e-3;
        gn.last_step = 2e-3; // rho 0.5: 2e-3 still to come, above 1e-3
        assert!(!gn.converged(rms).unwrap());
        gn.last_step = 1.5e-3; // rho 0.375: 0.9e-3 to come, within 1e-3
        assert!(gn.converged(rms).unwrap());
    }

    #[test]
    fn statistics_are_the_least_squares_formulas_on_a_linear_model() {
        // The toy with `c` zero and fixed: p = (a cos q, a sin q + b, b cos q), linear in (a, b).
        let truth = Toy::new([1.3, 2.2, 0.0], [0, 1, 2]);
        let mut rng = crate::rng::Rng::seed_from_u64(11);
        let samples: [Sample<1>; 9] = core::array::from_fn(|i| {
            let q = JointVector::<1>::new(-2.0 + 0.5 * i as f64);
            let noise = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.01;
            Sample::new(q, truth.position(&q) + noise)
        });
        let nominal = Toy::new([1.0, 2.0, 0.0], [0, 1, 2]);
        let set = ParamSet::Mask([true, true, false]);
        let opts = IterOptions {
            guards: Guards::OFF,
            ..IterOptions::default()
        };
        let id = least_squares(&nominal, &samples, &set, &opts).unwrap();
        // Direct least squares on the stacked 27 x 2 system.
        let mut j = nalgebra::SMatrix::<f64, 27, 2>::zeros();
        let mut e = nalgebra::SVector::<f64, 27>::zeros();
        for (i, s) in samples.iter().enumerate() {
            let (p, jac) = nominal.position_jacobian(&s.q);
            for r in 0..3 {
                j[(3 * i + r, 0)] = jac[(r, 0)];
                j[(3 * i + r, 1)] = jac[(r, 1)];
                e[3 * i + r] = s.position[r] - p[r];
            }
        }
        let g = j.transpose() * j;
        let ginv = g.try_inverse().unwrap();
        let u = ginv * (j.transpose() * e);
        let res = e - j * u;
        let sigma2 = res.norm_squared() / (27.0 - 2.0);
        for k in 0..2 {
            assert!(
                (id.params[k] - nominal.params()[k] - u[k]).abs() < 1e-12,
                "{id}"
            );
            let se = libm::sqrt(sigma2 * ginv[(k, k)]);
            assert!(
                (id.std_errors[k] - se).abs() < 1e-9 * se,
                "{k}: {} vs {se}",
                id.std_errors[k]
            );
        }
        assert!((id.sigma - libm::sqrt(sigma2)).abs() < 1e-12);
        assert_eq!((id.dof, id.rank, id.poses), (2.0, 2, 9));
        assert_eq!(id.std_errors[2], 0.0);
    }

    #[test]
    fn the_lambda_choice_is_the_k_fold_curve_of_the_linearisation() {
        // The linear toy (a, b; `c` fixed): every value of the CV curve of the first iteration
        // is the held-out error of ridge solves done directly, fold by fold, in unit-scaled
        // coordinates, and the choice is its minimum.
        let truth = Toy::new([1.3, 2.2, 0.0], [0, 1, 2]);
        let mut rng = crate::rng::Rng::seed_from_u64(12);
        let samples: [Sample<1>; 9] = core::array::from_fn(|i| {
            let q = JointVector::<1>::new(-2.0 + 0.5 * i as f64);
            let noise = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.05;
            Sample::new(q, truth.position(&q) + noise)
        });
        let nominal = Toy::new([1.0, 2.0, 0.0], [0, 1, 2]);
        let set = ParamSet::Mask([true, true, false]);
        let opts = IterOptions {
            guards: Guards::OFF,
            ..IterOptions::default()
        };
        let ridge = RidgeOptions {
            folds: 3,
            seed: 4,
            ..RidgeOptions::default()
        };
        let mut ws = IdentifyWorkspace::<3, 3>::new();
        let prepared = prepare(&nominal, &samples, &set, &opts, Some(&ridge)).unwrap();
        let folds = prepared.folds.unwrap();
        let mut gn = GaussNewton::new(
            &nominal,
            &samples,
            &opts,
            Some(&ridge),
            prepared,
            &mut ws.acc,
        );
        gn.linearise(&mut ws.acc, &mut ws.qr).unwrap();
        let prior = gn.prior();
        gn.choose_lambda(&ws.acc, &ws.qr, &prior).unwrap();
        let cv = gn.cv;
        let rows = |i: usize| {
            let (p, j) = nominal.position_jacobian(&samples[i].q);
            let js = nalgebra::SMatrix::<f64, 3, 2>::from_fn(|r, c| j[(r, c)] / gn.scale[c]);
            (js, samples[i].position - p)
        };
        let brute = |lambda: f64| {
            let mut held = 0.0;
            for f in 0..3 {
                let mut g = nalgebra::Matrix2::<f64>::identity() * lambda;
                let mut b = nalgebra::Vector2::<f64>::zeros();
                for i in (0..9).filter(|&i| folds.fold_of(i) != f) {
                    let (js, e) = rows(i);
                    g += js.transpose() * js;
                    b += js.transpose() * e;
                }
                let u = g.try_inverse().unwrap() * b;
                for i in (0..9).filter(|&i| folds.fold_of(i) == f) {
                    let (js, e) = rows(i);
                    held += (e - js * u).norm_squared();
                }
            }
            libm::sqrt(held / 9.0)
        };
        let mut best = 0;
        for k in 0..cv.len {
            let want = brute(cv.lambdas[k]);
            assert!(
                (cv.rms[k] - want).abs() <= 1e-9 * want,
                "lambda {:e}: {} against {want}",
                cv.lambdas[k],
                cv.rms[k]
            );
            if cv.rms[k] < cv.rms[best] {
                best = k;
            }
        }
        assert!(cv.rms[cv.best] <= cv.rms[best] * (1.0 + crate::solve::CV_TIE));
        assert_eq!(gn.lambda, cv.lambdas[cv.best]);
    }

    #[test]
    fn the_previous_lambda_is_held_within_its_tolerance() {
        let mut cv = CvCurve::EMPTY;
        cv.len = 3;
        cv.lambdas[..3].copy_from_slice(&[1e-4, 1e-3, 1e-2]);
        cv.rms[..3].copy_from_slice(&[1.0, 1.0 + 0.5 * LAMBDA_HOLD, 1.0 + 2.0 * LAMBDA_HOLD]);
        cv.best = 0;
        let mut held = cv;
        hold_previous(&mut held, Some(1), |_, _| true);
        assert_eq!(held.best, 1);
        let mut far = cv;
        hold_previous(&mut far, Some(2), |_, _| true);
        assert_eq!(far.best, 0);
        let mut other_kind = cv;
        hold_previous(&mut other_kind, Some(1), |_, _| false);
        assert_eq!(other_kind.best, 0);
    }

    /// Two parameters moving the point along fixed unit directions `u` and `w` at an angle
    /// `theta`: the unit-scaled Gram matrix of one pose is `[[1, cos], [cos, 1]]`, with
    /// eigenvalues `1 +- cos theta`, whose ratio is `tan^2(theta / 2)`.
    #[derive(Clone)]
    struct Lines {
        layout: [ParamId; 2],
        x: ParamVector<2>,
        theta: f64,
    }

    impl Kinematics<1, 2> for Lines {
        fn layout(&self) -> &[ParamId; 2] {
            &self.layout
        }
        fn params(&self) -> ParamVector<2> {
            self.x
        }
        fn set_params(&mut self, x: &ParamVector<2>) -> Result<(), Error> {
            self.x = *x;
            Ok(())
        }
        fn joint_limits(&self) -> [[f64; 2]; 1] {
            [[-1.0, 1.0]]
        }
        fn position(&self, q: &JointVector<1>) -> Vector3<f64> {
            self.position_jacobian(q).0
        }
        fn pose(&self, q: &JointVector<1>) -> IsometryMatrix3<f64> {
            IsometryMatrix3::from_parts(Translation3::from(self.position(q)), Default::default())
        }
        fn position_jacobian(&self, _: &JointVector<1>) -> (Vector3<f64>, PositionJacobian<2>) {
            let u = Vector3::new(1.0, 0.0, 0.0);
            let w = Vector3::new(libm::cos(self.theta), libm::sin(self.theta), 0.0);
            let mut j = PositionJacobian::<2>::zeros();
            j.set_column(0, &u);
            j.set_column(1, &w);
            (u * self.x[0] + w * self.x[1], j)
        }
        fn pose_jacobian(&self, q: &JointVector<1>) -> (IsometryMatrix3<f64>, PoseJacobian<2>) {
            let (_, jp) = self.position_jacobian(q);
            let mut j = PoseJacobian::<2>::zeros();
            j.fixed_view_mut::<3, 2>(0, 0).copy_from(&jp);
            (self.pose(q), j)
        }
    }

    #[test]
    fn the_rank_decision_sits_at_its_tolerance() {
        // Eigenvalue ratios of the unit-scaled Gram matrix just above and just below RANK_TOL.
        let id = |s: &str| ParamId::parse(s).expect("name");
        let opts = IterOptions {
            guards: Guards::OFF,
            ..IterOptions::default()
        };
        for (ratio, full) in [(2.0 * RANK_TOL, true), (0.5 * RANK_TOL, false)] {
            let theta = 2.0 * libm::atan(libm::sqrt(ratio));
            let robot = Lines {
                layout: [id("a0"), id("d1")],
                x: ParamVector::<2>::zeros(),
                theta,
            };
            let mut truth = robot.clone();
            truth.x = ParamVector::<2>::new(0.3, -0.2);
            let q = JointVector::<1>::new(0.0);
            let samples = [Sample::new(q, truth.position(&q))];
            let r = least_squares(&robot, &samples, &ParamSet::All, &opts);
            match (full, r) {
                (true, Ok(fit)) => assert!((fit.params - truth.x).norm() < 1e-3, "{fit}"),
                (
                    false,
                    Err(Error::RankDeficient {
                        rank: 1,
                        expected: 2,
                    }),
                ) => {}
                (_, other) => panic!("ratio {ratio:e}: {other:?}"),
            }
        }
    }
}
