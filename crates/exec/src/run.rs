//! The scheduler and the per-node evaluation.

use crate::key::node_key;
use crate::record::{RecordNode, RunRecord};
use relievo_graph::{Graph, GraphNode};
use relievo_node::{AnyValue, Io, NodeEnv, Progress};
use relievo_store::{
    FileRef, FolderRef, KeyRecord, OutputRef, Store, par_io, remove_stale_temps, replace_dir,
    write_atomic,
};
use relievo_value::{ContentHash, decode_stream, hash_bytes};
use std::collections::{BTreeMap, HashSet};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant, SystemTime};

/// How to run.
#[derive(Clone, Debug, Default)]
pub struct ExecOptions {
    /// Worker threads (also the size of the rayon pool nodes use inside). 0 = all cores; more
    /// than the machine's cores is capped to them ([`effective_jobs`]).
    pub jobs: usize,
    /// Where to write the run record (`None`: no record).
    pub runs_dir: Option<PathBuf>,
    /// Only these nodes (by index) and what they need; empty = the whole graph.
    pub targets: Vec<usize>,
    /// Version string written into run records.
    pub tool_version: String,
    /// git commit written into run records.
    pub git_commit: Option<String>,
    /// The overrides, for the run record.
    pub overrides: Vec<String>,
}

/// What happened to a node.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Status {
    /// Ran.
    Computed,
    /// Outputs came from the cache.
    Cached,
    /// Failed with this message.
    Failed(String),
    /// Not run because this upstream node failed.
    Skipped(String),
    /// Not needed by the targets.
    NotRequested,
}

/// The worker count a run with `requested` jobs uses, and whether it was capped: 0 means one
/// per core, and more than the machine's available parallelism is capped to it (thousands of
/// threads only thrash; results are the same at any count).
#[must_use]
pub fn effective_jobs(requested: usize) -> (usize, bool) {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    match requested {
        0 => (cores, false),
        n if n > cores => (cores, true),
        n => (n, false),
    }
}

/// One node's outcome.
#[derive(Clone, Debug)]
pub struct NodeReport {
    /// Index in [`Graph::nodes`].
    pub index: usize,
    /// Node id.
    pub id: String,
    /// Node kind.
    pub kind: &'static str,
    /// Cache key, when it got that far.
    pub key: Option<ContentHash>,
    /// Outcome.
    pub status: Status,
    /// Wall time of this evaluation (lookup for a hit).
    pub wall: Duration,
    /// Output port → content hash.
    pub outputs: BTreeMap<&'static str, ContentHash>,
    /// On a cache hit: output files (a folder counts as one) that were missing or changed on
    /// disk and were written again from the cache's copies.
    pub restored: usize,
}

/// A whole run's outcome.
#[derive(Clone, Debug)]
pub struct RunReport {
    /// Every node, in graph (file) order.
    pub nodes: Vec<NodeReport>,
    /// Wall time of the run.
    pub wall: Duration,
    /// Corrupt cache entries discarded during the run.
    pub corrupt_discarded: u64,
    /// Where the run record went.
    pub record_path: Option<PathBuf>,
    /// A problem writing the run record (the run itself is unaffected).
    pub record_error: Option<String>,
}

impl RunReport {
    fn ids(&self, f: impl Fn(&Status) -> bool) -> Vec<&str> {
        self.nodes
            .iter()
            .filter(|n| f(&n.status))
            .map(|n| n.id.as_str())
            .collect()
    }
    /// Ids of the nodes that ran.
    #[must_use]
    pub fn computed(&self) -> Vec<&str> {
        self.ids(|s| *s == Status::Computed)
    }
    /// Ids of the nodes served from cache.
    #[must_use]
    pub fn cached(&self) -> Vec<&str> {
        self.ids(|s| *s == Status::Cached)
    }
    /// Ids of the nodes that failed.
    #[must_use]
    pub fn failed(&self) -> Vec<&str> {
        self.ids(|s| matches!(s, Status::Failed(_)))
    }
    /// Whether every requested node succeeded.
    #[must_use]
    pub fn ok(&self) -> bool {
        self.nodes.iter().all(|n| {
            matches!(
                n.status,
                Status::Computed | Status::Cached | Status::NotRequested
            )
        })
    }
    /// The report of node `id`.
    #[must_use]
    pub fn node(&self, id: &str) -> Option<&NodeReport> {
        self.nodes.iter().find(|n| n.id == id)
    }
}

