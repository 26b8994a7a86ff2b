//! `relievo synth --count N --size 256 --seed S --out DIR`: a synthetic training data set
//! (thesis section 5.1, Algorithm 2), one sample folder per painting, made in parallel.
//!
//! Each `DIR/NNNNN/` is a stroke-set folder (the ground truth: `manifest.json`,
//! `stroke_00001.png` …, `labels.png`, `painting.png`, `overlay.png`) with `edges.png`,
//! `height.png` (16-bit), `canvas.png` and `sample.json` beside it
//! ([`relievo_nodes_synth::encode_sample`]). The same arguments give the same bytes at any
//! `--jobs`; folders are written atomically, and a re-run skips the samples already complete.

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use relievo_nodes_synth::{AugmentParams, Dataset, PaintParams, Scenes, StrokeLibrary};
use std::path::PathBuf;
use std::time::Instant;

/// Which painter makes the samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum SynthKind {
    /// Algorithm 2 (thesis §5.1) on scene images, with the options of `--params` /
    /// `--realistic`.
    #[default]
    Algorithm2,
    /// Characters written with the stroke benchmark's ink brush model (bristle streaks,
    /// dry-brush gaps, opacity along the stroke) on mottled paper, half in one ink, half in
    /// 3–5 distinct inks; characters from `--hanzi`. Edges: the strokes' marked shapes.
    Calligraphy,
    /// Procedural scenes painted by the stroke benchmark's layered painter with real brush
    /// tips, half with a distinct palette, half with a narrow ramp. Edges: the strokes'
    /// marked shapes.
    Painted,
}

