//! Local inverse kinematics: joint values at which a robot reaches a tool position or pose,
//! found from a start configuration.
//!
//! [`ik`] is the Newton / damped-least-squares solver of
//! [`compensate`](mod@crate::compensate) (one implementation: see its module docs for the
//! steps, the damping near singularities and the joint limits) with the options
//! [`CompensateOptions::IK`]: steps of at most 0.5 rad of joint motion, so that a start far
//! from the answer follows the linearisation instead of jumping across the workspace, up to
//! 100 of them, and damping only very near a singularity. It is local: it finds the solution
//! the start leads to (for a 6-joint arm, one of up to 16 branches; for 7 joints, the one the
//! minimum-norm steps lead to), or reports that it found none. No heap, no panics, `no_std`.
//!
//! Measured on every predefined robot (workspace test `ik_round_trips_on_every_predefined_robot`:
//! 500 goals away from singularities and limits, starts within a spread of each joint):
//! within 0.05 rad every position and pose target is reached; within 0.3 rad every position
//! target and 98.6-100 % of pose targets; within 1.5 rad 74.6-100 % and 76.0-93.8 %. A miss
//! is a path that crosses a singularity (a 6-joint wrist's `q5 = 0`) or ends at a limit or on
//! another branch: start near the answer (the current configuration of a trajectory, say).
//!
//! Units as everywhere: mm, rad, in the measurement frame (the robot base when the model has
//! no base transform); positions and poses of the tool point ([`Kinematics::pose`]).
//!
//! ```
//! use calib::compensate::{CompensateOptions, Target};
//! use calib::ik::ik;
//! use calib::{JointVector, Kinematics, MdhChain};
//! # let r = |a, d, alpha, beta, lo, hi| calib::MdhJoint::revolute_deg(a, d, alpha, 0.0, beta, [lo, hi]);
//! # let model = calib::MdhModel::new(
//! #     [r(0.0, 142.65, 0.0, None, -360.0, 360.0), r(0.0, -181.65, 90.0, None, -85.0, 265.0),
//! #      r(510.0, 0.0, 0.0, Some(0.0), -175.0, 175.0), r(400.0, 27.65, 0.0, Some(0.0), -85.0, 265.0),
//! #      r(0.0, 115.0, 90.0, None, -360.0, 360.0), r(0.0, 103.5, -90.0, None, -360.0, 360.0)],
//! #     calib::Pose6::translation(0.0, 0.0, 15.0));
//!
//! let zu18 = MdhChain::<6, 32>::new(model)?; // the ZU18 of the paper's Table 2
//! let goal = JointVector::<6>::from([0.4, 1.2, -0.9, 0.6, 1.0, -0.3]);
//! let target = Target::Pose(zu18.pose(&goal));
//! let start = JointVector::<6>::from([0.1, 1.5, -0.5, 0.2, 1.4, 0.2]);
//! let sol = ik(&zu18, &target, &start, &CompensateOptions::IK)?.converged_or_err()?;
//! assert!(sol.residual_mm < 1e-9 && sol.residual_rad < 1e-12);
//! assert!((zu18.pose(&sol.q).translation.vector - zu18.pose(&goal).translation.vector).norm() < 1e-9);
//! # Ok::<(), calib::Error>(())
//! ```

use crate::compensate::{compensate, CompensateOptions, Compensation, Target};
use crate::{Error, JointVector, Kinematics};

/// The outcome of [`ik`]: joint values, residuals, convergence, conditioning, damping and the
/// joints held at a limit (see [`Compensation`]).
pub type IkSolution<const N: usize> = Compensation<N>;

/// Joint values at which `robot` reaches `target`, from `start` (inside the joint limits).
///
/// Use [`CompensateOptions::IK`] (or a copy with other tolerances). Errors:
/// [`Error::InvalidOption`], [`Error::NonFiniteJointValue`], [`Error::NonFiniteTarget`],
/// [`Error::StartOutsideLimits`] on bad input; [`Error::TargetOutsideLimits`] when the steps
/// towards the target ran into a joint limit and the target could not be reached without it.
/// Not converging (a target out of reach, or a start that leads nowhere within
/// [`max_iter`](CompensateOptions::max_iter) steps) is not an error: see
/// [`Compensation::converged`] and [`Compensation::converged_or_err`].
pub fn ik<K, const N: usize, const P: usize>(
    robot: &K,
    target: &Target,
    start: &JointVector<N>,
    options: &CompensateOptions,
) -> Result<IkSolution<N>, Error>
where
    K: Kinematics<N, P> + ?Sized,
{
    compensate(robot, target, start, options)
}
