//! Command-line interface.

use crate::render;
use clap::{Args, Parser, Subcommand};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use relievo_exec::{ExecOptions, NodeReport, Reporter, RunReport, Status, execute};
use relievo_graph::{GraphError, GraphNode, Override, load};
use relievo_node::{NodeKind, Progress, ProgressSink, Registry};
use relievo_store::{Store, format_size, parse_size};
use relievo_watch::{Pass, WatchOptions, watch};
use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// relievo: brush painting → high relief, as a cached dataflow graph.
#[derive(Parser, Debug)]
#[command(name = "relievo", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Evaluate a graph and write its outputs (only stale nodes run).
    Run(RunArgs),
    /// Evaluate, then re-evaluate whenever the graph or a file it reads changes.
    Watch(WatchArgs),
    /// Parse and type-check a graph without running it.
    Check(GraphArgs),
    /// List node kinds, or show one with its ports and parameters.
    Nodes {
        /// A node kind, e.g. `image.load`.
        kind: Option<String>,
    },
    /// Stroke metrics of predicted stroke sets against the truth (one folder, or one
    /// sub-folder per sample): valid and detection rate, mean IoU, pixel accuracy, alpha MSE,
    /// F1 at IoU 0.5.
    Eval(EvalArgs),
    /// Make a synthetic training data set (thesis section 5.1, Algorithm 2): painted scenes
    /// with their true strokes, edge maps and height maps, one folder per sample.
    Synth(crate::synth::SynthArgs),
    /// Train the DStroke edge net (thesis section 5.2, pix2pix) on a `relievo synth` data set:
    /// progress bar with the losses, validation on held-out samples, checkpoints, resume.
    TrainEdges(crate::train_edges::TrainArgs),
    /// Fit `segment.merge`'s models (merge affinity, background) on paintings with known
    /// strokes and pick its threshold on held-out ones.
    TrainMerge(crate::train_merge::TrainMergeArgs),
    /// The stroke benchmark: builds paintings with exact per-stroke truth (calligraphy in
    /// distinct colours and in one ink, painted scenes with a distinct and a similar palette),
    /// runs graphs on them and prints valid / detection rate, mIoU and F1@0.5 per set and
    /// graph, with JSON, CSV and contact sheets in the out folder.
    BenchStrokes(crate::bench_strokes::BenchArgs),
    /// Run a sweep file (graphs × inputs × parameter axes) over the shared cache: a frozen
    /// manifest first, then every missing result, with results.csv / results.json.
    Sweep(crate::sweep::SweepArgs),
    /// Write a sweep's report: OUT/report/index.html (sortable table, SVG plots, an image
    /// grid per point, links to run records), a static page that opens from disk.
    Report(crate::sweep::ReportArgs),
    /// List run records, show one, or diff two (parameters, inputs, node versions, outputs).
    Runs(crate::runs::RunsArgs),
    /// Run a run record's graph again with its overrides (on a fresh cache) and check every
    /// output is byte-identical to the record's.
    Rerun(crate::runs::RerunArgs),
    /// A local web page to tweak the graph live: the graph with live node states, parameter
    /// controls that rewrite the graph file, the outputs, the relief in 3D and a cue editor
    /// (served on 127.0.0.1 with a random token in the printed URL).
    Studio(StudioArgs),
    /// Inspect or trim the cache.
    Cache {
        /// What to do with the cache.
        #[command(subcommand)]
        command: CacheCommand,
    },
}

/// The graph and parameter overrides.
#[derive(Args, Debug, Clone)]
pub struct GraphArgs {
    /// The graph file (RON).
    pub graph: PathBuf,
    /// Override a parameter: `node.param=value` (RON value; repeatable).
    #[arg(long = "set", value_name = "NODE.PARAM=VALUE")]
    pub set: Vec<Override>,
}

