//! Parameter redundancy: which error parameters position measurements can tell apart.
//!
//! Two halves that must agree:
//!
//! - **Analytical rules** ([`Rule`]): Table 1 of the paper, generalised to any joint index,
//!   plus rules for prismatic joints, the paper's beta placement and the base transform. Each
//!   rule checks a condition on the nominal values (within [`RedundancyOptions::angle_tol`]
//!   and [`RedundancyOptions::length_tol`]) and names the parameter it makes redundant, with
//!   a reason a person can read.
//! - **Numerical check**: the position identification Jacobian at the nominal model, stacked
//!   over many configurations sampled (seeded) inside the joint limits, columns scaled to unit
//!   norm; its singular values give the rank, and a column-pivoted Gram-Schmidt with a
//!   preference order picks the identifiable set. Every redundant parameter gets its
//!   dependency on the kept ones, in the parameters' own units.
//!
//! The identifiable set follows the rules where the numbers confirm them; where a rule does
//! not apply or is incomplete, the numbers decide ([`Reason::Numerical`]) and
//! [`Redundancy::rules_agree`] says so.
//!
//! # Numerical method and rank threshold
//!
//! The `3 x P` Jacobian of each configuration is folded into an upper-triangular `P x P`
//! factor `R` (`J^T J = R^T R`) by Givens rotations, so memory is `P x P` whatever the number
//! of configurations, and, unlike the Gram matrix `J^T J`, the condition number is not
//! squared. Singular values of `R S` (`S` scales every column to unit norm; exact zero
//! columns stay zero) come from a one-sided Jacobi SVD, which keeps small singular values
//! relatively accurate.
//!
//! Exactly redundant directions then give singular values at the rounding level,
//! about `P eps sigma_1` (measured `1e-15 .. 7e-15`), while the weakest genuine direction is
//! far above it: `0.27` on the ZU18 with the paper's placement, `0.43` with Hayati's, `0.04`
//! on a gantry, `1.5e-4` on a ZU18 whose "parallel" axes are 1 deg apart (all measured in the
//! tests). The measured gaps are `1e10 .. 3e13`. The rank is cut at the largest ratio
//! `sigma_k / sigma_(k+1)` between consecutive singular values (values below the floor
//! `P eps sigma_1` are clamped to it, so no gap is found inside the rounding noise), if that
//! ratio is at least [`RedundancyOptions::min_gap`] (default `1e6`, far above what sampling
//! produces between genuine directions and far below the `~1e10` separation of exact
//! redundancies). Without such a gap the set is full rank when `sigma_P` is itself
//! `min_gap` above the floor, and [`Error::AmbiguousRank`] otherwise. The threshold `tau`
//! is the geometric mean of the two singular values at the cut.
//!
//! # Selection and preference order
//!
//! Columns are visited in a preference order and kept while their distance to the span of
//! the columns kept so far is above `tau`: first the base parameters, then the joints in
//! chain order (`a_{i-1}, d_i, alpha_{i-1}, theta_i, beta_i`), then the tool, with every
//! parameter named by a rule moved to the end. So the rules' choices are kept whenever the
//! numbers confirm them, and otherwise the more distal parameter of a dependent group is the
//! one dropped. If that does not yield exactly `rank` columns (an ill-conditioned case), the
//! classical largest-residual pivoting picks them instead and
//! [`Redundancy::preference_honoured`] is `false`.
//!
//! # Memory
//!
//! Everything lives on the stack, in arrays sized by `P`: the factor, the scaled copy, the
//! Jacobi workspace, the Gram-Schmidt basis and coefficients, and the report (which holds a
//! `P`-vector of dependency coefficients per parameter): about `8 P^2` doubles, `~65 KB` for
//! `P = 32`. Nothing is allocated; the sample count does not change the footprint.
//!
//! # Example: the ZU18 of the paper's Table 2
//!
//! ```
//! use calib::redundancy::{analyze, Reason, RedundancyOptions};
//! use calib::{BetaPlacement, MdhJoint, MdhModel, ParamId, Pose6};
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
//! let report = analyze::<6, 32>(&zu18, &RedundancyOptions::default())?;
//! assert_eq!(report.rank, 22);
//! assert!(report.rules_agree());
//! // The identifier's mask: kept = true.
//! let mask: [bool; 32] = report.kept;
//! assert_eq!(mask.iter().filter(|k| **k).count(), 22);
//! // The paper's list, with the rules' reasons.
//! for name in ["rx_t", "ry_t", "rz_t", "z_t", "d3", "d4", "alpha5", "a5", "theta5", "theta6"] {
//!     let id = ParamId::parse(name).unwrap();
//!     assert!(!report.is_kept(id));
//!     assert!(matches!(report.reason(id), Some(Reason::Rule(_))));
//! }
//! println!("{report}");
//!
//! // Hayati's placement: beta4 no longer duplicates theta5, which becomes identifiable.
//! let hayati = analyze::<6, 32>(
//!     &zu18.with_beta_placement(BetaPlacement::Hayati),
//!     &RedundancyOptions::default(),
//! )?;
//! assert_eq!(hayati.rank, 23);
//! assert!(hayati.is_kept(ParamId::parse("theta5").unwrap()));
//! # Ok::<(), calib::Error>(())
//! ```

