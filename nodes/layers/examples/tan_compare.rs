//! Solves every bench painting with Tan et al.'s palette and prints RMSE and time beside theirs.
//! `cargo run --release -p relievo-nodes-layers --example tan_compare [-- FILTER]`
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_layers::{SolveInput, SolveParams, Weights, solve};
use std::path::Path;
use std::time::Instant;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/bench");
    let filter = std::env::args().nth(1).unwrap_or_default();
    let refs: serde_json::Value =
        serde_json::from_slice(&std::fs::read(root.join("tan2016_reference.json")).unwrap())
            .unwrap();
    for r in refs.as_array().unwrap() {
        let name = r["image"].as_str().unwrap();
        if !name.contains(&filter) || r["palette_background_first"].is_null() {
            continue;
        }
        let img = load(
            &root.join(name),
            &DecodeOptions {
                linearize: false,
                channels: ChannelMode::Rgb,
                ..DecodeOptions::default()
            },
        )
        .unwrap();
        let (h, w) = (img.height(), img.width());
        let px: Vec<[f32; 3]> = img
            .as_slice()
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let pal: Vec<[f32; 3]> = r["palette_background_first"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| {
                let c = c.as_array().unwrap();
                [0, 1, 2].map(|k| (c[k].as_f64().unwrap() / 255.0) as f32)
            })
            .collect();
        for (label, weights) in [
            ("eq4.3", Weights::EQ_4_3),
            (
                "tan-w",
                Weights {
                    spatial: 100.0,
                    ..Weights::EQ_4_3
                },
            ),
        ] {
            let t = Instant::now();
            let out = solve(
                &SolveInput {
                    width: w,
                    height: h,
                    image: &px,
                    palette: &pal,
                    flow: None,
                    lines: None,
                },
                &SolveParams {
                    weights,
                    ..SolveParams::default()
                },
            )
            .unwrap();
            let secs = t.elapsed().as_secs_f64();
            let evals: Vec<(usize, String)> = out
                .levels
                .iter()
                .map(|l| (l.evals, format!("{:.3}", l.seconds)))
                .collect();
            println!(
                "{name:24} n={} {label:6} rmse {:6.3} (tan {:6.3})  {secs:6.3} s (tan {:5.1} s) evals {evals:?}",
                pal.len(),
                out.rmse_255,
                r["rmse_0_255"].as_f64().unwrap(),
                r["solve_seconds"].as_f64().unwrap()
            );
        }
    }
}
