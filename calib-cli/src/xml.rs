//! Just enough of XML to edit a URDF in place: the byte ranges of its elements and attributes.
//!
//! [`scan`] finds every element of a document with its start tag, its attributes (name and the
//! byte range of the value between the quotes) and where it ends, skipping comments, CDATA,
//! processing instructions and declarations. It gives no meaning to anything: the URDF's
//! meaning comes from calib's URDF import, which reads the same file.

use crate::error::{CliError, Result};

/// One attribute of a start tag.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Attr {
    /// The attribute's name, as written (with any namespace prefix).
    pub(crate) name: String,
    /// Byte range of its value, between the quotes (not unescaped).
    pub(crate) value: core::ops::Range<usize>,
}

/// One element.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Element {
    /// Its name, as written.
    pub(crate) name: String,
    /// Index of the enclosing element in the list, `None` at the top.
    pub(crate) parent: Option<usize>,
    /// Byte range of the start tag (`<name ...>` or `<name .../>`).
    pub(crate) start_tag: core::ops::Range<usize>,
    /// Byte offset just past the element (after `/>` or its end tag).
    pub(crate) end: usize,
    /// The start tag's attributes, in order.
    pub(crate) attrs: Vec<Attr>,
    /// Whether the start tag closes itself (`<name/>`).
    pub(crate) empty: bool,
}

impl Element {
    /// The raw value of attribute `name`, if present.
    pub(crate) fn attr<'t>(&self, text: &'t str, name: &str) -> Option<&'t str> {
        self.attrs
            .iter()
            .find(|a| a.name == name)
            .map(|a| &text[a.value.clone()])
    }
}

/// `s` escaped for an XML (or HTML) attribute value or text.
pub(crate) fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// 1-based line and column of byte `at` of `text`.
pub(crate) fn line_col(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, col)
}

/// Every element of `text`, in document order. `source` names the file in errors.
pub(crate) fn scan(text: &str, source: &str) -> Result<Vec<Element>> {
    let b = text.as_bytes();
    let fail = |at: usize, what: &str| {
        let (l, c) = line_col(text, at);
        CliError::new(format!("{source}: line {l}, column {c}: {what}"))
    };
    let mut out: Vec<Element> = Vec::new();
    let mut open: Vec<usize> = Vec::new();
    let mut i = 0;
    while let Some(off) = text[i..].find('<') {
        let at = i + off;
        let rest = &text[at..];
        let skip = |end: &str, what: &str| {
            rest.find(end)
                .map(|k| at + k + end.len())
                .ok_or_else(|| fail(at, &format!("{what} is not closed")))
        };
        if rest.starts_with("<!--") {
            i = skip("-->", "comment")?;
        } else if rest.starts_with("<![CDATA[") {
            i = skip("]]>", "CDATA section")?;
        } else if rest.starts_with("<?") {
            i = skip("?>", "processing instruction")?;
        } else if rest.starts_with("<!") {
            i = skip(">", "declaration")?;
        } else if let Some(name_rest) = rest.strip_prefix("</") {
            let len = name_len(name_rest);
            let name = &name_rest[..len];
            let close = skip(">", "end tag")?;
            match open.pop() {
                Some(k) if out[k].name == name => out[k].end = close,
                Some(k) => {
                    return Err(fail(at, &format!("`</{name}>` closes `<{}>`", out[k].name)))
                }
                None => return Err(fail(at, &format!("`</{name}>` closes nothing"))),
            }
            i = close;
        } else {
            let len = name_len(&rest[1..]);
            if len == 0 {
                return Err(fail(at, "`<` starts no tag"));
            }
            let name = rest[1..1 + len].to_owned();
            let mut j = at + 1 + len;
            let mut attrs = Vec::new();
            let empty;
            loop {
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                match b.get(j) {
                    Some(b'>') => {
                        empty = false;
                        j += 1;
                        break;
                    }
                    Some(b'/') if b.get(j + 1) == Some(&b'>') => {
                        empty = true;
                        j += 2;
                        break;
                    }
                    Some(_) => {}
                    None => return Err(fail(at, &format!("start tag `<{name}` is not closed"))),
                }
                let n = name_len(&text[j..]);
                if n == 0 {
                    return Err(fail(j, &format!("unexpected character in `<{name}>`")));
                }
                let attr = text[j..j + n].to_owned();
                j += n;
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                if b.get(j) != Some(&b'=') {
                    return Err(fail(j, &format!("attribute `{attr}` has no value")));
                }
                j += 1;
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                let quote = match b.get(j) {
                    Some(&q @ (b'"' | b'\'')) => q,
                    _ => return Err(fail(j, &format!("attribute `{attr}`: value not quoted"))),
                };
                let start = j + 1;
                let stop = text[start..]
                    .find(quote as char)
                    .map(|k| start + k)
                    .ok_or_else(|| fail(j, &format!("attribute `{attr}`: quote not closed")))?;
                attrs.push(Attr {
                    name: attr,
                    value: start..stop,
                });
                j = stop + 1;
            }
            out.push(Element {
                name,
                parent: open.last().copied(),
                start_tag: at..j,
                end: j,
                attrs,
                empty,
            });
            if !empty {
                open.push(out.len() - 1);
            }
            i = j;
        }
    }
    if let Some(&k) = open.last() {
        return Err(fail(
            out[k].start_tag.start,
            &format!("`<{}>` is not closed", out[k].name),
        ));
    }
    Ok(out)
}

/// Length of the XML name at the start of `s` (0 if none).
fn name_len(s: &str) -> usize {
    s.find(|c: char| c.is_whitespace() || matches!(c, '>' | '/' | '=' | '<' | '"' | '\''))
        .unwrap_or(s.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_elements_attributes_and_skips_comments() {
        let t = "<?xml version=\"1.0\"?>\n<!-- <joint name=\"no\"> -->\n<robot name='r'>\n  <joint\n    name=\"j1\" type=\"fixed\">\n    <origin xyz=\"0 0 1\"/>\n  </joint>\n  <transmission><joint name=\"j1\"/></transmission>\n</robot>\n";
        let e = scan(t, "t.urdf").unwrap();
        let names: Vec<&str> = e.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["robot", "joint", "origin", "transmission", "joint"]);
        assert_eq!(e[0].attr(t, "name"), Some("r"));
        assert_eq!(e[1].attr(t, "name"), Some("j1"));
        assert_eq!(e[1].parent, Some(0));
        assert_eq!(e[2].parent, Some(1));
        assert_eq!(e[2].attr(t, "xyz"), Some("0 0 1"));
        assert!(e[2].empty);
        assert_eq!(e[4].parent, Some(3));
        assert!(t[e[1].start_tag.start..e[1].end].ends_with("</joint>"));
        assert_eq!(e[0].end, t.len() - 1);
    }

    #[test]
    fn malformed_input_is_an_error_with_its_place() {
        for (t, want) in [
            (
                "<robot>\n  <joint name=\"a\">\n</robot>",
                "line 3, column 1",
            ),
            ("<robot name=a/>", "not quoted"),
            ("<robot>\n<!-- open", "comment is not closed"),
            ("<robot>", "`<robot>` is not closed"),
            ("</robot>", "closes nothing"),
            ("<robot x=\"1></robot>", "quote not closed"),
        ] {
            let e = scan(t, "f.urdf").unwrap_err().to_string();
            assert!(
                e.contains(want) && e.starts_with("f.urdf: line "),
                "{t:?}: {e}"
            );
        }
    }
}
