//! Compensation: joint commands for which the calibrated robot reaches what the nominal model
//! promised.
//!
//! A controller plans with the nominal model: it sends `q_nom`, expecting the tool at
//! `target = FK_nominal(q_nom)`. The real robot is the calibrated model, and at `q_nom` its tool
//! is off by the identified errors (about a millimetre on an arm like the ZU18). Compensation
//! finds `q_cal` with `FK_calibrated(q_cal) = target`, near `q_nom`.
//!
//! | entry point | what it solves | typical cost per call |
//! |---|---|---|
//! | [`Compensator::compensate`] | target from the nominal model at `q_nom`, then [`compensate()`] from `q_nom` | one forward kinematics of the nominal model, then [`compensate()`] |
//! | [`compensate()`] | Newton / damped least squares on the calibrated model to a given [`Target`] | two joint Jacobians, two Gram factorisations and one forward kinematics (the check) |
//! | [`FirstOrder::compensate`] | one linearised step `q_nom - J_nom^+ (J_err dx)`, no calibrated model | one identification Jacobian of the nominal model and one factorisation |
//!
//! The kinematics of a robot type of the `robot!` macro are cheaper than those of the generic
//! runtime chain [`MdhChain`](crate::MdhChain), and so is its compensation. Measured times and
//! instruction counts (`benches/compensate.rs`, and the `robots` crate's kinematics bench) are
//! in `calib/RESULTS.md` and `robots/RESULTS.md`.
//!
//! # Newton / damped least squares
//!
//! Each step linearises the calibrated model at the current `q` with the joint Jacobian
//! ([`Kinematics::joint_jacobian`]: the `theta_i` or `d_i` columns of the identification
//! Jacobian) and solves `J dq = e` for the residual `e`:
//!
//! - **position target** (3 of the 6 degrees of freedom): `J` is 3 x N, and the step is the
//!   minimum-norm one, `dq = J^T (J J^T + lambda^2 I)^-1 e`: the remaining freedom is left where
//!   `q_nom` put it (the joints move as little as possible in the sum-of-squares sense, with a
//!   prismatic joint's motion counted in units of
//!   [`rotation_scale_mm`](CompensateOptions::rotation_scale_mm), i.e. its column of `J`
//!   multiplied by that length, so that all columns are in mm per rad-equivalent);
//! - **pose target**: `J` is 6 x N, rows 3-5 (the rotation residual, a rotation vector in the
//!   measurement frame, and the rotation rows of `J`) multiplied by
//!   [`rotation_scale_mm`](CompensateOptions::rotation_scale_mm) so that all rows are in mm.
//!   With `N >= 6` the step is the same minimum-norm formula; with fewer joints it is the
//!   damped least-squares one `(J^T J + lambda^2 I)^-1 J^T e`.
//!
//! `lambda` is zero (plain Newton, quadratic convergence) while the smallest singular value
//! `sigma` of `J` is at least [`singular_threshold`](CompensateOptions::singular_threshold)
//! `s`; below it, `lambda^2 = damping^2 (1 - (sigma / s)^2)` (the usual adaptive damping of
//! Nakamura-Hanafusa and Chiaverini): steps stay bounded through a singularity, convergence
//! becomes linear, and the result reports it ([`Compensation::conditioning`],
//! [`Compensation::max_damping`]). The factorisation is the inverse `X = L^-1` of the Cholesky
//! factor `L` of `J J^T` (`J^T J` with fewer joints), computed with it (one division per row,
//! through the square-root-free `L1 D L1^T` so that no square root waits on the pivot chain)
//! so that every solve is two triangular products without a division. The damping decision
//! takes the bound `sigma^2 >= 1 / trace((J J^T)^-1) = 1 / |X|_F^2` (at least `sigma^2 / M`):
//! when it clears `s`, no damping is needed; only otherwise is `sigma` itself estimated, by
//! power iteration on `(J J^T)^-1 = X^T X` from the column with the largest diagonal entry
//! (between the SVD value and `sqrt(M)` times it, up to rounding; near a singularity, where
//! it matters, within 1e-7 relative over the ZU18 configurations of the unit test
//! `sigma_min_matches_svd`; where the two smallest singular values are close it can stop
//! between them: 1.8e-2 relative over the workspace test `reported_sigma_min_matches_svd`, up
//! to 39 % for a position target in the unit test's 3000 configurations). The
//! reported [`Conditioning`] is that of the last step's Jacobian: its `sigma_min` is the
//! estimate where the bound fell below the threshold (the damping decision then needed
//! `sigma`; the step may still have been undamped) and the certified bound elsewhere
//! ([`SigmaMinKind`]; [`estimate_sigma_min`](CompensateOptions::estimate_sigma_min) asks
//! for the estimate everywhere, made once the iteration ends); the manipulability
//! `sqrt(det(J J^T))` is the product of the pivots.
//!
//! **Steps.** An undamped step with a fresh Jacobian is a second-order one: the Newton step
//! `dq_N` gives the second-order term of the forward kinematics along it, which for a serial
//! chain follows from the joint Jacobian alone (`d v_i / d q_j = w_min(i,j) x v_max(i,j)` for
//! the tool velocity columns `v` and axes `w`, and the Baker-Campbell-Hausdorff term
//! `sum_(i<j) dq_i dq_j w_i x w_j / 2` for the rotation; `O(N)` cross products), and the step
//! solves `J dq = e - h(dq_N) / 2` with the same factorisation: the error after it is third
//! order. When `|h / 2|` is below a tenth of the tolerance (the second step from `q_nom`, whose
//! residual is already third order) that second solve is skipped: it would move the residual
//! at the next point by about `|h / 2|`, which the check below still sees. The next point
//! gets a fresh Jacobian unless the predicted residual `|h / 2|^2 / |e|` is below the
//! tolerance; then only a forward kinematics checks it, and if that check fails the step from
//! it reuses the factorisation (a chord step) before the next fresh one. The residual reported
//! is always the one evaluated at the returned point. On the ZU18 with errors of +-0.5 mm and
//! +-0.1 deg, the 2-4 mm residual at `q_nom` drops below the 1e-10 mm tolerance after the
//! second step: two joint Jacobians and one forward kinematics for all 1000 position targets
//! and 991 of 1000 pose targets of the workspace test, one more step for the rest. Damped steps
//! (near a singularity) are plain damped least-squares steps, alternating with chord steps.
//!
//! **Joint limits.** The start `q_nom` must be inside the limits
//! ([`Error::StartOutsideLimits`]). A step that would take a joint past a limit stops it there
//! and holds it (its column is removed from `J`); the other joints carry on. A position target
//! on a 6-joint arm can usually still be reached that way; when it cannot (always, for a pose
//! target on a 6-joint arm) the result is [`Error::TargetOutsideLimits`], naming the joint and
//! the value it would have needed.
//!
//! Iterations are bounded by [`max_iter`](CompensateOptions::max_iter); the best iterate
//! (smallest scaled residual) is returned, with [`Compensation::converged`] saying whether the
//! tolerances were met ([`Compensation::converged_or_err`] turns a miss into
//! [`Error::CompensationNotConverged`]).
//!
//! # First-order compensation
//!
//! [`FirstOrder`] needs only the nominal model and the identified deviation
//! `dx = x_cal - x_nom`: with `J_err` the identification Jacobian and `J_nom` the joint Jacobian,
//! both of the nominal model at `q_nom` (one [`Kinematics::position_jacobian`] or
//! [`Kinematics::pose_jacobian`] call gives both),
//! `q_cal = q_nom - J_nom^+ (J_err dx)` (the same minimum-norm, damped pseudo-inverse as above).
//!
//! **Error bound.** Let `F(x, q)` be the forward kinematics. By Taylor's theorem at
//! `(x_nom, q_nom)`, with `dq = q_cal - q_nom` and `J_nom dq = -J_err dx` (undamped),
//! the residual is `F(x_cal, q_cal) - F(x_nom, q_nom) = R2` with
//! `|R2| <= 1/2 H (|dx| + |dq|)^2`, `H` the largest second derivative of `F` in `(x, q)` over
//! the segment, and `|dq| <= |J_err dx| / sigma`: it is second order in the parameter error and
//! in the joint correction, and it grows as `1 / sigma^2` near a singularity.
//!
//! Measured on the ZU18 by the workspace test `first_order_error_is_second_order` (errors
//! uniform within +-0.5 mm and +-0.1 deg on all 32 parameters, times a scale; 1000
//! configurations whose smallest singular value is at least 40 mm/rad; position error of the
//! calibrated robot at the first-order command, mm):
//!
//! | error scale | position target: median / 99 % / max | pose target: median / 99 % / max |
//! |---|---|---|
//! | 0.01 | 3.2e-7 / 3.4e-6 / 1.1e-5 | 4.2e-7 / 8.5e-6 / 2.0e-5 |
//! | 0.1 | 3.2e-5 / 3.4e-4 / 1.1e-3 | 4.2e-5 / 8.5e-4 / 2.0e-3 |
//! | 1 | 3.2e-3 / 3.4e-2 / 0.11 | 4.2e-3 / 8.5e-2 / 0.20 |
//! | 3 | 2.9e-2 / 0.30 / 1.0 | 3.8e-2 / 0.76 / 1.8 |
//!
//! A hundredfold per tenfold error size, as the bound says. Against 0.01 mm (about a laser
//! tracker's accuracy) it stops being good enough at about a third of the issue's error sizes
//! in the worst configurations and at about twice them in the median one; [`compensate()`] is
//! at 1e-10 mm throughout.
//!
//! # Cost and stack footprint
//!
//! No heap, no panics, `no_std`; every buffer is a fixed-size value on the stack. A step with a
//! fresh Jacobian costs one [`Kinematics::joint_jacobian`] (one forward pass for
//! [`MdhChain`](crate::MdhChain)), one `M x M` (or `N x N`) Gram matrix, its inverse Cholesky
//! factor, the second-order term and two solves (one when the term is below a tenth of the
//! tolerance); a check one forward kinematics; with
//! [`estimate_sigma_min`](CompensateOptions::estimate_sigma_min), the final `sigma` a few
//! power-iteration steps.
//! For a pose target through [`Compensator`] with the generic [`MdhChain`](crate::MdhChain),
//! the kinematics (the nominal target, two joint Jacobians and the check) are a little under
//! half of the work, the solver the rest. The measured counts and times, and what was tried,
//! are in `calib/RESULTS.md`.
//!
//! For a square task (pose target, six joints) the Newton step is `J^-1 e`, and factoring `J`
//! (LU) looks cheaper than `J J^T` and its Cholesky factor. It is not, once the damping
//! decision is certified and `sigma` reported: the bound `1 / |J^-1|_F` needs `J^-1` itself
//! (Gauss-Jordan, `D^3` = 216 multiply-adds, as many as `J J^T` (126), its factor and the
//! factor's inverse (70) and the trace (21) together); the looser bound
//! `1 / (|U^-1|_F |L^-1|_F)` from the triangular factors falls below the threshold at 220 of
//! 2000 random configurations of a perturbed ZU18 whose `sigma` is above it (the Cholesky one
//! at none); and the power iteration on `J^-T J^-1` costs more per step than on `X^T X`.
//! Measured, a Gauss-Jordan path took more instructions per pose compensation than the
//! Cholesky one (`calib/RESULTS.md`).
//!
//! The large locals are the joint Jacobian (`6 N` f64: 288 bytes for `N = 6`), the Gram matrix
//! and its factor (`M^2` f64 each, 288 bytes for a pose target), and, in [`FirstOrder`], the
//! identification Jacobian (`6 P` f64, 1536 bytes for `P = 32`): a few KiB in all with the
//! kernels' frames. The workspace test `compensation_runs_on_a_small_stack` runs every entry
//! point on the ZU18 on a thread with a 40 KiB stack.
//!
//! # Example
//!
//! ```
//! use calib::{compensate, CompensateOptions, Compensator, FirstOrder, Kinematics, MdhChain};
//! use calib::{MdhJoint, MdhModel, Pose6, TargetKind};
//! use nalgebra::SVector;
//!
//! let r = |a, d, alpha, beta, lo, hi| MdhJoint::revolute_deg(a, d, alpha, 0.0, beta, [lo, hi]);
//! let zu18 = MdhModel::new(
//!     [
//!         r(0.0, 142.65, 0.0, None, -360.0, 360.0),
//!         r(0.0, -181.65, 90.0, None, -85.0, 265.0),
//!         r(510.0, 0.0, 0.0, Some(0.0), -175.0, 175.0),
//!         r(400.0, 27.65, 0.0, Some(0.0), -85.0, 265.0),
//!         r(0.0, 115.0, 90.0, None, -360.0, 360.0),
//!         r(0.0, 103.5, -90.0, None, -360.0, 360.0),
//!     ],
//!     Pose6::translation(0.0, 0.0, 15.0),
//! );
//! let nominal = MdhChain::<6, 32>::new(zu18)?;
//! // The identified ("real") robot: here a = 510 mm is 0.4 mm longer and theta2 is 0.05 deg off.
//! let mut x = nominal.params();
//! x[8] += 0.4;
//! x[7] += 0.05f64.to_radians();
//! let mut calibrated = nominal;
//! calibrated.set_params(&x)?;
//!
//! // One call per trajectory row.
//! let comp = Compensator::new(&nominal, &calibrated, TargetKind::Pose, CompensateOptions::default())?;
//! let q_nom = SVector::<f64, 6>::from([0.1, 0.9, -0.4, 0.3, 1.2, -0.7]);
//! let c = comp.compensate(&q_nom)?.converged_or_err()?;
//! let target = nominal.pose(&q_nom);
//! let reached = calibrated.pose(&c.q);
//! assert!((reached.translation.vector - target.translation.vector).norm() < 1e-9); // mm
//! assert!(c.iterations <= 4 && !c.damped());
//!
//! // The first-order variant: no calibrated model in the loop, an error second order in dx.
//! let fo = FirstOrder::new(&nominal, &x, TargetKind::Pose, CompensateOptions::default())?;
//! let q1 = fo.compensate(&q_nom)?.q;
//! let err = (calibrated.pose(&q1).translation.vector - target.translation.vector).norm();
//! assert!(err < 1e-2 && err > 1e-9, "{err}"); // mm: good, not exact
//!
//! // The same solver, given the target directly.
//! let t = comp.target(&q_nom);
//! let c2 = compensate(&calibrated, &t, &q_nom, &CompensateOptions::default())?;
//! assert_eq!(c2.q, c.q);
//! # Ok::<(), calib::Error>(())
//! ```