/// Arguments of `synth`.
#[derive(Args, Debug, Clone)]
pub struct SynthArgs {
    /// Which painter: Algorithm 2 (the default), or the stroke benchmark's calligraphy or
    /// painter on other sources and seeds (training data like the benchmark's paintings; use
    /// seeds other than the benchmark's).
    #[arg(long, value_enum, default_value_t = SynthKind::Algorithm2)]
    pub kind: SynthKind,
    /// Characters for `--kind calligraphy`, in the format of `data/hanzi/strokes.json`
    /// (hanzi-writer-data objects, a JSON array or one per line). Use characters the
    /// benchmark does not: `bench/dstroke_train_data.sh` extracts such a file.
    #[arg(long, value_name = "FILE")]
    pub hanzi: Option<PathBuf>,
    /// Number of samples.
    #[arg(long, default_value_t = 16)]
    pub count: u64,
    /// Side of each (square) sample, pixels.
    #[arg(long, default_value_t = 256)]
    pub size: usize,
    /// Seed of the data set: every random choice derives from it and the sample index.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output folder; sample `i` goes to `DIR/{i:05}/`.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Index of the first sample (to extend a data set, or split one across machines).
    #[arg(long, default_value_t = 0)]
    pub start: u64,
    /// Worker threads (0 = one per core).
    #[arg(long, short = 'j', default_value_t = 0)]
    pub jobs: usize,
    /// Scene images: every PNG, JPEG or TIFF under DIR (default: the bundled paintings).
    #[arg(long, value_name = "DIR")]
    pub scenes: Option<PathBuf>,
    /// Share of procedural scenes, 0 to 1 (with no scene image, all are procedural).
    #[arg(long, default_value_t = 0.5)]
    pub procedural_share: f32,
    /// Stroke alpha maps: every PNG under DIR, white = paint (default: the bundled real
    /// strokes and the standard procedural ones).
    #[arg(long, value_name = "DIR")]
    pub brushes: Option<PathBuf>,
    /// Painting parameters: a RON struct of `PaintParams` fields, e.g.
    /// `(coverage: (0.8, 1.0), relief: 2.0)`; missing fields keep their defaults.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Paintings closer to hand brush work than Algorithm 2's: textured strokes (bristle
    /// streaks, dry-brush gaps, opacity along the stroke — in the painting, not in the
    /// truth), strokes under 30 % visible pruned from the truth, large strokes first, long
    /// strokes, same-colour crossings (`PaintParams::realistic`). Without it: Algorithm 2.
    #[arg(long, conflicts_with = "params")]
    pub realistic: bool,
    /// Turn data augmentation off.
    #[arg(long)]
    pub no_augment: bool,
    /// No progress bar, only the summary.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The data set the arguments describe, with what it borrows.
fn setup(a: &SynthArgs) -> Result<(PaintParams, Option<StrokeLibrary>, Scenes), String> {
    let mut params = match &a.params {
        Some(f) => {
            let text = std::fs::read_to_string(f)
                .map_err(|e| format!("cannot read {}: {e}", f.display()))?;
            relievo_ron::from_str_located::<PaintParams>(&text, &f.display().to_string())?
        }
        None if a.realistic => PaintParams::realistic(),
        None => PaintParams::default(),
    };
    if a.no_augment {
        params.augment = AugmentParams::off();
    }
    if !(0.0..=1.0).contains(&a.procedural_share) {
        return Err(format!(
            "--procedural-share must be in [0, 1], not {}",
            a.procedural_share
        ));
    }
    let lib = match &a.brushes {
        Some(d) => Some(StrokeLibrary::load_dir(d).map_err(|e| e.to_string())?),
        None => None,
    };
    let scenes = match &a.scenes {
        Some(d) => Scenes::load_dir(d).map_err(|e| e.to_string())?,
        None => Scenes::bundled(),
    }
    .with_procedural_share(a.procedural_share);
    Ok((params, lib, scenes))
}

/// `synth --kind calligraphy|painted`.
fn cmd_synth_benchlike(a: &SynthArgs) -> i32 {
    use relievo_nodes_edgenet::data::{TrainKind, load_glyphs, write_train_range};
    if a.scenes.is_some() || a.brushes.is_some() || a.params.is_some() || a.realistic {
        eprintln!("error: --scenes, --brushes, --params and --realistic are for --kind algorithm2");
        return 2;
    }
    let kind = if a.kind == SynthKind::Calligraphy {
        TrainKind::Calligraphy
    } else {
        TrainKind::Painted
    };
    let glyphs = match (&a.hanzi, kind) {
        (Some(f), _) => match load_glyphs(f) {
            Ok(g) => g,
            Err(e) => {
                eprintln!("error: {e}");
                return 2;
            }
        },
        (None, TrainKind::Calligraphy) => {
            eprintln!("error: --kind calligraphy needs --hanzi FILE");
            return 2;
        }
        (None, TrainKind::Painted) => Vec::new(),
    };
    let Some(end) = a.start.checked_add(a.count) else {
        eprintln!("error: --start + --count overflows");
        return 2;
    };
    let bar = progress(a);
    let t0 = Instant::now();
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(a.jobs).build() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return 1;
        }
    };
    let r = pool.install(|| {
        write_train_range(&a.out, kind, a.start..end, a.seed, a.size, &glyphs, &|| {
            bar.inc(1);
        })
    });
    bar.finish_and_clear();
    match r {
        Ok(written) => {
            println!(
                "synth: {written} written, {} skipped in {:.2} s -> {}",
                a.count as usize - written,
                t0.elapsed().as_secs_f64(),
                a.out.display()
            );
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}

fn progress(a: &SynthArgs) -> ProgressBar {
    let target = if a.quiet {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    };
    let bar = ProgressBar::with_draw_target(Some(a.count), target);
    bar.set_style(
        ProgressStyle::with_template("  synth {msg} [{bar:30}] {pos}/{len} {per_sec} {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(format!("{}px", a.size));
    bar
}

/// Runs `synth`; returns the exit code (0 ok, 1 a sample failed, 2 bad arguments).
#[must_use]
pub fn cmd_synth(a: &SynthArgs) -> i32 {
    if a.kind != SynthKind::Algorithm2 {
        return cmd_synth_benchlike(a);
    }
    if a.hanzi.is_some() {
        eprintln!("error: --hanzi is for --kind calligraphy");
        return 2;
    }
    let (params, lib, scenes) = match setup(a) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    };
    let lib = lib.as_ref().unwrap_or_else(|| StrokeLibrary::standard());
    let Some(end) = a.start.checked_add(a.count) else {
        eprintln!("error: --start + --count overflows");
        return 2;
    };
    let d = match Dataset::new(a.seed, a.size, params, lib, &scenes) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    };
    let bar = progress(a);
    let t0 = Instant::now();
    let result = d.write_range_on(a.jobs, &a.out, a.start..end, &|_, _| bar.inc(1));
    bar.finish_and_clear();
    match result {
        Ok(s) => {
            let secs = t0.elapsed().as_secs_f64();
            println!(
                "synth: {} written, {} skipped in {secs:.2} s ({:.2} samples/s) -> {}",
                s.written,
                s.skipped,
                s.written as f64 / secs.max(1e-9),
                a.out.display()
            );
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}
