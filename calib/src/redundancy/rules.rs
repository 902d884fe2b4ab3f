//! The analytical redundancy rules: Table 1 of the paper, generalised to any joint index, plus
//! the rules for prismatic joints, the base transform and the paper's beta placement.
//!
//! Each rule tests a condition on the nominal values (with tolerances) and names one
//! parameter whose position column is, at the nominal model, zero or a fixed linear
//! combination of other columns. Where the relation leaves a choice, the more distal
//! parameter (later in the chain: joint `i+1` before joint `i`, tool before joints) is the
//! one named redundant; this reproduces the paper's list on the ZU18.

// Dense index arithmetic reads better with index loops here.
#![allow(clippy::needless_range_loop)]

use core::f64::consts::{FRAC_PI_2, PI};
use core::fmt;

use nalgebra::{Matrix3, Vector3};

use crate::linalg::{rx, ry, rz};
use crate::model::{BetaPlacement, JointKind, MdhModel};
use crate::params::{ParamId, ParamKind};
use crate::trig::sin_cos;

/// One analytical rule that applies to a model, with what it says.
///
/// `Display` writes the reason a user reads, e.g. `d4 duplicates d3: axes 3 and 4 are
/// parallel (alpha3 = 0 deg)`. Joint numbers are 1-based, as in the MDH table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rule {
    /// Table 1, row 1: `J_rx_t = J_ry_t = J_rz_t = 0`. No condition: position measurements
    /// cannot see the tool orientation. Makes `param` (a tool rotation) redundant.
    ToolRotation {
        /// `rx_t`, `ry_t` or `rz_t`.
        param: ParamId,
    },
    /// Table 1, row 1: `J_z_t = J_d_N`. No condition (beyond a zero nominal paper-placed
    /// `beta_N`): both translate the tool point along the last joint axis. Makes `z_t`
    /// redundant (`d_N` is kept).
    ToolDepth {
        /// Number `N` of the last joint.
        last: u8,
    },
    /// Table 1, row 4: `x_t = y_t = 0` gives `J_theta_N = 0`: the tool point lies on the last
    /// joint axis. Makes `theta_N` redundant.
    ToolOnLastAxis {
        /// Number `N` of the last joint.
        last: u8,
    },
    /// The tool point is off the last (revolute) axis: turning `theta_N` moves it in the
    /// flange xy plane, `J_theta_N = -y_t J_x_t + x_t J_y_t`. Makes `param` redundant: `y_t`
    /// (or `x_t` when `x_t = 0`); `theta_N` is kept and takes the angle of the offset.
    ToolOffAxis {
        /// Number `N` of the last joint.
        last: u8,
        /// `y_t`, or `x_t` when `x_t = 0`.
        param: ParamId,
    },
    /// Table 1, row 2: `alpha_{i-1} = 0` or `180 deg` gives `J_d_i = +-J_d_{i-1}`: consecutive
    /// axes are parallel. Makes `d_i` redundant.
    ParallelAxes {
        /// Joint `i` (>= 2).
        joint: u8,
        /// `alpha_{i-1} = 180 deg` (then `J_d_i = -J_d_{i-1}`).
        antiparallel: bool,
    },
    /// Table 1, row 3: with the paper's placement, `beta_i` turns about the `y_i` axis through
    /// the origin of frame `i`; when `alpha_i = +-90 deg` and `a_i = 0` that is axis `i+1`, so
    /// `J_theta_{i+1} = -+J_beta_i`. Makes `theta_{i+1}` redundant (`beta_i` is kept, as in
    /// the paper's list for the ZU18).
    BetaOnNextAxis {
        /// Joint `i` carrying the beta.
        joint: u8,
        /// Sign of `alpha_i` (`+1` for +90 deg).
        sign: i8,
    },
    /// With Hayati's placement, `beta_i` turns about a `y` axis through the foot of axis `i`;
    /// when `alpha_{i-1} = +-90 deg` and `a_{i-1} = 0` that is axis `i-1`, so
    /// `J_beta_i = +-J_theta_{i-1}`. Makes `beta_i` redundant.
    BetaOnPreviousAxis {
        /// Joint `i` carrying the beta.
        joint: u8,
    },
    /// With the paper's placement, `beta_N` turns the tool about the flange's `y` axis: its
    /// column `z_t J_x_t - x_t J_z_t` is a combination of the tool translations. Makes
    /// `beta_N` redundant.
    LastBeta {
        /// Number `N` of the last joint.
        last: u8,
    },
    /// Table 1, row 5: `x_t = y_t = 0` and `alpha_{N-1} = +-90 deg` give
    /// `J_alpha_{N-1} = -+(d_N + z_t) J_d_{N-1}`. Makes `alpha_{N-1}` redundant (`d_{N-1}`
    /// kept, as in the paper). Needs a revolute last joint.
    WristOffset {
        /// Number `N` of the last joint.
        last: u8,
        /// The coefficient `-+(d_N + z_t)` (mm per rad).
        lever: f64,
    },
    /// Table 1, row 6, with its relation corrected: `x_t = y_t = 0` and
    /// `alpha_{N-1} = +-90 deg` give
    /// `J_theta_{N-1} = +-((d_N + z_t) J_a_{N-1} - a_{N-1} J_d_N)`. The paper's table prints
    /// the relation with `alpha_{N-1}` and the choice with `d_{N-1}`; the columns show it is
    /// `a_{N-1}` (and its list removes `a5`). With `a_{N-1} = 0` this is the paper's row
    /// (`theta_{N-1}` duplicates `a_{N-1}`); otherwise `d_N` takes part too. Makes `a_{N-1}`
    /// redundant. Needs a revolute last joint and `d_N + z_t != 0`.
    WristTwist {
        /// Number `N` of the last joint.
        last: u8,
        /// `+-(d_N + z_t)` (mm per rad).
        lever: f64,
        /// Nominal `a_{N-1}` (mm).
        offset: f64,
    },
    /// A prismatic joint does not rotate: the translations `d_{i-1}`, `a_{i-1}`, `d_i`, `a_i`,
    /// `d_{i+1}` (and across consecutive prismatic joints, the next ones; the tool translations
    /// and `theta_N` when the chain ends in prismatic joints; the base translations when the
    /// chain starts with one) are fixed directions in frame `i-1`, and at most three of them
    /// are independent. Makes `param` redundant: it lies in the span of the earlier ones.
    PrismaticTranslations {
        /// First prismatic joint `i` of the run.
        joint: u8,
        /// The redundant translation.
        param: ParamId,
    },
    /// Prismatic joint `i` translates along `z_i`, which commutes with rotations about lines
    /// parallel to `z_i`: `theta_{i-1}` (when axis `i-1` is parallel to axis `i`),
    /// `theta_i` and `theta_{i+1}` (when axis `i+1` is parallel to axis `i`) then differ only
    /// by translations fixed in frame `i-1`, which the prismatic translations span. Makes
    /// `param` redundant: the later of two such rotations.
    PrismaticParallelRotation {
        /// The prismatic joint `i`.
        joint: u8,
        /// The redundant joint angle offset.
        param: ParamId,
    },
    /// The base pitch is `+-90 deg` (gimbal lock of the roll-pitch-yaw angles): roll and yaw
    /// turn about the same axis, `J_base_rz = +-J_base_rx`. Makes `base_rz` redundant. The
    /// base rotations then span only a plane, and a row-1 rotation (`alpha0`, else `theta1`)
    /// supplies the third direction.
    BaseGimbalLock,
    /// With a base transform, everything that happens before joint 1 moves is a rigid motion
    /// of the whole robot, which the six base parameters already span: `a0`, `alpha0`, `d1`,
    /// `theta1` (and a Hayati-placed `beta1`). Makes `param` redundant. In gimbal lock (see
    /// [`Rule::BaseGimbalLock`]) the first row-1 rotation outside the base rotations' plane
    /// is kept instead.
    Base {
        /// The redundant row-1 parameter.
        param: ParamId,
    },
    /// `c_N` turns joint `N` by `c_N tau_N`, so its column is `J_theta_N tau_N`; with the tool
    /// point on axis `N` ([`Rule::ToolOnLastAxis`]) that is zero. Makes `c_N` redundant.
    ComplianceOnLastAxis {
        /// Number `N` of the last joint.
        last: u8,
    },
    /// Axis 1 is parallel to gravity (both fixed in the robot base frame), so no weight has a
    /// moment about it: `tau_1 = 0` at every configuration, and so is the column of `c_1`.
    /// Makes `c_1` redundant.
    ComplianceVerticalAxis,
}

