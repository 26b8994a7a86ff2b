//! The segmentation against synthetic paintings with exact ground truth (`relievo-nodes-synth`,
//! made in memory): trapped-ball regions of the true edge map against the true strokes, and
//! guided-filter soft alphas of the true regions against the true alphas.

use relievo_nodes_metrics::evaluate;
use relievo_nodes_segment::{
    SoftParams, TrappedBallParams, edge_mask, hard_strokes, soft_segment, trapped_ball,
};
use relievo_nodes_synth::{Sample, Scenes, StrokeLibrary, sample};

fn samples(count: u64, size: usize) -> Vec<Sample> {
    let lib = StrokeLibrary::bundled();
    let scenes = Scenes::bundled();
    (0..count)
        .map(|i| sample(i, 11, size, &lib, &scenes).unwrap())
        .collect()
}

/// The edge mask with gaps: edge pixels cleared in 3x3 blocks around one edge pixel in
/// `every` (a fixed pseudo-random choice).
fn with_gaps(mask: &[bool], w: usize, h: usize, every: u64) -> Vec<bool> {
    let mut out = mask.to_vec();
    let mut s = 99u64;
    for y in 0..h {
        for x in 0..w {
            if !mask[y * w + x] {
                continue;
            }
            if (relievo_nodes_image::raster::rng::lcg64(&mut s) >> 33).is_multiple_of(every) {
                for yy in y.saturating_sub(1)..(y + 2).min(h) {
                    for xx in x.saturating_sub(1)..(x + 2).min(w) {
                        out[yy * w + xx] = false;
                    }
                }
            }
        }
    }
    out
}

fn mean_iou(s: &Sample, mask: &[bool], p: &TrappedBallParams) -> f64 {
    let (w, h) = (s.painting.width(), s.painting.height());
    let labels = trapped_ball(mask, w, h, p).unwrap();
    assert!(labels.iter().all(|&l| l != 0));
    let set = hard_strokes(&s.painting, &labels).unwrap();
    evaluate(&set, &s.truth).unwrap().mean_iou
}

/// Measured (3 samples, 256 px, seed 11): mIoU 0.5996, 0.6340, 0.6394 on the true edges;
/// with gaps 0.5271, 0.5600, 0.5524 (plain flood fill: 0.2122, 0.2000, 0.2019).
#[test]
fn trapped_ball_regions_of_the_true_edges_match_the_true_strokes() {
    let p = TrappedBallParams::default();
    let flood = TrappedBallParams {
        radii: vec![],
        ..TrappedBallParams::default()
    };
    let mut total = 0.0;
    for s in samples(3, 256) {
        let (w, h) = (s.painting.width(), s.painting.height());
        let mask = edge_mask(&s.edges, 0.5);
        let iou = mean_iou(&s, &mask, &p);
        let gappy = with_gaps(&mask, w, h, 60);
        let iou_gaps = mean_iou(&s, &gappy, &p);
        let iou_flood = mean_iou(&s, &gappy, &flood);
        eprintln!(
            "{}: mIoU {iou:.4}; with gaps {iou_gaps:.4}, flood fill {iou_flood:.4}",
            s.scene
        );
        assert!(iou > 0.55, "{iou}");
        assert!(iou_gaps > iou_flood + 0.2, "{iou_gaps} vs {iou_flood}");
        total += iou;
    }
    assert!(total / 3.0 > 0.6, "mean mIoU {}", total / 3.0);
}

/// Measured (3 samples, 256 px, seed 11), alpha MSE (Eq. 5.7) hard → soft:
/// 0.28979 → 0.19185, 0.24592 → 0.14486, 0.24548 → 0.15926.
#[test]
fn soft_alphas_of_the_true_regions_beat_the_hard_masks() {
    for s in samples(3, 256) {
        let hard = hard_strokes(&s.painting, &s.truth.labels).unwrap();
        let soft = soft_segment(&s.painting, &s.truth.labels, &SoftParams::default()).unwrap();
        let mh = evaluate(&hard, &s.truth).unwrap().alpha_mse;
        let ms = evaluate(&soft, &s.truth).unwrap().alpha_mse;
        eprintln!("{}: alpha MSE hard {mh:.5}, soft {ms:.5}", s.scene);
        assert!(ms < 0.85 * mh, "soft {ms} vs hard {mh}");
    }
}
