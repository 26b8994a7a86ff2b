//! The HTTP server, the watcher thread and the events between them.

use crate::http::{BodyError, Method, Request, Response, Server};
use crate::{assets, cues, edit};
use relievo_exec::{NodeReport, Reporter, RunReport, Status};
use relievo_graph::{Graph, GraphError, GraphNode, Override, Registry};
use relievo_node::{Progress, ProgressSink};
use relievo_store::Store;
use relievo_watch::{Pass, WatchOptions, watch};
use serde_json::{Value as Json, json};
use std::collections::BTreeMap;
use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Component, Path, PathBuf};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant, UNIX_EPOCH};

/// How to serve.
#[derive(Clone, Debug)]
pub struct StudioOptions {
    /// The watcher's options (graph file, overrides, execution, debounce).
    pub watch: WatchOptions,
    /// The port on 127.0.0.1 (0: any free one).
    pub port: u16,
    /// Open the page in the default browser (`xdg-open` / `open`).
    pub open: bool,
}

/// Largest request body accepted (a parameter edit or a cue list).
const MAX_BODY: u64 = 4 << 20;

/// Serves the studio until the process is stopped (Ctrl-C) or the watcher fails. Prints the
/// URL with its token on stdout.
///
/// # Errors
/// When the port cannot be bound or the file watcher cannot start.
pub fn serve(opts: &StudioOptions, registry: &Registry, store: &Store) -> Result<(), String> {
    let server = Server::bind(("127.0.0.1", opts.port))
        .map_err(|e| format!("cannot listen on 127.0.0.1:{}: {e}", opts.port))?;
    let port = server.local_addr().port();
    let mut raw = [0u8; 24];
    getrandom::fill(&mut raw).map_err(|e| format!("no random token: {e}"))?;
    let token: String = raw.iter().map(|b| format!("{b:02x}")).collect();
    let graph = opts.watch.graph.clone();
    let base = match graph.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let studio = Studio {
        registry,
        graph,
        base,
        overrides: opts.watch.overrides.clone(),
        cookie: format!("relievo_studio_{port}"),
        port,
        token,
        hub: Arc::new(Hub::default()),
        state: Mutex::new(State::default()),
        edit_lock: Mutex::new(()),
    };
    let url = format!("http://127.0.0.1:{port}/?token={}", studio.token);
    println!("relievo studio: {url}");
    println!("serving {} (Ctrl-C to stop)", studio.graph.display());
    let _ = std::io::stdout().flush();
    if opts.open {
        let opener = if cfg!(target_os = "macos") {
            "open"
        } else {
            "xdg-open"
        };
        if let Err(e) = std::process::Command::new(opener).arg(&url).spawn() {
            eprintln!("warning: cannot open a browser ({opener}: {e}); open the URL above");
        }
    }
    let studio = &studio;
    let server = &server;
    std::thread::scope(|s| {
        let watcher = s.spawn(move || {
            let r = watch(&opts.watch, registry, store, studio, &mut |p| {
                studio.on_pass(p);
                ControlFlow::Continue(())
            });
            server.unblock();
            r
        });
        server.serve(s, move |req| studio.handle(req));
        match watcher.join() {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(e.to_string()),
            Err(_) => Err("the watcher thread panicked".into()),
        }
    })
}

/// The open event streams.
#[derive(Default)]
struct Hub {
    clients: Mutex<Vec<mpsc::Sender<String>>>,
}

impl Hub {
    fn broadcast(&self, event: &str, data: &Json) {
        let msg = format!("event: {event}\ndata: {data}\n\n");
        if let Ok(mut c) = self.clients.lock() {
            c.retain(|tx| tx.send(msg.clone()).is_ok());
        }
    }
}

#[derive(Default)]
struct State {
    /// Passes finished.
    pass: usize,
    /// Node id → its last state (`{state, ms, error}`).
    nodes: BTreeMap<String, Json>,
    /// The errors of the graph as it is on disk (empty when it loads).
    errors: Vec<Json>,
    /// The last pass (`{pass, ok, wall_ms, …}`).
    last: Json,
    /// The graph description of the last version that loaded.
    last_good: Option<Json>,
}

