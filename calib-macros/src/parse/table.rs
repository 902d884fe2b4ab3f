//! The inline MDH table: `table { header; row; row; ... }`.
//!
//! `,` separates cells and `;` ends a row. The first row is the header naming the columns.
//! A cell is a number (`-181.65`, `90`), `_` for a parameter that does not exist, a word
//! (`R`, `P`), or a range `lo..hi`.

use syn::ext::IdentExt;
use syn::parse::ParseStream;
use syn::{braced, Ident, Token};

use super::parse_number;
use crate::model::{Cell, Item, Row, Table};

pub(super) fn parse_table(key: Ident, input: ParseStream<'_>) -> syn::Result<Item> {
    let body;
    braced!(body in input);
    let mut header = Vec::new();
    loop {
        header.push(Ident::parse_any(&body)?);
        if body.peek(Token![;]) {
            body.parse::<Token![;]>()?;
            break;
        }
        body.parse::<Token![,]>()?;
    }
    let mut rows = Vec::new();
    while !body.is_empty() {
        let span = body.span();
        let mut cells = Vec::new();
        loop {
            cells.push(parse_cell(&body)?);
            if body.peek(Token![;]) {
                body.parse::<Token![;]>()?;
                break;
            }
            if body.is_empty() {
                return Err(syn::Error::new(span, "this row does not end with `;`"));
            }
            body.parse::<Token![,]>()?;
        }
        rows.push(Row { cells, span });
    }
    Ok(Item::Table(Table { key, header, rows }))
}

fn parse_cell(input: ParseStream<'_>) -> syn::Result<Cell> {
    if input.peek(Token![_]) {
        let u: Token![_] = input.parse()?;
        return Ok(Cell::Absent(u.span));
    }
    if input.peek(Ident::peek_any) {
        return Ok(Cell::Word(Ident::parse_any(input)?));
    }
    let lo = parse_number(input)?;
    if input.peek(Token![..]) {
        input.parse::<Token![..]>()?;
        let hi = parse_number(input)?;
        return Ok(Cell::Range(lo, hi));
    }
    Ok(Cell::Number(lo))
}
