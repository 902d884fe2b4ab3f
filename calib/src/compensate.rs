//! Compensation: joint commands for which the calibrated robot reaches what the nominal model
//! promised.
//!
//! A controller plans with the nominal model: it sends `q_nom`, expecting the tool at
//! `target = FK_nominal(q_nom)`. The real robot is the calibrated model, and at `q_nom` its tool
//! is off by the identified errors (about a millimetre on an arm like the ZU18). Compensation
//! finds `q_cal` with `FK_calibrated(q_cal) = target`, near `q_nom`.
//!
//! | entry point | what it solves | cost on the ZU18 (median, see `benches/compensate.rs`) |
//! |---|---|---|
//! | [`Compensator::compensate`] | target from the nominal model at `q_nom`, then [`compensate()`] from `q_nom` | see the bench header |
//! | [`compensate()`] | Newton / damped least squares on the calibrated model to a given [`Target`] | |
//! | [`FirstOrder::compensate`] | one linearised step `q_nom - J_nom^+ (J_err dx)`, no calibrated model | |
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
//! [`Compensation::max_damping`]). `sigma` is estimated by inverse iteration on the Cholesky
//! factor of `J J^T` (warm-started from the previous step; within 2 % of the SVD value over the
//! near-singular and regular ZU18 configurations of the workspace test
//! `reported_sigma_min_matches_svd`, which is what the damping decision needs); the
//! manipulability `sqrt(det(J J^T))` comes from the same factor.
//!
//! **Steps.** A step with a fresh Jacobian (Newton) is followed by one that reuses its
//! factorisation at the new point (a chord step), and so on: Traub's two-step scheme, cubic
//! convergence per Jacobian, for the cost of one forward kinematics every other step. On the
//! ZU18 with errors of +-0.5 mm and +-0.1 deg, the 2-4 mm residual at `q_nom` drops to about
//! 5e-3 mm, 3e-5 mm and 1e-12 mm: three or four steps, two Jacobians.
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
//! No heap, no panics, `no_std`; every buffer is a fixed-size value on the stack. A Newton step
//! costs one [`Kinematics::joint_jacobian`] (one forward pass for
//! [`MdhChain`](crate::MdhChain)), one `M x M` (or `N x N`) Gram matrix, one or two Cholesky
//! factorisations and a few triangular solves for `sigma`; a chord step one forward kinematics
//! and two triangular solves. On the ZU18, callgrind counts about 13 000 instructions for a
//! pose compensation through [`Compensator`] (including the nominal forward kinematics of the
//! target) and 7 800 for a position one; see `benches/compensate.rs` for times.
//!
//! The large locals are the joint Jacobian (`6 N` f64: 288 bytes for `N = 6`), the Gram matrix
//! and its factor (`M^2` f64 each, 288 bytes for a pose target), and, in [`FirstOrder`], the
//! identification Jacobian (`6 P` f64, 1536 bytes for `P = 32`): a few KiB in all with the
//! kernels' frames. The workspace test `compensation_runs_on_a_small_stack` runs every entry
//! point on the ZU18 on a thread with a 32 KiB stack.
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

use nalgebra::{IsometryMatrix3, Matrix3, SMatrix, SVector, Vector3};

use crate::chain::{joint_param_columns, JointVector, Kinematics, ParamVector};
use crate::params::ParamKind;
use crate::Error;

/// Tolerances, iteration limit and damping of [`compensate()`] and [`FirstOrder`].
///
/// The defaults suit arms of about a metre (the ZU18): they reach rounding level away from
/// singularities in three to five steps, and start damping when a unit joint motion (1 rad) moves
/// the tool by less than 10 mm in some direction (then a millimetre of error would ask for
/// more than 6 degrees of joint motion).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompensateOptions {
    /// Position tolerance (mm) on `|target - p(q)|`. Default 1e-10; must be > 0.
    pub tol_mm: f64,
    /// Orientation tolerance (rad) on the rotation angle between target and reached
    /// orientation, pose targets only. Default 1e-13; must be > 0.
    pub tol_rad: f64,
    /// Most steps taken (Newton and chord steps alternate, see the module docs). Default 10.
    pub max_iter: usize,
    /// Largest damping `lambda` (mm per rad), reached at an exact singularity. Default 20; 0
    /// turns damping off (a singular step then ends the iteration); must be >= 0.
    pub damping: f64,
    /// Smallest singular value of the (scaled) joint Jacobian (mm per rad) below which damping
    /// starts. Default 10; must be >= 0.
    pub singular_threshold: f64,
    /// Length (mm) that turns rotations into mm for pose targets: the rotation residual (rad)
    /// and the rotation rows of the Jacobian are multiplied by it. It changes the damped step
    /// and `sigma`, not the converged answer. Default 1000; must be > 0.
    pub rotation_scale_mm: f64,
}

