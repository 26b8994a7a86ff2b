//! The benchmark run: build the sets (cached on disk), run each graph on every sample (through
//! a [`Runner`] the caller provides — the CLI runs the engine in-process with the shared
//! cache), score each prediction against the amodal truth, and write the tables, JSON, CSV and
//! contact sheets.
//!
//! # Layout of the out folder
//! | path | what |
//! |---|---|
//! | `sets/<set>_<size>/sample_NNNN/` | the samples ([`crate::sets`]) |
//! | `pred/<graph>/<set>_<size>/sample_NNNN/` | each graph's stroke set for each sample |
//! | `results_<size>.md` | the table: per set and graph, mean valid, detection, mIoU, F1@0.5 |
//! | `results_<size>.json` | the same, plus every sample's full metrics |
//! | `results_<size>.csv` | the table as CSV |
//! | `sheets/<set>_<size>.png` | contact sheet: painting, truth, then each graph's prediction |

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use relievo_nodes_image::io::{EncodeOptions, encode_png};
use relievo_nodes_metrics::{Regions, StrokeMetrics, evaluate_matched};
use relievo_nodes_strokeset::folder::load_folder;
use serde::Serialize;

use crate::sets::{PAINTING_FILE, SetKind, TRUTH_DIR, build_sample, sample_dir_name, set_dir};
use crate::sheet::{layout, prediction_panel, truth_panel};

/// Runs one graph on one painting: the graph's `painting` node reads `painting`, its
/// `save_strokes` node writes the stroke-set folder `strokes`.
pub trait Runner: Sync {
    /// Runs it.
    ///
    /// # Errors
    /// A message saying what failed.
    fn run(&self, graph: &Path, painting: &Path, strokes: &Path) -> Result<(), String>;
}

/// Progress of a long phase, for a progress bar.
pub trait Progress: Sync {
    /// A phase of `total` steps starts.
    fn start(&self, phase: &str, total: u64);
    /// One step is done; `what` names it.
    fn step(&self, what: &str);
    /// The phase is over.
    fn finish(&self);
}

/// No progress shown.
pub struct Quiet;
impl Progress for Quiet {
    fn start(&self, _: &str, _: u64) {}
    fn step(&self, _: &str) {}
    fn finish(&self) {}
}

/// What to run.
#[derive(Clone, Debug)]
pub struct BenchConfig {
    /// The out folder.
    pub out: PathBuf,
    /// Where the sets are cached (default `out/sets`).
    pub sets_dir: PathBuf,
    /// The sets, in table order.
    pub sets: Vec<SetKind>,
    /// Samples per set (`None`: each set's [`SetKind::full_count`]).
    pub count: Option<usize>,
    /// Painting side in pixels.
    pub size: usize,
    /// The benchmark's seed.
    pub seed: u64,
    /// The graphs, in column order.
    pub graphs: Vec<PathBuf>,
    /// Rows per contact sheet at most.
    pub sheet_rows: usize,
}

impl BenchConfig {
    /// Samples of `set`.
    #[must_use]
    pub fn count_of(&self, set: SetKind) -> usize {
        self.count.unwrap_or_else(|| set.full_count())
    }
}

/// The scores of one graph on one sample.
#[derive(Clone, Debug, Serialize)]
pub struct SampleScore {
    /// The set.
    pub set: SetKind,
    /// The graph's name.
    pub graph: String,
    /// Sample index.
    pub sample: usize,
    /// Its metrics (amodal regions); all zero when the graph failed.
    pub metrics: StrokeMetrics,
    /// Why the graph failed on it, if it did.
    pub error: Option<String>,
}

/// Means over the samples of one set for one graph.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// The set.
    pub set: SetKind,
    /// The graph's name.
    pub graph: String,
    /// Samples scored.
    pub samples: usize,
    /// Samples on which the graph failed (scored 0).
    pub failed: usize,
    /// Mean valid rate.
    pub valid: f64,
    /// Mean detection rate.
    pub detection: f64,
    /// Mean mIoU (Eq. 5.6).
    pub miou: f64,
    /// Mean F1 at IoU 0.5.
    pub f1: f64,
    /// Mean predicted strokes per sample.
    pub mean_pred: f64,
    /// Mean true strokes per sample.
    pub mean_true: f64,
}

/// A finished run.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Painting side.
    pub size: usize,
    /// Seed.
    pub seed: u64,
    /// Region mode of the scores (always amodal).
    pub regions: &'static str,
    /// Per set and graph, in table order.
    pub summary: Vec<Summary>,
    /// Every score.
    pub samples: Vec<SampleScore>,
}