struct Studio<'a> {
    registry: &'a Registry,
    graph: PathBuf,
    base: PathBuf,
    overrides: Vec<Override>,
    token: String,
    port: u16,
    cookie: String,
    hub: Arc<Hub>,
    state: Mutex<State>,
    edit_lock: Mutex<()>,
}

type Reply = Response;

fn header(k: &str, v: &str) -> (String, String) {
    (k.to_string(), v.to_string())
}

fn text(code: u16, body: &str) -> Reply {
    Response::from_string(body)
        .with_status_code(code)
        .with_header(header("Content-Type", "text/plain; charset=utf-8"))
}

fn json_reply(code: u16, v: &Json) -> Reply {
    Response::from_string(v.to_string())
        .with_status_code(code)
        .with_header(header("Content-Type", "application/json"))
        .with_header(header("Cache-Control", "no-store"))
}

/// A request's path and query, split and percent-decoded.
fn split_url(url: &str) -> (String, BTreeMap<String, String>) {
    let (p, q) = url.split_once('?').unwrap_or((url, ""));
    let path = percent_encoding::percent_decode_str(p)
        .decode_utf8_lossy()
        .into_owned();
    let query = form_urlencoded::parse(q.as_bytes()).into_owned().collect();
    (path, query)
}

/// Whether a raw request URL tries to leave a folder: `..` plain or percent-encoded (once or
/// twice), or a backslash.
#[must_use]
fn is_traversal(url: &str) -> bool {
    let once = percent_encoding::percent_decode_str(url).decode_utf8_lossy();
    let twice = percent_encoding::percent_decode_str(&once).decode_utf8_lossy();
    [url, &once, &twice]
        .iter()
        .any(|u| u.contains("..") || u.contains('\\'))
}

fn mtime_version(p: &Path) -> Option<String> {
    let m = std::fs::metadata(p).ok()?;
    let t = m.modified().ok()?.duration_since(UNIX_EPOCH).ok()?;
    Some(format!("{}-{}", t.as_nanos(), m.len()))
}

fn content_type(p: &Path) -> &'static str {
    match p.extension().and_then(|e| e.to_str()) {
        Some("png") => "image/png",
        Some("glb") => "model/gltf-binary",
        Some("json") => "application/json",
        Some("ron" | "obj" | "mtl" | "txt" | "csv") => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

/// A relative path of plain names only (no `..`, no root), as the studio writes.
fn plain_relative(p: &str) -> bool {
    let p = Path::new(p);
    !p.as_os_str().is_empty() && p.components().all(|c| matches!(c, Component::Normal(_)))
}

fn read_body(req: &mut Request) -> Result<Json, Reply> {
    let buf = req.read_body(MAX_BODY).map_err(|e| match e {
        BodyError::TooLarge => text(413, "413: request body too large\n"),
        BodyError::NoLength => text(411, "411: a body needs its Content-Length\n"),
        BodyError::Io => text(400, "400: cannot read the request body\n"),
    })?;
    serde_json::from_slice(&buf)
        .map_err(|e| text(400, &format!("400: the body is not JSON: {e}\n")))
}

fn field<'j>(body: &'j Json, name: &str) -> Result<&'j str, Reply> {
    body.get(name)
        .and_then(Json::as_str)
        .ok_or_else(|| json_reply(400, &json!({ "error": format!("missing string `{name}`") })))
}

/// The JSON of a graph error, with the parameter it points into when there is one.
fn error_json(e: &GraphError) -> Json {
    let param = e.node.as_ref().and_then(|n| {
        let spans = edit::locate(&e.snippet_source)?;
        edit::param_at(&spans, n, e.span.start)
    });
    json!({
        "file": e.file,
        "line": e.line,
        "col": e.col,
        "node": e.node,
        "param": param,
        "message": e.message,
        "help": e.help,
        "text": e.to_string(),
    })
}

fn node_state(r: &NodeReport) -> Json {
    let (state, error) = match &r.status {
        Status::Computed => ("computed", None),
        Status::Cached => ("cached", None),
        Status::Failed(e) => ("failed", Some(e.clone())),
        Status::Skipped(up) => ("skipped", Some(format!("upstream `{up}` failed"))),
        Status::NotRequested => ("idle", None),
    };
    json!({ "state": state, "ms": r.wall.as_secs_f64() * 1e3, "error": error })
}