impl Default for CompensateOptions {
    fn default() -> Self {
        CompensateOptions {
            tol_mm: 1e-10,
            tol_rad: 1e-13,
            max_iter: 10,
            damping: 20.0,
            singular_threshold: 10.0,
            rotation_scale_mm: 1000.0,
        }
    }
}

impl CompensateOptions {
    /// Checks every field's range; [`Error::InvalidOption`] names the first one out of range.
    pub fn validate(&self) -> Result<(), Error> {
        let positive = [
            ("tol_mm", self.tol_mm),
            ("tol_rad", self.tol_rad),
            ("rotation_scale_mm", self.rotation_scale_mm),
        ];
        for (option, value) in positive {
            if !(value > 0.0 && value.is_finite()) {
                return Err(Error::InvalidOption { option, value });
            }
        }
        let non_negative = [
            ("damping", self.damping),
            ("singular_threshold", self.singular_threshold),
        ];
        for (option, value) in non_negative {
            if !(value >= 0.0 && value.is_finite()) {
                return Err(Error::InvalidOption { option, value });
            }
        }
        Ok(())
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

    fn is_finite(&self) -> bool {
        match self {
            Target::Position(p) => p.iter().all(|v| v.is_finite()),
            Target::Pose(t) => t
                .translation
                .vector
                .iter()
                .chain(t.rotation.matrix().iter())
                .all(|v| v.is_finite()),
        }
    }
}

/// How far from singular the joint Jacobian was, and the damping that followed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conditioning {
    /// Smallest singular value of the task Jacobian `J` (3 x N for a position target, 6 x N
    /// with rows 3-5 scaled by [`CompensateOptions::rotation_scale_mm`] for a pose target;
    /// prismatic columns scaled by the same length; columns of joints held at a limit
    /// removed), in mm per rad. 0 when `J J^T` is numerically singular. Estimated by inverse
    /// iteration, to a few per cent.
    pub sigma_min: f64,
    /// Yoshikawa's manipulability `sqrt(det(J J^T))` (`sqrt(det(J^T J))` with fewer joints
    /// than equations); 0 when numerically singular.
    pub manipulability: f64,
    /// The damping `lambda` (mm per rad) of the step; 0 for a plain Newton step.
    pub damping: f64,
}

