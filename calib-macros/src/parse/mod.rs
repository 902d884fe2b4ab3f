//! Syntax of the `robot!` input: `impl Parse` for the statements and the inline table.
//! No meaning is given to names and numbers here; see `check.rs`.

mod table;

use syn::ext::IdentExt;
use syn::parse::{Parse, ParseStream};
use syn::{Attribute, Ident, Token, Visibility};

use crate::model::{Item, Number, RobotInput};

impl Parse for RobotInput {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let vis: Visibility = input.parse()?;
        input.parse::<Token![struct]>()?;
        let name: Ident = input.parse()?;
        input.parse::<Token![;]>()?;
        let mut items = Vec::new();
        while !input.is_empty() {
            items.push(parse_item(input)?);
        }
        Ok(RobotInput {
            attrs,
            vis,
            name,
            items,
        })
    }
}

/// Keys a statement may start with (for the error message on an unknown one).
pub(crate) const KEYS: &str = "`units`, `beta`, `table`, `joint_names`, `tool`, `base`, `urdf`, \
     `base_link`, `tip_link`, `allow`";

fn parse_item(input: ParseStream<'_>) -> syn::Result<Item> {
    let key = Ident::parse_any(input)?;
    let name = key.to_string();
    if name == "table" {
        return table::parse_table(key, input);
    }
    input.parse::<Token![:]>()?;
    let item = match name.as_str() {
        "units" => {
            let length = Ident::parse_any(input)?;
            input.parse::<Token![,]>()?;
            let angle = Ident::parse_any(input)?;
            Item::Units { key, length, angle }
        }
        "beta" => Item::Beta {
            key,
            placement: Ident::parse_any(input)?,
        },
        "tool" | "base" => {
            let mut values = vec![parse_number(input)?];
            while input.peek(Token![,]) {
                input.parse::<Token![,]>()?;
                if input.peek(Token![;]) {
                    break;
                }
                values.push(parse_number(input)?);
            }
            Item::Transform { key, values }
        }
        "urdf" | "base_link" | "tip_link" => Item::Str {
            key,
            value: input.parse()?,
        },
        "allow" => {
            let mut checks = vec![Ident::parse_any(input)?];
            while input.peek(Token![,]) {
                input.parse::<Token![,]>()?;
                if input.peek(Token![;]) {
                    break;
                }
                checks.push(Ident::parse_any(input)?);
            }
            Item::Allow { key, checks }
        }
        "joint_names" => {
            let mut names = vec![input.parse()?];
            while input.peek(Token![,]) {
                input.parse::<Token![,]>()?;
                if input.peek(Token![;]) {
                    break;
                }
                names.push(input.parse()?);
            }
            Item::Names { key, names }
        }
        _ => {
            return Err(syn::Error::new(
                key.span(),
                format!("unknown key `{name}`: expected one of {KEYS}"),
            ))
        }
    };
    input.parse::<Token![;]>()?;
    Ok(item)
}

/// A numeric literal, optionally negative.
pub(crate) fn parse_number(input: ParseStream<'_>) -> syn::Result<Number> {
    let minus: Option<Token![-]> = input.parse()?;
    let lookahead = input.lookahead1();
    let (value, span) = if lookahead.peek(syn::LitFloat) {
        let lit: syn::LitFloat = input.parse()?;
        (lit.base10_parse::<f64>()?, lit.span())
    } else if lookahead.peek(syn::LitInt) {
        let lit: syn::LitInt = input.parse()?;
        (lit.base10_parse::<f64>()?, lit.span())
    } else {
        return Err(lookahead.error());
    };
    let span = match minus {
        Some(ref m) => m.span.join(span).unwrap_or(m.span),
        None => span,
    };
    let value = if minus.is_some() { -value } else { value };
    Ok(Number { value, span })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_statements_and_table() {
        let input: RobotInput = syn::parse_quote! {
            /// Docs.
            pub struct Arm;
            units: mm, deg;
            beta: hayati;
            table {
                type, a, d, alpha, theta, beta, range;
                R, 0, 100.5, 0, 0, _, -170..170;
                P, 10, -2, 90, 0, 0, 0..300;
            }
            tool: 0, 0, 15, 0, 0, 0;
        };
        assert_eq!(input.name, "Arm");
        assert_eq!(input.attrs.len(), 1);
        assert_eq!(input.items.len(), 4);
        let Item::Table(t) = &input.items[2] else {
            panic!("table expected")
        };
        assert_eq!(t.header.len(), 7);
        assert_eq!(t.rows.len(), 2);
        assert_eq!(t.rows[1].cells.len(), 7);
        let Item::Transform { values, .. } = &input.items[3] else {
            panic!("tool expected")
        };
        assert_eq!(
            values.iter().map(|n| n.value).collect::<Vec<_>>(),
            [0.0, 0.0, 15.0, 0.0, 0.0, 0.0]
        );
    }

    #[test]
    fn parses_joint_names() {
        let input: RobotInput = syn::parse_quote! {
            struct Arm;
            joint_names: "joint_1", "joint_2",;
            joint_names: "shoulder", "";
        };
        let names = |item: &Item| match item {
            Item::Names { key, names } => {
                assert_eq!(key, "joint_names");
                names.iter().map(syn::LitStr::value).collect::<Vec<_>>()
            }
            _ => panic!("joint_names expected"),
        };
        // A trailing comma is allowed; the meaning (counts, empty names) is checked later.
        assert_eq!(names(&input.items[0]), ["joint_1", "joint_2"]);
        assert_eq!(names(&input.items[1]), ["shoulder", ""]);

        for bad in [
            quote::quote! { struct A; joint_names: joint_1, joint_2; },
            quote::quote! { struct A; joint_names: ; },
            quote::quote! { struct A; joint_names: "a" "b"; },
        ] {
            let r: syn::Result<RobotInput> = syn::parse2(bad);
            assert!(r.is_err(), "names are comma-separated string literals");
        }
    }

    #[test]
    fn unknown_key_is_an_error() {
        let r: syn::Result<RobotInput> = syn::parse2(quote::quote! { struct A; colour: red; });
        let e = r.err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("unknown key `colour`"), "{e}");
        assert!(e.contains("`joint_names`"), "{e}");
    }
}
