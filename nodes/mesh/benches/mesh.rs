//! The relief's mesh stage on van Gogh's *Sunflowers* at 256 and 512 px (the main job's
//! sizes), with the irregular soft strokes of the tests' fixture (`tests/common`): building
//! the textured mesh (guided outlines, surface, creased normals, atlas), the OBJ, GLB and STL
//! encoders, and the three-view preview.

#[path = "../tests/common/mod.rs"]
mod common;

use relievo_nodes_mesh::preview::{PreviewOptions, render_preview};
use relievo_nodes_mesh::{BuildOptions, Mesh, build_mesh, glb, obj, stl};
use relievo_types::{Relief, StrokeSet};
use std::sync::OnceLock;

fn main() {
    divan::main();
}

const SIZES: [u32; 2] = [256, 512];

fn fixture(size: u32) -> &'static (Relief, StrokeSet, Mesh) {
    static CELLS: [OnceLock<(Relief, StrokeSet, Mesh)>; 2] = [OnceLock::new(), OnceLock::new()];
    CELLS[usize::from(size == 512)].get_or_init(|| {
        let p = common::painting(size);
        let (relief, set) = common::relief_of(&p, 12 * size as usize / 256);
        let opts = BuildOptions {
            step: 2,
            ..Default::default()
        };
        let mesh = build_mesh(&relief, &set, None, &opts).unwrap();
        (relief, set, mesh)
    })
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn build(bencher: divan::Bencher, size: u32) {
    let (relief, set, _) = fixture(size);
    let opts = BuildOptions {
        step: 2,
        ..Default::default()
    };
    bencher.bench(|| build_mesh(relief, set, None, &opts).unwrap());
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn save_obj(bencher: divan::Bencher, size: u32) {
    let mesh = &fixture(size).2;
    bencher.bench(|| obj::write_obj(mesh, "relief").unwrap());
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn save_glb(bencher: divan::Bencher, size: u32) {
    let mesh = &fixture(size).2;
    bencher.bench(|| glb::write_glb(mesh).unwrap());
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn save_stl(bencher: divan::Bencher, size: u32) {
    let mesh = &fixture(size).2;
    bencher.bench(|| stl::write_stl(mesh, 2.0).unwrap());
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn preview(bencher: divan::Bencher, size: u32) {
    let mesh = &fixture(size).2;
    bencher.bench(|| render_preview(mesh, &PreviewOptions::default()).unwrap());
}
