//! Our palette against Tan's for one bench entry, and the RMSE of every layer order that keeps
//! our background (development aid for the palette's order rule).
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_layers::{SolveInput, SolveParams, Weights, solve};
use relievo_nodes_palette::{HullParams, PaletteSize, hull_palette};
use std::path::Path;

fn permutations(v: Vec<usize>) -> Vec<Vec<usize>> {
    if v.len() <= 1 {
        return vec![v];
    }
    let mut out = Vec::new();
    for i in 0..v.len() {
        let mut rest = v.clone();
        let x = rest.remove(i);
        for mut p in permutations(rest) {
            p.insert(0, x);
            out.push(p);
        }
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("starry_night_256.png", String::as_str);
    let n: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/bench");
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
    let pal = hull_palette(
        &img,
        &HullParams {
            size: PaletteSize::Fixed(n),
            ..HullParams::default()
        },
    )
    .unwrap();
    println!(
        "ours: {:?} rms_outside {:.4} volume {:.4}",
        pal.to_u8(),
        pal.rms_outside,
        pal.hull_volume
    );
    let c = pal.colors().to_vec();
    let params = SolveParams {
        weights: Weights::EQ_4_3,
        max_evals: 40,
        ..SolveParams::default()
    };
    let mut results = Vec::new();
    if std::env::var_os("ONLY_OURS").is_some() {
        let out = solve(
            &SolveInput {
                width: img.width(),
                height: img.height(),
                image: &px,
                palette: &c,
                flow: None,
                lines: None,
            },
            &params,
        )
        .unwrap();
        println!("our order: RMSE {:.3}", out.rmse_255);
        return;
    }
    for bg in 0..c.len() {
        let rest: Vec<usize> = (0..c.len()).filter(|&i| i != bg).collect();
        for p in permutations(rest) {
            let mut order = vec![bg];
            order.extend(p);
            let palette: Vec<[f32; 3]> = order.iter().map(|&i| c[i]).collect();
            let out = solve(
                &SolveInput {
                    width: img.width(),
                    height: img.height(),
                    image: &px,
                    palette: &palette,
                    flow: None,
                    lines: None,
                },
                &params,
            )
            .unwrap();
            results.push((out.rmse_255, order));
        }
    }
    results.sort_by(|a, b| a.0.total_cmp(&b.0));
    let ours = results
        .iter()
        .find(|r| r.1 == (0..c.len()).collect::<Vec<_>>())
        .unwrap();
    println!("our order: RMSE {:.3}", ours.0);
    for r in results.iter().take(5) {
        println!("order {:?}: RMSE {:.3}", r.1, r.0);
    }
    println!(
        "worst: {:?} {:.3}",
        results.last().unwrap().1,
        results.last().unwrap().0
    );
}
