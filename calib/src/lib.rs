//! # calib: robot kinematic calibration
//!
//! A modified-DH (MDH) robot model with Hayati's beta on parallel axes, tool and optional base
//! parameters; forward kinematics and the analytic identification Jacobian of the perturbation
//! method (eqs. 7-12 of the adaptive-ridge calibration paper), in `no_std` and without heap
//! allocation.
//!
//! ## Conventions
//!
//! | quantity | unit / convention |
//! |---|---|
//! | lengths (`a`, `d`, tool and base translation, positions) | millimetres |
//! | angles (`alpha`, `theta`, `beta`, tool and base rotations, revolute `q`) | radians internally; degrees only in tables, files and reports |
//! | prismatic `q` | millimetres, added to `d_i` |
//! | link transform, [`BetaPlacement::Paper`] | `T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i + q_i) Tz(d_i) Ry(beta_i)` |
//! | link transform, [`BetaPlacement::Hayati`] | `T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Ry(beta_i) Rz(theta_i + q_i) Tz(d_i)` |
//! | tool and base transforms ([`Pose6`]) | `Trans(x, y, z) Rz(rz) Ry(ry) Rx(rx)` (URDF `xyz` / `rpy`) |
//! | forward kinematics | `T = T_base T_1 ... T_N T_tool`; the base maps the robot base into the measurement frame |
//! | pose Jacobian rows 3-5 | small rotation vector of the tool frame, in the measurement frame |
//!
//! The parameter vector layout (`a0, d1, alpha0, theta1, [beta1], ..., x_t, ..., rz_t,
//! [base_x, ..., base_rz]`) is documented in [`params`].
//!
//! ## Example: the JAKA ZU18 of the paper's Table 2
//!
//! ```
//! use calib::{Kinematics, MdhChain, MdhJoint, MdhModel, Pose6};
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
//! assert_eq!(zu18.param_count(), 32);
//! let chain = MdhChain::<6, 32>::new(zu18)?;
//!
//! let q = SVector::<f64, 6>::from([0.1, 0.9, -0.4, 0.3, 1.2, -0.7]);
//! let p = chain.position(&q); // mm
//! let (p2, jac) = chain.position_jacobian(&q); // 3 x 32, mm per mm / mm per rad
//! assert!((p - p2).norm() < 1e-9);
//! // Tool rotations cannot move the tool point: zero columns.
//! assert_eq!(jac.column(29).norm(), 0.0);
//! println!("{}", chain.model().table());
//! # Ok::<(), calib::Error>(())
//! ```
//!
//! ## Features
//!
//! - `std` (default): implies `alloc`; nothing in the kernels needs it.
//! - `alloc`: heap-backed conveniences for reports.
//!
//! Without default features the crate is `#![no_std]` and needs no allocator.

#![no_std]
#![deny(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

mod chain;
mod error;
mod model;
pub mod params;
pub mod rng;
pub mod trig;
#[cfg(feature = "urdf")]
pub mod urdf;

pub use chain::{JointVector, Kinematics, MdhChain, ParamVector, PoseJacobian, PositionJacobian};
pub use error::Error;
pub use model::{BetaPlacement, JointKind, MdhJoint, MdhModel, MdhTable, Pose6};
pub use params::{ParamId, ParamKind};
