//! Graph files.
//!
//! A graph is a RON file naming nodes by id, each with a `kind`, optional `params` and
//! optional `inputs` that reference another node's output port as `"node_id.port"`:
//!
//! ```ron
//! Graph(
//!     description: "Downscale a painting and save its luminance",
//!     nodes: {
//!         "painting": (kind: "image.load", params: (path: "../data/paintings/irises.png")),
//!         "small": (kind: "image.resize", params: (max_side: 128), inputs: {"image": "painting.image"}),
//!         "gray": (kind: "image.gray", inputs: {"image": "small.image"}),
//!         "save": (kind: "image.save", params: (path: "../out/gray.png"), inputs: {"image": "gray.image"}),
//!     },
//! )
//! ```
//!
//! [`load`] parses and validates a file against a [`Registry`]: unknown kinds, ports and
//! parameters, ill-typed parameters, type mismatches between ports, missing required inputs and
//! cycles are all reported as [`GraphError`]s with the file, line and column, the node id, and
//! a "did you mean" suggestion where one is close. Every error in the file is reported, not
//! just the first.

mod error;
mod load;
mod overrides;

pub use error::GraphError;
pub use load::{Edge, Graph, GraphNode, load, load_str};
pub use overrides::Override;
pub use relievo_node::Registry;
