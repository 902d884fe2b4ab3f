//! The robot as the command line knows it at run time, and the MDH model file (TOML or JSON).
//!
//! The library's models have their sizes in the type (`MdhModel<N>`, `MdhChain<N, P>`); here the
//! joint count is only known once a file is read, so [`RobotModel`] keeps the rows in a `Vec` and
//! [`RobotModel::fixed`] turns it into the library's `MdhModel<N>` at the dispatch point
//! (`crate::dispatch`).

use std::collections::BTreeMap;
use std::path::Path;

use calib::{BetaPlacement, JointKind, Kinematics, MassPoint, MdhChain, MdhJoint, MdhModel, Pose6};
use serde::{Deserialize, Serialize};

use crate::error::{CliError, Result};
use crate::output::count;

/// A robot known at run time: MDH rows, tool, optional base, names, and what identification
/// wrote about it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct RobotModel {
    /// Registry name or free text (`robot` key of the model file).
    pub(crate) robot: Option<String>,
    /// MDH rows, joint 1 first (mm, rad).
    pub(crate) joints: Vec<MdhJoint>,
    /// Joint names (URDF names when known), one per joint.
    pub(crate) joint_names: Vec<Option<String>>,
    /// Child link names (URDF names when known), one per joint.
    pub(crate) link_names: Vec<Option<String>>,
    /// Name of the base link (URDF), if known.
    pub(crate) base_link: Option<String>,
    /// Name of the tool link (URDF), if known.
    pub(crate) tool_link: Option<String>,
    /// Flange to tool point.
    pub(crate) tool: Pose6,
    /// The measured points of a multi-target set-up, in the tool frame (mm), target 1 first
    /// (the tool point itself, zero); empty when the tool point is the only one (`targets` key
    /// of the model file, set by a repeated `--tool`).
    pub(crate) targets: Vec<[f64; 3]>,
    /// Measurement frame to robot base.
    pub(crate) base: Option<Pose6>,
    /// Where beta enters the link transform.
    pub(crate) beta_placement: BetaPlacement,
    /// Payload for the compliance model: kg, centre of mass in mm in the FLANGE frame (as in
    /// [`calib::MdhModel::payload`]). Files and `--payload` give it in the tool frame; it is
    /// converted with the model's own tool when read and written, so that a changed tool does
    /// not move the mass.
    pub(crate) payload: Option<MassPoint>,
    /// Gravity in the robot base frame (m/s^2), for the compliance model.
    pub(crate) gravity: [f64; 3],
    /// Why a link has no mass, for error messages: a sentence with `{link}` where the link's
    /// name goes (`mass_links`).
    pub(crate) mass_source: Option<String>,
    /// The name of each joint's link in the mass source (URDF link names), or empty.
    pub(crate) mass_links: Vec<String>,
    /// Sections written by `calib identify` (kept verbatim on read-back).
    pub(crate) identification: Option<IdentificationSection>,
    /// The nominal model the calibration started from (written by `calib identify`).
    pub(crate) nominal: Option<Box<RobotModel>>,
}

impl RobotModel {
    /// A run-time model from a library model.
    pub(crate) fn from_fixed<const N: usize>(robot: Option<&str>, m: &MdhModel<N>) -> Self {
        RobotModel {
            robot: robot.map(str::to_owned),
            joints: m.joints.to_vec(),
            joint_names: vec![None; N],
            link_names: vec![None; N],
            base_link: None,
            tool_link: None,
            tool: m.tool,
            targets: Vec::new(),
            base: m.base,
            beta_placement: m.beta_placement,
            payload: m.payload,
            gravity: m.gravity,
            mass_source: None,
            mass_links: Vec::new(),
            identification: None,
            nominal: None,
        }
    }

    /// Number of joints.
    pub(crate) fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Length of the parameter vector: `4 N + betas + 6 (+ 6 with a base) + compliance terms`.
    pub(crate) fn param_count(&self) -> usize {
        self.joints.iter().map(MdhJoint::param_count).sum::<usize>()
            + 6
            + if self.base.is_some() { 6 } else { 0 }
            + self.compliant_joints().len()
    }

    /// The 1-based numbers of the joints with a compliance term.
    pub(crate) fn compliant_joints(&self) -> Vec<usize> {
        (0..self.joints.len())
            .filter(|&i| self.joints[i].compliance.is_some())
            .map(|i| i + 1)
            .collect()
    }

