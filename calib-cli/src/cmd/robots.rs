//! `calib robots`: the predefined robots.

use serde_json::json;

use crate::error::Result;
use crate::output::print_json;
use crate::registry::ROBOTS;

/// Arguments of `calib robots`.
#[derive(Clone, Debug, clap::Args)]
pub(crate) struct Args {
    /// Print one JSON object: `{"robots": [{"name", "dof", "parameters", "description"}]}`.
    #[arg(long)]
    pub(crate) json: bool,
}

/// Runs `calib robots`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let rows: Vec<_> = ROBOTS
        .iter()
        .map(|r| {
            let m = (r.build)();
            (r.name, m.dof(), m.param_count(), r.description)
        })
        .collect();
    if args.json {
        let list: Vec<_> = rows
            .iter()
            .map(|(name, dof, p, d)| json!({"name": name, "dof": dof, "parameters": p, "description": d}))
            .collect();
        return print_json(&json!({ "robots": list }));
    }
    println!("{:<20} {:>3} {:>6}  description", "name", "dof", "params");
    for (name, dof, p, d) in rows {
        println!("{name:<20} {dof:>3} {p:>6}  {d}");
    }
    Ok(())
}
