//! Sweep files: RON text → a checked [`Sweep`], every problem reported at its line and column.

use relievo_graph::GraphError;
use relievo_ron::{Node, Span, Value};
use relievo_value::{ContentHash, hash_bytes};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One graph of a sweep.
#[derive(Clone, Debug)]
pub struct GraphEntry {
    /// Its name in the results (`lstroke`, `eq4_9`).
    pub name: String,
    /// The graph file, resolved against the sweep file's folder.
    pub file: PathBuf,
    /// Fixed parameters of this entry: (`node.param`, RON value text).
    pub set: Vec<(String, String)>,
    /// Axes of this entry only (after the sweep's own axes).
    pub axes: Vec<Axis>,
}

/// A parameter axis: one or more `node.param` columns (several when zipped) and the values
/// they take together.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The parameters, `node.param`.
    pub columns: Vec<String>,
    /// Each value: one RON text per column.
    pub values: Vec<Vec<String>>,
}

/// Where a sweep's inputs come from (expanded by [`Sweep::inputs`]).
#[derive(Clone, Debug)]
pub enum InputSpec {
    /// Files matching glob patterns; each file is one input, set into `set` (`node.param`).
    Files {
        /// The parameter that receives the file's path.
        set: String,
        /// Glob patterns, relative to the sweep file.
        patterns: Vec<(String, Span)>,
    },
    /// Sample folders matching glob patterns (a dataset with truth per sample); each folder is
    /// one input, and each `node.param` receives the path of its file inside the folder.
    Samples {
        /// (`node.param`, file or folder name inside the sample).
        set: Vec<(String, String)>,
        /// Glob patterns, relative to the sweep file.
        patterns: Vec<(String, Span)>,
    },
}

/// One input: a name and the absolute paths its parameters receive.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Input {
    /// Unique name (file stem, or `set/sample`).
    pub name: String,
    /// (`node.param`, absolute path).
    pub set: Vec<(String, PathBuf)>,
}

/// What to collect from each run into the results.
#[derive(Clone, Debug, PartialEq)]
pub enum Collect {
    /// Numbers from a JSON text output (`metrics.strokes`'s `metrics`, `layers.solve`'s
    /// `report`): the named fields (`a.b` for nested ones), or every numeric top-level field.
    Json {
        /// Node id.
        node: String,
        /// Output port.
        port: String,
        /// Fields; empty: every numeric top-level field.
        fields: Vec<String>,
        /// Column prefix (`prefix.field`); empty: the field name alone.
        prefix: String,
    },
    /// Wall time of these nodes (`ms.<node>`, 0 for a cache hit's lookup... its lookup time).
    Times {
        /// Node ids.
        nodes: Vec<String>,
    },
    /// Output images shown per point in the report (paths inside the run's output folder).
    Images {
        /// File names as the graph's save nodes name them (`regions.png`), or
        /// `folder/file` inside an output folder (`strokes/overlay.png`).
        files: Vec<String>,
    },
}

/// Something to make before the inputs are listed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Prepare {
    /// The stroke benchmark's sets (`relievo bench-strokes`'s), cached in `dir`.
    StrokeBench {
        /// The sets folder (resolved against the sweep file).
        dir: PathBuf,
        /// Samples per set.
        count: usize,
        /// Painting side in pixels.
        size: usize,
        /// The benchmark's seed; `None`: its default.
        seed: Option<u64>,
        /// Set names; empty: all four.
        sets: Vec<String>,
    },
}

/// A parsed, checked sweep file.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The file as given.
    pub file: PathBuf,
    /// Its folder (relative paths resolve against it).
    pub base_dir: PathBuf,
    /// Its text.
    pub src: Arc<str>,
    /// blake3 of its text.
    pub hash: ContentHash,
    /// `description`.
    pub description: Option<String>,
    /// The graphs.
    pub graphs: Vec<GraphEntry>,
    /// The inputs.
    pub inputs: Vec<InputSpec>,
    /// Axes of every graph.
    pub axes: Vec<Axis>,
    /// What to collect.
    pub collect: Vec<Collect>,
    /// Nodes added to every graph (`"id": (kind: …)` texts), e.g. a truth loader and a scorer.
    pub add: Vec<String>,
    /// Evaluate only these nodes and what they need (those a graph has); empty: every node.
    pub targets: Vec<String>,
    /// Made before the inputs are listed.
    pub prepare: Option<Prepare>,
    /// Where the graph entries start, for errors while expanding.
    pub(crate) graph_spans: Vec<Span>,
}

