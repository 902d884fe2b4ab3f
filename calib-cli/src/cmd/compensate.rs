//! `calib compensate`: corrected joint commands for a calibrated robot.

use core::fmt::Write as _;
use std::collections::HashMap;
use std::path::PathBuf;

use calib::compensate::{CompensateOptions, Compensator, Target, TargetKind};
use calib::{JointKind, JointVector, Kinematics, MdhChain};
use serde_json::json;

use crate::data::{self, CsvOptions, JointUnit, Table};
use crate::dispatch::with_robot;
use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::output::{count, outln, print_json, warn, write_all_atomic};
use crate::registry;

/// What `calib compensate` writes for a row whose target the calibrated robot reaches only
/// with a joint outside its limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum OnLimit {
    /// Stop with an error naming the first such row; nothing is written.
    Error,
    /// The compensated command with the joints that cross a limit set to that limit.
    Clamp,
    /// The row's nominal command, as in the input.
    Keep,
}

impl OnLimit {
    fn name(self) -> &'static str {
        match self {
            OnLimit::Error => "error",
            OnLimit::Clamp => "clamp",
            OnLimit::Keep => "keep",
        }
    }
}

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
    /// A row whose target the calibrated robot reaches only with a joint outside its limits:
    /// `keep` writes the row's nominal command, `clamp` the compensated command with the
    /// crossing joints at their limits, `error` stops without writing. Such rows are listed
    /// either way (a warning; `limit_crossings` with `--json`).
    ///
    /// Default `keep`: the row is then the command that was planned, inside the limits and
    /// off the target by as much as before calibration; `clamp` writes a joint exactly on its
    /// limit next to joints compensated for a solution the robot cannot take, a command nobody
    /// planned and not always nearer the target (`residual_mm` in the JSON tells).
    #[arg(long, value_enum, default_value_t = OnLimit::Keep, value_name = "ACTION")]
    pub(crate) on_limit: OnLimit,
    #[command(flatten)]
    pub(crate) csv: CsvOptions,
    /// Print one JSON object: `rows`, `max_residual_mm`, `max_iterations`, `damped_rows`,
    /// `unconverged_rows` (over the rows compensated), `max_correction` (largest joint change,
    /// rad or mm), `limit_rows`, `limit_crossings` (see `--on-limit`), `out`.
    /// A row that misses the tolerance (near a singularity) is a warning and keeps the best
    /// iterate.
    #[arg(long)]
    pub(crate) json: bool,
}

/// A joint that a row's compensated command takes outside its limits.
struct Crossing {
    /// 0-based joint index.
    joint: usize,
    /// The value the target needs (rad or mm).
    needed: f64,
    /// The limit crossed (rad or mm).
    limit: f64,
}

/// A row whose target needs a joint outside its limits, and what was written for it.
struct LimitRow {
    /// 0-based row of the table.
    row: usize,
    /// Line in the file.
    line: usize,
    crossings: Vec<Crossing>,
    /// Whether the solve without limits met the tolerance (else, near a singularity, the
    /// values needed are its best iterate's).
    converged: bool,
    /// Position (mm) and rotation (rad; 0 for a position target) error of the written
    /// command on the calibrated model.
    residual: (f64, f64),
}

impl LimitRow {
    /// "joint 2 at ..., below its lower limit ..." for each crossing joint.
    fn text(&self, model: &RobotModel) -> String {
        let texts: Vec<String> = self
            .crossings
            .iter()
            .map(|c| crossing_text(model, c))
            .collect();
        let approximate = if self.converged {
            ""
        } else {
            " (approximate: the compensation did not reach the tolerance; near a singularity?)"
        };
        format!("{}{approximate}", texts.join(", and "))
    }
}

/// Per-row results, without const sizes.
struct Rows {
    q: Vec<Vec<f64>>,
    max_residual: f64,
    max_iterations: usize,
    damped: usize,
    /// Rows that missed the tolerance (best iterate kept), with the first line and residual.
    unconverged: (usize, Option<(usize, f64)>),
    /// Rows whose target needs a joint outside its limits.
    limits: Vec<LimitRow>,
}

/// Position (mm) and rotation (rad) distance between a target and what is reached.
fn miss(target: &Target, reached: &Target) -> (f64, f64) {
    match (target, reached) {
        (Target::Position(t), Target::Position(r)) => ((t - r).norm(), 0.0),
        (Target::Pose(t), Target::Pose(r)) => (
            (t.translation.vector - r.translation.vector).norm(),
            (t.rotation * r.rotation.inverse()).angle(),
        ),
        _ => (f64::NAN, f64::NAN),
    }
}

