//! DStroke on `relievo synth` samples, scored against their ground truth.
//!
//! `cargo run --release --example dstroke_eval -- DIR [truth | bundled | WEIGHTS.bpk] [N]`
//!
//! For each of the first `N` sample folders of `DIR` (all by default): the stroke edge map
//! (`truth`: the sample's own `edges.png`, the upper bound of the segmentation; `bundled`:
//! the shipped edge net; or a weights file) → `segment.trapped_ball` → `segment.soft_guided`
//! (default parameters) → metrics against the sample's true strokes. Prints one line per
//! sample and the means.
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_segment::{SoftParams, TrappedBallParams, edge_mask, soft_segment, trapped_ball};
use relievo_types::Image;
use std::path::PathBuf;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = PathBuf::from(
        args.get(1)
            .expect("usage: dstroke_eval DIR [truth|bundled|W.bpk] [N]"),
    );
    let source = args.get(2).map_or("bundled", String::as_str);
    let limit: usize = args.get(3).map_or(usize::MAX, |s| s.parse().expect("N"));
    let net = match source {
        "truth" => None,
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
    // Optional overrides, for sweeps: THRESHOLD=0.4 RADII=3,2,1 MIN_AREA=16.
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
        let mask = edge_mask(&edges, threshold);
        let labels = trapped_ball(&mask, w, h, &tb).expect("trapped ball");
        let pred = soft_segment(&painting, &labels, &SoftParams::default()).expect("soft");
        let m = relievo_nodes_metrics::evaluate(&pred, &truth).expect("metrics");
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
}
