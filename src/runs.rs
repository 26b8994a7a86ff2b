//! `relievo runs` (list, show, diff) and `relievo rerun`: the run records every `run` and
//! every sweep run writes, read back.

use clap::{Args, Subcommand};
use relievo_exec::{ExecOptions, SilentReporter, Status, execute};
use relievo_graph::{Override, load};
use relievo_node::Registry;
use relievo_store::Store;
use serde_json::Value as Json;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Arguments of `runs`.
#[derive(Args, Debug, Clone)]
pub struct RunsArgs {
    /// What to do (default: list).
    #[command(subcommand)]
    pub command: Option<RunsCommand>,
    /// Folders of run records (repeatable; default: `.relievo/runs` and `graphs/.relievo/runs`
    /// where they exist). A sweep's records are in `OUT/runs`.
    #[arg(long = "dir", value_name = "DIR", global = true)]
    pub dirs: Vec<PathBuf>,
}

/// `runs` subcommands.
#[derive(Subcommand, Debug, Clone)]
pub enum RunsCommand {
    /// One record: graph, overrides, and every node's status, time, key and outputs.
    Show {
        /// A record id (its file name without `.json`, or a unique prefix) or a record file.
        id: String,
    },
    /// What differs between two records: graph, overrides, node parameters, versions,
    /// statuses and outputs.
    Diff {
        /// The first record (id, prefix or file).
        a: String,
        /// The second record.
        b: String,
    },
}

/// Arguments of `rerun`.
#[derive(Args, Debug, Clone)]
pub struct RerunArgs {
    /// The run record (a file, or an id in the record folders).
    pub record: String,
    /// Folders of run records to find an id in (as `runs --dir`).
    #[arg(long = "dir", value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Cache directory; default: a fresh empty one, so every node is computed again.
    #[arg(long, value_name = "DIR")]
    pub cache: Option<PathBuf>,
    /// Worker threads (0 = one per core).
    #[arg(long, short = 'j', default_value_t = 0)]
    pub jobs: usize,
}

fn record_dirs(dirs: &[PathBuf]) -> Vec<PathBuf> {
    if !dirs.is_empty() {
        return dirs.to_vec();
    }
    [".relievo/runs", "graphs/.relievo/runs"]
        .iter()
        .map(PathBuf::from)
        .filter(|d| d.is_dir())
        .collect()
}

/// Every record file in `dirs`, oldest first.
fn records(dirs: &[PathBuf]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for d in record_dirs(dirs) {
        if let Ok(rd) = std::fs::read_dir(&d) {
            for e in rd.flatten() {
                let p = e.path();
                let name = p
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                if p.extension().is_some_and(|x| x == "json") && !name.starts_with('.') {
                    out.push(p);
                }
            }
        }
    }
    out.sort_by_key(|p| p.file_name().map(std::ffi::OsStr::to_os_string));
    out
}

fn find(id: &str, dirs: &[PathBuf]) -> Result<PathBuf, String> {
    let p = Path::new(id);
    if p.is_file() {
        return Ok(p.to_path_buf());
    }
    let all = records(dirs);
    let hits: Vec<&PathBuf> = all
        .iter()
        .filter(|r| {
            r.file_stem()
                .is_some_and(|s| s.to_string_lossy().starts_with(id))
        })
        .collect();
    match hits.as_slice() {
        [one] => Ok((*one).clone()),
        [] => Err(format!(
            "no run record `{id}` in {} (see `relievo runs`)",
            record_dirs(dirs)
                .iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )),
        many => Err(format!(
            "`{id}` matches {} records: give more of the id",
            many.len()
        )),
    }
}

fn read(path: &Path) -> Result<Json, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let v: Json = serde_json::from_slice(&bytes)
        .map_err(|e| format!("{}: not a run record: {e}", path.display()))?;
    if v.get("nodes").and_then(Json::as_array).is_none() {
        return Err(format!("{}: not a run record (no `nodes`)", path.display()));
    }
    Ok(v)
}