pub(crate) struct Cx {
    pub(crate) label: String,
    pub(crate) src: Arc<str>,
    pub(crate) errors: Vec<GraphError>,
}

impl Cx {
    pub(crate) fn error(&mut self, span: Span, message: impl Into<String>) {
        let (line, col) = relievo_ron::line_col(&self.src, span.start);
        self.errors.push(GraphError {
            file: self.label.clone(),
            line,
            col,
            span,
            node: None,
            message: message.into(),
            help: None,
            snippet_source: self.src.clone(),
        });
    }
    fn text(&self, span: Span) -> String {
        self.src[span.start..span.end].to_string()
    }
}

/// An error at 1:1 of `label`.
pub(crate) fn file_error(label: &str, message: String) -> GraphError {
    GraphError {
        file: label.to_string(),
        line: 1,
        col: 1,
        span: Span::default(),
        node: None,
        message,
        help: None,
        snippet_source: Arc::from(""),
    }
}

const TOP_FIELDS: [&str; 8] = [
    "description",
    "graphs",
    "inputs",
    "axes",
    "collect",
    "add",
    "targets",
    "prepare",
];

/// Reads and checks the sweep file at `path`.
///
/// # Errors
/// Every problem found, each at its file, line and column.
pub fn load_sweep(path: &Path) -> Result<Sweep, Vec<GraphError>> {
    let label = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| {
        vec![file_error(
            &label,
            format!("cannot read the sweep file: {e}"),
        )]
    })?;
    let src = String::from_utf8(bytes).map_err(|_| {
        vec![file_error(
            &label,
            "the sweep file is not UTF-8 text".into(),
        )]
    })?;
    let base = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    parse_sweep(&src, &label, &base).map(|mut s| {
        s.file = path.to_path_buf();
        s
    })
}

/// Parses and checks sweep text; `label` names it in errors, relative paths resolve against
/// `base_dir`.
///
/// # Errors
/// Every problem found, each at its line and column.
pub fn parse_sweep(src: &str, label: &str, base_dir: &Path) -> Result<Sweep, Vec<GraphError>> {
    let mut cx = Cx {
        label: label.to_string(),
        src: Arc::from(src),
        errors: Vec::new(),
    };
    let root = match relievo_ron::parse(src) {
        Ok(r) => r,
        Err(e) => {
            cx.error(e.span, format!("syntax error: {}", e.message));
            return Err(cx.errors);
        }
    };
    let fields = match &root.value {
        Value::Struct { name, fields } if name.as_ref().is_none_or(|n| n.name == "Sweep") => fields,
        _ => {
            cx.error(
                root.span,
                format!(
                    "expected `Sweep(graphs: …, inputs: …, axes: …, collect: …)`, found {}",
                    root.value.describe()
                ),
            );
            return Err(cx.errors);
        }
    };
    let mut sweep = Sweep {
        file: PathBuf::from(label),
        base_dir: base_dir.to_path_buf(),
        src: cx.src.clone(),
        hash: hash_bytes(src.as_bytes()),
        description: None,
        graphs: Vec::new(),
        inputs: Vec::new(),
        axes: Vec::new(),
        collect: Vec::new(),
        add: Vec::new(),
        targets: Vec::new(),
        prepare: None,
        graph_spans: Vec::new(),
    };
    let mut seen_graphs = false;
    for (k, v) in fields {
        match k.name.as_str() {
            "description" => sweep.description = string(&mut cx, v),
            "graphs" => {
                seen_graphs = true;
                for (g, span) in graphs(&mut cx, v, base_dir) {
                    sweep.graphs.push(g);
                    sweep.graph_spans.push(span);
                }
            }
            "inputs" => sweep.inputs = list(&mut cx, v, inputs_item),
            "axes" => sweep.axes = list(&mut cx, v, axis),
            "collect" => sweep.collect = list(&mut cx, v, collect_item),
            "add" => match &v.value {
                Value::Map(entries) => {
                    for (key, val) in entries {
                        if key.as_str().is_none() {
                            cx.error(key.span, "a node id is a string: \"id\": (kind: …)");
                        }
                        sweep
                            .add
                            .push(cx.text(Span::new(key.span.start, val.span.end)));
                    }
                }
                _ => cx.error(v.span, "`add` is a map of nodes: {\"id\": (kind: …), …}"),
            },
            "targets" => sweep.targets = list(&mut cx, v, string),
            "prepare" => sweep.prepare = prepare(&mut cx, v, base_dir),
            other => {
                let hint = relievo_node::did_you_mean(other, &TOP_FIELDS)
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default();
                cx.error(
                    k.span,
                    format!(
                        "unknown field `{other}`{hint}; a sweep has {}",
                        TOP_FIELDS.join(", ")
                    ),
                );
            }
        }
    }
    if !seen_graphs || sweep.graphs.is_empty() {
        cx.error(
            root.span,
            "a sweep needs `graphs: [Graph(name: …, file: …)]`",
        );
    }
    let mut names: Vec<&str> = Vec::new();
    for (g, span) in sweep.graphs.iter().zip(&sweep.graph_spans) {
        if names.contains(&g.name.as_str()) {
            cx.error(*span, format!("two graphs are named `{}`", g.name));
        }
        names.push(&g.name);
    }
    if cx.errors.is_empty() {
        Ok(sweep)
    } else {
        Err(cx.errors)
    }
}

