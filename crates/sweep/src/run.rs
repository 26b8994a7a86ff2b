//! Running a manifest's runs over the shared cache, and the results files.

use crate::manifest::{Manifest, RunSpec, graph_texts, load_run};
use crate::spec::{Collect, Sweep};
use relievo_exec::{ExecOptions, RunReport, SilentReporter, Status, execute};
use relievo_node::{Registry, ValueType};
use relievo_store::{Store, write_atomic};
use relievo_value::decode_stream;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value as Json};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One row of the results: one run's parameters, collected metrics, times and cache use.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The run's id.
    pub run: String,
    /// Graph entry name.
    pub graph: String,
    /// Input name.
    pub input: String,
    /// Point index.
    pub point: usize,
    /// `node.param` → value (numbers as numbers, other RON text as strings).
    pub params: Map<String, Json>,
    /// Collected figures: column → number (or null where a field was missing).
    pub metrics: Map<String, Json>,
    /// Images of this run for the report (paths relative to the out folder).
    pub images: Vec<String>,
    /// `ok` or `failed`.
    pub status: String,
    /// The failures, when any.
    pub error: Option<String>,
    /// Wall time of the run (ms).
    pub wall_ms: f64,
    /// Sum of the computed nodes' wall times (ms).
    pub node_ms: f64,
    /// Nodes computed.
    pub computed: usize,
    /// Nodes served from the cache.
    pub cached: usize,
    /// The run record, relative to the out folder.
    pub record: Option<String>,
    /// The run's output folder, relative to the out folder.
    pub out_dir: String,
    /// The run's graph hash (as in the manifest and the run record).
    pub graph_hash: String,
}

/// How to run a sweep.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// The out folder (manifest, results, run records, points).
    pub out: PathBuf,
    /// Worker threads of each run (0: one per core).
    pub jobs: usize,
    /// Version string for run records.
    pub tool_version: String,
    /// git commit for run records.
    pub git_commit: Option<String>,
}

/// Hears about a sweep as it goes (the CLI draws a progress bar with an ETA).
pub trait SweepProgress: Sync {
    /// `total` runs are about to run.
    fn start(&self, _total: usize) {}
    /// A run starts.
    fn run_started(&self, _run: &RunSpec) {}
    /// A run is done.
    fn run_done(&self, _row: &Row) {}
    /// All done.
    fn finish(&self) {}
}

/// Reports nothing.
pub struct Quiet;
impl SweepProgress for Quiet {}

/// `DIR/manifest.json`.
#[must_use]
pub fn manifest_path(out: &Path) -> PathBuf {
    out.join("manifest.json")
}

/// Saves the manifest into `out` before anything runs. An existing manifest that differs is
/// replaced unless `frozen` (a shard of a running array must not see another sweep).
///
/// # Errors
/// When it cannot be written, or differs while `frozen`.
pub fn save_manifest(out: &Path, m: &Manifest, frozen: bool) -> Result<bool, String> {
    let path = manifest_path(out);
    if let Ok(bytes) = std::fs::read(&path)
        && let Ok(old) = serde_json::from_slice::<Manifest>(&bytes)
    {
        if old == *m {
            return Ok(false);
        }
        if frozen {
            return Err(format!(
                "{} was made from another version of the sweep (or its graphs): a shard runs the manifest the array was made with; write the new sweep to another --out",
                path.display()
            ));
        }
    }
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let json = serde_json::to_vec_pretty(m).map_err(|e| e.to_string())?;
    write_atomic(&path, &json).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(true)
}

/// Reads `DIR/manifest.json`.
///
/// # Errors
/// When it is missing or unreadable.
pub fn read_manifest(out: &Path) -> Result<Manifest, String> {
    let path = manifest_path(out);
    let bytes = std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    serde_json::from_slice(&bytes).map_err(|e| format!("{}: {e}", path.display()))
}

fn row_path(out: &Path, id: &str) -> PathBuf {
    out.join("rows").join(format!("{id}.json"))
}

/// A value's RON text as JSON: a number when it is one, else the text.
fn param_json(text: &str) -> Json {
    if let Ok(i) = text.parse::<i64>() {
        return Json::from(i);
    }
    match text.parse::<f64>() {
        Ok(f) if f.is_finite() => Json::from(f),
        _ => Json::String(text.trim_matches('"').to_string()),
    }
}

