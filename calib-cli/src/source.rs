//! Where the robot comes from: `--robot NAME`, `--mdh FILE`, `--model FILE`, with overrides.

use std::path::PathBuf;

use calib::urdf::{UrdfChain, UrdfOptions};
use calib::{BetaPlacement, Pose6};
use nalgebra::{Rotation3, Vector3};

use crate::error::{CliError, Result};
use crate::model::RobotModel;
use crate::registry;

/// The robot a command works on (exactly one source).
#[derive(Clone, Debug, clap::Args)]
#[group(skip)]
#[command(group(clap::ArgGroup::new("source").required(true).multiple(false).args(["robot", "mdh", "model", "urdf"])))]
pub(crate) struct RobotSource {
    /// A predefined robot (see `calib robots`).
    #[arg(long, value_name = "NAME")]
    pub(crate) robot: Option<String>,
    /// An MDH model file (TOML, or JSON if it ends in .json).
    #[arg(long, value_name = "FILE")]
    pub(crate) mdh: Option<PathBuf>,
    /// A calibrated model file written by `calib identify` (same format as --mdh).
    #[arg(long, value_name = "FILE")]
    pub(crate) model: Option<PathBuf>,
    /// A URDF: the serial chain from --base-link to --tip-link, converted to MDH + beta
    /// (Hayati placement unless --beta says otherwise), base and tool.
    #[arg(long, value_name = "FILE")]
    pub(crate) urdf: Option<PathBuf>,
    /// URDF: link the chain starts from (default: the root link).
    #[arg(long, value_name = "LINK", requires = "urdf")]
    pub(crate) base_link: Option<String>,
    /// URDF: link the chain ends at (default: the leaf of the longest movable chain).
    #[arg(long, value_name = "LINK", requires = "urdf")]
    pub(crate) tip_link: Option<String>,
}

/// Changes to the nominal model given on the command line.
#[derive(Clone, Debug, Default, clap::Args)]
pub(crate) struct Overrides {
    /// Beta placement to use instead of the model's: `paper` (eq. 1) or `hayati`.
    #[arg(long, value_enum, value_name = "PLACEMENT")]
    pub(crate) beta: Option<Placement>,
    /// Tool point `X,Y,Z` (mm) in the frame of the model's tool (the URDF tip link, or the
    /// flange frame the model's tool transform ends in): appended to the tool transform.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "X,Y,Z",
        allow_hyphen_values = true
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
        } else if let Some(path) = &self.urdf {
            let opts = UrdfOptions {
                base_link: self.base_link.clone(),
                tip_link: self.tip_link.clone(),
                ..UrdfOptions::default()
            };
            let c = UrdfChain::from_file(path, &opts).map_err(|e| CliError::new(e.to_string()))?;
            Ok(RobotModel {
                robot: Some(c.robot_name.clone()),
                joint_names: c.joint_names.iter().cloned().map(Some).collect(),
                link_names: vec![None; c.joints.len()],
                base_link: Some(c.base_link.clone()),
                tool_link: Some(c.tip_link.clone()),
                joints: c.joints,
                tool: c.tool,
                base: c.base,
                beta_placement: c.beta_placement,
                identification: None,
                nominal: None,
            })
        } else {
            Err(CliError::new(
                "no robot given: use --robot NAME, --mdh FILE, --model FILE or --urdf FILE",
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
            let r = Rotation3::from_euler_angles(m.tool.rpy[0], m.tool.rpy[1], m.tool.rpy[2]);
            let d = r * Vector3::new(x, y, z);
            m.tool = Pose6 {
                xyz: [
                    m.tool.xyz[0] + d.x,
                    m.tool.xyz[1] + d.y,
                    m.tool.xyz[2] + d.z,
                ],
                rpy: m.tool.rpy,
            };
        }
        Ok(())
    }
}
