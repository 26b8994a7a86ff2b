//! Quality bars of the layer solve on the bench paintings in `data/bench/` (issue: LStroke
//! part 1): reconstruction no worse than Tan et al.'s published code with their palette and
//! with ours, and Eq. 4.9 embedding the coherent lines better than Eq. 4.3 (Table 4.1).

use relievo_nodes_flow::{EtfParams, FdogParams, coherent_lines, edge_tangent_flow, lines_mask};
use relievo_nodes_image::io::{ChannelMode, DecodeOptions, load};
use relievo_nodes_layers::{SolveInput, SolveParams, Weights, coherent_rmse, search_order, solve};
use relievo_nodes_palette::{HullParams, PaletteSize, hull_palette};
use relievo_types::Image;
use std::path::PathBuf;

fn bench_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/bench")
}

/// A bench painting: its linear image and its sRGB pixels.
fn painting(name: &str) -> (Image, Vec<[f32; 3]>) {
    let path = bench_dir().join(name);
    let srgb = load(
        &path,
        &DecodeOptions {
            linearize: false,
            channels: ChannelMode::Rgb,
            ..DecodeOptions::default()
        },
    )
    .unwrap();
    let px = srgb
        .as_slice()
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let linear = load(
        &path,
        &DecodeOptions {
            channels: ChannelMode::Rgb,
            ..DecodeOptions::default()
        },
    )
    .unwrap();
    (linear, px)
}

struct Reference {
    image: String,
    n: usize,
    palette: Vec<[f32; 3]>,
    rmse: f64,
}

/// The 256 px entries of `tan2016_reference.json` that have a palette.
fn references() -> Vec<Reference> {
    let refs: serde_json::Value =
        serde_json::from_slice(&std::fs::read(bench_dir().join("tan2016_reference.json")).unwrap())
            .unwrap();
    refs.as_array()
        .unwrap()
        .iter()
        .filter(|r| {
            r["image"].as_str().unwrap().ends_with("_256.png")
                && !r["palette_background_first"].is_null()
        })
        .map(|r| Reference {
            image: r["image"].as_str().unwrap().to_owned(),
            n: r["n"].as_u64().unwrap() as usize,
            palette: r["palette_background_first"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| {
                    let c = c.as_array().unwrap();
                    [0, 1, 2].map(|k| (c[k].as_f64().unwrap() / 255.0) as f32)
                })
                .collect(),
            rmse: r["rmse_0_255"].as_f64().unwrap(),
        })
        .collect()
}

fn eq_4_3() -> SolveParams {
    SolveParams::with_weights(Weights::EQ_4_3)
}

#[test]
fn reconstruction_is_no_worse_than_tan_with_their_palette() {
    let refs = references();
    assert_eq!(refs.len(), 6, "six 256 px reference solves");
    for r in &refs {
        let (img, px) = painting(&r.image);
        let input = SolveInput {
            width: img.width(),
            height: img.height(),
            image: &px,
            palette: &r.palette,
            flow: None,
            lines: None,
        };
        let out = solve(&input, &eq_4_3()).unwrap();
        assert!(
            out.alphas.iter().all(|a| (0.0..=1.0).contains(a)),
            "{}: opacity outside [0, 1]",
            r.image
        );
        eprintln!(
            "{} n={}: RMSE {:.3} (Tan et al. {:.3})",
            r.image, r.n, out.rmse_255, r.rmse
        );
        assert!(
            out.rmse_255 <= r.rmse,
            "{} n={}: RMSE {:.3} above Tan et al.'s {:.3}",
            r.image,
            r.n,
            out.rmse_255,
            r.rmse
        );
    }
}

#[test]
fn reconstruction_is_no_worse_than_tan_with_our_palette() {
    for r in &references() {
        let (img, px) = painting(&r.image);
        let palette = hull_palette(
            &img,
            &HullParams {
                size: PaletteSize::Fixed(r.n as u32),
                ..HullParams::default()
            },
        )
        .unwrap();
        assert_eq!(palette.len(), r.n, "{}: palette size", r.image);
        let given = SolveInput {
            width: img.width(),
            height: img.height(),
            image: &px,
            palette: palette.colors(),
            flow: None,
            lines: None,
        };
        // Our palette with the order `layers.solve` picks by default (a preview search).
        let order = search_order(&given, &eq_4_3(), 48, 4).unwrap();
        let colors: Vec<[f32; 3]> = order.iter().map(|&i| palette.colors()[i]).collect();
        let input = SolveInput {
            palette: &colors,
            ..given
        };
        let out = solve(&input, &eq_4_3()).unwrap();
        eprintln!(
            "{} n={}: RMSE {:.3} with our palette (Tan et al. {:.3} with theirs)",
            r.image, r.n, out.rmse_255, r.rmse
        );
        assert!(
            out.rmse_255 <= r.rmse,
            "{} n={}: RMSE {:.3} above Tan et al.'s {:.3}",
            r.image,
            r.n,
            out.rmse_255,
            r.rmse
        );
    }
}

#[test]
fn eq_4_9_embeds_the_coherent_lines_on_most_layers() {
    // Table 4.1: the opacity along each coherent line is more uniform with Eq. 4.9 than with
    // Eq. 4.3 (the thesis: on 31 of 36 layers).
    let (mut lower, mut total) = (0, 0);
    for name in [
        "sunflowers_256.png",
        "starry_night_256.png",
        "sakai_flowers_256.png",
    ] {
        let (img, px) = painting(name);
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
        let base = SolveInput {
            width: w,
            height: h,
            image: &px,
            palette: palette.colors(),
            flow: None,
            lines: None,
        };
        let a43 = solve(&base, &eq_4_3()).unwrap();
        let with_lines = SolveInput {
            flow: Some(flow.tangents()),
            lines: Some(&lines),
            ..base
        };
        let a49 = solve(&with_lines, &SolveParams::default()).unwrap();
        let m = palette.len() - 1;
        let r43 = coherent_rmse(&a43.alphas, m, &lines, w, h);
        let r49 = coherent_rmse(&a49.alphas, m, &lines, w, h);
        eprintln!(
            "{name}: Eq. 4.3 {:?}\n{name}: Eq. 4.9 {:?} (RMSE {:.3} vs {:.3})",
            r43.per_layer, r49.per_layer, a43.rmse_255, a49.rmse_255
        );
        // Embedding the lines must not cost the reconstruction much.
        assert!(
            a49.rmse_255 <= 1.3 * a43.rmse_255,
            "{name}: Eq. 4.9 RMSE {:.3} vs Eq. 4.3 {:.3}",
            a49.rmse_255,
            a43.rmse_255
        );
        for (a, b) in r49.per_layer.iter().zip(&r43.per_layer) {
            total += 1;
            lower += usize::from(a < b);
        }
    }
    assert!(
        lower * 4 >= total * 3,
        "Eq. 4.9 lower on only {lower} of {total} layers"
    );
}