use nalgebra::{IsometryMatrix3, SMatrix, SVector, Vector3};

use crate::chain::{joint_param_columns, JointVector, Kinematics, ParamVector};
use crate::float;
use crate::linalg::cholesky::factor as inverse_factor_into;
use crate::params::ParamKind;
use crate::rotation::rotation_error;
use crate::Error;

/// Tolerances, iteration limit and damping of [`compensate()`] and [`FirstOrder`].
///
/// The defaults suit arms of about a metre (the ZU18): they reach rounding level away from
/// singularities in two steps (see the module docs), and start damping when a unit joint
/// motion (1 rad) moves the tool by less than 10 mm in some direction (then a millimetre of
/// error would ask for more than 6 degrees of joint motion).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompensateOptions {
    /// Position tolerance (mm) on `|target - p(q)|`. Default 1e-10; must be > 0.
    pub tol_mm: f64,
    /// Orientation tolerance (rad) on the rotation angle between target and reached
    /// orientation, pose targets only. Default 1e-13; must be > 0.
    pub tol_rad: f64,
    /// Most steps taken (fresh-Jacobian and chord steps, see the module docs). Default 10.
    pub max_iter: usize,
    /// Largest damping `lambda` (mm per rad), reached at an exact singularity. Default 20; 0
    /// turns damping off (a singular step then ends the iteration); must be >= 0 and at most
    /// [`MAX_SCALE`].
    pub damping: f64,
    /// Smallest singular value of the (scaled) joint Jacobian (mm per rad) below which damping
    /// starts. Default 10; must be >= 0 and at most [`MAX_SCALE`].
    pub singular_threshold: f64,
    /// Length (mm) that turns rotations into mm for pose targets: the rotation residual (rad)
    /// and the rotation rows of the Jacobian are multiplied by it. It changes the damped step
    /// and `sigma`, not the converged answer. Default 1000; must be > 0 and at most
    /// [`MAX_SCALE`].
    pub rotation_scale_mm: f64,
    /// Whether the reported [`Conditioning::sigma_min`] is always the power-iteration
    /// estimate. Default `false`: a Jacobian whose certified lower bound on `sigma` clears
    /// [`singular_threshold`](Self::singular_threshold) (no damping needed) reports that bound,
    /// which comes with the factorisation, and only one whose bound is below it (where the
    /// damping decision needs `sigma`) the estimate; [`Conditioning::sigma_min_kind`] says
    /// which. The option changes only the report, never a step. `true` reports the
    /// estimate everywhere, for logging how far a path stays from singularities: a few power
    /// iteration steps more per call (two triangular products each).
    pub estimate_sigma_min: bool,
    /// Largest joint motion of one step (rad; for a prismatic joint, its motion divided by
    /// [`rotation_scale_mm`](Self::rotation_scale_mm)): a longer step is shortened to it,
    /// keeping its direction, and the next step gets a fresh Jacobian. Default infinite (a
    /// compensation moves the joints by a fraction of a degree); [`CompensateOptions::IK`]
    /// sets 0.5 rad, so that a solve from a distant start follows the linearisation where it
    /// holds instead of jumping. Must be > 0.
    pub max_step: f64,
}