fn compensate_n<const N: usize, const P: usize>(
    nominal: &RobotModel,
    calibrated: &RobotModel,
    q: &[Vec<f64>],
    lines: &[usize],
    kind: TargetKind,
    on_limit: OnLimit,
    path: &str,
) -> Result<Rows> {
    let nom = MdhChain::<N, P>::new(nominal.fixed::<N>()?)?;
    let cal = calibrated.chain::<N, P>()?;
    let comp = Compensator::new(&nom, &cal, kind, CompensateOptions::default())?;
    // The calibrated robot without limits: what a row's target needs when the library reports
    // it out of reach within the limits.
    let mut open_model = calibrated.fixed::<N>()?;
    for j in &mut open_model.joints {
        j.limits = [f64::NEG_INFINITY, f64::INFINITY];
    }
    let open_cal = calibrated.chain_of::<N, P>(open_model)?;
    let open = Compensator::new(&nom, &open_cal, kind, CompensateOptions::default())?;
    let limits = cal.joint_limits();
    let mut out = Rows {
        q: Vec::with_capacity(q.len()),
        max_residual: 0.0,
        max_iterations: 0,
        damped: 0,
        unconverged: (0, None),
        limits: Vec::new(),
    };
    for (row, (qr, line)) in q.iter().zip(lines).enumerate() {
        let at_line = |e: calib::Error| CliError::new(format!("{path}: line {line}: {e}"));
        let q_nom = JointVector::<N>::from_column_slice(qr);
        let r = match comp.compensate::<N, P, P>(&q_nom) {
            Ok(r) => r,
            Err(calib::Error::TargetOutsideLimits { .. }) => {
                let free = open.compensate::<N, P, P>(&q_nom).map_err(at_line)?;
                let crossings: Vec<Crossing> = (0..N)
                    .filter_map(|j| {
                        let [lo, hi] = limits[j];
                        let v = free.q[j];
                        let limit = if v < lo { lo } else { hi };
                        (v < lo || v > hi).then_some(Crossing {
                            joint: j,
                            needed: v,
                            limit,
                        })
                    })
                    .collect();
                if crossings.is_empty() {
                    // The iteration within the limits stopped a joint on its way; the target
                    // itself is inside them.
                    free
                } else {
                    let written = match on_limit {
                        OnLimit::Keep => q_nom,
                        OnLimit::Clamp | OnLimit::Error => JointVector::<N>::from_fn(|j, _| {
                            free.q[j].clamp(limits[j][0], limits[j][1])
                        }),
                    };
                    let residual = miss(
                        &comp.target::<N, P>(&q_nom),
                        &Target::reached_by::<_, N, P>(&cal, &written, kind),
                    );
                    out.limits.push(LimitRow {
                        row,
                        line: *line,
                        crossings,
                        converged: free.converged,
                        residual,
                    });
                    out.q.push(written.iter().copied().collect());
                    continue;
                }
            }
            Err(calib::Error::StartOutsideLimits {
                joint,
                value,
                lower,
                upper,
            }) => {
                let c = Crossing {
                    joint: joint - 1,
                    needed: value,
                    limit: if value < lower { lower } else { upper },
                };
                return Err(CliError::new(format!(
                    "{path}: line {line}: the row's nominal command has {}; fix the trajectory or the model's limits",
                    crossing_text(calibrated, &c)
                )));
            }
            Err(e) => return Err(at_line(e)),
        };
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
            "{}: model is for another robot than the nominal one ({} vs {}, or other joint kinds, beta or base)",
            args.model.display(),
            count(model.dof(), "joint", "joints"),
            n.dof()
        )));
    }
    Ok(n)
}

/// A cell as written back: decimal comma when the file uses one, quoted when needed.
fn cell(v: f64, table: &Table, decimal_comma: bool) -> String {
    number_cell(format!("{v:?}"), table, decimal_comma)
}

/// [`cell`] for a number already formatted.
fn number_cell(s: String, table: &Table, decimal_comma: bool) -> String {
    if decimal_comma {
        s.replace('.', ",")
    } else if s.contains(table.delimiter) {
        format!("\"{s}\"")
    } else {
        s
    }
}

