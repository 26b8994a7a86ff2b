//! Graph errors with positions.

use relievo_ron::Span;
use std::fmt;

/// A problem in a graph file (or in a `--set` override), with its position.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GraphError {
    /// The file as given (or `--set` for a command-line override).
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub col: usize,
    /// Byte range in the text shown by [`GraphError::snippet_source`] (for rendering).
    pub span: Span,
    /// The node the error is about, when there is one.
    pub node: Option<String>,
    /// What is wrong.
    pub message: String,
    /// How to fix it, e.g. "did you mean `image.load`?".
    pub help: Option<String>,
    /// The text the span points into (the graph file, or the override).
    pub snippet_source: std::sync::Arc<str>,
}

impl fmt::Display for GraphError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}: ", self.file, self.line, self.col)?;
        if let Some(n) = &self.node {
            write!(f, "node `{n}`: ")?;
        }
        f.write_str(&self.message)?;
        if let Some(h) = &self.help {
            write!(f, " ({h})")?;
        }
        Ok(())
    }
}

impl std::error::Error for GraphError {}
