//! K-fold cross-validation over poses, with normal equations accumulated per fold.
//!
//! A pose (its three position rows) belongs to exactly one fold. The assignment is a seeded
//! pseudo-random permutation of the pose indices computed on the fly ([`FoldAssignment`]), so
//! no per-pose storage is needed: pose `i` goes to fold `perm(i) mod k`, which makes the folds
//! balanced (sizes differ by at most one). The caller accumulates one [`NormalEquations`] per
//! fold; fold `f` is trained on `total - fold_f` and validated on `fold_f`
//! ([`cross_validate`]). Memory: `k` accumulators of `8 P^2 + 8 P + 32` bytes, whatever the
//! number of poses.

use super::qr::QrAccumulator;
use super::ridge::NULL_TOL;
use super::NormalEquations;
use crate::linalg::{dot, Square, Tridiagonal};
use crate::Error;

/// Largest number of folds the solvers accept (their per-fold storage is sized for it).
pub const MAX_FOLDS: usize = 10;

/// Relative tolerance within which two cross-validation errors count as equal (the larger,
/// safer `lambda` is then chosen). Far below the sampling uncertainty of a CV error.
pub const CV_TIE: f64 = 1e-6;

/// Largest number of `lambda` values in a [`LambdaGrid`].
pub const MAX_LAMBDAS: usize = 64;

/// Shifted tridiagonal solves done at once by [`cross_validate`]
/// ([`Tridiagonal::solve_shifted_differences`]: their chains of divisions interleave).
const SHIFTS: usize = 4;

/// Seeded assignment of `poses` pose indices to `folds` folds through a pseudo-random
/// permutation (a four-round Feistel network with cycle walking), computed per index in `O(1)`
/// time and memory.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FoldAssignment {
    poses: usize,
    folds: usize,
    half_bits: u32,
    keys: [u64; 4],
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl FoldAssignment {
    /// Assigns `poses` poses to `folds` folds with the permutation seeded by `seed`.
    ///
    /// Fails with [`Error::InvalidOption`] unless `2 <= folds <= MAX_FOLDS`, and with
    /// [`Error::TooFewSamples`] when there are fewer poses than folds.
    pub(crate) fn new(poses: usize, folds: usize, seed: u64) -> Result<Self, Error> {
        if !(2..=MAX_FOLDS).contains(&folds) {
            return Err(Error::InvalidOption {
                option: "folds (2 ..= 10)",
                value: folds as f64,
            });
        }
        if poses < folds {
            return Err(Error::TooFewSamples {
                got: poses,
                need: folds,
            });
        }
        // Smallest even bit width 2h with 2^(2h) >= poses (h >= 1).
        let bits = usize::BITS - (poses.saturating_sub(1)).leading_zeros();
        let half_bits = bits.div_ceil(2).max(1);
        let mut k = seed;
        let keys = core::array::from_fn(|_| {
            k = splitmix(k);
            k
        });
        Ok(FoldAssignment {
            poses,
            folds,
            half_bits,
            keys,
        })
    }

    /// Number of folds.
    pub(crate) fn folds(&self) -> usize {
        self.folds
    }

    /// Position of pose `i` in the permutation (a bijection of `0..poses`).
    pub(crate) fn permute(&self, i: usize) -> usize {
        let mask = (1u64 << self.half_bits) - 1;
        let mut x = i as u64;
        loop {
            let (mut l, mut r) = (x >> self.half_bits, x & mask);
            for key in &self.keys {
                let f = splitmix(r ^ key) & mask;
                (l, r) = (r, l ^ f);
            }
            x = (l << self.half_bits) | r;
            // Cycle walking: the domain 2^(2h) is below 4 * poses, so this ends quickly.
            if (x as usize) < self.poses {
                return x as usize;
            }
        }
    }

    /// Fold of pose `i` (`0..folds`).
    pub(crate) fn fold_of(&self, i: usize) -> usize {
        self.permute(i) % self.folds
    }
}

/// A logarithmic grid of `count` regularisation weights from `min` to `max` (both included).
///
/// `lambda` multiplies `|x|^2` in unit-column-scaled coordinates: a column of the scaled
/// training Jacobian at the nominal model has unit norm, so `lambda = 1` weighs the prior like
/// the whole data of one parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LambdaGrid {
    /// Smallest `lambda` (> 0).
    pub min: f64,
    /// Largest `lambda` (>= `min`).
    pub max: f64,
    /// Number of values, `1 ..= MAX_LAMBDAS`.
    pub count: usize,
}