/// Largest `rotation_scale_mm`, `damping` and `singular_threshold` that
/// [`CompensateOptions::validate`] accepts: `1e100`. Their squares, times squared Jacobian
/// entries, enter the Gram matrix, and above this they could overflow it.
pub const MAX_SCALE: f64 = 1e100;

impl Default for CompensateOptions {
    fn default() -> Self {
        CompensateOptions {
            tol_mm: 1e-10,
            tol_rad: 1e-13,
            max_iter: 10,
            damping: 20.0,
            singular_threshold: 10.0,
            rotation_scale_mm: 1000.0,
            estimate_sigma_min: false,
            max_step: f64::INFINITY,
        }
    }
}

impl CompensateOptions {
    /// The options of [`ik`](crate::ik::ik): at most 0.5 rad of joint motion per step, up to
    /// 100 steps, and damping only very near a singularity (below 0.5 mm/rad, at most 1
    /// mm/rad): with the step bounded, damping is not needed to keep steps finite, and the
    /// compensation's (from 10 mm/rad) made the last steps to a goal near a singularity
    /// converge too slowly (6 of 200 ZU3 pose targets unreached in 100 steps, measured).
    pub const IK: CompensateOptions = CompensateOptions {
        tol_mm: 1e-10,
        tol_rad: 1e-13,
        max_iter: 100,
        damping: 1.0,
        singular_threshold: 0.5,
        rotation_scale_mm: 1000.0,
        estimate_sigma_min: false,
        max_step: 0.5,
    };

    /// Checks every field's range; [`Error::InvalidOption`] names the first one out of range.
    ///
    /// [`compensate()`] calls it on every call: straight-line comparisons, the names only on
    /// the error path.
    pub fn validate(&self) -> Result<(), Error> {
        #[inline(always)]
        fn check(option: &'static str, value: f64, zero_ok: bool, max: f64) -> Result<(), Error> {
            let in_range = if zero_ok { value >= 0.0 } else { value > 0.0 };
            if in_range && value <= max {
                Ok(())
            } else {
                Err(Error::InvalidOption { option, value })
            }
        }
        check("tol_mm", self.tol_mm, false, f64::MAX)?;
        check("tol_rad", self.tol_rad, false, f64::MAX)?;
        // Scales whose squares enter the Gram matrix: at most `MAX_SCALE`, so they stay finite.
        check(
            "rotation_scale_mm",
            self.rotation_scale_mm,
            false,
            MAX_SCALE,
        )?;
        check("damping", self.damping, true, MAX_SCALE)?;
        check("max_step", self.max_step, false, f64::INFINITY)?;
        check(
            "singular_threshold",
            self.singular_threshold,
            true,
            MAX_SCALE,
        )
    }
}

/// Which part of the tool pose a compensation matches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TargetKind {
    /// The tool point only (3 equations; the remaining freedom by minimum-norm steps).
    Position,
    /// Tool point and orientation (6 equations).
    Pose,
}

/// What the calibrated robot has to reach, in the measurement frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// A tool point (mm).
    Position(Vector3<f64>),
    /// A tool pose (translation in mm).
    Pose(IsometryMatrix3<f64>),
}

impl Target {
    /// The target that `k` reaches at `q`: its tool point or tool pose.
    pub fn reached_by<K, const N: usize, const P: usize>(
        k: &K,
        q: &JointVector<N>,
        kind: TargetKind,
    ) -> Target
    where
        K: Kinematics<N, P> + ?Sized,
    {
        match kind {
            TargetKind::Position => Target::Position(k.position(q)),
            TargetKind::Pose => Target::Pose(k.pose(q)),
        }
    }

    /// Position or pose.
    pub fn kind(&self) -> TargetKind {
        match self {
            Target::Position(_) => TargetKind::Position,
            Target::Pose(_) => TargetKind::Pose,
        }
    }

    /// Every entry finite (without early exits: a few instructions, not a loop).
    fn is_finite(&self) -> bool {
        let all = |v: &[f64]| v.iter().fold(true, |ok, x| ok & x.is_finite());
        match self {
            Target::Position(p) => all(p.as_slice()),
            Target::Pose(t) => {
                all(t.translation.vector.as_slice()) & all(t.rotation.matrix().as_slice())
            }
        }
    }
}

/// How far from singular the joint Jacobian was, and the damping that followed.
///
/// Like the outcomes below, a record to read, not to build (`#[non_exhaustive]`: fields can
/// be added without breaking callers).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Conditioning {
    /// Smallest singular value of the task Jacobian `J` (3 x N for a position target, 6 x N
    /// with rows 3-5 scaled by [`CompensateOptions::rotation_scale_mm`] for a pose target;
    /// prismatic columns scaled by the same length; columns of joints held at a limit
    /// removed), in mm per rad. 0 when `J J^T` is numerically singular. A certified lower
    /// bound or an estimate, as [`sigma_min_kind`](Self::sigma_min_kind) says (see
    /// [`CompensateOptions::estimate_sigma_min`]).
    pub sigma_min: f64,
    /// How [`sigma_min`](Self::sigma_min) was obtained.
    pub sigma_min_kind: SigmaMinKind,
    /// Yoshikawa's manipulability `sqrt(det(J J^T))` (`sqrt(det(J^T J))` with fewer joints
    /// than equations); 0 when numerically singular.
    pub manipulability: f64,
    /// The damping `lambda` (mm per rad) of the step; 0 for a plain Newton step.
    pub damping: f64,
}

/// How [`Conditioning::sigma_min`] was obtained, `M` being the number of task rows (3 or 6).
///
/// The two lie on either side of the true `sigma`, within a factor `sqrt(M)` of it (up to
/// rounding): `bound <= sigma <= estimate`, except for the estimate 0 of a numerically
/// singular `J J^T`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum SigmaMinKind {
    /// The certified lower bound `1 / sqrt(trace((J J^T)^-1))` (`J^T J` with fewer joints than
    /// equations), which comes with the factorisation: never above the true value, at least
    /// `1 / sqrt(M)` times it. Reported when it clears
    /// [`singular_threshold`](CompensateOptions::singular_threshold) (then no damping is
    /// needed), unless [`estimate_sigma_min`](CompensateOptions::estimate_sigma_min) is set.
    LowerBound,
    /// Estimated by power iteration on `(J J^T)^-1` (see the [module docs](self)): never below
    /// the true value and at most `sqrt(M)` times it; accurate near a singularity (within 1e-7
    /// relative measured on the ZU18), less so where the two smallest singular values are
    /// close (up to 39 % above measured for a position target). Reported where the bound is
    /// below the threshold (whether or not the step was then damped), and everywhere with
    /// [`estimate_sigma_min`](CompensateOptions::estimate_sigma_min). Also the kind of an
    /// exact 0 (numerically singular).
    Estimate,
}

/// The outcome of [`compensate()`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Compensation<const N: usize> {
    /// The compensated joint values (rad or mm): the best iterate found.
    pub q: JointVector<N>,
    /// Steps taken, Newton and chord (0 when the start already met the tolerances).
    pub iterations: usize,
    /// Position residual `|target - p(q)|` (mm) at `q`, on the calibrated model.
    pub residual_mm: f64,
    /// Rotation angle (rad) between target and reached orientation at `q`; 0 for a position
    /// target.
    pub residual_rad: f64,
    /// Whether both residuals are within the tolerances.
    pub converged: bool,
    /// Singularity measures of the joint Jacobian at the last step (at the start when no step
    /// was needed).
    pub conditioning: Conditioning,
    /// The largest damping used by any step (0: plain Newton throughout).
    pub max_damping: f64,
    /// Joints that a step took to a limit and that were held there.
    pub at_limit: [bool; N],
}

impl<const N: usize> Compensation<N> {
    /// Whether any step was damped (the Jacobian came close to singular).
    pub fn damped(&self) -> bool {
        self.max_damping > 0.0
    }

    /// `Ok(self)` when converged, else [`Error::CompensationNotConverged`] with the residuals.
    pub fn converged_or_err(self) -> Result<Self, Error> {
        if self.converged {
            Ok(self)
        } else {
            Err(Error::CompensationNotConverged {
                iterations: self.iterations,
                residual_mm: self.residual_mm,
                residual_rad: self.residual_rad,
            })
        }
    }
}

