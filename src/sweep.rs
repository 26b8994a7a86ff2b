//! `relievo sweep`: argument parsing, the progress bar and the `prepare` steps; the sweep
//! engine is `relievo-sweep`.

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use relievo_node::Registry;
use relievo_nodes_strokebench::bench::{BenchConfig, Quiet, build_sets};
use relievo_nodes_strokebench::sets::{DEFAULT_SEED, SetKind};
use relievo_store::Store;
use relievo_sweep::{
    Manifest, Prepare, Row, RunSpec, Sweep, SweepOptions, SweepProgress, expand, load_sweep,
    read_manifest, run_sweep, save_manifest, shard, write_results,
};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Arguments of `sweep`.
#[derive(Args, Debug, Clone)]
pub struct SweepArgs {
    /// The sweep file (RON): graphs, inputs, parameter axes and what to collect.
    pub sweep: PathBuf,
    /// Out folder: manifest.json, results.csv/.json, rows/, runs/ (run records) and points/
    /// (each run's outputs). Default: out/sweeps/<sweep file name>.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Cache directory (default: `.relievo/cache/` beside the sweep's first graph, the cache
    /// `relievo run` uses for it; env `RELIEVO_CACHE`).
    #[arg(long, env = "RELIEVO_CACHE", value_name = "DIR")]
    pub cache: Option<PathBuf>,
    /// Worker threads of each run (0 = one per core).
    #[arg(long, short = 'j', default_value_t = 0)]
    pub jobs: usize,
    /// Run only slice I of N (0-based, contiguous, deterministic), e.g. `--shard 2/8`; the
    /// manifest must be the one already in the out folder, if any.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Print the runs (graph, input, parameters) and write nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Run nothing: merge the rows every shard saved into results.csv / results.json.
    #[arg(long, conflicts_with_all = ["dry_run", "shard"])]
    pub collect: bool,
    /// Only the progress bar and the summary (no line per run).
    #[arg(long, short)]
    pub quiet: bool,
    /// Write OUT/slurm/array.sbatch, a Slurm job array whose task i runs `--shard i/N` with
    /// the cache on the shared file system (run nothing here); `--collect` merges afterwards.
    #[arg(long, conflicts_with_all = ["dry_run", "shard", "collect"])]
    pub slurm: bool,
    /// With --slurm: submit the array with `sbatch` and print its job id.
    #[arg(long, requires = "slurm")]
    pub submit: bool,
    /// With --slurm: the partition (`#SBATCH --partition`).
    #[arg(long, requires = "slurm", value_name = "P")]
    pub partition: Option<String>,
    /// With --slurm: at most K array tasks at once (`--array=0-(N-1)%K`).
    #[arg(long, requires = "slurm", value_name = "K")]
    pub max_parallel: Option<usize>,
    /// With --slurm: array tasks N (default: one per run, at most 1000).
    #[arg(long, requires = "slurm", value_name = "N")]
    pub tasks: Option<usize>,
}

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("`{s}`: expected I/N with 0 <= I < N, e.g. 0/4");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// The default out folder of a sweep file.
#[must_use]
pub fn default_out(sweep: &Path) -> PathBuf {
    let stem = sweep
        .file_stem()
        .map_or_else(|| "sweep".to_string(), |s| s.to_string_lossy().into_owned());
    PathBuf::from("out").join("sweeps").join(stem)
}

/// Makes what the sweep's `prepare` names (the stroke benchmark's sets).
fn prepare(p: &Prepare) -> Result<(), String> {
    match p {
        Prepare::StrokeBench {
            dir,
            count,
            size,
            seed,
            sets,
        } => {
            let sets = if sets.is_empty() {
                SetKind::ALL.to_vec()
            } else {
                sets.iter()
                    .map(|s| SetKind::parse(s))
                    .collect::<Result<Vec<_>, _>>()?
            };
            let cfg = BenchConfig {
                out: dir.clone(),
                sets_dir: dir.clone(),
                sets,
                count: Some(*count),
                size: *size,
                seed: seed.unwrap_or(DEFAULT_SEED),
                graphs: Vec::new(),
                sheet_rows: 0,
            };
            let n = build_sets(&cfg, &Quiet)?;
            if n > 0 {
                eprintln!(
                    "prepare: built {n} stroke benchmark samples in {}",
                    dir.display()
                );
            }
            Ok(())
        }
    }
}

/// An indicatif bar with an ETA, and a line per run.
struct Bar {
    bar: ProgressBar,
    quiet: bool,
    totals: Mutex<(usize, usize, f64, usize)>,
}

