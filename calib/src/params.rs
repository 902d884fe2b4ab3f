//! Names, units and order of the entries of a parameter vector.
//!
//! # Layout
//!
//! A model with `N` joints has one parameter vector of length
//! `P = 4 N + (number of beta) + 6 + (6 if the base transform is on) + (number of compliance
//! terms)`, in this order:
//!
//! | block | entries (in order) | units |
//! |---|---|---|
//! | joint `i = 1..=N` | `a{i-1}`, `d{i}`, `alpha{i-1}`, `theta{i}`, then `beta{i}` if joint `i` has one | mm, mm, rad, rad, rad |
//! | tool | `x_t`, `y_t`, `z_t`, `rx_t`, `ry_t`, `rz_t` | mm, mm, mm, rad, rad, rad |
//! | base (optional) | `base_x`, `base_y`, `base_z`, `base_rx`, `base_ry`, `base_rz` | mm, mm, mm, rad, rad, rad |
//! | compliance (optional) | `c{j}` for each joint `j` with a compliance term, joint 1 first | rad per N m |
//!
//! The entries are absolute values (not deviations): the nominal vector holds the nominal MDH
//! table, an identified vector the calibrated one. `theta{i}` is the joint's constant offset
//! added to the joint value `q_i`. Internally lengths are millimetres and angles radians;
//! degrees appear only at the edges (tables, files, reports), through [`ParamId::to_display_unit`].

use core::fmt;

/// What a parameter is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ParamKind {
    /// Link length `a_{i-1}` (mm), along the x axis of frame `i-1`.
    A,
    /// Link offset `d_i` (mm), along the z axis of joint `i`.
    D,
    /// Link twist `alpha_{i-1}` (rad), about the x axis of frame `i-1`.
    Alpha,
    /// Joint angle offset `theta_i` (rad), about the z axis of joint `i`.
    Theta,
    /// Hayati's tilt `beta_i` (rad), about a y axis (see [`BetaPlacement`](crate::BetaPlacement)).
    Beta,
    /// Tool translation along the flange x axis (mm).
    ToolX,
    /// Tool translation along the flange y axis (mm).
    ToolY,
    /// Tool translation along the flange z axis (mm).
    ToolZ,
    /// Tool roll about x (rad), URDF `rpy` convention.
    ToolRx,
    /// Tool pitch about y (rad), URDF `rpy` convention.
    ToolRy,
    /// Tool yaw about z (rad), URDF `rpy` convention.
    ToolRz,
    /// Base translation along the measurement frame's x axis (mm).
    BaseX,
    /// Base translation along the measurement frame's y axis (mm).
    BaseY,
    /// Base translation along the measurement frame's z axis (mm).
    BaseZ,
    /// Base roll about x (rad), URDF `rpy` convention.
    BaseRx,
    /// Base pitch about y (rad), URDF `rpy` convention.
    BaseRy,
    /// Base yaw about z (rad), URDF `rpy` convention.
    BaseRz,
    /// Compliance `c_j` of revolute joint `j` (rad per N m): the joint turns by `c_j tau_j`
    /// under its gravity torque `tau_j` (see [`MdhModel`](crate::MdhModel)).
    Compliance,
}

impl ParamKind {
    /// `true` for angles (stored in rad), `false` for lengths (stored in mm).
    pub const fn is_angle(self) -> bool {
        matches!(
            self,
            ParamKind::Alpha
                | ParamKind::Theta
                | ParamKind::Beta
                | ParamKind::ToolRx
                | ParamKind::ToolRy
                | ParamKind::ToolRz
                | ParamKind::BaseRx
                | ParamKind::BaseRy
                | ParamKind::BaseRz
        )
    }

    /// `true` for the four MDH entries and beta, which belong to a joint.
    pub const fn is_joint(self) -> bool {
        matches!(
            self,
            ParamKind::A | ParamKind::D | ParamKind::Alpha | ParamKind::Theta | ParamKind::Beta
        )
    }

    /// `true` for the six tool entries.
    pub const fn is_tool(self) -> bool {
        matches!(
            self,
            ParamKind::ToolX
                | ParamKind::ToolY
                | ParamKind::ToolZ
                | ParamKind::ToolRx
                | ParamKind::ToolRy
                | ParamKind::ToolRz
        )
    }

