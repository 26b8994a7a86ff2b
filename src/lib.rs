//! The `relievo` command-line program: the node registry of every node family, and the
//! commands `run`, `watch`, `check`, `nodes` and `cache`.
//!
//! The library half exists so that workspace integration tests and benchmarks can build the
//! same registry and call the same command functions as the binary.

pub mod bench_strokes;
pub mod cli;
mod render;
pub mod runs;
pub mod sweep;
pub mod synth;
pub mod train_edges;
pub mod train_merge;

pub use relievo_exec as exec;
pub use relievo_graph as graph;
pub use relievo_node as node;
pub use relievo_nodes_metrics::eval;
pub use relievo_store as store;
pub use relievo_watch as watch;

use relievo_node::Registry;

/// Every node kind this build of relievo knows.
#[must_use]
pub fn registry() -> Registry {
    let mut r = Registry::new();
    relievo_nodes_image::register(&mut r);
    relievo_nodes_strokeset::register(&mut r);
    relievo_nodes_strokes::register(&mut r);
    relievo_nodes_metrics::register(&mut r);
    relievo_nodes_palette::register(&mut r);
    relievo_nodes_flow::register(&mut r);
    relievo_nodes_layers::register(&mut r);
    relievo_nodes_relief::register(&mut r);
    relievo_nodes_mesh::register(&mut r);
    relievo_nodes_synth::register(&mut r);
    relievo_nodes_segment::register(&mut r);
    relievo_nodes_edgenet::register(&mut r);
    relievo_nodes_baseline::register(&mut r);
    relievo_nodes_edit::register(&mut r);
    r
}

/// The version of this build.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit of this build, when it was built from a git checkout.
#[must_use]
pub fn git_commit() -> Option<String> {
    let c = env!("RELIEVO_GIT_COMMIT");
    (!c.is_empty()).then(|| c.to_string())
}
