//! Probe: oracle region maps through DStroke's soft segmentation, on benchmark set folders.
//! `cargo run --release --example dstroke_probe -- SETDIR...`
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_metrics::{Regions, evaluate_with};
use relievo_nodes_segment::{SoftParams, hard_strokes, soft_segment};
use std::path::PathBuf;

fn main() {
    for set in std::env::args().skip(1) {
        let mut dirs: Vec<PathBuf> = std::fs::read_dir(&set)
            .unwrap()
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.join("truth/manifest.json").is_file())
            .collect();
        dirs.sort();
        let mut acc = [[0.0f64; 2]; 6];
        for d in &dirs {
            let truth = relievo_nodes_strokes::folder::load_folder(&d.join("truth")).unwrap();
            let painting = load(
                &d.join("painting.png"),
                &DecodeOptions {
                    channels: ChannelMode::Rgb,
                    ..DecodeOptions::default()
                },
            )
            .unwrap();
            let w = painting.width();
            let r = relievo_nodes_edgenet::data::shape_radius(w);
            let shape = relievo_nodes_edgenet::data::shape_labels(&truth, r);
            let mut gapped = shape.clone();
            relievo_nodes_segment::paper_gaps(&painting, &mut gapped);
            let cases = [
                hard_strokes(&painting, &truth.labels).unwrap(),
                hard_strokes(&painting, &shape).unwrap(),
                soft_segment(&painting, &shape, &SoftParams::default()).unwrap(),
                soft_segment(&painting, &truth.labels, &SoftParams::default()).unwrap(),
                hard_strokes(&painting, &gapped).unwrap(),
                soft_segment(&painting, &gapped, &SoftParams::default()).unwrap(),
            ];
            for (k, p) in cases.iter().enumerate() {
                let m = evaluate_with(p, &truth, Regions::Amodal).unwrap();
                acc[k][0] += m.mean_iou;
                acc[k][1] += m.f1_at_05;
            }
        }
        let n = dirs.len() as f64;
        let names = [
            "visible labels, hard",
            "shape labels, hard",
            "shape labels, guided",
            "visible labels, guided",
            "shape + gaps, hard",
            "shape + gaps, guided",
        ];
        println!("{set} ({n} samples)");
        for (name, a) in names.iter().zip(acc) {
            println!("  {name:24} mIoU {:.3}  F1 {:.3}", a[0] / n, a[1] / n);
        }
    }
}
