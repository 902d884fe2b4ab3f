//! `calib evaluate`: position errors of a model on measurements, before and after (per target
//! with several targets, and orientation errors for full-pose data).

use std::path::PathBuf;

use serde_json::{json, Value};

use crate::analysis::{
    evaluation_json, print_extra, print_table, register, register_tool_rotation, sample_stats,
};
use crate::data::{self, CsvOptions, Measurements, OrientationColumns};
use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::output::{count, outln, print_json, write_all_atomic};
use crate::registry;
use crate::report::{self, Accuracy, PoseErrors, Report};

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
    /// positions onto these measurements (for data taken from another tracker position); with
    /// --orientation, then also the tool rotation (a probe mounted again), as `identify`
    /// registers it.
    #[arg(long)]
    pub(crate) refit_base: bool,
    #[command(flatten)]
    pub(crate) csv: CsvOptions,
    #[command(flatten)]
    pub(crate) orientation: OrientationColumns,
    /// Also write an HTML report into this folder (`report.html`: summary, figures, parameter
    /// table, worst poses, warnings).
    #[arg(long, value_name = "DIR")]
    pub(crate) report: Option<PathBuf>,
    /// Print one JSON object (see the crate docs for the keys).
    #[arg(long)]
    pub(crate) json: bool,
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
                "{}: model is for another robot than {what} ({} vs {}, or other joint kinds or beta)",
                args.model.display(),
                count(model.dof(), "joint", "joints"),
                n.dof()
            )));
        }
        if n.base.is_none() {
            n.base = model.base;
        }
        if n.targets.is_empty() {
            n.targets = model.targets.clone();
        }
        return Ok(Some(n));
    }
    Ok(model.nominal.as_deref().cloned())
}

/// Runs `calib evaluate`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let mut model = RobotModel::load(&args.model)?;
    let nominal = nominal(args, &model)?;
    let spec = args.orientation.spec(None, 1.0);
    let meas: Measurements =
        data::read_weighted(&args.data, &model, &args.csv, None, spec.as_ref())?;
    if args.refit_base {
        model = register(&model, &meas)?;
    }
    let after_all = sample_stats(&model, &meas)?;
    let after = after_all.0;
    // Measurements in another frame than the robot's (the model has a base): the nominal model
    // is registered onto them by a rigid fit, so that 'before' is its accuracy, not the frame
    // offset.
    let registered = model.base.is_some();
    let before_model = match &nominal {
        Some(n) if registered => Some(register(n, &meas)?),
        Some(n) => Some(register_tool_rotation(n, &meas)?),
        None => None,
    };
    let before_all = match &before_model {
        Some(n) => Some(sample_stats(n, &meas)?),
        None => None,
    };
    let before = before_all.as_ref().map(|b| b.0);
    let page = match &args.report {
        Some(dir) => {
            let mut summary = vec![
                ("robot".to_owned(), model.robot.clone().unwrap_or_default()),
                ("model file".into(), args.model.display().to_string()),
                ("data".into(), meas.path.clone()),
                ("poses".into(), meas.len().to_string()),
            ];
            if args.refit_base {
                summary.push((
                    "base".into(),
                    "re-registered onto these measurements (--refit-base)".into(),
                ));
            }
            if registered && before.is_some() {
                summary.push((
                    "before".into(),
                    "nominal model registered onto the measurements by a rigid fit".into(),
                ));
            }
            let page = report::render(&Report {
                command: "evaluate",
                summary,
                accuracy: vec![Accuracy {
                    set: "measurements".into(),
                    before,
                    after,
                }],
                poses: PoseErrors::new(
                    "measurements",
                    meas.lines.clone(),
                    before_model.as_ref(),
                    &model,
                    &meas.q,
                    &meas.p,
                )?,
                model: &model,
                warnings: crate::output::warnings(),
            })?;
            Some((report::page_path(dir)?, page))
        }
        None => None,
    };
    if let Some((path, page)) = &page {
        write_all_atomic(&[(path.as_path(), page.as_bytes())])?;
    }
    if args.json {
        let mut v = evaluation_json(&after_all, before_all.as_ref(), Some(registered));
        v["report"] = page
            .as_ref()
            .map_or(Value::Null, |(p, _)| json!(p.display().to_string()));
        return print_json(&v);
    }
    outln!("{} poses from {}", meas.len(), meas.path);
    if registered && before.is_some() {
        outln!("before: nominal model registered onto the measurements by a rigid fit");
    }
    print_table(before, after)?;
    print_extra(before_all.as_ref(), &after_all)?;
    if let Some((p, _)) = &page {
        outln!("wrote {}", p.display());
    }
    Ok(())
}