/// Arguments of `run`.
#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// Graph and overrides.
    #[command(flatten)]
    pub graph: GraphArgs,
    /// Cache directory (default: `.relievo/cache/` beside the graph; env `RELIEVO_CACHE`).
    #[arg(long, env = "RELIEVO_CACHE", value_name = "DIR")]
    pub cache: Option<PathBuf>,
    /// Worker threads (0 = one per core).
    #[arg(long, short = 'j', default_value_t = 0)]
    pub jobs: usize,
    /// Evaluate only these nodes and what they need (repeatable).
    #[arg(long = "target", value_name = "NODE")]
    pub targets: Vec<String>,
    /// Print only failures and the summary.
    #[arg(long, short)]
    pub quiet: bool,
    /// Do not write a run record.
    #[arg(long)]
    pub no_record: bool,
}

/// Arguments of `watch`.
#[derive(Args, Debug, Clone)]
pub struct WatchArgs {
    /// Graph, cache and job options.
    #[command(flatten)]
    pub run: RunArgs,
    /// Quiet time, in milliseconds, that ends a burst of file events.
    #[arg(long, default_value_t = 150)]
    pub debounce_ms: u64,
    /// Exit after this many passes (for scripts and tests).
    #[arg(long, hide = true)]
    pub max_passes: Option<usize>,
    /// Exit when nothing changed for this many seconds (for scripts and tests).
    #[arg(long, hide = true)]
    pub max_idle_s: Option<f64>,
}

/// Arguments of `studio`.
#[derive(Args, Debug, Clone)]
pub struct StudioArgs {
    /// Graph, cache and job options.
    #[command(flatten)]
    pub run: RunArgs,
    /// Port on 127.0.0.1 (0: any free port).
    #[arg(long, default_value_t = 8765)]
    pub port: u16,
    /// Open the page in the default browser.
    #[arg(long)]
    pub open: bool,
    /// Quiet time, in milliseconds, that ends a burst of file events.
    #[arg(long, default_value_t = 100)]
    pub debounce_ms: u64,
}

/// Arguments of `eval`.
#[derive(Args, Debug, Clone)]
pub struct EvalArgs {
    /// Predicted stroke-set folder (or a folder of sample folders).
    pub pred: PathBuf,
    /// True stroke-set folder (or a folder of sample folders with the same names).
    pub truth: PathBuf,
    /// Also write the per-sample metrics and their mean as JSON here.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write a contact sheet PNG (painting | truth | prediction, one row per sample).
    #[arg(long, value_name = "FILE")]
    pub contact_sheet: Option<PathBuf>,
    /// Rows in the contact sheet at most.
    #[arg(long, default_value_t = 16)]
    pub sheet_rows: usize,
    /// Which pixels make a stroke's region: `labels` (the label map's visible regions) or
    /// `amodal` (each stroke's opacity above 0.5, hidden parts included, as the stroke
    /// benchmark scores).
    #[arg(long, default_value = "labels", value_name = "MODE")]
    pub regions: relievo_nodes_metrics::Regions,
}

/// `cache` subcommands.
#[derive(Subcommand, Debug)]
pub enum CacheCommand {
    /// Sizes and counts.
    Stats(CacheArgs),
    /// Delete least-recently-used entries until the cache fits.
    Gc {
        /// Which cache.
        #[command(flatten)]
        cache: CacheArgs,
        /// Target size, e.g. `2GiB`, `500MB`.
        #[arg(long, value_name = "SIZE")]
        max_size: String,
    },
}

/// Which cache a `cache` command works on.
#[derive(Args, Debug, Clone)]
pub struct CacheArgs {
    /// Use the cache beside this graph file.
    pub graph: Option<PathBuf>,
    /// Cache directory (env `RELIEVO_CACHE`; default `.relievo/cache/` here or beside GRAPH).
    #[arg(long, env = "RELIEVO_CACHE", value_name = "DIR")]
    pub cache: Option<PathBuf>,
}