/// The names of graphs: their file stems, made unique with `-2`, `-3`… when repeated.
#[must_use]
pub fn graph_names(graphs: &[PathBuf]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for g in graphs {
        let stem = g
            .file_stem()
            .map_or_else(|| "graph".to_string(), |s| s.to_string_lossy().into_owned());
        let mut name = stem.clone();
        let mut k = 2;
        while out.contains(&name) {
            name = format!("{stem}-{k}");
            k += 1;
        }
        out.push(name);
    }
    out
}

/// Builds every sample of the configured sets that is not cached yet, in parallel; returns
/// how many were written.
///
/// # Errors
/// The first sample that could not be written, named.
pub fn build_sets(cfg: &BenchConfig, progress: &dyn Progress) -> Result<usize, String> {
    let jobs: Vec<(SetKind, usize)> = cfg
        .sets
        .iter()
        .flat_map(|&s| (0..cfg.count_of(s)).map(move |i| (s, i)))
        .collect();
    progress.start("building sets", jobs.len() as u64);
    let written: Result<Vec<bool>, String> = jobs
        .par_iter()
        .map(|&(set, i)| {
            let r = build_sample(&cfg.sets_dir, set, i, cfg.size, cfg.seed)
                .map_err(|e| format!("{} sample {i}: {e}", set.name()));
            progress.step(&format!("{} {}", set.name(), sample_dir_name(i)));
            r
        })
        .collect();
    progress.finish();
    Ok(written?.into_iter().filter(|&w| w).count())
}

fn mean_of(scores: &[&SampleScore], f: fn(&StrokeMetrics) -> f64) -> f64 {
    if scores.is_empty() {
        0.0
    } else {
        scores.iter().map(|s| f(&s.metrics)).sum::<f64>() / scores.len() as f64
    }
}

fn zero_metrics() -> StrokeMetrics {
    StrokeMetrics {
        valid_rate: 0.0,
        detection_rate: 0.0,
        mean_iou: 0.0,
        pixel_accuracy: 0.0,
        alpha_mse: 0.0,
        f1_at_05: 0.0,
        precision_at_05: 0.0,
        recall_at_05: 0.0,
        n_pred: 0,
        n_true: 0,
    }
}

