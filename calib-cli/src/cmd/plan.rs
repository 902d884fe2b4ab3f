//! `calib plan`: which poses to measure, and how many (the library's `calib::plan`).

use core::fmt::Write as _;
use std::path::{Path, PathBuf};

use calib::plan::{indices, predict, select, Candidate, Design, Indices, PlanOptions};
use calib::redundancy::{analyze_at, RedundancyOptions};
use calib::rng::Rng;
use calib::{JointKind, JointVector, Pose6};
use serde_json::{json, Value};

use crate::data::{self, CsvOptions, JointUnit, Table};
use crate::dispatch::with_robot;
use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::output::{count, outln, print_json, write_all_atomic};
use crate::plot::{self, Chart, Mark, Series, Style};
use crate::source::{BaseArg, Overrides, RobotSource};

/// Arguments of `calib plan`.
#[derive(Clone, Debug, clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    pub(crate) source: RobotSource,
    #[command(flatten)]
    pub(crate) overrides: Overrides,
    /// Candidate configurations: the joint columns of this CSV (see the CSV options). The
    /// output holds the chosen rows of this file, unchanged and in their order.
    #[arg(long, value_name = "FILE.csv", conflicts_with = "sample")]
    pub(crate) candidates: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) csv: CsvOptions,
    /// Draw K candidate configurations inside the joint limits instead (seeded by --seed).
    #[arg(long, value_name = "K")]
    pub(crate) sample: Option<usize>,
    /// Seed of --sample's candidates and of the random set the selection is compared with.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Number of poses to select.
    #[arg(long, value_name = "M")]
    pub(crate) select: usize,
    /// Measurement noise, standard deviation per axis (mm), for the predicted accuracy.
    #[arg(long, value_name = "MM", default_value_t = 0.02)]
    pub(crate) noise: f64,
    /// Measurement-frame-to-base transform: `identify` plans for the six base parameters as
    /// well (a tracker set up anywhere), as `calib identify --base identify` identifies them.
    #[arg(long, value_enum, default_value_t = BaseArg::None)]
    pub(crate) base: BaseArg,
    /// Target accuracy (mm): report the smallest number of poses whose predicted RMS error
    /// reaches it.
    #[arg(long, value_name = "MM")]
    pub(crate) target_mm: Option<f64>,
    /// Where to write the chosen poses (CSV); the figure of predicted error against the number
    /// of poses goes beside it (same name, `.svg`).
    #[arg(long, value_name = "PLAN.csv")]
    pub(crate) out: PathBuf,
    /// Print one JSON object: `selected`, `candidates`, `identifiable`, `indices`, `random`,
    /// `predicted_rms_mm`, `predicted_validation_rms_mm`, `recommended_poses`, `rows`, `out`,
    /// `svg`.
    #[arg(long)]
    pub(crate) json: bool,
}

/// What one planning run found, without const sizes.
struct Outcome {
    /// Chosen candidate indices, ascending.
    chosen: Vec<usize>,
    identifiable: usize,
    exchanges: usize,
    selected: Indices,
    random: Indices,
    /// Predicted model RMS (mm) at the chosen set, and against measurements of the noise.
    model_rms: f64,
    validation_rms: f64,
    /// `(poses, predicted model RMS mm)` of the greedy prefixes that measure every direction.
    curve: Vec<(usize, f64)>,
}

fn plan_n<const N: usize, const P: usize>(
    model: &RobotModel,
    q: &[Vec<f64>],
    args: &Args,
    curve_len: usize,
) -> Result<Outcome> {
    let fixed = model.fixed::<N>()?;
    let chain = model.chain::<N, P>()?;
    let candidates: Vec<JointVector<N>> = q
        .iter()
        .map(|r| JointVector::<N>::from_column_slice(r))
        .collect();
    let r = analyze_at::<N, P>(&fixed, &candidates, &RedundancyOptions::default())?;
    let design = Design::new(&r);
    let mut work = vec![Candidate::<P>::EMPTY; candidates.len()];
    let mut chosen = vec![0; args.select];
    let mut curve = vec![0.0; curve_len.max(args.select)];
    let s = select(
        &chain,
        &design,
        &candidates,
        &mut work,
        &mut chosen,
        &mut curve,
        &PlanOptions::default(),
    )?;
    let pick = |idx: &[usize]| idx.iter().map(|&k| candidates[k]).collect::<Vec<_>>();
    let set = pick(&chosen);
    // A random set of the same size, seeded.
    let mut rng = Rng::seed_from_u64(args.seed.wrapping_add(1));
    let mut all: Vec<usize> = (0..candidates.len()).collect();
    for i in 0..args.select {
        let j = i + rng.below((all.len() - i) as u64) as usize;
        all.swap(i, j);
    }
    let random = indices(&chain, &design, &pick(&all[..args.select]))?;
    let selected = indices(&chain, &design, &set)?;
    let p = predict(&chain, &design, &set, &candidates, args.noise)?;
    let first = design.len().div_ceil(3);
    let curve = curve
        .iter()
        .enumerate()
        .map(|(i, &c)| (i + 1, c * args.noise))
        .filter(|&(m, c)| m >= first && c.is_finite())
        .collect();
    Ok(Outcome {
        chosen,
        identifiable: design.len(),
        exchanges: s.exchanges,
        selected,
        random,
        model_rms: p.model_rms_mm,
        validation_rms: p.total_rms_mm,
        curve,
    })
}

