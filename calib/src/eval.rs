//! Evaluation of a calibration on poses it was not trained on, in the layout of the paper's
//! Table 3: per axis and for the Euclidean norm, the maximum error and the mean absolute error,
//! before (nominal model) and after (calibrated model), plus the RMS.

// `!(x > 0.0)` rejects NaN as well, on purpose; index loops mirror the matrix formulas.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use core::fmt;

use crate::measure::Sample;
use crate::{Error, Kinematics};

/// Position errors `measured - predicted` of one model over a set of poses (mm), and the
/// orientation errors of the full-pose ones.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorStats {
    /// Signed error of largest magnitude per axis `x, y, z`, and the largest Euclidean norm.
    pub max: [f64; 4],
    /// Mean absolute error per axis `x, y, z`, and the mean Euclidean norm.
    pub mean_abs: [f64; 4],
    /// RMS of the Euclidean norm: `sqrt(mean |e|^2)`.
    pub rms: f64,
    /// Number of samples (one per target and pose, see [`crate::measure`]).
    pub poses: usize,
    /// Orientation errors of the full-pose samples (`None` when there are none).
    pub rotation: Option<AngleStats>,
}

/// Orientation errors of the full-pose samples (rad): the angle of `R_measured R^T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleStats {
    /// Largest angle.
    pub max: f64,
    /// Mean angle.
    pub mean: f64,
    /// RMS angle.
    pub rms: f64,
    /// Number of full-pose samples.
    pub poses: usize,
}

impl ErrorStats {
    /// Statistics of `robot` over `samples` (weights are ignored). Fails with
    /// [`Error::TooFewSamples`] on an empty slice.
    pub fn of<K: Kinematics<N, P>, const N: usize, const P: usize>(
        robot: &K,
        samples: &[Sample<N>],
    ) -> Result<Self, Error> {
        if samples.is_empty() {
            return Err(Error::TooFewSamples { got: 0, need: 1 });
        }
        let mut max = [0.0f64; 4];
        let mut sum = [0.0f64; 4];
        let mut sq = 0.0;
        let (mut rot_max, mut rot_sum, mut rot_sq, mut rot_n) = (0.0f64, 0.0, 0.0, 0);
        for s in samples {
            let error = s.error(robot);
            if let Some(a) = error.angle() {
                rot_max = rot_max.max(a);
                rot_sum += a;
                rot_sq += a * a;
                rot_n += 1;
            }
            let e = error.position;
            let n = crate::float::norm(&e);
            let v = [e.x, e.y, e.z, n];
            for a in 0..4 {
                if libm::fabs(v[a]) > libm::fabs(max[a]) {
                    max[a] = v[a];
                }
                sum[a] += libm::fabs(v[a]);
            }
            sq += n * n;
        }
        let k = samples.len() as f64;
        Ok(ErrorStats {
            max,
            mean_abs: sum.map(|s| s / k),
            rms: crate::float::sqrt(sq / k),
            poses: samples.len(),
            rotation: (rot_n > 0).then(|| AngleStats {
                max: rot_max,
                mean: rot_sum / rot_n as f64,
                rms: crate::float::sqrt(rot_sq / rot_n as f64),
                poses: rot_n,
            }),
        })
    }
}

/// Errors before and after calibration on the same poses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    /// With the nominal model.
    pub before: ErrorStats,
    /// With the calibrated model.
    pub after: ErrorStats,
}

impl Evaluation {
    /// Evaluates `nominal` and `calibrated` on `samples` (measured positions, e.g. validation
    /// poses of the true robot).
    pub fn new<K: Kinematics<N, P>, const N: usize, const P: usize>(
        nominal: &K,
        calibrated: &K,
        samples: &[Sample<N>],
    ) -> Result<Self, Error> {
        Ok(Evaluation {
            before: ErrorStats::of(nominal, samples)?,
            after: ErrorStats::of(calibrated, samples)?,
        })
    }
}

impl fmt::Display for Evaluation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Table3 {
            columns: &[("", self)],
        }
        .fmt(f)
    }
}

/// Several evaluations side by side in the layout of the paper's Table 3: for each labelled
/// column, maximum error and mean absolute error, before and after (mm).
///
/// ```
/// # use calib::eval::{ErrorStats, Evaluation, Table3};
/// # let s = ErrorStats { max: [1.0, -2.0, 0.5, 2.3], mean_abs: [0.5, 0.6, 0.2, 0.9], rms: 1.0, poses: 20, rotation: None };
/// # let e = Evaluation { before: s, after: s };
/// let table = Table3 { columns: &[("all parameters", &e), ("redundancy removed", &e)] };
/// println!("{table}");
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Table3<'a> {
    /// `(label, evaluation)` per column group.
    pub columns: &'a [(&'a str, &'a Evaluation)],
}

impl fmt::Display for Table3<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const W: usize = 11;
        write!(f, "{:<8}", "")?;
        for (label, _) in self.columns {
            write!(f, " | {:<w$}", label, w = 4 * W + 3)?;
        }
        writeln!(f)?;
        write!(f, "{:<8}", "")?;
        for _ in self.columns {
            write!(
                f,
                " | {:<w2$} {:<w2$}",
                "maximum error",
                "mean absolute error",
                w2 = 2 * W + 1
            )?;
        }
        writeln!(f)?;
        write!(f, "{:<8}", "[mm]")?;
        for _ in self.columns {
            write!(
                f,
                " | {:>W$} {:>W$} {:>W$} {:>W$}",
                "before", "after", "before", "after"
            )?;
        }
        writeln!(f)?;
        for (a, name) in ["dx", "dy", "dz", "|d|"].iter().enumerate() {
            write!(f, "{name:<8}")?;
            for (_, e) in self.columns {
                write!(
                    f,
                    " | {:>W$.4e} {:>W$.4e} {:>W$.4e} {:>W$.4e}",
                    e.before.max[a], e.after.max[a], e.before.mean_abs[a], e.after.mean_abs[a]
                )?;
            }
            writeln!(f)?;
        }
        write!(f, "{:<8}", "RMS |d|")?;
        for (_, e) in self.columns {
            write!(
                f,
                " | {:>W$.4e} {:>W$.4e} {:>W$} {:>W$}",
                e.before.rms, e.after.rms, "", ""
            )?;
        }
        writeln!(f)?;
        // Full-pose samples: the orientation error's angle (deg), maximum and mean.
        if self.columns.iter().any(|(_, e)| e.after.rotation.is_some()) {
            write!(f, "{:<8}", "rot[deg]")?;
            for (_, e) in self.columns {
                let deg = |a: Option<AngleStats>, pick: fn(&AngleStats) -> f64| {
                    a.map_or(f64::NAN, |a| pick(&a).to_degrees())
                };
                let (b, a) = (e.before.rotation, e.after.rotation);
                write!(
                    f,
                    " | {:>W$.4e} {:>W$.4e} {:>W$.4e} {:>W$.4e}",
                    deg(b, |r| r.max),
                    deg(a, |r| r.max),
                    deg(b, |r| r.mean),
                    deg(a, |r| r.mean)
                )?;
            }
            writeln!(f)?;
        }
        Ok(())
    }
}