impl SweepProgress for Bar {
    fn start(&self, total: usize) {
        self.bar.set_length(total as u64);
    }
    fn run_started(&self, run: &RunSpec) {
        self.bar.set_message(run.id.clone());
    }
    fn run_done(&self, row: &Row) {
        if let Ok(mut t) = self.totals.lock() {
            t.0 += row.computed;
            t.1 += row.cached;
            t.2 += row.node_ms;
            t.3 += usize::from(row.status != "ok");
        }
        if !self.quiet || row.status != "ok" {
            let mut line = format!(
                "  {:<6} {:<44} {:>3} computed {:>3} cached {:>10.1} ms",
                row.status, row.run, row.computed, row.cached, row.wall_ms
            );
            if let Some(e) = &row.error {
                line.push_str(&format!("  {}", crate::render::clip(e, 2000)));
            }
            self.bar.println(line);
        }
        self.bar.inc(1);
    }
    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

fn print_manifest(m: &Manifest) {
    for r in &m.runs {
        let params: Vec<String> = r.params.iter().map(|(k, v)| format!("{k}={v}")).collect();
        println!("{:<44} {}", r.id, params.join(" "));
    }
    let graphs = m
        .runs
        .iter()
        .map(|r| &r.graph)
        .collect::<std::collections::BTreeSet<_>>()
        .len();
    let inputs = m
        .runs
        .iter()
        .map(|r| &r.input)
        .collect::<std::collections::BTreeSet<_>>()
        .len();
    println!("{} runs ({graphs} graphs, {inputs} inputs)", m.runs.len());
}

fn graph_errors(errors: &[relievo_graph::GraphError]) -> i32 {
    let mut err = std::io::stderr().lock();
    for e in errors {
        let _ =
            std::io::Write::write_fmt(&mut err, format_args!("{}", crate::render::graph_error(e)));
    }
    eprintln!(
        "{} error{}",
        errors.len(),
        if errors.len() == 1 { "" } else { "s" }
    );
    2
}

fn results_summary(out: &Path, manifest: &Manifest) -> i32 {
    match write_results(out, manifest) {
        Ok(r) => {
            let failed = r.rows.iter().filter(|r| r.status != "ok").count();
            eprintln!(
                "results: {} ({} of {} runs{}{})",
                out.join("results.csv").display(),
                r.rows.len(),
                manifest.runs.len(),
                if r.missing.is_empty() {
                    String::new()
                } else {
                    format!(", {} not run yet", r.missing.len())
                },
                if failed > 0 {
                    format!(", {failed} failed")
                } else {
                    String::new()
                }
            );
            i32::from(failed > 0)
        }
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}

/// Loads the sweep and expands it (after its `prepare` step).
///
/// # Errors
/// The exit code, after printing what is wrong.
pub fn manifest_of(
    sweep_file: &Path,
    out: &Path,
    registry: &Registry,
) -> Result<(Sweep, Manifest), i32> {
    let sweep = load_sweep(sweep_file).map_err(|e| graph_errors(&e))?;
    if let Some(p) = &sweep.prepare {
        prepare(p).map_err(|e| {
            eprintln!("error: prepare: {e}");
            2
        })?;
    }
    let inputs = sweep.inputs().map_err(|e| graph_errors(&e))?;
    let manifest = expand(&sweep, &inputs, registry, out).map_err(|e| graph_errors(&e))?;
    Ok((sweep, manifest))
}

/// Runs `sweep`; returns the exit code (0 ok, 1 a run failed, 2 bad input).
pub fn cmd_sweep(a: &SweepArgs, registry: &Registry) -> i32 {
    let out = a.out.clone().unwrap_or_else(|| default_out(&a.sweep));
    if a.collect {
        return match read_manifest(&out) {
            Ok(m) => results_summary(&out, &m),
            Err(e) => {
                eprintln!("error: --collect: {e}");
                2
            }
        };
    }
    let (sweep, manifest) = match manifest_of(&a.sweep, &out, registry) {
        Ok(x) => x,
        Err(c) => return c,
    };
    if a.dry_run {
        print_manifest(&manifest);
        return 0;
    }
    if a.slurm {
        return match save_manifest(&out, &manifest, false)
            .and_then(|_| slurm(a, &sweep, &manifest, &out))
        {
            Ok(()) => 0,
            Err(e) => {
                eprintln!("error: {e}");
                2
            }
        };
    }
    match save_manifest(&out, &manifest, a.shard.is_some()) {
        Ok(true) => eprintln!(
            "manifest: {} ({} runs)",
            out.join("manifest.json").display(),
            manifest.runs.len()
        ),
        Ok(false) => {}
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    }
    let cache = a
        .cache
        .clone()
        .unwrap_or_else(|| crate::cli::default_cache(&sweep.graphs[0].file));
    let store = match Store::open(&cache) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: cannot open the cache at {}: {e}", cache.display());
            return 2;
        }
    };
    let runs = match a.shard {
        Some((i, n)) => shard(&manifest.runs, i, n),
        None => &manifest.runs[..],
    };
    let bar = ProgressBar::with_draw_target(Some(runs.len() as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "sweep [{bar:30}] {pos}/{len} {elapsed_precise} ETA {eta_precise} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let progress = Bar {
        bar,
        quiet: a.quiet,
        totals: Mutex::new((0, 0, 0.0, 0)),
    };
    let opts = SweepOptions {
        out: out.clone(),
        jobs: crate::cli::jobs(a.jobs),
        tool_version: crate::VERSION.to_string(),
        git_commit: crate::git_commit(),
    };
    let report = match run_sweep(&sweep, runs, registry, &store, &opts, &progress) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    };
    let (computed, cached, node_ms, failed) =
        progress.totals.lock().map(|t| *t).unwrap_or_default();
    let overhead = if node_ms > 0.0 {
        format!(
            ", overhead {:.1} % over the node times",
            100.0 * (report.wall_ms - node_ms) / node_ms
        )
    } else {
        String::new()
    };
    eprintln!(
        "sweep: {} runs{}, {computed} nodes computed, {cached} cached, in {:.3} s (node time {:.3} s{overhead})",
        runs.len(),
        if failed > 0 {
            format!(" ({failed} failed)")
        } else {
            String::new()
        },
        report.wall_ms / 1e3,
        node_ms / 1e3
    );
    let code = results_summary(&out, &manifest);
    if failed > 0 { 1 } else { code }
}

