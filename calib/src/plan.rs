//! Measurement planning: which configurations to measure, and how many.
//!
//! Everything here works on the *scaled identification Jacobian of the identifiable set*
//! ([`Design`]): the position Jacobian's columns of the parameters a redundancy analysis keeps
//! ([`Redundancy::kept`]), each divided by its [`Redundancy::column_scale`] (the column's RMS
//! per configuration, mm per unit of the parameter), so that millimetres and radians weigh
//! alike and every index is dimensionless. Only the nominal model and the configurations
//! are used, never measurements.
//!
//! - **Indices** ([`indices`]) of a pose set, from the singular values `s_1 >= .. >= s_m` of
//!   its stacked scaled Jacobian (`3M x m`): `O1 = (s_1 .. s_m)^(1/m)`, `O3 = s_m`, the noise
//!   amplification index `O4 = s_m^2 / s_1`, and the condition number `s_1 / s_m` (Sun and
//!   Hollerbach's O1 without their `1/sqrt(M)` normalisation, so sets of equal size compare).
//! - **Selection** ([`select`]): `M` of `K` candidates, D-optimal (largest `log det` of the
//!   information matrix `F = J^T J`). Greedy first, each step adding the candidate that
//!   raises `log det` most (by the determinant lemma, `det(I + J_c F^-1 J_c^T)`), from a tiny
//!   prior `F_0 = prior I` that makes the first steps well defined; then exchange passes in
//!   the spirit of Mitchell's DETMAX (Fedorov's exchange, one pose at a time): each selected
//!   pose in turn is taken out and the candidate that raises `log det` most put in its place
//!   (the same pose when none beats it), until a whole pass changes nothing, so that no
//!   single swap raises `log det` any more. `F^-1` and every
//!   candidate's `J_c F^-1 J_c^T` follow each step by rank-3 updates (Woodbury), refreshed
//!   from a fresh eigen-decomposition before the exchanges and every 32 of them. Deterministic:
//!   ties go to the lower candidate index.
//! - **Prediction** ([`predict`]): with a measurement noise `sigma` (mm, per axis, independent),
//!   least squares on the identifiable set has the parameter covariance `sigma^2 F^-1`
//!   (scaled; [`Prediction::covariance`] in the parameters' units), and the position error
//!   it leaves at a configuration `v` has the mean square `sigma^2 trace(J_v F^-1 J_v^T)`.
//!   Averaged over validation configurations this is [`Prediction::model_rms_mm`]; against
//!   measurements of the same noise add `3 sigma^2` ([`Prediction::total_rms_mm`]).
//!
//! Nothing allocates: the caller hands [`select`] one [`Candidate`] workspace per candidate
//! (`3 P + 9` doubles each). The rest lives on the stack: a few `P x P` matrices (about
//! `4 P^2` doubles, 92 KB for `P = 54`).
//!
//! ```
//! use calib::plan::{predict, select, Candidate, Design, PlanOptions};
//! use calib::redundancy::{analyze_at, RedundancyOptions};
//! use calib::{rng::Rng, sim::random_configuration, Kinematics, MdhChain, MdhJoint, MdhModel, Pose6};
//!
//! // The paper's ZU18 (mm, deg) with its tool 15 mm along the flange axis.
//! let r = |a, d, alpha, beta| MdhJoint::revolute_deg(a, d, alpha, 0.0, beta, [-170.0, 170.0]);
//! let model = MdhModel::new(
//!     [
//!         r(0.0, 142.65, 0.0, None),
//!         r(0.0, -181.65, 90.0, None),
//!         r(510.0, 0.0, 0.0, Some(0.0)),
//!         r(400.0, 27.65, 0.0, Some(0.0)),
//!         r(0.0, 115.0, 90.0, None),
//!         r(0.0, 103.5, -90.0, None),
//!     ],
//!     Pose6::translation(0.0, 0.0, 15.0),
//! );
//! let chain = MdhChain::<6, 32>::new(model)?;
//! let mut rng = Rng::seed_from_u64(1);
//! let candidates: Vec<_> = (0..300)
//!     .map(|_| random_configuration(&mut rng, &chain.joint_limits()))
//!     .collect();
//! // The identifiable set (22 of 32 parameters) and its column scales.
//! let design = Design::new(&analyze_at::<6, 32>(&model, &candidates, &RedundancyOptions::default())?);
//! let mut work = vec![Candidate::<32>::EMPTY; candidates.len()];
//! let mut chosen = [0; 15];
//! let s = select(&chain, &design, &candidates, &mut work, &mut chosen, &mut [], &PlanOptions::default())?;
//! let set: Vec<_> = chosen.iter().map(|&k| candidates[k]).collect();
//! // Noise 0.02 mm per axis: the calibrated model's predicted RMS error over the candidates.
//! let p = predict(&chain, &design, &set, &candidates, 0.02)?;
//! assert!(s.log_det >= s.greedy_log_det && p.model_rms_mm < 0.05);
//! # Ok::<(), calib::Error>(())
//! ```