fn pass_json(
    pass: usize,
    changed: &[PathBuf],
    report: Option<&RunReport>,
    errors: &[Json],
) -> Json {
    json!({
        "pass": pass,
        "ok": report.is_some_and(RunReport::ok) && errors.is_empty(),
        "valid": errors.is_empty(),
        "wall_ms": report.map(|r| r.wall.as_secs_f64() * 1e3),
        "computed": report.map(RunReport::computed),
        "failed": report.map(RunReport::failed),
        "changed": changed.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "errors": errors,
    })
}

/// The schema-derived control of one parameter.
fn control(schema: &Json, root: &Json, name: &str) -> Json {
    let resolve = |s: &Json| -> Json {
        match s.get("$ref").and_then(Json::as_str) {
            Some(r) => r
                .strip_prefix("#/$defs/")
                .and_then(|d| root.get("$defs")?.get(d))
                .cloned()
                .unwrap_or(Json::Null),
            None => s.clone(),
        }
    };
    let s = resolve(schema);
    let strings = |alts: &[Json]| -> Option<Vec<Json>> {
        alts.iter()
            .map(|a| {
                let a = resolve(a);
                a.get("const")
                    .filter(|c| c.is_string())
                    .cloned()
                    .or_else(|| match a.get("enum")?.as_array()?.as_slice() {
                        [one] if one.is_string() => Some(one.clone()),
                        _ => None,
                    })
            })
            .collect()
    };
    if let Some(e) = s.get("enum").and_then(Json::as_array)
        && e.iter().all(Json::is_string)
    {
        return json!({ "type": "enum", "options": e });
    }
    for key in ["oneOf", "anyOf"] {
        if let Some(opts) = s.get(key).and_then(Json::as_array).and_then(|a| strings(a)) {
            return json!({ "type": "enum", "options": opts });
        }
    }
    let bound = |k: &str| s.get(k).and_then(Json::as_f64);
    match s.get("type").and_then(Json::as_str) {
        Some("boolean") => json!({ "type": "bool" }),
        Some(t @ ("integer" | "number")) => json!({
            "type": if t == "integer" { "integer" } else { "number" },
            "min": bound("minimum").or(bound("exclusiveMinimum")),
            "max": bound("maximum").or(bound("exclusiveMaximum")),
        }),
        Some("string") => {
            let pathish = s.get("x-relievo-output").is_some()
                || ["path", "dir", "cues", "file", "weights"]
                    .iter()
                    .any(|w| name.contains(w));
            json!({ "type": if pathish { "path" } else { "string" } })
        }
        _ => json!({ "type": "ron" }),
    }
}

/// Left-to-right layers: a node sits one column right of its deepest input.
fn layers(g: &Graph) -> Vec<usize> {
    let mut layer = vec![0usize; g.nodes.len()];
    for &i in &g.order {
        layer[i] = g.nodes[i]
            .inputs
            .iter()
            .map(|e| layer[e.from] + 1)
            .max()
            .unwrap_or(0);
    }
    layer
}