impl Default for LambdaGrid {
    /// `1e-20 ..= 1e2`, two values per decade (45 values). The low end lies below the squared
    /// singular value of the weakest identifiable direction of the ZU18 experiment (about
    /// `(4e-8)^2` in unit-scaled columns), so that noise-free data can be fitted to the
    /// precision of the kinematics; the high end shrinks everything to the nominal model.
    fn default() -> Self {
        LambdaGrid {
            min: 1e-20,
            max: 1e2,
            count: 45,
        }
    }
}

impl LambdaGrid {
    /// Checks the grid: finite, `0 < min <= max`, `1 <= count <= MAX_LAMBDAS`.
    pub fn validate(&self) -> Result<(), Error> {
        if self.count == 0 || self.count > MAX_LAMBDAS {
            return Err(Error::InvalidOption {
                option: "lambda grid count (1 ..= 64)",
                value: self.count as f64,
            });
        }
        if !(self.min > 0.0 && self.min.is_finite()) {
            return Err(Error::InvalidOption {
                option: "lambda grid min (> 0)",
                value: self.min,
            });
        }
        if !(self.max >= self.min && self.max.is_finite()) {
            return Err(Error::InvalidOption {
                option: "lambda grid max (>= min)",
                value: self.max,
            });
        }
        Ok(())
    }

    /// Value `k` of the grid (`k < count`).
    pub fn value(&self, k: usize) -> f64 {
        self.value_between(libm::log(self.min), libm::log(self.max), k)
    }

    /// Value `k` from the logarithms of `min` and `max` (so that filling a curve takes them
    /// once).
    fn value_between(&self, log_min: f64, log_max: f64, k: usize) -> f64 {
        if self.count <= 1 {
            return self.min;
        }
        let t = k as f64 / (self.count - 1) as f64;
        libm::exp(log_min * (1.0 - t) + log_max * t)
    }
}

/// The cross-validation curve of one iteration: held-out RMS position error (mm) per `lambda`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CvCurve {
    /// The `lambda` values (first `len` entries).
    pub lambdas: [f64; MAX_LAMBDAS],
    /// Held-out RMS position error (mm) predicted by the linearised model, per `lambda`:
    /// `sqrt(sum over folds of sum_i w_i |e_i - J_i u_f|^2 / sum_i w_i)`.
    pub rms: [f64; MAX_LAMBDAS],
    /// Number of grid values.
    pub len: usize,
    /// Index of the chosen `lambda` (see [`CvRule`]).
    pub best: usize,
    /// Index of the smallest held-out error.
    pub min: usize,
}

/// How the cross-validation curve picks `lambda`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CvRule {
    /// The smallest held-out error (the larger `lambda` within [`CV_TIE`]).
    #[default]
    Min,
    /// The largest `lambda` whose held-out error is within one standard error (over folds) of
    /// the smallest (Breiman et al.; `lambda.1se` of glmnet): prefers the more regularised of
    /// statistically indistinguishable models, which keeps weakly identifiable directions
    /// from being fitted to noise when data are few. On the paper's experiment (40 poses,
    /// sigma 0.02 mm, 20 seeds) it is 5 % worse than [`Min`](Self::Min): 0.0160 mm against
    /// 0.0152 mm mean validation error.
    OneStandardError,
}

impl CvCurve {
    /// An empty curve.
    pub const EMPTY: CvCurve = CvCurve {
        lambdas: [0.0; MAX_LAMBDAS],
        rms: [0.0; MAX_LAMBDAS],
        len: 0,
        best: 0,
        min: 0,
    };

    /// The chosen `lambda` (0 for an empty curve).
    pub fn lambda(&self) -> f64 {
        if self.len == 0 {
            0.0
        } else {
            self.lambdas[self.best]
        }
    }

    /// The smallest held-out RMS (mm; 0 for an empty curve).
    pub fn best_rms(&self) -> f64 {
        if self.len == 0 {
            0.0
        } else {
            self.rms[self.best]
        }
    }

    /// `(lambda, rms)` pairs.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.lambdas[..self.len]
            .iter()
            .copied()
            .zip(self.rms[..self.len].iter().copied())
    }
}