/// Numbers at `field` (`a.b` nested) of `doc`.
fn field_of<'a>(doc: &'a Json, field: &str) -> Option<&'a Json> {
    field.split('.').try_fold(doc, |d, k| d.get(k))
}

fn string_output(
    store: &Store,
    report: &RunReport,
    node: &str,
    port: &str,
) -> Result<String, String> {
    let n = report
        .node(node)
        .ok_or_else(|| format!("collect: no node `{node}` in the graph"))?;
    let hash = n
        .outputs
        .iter()
        .find(|(p, _)| **p == port)
        .map(|(_, h)| *h)
        .ok_or_else(|| format!("collect: node `{node}` has no output `{port}` in this run"))?;
    let bytes = store
        .get_object(&hash)
        .map_err(|e| e.to_string())?
        .ok_or_else(|| format!("collect: `{node}.{port}` is not in the cache"))?;
    let v = decode_stream(&ValueType::of::<String>(), &bytes)
        .map_err(|e| format!("collect: `{node}.{port}` is not a text output: {e}"))?;
    v.downcast_ref::<String>()
        .cloned()
        .ok_or_else(|| format!("collect: `{node}.{port}` is not a text output"))
}

/// The figures `collect` asks for from one finished run.
fn collect_metrics(
    collect: &[Collect],
    store: &Store,
    report: &RunReport,
    run: &RunSpec,
    out: &Path,
) -> (Map<String, Json>, Vec<String>, Vec<String>) {
    let mut metrics = Map::new();
    let mut images = Vec::new();
    let mut problems = Vec::new();
    for c in collect {
        match c {
            Collect::Json {
                node,
                port,
                fields,
                prefix,
            } => {
                let col = |f: &str| {
                    if prefix.is_empty() {
                        f.to_string()
                    } else {
                        format!("{prefix}.{f}")
                    }
                };
                let doc = string_output(store, report, node, port).and_then(|text| {
                    serde_json::from_str::<Json>(&text)
                        .map_err(|e| format!("collect: `{node}.{port}` is not JSON: {e}"))
                });
                match doc {
                    Ok(doc) if fields.is_empty() => {
                        if let Some(obj) = doc.as_object() {
                            for (k, v) in obj {
                                if v.is_number() {
                                    metrics.insert(col(k), v.clone());
                                }
                            }
                        }
                    }
                    Ok(doc) => {
                        for f in fields {
                            let v = field_of(&doc, f).filter(|v| v.is_number()).cloned();
                            metrics.insert(col(f), v.unwrap_or(Json::Null));
                        }
                    }
                    Err(e) => {
                        problems.push(e);
                        for f in fields {
                            metrics.insert(col(f), Json::Null);
                        }
                    }
                }
            }
            Collect::Times { nodes } => {
                for id in nodes {
                    let ms = report.node(id).map(|n| n.wall.as_secs_f64() * 1e3);
                    metrics.insert(format!("ms.{id}"), ms.map_or(Json::Null, Json::from));
                }
            }
            Collect::Images { files } => {
                for f in files {
                    let rel = format!("{}/{f}", run.out_dir);
                    if out.join(&rel).is_file() {
                        images.push(rel);
                    }
                }
            }
        }
    }
    (metrics, images, problems)
}

/// The result of [`run_sweep`].
#[derive(Clone, Debug)]
pub struct SweepReport {
    /// This invocation's rows, in manifest order.
    pub rows: Vec<Row>,
    /// Wall time of the whole invocation.
    pub wall_ms: f64,
}