/// The outcome of [`FirstOrder::compensate`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct FirstOrderCompensation<const N: usize> {
    /// The compensated joint values (rad or mm).
    pub q: JointVector<N>,
    /// Singularity measures of the nominal joint Jacobian at `q_nom`.
    pub conditioning: Conditioning,
}

/// Solves `FK_calibrated(q) = target` from `q_start` by Newton / damped least squares.
///
/// `calibrated` is the real robot's model; `q_start` is normally the nominal command `q_nom`
/// (see [`Compensator`] to have the target computed from the nominal model). The method, the
/// damping and the joint-limit handling are described in the [module docs](self).
///
/// Errors: [`Error::InvalidOption`], [`Error::NonFiniteJointValue`], [`Error::NonFiniteTarget`],
/// [`Error::StartOutsideLimits`] on bad input; [`Error::TargetOutsideLimits`] when the target
/// is out of reach within the joint limits. Not converging is not an error (see
/// [`Compensation::converged`]).
pub fn compensate<K, const N: usize, const P: usize>(
    calibrated: &K,
    target: &Target,
    q_start: &JointVector<N>,
    options: &CompensateOptions,
) -> Result<Compensation<N>, Error>
where
    K: Kinematics<N, P> + ?Sized,
{
    options.validate()?;
    solve(calibrated, target, q_start, options)
}

/// [`compensate()`] with the options already checked.
fn solve<K, const N: usize, const P: usize>(
    calibrated: &K,
    target: &Target,
    q_start: &JointVector<N>,
    options: &CompensateOptions,
) -> Result<Compensation<N>, Error>
where
    K: Kinematics<N, P> + ?Sized,
{
    if !target.is_finite() {
        return Err(Error::NonFiniteTarget);
    }
    let limits = calibrated.joint_limits();
    check_start(q_start, &limits)?;
    let scale = options.rotation_scale_mm;
    match target {
        Target::Position(t) => newton::<N, 3>(
            q_start,
            &limits,
            options,
            options.tol_mm,
            |q| {
                let e = t - calibrated.position(q);
                (e, float::norm(&e), 0.0)
            },
            |q, jj| {
                let pose = calibrated.joint_jacobian_into(q, jj);
                let e = t - pose.translation.vector;
                (e, float::norm(&e), 0.0)
            },
            |jj, dq, _| second_order(jj, dq).0 * 0.5,
        ),
        Target::Pose(t) => {
            let pose_residual = |pose: &IsometryMatrix3<f64>| {
                let ep = t.translation.vector - pose.translation.vector;
                let er = rotation_error(t.rotation.matrix(), pose.rotation.matrix());
                let e = SVector::<f64, 6>::new(
                    ep.x,
                    ep.y,
                    ep.z,
                    er.x * scale,
                    er.y * scale,
                    er.z * scale,
                );
                (e, float::norm(&ep), float::norm(&er))
            };
            newton::<N, 6>(
                q_start,
                &limits,
                options,
                options.tol_mm.min(options.tol_rad * scale),
                |q| pose_residual(&calibrated.pose(q)),
                |q, jj| pose_residual(&calibrated.joint_jacobian_into(q, jj)),
                |jj, dq, e| {
                    // e_r(q + dq) = log(exp(e_r) exp(-phi)) = e_r - phi - e_r x phi / 2 + O(3)
                    // (Baker-Campbell-Hausdorff), phi = W dq + b / 2 + O(3).
                    let (a, b, w_dq) = second_order(jj, dq);
                    let er = e.fixed_rows::<3>(3) / scale;
                    let mut c = SVector::<f64, 6>::zeros();
                    c.fixed_rows_mut::<3>(0).copy_from(&(a * 0.5));
                    c.fixed_rows_mut::<3>(3)
                        .copy_from(&((b + er.cross(&w_dq)) * (0.5 * scale)));
                    c
                },
            )
        }
    }
}

/// The second-order terms of a serial chain's forward kinematics along a joint step `dq`, from
/// its joint Jacobian `jj` at `q` alone: `p(q + dq) = p + V dq + a / 2 + O(dq^3)` and
/// `R(q + dq) = exp(W dq + b / 2 + O(dq^3)) R` (rows 0-2 of `jj` are `V`, rows 3-5 `W`);
/// returned as `(a, b, W dq)`, the last a by-product (summed from the last joint to the first).
///
/// Column `i` is `(v_i, w_i)` = `(z_i x (p - o_i), z_i)` for a revolute joint, `(z_i, 0)` for a
/// prismatic one, all in the measurement frame. Joint `j` moves everything after it, so
/// `d v_i / d q_j = w_min(i,j) x v_max(i,j)` and `a = sum_ij dq_i dq_j w_min(i,j) x v_max(i,j)
/// = sum_i dq_i w_i x (dq_i v_i + 2 sum_(j>i) dq_j v_j)`; the rotation is the product
/// `exp(dq_1 w_1) ... exp(dq_N w_N)` with the axes at `q`, whose logarithm is `W dq + b / 2`
/// with `b = sum_(i<j) dq_i dq_j w_i x w_j` to second order (Baker-Campbell-Hausdorff). `O(N)`
/// cross products through suffix sums. For a [`Kinematics`] that is not such a chain the terms
/// are only an approximation; [`newton`] uses them as a predictor, so convergence does not
/// depend on them.
#[inline(always)]
fn second_order<const N: usize>(
    jj: &SMatrix<f64, 6, N>,
    dq: &JointVector<N>,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (mut sv, mut sw) = (Vector3::zeros(), Vector3::zeros());
    let (mut a, mut b) = (Vector3::zeros(), Vector3::zeros());
    for i in (0..N).rev() {
        let v: Vector3<f64> = jj.fixed_view::<3, 1>(0, i) * dq[i];
        let w: Vector3<f64> = jj.fixed_view::<3, 1>(3, i) * dq[i];
        a += w.cross(&(v + sv * 2.0));
        b += w.cross(&sw);
        sv += v;
        sw += w;
    }
    (a, b, sw)
}

/// Compensation of a nominal command: the target is the nominal model's tool position or pose at
/// `q_nom`, the calibrated model is solved for it from `q_nom`.
///
/// Built once (options checked), then one [`compensate`](Self::compensate) call per trajectory
/// row. The two models need the same joint count but may have different parameter layouts
/// (for example a calibrated model with a base transform).
#[derive(Clone, Copy, Debug)]
pub struct Compensator<'a, Kn: ?Sized, Kc: ?Sized> {
    nominal: &'a Kn,
    calibrated: &'a Kc,
    kind: TargetKind,
    options: CompensateOptions,
}

impl<'a, Kn: ?Sized, Kc: ?Sized> Compensator<'a, Kn, Kc> {
    /// A compensator matching `kind` (position or pose); fails on invalid `options`.
    pub fn new(
        nominal: &'a Kn,
        calibrated: &'a Kc,
        kind: TargetKind,
        options: CompensateOptions,
    ) -> Result<Self, Error> {
        options.validate()?;
        Ok(Compensator {
            nominal,
            calibrated,
            kind,
            options,
        })
    }

    /// The options in use.
    pub fn options(&self) -> &CompensateOptions {
        &self.options
    }

    /// The target of `q_nom`: the nominal model's tool position or pose there.
    pub fn target<const N: usize, const PN: usize>(&self, q_nom: &JointVector<N>) -> Target
    where
        Kn: Kinematics<N, PN>,
    {
        Target::reached_by(self.nominal, q_nom, self.kind)
    }

    /// The compensated command for the nominal command `q_nom` (see [`compensate()`]).
    pub fn compensate<const N: usize, const PN: usize, const PC: usize>(
        &self,
        q_nom: &JointVector<N>,
    ) -> Result<Compensation<N>, Error>
    where
        Kn: Kinematics<N, PN>,
        Kc: Kinematics<N, PC>,
    {
        if let Some(i) = q_nom.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFiniteJointValue { joint: i + 1 });
        }
        // The options were checked by `new`.
        solve(self.calibrated, &self.target(q_nom), q_nom, &self.options)
    }
}

/// First-order compensation from the nominal model and the identified deviation:
/// `q_cal = q_nom - J_nom^+ (J_err dx)` (see the [module docs](self) for the error bound).
///
/// One identification-Jacobian evaluation of the nominal model per call, no iteration, no
/// calibrated forward kinematics.
#[derive(Clone, Copy, Debug)]
pub struct FirstOrder<'a, K: ?Sized, const N: usize, const P: usize> {
    nominal: &'a K,
    dx: ParamVector<P>,
    /// Parameter that `q_i` adds to (theta_i or d_i) and its column of the identification
    /// Jacobian, which is `d pose / d q_i`.
    columns: [(ParamKind, Option<usize>); N],
    kind: TargetKind,
    options: CompensateOptions,
}

