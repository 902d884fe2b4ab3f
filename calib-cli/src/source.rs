//! Where the robot comes from: `--robot NAME`, `--mdh FILE`, `--model FILE`, `--urdf FILE`, with
//! overrides; and the other options several commands share (`--base`, the preset error sizes).

use std::path::PathBuf;

use calib::sim::ErrorSizes;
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
    /// `identify` takes it once per `--position` target: the k-th is the nominal point of the
    /// k-th target, the first becomes the tool point.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "X,Y,Z",
        allow_hyphen_values = true
    )]
    pub(crate) tool: Option<Vec<f64>>,
    /// Joint compliance terms to add: `all` (every revolute joint) or joint numbers `2,3`
    /// (1-based). Each joint `j` turns by `c_j tau_j` under its gravity torque `tau_j`; the
    /// torques need the link masses (URDF `<inertial>`, or `mass`/`com` keys of a model file).
    #[arg(long, value_name = "all|J1,J2,...")]
    pub(crate) compliance: Option<String>,
    /// Payload `KG[@X,Y,Z]`: mass (kg) and centre of mass (mm, tool frame; default the tool
    /// point). Default: the model file's [payload], else none.
    #[arg(long, value_name = "KG[@X,Y,Z]", allow_hyphen_values = true)]
    pub(crate) payload: Option<String>,
    /// Gravity direction `X,Y,Z` in the robot base frame (scaled to 9.80665 m/s^2). Default:
    /// the model file's, else `0,0,-1` (standing upright).
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "X,Y,Z",
        allow_hyphen_values = true
    )]
    pub(crate) gravity: Option<Vec<f64>>,
}

/// Parses `--compliance`: `all` or 1-based joint numbers, for a robot of `dof` joints.
pub(crate) fn parse_joint_list(text: &str, dof: usize, option: &str) -> Result<Vec<usize>> {
    if text.trim() == "all" {
        return Ok((1..=dof).collect());
    }
    let mut out = Vec::new();
    for part in text.split(',') {
        let part = part.trim();
        let j = part
            .strip_prefix(['J', 'j'])
            .unwrap_or(part)
            .parse::<usize>()
            .ok()
            .filter(|j| (1..=dof).contains(j))
            .ok_or_else(|| {
                CliError::new(format!(
                    "{option}: `{part}` is not a joint number (1 to {dof}) nor `all`"
                ))
            })?;
        if out.contains(&j) {
            return Err(CliError::new(format!(
                "{option}: joint {j} is listed twice"
            )));
        }
        out.push(j);
    }
    out.sort_unstable();
    Ok(out)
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
            let mut m = crate::urdf_out::model_of_chain(&c);
            m.mass_source = Some(format!(
                "{} has no <inertial> mass for link `{{link}}`",
                path.display()
            ));
            Ok(m)
        } else {
            Err(CliError::new(
                "no robot given: use --robot NAME, --mdh FILE, --model FILE or --urdf FILE",
            ))
        }
    }
}

impl Overrides {
    /// The number of `--tool` points given (0 without the option; 1 for a value count that is
    /// not a multiple of 3, which [`apply`](Self::apply) refuses).
    pub(crate) fn tool_count(&self) -> usize {
        self.tool
            .as_ref()
            .map_or(0, |t| if t.len() % 3 == 0 { t.len() / 3 } else { 1 })
    }

    /// Applies the overrides to `m`, with one `--tool` at most.
    pub(crate) fn apply(&self, m: &mut RobotModel) -> Result<()> {
        if self.tool_count() > 1 {
            return Err(CliError::new(format!(
                "--tool: given {} times; several target points are for `identify` (one --tool per --position target)",
                self.tool_count()
            )));
        }
        self.apply_targets(m)
    }