/// The candidates file, split, and its path.
type Source = Option<(Table, PathBuf)>;

/// The candidates: the joint columns of `--candidates` (with the CSV line of each), or
/// `--sample` seeded configurations.
fn candidates(args: &Args, model: &RobotModel) -> Result<(Vec<Vec<f64>>, Source)> {
    match (&args.candidates, args.sample) {
        (Some(path), None) => {
            let table = Table::read(path)?;
            let meas = data::from_table(table.clone(), model, &args.csv, false)?;
            // Candidates outside the limits are an error here: the robot cannot go there.
            for (r, row) in meas.q.iter().enumerate() {
                for (j, (&v, joint)) in row.iter().zip(&model.joints).enumerate() {
                    let [lo, hi] = joint.limits;
                    if v < lo - 1e-9 || v > hi + 1e-9 {
                        let c = meas.joint_columns[j];
                        let unit = if joint.kind == JointKind::Prismatic {
                            "mm"
                        } else {
                            "rad"
                        };
                        return Err(CliError::new(format!(
                            "{}: line {}, column {} (`{}`): joint {} at {v} {unit}, outside its limits [{lo}, {hi}]{}",
                            table.path,
                            table.rows[r].0,
                            c + 1,
                            table.header[c],
                            j + 1,
                            if args.csv.joint_unit == JointUnit::Rad && joint.kind == JointKind::Revolute {
                                " (degrees? --joint-unit deg)"
                            } else {
                                ""
                            }
                        )));
                    }
                }
            }
            // Within 1e-9 of a limit: on it.
            let q = meas
                .q
                .iter()
                .map(|row| {
                    row.iter()
                        .zip(&model.joints)
                        .map(|(&v, j)| v.clamp(j.limits[0], j.limits[1]))
                        .collect()
                })
                .collect();
            Ok((q, Some((table, path.clone()))))
        }
        (None, Some(k)) => {
            if k == 0 {
                return Err(CliError::new("--sample: must be at least 1"));
            }
            model.check_finite_limits("--sample needs one (or give --candidates)")?;
            let limits: Vec<[f64; 2]> = model.joints.iter().map(|j| j.limits).collect();
            let mut rng = Rng::seed_from_u64(args.seed);
            let q = (0..k)
                .map(|_| {
                    limits
                        .iter()
                        .map(|[lo, hi]| rng.uniform(*lo, *hi))
                        .collect()
                })
                .collect();
            Ok((q, None))
        }
        _ => Err(CliError::new(
            "give the candidates: --candidates FILE.csv or --sample K",
        )),
    }
}

/// The output CSV: the header and chosen rows of the candidates file byte for byte, or the
/// sampled configurations (`q1..qN` in the --joint-unit).
fn plan_csv(source: &Source, q: &[Vec<f64>], chosen: &[usize], args: &Args) -> Result<Vec<u8>> {
    if let Some((table, path)) = source {
        let bytes = std::fs::read(path)
            .map_err(|e| CliError::new(format!("{}: cannot read: {e}", path.display())))?;
        let lines: Vec<&[u8]> = bytes.split(|&b| b == b'\n').collect();
        // A record spans one line more than the line breaks inside its quoted cells.
        let span =
            |cells: &[String]| 1 + cells.iter().map(|c| c.matches('\n').count()).sum::<usize>();
        let mut out = Vec::new();
        let header_end = table.header_line - 1 + span(&table.header);
        let wanted = (1..=header_end).chain(chosen.iter().flat_map(|&k| {
            let (start, cells) = &table.rows[k];
            *start..*start + span(cells)
        }));
        for line in wanted {
            out.extend_from_slice(lines[line - 1]);
            out.push(b'\n');
        }
        return Ok(out);
    }
    let n = q.first().map_or(0, Vec::len);
    let mut text = String::new();
    let header: Vec<String> = (1..=n).map(|i| format!("q{i}")).collect();
    let _ = writeln!(text, "{}", header.join(","));
    let scale = match args.csv.joint_unit {
        JointUnit::Rad => 1.0,
        JointUnit::Deg => 1f64.to_degrees(),
    };
    for &k in chosen {
        let cells: Vec<String> = q[k].iter().map(|v| format!("{:?}", v * scale)).collect();
        let _ = writeln!(text, "{}", cells.join(","));
    }
    Ok(text.into_bytes())
}

