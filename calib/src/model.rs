//! The MDH + beta robot model: joints, tool, optional base, and the parameter vector.

use core::fmt;

use nalgebra::SVector;

use crate::params::{ParamId, ParamKind};
use crate::Error;

/// How a joint moves: the joint value `q_i` adds to `theta_i` (revolute) or to `d_i` (prismatic).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// `q_i` (rad) adds to the angle `theta_i` about the joint's z axis.
    Revolute,
    /// `q_i` (mm) adds to the offset `d_i` along the joint's z axis.
    Prismatic,
}

/// Where Hayati's `Ry(beta_i)` enters the link transform of joint `i`.
///
/// Both are needed (see the crate docs): [`Paper`](Self::Paper) reproduces the paper's
/// results, [`Hayati`](Self::Hayati) is the one to use for real calibration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum BetaPlacement {
    /// The paper's eq. (1): `Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i) Ry(beta_i)`.
    ///
    /// `beta_i` then tilts the *next* axis `i+1` relative to axis `i`. On the ZU18 (beta on
    /// joints 3 and 4) `beta_4` is redundant with `theta_5` and nothing models the 2-3
    /// non-parallelism: 22 identifiable directions.
    #[default]
    Paper,
    /// Hayati's placement: `Rx(alpha_{i-1}) Tx(a_{i-1}) Ry(beta_i) Rz(theta_i) Tz(d_i)`.
    ///
    /// `beta_i` tilts axis `i` relative to the (nominally parallel) axis `i-1`, which is what
    /// the parameter is for: 23 identifiable directions on the ZU18.
    Hayati,
}

/// A point mass: a rigid body's mass and centre of mass, for gravity torques.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MassPoint {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass (mm), in the frame the owner names (a link's MDH frame, the tool frame).
    pub com: [f64; 3],
}

impl MassPoint {
    /// A mass (kg) at `com` (mm).
    pub const fn new(mass: f64, com: [f64; 3]) -> Self {
        MassPoint { mass, com }
    }

    fn is_valid(&self) -> bool {
        self.mass.is_finite() && self.mass >= 0.0 && self.com.iter().all(|v| v.is_finite())
    }
}

/// Standard gravity (m/s^2).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// One row of the MDH table: the link from frame `i-1` to joint `i`.
///
/// Lengths in mm, angles in rad. For a revolute joint the limits are in rad, for a prismatic
/// joint in mm. `mass` and `compliance` are for the joint compliance model of [`MdhModel`];
/// the constructors leave them `None`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MdhJoint {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Link length `a_{i-1}` (mm).
    pub a: f64,
    /// Link offset `d_i` (mm).
    pub d: f64,
    /// Link twist `alpha_{i-1}` (rad).
    pub alpha: f64,
    /// Joint angle offset `theta_i` (rad), added to `q_i` for a revolute joint.
    pub theta: f64,
    /// Hayati's `beta_i` (rad) if this joint has one (nominally 0 on parallel axes).
    pub beta: Option<f64>,
    /// Joint limits `[lower, upper]` on `q_i` (rad or mm).
    pub limits: [f64; 2],
    /// Mass and centre of mass of link `i` (everything that moves with joint `i` and not with
    /// joint `i + 1`), the centre of mass in frame `i` (the frame after the whole link
    /// transform `T_i`, the one [`MdhChain::frames`](crate::MdhChain::frames) returns).
    pub mass: Option<MassPoint>,
    /// The joint's compliance `c_i` (rad per N m) when the model has this term (revolute joints
    /// only): a parameter, `c{i}` in the layout.
    pub compliance: Option<f64>,
}

impl MdhJoint {
    /// A revolute joint from a Table-2-like row: lengths in mm, angles and limits in degrees.
    pub fn revolute_deg(
        a: f64,
        d: f64,
        alpha_deg: f64,
        theta_deg: f64,
        beta_deg: Option<f64>,
        limits_deg: [f64; 2],
    ) -> Self {
        MdhJoint {
            kind: JointKind::Revolute,
            a,
            d,
            alpha: alpha_deg.to_radians(),
            theta: theta_deg.to_radians(),
            beta: beta_deg.map(f64::to_radians),
            limits: [limits_deg[0].to_radians(), limits_deg[1].to_radians()],
            mass: None,
            compliance: None,
        }
    }

