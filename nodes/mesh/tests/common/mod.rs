//! The test and benchmark fixture: irregular soft strokes on van Gogh's *Sunflowers*
//! (`data/bench`) — jittered Voronoi cells, every fourth left as background (strokes that do
//! not cover the painting), with guided-filter alphas that spill over their neighbours
//! (overlapping soft strokes, as DStroke makes them) — stacked into a relief by
//! `relief.compose`.

use relievo_nodes_image::io::{DecodeOptions, load};
use relievo_nodes_image::raster::rng::lcg64;
use relievo_nodes_relief::{
    ComposeParams, DisplacementParams, InflateParams, compose, displacement, inflation,
};
use relievo_nodes_segment::soft::{SoftParams, soft_segment};
use relievo_types::{Image, Relief, StrokeSet};
use std::path::Path;

/// `data/bench/sunflowers_<size>.png` (256 or 512), linear RGB.
pub fn painting(size: u32) -> Image {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../data/bench/sunflowers_{size}.png"));
    let img = load(&p, &DecodeOptions::default()).unwrap();
    assert_eq!(img.channels(), 3);
    img
}

/// Jittered Voronoi cells of about `cell` pixels; every fourth cell is background.
pub fn voronoi(w: usize, h: usize, cell: usize) -> Vec<u32> {
    let mut seeds = Vec::new();
    let mut s = 7u64;
    let mut rnd = || (lcg64(&mut s) >> 33) as f32 / (1u64 << 31) as f32;
    for gy in 0..h.div_ceil(cell) {
        for gx in 0..w.div_ceil(cell) {
            seeds.push((
                (gx as f32 + rnd()) * cell as f32,
                (gy as f32 + rnd()) * cell as f32,
            ));
        }
    }
    (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
            let k = (0..seeds.len())
                .min_by(|&a, &b| {
                    let da = (seeds[a].0 - x).powi(2) + (seeds[a].1 - y).powi(2);
                    let db = (seeds[b].0 - x).powi(2) + (seeds[b].1 - y).powi(2);
                    da.total_cmp(&db)
                })
                .unwrap();
            if k % 4 == 3 { 0 } else { k as u32 + 1 }
        })
        .collect()
}

pub fn relief_of(painting: &Image, cell: usize) -> (Relief, StrokeSet) {
    let (w, h) = (painting.width(), painting.height());
    let set = soft_segment(painting, &voronoi(w, h, cell), &SoftParams::default()).unwrap();
    let inf = inflation(&set, &InflateParams::default()).unwrap();
    let disp = displacement(&set, &DisplacementParams::default()).unwrap();
    let relief = compose(
        &set,
        &inf,
        &disp,
        &ComposeParams {
            depth_mm: 12.0,
            width_mm: 200.0,
            ..Default::default()
        },
    )
    .unwrap();
    (relief, set)
}
