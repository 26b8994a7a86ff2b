//! How to write a relievo node.
//!
//! A node kind is a type implementing [`Node`]: a stable name (`family.verb`), a version
//! (bump it when results change), a doc text, a parameter struct, typed ports, and one
//! function [`Node::run`]. The algorithm itself lives in a plain function of its `nodes/`
//! crate; the node is a few lines of adapter:
//!
//! ```
//! use relievo_node::{Io, Node, NodeError, Ports, Registry};
//! use schemars::JsonSchema;
//! use serde::{Deserialize, Serialize};
//!
//! /// Parameters of `demo.scale`.
//! #[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
//! #[serde(default, deny_unknown_fields)]
//! pub struct ScaleParams {
//!     /// Factor applied to the input.
//!     pub factor: f64,
//! }
//!
//! pub struct Scale;
//! impl Node for Scale {
//!     const KIND: &'static str = "demo.scale";
//!     const VERSION: u32 = 1;
//!     const DOC: &'static str = "Multiplies a number by `factor`.";
//!     type Params = ScaleParams;
//!     fn ports(p: &mut Ports) {
//!         p.input::<f64>("x", "the number").output::<f64>("y", "x · factor");
//!     }
//!     fn run(params: &ScaleParams, io: &mut Io<'_>) -> Result<(), NodeError> {
//!         let x = *io.input::<f64>("x")?;
//!         io.set("y", x * params.factor);
//!         Ok(())
//!     }
//! }
//!
//! let mut registry = Registry::new();
//! registry.add::<Scale>(); // registering is one line
//! assert!(registry.get("demo.scale").is_some());
//! ```

mod io;
mod memory;
mod params;
mod ports;
mod registry;
mod validate;

pub use validate::check_params;

pub use io::{Context, Io, NodeEnv, NodeError, Progress, ProgressSink};
pub use memory::MemoryEnv;
pub use params::{ParamError, ParamSpec, ParsedParams, did_you_mean, json_to_ron};
pub use ports::{PortSpec, Ports};
pub use registry::{NodeKind, OutputPath, Registry};
pub use relievo_value::{AnyValue, Value, ValueType};

/// Parameters of a node: a serde struct with defaults for every field.
///
/// Write it as `#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]` with
/// `#[serde(default, deny_unknown_fields)]`; each field's doc comment becomes its user-facing
/// documentation in `relievo nodes`. Its JSON serialisation (declaration order of fields) is the
/// canonical encoding hashed into cache keys, so equal parameters always give equal keys
/// whether a default was written out or left implicit.
///
/// Constraints are declared once per field, with schemars attributes, and checked when a graph
/// is loaded (so `relievo check` reports them at their line and column) and shown by
/// `relievo nodes`:
///
/// - `#[schemars(range(min = 1, max = 64))]`: inclusive bounds;
/// - `#[schemars(extend("exclusiveMinimum" = 0))]` (or `"exclusiveMaximum"`): strict bounds;
/// - `#[schemars(extend("enum" = [8, 16]))]`: the allowed values;
/// - `#[schemars(length(min = 1))]`: a required (non-empty) string, or a list's item count;
/// - `#[schemars(inner(range(min = 1)))]`: bounds on every item of a list.
///
/// Every floating-point parameter must be finite; that needs no attribute. Parameters that size
/// an allocation are bounded so that no value can ask for more than [`MAX_PIXELS`] pixels.
pub trait Params:
    serde::Serialize
    + serde::de::DeserializeOwned
    + schemars::JsonSchema
    + Default
    + Send
    + Sync
    + 'static
{
}
impl<T> Params for T where
    T: serde::Serialize
        + serde::de::DeserializeOwned
        + schemars::JsonSchema
        + Default
        + Send
        + Sync
        + 'static
{
}

/// Parameters of a node that has none.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NoParams {}

/// A node kind.
pub trait Node: Send + Sync + 'static {
    /// Stable name, `family.verb` (e.g. `palette.hull`). Part of every cache key.
    const KIND: &'static str;
    /// Bump when the results of the same inputs and parameters change. Part of every cache key.
    const VERSION: u32;
    /// What the node does, for `relievo nodes` (first line: a one-line summary).
    const DOC: &'static str;
    /// The parameter struct.
    type Params: Params;
    /// Declares the typed input and output ports.
    fn ports(ports: &mut Ports);
    /// Files the node reads, as written in its parameters (relative paths are resolved against
    /// the graph file's directory). The engine hashes their content into the cache key and the
    /// watcher watches them. A directory stands for every file under it (recursively; hidden
    /// `.`-files skipped).
    fn reads(_params: &Self::Params) -> Vec<String> {
        Vec::new()
    }
    /// Runs the node: read inputs from `io`, set every output.
    ///
    /// # Errors
    /// [`NodeError`] for bad inputs or parameters; never panic on user data.
    fn run(params: &Self::Params, io: &mut Io<'_>) -> Result<(), NodeError>;
}

/// The most pixels an image a node makes may have: 2²⁸ (268 435 456, e.g. 16384 × 16384).
///
/// One limit for the whole program: `image.load` refuses larger files, and every parameter that
/// sizes an allocation (a target size, a scale, a preview side, a radius) is bounded by it, so
/// that no graph can ask for an allocation the machine cannot make (which would abort the
/// process instead of failing the node).
pub const MAX_PIXELS: u64 = 1 << 28;

/// Checks that an image of `width × height` pixels is within [`MAX_PIXELS`].
///
/// # Errors
/// A [`NodeError`] naming `what` (the parameters that asked for it, with their values) and
/// the size.
pub fn check_pixels(what: &str, width: u64, height: u64) -> Result<(), NodeError> {
    match width.checked_mul(height) {
        Some(n) if n <= MAX_PIXELS => Ok(()),
        n => Err(NodeError::msg(format!(
            "{what} asks for a {width} × {height} image ({} pixels), above the limit of \
             {MAX_PIXELS} pixels (2^28)",
            n.map_or_else(|| "more than 2^64".to_string(), |n| n.to_string())
        ))),
    }
}