/// Runs the CLI; returns the process exit code (0 ok, 1 a node failed, 2 bad input).
#[must_use]
pub fn main_with(cli: Cli, registry: &Registry) -> i32 {
    match cli.command {
        Command::Run(a) => cmd_run(&a, registry),
        Command::Watch(a) => cmd_watch(&a, registry),
        Command::Check(a) => cmd_check(&a, registry),
        Command::Nodes { kind } => cmd_nodes(kind.as_deref(), registry),
        Command::Eval(a) => cmd_eval(&a),
        Command::Synth(a) => crate::synth::cmd_synth(&a),
        Command::TrainEdges(a) => crate::train_edges::cmd_train_edges(&a),
        Command::TrainMerge(a) => crate::train_merge::cmd_train_merge(&a),
        Command::BenchStrokes(a) => crate::bench_strokes::cmd_bench_strokes(&a, registry),
        Command::Sweep(a) => crate::sweep::cmd_sweep(&a, registry),
        Command::Report(a) => crate::sweep::cmd_report(&a),
        Command::Runs(a) => crate::runs::cmd_runs(&a),
        Command::Rerun(a) => crate::runs::cmd_rerun(&a, registry),
        Command::Studio(a) => cmd_studio(&a, registry),
        Command::Cache { command } => cmd_cache(command),
    }
}