/// Arguments of `report`.
#[derive(Args, Debug, Clone)]
pub struct ReportArgs {
    /// A sweep's out folder (with manifest.json and rows/).
    pub dir: PathBuf,
}

/// Writes the report of the sweep in `a.dir`; returns the exit code.
pub fn cmd_report(a: &ReportArgs) -> i32 {
    match relievo_sweep::write_report(&a.dir) {
        Ok(f) => {
            eprintln!("report: {} ({} plots)", f.index.display(), f.plots.len());
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}

/// Single-quoted for a POSIX shell.
fn sh(p: &Path) -> String {
    format!("'{}'", p.to_string_lossy().replace('\'', "'\\''"))
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// Writes `out/slurm/array.sbatch` (and submits it with `--submit`).
fn slurm(a: &SweepArgs, sweep: &Sweep, manifest: &Manifest, out: &Path) -> Result<(), String> {
    let n = manifest.runs.len();
    if n == 0 {
        return Err("the sweep has no runs".into());
    }
    let tasks = a.tasks.unwrap_or(n).clamp(1, n.min(1000));
    let dir = out.join("slurm");
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let exe =
        std::env::current_exe().map_err(|e| format!("cannot find the relievo binary: {e}"))?;
    let cache = a
        .cache
        .clone()
        .unwrap_or_else(|| crate::cli::default_cache(&sweep.graphs[0].file));
    let cwd = std::env::current_dir().map_err(|e| e.to_string())?;
    let name = a
        .sweep
        .file_stem()
        .map_or_else(|| "sweep".into(), |s| s.to_string_lossy().into_owned())
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect::<String>();
    let array = match a.max_parallel {
        Some(k) => format!("0-{}%{}", tasks - 1, k.max(1)),
        None => format!("0-{}", tasks - 1),
    };
    let jobs = if a.jobs == 0 { 1 } else { a.jobs };
    let mut script = format!(
        "#!/bin/bash\n\
         # relievo sweep {sweep} as a Slurm job array: task i runs shard i of {tasks} over the\n\
         # shared cache; afterwards `relievo sweep {sweep} --out {out} --collect` merges the rows.\n\
         #SBATCH --job-name=relievo-{name}\n\
         #SBATCH --array={array}\n\
         #SBATCH --cpus-per-task={jobs}\n\
         #SBATCH --output={log}/task-%a.out\n",
        sweep = a.sweep.display(),
        out = out.display(),
        log = absolute(&dir).display(),
    );
    if let Some(p) = &a.partition {
        script.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    script.push_str(&format!(
        "set -eu\ncd {cwd}\nexec {exe} sweep {sweep} --out {out} --cache {cache} --jobs {jobs} --shard \"$SLURM_ARRAY_TASK_ID/{tasks}\" --quiet\n",
        cwd = sh(&cwd),
        exe = sh(&exe),
        sweep = sh(&absolute(&a.sweep)),
        out = sh(&absolute(out)),
        cache = sh(&absolute(&cache)),
    ));
    let file = dir.join("array.sbatch");
    relievo_store::write_atomic(&file, script.as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", file.display()))?;
    eprintln!("slurm: {} ({tasks} tasks for {n} runs)", file.display());
    if a.submit {
        let o = std::process::Command::new("sbatch")
            .arg("--parsable")
            .arg(&file)
            .output()
            .map_err(|e| format!("cannot run sbatch: {e}"))?;
        if !o.status.success() {
            return Err(format!(
                "sbatch failed: {}",
                String::from_utf8_lossy(&o.stderr).trim()
            ));
        }
        let id = String::from_utf8_lossy(&o.stdout).trim().to_string();
        println!("{id}");
        eprintln!(
            "submitted job array {id}; when it is done: relievo sweep {} --out {} --collect",
            a.sweep.display(),
            out.display()
        );
    } else {
        eprintln!("submit with: sbatch {}", file.display());
    }
    Ok(())
}