/// Hears about a run as it goes (the CLI prints and draws progress bars).
pub trait Reporter: Sync {
    /// A node starts its evaluation.
    fn started(&self, _node: &GraphNode) {}
    /// A node is done (any status).
    fn finished(&self, _node: &GraphNode, _report: &NodeReport) {}
    /// A node asks for a progress bar.
    fn progress(&self, _node: &GraphNode, _label: &str, _total: u64) -> Progress {
        Progress::hidden()
    }
}

/// A reporter that reports nothing.
pub struct SilentReporter;
impl Reporter for SilentReporter {}

#[derive(Default)]
struct Slot {
    outputs: Option<BTreeMap<&'static str, ContentHash>>,
    values: BTreeMap<&'static str, AnyValue>,
}

struct Run<'a> {
    graph: &'a Graph,
    store: &'a Store,
    reporter: &'a dyn Reporter,
    slots: Vec<Mutex<Slot>>,
    /// Output directories already cleared of dead processes' temp files in this run.
    swept: Mutex<HashSet<PathBuf>>,
}

struct Env<'a> {
    run: &'a Run<'a>,
    node: &'a GraphNode,
    /// Every path this node resolved: (resolved, as written).
    resolved: Mutex<Vec<(PathBuf, String)>>,
    written: Mutex<Vec<FileRef>>,
    folders: Mutex<Vec<FolderRef>>,
}

/// `/`-separated text of a relative path.
fn slash_path(p: &Path) -> String {
    p.components()
        .map(|c| c.as_os_str().to_string_lossy())
        .collect::<Vec<_>>()
        .join("/")
}

impl Env<'_> {
    /// How a written path goes into the key record: relative to the graph file's directory,
    /// as the parameters wrote it (so the same graph in another folder restores its own
    /// copy), or absolute when written absolute.
    fn record_path(&self, path: &Path) -> String {
        let resolved = self.resolved.lock().expect("poisoned");
        let best = resolved
            .iter()
            .filter(|(r, _)| path.starts_with(r))
            .max_by_key(|(r, _)| r.components().count());
        if let Some((r, written)) = best {
            let rest = path.strip_prefix(r).unwrap_or(Path::new(""));
            // `join("")` would add a trailing `/`, and a file path ending in `/` never
            // matches the file again (an absolute output file was never a cache hit).
            let joined = if rest.as_os_str().is_empty() {
                PathBuf::from(written)
            } else {
                Path::new(written).join(rest)
            };
            return if joined.is_absolute() {
                joined.display().to_string()
            } else {
                slash_path(&joined)
            };
        }
        match path.strip_prefix(&self.run.graph.base_dir) {
            Ok(rel) if !path.is_absolute() || self.run.graph.base_dir.is_absolute() => {
                slash_path(rel)
            }
            _ => path.display().to_string(),
        }
    }

    /// Keeps a copy of an output file's bytes in the store, for restoring it elsewhere.
    fn keep_copy(&self, bytes: &[u8]) -> std::io::Result<ContentHash> {
        let hash = hash_bytes(bytes);
        self.run
            .store
            .put_object_hashed(&hash, bytes)
            .map_err(std::io::Error::other)?;
        Ok(hash)
    }
}

impl NodeEnv for Env<'_> {
    fn resolve(&self, path: &str) -> PathBuf {
        let r = self.run.graph.resolve(path);
        self.resolved
            .lock()
            .expect("poisoned")
            .push((r.clone(), path.to_string()));
        r
    }
    fn write_file(&self, path: &Path, bytes: &[u8]) -> std::io::Result<()> {
        self.run.sweep(path);
        write_atomic(path, bytes)?;
        let hash = self.keep_copy(bytes)?;
        let rec = FileRef {
            path: self.record_path(path),
            hash,
        };
        self.written.lock().expect("poisoned").push(rec);
        Ok(())
    }
    fn write_folder(&self, dir: &Path, files: &[(String, Vec<u8>)]) -> std::io::Result<()> {
        self.run.sweep(dir);
        replace_dir(dir, files)?;
        // The store's copies on many threads too: each is a synced write (see `par_io`).
        let refs = par_io(files, |(name, bytes)| {
            Ok(FileRef {
                path: name.clone(),
                hash: self.keep_copy(bytes)?,
            })
        })?;
        let rec = FolderRef {
            path: self.record_path(dir),
            files: refs,
        };
        let mut folders = self.folders.lock().expect("poisoned");
        folders.retain(|f| f.path != rec.path);
        folders.push(rec);
        Ok(())
    }
    fn progress(&self, label: &str, total: u64) -> Progress {
        self.run.reporter.progress(self.node, label, total)
    }
}

