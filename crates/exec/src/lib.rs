//! Evaluating a graph.
//!
//! For each node, in dependency order and in parallel where independent:
//!
//! 1. **Key** = blake3 over (kind, node version, canonical parameters, the *content* hash of
//!    each connected input, the content hash of each file the node reads) — see [`node_key`].
//!    Because inputs enter by content hash, a node that re-runs and produces identical bytes
//!    stops the recomputation there (early cutoff).
//! 2. **Lookup**: a key record in the store whose output objects exist (and whose written
//!    files are still on disk with the recorded content) is a hit; the outputs are not loaded
//!    unless a downstream node has to run.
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
pub use run::{ExecOptions, NodeReport, Reporter, RunReport, SilentReporter, Status, execute};
