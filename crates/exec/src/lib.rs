//! Evaluating a graph.
//!
//! For each node, in dependency order and in parallel where independent:
//!
//! 1. **Key** = blake3 over (kind, node version, canonical parameters, the *content* hash of
//!    each connected input, the content hash of each file the node reads) — see [`node_key`].
//!    Because inputs enter by content hash, a node that re-runs and produces identical bytes
//!    stops the recomputation there (early cutoff).
//! 2. **Lookup**: a key record in the store whose output objects exist is a hit; the outputs
//!    are not loaded unless a downstream node has to run. The files and folders the node
//!    wrote are part of the entry: recorded relative to the graph file, kept as copies in the
//!    store, and written again at the paths *this* graph resolves when they are missing or
//!    differ — so the same graph in another folder, on a shared cache, gets its own files.
//! 3. **Miss**: load the inputs (from memory, or from the store; a corrupt stored input is
//!    discarded and its producer recomputed), run the node, encode and store each output, then
//!    the key record (objects first, so a record never names a missing object).
//!
//! A failing or panicking node fails alone; its descendants are skipped, independent branches
//! go on. Every run can write a JSON run record ([`ExecOptions::runs_dir`]).

mod key;
mod record;
mod run;

pub use key::{KEY_SCHEMA, node_key};
pub use record::RunRecord;
pub use run::{
    ExecOptions, NodeReport, Reporter, RunReport, SilentReporter, Status, effective_jobs, execute,
};
