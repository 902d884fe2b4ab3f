//! The plausibility of the numbers in their units: lengths too long for a robot, angles under
//! `deg` that look like radians, limits under `rad` that look like degrees. `allow:` turns each
//! check off ([`Guard`]).

use core::f64::consts::{FRAC_PI_2, PI};

use proc_macro2::Span;
use syn::Ident;

use crate::model::{Errors, Number};

/// Longest plausible length (mm), 20 m: several times the reach of the largest serial arms, while
/// any length over 20 mm written in mm under `units: m` exceeds it.
pub(crate) const MAX_LENGTH_MM: f64 = 20_000.0;

/// How close a number under `deg` may come to pi/2 or pi (in absolute value) before it is taken
/// for radians: 1.5708 and 3.1416 are what pi/2 and pi look like, not plausible nominal degrees.
const RADIAN_LIKE_TOL: f64 = 1e-3;

/// Largest plausible joint limit (rad) under `rad`, 4 pi (two turns each way, twice the common
/// +-360 deg), while a limit of 13 or more written in degrees exceeds it.
const MAX_LIMIT_RAD: f64 = 4.0 * PI;

#[derive(Clone, Copy)]
pub(crate) struct Units {
    /// mm per length unit.
    pub(crate) length: f64,
    /// rad per angle unit.
    pub(crate) angle: f64,
    pub(crate) angle_name: &'static str,
    pub(crate) length_name: &'static str,
}

impl Units {
    /// The likely mistake behind an implausibly long length in these units.
    pub(crate) fn length_cause(self) -> &'static str {
        if self.length_name == "m" {
            "millimetres written under `units: m`?"
        } else {
            "a smaller unit than millimetres, or a typo?"
        }
    }
}

/// The `allow:` names of the plausibility checks, in the order of [`Guard`]'s fields.
const ALLOW_NAMES: [&str; 3] = ["long_lengths", "radian_like_angles", "degree_like_limits"];

/// Which plausibility checks of the numbers run; `allow: <name>, ...;` turns each off.
#[derive(Clone, Copy)]
pub(crate) struct Guard {
    /// Lengths beyond [`MAX_LENGTH_MM`] (`long_lengths`).
    lengths: bool,
    /// Angles under `deg` near pi/2 or pi (`radian_like_angles`).
    radian_like: bool,
    /// Joint limits under `rad` beyond [`MAX_LIMIT_RAD`] (`degree_like_limits`).
    limits: bool,
}

impl Guard {
    /// No check: for numbers whose unit is unknown (its own error is reported).
    pub(crate) const OFF: Guard = Guard {
        lengths: false,
        radian_like: false,
        limits: false,
    };

    /// Every check, but those named in `allow`; an unknown name is an error.
    pub(crate) fn new(allow: &[Ident], errors: &mut Errors) -> Guard {
        let mut on = [true; 3];
        for name in allow {
            match ALLOW_NAMES.iter().position(|n| name == n) {
                Some(k) => on[k] = false,
                None => errors.push(
                    name.span(),
                    format!(
                        "unknown check `{name}` in `allow`: expected one of `{}`",
                        ALLOW_NAMES.join("`, `")
                    ),
                ),
            }
        }
        Guard {
            lengths: on[0],
            radian_like: on[1],
            limits: on[2],
        }
    }

    /// A length of `mm` millimetres, shown to the user as `shown`; `cause` is the likely mistake.
    pub(crate) fn length(
        self,
        span: Span,
        place: &str,
        mm: f64,
        shown: &str,
        cause: &str,
        errors: &mut Errors,
    ) {
        if self.lengths && mm.abs() > MAX_LENGTH_MM {
            errors.push(
                span,
                format!(
                    "{place}: {shown} is beyond the {} m bound on lengths, likely a unit mistake ({cause}); add `allow: long_lengths;` if it is meant",
                    MAX_LENGTH_MM / 1000.0
                ),
            );
        }
    }

    /// A number written under `units: <length>, deg`.
    pub(crate) fn degrees(self, place: &str, n: Number, u: Units, errors: &mut Errors) {
        if !self.radian_like || u.angle_name != "deg" {
            return;
        }
        let near = |x: f64| (n.value.abs() - x).abs() <= RADIAN_LIKE_TOL;
        let (name, deg) = if near(FRAC_PI_2) {
            ("pi/2", 90)
        } else if near(PI) {
            ("pi", 180)
        } else {
            return;
        };
        let sign = if n.value < 0.0 { "-" } else { "" };
        errors.push(
            n.span,
            format!(
                "{place}: {} is within {RADIAN_LIKE_TOL} of {sign}{name}, which looks like radians written under `units: {}, deg`; write degrees ({sign}{name} rad = {sign}{deg} deg), or add `allow: radian_like_angles;` if {} deg is meant",
                n.value, u.length_name, n.value
            ),
        );
    }

    /// A revolute joint limit of `rad` radians; `cause` says where degrees would come from.
    pub(crate) fn limit(self, span: Span, place: &str, rad: f64, cause: &str, errors: &mut Errors) {
        // An infinite limit is an unlimited (URDF `continuous`) joint.
        if self.limits && rad.is_finite() && rad.abs() > MAX_LIMIT_RAD {
            errors.push(
                span,
                format!(
                    "{place}: limit {} is beyond 4 pi ({:.3}, two turns), which looks like degrees {cause}; write radians, or add `allow: degree_like_limits;` if it is meant",
                    shown(rad),
                    MAX_LIMIT_RAD
                ),
            );
        }
    }
}

/// A computed value for a message: at most 6 decimals, without trailing zeros.
pub(crate) fn shown(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}
