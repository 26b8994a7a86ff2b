//! `relievo bench-strokes`: the stroke benchmark (argument parsing and the engine runner; the
//! sets, scoring, tables and sheets are in `relievo-nodes-strokebench`).

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use relievo_exec::{ExecOptions, SilentReporter, Status, execute};
use relievo_graph::{Override, load};
use relievo_node::Registry;
use relievo_nodes_strokebench::bench::{BenchConfig, Progress, Runner, markdown_table, run_bench};
use relievo_nodes_strokebench::sets::{DEFAULT_SEED, SetKind};
use relievo_store::Store;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Arguments of `bench-strokes`.
#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// A graph to score (repeatable; column order). Its `painting` node's `path` and its
    /// `save_strokes` node's `dir` are overridden per sample. Default: graphs/lstroke.ron,
    /// graphs/dstroke.ron and graphs/baseline.ron.
    #[arg(long = "graph", value_name = "FILE")]
    pub graphs: Vec<PathBuf>,
    /// Samples per set (default 8; --full: 40 per calligraphy set, 30 per painted set).
    #[arg(long, value_name = "N", conflicts_with = "full")]
    pub count: Option<usize>,
    /// The full benchmark: 40 / 40 / 30 / 30 samples.
    #[arg(long)]
    pub full: bool,
    /// Painting side in pixels (256 or 512: the same scenes, re-rendered).
    #[arg(long, default_value_t = 256, value_parser = parse_size)]
    pub size: usize,
    /// Only these sets (repeatable): calligraphy_distinct, calligraphy_one_ink,
    /// painted_distinct, painted_similar. Default: all four.
    #[arg(long = "set", value_name = "SET", value_parser = SetKind::parse)]
    pub sets: Vec<SetKind>,
    /// The benchmark's seed (every sample is a function of it, the set and the index).
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Out folder: sets, predictions, results_<size>.{md,json,csv}, sheets/.
    #[arg(long, default_value = "out/bench-strokes", value_name = "DIR")]
    pub out: PathBuf,
    /// Where the sets are cached (default: OUT/sets).
    #[arg(long, value_name = "DIR")]
    pub sets_dir: Option<PathBuf>,
    /// Cache directory of the graphs' runs (default: `.relievo/cache/` beside each graph;
    /// env `RELIEVO_CACHE`).
    #[arg(long, env = "RELIEVO_CACHE", value_name = "DIR")]
    pub cache: Option<PathBuf>,
    /// Worker threads (0 = one per core).
    #[arg(long, short = 'j', default_value_t = 0)]
    pub jobs: usize,
    /// Rows per contact sheet at most.
    #[arg(long, default_value_t = 8)]
    pub sheet_rows: usize,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

fn parse_size(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n @ (256 | 512)) => Ok(n),
        Ok(n) if (32..=4096).contains(&n) => Ok(n),
        _ => Err(format!(
            "`{s}`: a size in pixels, 32 to 4096 (256 or 512 for the tables)"
        )),
    }
}

/// Runs graphs in-process with the engine and the shared cache.
struct EngineRunner<'a> {
    registry: &'a Registry,
    cache: Option<PathBuf>,
    jobs: usize,
    stores: Mutex<Vec<(PathBuf, Store)>>,
}

fn ron_string(p: &Path) -> String {
    format!("{:?}", p.to_string_lossy())
}

