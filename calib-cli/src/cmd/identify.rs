//! `calib identify`: calibrated model from measurements (least squares or adaptive ridge).

use std::collections::BTreeMap;
use std::path::PathBuf;

use calib::redundancy::RedundancyOptions;
use calib::rng::Rng;
use calib::robust::Outlier;
use calib::{
    adaptive_ridge, least_squares, Guards, Identification, IterOptions, Kinematics, Loss, MdhChain,
    Method, ParamSet, RidgeOptions,
};
use serde_json::{json, Value};

use crate::analysis::{
    evaluation_json, print_extra, redundancy_report, register, register_tool_rotation,
    sample_stats, samples_of, stats_of,
};
use crate::data::{self, CsvOptions, JointUnit, Measurements, OrientationColumns};
use crate::dispatch::with_robot;
use crate::error::{CliError, Result};
use crate::model::{CvSection, IdentificationSection, RobotModel};
use crate::output::{count, outln, print_json, warn, write_all_atomic};
use crate::report::{self, Accuracy, PoseErrors, Report};
use crate::source::{BaseArg, Overrides, RobotSource};

/// `--method` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum MethodArg {
    /// Adaptive ridge, lambda chosen by k-fold cross-validation at every iteration.
    RidgeCv,
    /// Gauss-Newton least squares on a full-rank set.
    Ls,
}

/// `--params` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum ParamsArg {
    /// Every parameter of the model.
    All,
    /// The identifiable set of the redundancy analysis (at the nominal model).
    Reduced,
}

/// `--robust` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum RobustArg {
    /// Least squares on every pose (gross errors pull the fit).
    None,
    /// Huber loss (threshold 3.07 robust sigmas): a gross error pulls like a pose at the
    /// threshold.
    Huber,
    /// Cauchy loss (threshold 5.44 robust sigmas): a gross error's pull falls back to zero.
    Cauchy,
}

impl RobustArg {
    fn loss(self) -> Loss {
        match self {
            RobustArg::None => Loss::None,
            RobustArg::Huber => Loss::HUBER,
            RobustArg::Cauchy => Loss::CAUCHY,
        }
    }
}