impl<'a, K, const N: usize, const P: usize> FirstOrder<'a, K, N, P>
where
    K: Kinematics<N, P> + ?Sized,
{
    /// Prepares the compensation of `nominal` towards the identified parameter vector
    /// `calibrated` (same layout): `dx = calibrated - nominal.params()`.
    ///
    /// Fails on invalid `options` and with [`Error::NonFiniteParam`] on a NaN or infinite entry.
    pub fn new(
        nominal: &'a K,
        calibrated: &ParamVector<P>,
        kind: TargetKind,
        options: CompensateOptions,
    ) -> Result<Self, Error> {
        options.validate()?;
        if let Some(index) = calibrated.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFiniteParam { index });
        }
        Ok(FirstOrder {
            nominal,
            dx: calibrated - nominal.params(),
            columns: joint_param_columns(nominal, &JointVector::<N>::zeros()),
            kind,
            options,
        })
    }

    /// The identified deviation `dx` (mm and rad, parameter layout order).
    pub fn deviation(&self) -> &ParamVector<P> {
        &self.dx
    }

    /// The first-order compensated command for `q_nom`.
    ///
    /// Errors: [`Error::NonFiniteJointValue`], [`Error::StartOutsideLimits`] on bad input,
    /// [`Error::TargetOutsideLimits`] when the corrected command leaves the limits.
    pub fn compensate(&self, q_nom: &JointVector<N>) -> Result<FirstOrderCompensation<N>, Error> {
        let limits = self.nominal.joint_limits();
        check_start(q_nom, &limits)?;
        let step = match self.kind {
            TargetKind::Position => {
                let (_, jp) = self.nominal.position_jacobian(q_nom);
                let e = -(jp * self.dx);
                let mut j = match self.select(&jp) {
                    Some(j) => j,
                    None => self
                        .nominal
                        .joint_jacobian(q_nom)
                        .1
                        .fixed_rows::<3>(0)
                        .into_owned(),
                };
                self.scale_prismatic(&mut j);
                factor(&j, &self.options, self.options.estimate_sigma_min)
                    .map(|f| (f.solve(&j, &e), f.conditioning))
            }
            TargetKind::Pose => {
                let scale = self.options.rotation_scale_mm;
                let (_, jp) = self.nominal.pose_jacobian(q_nom);
                let mut e = -(jp * self.dx);
                e.fixed_rows_mut::<3>(3).scale_mut(scale);
                let mut j = match self.select(&jp) {
                    Some(j) => j,
                    None => self.nominal.joint_jacobian(q_nom).1,
                };
                j.fixed_rows_mut::<3>(3).scale_mut(scale);
                self.scale_prismatic(&mut j);
                factor(&j, &self.options, self.options.estimate_sigma_min)
                    .map(|f| (f.solve(&j, &e), f.conditioning))
            }
        };
        // A singular Jacobian with damping off: no correction can be computed.
        let (dq, conditioning) = step.unwrap_or((
            JointVector::<N>::zeros(),
            Conditioning {
                sigma_min: 0.0,
                sigma_min_kind: SigmaMinKind::Estimate,
                manipulability: 0.0,
                damping: 0.0,
            },
        ));
        let mut q = q_nom + dq;
        for (i, (kind, _)) in self.columns.iter().enumerate() {
            if *kind == ParamKind::D {
                q[i] += dq[i] * (self.options.rotation_scale_mm - 1.0);
            }
        }
        for (i, l) in limits.iter().enumerate() {
            if q[i] < l[0] || q[i] > l[1] {
                return Err(Error::TargetOutsideLimits {
                    joint: i + 1,
                    value: q[i],
                    lower: l[0],
                    upper: l[1],
                });
            }
        }
        Ok(FirstOrderCompensation { q, conditioning })
    }

    /// The joint columns of an identification Jacobian, when every joint has its parameter.
    fn select<const M: usize>(&self, jp: &SMatrix<f64, M, P>) -> Option<SMatrix<f64, M, N>> {
        let mut j = SMatrix::<f64, M, N>::zeros();
        for (i, (_, c)) in self.columns.iter().enumerate() {
            j.set_column(i, &jp.column((*c)?));
        }
        Some(j)
    }

    /// Prismatic columns times `rotation_scale_mm`, as in [`compensate()`].
    fn scale_prismatic<const M: usize>(&self, j: &mut SMatrix<f64, M, N>) {
        for (i, (kind, _)) in self.columns.iter().enumerate() {
            if *kind == ParamKind::D {
                j.column_mut(i).scale_mut(self.options.rotation_scale_mm);
            }
        }
    }
}

/// `q` is finite and inside the limits.
fn check_start<const N: usize>(q: &JointVector<N>, limits: &[[f64; 2]; N]) -> Result<(), Error> {
    // The usual case without a branch per joint; the loop below names the first bad joint.
    let ok = limits.iter().zip(q.iter()).fold(true, |ok, (l, v)| {
        ok & v.is_finite() & (*v >= l[0]) & (*v <= l[1])
    });
    if ok {
        return Ok(());
    }
    for (i, l) in limits.iter().enumerate() {
        let value = q[i];
        if !value.is_finite() {
            return Err(Error::NonFiniteJointValue { joint: i + 1 });
        }
        if value < l[0] || value > l[1] {
            return Err(Error::StartOutsideLimits {
                joint: i + 1,
                value,
                lower: l[0],
                upper: l[1],
            });
        }
    }
    Ok(())
}

