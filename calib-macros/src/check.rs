//! The meaning of the input: units, columns, angle ranges, beta only on parallel axes, the
//! number of joints. Every mistake becomes a `syn::Error` on the offending token, naming the
//! joint and the column, and all of them are reported together.

use calib::{BetaPlacement, JointKind, MdhJoint, Pose6};
use proc_macro2::Span;

use crate::model::{Cell, Item, Number, RobotInput, Table};
use crate::parse::KEYS;

/// The largest number of joints the macro accepts (calib has compiled analyses up to it).
pub(crate) const MAX_DOF: usize = calib::dims::MAX_DISPATCH_DOF;

/// Tolerance (deg) for "alpha is 0 or 180": beta needs a nominally parallel pair of axes.
const PARALLEL_TOL_DEG: f64 = 1e-9;

/// A checked robot description, in calib's units (mm, rad).
pub(crate) struct Robot {
    pub(crate) joints: Vec<MdhJoint>,
    pub(crate) tool: Pose6,
    pub(crate) base: Option<Pose6>,
    pub(crate) placement: BetaPlacement,
    /// Joint names (URDF joints), or `joint1`, ... for a table.
    pub(crate) joint_names: Vec<String>,
    /// Where the model came from, for the generated docs.
    pub(crate) source: String,
    /// Files the expansion read (emitted as `include_bytes!` so that Cargo rebuilds).
    pub(crate) files: Vec<String>,
}

/// Collects errors so that one expansion reports every mistake.
#[derive(Default)]
pub(crate) struct Errors(Vec<syn::Error>);

impl Errors {
    pub(crate) fn push(&mut self, span: Span, msg: impl core::fmt::Display) {
        self.0.push(syn::Error::new(span, msg));
    }
    pub(crate) fn into_result(self) -> Result<(), syn::Error> {
        let mut it = self.0.into_iter();
        match it.next() {
            None => Ok(()),
            Some(mut first) => {
                for e in it {
                    first.combine(e);
                }
                Err(first)
            }
        }
    }
}

#[derive(Clone, Copy)]
struct Units {
    /// mm per length unit.
    length: f64,
    /// rad per angle unit.
    angle: f64,
    angle_name: &'static str,
    length_name: &'static str,
}