/// Arguments of `calib identify`.
#[derive(Clone, Debug, clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    pub(crate) source: RobotSource,
    #[command(flatten)]
    pub(crate) overrides: Overrides,
    /// Measurements: joint values and measured positions (CSV).
    #[arg(long, value_name = "FILE.csv")]
    pub(crate) data: PathBuf,
    #[command(flatten)]
    pub(crate) csv: CsvOptions,
    /// Weight each pose by the inverse of its measurement variance: 1 column (standard
    /// deviation per axis) or 3 (x, y, z; the pose's variance is their mean square), in the
    /// file's length unit. Weights are scaled to mean 1.
    #[arg(long, value_delimiter = ',', value_name = "COLS")]
    pub(crate) position_std: Option<Vec<String>>,
    #[command(flatten)]
    pub(crate) orientation: OrientationColumns,
    /// Weight of each row's orientation by its standard deviation: 1 column (the same on each
    /// axis) or 3, in degrees for the `-deg` formats, else in rad. Needs --position-std: the
    /// row's orientation counts `sigma_position_mm / sigma_rotation_rad` mm per rad, which
    /// weighs position and orientation rows by their variances.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "COLS",
        requires = "orientation",
        conflicts_with = "rotation_weight"
    )]
    pub(crate) orientation_std: Option<Vec<String>>,
    /// Weight of orientation errors against position errors (mm per rad, > 0) when no
    /// --orientation-std is given: 1000 counts 1 mrad like 1 mm, the position error a
    /// rotation causes at 1 m.
    #[arg(long, value_name = "MM_PER_RAD", requires = "orientation")]
    pub(crate) rotation_weight: Option<f64>,
    /// Identification method.
    #[arg(long, value_enum, default_value_t = MethodArg::RidgeCv)]
    pub(crate) method: MethodArg,
    /// Parameters to estimate (default: `all` for ridge-cv, `reduced` for ls).
    #[arg(long, value_enum)]
    pub(crate) params: Option<ParamsArg>,
    /// Keep these parameters at their nominal values (names as `calib redundancy` prints them,
    /// comma separated): removed from the set --params gives.
    #[arg(long, value_delimiter = ',', value_name = "NAME,...")]
    pub(crate) fix: Vec<String>,
    /// Estimate only these parameters (names as `calib redundancy` prints them): the set
    /// --params gives, restricted to them; a name outside that set is an error.
    #[arg(long, value_delimiter = ',', value_name = "NAME,...")]
    pub(crate) only: Option<Vec<String>>,
    /// Loss on each pose's error: `huber` or `cauchy` down-weight gross errors (iteratively
    /// reweighted, with the scale re-estimated robustly at every iteration).
    #[arg(long, value_enum, default_value_t = RobustArg::None)]
    pub(crate) robust: RobustArg,
    /// Training poses beyond this many robust sigmas are listed as outliers (with their weight)
    /// in the output and the JSON.
    #[arg(long, value_name = "S", default_value_t = 3.0)]
    pub(crate) outlier_sigma: f64,
    /// Cross-validation folds (ridge-cv).
    #[arg(long, default_value_t = 5)]
    pub(crate) folds: usize,
    /// Measurement-frame-to-base transform. With --orientation, the tool's rotation is
    /// registered too (with `identify` after the base fit, with `none` on its own): the
    /// constant rotation that best maps the model's tool rotations onto the measured ones
    /// (the mounting of a 6-DoF probe) becomes the starting model's tool rotation.
    #[arg(long, value_enum, default_value_t = BaseArg::None)]
    pub(crate) base: BaseArg,
    /// Train on a seeded random subset of N poses; the others are held out and reported.
    #[arg(long, value_name = "N")]
    pub(crate) train: Option<usize>,
    /// Seed of the training subset (and of the CV folds).
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Write the calibrated model here (TOML, or JSON if it ends in .json).
    #[arg(long, value_name = "MODEL")]
    pub(crate) out: PathBuf,
    /// Largest accepted deviation of an identified length from nominal (mm): a larger one is
    /// an error (a unit mistake or swapped columns), never a model.
    #[arg(long, value_name = "MM", default_value_t = 20.0)]
    pub(crate) max_deviation_mm: f64,
    /// Largest accepted deviation of an identified angle from nominal (deg).
    #[arg(long, value_name = "DEG", default_value_t = 3.0)]
    pub(crate) max_deviation_deg: f64,
    /// Largest accepted training RMS of the starting model, as a fraction of the robot's reach.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.1)]
    pub(crate) max_initial_error: f64,
    /// Accept poses that cannot determine every identifiable parameter (fewer equations than
    /// the rank, or identical / too similar poses): the ridge keeps those parameters at
    /// nominal and the output lists them as `undetermined`.
    #[arg(long)]
    pub(crate) allow_underdetermined: bool,
    /// Keep a compliance term (--compliance) only where the joint's gravity torque spans at
    /// least NM newton metres over the training poses: a joint that carries only a few N m
    /// (a wrist) cannot tell its compliance from the geometry, and its term would fit noise.
    #[arg(long, value_name = "NM", default_value_t = 10.0)]
    pub(crate) min_torque_range: f64,
    /// Also write an HTML report of the run into this folder (`report.html`: summary,
    /// figures, parameter table, worst poses, warnings).
    #[arg(long, value_name = "DIR")]
    pub(crate) report: Option<PathBuf>,
    /// Print one JSON object (see the crate docs for the keys).
    #[arg(long)]
    pub(crate) json: bool,
}

/// The range (max - min, N m) of each joint's gravity torque over the configurations `q`.
fn torque_ranges_n<const N: usize, const P: usize>(
    model: &RobotModel,
    q: &[Vec<f64>],
) -> Result<Vec<f64>> {
    let chain = MdhChain::<N, P>::new(model.fixed::<N>()?)?;
    let mut lo = [f64::INFINITY; N];
    let mut hi = [f64::NEG_INFINITY; N];
    for row in q {
        let q = calib::JointVector::<N>::from_column_slice(row);
        for (j, t) in chain.gravity_torques(&q).iter().enumerate() {
            lo[j] = lo[j].min(*t);
            hi[j] = hi[j].max(*t);
        }
    }
    Ok((0..N).map(|j| (hi[j] - lo[j]).max(0.0)).collect())
}

