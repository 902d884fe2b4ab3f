//! `calib simulate`: synthetic measurements of a robot with preset errors.

use core::fmt::Write as _;
use std::path::{Path, PathBuf};

use calib::rng::Rng;
use calib::sim::{preset_errors, ErrorSizes, Simulator};
use calib::MdhChain;
use serde_json::json;

use crate::data::OrientationFormat;
use crate::dispatch::with_robot;
use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::output::{count, outln, print_json, write_all_atomic};
use crate::source::{error_sizes, Overrides, RobotSource};

/// Arguments of `calib simulate`.
#[derive(Clone, Debug, clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    pub(crate) source: RobotSource,
    #[command(flatten)]
    pub(crate) overrides: Overrides,
    /// Number of random configurations inside the joint limits.
    #[arg(long, default_value_t = 60)]
    pub(crate) poses: usize,
    /// Gaussian measurement noise, standard deviation per axis (mm).
    #[arg(long, default_value_t = 0.0)]
    pub(crate) noise: f64,
    /// Seed of the preset errors (configurations and noise use seed + 1).
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Preset errors on lengths: uniform within +-MM (0 to 1e6).
    #[arg(long, default_value_t = 0.5, value_name = "MM")]
    pub(crate) length_error: f64,
    /// Preset errors on angles: uniform within +-DEG (0 to 180).
    #[arg(long, default_value_t = 0.1, value_name = "DEG")]
    pub(crate) angle_error: f64,
    /// True compliance of the joints given by --compliance: uniform within [0, URAD] micro-rad
    /// per N m (0 to 1e4).
    #[arg(long, default_value_t = 20.0, value_name = "URAD")]
    pub(crate) compliance_error: f64,
    /// Replace this fraction of the poses (0 to 0.5, rounded to whole poses) by gross errors:
    /// each gets an offset of --outlier-mm in a random direction (the other rows are exactly as
    /// without the option).
    #[arg(long, default_value_t = 0.0, value_name = "FRACTION")]
    pub(crate) outliers: f64,
    /// Size of the gross errors: uniform from a tenth of MM to MM.
    #[arg(long, default_value_t = 10.0, value_name = "MM")]
    pub(crate) outlier_mm: f64,
    /// Measured points per pose: 1 (the tool point) or K targets evenly on a circle of
    /// diameter --plate in the tool frame's x-y plane around the tool point, target 1 at +x,
    /// target k at angle 360 (k - 1) / K deg (columns x,y,z then x2,y2,z2, ...). The JSON gives
    /// the --position and --tool arguments of `identify` for them.
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub(crate) targets: usize,
    /// Diameter of the circle of the targets (mm), with --targets K > 1.
    #[arg(long, default_value_t = 100.0, value_name = "MM")]
    pub(crate) plate: f64,
    /// Also write the measured orientation of the tool frame (full-pose data), in the format of
    /// --orientation-format (columns qw,qx,qy,qz; roll,pitch,yaw; rx,ry,rz; rvx,rvy,rvz).
    #[arg(long)]
    pub(crate) orientation: bool,
    /// Format of the orientation columns.
    #[arg(long, value_enum, value_name = "FORMAT", default_value = "quat-wxyz")]
    pub(crate) orientation_format: OrientationFormat,
    /// Orientation noise: the measured rotation turned by a random rotation vector of this
    /// standard deviation per axis (deg).
    #[arg(long, default_value_t = 0.0, value_name = "DEG")]
    pub(crate) orientation_noise_deg: f64,
    /// Measurement file to write (joint columns in rad (mm if prismatic): the URDF's joint
    /// names with --urdf, else q1..qN; then x, y, z in mm; a gross error of --outliers moves
    /// target 1).
    /// The true model is written beside it as `<stem>.true.toml`.
    #[arg(long, value_name = "FILE.csv")]
    pub(crate) out: PathBuf,
    /// Print one JSON object: `poses`, `noise_mm`, `seed`, `out`, `truth`, `outliers`
    /// (`{"line", "offset_mm"}` per corrupted row); with several targets or orientations also
    /// `targets_mm` (tool frame), `position` (column names per target), `tool` (the --tool
    /// point of each target for `identify`), `orientation` and `orientation_format`, and
    /// `identify_args` (those as command-line arguments).
    #[arg(long)]
    pub(crate) json: bool,
}

