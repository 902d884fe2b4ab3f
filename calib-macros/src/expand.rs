//! Code generation: the robot type, its constants, its `Kinematics` implementation and docs.
//!
//! The kinematics are calib's own kernels (`MdhChain`) instantiated with a `ConstStructure`
//! that carries this robot's shape as constants, so the compiler specialises them to the robot
//! (no branches on joint kinds or beta) without a second implementation of the mathematics.

use calib::{layout_entries, BetaPlacement, JointKind, ParamId};
use proc_macro2::TokenStream;
use quote::quote;

use crate::analysis::Analysis;
use crate::model::Robot;
use crate::model::RobotInput;

/// A float as a token: a suffixed literal, or `f64::INFINITY` / `NEG_INFINITY`.
pub(crate) fn lit_f64(v: f64) -> TokenStream {
    if v == f64::INFINITY {
        quote!(::core::f64::INFINITY)
    } else if v == f64::NEG_INFINITY {
        quote!(::core::f64::NEG_INFINITY)
    } else if v.is_nan() {
        quote!(::core::f64::NAN)
    } else if v.is_sign_negative() {
        let lit = proc_macro2::Literal::f64_suffixed(-v);
        quote!(-#lit)
    } else {
        let lit = proc_macro2::Literal::f64_suffixed(v);
        quote!(#lit)
    }
}

fn pose6(p: &calib::Pose6) -> TokenStream {
    let xyz = p.xyz.map(lit_f64);
    let rpy = p.rpy.map(lit_f64);
    quote!(::calib::Pose6 { xyz: [#(#xyz),*], rpy: [#(#rpy),*] })
}

/// The whole expansion for a checked robot.
pub(crate) fn expand(input: &RobotInput, robot: &Robot, analysis: &Analysis) -> TokenStream {
    let name = &input.name;
    let vis = &input.vis;
    let attrs = &input.attrs;
    let n = robot.joints.len();
    let entries: Vec<(ParamId, f64)> =
        layout_entries(&robot.joints, &robot.tool, robot.base.as_ref()).collect();
    let p = entries.len();

    let param_names: Vec<String> = entries.iter().map(|(id, _)| id.to_string()).collect();
    let nominal: Vec<TokenStream> = entries.iter().map(|(_, v)| lit_f64(*v)).collect();
    let limits: Vec<TokenStream> = robot
        .joints
        .iter()
        .map(|j| {
            let (lo, hi) = (lit_f64(j.limits[0]), lit_f64(j.limits[1]));
            quote!([#lo, #hi])
        })
        .collect();
    let joint_names = &robot.joint_names;

    let joints: Vec<TokenStream> = robot
        .joints
        .iter()
        .map(|j| {
            let kind = match j.kind {
                JointKind::Revolute => quote!(::calib::JointKind::Revolute),
                JointKind::Prismatic => quote!(::calib::JointKind::Prismatic),
            };
            let (a, d, alpha, theta) = (lit_f64(j.a), lit_f64(j.d), lit_f64(j.alpha), lit_f64(j.theta));
            let beta = match j.beta {
                Some(b) => {
                    let b = lit_f64(b);
                    quote!(::core::option::Option::Some(#b))
                }
                None => quote!(::core::option::Option::None),
            };
            let (lo, hi) = (lit_f64(j.limits[0]), lit_f64(j.limits[1]));
            // Link masses (a URDF's `<inertial>`s, or the table's mass columns) for compliance.
            let mass = match j.mass {
                Some(m) => {
                    let (kg, [x, y, z]) = (lit_f64(m.mass), m.com.map(lit_f64));
                    quote!(::core::option::Option::Some(::calib::MassPoint { mass: #kg, com: [#x, #y, #z] }))
                }
                None => quote!(::core::option::Option::None),
            };
            quote!(::calib::MdhJoint { kind: #kind, a: #a, d: #d, alpha: #alpha, theta: #theta, beta: #beta, limits: [#lo, #hi], mass: #mass, compliance: ::core::option::Option::None })
        })
        .collect();
    let tool = pose6(&robot.tool);
    let base = match &robot.base {
        Some(b) => {
            let b = pose6(b);
            quote!(::core::option::Option::Some(#b))
        }
        None => quote!(::core::option::Option::None),
    };
    let hayati = robot.placement == BetaPlacement::Hayati;
    let placement = if hayati {
        quote!(::calib::BetaPlacement::Hayati)
    } else {
        quote!(::calib::BetaPlacement::Paper)
    };
    let prismatic_bits: u32 = robot
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| j.kind == JointKind::Prismatic)
        .map(|(i, _)| 1u32 << i)
        .sum();
    let beta_bits: u32 = robot
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| j.beta.is_some())
        .map(|(i, _)| 1u32 << i)
        .sum();
    let has_base = robot.base.is_some();
    let structure =
        quote!(::calib::__private::ConstStructure<#prismatic_bits, #beta_bits, #hayati, #has_base>);
    let includes = robot.files.iter().map(|f| {
        quote!(
            const _: &[u8] = include_bytes!(#f);
        )
    });
    let mut docs = docs(robot, &entries);
    docs.extend(analysis_docs(analysis));
    let rank = analysis.rank;
    let kept = &analysis.kept;
    let kept_indices: Vec<usize> = kept
        .iter()
        .enumerate()
        .filter(|(_, k)| **k)
        .map(|(i, _)| i)
        .collect();
    let redundant_count = analysis.redundant.len();
    let redundant = analysis.redundant.iter().map(|(n, r)| quote!((#n, #r)));
    let condition = lit_f64(analysis.condition_number);

    quote! {
        #(#attrs)*
        #(#[doc = #docs])*
        #[derive(Clone, Copy, Debug)]
        #vis struct #name {
            chain: ::calib::__private::MdhChain<#n, #p, #structure>,
        }

        // Exact values written out in full (90 deg is 1.5707963267948966f64).
        #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
        impl #name {
            /// Number of joints.
            pub const DOF: usize = #n;
            /// Length of the parameter vector.
            pub const PARAM_COUNT: usize = #p;
            /// Name of each parameter vector entry, in layout order.
            pub const PARAM_NAMES: [&'static str; #p] = [#(#param_names),*];
            /// The nominal parameter vector (mm, rad).
            pub const NOMINAL: [f64; #p] = [#(#nominal),*];
            /// Joint limits `[lower, upper]` (rad for revolute joints, mm for prismatic ones).
            pub const JOINT_LIMITS: [[f64; 2]; #n] = [#(#limits),*];
            /// Joint names (the URDF's; for a table its `joint_names`, or `joint1`, `joint2`, ...).
            pub const JOINT_NAMES: [&'static str; #n] = [#(#joint_names),*];
            /// The nominal model.
            pub const MODEL: ::calib::MdhModel<#n> = ::calib::MdhModel {
                joints: [#(#joints),*],
                tool: #tool,
                base: #base,
                beta_placement: #placement,
                payload: ::core::option::Option::None,
                gravity: [0.0, 0.0, -::calib::STANDARD_GRAVITY],
            };

            /// Numerical rank of the position identification Jacobian at the nominal model
            /// (the redundancy analysis, run when the macro expanded).
            pub const RANK: usize = #rank;
            /// The identifiable set in layout order (`true` = kept, `RANK` entries).
            pub const IDENTIFIABLE: [bool; #p] = [#(#kept),*];
            /// Layout indices of the identifiable parameters, ascending.
            pub const IDENTIFIABLE_INDICES: [usize; #rank] = [#(#kept_indices),*];
            /// Each redundant parameter with the reason (a named rule of the paper's Table 1,
            /// or the numerical check).
            pub const REDUNDANT: [(&'static str, &'static str); #redundant_count] = [#(#redundant),*];
            /// Condition number of the identifiable set's unit-scaled Jacobian.
            pub const CONDITION_NUMBER: f64 = #condition;

            /// Tool position and the `3 x RANK` identification Jacobian of the identifiable set
            /// (the columns of [`IDENTIFIABLE_INDICES`](Self::IDENTIFIABLE_INDICES)).
            #[inline]
            pub fn identifiable_jacobian(
                &self,
                q: &::calib::JointVector<#n>,
            ) -> (
                ::calib::__private::nalgebra::Vector3<f64>,
                ::calib::__private::nalgebra::SMatrix<f64, 3, #rank>,
            ) {
                let (p, j) = ::calib::Kinematics::position_jacobian(self, q);
                let reduced = ::calib::__private::nalgebra::SMatrix::<f64, 3, #rank>::from_fn(|r, c| {
                    j[(r, Self::IDENTIFIABLE_INDICES[c])]
                });
                (p, reduced)
            }

            /// The robot at its nominal parameters.
            pub fn new() -> Self {
                // The model was checked when the macro expanded: counts, finiteness, structure.
                Self {
                    chain: ::calib::__private::MdhChain::new_unchecked(
                        Self::MODEL,
                        ::calib::__private::ConstStructure,
                    ),
                }
            }

            /// The robot at the parameter vector `x` (mm, rad); rejects NaN and infinity.
            pub fn with_params(x: &::calib::ParamVector<#p>) -> ::core::result::Result<Self, ::calib::Error> {
                let mut robot = Self::new();
                ::calib::Kinematics::set_params(&mut robot, x)?;
                ::core::result::Result::Ok(robot)
            }

            /// The model at the current parameter vector.
            pub fn model(&self) -> &::calib::MdhModel<#n> {
                self.chain.model()
            }
        }

        impl ::core::default::Default for #name {
            fn default() -> Self {
                Self::new()
            }
        }

        impl ::calib::Kinematics<#n, #p> for #name {
            #[inline]
            fn layout(&self) -> &[::calib::ParamId; #p] {
                ::calib::Kinematics::layout(&self.chain)
            }
            #[inline]
            fn params(&self) -> ::calib::ParamVector<#p> {
                ::calib::Kinematics::params(&self.chain)
            }
            #[inline]
            fn set_params(&mut self, x: &::calib::ParamVector<#p>) -> ::core::result::Result<(), ::calib::Error> {
                ::calib::Kinematics::set_params(&mut self.chain, x)
            }
            #[inline]
            fn joint_limits(&self) -> [[f64; 2]; #n] {
                Self::JOINT_LIMITS
            }
            #[inline]
            fn position(&self, q: &::calib::JointVector<#n>) -> ::calib::__private::nalgebra::Vector3<f64> {
                ::calib::Kinematics::position(&self.chain, q)
            }
            #[inline]
            fn pose(&self, q: &::calib::JointVector<#n>) -> ::calib::__private::nalgebra::IsometryMatrix3<f64> {
                ::calib::Kinematics::pose(&self.chain, q)
            }
            #[inline]
            fn position_jacobian(
                &self,
                q: &::calib::JointVector<#n>,
            ) -> (::calib::__private::nalgebra::Vector3<f64>, ::calib::PositionJacobian<#p>) {
                ::calib::Kinematics::position_jacobian(&self.chain, q)
            }
            #[inline]
            fn position_jacobian_into(
                &self,
                q: &::calib::JointVector<#n>,
                jac: &mut ::calib::PositionJacobian<#p>,
            ) -> ::calib::__private::nalgebra::Vector3<f64> {
                ::calib::Kinematics::position_jacobian_into(&self.chain, q, jac)
            }
            #[inline]
            fn pose_jacobian(
                &self,
                q: &::calib::JointVector<#n>,
            ) -> (::calib::__private::nalgebra::IsometryMatrix3<f64>, ::calib::PoseJacobian<#p>) {
                ::calib::Kinematics::pose_jacobian(&self.chain, q)
            }
            #[inline]
            fn pose_jacobian_into(
                &self,
                q: &::calib::JointVector<#n>,
                jac: &mut ::calib::PoseJacobian<#p>,
            ) -> ::calib::__private::nalgebra::IsometryMatrix3<f64> {
                ::calib::Kinematics::pose_jacobian_into(&self.chain, q, jac)
            }
            #[inline]
            fn joint_jacobian(
                &self,
                q: &::calib::JointVector<#n>,
            ) -> (::calib::__private::nalgebra::IsometryMatrix3<f64>, ::calib::JointJacobian<#n>) {
                ::calib::Kinematics::joint_jacobian(&self.chain, q)
            }
            #[inline]
            fn joint_jacobian_into(
                &self,
                q: &::calib::JointVector<#n>,
                jac: &mut ::calib::JointJacobian<#n>,
            ) -> ::calib::__private::nalgebra::IsometryMatrix3<f64> {
                ::calib::Kinematics::joint_jacobian_into(&self.chain, q, jac)
            }
        }

        const _: () = {
            #(#includes)*
        };
    }
}

/// Doc lines for the generated type: the MDH table and the parameter list.
fn docs(robot: &Robot, entries: &[(ParamId, f64)]) -> Vec<String> {
    let mut d = vec![
        String::new(),
        format!("Generated by `robot!` from {}.", robot.source),
        String::new(),
        format!(
            "{} joints, {} parameters; beta placement: {}.",
            robot.joints.len(),
            entries.len(),
            match robot.placement {
                BetaPlacement::Paper => "paper (eq. 1, `Ry(beta)` after `Tz(d)`)",
                BetaPlacement::Hayati => "Hayati (`Ry(beta)` before `Rz(theta)`)",
            }
        ),
        String::new(),
        "| joint | name | type | a_(i-1) (mm) | d_i (mm) | alpha_(i-1) (deg) | theta_i (deg) | beta_i (deg) | range |".into(),
        "|---|---|---|---|---|---|---|---|---|".into(),
    ];
    for (i, j) in robot.joints.iter().enumerate() {
        let (kind, range) = match j.kind {
            JointKind::Revolute => (
                "R",
                format!(
                    "{} .. {} deg",
                    j.limits[0].to_degrees(),
                    j.limits[1].to_degrees()
                ),
            ),
            JointKind::Prismatic => ("P", format!("{} .. {} mm", j.limits[0], j.limits[1])),
        };
        d.push(format!(
            "| {} | `{}` | {kind} | {} | {} | {} | {} | {} | {range} |",
            i + 1,
            robot.joint_names[i],
            j.a,
            j.d,
            round(j.alpha.to_degrees()),
            round(j.theta.to_degrees()),
            j.beta
                .map_or("-".to_string(), |b| round(b.to_degrees()).to_string()),
        ));
    }
    let t = &robot.tool;
    d.push(String::new());
    d.push(format!(
        "Tool: x = {} mm, y = {} mm, z = {} mm, rx = {} deg, ry = {} deg, rz = {} deg.",
        t.xyz[0],
        t.xyz[1],
        t.xyz[2],
        round(t.rpy[0].to_degrees()),
        round(t.rpy[1].to_degrees()),
        round(t.rpy[2].to_degrees())
    ));
    if let Some(b) = &robot.base {
        d.push(String::new());
        d.push(format!(
            "Base: x = {} mm, y = {} mm, z = {} mm, rx = {} deg, ry = {} deg, rz = {} deg.",
            b.xyz[0],
            b.xyz[1],
            b.xyz[2],
            round(b.rpy[0].to_degrees()),
            round(b.rpy[1].to_degrees()),
            round(b.rpy[2].to_degrees())
        ));
    }
    d.push(String::new());
    d.push(format!(
        "Parameters (layout order): {}.",
        entries
            .iter()
            .map(|(id, _)| format!("`{id}`"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    d
}

/// Doc lines for the redundancy analysis.
fn analysis_docs(a: &Analysis) -> Vec<String> {
    let mut d = vec![
        String::new(),
        "# Redundancy analysis".into(),
        String::new(),
        format!(
            "Run at compile time on the nominal model: rank {} of {} parameters; condition number of the identifiable set {:.3e}.",
            a.rank,
            a.kept.len(),
            a.condition_number
        ),
        String::new(),
        "| redundant parameter | reason |".into(),
        "|---|---|".into(),
    ];
    for (name, reason) in &a.redundant {
        d.push(format!("| `{name}` | {} |", reason.replace('|', "/")));
    }
    d.push(String::new());
    d.push("The full report:".into());
    d.push(String::new());
    d.push("```text".into());
    d.extend(a.report.lines().map(str::to_string));
    d.push("```".into());
    d
}

/// Rounds away the last bits of a degree conversion for display (90.00000000000001 -> 90).
fn round(v: f64) -> f64 {
    (v * 1e9).round() / 1e9
}
