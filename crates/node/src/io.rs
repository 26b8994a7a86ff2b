//! What a running node sees: its inputs, its outputs, and the engine's services.

use crate::ports::PortSpec;
use relievo_value::{AnyValue, Value};
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// An error from a node's run. Carries a message and, optionally, its cause chain.
#[derive(Debug)]
pub struct NodeError {
    message: String,
}

impl NodeError {
    /// An error with a message.
    pub fn msg(message: impl Into<String>) -> Self {
        NodeError {
            message: message.into(),
        }
    }
    /// Prefixes the message with context.
    #[must_use]
    pub fn context(self, ctx: impl fmt::Display) -> Self {
        NodeError {
            message: format!("{ctx}: {}", self.message),
        }
    }
    /// The message.
    #[must_use]
    pub fn message(&self) -> &str {
        &self.message
    }
}

impl fmt::Display for NodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl<E: std::error::Error> From<E> for NodeError {
    /// The error's message followed by its causes, each cause left out when the message so far
    /// already says it (many errors repeat their source's text in their own).
    fn from(e: E) -> Self {
        let mut message = e.to_string();
        let mut src = e.source();
        while let Some(s) = src {
            let text = s.to_string();
            if !text.is_empty() && !message.contains(&text) {
                message.push_str(": ");
                message.push_str(&text);
            }
            src = s.source();
        }
        NodeError { message }
    }
}

/// Adds context to an error on its way into a [`NodeError`]:
/// `encode_png(&img, &opts).context("swatch PNG")?` reads `swatch PNG: <the error>`.
pub trait Context<T> {
    /// The error converted into a [`NodeError`] and prefixed with `ctx`.
    ///
    /// # Errors
    /// When `self` is an error.
    fn context(self, ctx: impl fmt::Display) -> Result<T, NodeError>;
}

impl<T, E: Into<NodeError>> Context<T> for Result<T, E> {
    fn context(self, ctx: impl fmt::Display) -> Result<T, NodeError> {
        self.map_err(|e| e.into().context(ctx))
    }
}

/// Receives progress of a long computation (the CLI draws it as a progress bar).
pub trait ProgressSink: Send + Sync {
    /// Sets the position (out of the total given when the bar was made).
    fn set(&self, pos: u64);
    /// Marks the bar done.
    fn finish(&self);
}

/// A progress handle; finishes itself when dropped.
pub struct Progress {
    sink: Box<dyn ProgressSink>,
    pos: std::sync::atomic::AtomicU64,
}

impl Progress {
    /// A handle over a sink.
    #[must_use]
    pub fn new(sink: Box<dyn ProgressSink>) -> Self {
        Progress {
            sink,
            pos: std::sync::atomic::AtomicU64::new(0),
        }
    }
    /// A handle that reports nowhere.
    #[must_use]
    pub fn hidden() -> Self {
        struct Null;
        impl ProgressSink for Null {
            fn set(&self, _: u64) {}
            fn finish(&self) {}
        }
        Progress::new(Box::new(Null))
    }
    /// Advances by `n` (thread-safe: call it from rayon workers).
    pub fn inc(&self, n: u64) {
        let p = self.pos.fetch_add(n, std::sync::atomic::Ordering::Relaxed) + n;
        self.sink.set(p);
    }
    /// Sets the position.
    pub fn set(&self, pos: u64) {
        self.pos.store(pos, std::sync::atomic::Ordering::Relaxed);
        self.sink.set(pos);
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.sink.finish();
    }
}

/// Services the engine gives a running node.
pub trait NodeEnv: Sync {
    /// Resolves a path written in a parameter (relative to the graph file's directory).
    fn resolve(&self, path: &str) -> PathBuf;
    /// Writes an output file atomically (temp file + rename) and records its content hash,
    /// so the engine can tell later whether the file is still what this node wrote.
    ///
    /// # Errors
    /// The I/O error.
    fn write_file(&self, path: &Path, bytes: &[u8]) -> std::io::Result<()>;
    /// Replaces the folder `dir` as a whole by one holding exactly `files` (names relative to
    /// `dir`, `/`-separated), so no file of an earlier output stays behind, and records the
    /// files like [`NodeEnv::write_file`]. The engine writes a temp folder and renames it into
    /// place; this default writes the files one by one (for test environments).
    ///
    /// # Errors
    /// The I/O error.
    fn write_folder(&self, dir: &Path, files: &[(String, Vec<u8>)]) -> std::io::Result<()> {
        for (name, bytes) in files {
            self.write_file(&dir.join(name), bytes)?;
        }
        Ok(())
    }
    /// A progress bar for `total` steps labelled `label`.
    fn progress(&self, label: &str, total: u64) -> Progress;
}