mod rules;
mod select;

use core::fmt;

pub use rules::Rule;

use crate::chain::{JointVector, Kinematics, MdhChain};
use crate::model::MdhModel;
use crate::params::ParamId;
use crate::rng::Rng;
use crate::Error;

use crate::linalg::jacobi::singular_values;
pub(crate) use select::{select, Selection, Triangular};

/// Settings of the redundancy analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RedundancyOptions {
    /// Number of configurations [`analyze`] samples inside the joint limits (default 200).
    /// Must be at least `P / 3`; more only costs time (the memory does not grow).
    pub configurations: usize,
    /// Seed of the configuration sampler.
    pub seed: u64,
    /// Tolerance on nominal angles in rule conditions (rad, default `1e-4`, 0.0057 deg): an
    /// angle this close to 0, +-90 or 180 deg counts as that value. Vendors round `pi / 2` to
    /// `1.5708` (`3.7e-6` rad off); four decimals are at most `5e-5` off. The report lists
    /// every angle so treated ([`Redundancy::rounded`]).
    pub angle_tol: f64,
    /// Tolerance on nominal lengths in rule conditions (mm, default `1e-6`).
    pub length_tol: f64,
    /// Smallest ratio between consecutive singular values accepted as the rank gap
    /// (default `1e6`; see the module docs).
    pub min_gap: f64,
}

impl Default for RedundancyOptions {
    fn default() -> Self {
        RedundancyOptions {
            configurations: 200,
            seed: 0x5eed_0003,
            angle_tol: 1e-4,
            length_tol: 1e-6,
            min_gap: 1e6,
        }
    }
}

/// Why a parameter is redundant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reason {
    /// An analytical rule names it, and the numbers confirm it.
    Rule(Rule),
    /// No rule names it: the numerical check found it dependent on the kept parameters.
    Numerical,
}

impl fmt::Display for Reason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Reason::Rule(r) => r.fmt(f),
            Reason::Numerical => f.write_str(
                "no rule covers it: the numerical check finds its column in the span of the kept ones",
            ),
        }
    }
}

/// A redundant parameter: why, and how the kept parameters absorb it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Redundant<const P: usize> {
    /// Rule or numerical check.
    pub reason: Reason,
    /// The null-space relation in the parameters' own units: moving this parameter by `h`
    /// and every kept parameter `k` by `compensation[k] * h` leaves every tool position
    /// unchanged to first order. Zero for the other redundant parameters and for
    /// parameters with no effect at all. Units: unit of `k` per unit of this parameter
    /// (mm/mm, mm/rad, rad/mm, rad/rad).
    pub compensation: [f64; P],
    /// Distance of its unit-scaled column to the span of the kept columns (dimensionless;
    /// rounding level for an exact redundancy).
    pub residual: f64,
}