impl Rule {
    /// The parameter this rule makes redundant.
    pub fn param(&self) -> ParamId {
        let j = ParamId::joint;
        match *self {
            Rule::ToolRotation { param }
            | Rule::PrismaticTranslations { param, .. }
            | Rule::ToolOffAxis { param, .. }
            | Rule::PrismaticParallelRotation { param, .. }
            | Rule::Base { param } => param,
            Rule::ToolDepth { .. } => ParamId::global(ParamKind::ToolZ),
            Rule::BaseGimbalLock => ParamId::global(ParamKind::BaseRz),
            Rule::ToolOnLastAxis { last } => j(ParamKind::Theta, last),
            Rule::ParallelAxes { joint, .. } => j(ParamKind::D, joint),
            Rule::BetaOnNextAxis { joint, .. } => j(ParamKind::Theta, joint.saturating_add(1)),
            Rule::BetaOnPreviousAxis { joint } => j(ParamKind::Beta, joint),
            Rule::LastBeta { last } => j(ParamKind::Beta, last),
            Rule::WristOffset { last, .. } => j(ParamKind::Alpha, last),
            Rule::WristTwist { last, .. } => j(ParamKind::A, last),
            Rule::ComplianceOnLastAxis { last } => j(ParamKind::Compliance, last),
            Rule::ComplianceVerticalAxis => j(ParamKind::Compliance, 1),
        }
    }