impl Runner for EngineRunner<'_> {
    fn run(&self, graph: &Path, painting: &Path, strokes: &Path) -> Result<(), String> {
        let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        let overrides = [
            Override {
                node: "painting".into(),
                param: "path".into(),
                value: ron_string(&abs(painting)),
            },
            Override {
                node: "save_strokes".into(),
                param: "dir".into(),
                value: ron_string(&abs(strokes)),
            },
        ];
        let g = load(graph, self.registry, &overrides).map_err(|errs| {
            errs.iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("; ")
        })?;
        let target = g
            .index_of("save_strokes")
            .ok_or_else(|| format!("{}: no `save_strokes` node", graph.display()))?;
        let dir = self
            .cache
            .clone()
            .unwrap_or_else(|| crate::cli::default_cache(graph));
        let opts = ExecOptions {
            jobs: self.jobs,
            runs_dir: None,
            targets: vec![target],
            tool_version: crate::VERSION.to_string(),
            git_commit: crate::git_commit(),
            overrides: overrides.iter().map(ToString::to_string).collect(),
        };
        let mut stores = self
            .stores
            .lock()
            .map_err(|_| "cache lock poisoned".to_string())?;
        if !stores.iter().any(|(d, _)| *d == dir) {
            let s = Store::open(&dir)
                .map_err(|e| format!("cannot open the cache at {}: {e}", dir.display()))?;
            stores.push((dir.clone(), s));
        }
        let store = &stores
            .iter()
            .find(|(d, _)| *d == dir)
            .expect("just added")
            .1;
        let report = execute(&g, store, &opts, &SilentReporter);
        if report.ok() {
            return Ok(());
        }
        let why: Vec<String> = report
            .nodes
            .iter()
            .filter_map(|n| match &n.status {
                Status::Failed(e) => Some(format!("node `{}`: {e}", n.id)),
                _ => None,
            })
            .collect();
        Err(why.join("; "))
    }
}

/// An indicatif bar per phase.
struct Bar {
    bar: Mutex<Option<ProgressBar>>,
    quiet: bool,
}

impl Progress for Bar {
    fn start(&self, phase: &str, total: u64) {
        let pb = if self.quiet {
            ProgressBar::hidden()
        } else {
            ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr())
        };
        pb.set_style(
            ProgressStyle::with_template("{prefix:<16} [{bar:30}] {pos}/{len} {eta:>4} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        pb.set_prefix(phase.to_string());
        if let Ok(mut b) = self.bar.lock() {
            *b = Some(pb);
        }
    }
    fn step(&self, what: &str) {
        if let Ok(b) = self.bar.lock()
            && let Some(pb) = b.as_ref()
        {
            pb.set_message(what.to_string());
            pb.inc(1);
        }
    }
    fn finish(&self) {
        if let Ok(mut b) = self.bar.lock()
            && let Some(pb) = b.take()
        {
            pb.finish_and_clear();
        }
    }
}

/// Runs `bench-strokes`; returns the exit code (0 ok, 1 a graph failed somewhere, 2 bad
/// input).
pub fn cmd_bench_strokes(a: &BenchArgs, registry: &Registry) -> i32 {
    let graphs = if a.graphs.is_empty() {
        ["lstroke", "dstroke", "baseline"]
            .iter()
            .map(|g| PathBuf::from("graphs").join(format!("{g}.ron")))
            .collect()
    } else {
        a.graphs.clone()
    };
    if let Some(g) = graphs.iter().find(|g| !g.is_file()) {
        eprintln!("error: graph {} does not exist", g.display());
        return 2;
    }
    let cfg = BenchConfig {
        out: a.out.clone(),
        sets_dir: a.sets_dir.clone().unwrap_or_else(|| a.out.join("sets")),
        sets: if a.sets.is_empty() {
            SetKind::ALL.to_vec()
        } else {
            a.sets.clone()
        },
        count: if a.full {
            None
        } else {
            Some(a.count.unwrap_or(8))
        },
        size: a.size,
        seed: a.seed,
        graphs,
        sheet_rows: a.sheet_rows,
    };
    let runner = EngineRunner {
        registry,
        cache: a.cache.clone(),
        jobs: a.jobs,
        stores: Mutex::new(Vec::new()),
    };
    let bar = Bar {
        bar: Mutex::new(None),
        quiet: a.quiet,
    };
    match run_bench(&cfg, &runner, &bar) {
        Ok(report) => {
            print!("{}", markdown_table(&report));
            for s in report.samples.iter().filter(|s| s.error.is_some()) {
                eprintln!(
                    "warning: {} failed on {} sample {}: {}",
                    s.graph,
                    s.set.name(),
                    s.sample,
                    s.error.as_deref().unwrap_or("")
                );
            }
            eprintln!(
                "results: {} (results_{size}.md/.json/.csv, sheets/*_{size}.png)",
                cfg.out.display(),
                size = cfg.size
            );
            i32::from(report.samples.iter().any(|s| s.error.is_some()))
        }
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}
