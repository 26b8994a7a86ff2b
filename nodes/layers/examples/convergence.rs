//! Energy and RMSE against the evaluation budget, with and without the block preconditioner.
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_layers::{SolveInput, SolveParams, Weights, solve};
use std::path::Path;
use std::time::Instant;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/bench");
    let img = load(
        &root.join("sunflowers_256.png"),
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
    let pal: Vec<[f32; 3]> = [
        [190.9995358589777, 161.32597536921247, 0.0],
        [122.34830004293481, 59.778828984523784, 30.80174519299686],
        [0.0, 0.0, 10.468827763193447],
        [255.0, 255.0, 255.0],
    ]
    .iter()
    .map(|c: &[f64; 3]| c.map(|v| (v / 255.0) as f32))
    .collect();
    for pre in [false] {
        for evals in [10, 20, 40, 80, 160] {
            let t = Instant::now();
            let p = SolveParams {
                weights: Weights::EQ_4_3,
                max_evals: evals,
                ftol: 0.0,
                pgtol: 0.0,
                ..SolveParams::default()
            };
            let out = solve(
                &SolveInput {
                    width: w,
                    height: h,
                    image: &px,
                    palette: &pal,
                    flow: None,
                    lines: None,
                },
                &p,
            )
            .unwrap();
            let e: Vec<String> = out
                .levels
                .iter()
                .map(|l| format!("{:.6}", l.energy))
                .collect();
            println!(
                "pre {pre} evals {evals:4}: rmse {:.3} {:.3}s energies {e:?}",
                out.rmse_255,
                t.elapsed().as_secs_f64()
            );
        }
    }
}
