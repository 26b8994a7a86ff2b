//! The RON parser.

use crate::{Ident, Node, Span, Value};
use thiserror::Error;

/// A syntax error at a span.
#[derive(Debug, Clone, Error, PartialEq)]
#[error("{message}")]
pub struct ParseError {
    /// What is wrong.
    pub message: String,
    /// Where.
    pub span: Span,
    /// How to fix it, when the parser can tell.
    pub help: Option<String>,
}

/// How deeply lists, maps, tuples, structs and options may nest. Graph files need a handful of
/// levels; the limit keeps hostile input (thousands of `(`) from overflowing the stack of the
/// parser, of the deserialiser and of every recursive walk over the tree.
pub const MAX_DEPTH: usize = 128;

/// The UTF-8 byte order mark some editors put at the start of a file.
const BOM: char = '\u{feff}';

/// Parses one RON value (the whole text must be one value, plus comments/whitespace). A
/// leading byte order mark is skipped; spans stay byte offsets into `src`.
///
/// # Errors
/// [`ParseError`] with the span of the first offending token; values nested deeper than
/// [`MAX_DEPTH`] are an error at the bracket that goes too deep.
pub fn parse(src: &str) -> Result<Node, ParseError> {
    let mut p = Parser {
        src,
        pos: 0,
        depth: 0,
        last_string: None,
    };
    if src.starts_with(BOM) {
        p.pos = BOM.len_utf8();
    }
    p.parse_all().map_err(|e| p.explain(e))
}

struct Parser<'a> {
    src: &'a str,
    pos: usize,
    /// Open compound values around the current position.
    depth: usize,
    /// The span of the last string literal (quotes included), to explain errors that follow
    /// a string whose closing quote is missing.
    last_string: Option<Span>,
}

fn is_ident_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}
fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

