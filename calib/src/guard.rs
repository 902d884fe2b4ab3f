//! Guard rails of the identification: checks that keep a user's mistake (a unit mix-up,
//! swapped joint columns, too few or repeated poses) from coming back as a calibrated model.
//!
//! The adaptive ridge always finds *some* model, so [`least_squares`](crate::least_squares)
//! and [`adaptive_ridge`](crate::adaptive_ridge) check, with the bounds of [`Guards`]:
//!
//! 1. **Before fitting, the size of the initial error.** The training RMS position error at
//!    the starting (nominal) model must be at most
//!    [`max_initial_rms_fraction`](Guards::max_initial_rms_fraction) of the robot's reach
//!    (default 10 %; the reach is the larger of the sum of the link lengths and tool offsets,
//!    and of the largest distance of a nominal training position from the base origin).
//!    Geometric errors move a tool by millimetres; hundreds of millimetres mean metres read as
//!    millimetres, degrees read as radians, swapped joint columns, or measurements in another
//!    frame than the robot base (register the base first: [`crate::rigid`]).
//!    Otherwise [`Error::ImplausibleInitialError`].
//! 2. **Before fitting, what the data can determine.** The rank of the estimated parameters
//!    over the robot's whole workspace (the structural rank: the numerical method of
//!    [`crate::redundancy`] on [`STRUCTURE_CONFIGURATIONS`] configurations sampled inside the
//!    joint limits, seeded) is compared with the poses given:
//!    - fewer equations than identifiable parameters (`3 poses < rank`) is
//!      [`Error::Underdetermined`];
//!    - a data rank below the structural rank (identical or too similar poses) is
//!      [`Error::DataRankDeficient`], naming the parameters the data cannot determine. The
//!      data's rank counts the singular values of its unit-scaled Jacobian above
//!      [`DATA_RANK_TOL`] of the largest (the square root of the least-squares
//!      [`RANK_TOL`](crate::identify::RANK_TOL) on eigenvalues).
//!
//!    With [`allow_underdetermined`](Guards::allow_underdetermined) both are accepted: the
//!    ridge keeps what the data cannot determine at its prior (the nominal model), and
//!    [`Identification::undetermined`](crate::Identification::undetermined) lists them.
//! 3. **After fitting, the size of every deviation** from the nominal model: at most
//!    [`max_deviation_mm`](Guards::max_deviation_mm) for lengths (default 20 mm) and
//!    [`max_deviation_rad`](Guards::max_deviation_rad) for angles (default 3 deg). Otherwise
//!    [`Error::ImplausibleDeviation`], naming the worst parameter relative to its bound. The
//!    redundant parameters (below) are not bounded: the ridge moves them along directions
//!    that position data do not see, or see only at second order (on the paper's ZU18 with
//!    all 32 parameters, `alpha5` moved by 4.7 deg on seed 26 and 7.5 deg on seed 67 of the
//!    100-seed test, with the positions fitted to the noise floor); they are marked instead.
//!
//! The same analysis marks the estimated parameters that no position measurement can
//! determine one by one ([`Identification::redundant`](crate::Identification::redundant)):
//! the redundant parameters of the structural analysis and the kept ones they combine with
//! (the ZU18's `d2, d3, d4`: only their sum is identifiable). Their estimates are shares of
//! a combination, so they get no standard error (NaN).
//!
//! # Why these defaults
//!
//! Machining and assembly errors of a serial arm are tenths of a millimetre and hundredths of
//! a degree. Measured with the command line's identification (largest `|deviation|` of the
//! parameters the bound applies to):
//! - the real UR10 laser-tracker fit (base + MDH + beta + tool, 300 Series B poses): 1.35 mm
//!   (`a2`) and 0.088 deg (`alpha3`), 15 and 34 times below the bounds; the redundant ones,
//!   not bounded, moved up to 14.9 mm (`base_y`) and 7.9 mm (`d6` with `z_t`, one direction);
//! - the paper's ZU18 (preset errors +-0.5 mm / +-0.1 deg, 40 poses, 0.02 mm noise, seeds 1 to
//!   5): adaptive ridge 0.48 mm and 0.097 deg; least squares on the reduced set 1.28 mm and
//!   0.23 deg (its kept parameters absorb the errors of the removed ones).
//!
//! A metre-for-millimetre mix-up moves lengths by hundreds of millimetres (`a2` by -509 mm on
//! that ZU18), a degree-for-radian one angles by tens of degrees. The initial error of a
//! correct set-up is a few millimetres: 2.9 mm on the UR10 after the rigid fit (0.16 % of its
//! 1792 mm reach), 1.6-2.1 mm on the paper's ZU18 (0.1 % of 1495 mm). Unit mix-ups on that ZU18
//! gave 47-49 % (positions in metres, with and without the rigid fit) and 60-65 % (joint
//! values in degrees).
//!
//! # Cost
//!
//! The structural analysis is `STRUCTURE_CONFIGURATIONS` Jacobians, their rows folded into a
//! `P x P` triangular factor, and a `P x P` singular value decomposition, on the stack (about
//! `5 P^2` doubles, released before the identification loop starts). The data check reuses the
//! unit-scaled Gram matrix at the nominal model that the identification forms anyway, and one
//! eigen-decomposition of it (least squares already made it for its rank check). The figures
//! are in the crate's `RESULTS.md` (the `ridge` bench, with and without the guards).
//! [`Guards::OFF`] skips all checks.