    /// Applies the overrides to `m`; with several `--tool` points, the first is appended to the
    /// tool transform and `m.targets` gets every point relative to it, in the tool frame
    /// (`tool_k - tool_1`: the appended tool frame has the model's tool rotation).
    pub(crate) fn apply_targets(&self, m: &mut RobotModel) -> Result<()> {
        if let Some(t) = self
            .tool
            .as_ref()
            .filter(|t| t.len() > 3 && t.len() % 3 == 0)
        {
            if !t.iter().all(|v| v.is_finite()) {
                return Err(CliError::new("--tool: values must be finite numbers"));
            }
            let points: Vec<[f64; 3]> = t.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
            for (k, a) in points.iter().enumerate() {
                if let Some(j) = points[..k].iter().position(|b| b == a) {
                    return Err(CliError::new(format!(
                        "--tool: targets {} and {} are the same point {},{},{}",
                        j + 1,
                        k + 1,
                        a[0],
                        a[1],
                        a[2]
                    )));
                }
            }
            let first = points[0];
            let mut single = self.clone();
            single.tool = Some(first.to_vec());
            single.apply_targets(m)?;
            m.targets = points
                .iter()
                .map(|p| [p[0] - first[0], p[1] - first[1], p[2] - first[2]])
                .collect();
            return Ok(());
        }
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
        if let Some(p) = &self.payload {
            let p = parse_payload(p)?;
            m.payload = Some(calib::MassPoint::new(p.mass, m.tool.apply(p.com)));
        }
        if let Some(g) = &self.gravity {
            let [x, y, z] = g[..] else {
                return Err(CliError::new(format!(
                    "--gravity: expected 3 values X,Y,Z, got {}",
                    g.len()
                )));
            };
            let n = (x * x + y * y + z * z).sqrt();
            if !(n.is_finite() && n > 0.0) {
                return Err(CliError::new(
                    "--gravity: expected a finite, non-zero direction X,Y,Z",
                ));
            }
            let s = calib::STANDARD_GRAVITY / n;
            m.gravity = [x * s, y * s, z * s];
        }
        if let Some(text) = &self.compliance {
            let all = text.trim() == "all";
            for j in parse_joint_list(text, m.dof(), "--compliance")? {
                let joint = &mut m.joints[j - 1];
                if joint.kind == calib::JointKind::Prismatic {
                    if all {
                        continue;
                    }
                    return Err(CliError::new(format!(
                        "--compliance: joint {j} is prismatic; compliance is for revolute joints"
                    )));
                }
                joint.compliance.get_or_insert(0.0);
            }
            check_masses(m, "--compliance")?;
        }
        Ok(())
    }
}

/// Parses `--payload KG[@X,Y,Z]`.
fn parse_payload(text: &str) -> Result<calib::MassPoint> {
    let bad = || {
        CliError::new(format!(
            "--payload: expected KG or KG@X,Y,Z (kg; centre of mass in mm in the tool frame), got `{text}`"
        ))
    };
    let (kg, com) = match text.split_once('@') {
        Some((kg, com)) => (kg, Some(com)),
        None => (text, None),
    };
    let mass: f64 = kg.trim().parse().map_err(|_| bad())?;
    if !(mass.is_finite() && mass >= 0.0) {
        return Err(bad());
    }
    let mut c = [0.0; 3];
    if let Some(com) = com {
        let v: Vec<f64> = com
            .split(',')
            .map(|t| t.trim().parse::<f64>())
            .collect::<core::result::Result<_, _>>()
            .map_err(|_| bad())?;
        if v.len() != 3 || !v.iter().all(|x| x.is_finite()) {
            return Err(bad());
        }
        c.copy_from_slice(&v);
    }
    Ok(calib::MassPoint::new(mass, c))
}

/// Every link from the first compliant joint on must have a mass: an error naming the first
/// link without one, and where its mass was looked for.
pub(crate) fn check_masses(m: &RobotModel, option: &str) -> Result<()> {
    let Some(first) = m.joints.iter().position(|j| j.compliance.is_some()) else {
        return Ok(());
    };
    let Some(i) = (first..m.dof()).find(|&i| m.joints[i].mass.is_none()) else {
        return Ok(());
    };
    let link = m
        .mass_links
        .get(i)
        .map(|l| format!("`{l}`"))
        .unwrap_or_else(|| format!("{}", i + 1));
    let why = match &m.mass_source {
        Some(s) => s.replace("{link}", &link),
        None => format!(
            "the predefined robot `{}` has no link masses (its description has no inertials)",
            m.robot.as_deref().unwrap_or("?")
        ),
    };
    Err(CliError::new(format!(
        "{option}: joint {} needs the mass of link {} (joint {}) for its gravity torque, but {why}; give masses as `mass` (kg) and `com` (mm, link frame) keys of the [[joint]] rows of an --mdh model file",
        first + 1,
        link,
        i + 1
    )))
}

/// `--base` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum BaseArg {
    /// Register the measurement frame (rigid fit of the nominal model), then identify the six
    /// base parameters with the rest.
    Identify,
    /// Measurements are in the robot's base frame (or the model's own base, kept as a parameter
    /// if it has one).
    None,
}

/// The preset error sizes of `--length-error MM` and `--angle-error DEG`, checked: from 0 to
/// 1e6 mm (a kilometre) and to 180 deg, so that every perturbed parameter stays finite.
pub(crate) fn error_sizes(length_mm: f64, angle_deg: f64) -> Result<ErrorSizes> {
    for (v, name, max, unit) in [
        (length_mm, "--length-error", 1e6, "mm"),
        (angle_deg, "--angle-error", 180.0, "deg"),
    ] {
        if !(0.0..=max).contains(&v) {
            return Err(CliError::new(format!(
                "{name}: must be from 0 to {max} {unit}, got {v}"
            )));
        }
    }
    Ok(ErrorSizes {
        length: length_mm,
        angle: angle_deg.to_radians(),
        ..ErrorSizes::default()
    })
}
