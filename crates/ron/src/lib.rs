//! RON with source positions.
//!
//! The `ron` crate deserialises RON well but forgets where each value came from. Graph files
//! need better: an unknown parameter, an ill-typed value or a dangling input reference must be
//! reported at its line and column. [`parse`] builds a tree of [`Node`]s, each carrying the byte
//! [`Span`] of its text; [`from_node`] deserialises any serde type from a node, and its
//! [`Error`] carries the span of the innermost value that failed.
//!
//! Supported syntax: the RON value grammar (`true`/`false`, integers incl. hex/octal/binary and
//! `_` separators, floats incl. `inf`/`NaN`, strings with escapes and raw strings, chars, `()`,
//! `Some(..)`/`None`, lists `[..]`, maps `{k: v}`, tuples `(a, b)`, structs `Name(f: v)` and
//! `(f: v)`, enum variants `Name`, `Name(..)`), `//` and nested `/* */` comments, trailing
//! commas, and `#![enable(..)]` attributes (accepted and ignored).

mod de;
mod parse;

pub use de::{Error, from_node};
pub use parse::{MAX_DEPTH, ParseError, parse};

/// A byte range `start..end` in the source text.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Span {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

impl Span {
    /// A span.
    #[must_use]
    pub fn new(start: usize, end: usize) -> Self {
        Span { start, end }
    }
}

/// A value and where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// The value.
    pub value: Value,
    /// Its source text.
    pub span: Span,
}

/// An identifier or field name and where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    /// The name.
    pub name: String,
    /// Its source text.
    pub span: Span,
}

/// A RON value.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// `true` / `false`.
    Bool(bool),
    /// An integer literal.
    Int(i128),
    /// A float literal.
    Float(f64),
    /// A string literal.
    Str(String),
    /// A char literal.
    Char(char),
    /// `()`.
    Unit,
    /// `None` or `Some(v)`.
    Option(Option<Box<Node>>),
    /// `[a, b]`.
    List(Vec<Node>),
    /// `{k: v}`.
    Map(Vec<(Node, Node)>),
    /// `(a, b)`.
    Tuple(Vec<Node>),
    /// `Name(f: v, ..)` or `(f: v, ..)`.
    Struct {
        /// The struct name, when written.
        name: Option<Ident>,
        /// Fields in source order.
        fields: Vec<(Ident, Node)>,
    },
    /// `Name(a, b)`: a tuple struct or an enum variant with data.
    Named {
        /// The name.
        name: Ident,
        /// The items.
        items: Vec<Node>,
    },
    /// A bare identifier: an enum unit variant or unit struct.
    Ident(String),
}

impl Value {
    /// A short description of the kind of value, for error messages.
    #[must_use]
    pub fn describe(&self) -> &'static str {
        match self {
            Value::Bool(_) => "a boolean",
            Value::Int(_) => "an integer",
            Value::Float(_) => "a float",
            Value::Str(_) => "a string",
            Value::Char(_) => "a char",
            Value::Unit => "()",
            Value::Option(_) => "an option",
            Value::List(_) => "a list",
            Value::Map(_) => "a map",
            Value::Tuple(_) => "a tuple",
            Value::Struct { .. } => "a struct",
            Value::Named { .. } => "a named tuple",
            Value::Ident(_) => "an identifier",
        }
    }
}

impl Node {
    /// Fields of a struct value, or of a map whose keys are strings or identifiers.
    #[must_use]
    pub fn as_fields(&self) -> Option<Vec<(Ident, &Node)>> {
        match &self.value {
            Value::Struct { fields, .. } => {
                Some(fields.iter().map(|(k, v)| (k.clone(), v)).collect())
            }
            Value::Map(entries) => entries
                .iter()
                .map(|(k, v)| match &k.value {
                    Value::Str(s) | Value::Ident(s) => Some((
                        Ident {
                            name: s.clone(),
                            span: k.span,
                        },
                        v,
                    )),
                    _ => None,
                })
                .collect(),
            Value::Unit => Some(Vec::new()),
            _ => None,
        }
    }

    /// The string, when this is a string literal.
    #[must_use]
    pub fn as_str(&self) -> Option<&str> {
        match &self.value {
            Value::Str(s) => Some(s),
            _ => None,
        }
    }
}

/// 1-based line and column (in characters) of byte `offset` in `src`. A leading byte order
/// mark is not counted; an offset inside a character counts as that character.
#[must_use]
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(src.len());
    while !src.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &src[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = match before.rfind('\n') {
        Some(i) => i + 1,
        None if src.starts_with('\u{feff}') => '\u{feff}'.len_utf8().min(offset),
        None => 0,
    };
    let col = src[line_start..offset].chars().count() + 1;
    (line, col)
}

/// Parses `text` and deserialises `T` from it, as graph files are read: a syntax error, an
/// unknown field or a value of the wrong type is reported as `origin:line:column: message` at
/// the offending value (`origin: message` where no value is to blame).
///
/// # Errors
/// The located message.
pub fn from_str_located<T: serde::de::DeserializeOwned>(
    text: &str,
    origin: &str,
) -> Result<T, String> {
    let at = |offset: usize| {
        let (l, c) = line_col(text, offset);
        format!("{origin}:{l}:{c}")
    };
    let node = parse(text).map_err(|e| format!("{}: {}", at(e.span.start), e.message))?;
    from_node(&node).map_err(|e| {
        let place = e.span.map_or_else(|| origin.to_owned(), |s| at(s.start));
        format!("{place}: {}", e.message)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Opts {
        size: u32,
        range: Option<[f32; 2]>,
    }

    #[test]
    fn from_str_located_names_file_line_and_column() {
        let ok: Opts = from_str_located("(size: 3, range: Some((0.5, 1.0)))", "p.ron").unwrap();
        assert_eq!(
            ok,
            Opts {
                size: 3,
                range: Some([0.5, 1.0])
            }
        );
        let e = from_str_located::<Opts>("(\n  size: \"x\",\n)", "p.ron").unwrap_err();
        assert!(e.starts_with("p.ron:2:9: "), "{e}");
        let e = from_str_located::<Opts>("(size: 1", "p.ron").unwrap_err();
        assert!(e.starts_with("p.ron:1:"), "{e}");
    }

    #[test]
    fn line_col_counts_chars() {
        let s = "ab\ncdé\nx";
        assert_eq!(line_col(s, 0), (1, 1));
        assert_eq!(line_col(s, 3), (2, 1));
        assert_eq!(line_col(s, s.find('x').unwrap()), (3, 1));
        assert_eq!(line_col(s, s.len()), (3, 2));
    }
}
