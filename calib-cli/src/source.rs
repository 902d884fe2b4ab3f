//! Where the robot comes from: `--robot NAME`, `--mdh FILE`, `--model FILE`, with overrides.

use std::path::PathBuf;

use calib::{BetaPlacement, Pose6};

use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::registry;

/// The robot a command works on (exactly one source).
#[derive(Clone, Debug, clap::Args)]
#[group(id = "source", required = true, multiple = false)]
pub(crate) struct RobotSource {
    /// A predefined robot (see `calib robots`).
    #[arg(long, value_name = "NAME", group = "source")]
    pub(crate) robot: Option<String>,
    /// An MDH model file (TOML, or JSON if it ends in .json).
    #[arg(long, value_name = "FILE", group = "source")]
    pub(crate) mdh: Option<PathBuf>,
    /// A calibrated model file written by `calib identify` (same format as --mdh).
    #[arg(long, value_name = "FILE", group = "source")]
    pub(crate) model: Option<PathBuf>,
}

/// Changes to the nominal model given on the command line.
#[derive(Clone, Debug, Default, clap::Args)]
pub(crate) struct Overrides {
    /// Beta placement to use instead of the model's: `paper` (eq. 1) or `hayati`.
    #[arg(long, value_enum, value_name = "PLACEMENT")]
    pub(crate) beta: Option<Placement>,
    /// Tool point translation `X,Y,Z` (mm) instead of the model's (rotation kept).
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "X,Y,Z",
        allow_negative_numbers = true
    )]
    pub(crate) tool: Option<Vec<f64>>,
}

/// `--beta` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Placement {
    /// The paper's eq. (1): Ry(beta_i) after Tz(d_i).
    Paper,
    /// Hayati: Ry(beta_i) between Tx(a_(i-1)) and Rz(theta_i).
    Hayati,
}

impl RobotSource {
    /// Loads the robot.
    pub(crate) fn load(&self) -> Result<RobotModel> {
        if let Some(name) = &self.robot {
            registry::find(name)
        } else if let Some(path) = self.mdh.as_ref().or(self.model.as_ref()) {
            RobotModel::load(path)
        } else {
            Err(CliError::new(
                "no robot given: use --robot NAME, --mdh FILE or --model FILE",
            ))
        }
    }
}

impl Overrides {
    /// Applies the overrides to `m`.
    pub(crate) fn apply(&self, m: &mut RobotModel) -> Result<()> {
        if let Some(p) = self.beta {
            m.beta_placement = match p {
                Placement::Paper => BetaPlacement::Paper,
                Placement::Hayati => BetaPlacement::Hayati,
            };
        }
        if let Some(t) = &self.tool {
            let [x, y, z] = t[..] else {
                return Err(CliError::new(format!(
                    "--tool: expected 3 values X,Y,Z (mm), got {}",
                    t.len()
                )));
            };
            if ![x, y, z].iter().all(|v| v.is_finite()) {
                return Err(CliError::new("--tool: values must be finite numbers"));
            }
            m.tool = Pose6 {
                xyz: [x, y, z],
                rpy: m.tool.rpy,
            };
        }
        Ok(())
    }
}
