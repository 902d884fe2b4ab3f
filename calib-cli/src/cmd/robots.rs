//! `calib robots`: the predefined robots.

use serde_json::json;

use crate::error::Result;
use crate::output::{outln, print_json};
use crate::registry;

/// Arguments of `calib robots`.
#[derive(Clone, Debug, clap::Args)]
pub(crate) struct Args {
    /// Print one JSON object:
    /// `{"robots": [{"name", "dof", "parameters", "description", "source"}]}`.
    #[arg(long)]
    pub(crate) json: bool,
}

/// Runs `calib robots`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let rows: Vec<_> = registry::all()
        .iter()
        .map(|r| {
            // The run-time model's sizes, as every command sees them.
            let m = registry::model_of(r);
            (r.name, m.dof(), m.param_count(), r.description, r.source)
        })
        .collect();
    if args.json {
        let list: Vec<_> = rows
            .iter()
            .map(|(name, dof, p, d, s)| {
                json!({"name": name, "dof": dof, "parameters": p, "description": d, "source": s})
            })
            .collect();
        return print_json(&json!({ "robots": list }));
    }
    outln!(
        "{:<16} {:>3} {:>6}  description (source)",
        "name",
        "dof",
        "params"
    );
    for (name, dof, p, d, s) in rows {
        outln!("{name:<16} {dof:>3} {p:>6}  {d} ({s})");
    }
    Ok(())
}