    /// The library model with `N` joints; fails if this model has another joint count.
    pub(crate) fn fixed<const N: usize>(&self) -> Result<MdhModel<N>> {
        let joints: [MdhJoint; N] = self.joints.as_slice().try_into().map_err(|_| {
            CliError::new(format!(
                "internal: model has {} joints, dispatch asked for {N}",
                self.joints.len()
            ))
        })?;
        Ok(MdhModel {
            joints,
            tool: self.tool,
            base: self.base,
            beta_placement: self.beta_placement,
            payload: self.payload,
            gravity: self.gravity,
        })
    }

    /// The chain of this model: [`fixed`](Self::fixed) through [`chain_of`](Self::chain_of).
    pub(crate) fn chain<const N: usize, const P: usize>(&self) -> Result<MdhChain<N, P>> {
        self.chain_of(self.fixed::<N>()?)
    }

    /// The chain of `model` (this model's own, perhaps with other joint limits). With
    /// compliance terms and a [nominal] section, it is the nominal chain set to `model`'s
    /// parameters: its gravity torques then use the nominal geometry, as in identification
    /// (those of the calibrated geometry differ at second order, below a micrometre).
    pub(crate) fn chain_of<const N: usize, const P: usize>(
        &self,
        model: MdhModel<N>,
    ) -> Result<MdhChain<N, P>> {
        let own = MdhChain::<N, P>::new(model)?;
        let nominal = self
            .nominal
            .as_deref()
            .filter(|n| model.has_compliance() && n.same_structure(self));
        let Some(nominal) = nominal else {
            return Ok(own);
        };
        let mut start = nominal.fixed::<N>()?;
        for (n, j) in start.joints.iter_mut().zip(&model.joints) {
            n.limits = j.limits;
        }
        let mut chain = MdhChain::<N, P>::new(start)?;
        chain.set_params(&own.params())?;
        Ok(chain)
    }

    /// An error naming the first joint whose limits are not a finite range: random
    /// configurations are drawn inside the limits (`needs` ends the message: who needs one).
    pub(crate) fn check_finite_limits(&self, needs: &str) -> Result<()> {
        match self
            .joints
            .iter()
            .position(|j| !(j.limits[1] - j.limits[0]).is_finite())
        {
            Some(i) => Err(CliError::new(format!(
                "joint {}: limits {:?} are not a finite range: {needs}",
                i + 1,
                self.joints[i].limits
            ))),
            None => Ok(()),
        }
    }

    /// A display name for joint `i` (0-based): its name or `joint{i+1}`.
    /// Joint values given on the command line with `option` (joint 1 first): one per joint,
    /// finite, revolute ones converted from degrees when `deg`; in rad (mm if prismatic).
    pub(crate) fn joint_values(&self, values: &[f64], deg: bool, option: &str) -> Result<Vec<f64>> {
        if values.len() != self.dof() {
            return Err(CliError::new(format!(
                "{option}: {} given, the robot has {}",
                count(values.len(), "value", "values"),
                count(self.dof(), "joint", "joints")
            )));
        }
        let mut q = values.to_vec();
        for (i, (v, j)) in q.iter_mut().zip(&self.joints).enumerate() {
            if !v.is_finite() {
                return Err(CliError::new(format!(
                    "{option}: value {} is not finite",
                    i + 1
                )));
            }
            if deg && j.kind == JointKind::Revolute {
                *v = v.to_radians();
            }
        }
        Ok(q)
    }

    pub(crate) fn joint_label(&self, i: usize) -> String {
        self.joint_names
            .get(i)
            .cloned()
            .flatten()
            .unwrap_or_else(|| format!("joint{}", i + 1))
    }

    /// Whether two models describe the same robot structure (joint count and kinds, which
    /// joints have beta, base on or off), so that one may stand for the other's calibration.
    pub(crate) fn same_structure(&self, other: &RobotModel) -> bool {
        self.joints.len() == other.joints.len()
            && self.joints.iter().zip(&other.joints).all(|(a, b)| {
                a.kind == b.kind
                    && a.beta.is_some() == b.beta.is_some()
                    && a.compliance.is_some() == b.compliance.is_some()
            })
    }