/// The result of the redundancy analysis of a model with `P` parameters.
///
/// `Display` prints it as a table, one row per parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Redundancy<const P: usize> {
    /// Name of each parameter (layout order, see [`crate::params`]).
    pub layout: [ParamId; P],
    /// The model's own parameters: the first `param_count` entries of every array here. The
    /// others are the unused slots of a run-time robot's instance (see [`crate::dims`]): not
    /// kept, not redundant, never printed.
    pub param_count: usize,
    /// Numerical rank of the unit-scaled position identification Jacobian.
    pub rank: usize,
    /// The identifiable set, as a mask in layout order (kept = `true`); `rank` entries are set.
    pub kept: [bool; P],
    /// For each redundant parameter, why and how it depends on the kept ones.
    pub redundant: [Option<Redundant<P>>; P],
    /// What the analytical rules say, per parameter (also for parameters the numbers kept).
    pub rules: [Option<Rule>; P],
    /// Singular values of the stacked, unit-column Jacobian, descending (dimensionless).
    pub singular_values: [f64; P],
    /// Root mean square per configuration of each Jacobian column (mm per unit of the
    /// parameter): the column scales a solver can use. Zero for columns with no effect.
    pub column_scale: [f64; P],
    /// Rank threshold `tau` on the singular values.
    pub threshold: f64,
    /// Ratio `sigma_rank / sigma_(rank+1)` at the cut (for full rank: `sigma_P` over the
    /// rounding floor).
    pub gap: f64,
    /// Condition number of the kept set (unit-scaled columns).
    pub condition_number: f64,
    /// Number of configurations stacked.
    pub configurations: usize,
    /// `false` when the preference-ordered selection did not give `rank` columns and the
    /// largest-residual pivoting chose them instead.
    pub preference_honoured: bool,
    /// Nominal angles within [`RedundancyOptions::angle_tol`] of a multiple of 90 deg, but not
    /// on it (vendor rounding such as `1.5708`): `(nominal value, the value the rules took)`,
    /// in rad, per parameter in layout order.
    pub rounded: [Option<(f64, f64)>; P],
}

impl<const P: usize> Redundancy<P> {
    /// Index of `id` in the layout.
    pub fn index_of(&self, id: ParamId) -> Option<usize> {
        self.names().iter().position(|x| *x == id)
    }

    /// The model's parameter names, in layout order (the first
    /// [`param_count`](Self::param_count) entries of [`layout`](Self::layout)).
    pub fn names(&self) -> &[ParamId] {
        &self.layout[..self.param_count.min(P)]
    }

    /// `true` when `id` is in the identifiable set (`false` also when it is not a parameter).
    pub fn is_kept(&self, id: ParamId) -> bool {
        self.index_of(id).is_some_and(|k| self.kept[k])
    }

    /// Why `id` is redundant, or `None` when it is kept (or not a parameter).
    pub fn reason(&self, id: ParamId) -> Option<Reason> {
        self.index_of(id)
            .and_then(|k| self.redundant[k].as_ref())
            .map(|r| r.reason)
    }

    /// The redundant parameters with their details, in layout order.
    pub fn redundant_params(&self) -> impl Iterator<Item = (ParamId, &Redundant<P>)> + '_ {
        self.names()
            .iter()
            .zip(&self.redundant)
            .filter_map(|(id, r)| r.as_ref().map(|r| (*id, r)))
    }

    /// Number of redundant parameters (`param_count - rank`).
    pub fn redundant_count(&self) -> usize {
        self.param_count - self.rank
    }

    /// `true` when the rules name exactly the parameters the numbers find redundant.
    pub fn rules_agree(&self) -> bool {
        self.rules
            .iter()
            .zip(&self.kept)
            .take(self.param_count)
            .all(|(r, k)| r.is_some() != *k)
    }

    /// Parameters a rule names but the numbers keep (layout order).
    pub fn rules_not_confirmed(&self) -> impl Iterator<Item = (ParamId, Rule)> + '_ {
        self.names()
            .iter()
            .zip(self.rules.iter().zip(&self.kept))
            .filter_map(|(id, (r, k))| r.filter(|_| *k).map(|r| (*id, r)))
    }

    /// Parameters only the numerical check finds redundant (layout order).
    pub fn numerical_only(&self) -> impl Iterator<Item = ParamId> + '_ {
        self.redundant_params()
            .filter(|(_, r)| r.reason == Reason::Numerical)
            .map(|(id, _)| id)
    }
}