    /// A prismatic joint: lengths and limits in mm, angles in degrees.
    pub fn prismatic_deg(
        a: f64,
        d: f64,
        alpha_deg: f64,
        theta_deg: f64,
        beta_deg: Option<f64>,
        limits_mm: [f64; 2],
    ) -> Self {
        MdhJoint {
            kind: JointKind::Prismatic,
            a,
            d,
            alpha: alpha_deg.to_radians(),
            theta: theta_deg.to_radians(),
            beta: beta_deg.map(f64::to_radians),
            limits: limits_mm,
            mass: None,
            compliance: None,
        }
    }

    /// The same joint with a link mass (kg) and centre of mass (mm, in frame `i`).
    pub const fn with_mass(mut self, mass: f64, com: [f64; 3]) -> Self {
        self.mass = Some(MassPoint::new(mass, com));
        self
    }

    /// The same joint with a compliance term `c_i` (rad per N m).
    pub const fn with_compliance(mut self, c: f64) -> Self {
        self.compliance = Some(c);
        self
    }

    /// Number of geometric parameters this joint contributes (4, or 5 with beta); its
    /// compliance, if any, comes after the tool and base in the layout.
    pub const fn param_count(&self) -> usize {
        if self.beta.is_some() {
            5
        } else {
            4
        }
    }
}

/// A rigid transform given as a translation (mm) and URDF-style roll-pitch-yaw angles (rad):
/// `T = Trans(x, y, z) Rz(rz) Ry(ry) Rx(rx)`.
///
/// Used for the tool (flange to tool point) and the base (measurement frame to robot base).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Pose6 {
    /// Translation `[x, y, z]` (mm).
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw `[rx, ry, rz]` (rad).
    pub rpy: [f64; 3],
}

impl Pose6 {
    /// A pure translation (mm).
    pub const fn translation(x: f64, y: f64, z: f64) -> Self {
        Pose6 {
            xyz: [x, y, z],
            rpy: [0.0; 3],
        }
    }

    /// The point `p` (mm) of the frame this transform leads to, in the frame it starts from
    /// (for the tool: a point of the tool frame in the flange frame).
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = nalgebra::Rotation3::from_euler_angles(self.rpy[0], self.rpy[1], self.rpy[2]);
        let v = r * nalgebra::Vector3::from(p) + nalgebra::Vector3::from(self.xyz);
        [v.x, v.y, v.z]
    }

    /// The inverse of [`apply`](Self::apply): the point `p` (mm) of the frame this transform
    /// starts from, in the frame it leads to (for the tool: a flange point in the tool frame).
    pub fn apply_inverse(&self, p: [f64; 3]) -> [f64; 3] {
        let r = nalgebra::Rotation3::from_euler_angles(self.rpy[0], self.rpy[1], self.rpy[2]);
        let v = r.inverse() * (nalgebra::Vector3::from(p) - nalgebra::Vector3::from(self.xyz));
        [v.x, v.y, v.z]
    }

    fn is_finite(&self) -> bool {
        self.xyz.iter().chain(&self.rpy).all(|v| v.is_finite())
    }

    fn get(&self, k: usize) -> f64 {
        if k < 3 {
            self.xyz[k]
        } else {
            self.rpy[k - 3]
        }
    }

    fn set(&mut self, k: usize, v: f64) {
        if k < 3 {
            self.xyz[k] = v;
        } else {
            self.rpy[k - 3] = v;
        }
    }
}

/// The entries of the parameter vector of a chain given as a slice of joints (the layout of
/// [`MdhModel::entries`], for code that knows the number of joints only at run time).
pub fn layout_entries<'a>(
    joints: &'a [MdhJoint],
    tool: &'a Pose6,
    base: Option<&'a Pose6>,
) -> impl Iterator<Item = (ParamId, f64)> + 'a {
    let joints_slice = joints;
    let joints = joints.iter().enumerate().flat_map(|(i, j)| {
        let n = (i + 1) as u8;
        [
            (ParamId::joint(ParamKind::A, n), j.a),
            (ParamId::joint(ParamKind::D, n), j.d),
            (ParamId::joint(ParamKind::Alpha, n), j.alpha),
            (ParamId::joint(ParamKind::Theta, n), j.theta),
        ]
        .into_iter()
        .chain(j.beta.map(|b| (ParamId::joint(ParamKind::Beta, n), b)))
    });
    let tool = (0..6).map(|t| (ParamId::global(ParamKind::TOOL[t]), tool.get(t)));
    let base = base
        .into_iter()
        .flat_map(|b| (0..6).map(|t| (ParamId::global(ParamKind::BASE[t]), b.get(t))));
    let compliance = joints_slice.iter().enumerate().filter_map(|(i, j)| {
        j.compliance
            .map(|c| (ParamId::joint(ParamKind::Compliance, (i + 1) as u8), c))
    });
    joints.chain(tool).chain(base).chain(compliance)
}

