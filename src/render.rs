//! Rendering errors and reports for people.

use codespan_reporting::diagnostic::{Diagnostic, Label};
use codespan_reporting::files::SimpleFile;
use codespan_reporting::term;
use relievo_graph::GraphError;

/// A graph error as a compiler-style diagnostic: message, `file:line:col`, the source line
/// with the span underlined, and the help text.
#[must_use]
pub fn graph_error(e: &GraphError) -> String {
    let file = SimpleFile::new(e.file.as_str(), e.snippet_source.as_ref());
    let mut msg = String::new();
    if let Some(n) = &e.node {
        msg.push_str(&format!("node `{n}`: "));
    }
    msg.push_str(&e.message);
    let len = e.snippet_source.len();
    let span = e.span.start.min(len)..e.span.end.min(len).max(e.span.start.min(len));
    let mut d = Diagnostic::error().with_message(msg);
    if !e.snippet_source.is_empty() {
        d = d.with_labels(vec![Label::primary((), span)]);
    }
    if let Some(h) = &e.help {
        d = d.with_notes(vec![format!("help: {h}")]);
    }
    let mut out = String::new();
    let config = term::Config::default();
    if term::emit_to_string(&mut out, &config, &file, &d).is_err() || e.snippet_source.is_empty() {
        out = format!("error: {e}\n");
    } else {
        // codespan shows `┌─ file:line:col`; keep a plain one-line form first for grep-ability.
        out = format!("{e}\n{out}");
    }
    out
}
