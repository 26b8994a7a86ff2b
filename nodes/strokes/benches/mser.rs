//! `mser` (OpenCV defaults, both polarities) on the grey of the 512 px bench paintings and of a
//! 1024 px image (`starry_night_512` upscaled 2× by pixel replication, 1024×640). The grey is
//! OpenCV 5.1's BGR2GRAY, so `bench/mser_opencv.py` times OpenCV on identical input.
//!
//! `cargo bench -p relievo-nodes-strokes --bench mser`

use relievo_nodes_strokes::mser::{MserParams, mser};
use std::path::PathBuf;

fn main() {
    divan::main();
}

/// OpenCV 5.1's `COLOR_BGR2GRAY` on 8-bit codes (see `tests/mser_opencv.rs`).
fn gray(name: &str) -> (Vec<u8>, usize, usize) {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../data/bench/{name}.png"));
    let img = image::open(path).expect("bench PNG").to_rgb8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let g = img
        .pixels()
        .map(|p| {
            let [r, g, b] = p.0.map(u32::from);
            ((r * 9798 + g * 19235 + b * 3735 + (1 << 14)) >> 15) as u8
        })
        .collect();
    (g, w, h)
}

fn upscale2(g: &[u8], w: usize, h: usize) -> (Vec<u8>, usize, usize) {
    let mut out = vec![0u8; 4 * w * h];
    for y in 0..2 * h {
        for x in 0..2 * w {
            out[y * 2 * w + x] = g[(y / 2) * w + x / 2];
        }
    }
    (out, 2 * w, 2 * h)
}

const IMAGES: [&str; 4] = [
    "sunflowers_512",
    "starry_night_512",
    "sakai_flowers_512",
    "starry_night_1024",
];

fn input(name: &str) -> (Vec<u8>, usize, usize) {
    if name == "starry_night_1024" {
        let (g, w, h) = gray("starry_night_512");
        upscale2(&g, w, h)
    } else {
        gray(name)
    }
}

#[divan::bench(args = IMAGES, sample_count = 20)]
fn mser_defaults(bencher: divan::Bencher, name: &str) {
    let (g, w, h) = input(name);
    let p = MserParams::default();
    bencher.bench(|| mser(divan::black_box(&g), w, h, &p).unwrap().len());
}