    /// `true` for the six base entries.
    pub const fn is_base(self) -> bool {
        !self.is_joint() && !self.is_tool() && !self.is_compliance()
    }

    /// `true` for a joint's compliance `c_j` (rad per N m).
    pub const fn is_compliance(self) -> bool {
        matches!(self, ParamKind::Compliance)
    }

    /// The tool kinds in layout order.
    pub const TOOL: [ParamKind; 6] = [
        ParamKind::ToolX,
        ParamKind::ToolY,
        ParamKind::ToolZ,
        ParamKind::ToolRx,
        ParamKind::ToolRy,
        ParamKind::ToolRz,
    ];

    /// The base kinds in layout order.
    pub const BASE: [ParamKind; 6] = [
        ParamKind::BaseX,
        ParamKind::BaseY,
        ParamKind::BaseZ,
        ParamKind::BaseRx,
        ParamKind::BaseRy,
        ParamKind::BaseRz,
    ];
}

/// One entry of the layout: a kind and, for joint entries, the joint number.
///
/// `joint` is the 1-based number `i` of the joint the entry belongs to (`a_{i-1}` and
/// `alpha_{i-1}` belong to joint `i`, as in the MDH row `i`); it is 0 for tool and base entries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ParamId {
    /// What the entry is.
    pub kind: ParamKind,
    /// 1-based joint number for joint entries, 0 for tool and base entries.
    pub joint: u8,
}

impl ParamId {
    /// A joint entry of joint `joint` (1-based).
    pub const fn joint(kind: ParamKind, joint: u8) -> Self {
        ParamId { kind, joint }
    }

    /// A tool or base entry.
    pub const fn global(kind: ParamKind) -> Self {
        ParamId { kind, joint: 0 }
    }

    /// Unit of the stored value: `"mm"`, `"rad"` or `"rad/Nm"` (a compliance).
    pub const fn unit(self) -> &'static str {
        if self.kind.is_compliance() {
            "rad/Nm"
        } else if self.kind.is_angle() {
            "rad"
        } else {
            "mm"
        }
    }

    /// Unit used at the edges (tables, files): `"mm"`, `"deg"` or `"urad/Nm"` (a compliance,
    /// in micro-radians per N m: typical values are 1 to 100).
    pub const fn display_unit(self) -> &'static str {
        if self.kind.is_compliance() {
            "urad/Nm"
        } else if self.kind.is_angle() {
            "deg"
        } else {
            "mm"
        }
    }

    /// Converts a stored value (mm, rad, rad/Nm) to the display unit (mm, deg, urad/Nm).
    pub fn to_display_unit(self, value: f64) -> f64 {
        if self.kind.is_compliance() {
            value * 1e6
        } else if self.kind.is_angle() {
            value.to_degrees()
        } else {
            value
        }
    }

    /// Converts a value in the display unit (mm, deg, urad/Nm) to the stored unit (mm, rad,
    /// rad/Nm).
    pub fn from_display_unit(self, value: f64) -> f64 {
        if self.kind.is_compliance() {
            value * 1e-6
        } else if self.kind.is_angle() {
            value.to_radians()
        } else {
            value
        }
    }

    /// Parses a name as printed by `Display` (`"a0"`, `"theta6"`, `"beta3"`, `"z_t"`,
    /// `"base_rx"`, `"c2"`). Returns `None` for anything else.
    pub fn parse(name: &str) -> Option<Self> {
        let global = [
            ("x_t", ParamKind::ToolX),
            ("y_t", ParamKind::ToolY),
            ("z_t", ParamKind::ToolZ),
            ("rx_t", ParamKind::ToolRx),
            ("ry_t", ParamKind::ToolRy),
            ("rz_t", ParamKind::ToolRz),
            ("base_x", ParamKind::BaseX),
            ("base_y", ParamKind::BaseY),
            ("base_z", ParamKind::BaseZ),
            ("base_rx", ParamKind::BaseRx),
            ("base_ry", ParamKind::BaseRy),
            ("base_rz", ParamKind::BaseRz),
        ];
        if let Some(&(_, kind)) = global.iter().find(|(n, _)| *n == name) {
            return Some(ParamId::global(kind));
        }
        let split = name.find(|c: char| c.is_ascii_digit())?;
        let (prefix, digits) = name.split_at(split);
        if digits.len() > 3 || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        let n: u16 = digits.parse().ok()?;
        let (kind, joint) = match prefix {
            "a" => (ParamKind::A, n + 1),
            "alpha" => (ParamKind::Alpha, n + 1),
            "d" => (ParamKind::D, n),
            "theta" => (ParamKind::Theta, n),
            "beta" => (ParamKind::Beta, n),
            "c" => (ParamKind::Compliance, n),
            _ => return None,
        };
        if joint == 0 || joint > u16::from(u8::MAX) {
            return None;
        }
        Some(ParamId::joint(kind, joint as u8))
    }
}

