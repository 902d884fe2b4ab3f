//! The macro's intermediate representation: what was written, with the span of every token,
//! before any meaning is given to it (that is `check.rs`), and the checked robot ([`Robot`])
//! with the errors collected on the way ([`Errors`]).

use calib::{BetaPlacement, MdhJoint, Pose6};
use proc_macro2::Span;
use syn::{Attribute, Ident, LitStr, Visibility};

/// The whole `robot!` input.
pub(crate) struct RobotInput {
    pub(crate) attrs: Vec<Attribute>,
    pub(crate) vis: Visibility,
    pub(crate) name: Ident,
    pub(crate) items: Vec<Item>,
}

/// One `key: ...;` statement or the `table { ... }` block.
pub(crate) enum Item {
    /// `units: mm, deg;`
    Units {
        key: Ident,
        length: Ident,
        angle: Ident,
    },
    /// `beta: paper;` or `beta: hayati;`
    Beta { key: Ident, placement: Ident },
    /// `tool: x, y, z, rx, ry, rz;` and `base: ...;`
    Transform { key: Ident, values: Vec<Number> },
    /// `urdf: "file.urdf";`, `base_link: "name";`, `tip_link: "name";`
    Str { key: Ident, value: LitStr },
    /// `allow: long_lengths, radian_like_angles;`: unit plausibility checks turned off.
    Allow { key: Ident, checks: Vec<Ident> },
    /// `joint_names: "joint_1", "joint_2", ...;`: the names of a table's joints.
    Names { key: Ident, names: Vec<LitStr> },
    /// `table { header; rows... }`
    Table(Table),
}

impl Item {
    pub(crate) fn key(&self) -> &Ident {
        match self {
            Item::Units { key, .. }
            | Item::Beta { key, .. }
            | Item::Transform { key, .. }
            | Item::Str { key, .. }
            | Item::Allow { key, .. }
            | Item::Names { key, .. } => key,
            Item::Table(t) => &t.key,
        }
    }
}

/// A numeric literal with an optional leading minus sign.
#[derive(Clone, Copy)]
pub(crate) struct Number {
    pub(crate) value: f64,
    pub(crate) span: Span,
}

/// The inline MDH table.
pub(crate) struct Table {
    pub(crate) key: Ident,
    pub(crate) header: Vec<Ident>,
    pub(crate) rows: Vec<Row>,
}

/// One row: the cells between two `;`.
pub(crate) struct Row {
    pub(crate) cells: Vec<Cell>,
    /// Span of the row's first token (for errors about the whole row).
    pub(crate) span: Span,
}

/// One cell.
pub(crate) enum Cell {
    /// `_`: the parameter does not exist.
    Absent(Span),
    /// A number.
    Number(Number),
    /// A word such as `R` or `P`.
    Word(Ident),
    /// `lo..hi`
    Range(Number, Number),
}

impl Cell {
    pub(crate) fn span(&self) -> Span {
        match self {
            Cell::Absent(s) => *s,
            Cell::Number(n) => n.span,
            Cell::Word(w) => w.span(),
            Cell::Range(a, b) => a.span.join(b.span).unwrap_or(a.span),
        }
    }
}

/// A checked robot description, in calib's units (mm, rad).
pub(crate) struct Robot {
    pub(crate) joints: Vec<MdhJoint>,
    pub(crate) tool: Pose6,
    pub(crate) base: Option<Pose6>,
    pub(crate) placement: BetaPlacement,
    /// Joint names: the URDF's, or for a table its `joint_names` (default `joint1`, ...).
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
    /// How many errors were collected so far.
    pub(crate) fn len(&self) -> usize {
        self.0.len()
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