/// Checks the input and builds the robot, or returns every error found.
pub(crate) fn check(input: &RobotInput, manifest_dir: Option<&str>) -> Result<Robot, syn::Error> {
    let mut errors = Errors::default();
    // At most one of each key.
    let mut seen: Vec<String> = Vec::new();
    for item in &input.items {
        let k = item.key().to_string();
        if seen.contains(&k) {
            errors.push(item.key().span(), format!("`{k}` is given twice"));
        }
        seen.push(k);
    }
    let find = |name: &str| input.items.iter().find(|i| *i.key() == name);

    let units = match find("units") {
        Some(Item::Units { length, angle, .. }) => {
            let (l, ln) = match length.to_string().as_str() {
                "mm" => (1.0, "mm"),
                "m" => (1000.0, "m"),
                other => {
                    errors.push(
                        length.span(),
                        format!("unknown length unit `{other}`: expected `mm` or `m`"),
                    );
                    (1.0, "mm")
                }
            };
            let (a, an) = match angle.to_string().as_str() {
                "deg" => (core::f64::consts::PI / 180.0, "deg"),
                "rad" => (1.0, "rad"),
                other => {
                    errors.push(
                        angle.span(),
                        format!("unknown angle unit `{other}`: expected `deg` or `rad`"),
                    );
                    (1.0, "rad")
                }
            };
            Some(Units {
                length: l,
                angle: a,
                length_name: ln,
                angle_name: an,
            })
        }
        _ => None,
    };

    let placement = match find("beta") {
        Some(Item::Beta { placement, .. }) => match placement.to_string().as_str() {
            "paper" => BetaPlacement::Paper,
            "hayati" => BetaPlacement::Hayati,
            other => {
                errors.push(
                    placement.span(),
                    format!("unknown beta placement `{other}`: expected `paper` (the paper's eq. 1) or `hayati`"),
                );
                BetaPlacement::Paper
            }
        },
        _ => BetaPlacement::Paper,
    };

    let transform = |key: &str, errors: &mut Errors, units: Option<Units>| -> Option<Pose6> {
        let Some(Item::Transform { key: k, values }) = find(key) else {
            return None;
        };
        if values.len() != 6 {
            errors.push(
                k.span(),
                format!(
                    "`{key}` takes 6 numbers (x, y, z, rx, ry, rz), found {}",
                    values.len()
                ),
            );
            return None;
        }
        let u = units?;
        let v: Vec<f64> = values.iter().map(|n| n.value).collect();
        Some(Pose6 {
            xyz: [v[0] * u.length, v[1] * u.length, v[2] * u.length],
            rpy: [v[3] * u.angle, v[4] * u.angle, v[5] * u.angle],
        })
    };
    let tool = transform("tool", &mut errors, units);
    let base = transform("base", &mut errors, units);

    let table = input.items.iter().find_map(|i| match i {
        Item::Table(t) => Some(t),
        _ => None,
    });
    let urdf = find("urdf");
    for key in ["base_link", "tip_link"] {
        if let (Some(item), None) = (find(key), urdf) {
            errors.push(
                item.key().span(),
                format!("`{key}` belongs to a `urdf` input"),
            );
        }
    }

    let robot = match (table, urdf) {
        (Some(t), None) => {
            if units.is_none() {
                errors.push(
                    input.name.span(),
                    "missing `units: <mm|m>, <deg|rad>;` (the units of the table, tool and base)",
                );
            }
            let joints = check_table(
                t,
                units.unwrap_or(Units {
                    length: 1.0,
                    angle: 1.0,
                    length_name: "mm",
                    angle_name: "rad",
                }),
                &mut errors,
            );
            let n = joints.len();
            Some(Robot {
                joints,
                tool: tool.unwrap_or_default(),
                base,
                placement,
                joint_names: (1..=n).map(|i| format!("joint{i}")).collect(),
                source: "an inline MDH table".to_string(),
                files: Vec::new(),
            })
        }
        (None, Some(Item::Str { value, .. })) => {
            let base_link = match find("base_link") {
                Some(Item::Str { value, .. }) => Some(value.value()),
                _ => None,
            };
            let tip_link = match find("tip_link") {
                Some(Item::Str { value, .. }) => Some(value.value()),
                _ => None,
            };
            crate::parse::urdf::load(
                value,
                manifest_dir,
                base_link.as_deref(),
                tip_link.as_deref(),
                placement,
                tool,
                &mut errors,
            )
        }
        (Some(t), Some(u)) => {
            errors.push(
                u.key().span(),
                "give either a `table` or a `urdf`, not both",
            );
            errors.push(t.key.span(), "give either a `table` or a `urdf`, not both");
            None
        }
        _ => {
            errors.push(
                input.name.span(),
                format!("missing the robot: add a `table {{ ... }}` or `urdf: \"file.urdf\";` (keys: {KEYS})"),
            );
            None
        }
    };
    errors.into_result()?;
    robot.ok_or_else(|| syn::Error::new(input.name.span(), "invalid robot description"))
}

/// Known columns and whether they are required.
const COLUMNS: [(&str, bool); 7] = [
    ("type", false),
    ("a", true),
    ("d", true),
    ("alpha", true),
    ("theta", true),
    ("beta", false),
    ("range", true),
];