// `!(x <= b)` rejects NaN as well, on purpose; index loops mirror the masks.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use crate::linalg::SymEigen;
use crate::measure::Sample;
use crate::measure::Shape;
pub use crate::params::ParamList;
use crate::params::{ParamId, ParamKind};
use crate::redundancy::{numerical, select, Triangular};
use crate::rng::Rng;
use crate::{Error, JointVector, Kinematics, ParamVector};
use nalgebra::Vector3;

/// Configurations sampled inside the joint limits for the structural rank (three rows each:
/// 192 rows, six times the 32 parameters of a 6-axis arm with tool; the rank needs `P / 3`).
pub const STRUCTURE_CONFIGURATIONS: usize = 64;

/// Relative threshold of the data's rank: singular values of the unit-scaled training
/// Jacobian above `1e-5` of the largest count (eigenvalues of the Gram matrix above `1e-10`,
/// the least-squares rank check's tolerance).
pub const DATA_RANK_TOL: f64 = 1e-5;

/// A dependency coefficient (unit-scaled columns) above this ties a kept parameter to a
/// redundant one in [`Identification::redundant`](crate::Identification::redundant); below,
/// it is rounding.
const GROUP_COEF: f64 = 1e-6;

/// Sampling range of a joint whose limits are infinite (a continuous joint): one turn.
const CONTINUOUS_RANGE: f64 = core::f64::consts::PI;

/// The bounds of the guard rails (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Guards {
    /// Largest accepted `|identified - nominal|` of a length parameter (mm). Default 20.
    pub max_deviation_mm: f64,
    /// Largest accepted `|identified - nominal|` of an angle parameter (rad). Default 3 deg.
    pub max_deviation_rad: f64,
    /// Largest accepted `|identified - nominal|` of a compliance term (rad per N m). Default
    /// 1e-3 (a joint giving way by 0.1 rad under 100 N m is broken, not compliant).
    pub max_deviation_compliance: f64,
    /// Largest accepted training RMS at the nominal model, as a fraction of the robot's reach.
    /// Default 0.1.
    pub max_initial_rms_fraction: f64,
    /// Accept data that cannot determine every identifiable parameter (fewer equations than
    /// the structural rank, or a lower data rank). Default `false`.
    pub allow_underdetermined: bool,
    /// Run the structural and data rank analysis. Default `true`. Its rank cut is the
    /// redundancy analysis's, so a robot whose singular values show no clear gap fails with
    /// [`Error::AmbiguousRank`] as `calib redundancy` would; `false` skips the analysis and
    /// leaves [`Identification::redundant`](crate::Identification::redundant) and
    /// `undetermined` empty.
    pub analyse: bool,
}