/// Runs `runs` (the manifest's, or a shard of them) one after another, each with
/// `opts.jobs` threads over `store`, so that every run after the first of a graph on an input
/// finds the shared prefix (image, palette, flow…) in the cache. Each run's row is saved in
/// `out/rows/` as soon as it is done (a killed sweep keeps what it finished) and its run
/// record in `out/runs/`.
///
/// # Errors
/// Only when the sweep's graphs cannot be read or a row cannot be written; a failing run is a
/// row with `status: failed`.
pub fn run_sweep(
    sweep: &Sweep,
    runs: &[RunSpec],
    registry: &Registry,
    store: &Store,
    opts: &SweepOptions,
    progress: &dyn SweepProgress,
) -> Result<SweepReport, String> {
    let started = Instant::now();
    let texts = graph_texts(sweep).map_err(|e| {
        e.iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join("\n")
    })?;
    let runs_dir = opts.out.join("runs");
    let targets: Vec<String> = sweep.targets.clone();
    progress.start(runs.len());
    let mut rows = Vec::with_capacity(runs.len());
    for run in runs {
        progress.run_started(run);
        let gi = sweep
            .graphs
            .iter()
            .position(|g| g.name == run.graph)
            .ok_or_else(|| format!("run {}: the sweep has no graph `{}`", run.id, run.graph))?;
        let entry = &sweep.graphs[gi];
        let row = match load_run(&texts[gi], &entry.file, registry, &run.overrides) {
            Err(errs) => failed_row(
                run,
                errs.iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join("; "),
            ),
            Ok(g) if g.source_hash.to_hex() != run.graph_hash => failed_row(
                run,
                format!(
                    "{} changed since the manifest was made: run the sweep again (without --shard) to refreeze it",
                    entry.file.display()
                ),
            ),
            Ok(g) => {
                // A target this graph lacks (the floor has no `save_regions`) is not asked
                // of it; none at all would mean the whole graph, so that is an error.
                let idx: Vec<usize> = targets.iter().filter_map(|t| g.index_of(t)).collect();
                if targets.is_empty() || !idx.is_empty() {
                    let exec = ExecOptions {
                        jobs: opts.jobs,
                        runs_dir: Some(runs_dir.clone()),
                        targets: idx,
                        tool_version: opts.tool_version.clone(),
                        git_commit: opts.git_commit.clone(),
                        overrides: run.overrides.clone(),
                    };
                    let report = execute(&g, store, &exec, &SilentReporter);
                    row_of(sweep, store, run, &report, &opts.out)
                } else {
                    failed_row(
                        run,
                        format!(
                            "none of the targets is in the graph: {}",
                            targets.join(", ")
                        ),
                    )
                }
            }
        };
        let json = serde_json::to_vec_pretty(&row).map_err(|e| e.to_string())?;
        let path = row_path(&opts.out, &run.id);
        write_atomic(&path, &json).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        progress.run_done(&row);
        rows.push(row);
    }
    progress.finish();
    Ok(SweepReport {
        rows,
        wall_ms: started.elapsed().as_secs_f64() * 1e3,
    })
}

fn base_row(run: &RunSpec) -> Row {
    Row {
        run: run.id.clone(),
        graph: run.graph.clone(),
        input: run.input.clone(),
        point: run.point,
        params: run
            .params
            .iter()
            .map(|(k, v)| (k.clone(), param_json(v)))
            .collect(),
        metrics: Map::new(),
        images: Vec::new(),
        status: "ok".into(),
        error: None,
        wall_ms: 0.0,
        node_ms: 0.0,
        computed: 0,
        cached: 0,
        record: None,
        out_dir: run.out_dir.clone(),
        graph_hash: run.graph_hash.clone(),
    }
}

fn failed_row(run: &RunSpec, error: String) -> Row {
    Row {
        status: "failed".into(),
        error: Some(error),
        ..base_row(run)
    }
}

fn row_of(sweep: &Sweep, store: &Store, run: &RunSpec, report: &RunReport, out: &Path) -> Row {
    let mut row = base_row(run);
    let (metrics, images, mut problems) = collect_metrics(&sweep.collect, store, report, run, out);
    row.metrics = metrics;
    row.images = images;
    row.wall_ms = report.wall.as_secs_f64() * 1e3;
    row.node_ms = report
        .nodes
        .iter()
        .filter(|n| n.status == Status::Computed)
        .map(|n| n.wall.as_secs_f64() * 1e3)
        .sum();
    row.computed = report.computed().len();
    row.cached = report.cached().len();
    row.record = report.record_path.as_ref().map(|p| {
        p.strip_prefix(out)
            .unwrap_or(p)
            .to_string_lossy()
            .replace('\\', "/")
    });
    for n in &report.nodes {
        match &n.status {
            Status::Failed(e) => problems.insert(0, format!("node `{}`: {e}", n.id)),
            Status::Skipped(_) | Status::Computed | Status::Cached | Status::NotRequested => {}
        }
    }
    if let Some(e) = &report.record_error {
        problems.push(e.clone());
    }
    if !report.ok() || !problems.is_empty() {
        row.status = if report.ok() { "ok" } else { "failed" }.into();
        row.error = Some(problems.join("; "));
    }
    row
}