fn graph_dir(graph: &Path) -> PathBuf {
    match graph.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

pub(crate) fn default_cache(graph: &Path) -> PathBuf {
    graph_dir(graph).join(".relievo").join("cache")
}

fn print_graph_errors(errors: &[GraphError]) {
    let mut err = std::io::stderr().lock();
    for e in errors {
        let _ = write!(err, "{}", render::graph_error(e));
    }
    let _ = writeln!(
        err,
        "{} error{} in the graph",
        errors.len(),
        if errors.len() == 1 { "" } else { "s" }
    );
}

fn open_store(dir: &Path) -> Result<Store, i32> {
    Store::open(dir).map_err(|e| {
        eprintln!("error: cannot open the cache at {}: {e}", dir.display());
        2
    })
}

fn exec_options(a: &RunArgs, graph: &relievo_graph::Graph) -> Result<ExecOptions, i32> {
    let mut targets = Vec::new();
    for t in &a.targets {
        match graph.index_of(t) {
            Some(i) => targets.push(i),
            None => {
                let ids: Vec<&str> = graph.nodes.iter().map(|n| n.id.as_str()).collect();
                let hint = relievo_node::did_you_mean(t, &ids)
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default();
                eprintln!("error: --target `{t}`: no such node{hint}");
                return Err(2);
            }
        }
    }
    Ok(ExecOptions {
        jobs: jobs(a.jobs),
        runs_dir: (!a.no_record).then(|| graph_dir(&a.graph.graph).join(".relievo").join("runs")),
        targets,
        tool_version: crate::VERSION.to_string(),
        git_commit: crate::git_commit(),
        overrides: a.graph.set.iter().map(ToString::to_string).collect(),
    })
}

/// `--jobs`, capped at the cores of this machine (with a warning).
pub(crate) fn jobs(requested: usize) -> usize {
    let (n, capped) = relievo_exec::effective_jobs(requested);
    if capped {
        eprintln!(
            "warning: --jobs {requested} is more than the {n} cores available here; using {n}"
        );
    }
    n
}

fn cmd_run(a: &RunArgs, registry: &Registry) -> i32 {
    let graph = match load(&a.graph.graph, registry, &a.graph.set) {
        Ok(g) => g,
        Err(errors) => {
            print_graph_errors(&errors);
            return 2;
        }
    };
    let store = match open_store(
        &a.cache
            .clone()
            .unwrap_or_else(|| default_cache(&a.graph.graph)),
    ) {
        Ok(s) => s,
        Err(c) => return c,
    };
    let opts = match exec_options(a, &graph) {
        Ok(o) => o,
        Err(c) => return c,
    };
    let reporter = CliReporter::new(a.quiet, &a.graph.graph);
    let report = execute(&graph, &store, &opts, &reporter);
    reporter.summary("run", &report);
    if report.ok() { 0 } else { 1 }
}

fn cmd_studio(a: &StudioArgs, registry: &Registry) -> i32 {
    let (store, exec) = match watch_setup(&a.run, registry) {
        Ok(s) => s,
        Err(c) => return c,
    };
    let opts = relievo_studio::StudioOptions {
        watch: WatchOptions {
            graph: a.run.graph.graph.clone(),
            overrides: a.run.graph.set.clone(),
            exec,
            debounce: Duration::from_millis(a.debounce_ms),
            max_idle: None,
        },
        port: a.port,
        open: a.open,
    };
    match relievo_studio::serve(&opts, registry, &store) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}

/// The cache and the execution options of a watching command (`watch`, `studio`).
fn watch_setup(r: &RunArgs, registry: &Registry) -> Result<(Store, ExecOptions), i32> {
    let store = open_store(
        &r.cache
            .clone()
            .unwrap_or_else(|| default_cache(&r.graph.graph)),
    )?;
    // Targets and the run-record directory do not depend on the graph's content.
    let probe = load(&r.graph.graph, registry, &r.graph.set);
    let exec = match &probe {
        Ok(g) => exec_options(r, g)?,
        Err(_) => ExecOptions {
            jobs: jobs(r.jobs),
            runs_dir: (!r.no_record)
                .then(|| graph_dir(&r.graph.graph).join(".relievo").join("runs")),
            tool_version: crate::VERSION.to_string(),
            git_commit: crate::git_commit(),
            overrides: r.graph.set.iter().map(ToString::to_string).collect(),
            ..ExecOptions::default()
        },
    };
    Ok((store, exec))
}

fn cmd_watch(a: &WatchArgs, registry: &Registry) -> i32 {
    let r = &a.run;
    let (store, exec) = match watch_setup(r, registry) {
        Ok(s) => s,
        Err(c) => return c,
    };
    let opts = WatchOptions {
        graph: r.graph.graph.clone(),
        overrides: r.graph.set.clone(),
        exec,
        debounce: Duration::from_millis(a.debounce_ms),
        max_idle: a.max_idle_s.map(Duration::from_secs_f64),
    };
    let reporter = CliReporter::new(r.quiet, &r.graph.graph);
    eprintln!("watching {} (Ctrl-C to stop)", r.graph.graph.display());
    let mut passes = 0usize;
    let result = watch(&opts, registry, &store, &reporter, &mut |p| {
        passes += 1;
        match p {
            Pass::Ran {
                pass,
                changed,
                report,
            } => {
                if !changed.is_empty() {
                    eprintln!("changed: {}", list_paths(changed));
                }
                reporter.summary(&format!("pass {pass}"), report);
            }
            Pass::Invalid {
                pass,
                changed,
                errors,
            } => {
                if !changed.is_empty() {
                    eprintln!("changed: {}", list_paths(changed));
                }
                print_graph_errors(errors);
                eprintln!(
                    "pass {pass}: the graph is invalid; keeping the last good outputs, still watching"
                );
            }
        }
        let _ = std::io::stderr().flush();
        if a.max_passes.is_some_and(|m| passes >= m) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}

fn list_paths(p: &[PathBuf]) -> String {
    p.iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

fn cmd_check(a: &GraphArgs, registry: &Registry) -> i32 {
    match load(&a.graph, registry, &a.set) {
        Ok(g) => {
            let edges: usize = g.nodes.iter().map(|n| n.inputs.len()).sum();
            println!(
                "{}: ok ({} nodes, {} edges)",
                a.graph.display(),
                g.nodes.len(),
                edges
            );
            for (i, path) in g.reads() {
                if !path.exists() {
                    println!(
                        "warning: node `{}` reads {}, which does not exist",
                        g.nodes[i].id,
                        path.display()
                    );
                }
            }
            0
        }
        Err(errors) => {
            print_graph_errors(&errors);
            2
        }
    }
}

fn describe_kind(k: &NodeKind, out: &mut String) {
    use std::fmt::Write as _;
    let _ = writeln!(out, "{} (version {})", k.kind, k.version);
    for line in k.doc.lines() {
        let _ = writeln!(out, "  {line}");
    }
    let _ = writeln!(out, "\n  inputs:");
    if k.inputs.is_empty() {
        let _ = writeln!(out, "    (none)");
    }
    for p in &k.inputs {
        let opt = if p.optional { ", optional" } else { "" };
        let _ = writeln!(out, "    {:<14} {}{opt}  {}", p.name, p.ty.name, p.doc);
    }
    let _ = writeln!(out, "  outputs:");
    if k.outputs.is_empty() {
        let _ = writeln!(out, "    (none)");
    }
    for p in &k.outputs {
        let _ = writeln!(out, "    {:<14} {}  {}", p.name, p.ty.name, p.doc);
    }
    let _ = writeln!(out, "  params:");
    if !k.params_doc.is_empty() && !k.params_doc.starts_with("Parameters of `") {
        for line in k.params_doc.lines() {
            let _ = writeln!(out, "    {line}");
        }
    } else if let Some(rest) = k.params_doc.split_once(". ").map(|(_, r)| r) {
        for line in rest.lines() {
            let _ = writeln!(out, "    {line}");
        }
    }
    if k.params.is_empty() {
        let _ = writeln!(out, "    (none)");
    }
    for p in &k.params {
        let allowed = if p.constraint.is_empty() {
            String::new()
        } else {
            format!("  (allowed: {})", p.constraint)
        };
        let _ = writeln!(out, "    {:<14} {} = {}{allowed}", p.name, p.ty, p.default);
        for line in p.doc.lines() {
            let _ = writeln!(out, "        {line}");
        }
    }
}

fn cmd_nodes(kind: Option<&str>, registry: &Registry) -> i32 {
    let mut out = String::new();
    match kind {
        Some(name) => match registry.get(name) {
            Some(k) => describe_kind(k, &mut out),
            None => {
                let hint = relievo_node::did_you_mean(name, &registry.names())
                    .map(|s| format!(" (did you mean `{s}`?)"))
                    .unwrap_or_default();
                eprintln!(
                    "error: unknown node kind `{}`{hint}",
                    render::clip(name, 200)
                );
                return 2;
            }
        },
        None => {
            for k in registry.kinds() {
                describe_kind(k, &mut out);
                out.push('\n');
            }
        }
    }
    print!("{out}");
    0
}

fn cmd_eval(a: &EvalArgs) -> i32 {
    use crate::eval;
    let run = || -> Result<(), String> {
        let pairs = eval::pairs(&a.pred, &a.truth)?;
        let (rows, sets) = eval::run(&pairs, a.regions)?;
        if rows.len() == 1 {
            print!("{}", rows[0].metrics);
        } else {
            print!("{}", eval::table(&rows));
        }
        if let Some(path) = &a.json {
            let doc = serde_json::json!({ "samples": rows, "mean": eval::mean(&rows) });
            let bytes = serde_json::to_vec_pretty(&doc).map_err(|e| e.to_string())?;
            relievo_store::write_atomic(path, &bytes)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        if let Some(path) = &a.contact_sheet {
            let png = eval::contact_sheet(&sets, 160, a.sheet_rows)?;
            relievo_store::write_atomic(path, &png)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        Ok(())
    };
    match run() {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}

fn cache_dir(a: &CacheArgs) -> PathBuf {
    match (&a.cache, &a.graph) {
        (Some(c), _) => c.clone(),
        (None, Some(g)) => default_cache(g),
        (None, None) => PathBuf::from(".relievo").join("cache"),
    }
}

fn cmd_cache(c: CacheCommand) -> i32 {
    match c {
        CacheCommand::Stats(a) => {
            let dir = cache_dir(&a);
            if !dir.exists() {
                println!("no cache at {}", dir.display());
                return 0;
            }
            let store = match open_store(&dir) {
                Ok(s) => s,
                Err(c) => return c,
            };
            match store.stats() {
                Ok(s) => {
                    println!("cache at {}", dir.display());
                    println!("{s}");
                    0
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    2
                }
            }
        }
        CacheCommand::Gc { cache, max_size } => {
            let max = match parse_size(&max_size) {
                Ok(m) => m,
                Err(e) => {
                    eprintln!("error: --max-size: {e}");
                    return 2;
                }
            };
            let dir = cache_dir(&cache);
            let store = match open_store(&dir) {
                Ok(s) => s,
                Err(c) => return c,
            };
            match store.gc(max) {
                Ok(r) => {
                    println!("cache at {} (limit {})", dir.display(), format_size(max));
                    println!("{r}");
                    0
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    2
                }
            }
        }
    }
}

/// Prints one line per node and draws progress bars for long nodes.
struct CliReporter {
    multi: MultiProgress,
    quiet: bool,
    /// The graph file, to say where a failed node is written.
    graph: String,
}

impl CliReporter {
    fn new(quiet: bool, graph: &Path) -> Self {
        let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
        CliReporter {
            multi,
            quiet,
            graph: graph.display().to_string(),
        }
    }

    fn line(&self, s: &str) {
        if self.multi.is_hidden() {
            eprintln!("{s}");
        } else {
            let _ = self.multi.println(s);
        }
    }

    fn summary(&self, what: &str, r: &RunReport) {
        let computed = r.computed().len();
        let cached = r.cached().len();
        let failed = r.failed().len();
        let skipped = r
            .nodes
            .iter()
            .filter(|n| matches!(n.status, Status::Skipped(_)))
            .count();
        let mut s = format!(
            "{what}: {computed} computed, {cached} cached, {failed} failed{} in {:.3} s",
            if skipped > 0 {
                format!(", {skipped} skipped")
            } else {
                String::new()
            },
            r.wall.as_secs_f64()
        );
        if r.corrupt_discarded > 0 {
            s.push_str(&format!(
                " ({} corrupt cache entries discarded and recomputed)",
                r.corrupt_discarded
            ));
        }
        self.line(&s);
        if let Some(e) = &r.record_error {
            self.line(&format!("warning: {e}"));
        }
    }
}

impl Reporter for CliReporter {
    fn finished(&self, node: &GraphNode, r: &NodeReport) {
        let ms = r.wall.as_secs_f64() * 1e3;
        let line = match &r.status {
            Status::Computed => format!(
                "  computed  {:<20} {:<18} {ms:>9.1} ms",
                node.id, node.kind.kind
            ),
            Status::Cached if r.restored > 0 => format!(
                "  cached    {:<20} {:<18} {ms:>9.1} ms  (wrote {} output{} again from the cache)",
                node.id,
                node.kind.kind,
                r.restored,
                if r.restored == 1 { "" } else { "s" }
            ),
            Status::Cached => format!(
                "  cached    {:<20} {:<18} {ms:>9.1} ms",
                node.id, node.kind.kind
            ),
            Status::Failed(e) => format!(
                "  FAILED    {:<20} {:<18} {} ({}:{})",
                node.id,
                node.kind.kind,
                render::clip(e, 2000),
                self.graph,
                node.line
            ),
            Status::Skipped(up) => format!(
                "  skipped   {:<20} {:<18} (upstream `{up}` failed)",
                node.id, node.kind.kind
            ),
            Status::NotRequested => return,
        };
        if !self.quiet || matches!(r.status, Status::Failed(_)) {
            self.line(&line);
        }
    }

    fn progress(&self, node: &GraphNode, label: &str, total: u64) -> Progress {
        let pb = self.multi.add(ProgressBar::new(total));
        pb.set_style(
            ProgressStyle::with_template("  {prefix:<20} {msg:<14} [{bar:30}] {pos}/{len} {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        pb.set_prefix(node.id.clone());
        pb.set_message(label.to_string());
        struct Bar(ProgressBar);
        impl ProgressSink for Bar {
            fn set(&self, pos: u64) {
                self.0.set_position(pos);
            }
            fn finish(&self) {
                self.0.finish_and_clear();
            }
        }
        Progress::new(Box::new(Bar(pb)))
    }
}