impl Studio<'_> {
    fn handle(&self, mut req: Request) {
        let url = req.url().to_string();
        if is_traversal(&url) {
            let _ = req.respond(text(403, "403: `..` in a request is refused\n"));
            return;
        }
        if let Err(r) = self.authorise(&req, &url) {
            let _ = req.respond(r);
            return;
        }
        let (path, query) = split_url(&url);
        let method = req.method().clone();
        let reply = match (&method, path.as_str()) {
            (Method::Get, "/" | "/index.html") => self.index(),
            (Method::Get, "/api/events") => return self.events(req),
            (Method::Get, "/api/graph") => json_reply(200, &self.describe()),
            (Method::Get, "/api/file") => return self.file(req, &query),
            (Method::Get, "/api/cues") => self.get_cues(&query),
            (Method::Post, "/api/param") => match read_body(&mut req) {
                Ok(b) => self.post_param(&b).unwrap_or_else(|r| r),
                Err(r) => r,
            },
            (Method::Post, "/api/cues") => match read_body(&mut req) {
                Ok(b) => self.post_cues(&b).unwrap_or_else(|r| r),
                Err(r) => r,
            },
            (Method::Get, p) if p.starts_with("/static/") => match assets::get(&p[8..]) {
                Some((bytes, ty)) => Response::from_data(bytes.to_vec())
                    .with_header(header("Content-Type", ty))
                    .with_header(header("Cache-Control", "no-cache")),
                None => text(404, "404: no such file\n"),
            },
            _ => text(404, "404: no such page\n"),
        };
        let _ = req.respond(reply);
    }

    /// The token (query, header or cookie; POSTs: header only) and a local `Host` (against DNS
    /// rebinding).
    fn authorise(&self, req: &Request, url: &str) -> Result<(), Reply> {
        let head = |name: &'static str| req.header(name).map(str::to_string);
        let host_ok = head("Host").is_some_and(|h| {
            h == format!("127.0.0.1:{}", self.port) || h == format!("localhost:{}", self.port)
        });
        if !host_ok {
            return Err(text(403, "403: only http://127.0.0.1 may ask\n"));
        }
        let from_header = head("X-Relievo-Token").is_some_and(|t| t == self.token);
        let ok = if *req.method() == Method::Get {
            let (_, q) = split_url(url);
            let from_query = q.get("token").is_some_and(|t| *t == self.token);
            let from_cookie = head("Cookie").is_some_and(|c| {
                c.split(';').any(|kv| {
                    kv.trim()
                        .split_once('=')
                        .is_some_and(|(k, v)| k == self.cookie && v == self.token)
                })
            });
            from_query || from_header || from_cookie
        } else {
            from_header
        };
        if ok {
            Ok(())
        } else {
            Err(text(
                403,
                "403: this page needs the token in the URL `relievo studio` printed\n",
            ))
        }
    }

    fn index(&self) -> Reply {
        Response::from_string(assets::INDEX.replace("{{TOKEN}}", &self.token))
            .with_header(header("Content-Type", "text/html; charset=utf-8"))
            .with_header(header("Cache-Control", "no-store"))
            .with_header(header(
                "Set-Cookie",
                &format!(
                    "{}={}; Path=/; HttpOnly; SameSite=Strict",
                    self.cookie, self.token
                ),
            ))
    }

    /// Server-sent events: a `hello` with the current states, then `node`, `progress`,
    /// `pass` and `edited` as they happen.
    fn events(&self, req: Request) {
        let (tx, rx) = mpsc::channel::<String>();
        let hello = {
            let st = self.state.lock().expect("state");
            json!({ "pass": st.pass, "nodes": st.nodes, "last": st.last })
        };
        let mut w = req.into_writer();
        let head = "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n";
        if w.write_all(head.as_bytes()).is_err()
            || w.write_all(format!("event: hello\ndata: {hello}\n\n").as_bytes())
                .is_err()
            || w.flush().is_err()
        {
            return;
        }
        if let Ok(mut c) = self.hub.clients.lock() {
            c.push(tx);
        }
        loop {
            let msg = match rx.recv_timeout(Duration::from_secs(15)) {
                Ok(m) => m,
                Err(mpsc::RecvTimeoutError::Timeout) => ": keep-alive\n\n".to_string(),
                Err(mpsc::RecvTimeoutError::Disconnected) => return,
            };
            if w.write_all(msg.as_bytes()).is_err() || w.flush().is_err() {
                return;
            }
        }
    }

    fn load(&self) -> Result<Graph, Vec<GraphError>> {
        relievo_graph::load(&self.graph, self.registry, &self.overrides)
    }

    /// The graph for the page: nodes with docs, parameter controls and current values, edges,
    /// layout, output files with versions, cue editors, node states and load errors.
    fn describe(&self) -> Json {
        let loaded = self.load();
        let mut st = self.state.lock().expect("state");
        match loaded {
            Ok(g) => {
                let d = self.describe_graph(&g);
                st.last_good = Some(d.clone());
                st.errors.clear();
                let mut d = d;
                d["states"] = json!(st.nodes);
                d["errors"] = json!([]);
                d["pass"] = json!(st.pass);
                d
            }
            Err(errors) => {
                st.errors = errors.iter().map(error_json).collect();
                let mut d = st.last_good.clone().unwrap_or_else(
                    || json!({ "file": self.graph.display().to_string(), "nodes": [] }),
                );
                d["states"] = json!(st.nodes);
                d["errors"] = json!(st.errors);
                d["pass"] = json!(st.pass);
                d
            }
        }
    }

    fn file_entry(&self, node: &str, param: &str, name: Option<&str>, path: &Path) -> Json {
        let mut url = format!("/api/file?node={}&param={}", enc(node), enc(param));
        if let Some(n) = name {
            url.push_str(&format!("&name={}", enc(n)));
        }
        let version = mtime_version(path);
        if let Some(v) = &version {
            url.push_str(&format!("&v={v}"));
        }
        let shown = match name {
            // `<folder>/<file>`: the output folder's own name, then the file in it.
            Some(n) => match path.parent().and_then(Path::file_name) {
                Some(dir) => format!("{}/{n}", dir.to_string_lossy()),
                None => n.to_string(),
            },
            None => path
                .file_name()
                .map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
        };
        json!({
            "node": node,
            "param": param,
            "name": shown,
            "url": url,
            "version": version,
            "ext": path.extension().and_then(|e| e.to_str()).unwrap_or(""),
        })
    }

    /// The files a node writes (a folder shows its `overlay.png`).
    fn node_files(&self, g: &Graph, n: &GraphNode) -> Vec<Json> {
        let mut out = Vec::new();
        for op in n.kind.output_paths(&n.params) {
            let p = g.resolve(&op.path);
            if op.folder {
                let overlay = p.join("overlay.png");
                if overlay.exists() {
                    out.push(self.file_entry(&n.id, &op.param, Some("overlay.png"), &overlay));
                }
            } else {
                out.push(self.file_entry(&n.id, &op.param, None, &p));
            }
        }
        out
    }

    fn describe_graph(&self, g: &Graph) -> Json {
        let src = std::fs::read_to_string(&self.graph).unwrap_or_default();
        let spans = edit::locate(&src).unwrap_or_default();
        let layer = layers(g);
        let mut rows = BTreeMap::<usize, usize>::new();
        let dependents = g.dependents();
        let mut nodes = Vec::new();
        let mut gallery = Vec::new();
        let mut glb = Json::Null;
        for (i, n) in g.nodes.iter().enumerate() {
            let row = rows.entry(layer[i]).or_default();
            let here = *row;
            *row += 1;
            let written: Vec<&str> = spans
                .iter()
                .find(|s| s.id == n.id)
                .map(|s| s.params.iter().map(|(p, _)| p.as_str()).collect())
                .unwrap_or_default();
            let root = &n.kind.params_schema;
            let props = root.get("properties");
            let params: Vec<Json> = n
                .kind
                .params
                .iter()
                .map(|p| {
                    let value = n.params.json().get(&p.name).cloned().unwrap_or(Json::Null);
                    let sub = props
                        .and_then(|pr| pr.get(&p.name))
                        .cloned()
                        .unwrap_or(Json::Null);
                    json!({
                        "name": p.name,
                        "ty": p.ty,
                        "doc": p.doc,
                        "default": p.default,
                        "constraint": p.constraint,
                        "control": control(&sub, root, &p.name),
                        "value": value,
                        "ron": relievo_node::json_to_ron(&value),
                        "written": written.contains(&p.name.as_str()),
                    })
                })
                .collect();
            let own = self.node_files(g, n);
            for f in &own {
                match f["ext"].as_str() {
                    Some("png") => gallery.push(f.clone()),
                    Some("glb") if glb.is_null() => glb = f.clone(),
                    _ => {}
                }
            }
            // A node's pictures: its own files and those of the sinks that save its outputs.
            let mut files = own;
            for &d in &dependents[i] {
                let dn = &g.nodes[d];
                if dn.kind.outputs.is_empty() {
                    files.extend(self.node_files(g, dn));
                }
            }
            nodes.push(json!({
                "id": n.id,
                "kind": n.kind.kind,
                "doc": n.kind.doc,
                "line": n.line,
                "layer": layer[i],
                "row": here,
                "inputs": n.inputs.iter().map(|e| json!({
                    "port": e.port, "from": g.nodes[e.from].id, "from_port": e.from_port,
                })).collect::<Vec<_>>(),
                "outputs": n.kind.outputs.iter().map(|p| json!({"name": p.name, "ty": p.ty.name, "doc": p.doc})).collect::<Vec<_>>(),
                "params_doc": n.kind.params_doc,
                "params": params,
                "files": files,
            }));
        }
        json!({
            "file": self.graph.display().to_string(),
            "description": g.description,
            "nodes": nodes,
            "gallery": gallery,
            "glb": glb,
            "cues": self.cue_editors(g),
        })
    }

    /// One cue editor per `relief.inflate` node: its cue file and the stroke overlay of the
    /// `strokes.save` that saves the same stroke set.
    fn cue_editors(&self, g: &Graph) -> Vec<Json> {
        g.nodes
            .iter()
            .filter(|n| n.kind.kind == "relief.inflate")
            .map(|n| {
                let src = n.inputs.iter().find(|e| e.port == "strokes");
                let saver = src.and_then(|s| {
                    g.nodes.iter().find(|m| {
                        m.kind.kind == "strokes.save"
                            && m.inputs
                                .iter()
                                .any(|e| e.from == s.from && e.from_port == s.from_port)
                    })
                });
                let image = saver.and_then(|m| {
                    let op = m
                        .kind
                        .output_paths(&m.params)
                        .into_iter()
                        .find(|o| o.folder)?;
                    let dir = g.resolve(&op.path);
                    let overlay = dir.join("overlay.png");
                    overlay
                        .exists()
                        .then(|| self.file_entry(&m.id, &op.param, Some("overlay.png"), &overlay))
                });
                let cues = n
                    .params
                    .json()
                    .get("cues")
                    .and_then(Json::as_str)
                    .unwrap_or("");
                json!({
                    "node": n.id,
                    "path": (!cues.is_empty()).then_some(cues),
                    "image": image,
                    "saver": saver.map(|m| m.id.clone()),
                })
            })
            .collect()
    }

    /// Serves one declared output file: `node`, `param` (an output parameter) and, for a
    /// folder, `name` (a plain file name in it).
    fn file(&self, req: Request, q: &BTreeMap<String, String>) {
        let resolved = (|| -> Result<PathBuf, (u16, String)> {
            let node = q.get("node").ok_or((400, "missing `node`".to_string()))?;
            let param = q.get("param").ok_or((400, "missing `param`".to_string()))?;
            let g = self
                .load()
                .map_err(|_| (409, "the graph does not load".to_string()))?;
            let n = g
                .index_of(node)
                .map(|i| &g.nodes[i])
                .ok_or((404, format!("no node `{node}`")))?;
            let op = n
                .kind
                .output_paths(&n.params)
                .into_iter()
                .find(|o| o.param == *param)
                .ok_or((404, format!("`{node}.{param}` is not an output file")))?;
            let p = g.resolve(&op.path);
            match (op.folder, q.get("name")) {
                (false, None) => Ok(p),
                (true, Some(name))
                    if plain_relative(name) && !name.contains('/') && !name.starts_with('.') =>
                {
                    Ok(p.join(name))
                }
                _ => Err((403, "not a file of that output".to_string())),
            }
        })();
        let reply = match resolved {
            Err((code, msg)) => {
                let _ = req.respond(text(code, &format!("{code}: {msg}\n")));
                return;
            }
            Ok(p) => match std::fs::File::open(&p).and_then(Response::from_file) {
                Ok(r) => r
                    .with_header(header("Content-Type", content_type(&p)))
                    .with_header(header("Cache-Control", "no-store")),
                Err(_) => {
                    let _ = req.respond(text(404, "404: not written yet\n"));
                    return;
                }
            },
        };
        let _ = req.respond(reply);
    }

    /// The `relief.inflate` node `node` of the current graph and its cue file path (as written,
    /// relative to the graph's folder), if set.
    fn inflate_node(&self, node: &str) -> Result<Option<String>, Reply> {
        let g = self.load().map_err(|_| {
            json_reply(
                409,
                &json!({"error": "the graph does not load; fix it first"}),
            )
        })?;
        let n = g
            .index_of(node)
            .map(|i| &g.nodes[i])
            .filter(|n| n.kind.kind == "relief.inflate")
            .ok_or_else(|| {
                json_reply(
                    404,
                    &json!({"error": format!("no relief.inflate node `{node}`")}),
                )
            })?;
        let cues = n
            .params
            .json()
            .get("cues")
            .and_then(Json::as_str)
            .unwrap_or("");
        Ok((!cues.is_empty()).then(|| cues.to_string()))
    }

    fn get_cues(&self, q: &BTreeMap<String, String>) -> Reply {
        let Some(node) = q.get("node") else {
            return json_reply(400, &json!({"error": "missing `node`"}));
        };
        match self.inflate_node(node) {
            Err(r) => r,
            Ok(None) => json_reply(
                200,
                &json!({"path": null, "cues": {"slopes": [], "curvatures": []}}),
            ),
            Ok(Some(path)) => {
                let p = self.base.join(&path);
                match std::fs::read_to_string(&p) {
                    Err(_) => json_reply(
                        200,
                        &json!({"path": path, "cues": {"slopes": [], "curvatures": []}}),
                    ),
                    Ok(t) => match cues::read(&t) {
                        Ok(c) => json_reply(200, &json!({"path": path, "cues": c})),
                        Err(e) => json_reply(
                            200,
                            &json!({"path": path, "error": format!("{path}: {e}"), "cues": {"slopes": [], "curvatures": []}}),
                        ),
                    },
                }
            }
        }
    }

    /// Writes the cue list of `relief.inflate` node `node` to its cue file (creating
    /// `cues/<graph>_cues.ron` and setting the node's `cues` when it has none).
    fn post_cues(&self, body: &Json) -> Result<Reply, Reply> {
        let node = field(body, "node")?;
        let list = body
            .get("cues")
            .ok_or_else(|| json_reply(400, &json!({"error": "missing `cues`"})))?;
        let _lock = self.edit_lock.lock().expect("edit lock");
        let existing = self.inflate_node(node)?;
        let path = match &existing {
            Some(p) => p.clone(),
            None => {
                let stem = self
                    .graph
                    .file_stem()
                    .map_or_else(|| "graph".into(), |s| s.to_string_lossy().into_owned());
                format!("cues/{stem}_cues.ron")
            }
        };
        if !plain_relative(&path) {
            return Err(json_reply(
                403,
                &json!({"error": format!("the cue file `{path}` is outside the graph's folder; the studio writes only inside it")}),
            ));
        }
        let target = self.base.join(&path);
        let old = std::fs::read_to_string(&target).ok();
        let head = old
            .as_deref()
            .map_or_else(|| cues::NEW_HEADER.to_string(), cues::header);
        let text = cues::write(&head, list).map_err(|e| json_reply(400, &json!({"error": e})))?;
        relievo_store::write_atomic(&target, text.as_bytes())
            .map_err(|e| json_reply(500, &json!({"error": format!("cannot write {path}: {e}")})))?;
        if existing.is_none() {
            self.write_param(node, "cues", &edit::ron_string(&path))?;
        }
        self.hub
            .broadcast("edited", &json!({"node": node, "file": path}));
        Ok(json_reply(200, &json!({"ok": true, "path": path})))
    }

    fn post_param(&self, body: &Json) -> Result<Reply, Reply> {
        let node = field(body, "node")?;
        let param = field(body, "param")?;
        let value = field(body, "value")?;
        if value.len() > 64 << 10 {
            return Err(json_reply(400, &json!({"error": "value too long"})));
        }
        let _lock = self.edit_lock.lock().expect("edit lock");
        self.write_param(node, param, value)?;
        self.hub.broadcast(
            "edited",
            &json!({"node": node, "param": param, "value": value}),
        );
        Ok(json_reply(200, &json!({"ok": true})))
    }

    /// Sets one parameter in the graph file, if the result checks as `relievo check` does.
    fn write_param(&self, node: &str, param: &str, value: &str) -> Result<(), Reply> {
        let src = std::fs::read_to_string(&self.graph).map_err(|e| {
            json_reply(
                500,
                &json!({"error": format!("cannot read {}: {e}", self.graph.display())}),
            )
        })?;
        let new = edit::set_param(&src, node, param, value)
            .map_err(|e| json_reply(400, &json!({"error": e})))?;
        let label = self.graph.display().to_string();
        if let Err(errors) =
            relievo_graph::load_str(&new, &label, &self.base, self.registry, &self.overrides)
        {
            let errors: Vec<Json> = errors.iter().map(error_json).collect();
            return Err(json_reply(
                422,
                &json!({"error": "the new value does not check", "errors": errors}),
            ));
        }
        relievo_store::write_atomic(&self.graph, new.as_bytes())
            .map_err(|e| json_reply(500, &json!({"error": format!("cannot write {label}: {e}")})))
    }

    fn on_pass(&self, p: &Pass) {
        let data = {
            let mut st = self.state.lock().expect("state");
            st.pass += 1;
            let data = match p {
                Pass::Ran {
                    pass,
                    changed,
                    report,
                } => {
                    st.errors.clear();
                    for r in &report.nodes {
                        if r.status != Status::NotRequested {
                            st.nodes.insert(r.id.clone(), node_state(r));
                        }
                    }
                    pass_json(*pass, changed, Some(report), &[])
                }
                Pass::Invalid {
                    pass,
                    changed,
                    errors,
                } => {
                    st.errors = errors.iter().map(error_json).collect();
                    pass_json(*pass, changed, None, &st.errors)
                }
            };
            st.last = data.clone();
            data
        };
        self.hub.broadcast("pass", &data);
        match p {
            Pass::Ran { pass, report, .. } => eprintln!(
                "pass {pass}: {} computed, {} cached, {} failed in {:.3} s",
                report.computed().len(),
                report.cached().len(),
                report.failed().len(),
                report.wall.as_secs_f64()
            ),
            Pass::Invalid { pass, errors, .. } => {
                for e in errors {
                    eprintln!("{e}");
                }
                eprintln!("pass {pass}: the graph is invalid; keeping the last good outputs");
            }
        }
    }
}

