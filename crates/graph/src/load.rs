//! Parsing and validating a graph.

use crate::{GraphError, Override};
use petgraph::graph::{DiGraph, NodeIndex};
use relievo_node::{NodeKind, OutputPath, ParsedParams, Registry, did_you_mean};
use relievo_ron::{Ident, Node as RonNode, Span, Value as RonValue};
use relievo_value::{ContentHash, hash_bytes};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A connected input: port `port` of this node reads output `from_port` of node `from`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Edge {
    /// Input port of this node.
    pub port: &'static str,
    /// Index of the source node in [`Graph::nodes`].
    pub from: usize,
    /// Output port of the source node.
    pub from_port: &'static str,
}

/// A validated node.
#[derive(Clone, Debug)]
pub struct GraphNode {
    /// Its id in the graph.
    pub id: String,
    /// Its kind.
    pub kind: Arc<NodeKind>,
    /// Its parameters, parsed and with defaults filled in.
    pub params: ParsedParams,
    /// Its connected inputs, in the order the kind declares its ports.
    pub inputs: Vec<Edge>,
    /// Line of the node's id in the file (for run-time messages).
    pub line: usize,
}

/// A validated graph: every kind known, every parameter typed, every edge type-checked, no
/// cycles.
#[derive(Clone, Debug)]
pub struct Graph {
    /// The file as given.
    pub file: PathBuf,
    /// The directory relative paths in parameters are resolved against (the file's).
    pub base_dir: PathBuf,
    /// blake3 of the file bytes and the overrides.
    pub source_hash: ContentHash,
    /// The graph's `description`, if any.
    pub description: Option<String>,
    /// Nodes in file order.
    pub nodes: Vec<GraphNode>,
    /// Node indices in a topological order (inputs before the nodes that read them; ties in
    /// file order).
    pub order: Vec<usize>,
}

impl Graph {
    /// Index of the node with id `id`.
    #[must_use]
    pub fn index_of(&self, id: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.id == id)
    }

    /// For each node, the nodes that read one of its outputs.
    #[must_use]
    pub fn dependents(&self) -> Vec<Vec<usize>> {
        let mut d = vec![Vec::new(); self.nodes.len()];
        for (i, n) in self.nodes.iter().enumerate() {
            for e in &n.inputs {
                if !d[e.from].contains(&i) {
                    d[e.from].push(i);
                }
            }
        }
        d
    }

    /// Resolves a path written in a parameter against [`Graph::base_dir`].
    #[must_use]
    pub fn resolve(&self, path: &str) -> PathBuf {
        resolve(&self.base_dir, path)
    }

    /// Every file a node reads, resolved, with the index of the node.
    #[must_use]
    pub fn reads(&self) -> Vec<(usize, PathBuf)> {
        self.nodes
            .iter()
            .enumerate()
            .flat_map(|(i, n)| {
                n.kind
                    .reads(&n.params)
                    .into_iter()
                    .map(move |p| (i, resolve(&self.base_dir, &p)))
            })
            .collect()
    }
}

fn resolve(base: &Path, path: &str) -> PathBuf {
    let p = Path::new(path);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

/// Reads, parses and validates the graph file at `path`.
///
/// # Errors
/// Every problem found, each with file, line, column and node id; an unreadable file gives a
/// single error at 1:1.
pub fn load(
    path: &Path,
    registry: &Registry,
    overrides: &[Override],
) -> Result<Graph, Vec<GraphError>> {
    let label = path.display().to_string();
    let file_error = |line: usize, col: usize, message: String| {
        vec![GraphError {
            file: label.clone(),
            line,
            col,
            span: Span::default(),
            node: None,
            message,
            help: None,
            snippet_source: Arc::from(""),
        }]
    };
    let bytes = std::fs::read(path)
        .map_err(|e| file_error(1, 1, format!("cannot read the graph file: {e}")))?;
    let src = match String::from_utf8(bytes) {
        Ok(s) => s,
        Err(e) => {
            let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
            // Valid up to there, so this cannot fail.
            let good = std::str::from_utf8(good).unwrap_or("");
            let (line, col) = relievo_ron::line_col(good, good.len());
            return Err(file_error(
                line,
                col,
                format!(
                    "the graph file is not UTF-8 text (byte {} is not valid UTF-8)",
                    good.len()
                ),
            ));
        }
    };
    let base = path
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let base = if base.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        base
    };
    let mut g = load_str(&src, &label, &base, registry, overrides)?;
    g.file = path.to_path_buf();
    Ok(g)
}

