//! # `calib`: the command line of the calib workspace
//!
//! See `calib-cli/README.md` for the commands, the file formats and a worked example.
//!
//! ## JSON output
//!
//! Every command that prints results accepts `--json`; it then prints exactly one JSON object
//! on stdout (warnings still go to stderr). Lengths are in mm, angles as the key says.
//!
//! | command | keys |
//! |---|---|
//! | `robots` | `robots`: list of `{name, dof, parameters, description}` |
//! | `fk` | `position_mm` `[x, y, z]`; `rotation` 3x3 row-major; `rpy_deg` `[roll, pitch, yaw]` (`Rz Ry Rx`); `q` (rad, mm for prismatic joints) |
//! | `evaluate` | `n`, `rms_mm`, `mean_mm`, `max_mm` (Euclidean error), `axes.{x,y,z}.{mean_abs_mm,max_abs_mm}`; `before`: same keys for the nominal model, or `null` |
//! | `export` | `written`: list of the paths written |
//! | `redundancy` | `parameters` (count), `rank`, `identifiable`, `redundant` (names), `reasons`, `condition_number`, `singular_values` |
//! | `simulate` | `poses`, `noise_mm`, `seed`, `out`, `truth` |
//! | `identify` | `method`, `parameters`, `estimated`, `iterations`, `initial_rms_mm`, `train_rms_mm`, `lambda`, `rank`, `train_poses`, `stalled`, `redundant`, `undetermined` (lists of names), `out`, `validation` (the `evaluate` keys on held-out poses, or `null`) |
//! | `compensate` | `rows`, `max_residual_mm`, `max_iterations`, `damped_rows`, `unconverged_rows`, `max_correction`, `limit_rows`, `limit_crossings`: `[{line, joint, needed, limit, unit, action, residual_mm, residual_rad}]`, `out` |
//! | `demo` | `runs`: `[{method, parameters, noise_mm, status, before: {mean_mm, max_mm, rms_mm}, after: {...} or null}]`, `figures` |
//!
//! ## Exit codes
//!
//! `0` success, `1` an error (one line on stderr: `error: FILE: line L, column C (...): what`),
//! `2` a usage error (from the argument parser). A closed standard output (`calib ... | head`)
//! ends the command quietly with `0`.

mod analysis;
mod cmd;
mod data;
mod dispatch;
mod error;
mod hints;
mod model;
mod output;
mod plot;
mod registry;
mod report;
mod source;
mod urdf_out;
mod xml;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Robot kinematic calibration: MDH + beta models, identification, redundancy, compensation.
#[derive(Debug, Parser)]
#[command(name = "calib", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// List the predefined robots.
    Robots(cmd::robots::Args),
    /// Tool pose at given joint values.
    Fk(cmd::fk::Args),
    /// Inverse kinematics: joint values that reach a tool position or pose, from a start.
    Ik(cmd::ik::Args),
    /// The paper's ZU18 experiment: Table 3 for LS and ridge, all/reduced, with and without noise,
    /// and SVG figures of the validation errors.
    Demo(cmd::demo::Args),
    /// Corrected joint commands: the calibrated robot reaches what the nominal model promised.
    Compensate(cmd::compensate::Args),
    /// Position errors of a calibrated model on measurements (and of the nominal model).
    Evaluate(cmd::evaluate::Args),
    /// Write a model as an MDH file (TOML/JSON) or as a URDF.
    Export(cmd::export::Args),
    /// Identify a calibrated model from measurements.
    Identify(cmd::identify::Args),
    /// Measurement planning: which poses to measure (D-optimal), and how many.
    Plan(cmd::plan::Args),
    /// Redundancy analysis: identifiable and redundant parameters, with reasons.
    Redundancy(cmd::redundancy::Args),
    /// Synthetic measurements of a robot with preset errors (and its true model).
    Simulate(cmd::simulate::Args),
}

fn run(cli: Cli) -> error::Result<()> {
    match cli.command {
        Command::Robots(a) => cmd::robots::run(&a),
        Command::Fk(a) => cmd::fk::run(&a),
        Command::Ik(a) => cmd::ik::run(&a),
        Command::Compensate(a) => cmd::compensate::run(&a),
        Command::Demo(a) => cmd::demo::run(&a),
        Command::Evaluate(a) => cmd::evaluate::run(&a),
        Command::Export(a) => cmd::export::run(&a),
        Command::Identify(a) => cmd::identify::run(&a),
        Command::Plan(a) => cmd::plan::run(&a),
        Command::Redundancy(a) => cmd::redundancy::run(&a),
        Command::Simulate(a) => cmd::simulate::run(&a),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of standard output has gone (`calib ... | head`): nothing to report.
        Err(e) if e.is_closed_stdout() => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_valid() {
        Cli::command().debug_assert();
    }
}
