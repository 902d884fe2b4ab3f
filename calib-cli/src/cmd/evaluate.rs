//! `calib evaluate`: position errors of a model on measurements, before and after.

use std::path::PathBuf;

use calib::rigid::fit_rigid;
use calib::{JointVector, Kinematics, MdhChain};
use nalgebra::Vector3;
use serde_json::{json, Value};

use crate::data::{self, CsvOptions, Measurements};
use crate::dispatch::with_robot;
use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::output::print_json;
use crate::registry;

/// Arguments of `calib evaluate`.
#[derive(Clone, Debug, clap::Args)]
pub(crate) struct Args {
    /// The calibrated model (written by `calib identify`).
    #[arg(long, value_name = "FILE")]
    pub(crate) model: PathBuf,
    /// Measurements: joint values and measured positions (CSV).
    #[arg(long, value_name = "FILE.csv")]
    pub(crate) data: PathBuf,
    /// Nominal robot for the 'before' figures, when the model file has no [nominal] section.
    #[arg(long, value_name = "NAME", conflicts_with = "nominal_mdh")]
    pub(crate) robot: Option<String>,
    /// Nominal MDH file for the 'before' figures, when the model file has no [nominal] section.
    #[arg(long = "mdh", value_name = "FILE")]
    pub(crate) nominal_mdh: Option<PathBuf>,
    /// Re-register the measurement frame first: replace the model's base by a rigid fit of its
    /// positions onto these measurements (for data taken from another tracker position).
    #[arg(long)]
    pub(crate) refit_base: bool,
    #[command(flatten)]
    pub(crate) csv: CsvOptions,
    /// Print one JSON object (see the crate docs for the keys).
    #[arg(long)]
    pub(crate) json: bool,
}

/// Error statistics of predicted against measured positions (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ErrorStats {
    /// Number of poses.
    pub(crate) n: usize,
    /// RMS of the Euclidean error.
    pub(crate) rms: f64,
    /// Mean of the Euclidean error.
    pub(crate) mean: f64,
    /// Max of the Euclidean error.
    pub(crate) max: f64,
    /// Mean absolute error per axis.
    pub(crate) mean_abs: [f64; 3],
    /// Max absolute error per axis.
    pub(crate) max_abs: [f64; 3],
}

impl ErrorStats {
    /// Statistics of `predicted - measured`.
    pub(crate) fn of(predicted: &[[f64; 3]], measured: &[[f64; 3]]) -> Self {
        let n = predicted.len();
        let mut s = ErrorStats {
            n,
            rms: 0.0,
            mean: 0.0,
            max: 0.0,
            mean_abs: [0.0; 3],
            max_abs: [0.0; 3],
        };
        for (a, b) in predicted.iter().zip(measured) {
            let e = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            let norm2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
            s.rms += norm2;
            s.mean += norm2.sqrt();
            s.max = s.max.max(norm2.sqrt());
            for (k, ek) in e.iter().enumerate() {
                s.mean_abs[k] += ek.abs();
                s.max_abs[k] = s.max_abs[k].max(ek.abs());
            }
        }
        if n > 0 {
            let nf = n as f64;
            s.rms = (s.rms / nf).sqrt();
            s.mean /= nf;
            s.mean_abs = s.mean_abs.map(|v| v / nf);
        }
        s
    }

    /// The JSON object of these statistics.
    pub(crate) fn to_json(self) -> Value {
        json!({
            "n": self.n,
            "rms_mm": self.rms,
            "mean_mm": self.mean,
            "max_mm": self.max,
            "axes": {
                "x": {"mean_abs_mm": self.mean_abs[0], "max_abs_mm": self.max_abs[0]},
                "y": {"mean_abs_mm": self.mean_abs[1], "max_abs_mm": self.max_abs[1]},
                "z": {"mean_abs_mm": self.mean_abs[2], "max_abs_mm": self.max_abs[2]},
            }
        })
    }
}

fn positions_n<const N: usize, const P: usize>(
    model: &RobotModel,
    q: &[Vec<f64>],
) -> Result<Vec<[f64; 3]>> {
    let chain = MdhChain::<N, P>::new(model.fixed::<N>()?)?;
    Ok(q.iter()
        .map(|qr| {
            let p = chain.position(&JointVector::<N>::from_column_slice(qr));
            [p.x, p.y, p.z]
        })
        .collect())
}

