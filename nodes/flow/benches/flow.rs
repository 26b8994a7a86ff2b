//! Timings of the edge tangent flow (Eq. 4.4, r = 5, 3 iterations) and the FDoG coherent
//! lines (Eq. 4.7, thesis defaults) on the bundled painting `irises_small.png`, resized to
//! 256×256 and 512×512.
//!
//! Run with `cargo bench -p relievo-nodes-flow --bench flow`.
//!
//! Medians measured when this was written (2 cores shared with other builds, so noisy):
//! 256²: ETF 13 ms, FDoG 37 ms, both 50 ms, LIC preview 38 ms;
//! 512²: ETF 53 ms, FDoG 156 ms, both 204 ms, LIC preview 150 ms.

use divan::Bencher;
use relievo_nodes_flow::{EtfParams, FdogParams, coherent_lines, edge_tangent_flow, flow_preview};
use relievo_nodes_image::resize::{Filter, resize};
use relievo_types::Image;
use std::path::Path;

fn main() {
    divan::main();
}

const SIZES: [usize; 2] = [256, 512];

fn painting(n: usize) -> Image {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/paintings/irises_small.png");
    let img = relievo_nodes_image::io::load(&path, &Default::default()).expect("bundled painting");
    resize(&img, n, n, Filter::Triangle).expect("non-zero size")
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn etf(b: Bencher, n: usize) {
    let img = painting(n);
    b.bench(|| edge_tangent_flow(&img, &EtfParams::default()).unwrap());
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn fdog(b: Bencher, n: usize) {
    let img = painting(n);
    let flow = edge_tangent_flow(&img, &EtfParams::default()).unwrap();
    b.bench(|| coherent_lines(&img, &flow, &FdogParams::default()).unwrap());
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn etf_plus_fdog(b: Bencher, n: usize) {
    let img = painting(n);
    b.bench(|| {
        let flow = edge_tangent_flow(&img, &EtfParams::default()).unwrap();
        coherent_lines(&img, &flow, &FdogParams::default()).unwrap()
    });
}

#[divan::bench(args = SIZES, sample_count = 10)]
fn lic_preview(b: Bencher, n: usize) {
    let img = painting(n);
    let flow = edge_tangent_flow(&img, &EtfParams::default()).unwrap();
    b.bench(|| flow_preview(&flow));
}