impl Default for Guards {
    fn default() -> Self {
        Guards {
            max_deviation_mm: 20.0,
            max_deviation_rad: 3.0 * core::f64::consts::PI / 180.0,
            max_deviation_compliance: 1e-3,
            max_initial_rms_fraction: 0.1,
            allow_underdetermined: false,
            analyse: true,
        }
    }
}

impl Guards {
    /// No checks at all: infinite bounds, no rank analysis.
    pub const OFF: Guards = Guards {
        max_deviation_mm: f64::INFINITY,
        max_deviation_rad: f64::INFINITY,
        max_deviation_compliance: f64::INFINITY,
        max_initial_rms_fraction: f64::INFINITY,
        allow_underdetermined: true,
        analyse: false,
    };

    pub(crate) fn validate(&self) -> Result<(), Error> {
        for (v, option) in [
            (self.max_deviation_mm, "guards.max_deviation_mm (> 0)"),
            (self.max_deviation_rad, "guards.max_deviation_rad (> 0)"),
            (
                self.max_initial_rms_fraction,
                "guards.max_initial_rms_fraction (> 0)",
            ),
        ] {
            if !(v > 0.0) {
                return Err(Error::InvalidOption { option, value: v });
            }
        }
        Ok(())
    }
}

/// What the structural analysis found for the estimated set.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Determinacy<const P: usize> {
    /// Whether the analysis ran ([`Guards::analyse`]).
    analysed: bool,
    /// Rank of the estimated set over the workspace.
    rank: usize,
    /// The structurally identifiable columns, in the order they were picked (first `rank`).
    pivots: [usize; P],
    /// The structurally identifiable set.
    kept: [bool; P],
    /// Estimated parameters not determined one by one (see the module docs).
    pub(crate) redundant: [bool; P],
}

/// The sum of the link lengths and tool offsets (mm), and the base origin in the measurement
/// frame: the fixed parts of the reach bound of the module docs.
fn lengths_and_origin<K: Kinematics<N, P>, const N: usize, const P: usize>(
    robot: &K,
) -> (f64, Vector3<f64>) {
    let x = robot.params();
    let mut lengths = 0.0;
    let mut origin = Vector3::zeros();
    for (k, id) in robot.layout().iter().enumerate().take(robot.param_count()) {
        match id.kind {
            ParamKind::A
            | ParamKind::D
            | ParamKind::ToolX
            | ParamKind::ToolY
            | ParamKind::ToolZ => lengths += libm::fabs(x[k]),
            ParamKind::BaseX => origin.x = x[k],
            ParamKind::BaseY => origin.y = x[k],
            ParamKind::BaseZ => origin.z = x[k],
            _ => {}
        }
    }
    (lengths, origin)
}

/// Check 1 of the module docs (one forward kinematics per sample).
pub(crate) fn check_initial<K: Kinematics<N, P>, const N: usize, const P: usize>(
    robot: &K,
    samples: &[Sample<N>],
    guards: &Guards,
) -> Result<(), Error> {
    if guards.max_initial_rms_fraction == f64::INFINITY {
        return Ok(());
    }
    let (mut reach, origin) = lengths_and_origin(robot);
    let (mut ee, mut w) = (0.0, 0.0);
    for s in samples {
        let e = s.error(robot);
        let p = s.position - e.position;
        ee += s.weight * e.norm_squared();
        w += s.weight;
        reach = reach.max(crate::float::sqrt((p - origin).norm_squared()));
    }
    let rms = crate::float::sqrt(ee / w);
    if !(rms <= guards.max_initial_rms_fraction * reach) {
        return Err(Error::ImplausibleInitialError {
            rms,
            reach,
            fraction: guards.max_initial_rms_fraction,
        });
    }
    Ok(())
}

