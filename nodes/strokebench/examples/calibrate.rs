//! Scores the naive floor (`baseline.kmeans_cc`) on the benchmark sets directly (no graph
//! engine), to compare the sets with the figures for the hidden benchmark.
//!
//! `cargo run --release -p relievo-nodes-strokebench --example calibrate -- [N] [SIZE] [SET…]`

use rayon::prelude::*;
use relievo_nodes_baseline::{KmeansCcParams, kmeans_cc};
use relievo_nodes_image::io::{EncodeOptions, encode_png};
use relievo_nodes_metrics::{Regions, evaluate_matched};
use relievo_nodes_strokebench::sets::{DEFAULT_SEED, SetKind, sample};
use relievo_nodes_strokebench::sheet::{layout, prediction_panel, truth_panel};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(8);
    let size: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(256);
    let sets: Vec<SetKind> = if args.len() > 3 {
        args[3..]
            .iter()
            .map(|s| SetKind::parse(s).expect("set name"))
            .collect()
    } else {
        SetKind::ALL.to_vec()
    };
    println!("| set | valid | detection | mIoU | F1@0.5 | pred / true |");
    println!("|---|---|---|---|---|---|");
    for set in sets {
        let rows: Vec<_> = (0..n)
            .into_par_iter()
            .map(|i| {
                let truth = sample(set, i, size, DEFAULT_SEED).0.truth();
                let pred =
                    kmeans_cc(&truth.painting, &KmeansCcParams::default()).expect("baseline");
                let (m, pairs) = evaluate_matched(&pred, &truth, Regions::Amodal).expect("metrics");
                let row = vec![
                    truth.painting.clone(),
                    truth_panel(&truth),
                    prediction_panel(&pred, Regions::Amodal, &pairs),
                ];
                (m, row)
            })
            .collect();
        if let Ok(dir) = std::env::var("SHEETS") {
            let sheet: Vec<_> = rows.iter().take(6).map(|r| r.1.clone()).collect();
            let png =
                encode_png(&layout(&sheet, size.min(256)), &EncodeOptions::default()).expect("png");
            std::fs::create_dir_all(&dir).expect("dir");
            std::fs::write(format!("{dir}/{}.png", set.name()), png).expect("write");
        }
        let rows: Vec<_> = rows.into_iter().map(|r| r.0).collect();
        let mean = |f: fn(&relievo_nodes_metrics::StrokeMetrics) -> f64| {
            rows.iter().map(f).sum::<f64>() / rows.len() as f64
        };
        println!(
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.1} / {:.1} |",
            set.name(),
            mean(|m| m.valid_rate),
            mean(|m| m.detection_rate),
            mean(|m| m.mean_iou),
            mean(|m| m.f1_at_05),
            mean(|m| m.n_pred as f64),
            mean(|m| m.n_true as f64)
        );
    }
}