    /// Reads a model file (`.json`: JSON, anything else: TOML) and validates every entry.
    pub(crate) fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| CliError::new(format!("{}: cannot read: {e}", path.display())))?;
        let file: ModelFile = if is_json(path) {
            serde_json::from_str(&text).map_err(|e| {
                CliError::new(format!(
                    "{}:{}:{}: {}",
                    path.display(),
                    e.line(),
                    e.column(),
                    strip_position(&e.to_string())
                ))
            })?
        } else {
            toml::from_str(&text).map_err(|e| {
                let (line, col) = e.span().map(|s| line_col(&text, s.start)).unwrap_or((0, 0));
                CliError::new(format!(
                    "{}:{line}:{col}: {}",
                    path.display(),
                    e.message().trim().replace('\n', " ")
                ))
            })?
        };
        file.into_model()
            .map_err(|e| CliError::new(format!("{}: {e}", path.display())))
    }

    /// The text of this model's file: TOML, or JSON when `path` ends in `.json`.
    pub(crate) fn encode(&self, path: &Path) -> Result<String> {
        let file = ModelFile::from_model(self);
        let text = if is_json(path) {
            let mut s = serde_json::to_string_pretty(&file)
                .map_err(|e| CliError::new(format!("{}: cannot encode: {e}", path.display())))?;
            s.push('\n');
            s
        } else {
            let body = toml::to_string(&file)
                .map_err(|e| CliError::new(format!("{}: cannot encode: {e}", path.display())))?;
            format!("{TOML_HEADER}{}", tidy_toml(&body))
        };
        Ok(text)
    }
}

/// Longest line that [`tidy_toml`] leaves an array on.
const TOML_LINE: usize = 100;

/// The TOML text `body` made readable, with the same values to the bit: every float in its
/// shortest round-trip form with an exponent where that is how Rust's `{:?}` writes it (`1e-7`
/// rather than `0.0000001`, `9.999999999999994e-8` rather than `0.00000009999999999999994`),
/// and an array line longer than [`TOML_LINE`] broken into lines of elements, indented.
///
/// Line by line: a body with a multi-line string (never written for a model, whose strings are
/// names and paths) is returned as it is.
fn tidy_toml(body: &str) -> String {
    if body.contains("\"\"\"") || body.contains("'''") {
        return body.to_owned();
    }
    let mut out = String::with_capacity(body.len());
    for line in body.lines() {
        let line = tidy_floats(line);
        match line.split_once(" = [") {
            Some((key, rest)) if line.len() > TOML_LINE && rest.ends_with(']') => {
                out.push_str(key);
                out.push_str(" = [\n");
                let items = split_top_level(&rest[..rest.len() - 1]);
                let mut row = String::new();
                for item in items {
                    if !row.is_empty() && row.len() + item.len() + 2 > TOML_LINE - 4 {
                        out.push_str("    ");
                        out.push_str(row.trim_end());
                        out.push('\n');
                        row.clear();
                    }
                    row.push_str(item.trim());
                    row.push_str(", ");
                }
                if !row.is_empty() {
                    out.push_str("    ");
                    out.push_str(row.trim_end());
                    out.push('\n');
                }
                out.push_str("]\n");
            }
            _ => {
                out.push_str(&line);
                out.push('\n');
            }
        }
    }
    out
}