/// Parses and validates graph text. `label` names the file in errors; relative paths in
/// parameters resolve against `base_dir`.
///
/// # Errors
/// Every problem found; see [`load`].
pub fn load_str(
    src: &str,
    label: &str,
    base_dir: &Path,
    registry: &Registry,
    overrides: &[Override],
) -> Result<Graph, Vec<GraphError>> {
    let mut cx = Cx {
        src: Arc::from(src),
        label: label.to_string(),
        errors: Vec::new(),
        override_texts: Vec::new(),
    };
    let mut hasher_input = src.as_bytes().to_vec();
    for o in overrides {
        hasher_input.extend_from_slice(b"\0--set\0");
        hasher_input.extend_from_slice(o.to_string().as_bytes());
    }
    let source_hash = hash_bytes(&hasher_input);

    let root = match relievo_ron::parse(src) {
        Ok(r) => r,
        Err(e) => {
            cx.error(e.span, None, format!("syntax error: {}", e.message), e.help);
            return Err(cx.errors);
        }
    };
    let Some((description, entries)) = parse_graph(&mut cx, &root) else {
        return Err(cx.errors);
    };
    let override_nodes = cx.parse_overrides(overrides, &entries, src.len());
    let (pending, ids, writes) = node_pass(&mut cx, &entries, registry, &override_nodes);
    check_override_nodes(&mut cx, overrides, &ids);
    let node_ids: Vec<&str> = pending.iter().map(|p| p.id.as_str()).collect();
    check_writes(&mut cx, &writes, &node_ids, base_dir);
    let (edges, edge_spans) = edge_pass(&mut cx, &pending, &ids);
    cycle_pass(&mut cx, &pending, &edges, &edge_spans);

    if !cx.errors.is_empty() {
        cx.errors
            .sort_by_key(|e| (e.file != cx.label, e.line, e.col));
        return Err(cx.errors);
    }

    let order = topo_order(&edges);
    let nodes = pending
        .into_iter()
        .zip(edges)
        .map(|(p, inputs)| GraphNode {
            line: relievo_ron::line_col(src, p.id_span.start).0,
            id: p.id,
            kind: p.kind.expect("no errors: kind known"),
            params: p.params.expect("no errors: params parsed"),
            inputs,
        })
        .collect();
    Ok(Graph {
        file: PathBuf::from(label),
        base_dir: base_dir.to_path_buf(),
        source_hash,
        description,
        nodes,
        order,
    })
}

/// A node of pass 1: its id, kind and parameters, and its inputs as written.
struct Pending<'a> {
    id: String,
    id_span: Span,
    kind: Option<Arc<NodeKind>>,
    params: Option<ParsedParams>,
    inputs: Vec<(Ident, &'a RonNode)>,
}

/// (node index, what it writes, where the path is written), for the collision check.
type Writes = Vec<(usize, OutputPath, Span)>;

/// The node entries of a graph: (id, span of the id, the node's body).
type Entries<'a> = Vec<(String, Span, &'a RonNode)>;

/// Each node's edges, and the span of each edge (producer, consumer) in the graph text.
type Edges = (Vec<Vec<Edge>>, HashMap<(usize, usize), Span>);

