//! Predefined robot models for `calib`.
//!
//! Every model states where its numbers come from, in mm and degrees as published.

#![no_std]
#![deny(missing_docs)]

use calib::{BetaPlacement, MdhJoint, MdhModel, Pose6};

/// Number of parameters of [`jaka_zu18_paper`] (6 x 4 MDH + beta3 + beta4 + 6 tool).
pub const JAKA_ZU18_PAPER_P: usize = 32;

/// The JAKA ZU18 exactly as Table 2 of the adaptive-ridge calibration paper, with the paper's
/// tool (`z_t = 15` mm) and its beta placement ([`BetaPlacement::Paper`]).
///
/// | joint | a_(i-1) (mm) | d_i (mm) | alpha_(i-1) (deg) | theta_i (deg) | beta_i (deg) | range (deg) |
/// |---|---|---|---|---|---|---|
/// | 1 | 0 | 142.65 | 0 | 0 | - | -360..360 |
/// | 2 | 0 | -181.65 | 90 | 0 | - | -85..265 |
/// | 3 | 510 | 0 | 0 | 0 | 0 | -175..175 |
/// | 4 | 400 | 27.65 | 0 | 0 | 0 | -85..265 |
/// | 5 | 0 | 115 | 90 | 0 | - | -360..360 |
/// | 6 | 0 | 103.5 | -90 | 0 | - | -360..360 |
/// | tool | x_t = 0, y_t = 0, z_t = 15 mm; rx_t = ry_t = rz_t = 0 | | | | | |
///
/// Use [`MdhModel::with_beta_placement`] with [`BetaPlacement::Hayati`] for real calibration.
pub fn jaka_zu18_paper() -> MdhModel<6> {
    let r = |a, d, alpha, beta, lo, hi| MdhJoint::revolute_deg(a, d, alpha, 0.0, beta, [lo, hi]);
    MdhModel::new(
        [
            r(0.0, 142.65, 0.0, None, -360.0, 360.0),
            r(0.0, -181.65, 90.0, None, -85.0, 265.0),
            r(510.0, 0.0, 0.0, Some(0.0), -175.0, 175.0),
            r(400.0, 27.65, 0.0, Some(0.0), -85.0, 265.0),
            r(0.0, 115.0, 90.0, None, -360.0, 360.0),
            r(0.0, 103.5, -90.0, None, -360.0, 360.0),
        ],
        Pose6::translation(0.0, 0.0, 15.0),
    )
    .with_beta_placement(BetaPlacement::Paper)
}
