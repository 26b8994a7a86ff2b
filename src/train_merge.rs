//! `relievo train-merge --data DIR --val DIR --out FILE [--graph FILE]`: fits the two logistic
//! models of `segment.merge` (the merge affinity of adjacent regions, and the background
//! model) on training paintings with known strokes, and picks the merge threshold on held-out
//! ones, in the configuration of a DStroke graph (`--graph`, default `graphs/dstroke.ron`).
//!
//! The graph's `edges.predict`, `segment.trapped_ball`, `segment.merge` and
//! `segment.soft_guided` nodes (found by kind, one of each) give the parameters; every
//! painting is prepared as the graph runs it: the edge net (the node's `weights` or shipped
//! `net`, or `--weights`) at the node's `side` ([`EdgeNet::predict_image`]) → trapped ball with the
//! node's parameters ([`segment_edges`]) → the region adjacency graph `segment.merge` builds
//! with the node's parameters ([`prepare_rag`]: regions split by paint, colour bands at the
//! painting's size, the colour gain of `spread`, the colour steps counted). Each region's true
//! stroke is the majority of the strokes' marked shapes under it
//! ([`relievo_nodes_edgenet::data::shape_labels`]; 0 = background). Pair samples come from
//! greedy merging on the current model's order where only truly same pairs are merged
//! ([`relievo_nodes_segment::oracle_pairs`]; across the node's colour-step and contrast gates
//! too unless `--gated-samples`), for `--rounds` rounds, each refitting the model
//! on all samples so far; background samples are the regions left after the last round. The
//! threshold is the one of `--thresholds` with the best mean of mIoU and F1@0.5 over the
//! validation kinds, scored as the stroke benchmark scores (amodal regions, opacity > 0.5)
//! after `segment.merge` with the graph's parameters (only `threshold`, `affinity` and
//! `background_model` replaced) and `segment.soft_guided` with the graph's.
//!
//! Writes `FILE`: a RON struct of `segment.merge` parameters (`threshold`, `affinity`,
//! `background_model`) and a table of the validation scores per threshold on stdout.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use rayon::prelude::*;
use relievo_node::Params;
use relievo_nodes_edgenet::EdgeNet;
use relievo_nodes_edgenet::data::{shape_labels, shape_radius};
use relievo_nodes_edgenet::nodes::{PredictParams, ShippedNet};
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_metrics::{Regions, evaluate_with};
use relievo_nodes_segment::merge::{initial_affinity, initial_background};
use relievo_nodes_segment::{
    Logistic, MergeParams, Rag, SoftParams, TrappedBallParams, fit_logistic, merge_regions,
    oracle_pairs, prepare_rag, segment_edges, soft_segment,
};
use relievo_types::{Image, StrokeSet};

/// Arguments of `train-merge`.
#[derive(Args, Debug, Clone)]
pub struct TrainMergeArgs {
    /// Training paintings: folders (at any depth) holding `painting.png` and their true
    /// strokes (a stroke-set folder), e.g. `relievo synth` output.
    #[arg(long, value_name = "DIR")]
    pub data: PathBuf,
    /// Held-out paintings to pick the threshold on; each sub-folder of DIR is one kind,
    /// scored apart.
    #[arg(long, value_name = "DIR")]
    pub val: PathBuf,
    /// Where the fitted parameters go (RON).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// The DStroke graph whose configuration the models are fitted in: its `edges.predict`
    /// node's `side` and `weights` (or shipped `net`), its `segment.trapped_ball`, `segment.merge` and
    /// `segment.soft_guided` nodes' parameters (one node of each kind); the paintings are
    /// prepared and the thresholds scored as the graph runs them.
    #[arg(long, value_name = "FILE", default_value = "graphs/dstroke.ron")]
    pub graph: PathBuf,
    /// Edge net weights (`edges.bpk` with its `.json`) in place of the graph's `edges`
    /// node's `weights` or `net`.
    #[arg(long, value_name = "FILE")]
    pub weights: Option<PathBuf>,
    /// Leave out of the pair samples (and of the oracle's merging) the pairs the merge
    /// node's gates keep apart (boundaries along colour steps, `step_share`, or of high
    /// `contrast`), which it never merges by affinity. Default: those are sampled too (on
    /// the data of `bench/dstroke_train_data.sh` leaving them out gave a slightly lower
    /// validation mean: 0.523 against 0.525 with the shipped edge net, 0.558 against 0.562
    /// with a retrained one).
    #[arg(long)]
    pub gated_samples: bool,
    /// Use at most this many training paintings (evenly spread over the folders found).
    #[arg(long, default_value_t = 400)]
    pub limit: usize,
    /// Rounds of sampling on the model's own merge order and refitting.
    #[arg(long, default_value_t = 3)]
    pub rounds: usize,
    /// L2 penalty of the logistic fits.
    #[arg(long, default_value_t = 1e-2)]
    pub l2: f64,
    /// Thresholds to try on the validation paintings.
    #[arg(long, value_delimiter = ',', default_value = "0.3,0.4,0.5,0.6,0.7")]
    pub thresholds: Vec<f32>,
    /// Worker threads (0 = one per core).
    #[arg(long, short = 'j', default_value_t = 0)]
    pub jobs: usize,
}