impl fmt::Display for ParamId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let i = self.joint;
        let prev = i.saturating_sub(1);
        // `pad` so that width and alignment flags work in tables.
        let mut buf = NameBuf::default();
        {
            use core::fmt::Write as _;
            let w = &mut buf;
            match self.kind {
                ParamKind::A => write!(w, "a{prev}"),
                ParamKind::D => write!(w, "d{i}"),
                ParamKind::Alpha => write!(w, "alpha{prev}"),
                ParamKind::Theta => write!(w, "theta{i}"),
                ParamKind::Beta => write!(w, "beta{i}"),
                ParamKind::ToolX => w.write_str("x_t"),
                ParamKind::ToolY => w.write_str("y_t"),
                ParamKind::ToolZ => w.write_str("z_t"),
                ParamKind::ToolRx => w.write_str("rx_t"),
                ParamKind::ToolRy => w.write_str("ry_t"),
                ParamKind::ToolRz => w.write_str("rz_t"),
                ParamKind::BaseX => w.write_str("base_x"),
                ParamKind::BaseY => w.write_str("base_y"),
                ParamKind::BaseZ => w.write_str("base_z"),
                ParamKind::BaseRx => w.write_str("base_rx"),
                ParamKind::BaseRy => w.write_str("base_ry"),
                ParamKind::BaseRz => w.write_str("base_rz"),
                ParamKind::Compliance => write!(w, "c{i}"),
            }?;
        }
        f.pad(buf.as_str())
    }
}

/// A name on the stack (the longest name, `alpha254`, has 8 bytes).
#[derive(Default)]
struct NameBuf {
    bytes: [u8; 16],
    len: usize,
}

impl NameBuf {
    fn as_str(&self) -> &str {
        // Only `write_str` fills the buffer, with whole `&str`s.
        core::str::from_utf8(&self.bytes[..self.len]).unwrap_or("?")
    }
}

impl fmt::Write for NameBuf {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.len + s.len();
        if end > self.bytes.len() {
            return Err(fmt::Error);
        }
        self.bytes[self.len..end].copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// A parameter name as a caller gave it, kept by value for an error message: at most
/// [`ParamName::CAPACITY`] bytes, a longer name cut at a character boundary and shown with
/// `...` after it (errors are `Copy` and allocate nothing).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct ParamName {
    bytes: [u8; ParamName::CAPACITY],
    len: u8,
    truncated: bool,
}

impl ParamName {
    /// Bytes kept: every valid name (the longest, `alpha254`, has 8) and most typing mistakes.
    pub const CAPACITY: usize = 14;

    /// `name`, cut to [`CAPACITY`](Self::CAPACITY) bytes at a character boundary.
    pub fn new(name: &str) -> Self {
        let mut len = name.len().min(Self::CAPACITY);
        while !name.is_char_boundary(len) {
            len -= 1;
        }
        let mut bytes = [0; Self::CAPACITY];
        bytes[..len].copy_from_slice(&name.as_bytes()[..len]);
        ParamName {
            bytes,
            len: len as u8,
            truncated: len < name.len(),
        }
    }

    /// The name kept (without the `...` of a cut one).
    pub fn as_str(&self) -> &str {
        // `new` cut at a character boundary.
        core::str::from_utf8(&self.bytes[..usize::from(self.len)]).unwrap_or("?")
    }

