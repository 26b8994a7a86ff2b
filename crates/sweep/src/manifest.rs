//! Expanding a sweep into its frozen manifest: one run per graph × point × input, each with
//! the full overrides and the hash of the graph they make.

use crate::spec::{Axis, Input, Sweep, file_error, sanitize};
use relievo_graph::{Graph, GraphError, Override, load_str};
use relievo_node::Registry;
use relievo_ron::{Span, Value};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One run: a graph at one point of the axes on one input.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Unique id, also its output folder's name: `graph.input.pNNN`.
    pub id: String,
    /// The graph entry's name.
    pub graph: String,
    /// The graph file, as the sweep resolves it.
    pub graph_file: String,
    /// The input's name.
    pub input: String,
    /// Index of the point in the graph's axes product.
    pub point: usize,
    /// The swept and fixed parameters of this run: (`node.param`, RON text).
    pub params: Vec<(String, String)>,
    /// Every override the run applies, in order (inputs, fixed, axes, output folders).
    pub overrides: Vec<String>,
    /// The run's output folder, relative to the sweep's out folder.
    pub out_dir: String,
    /// blake3 of the composed graph text and the overrides (the run record's `graph_hash`).
    pub graph_hash: String,
}

/// A sweep's frozen manifest, saved in the out folder before anything runs.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    /// Format version.
    pub format: u32,
    /// The sweep file.
    pub sweep: String,
    /// blake3 of the sweep file's text.
    pub sweep_hash: String,
    /// The sweep's description.
    pub description: Option<String>,
    /// The parameter columns of the results, in order.
    pub columns: Vec<String>,
    /// Every run, in execution order (graph, then input, then point).
    pub runs: Vec<RunSpec>,
}

/// The graph text with the sweep's `add` nodes appended to its `nodes` map (on the last
/// node's line, so the graph's own line numbers stay true).
///
/// # Errors
/// When the graph text has no `nodes: {…}` map (one error).
pub fn compose(graph_src: &str, label: &str, add: &[String]) -> Result<String, Vec<GraphError>> {
    if add.is_empty() {
        return Ok(graph_src.to_string());
    }
    let no_nodes = || {
        file_error(
            label,
            "the graph has no `nodes: {…}` map to add the sweep's nodes to".into(),
        )
    };
    let root = relievo_ron::parse(graph_src).map_err(|e| {
        let (line, col) = relievo_ron::line_col(graph_src, e.span.start);
        vec![GraphError {
            line,
            col,
            ..file_error(label, format!("syntax error: {}", e.message))
        }]
    })?;
    let Value::Struct { fields, .. } = &root.value else {
        return Err(vec![no_nodes()]);
    };
    let nodes = fields
        .iter()
        .find(|(k, _)| k.name == "nodes")
        .map(|(_, v)| v)
        .ok_or_else(|| vec![no_nodes()])?;
    let Value::Map(entries) = &nodes.value else {
        return Err(vec![no_nodes()]);
    };
    let (at, lead) = match entries.last() {
        Some((_, v)) => (v.span.end, ", "),
        None => (nodes.span.start + 1, ""),
    };
    let mut out = String::with_capacity(graph_src.len() + 256);
    out.push_str(&graph_src[..at]);
    out.push_str(lead);
    out.push_str(&add.join(", "));
    out.push_str(&graph_src[at..]);
    Ok(out)
}

/// RON string literal of a path.
pub(crate) fn ron_path(p: &Path) -> String {
    format!("{:?}", p.to_string_lossy())
}

/// The points of a product of axes: each a list of (`node.param`, RON text).
fn product(axes: &[&Axis]) -> Vec<Vec<(String, String)>> {
    let mut points: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for a in axes {
        let mut next = Vec::with_capacity(points.len() * a.values.len());
        for p in &points {
            for v in &a.values {
                let mut q = p.clone();
                q.extend(a.columns.iter().cloned().zip(v.iter().cloned()));
                next.push(q);
            }
        }
        points = next;
    }
    points
}

/// A run's graph: the composed text loaded with the run's overrides.
///
/// # Errors
/// The graph's errors, each at its file, line and column.
pub fn load_run(
    text: &str,
    file: &Path,
    registry: &Registry,
    overrides: &[String],
) -> Result<Graph, Vec<GraphError>> {
    let base = match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let ovs: Vec<Override> = overrides
        .iter()
        .map(|o| {
            o.parse::<Override>()
                .map_err(|e| vec![file_error("--set", e)])
        })
        .collect::<Result<_, _>>()?;
    let mut g = load_str(text, &file.display().to_string(), &base, registry, &ovs)?;
    g.file = file.to_path_buf();
    Ok(g)
}

/// The composed text of each graph entry (read once).
///
/// # Errors
/// An unreadable graph file, or one without a `nodes` map while the sweep adds nodes.
pub fn graph_texts(sweep: &Sweep) -> Result<Vec<String>, Vec<GraphError>> {
    sweep
        .graphs
        .iter()
        .map(|g| {
            let label = g.file.display().to_string();
            let src = std::fs::read_to_string(&g.file).map_err(|e| {
                vec![file_error(
                    &label,
                    format!("cannot read the graph file: {e}"),
                )]
            })?;
            compose(&src, &label, &sweep.add)
        })
        .collect()
}

