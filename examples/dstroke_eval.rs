//! DStroke on `relievo synth` samples, scored against their ground truth.
//!
//! `cargo run --release --example dstroke_eval -- DIR [truth | thin | bundled | WEIGHTS.bpk] [N]`
//!
//! For each of the first `N` sample folders of `DIR` (all by default): the stroke edge map
//! (`truth`: the sample's own `edges.png`, the upper bound of the segmentation; `thin`: the
//! true label map's boundaries, one pixel wide on one side only, the thinnest exact edge map;
//! `bundled`: the shipped edge net; or a weights file) → `segment.trapped_ball` → `segment.soft_guided`
//! (default parameters) → metrics against the sample's true strokes. Prints one line per
//! sample and the means, then two diagnostics over all samples:
//!
//! - the mean IoU of the true strokes by visible area (< 50, 50–200, 200–1000, ≥ 1000 pixels),
//!   each true stroke's IoU being that of its best-matching predicted stroke, as in the mean
//!   IoU of [`relievo_nodes_metrics::evaluate`];
//! - a ceiling for segmentations into connected regions (as trapped ball's are): each true
//!   stroke predicted by the largest 4-connected piece of its visible part, the other pieces
//!   left out. A true stroke cut in two by a later stroke cannot be one connected region, so
//!   its IoU is at most that of its largest piece.
//!
//! Env: `THRESHOLD=0.4 RADII=3,2,1 MIN_AREA=16` override the segmentation parameters;
//! `SAVE=DIR` writes each predicted stroke set to `DIR/<sample>/`.
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_segment::{SoftParams, TrappedBallParams, edge_mask, soft_segment, trapped_ball};
use relievo_types::Image;
use std::collections::HashMap;
use std::path::PathBuf;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = PathBuf::from(
        args.get(1)
            .expect("usage: dstroke_eval DIR [truth|thin|bundled|W.bpk] [N]"),
    );
    let source = args.get(2).map_or("bundled", String::as_str);
    let limit: usize = args.get(3).map_or(usize::MAX, |s| s.parse().expect("N"));
    let net = match source {
        "truth" | "thin" => None,
        "bundled" => Some(relievo_nodes_edgenet::nodes::bundled().expect("bundled weights")),
        path => Some(&*Box::leak(Box::new(
            relievo_nodes_edgenet::nodes::load_weights(path.as_ref()).expect("weights"),
        ))),
    };
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("DIR")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.join("manifest.json").is_file())
        .collect();
    dirs.sort();
    dirs.truncate(limit);
    // Optional overrides, for sweeps.
    let threshold: f32 = std::env::var("THRESHOLD").map_or(0.5, |v| v.parse().expect("THRESHOLD"));
    let mut tb = TrappedBallParams::default();
    if let Ok(r) = std::env::var("RADII") {
        tb.radii = r
            .split(',')
            .filter(|s| !s.is_empty())
            .map(|s| s.parse().expect("RADII"))
            .collect();
    }
    if let Ok(m) = std::env::var("MIN_AREA") {
        tb.min_area = m.parse().expect("MIN_AREA");
    }
    let (mut miou, mut f1, mut mse, mut n) = (0.0, 0.0, 0.0, 0.0);
    let mut by_area = [(0.0f64, 0usize); 4];
    let (mut ceil_miou, mut ceil_f1) = (0.0, 0.0);
    let t = std::time::Instant::now();
    for d in &dirs {
        let truth = relievo_nodes_strokes::folder::load_folder(d).expect("truth");
        let lin = DecodeOptions {
            channels: ChannelMode::Rgb,
            ..DecodeOptions::default()
        };
        let painting = load(&d.join("painting.png"), &lin).expect("painting");
        let (w, h) = (painting.width(), painting.height());
        let edges: Image = match net {
            None => {
                let g = DecodeOptions {
                    linearize: false,
                    channels: ChannelMode::Gray,
                    ..DecodeOptions::default()
                };
                load(&d.join("edges.png"), &g).expect("edges")
            }
            Some(net) => {
                let s = DecodeOptions {
                    linearize: false,
                    channels: ChannelMode::Rgb,
                    ..DecodeOptions::default()
                };
                let srgb = load(&d.join("painting.png"), &s).expect("painting");
                let p = net.predict(srgb.as_slice(), w, h).expect("predict");
                Image::from_vec(w, h, 1, p).expect("edges")
            }
        };
        let mask = if source == "thin" {
            relievo_nodes_segment::one_sided_boundaries(&truth.labels, w, h)
        } else {
            edge_mask(&edges, threshold)
        };
        let labels = trapped_ball(&mask, w, h, &tb).expect("trapped ball");
        let pred = soft_segment(&painting, &labels, &SoftParams::default()).expect("soft");
        let m = relievo_nodes_metrics::evaluate(&pred, &truth).expect("metrics");
        if let Ok(save) = std::env::var("SAVE") {
            let out = PathBuf::from(save).join(d.file_name().unwrap());
            relievo_nodes_strokes::folder::save_folder_fs(&pred, &out).expect("save");
        }
        println!(
            "{}: mIoU {:.3}  F1@0.5 {:.3}  valid {:.3}  detection {:.3}  alpha MSE {:.4}  ({} pred / {} true)",
            d.file_name().unwrap().to_string_lossy(),
            m.mean_iou,
            m.f1_at_05,
            m.valid_rate,
            m.detection_rate,
            m.alpha_mse,
            m.n_pred,
            m.n_true
        );
        for (area, iou) in true_stroke_ious(&pred.labels, &truth.labels) {
            let b = match area {
                0..50 => 0,
                50..200 => 1,
                200..1000 => 2,
                _ => 3,
            };
            by_area[b].0 += iou;
            by_area[b].1 += 1;
        }
        let (cm, cf) = connected_piece_ceiling(&truth.labels, w, h);
        ceil_miou += cm;
        ceil_f1 += cf;
        miou += m.mean_iou;
        f1 += m.f1_at_05;
        mse += m.alpha_mse;
        n += 1.0;
    }
    println!(
        "mean over {n} samples ({source} edges): mIoU {:.3}  F1@0.5 {:.3}  alpha MSE {:.4}  ({:.2} s per sample)",
        miou / n,
        f1 / n,
        mse / n,
        t.elapsed().as_secs_f64() / n
    );
    let names = ["< 50 px", "50-200 px", "200-1000 px", ">= 1000 px"];
    let total: usize = by_area.iter().map(|b| b.1).sum();
    print!("mean IoU by visible area of the true stroke:");
    for (name, (sum, count)) in names.iter().zip(by_area) {
        let share = count as f64 / total.max(1) as f64;
        let mean = if count == 0 { 0.0 } else { sum / count as f64 };
        print!("  {name}: {mean:.3} ({:.0} % of strokes)", 100.0 * share);
    }
    println!();
    println!(
        "ceiling (each true stroke's largest connected piece as its prediction): mIoU {:.3}  F1@0.5 {:.3}",
        ceil_miou / n,
        ceil_f1 / n
    );
}