/// A serial robot: `N` MDH joints, a tool, an optional base transform and the beta placement.
///
/// Forward kinematics (see [`MdhChain`](crate::MdhChain)) is
/// `T = T_base * T_1(q_1) * ... * T_N(q_N) * T_tool` with, per joint,
/// `T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) [Ry(beta_i)] Rz(theta_i + q_i) Tz(d_i) [Ry(beta_i)]`,
/// the bracketed factor present where the joint has a beta, at the place chosen by
/// [`BetaPlacement`]. A prismatic joint adds `q_i` to `d_i` instead of `theta_i`.
///
/// # Joint compliance
///
/// A revolute joint `j` with [`MdhJoint::compliance`] `Some(c_j)` (rad per N m) turns under
/// gravity: forward kinematics uses `q_j + c_j tau_j(q)` in place of the commanded `q_j`, with
///
/// `tau_j(q) = 1e-3 * z_j . sum_k ((r_k - o_j) x (m_k g))` (N m),
///
/// - `z_j`, `o_j`: joint `j`'s axis (unit, the direction `q_j` turns positively about) and a
///   point on it, at the commanded `q`, in the measurement frame (mm);
/// - the sum runs over the bodies beyond joint `j`: the links `k >= j` ([`MdhJoint::mass`],
///   centre of mass `r_k` in link frame `k`) and the [`payload`](Self::payload) (centre of
///   mass in the flange frame `N`);
/// - `g` is [`gravity`](Self::gravity) (m/s^2) given in the robot base frame (turned into the
///   measurement frame by the base rotation); the `1e-3` turns mm into m.
///
/// `tau_j` is the torque gravity puts on joint `j` in the direction of positive `q_j`, so a
/// positive `c_j` lets the joint give way to its load. The torques are those of the commanded
/// configuration, computed with the geometry a chain is built with
/// ([`MdhChain::new`](crate::MdhChain::new)): it keeps them when
/// [`set_params`](crate::Kinematics::set_params) moves it (identification iterates, a
/// calibrated vector), so that positions are one exact function of the parameter vector and
/// every Jacobian column is exact. To evaluate a calibration exactly as it was identified,
/// build the chain from the nominal model and set the identified vector (the command line
/// does so when a model file has its `[nominal]` section); a chain built from the calibrated
/// model computes its torques with the calibrated geometry, a difference of second order (the
/// geometric deviations times the deflections: of the order of 1e-5 mm). The compliance entries `c{j}` come last in the
/// parameter vector. Every link from the first compliant joint on needs a mass
/// ([`Error::MissingMass`] otherwise); a link of zero mass is written as a zero mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MdhModel<const N: usize> {
    /// MDH rows, joint 1 first.
    pub joints: [MdhJoint; N],
    /// Flange to tool point.
    pub tool: Pose6,
    /// Measurement frame to robot base, or `None` (identity, not a parameter).
    pub base: Option<Pose6>,
    /// Where beta enters the link transform.
    pub beta_placement: BetaPlacement,
    /// The payload carried by the tool (compliance only), its centre of mass in the flange
    /// frame `N`: fixed to the flange, so that the tool parameters do not move it (a tool
    /// rotation would otherwise change the torques and nothing else). [`Pose6::apply`] turns
    /// a point of the tool frame into the flange frame.
    pub payload: Option<MassPoint>,
    /// Gravity acceleration in the robot base frame (m/s^2; compliance only). Default
    /// `[0, 0, -9.80665]`: a robot standing upright.
    pub gravity: [f64; 3],
}

impl<const N: usize> MdhModel<N> {
    /// A model with the given rows and tool, no base transform and the paper's beta placement.
    pub const fn new(joints: [MdhJoint; N], tool: Pose6) -> Self {
        MdhModel {
            joints,
            tool,
            base: None,
            beta_placement: BetaPlacement::Paper,
            payload: None,
            gravity: [0.0, 0.0, -STANDARD_GRAVITY],
        }
    }