/// Analyses `model` on `options.configurations` configurations sampled uniformly inside its
/// joint limits with the seeded generator.
///
/// Errors: those of [`MdhChain::new`]; [`Error::UnboundedJointLimits`] when a joint has an
/// infinite limit; [`Error::TooFewConfigurations`] when `3 * configurations < P`;
/// [`Error::DegenerateConfigurations`] when every joint's range is a single value;
/// [`Error::AmbiguousRank`] when the singular values show no clear gap.
pub fn analyze<const N: usize, const P: usize>(
    model: &MdhModel<N>,
    options: &RedundancyOptions,
) -> Result<Redundancy<P>, Error> {
    let chain = MdhChain::<N, P>::new(*model)?;
    let limits = chain.joint_limits();
    for (i, [lo, hi]) in limits.iter().enumerate() {
        if !lo.is_finite() || !hi.is_finite() {
            return Err(Error::UnboundedJointLimits { joint: i + 1 });
        }
    }
    let count = chain.param_count();
    let need = count.div_ceil(3);
    let got = options.configurations;
    if got.saturating_mul(3) < count {
        return Err(Error::TooFewConfigurations { got, need });
    }
    if limits.iter().all(|[lo, hi]| lo == hi) && need > 1 {
        return Err(Error::DegenerateConfigurations { distinct: 1, need });
    }
    let mut rng = Rng::seed_from_u64(options.seed);
    let mut tri = Triangular::<P>::new(count);
    for _ in 0..got {
        let q = JointVector::<N>::from_fn(|i, _| rng.uniform(limits[i][0], limits[i][1]));
        push(&chain, &q, &[true; P], &mut tri);
    }
    finish(model, &chain, &tri, got, options)
}

/// Analyses `model` on the given configurations (for example the poses of a measurement
/// campaign, to know what *they* can identify).
///
/// Errors: those of [`MdhChain::new`]; [`Error::TooFewConfigurations`] when
/// `3 * configurations.len() < P`; [`Error::DegenerateConfigurations`] when fewer than
/// `ceil(P / 3)` of them are distinct; [`Error::NonFiniteConfiguration`] when one has a NaN
/// or infinite entry; [`Error::AmbiguousRank`] when the singular values show no clear gap.
pub fn analyze_at<const N: usize, const P: usize>(
    model: &MdhModel<N>,
    configurations: &[JointVector<N>],
    options: &RedundancyOptions,
) -> Result<Redundancy<P>, Error> {
    let chain = MdhChain::<N, P>::new(*model)?;
    let count = chain.param_count();
    let need = count.div_ceil(3);
    let got = configurations.len();
    if got.saturating_mul(3) < count {
        return Err(Error::TooFewConfigurations { got, need });
    }
    if let Some(index) = configurations
        .iter()
        .position(|q| q.iter().any(|v| !v.is_finite()))
    {
        return Err(Error::NonFiniteConfiguration { index });
    }
    // Count distinct configurations, up to `need`.
    let mut distinct = [0usize; P];
    let mut nd = 0;
    for (k, q) in configurations.iter().enumerate() {
        if nd >= need {
            break;
        }
        if !distinct[..nd].iter().any(|&d| configurations[d] == *q) {
            distinct[nd] = k;
            nd += 1;
        }
    }
    if nd < need {
        return Err(Error::DegenerateConfigurations { distinct: nd, need });
    }
    let mut tri = Triangular::<P>::new(count);
    for q in configurations {
        push(&chain, q, &[true; P], &mut tri);
    }
    finish(model, &chain, &tri, got, options)
}

/// What the analytical rules say about `model`, per parameter in layout order, without the
/// numerical check. Errors: those of [`MdhChain::new`] ([`Error::ParamCountMismatch`] when `P`
/// is neither the model's count nor the capacity of [`crate::dims`]).
pub fn rules<const N: usize, const P: usize>(
    model: &MdhModel<N>,
    options: &RedundancyOptions,
) -> Result<[Option<Rule>; P], Error> {
    let chain = MdhChain::<N, P>::new(*model)?;
    Ok(rules::apply(model, chain.layout(), tolerances(options)))
}

fn tolerances(o: &RedundancyOptions) -> rules::Tolerances {
    rules::Tolerances {
        angle: o.angle_tol,
        length: o.length_tol,
    }
}

/// Folds the three rows of the position Jacobian of `robot` at `q` into `tri`, with the
/// columns outside `mask` set to zero (the guards analyse the estimated set only; a run-time
/// robot's unused columns are zero and outside `tri`'s columns).
pub(crate) fn push<K: Kinematics<N, P>, const N: usize, const P: usize>(
    robot: &K,
    q: &JointVector<N>,
    mask: &[bool; P],
    tri: &mut Triangular<P>,
) {
    let (_, jac) = robot.position_jacobian(q);
    for row in 0..3 {
        tri.push_row(core::array::from_fn(|c| {
            if mask[c] {
                jac[(row, c)]
            } else {
                0.0
            }
        }));
    }
}