/// What one identification produced, without const sizes.
struct Outcome {
    calibrated: RobotModel,
    undetermined: Vec<String>,
    text: String,
    json: Value,
    section: IdentificationSection,
    /// Training poses beyond `--outlier-sigma`, in training order.
    outliers: Vec<Outlier>,
    /// Training poses beyond [`SUSPECT_SIGMAS`], worst first.
    suspects: Vec<Outlier>,
}

struct Job<'a> {
    model: &'a RobotModel,
    method: MethodArg,
    reduced: Option<Vec<String>>,
    fix: &'a [String],
    only: Option<&'a [String]>,
    folds: usize,
    seed: u64,
    guards: Guards,
    loss: Loss,
    outlier_sigma: f64,
    /// The training rows.
    train: &'a Measurements,
}

/// `set` with `--only` and `--fix` applied: an unknown name, a name `--only` asks for outside
/// `set`, or nothing left to estimate are errors.
fn masked<const N: usize, const P: usize>(
    chain: &MdhChain<N, P>,
    set: ParamSet<P>,
    fix: &[String],
    only: Option<&[String]>,
    reduced: bool,
) -> Result<ParamSet<P>> {
    if fix.is_empty() && only.is_none() {
        return Ok(set);
    }
    let layout = chain.layout();
    let count = chain.param_count();
    let names = |v: &[String]| v.iter().map(|s| s.trim().to_owned()).collect::<Vec<_>>();
    let mut mask = set.mask();
    for m in mask.iter_mut().skip(count) {
        *m = false;
    }
    if let Some(only) = only {
        let only = names(only);
        let refs: Vec<&str> = only.iter().map(String::as_str).collect();
        let wanted = ParamSet::only(layout, &refs)
            .map_err(|e| CliError::new(format!("--only: {e}")))?
            .mask();
        if let Some(k) = (0..count).find(|&k| wanted[k] && !mask[k]) {
            return Err(CliError::new(format!(
                "--only: {} is not in the set --params {} gives (positions cannot identify it apart from the others: see `calib redundancy`)",
                layout[k],
                if reduced { "reduced" } else { "all" }
            )));
        }
        for (m, w) in mask.iter_mut().zip(wanted) {
            *m &= w;
        }
    }
    let fix = names(fix);
    let refs: Vec<&str> = fix.iter().map(String::as_str).collect();
    let kept = ParamSet::excluding(layout, &refs)
        .map_err(|e| CliError::new(format!("--fix: {e}")))?
        .mask();
    for (m, k) in mask.iter_mut().zip(kept) {
        *m &= k;
    }
    if !mask.contains(&true) {
        return Err(CliError::new(
            "--fix/--only: no parameter is left to estimate",
        ));
    }
    Ok(ParamSet::Mask(mask))
}