/// Builds the sets, runs every graph on every sample, scores and writes the results (see
/// the [module documentation](self) for the files). A graph failing on a sample scores 0
/// there and is reported, the run goes on.
///
/// # Errors
/// When a set cannot be built, a truth cannot be read, or a result cannot be written.
pub fn run_bench(
    cfg: &BenchConfig,
    runner: &dyn Runner,
    progress: &dyn Progress,
) -> Result<BenchReport, String> {
    build_sets(cfg, progress)?;
    let names = graph_names(&cfg.graphs);
    let total: usize = cfg.sets.iter().map(|&s| cfg.count_of(s)).sum::<usize>() * cfg.graphs.len();
    progress.start("running graphs", total as u64);
    let mut samples = Vec::new();
    let mut rows_by_set: Vec<(SetKind, Vec<Vec<relievo_types::Image>>)> = Vec::new();
    for &set in &cfg.sets {
        let mut rows = Vec::new();
        for i in 0..cfg.count_of(set) {
            let dir = set_dir(&cfg.sets_dir, set, cfg.size).join(sample_dir_name(i));
            let truth_dir = dir.join(TRUTH_DIR);
            let truth =
                load_folder(&truth_dir).map_err(|e| format!("{}: {e}", truth_dir.display()))?;
            let mut row = Vec::new();
            if i < cfg.sheet_rows {
                row.push(truth.painting.clone());
                row.push(truth_panel(&truth));
            }
            for (g, name) in cfg.graphs.iter().zip(&names) {
                let pred_dir = cfg
                    .out
                    .join("pred")
                    .join(name)
                    .join(format!("{}_{}", set.name(), cfg.size))
                    .join(sample_dir_name(i));
                progress.step(&format!("{name} on {} {}", set.name(), sample_dir_name(i)));
                let outcome = runner
                    .run(g, &dir.join(PAINTING_FILE), &pred_dir)
                    .and_then(|()| {
                        load_folder(&pred_dir).map_err(|e| format!("{}: {e}", pred_dir.display()))
                    })
                    .and_then(|pred| {
                        evaluate_matched(&pred, &truth, Regions::Amodal)
                            .map(|(m, pairs)| (pred, m, pairs))
                            .map_err(|e| e.to_string())
                    });
                match outcome {
                    Ok((pred, metrics, pairs)) => {
                        if i < cfg.sheet_rows {
                            row.push(prediction_panel(&pred, Regions::Amodal, &pairs));
                        }
                        samples.push(SampleScore {
                            set,
                            graph: name.clone(),
                            sample: i,
                            metrics,
                            error: None,
                        });
                    }
                    Err(e) => {
                        if i < cfg.sheet_rows {
                            row.push(relievo_types::Image::filled(
                                truth.width as usize,
                                truth.height as usize,
                                3,
                                0.0,
                            ));
                        }
                        samples.push(SampleScore {
                            set,
                            graph: name.clone(),
                            sample: i,
                            metrics: zero_metrics(),
                            error: Some(e),
                        });
                    }
                }
            }
            if !row.is_empty() {
                rows.push(row);
            }
        }
        rows_by_set.push((set, rows));
    }
    progress.finish();

    let mut summary = Vec::new();
    for &set in &cfg.sets {
        for name in &names {
            let s: Vec<&SampleScore> = samples
                .iter()
                .filter(|x| x.set == set && &x.graph == name)
                .collect();
            summary.push(Summary {
                set,
                graph: name.clone(),
                samples: s.len(),
                failed: s.iter().filter(|x| x.error.is_some()).count(),
                valid: mean_of(&s, |m| m.valid_rate),
                detection: mean_of(&s, |m| m.detection_rate),
                miou: mean_of(&s, |m| m.mean_iou),
                f1: mean_of(&s, |m| m.f1_at_05),
                mean_pred: mean_of(&s, |m| m.n_pred as f64),
                mean_true: mean_of(&s, |m| m.n_true as f64),
            });
        }
    }
    let report = BenchReport {
        size: cfg.size,
        seed: cfg.seed,
        regions: Regions::Amodal.name(),
        summary,
        samples,
    };
    write_results(cfg, &report, &rows_by_set)?;
    Ok(report)
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), String> {
    if let Some(p) = path.parent() {
        std::fs::create_dir_all(p).map_err(|e| format!("cannot create {}: {e}", p.display()))?;
    }
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The Markdown table of a report: one row per set and graph.
#[must_use]
pub fn markdown_table(r: &BenchReport) -> String {
    let mut s = format!(
        "| set ({} px) | graph | samples | valid | detection | mIoU | F1@0.5 | strokes pred / true |\n|---|---|---|---|---|---|---|---|\n",
        r.size
    );
    for row in &r.summary {
        let failed = if row.failed > 0 {
            format!(" ({} failed)", row.failed)
        } else {
            String::new()
        };
        s.push_str(&format!(
            "| {} | {} | {}{failed} | {:.3} | {:.3} | {:.3} | {:.3} | {:.1} / {:.1} |\n",
            row.set.title(),
            row.graph,
            row.samples,
            row.valid,
            row.detection,
            row.miou,
            row.f1,
            row.mean_pred,
            row.mean_true
        ));
    }
    s
}

/// The CSV of a report's table.
#[must_use]
pub fn csv_table(r: &BenchReport) -> String {
    let mut s = String::from(
        "set,graph,size,samples,failed,valid,detection,miou,f1_at_05,mean_pred,mean_true\n",
    );
    for row in &r.summary {
        s.push_str(&format!(
            "{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.3},{:.3}\n",
            row.set.name(),
            row.graph,
            r.size,
            row.samples,
            row.failed,
            row.valid,
            row.detection,
            row.miou,
            row.f1,
            row.mean_pred,
            row.mean_true
        ));
    }
    s
}

fn write_results(
    cfg: &BenchConfig,
    r: &BenchReport,
    rows_by_set: &[(SetKind, Vec<Vec<relievo_types::Image>>)],
) -> Result<(), String> {
    let size = cfg.size;
    write(
        &cfg.out.join(format!("results_{size}.md")),
        markdown_table(r).as_bytes(),
    )?;
    write(
        &cfg.out.join(format!("results_{size}.csv")),
        csv_table(r).as_bytes(),
    )?;
    let mut json = serde_json::to_vec_pretty(r).map_err(|e| e.to_string())?;
    json.push(b'\n');
    write(&cfg.out.join(format!("results_{size}.json")), &json)?;
    for (set, rows) in rows_by_set {
        if rows.is_empty() {
            continue;
        }
        let sheet = layout(rows, size.min(256));
        let png = encode_png(&sheet, &EncodeOptions::default()).map_err(|e| e.to_string())?;
        write(
            &cfg.out
                .join("sheets")
                .join(format!("{}_{size}.png", set.name())),
            &png,
        )?;
    }
    Ok(())
}