/// The elements of a TOML array's inside, split at the commas outside strings (basic `"..."`
/// ones with escapes, literal `'...'` ones without) and outside nested arrays.
fn split_top_level(inner: &str) -> Vec<&str> {
    let (mut items, mut start) = (Vec::new(), 0);
    let (mut quote, mut escaped, mut depth) = (None::<char>, false, 0usize);
    for (i, c) in inner.char_indices() {
        match (quote, c) {
            (Some(_), _) if escaped => escaped = false,
            (Some('"'), '\\') => escaped = true,
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[') => depth += 1,
            (None, ']') => depth = depth.saturating_sub(1),
            (None, ',') if depth == 0 => {
                items.push(&inner[start..i]);
                start = i + 1;
            }
            (None, _) => {}
        }
    }
    if !inner[start..].trim().is_empty() {
        items.push(&inner[start..]);
    }
    items
}

/// `line` with every float literal outside strings (basic and literal ones) rewritten as
/// `{:?}` writes its value.
fn tidy_floats(line: &str) -> String {
    let mut out = String::with_capacity(line.len());
    let chars: Vec<char> = line.chars().collect();
    let (mut i, mut quote, mut escaped) = (0, None::<char>, false);
    while i < chars.len() {
        let c = chars[i];
        if let Some(q) = quote {
            out.push(c);
            if escaped {
                escaped = false;
            } else if c == '\\' && q == '"' {
                escaped = true;
            } else if c == q {
                quote = None;
            }
            i += 1;
            continue;
        }
        if c == '"' || c == '\'' {
            quote = Some(c);
            out.push(c);
            i += 1;
            continue;
        }
        let starts_value = i == 0 || matches!(chars[i - 1], ' ' | '[' | ',');
        let numeric = c.is_ascii_digit()
            || (matches!(c, '-' | '+') && chars.get(i + 1).is_some_and(char::is_ascii_digit));
        if starts_value && numeric {
            let mut j = i + 1;
            while j < chars.len() && matches!(chars[j], '0'..='9' | '.' | 'e' | 'E' | '+' | '-') {
                j += 1;
            }
            let token: String = chars[i..j].iter().collect();
            let is_float = token.contains(['.', 'e', 'E']);
            match token.parse::<f64>() {
                Ok(v) if is_float && v.is_finite() => out.push_str(&format!("{v:?}")),
                _ => out.push_str(&token),
            }
            i = j;
            continue;
        }
        out.push(c);
        i += 1;
    }
    out
}

const TOML_HEADER: &str = "\
# calib MDH model. Lengths in mm, angles in deg (see [units]).
# Per joint i: a = a_(i-1), d = d_i, alpha = alpha_(i-1), theta = theta_i (offset added to q_i),
# beta = Hayati's beta_i (only on joints that have one), limits on q_i (deg, or mm if prismatic).
# Link transform: paper: Rx(alpha) Tx(a) Rz(theta + q) Tz(d) Ry(beta);
#                 hayati: Rx(alpha) Tx(a) Ry(beta) Rz(theta + q) Tz(d).
# tool: flange to tool point, base: measurement frame to robot base, both Trans(xyz) Rz Ry Rx (rpy).
# Optional, for joint compliance: per joint `mass` (kg) and `com` (link frame i, length unit),
# [payload] (kg, centre of mass in the tool frame), [compliance] (rad per N m: the joint turns
# by c_j tau_j under its gravity torque tau_j; gravity in m/s^2 in the robot base frame).
# Optional, for several measured points per pose: targets (tool frame, length unit, target 1 first).
";

fn is_json(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
}

/// serde_json appends " at line L column C"; the caller puts the position in front instead.
fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(k) => msg[..k].to_owned(),
        None => msg.to_owned(),
    }
}

/// 1-based line and column of byte `offset` in `text`.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text.as_bytes()[..offset];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let col = offset
        - before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |k| k + 1)
        + 1;
    (line, col)
}

/// The format marker of a model file.
pub(crate) const FORMAT: &str = "calib-mdh";

/// The model file as written on disk (TOML tables / JSON objects with the same keys).
#[derive(Serialize, Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    /// Always `"calib-mdh"`.
    format: String,
    /// Format version, 1.
    version: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    robot: Option<String>,
    beta_placement: Placement,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    base_link: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tool_link: Option<String>,
    /// Measured points in the tool frame (file length unit), target 1 first; absent for the
    /// tool point alone.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    targets: Vec<[f64; 3]>,
    units: Units,
    #[serde(rename = "joint")]
    joints: Vec<JointRow>,
    tool: PoseRow,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    base: Option<PoseRow>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    payload: Option<PayloadRow>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    compliance: Option<ComplianceSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    identification: Option<IdentificationSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    nominal: Option<NominalSection>,
}

#[derive(Serialize, Deserialize, Debug, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct Units {
    /// `mm` or `m`.
    length: LengthUnit,
    /// `deg` or `rad`.
    angle: AngleUnit,
}

#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum LengthUnit {
    Mm,
    M,
}

#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum AngleUnit {
    Deg,
    Rad,
}

impl Units {
    const WRITTEN: Units = Units {
        length: LengthUnit::Mm,
        angle: AngleUnit::Deg,
    };
    /// Factor from the file's length unit to mm.
    fn len(self) -> f64 {
        match self.length {
            LengthUnit::Mm => 1.0,
            LengthUnit::M => 1000.0,
        }
    }
    /// Factor from the file's angle unit to rad.
    fn ang(self) -> f64 {
        match self.angle {
            AngleUnit::Deg => 1f64.to_radians(),
            AngleUnit::Rad => 1.0,
        }
    }
}

/// A joint limit: a number, or `"inf"` / `"-inf"` for an unlimited joint (JSON has no infinity).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
#[serde(untagged)]
enum Limit {
    Num(f64),
    Text(String),
}

impl Limit {
    fn from_f64(v: f64) -> Self {
        if v.is_finite() {
            Limit::Num(v)
        } else if v > 0.0 {
            Limit::Text("inf".into())
        } else {
            Limit::Text("-inf".into())
        }
    }
}

