//! The `robot!` macro of calib: an MDH table written inline, or a URDF file, read at compile time
//! into a robot type whose sizes are constants and whose kinematics are specialised to it.
//!
//! # Grammar
//!
//! ```text
//! robot! {
//!     /// Doc comments and attributes go on the generated type.
//!     pub struct Name;
//!     units: <mm | m>, <deg | rad>;        // units of every number below (required for a table)
//!     beta: <paper | hayati>;              // where Ry(beta) goes (default: paper for a table,
//!                                          // hayati for a URDF)
//!     table {                              // one of `table` or `urdf`
//!         type, a, d, alpha, theta, beta, range;   // header: the columns, in any order
//!         R,    0, 142.65, 0, 0, _, -360..360;     // one row per joint, `;` ends it
//!         ...
//!     }
//!     joint_names: "joint_1", "joint_2", ...;
//!                                          // optional, one per row (default: joint1, ...):
//!                                          // the vendor's names, so files match its tools
//!     tool: x, y, z, rx, ry, rz;           // flange to tool point (default: zeros)
//!     base: x, y, z, rx, ry, rz;           // optional measurement-frame-to-base transform
//!     allow: long_lengths, radian_like_angles, degree_like_limits;
//!                                          // optional: plausibility checks turned off
//! }
//! ```
//!
//! or, from a URDF (the path relative to the crate's manifest directory; cargo rebuilds when the
//! file changes):
//!
//! ```text
//! robot! {
//!     pub struct Name;
//!     urdf: "urdf/robot.urdf";
//!     base_link: "world";                  // the serial chain's ends (default: the root link
//!     tip_link: "Link_6";                  // and the leaf with the most moving joints)
//!     beta: hayati;
//!     allow: long_lengths, degree_like_limits;   // optional, as for a table
//! }
//! ```
//!
//! Columns: `a` (`a_{i-1}`), `d` (`d_i`), `alpha` (`alpha_{i-1}`), `theta` (`theta_i` offset) and
//! `range` (`lower..upper`, in the angle unit for revolute joints and the length unit for
//! prismatic ones) are required; `type` (`R` revolute or `P` prismatic, default `R`) and `beta`
//! (a number where the joint has Hayati's beta, `_` where it has none) are optional. Cells are
//! numeric literals. Nominal angles lie in one turn around zero (`[-180, 180]` deg). A beta is
//! accepted only where the axis is nominally parallel to the previous one
//! (`alpha_{i-1}` = 0 or 180 deg). At most 8 joints (`calib::dims::MAX_DISPATCH_DOF`).
//!
//! `joint_names` (string literals, one per row, non-empty and distinct) names the joints in
//! `JOINT_NAMES` and the generated docs, as the vendor's URDF names them, so that the CSV columns
//! and the model and URDF files written for the robot line up with the vendor's tools. A `urdf`
//! input has the names of its file and takes no `joint_names`.
//!
//! For joint compliance (`calib::MdhJoint::mass`), the optional columns `mass` (kg) and `com_x`,
//! `com_y`, `com_z` (the centre of mass in MDH link frame i, after `T_i`, in the length unit)
//! come together; a row writes `_` in all four where its link's mass is not known. A URDF's
//! `<inertial>`s give the same data.
//!
//! Mistakes are compile errors on the offending cell that name the joint and the column
//! (``joint 3, column `beta`: ...``), all reported in one pass.
//!
//! # Plausibility of the numbers
//!
//! Numbers that are valid but implausible in their unit are compile errors too: they are far
//! more often a unit mistake than a robot, and a model built on them would be calibrated all the
//! same. Each error says which unit mistake it suspects; each check is turned off by its name in
//! `allow: name, ...;`:
//!
//! - **Lengths** (`long_lengths`): a length beyond 20 m in absolute value: `a`, `d`, and x, y, z
//!   of `tool` and `base`; for a URDF, the converted `a`, `d`, tool and base. The largest serial
//!   arms reach about 4 m, while every length over 20 mm written in mm under `units: m` (or
//!   in a URDF, whose lengths are metres) is beyond it.
//! - **Radians under `deg`** (`radian_like_angles`): under `units: ..., deg`, an angle within
//!   1e-3 of pi/2 or pi in absolute value (`1.5708`, `-3.1416`): `alpha`, `theta`, `beta`, the
//!   limits of a revolute joint's `range`, and rx, ry, rz of `tool` and `base`. Such numbers are
//!   not plausible nominal degrees; they are what pi/2 and pi look like.
//! - **Degrees under `rad`** (`degree_like_limits`): under `units: ..., rad`, and in a URDF, a
//!   revolute joint limit beyond 4 pi (two turns) in absolute value. Joints turn a turn or two
//!   each way at most (+-2 pi is common), while every limit of 13 deg or more written in degrees
//!   is beyond it.
//!
//! Prismatic `range` limits are travels, not link lengths, and are not bounded; a URDF's unlimited
//! `continuous` joints are not either. For a URDF the error is on the path and names the URDF
//! joint. Numbers whose unit is missing or unknown are not judged (that error comes first).
//!
//! # What it generates
//!
//! A `Copy` type `Name` with constants `DOF`, `PARAM_COUNT`, `PARAM_NAMES`, `NOMINAL`,
//! `JOINT_LIMITS`, `JOINT_NAMES` and `MODEL`, constructors `new()` (nominal) and
//! `with_params(&x)`, and an implementation of `calib::Kinematics<DOF, PARAM_COUNT>`, so every
//! solver of calib works with it. The kinematics are calib's kernels specialised to this robot's
//! structure.
//!
//! The redundancy analysis of `calib::redundancy` runs at expansion time on the nominal model
//! (default options: 200 seeded configurations inside the joint limits) and is emitted as
//! constants: `RANK`, `IDENTIFIABLE` (mask in layout order), `IDENTIFIABLE_INDICES`,
//! `REDUNDANT` (name and reason of each redundant parameter) and `CONDITION_NUMBER`, plus
//! `identifiable_jacobian(&q)`, the `3 x RANK` identification Jacobian of the identifiable set.
//! The type's docs list the MDH table, the parameters and the analysis.
//!
//! # Example
//!
//! ```
//! use calib::Kinematics;
//!
//! calib_macros::robot! {
//!     /// The JAKA ZU18 of the paper's Table 2.
//!     pub struct Zu18;
//!     units: mm, deg;
//!     beta: paper;
//!     table {
//!         a,   d,       alpha, theta, beta, range;
//!         0,   142.65,  0,     0,     _,    -360..360;
//!         0,   -181.65, 90,    0,     _,    -85..265;
//!         510, 0,       0,     0,     0,    -175..175;
//!         400, 27.65,   0,     0,     0,    -85..265;
//!         0,   115,     90,    0,     _,    -360..360;
//!         0,   103.5,   -90,   0,     _,    -360..360;
//!     }
//!     joint_names: "joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6";
//!     tool: 0, 0, 15, 0, 0, 0;
//! }
//!
//! assert_eq!(Zu18::PARAM_COUNT, 32);
//! assert_eq!(Zu18::PARAM_NAMES[12], "beta3");
//! assert_eq!(Zu18::JOINT_NAMES[5], "joint_6");
//! let robot = Zu18::new();
//! let p = robot.position(&calib::nalgebra::SVector::<f64, 6>::zeros());
//! assert!((p - calib::nalgebra::Vector3::new(910.0, 35.5, 27.65)).norm() < 1e-9);
//! ```

mod analysis;
mod check;
mod expand;
mod model;
mod parse;
mod plausible;
mod urdf;

use proc_macro::TokenStream;

/// Generates a robot type from an MDH table or a URDF file; see the crate docs for the grammar.
#[proc_macro]
pub fn robot(input: TokenStream) -> TokenStream {
    let input = syn::parse_macro_input!(input as model::RobotInput);
    let manifest_dir = std::env::var("CARGO_MANIFEST_DIR").ok();
    let checked = check::check(&input, manifest_dir.as_deref()).and_then(|robot| {
        let params = calib::layout_entries(&robot.joints, &robot.tool, robot.base.as_ref()).count();
        let analysis = analysis::run(&robot, params).map_err(|msg| {
            syn::Error::new(
                input.name.span(),
                format!("redundancy analysis failed: {msg}"),
            )
        })?;
        Ok((robot, analysis))
    });
    match checked {
        Ok((robot, analysis)) => expand::expand(&input, &robot, &analysis).into(),
        Err(e) => {
            // Still declare the type, so that code using it does not pile up further errors.
            let name = &input.name;
            let vis = &input.vis;
            let err = e.to_compile_error();
            quote::quote!(#err #vis struct #name;).into()
        }
    }
}