/// Inputs and outputs of one run of a node.
pub struct Io<'a> {
    node_id: &'a str,
    inputs: &'a BTreeMap<&'static str, AnyValue>,
    output_specs: &'a [PortSpec],
    outputs: BTreeMap<&'static str, AnyValue>,
    env: &'a dyn NodeEnv,
}

impl<'a> Io<'a> {
    /// Made by the engine.
    #[must_use]
    pub fn new(
        node_id: &'a str,
        inputs: &'a BTreeMap<&'static str, AnyValue>,
        output_specs: &'a [PortSpec],
        env: &'a dyn NodeEnv,
    ) -> Self {
        Io {
            node_id,
            inputs,
            output_specs,
            outputs: BTreeMap::new(),
            env,
        }
    }

    /// The id of the node in its graph (for messages).
    #[must_use]
    pub fn node_id(&self) -> &str {
        self.node_id
    }

    /// A required input.
    ///
    /// # Errors
    /// When the port is not connected or holds another type (the graph checker prevents both).
    pub fn input<T: Value>(&self, port: &str) -> Result<&'a T, NodeError> {
        self.optional_input(port)?
            .ok_or_else(|| NodeError::msg(format!("input `{port}` is not connected")))
    }

    /// An optional input: `None` when not connected.
    ///
    /// # Errors
    /// When the port holds another type.
    pub fn optional_input<T: Value>(&self, port: &str) -> Result<Option<&'a T>, NodeError> {
        match self.inputs.get(port) {
            None => Ok(None),
            Some(v) => v.downcast_ref::<T>().map(Some).ok_or_else(|| {
                NodeError::msg(format!(
                    "input `{port}` holds {}, not {}",
                    v.value_type().name,
                    T::TYPE_NAME
                ))
            }),
        }
    }

    /// Sets an output.
    ///
    /// # Panics
    /// When the node did not declare the port, or declared another type: a programming error
    /// in the node, caught by its tests.
    pub fn set<T: Value>(&mut self, port: &str, value: T) {
        let spec = self
            .output_specs
            .iter()
            .find(|s| s.name == port)
            .unwrap_or_else(|| panic!("node `{}` sets undeclared output `{port}`", self.node_id));
        assert_eq!(
            spec.ty.name,
            T::TYPE_NAME,
            "output `{port}` declared as {}, set as {}",
            spec.ty.name,
            T::TYPE_NAME
        );
        self.outputs.insert(spec.name, AnyValue::new(value));
    }

    /// Resolves a path written in a parameter.
    #[must_use]
    pub fn resolve(&self, path: &str) -> PathBuf {
        self.env.resolve(path)
    }

    /// Writes an output file atomically; see [`NodeEnv::write_file`].
    ///
    /// # Errors
    /// The I/O error, with the path.
    pub fn write_file(&self, path: &Path, bytes: &[u8]) -> Result<(), NodeError> {
        self.env
            .write_file(path, bytes)
            .map_err(|e| NodeError::msg(format!("cannot write {}: {e}", path.display())))
    }

    /// Replaces the output folder `dir` as a whole by one holding exactly `files` (names
    /// relative to `dir`); see [`NodeEnv::write_folder`]. A node that writes a folder owns it:
    /// files other nodes put there are removed by the next write.
    ///
    /// # Errors
    /// The I/O error, with the folder.
    pub fn write_folder(&self, dir: &Path, files: &[(String, Vec<u8>)]) -> Result<(), NodeError> {
        self.env
            .write_folder(dir, files)
            .map_err(|e| NodeError::msg(format!("cannot write the folder {}: {e}", dir.display())))
    }

    /// A progress bar for a long computation.
    #[must_use]
    pub fn progress(&self, label: &str, total: u64) -> Progress {
        self.env.progress(label, total)
    }

    /// The outputs set so far (for the engine).
    #[must_use]
    pub fn into_outputs(self) -> BTreeMap<&'static str, AnyValue> {
        self.outputs
    }
}