#[derive(Serialize, Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct JointRow {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    link: Option<String>,
    #[serde(rename = "type")]
    kind: JointType,
    a: f64,
    d: f64,
    alpha: f64,
    theta: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    beta: Option<f64>,
    #[serde(deserialize_with = "exactly")]
    limits: [Limit; 2],
    /// Link mass (kg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mass: Option<f64>,
    /// Link centre of mass in link frame i (file length unit).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "exactly_opt"
    )]
    com: Option<[f64; 3]>,
}

/// `[payload]`: the mass carried by the tool.
#[derive(Serialize, Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct PayloadRow {
    /// kg.
    mass: f64,
    /// Centre of mass in the tool frame (file length unit).
    #[serde(deserialize_with = "exactly")]
    com: [f64; 3],
}

/// `[compliance]`: the joints with a compliance term and their values.
#[derive(Serialize, Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct ComplianceSection {
    /// Gravity in the robot base frame (m/s^2).
    #[serde(deserialize_with = "exactly")]
    gravity: [f64; 3],
    /// `c{j}` (rad per N m) by name.
    rad_per_nm: BTreeMap<String, f64>,
}

#[derive(Serialize, Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct PoseRow {
    #[serde(deserialize_with = "exactly")]
    xyz: [f64; 3],
    #[serde(deserialize_with = "exactly")]
    rpy: [f64; 3],
}

/// An array of exactly `N` entries: read into `[T; N]` directly, TOML would drop the entries
/// after the `N`th without a word.
fn exactly<'de, D, T, const N: usize>(d: D) -> core::result::Result<[T; N], D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    let v = Vec::<T>::deserialize(d)?;
    let len = v.len();
    v.try_into().map_err(|_| {
        serde::de::Error::invalid_length(len, &format!("an array of {N} entries").as_str())
    })
}

/// [`exactly`] for an optional key.
fn exactly_opt<'de, D, T, const N: usize>(d: D) -> core::result::Result<Option<[T; N]>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    exactly(d).map(Some)
}

#[derive(Serialize, Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct NominalSection {
    beta_placement: Placement,
    #[serde(rename = "joint")]
    joints: Vec<JointRow>,
    tool: PoseRow,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    base: Option<PoseRow>,
}

/// What `calib identify` found, written into the model file beside the calibrated table.
/// Values are in the file's units (mm, deg).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct IdentificationSection {
    /// `ls` or `ridge-cv`.
    pub(crate) method: String,
    /// Measurement file the model was identified from.
    pub(crate) data: String,
    /// Poses used for training.
    pub(crate) train_poses: usize,
    /// Gauss-Newton iterations.
    pub(crate) iterations: usize,
    /// Training RMS of the Euclidean position error (mm).
    pub(crate) train_rms_mm: f64,
    /// Training RMS (mm) at the start of each Gauss-Newton iteration, then at the result.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) rms_per_iteration_mm: Vec<f64>,
    /// Seed of the training subset (when `--train` picked one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) seed: Option<u64>,
    /// Standard error of each estimated parameter (mm or deg), by name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub(crate) standard_errors: BTreeMap<String, f64>,
    /// Estimated parameters that positions cannot determine one by one (redundant, or a kept
    /// parameter a redundant one combines with): their values are shares of a combination,
    /// with no standard error.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) redundant: Vec<String>,
    /// Parameters the training poses did not determine (kept at nominal; only with
    /// `--allow-underdetermined`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) undetermined: Vec<String>,
    /// Redundancy analysis of the nominal model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) redundancy: Option<RedundancySection>,
    /// Cross-validation report (ridge only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) cv: Option<CvSection>,
}

/// The redundancy report as stored in a model file.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct RedundancySection {
    /// Number of parameters.
    pub(crate) parameters: usize,
    /// Numerical rank.
    pub(crate) rank: usize,
    /// Identifiable (kept) parameter names.
    pub(crate) identifiable: Vec<String>,
    /// Redundant parameter names.
    pub(crate) redundant: Vec<String>,
}

/// The cross-validation report as stored in a model file.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct CvSection {
    /// Folds.
    pub(crate) folds: usize,
    /// Lambda chosen at each iteration.
    pub(crate) lambda_per_iteration: Vec<f64>,
    /// Lambda grid of the last iteration.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) lambdas: Vec<f64>,
    /// CV error (mm, RMS over held-out poses) for each lambda of the last iteration.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub(crate) cv_rms_mm: Vec<f64>,
}

/// A joint row's `type`: `revolute` or `prismatic`.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum JointType {
    Revolute,
    Prismatic,
}