/// Every regular file under `dir`, as (`/`-separated path relative to `dir`, content hash);
/// `None` when `dir` is not a readable folder.
fn folder_contents(dir: &Path) -> Option<BTreeMap<String, ContentHash>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<String, ContentHash>, depth: usize) -> bool {
        let Ok(rd) = std::fs::read_dir(d) else {
            return false;
        };
        for e in rd.flatten() {
            let p = e.path();
            let Ok(t) = e.file_type() else { return false };
            if t.is_dir() {
                if depth > 32 || !walk(root, &p, out, depth + 1) {
                    return false;
                }
            } else {
                let Ok(bytes) = std::fs::read(&p) else {
                    return false;
                };
                let rel = p.strip_prefix(root).unwrap_or(&p);
                out.insert(slash_path(rel), hash_bytes(&bytes));
            }
        }
        true
    }
    let mut out = BTreeMap::new();
    (dir.is_dir() && walk(dir, dir, &mut out, 0)).then_some(out)
}

/// Evaluates `graph` against `store`.
///
/// Never panics on node failures: a node's error (or panic) is its [`Status::Failed`].
#[must_use]
pub fn execute(
    graph: &Graph,
    store: &Store,
    opts: &ExecOptions,
    reporter: &dyn Reporter,
) -> RunReport {
    let started = Instant::now();
    let started_unix = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64());
    let corrupt_before = store.corrupt_discarded();
    let n = graph.nodes.len();
    let run = Run {
        graph,
        store,
        reporter,
        slots: (0..n).map(|_| Mutex::new(Slot::default())).collect(),
        swept: Mutex::new(HashSet::new()),
    };
    let (jobs, _) = effective_jobs(opts.jobs);
    let wanted = wanted_nodes(graph, &opts.targets);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("relievo-worker-{i}"))
        .build();
    let pool = match pool {
        Ok(p) => p,
        Err(e) => {
            let why = format!("cannot start worker threads: {e}");
            return RunReport {
                nodes: (0..n)
                    .map(|i| simple_report(graph, i, Status::Failed(why.clone())))
                    .collect(),
                wall: started.elapsed(),
                corrupt_discarded: 0,
                record_path: None,
                record_error: None,
            };
        }
    };
    let reports = schedule(&run, &pool, jobs, &wanted);

    let nodes: Vec<NodeReport> = reports
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            r.unwrap_or_else(|| simple_report(graph, i, Status::Skipped("scheduler".into())))
        })
        .collect();
    let mut report = RunReport {
        nodes,
        wall: started.elapsed(),
        corrupt_discarded: store.corrupt_discarded() - corrupt_before,
        record_path: None,
        record_error: None,
    };
    if let Some(dir) = &opts.runs_dir {
        match write_record(dir, graph, opts, jobs, started_unix, &report) {
            Ok(p) => report.record_path = Some(p),
            Err(e) => report.record_error = Some(e),
        }
    }
    report
}

/// The nodes to evaluate: every node without targets, else the targets and what they need.
fn wanted_nodes(graph: &Graph, targets: &[usize]) -> Vec<bool> {
    let mut wanted = vec![targets.is_empty(); graph.nodes.len()];
    let mut stack: Vec<usize> = targets.to_vec();
    while let Some(i) = stack.pop() {
        if !wanted[i] {
            wanted[i] = true;
            stack.extend(graph.nodes[i].inputs.iter().map(|e| e.from));
        }
    }
    wanted
}