fn quote(c: &str, delim: char) -> String {
    if c.contains(delim) || c.contains(['"', '\n', '\r']) {
        format!("\"{}\"", c.replace('"', "\"\""))
    } else {
        c.to_owned()
    }
}

/// The joint limit `limit` (rad or mm) in the file's unit (`to_file` times it), as the
/// shortest decimal that reads back (times `from_file`, as the reader converts) inside
/// `[lo, hi]` and equal to the limit up to rounding: a limit of -85 deg is written `-85`, not
/// `-85.00000000000001`, which would read back outside it.
fn limit_text(limit: f64, to_file: f64, from_file: f64, [lo, hi]: [f64; 2]) -> String {
    let w = limit * to_file;
    let inside = |x: f64| (lo..=hi).contains(&(x * from_file));
    let tol = 4.0 * f64::EPSILON * limit.abs().max(1.0);
    for decimals in 0..=17 {
        let s = format!("{w:.decimals$}");
        if let Ok(x) = s.parse::<f64>() {
            if inside(x) && (x * from_file - limit).abs() <= tol {
                return s;
            }
        }
    }
    // No such decimal (the conversions' rounding lands outside): step inward by an ulp or so.
    let inward = if w * from_file > hi { -1.0 } else { 1.0 };
    let mut x = w;
    for _ in 0..16 {
        if inside(x) {
            break;
        }
        x += inward * f64::EPSILON * x.abs().max(f64::MIN_POSITIVE);
    }
    format!("{x:?}")
}

/// `a` and `b` with the fewest decimals, at least `min`, that tell them apart, trailing zeros
/// dropped (`4.62`, not `4.620000000000001`).
fn distinct_pair(a: f64, b: f64, min: usize) -> (String, String) {
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_owned()
        } else {
            s
        }
    };
    let mut d = min;
    loop {
        let (x, y) = (format!("{a:.d$}"), format!("{b:.d$}"));
        if x != y || d >= 15 {
            return (trim(x), trim(y));
        }
        d += 1;
    }
}

/// `value` and `limit` of joint `joint` (0-based) with units: rad and deg for a revolute
/// joint, mm for a prismatic one.
fn with_units(model: &RobotModel, joint: usize, value: f64, limit: f64) -> (String, String) {
    match model.joints[joint].kind {
        JointKind::Prismatic => {
            let (v, l) = distinct_pair(value, limit, 3);
            (format!("{v} mm"), format!("{l} mm"))
        }
        JointKind::Revolute => {
            let (v, l) = distinct_pair(value, limit, 4);
            let (vd, ld) = distinct_pair(value.to_degrees(), limit.to_degrees(), 2);
            (format!("{v} rad ({vd} deg)"), format!("{l} rad ({ld} deg)"))
        }
    }
}

/// "joint 2 at 4.6231 rad (264.88 deg), above its upper limit 4.62 rad (264.71 deg)".
fn crossing_text(model: &RobotModel, c: &Crossing) -> String {
    let (v, l) = with_units(model, c.joint, c.needed, c.limit);
    let name = match model.joint_names.get(c.joint) {
        Some(Some(n)) => format!(" (`{n}`)"),
        _ => String::new(),
    };
    let side = if c.needed > c.limit {
        "above its upper"
    } else {
        "below its lower"
    };
    format!("joint {}{name} at {v}, {side} limit {l}", c.joint + 1)
}