/// A gross error: the CSV line it is on and its offset (mm).
struct GrossError {
    line: usize,
    offset: [f64; 3],
}

/// `round(fraction * poses)` distinct rows, each with an offset of uniform length in
/// `[size / 10, size]` and uniform direction; seeded by `seed` alone, so the rows and their
/// noise do not change with the option. Sorted by row.
fn gross_errors(poses: usize, fraction: f64, size: f64, seed: u64) -> Vec<(usize, [f64; 3])> {
    let mut rng = Rng::seed_from_u64(seed);
    let k = ((fraction * poses as f64).round() as usize).min(poses);
    let mut rows: Vec<usize> = (0..poses).collect();
    for i in 0..k {
        let j = i + rng.below((poses - i) as u64) as usize;
        rows.swap(i, j);
    }
    let mut out: Vec<(usize, [f64; 3])> = rows[..k]
        .iter()
        .map(|&row| {
            let dir = loop {
                let v = [0, 1, 2].map(|_| rng.uniform(-1.0, 1.0));
                let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                if n > 1e-3 && n <= 1.0 {
                    break v.map(|c| c / n);
                }
            };
            let len = rng.uniform(0.1 * size, size);
            (row, dir.map(|c| c * len))
        })
        .collect();
    out.sort_by_key(|&(row, _)| row);
    out
}

/// The joint column names: the URDF's joint names for a URDF source (so that the file lines
/// up with the vendor's tools, and `identify --urdf` finds them by default), else `q1..qN`.
fn joint_columns(model: &RobotModel, urdf: bool) -> Vec<String> {
    let names: Option<Vec<String>> = model.joint_names.iter().cloned().collect();
    match names {
        Some(n) if urdf && n.len() == model.dof() => n,
        _ => (1..=model.dof()).map(|i| format!("q{i}")).collect(),
    }
}

fn simulate_n<const N: usize, const P: usize>(
    model: &RobotModel,
    args: &Args,
    sizes: &ErrorSizes,
) -> Result<(RobotModel, String, Vec<GrossError>)> {
    let nominal = MdhChain::<N, P>::new(model.fixed::<N>()?)?;
    let truth_x = preset_errors(&nominal, sizes, args.seed);
    let mut sim = Simulator::new(nominal, &truth_x, args.seed.wrapping_add(1), args.noise)?;
    let mut csv = String::new();
    let header = joint_columns(model, args.source.urdf.is_some());
    let gross = gross_errors(
        args.poses,
        args.outliers,
        args.outlier_mm,
        args.seed.wrapping_add(2),
    );
    let mut next = gross.iter().peekable();
    let mut lines = Vec::new();
    if args.targets > 1 || args.orientation {
        let targets = plate_targets(args);
        let mut columns = header.clone();
        for name in position_columns(args.targets) {
            columns.push(name);
        }
        if args.orientation {
            columns.extend(
                args.orientation_format
                    .default_columns()
                    .iter()
                    .map(|c| c.to_string()),
            );
        }
        let _ = writeln!(csv, "{}", columns.join(","));
        let sigma_rad = args.orientation_noise_deg.to_radians();
        for row in 0..args.poses {
            let q = sim.configuration();
            let mut cells: Vec<String> = q.iter().map(|v| format!("{v:?}")).collect();
            let mut rotation = None;
            for (k, t) in targets.iter().enumerate() {
                let t = calib::nalgebra::Vector3::from(*t);
                let mut s = if k == 0 && args.orientation {
                    sim.measure_pose(&q, &t, sigma_rad, 1.0)
                } else {
                    sim.measure_target(&q, &t)
                };
                if k == 0 {
                    if let Some(&(_, d)) = next.next_if(|(r, _)| *r == row) {
                        s.position += calib::nalgebra::Vector3::from(d);
                        lines.push(GrossError {
                            line: row + 2,
                            offset: d,
                        });
                    }
                    rotation = s.orientation.map(|o| o.rotation);
                }
                cells.extend(s.position.iter().map(|v| format!("{v:?}")));
            }
            if let Some(r) = rotation {
                cells.extend(
                    args.orientation_format
                        .values(&r)
                        .iter()
                        .map(|v| format!("{v:?}")),
                );
            }
            let _ = writeln!(csv, "{}", cells.join(","));
        }
    } else {
        let _ = writeln!(csv, "{},x,y,z", header.join(","));
    }
    for row in 0..args.poses {
        if args.targets > 1 || args.orientation {
            break;
        }
        let mut s = sim.sample();
        if let Some(&(_, d)) = next.next_if(|(r, _)| *r == row) {
            s.position += calib::nalgebra::Vector3::from(d);
            lines.push(GrossError {
                line: row + 2,
                offset: d,
            });
        }
        let cells: Vec<String> =
            s.q.iter()
                .chain(s.position.iter())
                .map(|v| format!("{v:?}"))
                .collect();
        let _ = writeln!(csv, "{}", cells.join(","));
    }
    let mut truth = model.clone();
    let t = sim.truth().model();
    truth.joints = t.joints.to_vec();
    truth.tool = t.tool;
    truth.base = t.base;
    Ok((truth, csv, lines))
}