/// The outcome of [`compensate()`].
#[derive(Clone, Copy, Debug, PartialEq)]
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
            |q| {
                let e = t - calibrated.position(q);
                (e, e.norm(), 0.0)
            },
            |q| {
                let (pose, jj) = calibrated.joint_jacobian(q);
                let e = t - pose.translation.vector;
                let col = prismatic_scale(&jj, scale);
                let j = scale_columns(jj.fixed_rows::<3>(0).into_owned(), &col);
                (e, j, col, e.norm(), 0.0)
            },
        ),
        Target::Pose(t) => {
            let pose_residual = |pose: &IsometryMatrix3<f64>| {
                let ep = t.translation.vector - pose.translation.vector;
                let er =
                    rotation_vector(&(t.rotation.matrix() * pose.rotation.matrix().transpose()));
                let mut e = SVector::<f64, 6>::zeros();
                e.fixed_rows_mut::<3>(0).copy_from(&ep);
                e.fixed_rows_mut::<3>(3).copy_from(&(er * scale));
                (e, ep.norm(), er.norm())
            };
            newton::<N, 6>(
                q_start,
                &limits,
                options,
                |q| pose_residual(&calibrated.pose(q)),
                |q| {
                    let (pose, mut jj) = calibrated.joint_jacobian(q);
                    let (e, pos, rot) = pose_residual(&pose);
                    let col = prismatic_scale(&jj, scale);
                    jj.fixed_rows_mut::<3>(3).scale_mut(scale);
                    (e, scale_columns(jj, &col), col, pos, rot)
                },
            )
        }
    }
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
                factor(&j, &self.options, &mut Warm::new())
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
                factor(&j, &self.options, &mut Warm::new())
                    .map(|f| (f.solve(&j, &e), f.conditioning))
            }
        };
        // A singular Jacobian with damping off: no correction can be computed.
        let (dq, conditioning) = step.unwrap_or((
            JointVector::<N>::zeros(),
            Conditioning {
                sigma_min: 0.0,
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

/// The factor of each joint's column of the task Jacobian: `scale` (mm) for a prismatic joint,
/// so that its motion is measured in units of `scale` mm as rotations are, 1 for a revolute
/// one; the joint step is the solved step times that factor. A prismatic column is recognised
/// in the joint Jacobian `jj` by its zero rotation part (a revolute column's is the unit joint
/// axis).
#[inline(always)]
fn prismatic_scale<const N: usize>(jj: &SMatrix<f64, 6, N>, scale: f64) -> [f64; N] {
    core::array::from_fn(|i| {
        if jj.fixed_view::<3, 1>(3, i).norm_squared() < 0.25 {
            scale
        } else {
            1.0
        }
    })
}

/// `j` with its columns multiplied by `col` (see [`prismatic_scale`]).
#[inline(always)]
fn scale_columns<const M: usize, const N: usize>(
    mut j: SMatrix<f64, M, N>,
    col: &[f64; N],
) -> SMatrix<f64, M, N> {
    for (i, c) in col.iter().enumerate() {
        if *c != 1.0 {
            j.column_mut(i).scale_mut(*c);
        }
    }
    j
}

/// `q` is finite and inside the limits.
fn check_start<const N: usize>(q: &JointVector<N>, limits: &[[f64; 2]; N]) -> Result<(), Error> {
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

/// The Newton / damped least-squares loop on a task of `M` equations.
///
/// `residual(q)` returns the (scaled) residual and the position (mm) and rotation (rad)
/// residual norms; `linearise(q)` the same plus the (scaled) task Jacobian and its column
/// factors (see [`prismatic_scale`]). Steps alternate between a fresh Jacobian (a Newton step)
/// and the same factorisation again at the new point (a chord step): Traub's two-step scheme,
/// cubic convergence per Jacobian, at the cost of a forward kinematics for every other step.
fn newton<const N: usize, const M: usize>(
    q_start: &JointVector<N>,
    limits: &[[f64; 2]; N],
    options: &CompensateOptions,
    residual: impl Fn(&JointVector<N>) -> (SVector<f64, M>, f64, f64),
    linearise: impl Fn(&JointVector<N>) -> (SVector<f64, M>, SMatrix<f64, M, N>, [f64; N], f64, f64),
) -> Result<Compensation<N>, Error> {
    let mut q = *q_start;
    let mut free = [true; N];
    // First joint stopped at a limit: (index, value it wanted).
    let mut stopped: Option<(usize, f64)> = None;
    let mut warm = Warm::new();
    let mut conditioning = None;
    let mut max_damping: f64 = 0.0;
    let mut iterations = 0;
    let mut best = (f64::INFINITY, q, f64::INFINITY, f64::INFINITY);
    // The linearisation in use: Jacobian (held joints zeroed), column factors, factor.
    let mut lin: Option<(SMatrix<f64, M, N>, [f64; N], Factor<M, N>)> = None;
    let mut fresh_next = true;
    loop {
        let (e, pos, rot, fresh) = if fresh_next || lin.is_none() {
            let (e, mut j, col, pos, rot) = linearise(&q);
            for (i, f) in free.iter().enumerate() {
                if !f {
                    j.column_mut(i).fill(0.0);
                }
            }
            let converged = pos <= options.tol_mm && rot <= options.tol_rad;
            if converged || iterations >= options.max_iter || !e.norm().is_finite() {
                if conditioning.is_none() {
                    // No step taken: report the conditioning here.
                    conditioning = factor(&j, options, &mut warm).map(|f| f.conditioning);
                }
            } else {
                lin = factor(&j, options, &mut warm).map(|f| (j, col, f));
            }
            (e, pos, rot, true)
        } else {
            let (e, pos, rot) = residual(&q);
            (e, pos, rot, false)
        };
        let r = e.norm();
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
        let Some((j, col, f)) = &lin else {
            // Singular with damping off: no step can be computed.
            break;
        };
        if fresh {
            conditioning = Some(f.conditioning);
            max_damping = max_damping.max(f.conditioning.damping);
        }
        let dq = f.solve(j, &e);
        let mut next = q + dq.component_mul(&JointVector::<N>::from(*col));
        fresh_next = !fresh;
        for (i, l) in limits.iter().enumerate() {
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

/// Start vectors of the inverse iterations, kept from one step to the next.
struct Warm<const M: usize, const N: usize> {
    row: SVector<f64, M>,
    col: SVector<f64, N>,
    /// Whether the vectors are still the arbitrary start (more iterations needed).
    cold: bool,
}

impl<const M: usize, const N: usize> Warm<M, N> {
    fn new() -> Self {
        // Any vector with a component along every eigenvector; irregular entries avoid
        // orthogonality to eigenvectors of symmetric configurations.
        let start = |i: usize| 1.0 + 0.37 * i as f64 + 0.11 * (i * i) as f64;
        Warm {
            row: SVector::from_fn(|i, _| start(i)),
            col: SVector::from_fn(|i, _| start(i)),
            cold: true,
        }
    }
}

/// `J J^T` (`M x M`).
#[inline(always)]
fn gram_rows<const M: usize, const N: usize>(j: &SMatrix<f64, M, N>) -> SMatrix<f64, M, M> {
    let mut g = SMatrix::<f64, M, M>::zeros();
    for a in 0..M {
        for b in 0..=a {
            let mut s = 0.0;
            for k in 0..N {
                s += j[(a, k)] * j[(b, k)];
            }
            g[(a, b)] = s;
            g[(b, a)] = s;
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

/// The lower Cholesky factor `L` (`g = L L^T`) of a small symmetric matrix `g` plus
/// `shift * I`; `None` unless positive definite.
///
/// A fixed-size, fully unrollable loop: for the 3 x 3 and 6 x 6 Gram matrices of compensation it
/// is several times cheaper than `nalgebra::Cholesky` (measured with callgrind), and this runs
/// up to `max_iter` times per control cycle.
#[inline(always)]
fn cholesky<const D: usize>(g: &SMatrix<f64, D, D>, shift: f64) -> Option<SMatrix<f64, D, D>> {
    let mut l = SMatrix::<f64, D, D>::zeros();
    for c in 0..D {
        let mut d = g[(c, c)] + shift;
        for k in 0..c {
            d -= l[(c, k)] * l[(c, k)];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let lcc = libm::sqrt(d);
        l[(c, c)] = lcc;
        let inv = 1.0 / lcc;
        for r in c + 1..D {
            let mut v = g[(r, c)];
            for k in 0..c {
                v -= l[(r, k)] * l[(c, k)];
            }
            l[(r, c)] = v * inv;
        }
    }
    Some(l)
}

/// Solves `L L^T x = b` with the factor of [`cholesky`].
#[inline(always)]
fn cholesky_solve<const D: usize>(l: &SMatrix<f64, D, D>, b: &SVector<f64, D>) -> SVector<f64, D> {
    let mut y = *b;
    for r in 0..D {
        let mut v = y[r];
        for k in 0..r {
            v -= l[(r, k)] * y[k];
        }
        y[r] = v / l[(r, r)];
    }
    for r in (0..D).rev() {
        let mut v = y[r];
        for k in r + 1..D {
            v -= l[(k, r)] * y[k];
        }
        y[r] = v / l[(r, r)];
    }
    y
}

/// `sigma_min` (square root of the smallest eigenvalue, by inverse iteration) and
/// manipulability (`sqrt(det g)`) of the Gram matrix `g` with factor `l`.
///
/// Cold, the iteration starts from `L^-T e_D` (the direction the last, smallest-by-construction
/// pivot stands for, a LINPACK-style start that is already close to the weakest direction near a
/// singularity); warm, from the previous step's vector `v`. It stops when the Rayleigh quotient
/// changes by less than 1e-4 relative (at most 24 iterations cold, 2 warm).
fn condition<const D: usize>(
    l: &SMatrix<f64, D, D>,
    v: &mut SVector<f64, D>,
    cold: bool,
) -> (f64, f64) {
    let mut manipulability = 1.0;
    for c in 0..D {
        manipulability *= l[(c, c)];
    }
    if cold {
        // Back substitution L^T x = e_D.
        let mut x = SVector::<f64, D>::zeros();
        x[D - 1] = 1.0;
        for r in (0..D).rev() {
            let mut t = x[r];
            for k in r + 1..D {
                t -= l[(k, r)] * x[k];
            }
            x[r] = t / l[(r, r)];
        }
        if x.iter().all(|t| t.is_finite()) {
            *v = x;
        }
    }
    let mut x = v.normalize();
    let mut lambda = f64::INFINITY;
    for _ in 0..if cold { 24 } else { 2 } {
        let y = cholesky_solve(l, &x);
        let ny2 = y.norm_squared();
        if !(ny2 > 0.0 && ny2.is_finite()) {
            break;
        }
        // Rayleigh quotient of g at y: y^T g y / y^T y = y^T x / y^T y.
        let next = x.dot(&y) / ny2;
        x = y / libm::sqrt(ny2);
        let done = (lambda - next).abs() <= 1e-4 * next;
        lambda = next;
        if done {
            break;
        }
    }
    *v = x;
    (libm::sqrt(lambda.max(0.0)), manipulability)
}

/// The damping for a smallest singular value `sigma` (see the module docs).
fn damping_for(sigma: f64, options: &CompensateOptions) -> f64 {
    let s = options.singular_threshold;
    if sigma >= s {
        0.0
    } else {
        let ratio = sigma / s;
        options.damping * libm::sqrt((1.0 - ratio * ratio).max(0.0))
    }
}

/// The Cholesky factor of the damped Gram matrix of a task Jacobian `J`, and the conditioning
/// of `J`.
struct Factor<const M: usize, const N: usize> {
    l: Gram<M, N>,
    conditioning: Conditioning,
}

/// Factor of `J J^T + lambda^2 I` (at least as many joints as equations) or of
/// `J^T J + lambda^2 I`.
enum Gram<const M: usize, const N: usize> {
    Row(SMatrix<f64, M, M>),
    Col(SMatrix<f64, N, N>),
}

impl<const M: usize, const N: usize> Factor<M, N> {
    /// The damped least-squares step for `J dq = e`: minimum norm
    /// `J^T (J J^T + lambda^2 I)^-1 e`, or `(J^T J + lambda^2 I)^-1 J^T e`.
    #[inline(always)]
    fn solve(&self, j: &SMatrix<f64, M, N>, e: &SVector<f64, M>) -> JointVector<N> {
        match &self.l {
            Gram::Row(l) => j.transpose() * cholesky_solve(l, e),
            Gram::Col(l) => cholesky_solve(l, &(j.transpose() * e)),
        }
    }
}

/// Factors the Gram matrix of `j`, estimating `sigma_min` and choosing the damping; `None`
/// when it is singular and damping is off.
fn factor<const M: usize, const N: usize>(
    j: &SMatrix<f64, M, N>,
    options: &CompensateOptions,
    warm: &mut Warm<M, N>,
) -> Option<Factor<M, N>> {
    let cold = core::mem::replace(&mut warm.cold, false);
    let (sigma_min, manipulability, lambda, l) = if N >= M {
        let g = gram_rows(j);
        let l = cholesky(&g, 0.0);
        let (sigma, m) = match &l {
            Some(l) => condition(l, &mut warm.row, cold),
            None => (0.0, 0.0),
        };
        let lambda = damping_for(sigma, options);
        let l = if lambda > 0.0 {
            cholesky(&g, lambda * lambda)
        } else {
            l
        };
        (sigma, m, lambda, l.map(Gram::Row))
    } else {
        let g = gram_cols(j);
        let l = cholesky(&g, 0.0);
        let (sigma, m) = match &l {
            Some(l) => condition(l, &mut warm.col, cold),
            None => (0.0, 0.0),
        };
        let lambda = damping_for(sigma, options);
        let l = if lambda > 0.0 {
            cholesky(&g, lambda * lambda)
        } else {
            l
        };
        (sigma, m, lambda, l.map(Gram::Col))
    };
    Some(Factor {
        l: l?,
        conditioning: Conditioning {
            sigma_min,
            manipulability,
            damping: lambda,
        },
    })
}

/// The rotation vector (axis times angle, rad) of the rotation matrix `r`, accurate for every
/// angle in `[0, pi]`.
fn rotation_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    // sin(angle) * axis, from the antisymmetric part.
    let w = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let s = w.norm();
    let c = 0.5 * (r.trace() - 1.0);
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
        let mut axis = b.column(k).normalize();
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
        assert!(CompensateOptions::default().validate().is_ok());
    }
}