fn string(cx: &mut Cx, n: &Node) -> Option<String> {
    match &n.value {
        Value::Str(s) => Some(s.clone()),
        other => {
            cx.error(
                n.span,
                format!("expected a string, found {}", other.describe()),
            );
            None
        }
    }
}

fn list<T>(cx: &mut Cx, n: &Node, mut item: impl FnMut(&mut Cx, &Node) -> Option<T>) -> Vec<T> {
    match &n.value {
        Value::List(items) => items.iter().filter_map(|i| item(cx, i)).collect(),
        other => {
            cx.error(
                n.span,
                format!("expected a list, found {}", other.describe()),
            );
            Vec::new()
        }
    }
}

/// A struct's fields: (name, the name's span, value).
type Fields<'a> = Vec<(String, Span, &'a Node)>;

/// The name and fields of `Name(f: v, …)`.
fn named<'a>(cx: &mut Cx, n: &'a Node, what: &str) -> Option<(String, Fields<'a>)> {
    match &n.value {
        Value::Struct {
            name: Some(name),
            fields,
        } => Some((
            name.name.clone(),
            fields
                .iter()
                .map(|(k, v)| (k.name.clone(), k.span, v))
                .collect(),
        )),
        other => {
            cx.error(
                n.span,
                format!("expected {what}, found {}", other.describe()),
            );
            None
        }
    }
}

/// Checks the fields of `kind` against `allowed` and returns them by name.
fn fields_of<'a>(
    cx: &mut Cx,
    kind: &str,
    span: Span,
    fields: &[(String, Span, &'a Node)],
    required: &[&str],
    optional: &[&str],
) -> Option<Vec<(String, &'a Node)>> {
    let all: Vec<&str> = required.iter().chain(optional).copied().collect();
    let mut out = Vec::new();
    let mut ok = true;
    for (k, ks, v) in fields {
        if all.contains(&k.as_str()) {
            out.push((k.clone(), *v));
        } else {
            {
                let hint = relievo_node::did_you_mean(k, &all)
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default();
                cx.error(
                    *ks,
                    format!(
                        "`{kind}` has no field `{k}`{hint}; it has {}",
                        all.join(", ")
                    ),
                );
                ok = false;
            }
        }
    }
    for r in required {
        if !fields.iter().any(|(k, _, _)| k == r) {
            cx.error(span, format!("`{kind}` needs `{r}`"));
            ok = false;
        }
    }
    ok.then_some(out)
}

fn get<'a>(f: &[(String, &'a Node)], name: &str) -> Option<&'a Node> {
    f.iter().find(|(k, _)| *k == name).map(|(_, v)| *v)
}

fn param_name(cx: &mut Cx, n: &Node) -> Option<String> {
    let s = string(cx, n)?;
    match s.split_once('.') {
        Some((a, b)) if !a.is_empty() && !b.is_empty() => Some(s),
        _ => {
            cx.error(n.span, format!("`{s}`: expected \"node.param\""));
            None
        }
    }
}

/// `{"node.param": value, …}` → (name, RON text of the value).
fn set_map(
    cx: &mut Cx,
    n: &Node,
    value: impl Fn(&mut Cx, &Node) -> Option<String>,
) -> Vec<(String, String)> {
    match &n.value {
        Value::Map(entries) => entries
            .iter()
            .filter_map(|(k, v)| Some((param_name(cx, k)?, value(cx, v)?)))
            .collect(),
        Value::Unit => Vec::new(),
        other => {
            cx.error(
                n.span,
                format!(
                    "expected a map {{\"node.param\": value}}, found {}",
                    other.describe()
                ),
            );
            Vec::new()
        }
    }
}