    /// Whether the name given was longer than [`CAPACITY`](Self::CAPACITY) and was cut.
    pub fn is_truncated(&self) -> bool {
        self.truncated
    }
}

impl fmt::Display for ParamName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())?;
        if self.truncated {
            f.write_str("...")?;
        }
        Ok(())
    }
}

impl fmt::Debug for ParamName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "ParamName({:?}", self.as_str())?;
        if self.truncated {
            f.write_str(" truncated")?;
        }
        f.write_str(")")
    }
}

/// The names of a parameter layout, kept by value for an error message: for each joint kind
/// (`a`, `d`, `alpha`, `theta`, `beta`, `c`) the joints 1 to [`MAX_JOINTS`](Self::MAX_JOINTS) that
/// have it, and which tool and base entries exist. Any layout is kept exactly up to that joint;
/// `Display` lists the names, runs of three or more consecutive joints as `first-last`
/// (`a0-a5, d1-d6, ..., beta3, beta4, x_t, ...`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct LayoutNames {
    /// Per joint kind in [`JOINT_KINDS`] order, bit `i - 1` for joint `i`.
    joints: [u32; 6],
    /// Bit `k` for [`ParamKind::TOOL`]`[k]`, bit `6 + k` for [`ParamKind::BASE`]`[k]`.
    global: u16,
    /// Whether the layout has entries of joints above [`MAX_JOINTS`](Self::MAX_JOINTS).
    beyond: bool,
}

/// The kinds that belong to a joint, in the order they come in the layout (compliance after
/// the tool and base, but listed here by joint all the same).
const JOINT_KINDS: [ParamKind; 6] = [
    ParamKind::A,
    ParamKind::D,
    ParamKind::Alpha,
    ParamKind::Theta,
    ParamKind::Beta,
    ParamKind::Compliance,
];

impl LayoutNames {
    /// Highest joint number whose entries are kept (robots have far fewer joints).
    pub const MAX_JOINTS: u8 = 32;

    /// The names of `layout`.
    pub fn from_layout(layout: &[ParamId]) -> Self {
        let mut names = LayoutNames::default();
        for id in layout {
            if let Some(k) = JOINT_KINDS.iter().position(|&k| k == id.kind) {
                match id.joint {
                    0 => {}
                    j if j <= Self::MAX_JOINTS => names.joints[k] |= 1 << (j - 1),
                    _ => names.beyond = true,
                }
            } else if let Some(k) = ParamKind::TOOL.iter().position(|&k| k == id.kind) {
                names.global |= 1 << k;
            } else if let Some(k) = ParamKind::BASE.iter().position(|&k| k == id.kind) {
                names.global |= 1 << (6 + k);
            }
        }
        names
    }

    /// Whether `id` is one of the names (`false` for joints above
    /// [`MAX_JOINTS`](Self::MAX_JOINTS)).
    pub fn contains(&self, id: ParamId) -> bool {
        if let Some(k) = JOINT_KINDS.iter().position(|&k| k == id.kind) {
            (1..=Self::MAX_JOINTS).contains(&id.joint)
                && self.joints[k] & (1 << (id.joint - 1)) != 0
        } else if let Some(k) = ParamKind::TOOL.iter().position(|&k| k == id.kind) {
            self.global & (1 << k) != 0
        } else {
            let k = ParamKind::BASE.iter().position(|&k| k == id.kind);
            k.is_some_and(|k| self.global & (1 << (6 + k)) != 0)
        }
    }
}