/// Check 3 of the module docs, on the parameters not marked in `redundant`.
pub(crate) fn check_deviation<const P: usize>(
    layout: &[ParamId; P],
    nominal: &ParamVector<P>,
    x: &ParamVector<P>,
    redundant: &[bool; P],
    guards: &Guards,
) -> Result<(), Error> {
    let mut worst: Option<(usize, f64, f64)> = None;
    for k in (0..P).filter(|&k| !redundant[k]) {
        let bound = if layout[k].kind.is_compliance() {
            guards.max_deviation_compliance
        } else if layout[k].kind.is_angle() {
            guards.max_deviation_rad
        } else {
            guards.max_deviation_mm
        };
        let dev = x[k] - nominal[k];
        let ratio = libm::fabs(dev) / bound;
        if !(ratio <= 1.0) && worst.is_none_or(|(_, r, _)| !(ratio <= r)) {
            worst = Some((k, ratio, bound));
        }
    }
    match worst {
        Some((k, _, bound)) => Err(Error::ImplausibleDeviation {
            param: layout[k],
            deviation: x[k] - nominal[k],
            bound,
        }),
        None => Ok(()),
    }
}

/// The structural half of check 2 of the module docs (with the count of equations), and the
/// marks of the estimated parameters. Not inlined: its
/// stack (about `5 P^2` doubles) is released before the identification loop's.
#[inline(never)]
pub(crate) fn determinacy<K: Kinematics<N, P>, const N: usize, const P: usize>(
    robot: &K,
    rows: usize,
    shape: &Shape,
    mask: &[bool; P],
    guards: &Guards,
) -> Result<Determinacy<P>, Error> {
    if !guards.analyse {
        return Ok(Determinacy {
            analysed: false,
            rank: 0,
            pivots: [0; P],
            kept: [false; P],
            redundant: [false; P],
        });
    }
    let layout = robot.layout();
    // Structural: the workspace, sampled inside the limits (one turn for a continuous joint).
    let limits = robot.joint_limits().map(|[lo, hi]| {
        if lo.is_finite() && hi.is_finite() {
            [lo, hi]
        } else {
            [-CONTINUOUS_RANGE, CONTINUOUS_RANGE]
        }
    });
    let mut rng = Rng::seed_from_u64(0x5eed_0004);
    let mut tri = Triangular::<P>::new(robot.param_count());
    for _ in 0..STRUCTURE_CONFIGURATIONS.max(tri.n) {
        let q = JointVector::<N>::from_fn(|i, _| rng.uniform(limits[i][0], limits[i][1]));
        shape.for_each_row(robot, &q, |row| {
            tri.push_row(core::array::from_fn(|c| if mask[c] { row[c] } else { 0.0 }));
        });
    }
    // Not estimated columns are zero: they go last and are never picked.
    let not_estimated = mask.map(|m| !m);
    let min_gap = crate::redundancy::RedundancyOptions::default().min_gap;
    let structure = numerical(&tri, layout, &not_estimated, min_gap)?;
    let rank = structure.rank;

    let mut redundant = [false; P];
    for j in 0..P {
        if !mask[j] || structure.sel.kept[j] {
            continue;
        }
        redundant[j] = true;
        if structure.norms[j] > 0.0 {
            let c = structure.sel.dependency(j);
            for k in 0..P {
                if structure.sel.kept[k] && libm::fabs(c[k]) > GROUP_COEF {
                    redundant[k] = true;
                }
            }
        }
    }

    let equations = rows;
    if equations < rank && !guards.allow_underdetermined {
        return Err(Error::Underdetermined { equations, rank });
    }
    Ok(Determinacy {
        analysed: true,
        rank,
        pivots: structure.sel.pivots,
        kept: structure.sel.kept,
        redundant,
    })
}