    /// The same model with a payload (kg; centre of mass in mm in the flange frame `N`).
    pub const fn with_payload(mut self, payload: MassPoint) -> Self {
        self.payload = Some(payload);
        self
    }

    /// The same model with gravity `g` (m/s^2) in the robot base frame.
    pub const fn with_gravity(mut self, g: [f64; 3]) -> Self {
        self.gravity = g;
        self
    }

    /// Whether some joint has a compliance term.
    pub fn has_compliance(&self) -> bool {
        self.joints.iter().any(|j| j.compliance.is_some())
    }

    /// The same model with another beta placement.
    pub const fn with_beta_placement(mut self, placement: BetaPlacement) -> Self {
        self.beta_placement = placement;
        self
    }

    /// The same model with a base transform (its 6 entries become parameters).
    pub const fn with_base(mut self, base: Pose6) -> Self {
        self.base = Some(base);
        self
    }

    /// Length of the parameter vector: `4 N + (number of beta) + 6 + (6 with a base) +
    /// (number of compliance terms)`.
    pub fn param_count(&self) -> usize {
        self.joints.iter().map(MdhJoint::param_count).sum::<usize>()
            + 6
            + if self.base.is_some() { 6 } else { 0 }
            + self
                .joints
                .iter()
                .filter(|j| j.compliance.is_some())
                .count()
    }

    /// Checks that every value is finite and every limit interval is ordered.
    pub fn validate(&self) -> Result<(), Error> {
        for (i, j) in self.joints.iter().enumerate() {
            let joint = i + 1;
            let vals = [j.a, j.d, j.alpha, j.theta, j.beta.unwrap_or(0.0)];
            if !vals.iter().all(|v| v.is_finite()) {
                return Err(Error::NonFiniteJoint { joint });
            }
            let [lower, upper] = j.limits;
            // Infinite limits are allowed (an unlimited continuous joint); NaN is not.
            if lower.is_nan() || upper.is_nan() || lower > upper {
                return Err(Error::InvalidLimits {
                    joint,
                    lower,
                    upper,
                });
            }
        }
        if !self.tool.is_finite() {
            return Err(Error::NonFiniteTransform { base: false });
        }
        if self.base.is_some_and(|b| !b.is_finite()) {
            return Err(Error::NonFiniteTransform { base: true });
        }
        self.validate_compliance()
    }

    /// The compliance part of [`validate`](Self::validate).
    fn validate_compliance(&self) -> Result<(), Error> {
        for (i, j) in self.joints.iter().enumerate() {
            let joint = i + 1;
            if let Some(c) = j.compliance {
                if j.kind == JointKind::Prismatic {
                    return Err(Error::PrismaticCompliance { joint });
                }
                if !c.is_finite() {
                    return Err(Error::NonFiniteJoint { joint });
                }
            }
            if j.mass.is_some_and(|m| !m.is_valid()) {
                return Err(Error::InvalidMass { joint });
            }
        }
        if self.payload.is_some_and(|m| !m.is_valid()) {
            return Err(Error::InvalidMass { joint: 0 });
        }
        if let Some(first) = self.joints.iter().position(|j| j.compliance.is_some()) {
            if !self.gravity.iter().all(|g| g.is_finite()) {
                return Err(Error::InvalidMass { joint: 0 });
            }
            if let Some(i) = (first..N).find(|&i| self.joints[i].mass.is_none()) {
                return Err(Error::MissingMass {
                    joint: i + 1,
                    compliant: first + 1,
                });
            }
        }
        Ok(())
    }

    /// Checks that `P` is this model's parameter count.
    pub fn check_count<const P: usize>(&self) -> Result<(), Error> {
        let expected = self.param_count();
        if expected == P {
            Ok(())
        } else {
            Err(Error::ParamCountMismatch { expected, got: P })
        }
    }