impl fmt::Display for LayoutNames {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut first = true;
        let mut sep = |f: &mut fmt::Formatter<'_>| {
            let s = if first { "" } else { ", " };
            first = false;
            f.write_str(s)
        };
        for (k, &kind) in JOINT_KINDS.iter().enumerate() {
            // The layout's order: the tool and base come before compliance.
            if kind == ParamKind::Compliance {
                for (k, &kind) in ParamKind::TOOL.iter().chain(&ParamKind::BASE).enumerate() {
                    if self.global & (1 << k) != 0 {
                        sep(f)?;
                        write!(f, "{}", ParamId::global(kind))?;
                    }
                }
            }
            let bits = self.joints[k];
            let id = |j: u32| ParamId::joint(kind, j as u8);
            let mut j = 1;
            while j <= u32::from(Self::MAX_JOINTS) {
                if bits & (1 << (j - 1)) == 0 {
                    j += 1;
                    continue;
                }
                // The run of joints j..=last.
                let mut last = j;
                while last < u32::from(Self::MAX_JOINTS) && bits & (1 << last) != 0 {
                    last += 1;
                }
                if last - j >= 2 {
                    sep(f)?;
                    write!(f, "{}-{}", id(j), id(last))?;
                } else {
                    for i in j..=last {
                        sep(f)?;
                        write!(f, "{}", id(i))?;
                    }
                }
                j = last + 1;
            }
        }
        if self.beyond {
            sep(f)?;
            write!(f, "entries of joints above {}", Self::MAX_JOINTS)?;
        }
        if first {
            f.write_str("none")?;
        }
        Ok(())
    }
}

#[cfg(all(test, feature = "alloc"))]
mod tests {
    extern crate alloc;
    use super::*;
    use alloc::format;

    #[test]
    fn names_round_trip() {
        let ids = [
            ParamId::joint(ParamKind::A, 1),
            ParamId::joint(ParamKind::D, 1),
            ParamId::joint(ParamKind::Alpha, 5),
            ParamId::joint(ParamKind::Theta, 6),
            ParamId::joint(ParamKind::Beta, 3),
            ParamId::global(ParamKind::ToolZ),
            ParamId::global(ParamKind::BaseRy),
            ParamId::joint(ParamKind::Compliance, 2),
        ];
        let names = [
            "a0", "d1", "alpha4", "theta6", "beta3", "z_t", "base_ry", "c2",
        ];
        for (id, name) in ids.iter().zip(names) {
            assert_eq!(format!("{id}"), name);
            assert_eq!(ParamId::parse(name), Some(*id));
        }
        assert_eq!(format!("[{:>7}]", ids[0]), "[     a0]");
        for bad in ["", "a", "q1", "d0", "theta", "alpha1x", "x_t2", "d9999"] {
            assert_eq!(ParamId::parse(bad), None, "{bad}");
        }
    }

    #[test]
    fn units() {
        let alpha = ParamId::joint(ParamKind::Alpha, 2);
        assert_eq!(alpha.unit(), "rad");
        assert_eq!(alpha.display_unit(), "deg");
        assert!((alpha.to_display_unit(core::f64::consts::FRAC_PI_2) - 90.0).abs() < 1e-12);
        assert!((alpha.from_display_unit(90.0) - core::f64::consts::FRAC_PI_2).abs() < 1e-15);
        let d = ParamId::joint(ParamKind::D, 2);
        assert_eq!(d.unit(), "mm");
        assert_eq!(d.to_display_unit(3.5), 3.5);
    }
}

/// Up to [`ParamList::CAPACITY`] parameter names and the total count: the list an error
/// carries without allocating.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParamList {
    ids: [ParamId; ParamList::CAPACITY],
    len: u8,
    total: u16,
}

impl ParamList {
    /// Names kept; the others are counted.
    pub const CAPACITY: usize = 6;

    pub(crate) fn of<const P: usize>(layout: &[ParamId; P], mask: &[bool; P]) -> Self {
        let mut out = ParamList {
            ids: [ParamId::global(ParamKind::ToolX); Self::CAPACITY],
            len: 0,
            total: 0,
        };
        for (id, _) in layout.iter().zip(mask).filter(|(_, m)| **m) {
            if (out.len as usize) < Self::CAPACITY {
                out.ids[out.len as usize] = *id;
                out.len += 1;
            }
            out.total = out.total.saturating_add(1);
        }
        out
    }

    /// The names kept (the first [`CAPACITY`](Self::CAPACITY), layout order).
    pub fn ids(&self) -> &[ParamId] {
        &self.ids[..self.len as usize]
    }

    /// Number of parameters in the list, named or not.
    pub fn total(&self) -> usize {
        self.total as usize
    }
}

impl fmt::Display for ParamList {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, id) in self.ids().iter().enumerate() {
            if k > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{id}")?;
        }
        let more = self.total() - self.ids().len();
        if more > 0 {
            write!(f, " and {more} more")?;
        }
        Ok(())
    }
}
