//! `calib compensate`: corrected joint commands for a calibrated robot.

use core::fmt::Write as _;
use std::path::PathBuf;

use calib::compensate::{CompensateOptions, Compensator, TargetKind};
use calib::{JointKind, JointVector, MdhChain};
use serde_json::json;

use crate::data::{self, CsvOptions, JointUnit, Table};
use crate::dispatch::with_robot;
use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::output::{outln, print_json, warn, write_all_atomic};
use crate::registry;

/// Arguments of `calib compensate`.
#[derive(Clone, Debug, clap::Args)]
pub(crate) struct Args {
    /// The calibrated model (written by `calib identify`).
    #[arg(long, value_name = "FILE")]
    pub(crate) model: PathBuf,
    /// Joint trajectory (CSV): nominal commands, one row per point.
    #[arg(long, value_name = "TRAJECTORY.csv")]
    pub(crate) data: PathBuf,
    /// Corrected trajectory: the same file with the joint columns replaced.
    #[arg(long, value_name = "CORRECTED.csv")]
    pub(crate) out: PathBuf,
    /// Nominal robot, when the model file has no [nominal] section.
    #[arg(long, value_name = "NAME", conflicts_with = "nominal_mdh")]
    pub(crate) robot: Option<String>,
    /// Nominal MDH file, when the model file has no [nominal] section.
    #[arg(long = "mdh", value_name = "FILE")]
    pub(crate) nominal_mdh: Option<PathBuf>,
    /// Match the full tool pose instead of the tool point (needs 6 or more joints).
    #[arg(long)]
    pub(crate) pose: bool,
    #[command(flatten)]
    pub(crate) csv: CsvOptions,
    /// Print one JSON object: `rows`, `max_residual_mm`, `max_iterations`, `damped_rows`,
    /// `unconverged_rows`, `max_correction` (largest joint change, rad or mm), `out`.
    /// A row that misses the tolerance (near a singularity) is a warning and keeps the best
    /// iterate; a target outside the joint limits is an error.
    #[arg(long)]
    pub(crate) json: bool,
}

/// Per-row results, without const sizes.
struct Rows {
    q: Vec<Vec<f64>>,
    max_residual: f64,
    max_iterations: usize,
    damped: usize,
    /// Rows that missed the tolerance (best iterate kept), with the first line and residual.
    unconverged: (usize, Option<(usize, f64)>),
}

fn compensate_n<const N: usize, const P: usize>(
    nominal: &RobotModel,
    calibrated: &RobotModel,
    q: &[Vec<f64>],
    lines: &[usize],
    kind: TargetKind,
    path: &str,
) -> Result<Rows> {
    let nom = MdhChain::<N, P>::new(nominal.fixed::<N>()?)?;
    let cal = MdhChain::<N, P>::new(calibrated.fixed::<N>()?)?;
    let comp = Compensator::new(&nom, &cal, kind, CompensateOptions::default())?;
    let mut out = Rows {
        q: Vec::with_capacity(q.len()),
        max_residual: 0.0,
        max_iterations: 0,
        damped: 0,
        unconverged: (0, None),
    };
    for (qr, line) in q.iter().zip(lines) {
        let r = comp
            .compensate::<N, P, P>(&JointVector::<N>::from_column_slice(qr))
            .map_err(|e| CliError::new(format!("{path}: line {line}: {e}")))?;
        if !r.converged {
            out.unconverged.0 += 1;
            out.unconverged.1.get_or_insert((*line, r.residual_mm));
        }
        out.max_residual = out.max_residual.max(r.residual_mm);
        out.max_iterations = out.max_iterations.max(r.iterations);
        out.damped += usize::from(r.damped());
        out.q.push(r.q.iter().copied().collect());
    }
    Ok(out)
}

/// The nominal model in the calibrated model's frame.
fn nominal(args: &Args, model: &RobotModel) -> Result<RobotModel> {
    let mut n = match (&args.robot, &args.nominal_mdh, &model.nominal) {
        (Some(name), _, _) => registry::find(name)?,
        (None, Some(p), _) => RobotModel::load(p)?,
        (None, None, Some(n)) => (**n).clone(),
        (None, None, None) => {
            return Err(CliError::new(format!(
                "{}: no [nominal] section: give the nominal robot with --robot NAME or --mdh FILE",
                args.model.display()
            )))
        }
    };
    if n.base.is_none() {
        n.base = model.base;
    }
    if !model.same_structure(&n) || n.param_count() != model.param_count() {
        return Err(CliError::new(format!(
            "{}: model is for another robot than the nominal one ({} joints vs {}, or other joint kinds, beta or base)",
            args.model.display(),
            model.dof(),
            n.dof()
        )));
    }
    Ok(n)
}