/// Expands `sweep` over `inputs` into its manifest; every run's graph is loaded and checked.
/// Output files and folders of each run go to `out/points/<run id>/`, by their file name.
///
/// # Errors
/// Every problem of every graph (the first run of each graph that fails), with positions.
pub fn expand(
    sweep: &Sweep,
    inputs: &[Input],
    registry: &Registry,
    out: &Path,
) -> Result<Manifest, Vec<GraphError>> {
    let out_abs = std::path::absolute(out).unwrap_or_else(|_| out.to_path_buf());
    let texts = graph_texts(sweep)?;
    let mut runs = Vec::new();
    let mut errors = Vec::new();
    let mut columns: Vec<String> = Vec::new();
    for ((entry, text), span) in sweep.graphs.iter().zip(&texts).zip(&sweep.graph_spans) {
        let fixed: Vec<String> = entry.set.iter().map(|(k, v)| format!("{k}={v}")).collect();
        // Which parameters name outputs (from the graph as the entry fixes it).
        let probe = match load_run(text, &entry.file, registry, &fixed) {
            Ok(g) => g,
            Err(e) => {
                errors.extend(e);
                errors.push(at_entry(sweep, *span, &entry.name));
                continue;
            }
        };
        let mut taken: Vec<String> = Vec::new();
        let mut redirects: Vec<(String, String)> = Vec::new();
        for n in &probe.nodes {
            for op in n.kind.output_paths(&n.params) {
                let base = Path::new(&op.path)
                    .file_name()
                    .map_or_else(|| op.param.clone(), |s| sanitize(&s.to_string_lossy()));
                let mut name = base.clone();
                if taken.contains(&name) {
                    name = format!("{}-{base}", sanitize(&n.id));
                }
                taken.push(name.clone());
                redirects.push((format!("{}.{}", n.id, op.param), name));
            }
        }
        let axes: Vec<&Axis> = sweep.axes.iter().chain(&entry.axes).collect();
        for a in &axes {
            for c in &a.columns {
                if !columns.contains(c) {
                    columns.push(c.clone());
                }
            }
        }
        for (k, _) in &entry.set {
            if !columns.contains(k) {
                columns.push(k.clone());
            }
        }
        let points = product(&axes);
        let mut failed = false;
        for input in inputs {
            for (pi, point) in points.iter().enumerate() {
                let id = format!("{}.{}.p{pi:03}", entry.name, input.name);
                let out_dir = format!("points/{id}");
                let mut overrides: Vec<String> = input
                    .set
                    .iter()
                    .map(|(k, p)| format!("{k}={}", ron_path(p)))
                    .collect();
                overrides.extend(fixed.iter().cloned());
                overrides.extend(point.iter().map(|(k, v)| format!("{k}={v}")));
                for (param, name) in &redirects {
                    let p = out_abs.join(&out_dir).join(name);
                    overrides.push(format!("{param}={}", ron_path(&p)));
                }
                let g = if failed {
                    None
                } else {
                    match load_run(text, &entry.file, registry, &overrides) {
                        Ok(g) => Some(g),
                        Err(e) => {
                            errors.extend(e);
                            errors.push(at_entry(
                                sweep,
                                *span,
                                &format!("{} (run {id})", entry.name),
                            ));
                            failed = true;
                            None
                        }
                    }
                };
                let Some(g) = g else { continue };
                let mut params = entry.set.clone();
                params.extend(point.iter().cloned());
                runs.push(RunSpec {
                    id,
                    graph: entry.name.clone(),
                    graph_file: entry.file.display().to_string(),
                    input: input.name.clone(),
                    point: pi,
                    params,
                    overrides,
                    out_dir,
                    graph_hash: g.source_hash.to_hex(),
                });
            }
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    Ok(Manifest {
        format: 1,
        sweep: sweep.file.display().to_string(),
        sweep_hash: sweep.hash.to_hex(),
        description: sweep.description.clone(),
        columns,
        runs,
    })
}

fn at_entry(sweep: &Sweep, span: Span, name: &str) -> GraphError {
    let (line, col) = relievo_ron::line_col(&sweep.src, span.start);
    GraphError {
        file: sweep.file.display().to_string(),
        line,
        col,
        span,
        node: None,
        message: format!("graph `{name}` of the sweep is invalid (errors above)"),
        help: None,
        snippet_source: sweep.src.clone(),
    }
}

/// The runs of shard `index` of `count` (0-based): a contiguous slice, so runs sharing a
/// prefix (one graph on one input) mostly stay on one machine.
#[must_use]
pub fn shard(runs: &[RunSpec], index: usize, count: usize) -> &[RunSpec] {
    let n = runs.len();
    let count = count.max(1);
    let lo = n * index.min(count) / count;
    let hi = n * (index + 1).min(count) / count;
    &runs[lo..hi]
}
