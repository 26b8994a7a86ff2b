//! Samples per second of the synthetic data generator (thesis section 5.1, Algorithm 2):
//! one sample made and encoded to its folder files (painting loop, augmentation, replay,
//! lighting, PNG encoding of every map and of the ground-truth stroke set), at 256 and
//! 512 pixels, on one thread and as a parallel batch over the rayon pool.
//!
//! ```text
//! cargo bench -p relievo-nodes-synth --bench synth
//! RAYON_NUM_THREADS=2 cargo bench -p relievo-nodes-synth --bench synth -- batch
//! ```
//!
//! Each iteration makes the next sample index of a fixed data set (scenes and stroke counts
//! vary from sample to sample), so the figures are averages over a mix of scenes. The
//! throughput column is samples per second.
//!
//! Measured on a 2-core machine shared with other jobs (load ≈ 3.5), `RAYON_NUM_THREADS=2`,
//! medians: `batch` 5.9 samples/s at 256 px and 2.6 at 512 px; `sample` (one thread) 5.8
//! and 1.4. About three quarters of a sample's time is PNG deflate of its ~350 stroke files,
//! labels and painting (the stroke-set writer); the painting loop itself takes ~45 ms at
//! 256 px.

use std::sync::atomic::{AtomicU64, Ordering};

use divan::Bencher;
use divan::counter::ItemsCount;
use rayon::prelude::*;
use relievo_nodes_synth::{Dataset, PaintParams, Scenes, StrokeLibrary};

fn main() {
    divan::main();
}

fn dataset(scenes: &Scenes, size: usize) -> Dataset<'_> {
    Dataset::new(
        7,
        size,
        PaintParams::default(),
        StrokeLibrary::standard(),
        scenes,
    )
    .expect("valid settings")
}

/// One sample at a time, on the calling thread.
#[divan::bench(args = [256, 512], sample_count = 12, sample_size = 1)]
fn sample(bencher: Bencher, size: usize) {
    let scenes = Scenes::bundled();
    let d = dataset(&scenes, size);
    let next = AtomicU64::new(0);
    bencher.counter(ItemsCount::new(1usize)).bench(|| {
        let i = next.fetch_add(1, Ordering::Relaxed);
        d.encode(i).expect("sample")
    });
}

/// Eight samples in parallel over the global rayon pool (`RAYON_NUM_THREADS`).
#[divan::bench(args = [256, 512], sample_count = 4, sample_size = 1)]
fn batch(bencher: Bencher, size: usize) {
    let scenes = Scenes::bundled();
    let d = dataset(&scenes, size);
    let next = AtomicU64::new(0);
    bencher.counter(ItemsCount::new(8usize)).bench(|| {
        let start = next.fetch_add(8, Ordering::Relaxed);
        (start..start + 8)
            .into_par_iter()
            .map(|i| d.encode(i).expect("sample").len())
            .sum::<usize>()
    });
}