/// The figure: predicted RMS error against the number of poses, the selection and the target
/// marked.
fn figure(curve: &[(usize, f64)], select: usize, target: Option<f64>) -> Result<String> {
    let pts: Vec<(f64, f64)> = curve.iter().map(|&(m, c)| (m as f64, c)).collect();
    let mut series = vec![Series::new("predicted", pts, plot::AFTER, Style::Line)];
    if let Some(&(_, c)) = curve.iter().find(|c| c.0 == select) {
        series.push(Series::new(
            format!("selected ({select} poses)"),
            vec![(select as f64, c)],
            plot::ACCENT,
            Style::Points,
        ));
    }
    let chart = Chart {
        x_label: "poses (greedy D-optimal order)".into(),
        y_label: "predicted RMS error [mm]".into(),
        y_log: true,
        x_integer: true,
        series,
        marks: target
            .map(|t| Mark::Horizontal(t, format!("target {t} mm")))
            .into_iter()
            .collect(),
        ..Chart::default()
    };
    plot::svg(
        (800, 500),
        Some("predicted RMS error against the number of poses"),
        &[chart],
    )
}

fn indices_json(i: &Indices) -> Value {
    json!({
        "o1": i.o1,
        "o3": i.o3,
        "o4": i.o4,
        "condition_number": i.condition_number,
    })
}

/// `PLAN.svg` beside `PLAN.csv`.
fn svg_path(out: &Path) -> PathBuf {
    out.with_extension("svg")
}

/// Runs `calib plan`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let mut model = args.source.load()?;
    args.overrides.apply(&mut model)?;
    if args.base == BaseArg::Identify && model.base.is_none() {
        model.base = Some(Pose6::default());
    }
    if !(args.noise >= 0.0 && args.noise.is_finite()) {
        return Err(CliError::new(format!(
            "--noise: must be a finite number >= 0 mm, got {}",
            args.noise
        )));
    }
    if let Some(t) = args.target_mm {
        if !(t > 0.0 && t.is_finite()) {
            return Err(CliError::new(format!(
                "--target-mm: must be a finite number > 0 mm, got {t}"
            )));
        }
    }
    let (q, source) = candidates(args, &model)?;
    if args.select > q.len() {
        return Err(calib::Error::PlanTooManyPoses {
            select: args.select,
            candidates: q.len(),
        }
        .into());
    }
    // The curve: as far as the target needs (every candidate), else a few times the selection.
    let curve_len = match args.target_mm {
        Some(_) => q.len(),
        None => q.len().min((3 * args.select).max(60)),
    };
    // Candidates from a file were checked against the limits above, with their lines.
    let plan = with_robot!(&model, plan_n(&model, &q, args, curve_len))?;
    let recommended = args
        .target_mm
        .map(|t| plan.curve.iter().find(|&&(_, c)| c <= t).map(|&(m, _)| m));
    let csv = plan_csv(&source, &q, &plan.chosen, args)?;
    let svg = figure(&plan.curve, args.select, args.target_mm)?;
    let svg_out = svg_path(&args.out);
    write_all_atomic(&[(&args.out, &csv), (&svg_out, svg.as_bytes())])?;
    let rows: Option<Vec<usize>> = source
        .as_ref()
        .map(|(t, _)| plan.chosen.iter().map(|&k| t.rows[k].0).collect());
    if args.json {
        return print_json(&json!({
            "selected": args.select,
            "candidates": q.len(),
            "identifiable": plan.identifiable,
            "exchanges": plan.exchanges,
            "indices": indices_json(&plan.selected),
            "random": indices_json(&plan.random),
            "noise_mm": args.noise,
            "predicted_rms_mm": plan.model_rms,
            "predicted_validation_rms_mm": plan.validation_rms,
            "recommended_poses": recommended.flatten(),
            "rows": rows,
            "out": args.out.display().to_string(),
            "svg": svg_out.display().to_string(),
        }));
    }
    outln!(
        "{} selected of {} ({} identifiable parameters; greedy D-optimal, then {})",
        count(args.select, "pose", "poses"),
        count(q.len(), "candidate", "candidates"),
        plan.identifiable,
        count(plan.exchanges, "exchange", "exchanges")
    );
    outln!(
        "{:<18} {:>12} {:>12} {:>12} {:>12}",
        "",
        "O1",
        "O3",
        "O4",
        "condition"
    );
    for (name, i) in [
        ("selected", &plan.selected),
        ("random (seeded)", &plan.random),
    ] {
        outln!(
            "{name:<18} {:>12.4e} {:>12.4e} {:>12.4e} {:>12.4e}",
            i.o1,
            i.o3,
            i.o4,
            i.condition_number
        );
    }
    outln!(
        "predicted RMS error of the calibrated model: {:.4} mm ({:.4} mm against measurements with noise {} mm)",
        plan.model_rms,
        plan.validation_rms,
        args.noise
    );
    if let (Some(t), Some(r)) = (args.target_mm, recommended) {
        match r {
            Some(m) => outln!(
                "target {t} mm: reached with {} (predicted)",
                count(m, "pose", "poses")
            ),
            None => outln!(
                "target {t} mm: not reached with all {} (predicted best {:.4} mm)",
                count(q.len(), "candidate", "candidates"),
                plan.curve.last().map_or(f64::NAN, |c| c.1)
            ),
        }
    }
    outln!("wrote {} and {}", args.out.display(), svg_out.display());
    Ok(())
}