// Index loops mirror the formulas (rows and columns of small matrices updated together).
#![allow(clippy::needless_range_loop)]

use nalgebra::{SMatrix, SVector};

use crate::chain::{JointVector, Kinematics, PositionJacobian};
use crate::error::Error;
use crate::linalg::{dot, Square, SymEigen};
use crate::redundancy::Redundancy;

/// The identifiable set and its column scales: which columns of the position Jacobian
/// planning uses, and how they are scaled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Design<const P: usize> {
    /// Layout index of each used column, the first [`len`](Self::len) entries.
    columns: [usize; P],
    /// Scale (mm per unit) of each used column.
    scale: [f64; P],
    /// Number of used columns.
    m: usize,
}

impl<const P: usize> Design<P> {
    /// The identifiable set of a redundancy analysis, with its column scales.
    pub fn new(redundancy: &Redundancy<P>) -> Self {
        let mut d = Design {
            columns: [0; P],
            scale: [0.0; P],
            m: 0,
        };
        for k in 0..redundancy.param_count.min(P) {
            let s = redundancy.column_scale[k];
            if redundancy.kept[k] && s > 0.0 && s.is_finite() {
                d.columns[d.m] = k;
                d.scale[d.m] = s;
                d.m += 1;
            }
        }
        d
    }

    /// Number of parameters in the set (`m`).
    pub fn len(&self) -> usize {
        self.m
    }

    /// `true` when the set is empty.
    pub fn is_empty(&self) -> bool {
        self.m == 0
    }

    /// Layout indices of the parameters in the set.
    pub fn columns(&self) -> &[usize] {
        &self.columns[..self.m]
    }

    /// The scaled rows (`3 x m`, in the first `m` entries) of configuration `q`.
    fn rows<K: Kinematics<N, P>, const N: usize>(&self, robot: &K, q: &JointVector<N>) -> Rows<P> {
        let mut jac = PositionJacobian::<P>::zeros();
        robot.position_jacobian_into(q, &mut jac);
        let mut r = [[0.0; P]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for c in 0..self.m {
                row[c] = jac[(i, self.columns[c])] / self.scale[c];
            }
        }
        r
    }
}

/// Three scaled Jacobian rows.
type Rows<const P: usize> = [[f64; P]; 3];

/// Observability indices of a pose set (see the [module docs](self)); dimensionless.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Indices {
    /// `(s_1 .. s_m)^(1/m)`: the geometric mean of the singular values.
    pub o1: f64,
    /// The smallest singular value `s_m`.
    pub o3: f64,
    /// The noise amplification index `s_m^2 / s_1`.
    pub o4: f64,
    /// `s_1 / s_m` (infinite when `s_m = 0`).
    pub condition_number: f64,
    /// `log det F = 2 sum log s_i` (minus infinity when singular).
    pub log_det: f64,
}