/// The second half of check 2: the estimated parameters that are identifiable over the
/// workspace but that the training poses do not determine, from the eigen-decomposition `eig`
/// of the poses' unit-scaled Gram matrix at the nominal model (compact order: entry `a` is
/// parameter `idx[a]`, `m` of them). Its rank counts the eigenvalues above
/// `DATA_RANK_TOL^2 w_max`; the parameters are picked in the structural pick's order by the
/// same Gram-Schmidt on the factor `Lambda^(1/2) V^T`. An error unless
/// [`Guards::allow_underdetermined`].
pub(crate) fn undetermined<const P: usize>(
    determinacy: &Determinacy<P>,
    eig: &SymEigen<P>,
    (idx, m): (&[usize; P], usize),
    layout: &[ParamId; P],
    guards: &Guards,
) -> Result<[bool; P], Error> {
    let mut undetermined = [false; P];
    if !determinacy.analysed {
        return Ok(undetermined);
    }
    let tol = DATA_RANK_TOL * DATA_RANK_TOL * eig.max_value();
    let data_rank = eig.values[..m].iter().filter(|&&w| w > tol).count();
    if data_rank >= determinacy.rank {
        return Ok(undetermined);
    }
    let mut cols = [[0.0; P]; P];
    for a in 0..m {
        for k in 0..m {
            cols[idx[a]][k] = crate::float::sqrt(eig.values[k].max(0.0)) * eig.vectors[k][a];
        }
    }
    // The structurally identifiable columns first, in the structural pick's order.
    let mut order = [0usize; P];
    order[..determinacy.rank].copy_from_slice(&determinacy.pivots[..determinacy.rank]);
    let mut n = determinacy.rank;
    for k in 0..P {
        if !determinacy.kept[k] {
            order[n] = k;
            n += 1;
        }
    }
    let (sel, _) = select(&cols, &order, crate::float::sqrt(tol), data_rank);
    for k in 0..P {
        undetermined[k] = determinacy.kept[k] && !sel.kept[k];
    }
    if !guards.allow_underdetermined {
        return Err(Error::DataRankDeficient {
            rank: data_rank,
            identifiable: determinacy.rank,
            undetermined: ParamList::of(layout, &undetermined),
        });
    }
    Ok(undetermined)
}

#[cfg(test)]
mod tests {
    extern crate alloc;
    use super::*;
    use alloc::string::ToString;

    #[test]
    fn param_list_names_the_first_and_counts_the_rest() {
        let layout = crate::model::zu18_for_tests().layout::<32>().unwrap();
        let mut mask = [false; 32];
        assert_eq!(ParamList::of(&layout, &mask).to_string(), "");
        mask[0] = true;
        mask[5] = true;
        assert_eq!(ParamList::of(&layout, &mask).to_string(), "a0, d2");
        let all = ParamList::of(&layout, &[true; 32]);
        assert_eq!(all.total(), 32);
        assert_eq!(all.ids().len(), ParamList::CAPACITY);
        assert!(all.to_string().ends_with(", d2 and 26 more"), "{all}");
    }

    #[test]
    fn deviation_check_names_the_worst_parameter_relative_to_its_bound() {
        let layout = crate::model::zu18_for_tests().layout::<32>().unwrap();
        let nominal = ParamVector::<32>::zeros();
        let mut x = nominal;
        let g = Guards::default();
        assert!(check_deviation(&layout, &nominal, &x, &[false; 32], &g).is_ok());
        x[0] = 25.0; // a0: 25 mm, 1.25 x its bound
        x[2] = 0.1; // alpha0: 5.7 deg, 1.9 x its bound
        match check_deviation(&layout, &nominal, &x, &[false; 32], &g) {
            Err(Error::ImplausibleDeviation { param, .. }) => assert_eq!(param, layout[2]),
            other => panic!("{other:?}"),
        }
        x[2] = f64::NAN;
        match check_deviation(&layout, &nominal, &x, &[false; 32], &g) {
            Err(Error::ImplausibleDeviation { param, .. }) => assert_eq!(param, layout[2]),
            other => panic!("{other:?}"),
        }
        assert!(check_deviation(&layout, &nominal, &x, &[false; 32], &Guards::OFF).is_err());
        // Redundant parameters are not bounded: only a combination of them is determined.
        let mut redundant = [false; 32];
        redundant[2] = true;
        match check_deviation(&layout, &nominal, &x, &redundant, &g) {
            Err(Error::ImplausibleDeviation { param, .. }) => assert_eq!(param, layout[0]),
            other => panic!("{other:?}"),
        }
    }
}