/// The `Graph(…)` around the nodes: its description and the node entries (id, id span, body).
fn parse_graph<'a>(cx: &mut Cx, root: &'a RonNode) -> Option<(Option<String>, Entries<'a>)> {
    match &root.value {
        RonValue::Struct { name: Some(n), .. } | RonValue::Named { name: n, .. }
            if n.name == "Graph" => {}
        RonValue::Struct { name: Some(n), .. } | RonValue::Named { name: n, .. } => {
            cx.error(
                n.span,
                None,
                format!("a graph file holds `Graph(…)`, not `{}(…)`", n.name),
                Some("write `Graph(nodes: { … })`".into()),
            );
            return None;
        }
        other => {
            cx.error(
                root.span,
                None,
                format!("a graph file holds `Graph(…)`, found {}", other.describe()),
                Some("write `Graph(nodes: { … })`".into()),
            );
            return None;
        }
    }
    let top = cx.expect_struct(root, "the graph", None)?;
    let mut description = None;
    let mut nodes_value = None;
    for (k, v) in &top {
        match k.name.as_str() {
            "description" => match v.as_str() {
                Some(s) => description = Some(s.to_string()),
                None => cx.error(v.span, None, "`description` must be a string", None),
            },
            "nodes" => nodes_value = Some(*v),
            _ => cx.unknown_field(k, &["nodes", "description"], "graph field", None),
        }
    }
    let Some(nodes_value) = nodes_value else {
        cx.error(
            root.span,
            None,
            "the graph has no `nodes`",
            Some("add `nodes: { \"id\": (kind: \"…\"), … }`".into()),
        );
        return None;
    };
    let entries: Vec<(String, Span, &RonNode)> = match &nodes_value.value {
        RonValue::Map(m) => m
            .iter()
            .filter_map(|(k, v)| match &k.value {
                RonValue::Str(s) | RonValue::Ident(s) => Some((s.clone(), k.span, v)),
                _ => {
                    cx.error(
                        k.span,
                        None,
                        "node ids are strings, e.g. \"painting\"",
                        None,
                    );
                    None
                }
            })
            .collect(),
        RonValue::Struct { fields, .. } => fields
            .iter()
            .map(|(k, v)| (k.name.clone(), k.span, v))
            .collect(),
        other => {
            cx.error(
                nodes_value.span,
                None,
                format!(
                    "`nodes` must be a map {{\"id\": (kind: …)}}, found {}",
                    other.describe()
                ),
                None,
            );
            return None;
        }
    };
    Some((description, entries))
}