/// The scheduler: hands each wanted node whose inputs are done to one of `jobs` worker
/// threads (each running its node inside `pool`), in graph order, and skips the descendants
/// of a node that fails. Returns each node's report (`None`: never reached).
fn schedule(
    run: &Run<'_>,
    pool: &rayon::ThreadPool,
    jobs: usize,
    wanted: &[bool],
) -> Vec<Option<NodeReport>> {
    let (graph, reporter) = (run.graph, run.reporter);
    let n = graph.nodes.len();
    let mut reports: Vec<Option<NodeReport>> = (0..n).map(|_| None).collect();
    let dependents = graph.dependents();
    // How many distinct producers each node still waits for.
    let mut waiting: Vec<usize> = graph
        .nodes
        .iter()
        .map(|nd| {
            let mut s: Vec<usize> = nd.inputs.iter().map(|e| e.from).collect();
            s.sort_unstable();
            s.dedup();
            s.len()
        })
        .collect();
    let (work_tx, work_rx) = crossbeam_channel::unbounded::<usize>();
    let (done_tx, done_rx) = crossbeam_channel::unbounded::<NodeReport>();
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(n.max(1)) {
            let work_rx = work_rx.clone();
            let done_tx = done_tx.clone();
            scope.spawn(move || {
                for i in work_rx {
                    let r = pool.install(|| run.evaluate(i));
                    if done_tx.send(r).is_err() {
                        break;
                    }
                }
            });
        }
        drop(done_tx);

        let mut outstanding = 0usize;
        let mut remaining = wanted.iter().filter(|w| **w).count();
        // Mark not-requested nodes.
        for (i, w) in wanted.iter().enumerate() {
            if !*w {
                reports[i] = Some(simple_report(graph, i, Status::NotRequested));
            }
        }
        for &i in &graph.order {
            if wanted[i] && waiting[i] == 0 {
                work_tx.send(i).expect("workers alive");
                outstanding += 1;
            }
        }
        while remaining > 0 && outstanding > 0 {
            let Ok(r) = done_rx.recv() else { break };
            outstanding -= 1;
            remaining -= 1;
            let i = r.index;
            let ok = matches!(r.status, Status::Computed | Status::Cached);
            reporter.finished(&graph.nodes[i], &r);
            reports[i] = Some(r);
            if ok {
                let mut ready: Vec<usize> = Vec::new();
                for &d in &dependents[i] {
                    waiting[d] -= 1;
                    if waiting[d] == 0 && wanted[d] && reports[d].is_none() {
                        ready.push(d);
                    }
                }
                ready.sort_by_key(|d| graph.order.iter().position(|o| o == d));
                for d in ready {
                    work_tx.send(d).expect("workers alive");
                    outstanding += 1;
                }
            } else {
                // Skip every wanted descendant.
                let mut stack = dependents[i].clone();
                while let Some(d) = stack.pop() {
                    if reports[d].is_none() && wanted[d] {
                        let rep =
                            simple_report(graph, d, Status::Skipped(graph.nodes[i].id.clone()));
                        reporter.finished(&graph.nodes[d], &rep);
                        reports[d] = Some(rep);
                        remaining -= 1;
                        stack.extend(dependents[d].iter().copied());
                    }
                }
            }
        }
        drop(work_tx);
    });
    reports
}

fn simple_report(graph: &Graph, i: usize, status: Status) -> NodeReport {
    NodeReport {
        index: i,
        id: graph.nodes[i].id.clone(),
        kind: graph.nodes[i].kind.kind,
        key: None,
        status,
        wall: Duration::ZERO,
        outputs: BTreeMap::new(),
        restored: 0,
    }
}