/// `beta_placement`: `paper` or `hayati` ([`BetaPlacement`]).
#[derive(Serialize, Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum Placement {
    Paper,
    Hayati,
}

impl From<BetaPlacement> for Placement {
    fn from(p: BetaPlacement) -> Self {
        match p {
            BetaPlacement::Paper => Placement::Paper,
            BetaPlacement::Hayati => Placement::Hayati,
        }
    }
}

impl From<Placement> for BetaPlacement {
    fn from(p: Placement) -> Self {
        match p {
            Placement::Paper => BetaPlacement::Paper,
            Placement::Hayati => BetaPlacement::Hayati,
        }
    }
}

fn pose_row(p: &Pose6) -> PoseRow {
    PoseRow {
        xyz: p.xyz,
        rpy: p.rpy.map(f64::to_degrees),
    }
}

fn joint_rows(m: &RobotModel) -> Vec<JointRow> {
    m.joints
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let prismatic = j.kind == JointKind::Prismatic;
            let lim = |v: f64| Limit::from_f64(if prismatic { v } else { v.to_degrees() });
            JointRow {
                name: m.joint_names.get(i).cloned().flatten(),
                link: m.link_names.get(i).cloned().flatten(),
                kind: if prismatic {
                    JointType::Prismatic
                } else {
                    JointType::Revolute
                },
                a: j.a,
                d: j.d,
                alpha: j.alpha.to_degrees(),
                theta: j.theta.to_degrees(),
                beta: j.beta.map(f64::to_degrees),
                limits: [lim(j.limits[0]), lim(j.limits[1])],
                mass: j.mass.map(|m| m.mass),
                com: j.mass.map(|m| m.com),
            }
        })
        .collect()
}

impl ModelFile {
    fn from_model(m: &RobotModel) -> Self {
        ModelFile {
            format: FORMAT.into(),
            version: 1,
            robot: m.robot.clone(),
            beta_placement: m.beta_placement.into(),
            base_link: m.base_link.clone(),
            tool_link: m.tool_link.clone(),
            targets: m.targets.clone(),
            units: Units::WRITTEN,
            joints: joint_rows(m),
            tool: pose_row(&m.tool),
            base: m.base.as_ref().map(pose_row),
            payload: m.payload.map(|p| PayloadRow {
                mass: p.mass,
                com: m.tool.apply_inverse(p.com),
            }),
            compliance: (!m.compliant_joints().is_empty()).then(|| ComplianceSection {
                gravity: m.gravity,
                rad_per_nm: m
                    .joints
                    .iter()
                    .enumerate()
                    .filter_map(|(i, j)| j.compliance.map(|c| (format!("c{}", i + 1), c)))
                    .collect(),
            }),
            identification: m.identification.clone(),
            nominal: m.nominal.as_ref().map(|n| NominalSection {
                beta_placement: n.beta_placement.into(),
                joints: joint_rows(n),
                tool: pose_row(&n.tool),
                base: n.base.as_ref().map(pose_row),
            }),
        }
    }