/// The rows saved in `out/rows/` for the manifest's runs (a finished shard's, or an earlier
/// invocation's), in manifest order, and the ids of the runs that have none yet.
#[must_use]
pub fn gather_rows(out: &Path, manifest: &Manifest) -> (Vec<Row>, Vec<String>) {
    let mut rows = Vec::new();
    let mut missing = Vec::new();
    for r in &manifest.runs {
        let row = std::fs::read(row_path(out, &r.id))
            .ok()
            .and_then(|b| serde_json::from_slice::<Row>(&b).ok())
            .filter(|row| row.graph_hash == r.graph_hash);
        match row {
            Some(row) => rows.push(row),
            None => missing.push(r.id.clone()),
        }
    }
    (rows, missing)
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn json_cell(v: Option<&Json>) -> String {
    match v {
        None | Some(Json::Null) => String::new(),
        Some(Json::String(s)) => s.clone(),
        Some(v) => v.to_string(),
    }
}

/// The metric columns of `rows`, in first-seen order.
#[must_use]
pub fn metric_columns(rows: &[Row]) -> Vec<String> {
    let mut cols: Vec<String> = Vec::new();
    for r in rows {
        for k in r.metrics.keys() {
            if !cols.contains(k) {
                cols.push(k.clone());
            }
        }
    }
    cols
}

/// `results.csv`: one line per row; parameters, metrics, then times and cache use.
#[must_use]
pub fn results_csv(manifest: &Manifest, rows: &[Row]) -> String {
    let metrics = metric_columns(rows);
    let mut head: Vec<String> = ["run", "graph", "input", "point"]
        .map(String::from)
        .to_vec();
    head.extend(manifest.columns.iter().cloned());
    head.extend(metrics.iter().cloned());
    head.extend(
        [
            "wall_ms", "node_ms", "computed", "cached", "status", "record", "error",
        ]
        .map(String::from),
    );
    let mut out = head
        .iter()
        .map(|h| csv_field(h))
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    for r in rows {
        let mut cells = vec![
            r.run.clone(),
            r.graph.clone(),
            r.input.clone(),
            r.point.to_string(),
        ];
        cells.extend(manifest.columns.iter().map(|c| json_cell(r.params.get(c))));
        cells.extend(metrics.iter().map(|c| json_cell(r.metrics.get(c))));
        cells.push(format!("{:.3}", r.wall_ms));
        cells.push(format!("{:.3}", r.node_ms));
        cells.push(r.computed.to_string());
        cells.push(r.cached.to_string());
        cells.push(r.status.clone());
        cells.push(r.record.clone().unwrap_or_default());
        cells.push(r.error.clone().unwrap_or_default());
        out.push_str(
            &cells
                .iter()
                .map(|c| csv_field(c))
                .collect::<Vec<_>>()
                .join(","),
        );
        out.push('\n');
    }
    out
}

/// What [`write_results`] wrote.
#[derive(Clone, Debug)]
pub struct Results {
    /// Every row present, in manifest order.
    pub rows: Vec<Row>,
    /// Runs without a row yet (other shards still running, or failed to start).
    pub missing: Vec<String>,
}

/// Writes `out/results.csv` and `out/results.json` from every row saved for the manifest's
/// runs (so a shard's call, or `--collect` after all shards, merges them).
///
/// # Errors
/// When a file cannot be written.
pub fn write_results(out: &Path, manifest: &Manifest) -> Result<Results, String> {
    let (rows, missing) = gather_rows(out, manifest);
    let csv = results_csv(manifest, &rows);
    let json = serde_json::json!({
        "sweep": manifest.sweep,
        "sweep_hash": manifest.sweep_hash,
        "description": manifest.description,
        "columns": manifest.columns,
        "metrics": metric_columns(&rows),
        "runs": manifest.runs.len(),
        "missing": missing,
        "rows": rows,
    });
    let bytes = serde_json::to_vec_pretty(&json).map_err(|e| e.to_string())?;
    for (name, b) in [
        ("results.csv", csv.as_bytes()),
        ("results.json", &bytes[..]),
    ] {
        let p = out.join(name);
        write_atomic(&p, b).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
    }
    Ok(Results { rows, missing })
}