/// Rank cut: `(rank, threshold, gap)`.
/// Rank cut of the leading `n` singular values: `(rank, threshold, gap)`.
pub(crate) fn rank_cut<const P: usize>(
    sv: &[f64; P],
    n: usize,
    min_gap: f64,
) -> Result<(usize, f64, f64), Error> {
    let n = n.min(P);
    let s1 = sv.first().copied().unwrap_or(0.0);
    if n == 0 || s1 <= 0.0 || !s1.is_finite() {
        return Err(Error::AmbiguousRank {
            largest_gap: 0.0,
            smallest: 0.0,
        });
    }
    let floor = n as f64 * f64::EPSILON * s1;
    let c = |k: usize| sv[k].max(floor);
    let mut best = (0usize, 1.0f64);
    for k in 0..n - 1 {
        let g = c(k) / c(k + 1);
        if g > best.1 {
            best = (k, g);
        }
    }
    if best.1 >= min_gap {
        let k = best.0;
        return Ok((k + 1, crate::float::sqrt(c(k) * c(k + 1)), best.1));
    }
    let last = c(n - 1) / floor;
    if last >= min_gap {
        return Ok((n, crate::float::sqrt(c(n - 1) * floor), last));
    }
    Err(Error::AmbiguousRank {
        largest_gap: best.1,
        smallest: sv[n - 1] / s1,
    })
}

/// Columns whose norm is at most this fraction of the largest column's norm are zero.
const ZERO_COLUMN: f64 = 1e-11;

/// Dependency coefficients whose unit-scaled size is below this are not printed.
const PRINT_COEF: f64 = 1e-9;

/// The column norms of the rows stacked in `tri`, its columns scaled to unit norm, and their
/// singular values (descending).
///
/// A column that is zero up to rounding (theta_N with the tool point on the last axis comes out
/// near 1e-13 mm/rad) would become a random unit vector once scaled: it is clamped to an exact
/// zero. The largest column (a proximal theta, ~reach mm/rad) sets the scale; genuine columns
/// are at least ~1e-4 of it (mm/mm against reach mm/rad).
pub(crate) fn unit_columns<const P: usize>(
    tri: &Triangular<P>,
) -> ([f64; P], [[f64; P]; P], [f64; P]) {
    let mut norms = tri.column_norms();
    let largest = norms.iter().copied().fold(0.0, f64::max);
    for n in norms.iter_mut() {
        if *n <= ZERO_COLUMN * largest {
            *n = 0.0;
        }
    }
    let cols = tri.scaled_columns(&norms);
    let sv = singular_values(cols, tri.n);
    (norms, cols, sv)
}

/// The numerical half of the analysis, on the stacked factor of any set of rows.
pub(crate) struct Numerical<const P: usize> {
    /// Column norms of the stacked rows (rounding-level columns clamped to 0).
    pub(crate) norms: [f64; P],
    /// The factor's columns scaled to unit norm (zero columns stay zero), column-major.
    pub(crate) cols: [[f64; P]; P],
    /// Singular values of `cols`, descending.
    pub(crate) sv: [f64; P],
    pub(crate) rank: usize,
    pub(crate) threshold: f64,
    pub(crate) gap: f64,
    /// The identifiable set picked in the preference order.
    pub(crate) sel: Selection<P>,
    pub(crate) preference_honoured: bool,
}

/// Rank and selection of the rows stacked in `tri`: unit-scaled columns, the gap-based rank
/// cut, and the preference-ordered pick (base, joints in chain order, tool; the parameters
/// marked in `last` after all others).
pub(crate) fn numerical<const P: usize>(
    tri: &Triangular<P>,
    layout: &[ParamId; P],
    last: &[bool; P],
    min_gap: f64,
) -> Result<Numerical<P>, Error> {
    let (norms, cols, sv) = unit_columns(tri);
    let (rank, threshold, gap) = rank_cut(&sv, tri.n, min_gap)?;
    let mut order = [0usize; P];
    let mut n = 0;
    for pass in 0..2 {
        let named = pass == 1;
        for group in 0..3 {
            for (k, id) in layout.iter().enumerate().take(tri.n) {
                let g = if id.kind.is_base() {
                    0
                } else if id.kind.is_joint() {
                    1
                } else {
                    2
                };
                if g == group && last[k] == named {
                    order[n] = k;
                    n += 1;
                }
            }
        }
    }
    let (sel, preference_honoured) = select(&cols, &order[..n], threshold, rank);
    Ok(Numerical {
        norms,
        cols,
        sv,
        rank,
        threshold,
        gap,
        sel,
        preference_honoured,
    })
}