/// K-fold cross-validation of the ridge solve towards `prior` over `grid`.
///
/// `folds[f]` holds the symmetrised normal equations of fold `f`, `factors[f]` its triangular
/// factor (the same poses, [`QrAccumulator`]), `total` the sum of the normal equations. For each
/// fold, one Householder tridiagonalisation `Q^T (G - G_f) Q = T` of its training Gram matrix
/// (`(4/3) n^3` flops, [`Tridiagonal`]), the training right-hand side, the prior and the rows of
/// the held-out factor moved into the basis of `Q` (`2 n^2` each), then every `lambda` in
/// `O(n)` for the tridiagonal solve `(T + lambda I) y = Q^T (b - lambda xi)` plus `rows * n` for
/// the held-out error `|z_f - R_f Q y|^2 + rest_f`, which does not suffer the cancellation of
/// `u^T G_f u - 2 b_f^T u + e_f^T e_f`. Fails with [`Error::InvalidOption`] unless there is
/// one factor per fold.
///
/// Picks the `lambda` with the smallest held-out error (the larger `lambda` among values within
/// a relative [`CV_TIE`]), or by `rule`. The Gram matrix does not resolve directions whose
/// eigenvalue is below [`NULL_TOL`] of the largest: values of `lambda` below
/// `NULL_TOL * g` (`g` the Gershgorin bound of `T`, between one and three times the largest
/// eigenvalue) are evaluated at that floor, so the curve is flat there, and along numerically
/// null directions the solution stays at the prior. [`cross_validate_precise`] resolves the low
/// end from the triangular factors when the choice falls that low.
pub(crate) fn cross_validate<const P: usize>(
    folds: &[NormalEquations<P>],
    factors: &[QrAccumulator<P>],
    total: &NormalEquations<P>,
    prior: &[f64; P],
    grid: &LambdaGrid,
    rule: CvRule,
) -> Result<CvCurve, Error> {
    grid.validate()?;
    if factors.len() != folds.len() {
        return Err(Error::InvalidOption {
            option: "cross-validation factors (one per fold)",
            value: factors.len() as f64,
        });
    }
    let mut curve = CvCurve::EMPTY;
    curve.len = grid.count;
    let (log_min, log_max) = (libm::log(grid.min), libm::log(grid.max));
    for (k, l) in curve.lambdas[..grid.count].iter_mut().enumerate() {
        *l = grid.value_between(log_min, log_max, k);
    }
    // Columns that vanish on every pose (zero diagonal of the total Gram matrix, e.g. tool
    // rotations under position measurements) are exactly null in every fold: the solution
    // stays at the prior there and the held-out error does not depend on them. Leave them out.
    let mut keep = [0usize; P];
    let mut n = 0;
    for j in 0..total.n {
        if total.gram[j][j] != 0.0 {
            keep[n] = j;
            n += 1;
        }
    }
    let compact = |x: &[f64; P]| -> [f64; P] {
        let mut out = [0.0; P];
        for (o, &j) in out.iter_mut().zip(&keep[..n]) {
            *o = x[j];
        }
        out
    };
    let prior_c = compact(prior);
    // Per-fold mean squared held-out error, for the standard error of the CV estimate.
    let mut fold_mse = [[0.0; MAX_LAMBDAS]; MAX_FOLDS];
    // The training Gram matrix and the held-out factor in its basis, reused by every fold.
    let mut g = [[0.0; P]; P];
    let mut yt = [[0.0; P]; P];
    for ((fold, factor), mse) in folds.iter().zip(factors).zip(fold_mse.iter_mut()) {
        for (ga, &ja) in g.iter_mut().zip(&keep[..n]) {
            let (t, f) = (&total.gram[ja], &fold.gram[ja]);
            for (gab, &jb) in ga.iter_mut().zip(&keep[..n]) {
                *gab = t[jb] - f[jb];
            }
        }
        let tri = Tridiagonal::new(&g, n);
        let mut beta = [0.0; P];
        for (b, &j) in beta.iter_mut().zip(&keep[..n]) {
            *b = total.rhs[j] - fold.rhs[j];
        }
        tri.to_basis(&mut beta[..n]);
        let mut zeta = prior_c;
        tri.to_basis(&mut zeta[..n]);
        let floor = NULL_TOL * tri.spectral_bound();
        let held = HeldOut::new(&tri, factor, &keep[..n], &mut yt);
        let fw = fold.weight.max(f64::MIN_POSITIVE);
        // The distinct shifts (the grid is ascending, so values clamped to the floor are
        // adjacent), solved `SHIFTS` at a time.
        let mut shifts = [0.0; MAX_LAMBDAS];
        let mut of = [0usize; MAX_LAMBDAS];
        let mut count = 0;
        for (o, &lambda) in of.iter_mut().zip(&curve.lambdas[..grid.count]) {
            let l = lambda.max(floor);
            if count == 0 || shifts[count - 1] != l {
                shifts[count] = l;
                count += 1;
            }
            *o = count - 1;
        }
        let mut value = [0.0; MAX_LAMBDAS];
        for c in (0..count).step_by(SHIFTS) {
            let ls: [f64; SHIFTS] = core::array::from_fn(|j| shifts[(c + j).min(count - 1)]);
            let ys = tri.solve_shifted_differences(&ls, &beta, &zeta, &ls);
            for (v, y) in value[c..count.min(c + SHIFTS)].iter_mut().zip(&ys) {
                *v = match y {
                    Some(y) => held.value(y).max(0.0),
                    None => f64::INFINITY,
                };
            }
        }
        for ((ss, m), &o) in curve.rms[..grid.count]
            .iter_mut()
            .zip(mse.iter_mut())
            .zip(&of[..grid.count])
        {
            let r = value[o];
            *ss += r;
            *m = r / fw;
        }
    }
    let weight = total.weight.max(f64::MIN_POSITIVE);
    let mut best = 0;
    for k in 0..grid.count {
        curve.rms[k] /= weight; // mean squared error for now
        if curve.rms[k] < curve.rms[best] {
            best = k;
        }
    }
    curve.min = best;
    let limit = match rule {
        CvRule::Min => curve.rms[best] * (1.0 + CV_TIE),
        CvRule::OneStandardError => {
            let k = folds.len().min(MAX_FOLDS);
            let mean = fold_mse[..k].iter().map(|m| m[best]).sum::<f64>() / k as f64;
            let var = fold_mse[..k]
                .iter()
                .map(|m| (m[best] - mean) * (m[best] - mean))
                .sum::<f64>()
                / (k.max(2) - 1) as f64;
            curve.rms[best] * (1.0 + CV_TIE) + crate::float::sqrt(var / k as f64)
        }
    };
    curve.best = (best..grid.count)
        .rev()
        .find(|&k| curve.rms[k] <= limit)
        .unwrap_or(best);
    for v in curve.rms[..grid.count].iter_mut() {
        *v = crate::float::sqrt(*v);
    }
    Ok(curve)
}