fn write_record(
    dir: &Path,
    graph: &Graph,
    opts: &ExecOptions,
    jobs: usize,
    started_unix: f64,
    report: &RunReport,
) -> Result<PathBuf, String> {
    let nodes = report
        .nodes
        .iter()
        .map(|r| {
            let (status, error) = match &r.status {
                Status::Computed => ("computed", None),
                Status::Cached => ("cached", None),
                Status::Failed(e) => ("failed", Some(e.clone())),
                Status::Skipped(up) => ("skipped", Some(format!("upstream node `{up}` failed"))),
                Status::NotRequested => ("not_requested", None),
            };
            RecordNode {
                id: r.id.clone(),
                kind: r.kind.to_string(),
                version: graph.nodes[r.index].kind.version,
                key: r.key.map(|k| k.to_hex()),
                status,
                error,
                wall_ms: r.wall.as_secs_f64() * 1e3,
                params: graph.nodes[r.index].params.json().clone(),
                outputs: r
                    .outputs
                    .iter()
                    .map(|(k, v)| ((*k).to_string(), serde_json::Value::String(v.to_hex())))
                    .collect(),
            }
        })
        .collect();
    let rec = RunRecord {
        format: 1,
        relievo_version: opts.tool_version.clone(),
        git_commit: opts.git_commit.clone(),
        graph: graph.file.display().to_string(),
        graph_hash: graph.source_hash.to_hex(),
        overrides: opts.overrides.clone(),
        started_unix,
        jobs,
        wall_ms: report.wall.as_secs_f64() * 1e3,
        corrupt_discarded: report.corrupt_discarded,
        nodes,
    };
    let json = serde_json::to_vec_pretty(&rec).map_err(|e| e.to_string())?;
    let stamp = (started_unix * 1000.0) as u64;
    let path = dir.join(format!(
        "{stamp}-{}-{}.json",
        graph.source_hash.short(),
        std::process::id()
    ));
    // What a killed run left there goes first (best effort).
    let _ = remove_stale_temps(dir);
    write_atomic(&path, &json)
        .map_err(|e| format!("cannot write run record {}: {e}", path.display()))?;
    Ok(path)
}

