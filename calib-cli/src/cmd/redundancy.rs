//! `calib redundancy`: which parameters the position measurements can identify.

use calib::redundancy::{analyze, RedundancyOptions};
use calib::JointKind;
use serde_json::json;

use crate::dispatch::with_robot;
use crate::error::Result;
use crate::model::{RedundancySection, RobotModel};
use crate::output::{outln, print_json};
use crate::source::{Overrides, RobotSource};

/// Arguments of `calib redundancy`.
#[derive(Clone, Debug, clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    pub(crate) source: RobotSource,
    #[command(flatten)]
    pub(crate) overrides: Overrides,
    /// Configurations sampled inside the joint limits for the numerical check.
    #[arg(long, default_value_t = RedundancyOptions::default().configurations)]
    pub(crate) configurations: usize,
    /// Seed of the configuration sampler.
    #[arg(long, default_value_t = RedundancyOptions::default().seed)]
    pub(crate) seed: u64,
    /// Print one JSON object: `parameters` (count), `rank`, `identifiable` and `redundant`
    /// (names), `reasons` ({name: reason}), `condition_number`, `singular_values`.
    #[arg(long)]
    pub(crate) json: bool,
}

/// The redundancy analysis of a model, without its const sizes.
#[derive(Clone, Debug)]
pub(crate) struct Report {
    /// The numbers for files and JSON.
    pub(crate) section: RedundancySection,
    /// `(name, reason)` of each redundant parameter.
    pub(crate) reasons: Vec<(String, String)>,
    /// Condition number of the kept set.
    pub(crate) condition_number: f64,
    /// Singular values of the unit-scaled Jacobian, descending.
    pub(crate) singular_values: Vec<f64>,
    /// The library's table.
    pub(crate) text: String,
}

fn analyze_n<const N: usize, const P: usize>(
    model: &RobotModel,
    opts: &RedundancyOptions,
) -> Result<Report> {
    let mut fixed = model.fixed::<N>()?;
    // A continuous revolute joint (no finite limits, as URDF `continuous` joints have) is
    // sampled over one turn, which holds every configuration it can take.
    for j in &mut fixed.joints {
        let [lo, hi] = j.limits;
        if j.kind == JointKind::Revolute && !(hi - lo).is_finite() {
            j.limits = [-core::f64::consts::PI, core::f64::consts::PI];
        }
    }
    let r = analyze::<N, P>(&fixed, opts)?;
    let names = |keep: bool| -> Vec<String> {
        r.names()
            .iter()
            .zip(&r.kept)
            .filter(|(_, k)| **k == keep)
            .map(|(id, _)| id.to_string())
            .collect()
    };
    Ok(Report {
        section: RedundancySection {
            parameters: r.param_count,
            rank: r.rank,
            identifiable: names(true),
            redundant: names(false),
        },
        reasons: r
            .redundant_params()
            .map(|(id, d)| (id.to_string(), d.reason.to_string()))
            .collect(),
        condition_number: r.condition_number,
        singular_values: r.singular_values[..r.param_count].to_vec(),
        text: r.to_string(),
    })
}

/// The redundancy analysis of a run-time model.
pub(crate) fn report(model: &RobotModel, opts: &RedundancyOptions) -> Result<Report> {
    with_robot!(model, analyze_n(model, opts))
}

/// Runs `calib redundancy`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let mut model = args.source.load()?;
    args.overrides.apply(&mut model)?;
    let opts = RedundancyOptions {
        configurations: args.configurations,
        seed: args.seed,
        ..RedundancyOptions::default()
    };
    let r = report(&model, &opts)?;
    if args.json {
        let reasons: serde_json::Map<String, serde_json::Value> = r
            .reasons
            .iter()
            .map(|(n, why)| (n.clone(), json!(why)))
            .collect();
        return print_json(&json!({
            "parameters": r.section.parameters,
            "rank": r.section.rank,
            "identifiable": r.section.identifiable,
            "redundant": r.section.redundant,
            "reasons": reasons,
            "condition_number": r.condition_number,
            "singular_values": r.singular_values,
        }));
    }
    outln!("{}", r.text);
    Ok(())
}