/// A held-out fold's residual `|z - R u|^2 + rest` (from its triangular factor) in the
/// coordinates `y` of the training basis (`u = Q y`): `|z - Y y|^2 + rest` with `Y = R Q`.
/// Setting up costs `2 n^2` flops per row of `R`, each evaluation `rows * n` multiply-adds.
/// `Y` is stored transposed, so that both the set-up and the evaluations run along its columns.
struct HeldOut<'a, const P: usize> {
    n: usize,
    /// `yt[j][i] = Y[i][j]` for the first `rows` rows of `Y`: only the rows of `R` that are not
    /// exactly zero (with their `z`); a fold of `p` poses has at most `3 p` of them, and the
    /// others contribute exactly 0.
    yt: &'a Square<P>,
    z: [f64; P],
    rows: usize,
    rest: f64,
}

impl<'a, const P: usize> HeldOut<'a, P> {
    /// `keep` lists the columns of the factor that are in use (ascending; the others are zero
    /// in every row). `yt` is the storage of `Y` (its leading `n x rows` block is overwritten).
    fn new(
        tri: &Tridiagonal<P>,
        fold: &QrAccumulator<P>,
        keep: &[usize],
        yt: &'a mut Square<P>,
    ) -> Self {
        let n = tri.n.min(keep.len());
        let m = fold.n;
        let mut z = [0.0; P];
        let mut rows = 0;
        for (i, (ri, &zi)) in fold.r.iter().zip(&fold.z).enumerate().take(m) {
            if zi == 0.0 && ri[i..m].iter().all(|&x| x == 0.0) {
                continue;
            }
            for (yj, &j) in yt.iter_mut().zip(&keep[..n]) {
                yj[rows] = if j >= i { ri[j] } else { 0.0 };
            }
            z[rows] = zi;
            rows += 1;
        }
        tri.to_basis_columns(yt, rows);
        HeldOut {
            n,
            yt,
            z,
            rows,
            rest: fold.rest,
        }
    }

