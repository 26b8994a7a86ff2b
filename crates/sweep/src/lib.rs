//! Sweeps: many runs of relievo graphs from one RON file, over the shared cache.
//!
//! A sweep file names graphs, inputs (files, or sample folders of a dataset with truth),
//! parameter axes (lists, ranges, seeds, zipped axes) and what to collect from each run:
//!
//! ```ron
//! Sweep(
//!     graphs: [Graph(name: "eq4_9", file: "../graphs/layers.ron")],
//!     inputs: [Files(set: "painting.path", files: ["../data/bench/*_256.png"])],
//!     axes: [List(set: "solve.w_flow", values: [0, 5, 10]), Range(set: "solve.w_edge", from: 0, to: 2, step: 1)],
//!     collect: [Json(node: "solve", port: "report", fields: ["rmse_0_255"])],
//! )
//! ```
//!
//! [`load_sweep`] checks it (errors at file:line:col, like graph files); [`expand`] makes the
//! frozen [`Manifest`] — one [`RunSpec`] per graph × point × input with its full overrides and
//! graph hash, every graph loaded and type-checked — which [`save_manifest`] writes before
//! anything runs; [`run_sweep`] evaluates the runs one after another with the executor, so
//! each run after the first finds the shared prefix in the content-addressed cache; each
//! run's [`Row`] is saved as it finishes, and [`write_results`] merges the rows present into
//! `results.csv` and `results.json` (the same call merges the shards of a cluster array).
//! Every run's outputs go to `OUT/points/<run id>/`, so points never overwrite each other.

mod manifest;
mod report;
mod run;
mod spec;

pub use manifest::{Manifest, RunSpec, compose, expand, graph_texts, load_run, shard};
pub use report::{ReportFiles, write_report};
pub use run::{
    Quiet, Results, Row, SweepOptions, SweepProgress, SweepReport, gather_rows, manifest_path,
    metric_columns, read_manifest, results_csv, run_sweep, save_manifest, write_results,
};
pub use spec::{
    Axis, Collect, GraphEntry, Input, InputSpec, Prepare, Sweep, load_sweep, parse_sweep,
};