fn graphs(cx: &mut Cx, n: &Node, base: &Path) -> Vec<(GraphEntry, Span)> {
    list(cx, n, |cx, item| {
        let (name, fields) = named(cx, item, "`Graph(name: …, file: …)`")?;
        if name != "Graph" {
            cx.error(
                item.span,
                format!("expected `Graph(name: …, file: …)`, found `{name}(…)`"),
            );
            return None;
        }
        let f = fields_of(
            cx,
            "Graph",
            item.span,
            &fields,
            &["name", "file"],
            &["set", "axes"],
        )?;
        let gname = string(cx, get(&f, "name")?)?;
        if gname.is_empty()
            || !gname
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            cx.error(
                get(&f, "name")?.span,
                format!("graph name `{gname}`: use letters, digits, `_` and `-`"),
            );
            return None;
        }
        let file_node = get(&f, "file")?;
        let file = base.join(string(cx, file_node)?);
        if !file.is_file() {
            cx.error(
                file_node.span,
                format!("graph file {} does not exist", file.display()),
            );
        }
        let set =
            get(&f, "set").map_or_else(Vec::new, |s| set_map(cx, s, |cx, v| Some(cx.text(v.span))));
        let axes = get(&f, "axes").map_or_else(Vec::new, |a| list(cx, a, axis));
        Some((
            GraphEntry {
                name: gname,
                file,
                set,
                axes,
            },
            item.span,
        ))
    })
}

fn patterns(cx: &mut Cx, n: &Node) -> Vec<(String, Span)> {
    list(cx, n, |cx, p| string(cx, p).map(|s| (s, p.span)))
}

fn inputs_item(cx: &mut Cx, item: &Node) -> Option<InputSpec> {
    let (name, fields) = named(
        cx,
        item,
        "`Files(set: …, files: […])` or `Samples(set: {…}, samples: […])`",
    )?;
    match name.as_str() {
        "Files" => {
            let f = fields_of(cx, "Files", item.span, &fields, &["set", "files"], &[])?;
            Some(InputSpec::Files {
                set: param_name(cx, get(&f, "set")?)?,
                patterns: patterns(cx, get(&f, "files")?),
            })
        }
        "Samples" => {
            let f = fields_of(cx, "Samples", item.span, &fields, &["set", "samples"], &[])?;
            let set = set_map(cx, get(&f, "set")?, string);
            Some(InputSpec::Samples {
                set,
                patterns: patterns(cx, get(&f, "samples")?),
            })
        }
        other => {
            cx.error(
                item.span,
                format!("unknown input `{other}`: use `Files(…)` or `Samples(…)`"),
            );
            None
        }
    }
}

fn number(cx: &mut Cx, n: &Node) -> Option<(f64, bool)> {
    match &n.value {
        Value::Int(i) => Some((*i as f64, true)),
        Value::Float(f) if f.is_finite() => Some((*f, false)),
        other => {
            cx.error(
                n.span,
                format!("expected a finite number, found {}", other.describe()),
            );
            None
        }
    }
}