    /// Every entry of the parameter vector with its value (mm, rad), in layout order (see
    /// [`crate::params`]). Works for any `N` without allocating.
    pub fn entries(&self) -> impl Iterator<Item = (ParamId, f64)> + '_ {
        layout_entries(&self.joints, &self.tool, self.base.as_ref())
    }

    /// The name of every entry of the parameter vector, in layout order (see [`crate::params`]).
    pub fn layout<const P: usize>(&self) -> Result<[ParamId; P], Error> {
        self.check_count::<P>()?;
        Ok(self.layout_unchecked())
    }

    /// [`layout`](Self::layout) without the count check: entries past the model's count are
    /// filled with `x_t`, missing ones are dropped. Never panics.
    pub(crate) fn layout_unchecked<const P: usize>(&self) -> [ParamId; P] {
        let mut out = [ParamId::global(ParamKind::ToolX); P];
        for (slot, (id, _)) in out.iter_mut().zip(self.entries()) {
            *slot = id;
        }
        out
    }

    /// The parameter vector of this model (absolute values, mm and rad).
    pub fn to_params<const P: usize>(&self) -> Result<SVector<f64, P>, Error> {
        self.check_count::<P>()?;
        Ok(self.params_unchecked())
    }

    /// [`to_params`](Self::to_params) without the count check. Never panics.
    pub(crate) fn params_unchecked<const P: usize>(&self) -> SVector<f64, P> {
        let mut x = SVector::<f64, P>::zeros();
        for (slot, (_, v)) in x.iter_mut().zip(self.entries()) {
            *slot = v;
        }
        x
    }

    /// Overwrites this model's values with the parameter vector `x` (same layout).
    ///
    /// Joint kinds, limits, which joints have beta or compliance, whether there is a base, the
    /// beta placement, masses, payload and gravity are structure and stay. Nothing is changed if `x` is rejected.
    pub fn set_params<const P: usize>(&mut self, x: &SVector<f64, P>) -> Result<(), Error> {
        self.check_count::<P>()?;
        self.set_leading_params(x.as_slice())
    }

    /// [`set_params`](Self::set_params) from the first `param_count()` entries of `x`; the
    /// others are ignored. Fails with [`Error::ParamCountMismatch`] when `x` is shorter.
    pub(crate) fn set_leading_params(&mut self, x: &[f64]) -> Result<(), Error> {
        let expected = self.param_count();
        if x.len() < expected {
            return Err(Error::ParamCountMismatch {
                expected,
                got: x.len(),
            });
        }
        if let Some(index) = x[..expected].iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFiniteParam { index });
        }
        let mut k = 0;
        for j in &mut self.joints {
            j.a = x[k];
            j.d = x[k + 1];
            j.alpha = x[k + 2];
            j.theta = x[k + 3];
            k += 4;
            if j.beta.is_some() {
                j.beta = Some(x[k]);
                k += 1;
            }
        }
        for t in 0..6 {
            self.tool.set(t, x[k]);
            k += 1;
        }
        if let Some(base) = &mut self.base {
            for t in 0..6 {
                base.set(t, x[k]);
                k += 1;
            }
        }
        for j in &mut self.joints {
            if j.compliance.is_some() {
                j.compliance = Some(x[k]);
                k += 1;
            }
        }
        Ok(())
    }

    /// A copy of this model carrying the parameter vector `x`.
    pub fn with_params<const P: usize>(&self, x: &SVector<f64, P>) -> Result<Self, Error> {
        let mut m = *self;
        m.set_params(x)?;
        Ok(m)
    }

    /// A `Display`able table of the model in edge units (mm, deg).
    pub fn table(&self) -> MdhTable<'_, N> {
        MdhTable { model: self }
    }
}

/// The MDH table of a model, printed like the paper's Table 2 (mm and degrees).
///
/// Made by [`MdhModel::table`].
pub struct MdhTable<'a, const N: usize> {
    model: &'a MdhModel<N>,
}

/// The multiple of 90 deg that `angle` (rad) rounds, when `angle` lies within `tol` (rad) of it
/// without being on it (beyond `1e-12` rad): a vendor's `1.5708` for `pi / 2`.
pub(crate) fn rounded_right_angle(angle: f64, tol: f64) -> Option<f64> {
    let quarter = core::f64::consts::FRAC_PI_2;
    let target = libm::round(angle / quarter) * quarter;
    let off = libm::fabs(angle - target);
    (off > 1e-12 && off <= tol).then_some(target)
}

/// An angle (rad) printed in degrees: six decimals, or four when it is within `1e-4` rad of a
/// multiple of 90 deg without being on it (a vendor's `1.5708` prints `90.0002`, not
/// `90.000210`), so that the rounding shows without false precision. Width and alignment
/// flags apply.
pub(crate) struct Deg(pub(crate) f64);