/// The Newton / damped least-squares loop on a task of `M` equations (`M = 3`: position rows
/// of the joint Jacobian; `M = 6`: all rows, rotation rows times `rotation_scale_mm`).
///
/// `residual(q)` returns the (scaled) residual and the position (mm) and rotation (rad)
/// residual norms; `linearise(q, jj)` the same, writing the joint Jacobian into `jj`;
/// `correction(jj, dq, e)` half the second-order term of the (scaled) task at `q` along the
/// joint step `dq` (see [`second_order`]). `tol` is the scaled-residual level below which the
/// next point is predicted converged.
///
/// An undamped step with a fresh Jacobian is a second-order one (`J dq = e - c(dq_Newton)`,
/// kept at `J dq = e` when `|c|` is below a tenth of `tol`),
/// after which the next point gets a fresh Jacobian again unless the predicted residual
/// `|c|^2 / |e|` is below `tol`, when only a forward kinematics checks it; a step from such a
/// check (or from a damped Newton step) reuses the factorisation (a chord step).
#[inline(always)]
fn newton<const N: usize, const M: usize>(
    q_start: &JointVector<N>,
    limits: &[[f64; 2]; N],
    options: &CompensateOptions,
    tol: f64,
    residual: impl Fn(&JointVector<N>) -> (SVector<f64, M>, f64, f64),
    linearise: impl Fn(&JointVector<N>, &mut SMatrix<f64, 6, N>) -> (SVector<f64, M>, f64, f64),
    correction: impl Fn(&SMatrix<f64, 6, N>, &JointVector<N>, &SVector<f64, M>) -> SVector<f64, M>,
) -> Result<Compensation<N>, Error> {
    let scale = options.rotation_scale_mm;
    let mut q = *q_start;
    let mut free = [true; N];
    // First joint stopped at a limit: (index, value it wanted).
    let mut stopped: Option<(usize, f64)> = None;
    let mut conditioning = None;
    let mut max_damping: f64 = 0.0;
    let mut iterations = 0;
    let mut best = (f64::INFINITY, q, f64::INFINITY, f64::INFINITY);
    // The joint Jacobian of the last fresh linearisation, the task Jacobian made from it
    // (scaled, held joints zeroed), its column factors, and (`lin`: which slot) its factor.
    // Both matrices are written whole before they are read (the first pass linearises): NaN
    // stores, not a zeroing (a `memset` call per matrix).
    let mut jj = SMatrix::<f64, 6, N>::from_element(f64::NAN);
    let mut j = SMatrix::<f64, M, N>::from_element(f64::NAN);
    let mut col = JointVector::<N>::from_element(1.0);
    // Whether `col` is set: a joint's kind does not change, so the first linearisation tells.
    let mut kinds_known = false;
    // Two factors: a new one is made in place in the slot not holding the current one (the
    // current one's conditioning is still needed when the new one fails).
    let mut slots = [Factor::<M, N>::empty(), Factor::<M, N>::empty()];
    let mut lin: Option<usize> = None;
    let mut fresh_next = true;
    // Whether `conditioning` is that of the factorisation in `lin`.
    let mut last_step_conditioning = false;
    loop {
        let fresh = fresh_next || lin.is_none();
        let (e, pos, rot) = if fresh {
            let (e, pos, rot) = linearise(&q, &mut jj);
            // The task Jacobian: prismatic columns times `scale` (so that a prismatic joint's
            // motion is measured in units of `scale` mm, as rotations are; the joint step is
            // the solved one times that factor), rotation rows times `scale`, held joints'
            // columns zero. A prismatic column is recognised by its zero rotation part (a
            // revolute one's is the unit joint axis), at the first linearisation.
            if !kinds_known {
                for c in 0..N {
                    let prismatic = jj.fixed_view::<3, 1>(3, c).norm_squared() < 0.25;
                    col[c] = if prismatic { scale } else { 1.0 };
                }
                kinds_known = true;
            }
            for c in 0..N {
                let f = if free[c] { col[c] } else { 0.0 };
                // Row factors of the column (one multiplication per entry, vectorisable).
                let rows: [f64; M] = core::array::from_fn(|r| if r < 3 { f } else { f * scale });
                for r in 0..M {
                    j[(r, c)] = jj[(r, c)] * rows[r];
                }
            }
            let converged = pos <= options.tol_mm && rot <= options.tol_rad;
            if converged || iterations >= options.max_iter || !float::norm(&e).is_finite() {
                if conditioning.is_none() {
                    // No step taken: report the conditioning here.
                    conditioning =
                        factor(&j, options, options.estimate_sigma_min).map(|f| f.conditioning);
                }
            } else {
                let k = lin.map_or(0, |c| 1 - c);
                let ok = slots[k].refactor(&j, options, false);
                if let (false, true, Some(c)) = (ok, last_step_conditioning, lin) {
                    // Singular with damping off: the iteration ends with the last step's.
                    conditioning = Some(slots[c].final_conditioning(options));
                    last_step_conditioning = false;
                }
                lin = ok.then_some(k);
            }
            (e, pos, rot)
        } else {
            residual(&q)
        };
        let r = float::norm(&e);
        if !r.is_finite() {
            break;
        }
        if r < best.0 {
            best = (r, q, pos, rot);
        }
        if (pos <= options.tol_mm && rot <= options.tol_rad) || iterations >= options.max_iter {
            break;
        }
        if N >= M && free.iter().filter(|f| **f).count() < M {
            // Fewer free joints than equations: the target needs the joints held at limits.
            break;
        }
        let Some(f) = lin.map(|c| &slots[c]) else {
            // Singular with damping off: no step can be computed.
            break;
        };
        let mut dq = f.solve(&j, &e);
        fresh_next = true;
        if fresh {
            // Estimated once the loop ends if the options ask for it: see `final_conditioning`.
            conditioning = Some(f.conditioning);
            last_step_conditioning = true;
            max_damping = max_damping.max(f.conditioning.damping);
            if f.conditioning.damping > 0.0 {
                // Damped: the next step reuses this factorisation.
                fresh_next = false;
            } else {
                // Held joints have zero columns, hence zero steps.
                let c = correction(&jj, &dq.component_mul(&col), &e);
                let cn = float::norm(&c);
                // A predictor only: skipped when it is not small against the residual, and not
                // solved for when it is below a tenth of the tolerance (it would change the
                // residual at the next point by about its size).
                if cn < 0.5 * r {
                    if cn > 0.1 * tol {
                        dq = f.solve(&j, &(e - c));
                    }
                    // Third-order remainder, estimated from the ratio of the terms.
                    fresh_next = cn * cn > tol * r;
                }
            }
        }
        // A step longer than `max_step` (in solved units) is shortened; its second-order
        // prediction no longer holds, so the next step linearises afresh.
        // (Only looked at when bounded: compensation's steps are not, and skip the scan.)
        if options.max_step < f64::INFINITY {
            let longest = dq.iter().fold(0.0f64, |m, v| m.max(libm::fabs(*v)));
            if longest > options.max_step {
                dq *= options.max_step / longest;
                fresh_next = true;
            }
        }
        let mut next = q + dq.component_mul(&col);
        // Whether any joint is past a limit, without a branch per joint (held joints sit on
        // theirs, not past them); only then the joints are looked at one by one.
        let outside = limits
            .iter()
            .zip(next.iter())
            .fold(false, |o, (l, v)| o | (*v < l[0]) | (*v > l[1]));
        for (i, l) in limits.iter().enumerate().filter(|_| outside) {
            if free[i] && (next[i] < l[0] || next[i] > l[1]) {
                stopped.get_or_insert((i, next[i]));
                next[i] = next[i].clamp(l[0], l[1]);
                free[i] = false;
                // The held joint's column must leave the factorisation.
                fresh_next = true;
            }
        }
        q = next;
        iterations += 1;
    }
    if let (true, Some(c)) = (last_step_conditioning, lin) {
        conditioning = Some(slots[c].final_conditioning(options));
    }
    let (_, q, residual_mm, residual_rad) = best;
    let converged = residual_mm <= options.tol_mm && residual_rad <= options.tol_rad;
    if let (false, Some((i, value))) = (converged, stopped) {
        return Err(Error::TargetOutsideLimits {
            joint: i + 1,
            value,
            lower: limits[i][0],
            upper: limits[i][1],
        });
    }
    // None only when the Gram matrix was singular with damping off, or nothing was finite.
    let conditioning = conditioning.unwrap_or(Conditioning {
        sigma_min: 0.0,
        sigma_min_kind: SigmaMinKind::Estimate,
        manipulability: 0.0,
        damping: 0.0,
    });
    Ok(Compensation {
        q,
        iterations,
        residual_mm,
        residual_rad,
        converged,
        conditioning,
        max_damping,
        at_limit: free.map(|f| !f),
    })
}

/// `J J^T` (`M x M`), lower triangle.
#[inline(always)]
fn gram_rows<const M: usize, const N: usize>(j: &SMatrix<f64, M, N>) -> SMatrix<f64, M, M> {
    // Lower triangle only: the Cholesky factorisation reads no more. Started from the first
    // column's products rather than from zeros (no additions of zero).
    let mut g = SMatrix::<f64, M, M>::zeros();
    if N == 0 {
        return g;
    }
    for b in 0..M {
        let jb = j[(b, 0)];
        for a in b..M {
            g[(a, b)] = j[(a, 0)] * jb;
        }
    }
    for k in 1..N {
        for b in 0..M {
            let jb = j[(b, k)];
            for a in b..M {
                g[(a, b)] += j[(a, k)] * jb;
            }
        }
    }
    g
}

/// `J^T J` (`N x N`).
#[inline(always)]
fn gram_cols<const M: usize, const N: usize>(j: &SMatrix<f64, M, N>) -> SMatrix<f64, N, N> {
    let mut g = SMatrix::<f64, N, N>::zeros();
    for a in 0..N {
        for b in 0..=a {
            let s = j.column(a).dot(&j.column(b));
            g[(a, b)] = s;
            g[(b, a)] = s;
        }
    }
    g
}

/// `X^T (X v)` for a lower-triangular `X`: `g^-1 v`.
#[inline(always)]
fn inverse_apply<const D: usize>(x: &SMatrix<f64, D, D>, v: &SVector<f64, D>) -> SVector<f64, D> {
    let mut y = SVector::<f64, D>::zeros();
    for r in 0..D {
        let mut t = 0.0;
        for k in 0..=r {
            t += x[(r, k)] * v[k];
        }
        y[r] = t;
    }
    lower_tr_mul(x, &y)
}

/// `X^T y` for a lower-triangular `X` (dot products of its columns with `y`).
#[inline(always)]
fn lower_tr_mul<const D: usize>(x: &SMatrix<f64, D, D>, y: &SVector<f64, D>) -> SVector<f64, D> {
    let mut z = SVector::<f64, D>::zeros();
    for c in 0..D {
        let mut t = 0.0;
        for r in c..D {
            t += x[(r, c)] * y[r];
        }
        z[c] = t;
    }
    z
}

/// The diagonal of `g^-1 = X^T X` (column sums of squares of the lower-triangular `X`).
#[inline(always)]
fn inverse_diagonal<const D: usize>(x: &SMatrix<f64, D, D>) -> [f64; D] {
    core::array::from_fn(|c| {
        let mut t = 0.0;
        for r in c..D {
            t += x[(r, c)] * x[(r, c)];
        }
        t
    })
}