/// `sum log w_i` over `values` (minus infinity once one is not positive).
fn log_det(values: &[f64]) -> f64 {
    values
        .iter()
        .map(|&w| {
            if w > 0.0 {
                libm::log(w)
            } else {
                f64::NEG_INFINITY
            }
        })
        .sum()
}

/// The inverse `sum v_i v_i^T / w_i` of a decomposed `m x m` block (every `w_i` positive).
fn inverse<const P: usize>(e: &SymEigen<P>, m: usize) -> Square<P> {
    let mut inv = [[0.0; P]; P];
    for i in 0..m {
        let v = &e.vectors[i];
        for a in 0..m {
            let va = v[a] / e.values[i];
            for b in 0..m {
                inv[a][b] += va * v[b];
            }
        }
    }
    inv
}

/// The information matrix `F = sum_q J_q^T J_q` (scaled, `m x m`) of `configs`.
fn information<K: Kinematics<N, P>, const N: usize, const P: usize>(
    robot: &K,
    design: &Design<P>,
    configs: &[JointVector<N>],
) -> Square<P> {
    let mut f = [[0.0; P]; P];
    for q in configs {
        add_outer(&mut f, &design.rows(robot, q), design.m, 1.0);
    }
    f
}

/// `f += sign r^T r` on the leading `m x m` block.
fn add_outer<const P: usize>(f: &mut Square<P>, r: &Rows<P>, m: usize, sign: f64) {
    for row in r {
        for a in 0..m {
            let ra = sign * row[a];
            if ra == 0.0 {
                continue;
            }
            for b in 0..m {
                f[a][b] += ra * row[b];
            }
        }
    }
}

/// The observability indices of `configs` (see [`Indices`]).
///
/// Fails when the design is empty or an eigen-decomposition fails (not observed on finite
/// input); a set that does not measure every direction has `o3 = 0`.
pub fn indices<K: Kinematics<N, P>, const N: usize, const P: usize>(
    robot: &K,
    design: &Design<P>,
    configs: &[JointVector<N>],
) -> Result<Indices, Error> {
    let m = design.m;
    if m == 0 {
        return Err(Error::PlanSingular {
            poses: configs.len(),
        });
    }
    let e = SymEigen::new(&information(robot, design, configs), m)?;
    let (lmin, lmax) = (e.values[0].max(0.0), e.values[m - 1].max(0.0));
    let (smin, smax) = (libm::sqrt(lmin), libm::sqrt(lmax));
    let log_det = log_det(&e.values[..m]);
    Ok(Indices {
        o1: if log_det.is_finite() {
            libm::exp(0.5 * log_det / m as f64)
        } else {
            0.0
        },
        o3: smin,
        o4: if smax > 0.0 { lmin / smax } else { 0.0 },
        condition_number: if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        },
        log_det,
    })
}

/// The workspace [`select`] keeps for one candidate: its scaled rows and `J_c F^-1 J_c^T`.
#[derive(Clone, Copy, Debug)]
pub struct Candidate<const P: usize> {
    rows: Rows<P>,
    g: [[f64; 3]; 3],
    selected: bool,
}

impl<const P: usize> Candidate<P> {
    /// An empty workspace entry (`select` fills it).
    pub const EMPTY: Self = Candidate {
        rows: [[0.0; P]; 3],
        g: [[0.0; 3]; 3],
        selected: false,
    };
}

/// Options of [`select`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanOptions {
    /// The prior `F_0 = prior I` of the greedy start (scaled units, where one configuration
    /// gives about 1 per parameter). Default `1e-6`: it decides only the first steps, before
    /// the set reaches full rank, and changes `log det` of a full-rank selection by about
    /// `m prior / s_m^2`.
    pub prior: f64,
    /// Most exchanges. Default 10 000 (a selection of 40 out of 1000 for a UR10 with its
    /// base made 7).
    pub max_exchanges: usize,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            prior: 1e-6,
            max_exchanges: 10_000,
        }
    }
}

/// What [`select`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Selection {
    /// `log det F` of the greedy selection (scaled, without the prior).
    pub greedy_log_det: f64,
    /// `log det F` of the final selection.
    pub log_det: f64,
    /// Exchanges made (swaps of a selected pose for another candidate).
    pub exchanges: usize,
}

