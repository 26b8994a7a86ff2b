//! Writes a few synthetic samples for looking at:
//!
//! ```text
//! cargo run --release -p relievo-nodes-synth --example synth_samples -- OUT_DIR [COUNT] [SIZE] [SEED]
//! ```
//!
//! Each sample goes to `OUT_DIR/NNNNN/` ([`relievo_nodes_synth::write_sample_images_fs`]), with
//! the standard stroke library and the bundled scenes; a line of statistics is printed per
//! sample.

use std::path::PathBuf;

use rayon::prelude::*;
use relievo_nodes_synth::{Scenes, StrokeLibrary, sample, write_sample_images_fs};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = PathBuf::from(args.first().ok_or("usage: synth_samples OUT_DIR [COUNT] [SIZE] [SEED]")?);
    let count: u64 = args.get(1).map_or(Ok(4), |s| s.parse())?;
    let size: usize = args.get(2).map_or(Ok(256), |s| s.parse())?;
    let seed: u64 = args.get(3).map_or(Ok(0), |s| s.parse())?;
    let lib = StrokeLibrary::standard();
    let scenes = Scenes::bundled();
    let t0 = std::time::Instant::now();
    let lines: Vec<String> = (0..count)
        .into_par_iter()
        .map(|i| -> Result<String, relievo_nodes_synth::SynthError> {
            let s = sample(i, seed, size, lib, &scenes)?;
            write_sample_images_fs(&s, &out.join(format!("{i:05}")))?;
            Ok(format!(
                "{i:05}: {} strokes, {} tries, coverage {:.3} of target {:.3} ({:?}), scene {}",
                s.stats.strokes, s.stats.tries, s.stats.coverage, s.stats.target, s.stats.stop, s.scene
            ))
        })
        .collect::<Result<_, _>>()?;
    for l in lines {
        println!("{l}");
    }
    println!("{count} samples in {:.2} s", t0.elapsed().as_secs_f64());
    Ok(())
}
