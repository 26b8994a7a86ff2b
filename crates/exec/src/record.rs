//! Run records: what a run did, as JSON.

use serde::Serialize;

/// One node's entry in a run record.
#[derive(Serialize, Debug, Clone)]
pub struct RecordNode {
    /// Node id.
    pub id: String,
    /// Node kind.
    pub kind: String,
    /// Node version.
    pub version: u32,
    /// Cache key (hex), when computed.
    pub key: Option<String>,
    /// `computed`, `cached`, `failed` or `skipped`.
    pub status: &'static str,
    /// Error message, for failed and skipped nodes.
    pub error: Option<String>,
    /// Wall time in milliseconds (of this run; a cached node's time is the lookup).
    pub wall_ms: f64,
    /// Parameters, defaults included.
    pub params: serde_json::Value,
    /// Output port → content hash (hex).
    pub outputs: serde_json::Map<String, serde_json::Value>,
}

/// A run record, written as JSON after every run.
#[derive(Serialize, Debug, Clone)]
pub struct RunRecord {
    /// Record format version.
    pub format: u32,
    /// relievo version.
    pub relievo_version: String,
    /// git commit of the relievo build, when known.
    pub git_commit: Option<String>,
    /// The graph file.
    pub graph: String,
    /// blake3 of the graph text and overrides.
    pub graph_hash: String,
    /// Parameter overrides given on the command line.
    pub overrides: Vec<String>,
    /// Seconds since the Unix epoch when the run started.
    pub started_unix: f64,
    /// Worker threads.
    pub jobs: usize,
    /// Wall time of the run in milliseconds.
    pub wall_ms: f64,
    /// Corrupt cache entries discarded during the run.
    pub corrupt_discarded: u64,
    /// Every node.
    pub nodes: Vec<RecordNode>,
}