/// The state of a selection: `F^-1` (with the prior) and every candidate's `g`.
struct State<'w, const P: usize> {
    m: usize,
    prior: f64,
    inv: Square<P>,
    work: &'w mut [Candidate<P>],
}

impl<const P: usize> State<'_, P> {
    /// `F^-1` and every `g` afresh from the selected candidates.
    fn refresh(&mut self) -> Result<(), Error> {
        let m = self.m;
        let mut f = [[0.0; P]; P];
        for (a, row) in f.iter_mut().enumerate().take(m) {
            row[a] = self.prior;
        }
        for c in self.work.iter().filter(|c| c.selected) {
            add_outer(&mut f, &c.rows, m, 1.0);
        }
        let e = SymEigen::new(&f, m)?;
        if e.values[..m].iter().any(|&w| w.is_nan() || w <= 0.0) {
            return Err(Error::PlanSingular {
                poses: self.work.iter().filter(|c| c.selected).count(),
            });
        }
        self.inv = inverse(&e, m);
        for k in 0..self.work.len() {
            let u = self.times_inv(k);
            let c = &mut self.work[k];
            for i in 0..3 {
                for j in 0..3 {
                    c.g[i][j] = dot(&c.rows[i][..m], &u[j][..m]);
                }
            }
        }
        Ok(())
    }

    /// `u = F^-1 r_k^T`, as three `m`-vectors.
    fn times_inv(&self, k: usize) -> [[f64; P]; 3] {
        let m = self.m;
        let r = &self.work[k].rows;
        let mut u = [[0.0; P]; 3];
        for (ui, ri) in u.iter_mut().zip(r) {
            for a in 0..m {
                ui[a] = dot(&self.inv[a][..m], &ri[..m]);
            }
        }
        u
    }

    /// The rank-3 change of adding (`sign = 1`) or removing (`sign = -1`) candidate `k`:
    /// `u = F^-1 r_k^T`, `S^-1 = (I + sign g_k)^-1` and `det S`.
    fn change(&self, k: usize, sign: f64) -> ([[f64; P]; 3], [[f64; 3]; 3], f64) {
        let u = self.times_inv(k);
        let (det, s_inv) = inverse3(&add_identity(&self.work[k].g, sign));
        (u, s_inv, det)
    }

    /// `(r_c u) S^-1 (r_c u)^T`: the change of `g_c` (times `-sign`).
    fn g_change(&self, c: usize, u: &[[f64; P]; 3], s_inv: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        let m = self.m;
        let rows = &self.work[c].rows;
        let mut a3 = [[0.0; 3]; 3];
        for (row, r) in a3.iter_mut().zip(rows) {
            for (x, uj) in row.iter_mut().zip(u) {
                *x = dot(&r[..m], &uj[..m]);
            }
        }
        mul3(&mul3(&a3, s_inv), &transpose3(&a3))
    }

    /// Adds (`sign = 1`) or removes (`sign = -1`) candidate `k`: rank-3 updates of `F^-1`
    /// and of every `g`. Returns `log det` of the change, `log det(I + sign g_k)`.
    fn update(&mut self, k: usize, sign: f64) -> f64 {
        let m = self.m;
        let (u, s_inv, det) = self.change(k, sign);
        // F^-1 -= sign u S^-1 u^T: w = S^-1 u^T first (3 x m).
        let mut w = [[0.0; P]; 3];
        for (i, wi) in w.iter_mut().enumerate() {
            for a in 0..m {
                wi[a] = s_inv[i][0] * u[0][a] + s_inv[i][1] * u[1][a] + s_inv[i][2] * u[2][a];
            }
        }
        for a in 0..m {
            let (u0, u1, u2) = (sign * u[0][a], sign * u[1][a], sign * u[2][a]);
            let row = &mut self.inv[a];
            for b in 0..m {
                row[b] -= u0 * w[0][b] + u1 * w[1][b] + u2 * w[2][b];
            }
        }
        for c in 0..self.work.len() {
            let t = self.g_change(c, &u, &s_inv);
            let g = &mut self.work[c].g;
            for i in 0..3 {
                for j in 0..3 {
                    g[i][j] -= sign * t[i][j];
                }
            }
        }
        self.work[k].selected = sign > 0.0;
        libm::log(det)
    }

    /// With the selected candidate `out` taken out: the unselected candidate (or `out`) whose
    /// addition would raise `log det` most, and the net change of that swap. Changes nothing.
    fn best_swap(&self, out: usize) -> (usize, f64) {
        let (u, s_inv, det) = self.change(out, -1.0);
        let loss = libm::log(det.max(f64::MIN_POSITIVE));
        let mut best = (out, 0.0);
        for c in 0..self.work.len() {
            if self.work[c].selected && c != out {
                continue;
            }
            // g_c without `out`: g_c + (r_c u) S^-1 (r_c u)^T.
            let t = self.g_change(c, &u, &s_inv);
            let mut g = self.work[c].g;
            for i in 0..3 {
                for j in 0..3 {
                    g[i][j] += t[i][j];
                }
            }
            let net = libm::log(det3(&add_identity(&g, 1.0))) + loss;
            if c != out && net > best.1 {
                best = (c, net);
            }
        }
        best
    }

    /// The unselected candidate whose addition raises `log det` most, with that gain.
    fn best_addition(&self) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for (k, c) in self.work.iter().enumerate() {
            if c.selected {
                continue;
            }
            let gain = libm::log(det3(&add_identity(&c.g, 1.0)));
            if best.is_none_or(|(_, b)| gain > b) {
                best = Some((k, gain));
            }
        }
        best
    }

    /// Mean of `trace(g_c)` over all candidates: the predicted mean square error per unit
    /// noise variance, with the candidates as validation set.
    fn mean_trace(&self) -> f64 {
        let n = self.work.len().max(1) as f64;
        self.work
            .iter()
            .map(|c| c.g[0][0] + c.g[1][1] + c.g[2][2])
            .sum::<f64>()
            / n
    }
}

