//! Watching a graph.
//!
//! [`watch`] evaluates a graph, then waits for a change to the graph file or to any file a
//! node reads, and evaluates again; the content-hashed cache makes each pass re-run only
//! what is stale. It watches the **parent directories** (non-recursively), not the files, so
//! editors that save by writing a temp file and renaming it over the original (vim, VS Code)
//! keep being seen: the rename lands in a watched directory. Bursts of events are debounced
//! into one pass. A graph edit that does not parse or type-check is reported and the last good
//! outputs stay as they are; the watcher keeps running.

use notify::{EventKind, RecommendedWatcher, RecursiveMode, Watcher};
use relievo_exec::{ExecOptions, Reporter, RunReport, execute};
use relievo_graph::{GraphError, Override, Registry, load};
use relievo_store::Store;
use std::collections::BTreeSet;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How to watch.
#[derive(Clone, Debug)]
pub struct WatchOptions {
    /// The graph file.
    pub graph: PathBuf,
    /// `--set` overrides applied to every pass.
    pub overrides: Vec<Override>,
    /// Execution options of every pass.
    pub exec: ExecOptions,
    /// Quiet time that ends a burst of file events.
    pub debounce: Duration,
    /// Stop when nothing relevant happened for this long (`None`: watch forever).
    pub max_idle: Option<Duration>,
}

/// One pass of the watcher.
#[derive(Debug)]
pub enum Pass {
    /// The graph was valid and ran.
    Ran {
        /// Pass number, from 1.
        pass: usize,
        /// The files that triggered it (empty for the first pass).
        changed: Vec<PathBuf>,
        /// What ran.
        report: RunReport,
    },
    /// The graph did not load; the last good outputs are untouched.
    Invalid {
        /// Pass number, from 1.
        pass: usize,
        /// The files that triggered it.
        changed: Vec<PathBuf>,
        /// Why.
        errors: Vec<GraphError>,
    },
}

/// A watcher set-up failure.
#[derive(Debug)]
pub struct WatchError(pub String);

impl std::fmt::Display for WatchError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for WatchError {}

/// Runs passes until `on_pass` returns `Break` (or [`WatchOptions::max_idle`] passes).
///
/// # Errors
/// [`WatchError`] when the file-system watcher cannot be set up.
pub fn watch(
    opts: &WatchOptions,
    registry: &Registry,
    store: &Store,
    reporter: &dyn Reporter,
    on_pass: &mut dyn FnMut(&Pass) -> ControlFlow<()>,
) -> Result<(), WatchError> {
    let (tx, rx) = mpsc::channel::<notify::Result<notify::Event>>();
    let mut watcher: RecommendedWatcher = notify::recommended_watcher(tx)
        .map_err(|e| WatchError(format!("cannot start the file watcher: {e}")))?;
    let mut watched_dirs: BTreeSet<PathBuf> = BTreeSet::new();
    let mut interesting: BTreeSet<PathBuf>;
    let mut last_good_reads: Vec<PathBuf> = Vec::new();
    let mut changed: Vec<PathBuf> = Vec::new();
    let mut pass = 0usize;
    loop {
        pass += 1;
        let event = match load(&opts.graph, registry, &opts.overrides) {
            Ok(graph) => {
                let report = execute(&graph, store, &opts.exec, reporter);
                last_good_reads = graph.reads().into_iter().map(|(_, p)| p).collect();
                Pass::Ran {
                    pass,
                    changed: std::mem::take(&mut changed),
                    report,
                }
            }
            Err(errors) => Pass::Invalid {
                pass,
                changed: std::mem::take(&mut changed),
                errors,
            },
        };
        // Re-arm: the graph file plus every file the last good graph reads.
        let mut files = vec![opts.graph.clone()];
        files.extend(last_good_reads.iter().cloned());
        let (dirs, names) = watch_set(&files);
        for d in watched_dirs.difference(&dirs) {
            let _ = watcher.unwatch(d);
        }
        for d in dirs.difference(&watched_dirs) {
            watcher
                .watch(d, RecursiveMode::NonRecursive)
                .map_err(|e| WatchError(format!("cannot watch {}: {e}", d.display())))?;
        }
        watched_dirs = dirs;
        interesting = names;
        if on_pass(&event).is_break() {
            return Ok(());
        }
        // Wait for a relevant change, then for quiet.
        let idle_since = Instant::now();
        loop {
            let timeout = match opts.max_idle {
                Some(m) => match m.checked_sub(idle_since.elapsed()) {
                    Some(t) => t,
                    None => return Ok(()),
                },
                None => Duration::from_secs(3600),
            };
            match rx.recv_timeout(timeout) {
                Ok(Ok(ev)) => {
                    if relevant(&ev, &interesting, &mut changed) {
                        break;
                    }
                }
                Ok(Err(_)) => {}
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if opts.max_idle.is_some() {
                        return Ok(());
                    }
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Err(WatchError("the file watcher stopped".into()));
                }
            }
        }
        let mut quiet_deadline = Instant::now() + opts.debounce;
        loop {
            let left = quiet_deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            match rx.recv_timeout(left) {
                Ok(Ok(ev)) => {
                    if relevant(&ev, &interesting, &mut changed) {
                        quiet_deadline = Instant::now() + opts.debounce;
                    }
                }
                Ok(Err(_)) => {}
                Err(_) => break,
            }
        }
    }
}

/// Absolute parent directories and absolute file paths to watch.
fn watch_set(files: &[PathBuf]) -> (BTreeSet<PathBuf>, BTreeSet<PathBuf>) {
    let mut dirs = BTreeSet::new();
    let mut names = BTreeSet::new();
    for f in files {
        let abs = absolute(f);
        // A directory input: watch the directory itself, and count any file in it.
        if abs.is_dir() {
            let dir = abs.canonicalize().unwrap_or_else(|_| abs.clone());
            names.insert(dir.clone());
            dirs.insert(dir);
        }
        if let Some(dir) = abs.parent() {
            let dir = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
            if let Some(name) = abs.file_name() {
                names.insert(dir.join(name));
            }
            if dir.is_dir() {
                dirs.insert(dir);
            }
        }
    }
    (dirs, names)
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

fn relevant(
    ev: &notify::Event,
    interesting: &BTreeSet<PathBuf>,
    changed: &mut Vec<PathBuf>,
) -> bool {
    if matches!(ev.kind, EventKind::Access(_)) {
        return false;
    }
    let mut hit = false;
    for p in &ev.paths {
        let p = match (
            p.parent().and_then(|d| d.canonicalize().ok()),
            p.file_name(),
        ) {
            (Some(d), Some(n)) => d.join(n),
            _ => p.clone(),
        };
        if interesting.contains(&p) || p.parent().is_some_and(|d| interesting.contains(d)) {
            hit = true;
            if !changed.contains(&p) {
                changed.push(p);
            }
        }
    }
    hit
}
