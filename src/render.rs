//! Rendering errors and reports for people.

use codespan_reporting::diagnostic::{Diagnostic, Label};
use codespan_reporting::files::SimpleFile;
use codespan_reporting::term;
use relievo_graph::GraphError;

/// Source lines longer than this (in characters) are shown cut around the error.
const MAX_LINE: usize = 160;
/// Characters shown on each side of the error column in a cut line.
const CONTEXT: usize = 60;
/// Messages (which quote what the file says) are cut to this many characters.
const MAX_MESSAGE: usize = 400;

/// `s` cut to at most `max` characters, keeping its start and end around an ellipsis.
#[must_use]
pub fn clip(s: &str, max: usize) -> String {
    let n = s.chars().count();
    if n <= max {
        return s.to_string();
    }
    let head: String = s.chars().take(max * 2 / 3).collect();
    let tail: String = s.chars().skip(n - max / 3).collect();
    format!(
        "{head}…({} characters cut)…{tail}",
        n - head.chars().count() - max / 3
    )
}

/// A graph error as a compiler-style diagnostic: message, `file:line:col`, the source line
/// with the span underlined, and the help text. A very long source line (a minified or
/// generated file) is shown cut to the part around the error.
#[must_use]
pub fn graph_error(e: &GraphError) -> String {
    let mut msg = String::new();
    if let Some(n) = &e.node {
        msg.push_str(&format!("node `{}`: ", clip(n, 80)));
    }
    msg.push_str(&clip(&e.message, MAX_MESSAGE));
    let help = e.help.as_deref().map(|h| clip(h, MAX_MESSAGE));
    let mut first = format!("{}:{}:{}: {msg}", e.file, e.line, e.col);
    if let Some(h) = &help {
        first.push_str(&format!(" ({h})"));
    }
    if e.snippet_source.is_empty() {
        return format!("error: {first}\n");
    }
    let src: &str = e.snippet_source.as_ref();
    let len = src.len();
    let start = floor_char(src, e.span.start.min(len));
    let end = floor_char(src, e.span.end.min(len)).max(start);
    let line_start = src[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = src[start..].find('\n').map_or(len, |i| start + i);
    if src[line_start..line_end].chars().count() > MAX_LINE {
        return format!(
            "{first}\n{}",
            cut_line(e, &msg, help.as_deref(), line_start, line_end, start, end)
        );
    }
    let file = SimpleFile::new(e.file.as_str(), src);
    let mut d = Diagnostic::error()
        .with_message(msg)
        .with_labels(vec![Label::primary((), start..end)]);
    if let Some(h) = help {
        d = d.with_notes(vec![format!("help: {h}")]);
    }
    let mut out = String::new();
    let config = term::Config::default();
    if term::emit_to_string(&mut out, &config, &file, &d).is_err() {
        return format!("error: {first}\n");
    }
    // codespan shows `┌─ file:line:col`; keep a plain one-line form first for grep-ability.
    format!("{first}\n{out}")
}

fn floor_char(s: &str, mut i: usize) -> usize {
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The diagnostic for an error on a very long line: the line cut to `CONTEXT` characters on
/// each side of the error, marked with `…`, and the span underlined within the cut.
fn cut_line(
    e: &GraphError,
    msg: &str,
    help: Option<&str>,
    line_start: usize,
    line_end: usize,
    start: usize,
    end: usize,
) -> String {
    let src: &str = e.snippet_source.as_ref();
    let line = &src[line_start..line_end];
    let col = src[line_start..start].chars().count();
    let from = col.saturating_sub(CONTEXT);
    let shown: String = line.chars().skip(from).take(2 * CONTEXT).collect();
    let shown: String = shown
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    let total = line.chars().count();
    let lead = if from > 0 { "…" } else { "" };
    let trail = if from + 2 * CONTEXT < total {
        "…"
    } else {
        ""
    };
    let span_chars = src[start..end.min(line_end)].chars().count().max(1);
    let caret_len = span_chars.min(2 * CONTEXT - (col - from));
    let num = e.line.to_string();
    let pad = " ".repeat(num.len());
    let mut out = format!(
        "error: {msg}\n{pad} ┌─ {}:{}:{}\n{pad} │\n{num} │ {lead}{shown}{trail}\n{pad} │ {}{}\n",
        e.file,
        e.line,
        e.col,
        " ".repeat(lead.chars().count() + col - from),
        "^".repeat(caret_len.max(1)),
    );
    out.push_str(&format!(
        "{pad} │\n{pad} = line {} has {total} characters; shown: {}..{}\n",
        e.line,
        from + 1,
        from + shown.chars().count()
    ));
    if let Some(h) = help {
        out.push_str(&format!("{pad} = help: {h}\n"));
    }
    out.push('\n');
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_ron::Span;
    use std::sync::Arc;

    fn err(src: &str, at: usize) -> GraphError {
        let (line, col) = relievo_ron::line_col(src, at);
        GraphError {
            file: "g.ron".into(),
            line,
            col,
            span: Span::new(at, at + 1),
            node: None,
            message: "syntax error: expected `,`".into(),
            help: None,
            snippet_source: Arc::from(src),
        }
    }

    #[test]
    fn a_long_line_is_cut_around_the_error() {
        let mut src = "x".repeat(1_000_000);
        src.replace_range(500_000..500_001, "!");
        let out = graph_error(&err(&src, 500_000));
        assert!(out.len() < 1_000, "{} bytes", out.len());
        assert!(out.contains("g.ron:1:500001"), "{out}");
        assert!(out.contains("…xxx") && out.contains("!xxx"), "{out}");
        let caret = out.lines().find(|l| l.trim_end().ends_with('^')).unwrap();
        let shown = out.lines().find(|l| l.contains('!')).unwrap();
        assert_eq!(
            caret.chars().count() - 1,
            shown.chars().position(|c| c == '!').unwrap(),
            "{out}"
        );
    }

    #[test]
    fn short_lines_are_shown_whole() {
        let src = "Graph(nodes: {\n  \"p\": (kind: 3),\n})";
        let out = graph_error(&err(src, src.find('3').unwrap()));
        assert!(out.contains("2 │   \"p\": (kind: 3),"), "{out}");
    }

    #[test]
    fn long_messages_are_clipped() {
        let s = "y".repeat(10_000);
        let c = clip(&s, 100);
        assert!(c.chars().count() < 140, "{c}");
        assert!(c.contains("characters cut"));
        assert_eq!(clip("short", 100), "short");
    }
}