fn identity3() -> [[f64; 3]; 3] {
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
}

fn add_identity(g: &[[f64; 3]; 3], sign: f64) -> [[f64; 3]; 3] {
    let mut s = identity3();
    for i in 0..3 {
        for j in 0..3 {
            s[i][j] += sign * g[i][j];
        }
    }
    s
}

fn det3(a: &[[f64; 3]; 3]) -> f64 {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}

/// Determinant and inverse (adjugate over determinant).
fn inverse3(a: &[[f64; 3]; 3]) -> (f64, [[f64; 3]; 3]) {
    let det = det3(a);
    let mut inv = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let (r0, r1) = ((j + 1) % 3, (j + 2) % 3);
            let (c0, c1) = ((i + 1) % 3, (i + 2) % 3);
            inv[i][j] = (a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]) / det;
        }
    }
    (det, inv)
}

fn mul3(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn transpose3(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut t = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            t[i][j] = a[j][i];
        }
    }
    t
}

/// Selects `chosen.len()` of `candidates` (see the [module docs](self)), writing their
/// indices into `chosen` in ascending order.
///
/// `work` holds one entry per candidate (any contents: it is overwritten). `curve`, when not
/// empty, receives the predicted model RMS error per unit noise (`sqrt(mean trace(g_c))`,
/// the candidates as validation set; multiply by `sigma` for mm) of the greedy prefixes of
/// 1, 2, .. `curve.len()` poses, which may be more than `chosen.len()` (the greedy order
/// continues; entries before full rank are dominated by the prior and meaningless).
///
/// Errors: [`Error::PlanTooManyPoses`] (more poses than candidates, or a `curve` longer than
/// the candidates), [`Error::PlanTooFewPoses`] (`3 M` below the identifiable set),
/// [`Error::CandidateOutsideLimits`], [`Error::InvalidOption`] (a `work` slice of the wrong
/// length, a prior that is not positive), [`Error::PlanSingular`] (the candidates do not
/// measure every direction of the set).
pub fn select<K: Kinematics<N, P>, const N: usize, const P: usize>(
    robot: &K,
    design: &Design<P>,
    candidates: &[JointVector<N>],
    work: &mut [Candidate<P>],
    chosen: &mut [usize],
    curve: &mut [f64],
    options: &PlanOptions,
) -> Result<Selection, Error> {
    let (m, count, select) = (design.m, candidates.len(), chosen.len());
    if select > count || curve.len() > count {
        return Err(Error::PlanTooManyPoses {
            select: select.max(curve.len()),
            candidates: count,
        });
    }
    if 3 * select < m || m == 0 {
        return Err(Error::PlanTooFewPoses {
            select,
            identifiable: m,
        });
    }
    if work.len() != count {
        return Err(Error::InvalidOption {
            option: "planning workspace length (one entry per candidate)",
            value: work.len() as f64,
        });
    }
    if !(options.prior > 0.0 && options.prior.is_finite()) {
        return Err(Error::InvalidOption {
            option: "planning prior (> 0)",
            value: options.prior,
        });
    }
    let limits = robot.joint_limits();
    for (k, q) in candidates.iter().enumerate() {
        for (j, [lo, hi]) in limits.iter().enumerate() {
            if !(q[j] >= *lo && q[j] <= *hi) {
                return Err(Error::CandidateOutsideLimits {
                    candidate: k,
                    joint: j + 1,
                    value: q[j],
                    lower: *lo,
                    upper: *hi,
                });
            }
        }
    }
    for (w, q) in work.iter_mut().zip(candidates) {
        *w = Candidate {
            rows: design.rows(robot, q),
            g: [[0.0; 3]; 3],
            selected: false,
        };
    }
    let mut state = State {
        m,
        prior: options.prior,
        inv: [[0.0; P]; P],
        work,
    };
    // F^-1 = I / prior, g_c = r_c r_c^T / prior.
    for a in 0..m {
        state.inv[a][a] = 1.0 / options.prior;
    }
    for c in state.work.iter_mut() {
        for i in 0..3 {
            for j in 0..3 {
                c.g[i][j] =
                    (0..m).map(|a| c.rows[i][a] * c.rows[j][a]).sum::<f64>() / options.prior;
            }
        }
    }
    // Greedy, as far as the curve asks; the first `select` are the start of the exchanges.
    let steps = select.max(curve.len());
    let mut order_end = 0;
    for step in 0..steps {
        let Some((k, _)) = state.best_addition() else {
            break;
        };
        state.update(k, 1.0);
        if step < select {
            chosen[step] = k;
            order_end = step + 1;
        }
        if let Some(c) = curve.get_mut(step) {
            *c = libm::sqrt(state.mean_trace().max(0.0));
        }
    }
    // Back to the first `select` greedy poses (removal needs the chosen poses' `g`).
    for c in state.work.iter_mut() {
        c.selected = false;
    }
    for &k in &chosen[..order_end] {
        state.work[k].selected = true;
    }
    state.refresh()?;
    let greedy_log_det = log_det_of(design, state.work)?;
    // Exchange passes: each selected pose in turn is taken out and the best candidate (it, or
    // another one) put in its place, until a whole pass changes nothing. Then no single swap
    // raises log det.
    let mut exchanges = 0;
    'passes: loop {
        let mut changed = false;
        for slot in 0..select {
            let out = chosen[slot];
            let (add, net) = state.best_swap(out);
            if add == out || net <= 1e-10 {
                continue;
            }
            state.update(out, -1.0);
            state.update(add, 1.0);
            chosen[slot] = add;
            changed = true;
            exchanges += 1;
            // Rank updates drift; a fresh start every so often keeps them exact.
            if exchanges % 32 == 0 {
                state.refresh()?;
            }
            if exchanges >= options.max_exchanges {
                break 'passes;
            }
        }
        if !changed {
            break;
        }
    }
    let mut n = 0;
    for (k, c) in state.work.iter().enumerate() {
        if c.selected {
            chosen[n] = k;
            n += 1;
        }
    }
    let log_det = log_det_of(design, state.work)?;
    Ok(Selection {
        greedy_log_det,
        log_det,
        exchanges,
    })
}