    /// A short name of the rule (for tables).
    pub fn name(&self) -> &'static str {
        match self {
            Rule::ToolRotation { .. } => "tool rotation",
            Rule::ToolDepth { .. } => "tool depth",
            Rule::ToolOnLastAxis { .. } => "tool on last axis",
            Rule::ToolOffAxis { .. } => "tool off axis",
            Rule::ParallelAxes { .. } => "parallel axes",
            Rule::BetaOnNextAxis { .. } => "beta on next axis",
            Rule::BetaOnPreviousAxis { .. } => "beta on previous axis",
            Rule::LastBeta { .. } => "last beta",
            Rule::WristOffset { .. } => "wrist offset",
            Rule::WristTwist { .. } => "wrist twist",
            Rule::PrismaticTranslations { .. } => "prismatic translations",
            Rule::PrismaticParallelRotation { .. } => "prismatic parallel rotation",
            Rule::Base { .. } => "base",
            Rule::BaseGimbalLock => "base gimbal lock",
            Rule::ComplianceOnLastAxis { .. } => "compliance on last axis",
            Rule::ComplianceVerticalAxis => "vertical axis 1",
        }
    }
}

impl fmt::Display for Rule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.param();
        match *self {
            Rule::ToolRotation { .. } => write!(
                f,
                "{p} has no effect on the position: position measurements cannot see the tool orientation"
            ),
            Rule::ToolDepth { last } => write!(
                f,
                "{p} duplicates d{last}: both move the tool point along axis {last}"
            ),
            Rule::ToolOnLastAxis { last } => write!(
                f,
                "{p} has no effect on the position: the tool point lies on axis {last} (x_t = y_t = 0)"
            ),
            Rule::ToolOffAxis { last, param } => {
                let other = if param.kind == ParamKind::ToolY { "x_t" } else { "y_t" };
                write!(
                    f,
                    "{p} is a combination of theta{last} and {other}: the tool point is off axis {last}, so turning theta{last} moves it in the flange xy plane (J_theta{last} = -y_t J_x_t + x_t J_y_t)"
                )
            }
            Rule::ParallelAxes {
                joint,
                antiparallel,
            } => {
                let prev = joint.saturating_sub(1);
                write!(
                    f,
                    "{p} duplicates d{prev}: axes {prev} and {joint} are parallel (alpha{prev} = {} deg)",
                    if antiparallel { 180 } else { 0 }
                )
            }
            Rule::BetaOnNextAxis { joint, sign } => write!(
                f,
                "{p} duplicates beta{joint}: with the paper's placement beta{joint} turns about axis {} (alpha{joint} = {}90 deg, a{joint} = 0)",
                joint.saturating_add(1),
                if sign > 0 { "" } else { "-" }
            ),
            Rule::BetaOnPreviousAxis { joint } => write!(
                f,
                "{p} duplicates theta{}: with Hayati's placement beta{joint} turns about axis {} (alpha{} = +-90 deg, a{} = 0)",
                joint.saturating_sub(1),
                joint.saturating_sub(1),
                joint.saturating_sub(1),
                joint.saturating_sub(1)
            ),
            Rule::LastBeta { last } => write!(
                f,
                "{p} is a combination of x_t and z_t: with the paper's placement it turns the tool about the flange y axis, after joint {last} moves"
            ),
            Rule::WristOffset { last, lever } => write!(
                f,
                "{p} duplicates d{} (x {lever:.4} mm/rad): the tool point lies on axis {last} and axes {} and {last} are perpendicular",
                last.saturating_sub(1),
                last.saturating_sub(1)
            ),
            Rule::WristTwist {
                last,
                lever,
                offset,
            } => {
                let n1 = last.saturating_sub(1);
                if offset == 0.0 {
                    write!(
                        f,
                        "{p} duplicates theta{n1} (x {:.6} rad/mm): the tool point lies on axis {last}, axes {n1} and {last} are perpendicular and intersect (a{n1} = 0)",
                        1.0 / lever
                    )
                } else {
                    write!(
                        f,
                        "{p} is a combination of theta{n1} and d{last}: the tool point lies on axis {last} and axes {n1} and {last} are perpendicular"
                    )
                }
            }
            Rule::PrismaticTranslations { joint, .. } => write!(
                f,
                "{p} is a combination of other constant translations: joint {joint} is prismatic, so the translations around it are fixed directions in frame {} and at most three are independent",
                joint.saturating_sub(1)
            ),
            Rule::PrismaticParallelRotation { joint, .. } => write!(
                f,
                "{p} is a combination of a parallel joint rotation and constant translations: joint {joint} is prismatic, and rotations about lines parallel to its axis differ only by translations fixed in frame {}",
                joint.saturating_sub(1)
            ),
            Rule::BaseGimbalLock => write!(
                f,
                "{p} duplicates base_rx: the base pitch is +-90 deg, so base roll and yaw turn about the same axis"
            ),
            Rule::Base { .. } => write!(
                f,
                "{p} is absorbed by the base transform: before joint 1 moves, everything is a rigid motion of the whole robot"
            ),
            Rule::ComplianceOnLastAxis { last } => write!(
                f,
                "{p} has no effect on the position: it turns joint {last}, and the tool point lies on axis {last} (x_t = y_t = 0)"
            ),
            Rule::ComplianceVerticalAxis => write!(
                f,
                "{p} has no effect: axis 1 is parallel to gravity, so the gravity torque on joint 1 is zero at every configuration"
            ),
        }
    }
}