/// The targets in the tool frame (mm): the tool point alone for `--targets 1`, else evenly on
/// the circle of diameter `--plate` in the x-y plane, the first at +x.
fn plate_targets(args: &Args) -> Vec<[f64; 3]> {
    if args.targets == 1 {
        return vec![[0.0; 3]];
    }
    let r = 0.5 * args.plate;
    (0..args.targets)
        .map(|k| {
            let a = core::f64::consts::TAU * k as f64 / args.targets as f64;
            [r * a.cos(), r * a.sin(), 0.0]
        })
        .collect()
}

/// The position column names `x,y,z`, `x2,y2,z2`, ... of `k` targets, one string per target.
fn position_columns(k: usize) -> Vec<String> {
    (1..=k)
        .flat_map(|t| {
            let suffix = if t == 1 { String::new() } else { t.to_string() };
            ["x", "y", "z"].map(|a| format!("{a}{suffix}"))
        })
        .collect()
}

/// `<stem>.true.toml` beside `out`.
fn truth_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "simulated".into());
    out.with_file_name(format!("{stem}.true.toml"))
}

/// Runs `calib simulate`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let mut model = args.source.load()?;
    args.overrides.apply(&mut model)?;
    let mut sizes = error_sizes(args.length_error, args.angle_error)?;
    if !(0.0..=1e4).contains(&args.compliance_error) {
        return Err(CliError::new(format!(
            "--compliance-error: must be from 0 to 1e4 urad/Nm, got {}",
            args.compliance_error
        )));
    }
    sizes.compliance = args.compliance_error * 1e-6;
    if args.poses == 0 {
        return Err(CliError::new("--poses: must be at least 1"));
    }
    // Random configurations are drawn inside the limits: they need a finite range.
    model.check_finite_limits("random configurations need one")?;
    if !(0.0..=0.5).contains(&args.outliers) {
        return Err(CliError::new(format!(
            "--outliers: must be a fraction from 0 to 0.5, got {}",
            args.outliers
        )));
    }
    if !(args.outlier_mm > 0.0 && args.outlier_mm <= 1e6) {
        return Err(CliError::new(format!(
            "--outlier-mm: must be above 0 and at most 1e6 mm, got {}",
            args.outlier_mm
        )));
    }
    if !(1..=1000).contains(&args.targets) {
        return Err(CliError::new(format!(
            "--targets: must be from 1 to 1000, got {}",
            args.targets
        )));
    }
    if !(args.plate > 0.0 && args.plate <= 1e6) {
        return Err(CliError::new(format!(
            "--plate: must be above 0 and at most 1e6 mm, got {}",
            args.plate
        )));
    }
    if !(0.0..=180.0).contains(&args.orientation_noise_deg) {
        return Err(CliError::new(format!(
            "--orientation-noise-deg: must be from 0 to 180 deg, got {}",
            args.orientation_noise_deg
        )));
    }
    let (truth, csv, gross) = with_robot!(&model, simulate_n(&model, args, &sizes))?;
    let tpath = truth_path(&args.out);
    let ttext = truth.encode(&tpath)?;
    write_all_atomic(&[(&args.out, csv.as_bytes()), (&tpath, ttext.as_bytes())])?;
    let extended = args.targets > 1 || args.orientation;
    let identify_args = identify_args(args);
    if args.json {
        let mut v = json!({
            "poses": args.poses,
            "noise_mm": args.noise,
            "seed": args.seed,
            "out": args.out.display().to_string(),
            "truth": tpath.display().to_string(),
            "outliers": gross
                .iter()
                .map(|g| json!({"line": g.line, "offset_mm": g.offset}))
                .collect::<Vec<_>>(),
        });
        if extended {
            let columns = position_columns(args.targets);
            v["targets_mm"] = json!(plate_targets(args));
            v["position"] = json!(columns.chunks(3).map(|c| c.join(",")).collect::<Vec<_>>());
            v["tool"] = json!(tool_points(args));
            v["orientation"] = if args.orientation {
                json!(args.orientation_format.default_columns().join(","))
            } else {
                serde_json::Value::Null
            };
            v["orientation_format"] = if args.orientation {
                json!(args.orientation_format.name())
            } else {
                serde_json::Value::Null
            };
            v["identify_args"] = json!(identify_args);
        }
        return print_json(&v);
    }
    outln!(
        "wrote {} ({}, noise {} mm) and the true model {}",
        args.out.display(),
        count(args.poses, "pose", "poses"),
        args.noise,
        tpath.display()
    );
    if extended {
        outln!("identify it with: {}", identify_args.join(" "));
    }
    if !gross.is_empty() {
        let lines: Vec<String> = gross.iter().map(|g| g.line.to_string()).collect();
        outln!(
            "gross errors ({} mm at most) on lines {}",
            args.outlier_mm,
            lines.join(", ")
        );
    }
    Ok(())
}

