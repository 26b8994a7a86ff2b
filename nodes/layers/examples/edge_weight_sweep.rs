//! Sweeps ω_edge of Eq. 4.9 on the 256 px bench paintings: reconstruction RMSE against the
//! Table 4.1 coherent-line opacity RMSE, beside Eq. 4.3.
//! `cargo run --release -p relievo-nodes-layers --example edge_weight_sweep`
use relievo_nodes_flow::{EtfParams, FdogParams, coherent_lines, edge_tangent_flow, lines_mask};
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_layers::{EdgeForm, SolveInput, SolveParams, Weights, coherent_rmse, solve};
use relievo_nodes_palette::{HullParams, PaletteSize, hull_palette};
use std::path::Path;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/bench");
    for name in [
        "sunflowers_256.png",
        "starry_night_256.png",
        "sakai_flowers_256.png",
    ] {
        let path = root.join(name);
        let srgb = load(
            &path,
            &DecodeOptions {
                linearize: false,
                channels: ChannelMode::Rgb,
                ..DecodeOptions::default()
            },
        )
        .unwrap();
        let px: Vec<[f32; 3]> = srgb
            .as_slice()
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let img = load(
            &path,
            &DecodeOptions {
                channels: ChannelMode::Rgb,
                ..DecodeOptions::default()
            },
        )
        .unwrap();
        let (w, h) = (img.width(), img.height());
        let palette = hull_palette(
            &img,
            &HullParams {
                size: PaletteSize::Fixed(5),
                ..HullParams::default()
            },
        )
        .unwrap();
        let flow = edge_tangent_flow(&img, &EtfParams::default()).unwrap();
        let lines = lines_mask(&coherent_lines(&img, &flow, &FdogParams::default()).unwrap());
        let m = palette.len() - 1;
        let input = SolveInput {
            width: w,
            height: h,
            image: &px,
            palette: palette.colors(),
            flow: Some(flow.tangents()),
            lines: Some(&lines),
        };
        let mut runs = vec![(
            "Eq. 4.3".to_owned(),
            Weights::EQ_4_3,
            EdgeForm::SquaredLaplacian,
        )];
        for we in [0.0, 0.001, 0.01, 0.1, 1.0] {
            runs.push((
                format!("4.9 ‖Lα‖² ω_e={we}"),
                Weights {
                    edge: we,
                    ..Weights::EQ_4_9
                },
                EdgeForm::SquaredLaplacian,
            ));
        }
        for we in [0.01, 0.1, 1.0] {
            runs.push((
                format!("4.9 αᵀLα ω_e={we}"),
                Weights {
                    edge: we,
                    ..Weights::EQ_4_9
                },
                EdgeForm::Dirichlet,
            ));
        }
        for (label, weights, edge_form) in runs {
            let t = std::time::Instant::now();
            let out = solve(
                &input,
                &SolveParams {
                    edge_form,
                    ..SolveParams::with_weights(weights)
                },
            )
            .unwrap();
            let r = coherent_rmse(&out.alphas, m, &lines, w, h);
            let sum: f64 = r.per_layer.iter().sum();
            println!(
                "{name:22} {label:24} recon RMSE {:6.3}  line RMSE Σ {sum:7.3} {:?}  {:.2}s",
                out.rmse_255,
                r.per_layer
                    .iter()
                    .map(|v| (v * 100.0).round() / 100.0)
                    .collect::<Vec<_>>(),
                t.elapsed().as_secs_f64()
            );
        }
    }
}