/// Tolerances on nominal values used to decide whether a rule's condition holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Tolerances {
    pub(crate) angle: f64,
    pub(crate) length: f64,
}

/// `a` equals `target` modulo a full turn, within `tol` (rad).
fn angle_is(a: f64, target: f64, tol: f64) -> bool {
    let mut d = libm::fmod(a - target, 2.0 * PI);
    if d > PI {
        d -= 2.0 * PI;
    } else if d < -PI {
        d += 2.0 * PI;
    }
    d.abs() <= tol
}

/// `+1` for +90 deg, `-1` for -90 deg, `0` otherwise.
fn right_angle(a: f64, tol: f64) -> i8 {
    if angle_is(a, FRAC_PI_2, tol) {
        1
    } else if angle_is(a, -FRAC_PI_2, tol) {
        -1
    } else {
        0
    }
}

/// The rules that apply to `model`, as `hits[k] = Some(rule)` for the parameter at index `k`
/// of `layout` (first applicable rule wins).
pub(crate) fn apply<const N: usize, const P: usize>(
    model: &MdhModel<N>,
    layout: &[ParamId; P],
    tol: Tolerances,
) -> [Option<Rule>; P] {
    let mut hits: [Option<Rule>; P] = [None; P];
    let index = |id: ParamId| layout.iter().position(|x| *x == id);
    let hit = |rule: Rule, hits: &mut [Option<Rule>; P]| {
        if let Some(k) = index(rule.param()) {
            if hits[k].is_none() {
                hits[k] = Some(rule);
            }
        }
    };
    if N == 0 {
        return hits;
    }
    let paper = model.beta_placement == BetaPlacement::Paper;
    let j = &model.joints;
    let beta_zero = |i: usize| j[i].beta.is_none_or(|b| b.abs() <= tol.angle);
    let last = N as u8;
    let ln = &j[N - 1];
    let t = &model.tool;

    // Tool rotations: always.
    for kind in [ParamKind::ToolRx, ParamKind::ToolRy, ParamKind::ToolRz] {
        hit(
            Rule::ToolRotation {
                param: ParamId::global(kind),
            },
            &mut hits,
        );
    }
    let last_beta_zero = !paper || beta_zero(N - 1);
    let on_axis = t.xyz[0].abs() <= tol.length && t.xyz[1].abs() <= tol.length && last_beta_zero;
    if on_axis {
        hit(Rule::ToolOnLastAxis { last }, &mut hits);
        hit(Rule::ComplianceOnLastAxis { last }, &mut hits);
    } else if last_beta_zero && ln.kind == JointKind::Revolute {
        let kind = if t.xyz[0].abs() > tol.length {
            ParamKind::ToolY
        } else {
            ParamKind::ToolX
        };
        hit(
            Rule::ToolOffAxis {
                last,
                param: ParamId::global(kind),
            },
            &mut hits,
        );
    }
    if last_beta_zero {
        hit(Rule::ToolDepth { last }, &mut hits);
    }
    if paper && ln.beta.is_some() {
        hit(Rule::LastBeta { last }, &mut hits);
    }
    // Compliance of joint 1 about a vertical axis: its gravity torque is zero. Axis 1 in the
    // robot base frame is Rx(alpha0) z (a beta on joint 1 would tilt it).
    let g = Vector3::from(model.gravity);
    let axis1 = rx(j[0].alpha) * Vector3::z();
    if j[0].kind == JointKind::Revolute
        && beta_zero(0)
        && g.norm() > 0.0
        && axis1.cross(&g).norm() <= tol.angle * g.norm()
    {
        hit(Rule::ComplianceVerticalAxis, &mut hits);
    }
    // Base: row 1 is a rigid motion of the whole robot.
    if let Some(base) = &model.base {
        let hayati_beta1 = !paper && j[0].beta.is_some();
        // Translations a0, d1: always in the span of the base translations.
        for kind in [ParamKind::A, ParamKind::D] {
            hit(
                Rule::Base {
                    param: ParamId::joint(kind, 1),
                },
                &mut hits,
            );
        }
        // Rotations: the base roll-pitch-yaw axes span space unless the pitch is +-90 deg.
        let (_, cp) = sin_cos(base.rpy[1]);
        let locked = cp.abs() <= tol.angle;
        let rb = rz(base.rpy[2]) * ry(base.rpy[1]) * rx(base.rpy[0]);
        let mut basis = [Vector3::<f64>::zeros(); 3];
        // Not locked: the base rotations span space, every row-1 rotation is absorbed.
        let mut nb = 3;
        if locked {
            hit(Rule::BaseGimbalLock, &mut hits);
            basis[0] = Vector3::z();
            basis[1] = rz(base.rpy[2]) * Vector3::y();
            nb = 2;
        }
        let ra = rb * rx(j[0].alpha);
        let mut members = [
            (ParamKind::Alpha, rb * Vector3::x()),
            (ParamKind::Beta, ra * Vector3::y()),
            (ParamKind::Theta, ra * Vector3::z()),
        ];
        if !hayati_beta1 {
            members[1].1 = Vector3::zeros();
        }
        for (kind, v) in members {
            if v == Vector3::zeros() {
                continue;
            }
            let mut w = v;
            for b in basis.iter().take(nb) {
                w -= b * b.dot(&w);
            }
            if nb >= 3 || crate::float::norm(&w) <= tol.angle {
                hit(
                    Rule::Base {
                        param: ParamId::joint(kind, 1),
                    },
                    &mut hits,
                );
            } else {
                basis[nb] = w / crate::float::norm(&w);
                nb += 1;
            }
        }
    }
    // Parallel consecutive axes.
    for i in 1..N {
        let cur = &j[i];
        let tilt_free = (!paper || beta_zero(i - 1)) && (paper || beta_zero(i));
        if !tilt_free {
            continue;
        }
        let antiparallel = angle_is(cur.alpha, PI, tol.angle);
        if angle_is(cur.alpha, 0.0, tol.angle) || antiparallel {
            hit(
                Rule::ParallelAxes {
                    joint: (i + 1) as u8,
                    antiparallel,
                },
                &mut hits,
            );
        }
    }
    // Beta on a neighbouring axis.
    for i in 0..N {
        if j[i].beta.is_none() {
            continue;
        }
        if paper && i + 1 < N {
            let next = &j[i + 1];
            let sign = right_angle(next.alpha, tol.angle);
            if sign != 0 && next.a.abs() <= tol.length && beta_zero(i) {
                hit(
                    Rule::BetaOnNextAxis {
                        joint: (i + 1) as u8,
                        sign,
                    },
                    &mut hits,
                );
            }
        }
        if !paper && i >= 1 {
            let cur = &j[i];
            if right_angle(cur.alpha, tol.angle) != 0 && cur.a.abs() <= tol.length {
                hit(
                    Rule::BetaOnPreviousAxis {
                        joint: (i + 1) as u8,
                    },
                    &mut hits,
                );
            }
        }
    }
    // Wrist: tool point on the last axis, last two axes perpendicular.
    if N >= 2 && on_axis && ln.kind == JointKind::Revolute {
        let sign = right_angle(ln.alpha, tol.angle);
        let hayati_tilt_free = paper || beta_zero(N - 1);
        let paper_tilt_free = !paper || beta_zero(N - 2);
        if sign != 0 && hayati_tilt_free && paper_tilt_free {
            let l = ln.d + t.xyz[2];
            hit(
                Rule::WristOffset {
                    last,
                    lever: -f64::from(sign) * l,
                },
                &mut hits,
            );
            if l.abs() > tol.length {
                let offset = if ln.a.abs() <= tol.length { 0.0 } else { ln.a };
                hit(
                    Rule::WristTwist {
                        last,
                        lever: f64::from(sign) * l,
                        offset,
                    },
                    &mut hits,
                );
            }
        }
    }
    prismatic(model, layout, tol, &mut hits);
    hits
}