    fn into_model(self) -> core::result::Result<RobotModel, String> {
        if self.format != FORMAT {
            return Err(format!(
                "key `format`: expected \"{FORMAT}\", found \"{}\"",
                self.format
            ));
        }
        if self.version != 1 {
            return Err(format!(
                "key `version`: this calib reads version 1, found {}",
                self.version
            ));
        }
        let units = self.units;
        let nominal = match &self.nominal {
            Some(n) => {
                let (joints, names, links) = convert_joints(&n.joints, units, "nominal.joint")?;
                let mut m = RobotModel {
                    robot: self.robot.clone(),
                    joints,
                    joint_names: names,
                    link_names: links,
                    base_link: self.base_link.clone(),
                    tool_link: self.tool_link.clone(),
                    tool: convert_pose(&n.tool, units, "nominal.tool")?,
                    targets: Vec::new(),
                    base: n
                        .base
                        .as_ref()
                        .map(|b| convert_pose(b, units, "nominal.base"))
                        .transpose()?,
                    beta_placement: n.beta_placement.into(),
                    payload: None,
                    gravity: [0.0, 0.0, -calib::STANDARD_GRAVITY],
                    mass_source: None,
                    mass_links: Vec::new(),
                    identification: None,
                    nominal: None,
                };
                if m.joints.is_empty() {
                    return Err("[nominal]: no [[nominal.joint]] rows".into());
                }
                m.robot = self.robot.clone();
                Some(Box::new(m))
            }
            None => None,
        };
        let (mut joints, names, links) = convert_joints(&self.joints, units, "joint")?;
        if joints.is_empty() {
            return Err("no [[joint]] rows".into());
        }
        let tool = convert_pose(&self.tool, units, "tool")?;
        let mut targets = Vec::with_capacity(self.targets.len());
        for (k, t) in self.targets.iter().enumerate() {
            let mut v = [0.0; 3];
            for (a, c) in v.iter_mut().enumerate() {
                *c = check_finite(t[a], &format!("key `targets`[{k}][{a}]"))? * units.len();
            }
            targets.push(v);
        }
        let payload = match &self.payload {
            Some(p) => {
                let mass = check_finite(p.mass, "[payload] key `mass`")?;
                if mass < 0.0 {
                    return Err(format!(
                        "[payload] key `mass`: must be >= 0 kg, found {mass}"
                    ));
                }
                let mut com = [0.0; 3];
                for (k, c) in com.iter_mut().enumerate() {
                    *c =
                        check_finite(p.com[k], &format!("[payload] key `com`[{k}]"))? * units.len();
                }
                Some(MassPoint::new(mass, tool.apply(com)))
            }
            None => None,
        };
        let mut gravity = [0.0, 0.0, -calib::STANDARD_GRAVITY];
        if let Some(c) = &self.compliance {
            for (k, g) in gravity.iter_mut().enumerate() {
                *g = check_finite(c.gravity[k], &format!("[compliance] key `gravity`[{k}]"))?;
            }
            for (name, &v) in &c.rad_per_nm {
                let at = format!("[compliance.rad_per_nm] key `{name}`");
                let j = name
                    .strip_prefix('c')
                    .and_then(|n| n.parse::<usize>().ok())
                    .filter(|&j| (1..=joints.len()).contains(&j))
                    .ok_or_else(|| {
                        format!("{at}: expected c1 to c{} (a joint number)", joints.len())
                    })?;
                joints[j - 1].compliance = Some(check_finite(v, &at)?);
            }
        }
        let mass_source = Some(
            "the model file has no `mass` and `com` keys in the [[joint]] row of link {link}"
                .to_owned(),
        );
        let nominal = nominal.map(|mut n| {
            // The nominal model is the rigid one: zero compliance, the same masses.
            for (nj, j) in n.joints.iter_mut().zip(&joints) {
                nj.compliance = j.compliance.map(|_| 0.0);
                if nj.mass.is_none() {
                    nj.mass = j.mass;
                }
            }
            n.payload = payload;
            n.gravity = gravity;
            n.targets = targets.clone();
            n
        });
        let model = RobotModel {
            robot: self.robot,
            joints,
            joint_names: names,
            link_names: links,
            base_link: self.base_link,
            tool_link: self.tool_link,
            tool,
            targets,
            base: self
                .base
                .as_ref()
                .map(|b| convert_pose(b, units, "base"))
                .transpose()?,
            beta_placement: self.beta_placement.into(),
            payload,
            gravity,
            mass_source,
            mass_links: Vec::new(),
            identification: self.identification,
            nominal,
        };
        if let Some(n) = &model.nominal {
            if !model.same_structure(n) || model.base.is_some() != n.base.is_some() {
                return Err(
                    "[nominal] has another structure than the [[joint]] table (joint count, kinds, beta or base)"
                        .into(),
                );
            }
        }
        Ok(model)
    }
}

fn check_finite(v: f64, at: &str) -> core::result::Result<f64, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{at}: must be a finite number, found {v}"))
    }
}

type Joints = (Vec<MdhJoint>, Vec<Option<String>>, Vec<Option<String>>);