/// A cell as written back: decimal comma when the file uses one, quoted when needed.
fn cell(v: f64, table: &Table, decimal_comma: bool) -> String {
    let s = format!("{v:?}");
    if decimal_comma {
        s.replace('.', ",")
    } else if s.contains(table.delimiter) {
        format!("\"{s}\"")
    } else {
        s
    }
}

fn quote(c: &str, delim: char) -> String {
    if c.contains(delim) || c.contains('"') {
        format!("\"{}\"", c.replace('"', "\"\""))
    } else {
        c.to_owned()
    }
}

/// Runs `calib compensate`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let model = RobotModel::load(&args.model)?;
    if args.pose && model.dof() < 6 {
        return Err(CliError::new(format!(
            "--pose needs 6 or more joints to reach a full pose; {} has {} (without --pose the tool point is matched)",
            args.model.display(),
            model.dof()
        )));
    }
    let nominal = nominal(args, &model)?;
    let table = Table::read(&args.data)?;
    let meas = data::from_table(table.clone(), &model, &args.csv, false)?;
    let kind = if args.pose {
        TargetKind::Pose
    } else {
        TargetKind::Position
    };
    let lines: Vec<usize> = table.rows.iter().map(|(l, _)| *l).collect();
    let path = meas.path.clone();
    let rows = with_robot!(
        &model,
        compensate_n(&nominal, &model, &meas.q, &lines, kind, &path)
    )?;
    // The same file with the joint columns replaced, in the file's units.
    let decimal_comma = table.delimiter != ','
        && meas
            .joint_columns
            .iter()
            .any(|&c| table.rows.iter().any(|(_, r)| r[c].contains(',')));
    let mut text = String::new();
    let d = table.delimiter.to_string();
    let header: Vec<String> = table
        .header
        .iter()
        .map(|h| quote(h, table.delimiter))
        .collect();
    let _ = writeln!(text, "{}", header.join(&d));
    let mut max_correction = 0.0f64;
    for (r, (_, cells)) in table.rows.iter().enumerate() {
        let mut out: Vec<String> = cells.iter().map(|c| quote(c, table.delimiter)).collect();
        for (j, &c) in meas.joint_columns.iter().enumerate() {
            let joint = &model.joints[j];
            let scale = match joint.kind {
                JointKind::Prismatic => 1.0 / args.csv.length_unit.to_mm(),
                JointKind::Revolute => match args.csv.joint_unit {
                    JointUnit::Rad => 1.0,
                    JointUnit::Deg => 1f64.to_degrees(),
                },
            };
            max_correction = max_correction.max((rows.q[r][j] - meas.q[r][j]).abs());
            out[c] = cell(rows.q[r][j] * scale, &table, decimal_comma);
        }
        let _ = writeln!(text, "{}", out.join(&d));
    }
    write_all_atomic(&[(&args.out, &table.encode(&text))])?;
    if let (n, Some((line, res))) = rows.unconverged {
        warn(&format!(
            "{}: line {line}: compensation did not reach the tolerance (residual {res:.3e} mm, best iterate written; near a singularity?) ({n} such row(s))",
            meas.path
        ));
    }
    if args.json {
        return print_json(&json!({
            "rows": rows.q.len(),
            "max_residual_mm": rows.max_residual,
            "max_iterations": rows.max_iterations,
            "damped_rows": rows.damped,
            "unconverged_rows": rows.unconverged.0,
            "max_correction": max_correction,
            "out": args.out.display().to_string(),
        }));
    }
    outln!(
        "{} rows compensated ({} target): max residual {:.3e} mm, max {} iterations, {} damped; largest joint correction {:.3e} (rad or mm)",
        rows.q.len(),
        if args.pose { "pose" } else { "position" },
        rows.max_residual,
        rows.max_iterations,
        rows.damped,
        max_correction
    );
    outln!("wrote {}", args.out.display());
    Ok(())
}