impl Parser<'_> {
    fn parse_all(&mut self) -> Result<Node, ParseError> {
        self.skip_ws()?;
        while self.src[self.pos..].starts_with("#!") {
            self.attribute()?;
            self.skip_ws()?;
        }
        let v = self.value()?;
        self.skip_ws()?;
        if self.pos < self.src.len() {
            return Err(self.err_here("unexpected text after the value"));
        }
        Ok(v)
    }

    /// A syntax error right after a string literal that is directly followed by a word
    /// (`"a.png), "b": …` reads as the string `a.png), ` followed by `b`) almost always means
    /// a closing quote is missing earlier: say so, at the string's opening quote.
    fn explain(&self, e: ParseError) -> ParseError {
        let Some(s) = self.last_string else {
            return e;
        };
        let after = &self.src[s.end.min(self.src.len())..];
        let glued = after
            .chars()
            .next()
            .is_some_and(|c| c.is_alphanumeric() || c == '_');
        if !glued || e.span.start < s.end || e.span.start > s.end + 1 || e.help.is_some() {
            return e;
        }
        let (line, col) = crate::line_col(self.src, s.end - 1);
        let body = &self.src[s.start + 1..s.end - 1];
        let word: String = after
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .take(40)
            .collect();
        let runs = if body.contains('\n') {
            format!("runs over a line break to the `\"` at {line}:{col}")
        } else {
            format!("runs to the `\"` at {line}:{col}, right before `{word}`")
        };
        ParseError {
            message: "unterminated string: a closing `\"` is missing".into(),
            span: Span::new(s.start, s.start + 1),
            help: Some(format!(
                "the string that opens here {runs}, where the text no longer parses ({}); add \
                 the missing `\"`",
                e.message
            )),
        }
    }

    /// Enters a compound value that opens at `start`.
    fn enter(&mut self, start: usize) -> Result<(), ParseError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(ParseError {
                message: format!("values nest more than {MAX_DEPTH} levels deep"),
                span: Span::new(start, start + 1),
                help: Some("graph files need only a few levels of brackets".into()),
            });
        }
        Ok(())
    }

    fn leave(&mut self) {
        self.depth -= 1;
    }

    fn peek(&self) -> Option<char> {
        self.src[self.pos..].chars().next()
    }
    fn bump(&mut self) -> Option<char> {
        let c = self.peek()?;
        self.pos += c.len_utf8();
        Some(c)
    }
    fn err(&self, start: usize, end: usize, msg: impl Into<String>) -> ParseError {
        ParseError {
            message: msg.into(),
            span: Span::new(start, end.max(start)),
            help: None,
        }
    }
    fn err_here(&self, msg: impl Into<String>) -> ParseError {
        let end = self.pos + self.peek().map_or(0, char::len_utf8);
        self.err(self.pos, end, msg)
    }

    fn skip_ws(&mut self) -> Result<(), ParseError> {
        loop {
            let rest = &self.src[self.pos..];
            if let Some(c) = rest.chars().next()
                && c.is_whitespace()
            {
                self.pos += c.len_utf8();
            } else if rest.starts_with("//") {
                self.pos += rest.find('\n').unwrap_or(rest.len());
            } else if rest.starts_with("/*") {
                let start = self.pos;
                self.pos += 2;
                let mut depth = 1;
                while depth > 0 {
                    let r = &self.src[self.pos..];
                    if r.is_empty() {
                        return Err(self.err(start, start + 2, "unterminated block comment"));
                    } else if r.starts_with("/*") {
                        depth += 1;
                        self.pos += 2;
                    } else if r.starts_with("*/") {
                        depth -= 1;
                        self.pos += 2;
                    } else {
                        self.bump();
                    }
                }
            } else {
                return Ok(());
            }
        }
    }

    fn attribute(&mut self) -> Result<(), ParseError> {
        // `#![enable(...)]`: skip to the matching `]`.
        let start = self.pos;
        self.pos += 2;
        if self.bump() != Some('[') {
            return Err(self.err(start, self.pos, "expected `#![...]`"));
        }
        let mut depth = 1;
        while depth > 0 {
            match self.bump() {
                Some('[') => depth += 1,
                Some(']') => depth -= 1,
                Some(_) => {}
                None => return Err(self.err(start, self.pos, "unterminated attribute")),
            }
        }
        Ok(())
    }

    fn expect(&mut self, c: char) -> Result<(), ParseError> {
        self.skip_ws()?;
        if self.peek() == Some(c) {
            self.bump();
            Ok(())
        } else {
            Err(self.err_here(format!("expected `{c}`")))
        }
    }

    fn ident(&mut self) -> Option<Ident> {
        let start = self.pos;
        let rest = &self.src[self.pos..];
        // Raw identifiers `r#name`.
        let (skip, body) = match rest.strip_prefix("r#") {
            Some(b) => (2, b),
            None => (0, rest),
        };
        let first = body.chars().next()?;
        if !is_ident_start(first) {
            return None;
        }
        let len = body.find(|c: char| !is_ident_char(c)).unwrap_or(body.len());
        self.pos += skip + len;
        Some(Ident {
            name: body[..len].to_string(),
            span: Span::new(start, self.pos),
        })
    }

    fn value(&mut self) -> Result<Node, ParseError> {
        self.skip_ws()?;
        self.enter(self.pos)?;
        let v = self.value_inner()?;
        self.leave();
        Ok(v)
    }

    fn value_inner(&mut self) -> Result<Node, ParseError> {
        let start = self.pos;
        let Some(c) = self.peek() else {
            return Err(self.err_here("expected a value, found the end of the text"));
        };
        match c {
            '"' => {
                let s = self.string()?;
                Ok(self.node(Value::Str(s), start))
            }
            'r' if self.src[self.pos..].starts_with("r\"")
                || self.src[self.pos..].starts_with("r#\"")
                || self.src[self.pos..].starts_with("r##") =>
            {
                let s = self.raw_string()?;
                Ok(self.node(Value::Str(s), start))
            }
            '\'' => {
                let ch = self.char_lit()?;
                Ok(self.node(Value::Char(ch), start))
            }
            '[' => {
                self.bump();
                let items = self.seq(']')?;
                Ok(self.node(Value::List(items), start))
            }
            '{' => {
                self.bump();
                let mut entries = Vec::new();
                loop {
                    self.skip_ws()?;
                    if self.peek() == Some('}') {
                        self.bump();
                        break;
                    }
                    let k = self.value()?;
                    self.expect(':')?;
                    let v = self.value()?;
                    entries.push((k, v));
                    self.skip_ws()?;
                    match self.peek() {
                        Some(',') => {
                            self.bump();
                        }
                        Some('}') => {}
                        _ => return Err(self.err_here("expected `,` or `}` in map")),
                    }
                }
                Ok(self.node(Value::Map(entries), start))
            }
            '(' => self.paren(None, start),
            c if c == '-' || c == '+' || c == '.' || c.is_ascii_digit() => self.number(),
            c if is_ident_start(c) => {
                let id = self.ident().expect("ident start checked");
                match id.name.as_str() {
                    "true" => return Ok(self.node(Value::Bool(true), start)),
                    "false" => return Ok(self.node(Value::Bool(false), start)),
                    "inf" => return Ok(self.node(Value::Float(f64::INFINITY), start)),
                    "NaN" => return Ok(self.node(Value::Float(f64::NAN), start)),
                    "None" => return Ok(self.node(Value::Option(None), start)),
                    _ => {}
                }
                let save = self.pos;
                self.skip_ws()?;
                if self.peek() == Some('(') {
                    if id.name == "Some" {
                        self.bump();
                        let inner = self.value()?;
                        self.skip_ws()?;
                        if self.peek() == Some(',') {
                            self.bump();
                        }
                        self.expect(')')?;
                        return Ok(self.node(Value::Option(Some(Box::new(inner))), start));
                    }
                    self.paren(Some(id), start)
                } else {
                    self.pos = save;
                    Ok(self.node(Value::Ident(id.name), start))
                }
            }
            _ => Err(self.err_here(format!("unexpected character `{c}`"))),
        }
    }

    fn node(&self, value: Value, start: usize) -> Node {
        Node {
            value,
            span: Span::new(start, self.pos),
        }
    }

    fn seq(&mut self, close: char) -> Result<Vec<Node>, ParseError> {
        let mut items = Vec::new();
        loop {
            self.skip_ws()?;
            if self.peek() == Some(close) {
                self.bump();
                return Ok(items);
            }
            items.push(self.value()?);
            self.skip_ws()?;
            match self.peek() {
                Some(',') => {
                    self.bump();
                }
                Some(c) if c == close => {}
                _ => return Err(self.err_here(format!("expected `,` or `{close}`"))),
            }
        }
    }

    /// After `(` (or `Name(`): a struct if the first item is `ident:`, else a tuple.
    fn paren(&mut self, name: Option<Ident>, start: usize) -> Result<Node, ParseError> {
        self.expect('(')?;
        self.skip_ws()?;
        if self.peek() == Some(')') {
            self.bump();
            return Ok(match name {
                None => self.node(Value::Unit, start),
                Some(n) => self.node(
                    Value::Struct {
                        name: Some(n),
                        fields: Vec::new(),
                    },
                    start,
                ),
            });
        }
        // Look ahead for `ident :` (but not `::`).
        let save = self.pos;
        let is_struct = if let Some(_id) = self.ident() {
            self.skip_ws()?;
            let r = &self.src[self.pos..];
            r.starts_with(':') && !r.starts_with("::")
        } else {
            false
        };
        self.pos = save;
        if is_struct {
            let mut fields: Vec<(Ident, Node)> = Vec::new();
            loop {
                self.skip_ws()?;
                if self.peek() == Some(')') {
                    self.bump();
                    break;
                }
                let Some(key) = self.ident() else {
                    return Err(self.err_here("expected a field name"));
                };
                if let Some((prev, _)) = fields.iter().find(|(k, _)| k.name == key.name) {
                    let _ = prev;
                    return Err(self.err(
                        key.span.start,
                        key.span.end,
                        format!("field `{}` is given twice", key.name),
                    ));
                }
                self.expect(':')?;
                let v = self.value()?;
                fields.push((key, v));
                self.skip_ws()?;
                match self.peek() {
                    Some(',') => {
                        self.bump();
                    }
                    Some(')') => {}
                    _ => return Err(self.err_here("expected `,` or `)` after a field")),
                }
            }
            Ok(self.node(Value::Struct { name, fields }, start))
        } else {
            let items = self.seq(')')?;
            Ok(match name {
                None => self.node(Value::Tuple(items), start),
                Some(n) => self.node(Value::Named { name: n, items }, start),
            })
        }
    }

    fn number(&mut self) -> Result<Node, ParseError> {
        let start = self.pos;
        let mut neg = false;
        if let Some(s @ ('-' | '+')) = self.peek() {
            neg = s == '-';
            self.bump();
        }
        let rest = &self.src[self.pos..];
        if rest.starts_with("inf") {
            self.pos += 3;
            let v = if neg {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            };
            return Ok(self.node(Value::Float(v), start));
        }
        if rest.starts_with("NaN") {
            self.pos += 3;
            return Ok(self.node(Value::Float(f64::NAN), start));
        }
        for (prefix, radix) in [("0x", 16), ("0o", 8), ("0b", 2)] {
            if rest.starts_with(prefix) {
                self.pos += 2;
                let ds = self.pos;
                while self.peek().is_some_and(|c| c.is_digit(radix) || c == '_') {
                    self.bump();
                }
                let digits: String = self.src[ds..self.pos]
                    .chars()
                    .filter(|&c| c != '_')
                    .collect();
                let v = i128::from_str_radix(&digits, radix)
                    .map_err(|e| self.err(start, self.pos, format!("bad integer: {e}")))?;
                return Ok(self.node(Value::Int(if neg { -v } else { v }), start));
            }
        }
        let ds = self.pos;
        let mut is_float = false;
        while let Some(c) = self.peek() {
            if c.is_ascii_digit() || c == '_' {
                self.bump();
            } else if c == '.' && !is_float {
                // `1.` followed by a digit or not; `..` is never valid here.
                is_float = true;
                self.bump();
            } else if c == 'e' || c == 'E' {
                is_float = true;
                self.bump();
                if let Some('+' | '-') = self.peek() {
                    self.bump();
                }
            } else {
                break;
            }
        }
        let text: String = self.src[ds..self.pos]
            .chars()
            .filter(|&c| c != '_')
            .collect();
        if text.is_empty() || text == "." {
            return Err(self.err(start, self.pos.max(start + 1), "expected a number"));
        }
        if is_float {
            let v: f64 = text
                .parse()
                .map_err(|_| self.err(start, self.pos, format!("bad float `{text}`")))?;
            Ok(self.node(Value::Float(if neg { -v } else { v }), start))
        } else {
            let v: i128 = text
                .parse()
                .map_err(|_| self.err(start, self.pos, format!("bad integer `{text}`")))?;
            Ok(self.node(Value::Int(if neg { -v } else { v }), start))
        }
    }

    fn escape(&mut self, start: usize) -> Result<char, ParseError> {
        let esc_start = self.pos - 1;
        match self.bump() {
            Some('n') => Ok('\n'),
            Some('t') => Ok('\t'),
            Some('r') => Ok('\r'),
            Some('0') => Ok('\0'),
            Some('\\') => Ok('\\'),
            Some('"') => Ok('"'),
            Some('\'') => Ok('\''),
            Some('u') => {
                if self.bump() != Some('{') {
                    return Err(self.err(esc_start, self.pos, "expected `\\u{...}`"));
                }
                let hs = self.pos;
                while self.peek().is_some_and(|c| c.is_ascii_hexdigit()) {
                    self.bump();
                }
                let hex = &self.src[hs..self.pos];
                if self.bump() != Some('}') {
                    return Err(self.err(esc_start, self.pos, "expected `}` ending `\\u{...}`"));
                }
                u32::from_str_radix(hex, 16)
                    .ok()
                    .and_then(char::from_u32)
                    .ok_or_else(|| self.err(esc_start, self.pos, "bad unicode escape"))
            }
            Some(c) => Err(self.err(esc_start, self.pos, format!("unknown escape `\\{c}`"))),
            None => Err(self.err(start, self.pos, "unterminated string")),
        }
    }

    fn string(&mut self) -> Result<String, ParseError> {
        let start = self.pos;
        self.bump(); // opening quote
        let mut out = String::new();
        loop {
            match self.bump() {
                Some('"') => {
                    self.last_string = Some(Span::new(start, self.pos));
                    return Ok(out);
                }
                Some('\\') => out.push(self.escape(start)?),
                Some(c) => out.push(c),
                None => return Err(self.err(start, start + 1, "unterminated string")),
            }
        }
    }

    fn raw_string(&mut self) -> Result<String, ParseError> {
        let start = self.pos;
        self.bump(); // r
        let mut hashes = 0;
        while self.peek() == Some('#') {
            hashes += 1;
            self.bump();
        }
        if self.bump() != Some('"') {
            return Err(self.err(start, self.pos, "expected `\"` in raw string"));
        }
        let close: String = std::iter::once('"')
            .chain(std::iter::repeat_n('#', hashes))
            .collect();
        let body_start = self.pos;
        match self.src[body_start..].find(&close) {
            Some(i) => {
                self.pos = body_start + i + close.len();
                Ok(self.src[body_start..body_start + i].to_string())
            }
            None => Err(self.err(start, start + 1, "unterminated raw string")),
        }
    }

    fn char_lit(&mut self) -> Result<char, ParseError> {
        let start = self.pos;
        self.bump();
        let c = match self.bump() {
            Some('\\') => self.escape(start)?,
            Some(c) => c,
            None => return Err(self.err(start, start + 1, "unterminated char")),
        };
        if self.bump() != Some('\'') {
            return Err(self.err(start, self.pos, "expected `'` closing the char"));
        }
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(s: &str) -> Value {
        parse(s).unwrap().value
    }

    #[test]
    fn scalars() {
        assert_eq!(v("true"), Value::Bool(true));
        assert_eq!(v("-12"), Value::Int(-12));
        assert_eq!(v("1_000"), Value::Int(1000));
        assert_eq!(v("0x1F"), Value::Int(31));
        assert_eq!(v("2.5e-1"), Value::Float(0.25));
        assert_eq!(v("-inf"), Value::Float(f64::NEG_INFINITY));
        assert_eq!(v(r#""a\n\u{e9}""#), Value::Str("a\né".into()));
        assert_eq!(v(r##"r#"x"y"#"##), Value::Str("x\"y".into()));
        assert_eq!(v("'c'"), Value::Char('c'));
        assert_eq!(v("()"), Value::Unit);
        assert_eq!(v("None"), Value::Option(None));
        assert_eq!(v("Lanczos3"), Value::Ident("Lanczos3".into()));
    }

    #[test]
    fn compounds_and_comments() {
        let n = parse(
            "#![enable(implicit_some)]\n// c\nGraph(/* x /* nested */ */ a: [1, 2,], b: {\"k\": (1, 2)}, c: Some(3), d: V(1))",
        )
        .unwrap();
        let Value::Struct { name, fields } = n.value else {
            panic!()
        };
        assert_eq!(name.unwrap().name, "Graph");
        assert_eq!(fields.len(), 4);
        assert!(matches!(fields[0].1.value, Value::List(ref l) if l.len() == 2));
        assert!(
            matches!(fields[1].1.value, Value::Map(ref m) if matches!(m[0].1.value, Value::Tuple(_)))
        );
        assert!(matches!(fields[2].1.value, Value::Option(Some(_))));
        assert!(matches!(fields[3].1.value, Value::Named { .. }));
    }

    #[test]
    fn spans_cover_the_value_text() {
        let src = "(a: 1, b: \"xy\")";
        let n = parse(src).unwrap();
        let Value::Struct { fields, .. } = n.value else {
            panic!()
        };
        let b = &fields[1];
        assert_eq!(&src[b.0.span.start..b.0.span.end], "b");
        assert_eq!(&src[b.1.span.start..b.1.span.end], "\"xy\"");
    }

    #[test]
    fn errors_point_at_the_problem() {
        let src = "(a: 1, b: [1, 2)";
        let e = parse(src).unwrap_err();
        assert_eq!(e.span.start, src.find(')').unwrap());
        let e = parse("(a: 1, a: 2)").unwrap_err();
        assert!(e.message.contains("twice"), "{}", e.message);
        assert!(parse("\"abc").is_err());
        assert!(parse("(a: 1) x").is_err());
        assert!(parse("").is_err());
        assert!(parse("/* x").is_err());
    }

    #[test]
    fn nesting_is_limited_with_a_located_error() {
        let ok = format!(
            "{}1{}",
            "(".repeat(MAX_DEPTH - 1),
            ")".repeat(MAX_DEPTH - 1)
        );
        assert!(parse(&ok).is_ok());
        for n in [MAX_DEPTH, 10_000, 100_000] {
            let src = format!("{}1{}", "[".repeat(n), "]".repeat(n));
            let e = parse(&src).unwrap_err();
            assert!(e.message.contains("nest"), "{}", e.message);
            assert_eq!(e.span.start, MAX_DEPTH);
        }
        let e = parse(&"Some(".repeat(50_000)).unwrap_err();
        assert!(e.message.contains("nest"), "{}", e.message);
    }

    #[test]
    fn a_byte_order_mark_is_skipped() {
        let src = "\u{feff}(a: 1)";
        assert!(matches!(v(src), Value::Struct { .. }));
        assert_eq!(crate::line_col(src, src.find('a').unwrap()), (1, 2));
        // Anywhere else it is still an error, and a visible one.
        assert!(parse("(a: \u{feff}1)").is_err());
    }

    #[test]
    fn a_missing_closing_quote_is_called_an_unterminated_string() {
        let src = "(a: (p: \"x.png), b: \"c\")";
        let e = parse(src).unwrap_err();
        assert!(
            e.message.starts_with("unterminated string"),
            "{}",
            e.message
        );
        assert_eq!(e.span.start, src.find('"').unwrap());
        assert!(e.help.unwrap().contains("right before `c`"));
        let src = "Graph(nodes: {\n  \"a\": (kind: \"x),\n  \"b\": (kind: \"y\"),\n})";
        let e = parse(src).unwrap_err();
        assert!(
            e.message.starts_with("unterminated string"),
            "{}",
            e.message
        );
        assert!(e.help.unwrap().contains("line break"));
        // A string followed by a separator is not suspected.
        let e = parse("(a: \"x\" 1)").unwrap_err();
        assert!(e.message.starts_with("expected"), "{}", e.message);
    }
}