fn identify_n<const N: usize, const P: usize>(job: &Job<'_>) -> Result<Outcome> {
    let chain = MdhChain::<N, P>::new(job.model.fixed::<N>()?)?;
    let train = samples_of::<N>(job.model, job.train);
    let mut set = match &job.reduced {
        None => ParamSet::All,
        Some(kept) => {
            let names: Vec<&str> = kept.iter().map(String::as_str).collect();
            ParamSet::only(chain.layout(), &names)?
        }
    };
    set = masked(&chain, set, job.fix, job.only, job.reduced.is_some())?;
    let iter = IterOptions {
        guards: job.guards,
        loss: job.loss,
        ..IterOptions::default()
    };
    let id: Identification<P> = match job.method {
        MethodArg::Ls => least_squares(&chain, &train, &set, &iter)?,
        MethodArg::RidgeCv => {
            let ridge = RidgeOptions {
                folds: job.folds,
                seed: job.seed,
                ..RidgeOptions::default()
            };
            adaptive_ridge(&chain, &train, &set, &iter, &ridge)?
        }
    };
    let cal = id.calibrated(&chain)?;
    // One pass over the training poses for both lists.
    let beyond: Vec<Outlier> = id
        .outliers(&cal, &train, job.outlier_sigma.min(SUSPECT_SIGMAS))
        .collect();
    let outliers: Vec<Outlier> = beyond
        .iter()
        .filter(|o| o.sigmas > job.outlier_sigma)
        .copied()
        .collect();
    let mut suspects: Vec<Outlier> = beyond
        .into_iter()
        .filter(|o| o.sigmas > SUSPECT_SIGMAS)
        .collect();
    suspects.sort_by(|a, b| b.sigmas.total_cmp(&a.sigmas));
    let mut calibrated = job.model.clone();
    let m = cal.model();
    calibrated.joints = m.joints.to_vec();
    calibrated.tool = m.tool;
    calibrated.base = m.base;
    let mut std_errors = BTreeMap::new();
    let names = |f: fn(&calib::identify::IdentifiedParam) -> bool| -> Vec<String> {
        id.parameters()
            .filter(&f)
            .map(|p| p.id.to_string())
            .collect()
    };
    for p in id
        .parameters()
        .filter(|p| p.estimated && !p.redundant && !p.undetermined)
    {
        std_errors.insert(p.id.to_string(), p.id.to_display_unit(p.std_error));
    }
    let redundant = names(|p| p.redundant);
    let undetermined = names(|p| p.undetermined);
    let cv = (id.method == Method::AdaptiveRidge).then(|| CvSection {
        folds: job.folds,
        lambda_per_iteration: id.history().iter().map(|h| h.lambda).collect(),
        lambdas: id.cv.points().map(|(l, _)| l).collect(),
        cv_rms_mm: id.cv.points().map(|(_, r)| r).collect(),
    });
    let section = IdentificationSection {
        method: match id.method {
            Method::LeastSquares => "ls",
            Method::AdaptiveRidge => "ridge-cv",
        }
        .into(),
        data: String::new(),
        train_poses: id.poses,
        iterations: id.iterations,
        train_rms_mm: id.rms,
        rms_per_iteration_mm: id.history().iter().map(|h| h.rms).chain([id.rms]).collect(),
        seed: None,
        standard_errors: std_errors,
        redundant: redundant.clone(),
        undetermined: undetermined.clone(),
        redundancy: None,
        cv,
    };
    let json = json!({
        "method": section.method,
        "parameters": id.param_count,
        "estimated": id.estimated.iter().filter(|e| **e).count(),
        "iterations": id.iterations,
        "initial_rms_mm": id.initial_rms,
        "train_rms_mm": id.rms,
        "lambda": id.lambda,
        "rank": id.rank,
        "train_poses": id.poses,
        "train_samples": id.samples,
        "stalled": id.stalled,
        "loss": id.loss.name(),
        "robust_sigma_mm": id.scale,
        "redundant": redundant,
        "undetermined": undetermined,
        "compliance": id
            .parameters()
            .filter(|p| p.id.kind.is_compliance())
            .map(|p| json!({
                "name": p.id.to_string(),
                "joint": p.id.joint,
                "rad_per_nm": p.value,
                "std_error": if p.redundant || p.undetermined { Value::Null } else { json!(p.std_error) },
            }))
            .collect::<Vec<_>>(),
    });
    Ok(Outcome {
        calibrated,
        undetermined,
        text: id.to_string(),
        json,
        section,
        outliers,
        suspects,
    })
}

/// Seeded split of `n` row indices into `train` first and the rest.
fn split(n: usize, train: usize, seed: u64) -> (Vec<usize>, Vec<usize>) {
    let mut idx: Vec<usize> = (0..n).collect();
    let mut rng = Rng::seed_from_u64(seed);
    for i in (1..n).rev() {
        let j = rng.below(i as u64 + 1) as usize;
        idx.swap(i, j);
    }
    let rest = idx.split_off(train.min(n));
    (idx, rest)
}