fn convert_joints(
    rows: &[JointRow],
    units: Units,
    table: &str,
) -> core::result::Result<Joints, String> {
    let mut joints = Vec::with_capacity(rows.len());
    let mut names = Vec::with_capacity(rows.len());
    let mut links = Vec::with_capacity(rows.len());
    for (i, r) in rows.iter().enumerate() {
        let row = i + 1;
        let at = |key: &str| match &r.name {
            Some(n) => format!("[[{table}]] row {row} (`{n}`), key `{key}`"),
            None => format!("[[{table}]] row {row}, key `{key}`"),
        };
        let kind = match r.kind {
            JointType::Revolute => JointKind::Revolute,
            JointType::Prismatic => JointKind::Prismatic,
        };
        let (l, g) = (units.len(), units.ang());
        let a = check_finite(r.a, &at("a"))? * l;
        let d = check_finite(r.d, &at("d"))? * l;
        let alpha = check_finite(r.alpha, &at("alpha"))? * g;
        let theta = check_finite(r.theta, &at("theta"))? * g;
        let beta = r
            .beta
            .map(|b| check_finite(b, &at("beta")).map(|b| b * g))
            .transpose()?;
        let lim_scale = if kind == JointKind::Prismatic { l } else { g };
        let mut limits = [0.0; 2];
        for (k, lim) in r.limits.iter().enumerate() {
            let v = match lim {
                Limit::Num(v) if !v.is_nan() => *v,
                Limit::Text(s) if s == "inf" => f64::INFINITY,
                Limit::Text(s) if s == "-inf" => f64::NEG_INFINITY,
                Limit::Num(v) => {
                    return Err(format!(
                        "{}[{k}]: must be a number, found {v}",
                        at("limits")
                    ))
                }
                Limit::Text(s) => {
                    return Err(format!(
                        "{}[{k}]: must be a number, \"inf\" or \"-inf\", found \"{s}\"",
                        at("limits")
                    ))
                }
            };
            limits[k] = v * lim_scale;
        }
        if limits[0] > limits[1] {
            return Err(format!(
                "{}: lower limit {} is above upper limit {}",
                at("limits"),
                limits[0] / lim_scale,
                limits[1] / lim_scale
            ));
        }
        let mass = match (r.mass, r.com) {
            (None, None) => None,
            (Some(m), Some(c)) => {
                let m = check_finite(m, &at("mass"))?;
                if m < 0.0 {
                    return Err(format!("{}: must be >= 0 kg, found {m}", at("mass")));
                }
                let mut com = [0.0; 3];
                for (k, v) in com.iter_mut().enumerate() {
                    *v = check_finite(c[k], &format!("{}[{k}]", at("com")))? * l;
                }
                Some(MassPoint::new(m, com))
            }
            (Some(_), None) => return Err(format!("{}: missing (`mass` is given)", at("com"))),
            (None, Some(_)) => return Err(format!("{}: missing (`com` is given)", at("mass"))),
        };
        joints.push(MdhJoint {
            kind,
            a,
            d,
            alpha,
            theta,
            beta,
            limits,
            mass,
            compliance: None,
        });
        names.push(r.name.clone());
        links.push(r.link.clone());
    }
    Ok((joints, names, links))
}

fn convert_pose(p: &PoseRow, units: Units, table: &str) -> core::result::Result<Pose6, String> {
    let mut out = Pose6::default();
    for k in 0..3 {
        out.xyz[k] = check_finite(p.xyz[k], &format!("[{table}] key `xyz`[{k}]"))? * units.len();
        out.rpy[k] = check_finite(p.rpy[k], &format!("[{table}] key `rpy`[{k}]"))? * units.ang();
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tidy_toml_keeps_every_value_and_breaks_long_arrays() {
        let grid: Vec<f64> = (0..45)
            .map(|k| 10f64.powf(-20.0 + 0.5 * k as f64))
            .collect();
        let mut table = toml::Table::new();
        table.insert("a".into(), toml::Value::Float(0.000_000_1));
        table.insert("b".into(), toml::Value::Float(9.999_999_999_999_994e-8));
        table.insert("c".into(), toml::Value::Float(-360.0));
        table.insert("n".into(), toml::Value::Integer(7));
        table.insert(
            "s".into(),
            toml::Value::String("x = [0.0000001, \"quoted\\\" 2.50\"]".into()),
        );
        table.insert(
            "grid".into(),
            toml::Value::Array(grid.iter().map(|&v| toml::Value::Float(v)).collect()),
        );
        table.insert(
            "names".into(),
            toml::Value::Array(
                (0..30)
                    .map(|k| toml::Value::String(format!("p,{k}")))
                    .collect(),
            ),
        );
        let body = toml::to_string(&table).unwrap();
        let tidy = tidy_toml(&body);
        assert_eq!(
            toml::from_str::<toml::Table>(&tidy).unwrap(),
            table,
            "{tidy}"
        );
        assert!(tidy.contains("a = 1e-7\n"), "{tidy}");
        assert!(tidy.contains("b = 9.999999999999994e-8\n"), "{tidy}");
        assert!(
            tidy.contains("c = -360.0\n") && tidy.contains("n = 7\n"),
            "{tidy}"
        );
        assert!(
            tidy.contains("[0.0000001, \"quoted"),
            "strings untouched: {tidy}"
        );
        assert!(tidy.lines().all(|l| l.len() <= TOML_LINE), "{tidy}");
        assert!(tidy.contains("grid = [\n    1e-20, "), "{tidy}");
    }
}
