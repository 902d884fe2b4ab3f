//! `calib redundancy`: which parameters the position measurements can identify.

use calib::redundancy::RedundancyOptions;
use serde_json::json;

use crate::analysis::redundancy_report;
use crate::error::Result;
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

/// Runs `calib redundancy`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let mut model = args.source.load()?;
    args.overrides.apply(&mut model)?;
    let opts = RedundancyOptions {
        configurations: args.configurations,
        seed: args.seed,
        ..RedundancyOptions::default()
    };
    let r = redundancy_report(&model, &opts)?;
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