fn finish<const N: usize, const P: usize>(
    model: &MdhModel<N>,
    chain: &MdhChain<N, P>,
    tri: &Triangular<P>,
    configurations: usize,
    options: &RedundancyOptions,
) -> Result<Redundancy<P>, Error> {
    let layout = *chain.layout();
    let rule_hits = rules::apply(model, &layout, tolerances(options));
    let named: [bool; P] = core::array::from_fn(|k| rule_hits[k].is_some());
    let Numerical {
        norms,
        cols,
        sv,
        rank,
        threshold,
        gap,
        sel,
        preference_honoured,
    } = numerical(tri, &layout, &named, options.min_gap)?;

    let mut redundant: [Option<Redundant<P>>; P] = [None; P];
    for (j, slot) in redundant.iter_mut().enumerate().take(tri.n) {
        if sel.kept[j] {
            continue;
        }
        let mut compensation = [0.0; P];
        if norms[j] > 0.0 {
            let c = sel.dependency(j);
            for k in 0..P {
                if sel.kept[k] && c[k] != 0.0 {
                    compensation[k] = -c[k] * norms[j] / norms[k];
                }
            }
        }
        *slot = Some(Redundant {
            reason: match rule_hits[j] {
                Some(r) => Reason::Rule(r),
                None => Reason::Numerical,
            },
            compensation,
            residual: sel.residual[j],
        });
    }
    let mut kept_cols = [[0.0; P]; P];
    for k in 0..P {
        if sel.kept[k] {
            kept_cols[k] = cols[k];
        }
    }
    let kept_sv = singular_values(kept_cols, tri.n);
    let condition_number = if sel.count == 0 {
        f64::INFINITY
    } else {
        kept_sv[0] / kept_sv[sel.count - 1]
    };
    let root = crate::float::sqrt(configurations as f64);
    let x = chain.params();
    let rounded = core::array::from_fn(|k| {
        let target = crate::model::rounded_right_angle(x[k], options.angle_tol);
        target
            .filter(|_| layout[k].kind.is_angle())
            .map(|t| (x[k], t))
    });
    Ok(Redundancy {
        layout,
        param_count: tri.n,
        rank,
        kept: sel.kept,
        redundant,
        rules: rule_hits,
        singular_values: sv,
        column_scale: core::array::from_fn(|k| norms[k] / root),
        threshold,
        gap,
        condition_number,
        configurations,
        preference_honoured,
        rounded,
    })
}

/// Unit of a coefficient `d(k) / d(r)`.
fn ratio_unit(k: ParamId, r: ParamId) -> &'static str {
    match (k.unit(), r.unit()) {
        ("mm", "mm") => "mm/mm",
        ("mm", "rad") => "mm/rad",
        ("rad", "mm") => "rad/mm",
        ("rad", "rad") => "rad/rad",
        ("mm", _) => "mm Nm/rad",
        ("rad", _) => "Nm",
        (_, "mm") => "rad/(Nm mm)",
        (_, "rad") => "1/Nm",
        _ => "1",
    }
}