/// Content hash of a file, or of a directory: every regular file under it (recursively, sorted
/// by relative path, hidden `.`-files skipped), each as (relative path, content hash).
fn hash_path(path: &Path) -> Result<ContentHash, String> {
    let meta =
        std::fs::metadata(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    if !meta.is_dir() {
        let bytes =
            std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        return Ok(hash_bytes(&bytes));
    }
    fn walk(
        root: &Path,
        dir: &Path,
        out: &mut Vec<(String, PathBuf)>,
        depth: usize,
    ) -> Result<(), String> {
        if depth > 64 {
            return Err(format!(
                "cannot read {}: folders nest more than 64 levels deep",
                dir.display()
            ));
        }
        let rd =
            std::fs::read_dir(dir).map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
        for entry in rd {
            let entry = entry.map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
            if entry.file_name().to_string_lossy().starts_with('.') {
                continue;
            }
            let p = entry.path();
            // A link to a folder is not followed (it could loop back up).
            let is_link = entry.file_type().is_ok_and(|t| t.is_symlink());
            if p.is_dir() && is_link {
                continue;
            }
            if p.is_dir() {
                walk(root, &p, out, depth + 1)?;
            } else {
                let rel = p
                    .strip_prefix(root)
                    .unwrap_or(&p)
                    .to_string_lossy()
                    .replace('\\', "/");
                out.push((rel, p));
            }
        }
        Ok(())
    }
    let mut files = Vec::new();
    walk(path, path, &mut files, 0)?;
    files.sort();
    let mut h = blake3::Hasher::new();
    h.update(b"relievo-dir-v1\0");
    for (rel, p) in files {
        let bytes = std::fs::read(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
        h.update(&(rel.len() as u64).to_le_bytes());
        h.update(rel.as_bytes());
        h.update(hash_bytes(&bytes).0.as_slice());
    }
    Ok(ContentHash(*h.finalize().as_bytes()))
}

impl Run<'_> {
    /// Removes, once per run and directory, the temp files and folders that killed runs left
    /// in the directory of `path` (an output file or folder).
    fn sweep(&self, path: &Path) {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if self.swept.lock().expect("poisoned").insert(dir.clone()) {
            // Best effort: a directory that cannot be listed is reported by the write itself.
            let _ = remove_stale_temps(&dir);
        }
    }

    /// Resolves a path from a key record (relative to the graph file's directory, or absolute).
    fn resolve_recorded(&self, path: &str) -> PathBuf {
        self.graph.resolve(path)
    }

    /// Makes the output files and folders of a hit hold what the record says, writing them
    /// from the store's copies where they are missing or differ. Returns how many were
    /// written, or `None` when a copy is gone (the node must run again).
    fn materialise(&self, rec: &KeyRecord) -> Option<usize> {
        let mut restored = 0;
        for f in &rec.files {
            let target = self.resolve_recorded(&f.path);
            self.sweep(&target);
            if std::fs::read(&target).is_ok_and(|b| hash_bytes(&b) == f.hash) {
                continue;
            }
            let bytes = self.store.get_object(&f.hash).ok()??;
            write_atomic(&target, &bytes).ok()?;
            restored += 1;
        }
        for d in &rec.folders {
            let target = self.resolve_recorded(&d.path);
            self.sweep(&target);
            let want: BTreeMap<String, ContentHash> =
                d.files.iter().map(|f| (f.path.clone(), f.hash)).collect();
            if folder_contents(&target).is_some_and(|have| have == want) {
                continue;
            }
            let mut files = Vec::with_capacity(d.files.len());
            for f in &d.files {
                files.push((f.path.clone(), self.store.get_object(&f.hash).ok()??));
            }
            replace_dir(&target, &files).ok()?;
            restored += 1;
        }
        Some(restored)
    }

    /// Evaluates node `i` (its upstream nodes are done).
    fn evaluate(&self, i: usize) -> NodeReport {
        let node = &self.graph.nodes[i];
        self.reporter.started(node);
        let t0 = Instant::now();
        let mut rep = simple_report(self.graph, i, Status::Computed);
        match self.evaluate_inner(i, false) {
            Ok((key, status, outputs, restored)) => {
                rep.key = Some(key);
                rep.status = status;
                rep.outputs = outputs;
                rep.restored = restored;
            }
            Err((key, msg)) => {
                rep.key = key;
                rep.status = Status::Failed(msg);
            }
        }
        rep.wall = t0.elapsed();
        rep
    }

    fn key_of(&self, i: usize) -> Result<ContentHash, String> {
        let node = &self.graph.nodes[i];
        let mut inputs: Vec<(&str, ContentHash)> = Vec::with_capacity(node.inputs.len());
        for e in &node.inputs {
            let slot = self.slots[e.from].lock().expect("poisoned");
            let outs = slot.outputs.as_ref().ok_or_else(|| {
                format!("upstream `{}` has no outputs", self.graph.nodes[e.from].id)
            })?;
            inputs.push((e.port, outs[e.from_port]));
        }
        let reads_written = node.kind.reads(&node.params);
        let mut reads: Vec<(&str, ContentHash)> = Vec::with_capacity(reads_written.len());
        for p in &reads_written {
            let path = self.graph.resolve(p);
            reads.push((p.as_str(), hash_path(&path)?));
        }
        Ok(node_key(
            node.kind.kind,
            node.kind.version,
            node.params.canonical(),
            &inputs,
            &reads,
        ))
    }

    /// Returns (key, status, outputs, files restored) or (key if known, error).
    #[allow(clippy::type_complexity)]
    fn evaluate_inner(
        &self,
        i: usize,
        force: bool,
    ) -> Result<
        (
            ContentHash,
            Status,
            BTreeMap<&'static str, ContentHash>,
            usize,
        ),
        (Option<ContentHash>, String),
    > {
        let node = &self.graph.nodes[i];
        let key = self.key_of(i).map_err(|e| (None, e))?;
        if !force && let Some((outputs, restored)) = self.lookup(i, &key) {
            self.slots[i].lock().expect("poisoned").outputs = Some(outputs.clone());
            return Ok((key, Status::Cached, outputs, restored));
        }
        // Gather input values.
        let mut inputs: BTreeMap<&'static str, AnyValue> = BTreeMap::new();
        for e in &node.inputs {
            let v = self
                .value_of(e.from, e.from_port)
                .map_err(|m| (Some(key), m))?;
            inputs.insert(e.port, v);
        }
        let env = Env {
            run: self,
            node,
            resolved: Mutex::new(Vec::new()),
            written: Mutex::new(Vec::new()),
            folders: Mutex::new(Vec::new()),
        };
        let t0 = Instant::now();
        let result = catch_unwind(AssertUnwindSafe(|| {
            let mut io = Io::new(&node.id, &inputs, &node.kind.outputs, &env);
            node.kind
                .run(&node.params, &mut io)
                .map(|()| io.into_outputs())
        }));
        let wall_ms = t0.elapsed().as_secs_f64() * 1e3;
        let values = match result {
            Ok(Ok(v)) => v,
            Ok(Err(e)) => return Err((Some(key), e.to_string())),
            Err(panic) => {
                let msg = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_string()))
                    .unwrap_or_else(|| "unknown panic".into());
                return Err((Some(key), format!("node panicked: {msg}")));
            }
        };
        let mut outputs = BTreeMap::new();
        let mut refs = BTreeMap::new();
        for spec in &node.kind.outputs {
            let Some(v) = values.get(spec.name) else {
                return Err((
                    Some(key),
                    format!("{} did not set its output `{}`", node.kind.kind, spec.name),
                ));
            };
            let stream = v.to_stream();
            let hash = hash_bytes(&stream);
            self.store.put_object_hashed(&hash, &stream).map_err(|e| {
                (
                    Some(key),
                    format!("cannot store output `{}`: {e}", spec.name),
                )
            })?;
            outputs.insert(spec.name, hash);
            refs.insert(
                spec.name.to_string(),
                OutputRef {
                    type_name: spec.ty.name.to_string(),
                    type_version: spec.ty.version,
                    hash,
                },
            );
        }
        let rec = KeyRecord {
            kind: node.kind.kind.to_string(),
            node_version: node.kind.version,
            outputs: refs,
            files: env.written.into_inner().expect("poisoned"),
            folders: env.folders.into_inner().expect("poisoned"),
            wall_ms,
        };
        self.store
            .put_key(&key, &rec)
            .map_err(|e| (Some(key), format!("cannot store the cache record: {e}")))?;
        let mut slot = self.slots[i].lock().expect("poisoned");
        slot.outputs = Some(outputs.clone());
        slot.values = values;
        Ok((key, Status::Computed, outputs, 0))
    }

    /// A valid cache hit for `key`: the record matches the node, every output object is in the
    /// store, and every file and folder it wrote holds what it wrote — at the paths this graph
    /// resolves, written again from the store's copies where missing or changed. Returns the
    /// outputs and how many files or folders were restored.
    fn lookup(
        &self,
        i: usize,
        key: &ContentHash,
    ) -> Option<(BTreeMap<&'static str, ContentHash>, usize)> {
        let node = &self.graph.nodes[i];
        let rec = self.store.get_key(key).ok()??;
        if rec.kind != node.kind.kind || rec.node_version != node.kind.version {
            return None;
        }
        let mut outputs = BTreeMap::new();
        for spec in &node.kind.outputs {
            let r = rec.outputs.get(spec.name)?;
            if r.type_name != spec.ty.name
                || r.type_version != spec.ty.version
                || !self.store.has_object(&r.hash)
            {
                return None;
            }
            outputs.insert(spec.name, r.hash);
        }
        let restored = self.materialise(&rec)?;
        let _ = self.store.touch(key, &rec);
        Some((outputs, restored))
    }

    /// The value of output `port` of node `j`: from memory, else from the store, else (a
    /// corrupt or vanished object) by recomputing `j`.
    fn value_of(&self, j: usize, port: &'static str) -> Result<AnyValue, String> {
        let node = &self.graph.nodes[j];
        let hash = {
            let slot = self.slots[j].lock().expect("poisoned");
            if let Some(v) = slot.values.get(port) {
                return Ok(v.clone());
            }
            slot.outputs.as_ref().and_then(|o| o.get(port).copied())
        };
        let spec = node
            .kind
            .output(port)
            .ok_or_else(|| format!("{} has no output `{port}`", node.kind.kind))?;
        if let Some(hash) = hash
            && let Ok(Some(bytes)) = self.store.get_object(&hash)
            && let Ok(v) = decode_stream(&spec.ty, &bytes)
        {
            self.slots[j]
                .lock()
                .expect("poisoned")
                .values
                .insert(port, v.clone());
            return Ok(v);
        }
        // Recompute the producer (its inputs are found the same way, recursively).
        self.evaluate_inner(j, true)
            .map_err(|(_, e)| format!("recomputing `{}` after a cache miss: {e}", node.id))?;
        let slot = self.slots[j].lock().expect("poisoned");
        slot.values
            .get(port)
            .cloned()
            .ok_or_else(|| format!("`{}` did not produce `{port}`", node.id))
    }
}
