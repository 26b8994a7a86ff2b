//! The layer order: the palette's own (`Given`, the default) beside `search_order` (`Search`),
//! on the bench paintings with the default `Auto` palette and with `Fixed(5)`: the search's
//! time (one thread) and the reconstruction RMSE of a full-resolution Eq. 4.9 solve in each
//! order. `cargo run --release -p relievo-nodes-layers --example order_search`
use relievo_nodes_flow::{EtfParams, FdogParams, coherent_lines, edge_tangent_flow, lines_mask};
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_layers::{SolveInput, SolveParams, search_order, solve};
use relievo_nodes_palette::{HullParams, PaletteSize, hull_palette};
use std::path::Path;
use std::time::Instant;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/bench");
    let params = SolveParams::default();
    println!("painting | colours | order | search seconds | order | full-res RMSE (0-255)");
    for name in [
        "sunflowers_256.png",
        "starry_night_256.png",
        "sakai_flowers_256.png",
    ] {
        let path = root.join(name);
        let opts = |linearize| DecodeOptions {
            linearize,
            channels: ChannelMode::Rgb,
            ..DecodeOptions::default()
        };
        let srgb = load(&path, &opts(false)).expect("painting");
        let px: Vec<[f32; 3]> = srgb
            .as_slice()
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let img = load(&path, &opts(true)).expect("painting");
        let flow = edge_tangent_flow(&img, &EtfParams::default()).expect("flow");
        let lines =
            lines_mask(&coherent_lines(&img, &flow, &FdogParams::default()).expect("lines"));
        for size in [HullParams::default().size, PaletteSize::Fixed(5)] {
            let palette = hull_palette(
                &img,
                &HullParams {
                    size,
                    ..HullParams::default()
                },
            )
            .expect("palette");
            let input = SolveInput {
                width: img.width(),
                height: img.height(),
                image: &px,
                palette: palette.colors(),
                flow: Some(flow.tangents()),
                lines: Some(&lines),
            };
            let full_rmse = |order: &[usize]| {
                let pal: Vec<[f32; 3]> = order.iter().map(|&i| palette.colors()[i]).collect();
                solve(
                    &SolveInput {
                        palette: &pal,
                        ..input
                    },
                    &params,
                )
                .expect("solve")
                .rmse_255
            };
            let given: Vec<usize> = (0..palette.len()).collect();
            println!(
                "{name} | {} | given | 0 | {given:?} | {:.3}",
                palette.len(),
                full_rmse(&given)
            );
            // One thread, so the time is the work's, not the scheduling's.
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .expect("pool");
            let t = Instant::now();
            let order = pool
                .install(|| search_order(&input, &params, 48, 4))
                .expect("search");
            let secs = t.elapsed().as_secs_f64();
            println!(
                "{name} | {} | search | {secs:.2} | {order:?} | {:.3}",
                palette.len(),
                full_rmse(&order)
            );
        }
    }
}