/// The prismatic-translation rule, run by run of consecutive prismatic joints.
fn prismatic<const N: usize, const P: usize>(
    model: &MdhModel<N>,
    layout: &[ParamId; P],
    tol: Tolerances,
    hits: &mut [Option<Rule>; P],
) {
    let j = &model.joints;
    let index = |id: ParamId| layout.iter().position(|x| *x == id);
    let mut i = 0;
    while i < N {
        if j[i].kind != JointKind::Prismatic {
            i += 1;
            continue;
        }
        let first = i;
        let mut end = i;
        while end + 1 < N && j[end + 1].kind == JointKind::Prismatic {
            end += 1;
        }
        i = end + 1;
        // Betas change the frames; the rule is written for zero nominal beta.
        if j.iter()
            .any(|jt| jt.beta.is_some_and(|b| b.abs() > tol.angle))
        {
            continue;
        }
        // Members (parameter, direction in frame `first - 1`), in chain order. At most
        // 3 base + 1 + 2 per joint + 1 + 3 tool + 1 entries.
        let mut members: [(ParamId, Vector3<f64>); 32] =
            [(ParamId::global(ParamKind::ToolX), Vector3::zeros()); 32];
        let mut m = 0;
        let mut push = |id: ParamId, v: Vector3<f64>, m: &mut usize| {
            if *m < members.len() && index(id).is_some() {
                members[*m] = (id, v);
                *m += 1;
            }
        };
        if first == 0 && model.base.is_some() {
            for (k, kind) in [ParamKind::BaseX, ParamKind::BaseY, ParamKind::BaseZ]
                .into_iter()
                .enumerate()
            {
                let mut e = Vector3::zeros();
                e[k] = 1.0;
                push(ParamId::global(kind), e, &mut m);
            }
        }
        if first >= 1 {
            push(
                ParamId::joint(ParamKind::D, first as u8),
                Vector3::z(),
                &mut m,
            );
        }
        // Rotation of frame `k` in frame `first - 1`, walking the run.
        let mut r = Matrix3::identity();
        for k in first..=end {
            let n = (k + 1) as u8;
            push(ParamId::joint(ParamKind::A, n), r * Vector3::x(), &mut m);
            r *= rx(j[k].alpha) * rz(j[k].theta);
            push(ParamId::joint(ParamKind::D, n), r * Vector3::z(), &mut m);
        }
        if end + 1 < N {
            let n = (end + 2) as u8;
            push(ParamId::joint(ParamKind::A, n), r * Vector3::x(), &mut m);
            let z_next = r * rx(j[end + 1].alpha) * Vector3::z();
            push(ParamId::joint(ParamKind::D, n), z_next, &mut m);
        } else {
            // The run ends the chain: theta_N, whose effect `z_N x (R t)` is a constant
            // translation, then the tool translations (flange axes).
            let tool_t = Vector3::from(model.tool.xyz);
            let w = r * Vector3::z().cross(&tool_t);
            if crate::float::norm(&w) > tol.length && !paper_beta_last(model) {
                push(ParamId::joint(ParamKind::Theta, N as u8), w, &mut m);
            }
            for (k, kind) in [ParamKind::ToolX, ParamKind::ToolY, ParamKind::ToolZ]
                .into_iter()
                .enumerate()
            {
                let mut e = Vector3::zeros();
                e[k] = 1.0;
                push(ParamId::global(kind), r * e, &mut m);
            }
        }
        // Greedy span in chain order. A member claimed by an earlier rule is not named again,
        // but its direction stays in the span: its column is a combination of kept ones.
        let mut basis: [Vector3<f64>; 3] = [Vector3::zeros(); 3];
        let mut nb = 0;
        for &(id, v) in members.iter().take(m) {
            let Some(k) = index(id) else { continue };
            let mut w = v;
            for b in basis.iter().take(nb) {
                w -= b * b.dot(&w);
            }
            let dependent = crate::float::norm(&w) <= 1e-9 * crate::float::norm(&v).max(1.0);
            if hits[k].is_some() {
                if !dependent && nb < 3 {
                    basis[nb] = w / crate::float::norm(&w);
                    nb += 1;
                }
            } else if dependent {
                hits[k] = Some(Rule::PrismaticTranslations {
                    joint: (first + 1) as u8,
                    param: id,
                });
            } else if nb < 3 {
                basis[nb] = w / crate::float::norm(&w);
                nb += 1;
            }
        }
        // Rotations about lines parallel to a prismatic axis `z_k` commute with its
        // translation: theta_{k-1}, theta_k, theta_{k+1} (those whose axes are parallel to
        // `z_k`) differ only by translations fixed in frame `first - 1`, which the group spans.
        if nb == 3 {
            // Axis directions (frame `first - 1`) of joints first-1 ..= end+1.
            let mut axis = [Vector3::<f64>::zeros(); 34];
            let lo = first.saturating_sub(1);
            let hi = (end + 1).min(N - 1);
            let mut r = Matrix3::<f64>::identity();
            if first >= 1 {
                axis[0] = Vector3::z();
            }
            for k in first..=hi {
                r *= rx(j[k].alpha) * rz(j[k].theta);
                if k - lo < axis.len() {
                    axis[k - lo] = r * Vector3::z();
                }
            }
            for k in first..=end {
                let u = axis[k - lo];
                let mut seen = false;
                for c in k.saturating_sub(1)..=(k + 1).min(N - 1) {
                    if c < lo
                        || c - lo >= axis.len()
                        || crate::float::norm(&u.cross(&axis[c - lo])) > tol.angle
                    {
                        continue;
                    }
                    let id = ParamId::joint(ParamKind::Theta, (c + 1) as u8);
                    let Some(ix) = index(id) else { continue };
                    if !seen {
                        seen = true;
                    } else if hits[ix].is_none() {
                        hits[ix] = Some(Rule::PrismaticParallelRotation {
                            joint: (k + 1) as u8,
                            param: id,
                        });
                    }
                }
            }
        }
    }
}

fn paper_beta_last<const N: usize>(model: &MdhModel<N>) -> bool {
    model.beta_placement == BetaPlacement::Paper && N > 0 && model.joints[N - 1].beta.is_some()
}
