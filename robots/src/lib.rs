//! Predefined robot models for `calib`, written with the `robot!` macro.
//!
//! Every model states where its numbers come from, in mm and degrees as published.

#![no_std]
#![deny(missing_docs)]

use calib::MdhModel;

calib_macros::robot! {
    /// The JAKA ZU18 exactly as Table 2 of the adaptive-ridge calibration paper, with the
    /// paper's tool (`z_t = 15` mm) and its beta placement (`BetaPlacement::Paper`).
    ///
    /// Source: the paper's Table 2 (nominal geometric parameters of the collaborative robot).
    /// For real calibration use Hayati's placement (`MODEL.with_beta_placement`), which models
    /// the 2-3 non-parallelism the paper's placement cannot.
    pub struct JakaZu18Paper;
    units: mm, deg;
    beta: paper;
    table {
        a,   d,       alpha, theta, beta, range;
        0,   142.65,  0,     0,     _,    -360..360;
        0,   -181.65, 90,    0,     _,    -85..265;
        510, 0,       0,     0,     0,    -175..175;
        400, 27.65,   0,     0,     0,    -85..265;
        0,   115,     90,    0,     _,    -360..360;
        0,   103.5,   -90,   0,     _,    -360..360;
    }
    tool: 0, 0, 15, 0, 0, 0;
}

/// Number of parameters of [`jaka_zu18_paper`] (6 x 4 MDH + beta3 + beta4 + 6 tool).
pub const JAKA_ZU18_PAPER_P: usize = JakaZu18Paper::PARAM_COUNT;

/// The model of [`JakaZu18Paper`] (Table 2 of the paper, tool z = 15 mm, paper beta placement),
/// for the generic runtime path (`calib::MdhChain`).
pub fn jaka_zu18_paper() -> MdhModel<6> {
    JakaZu18Paper::MODEL
}
