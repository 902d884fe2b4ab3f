//! The meaning of the input: units, columns, angle ranges, beta only on parallel axes, the
//! number of joints, and the plausibility of the numbers in their units (`plausible.rs`; a
//! `urdf:` input is loaded and checked by `urdf.rs`). Every mistake becomes a
//! `syn::Error` on the offending token, naming the joint and the column, and all of them are
//! reported together.

use calib::{BetaPlacement, JointKind, MassPoint, MdhJoint, Pose6};
use syn::{Ident, LitStr};

use crate::model::{Cell, Errors, Item, Number, Robot, RobotInput, Table};
use crate::parse::KEYS;
use crate::plausible::{Guard, Units};

/// The largest number of joints the macro accepts (calib has compiled analyses up to it).
pub(crate) const MAX_DOF: usize = calib::dims::MAX_DISPATCH_DOF;

/// Tolerance (deg) for "alpha is 0 or 180": beta needs a nominally parallel pair of axes.
const PARALLEL_TOL_DEG: f64 = 1e-9;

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

    // Whether both units are known: the plausibility of numbers in an unknown unit is not checked.
    let mut units_known = true;
    let units = match find("units") {
        Some(Item::Units { length, angle, .. }) => {
            let (l, ln) = match length.to_string().as_str() {
                "mm" => (1.0, "mm"),
                "m" => (1000.0, "m"),
                other => {
                    units_known = false;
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
                    units_known = false;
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

    // The plausibility checks: on the file's numbers (URDF), and on the numbers written here
    // when their units are given and known.
    let allow = match find("allow") {
        Some(Item::Allow { checks, .. }) => checks.as_slice(),
        _ => &[],
    };
    let guard = Guard::new(allow, &mut errors);
    let written = if units.is_some() && units_known {
        guard
    } else {
        Guard::OFF
    };

    // Where beta goes; when not given: the paper's placement for a table, Hayati's for a URDF.
    let placement = match find("beta") {
        Some(Item::Beta { placement, .. }) => match placement.to_string().as_str() {
            "paper" => Some(BetaPlacement::Paper),
            "hayati" => Some(BetaPlacement::Hayati),
            other => {
                errors.push(
                    placement.span(),
                    format!("unknown beta placement `{other}`: expected `paper` (the paper's eq. 1) or `hayati`"),
                );
                None
            }
        },
        _ => None,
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
        for (n, entry) in values.iter().zip(["x", "y", "z", "rx", "ry", "rz"]) {
            let place = format!("`{key}`, `{entry}`");
            if entry.starts_with('r') {
                written.degrees(&place, *n, u, errors);
            } else {
                written.length(
                    n.span,
                    &place,
                    n.value * u.length,
                    &format!("{} {}", n.value, u.length_name),
                    u.length_cause(),
                    errors,
                );
            }
        }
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
    if let (Some(item), Some(_)) = (find("joint_names"), urdf) {
        errors.push(
            item.key().span(),
            "`joint_names` belongs to a `table` input: a `urdf` input has the joint names of the file",
        );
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
                written,
                &mut errors,
            );
            let n = joints.len();
            let joint_names = match find("joint_names") {
                Some(Item::Names { key, names }) => {
                    check_joint_names(key, names, t.rows.len(), &mut errors)
                }
                _ => None,
            };
            Some(Robot {
                joints,
                tool: tool.unwrap_or_default(),
                base,
                placement: placement.unwrap_or(BetaPlacement::Paper),
                joint_names: joint_names
                    .unwrap_or_else(|| (1..=n).map(|i| format!("joint{i}")).collect()),
                source: "an inline MDH table".to_string(),
                files: Vec::new(),
            })
        }
        (None, Some(Item::Str { value, .. })) => {
            if units.is_none() && (tool.is_some() || find("tool").is_some()) {
                errors.push(
                    input.name.span(),
                    "missing `units: <mm|m>, <deg|rad>;` (the units of the tool)",
                );
            }
            if let Some(b) = find("base") {
                errors.push(
                    b.key().span(),
                    "a URDF gives its own base; choose the chain with `base_link` instead",
                );
            }
            let link = |key: &str| match find(key) {
                Some(Item::Str { value, .. }) => Some(value),
                _ => None,
            };
            crate::urdf::load(
                value,
                manifest_dir,
                crate::urdf::Links {
                    base: link("base_link"),
                    tip: link("tip_link"),
                },
                placement.unwrap_or(BetaPlacement::Hayati),
                tool,
                guard,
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

/// The names of `joint_names`, one per row of the table, each non-empty and unique; `None`
/// (with the errors) otherwise.
fn check_joint_names(
    key: &Ident,
    names: &[LitStr],
    rows: usize,
    errors: &mut Errors,
) -> Option<Vec<String>> {
    let before = errors.len();
    if names.len() != rows {
        // On the first name too many, or on the key when names are missing.
        let span = names.get(rows).map_or(key.span(), LitStr::span);
        errors.push(
            span,
            format!(
                "`joint_names` has {}, the table has {}",
                counted(names.len(), "name"),
                counted(rows, "joint")
            ),
        );
    }
    let values: Vec<String> = names.iter().map(LitStr::value).collect();
    for (i, (lit, name)) in names.iter().zip(&values).enumerate() {
        let joint = i + 1;
        if name.is_empty() {
            errors.push(
                lit.span(),
                format!("joint {joint}, `joint_names`: the name is empty"),
            );
        } else if let Some(first) = values[..i].iter().position(|n| n == name) {
            errors.push(
                lit.span(),
                format!(
                    "joint {joint}, `joint_names`: `{name}` is already the name of joint {}",
                    first + 1
                ),
            );
        }
    }
    (errors.len() == before).then_some(values)
}

/// "1 name", "6 names".
fn counted(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}

/// Known columns and whether they are required. `mass` (kg) and `com_x`, `com_y`, `com_z`
/// (the centre of mass in link frame i, table length unit) come together, for compliance models.
const COLUMNS: [(&str, bool); 11] = [
    ("type", false),
    ("a", true),
    ("d", true),
    ("alpha", true),
    ("theta", true),
    ("beta", false),
    ("range", true),
    ("mass", false),
    ("com_x", false),
    ("com_y", false),
    ("com_z", false),
];

fn check_table(t: &Table, u: Units, guard: Guard, errors: &mut Errors) -> Vec<MdhJoint> {
    // Header: known, unique, complete.
    let mut col: [Option<usize>; COLUMNS.len()] = [None; COLUMNS.len()];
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
                    "unknown column `{name}`: expected `type`, `a`, `d`, `alpha`, `theta`, `beta`, `range`, `mass`, `com_x`, `com_y`, `com_z`"
                ),
            ),
        }
    }
    for (k, (name, required)) in COLUMNS.iter().enumerate() {
        if *required && col[k].is_none() {
            errors.push(t.key.span(), format!("the table has no column `{name}`"));
        }
    }
    let has_mass = col[7..].iter().map(Option::is_some).collect::<Vec<_>>();
    if has_mass.contains(&true) && has_mass.contains(&false) {
        errors.push(
            t.key.span(),
            "columns `mass`, `com_x`, `com_y` and `com_z` come together: the table has only some of them",
        );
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
                        check_angle(joint, name, *n, u, guard, errors);
                        n.value * u.angle
                    } else {
                        guard.length(
                            n.span,
                            &format!("joint {joint}, column `{name}`"),
                            n.value * u.length,
                            &format!("{} {}", n.value, u.length_name),
                            u.length_cause(),
                            errors,
                        );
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
                check_angle(joint, "beta", *n, u, guard, errors);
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
                if kind == JointKind::Revolute {
                    let place = format!("joint {joint}, column `range`");
                    for n in [lo, hi] {
                        guard.degrees(&place, *n, u, errors);
                        if u.angle_name == "rad" {
                            let cause = format!("written under `units: {}, rad`", u.length_name);
                            guard.limit(n.span, &place, n.value, &cause, errors);
                        }
                    }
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
        let mass = check_mass(joint, &cell, u, errors);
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
    }
    joints
}

/// The `mass`, `com_x`, `com_y`, `com_z` cells of a row (columns 7 to 10): all numbers (a mass
/// >= 0 kg, the centre of mass in link frame i), or all `_` (no mass known).
fn check_mass<'a>(
    joint: usize,
    cell: &impl Fn(usize) -> Option<&'a Cell>,
    u: Units,
    errors: &mut Errors,
) -> Option<MassPoint> {
    let cells: Vec<&Cell> = (7..COLUMNS.len()).filter_map(cell).collect();
    if cells.len() < 4 || cells.iter().all(|c| matches!(c, Cell::Absent(_))) {
        return None;
    }
    let mut v = [0.0; 4];
    for (k, c) in cells.iter().enumerate() {
        let name = COLUMNS[7 + k].0;
        match c {
            Cell::Number(n) if k > 0 || n.value >= 0.0 => v[k] = n.value,
            Cell::Number(n) => {
                errors.push(
                    n.span,
                    format!("joint {joint}, column `mass`: {} kg is negative", n.value),
                );
            }
            c => errors.push(
                c.span(),
                format!(
                    "joint {joint}, column `{name}`: expected a number, or `_` in all four mass columns (no mass known)"
                ),
            ),
        }
    }
    Some(MassPoint {
        mass: v[0],
        com: [v[1] * u.length, v[2] * u.length, v[3] * u.length],
    })
}

/// Nominal angles must lie in one turn around zero: [-180, 180] deg or [-pi, pi] rad, and under
/// `deg` not look like radians.
fn check_angle(joint: usize, column: &str, n: Number, u: Units, guard: Guard, errors: &mut Errors) {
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
    guard.degrees(&format!("joint {joint}, column `{column}`"), n, u, errors);
}

#[cfg(test)]
mod tests {
    use super::*;
    use syn::parse_quote;

    fn errors_of(input: RobotInput) -> String {
        errors_of_check(check(&input, None))
    }

    /// The errors of an input whose `urdf` path is relative to `dir`.
    fn errors_of_in(input: RobotInput, dir: &str) -> String {
        errors_of_check(check(&input, Some(dir)))
    }

    fn errors_of_check(checked: Result<Robot, syn::Error>) -> String {
        match checked {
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
    fn joint_names_name_the_joints() {
        let input: RobotInput = parse_quote! {
            struct Arm;
            units: mm, deg;
            table {
                a, d, alpha, theta, range;
                0, 100, 0, 0, -170..170;
                0, 0, 90, 0, -170..170;
            }
            joint_names: "joint_1", "joint_2",;
        };
        let r = check(&input, None).map_err(|e| e.to_string()).unwrap();
        assert_eq!(r.joint_names, ["joint_1", "joint_2"]);

        // Without the statement: `joint1`, `joint2`, ... as before.
        let input: RobotInput = parse_quote! {
            struct Arm;
            units: mm, deg;
            table {
                a, d, alpha, theta, range;
                0, 100, 0, 0, -170..170;
                0, 0, 90, 0, -170..170;
            }
        };
        let r = check(&input, None).map_err(|e| e.to_string()).unwrap();
        assert_eq!(r.joint_names, ["joint1", "joint2"]);
    }

    #[test]
    fn joint_names_count_must_match_the_table() {
        let e = errors_of(parse_quote! {
            struct Arm;
            units: mm, deg;
            table {
                a, d, alpha, theta, range;
                0, 100, 0, 0, -170..170;
                0, 0, 90, 0, -170..170;
                0, 0, 0, 0, -170..170;
            }
            joint_names: "joint_1", "joint_2";
        });
        assert_eq!(e, "`joint_names` has 2 names, the table has 3 joints");

        let e = errors_of(parse_quote! {
            struct Arm;
            units: mm, deg;
            table {
                a, d, alpha, theta, range;
                0, 100, 0, 0, -170..170;
            }
            joint_names: "joint_1", "joint_2";
        });
        assert_eq!(e, "`joint_names` has 2 names, the table has 1 joint");
    }

    #[test]
    fn joint_names_must_be_non_empty_and_distinct() {
        let e = errors_of(parse_quote! {
            struct Arm;
            units: mm, deg;
            table {
                a, d, alpha, theta, range;
                0, 100, 0, 0, -170..170;
                0, 0, 90, 0, -170..170;
                0, 0, 0, 0, -170..170;
                0, 0, 0, 0, -170..170;
            }
            joint_names: "joint_1", "", "joint_1", "joint_1";
        });
        assert_eq!(
            e,
            "joint 2, `joint_names`: the name is empty\n\
             joint 3, `joint_names`: `joint_1` is already the name of joint 1\n\
             joint 4, `joint_names`: `joint_1` is already the name of joint 1"
        );
    }

    #[test]
    fn joint_names_do_not_go_with_a_urdf() {
        let e = errors_of_in(
            parse_quote! {
                struct Arm;
                urdf: "arm_in_millimetres.urdf";
                allow: long_lengths;
                joint_names: "joint_1", "joint_2";
            },
            FIXTURES,
        );
        assert_eq!(
            e,
            "`joint_names` belongs to a `table` input: a `urdf` input has the joint names of the file"
        );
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
    fn lengths_beyond_20_m_are_errors_unless_allowed() {
        let e = errors_of(parse_quote! {
            struct Mm;
            units: m, deg;
            table {
                a, d, alpha, theta, range;
                0, 142.65, 0, 0, -170..170;
                20, -510, 90, 0, -170..170;
            }
            tool: 0, 0, 20.5, 0, 0, 0;
            base: -25, 0, 0, 0, 0, 0;
        });
        assert!(
            e.contains("joint 1, column `d`: 142.65 m is beyond the 20 m bound on lengths, likely a unit mistake (millimetres written under `units: m`?); add `allow: long_lengths;` if it is meant"),
            "{e}"
        );
        assert!(e.contains("joint 2, column `d`: -510 m is beyond"), "{e}");
        assert!(e.contains("`tool`, `z`: 20.5 m is beyond"), "{e}");
        assert!(e.contains("`base`, `x`: -25 m is beyond"), "{e}");
        // 20 m itself is within the bound.
        assert!(!e.contains("column `a`"), "{e}");
        assert_eq!(e.lines().count(), 4, "{e}");

        let e = errors_of(parse_quote! {
            struct Typo;
            units: mm, deg;
            table {
                a, d, alpha, theta, range;
                40000, 0, 0, 0, -170..170;
            }
        });
        assert!(
            e.contains("joint 1, column `a`: 40000 mm is beyond the 20 m bound on lengths, likely a unit mistake (a smaller unit than millimetres, or a typo?)"),
            "{e}"
        );

        let input: RobotInput = parse_quote! {
            struct Long;
            units: m, deg;
            allow: long_lengths;
            table {
                a, d, alpha, theta, range;
                0, 142.65, 0, 0, -170..170;
            }
            tool: 0, 0, 25, 0, 0, 0;
        };
        let r = check(&input, None).map_err(|e| e.to_string()).unwrap();
        assert_eq!(r.joints[0].d, 142_650.0);
        assert_eq!(r.tool.xyz[2], 25_000.0);
    }

    #[test]
    fn radian_like_angles_under_deg_are_errors_unless_allowed() {
        let e = errors_of(parse_quote! {
            struct Rad;
            units: mm, deg;
            table {
                a, d, alpha, theta, beta, range;
                0, 100, 0, -3.1416, _, -170..170;
                0, 0, 1.5708, 0, _, -1.5708..1.5708;
                0, 0, 0, 0, 3.1405, -170..170;
                0, 0, 0, 0, 3.1427, -170..170;
            }
            tool: 0, 0, 15, 0, 0, 1.57;
        });
        assert!(
            e.contains("joint 2, column `alpha`: 1.5708 is within 0.001 of pi/2, which looks like radians written under `units: mm, deg`; write degrees (pi/2 rad = 90 deg), or add `allow: radian_like_angles;` if 1.5708 deg is meant"),
            "{e}"
        );
        assert!(
            e.contains("joint 1, column `theta`: -3.1416 is within 0.001 of -pi, which looks like radians written under `units: mm, deg`; write degrees (-pi rad = -180 deg)"),
            "{e}"
        );
        assert!(
            e.contains("joint 2, column `range`: -1.5708 is within 0.001 of -pi/2"),
            "{e}"
        );
        assert!(
            e.contains("joint 2, column `range`: 1.5708 is within 0.001 of pi/2"),
            "{e}"
        );
        assert!(
            e.contains("`tool`, `rz`: 1.57 is within 0.001 of pi/2"),
            "{e}"
        );
        // 3.1405 and 3.1427 are just beyond 1e-3 of pi.
        assert!(!e.contains("column `beta`"), "{e}");
        assert_eq!(e.lines().count(), 5, "{e}");

        // The same numbers under `rad` are radians indeed.
        let e = errors_of(parse_quote! {
            struct Rad;
            units: mm, rad;
            table {
                a, d, alpha, theta, range;
                0, 100, 1.5708, -3.1415, -1.5708..1.5708;
            }
        });
        assert_eq!(e, "");

        let input: RobotInput = parse_quote! {
            struct Small;
            units: mm, deg;
            allow: radian_like_angles;
            table {
                a, d, alpha, theta, range;
                0, 100, 1.5708, 0, -170..170;
            }
        };
        let r = check(&input, None).map_err(|e| e.to_string()).unwrap();
        #[allow(clippy::approx_constant)] // 1.5708 deg, as written
        let written = 1.5708_f64;
        assert_eq!(r.joints[0].alpha, written.to_radians());
    }

    #[test]
    fn limits_beyond_4_pi_under_rad_are_errors_unless_allowed() {
        let e = errors_of(parse_quote! {
            struct Deg;
            units: mm, rad;
            table {
                type, a, d, alpha, theta, range;
                R, 0, 100, 0, 0, -360..360;
                R, 0, 0, 0, 0, -12.5..12.5;
                P, 0, 0, 0, 0, 0..400;
            }
        });
        assert!(
            e.contains("joint 1, column `range`: limit -360 is beyond 4 pi (12.566, two turns), which looks like degrees written under `units: mm, rad`; write radians, or add `allow: degree_like_limits;` if it is meant"),
            "{e}"
        );
        assert!(
            e.contains("joint 1, column `range`: limit 360 is beyond"),
            "{e}"
        );
        // 12.5 rad is within two turns; a prismatic range is a length.
        assert_eq!(e.lines().count(), 2, "{e}");

        let input: RobotInput = parse_quote! {
            struct Turns;
            units: mm, rad;
            allow: degree_like_limits;
            table {
                a, d, alpha, theta, range;
                0, 100, 0, 0, -20..20;
            }
        };
        let r = check(&input, None).map_err(|e| e.to_string()).unwrap();
        assert_eq!(r.joints[0].limits, [-20.0, 20.0]);
    }

    #[test]
    fn allow_names_are_checked() {
        let e = errors_of(parse_quote! {
            struct A;
            units: mm, deg;
            allow: long_lengths, big_angles,;
            table {
                a, d, alpha, theta, range;
                0, 100, 0, 0, -170..170;
            }
        });
        assert_eq!(
            e,
            "unknown check `big_angles` in `allow`: expected one of `long_lengths`, `radian_like_angles`, `degree_like_limits`"
        );
    }

    #[test]
    fn numbers_in_unknown_or_missing_units_are_not_judged() {
        let e = errors_of(parse_quote! {
            struct A;
            units: cm, grad;
            table {
                a, d, alpha, theta, range;
                0, 100000, 1.5708, 0, -360..360;
            }
        });
        assert_eq!(e.lines().count(), 2, "{e}");
        let e = errors_of(parse_quote! {
            struct A;
            table {
                a, d, alpha, theta, range;
                0, 100000, 1.5708, 0, -360..360;
            }
        });
        assert!(e.starts_with("missing `units"), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }

    /// The workspace's fixture directory, as the manifest directory a `urdf` path is relative to.
    const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fixtures");

    #[test]
    fn urdf_lengths_in_mm_are_errors_unless_allowed() {
        let e = errors_of_in(
            parse_quote! {
                struct Mm;
                urdf: "arm_in_millimetres.urdf";
            },
            FIXTURES,
        );
        assert!(
            e.contains("URDF `arm_in_millimetres.urdf`, joint `joint1` (MDH row 1), `d`: 142.65 m is beyond the 20 m bound on lengths, likely a unit mistake (millimetres in the file, whose lengths are metres? or nearly parallel axes whose common normal lies far away?); add `allow: long_lengths;` if it is meant"),
            "{e}"
        );
        assert!(
            e.contains("joint `joint2` (MDH row 2), `a`: 510 m is beyond"),
            "{e}"
        );
        assert!(
            e.contains("the tool (tip link `tool0`), `z`: 100 m is beyond"),
            "{e}"
        );
        assert_eq!(e.lines().count(), 3, "{e}");

        let input: RobotInput = parse_quote! {
            struct Mm;
            urdf: "arm_in_millimetres.urdf";
            allow: long_lengths;
        };
        let r = check(&input, Some(FIXTURES))
            .map_err(|e| e.to_string())
            .unwrap();
        assert_eq!(r.joints[0].d, 142_650.0);
    }

    #[test]
    fn urdf_limits_in_degrees_are_errors_unless_allowed() {
        let e = errors_of_in(
            parse_quote! {
                struct Deg;
                urdf: "arm_limits_in_degrees.urdf";
            },
            FIXTURES,
        );
        assert!(
            e.contains("URDF `arm_limits_in_degrees.urdf`, joint `joint1`: limit -360 is beyond 4 pi (12.566, two turns), which looks like degrees in the file, whose angles are radians; write radians, or add `allow: degree_like_limits;` if it is meant"),
            "{e}"
        );
        assert!(e.contains("joint `joint2`: limit 120 is beyond"), "{e}");
        assert_eq!(e.lines().count(), 4, "{e}");

        let input: RobotInput = parse_quote! {
            struct Deg;
            urdf: "arm_limits_in_degrees.urdf";
            allow: degree_like_limits;
        };
        let r = check(&input, Some(FIXTURES))
            .map_err(|e| e.to_string())
            .unwrap();
        assert_eq!(r.joints[0].limits, [-360.0, 360.0]);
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