impl<const P: usize> fmt::Display for Redundancy<P> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let count = self.param_count.min(P);
        let smallest_kept = if self.rank > 0 {
            self.singular_values[self.rank - 1]
        } else {
            0.0
        };
        writeln!(
            f,
            "redundancy analysis: {count} parameters, rank {} ({} redundant), {} configurations",
            self.rank,
            count - self.rank,
            self.configurations
        )?;
        write!(
            f,
            "singular values (unit columns): largest {:.3e}, smallest kept {:.3e}",
            self.singular_values.first().copied().unwrap_or(0.0),
            smallest_kept
        )?;
        if self.rank < count {
            write!(
                f,
                ", largest dropped {:.3e}",
                self.singular_values[self.rank]
            )?;
        }
        writeln!(
            f,
            "; gap {:.2e}, threshold {:.2e}; condition number of the kept set {:.4e}",
            self.gap, self.threshold, self.condition_number
        )?;
        writeln!(
            f,
            "rules and numerical check: {}{}",
            if self.rules_agree() {
                "agree"
            } else {
                "DISAGREE (see the rows marked numerical / not confirmed)"
            },
            if self.preference_honoured {
                ""
            } else {
                "; preference order not honoured (largest-residual pivoting)"
            }
        )?;
        for (id, (v, target)) in self
            .names()
            .iter()
            .zip(&self.rounded)
            .filter_map(|(id, r)| r.map(|r| (id, r)))
        {
            writeln!(
                f,
                "vendor rounding: {id} = {} deg treated as {:.0} deg by the rules",
                crate::model::Deg(v),
                // A multiple of 90 deg; `+ 0.0` prints -0 as 0.
                libm::round(target.to_degrees()) + 0.0
            )?;
        }
        writeln!(
            f,
            "{:>3}  {:<9} {:<10} {:<27} reason / dependency",
            "#", "param", "status", "rule"
        )?;
        for k in 0..count {
            let id = self.layout[k];
            let rule = self.rules[k].map(|r| r.name()).unwrap_or("-");
            match &self.redundant[k] {
                None => {
                    write!(f, "{k:>3}  {id:<9} {:<10} ", "kept")?;
                    match &self.rules[k] {
                        Some(r) => write!(f, "{rule:<27} rule NOT confirmed by the numbers: {r}")?,
                        None => f.write_str(rule)?,
                    }
                    writeln!(f)?;
                }
                Some(r) => {
                    let source = match r.reason {
                        Reason::Rule(_) => "redundant",
                        Reason::Numerical => "numerical",
                    };
                    writeln!(f, "{k:>3}  {id:<9} {source:<10} {rule:<27} {}", r.reason)?;
                    let mut any = false;
                    for (kk, (c, id_k)) in r.compensation.iter().zip(self.names()).enumerate() {
                        let scaled = c.abs() * self.column_scale[kk] / self.column_scale[k];
                        if *c != 0.0 && scaled > PRINT_COEF {
                            if !any {
                                write!(f, "{:>53} compensate with:", "")?;
                                any = true;
                            }
                            write!(f, " {id_k} {c:+.6} {}", ratio_unit(*id_k, id))?;
                        }
                    }
                    if any {
                        writeln!(f, " (residual {:.1e})", r.residual)?;
                    }
                }
            }
        }
        write!(f, "singular values:")?;
        for s in &self.singular_values[..count] {
            write!(f, " {s:.3e}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamKind;

    fn zu18() -> MdhModel<6> {
        crate::model::zu18_for_tests()
    }

    #[test]
    fn zu18_rules_give_the_paper_list() {
        let hits = rules::<6, 32>(&zu18(), &RedundancyOptions::default()).unwrap();
        let layout = zu18().layout::<32>().unwrap();
        let mut names = [ParamId::global(ParamKind::ToolX); 10];
        let mut n = 0;
        for (id, h) in layout.iter().zip(&hits) {
            if h.is_some() {
                names[n] = *id;
                n += 1;
            }
        }
        assert_eq!(n, 10);
        let expect = [
            "d3", "d4", "theta5", "a5", "alpha5", "theta6", "z_t", "rx_t", "ry_t", "rz_t",
        ];
        for (id, e) in names.iter().zip(expect) {
            assert_eq!(Some(*id), ParamId::parse(e));
        }
    }

    #[test]
    fn rank_cut_finds_the_gap_and_rejects_a_continuum() {
        let sv = [3.0, 1.0, 1e-3, 1e-15, 0.0];
        let (rank, tau, gap) = rank_cut(&sv, 5, 1e6).unwrap();
        assert_eq!(rank, 3);
        assert!(tau < 1e-3 && tau > 1e-14 && gap > 1e9);
        let full = [2.0, 1.0, 0.5];
        assert_eq!(rank_cut(&full, 3, 1e6).unwrap().0, 3);
        let smear = [1.0, 1e-3, 1e-6, 1e-9, 1e-12, 1e-15];
        assert!(matches!(
            rank_cut(&smear, 6, 1e6),
            Err(Error::AmbiguousRank { .. })
        ));
    }
}