    /// The weighted squared residual of the fold after the step with basis coordinates `c`.
    ///
    /// Eight rows at a time, kept in registers over all the columns (updating all rows column
    /// by column instead loads and stores each row once per column).
    #[inline]
    fn value(&self, c: &[f64; P]) -> f64 {
        const B: usize = 8;
        let (rows, n) = (self.rows, self.n);
        let mut d = self.z;
        let mut i0 = 0;
        while i0 + B <= rows {
            let mut acc: [f64; B] = core::array::from_fn(|k| d[i0 + k]);
            for (yj, cj) in self.yt[..n].iter().zip(c) {
                let y: &[f64; B] = yj[i0..i0 + B].try_into().unwrap_or(&[0.0; B]);
                for (a, yk) in acc.iter_mut().zip(y) {
                    *a -= cj * yk;
                }
            }
            d[i0..i0 + B].copy_from_slice(&acc);
            i0 += B;
        }
        for (yj, cj) in self.yt[..n].iter().zip(c) {
            for (di, y) in d[i0..rows].iter_mut().zip(&yj[i0..rows]) {
                *di -= cj * y;
            }
        }
        self.rest + dot(&d[..rows], &d[..rows])
    }
}

/// The held-out error of the ridge at the grid values `picks` (indices into `curve`), computed
/// from triangular factors: fold `f` is trained on the factor of all other folds (merged with
/// Householder reflections) and validated on its own factor. Overwrites `curve.rms` at those
/// indices and sets `curve.best` to the smallest error among them (the larger `lambda` within
/// [`CV_TIE`]).
///
/// This resolves directions that the Gram-based [`cross_validate`] treats as null (eigenvalues
/// below [`NULL_TOL`] of the largest), at `O(k log k n^3)` for the merges (divide and conquer:
/// each half of the folds is validated with the other half merged into the training factor)
/// plus `O(k n^3)` per value. `picks` must be ascending and non-empty.
///
/// Returns the factor of all folds merged (from the two halves, one merge), which the caller
/// needs for the step anyway; `None` for fewer than two folds (the curve is then unchanged).
pub(crate) fn cross_validate_precise<const P: usize>(
    folds: &[QrAccumulator<P>],
    prior: &[f64; P],
    weight: f64,
    curve: &mut CvCurve,
    picks: &[usize],
) -> Option<QrAccumulator<P>> {
    if folds.len() < 2 {
        return None;
    }
    let mut ss = [0.0; MAX_LAMBDAS];
    let mut visit = |f: usize, train: &QrAccumulator<P>| {
        for (s, &k) in ss.iter_mut().zip(picks) {
            let u = train.ridge_solve(prior, curve.lambdas[k]);
            *s += folds[f].residual_after(&u);
        }
    };
    let mid = folds.len() / 2;
    let (lower, upper) = folds.split_at(mid);
    let (mut all, upper_all) = (QrAccumulator::merged(lower), QrAccumulator::merged(upper));
    leave_one_out(lower, 0, &upper_all, &mut visit);
    leave_one_out(upper, mid, &all, &mut visit);
    all.absorb(&upper_all);
    let weight = weight.max(f64::MIN_POSITIVE);
    for (s, &k) in ss.iter().zip(picks) {
        curve.rms[k] = crate::float::sqrt(s / weight);
    }
    let mut best = picks[picks.len() - 1];
    for &k in picks.iter().rev() {
        if curve.rms[k] < curve.rms[best] * (1.0 - CV_TIE) {
            best = k;
        }
    }
    curve.best = best;
    Some(all)
}