/// `sigma_min = sqrt(lambda_min(g))` of the Gram matrix `g` with inverse factor `x = L^-1`.
///
/// `lambda_min(g)` is `1 / lambda_max(g^-1)`, found by power iteration on `g^-1 = X^T X` (two
/// triangular products a step) from the column of `g^-1` with the largest diagonal entry, which
/// is already close to the weakest direction near a singularity. It stops when the Rayleigh
/// quotient changes by less than 1e-4 relative (at most 24 steps). The Rayleigh quotient never
/// exceeds `lambda_max(g^-1)`, so the estimate is never below the true `sigma_min` (up to
/// rounding); it starts at that diagonal entry, at least `lambda_max(g^-1) / D`, and power
/// steps never lower it, so the estimate is at most `sqrt(D)` times `sigma_min`.
///
/// When the start vector is nearly orthogonal to the weakest direction, the quotient can
/// settle near the next eigenvalue first: the unit test `sigma_min_matches_svd` measures the
/// error. (Lanczos steps from the same vector, exact for `D <= 4` and five times as accurate
/// for `D = 6`, cost more time on the ZU18; see `calib/RESULTS.md`.)
#[inline(always)]
fn sigma_min<const D: usize>(x: &SMatrix<f64, D, D>) -> f64 {
    let diag = inverse_diagonal(x);
    let mut k = 0;
    for (c, d) in diag.iter().enumerate() {
        if *d > diag[k] {
            k = c;
        }
    }
    // g^-1 e_k = X^T (X e_k), and X e_k is column k of X.
    let mut u = lower_tr_mul(x, &x.column(k).into_owned());
    let mut mu = 0.0;
    for _ in 0..24 {
        let nu2 = u.norm_squared();
        if !(nu2 > 0.0 && nu2.is_finite()) {
            break;
        }
        // Computed beside the product below, not after it: the chain from one step to the
        // next is the two triangular products and one multiplication.
        let inv = 1.0 / nu2;
        let y = inverse_apply(x, &u);
        // Rayleigh quotient of g^-1 at u.
        let next = u.dot(&y) * inv;
        let done = (next - mu).abs() <= 1e-4 * next;
        mu = next;
        let positive = mu > 0.0;
        if done || !positive {
            break;
        }
        // |y| is about mu |u|, so the norms alternate between |u| and mu / |u| (no square
        // root, no division on the chain).
        u = y * inv;
    }
    if mu > 0.0 && mu.is_finite() {
        crate::float::sqrt(1.0 / mu)
    } else {
        0.0
    }
}

/// The damping for a smallest singular value `sigma` (see the module docs).
fn damping_for(sigma: f64, options: &CompensateOptions) -> f64 {
    let s = options.singular_threshold;
    if sigma >= s {
        0.0
    } else {
        let ratio = sigma / s;
        options.damping * crate::float::sqrt((1.0 - ratio * ratio).max(0.0))
    }
}

/// The inverse Cholesky factor of the damped Gram matrix of a task Jacobian `J`, and the
/// conditioning of `J`.
struct Factor<const M: usize, const N: usize> {
    x: Gram<M, N>,
    /// When `sigma_min` is the lower bound `1 / sqrt(trace(g^-1))`, the step is undamped and
    /// `x` is the undamped factor.
    conditioning: Conditioning,
}

/// Inverse factor `X = L^-1` of `J J^T + lambda^2 I = L L^T` (at least as many joints as
/// equations) or of `J^T J + lambda^2 I`.
enum Gram<const M: usize, const N: usize> {
    Row(SMatrix<f64, M, M>),
    Col(SMatrix<f64, N, N>),
}

impl<const M: usize, const N: usize> Factor<M, N> {
    /// Storage for [`refactor`](Self::refactor), not yet a factor.
    #[inline(always)]
    fn empty() -> Self {
        // NaN, never read before it is written (and filled with stores: zeros would be a
        // `memset` call per matrix).
        Factor {
            x: if N >= M {
                Gram::Row(SMatrix::from_element(f64::NAN))
            } else {
                Gram::Col(SMatrix::from_element(f64::NAN))
            },
            conditioning: Conditioning {
                sigma_min: 0.0,
                sigma_min_kind: SigmaMinKind::Estimate,
                manipulability: 0.0,
                damping: 0.0,
            },
        }
    }

    /// Factors the Gram matrix of `j` in place and chooses the damping (see [`factor_gram`]);
    /// `false` when it is singular and damping is off (`self` is then no factor).
    #[inline(always)]
    fn refactor(
        &mut self,
        j: &SMatrix<f64, M, N>,
        options: &CompensateOptions,
        estimate: bool,
    ) -> bool {
        let (sigma_min, sigma_min_kind, manipulability, damping, ok) = match &mut self.x {
            Gram::Row(x) => factor_gram(&gram_rows(j), options, estimate, x),
            Gram::Col(x) => factor_gram(&gram_cols(j), options, estimate, x),
        };
        self.conditioning = Conditioning {
            sigma_min,
            sigma_min_kind,
            manipulability,
            damping,
        };
        ok
    }

    /// The damped least-squares step for `J dq = e`: minimum norm
    /// `J^T (J J^T + lambda^2 I)^-1 e`, or `(J^T J + lambda^2 I)^-1 J^T e`.
    #[inline(always)]
    fn solve(&self, j: &SMatrix<f64, M, N>, e: &SVector<f64, M>) -> JointVector<N> {
        match &self.x {
            Gram::Row(x) => j.tr_mul(&inverse_apply(x, e)),
            Gram::Col(x) => inverse_apply(x, &j.tr_mul(e)),
        }
    }

    /// The conditioning to report: with `sigma_min` estimated (see [`sigma_min`]) if it was
    /// only bounded and the options ask for the estimate.
    fn final_conditioning(&self, options: &CompensateOptions) -> Conditioning {
        let mut c = self.conditioning;
        if options.estimate_sigma_min && c.sigma_min_kind == SigmaMinKind::LowerBound {
            c.sigma_min = match &self.x {
                Gram::Row(x) => sigma_min(x),
                Gram::Col(x) => sigma_min(x),
            };
            c.sigma_min_kind = SigmaMinKind::Estimate;
        }
        c
    }
}

/// Factors the Gram matrix `g` (`D x D`, lower triangle): `(sigma, kind, manipulability,
/// lambda, ok)`, with `x` the inverse factor of `g + lambda^2 I`; `ok` false when that is
/// singular (damping off).
///
/// `sigma_min^2 = lambda_min(g) >= 1 / trace(g^-1)`: when that bound is at least the
/// threshold, no damping is needed and `sigma` is the bound, or with `estimate` (for the
/// report only) estimated by [`sigma_min`]; otherwise it is estimated, and the damping follows
/// from the estimate.
#[inline(always)]
fn factor_gram<const D: usize>(
    g: &SMatrix<f64, D, D>,
    options: &CompensateOptions,
    estimate: bool,
    x: &mut SMatrix<f64, D, D>,
) -> (f64, SigmaMinKind, f64, f64, bool) {
    let Some(manipulability) = inverse_factor_into(g, 0.0, x) else {
        // Numerically singular.
        let lambda = damping_for(0.0, options);
        let ok = lambda > 0.0 && inverse_factor_into(g, lambda * lambda, x).is_some();
        return (0.0, SigmaMinKind::Estimate, 0.0, lambda, ok);
    };
    // trace(g^-1) = |X|_F^2.
    let mut trace = 0.0;
    for c in 0..D {
        for r in c..D {
            trace += x[(r, c)] * x[(r, c)];
        }
    }
    let bound = crate::float::sqrt(1.0 / trace);
    if bound >= options.singular_threshold {
        // No damping, whatever is reported.
        return if estimate {
            (
                sigma_min(x),
                SigmaMinKind::Estimate,
                manipulability,
                0.0,
                true,
            )
        } else {
            (bound, SigmaMinKind::LowerBound, manipulability, 0.0, true)
        };
    }
    let sigma = sigma_min(x);
    let lambda = damping_for(sigma, options);
    let ok = lambda <= 0.0 || inverse_factor_into(g, lambda * lambda, x).is_some();
    (sigma, SigmaMinKind::Estimate, manipulability, lambda, ok)
}