/// The `--tool` point of each target for `identify`: this run's `--tool` (or 0) plus the
/// target's offset; `[]` for the tool point alone.
fn tool_points(args: &Args) -> Vec<[f64; 3]> {
    if args.targets == 1 {
        return Vec::new();
    }
    let t0 = match args.overrides.tool.as_deref() {
        Some(&[x, y, z]) => [x, y, z],
        _ => [0.0; 3],
    };
    plate_targets(args)
        .iter()
        .map(|t| [t0[0] + t[0], t0[1] + t[1], t0[2] + t[2]])
        .collect()
}

/// The options of `identify` that read this file: `--position` and `--tool` per target,
/// `--orientation` and `--orientation-format`.
fn identify_args(args: &Args) -> Vec<String> {
    let mut out = Vec::new();
    if args.targets > 1 {
        for c in position_columns(args.targets).chunks(3) {
            out.push("--position".to_owned());
            out.push(c.join(","));
        }
        for t in tool_points(args) {
            out.push("--tool".to_owned());
            out.push(t.map(|v| format!("{v:?}")).join(","));
        }
    }
    if args.orientation {
        out.push("--orientation".to_owned());
        out.push(args.orientation_format.default_columns().join(","));
        out.push("--orientation-format".to_owned());
        out.push(args.orientation_format.name().to_owned());
    }
    out
}