fn enc(s: &str) -> String {
    form_urlencoded::byte_serialize(s.as_bytes()).collect()
}

impl Reporter for Studio<'_> {
    fn started(&self, node: &GraphNode) {
        let s = json!({ "state": "computing" });
        if let Ok(mut st) = self.state.lock() {
            st.nodes.insert(node.id.clone(), s.clone());
        }
        self.hub
            .broadcast("node", &json!({ "id": node.id, "state": s }));
    }

    fn finished(&self, node: &GraphNode, report: &NodeReport) {
        if report.status == Status::NotRequested {
            return;
        }
        let s = node_state(report);
        if let Ok(mut st) = self.state.lock() {
            st.nodes.insert(node.id.clone(), s.clone());
        }
        self.hub
            .broadcast("node", &json!({ "id": node.id, "state": s }));
    }

    fn progress(&self, node: &GraphNode, label: &str, total: u64) -> Progress {
        struct Sink {
            hub: Arc<Hub>,
            id: String,
            label: String,
            total: u64,
            last: Mutex<Option<Instant>>,
        }
        impl ProgressSink for Sink {
            fn set(&self, pos: u64) {
                // At most ten events a second per bar; the page interpolates nothing.
                if let Ok(mut last) = self.last.lock() {
                    if last.is_some_and(|t| t.elapsed() < Duration::from_millis(100)) {
                        return;
                    }
                    *last = Some(Instant::now());
                }
                self.hub.broadcast(
                    "progress",
                    &json!({ "id": self.id, "label": self.label, "pos": pos, "total": self.total }),
                );
            }
            fn finish(&self) {
                self.hub.broadcast(
                    "progress",
                    &json!({ "id": self.id, "label": self.label, "pos": self.total, "total": self.total, "done": true }),
                );
            }
        }
        Progress::new(Box::new(Sink {
            hub: Arc::clone(&self.hub),
            id: node.id.clone(),
            label: label.to_string(),
            total,
            last: Mutex::new(None),
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn traversal_is_caught_in_every_spelling() {
        for u in [
            "/static/../Cargo.toml",
            "/api/file?node=a&param=dir&name=..%2fx",
            "/%2e%2e/etc/passwd",
            "/%252e%252e/x",
            "/static/a\\b",
        ] {
            assert!(is_traversal(u), "{u}");
        }
        assert!(!is_traversal("/api/file?node=a.b&param=path&v=1-2"));
    }

    #[test]
    fn plain_relative_paths_only() {
        assert!(plain_relative("cues/a.ron"));
        assert!(!plain_relative("../a.ron"));
        assert!(!plain_relative("/etc/a.ron"));
        assert!(!plain_relative(""));
    }
}