/// `--tool` once per `--position` target: the counts are checked before the model is built.
fn check_targets(args: &Args) -> Result<()> {
    let targets = args.csv.position.as_ref().map_or(1, |p| p.len() / 3).max(1);
    let tools = args.overrides.tool_count();
    match (targets, tools) {
        (k, 1) if k > 1 => Err(CliError::new(format!(
            "one --tool for {k} --position targets: give --tool once per target (the k-th --tool is the nominal point of the k-th --position target, in the model's tool frame)"
        ))),
        (k, t) if t > 1 && t != k => Err(CliError::new(format!(
            "--tool given {t} times, --position {}: give --tool once per target",
            if k == 1 { "once".to_owned() } else { format!("{k} times") }
        ))),
        _ => Ok(()),
    }
}

/// Training poses beyond this many robust sigmas get a warning when no loss is used. (Normal
/// noise puts a pose's error norm beyond 5 sigmas once in about 64 000 poses.)
const SUSPECT_SIGMAS: f64 = 5.0;

/// At most this many suspect poses are named one by one.
const SUSPECTS_SHOWN: usize = 10;

/// The summary lines of `identify`'s report: `json` is the run's JSON object, `rows` the
/// (training, held-out) pose counts, `outlier_lines` the CSV lines of the outliers.
fn report_summary(
    args: &Args,
    data: &str,
    robot: &str,
    json: &Value,
    rows: (usize, usize),
    outlier_lines: &[usize],
) -> Vec<(String, String)> {
    let j = json;
    let v = |k: &str| j[k].to_string();
    let mut summary = vec![
        ("robot".to_owned(), robot.to_owned()),
        ("data".into(), data.to_owned()),
        (
            "poses".into(),
            format!(
                "{} training, {} held out{}",
                rows.0,
                rows.1,
                args.train
                    .map_or(String::new(), |_| format!(" (seed {})", args.seed))
            ),
        ),
        (
            "method".into(),
            j["method"].as_str().unwrap_or("").to_owned(),
        ),
        (
            "parameters".into(),
            format!("{} estimated of {}", v("estimated"), v("parameters")),
        ),
        (
            "rank".into(),
            format!(
                "{} (the fit's normal matrix); structural {} (the redundancy analysis)",
                v("rank"),
                v("structural_rank")
            ),
        ),
        (
            "lambda".into(),
            format!("{:.3e}", j["lambda"].as_f64().unwrap_or(f64::NAN)),
        ),
        (
            "iterations".into(),
            format!(
                "{}{}",
                v("iterations"),
                if j["stalled"] == true {
                    " (stalled)"
                } else {
                    ""
                }
            ),
        ),
        (
            "training RMS".into(),
            format!(
                "{:.4} mm before, {:.4} mm after",
                j["initial_rms_mm"].as_f64().unwrap_or(f64::NAN),
                j["train_rms_mm"].as_f64().unwrap_or(f64::NAN)
            ),
        ),
        (
            "base".into(),
            match args.base {
                BaseArg::Identify => "measurement frame registered, base identified",
                BaseArg::None => "measurements in the robot's base frame",
            }
            .into(),
        ),
        ("loss".into(), v("loss").trim_matches('"').to_owned()),
    ];
    if args.robust != RobustArg::None {
        summary.push((
            "outliers".into(),
            format!(
                "{} beyond {} robust sigmas (robust sigma {:.4} mm): CSV lines {}",
                outlier_lines.len(),
                args.outlier_sigma,
                j["robust_sigma_mm"].as_f64().unwrap_or(f64::NAN),
                outlier_lines
                    .iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    summary.push(("model file".into(), args.out.display().to_string()));
    summary
}

/// Runs `calib identify`.
pub(crate) fn run(args: &Args) -> Result<()> {
    check_targets(args)?;
    let mut nominal = args.source.load()?;
    args.overrides.apply_targets(&mut nominal)?;
    let weight = args.rotation_weight.unwrap_or(1000.0);
    if !(weight > 0.0 && weight.is_finite()) {
        return Err(CliError::new(format!(
            "--rotation-weight: expected a finite number of mm per rad > 0, got {weight}"
        )));
    }
    let spec = args
        .orientation
        .spec(args.orientation_std.as_deref(), weight);
    let meas = data::read_weighted(
        &args.data,
        &nominal,
        &args.csv,
        args.position_std.as_deref(),
        spec.as_ref(),
    )?;
    let (train_rows, rest_rows) = match args.train {
        Some(n) if n > meas.len() => {
            return Err(CliError::new(format!(
                "--train {n}: {} has only {}",
                meas.path,
                count(meas.len(), "pose", "poses")
            )))
        }
        Some(n) => split(meas.len(), n, args.seed),
        None => ((0..meas.len()).collect(), Vec::new()),
    };
    let train_meas = meas.subset(&train_rows);
    let tq = &train_meas.q;
    // Compliance terms whose joint carries too small a range of torques are dropped.
    let mut dropped = Vec::new();
    if !nominal.compliant_joints().is_empty() {
        if !(args.min_torque_range >= 0.0 && args.min_torque_range.is_finite()) {
            return Err(CliError::new(format!(
                "--min-torque-range: expected a finite value >= 0 N m, got {}",
                args.min_torque_range
            )));
        }
        let ranges = with_robot!(&nominal, torque_ranges_n(&nominal, tq))?;
        for j in nominal.compliant_joints() {
            if ranges[j - 1] < args.min_torque_range {
                nominal.joints[j - 1].compliance = None;
                dropped.push(json!({"joint": j, "torque_range_nm": ranges[j - 1]}));
                warn(&format!(
                    "compliance: joint {j} dropped: its gravity torque spans {:.3} N m over the training poses, below --min-torque-range {}",
                    ranges[j - 1],
                    args.min_torque_range
                ));
            }
        }
    }
    // The starting model: the nominal one, registered onto the measurements when asked (and
    // its tool rotation onto the measured orientations, when there are any).
    let start = match args.base {
        BaseArg::Identify => register(&nominal, &train_meas)?,
        BaseArg::None => register_tool_rotation(&nominal, &train_meas)?,
    };
    // The turn the orientations registered into the tool (deg), for the output.
    let registered_turn = meas.has_orientation().then(|| {
        let r = |m: &RobotModel| {
            nalgebra::Rotation3::from_euler_angles(m.tool.rpy[0], m.tool.rpy[1], m.tool.rpy[2])
        };
        r(&nominal).rotation_to(&r(&start)).angle().to_degrees()
    });
    let params = args.params.unwrap_or(match args.method {
        MethodArg::RidgeCv => ParamsArg::All,
        MethodArg::Ls => ParamsArg::Reduced,
    });
    let red = redundancy_report(&start, &RedundancyOptions::default())?;
    let reduced = (params == ParamsArg::Reduced).then(|| red.section.identifiable.clone());
    let guards = Guards {
        max_deviation_mm: args.max_deviation_mm,
        max_deviation_rad: args.max_deviation_deg.to_radians(),
        max_initial_rms_fraction: args.max_initial_error,
        allow_underdetermined: args.allow_underdetermined,
        ..Guards::default()
    };
    if !(args.outlier_sigma > 0.0 && args.outlier_sigma.is_finite()) {
        return Err(CliError::new(format!(
            "--outlier-sigma: expected a finite number of robust sigmas > 0, got {}",
            args.outlier_sigma
        )));
    }
    let job = Job {
        model: &start,
        method: args.method,
        reduced,
        fix: &args.fix,
        only: args.only.as_deref(),
        folds: args.folds,
        seed: args.seed,
        guards,
        loss: args.robust.loss(),
        outlier_sigma: args.outlier_sigma,
        train: &train_meas,
    };
    let length_hint = crate::hints::length_unit(&nominal, &train_meas.p);
    if let Some(h) = &length_hint {
        warn(&format!("{}: {h}", meas.path));
    }
    let mut out = with_robot!(&start, identify_n(&job)).map_err(|e| {
        // A refused fit says which option would have read the data right, where one would.
        let mut msg = format!("{}: identification failed: {e}", meas.path);
        if e.is_guard() {
            let joint = (args.csv.joint_unit == JointUnit::Rad)
                .then(|| crate::hints::joint_unit(&nominal, tq, "--joint-unit deg"))
                .flatten();
            for h in [joint, length_hint.clone()].into_iter().flatten() {
                msg.push_str("; ");
                msg.push_str(&h);
            }
            msg.push_str(&format!(
                " (bounds: --max-deviation-mm {}, --max-deviation-deg {}, --max-initial-error {}; \
                 --allow-underdetermined accepts poses that do not determine every parameter)",
                args.max_deviation_mm, args.max_deviation_deg, args.max_initial_error
            ));
        }
        CliError::new(msg)
    })?;
    if !out.undetermined.is_empty() {
        warn(&format!(
            "{}: these poses do not determine {} (kept at nominal, listed as undetermined): {}",
            meas.path,
            count(out.undetermined.len(), "parameter", "parameters"),
            out.undetermined.join(", ")
        ));
    }
    out.section.data = meas.path.clone();
    out.section.seed = args.train.map(|_| args.seed);
    out.section.redundancy = Some(red.section.clone());
    // Two ranks: the fit's (`rank`) and the structural one of the redundancy analysis.
    out.json["structural_rank"] = json!(red.section.rank);
    let mut calibrated = out.calibrated;
    calibrated.identification = Some(out.section);
    let mut nominal_saved = start.clone();
    nominal_saved.identification = None;
    nominal_saved.nominal = None;
    calibrated.nominal = Some(Box::new(nominal_saved));
    let line = |o: &Outlier| {
        let (r, _) = train_meas.sample_row(o.index);
        meas.lines.get(train_rows[r]).copied().unwrap_or(0)
    };
    let at = |o: &Outlier| train_meas.sample_line(o.index);
    // Without a loss, gross errors are only named: the fit has absorbed them.
    if args.robust == RobustArg::None {
        for (k, o) in out.suspects.iter().enumerate() {
            if k == SUSPECTS_SHOWN {
                warn(&format!(
                    "{}: and {} more beyond {SUSPECT_SIGMAS} robust sigmas",
                    meas.path,
                    count(out.suspects.len() - SUSPECTS_SHOWN, "pose", "poses")
                ));
                break;
            }
            warn(&format!(
                "{}: {}: residual {:.3} mm after identification, {:.1} robust sigmas: an outlier? (a wrong reflector, a broken beam, a robot that had not settled; --robust huber down-weights such poses)",
                meas.path,
                at(o),
                o.residual_mm,
                o.sigmas
            ));
        }
    }
    // Held-out poses: after (calibrated) and before (the registered nominal model).
    let held_out = if rest_rows.is_empty() {
        None
    } else {
        let rest_meas = meas.subset(&rest_rows);
        let before_model = match args.base {
            BaseArg::Identify => register(&nominal, &rest_meas)?,
            BaseArg::None => register_tool_rotation(&nominal, &rest_meas)?,
        };
        Some((before_model, rest_meas))
    };
    let validation = match &held_out {
        Some((before_model, rest)) => Some((
            sample_stats(before_model, rest)?,
            sample_stats(&calibrated, rest)?,
        )),
        None => None,
    };
    let model_text = calibrated.encode(&args.out)?;
    let mut files: Vec<(PathBuf, String)> = vec![(args.out.clone(), model_text)];
    if let Some(dir) = &args.report {
        let lines_of = |rows: &[usize]| -> Vec<usize> {
            rows.iter()
                .map(|&r| meas.lines.get(r).copied().unwrap_or(0))
                .collect()
        };
        let train_stats = (
            stats_of(&start, &train_meas)?,
            stats_of(&calibrated, &train_meas)?,
        );
        let mut accuracy = vec![Accuracy {
            set: "training".into(),
            before: Some(train_stats.0),
            after: train_stats.1,
        }];
        let poses = match &held_out {
            Some((before_model, rest)) => {
                if let Some((b, a)) = &validation {
                    accuracy.push(Accuracy {
                        set: "held-out".into(),
                        before: Some(b.0),
                        after: a.0,
                    });
                }
                PoseErrors::new(
                    "held-out poses",
                    lines_of(&rest_rows),
                    Some(before_model),
                    &calibrated,
                    &rest.q,
                    &rest.p,
                )?
            }
            None => PoseErrors::new(
                "training poses",
                lines_of(&train_rows),
                Some(&start),
                &calibrated,
                tq,
                &train_meas.p,
            )?,
        };
        let outlier_lines: Vec<usize> = out.outliers.iter().map(line).collect();
        let summary = report_summary(
            args,
            &meas.path,
            calibrated.robot.as_deref().unwrap_or_default(),
            &out.json,
            (train_rows.len(), rest_rows.len()),
            &outlier_lines,
        );
        let page = report::render(&Report {
            command: "identify",
            summary,
            accuracy,
            poses,
            model: &calibrated,
            warnings: crate::output::warnings(),
        })?;
        files.push((report::page_path(dir)?, page));
    }
    let refs: Vec<(&std::path::Path, &[u8])> = files
        .iter()
        .map(|(p, t)| (p.as_path(), t.as_bytes()))
        .collect();
    write_all_atomic(&refs)?;
    if args.json {
        let mut v = out.json;
        v["out"] = json!(args.out.display().to_string());
        v["report"] = files
            .get(1)
            .map_or(Value::Null, |(p, _)| json!(p.display().to_string()));
        v["compliance_dropped"] = json!(dropped);
        v["tool_registration_deg"] = json!(registered_turn);
        v["outliers"] = json!(out
            .outliers
            .iter()
            .map(|o| {
                let mut j = json!({
                    "line": line(o),
                    "residual_mm": o.residual_mm,
                    "robust_sigmas": o.sigmas,
                    "weight": o.weight,
                });
                if train_meas.targets() > 1 {
                    j["target"] = json!(train_meas.sample_row(o.index).1);
                }
                j
            })
            .collect::<Vec<_>>());
        v["validation"] = match &validation {
            Some((b, a)) => evaluation_json(a, Some(b), None),
            None => Value::Null,
        };
        return print_json(&v);
    }
    if let Some(turn) = registered_turn {
        outln!(
            "tool rotation registered onto the measured orientations: turned by {turn:.4} deg from the nominal tool frame"
        );
    }
    outln!("{}", out.text);
    // With a loss, the down-weighted poses are part of the result.
    if args.robust != RobustArg::None && !out.outliers.is_empty() {
        outln!(
            "outliers: {} beyond {} robust sigmas ({:.4} mm): CSV line, residual, loss weight",
            if train_meas.targets() > 1 {
                count(out.outliers.len(), "training sample", "training samples")
            } else {
                count(out.outliers.len(), "training pose", "training poses")
            },
            args.outlier_sigma,
            out.json["robust_sigma_mm"].as_f64().unwrap_or(f64::NAN)
        );
        for o in out.outliers.iter().take(SUSPECTS_SHOWN) {
            let target = match train_meas.targets() {
                1 => String::new(),
                _ => format!(" (target {})", train_meas.sample_row(o.index).1),
            };
            outln!(
                "  line {:>6}: {:9.4} mm  weight {:.3}{target}",
                line(o),
                o.residual_mm,
                o.weight
            );
        }
        if out.outliers.len() > SUSPECTS_SHOWN {
            outln!(
                "  and {} more (--json lists them all)",
                out.outliers.len() - SUSPECTS_SHOWN
            );
        }
    }
    if let Some((b, a)) = &validation {
        outln!(
            "held-out poses: {} (not used for training){}",
            rest_rows.len(),
            if args.base == BaseArg::Identify {
                "; before = nominal model with a rigid fit onto them"
            } else {
                ""
            }
        );
        crate::analysis::print_table(Some(b.0), a.0)?;
        print_extra(Some(b), a)?;
    }
    outln!("wrote {}", args.out.display());
    if let Some((p, _)) = files.get(1) {
        outln!("wrote {}", p.display());
    }
    Ok(())
}