/// Calls `visit(f, train)` for every fold `f` of `folds` (numbered from `first`) with `train`
/// the factor `acc` merged with all the other folds of `folds`, by divide and conquer: each
/// half of the folds is visited with the other half merged into a copy of `acc`. For `k` folds
/// that is about `k log2 k` merges of one fold's factor, with `log2 k` copies of a factor on the
/// stack at a time: for 5 folds 10, the caller's two halves included (merging the other folds
/// afresh for each fold takes `k (k - 2)` = 15).
fn leave_one_out<const P: usize, F>(
    folds: &[QrAccumulator<P>],
    first: usize,
    acc: &QrAccumulator<P>,
    visit: &mut F,
) where
    F: FnMut(usize, &QrAccumulator<P>),
{
    if folds.len() == 1 {
        visit(first, acc);
        return;
    }
    let mid = folds.len() / 2;
    for (part, rest, offset) in [
        (&folds[..mid], &folds[mid..], 0),
        (&folds[mid..], &folds[..mid], mid),
    ] {
        let mut train = *acc;
        for other in rest {
            train.absorb(other);
        }
        leave_one_out(part, first + offset, &train, visit);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_are_a_balanced_seeded_permutation() {
        for poses in [2usize, 5, 12, 40, 41, 1000] {
            for folds in [2usize, 3, 5, 10] {
                if poses < folds {
                    continue;
                }
                let fa = FoldAssignment::new(poses, folds, 7).unwrap();
                let mut seen = [false; 1000];
                let mut sizes = [0usize; MAX_FOLDS];
                for i in 0..poses {
                    let p = fa.permute(i);
                    assert!(p < poses && !seen[p], "not a permutation");
                    seen[p] = true;
                    sizes[fa.fold_of(i)] += 1;
                }
                let (lo, hi) = (poses / folds, poses.div_ceil(folds));
                assert!(sizes[..folds].iter().all(|&s| s == lo || s == hi));
            }
        }
        let a = FoldAssignment::new(40, 5, 1).unwrap();
        let b = FoldAssignment::new(40, 5, 2).unwrap();
        assert!(
            (0..40).any(|i| a.fold_of(i) != b.fold_of(i)),
            "seed has no effect"
        );
        assert!(FoldAssignment::new(40, 1, 0).is_err());
        assert!(FoldAssignment::new(40, 11, 0).is_err());
        assert!(FoldAssignment::new(3, 5, 0).is_err());
    }

    #[test]
    fn precise_validation_matches_merging_each_training_set_afresh() {
        let mut rng = crate::rng::Rng::seed_from_u64(3);
        for k in [2usize, 3, 5, 7] {
            let mut folds = [QrAccumulator::<8>::zeros(6); MAX_FOLDS];
            for pose in 0..6 * k {
                let (jac, e) = super::super::random_pose::<8>(&mut rng, 6);
                folds[pose % k].add_pose(&jac, &e, 1.0 + 0.1 * (pose % 3) as f64);
            }
            let folds = &folds[..k];
            let prior = [0.2, -0.1, 0.0, 0.3, 0.05, -0.2, 0.0, 0.0];
            let grid = LambdaGrid {
                min: 1e-4,
                max: 1e1,
                count: 6,
            };
            let mut curve = CvCurve::EMPTY;
            curve.len = grid.count;
            for (i, l) in curve.lambdas[..grid.count].iter_mut().enumerate() {
                *l = grid.value(i);
            }
            let picks = [0, 2, 5];
            let weight = 6.0 * k as f64 * 1.1;
            let all = cross_validate_precise(folds, &prior, weight, &mut curve, &picks).unwrap();
            for &p in &picks {
                let mut ss = 0.0;
                for f in 0..k {
                    let mut train: Option<QrAccumulator<8>> = None;
                    for (g, other) in folds.iter().enumerate().filter(|&(g, _)| g != f) {
                        match train.as_mut() {
                            None => train = Some(folds[g]),
                            Some(t) => t.absorb(other),
                        }
                    }
                    let u = train.unwrap().ridge_solve(&prior, curve.lambdas[p]);
                    ss += folds[f].residual_after(&u);
                }
                let want = crate::float::sqrt(ss / weight);
                assert!((curve.rms[p] / want - 1.0).abs() < 1e-12, "k {k} pick {p}");
            }
            let mut merged = folds[0];
            for other in &folds[1..] {
                merged.absorb(other);
            }
            let (x, y) = (
                all.ridge_solve(&prior, 0.1),
                merged.ridge_solve(&prior, 0.1),
            );
            assert!((0..6).all(|j| (x[j] - y[j]).abs() < 1e-12), "k {k}");
        }
    }

    #[test]
    fn default_grid() {
        let g = LambdaGrid::default();
        g.validate().unwrap();
        assert!((g.value(0) / 1e-20 - 1.0).abs() < 1e-12);
        assert!((g.value(44) - 1e2).abs() < 1e-10);
        assert!((g.value(8) / 1e-16 - 1.0).abs() < 1e-12);
        assert!(LambdaGrid { count: 0, ..g }.validate().is_err());
        assert!(LambdaGrid { min: 0.0, ..g }.validate().is_err());
        assert!(LambdaGrid { max: 1e-21, ..g }.validate().is_err());
    }
}