fn check_table(t: &Table, u: Units, errors: &mut Errors) -> Vec<MdhJoint> {
    // Header: known, unique, complete.
    let mut col: [Option<usize>; 7] = [None; 7];
    for (i, h) in t.header.iter().enumerate() {
        let name = h.to_string();
        match COLUMNS.iter().position(|(c, _)| *c == name) {
            Some(k) if col[k].is_some() => {
                errors.push(h.span(), format!("column `{name}` appears twice in the header"))
            }
            Some(k) => col[k] = Some(i),
            None => errors.push(
                h.span(),
                format!(
                    "unknown column `{name}`: expected `type`, `a`, `d`, `alpha`, `theta`, `beta`, `range`"
                ),
            ),
        }
    }
    for (k, (name, required)) in COLUMNS.iter().enumerate() {
        if *required && col[k].is_none() {
            errors.push(t.key.span(), format!("the table has no column `{name}`"));
        }
    }
    if t.rows.is_empty() {
        errors.push(t.key.span(), "the table has no joints");
    }
    if t.rows.len() > MAX_DOF {
        errors.push(
            t.rows[MAX_DOF].span,
            format!("{} joints: at most {MAX_DOF} are supported", t.rows.len()),
        );
    }
    let width = t.header.len();
    let mut joints = Vec::new();
    for (r, row) in t.rows.iter().enumerate() {
        let joint = r + 1;
        if row.cells.len() != width {
            let span = row.cells.get(width).map_or(row.span, Cell::span);
            errors.push(
                span,
                format!(
                    "joint {joint}: this row has {} cells, the header has {width} columns",
                    row.cells.len()
                ),
            );
            continue;
        }
        let cell = |k: usize| col[k].map(|i| &row.cells[i]);
        let kind = match cell(0) {
            None => JointKind::Revolute,
            Some(Cell::Word(w)) if w == "R" || w == "revolute" => JointKind::Revolute,
            Some(Cell::Word(w)) if w == "P" || w == "prismatic" => JointKind::Prismatic,
            Some(c) => {
                errors.push(
                    c.span(),
                    format!(
                        "joint {joint}, column `type`: expected `R` (revolute) or `P` (prismatic)"
                    ),
                );
                JointKind::Revolute
            }
        };
        let number = |k: usize, angle: bool, errors: &mut Errors| -> f64 {
            let name = COLUMNS[k].0;
            match cell(k) {
                Some(Cell::Number(n)) => {
                    if angle {
                        check_angle(joint, name, *n, u, errors);
                        n.value * u.angle
                    } else {
                        n.value * u.length
                    }
                }
                Some(c) => {
                    errors.push(
                        c.span(),
                        format!("joint {joint}, column `{name}`: expected a number"),
                    );
                    0.0
                }
                None => 0.0,
            }
        };
        let a = number(1, false, errors);
        let d = number(2, false, errors);
        let alpha = number(3, true, errors);
        let theta = number(4, true, errors);
        let beta = match cell(5) {
            None | Some(Cell::Absent(_)) => None,
            Some(Cell::Number(n)) => {
                check_angle(joint, "beta", *n, u, errors);
                // Beta models the tilt between nominally parallel axes i-1 and i.
                let alpha_deg = alpha.to_degrees();
                let off = (alpha_deg.rem_euclid(180.0)).min(180.0 - alpha_deg.rem_euclid(180.0));
                if off > PARALLEL_TOL_DEG {
                    let prev = joint - 1;
                    errors.push(
                        n.span,
                        format!(
                            "joint {joint}, column `beta`: beta is for an axis parallel to the previous one, but alpha{prev} = {alpha_deg} deg (expected 0 or 180); write `_`"
                        ),
                    );
                }
                Some(n.value * u.angle)
            }
            Some(c) => {
                errors.push(
                    c.span(),
                    format!("joint {joint}, column `beta`: expected a number or `_` (no beta)"),
                );
                None
            }
        };
        let limits = match cell(6) {
            Some(Cell::Range(lo, hi)) => {
                if lo.value > hi.value {
                    errors.push(
                        lo.span,
                        format!(
                            "joint {joint}, column `range`: lower limit {} is above upper limit {}",
                            lo.value, hi.value
                        ),
                    );
                }
                let scale = match kind {
                    JointKind::Revolute => u.angle,
                    JointKind::Prismatic => u.length,
                };
                [lo.value * scale, hi.value * scale]
            }
            Some(c) => {
                errors.push(
                    c.span(),
                    format!(
                        "joint {joint}, column `range`: expected `lower..upper` in {}",
                        match kind {
                            JointKind::Revolute => u.angle_name,
                            JointKind::Prismatic => u.length_name,
                        }
                    ),
                );
                [0.0, 0.0]
            }
            None => [0.0, 0.0],
        };
        joints.push(MdhJoint {
            kind,
            a,
            d,
            alpha,
            theta,
            beta,
            limits,
        });
    }
    joints
}