/// The graph's configuration: what `segment.merge` sees and does, and how it is scored.
struct Config {
    /// The graph file (for messages and the written RON's comment).
    graph: PathBuf,
    /// `edges.predict`'s `side`.
    side: u32,
    /// The weights file: `--weights` or the graph's; `None`: the shipped net `net`.
    weights: Option<PathBuf>,
    /// `edges.predict`'s `net`.
    net: ShippedNet,
    trapped: TrappedBallParams,
    merge: MergeParams,
    soft: SoftParams,
}

/// The parameters of the graph's one node of kind `kind`.
fn node_params<P: Params + Clone>(g: &relievo_graph::Graph, kind: &str) -> Result<P, String> {
    let found: Vec<&relievo_graph::GraphNode> =
        g.nodes.iter().filter(|n| n.kind.kind == kind).collect();
    match found.as_slice() {
        [n] => Ok(n.params.get::<P>().clone()),
        [] => Err(format!(
            "{}: no `{kind}` node (train-merge fits a DStroke graph's segment.merge)",
            g.file.display()
        )),
        many => Err(format!(
            "{}: {} `{kind}` nodes ({}); train-merge needs exactly one",
            g.file.display(),
            many.len(),
            many.iter()
                .map(|n| format!("`{}` line {}", n.id, n.line))
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// Reads the configuration of `a.graph` (and `a.weights`).
fn config(a: &TrainMergeArgs) -> Result<Config, String> {
    let g = relievo_graph::load(&a.graph, &crate::registry(), &[]).map_err(|errs| {
        errs.iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join("\n")
    })?;
    let edges: PredictParams = node_params(&g, "edges.predict")?;
    let weights = match &a.weights {
        Some(w) => Some(w.clone()),
        None if edges.weights.is_empty() => None,
        None => Some(g.resolve(&edges.weights)),
    };
    Ok(Config {
        graph: a.graph.clone(),
        side: edges.side,
        weights,
        net: edges.net,
        trapped: node_params(&g, "segment.trapped_ball")?,
        merge: node_params(&g, "segment.merge")?,
        soft: node_params(&g, "segment.soft_guided")?,
    })
}

/// One painting, ready for merging.
struct Prepared {
    kind: String,
    painting: Image,
    edges: Image,
    /// The trapped-ball regions (`segment.merge`'s input).
    regions: Vec<u32>,
    truth: StrokeSet,
    /// The true stroke of each region of the merge graph (index = label; regions split
    /// by paint).
    majority: Vec<u32>,
    rag: Rag,
}

/// A training sample: features and whether the pair (or region) is a merge (background).
type Sample = (Vec<f32>, bool);
/// A training sample with its weight.
type WeightedSample = (Vec<f32>, bool, f32);
/// The stroke-set sample folders under `dir` (a painting and its true strokes' manifest).
fn sample_dirs(dir: &Path) -> Result<Vec<PathBuf>, String> {
    relievo_nodes_edgenet::train::sample_dirs_holding(dir, &["painting.png", "manifest.json"])
        .map_err(|e| e.to_string())
}

fn prepare(dir: &Path, root: &Path, net: &EdgeNet, cfg: &Config) -> Result<Prepared, String> {
    // As `image.load` with `channels: Rgb` loads it: linear light.
    let lin = DecodeOptions {
        channels: ChannelMode::Rgb,
        ..DecodeOptions::default()
    };
    let pp = dir.join("painting.png");
    let at = |e: String| format!("{}: {e}", pp.display());
    let painting = load(&pp, &lin).map_err(|e| at(e.to_string()))?;
    let (w, h) = (painting.width(), painting.height());
    let edges = net
        .predict_image(&painting, cfg.side)
        .map_err(|e| at(e.to_string()))?;
    let (regions, _) =
        segment_edges(&edges, Some(&painting), &cfg.trapped).map_err(|e| at(e.to_string()))?;
    let (labels, rag) =
        prepare_rag(&painting, &edges, &regions, &cfg.merge).map_err(|e| at(e.to_string()))?;
    let truth = relievo_nodes_strokes::load_folder(dir).map_err(|e| at(e.to_string()))?;
    let shapes = shape_labels(&truth, shape_radius(w.max(h)));
    let n = labels.iter().copied().max().unwrap_or(0) as usize;
    let mut counts: Vec<HashMap<u32, u32>> = vec![HashMap::new(); n + 1];
    for (&l, &t) in labels.iter().zip(&shapes) {
        *counts[l as usize].entry(t).or_insert(0) += 1;
    }
    let majority = counts
        .iter()
        .map(|c| {
            c.iter()
                .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
                .map_or(0, |(&t, _)| t)
        })
        .collect();
    let kind = dir
        .strip_prefix(root)
        .ok()
        .and_then(|r| r.components().next())
        .map_or_else(
            || "all".to_string(),
            |c| c.as_os_str().to_string_lossy().into_owned(),
        );
    Ok(Prepared {
        kind,
        painting,
        edges,
        regions,
        truth,
        majority,
        rag,
    })
}

fn prepare_all(
    dir: &Path,
    limit: usize,
    net: &EdgeNet,
    cfg: &Config,
) -> Result<Vec<Prepared>, String> {
    let all = sample_dirs(dir)?;
    if all.is_empty() {
        return Err(format!(
            "{}: no folders with painting.png and manifest.json",
            dir.display()
        ));
    }
    let step = all.len().div_ceil(limit.max(1)).max(1);
    let picked: Vec<&PathBuf> = all.iter().step_by(step).collect();
    picked
        .par_iter()
        .map(|d| prepare(d, dir, net, cfg))
        .collect()
}

fn fmt_model(m: &Logistic) -> String {
    let w: Vec<String> = m.weights.iter().map(|v| format!("{v:.4}")).collect();
    format!("(bias: {:.4}, weights: [{}])", m.bias, w.join(", "))
}

/// How the RON comment and the log name the edge net's weights.
fn weights_name(cfg: &Config) -> String {
    cfg.weights.as_ref().map_or_else(
        || format!("shipped {:?}", cfg.net),
        |w| w.display().to_string(),
    )
}

/// Runs `train-merge`; returns the exit code.
#[must_use]
pub fn cmd_train_merge(a: &TrainMergeArgs) -> i32 {
    match run(a) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}

fn run(a: &TrainMergeArgs) -> Result<(), String> {
    if a.jobs > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(a.jobs)
            .build_global()
            .map_err(|e| e.to_string())?;
    }
    let t0 = Instant::now();
    let cfg = config(a)?;
    let net: &EdgeNet = match &cfg.weights {
        Some(p) => Box::leak(Box::new(relievo_nodes_edgenet::nodes::load_weights(p)?)),
        None => relievo_nodes_edgenet::nodes::shipped(cfg.net)?,
    };
    eprintln!(
        "train-merge: in the configuration of {} (edge net {} at side {})",
        cfg.graph.display(),
        weights_name(&cfg),
        cfg.side
    );
    let train = prepare_all(&a.data, a.limit, net, &cfg)?;
    let val = prepare_all(&a.val, usize::MAX, net, &cfg)?;
    eprintln!(
        "train-merge: {} training and {} validation paintings prepared in {:.1} s",
        train.len(),
        val.len(),
        t0.elapsed().as_secs_f64()
    );

    // Rounds of on-trajectory sampling and refitting.
    let mut affinity = initial_affinity();
    let mut pairs: Vec<(Vec<f32>, bool, f32)> = Vec::new();
    let mut regions: Vec<(Vec<f32>, bool, f32)> = Vec::new();
    for round in 0..a.rounds.max(1) {
        let last = round + 1 == a.rounds.max(1);
        let got: Vec<(Vec<Sample>, Vec<WeightedSample>)> = train
            .par_iter()
            .map(|p| {
                let mut rag = p.rag.clone();
                let maj = &p.majority;
                let contrast = if a.gated_samples {
                    cfg.merge.contrast
                } else {
                    rag.step_gate = f64::INFINITY;
                    0.0
                };
                let s = oracle_pairs(&mut rag, &affinity, &|r| maj[r as usize], 0.02, contrast)
                    .map_err(|e| e.to_string())?;
                let bg = if last {
                    rag.regions()
                        .into_iter()
                        .map(|r| {
                            let area = rag.area(r);
                            (
                                rag.region_features(r),
                                maj[r as usize] == 0,
                                (1.0 + area).ln() as f32,
                            )
                        })
                        .collect()
                } else {
                    Vec::new()
                };
                Ok((s, bg))
            })
            .collect::<Result<_, String>>()?;
        for (s, bg) in got {
            pairs.extend(s.into_iter().map(|(f, y)| (f, y, 1.0)));
            regions.extend(bg);
        }
        affinity = fit_logistic(&pairs, a.l2, 30).map_err(|e| e.to_string())?;
        let pos = pairs.iter().filter(|p| p.1).count();
        eprintln!(
            "round {}: {} pair samples ({} same), affinity {}",
            round + 1,
            pairs.len(),
            pos,
            fmt_model(&affinity)
        );
    }
    let background = if regions.iter().any(|r| r.1) {
        fit_logistic(&regions, a.l2, 30).map_err(|e| e.to_string())?
    } else {
        initial_background()
    };
    eprintln!(
        "background: {} region samples ({} background), model {}",
        regions.len(),
        regions.iter().filter(|r| r.1).count(),
        fmt_model(&background)
    );

    // The threshold on the validation paintings.
    let mut kinds: Vec<String> = val.iter().map(|p| p.kind.clone()).collect();
    kinds.sort();
    kinds.dedup();
    println!("| threshold | {} | mean |", kinds.join(" | "));
    println!("|---|{}---|", "---|".repeat(kinds.len()));
    let mut best = (
        f64::NEG_INFINITY,
        a.thresholds.first().copied().unwrap_or(0.5),
    );
    let score = |params: &MergeParams| -> Result<Vec<(String, f64, f64)>, String> {
        val.par_iter()
            .map(|p| {
                let merged = merge_regions(&p.painting, &p.edges, &p.regions, params)
                    .map_err(|e| e.to_string())?;
                let pred =
                    soft_segment(&p.painting, &merged, &cfg.soft).map_err(|e| e.to_string())?;
                let m =
                    evaluate_with(&pred, &p.truth, Regions::Amodal).map_err(|e| e.to_string())?;
                Ok((p.kind.clone(), m.mean_iou, m.f1_at_05))
            })
            .collect()
    };
    let mut rows = Vec::new();
    // The graph's trapped-ball regions as they are (the thesis's segmentation of them).
    let thesis = MergeParams {
        merge: false,
        background: false,
        ..cfg.merge.clone()
    };
    rows.push(("thesis (no merge)".to_string(), score(&thesis)?));
    for &t in &a.thresholds {
        let params = MergeParams {
            affinity: affinity.clone(),
            threshold: t,
            background_model: background.clone(),
            ..cfg.merge.clone()
        };
        let s = score(&params)?;
        rows.push((format!("{t}"), s));
    }
    for (k, (name, s)) in rows.iter().enumerate() {
        let mut cells = Vec::new();
        let mut total = 0.0;
        for kind in &kinds {
            let v: Vec<&(String, f64, f64)> = s.iter().filter(|r| &r.0 == kind).collect();
            let n = v.len().max(1) as f64;
            let (mi, f1) = (
                v.iter().map(|r| r.1).sum::<f64>() / n,
                v.iter().map(|r| r.2).sum::<f64>() / n,
            );
            total += (mi + f1) / 2.0;
            cells.push(format!("{mi:.3} / {f1:.3}"));
        }
        let mean = total / kinds.len().max(1) as f64;
        println!("| {name} | {} | {mean:.3} |", cells.join(" | "));
        if k > 0 && mean > best.0 {
            best = (mean, a.thresholds[k - 1]);
        }
    }
    let ron = format!(
        "// segment.merge parameters fitted by `relievo train-merge` ({} training, {} validation paintings;\n// cells above: mIoU / F1@0.5 per validation kind), in the configuration of {}\n// (edge net {} at side {}, its segment.trapped_ball, segment.merge and segment.soft_guided parameters).\n(\n    threshold: {},\n    affinity: {},\n    background_model: {},\n)\n",
        train.len(),
        val.len(),
        cfg.graph.display(),
        weights_name(&cfg),
        cfg.side,
        best.1,
        fmt_model(&affinity),
        fmt_model(&background)
    );
    std::fs::write(&a.out, &ron).map_err(|e| format!("{}: {e}", a.out.display()))?;
    eprintln!(
        "train-merge: threshold {} (mean {:.3}) -> {} in {:.1} s",
        best.1,
        best.0,
        a.out.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