impl fmt::Display for Deg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let digits = if rounded_right_angle(self.0, 1e-4).is_some() {
            4
        } else {
            6
        };
        let d = self.0.to_degrees();
        match (f.width(), f.align()) {
            (Some(w), Some(fmt::Alignment::Left)) => write!(f, "{d:<w$.digits$}"),
            (Some(w), _) => write!(f, "{d:>w$.digits$}"),
            (None, _) => write!(f, "{d:.digits$}"),
        }
    }
}

impl<const N: usize> fmt::Display for MdhTable<'_, N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let m = self.model;
        writeln!(
            f,
            "joint  type   a_(i-1) [mm]      d_i [mm]  alpha_(i-1) [deg]  theta_i [deg]   beta_i [deg]   range"
        )?;
        for (i, j) in m.joints.iter().enumerate() {
            let (kind, unit, scale) = match j.kind {
                JointKind::Revolute => ("R", "deg", 180.0 / core::f64::consts::PI),
                JointKind::Prismatic => ("P", "mm", 1.0),
            };
            write!(
                f,
                "{:>5}  {:<4} {:>14.6} {:>13.6} {:>18} {:>14} ",
                i + 1,
                kind,
                j.a,
                j.d,
                Deg(j.alpha),
                Deg(j.theta)
            )?;
            match j.beta {
                Some(b) => write!(f, "{:>14}", Deg(b))?,
                None => write!(f, "{:>14}", "-")?,
            }
            writeln!(
                f,
                "   {:.6}..{:.6} {unit}",
                j.limits[0] * scale,
                j.limits[1] * scale
            )?;
        }
        let t = &m.tool;
        writeln!(
            f,
            "tool   x_t = {:.6} mm, y_t = {:.6} mm, z_t = {:.6} mm, rx_t = {:.6} deg, ry_t = {:.6} deg, rz_t = {:.6} deg",
            t.xyz[0], t.xyz[1], t.xyz[2],
            t.rpy[0].to_degrees(), t.rpy[1].to_degrees(), t.rpy[2].to_degrees()
        )?;
        match &m.base {
            Some(b) => writeln!(
                f,
                "base   x = {:.6} mm, y = {:.6} mm, z = {:.6} mm, rx = {:.6} deg, ry = {:.6} deg, rz = {:.6} deg",
                b.xyz[0], b.xyz[1], b.xyz[2],
                b.rpy[0].to_degrees(), b.rpy[1].to_degrees(), b.rpy[2].to_degrees()
            )?,
            None => writeln!(f, "base   none (identity)")?,
        }
        if m.has_compliance() {
            write!(f, "compliance")?;
            for (i, j) in m.joints.iter().enumerate() {
                if let Some(c) = j.compliance {
                    write!(f, " c{} = {:.6} urad/Nm", i + 1, c * 1e6)?;
                }
            }
            writeln!(f)?;
        }
        write!(
            f,
            "beta placement: {}",
            match m.beta_placement {
                BetaPlacement::Paper => "paper eq. (1), Ry(beta_i) after Tz(d_i)",
                BetaPlacement::Hayati => "Hayati, Ry(beta_i) between Tx(a_(i-1)) and Rz(theta_i)",
            }
        )
    }
}

/// The ZU18 of the paper's Table 2 with its tool (z = 15 mm), for calib's own unit tests (the
/// `robots` crate has the real one; calib cannot depend on it).
#[cfg(test)]
pub(crate) fn zu18_for_tests() -> MdhModel<6> {
    let r = |a, d, alpha, beta, lo, hi| MdhJoint::revolute_deg(a, d, alpha, 0.0, beta, [lo, hi]);
    MdhModel::new(
        [
            r(0.0, 142.65, 0.0, None, -360.0, 360.0),
            r(0.0, -181.65, 90.0, None, -85.0, 265.0),
            r(510.0, 0.0, 0.0, Some(0.0), -175.0, 175.0),
            r(400.0, 27.65, 0.0, Some(0.0), -85.0, 265.0),
            r(0.0, 115.0, 90.0, None, -360.0, 360.0),
            r(0.0, 103.5, -90.0, None, -360.0, 360.0),
        ],
        Pose6::translation(0.0, 0.0, 15.0),
    )
}