/// Factors the Gram matrix of `j` and chooses the damping (see [`factor_gram`]); `None` when it
/// is singular and damping is off.
#[inline(always)]
fn factor<const M: usize, const N: usize>(
    j: &SMatrix<f64, M, N>,
    options: &CompensateOptions,
    estimate: bool,
) -> Option<Factor<M, N>> {
    let mut f = Factor::empty();
    f.refactor(j, options, estimate).then_some(f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::rotation_vector;

    /// Checks [`second_order`] at `q` along `dir`: what remains of the forward kinematics after
    /// the linear and second-order terms is third order in the step.
    fn check_second_order<const N: usize, const P: usize>(
        chain: &crate::MdhChain<N, P>,
        q: JointVector<N>,
        dir: JointVector<N>,
        rotation: bool,
    ) {
        use crate::Kinematics;
        let (pose, jj) = chain.joint_jacobian(&q);
        let mut last = (0.0, 0.0);
        for (k, h) in [1e-2, 5e-3].into_iter().enumerate() {
            let dq = dir * h;
            let (a, b, _) = second_order(&jj, &dq);
            let moved = chain.pose(&(q + dq));
            let dp = moved.translation.vector - pose.translation.vector;
            let second_p = dp - jj.fixed_rows::<3>(0) * dq;
            let phi =
                rotation_vector(&(moved.rotation.matrix() * pose.rotation.matrix().transpose()));
            let second_r = phi - jj.fixed_rows::<3>(3) * dq;
            let rem_p = (second_p - a * 0.5).norm();
            let rem_r = (second_r - b * 0.5).norm();
            // The second-order terms are what remains after the linear ones, up to O(h^3).
            assert!(
                rem_p < 0.05 * second_p.norm(),
                "h {h}: {rem_p} vs {}",
                second_p.norm()
            );
            if rotation {
                assert!(
                    rem_r < 0.05 * second_r.norm(),
                    "h {h}: {rem_r} vs {}",
                    second_r.norm()
                );
            }
            if k == 1 {
                // Halving the step divides the third-order remainder by about 8.
                assert!(rem_p < last.0 / 6.0, "{rem_p} {last:?}");
                assert!(!rotation || rem_r < last.1 / 6.0, "{rem_r} {last:?}");
            }
            last = (rem_p, rem_r);
        }
    }

    /// [`second_order`] on a 4-joint arm with a prismatic joint, a base transform and a tilted
    /// tool (its axes make the rotation planar: position only), and on the ZU18.
    #[test]
    fn second_order_terms_match_forward_kinematics() {
        use crate::{MdhChain, MdhJoint, MdhModel, Pose6};
        let model = MdhModel::new(
            [
                MdhJoint::revolute_deg(0.0, 300.0, 0.0, 0.0, None, [-170.0, 170.0]),
                MdhJoint::prismatic_deg(50.0, 100.0, 90.0, 0.0, None, [0.0, 400.0]),
                MdhJoint::revolute_deg(200.0, 0.0, -90.0, 10.0, None, [-120.0, 120.0]),
                MdhJoint::revolute_deg(250.0, 20.0, 0.0, 0.0, Some(0.0), [-150.0, 150.0]),
            ],
            Pose6 {
                xyz: [30.0, -10.0, 60.0],
                rpy: [0.1, -0.2, 0.3],
            },
        )
        .with_base(Pose6 {
            xyz: [100.0, -50.0, 20.0],
            rpy: [0.2, 0.1, -0.4],
        });
        let chain = MdhChain::<4, 29>::new(model).expect("valid model");
        check_second_order(
            &chain,
            JointVector::<4>::from([0.3, 120.0, -0.7, 1.1]),
            JointVector::<4>::from([0.6, -40.0, 0.5, -0.8]),
            false,
        );
        let zu18 = crate::model::zu18_for_tests();
        let chain = MdhChain::<6, 32>::new(zu18).expect("valid model");
        check_second_order(
            &chain,
            JointVector::<6>::from([0.1, 0.9, -0.4, 0.3, 1.2, -0.7]),
            JointVector::<6>::from([0.7, -0.3, 0.5, 0.9, -0.6, 0.4]),
            true,
        );
    }

    #[test]
    fn options_are_checked() {
        let o = CompensateOptions {
            tol_mm: f64::NAN,
            ..Default::default()
        };
        assert!(matches!(
            o.validate(),
            Err(Error::InvalidOption {
                option: "tol_mm",
                ..
            })
        ));
        let o = CompensateOptions {
            damping: -1.0,
            ..Default::default()
        };
        assert!(matches!(
            o.validate(),
            Err(Error::InvalidOption {
                option: "damping",
                ..
            })
        ));
        // A scale whose square would overflow the Gram matrix.
        for o in [
            CompensateOptions {
                damping: 1e308,
                ..Default::default()
            },
            CompensateOptions {
                rotation_scale_mm: 1e300,
                ..Default::default()
            },
            CompensateOptions {
                singular_threshold: f64::INFINITY,
                ..Default::default()
            },
        ] {
            assert!(matches!(o.validate(), Err(Error::InvalidOption { .. })));
        }
        let o = CompensateOptions {
            damping: MAX_SCALE,
            ..Default::default()
        };
        assert!(o.validate().is_ok());
        assert!(CompensateOptions::default().validate().is_ok());
    }
}

#[cfg(test)]
mod sigma_tests {
    use super::*;
    use crate::rng::Rng;
    use crate::{Kinematics, MdhChain};

    /// Checks one estimate against the singular values `s` of `J`; returns its relative error
    /// when the weakest direction is well separated (`s_min <= 0.1 s_second`, near a
    /// singularity), else 0.
    ///
    /// Provable bounds: the Rayleigh quotient of `(J J^T)^-1` never exceeds its largest
    /// eigenvalue, so the estimate is never below `s_min`, up to the rounding of the
    /// factorisation (relative `cond(J J^T) eps`); and it starts at the largest diagonal entry
    /// of `(J J^T)^-1`, at least `1 / (D s_min^2)`, and power steps never lower it, so the
    /// estimate is at most `sqrt(D) s_min`.
    fn check_estimate<const D: usize>(estimate: f64, s: &SVector<f64, D>) -> f64 {
        let mut v: [f64; D] = s.clone_owned().into();
        v.sort_by(f64::total_cmp);
        let (lo, second, hi) = (v[0], v[1], v[D - 1]);
        let rounding = 64.0 * f64::EPSILON * (hi / lo) * (hi / lo);
        assert!(
            estimate >= lo * (1.0 - rounding),
            "{estimate} < {lo} ({rounding:e})"
        );
        let top = lo * crate::float::sqrt(D as f64) * (1.0 + rounding);
        assert!(estimate <= top, "{estimate} > sqrt({D}) {lo}");
        if lo <= 0.1 * second {
            (estimate - lo) / lo
        } else {
            0.0
        }
    }

    /// [`sigma_min`] against nalgebra's SVD on a perturbed ZU18, a third of the configurations
    /// near the wrist singularity (`|q5| < 0.02`), for the pose (6 x 6) and position (3 x 3)
    /// Gram matrices: within the provable bounds of `check_estimate` everywhere, and accurate
    /// near the singularity.
    #[test]
    fn sigma_min_matches_svd() {
        let mut chain = MdhChain::<6, 32>::new(crate::model::zu18_for_tests()).expect("valid");
        let x = crate::sim::preset_errors(&chain, &crate::sim::ErrorSizes::default(), 81);
        chain.set_params(&x).expect("finite");
        let mut rng = Rng::seed_from_u64(82);
        let limits = chain.joint_limits();
        let (mut near_pose, mut near_position) = (0.0f64, 0.0f64);
        let mut near = 0;
        for n in 0..3000 {
            let mut q = JointVector::<6>::from_fn(|i, _| rng.uniform(limits[i][0], limits[i][1]));
            if n % 3 == 0 {
                q[4] = rng.uniform(-0.02, 0.02);
            }
            let (_, mut j) = chain.joint_jacobian(&q);
            let jp = j.fixed_rows::<3>(0).into_owned();
            j.fixed_rows_mut::<3>(3).scale_mut(1000.0);
            let (xi, _) =
                crate::linalg::cholesky::factor_owned(&(j * j.transpose()), 0.0).expect("regular");
            let e = check_estimate(sigma_min(&xi), &j.svd(false, false).singular_values);
            near += usize::from(e > 0.0);
            near_pose = near_pose.max(e);
            let (xi, _) = crate::linalg::cholesky::factor_owned(&(jp * jp.transpose()), 0.0)
                .expect("regular");
            let e = check_estimate(sigma_min(&xi), &jp.svd(false, false).singular_values);
            near_position = near_position.max(e);
        }
        // Where the two smallest singular values are close (regular configurations) the power
        // iteration can stop between them (up to 39 % above s_min measured on this sample for
        // a position target, 1.1 % for a pose target); near a singularity, where damping and
        // the report matter, it is accurate: 9.8e-8 (pose) and 2.1e-9 (position) relative
        // measured over the 739 near-singular cases of this sample.
        assert!(near > 500, "{near} near-singular cases");
        assert!(
            near_pose < 1e-5 && near_position < 1e-5,
            "{near_pose:e} {near_position:e}"
        );
    }
}