/// Pass 1: ids, kinds and parameters (with the `--set` overrides merged in) of every node.
fn node_pass<'a>(
    cx: &mut Cx,
    entries: &[(String, Span, &'a RonNode)],
    registry: &Registry,
    override_nodes: &HashMap<String, Vec<(Ident, RonNode)>>,
) -> (Vec<Pending<'a>>, HashMap<String, usize>, Writes) {
    let mut ids: HashMap<String, usize> = HashMap::new();
    let mut pending: Vec<Pending<'_>> = Vec::new();
    let mut writes: Writes = Vec::new();

    for (id, id_span, body) in entries {
        if !valid_id(id) {
            cx.error(
                *id_span,
                Some(id),
                format!("`{id}` is not a valid node id"),
                Some(
                    "use letters, digits, `_` and `-` (no dots: `.` separates node and port)"
                        .into(),
                ),
            );
        }
        if ids.contains_key(id) {
            cx.error(
                *id_span,
                Some(id),
                format!("node id `{id}` is used twice"),
                None,
            );
            continue;
        }
        ids.insert(id.clone(), pending.len());
        let mut p = Pending {
            id: id.clone(),
            id_span: *id_span,
            kind: None,
            params: None,
            inputs: Vec::new(),
        };
        let Some(fields) = cx.expect_struct(body, "a node", Some(id)) else {
            pending.push(p);
            continue;
        };
        let mut kind_v = None;
        let mut params_v = None;
        for (k, v) in &fields {
            match k.name.as_str() {
                "kind" => kind_v = Some(*v),
                "params" => params_v = Some(*v),
                "inputs" => match v.as_fields() {
                    Some(f) => p.inputs = f,
                    None => match &v.value {
                        RonValue::Map(m) => {
                            for (key, _) in m {
                                cx.error(
                                    key.span,
                                    Some(id),
                                    "input port names are strings, e.g. \"image\"",
                                    None,
                                );
                            }
                        }
                        _ => cx.error(
                            v.span,
                            Some(id),
                            "`inputs` must be a map {\"port\": \"node.port\"}",
                            None,
                        ),
                    },
                },
                _ => cx.unknown_field(k, &["kind", "params", "inputs"], "node field", Some(id)),
            }
        }
        let Some(kind_v) = kind_v else {
            cx.error(
                *id_span,
                Some(id),
                "node has no `kind`",
                Some("add `kind: \"…\"`; `relievo nodes` lists them".to_string()),
            );
            pending.push(p);
            continue;
        };
        let Some(kind_name) = kind_v.as_str() else {
            cx.error(
                kind_v.span,
                Some(id),
                "`kind` must be a string like \"image.load\"",
                None,
            );
            pending.push(p);
            continue;
        };
        let Some(kind) = registry.get(kind_name) else {
            let names = registry.names();
            let help = did_you_mean(kind_name, &names)
                .map(|s| format!("did you mean `{s}`?"))
                .or_else(|| Some("`relievo nodes` lists the node kinds".into()));
            cx.error(
                kind_v.span,
                Some(id),
                format!("unknown node kind `{kind_name}`"),
                help,
            );
            pending.push(p);
            continue;
        };
        // Merge overrides into the params block.
        let merged;
        let params_node = match override_nodes.get(id.as_str()) {
            Some(ovs) => {
                merged = merge_params(params_v, ovs);
                Some(&merged)
            }
            None => params_v,
        };
        match kind.parse_params(params_node) {
            Ok(pp) => {
                for out in kind.output_paths(&pp) {
                    let span = params_node
                        .and_then(RonNode::as_fields)
                        .and_then(|f| f.into_iter().find(|(k, _)| k.name == out.param))
                        .map_or(*id_span, |(_, v)| v.span);
                    writes.push((pending.len(), out, span));
                }
                p.params = Some(pp);
            }
            Err(e) => {
                let span = e
                    .span
                    .unwrap_or_else(|| params_v.map_or(*id_span, |v| v.span));
                cx.error(
                    span,
                    Some(id),
                    format!("parameter error ({}): {}", kind.kind, e.message),
                    e.help,
                );
            }
        }
        p.kind = Some(kind.clone());
        pending.push(p);
    }
    (pending, ids, writes)
}

/// `--set` overrides naming a node the graph does not have.
fn check_override_nodes(cx: &mut Cx, overrides: &[Override], ids: &HashMap<String, usize>) {
    for o in overrides {
        if !ids.contains_key(&o.node) {
            let names: Vec<&str> = ids.keys().map(String::as_str).collect();
            let help = did_you_mean(&o.node, &names).map(|s| format!("did you mean `{s}`?"));
            cx.errors.push(GraphError {
                file: "--set".into(),
                line: 1,
                col: 1,
                span: Span::new(0, o.node.len()),
                node: Some(o.node.clone()),
                message: format!("`--set {o}`: the graph has no node `{}`", o.node),
                help,
                snippet_source: Arc::from(o.to_string()),
            });
        }
    }
}

/// Pass 2: every input's reference resolved to an edge, types checked, required inputs
/// connected. Returns each node's edges (in the kind's port order) and each edge's span.
fn edge_pass(cx: &mut Cx, pending: &[Pending<'_>], ids: &HashMap<String, usize>) -> Edges {
    let mut edges: Vec<Vec<Edge>> = vec![Vec::new(); pending.len()];
    let mut edge_spans: HashMap<(usize, usize), Span> = HashMap::new();
    let id_list: Vec<&str> = pending.iter().map(|p| p.id.as_str()).collect();
    for (i, p) in pending.iter().enumerate() {
        let Some(kind) = &p.kind else { continue };
        let id = Some(p.id.as_str());
        for (port, refv) in &p.inputs {
            let Some(spec) = kind.input(&port.name) else {
                let names: Vec<&str> = kind.inputs.iter().map(|s| s.name).collect();
                let help = did_you_mean(&port.name, &names)
                    .map(|s| format!("did you mean `{s}`?"))
                    .or_else(|| {
                        Some(if names.is_empty() {
                            format!("{} has no inputs", kind.kind)
                        } else {
                            format!("{} inputs: {}", kind.kind, names.join(", "))
                        })
                    });
                cx.error(
                    port.span,
                    id,
                    format!("{} has no input port `{}`", kind.kind, port.name),
                    help,
                );
                continue;
            };
            let Some(r) = refv.as_str() else {
                cx.error(refv.span, id, "an input is a reference \"node.port\"", None);
                continue;
            };
            let Some((src_id, src_port)) = r.split_once('.') else {
                cx.error(
                    refv.span,
                    id,
                    format!("`{r}` is not a reference \"node.port\""),
                    None,
                );
                continue;
            };
            let Some(&j) = ids.get(src_id) else {
                let help = did_you_mean(src_id, &id_list).map(|s| format!("did you mean `{s}`?"));
                cx.error(
                    refv.span,
                    id,
                    format!("input `{}` reads from unknown node `{src_id}`", port.name),
                    help,
                );
                continue;
            };
            let Some(src_kind) = &pending[j].kind else {
                continue;
            };
            let Some(out) = src_kind.output(src_port) else {
                let names: Vec<&str> = src_kind.outputs.iter().map(|s| s.name).collect();
                let help = did_you_mean(src_port, &names)
                    .map(|s| format!("did you mean `{src_id}.{s}`?"))
                    .or_else(|| {
                        Some(format!(
                            "{} outputs: {}",
                            src_kind.kind,
                            if names.is_empty() {
                                "none".to_string()
                            } else {
                                names.join(", ")
                            }
                        ))
                    });
                cx.error(
                    refv.span,
                    id,
                    format!(
                        "node `{src_id}` ({}) has no output `{src_port}`",
                        src_kind.kind
                    ),
                    help,
                );
                continue;
            };
            if out.ty != spec.ty {
                cx.error(
                    refv.span,
                    id,
                    format!(
                        "type mismatch: input `{}` of {} takes {}, but `{r}` is {}",
                        port.name, kind.kind, spec.ty.name, out.ty.name
                    ),
                    None,
                );
                continue;
            }
            edge_spans.insert((j, i), refv.span);
            edges[i].push(Edge {
                port: spec.name,
                from: j,
                from_port: out.name,
            });
        }
        for spec in &kind.inputs {
            if !spec.optional && !p.inputs.iter().any(|(k, _)| k.name == spec.name) {
                cx.error(
                    p.id_span,
                    id,
                    format!(
                        "required input `{}` ({}) of {} is not connected",
                        spec.name, spec.ty.name, kind.kind
                    ),
                    Some(format!(
                        "add `inputs: {{\"{}\": \"node.port\"}}`",
                        spec.name
                    )),
                );
            }
        }
        // Keep inputs in declaration order.
        edges[i].sort_by_key(|e| kind.inputs.iter().position(|s| s.name == e.port));
    }
    (edges, edge_spans)
}

/// Cycles: one error per strongly connected component, at the edge that closes it.
fn cycle_pass(
    cx: &mut Cx,
    pending: &[Pending<'_>],
    edges: &[Vec<Edge>],
    edge_spans: &HashMap<(usize, usize), Span>,
) {
    let mut dag: DiGraph<usize, ()> = DiGraph::new();
    let idx: Vec<NodeIndex> = (0..pending.len()).map(|i| dag.add_node(i)).collect();
    for (i, es) in edges.iter().enumerate() {
        for e in es {
            dag.update_edge(idx[e.from], idx[i], ());
        }
    }
    for scc in petgraph::algo::tarjan_scc(&dag) {
        let self_loop = scc.len() == 1 && dag.contains_edge(scc[0], scc[0]);
        if scc.len() < 2 && !self_loop {
            continue;
        }
        let mut members: Vec<usize> = scc.iter().map(|n| dag[*n]).collect();
        members.sort_unstable();
        let cycle = find_cycle(edges, &members);
        let names: Vec<&str> = cycle.iter().map(|&i| pending[i].id.as_str()).collect();
        let last = *cycle.last().expect("non-empty cycle");
        let first = cycle[0];
        let span = edge_spans
            .get(&(last, first))
            .copied()
            .unwrap_or(pending[first].id_span);
        cx.error(
            span,
            Some(&pending[first].id),
            format!("cycle: {} → {}", names.join(" → "), names[0]),
            Some("a graph must be acyclic; break the cycle by removing one of these inputs".into()),
        );
    }
}

/// `base/path` with `.` and `..` folded lexically, for comparing output paths.
fn normalise(base: &Path, path: &str) -> PathBuf {
    use std::path::Component;
    let mut out = PathBuf::new();
    for c in resolve(base, path).components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if matches!(out.components().next_back(), Some(Component::Normal(_))) {
                    out.pop();
                } else {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// Two nodes must not write the same file or folder, and no node may write inside a folder
/// another node replaces as a whole (the replacement would delete it, and a parallel run would
/// race it).
fn check_writes(cx: &mut Cx, writes: &[(usize, OutputPath, Span)], ids: &[&str], base: &Path) {
    let paths: Vec<PathBuf> = writes
        .iter()
        .map(|(_, o, _)| normalise(base, &o.path))
        .collect();
    for (a, (ia, oa, span)) in writes.iter().enumerate() {
        for (b, (ib, ob, _)) in writes.iter().enumerate() {
            if a == b || ia == ib && oa.param == ob.param {
                continue;
            }
            let (pa, pb) = (&paths[a], &paths[b]);
            let other = ids[*ib];
            if pa == pb && a > b {
                let by = if ia == ib {
                    format!("its parameter `{}`", ob.param)
                } else {
                    format!("node `{other}`")
                };
                cx.error(
                    *span,
                    Some(ids[*ia]),
                    format!("`{}` writes {}, which {by} writes too", oa.param, oa.path),
                    Some("give each output its own path".into()),
                );
            } else if ob.folder && pa != pb && pa.starts_with(pb) {
                cx.error(
                    *span,
                    Some(ids[*ia]),
                    format!(
                        "`{}` writes {} inside the folder {}, which node `{other}` replaces as a \
                         whole (its files would be deleted)",
                        oa.param, oa.path, ob.path
                    ),
                    Some(format!(
                        "write it outside {}, or give `{other}` a folder of its own",
                        ob.path
                    )),
                );
            }
        }
    }
}

fn valid_id(id: &str) -> bool {
    !id.is_empty()
        && id
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// Kahn's algorithm, smallest index first among ready nodes (deterministic).
fn topo_order(edges: &[Vec<Edge>]) -> Vec<usize> {
    let n = edges.len();
    let mut indeg = vec![0usize; n];
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, es) in edges.iter().enumerate() {
        let mut srcs: Vec<usize> = es.iter().map(|e| e.from).collect();
        srcs.sort_unstable();
        srcs.dedup();
        indeg[i] = srcs.len();
        for s in srcs {
            out[s].push(i);
        }
    }
    let mut ready: std::collections::BTreeSet<usize> = (0..n).filter(|&i| indeg[i] == 0).collect();
    let mut order = Vec::with_capacity(n);
    while let Some(i) = ready.pop_first() {
        order.push(i);
        for &j in &out[i] {
            indeg[j] -= 1;
            if indeg[j] == 0 {
                ready.insert(j);
            }
        }
    }
    order
}

/// A cycle through the strongly connected `members`, starting at the smallest, in edge order.
fn find_cycle(edges: &[Vec<Edge>], members: &[usize]) -> Vec<usize> {
    // successors within the component
    let succ = |i: usize| -> Vec<usize> {
        let mut s: Vec<usize> = members
            .iter()
            .copied()
            .filter(|&j| edges[j].iter().any(|e| e.from == i))
            .collect();
        s.sort_unstable();
        s
    };
    let start = members[0];
    let mut path = vec![start];
    let mut seen = vec![start];
    // DFS for a path back to start.
    fn dfs(
        cur: usize,
        start: usize,
        succ: &dyn Fn(usize) -> Vec<usize>,
        path: &mut Vec<usize>,
        seen: &mut Vec<usize>,
    ) -> bool {
        for nxt in succ(cur) {
            if nxt == start {
                return true;
            }
            if !seen.contains(&nxt) {
                seen.push(nxt);
                path.push(nxt);
                if dfs(nxt, start, succ, path, seen) {
                    return true;
                }
                path.pop();
            }
        }
        false
    }
    dfs(start, start, &succ, &mut path, &mut seen);
    path
}

/// The params block with overridden fields replaced (or added).
fn merge_params(params: Option<&RonNode>, ovs: &[(Ident, RonNode)]) -> RonNode {
    let mut fields: Vec<(Ident, RonNode)> = match params.and_then(RonNode::as_fields) {
        Some(f) => f.into_iter().map(|(k, v)| (k, v.clone())).collect(),
        None => Vec::new(),
    };
    for (k, v) in ovs {
        fields.retain(|(f, _)| f.name != k.name);
        fields.push((k.clone(), v.clone()));
    }
    RonNode {
        value: RonValue::Struct { name: None, fields },
        span: params.map_or(Span::default(), |p| p.span),
    }
}

struct Cx {
    src: Arc<str>,
    label: String,
    errors: Vec<GraphError>,
    /// (start offset in the virtual text, override text) for spans past the file's end.
    override_texts: Vec<(usize, String)>,
}

impl Cx {
    fn error(
        &mut self,
        span: Span,
        node: Option<&str>,
        message: impl Into<String>,
        help: Option<String>,
    ) {
        // Spans past the file's end point into a `--set` override.
        if let Some((base, text)) = self
            .override_texts
            .iter()
            .rev()
            .find(|(b, _)| span.start >= *b && *b > 0)
        {
            let local = Span::new(span.start - base, (span.end - base).min(text.len()));
            self.errors.push(GraphError {
                file: "--set".into(),
                line: 1,
                col: relievo_ron::line_col(text, local.start).1,
                span: local,
                node: node.map(str::to_string),
                message: format!("`--set {text}`: {}", message.into()),
                help,
                snippet_source: Arc::from(text.as_str()),
            });
            return;
        }
        let (line, col) = relievo_ron::line_col(&self.src, span.start);
        self.errors.push(GraphError {
            file: self.label.clone(),
            line,
            col,
            span,
            node: node.map(str::to_string),
            message: message.into(),
            help,
            snippet_source: self.src.clone(),
        });
    }

    fn unknown_field(&mut self, k: &Ident, known: &[&str], what: &str, node: Option<&str>) {
        let help = did_you_mean(&k.name, known)
            .map(|s| format!("did you mean `{s}`?"))
            .or_else(|| Some(format!("expected one of: {}", known.join(", "))));
        self.error(k.span, node, format!("unknown {what} `{}`", k.name), help);
    }

    fn expect_struct<'a>(
        &mut self,
        v: &'a RonNode,
        what: &str,
        node: Option<&str>,
    ) -> Option<Vec<(Ident, &'a RonNode)>> {
        match (&v.value, v.as_fields()) {
            (RonValue::Struct { .. } | RonValue::Unit, Some(f)) => Some(f),
            _ => {
                self.error(
                    v.span,
                    node,
                    format!(
                        "{what} must be written `(field: value, …)`, found {}",
                        v.value.describe()
                    ),
                    None,
                );
                None
            }
        }
    }

    /// Parses each override's value; spans are shifted past the file so errors can tell them
    /// apart. Returns node id → [(param, value)].
    fn parse_overrides(
        &mut self,
        overrides: &[Override],
        _entries: &[(String, Span, &RonNode)],
        file_len: usize,
    ) -> HashMap<String, Vec<(Ident, RonNode)>> {
        let mut out: HashMap<String, Vec<(Ident, RonNode)>> = HashMap::new();
        let mut base = file_len + 1;
        for o in overrides {
            let text = o.to_string();
            let value_off = text.len() - o.value.len();
            self.override_texts.push((base, text.clone()));
            let node = match relievo_ron::parse(&o.value) {
                Ok(n) => n,
                // A bare word like out/x.png: take it as a string.
                Err(_) => RonNode {
                    value: RonValue::Str(o.value.clone()),
                    span: Span::new(0, o.value.len()),
                },
            };
            let node = shift(node, base + value_off);
            let key_off = o.node.len() + 1;
            let ident = Ident {
                name: o.param.clone(),
                span: Span::new(base + key_off, base + key_off + o.param.len()),
            };
            out.entry(o.node.clone()).or_default().push((ident, node));
            base += text.len() + 1;
        }
        out
    }
}

fn shift(mut n: RonNode, by: usize) -> RonNode {
    fn sh(s: &mut Span, by: usize) {
        s.start += by;
        s.end += by;
    }
    fn walk(n: &mut RonNode, by: usize) {
        sh(&mut n.span, by);
        match &mut n.value {
            RonValue::Option(Some(b)) => walk(b, by),
            RonValue::List(v) | RonValue::Tuple(v) => v.iter_mut().for_each(|x| walk(x, by)),
            RonValue::Map(m) => m.iter_mut().for_each(|(k, v)| {
                walk(k, by);
                walk(v, by);
            }),
            RonValue::Struct { name, fields } => {
                if let Some(nm) = name {
                    sh(&mut nm.span, by);
                }
                for (k, v) in fields {
                    sh(&mut k.span, by);
                    walk(v, by);
                }
            }
            RonValue::Named { name, items } => {
                sh(&mut name.span, by);
                items.iter_mut().for_each(|x| walk(x, by));
            }
            _ => {}
        }
    }
    walk(&mut n, by);
    n
}
