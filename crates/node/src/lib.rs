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
mod registry;

pub use io::{Io, NodeEnv, NodeError, Progress, ProgressSink};
pub use memory::MemoryEnv;
pub use params::{ParamError, ParamSpec, ParsedParams, did_you_mean, json_to_ron};
pub use registry::{NodeKind, PortSpec, Ports, Registry};
pub use relievo_value::{AnyValue, Value, ValueType};

/// Parameters of a node: a serde struct with defaults for every field.
///
/// Write it as `#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]` with
/// `#[serde(default, deny_unknown_fields)]`; each field's doc comment becomes its user-facing
/// documentation in `relievo nodes`. Its JSON serialisation (declaration order of fields) is the
/// canonical encoding hashed into cache keys, so equal parameters always give equal keys
/// whether a default was written out or left implicit.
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