/// Tool positions (mm) of `model` at every row of `q`.
pub(crate) fn positions(model: &RobotModel, q: &[Vec<f64>]) -> Result<Vec<[f64; 3]>> {
    with_robot!(model, positions_n(model, q))
}

/// `model` with its base replaced by the rigid fit (Kabsch) of its base-frame tool positions
/// onto the measurements.
pub(crate) fn register(model: &RobotModel, meas: &Measurements) -> Result<RobotModel> {
    let mut m = model.clone();
    m.base = None;
    let a: Vec<Vector3<f64>> = positions(&m, &meas.q)?
        .iter()
        .map(|p| Vector3::from(*p))
        .collect();
    let b: Vec<Vector3<f64>> = meas.p.iter().map(|p| Vector3::from(*p)).collect();
    let fit = fit_rigid(&a, &b).ok_or_else(|| {
        CliError::new(format!(
            "{}: cannot register the measurement frame: the tool positions of these {} poses are collinear or too few (3 needed)",
            meas.path,
            meas.len()
        ))
    })?;
    m.base = Some(fit.pose6());
    Ok(m)
}

/// The nominal model for the 'before' figures: the model file's own [nominal] section, or the
/// one given on the command line (which must have the model's structure).
fn nominal(args: &Args, model: &RobotModel) -> Result<Option<RobotModel>> {
    let given = match (&args.robot, &args.nominal_mdh) {
        (Some(name), _) => Some((format!("--robot {name}"), registry::find(name)?)),
        (None, Some(p)) => Some((p.display().to_string(), RobotModel::load(p)?)),
        (None, None) => None,
    };
    if let Some((what, mut n)) = given {
        if !model.same_structure(&n) {
            return Err(CliError::new(format!(
                "{}: model is for another robot than {what} ({} joints vs {}, or other joint kinds or beta)",
                args.model.display(),
                model.dof(),
                n.dof()
            )));
        }
        if n.base.is_none() {
            n.base = model.base;
        }
        return Ok(Some(n));
    }
    Ok(model.nominal.as_deref().cloned())
}

/// Runs `calib evaluate`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let mut model = RobotModel::load(&args.model)?;
    let nominal = nominal(args, &model)?;
    let meas: Measurements = data::read(&args.data, &model, &args.csv, true)?;
    if args.refit_base {
        model = register(&model, &meas)?;
    }
    let after = ErrorStats::of(&positions(&model, &meas.q)?, &meas.p);
    // Measurements in another frame than the robot's (the model has a base): the nominal model
    // is registered onto them by a rigid fit, so that 'before' is its accuracy, not the frame
    // offset.
    let registered = model.base.is_some();
    let before = match &nominal {
        Some(n) => {
            let n = if registered {
                register(n, &meas)?
            } else {
                n.clone()
            };
            Some(ErrorStats::of(&positions(&n, &meas.q)?, &meas.p))
        }
        None => None,
    };
    if args.json {
        let mut v = after.to_json();
        v["before"] = before.map_or(Value::Null, |b| {
            let mut b = b.to_json();
            b["registered"] = Value::Bool(registered);
            b
        });
        return print_json(&v);
    }
    println!("{} poses from {}", meas.len(), meas.path);
    if registered && before.is_some() {
        println!("before: nominal model registered onto the measurements by a rigid fit");
    }
    print_table(before, after);
    Ok(())
}

/// Prints before / after in the layout of the paper's Table 3 (mm).
pub(crate) fn print_table(before: Option<ErrorStats>, after: ErrorStats) {
    println!("{:<22} {:>12} {:>12}", "error (mm)", "before", "after");
    let b = |f: fn(&ErrorStats) -> f64| {
        before
            .as_ref()
            .map_or("-".into(), |s| format!("{:.6}", f(s)))
    };
    type Row = (&'static str, fn(&ErrorStats) -> f64);
    let rows: [Row; 9] = [
        ("max |x|", |s| s.max_abs[0]),
        ("max |y|", |s| s.max_abs[1]),
        ("max |z|", |s| s.max_abs[2]),
        ("max |e|", |s| s.max),
        ("mean |x|", |s| s.mean_abs[0]),
        ("mean |y|", |s| s.mean_abs[1]),
        ("mean |z|", |s| s.mean_abs[2]),
        ("mean |e|", |s| s.mean),
        ("rms |e|", |s| s.rms),
    ];
    for (name, f) in rows {
        println!("{name:<22} {:>12} {:>12.6}", b(f), f(&after));
    }
}