/// Nominal angles must lie in one turn around zero: [-180, 180] deg or [-pi, pi] rad.
fn check_angle(joint: usize, column: &str, n: Number, u: Units, errors: &mut Errors) {
    let limit = if u.angle_name == "deg" {
        180.0
    } else {
        core::f64::consts::PI
    };
    if n.value.abs() > limit {
        errors.push(
            n.span,
            format!(
                "joint {joint}, column `{column}`: expected {} in [-{limit}, {limit}], found {}",
                if u.angle_name == "deg" {
                    "degrees"
                } else {
                    "radians"
                },
                n.value
            ),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use syn::parse_quote;

    fn errors_of(input: RobotInput) -> String {
        match check(&input, None) {
            Ok(_) => String::new(),
            Err(e) => e
                .into_iter()
                .map(|e| e.to_string())
                .collect::<Vec<_>>()
                .join("\n"),
        }
    }

    #[test]
    fn zu18_table_checks_out() {
        let input: RobotInput = parse_quote! {
            pub struct Zu18;
            units: mm, deg;
            beta: paper;
            table {
                a, d, alpha, theta, beta, range;
                0, 142.65, 0, 0, _, -360..360;
                0, -181.65, 90, 0, _, -85..265;
                510, 0, 0, 0, 0, -175..175;
                400, 27.65, 0, 0, 0, -85..265;
                0, 115, 90, 0, _, -360..360;
                0, 103.5, -90, 0, _, -360..360;
            }
            tool: 0, 0, 15, 0, 0, 0;
        };
        let robot = check(&input, None).map_err(|e| e.to_string()).unwrap();
        assert_eq!(robot.joints.len(), 6);
        assert_eq!(robot.joints[1].d, -181.65);
        assert!((robot.joints[1].alpha - core::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert_eq!(robot.joints[2].beta, Some(0.0));
        assert_eq!(robot.tool.xyz, [0.0, 0.0, 15.0]);
    }

    #[test]
    fn all_errors_reported_together() {
        let e = errors_of(parse_quote! {
            struct Bad;
            units: cm, deg;
            table {
                a, d, alpha, theta, beta, range, colour;
                0, 1, 0, 0, _, -1..1, 0;
                0, 1, 90, 0, 0, -1..1, 0;
                0, 1, 270, 0, _, -1..1;
            }
        });
        assert!(e.contains("unknown length unit `cm`"), "{e}");
        assert!(e.contains("unknown column `colour`"), "{e}");
        assert!(
            e.contains("joint 2, column `beta`: beta is for an axis parallel"),
            "{e}"
        );
        assert!(e.contains("joint 3: this row has 6 cells"), "{e}");
    }

    #[test]
    fn metres_and_radians_convert() {
        let input: RobotInput = parse_quote! {
            struct M;
            units: m, rad;
            table {
                type, a, d, alpha, theta, range;
                P, 0.5, 0.1, 0, 0, 0..0.3;
            }
        };
        let r = check(&input, None).map_err(|e| e.to_string()).unwrap();
        assert_eq!(r.joints[0].kind, JointKind::Prismatic);
        assert_eq!(r.joints[0].a, 500.0);
        assert_eq!(r.joints[0].limits, [0.0, 300.0]);
    }
}
