//! Writes a few synthetic samples for looking at:
//!
//! ```text
//! cargo run --release -p relievo-nodes-synth --example synth_samples -- OUT_DIR [COUNT] [SIZE] [SEED]
//! ```
//!
//! Each sample goes to `OUT_DIR/NNNNN/` ([`relievo_nodes_synth::Dataset`]), with the standard
//! stroke library and the bundled scenes; a line of statistics is printed per sample.

use std::path::PathBuf;

use relievo_nodes_synth::{Dataset, PaintParams, Scenes, StrokeLibrary};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = PathBuf::from(
        args.first()
            .ok_or("usage: synth_samples OUT_DIR [COUNT] [SIZE] [SEED]")?,
    );
    let count: u64 = args.get(1).map_or(Ok(4), |s| s.parse())?;
    let size: usize = args.get(2).map_or(Ok(256), |s| s.parse())?;
    let seed: u64 = args.get(3).map_or(Ok(0), |s| s.parse())?;
    let scenes = Scenes::bundled();
    let d = Dataset::new(
        seed,
        size,
        PaintParams::default(),
        StrokeLibrary::standard(),
        &scenes,
    )?;
    let t0 = std::time::Instant::now();
    let summary = d.write_range(&out, 0..count, &|i, o| println!("{i:05}: {o:?}"))?;
    println!(
        "{} written, {} skipped in {:.2} s",
        summary.written,
        summary.skipped,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