/// RON text of a float (always with a decimal point, so it stays a float).
fn float_text(v: f64) -> String {
    let s = format!("{v}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

/// Most points one axis may have (a typo in a range should not fill a disk).
const MAX_AXIS_VALUES: usize = 100_000;

fn axis(cx: &mut Cx, item: &Node) -> Option<Axis> {
    if let Value::Named { name, items } = &item.value
        && name.name == "Zip"
    {
        let [inner] = items.as_slice() else {
            cx.error(item.span, "`Zip([axis, axis, …])` takes one list of axes");
            return None;
        };
        let axes = list(cx, inner, axis);
        let first = axes.first()?;
        if let Some(bad) = axes.iter().find(|a| a.values.len() != first.values.len()) {
            cx.error(
                item.span,
                format!(
                    "zipped axes need equal lengths: `{}` has {} values, `{}` has {}",
                    first.columns.join(", "),
                    first.values.len(),
                    bad.columns.join(", "),
                    bad.values.len()
                ),
            );
            return None;
        }
        let columns = axes.iter().flat_map(|a| a.columns.clone()).collect();
        let values = (0..first.values.len())
            .map(|i| axes.iter().flat_map(|a| a.values[i].clone()).collect())
            .collect();
        return Some(Axis { columns, values });
    }
    let (name, fields) = named(
        cx,
        item,
        "an axis: `List(…)`, `Range(…)`, `Seeds(…)` or `Zip([…])`",
    )?;
    match name.as_str() {
        "List" => {
            let f = fields_of(cx, "List", item.span, &fields, &["set", "values"], &[])?;
            let set = param_name(cx, get(&f, "set")?)?;
            let vals = list(cx, get(&f, "values")?, |cx, v| Some(cx.text(v.span)));
            if vals.is_empty() {
                cx.error(item.span, "an axis needs at least one value");
                return None;
            }
            Some(Axis {
                columns: vec![set],
                values: vals.into_iter().map(|v| vec![v]).collect(),
            })
        }
        "Range" => {
            let f = fields_of(
                cx,
                "Range",
                item.span,
                &fields,
                &["set", "from", "to", "step"],
                &[],
            )?;
            let set = param_name(cx, get(&f, "set")?)?;
            let (from, fi) = number(cx, get(&f, "from")?)?;
            let (to, ti) = number(cx, get(&f, "to")?)?;
            let step_node = get(&f, "step")?;
            let (step, si) = number(cx, step_node)?;
            if step <= 0.0 || to < from {
                cx.error(
                    step_node.span,
                    "a range goes from `from` up to `to` (inclusive) by a positive `step`",
                );
                return None;
            }
            let n = ((to - from) / step + 1e-9).floor() as usize + 1;
            if n > MAX_AXIS_VALUES {
                cx.error(
                    item.span,
                    format!("this range has {n} values; at most {MAX_AXIS_VALUES}"),
                );
                return None;
            }
            let ints = fi && ti && si;
            let vals: Vec<String> = (0..n)
                .map(|i| {
                    let v = from + i as f64 * step;
                    if ints {
                        format!("{}", v.round() as i64)
                    } else {
                        float_text(v)
                    }
                })
                .collect();
            Some(Axis {
                columns: vec![set],
                values: vals.into_iter().map(|v| vec![v]).collect(),
            })
        }
        "Seeds" => {
            let f = fields_of(
                cx,
                "Seeds",
                item.span,
                &fields,
                &["set", "count"],
                &["start"],
            )?;
            let set = param_name(cx, get(&f, "set")?)?;
            let count_node = get(&f, "count")?;
            let count = match count_node.value {
                Value::Int(c) if (1..=MAX_AXIS_VALUES as i128).contains(&c) => c as u64,
                _ => {
                    cx.error(
                        count_node.span,
                        format!("`count`: an integer, 1 to {MAX_AXIS_VALUES}"),
                    );
                    return None;
                }
            };
            let start = match get(&f, "start").map(|s| (&s.value, s.span)) {
                None => 0,
                Some((Value::Int(s), _))
                    if *s >= 0 && *s <= i128::from(u64::MAX) - i128::from(count) =>
                {
                    *s as u64
                }
                Some((_, span)) => {
                    cx.error(span, "`start`: a non-negative integer");
                    return None;
                }
            };
            Some(Axis {
                columns: vec![set],
                values: (start..start + count)
                    .map(|s| vec![s.to_string()])
                    .collect(),
            })
        }
        other => {
            cx.error(
                item.span,
                format!("unknown axis `{other}`: use `List`, `Range`, `Seeds` or `Zip`"),
            );
            None
        }
    }
}

fn collect_item(cx: &mut Cx, item: &Node) -> Option<Collect> {
    let (name, fields) = named(
        cx,
        item,
        "`Json(node: …, port: …)`, `Times(nodes: […])` or `Images(files: […])`",
    )?;
    let strings = |cx: &mut Cx, n: Option<&Node>| n.map_or_else(Vec::new, |n| list(cx, n, string));
    match name.as_str() {
        "Json" => {
            let f = fields_of(
                cx,
                "Json",
                item.span,
                &fields,
                &["node", "port"],
                &["fields", "prefix"],
            )?;
            Some(Collect::Json {
                node: string(cx, get(&f, "node")?)?,
                port: string(cx, get(&f, "port")?)?,
                fields: strings(cx, get(&f, "fields")),
                prefix: get(&f, "prefix")
                    .and_then(|p| string(cx, p))
                    .unwrap_or_default(),
            })
        }
        "Times" => {
            let f = fields_of(cx, "Times", item.span, &fields, &["nodes"], &[])?;
            Some(Collect::Times {
                nodes: strings(cx, get(&f, "nodes")),
            })
        }
        "Images" => {
            let f = fields_of(cx, "Images", item.span, &fields, &["files"], &[])?;
            Some(Collect::Images {
                files: strings(cx, get(&f, "files")),
            })
        }
        other => {
            cx.error(
                item.span,
                format!("unknown collect `{other}`: use `Json`, `Times` or `Images`"),
            );
            None
        }
    }
}

fn prepare(cx: &mut Cx, n: &Node, base: &Path) -> Option<Prepare> {
    let (name, fields) = named(cx, n, "`StrokeBench(dir: …, count: …, size: …)`")?;
    if name != "StrokeBench" {
        cx.error(
            n.span,
            format!("unknown prepare step `{name}`: use `StrokeBench(…)`"),
        );
        return None;
    }
    let f = fields_of(
        cx,
        "StrokeBench",
        n.span,
        &fields,
        &["dir", "count", "size"],
        &["seed", "sets"],
    )?;
    let int = |cx: &mut Cx, node: &Node, lo: i128, hi: i128| match node.value {
        Value::Int(v) if (lo..=hi).contains(&v) => Some(v),
        _ => {
            cx.error(node.span, format!("expected an integer, {lo} to {hi}"));
            None
        }
    };
    Some(Prepare::StrokeBench {
        dir: base.join(string(cx, get(&f, "dir")?)?),
        count: int(cx, get(&f, "count")?, 1, 1000)? as usize,
        size: int(cx, get(&f, "size")?, 32, 4096)? as usize,
        seed: match get(&f, "seed") {
            Some(s) => Some(int(cx, s, 0, i128::from(u64::MAX))? as u64),
            None => None,
        },
        sets: get(&f, "sets").map_or_else(Vec::new, |s| list(cx, s, string)),
    })
}

/// Keeps the characters safe in a folder name.
pub(crate) fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

impl Sweep {
    /// Lists the inputs (globs expanded, sorted), each with a unique name.
    ///
    /// # Errors
    /// A pattern that matches nothing, or a sample folder without a named file, at its line.
    pub fn inputs(&self) -> Result<Vec<Input>, Vec<GraphError>> {
        let mut cx = Cx {
            label: self.file.display().to_string(),
            src: self.src.clone(),
            errors: Vec::new(),
        };
        let mut out: Vec<Input> = Vec::new();
        for spec in &self.inputs {
            let pats = match spec {
                InputSpec::Files { patterns, .. } | InputSpec::Samples { patterns, .. } => patterns,
            };
            for (pat, span) in pats {
                let full = self.base_dir.join(pat);
                let matches: Vec<PathBuf> = match glob::glob(&full.to_string_lossy()) {
                    Ok(paths) => paths.filter_map(Result::ok).collect(),
                    Err(e) => {
                        cx.error(*span, format!("bad pattern `{pat}`: {e}"));
                        continue;
                    }
                };
                if matches.is_empty() {
                    cx.error(
                        *span,
                        format!("`{pat}` matches nothing (looked in {})", full.display()),
                    );
                    continue;
                }
                for m in matches {
                    let abs = std::path::absolute(&m).unwrap_or(m.clone());
                    let stem = |p: &Path| {
                        p.file_stem().map_or_else(
                            || "input".to_string(),
                            |s| s.to_string_lossy().into_owned(),
                        )
                    };
                    let (name, set) = match spec {
                        InputSpec::Files { set, .. } => {
                            if !abs.is_file() {
                                continue;
                            }
                            (sanitize(&stem(&abs)), vec![(set.clone(), abs.clone())])
                        }
                        InputSpec::Samples { set, .. } => {
                            if !abs.is_dir() {
                                continue;
                            }
                            let parent = abs.parent().map_or_else(String::new, |p| {
                                p.file_name()
                                    .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
                            });
                            let name = sanitize(&format!(
                                "{parent}.{}",
                                abs.file_name()
                                    .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
                            ));
                            let mut v = Vec::new();
                            for (param, file) in set {
                                let p = abs.join(file);
                                if !p.exists() {
                                    cx.error(
                                        *span,
                                        format!("sample {} has no `{file}`", abs.display()),
                                    );
                                }
                                v.push((param.clone(), p));
                            }
                            (name, v)
                        }
                    };
                    let mut unique = name.clone();
                    let mut k = 2;
                    while out.iter().any(|i| i.name == unique) {
                        unique = format!("{name}_{k}");
                        k += 1;
                    }
                    out.push(Input { name: unique, set });
                }
            }
        }
        if cx.errors.is_empty() {
            Ok(out)
        } else {
            Err(cx.errors)
        }
    }
}
