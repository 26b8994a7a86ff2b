//! Writes a preview sheet of each benchmark set: per sample its painting and its true strokes
//! (each in its own colour), `N` samples a set.
//!
//! `cargo run --release -p relievo-nodes-strokebench --example preview -- OUT_DIR [N] [SIZE]`

use relievo_nodes_image::io::{EncodeOptions, encode_png};
use relievo_nodes_strokebench::sets::{DEFAULT_SEED, SetKind, sample};
use relievo_nodes_strokebench::sheet::{layout, truth_panel};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(out) = args.get(1) else {
        eprintln!("usage: preview OUT_DIR [N] [SIZE]");
        std::process::exit(2);
    };
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(4);
    let size: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(256);
    std::fs::create_dir_all(out).expect("out dir");
    for set in SetKind::ALL {
        let t = std::time::Instant::now();
        let rows: Vec<Vec<relievo_types::Image>> = (0..n)
            .map(|i| {
                let (layered, info) = sample(set, i, size, DEFAULT_SEED);
                let truth = layered.truth();
                println!(
                    "{} {i}: {} strokes, {} colours, source {}",
                    set.name(),
                    info.strokes,
                    info.colours.len(),
                    info.source
                );
                vec![truth.painting.clone(), truth_panel(&truth)]
            })
            .collect();
        let sheet = layout(&rows, size.min(256));
        let png = encode_png(&sheet, &EncodeOptions::default()).expect("encode");
        let path = format!("{out}/{}_{size}.png", set.name());
        std::fs::write(&path, png).expect("write");
        println!("{path} ({:.1} s)", t.elapsed().as_secs_f64());
    }
}