/// `(visible area, best IoU)` of every true stroke with a visible pixel.
fn true_stroke_ious(pred: &[u32], truth: &[u32]) -> Vec<(u64, f64)> {
    let table = relievo_nodes_metrics::intersections(pred, truth);
    let (mut pa, mut ta) = (HashMap::new(), HashMap::new());
    for (&(p, t), &c) in &table {
        *pa.entry(p).or_insert(0u64) += c;
        *ta.entry(t).or_insert(0u64) += c;
    }
    let mut best: HashMap<u32, f64> = ta.keys().filter(|&&t| t != 0).map(|&t| (t, 0.0)).collect();
    for (&(p, t), &c) in &table {
        if p != 0 && t != 0 {
            let iou = c as f64 / (pa[&p] + ta[&t] - c) as f64;
            let b = best.get_mut(&t).expect("true stroke");
            *b = b.max(iou);
        }
    }
    let mut v: Vec<(u64, f64)> = best.into_iter().map(|(t, iou)| (ta[&t], iou)).collect();
    v.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    v
}

/// Mean IoU and F1@0.5 when each true stroke is predicted by the largest 4-connected piece
/// of its visible part (IoU = piece / stroke area; a match when it exceeds 0.5), one
/// prediction per true stroke, so precision = recall.
fn connected_piece_ceiling(truth: &[u32], w: usize, h: usize) -> (f64, f64) {
    let mut seen = vec![false; truth.len()];
    let mut sizes: HashMap<u32, Vec<u64>> = HashMap::new();
    let mut stack = Vec::new();
    for s in 0..truth.len() {
        if truth[s] == 0 || seen[s] {
            continue;
        }
        seen[s] = true;
        stack.push(s);
        let mut size = 0u64;
        while let Some(i) = stack.pop() {
            size += 1;
            let (x, y) = (i % w, i / w);
            for j in [
                (x > 0).then(|| i - 1),
                (x + 1 < w).then(|| i + 1),
                (y > 0).then(|| i - w),
                (y + 1 < h).then(|| i + w),
            ]
            .into_iter()
            .flatten()
            {
                if !seen[j] && truth[j] == truth[s] {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
        sizes.entry(truth[s]).or_default().push(size);
    }
    let (mut iou_sum, mut matches) = (0.0, 0usize);
    for v in sizes.values() {
        let area: u64 = v.iter().sum();
        let largest = *v.iter().max().expect("a piece");
        iou_sum += largest as f64 / area as f64;
        matches += usize::from(2 * largest > area);
    }
    let m = sizes.len();
    if m == 0 {
        return (0.0, 0.0);
    }
    (iou_sum / m as f64, matches as f64 / m as f64)
}
