//! `relievo train-merge --data DIR --val DIR --out FILE`: fits the two logistic models of
//! `segment.merge` (the merge affinity of adjacent regions, and the background model) on
//! training paintings with known strokes, and picks the merge threshold on held-out ones.
//!
//! Per painting: the edge net's edges (`--weights`, default the shipped net) →
//! `segment.trapped_ball` (default parameters) → the region adjacency graph. Each region's
//! true stroke is the majority of the strokes' marked shapes under it
//! ([`relievo_nodes_edgenet::data::shape_labels`]; 0 = background). Pair samples come from
//! greedy merging on the current model's order where only truly same pairs are merged
//! ([`relievo_nodes_segment::oracle_pairs`]), for `--rounds` rounds, each refitting the model
//! on all samples so far; background samples are the regions left after the last round. The
//! threshold is the one of `--thresholds` with the best mean of mIoU and F1@0.5 over the
//! validation kinds, scored as the stroke benchmark scores (amodal regions, opacity > 0.5)
//! after `segment.soft_guided`.
//!
//! Writes `FILE`: a RON struct of `segment.merge` parameters (`threshold`, `affinity`,
//! `background_model`) and a table of the validation scores per threshold on stdout.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use rayon::prelude::*;
use relievo_nodes_edgenet::EdgeNet;
use relievo_nodes_edgenet::data::{shape_labels, shape_radius};
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_metrics::{Regions, evaluate_with};
use relievo_nodes_segment::merge::{initial_affinity, initial_background};
use relievo_nodes_segment::{
    Logistic, MergeParams, Rag, SoftParams, TrappedBallParams, edge_mask, fit_logistic,
    merge_regions, oracle_pairs, soft_segment, trapped_ball,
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
    /// Edge net weights (`edges.bpk` with its `.json`); default: the shipped net.
    #[arg(long, value_name = "FILE")]
    pub weights: Option<PathBuf>,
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

/// One painting, ready for merging.
struct Prepared {
    kind: String,
    painting: Image,
    edges: Image,
    labels: Vec<u32>,
    truth: StrokeSet,
    /// The true stroke of each trapped-ball region (index = label).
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

fn prepare(dir: &Path, root: &Path, net: &EdgeNet) -> Result<Prepared, String> {
    let lin = DecodeOptions {
        channels: ChannelMode::Rgb,
        ..DecodeOptions::default()
    };
    let srgb = DecodeOptions {
        linearize: false,
        ..lin
    };
    let pp = dir.join("painting.png");
    let painting = load(&pp, &lin).map_err(|e| e.to_string())?;
    let coded = load(&pp, &srgb).map_err(|e| e.to_string())?;
    let (w, h) = (painting.width(), painting.height());
    let prob = net
        .predict(coded.as_slice(), w, h)
        .map_err(|e| format!("{}: {e}", pp.display()))?;
    let edges = Image::from_vec(w, h, 1, prob).map_err(|e| e.to_string())?;
    let labels = trapped_ball(&edge_mask(&edges, 0.5), w, h, &TrappedBallParams::default())
        .map_err(|e| e.to_string())?;
    let truth = relievo_nodes_strokes::load_folder(dir).map_err(|e| e.to_string())?;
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
    let rag = Rag::new(&painting, &edges, &labels, MergeParams::default().band)
        .map_err(|e| e.to_string())?;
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
        labels,
        truth,
        majority,
        rag,
    })
}

fn prepare_all(dir: &Path, limit: usize, net: &EdgeNet) -> Result<Vec<Prepared>, String> {
    let all = sample_dirs(dir)?;
    if all.is_empty() {
        return Err(format!(
            "{}: no folders with painting.png and manifest.json",
            dir.display()
        ));
    }
    let step = all.len().div_ceil(limit.max(1)).max(1);
    let picked: Vec<&PathBuf> = all.iter().step_by(step).collect();
    picked.par_iter().map(|d| prepare(d, dir, net)).collect()
}

fn fmt_model(m: &Logistic) -> String {
    let w: Vec<String> = m.weights.iter().map(|v| format!("{v:.4}")).collect();
    format!("(bias: {:.4}, weights: [{}])", m.bias, w.join(", "))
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
    let net: &EdgeNet = match &a.weights {
        Some(p) => Box::leak(Box::new(relievo_nodes_edgenet::nodes::load_weights(p)?)),
        None => relievo_nodes_edgenet::nodes::bundled()?,
    };
    let train = prepare_all(&a.data, a.limit, net)?;
    let val = prepare_all(&a.val, usize::MAX, net)?;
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
                let s = oracle_pairs(&mut rag, &affinity, &|r| maj[r as usize], 0.02)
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
                let merged = merge_regions(&p.painting, &p.edges, &p.labels, params)
                    .map_err(|e| e.to_string())?;
                let pred = soft_segment(&p.painting, &merged, &SoftParams::default())
                    .map_err(|e| e.to_string())?;
                let m =
                    evaluate_with(&pred, &p.truth, Regions::Amodal).map_err(|e| e.to_string())?;
                Ok((p.kind.clone(), m.mean_iou, m.f1_at_05))
            })
            .collect()
    };
    let mut rows = Vec::new();
    let thesis = MergeParams {
        merge: false,
        background: false,
        ..MergeParams::default()
    };
    rows.push(("thesis (no merge)".to_string(), score(&thesis)?));
    for &t in &a.thresholds {
        let params = MergeParams {
            affinity: affinity.clone(),
            threshold: t,
            background_model: background.clone(),
            ..MergeParams::default()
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
        "// segment.merge parameters fitted by `relievo train-merge` ({} training, {} validation paintings;\n// cells above: mIoU / F1@0.5 per validation kind).\n(\n    threshold: {},\n    affinity: {},\n    background_model: {},\n)\n",
        train.len(),
        val.len(),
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