/// `log det F` (no prior) of the selected candidates.
fn log_det_of<const P: usize>(design: &Design<P>, work: &[Candidate<P>]) -> Result<f64, Error> {
    let mut f = [[0.0; P]; P];
    for c in work.iter().filter(|c| c.selected) {
        add_outer(&mut f, &c.rows, design.m, 1.0);
    }
    let e = SymEigen::new(&f, design.m)?;
    Ok(log_det(&e.values[..design.m]))
}

/// The predicted accuracy of least squares on a pose set (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction<const P: usize> {
    /// RMS over the validation configurations of the position error the identified model
    /// leaves (mm): the parameter uncertainty alone.
    pub model_rms_mm: f64,
    /// The RMS a validation against measurements of the same noise shows (mm):
    /// `sqrt(model_rms_mm^2 + 3 sigma^2)`.
    pub total_rms_mm: f64,
    /// Parameter covariance in layout order and the parameters' units (mm^2, mm rad, rad^2);
    /// zero outside the identifiable set.
    pub covariance: SMatrix<f64, P, P>,
    /// Standard deviation of each parameter (square root of the diagonal).
    pub std_errors: SVector<f64, P>,
}

/// The predicted accuracy of measuring `selected` with noise `sigma` (mm per axis), over the
/// `validation` configurations.
///
/// Errors: [`Error::PlanSingular`] when `selected` does not measure every direction of the
/// set, [`Error::InvalidOption`] for a negative or non-finite `sigma` or no validation
/// configuration.
pub fn predict<K: Kinematics<N, P>, const N: usize, const P: usize>(
    robot: &K,
    design: &Design<P>,
    selected: &[JointVector<N>],
    validation: &[JointVector<N>],
    sigma: f64,
) -> Result<Prediction<P>, Error> {
    if !(sigma >= 0.0 && sigma.is_finite()) {
        return Err(Error::InvalidOption {
            option: "planning noise sigma (>= 0 mm)",
            value: sigma,
        });
    }
    if validation.is_empty() {
        return Err(Error::InvalidOption {
            option: "planning validation configurations (at least one)",
            value: 0.0,
        });
    }
    let m = design.m;
    let singular = Error::PlanSingular {
        poses: selected.len(),
    };
    if m == 0 {
        return Err(singular);
    }
    let e = SymEigen::new(&information(robot, design, selected), m)?;
    // Directions below rounding relative to the strongest are unmeasured.
    let (weakest, strongest) = (e.values[0], e.values[m - 1]);
    if weakest.is_nan() || weakest <= 1e-12 * strongest {
        return Err(singular);
    }
    let inv = inverse(&e, m);
    let mut sum = 0.0;
    for q in validation {
        let r = design.rows(robot, q);
        for row in &r {
            for a in 0..m {
                let ia: f64 = (0..m).map(|b| inv[a][b] * row[b]).sum();
                sum += row[a] * ia;
            }
        }
    }
    let model = sigma * libm::sqrt((sum / validation.len() as f64).max(0.0));
    let mut covariance = SMatrix::<f64, P, P>::zeros();
    for a in 0..m {
        for b in 0..m {
            covariance[(design.columns[a], design.columns[b])] =
                sigma * sigma * inv[a][b] / (design.scale[a] * design.scale[b]);
        }
    }
    let std_errors = SVector::<f64, P>::from_fn(|k, _| libm::sqrt(covariance[(k, k)].max(0.0)));
    Ok(Prediction {
        model_rms_mm: model,
        total_rms_mm: libm::sqrt(model * model + 3.0 * sigma * sigma),
        covariance,
        std_errors,
    })
}