/// The `limit_crossings` of the JSON output: one entry per row and joint.
fn limit_crossings(model: &RobotModel, rows: &[LimitRow], on_limit: OnLimit) -> serde_json::Value {
    let list: Vec<serde_json::Value> = rows
        .iter()
        .flat_map(|r| {
            r.crossings.iter().map(move |c| {
                json!({
                    "line": r.line,
                    "joint": c.joint + 1,
                    "needed": c.needed,
                    "limit": c.limit,
                    "unit": match model.joints[c.joint].kind {
                        JointKind::Prismatic => "mm",
                        JointKind::Revolute => "rad",
                    },
                    "action": on_limit.name(),
                    "converged": r.converged,
                    "residual_mm": r.residual.0,
                    "residual_rad": r.residual.1,
                })
            })
        })
        .collect();
    serde_json::Value::Array(list)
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
        compensate_n(
            &nominal,
            &model,
            &meas.q,
            &lines,
            kind,
            args.on_limit,
            &path
        )
    )?;
    if let (OnLimit::Error, Some(first)) = (args.on_limit, rows.limits.first()) {
        return Err(CliError::new(format!(
            "{path}: line {}: the calibrated robot reaches this row's target only with {} \
             ({} in this file; --on-limit keep writes the nominal command, clamp the limit)",
            first.line,
            first.text(&model),
            count(rows.limits.len(), "such row", "such rows")
        )));
    }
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
    let at_limit: HashMap<usize, &LimitRow> = rows.limits.iter().map(|l| (l.row, l)).collect();
    let limits: Vec<[f64; 2]> = model.joints.iter().map(|j| j.limits).collect();
    for (r, (_, cells)) in table.rows.iter().enumerate() {
        let mut out: Vec<String> = cells.iter().map(|c| quote(c, table.delimiter)).collect();
        let limit_row = at_limit.get(&r);
        if limit_row.is_some() && args.on_limit == OnLimit::Keep {
            // The nominal command as the file has it.
            let _ = writeln!(text, "{}", out.join(&d));
            continue;
        }
        for (j, &c) in meas.joint_columns.iter().enumerate() {
            let joint = &model.joints[j];
            // File unit to rad or mm, as the reader converts, and back.
            let from_file = match joint.kind {
                JointKind::Prismatic => args.csv.length_unit.to_mm(),
                JointKind::Revolute => match args.csv.joint_unit {
                    JointUnit::Rad => 1.0,
                    JointUnit::Deg => 1f64.to_radians(),
                },
            };
            let scale = match joint.kind {
                JointKind::Prismatic => 1.0 / args.csv.length_unit.to_mm(),
                JointKind::Revolute => match args.csv.joint_unit {
                    JointUnit::Rad => 1.0,
                    JointUnit::Deg => 1f64.to_degrees(),
                },
            };
            max_correction = max_correction.max((rows.q[r][j] - meas.q[r][j]).abs());
            let clamped = limit_row.and_then(|l| l.crossings.iter().find(|x| x.joint == j));
            out[c] = match clamped {
                Some(x) => number_cell(
                    limit_text(x.limit, scale, from_file, limits[j]),
                    &table,
                    decimal_comma,
                ),
                None => cell(rows.q[r][j] * scale, &table, decimal_comma),
            };
        }
        let _ = writeln!(text, "{}", out.join(&d));
    }
    write_all_atomic(&[(&args.out, &table.encode(&text))])?;
    if let (n, Some((line, res))) = rows.unconverged {
        warn(&format!(
            "{}: line {line}: compensation did not reach the tolerance (residual {res:.3e} mm, best iterate written; near a singularity?) ({})",
            meas.path,
            count(n, "such row", "such rows")
        ));
    }
    if !rows.limits.is_empty() {
        const SHOWN: usize = 3;
        let mut listed: Vec<String> = rows
            .limits
            .iter()
            .take(SHOWN)
            .map(|r| format!("line {}: {}", r.line, r.text(&model)))
            .collect();
        if rows.limits.len() > SHOWN {
            listed.push(format!("and {} more", rows.limits.len() - SHOWN));
        }
        let wrote = match args.on_limit {
            OnLimit::Clamp => {
                "wrote the compensated command with the crossing joints at their limits"
            }
            _ => "wrote the nominal command",
        };
        warn(&format!(
            "{}: the calibrated robot reaches the target of {} only with a joint outside its limits; {wrote} (--on-limit {}): {}",
            meas.path,
            count(rows.limits.len(), "row", "rows"),
            args.on_limit.name(),
            listed.join("; ")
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
            "limit_rows": rows.limits.len(),
            "limit_crossings": limit_crossings(&model, &rows.limits, args.on_limit),
            "out": args.out.display().to_string(),
        }));
    }
    let at_limit = if rows.limits.is_empty() {
        String::new()
    } else {
        format!(
            "; {} at a joint limit (--on-limit {})",
            count(rows.limits.len(), "row", "rows"),
            args.on_limit.name()
        )
    };
    outln!(
        "{} ({} target): max residual {:.3e} mm, max {}, {} damped; largest joint correction {:.3e} (rad or mm){at_limit}",
        count(rows.q.len(), "row", "rows"),
        if args.pose { "pose" } else { "position" },
        rows.max_residual,
        count(rows.max_iterations, "iteration", "iterations"),
        rows.damped,
        max_correction
    );
    outln!("wrote {}", args.out.display());
    Ok(())
}
