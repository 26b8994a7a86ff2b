//! `hull_palette` on the bench paintings (256 and 512 px), n = 4, 5, 6, from decoded image
//! to ordered palette (colour collection, hull, simplification, clipping, order).
//!
//! Tan, Lien & Gingold's published Python code took 3–9 s per image for the same step
//! (the README of the shared bench set, whose `tan2016_reference.json` is in data/bench/ at the workspace root).

use relievo_nodes_image::io::{self, ChannelMode, DecodeOptions};
use relievo_nodes_palette::{HullParams, PaletteSize, hull_palette};
use relievo_types::Image;
use std::path::PathBuf;

const IMAGES: [&str; 6] = [
    "sakai_flowers_256.png",
    "starry_night_256.png",
    "sunflowers_256.png",
    "sakai_flowers_512.png",
    "starry_night_512.png",
    "sunflowers_512.png",
];

fn load(name: &str) -> Image {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/bench")
        .join(name);
    let opts = DecodeOptions {
        channels: ChannelMode::Rgb,
        ..DecodeOptions::default()
    };
    io::load(&path, &opts).expect("bench painting decodes")
}

fn main() {
    divan::main();
}

#[divan::bench(args = IMAGES, consts = [4, 5, 6], sample_count = 10, sample_size = 1)]
fn palette<const N: u32>(bencher: divan::Bencher, name: &str) {
    let img = load(name);
    let params = HullParams {
        size: PaletteSize::Fixed(N),
        ..HullParams::default()
    };
    bencher.bench(|| hull_palette(divan::black_box(&img), &params).expect("palette"));
}