fn id_of(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn count(rec: &Json, status: &str) -> usize {
    rec["nodes"]
        .as_array()
        .map_or(0, |n| n.iter().filter(|n| n["status"] == status).count())
}

fn list(dirs: &[PathBuf]) -> i32 {
    let all = records(dirs);
    if all.is_empty() {
        println!(
            "no run records (looked in {})",
            record_dirs(dirs)
                .iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
        return 0;
    }
    println!(
        "{:<36} {:>9} {:>8} {:>6} {:>6}  graph",
        "id", "wall s", "computed", "cached", "failed"
    );
    for p in &all {
        match read(p) {
            Ok(r) => println!(
                "{:<36} {:>9.3} {:>8} {:>6} {:>6}  {}{}",
                id_of(p),
                r["wall_ms"].as_f64().unwrap_or(0.0) / 1e3,
                count(&r, "computed"),
                count(&r, "cached"),
                count(&r, "failed"),
                r["graph"].as_str().unwrap_or("?"),
                r["overrides"]
                    .as_array()
                    .filter(|o| !o.is_empty())
                    .map_or(String::new(), |o| format!(" ({} overrides)", o.len()))
            ),
            Err(e) => println!("{:<36} unreadable: {e}", id_of(p)),
        }
    }
    0
}

fn show(path: &Path) -> Result<(), String> {
    let r = read(path)?;
    println!("record   {}", path.display());
    println!(
        "graph    {} (hash {})",
        r["graph"].as_str().unwrap_or("?"),
        r["graph_hash"].as_str().unwrap_or("?")
    );
    println!(
        "relievo  {} {}",
        r["relievo_version"].as_str().unwrap_or("?"),
        r["git_commit"]
            .as_str()
            .map_or(String::new(), |c| format!("(commit {c})"))
    );
    println!(
        "started  {:.3} (unix s), {} jobs, {:.3} s",
        r["started_unix"].as_f64().unwrap_or(0.0),
        r["jobs"],
        r["wall_ms"].as_f64().unwrap_or(0.0) / 1e3
    );
    for o in r["overrides"].as_array().into_iter().flatten() {
        println!("--set    {}", o.as_str().unwrap_or("?"));
    }
    println!(
        "\n{:<20} {:<22} {:<10} {:>10}  key / outputs",
        "node", "kind", "status", "ms"
    );
    for n in r["nodes"].as_array().into_iter().flatten() {
        println!(
            "{:<20} {:<22} {:<10} {:>10.1}  {}",
            n["id"].as_str().unwrap_or("?"),
            format!("{} v{}", n["kind"].as_str().unwrap_or("?"), n["version"]),
            n["status"].as_str().unwrap_or("?"),
            n["wall_ms"].as_f64().unwrap_or(0.0),
            n["key"].as_str().map_or("-", |k| &k[..k.len().min(16)])
        );
        if let Some(outs) = n["outputs"].as_object() {
            for (port, h) in outs {
                println!("{:<20}   {port:<20} {}", "", h.as_str().unwrap_or("?"));
            }
        }
        if let Some(e) = n["error"].as_str() {
            println!("{:<20}   error: {e}", "");
        }
    }
    Ok(())
}

fn nodes_by_id(r: &Json) -> BTreeMap<String, &Json> {
    r["nodes"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|n| (n["id"].as_str().unwrap_or("?").to_string(), n))
        .collect()
}

/// Lines describing how record `b` differs from record `a`.
#[must_use]
pub fn diff_records(a: &Json, b: &Json) -> Vec<String> {
    let mut out = Vec::new();
    for f in ["graph", "graph_hash", "relievo_version", "git_commit"] {
        if a[f] != b[f] {
            out.push(format!("{f}: {} → {}", a[f], b[f]));
        }
    }
    let ov = |r: &Json| -> Vec<String> {
        r["overrides"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|o| o.as_str().map(String::from))
            .collect()
    };
    let (oa, ob) = (ov(a), ov(b));
    for o in oa.iter().filter(|o| !ob.contains(o)) {
        out.push(format!("--set only in A: {o}"));
    }
    for o in ob.iter().filter(|o| !oa.contains(o)) {
        out.push(format!("--set only in B: {o}"));
    }
    let (na, nb) = (nodes_by_id(a), nodes_by_id(b));
    for id in na.keys().filter(|k| !nb.contains_key(*k)) {
        out.push(format!("node `{id}`: only in A"));
    }
    for id in nb.keys().filter(|k| !na.contains_key(*k)) {
        out.push(format!("node `{id}`: only in B"));
    }
    for (id, x) in &na {
        let Some(y) = nb.get(id) else { continue };
        if x["kind"] != y["kind"] || x["version"] != y["version"] {
            out.push(format!(
                "node `{id}`: {} v{} → {} v{}",
                x["kind"], x["version"], y["kind"], y["version"]
            ));
        }
        if let (Some(pa), Some(pb)) = (x["params"].as_object(), y["params"].as_object()) {
            for (k, va) in pa {
                let vb = pb.get(k).unwrap_or(&Json::Null);
                if va != vb {
                    out.push(format!("node `{id}`: param {k}: {va} → {vb}"));
                }
            }
        }
        // computed vs cached is how the cache stood, not a difference of the runs.
        let ran = |s: &Json| s == "computed" || s == "cached";
        if x["status"] != y["status"] && !(ran(&x["status"]) && ran(&y["status"])) {
            out.push(format!(
                "node `{id}`: status {} → {}",
                x["status"], y["status"]
            ));
        }
        if let (Some(oa), Some(ob)) = (x["outputs"].as_object(), y["outputs"].as_object()) {
            for (port, ha) in oa {
                match ob.get(port) {
                    Some(hb) if hb == ha => {}
                    Some(hb) => out.push(format!(
                        "node `{id}`: output {port} differs ({} → {})",
                        short(ha),
                        short(hb)
                    )),
                    None => out.push(format!("node `{id}`: output {port} only in A")),
                }
            }
        }
    }
    out
}

fn short(h: &Json) -> String {
    h.as_str()
        .map_or_else(|| h.to_string(), |s| s[..s.len().min(12)].to_string())
}

/// Runs `runs`; returns the exit code (0 ok; for `diff`, 1 when the records differ; 2 bad input).
pub fn cmd_runs(a: &RunsArgs) -> i32 {
    let result = match &a.command {
        None => return list(&a.dirs),
        Some(RunsCommand::Show { id }) => find(id, &a.dirs).and_then(|p| show(&p)).map(|()| 0),
        Some(RunsCommand::Diff { a: x, b: y }) => (|| {
            let ra = read(&find(x, &a.dirs)?)?;
            let rb = read(&find(y, &a.dirs)?)?;
            let d = diff_records(&ra, &rb);
            if d.is_empty() {
                println!("same graph, overrides, node versions, parameters and outputs");
                Ok(0)
            } else {
                for l in &d {
                    println!("{l}");
                }
                Ok(1)
            }
        })(),
    };
    result.unwrap_or_else(|e: String| {
        eprintln!("error: {e}");
        2
    })
}

/// Runs `rerun`: the record's graph with its overrides, on a fresh cache unless `--cache`;
/// every node's outputs are compared with the record's. Exit 0 when all are identical, 1 when
/// one differs or fails, 2 on bad input (for instance a graph file changed since the record).
pub fn cmd_rerun(a: &RerunArgs, registry: &Registry) -> i32 {
    let run = || -> Result<i32, String> {
        let path = find(&a.record, &a.dirs)?;
        let rec = read(&path)?;
        let graph = PathBuf::from(rec["graph"].as_str().ok_or("the record names no graph")?);
        let overrides: Vec<Override> = rec["overrides"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|o| o.as_str().unwrap_or("").parse::<Override>())
            .collect::<Result<_, _>>()?;
        let g = load(&graph, registry, &overrides).map_err(|errs| {
            errs.iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("\n")
        })?;
        if rec["graph_hash"].as_str() != Some(g.source_hash.to_hex().as_str()) {
            return Err(format!(
                "{} or its overrides changed since the record was written (graph hash {} now {}): the outputs could not be the record's",
                graph.display(),
                rec["graph_hash"].as_str().unwrap_or("?"),
                g.source_hash.to_hex()
            ));
        }
        let recorded = nodes_by_id(&rec);
        let targets: Vec<usize> = g
            .nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| {
                recorded
                    .get(&n.id)
                    .is_some_and(|r| r["status"] == "computed" || r["status"] == "cached")
            })
            .map(|(i, _)| i)
            .collect();
        let fresh;
        let cache = match &a.cache {
            Some(c) => c.clone(),
            None => {
                fresh = tempdir()?;
                fresh.0.clone()
            }
        };
        let store = Store::open(&cache)
            .map_err(|e| format!("cannot open the cache at {}: {e}", cache.display()))?;
        let opts = ExecOptions {
            jobs: crate::cli::jobs(a.jobs),
            runs_dir: path.parent().map(Path::to_path_buf),
            targets,
            tool_version: crate::VERSION.to_string(),
            git_commit: crate::git_commit(),
            overrides: overrides.iter().map(ToString::to_string).collect(),
        };
        let report = execute(&g, &store, &opts, &SilentReporter);
        let (mut same, mut differ) = (0usize, 0usize);
        for n in &report.nodes {
            let Some(r) = recorded.get(&n.id) else {
                continue;
            };
            if n.status == Status::NotRequested {
                continue;
            }
            if let Status::Failed(e) = &n.status {
                println!("FAILED  {}: {e}", n.id);
                differ += 1;
                continue;
            }
            for (port, h) in &n.outputs {
                let want = r["outputs"][*port].as_str();
                if want == Some(h.to_hex().as_str()) {
                    same += 1;
                } else {
                    differ += 1;
                    println!(
                        "differs {}.{port}: {} now {}",
                        n.id,
                        want.unwrap_or("(none)"),
                        h.to_hex()
                    );
                }
            }
        }
        println!(
            "rerun of {}: {} nodes computed, {same} outputs identical to the record, {differ} differ{}",
            id_of(&path),
            report.computed().len(),
            report
                .record_path
                .as_ref()
                .map_or(String::new(), |p| format!(" (new record {})", id_of(p)))
        );
        Ok(i32::from(differ > 0))
    };
    run().unwrap_or_else(|e| {
        eprintln!("error: {e}");
        2
    })
}

/// A temporary folder removed on drop (no extra dependency for one folder).
struct TempDir(PathBuf);
impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn tempdir() -> Result<TempDir, String> {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let p = std::env::temp_dir().join(format!("relievo-rerun-{}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&p).map_err(|e| format!("cannot create {}: {e}", p.display()))?;
    Ok(TempDir(p))
}
