//! The benchmark's four sets and their samples on disk.
//!
//! | set | what |
//! |---|---|
//! | `calligraphy_distinct` | a character of 4–16 strokes, brush model, 3–5 distinct ink colours |
//! | `calligraphy_one_ink` | the same geometry in one dark ink (±5 levels per stroke) |
//! | `painted_distinct` | layered painter on a procedural scene or a painting crop, 4–7 well-separated colours |
//! | `painted_similar` | the same scenes, palette a narrow ramp (neighbours 7–11 RGB units apart) |
//!
//! Sample `i` of a set is a pure function of (set, `i`, size, seed). On disk, each sample is a
//! folder `<set>_<size>/sample_NNNN/` holding `painting.png` (8-bit sRGB RGB: what a method
//! gets), `truth/` (the true strokes in the stroke-set folder format, full amodal opacities),
//! `background.png` (the paper or canvas alone, 16-bit sRGB) and `sample.json` (what it is).

use std::path::{Path, PathBuf};

use relievo_nodes_image::io::{BitDepth, EncodeOptions, Transfer, encode_png};
use relievo_nodes_strokeset::folder::encode_folder;
use serde::Serialize;

use crate::calligraphy::{Inks, calligraphy};
use crate::compose::Layered;
use crate::hanzi::glyphs;
use crate::painter::{PainterParams, paint};
use crate::rng::Rng;
use crate::scenes::{CROPS, PaletteKind, crop, palette, posterise, procedural};

/// Version of the sample format and renderers: part of every sample's fingerprint, so a
/// change here rebuilds the cached sets.
pub const FORMAT: u32 = 3;

/// Default seed of the benchmark.
pub const DEFAULT_SEED: u64 = 2019;

/// One of the four sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SetKind {
    /// Calligraphy, strokes in 3–5 distinct colours.
    CalligraphyDistinct,
    /// Calligraphy, all strokes in one ink.
    CalligraphyOneInk,
    /// Painted scenes, distinct palette.
    PaintedDistinct,
    /// Painted scenes, similar palette (a narrow ramp).
    PaintedSimilar,
}

impl SetKind {
    /// The four sets in table order.
    pub const ALL: [SetKind; 4] = [
        SetKind::CalligraphyDistinct,
        SetKind::CalligraphyOneInk,
        SetKind::PaintedDistinct,
        SetKind::PaintedSimilar,
    ];

    /// Short name (folder names, `--set`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            SetKind::CalligraphyDistinct => "calligraphy_distinct",
            SetKind::CalligraphyOneInk => "calligraphy_one_ink",
            SetKind::PaintedDistinct => "painted_distinct",
            SetKind::PaintedSimilar => "painted_similar",
        }
    }

    /// What the set is, for tables.
    #[must_use]
    pub fn title(self) -> &'static str {
        match self {
            SetKind::CalligraphyDistinct => "calligraphy, strokes in 3–5 distinct colours",
            SetKind::CalligraphyOneInk => "calligraphy, all strokes in one ink",
            SetKind::PaintedDistinct => "painted scenes, distinct palette",
            SetKind::PaintedSimilar => "painted scenes, similar palette",
        }
    }

    /// The set of a name.
    ///
    /// # Errors
    /// A message listing the names when `s` is none of them.
    pub fn parse(s: &str) -> Result<SetKind, String> {
        SetKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = SetKind::ALL.iter().map(|k| k.name()).collect();
                format!("unknown set `{s}` (expected one of {})", names.join(", "))
            })
    }

    /// Samples per set of `--full` (the hidden benchmark's counts).
    #[must_use]
    pub fn full_count(self) -> usize {
        match self {
            SetKind::CalligraphyDistinct | SetKind::CalligraphyOneInk => 40,
            SetKind::PaintedDistinct | SetKind::PaintedSimilar => 30,
        }
    }
}

/// What a sample is made of, written beside it as `sample.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SampleInfo {
    /// The set.
    pub set: SetKind,
    /// Index in the set.
    pub index: usize,
    /// Side in pixels.
    pub size: usize,
    /// The benchmark's seed.
    pub seed: u64,
    /// Renderer format ([`FORMAT`]).
    pub format: u32,
    /// The character (calligraphy) or the scene (`procedural`, or a crop's name).
    pub source: String,
    /// Number of true strokes.
    pub strokes: usize,
    /// The palette (painted sets) or the inks used (calligraphy), 8-bit sRGB.
    pub colours: Vec<[u8; 3]>,
}

/// Sample `index` of `set` at `size`×`size` pixels for `seed`: its parts and what it is.
#[must_use]
pub fn sample(set: SetKind, index: usize, size: usize, seed: u64) -> (Layered, SampleInfo) {
    let (layered, source) = match set {
        SetKind::CalligraphyDistinct | SetKind::CalligraphyOneInk => {
            let all = glyphs();
            let mut order: Vec<usize> = (0..all.len()).collect();
            Rng::derived(&[seed, 0x91f]).shuffle(&mut order);
            let glyph = &all[order[index % order.len()]];
            let inks = if set == SetKind::CalligraphyDistinct {
                Inks::Distinct
            } else {
                Inks::One
            };
            let geo = Rng::derived(&[seed, 0xca1, index as u64]).next_u64();
            (calligraphy(glyph, inks, geo, size), glyph.ch.to_string())
        }
        SetKind::PaintedDistinct | SetKind::PaintedSimilar => {
            let mut rng = Rng::derived(&[seed, 0x5ce, index as u64]);
            let (src, name) = if index.is_multiple_of(2) {
                (procedural(&mut rng), "procedural".to_string())
            } else {
                let mut order: Vec<usize> = (0..CROPS.len()).collect();
                Rng::derived(&[seed, 0xc2]).shuffle(&mut order);
                let c = order[(index / 2) % order.len()];
                (crop(c), CROPS[c].0.to_string())
            };
            let kind = if set == SetKind::PaintedDistinct {
                PaletteKind::Distinct
            } else {
                PaletteKind::Ramp
            };
            let mut prng = Rng::derived(&[seed, 0x9a1, index as u64, kind as u64]);
            let pal = palette(kind, &mut prng);
            let reference = posterise(&src, pal, name.clone());
            let paint_seed = Rng::derived(&[seed, 0x9a2, index as u64]).next_u64();
            (
                paint(&reference, &PainterParams::default(), paint_seed, size),
                name,
            )
        }
    };
    let mut colours: Vec<[u8; 3]> = Vec::new();
    for s in &layered.strokes {
        if !colours.contains(&s.color) {
            colours.push(s.color);
        }
    }
    let info = SampleInfo {
        set,
        index,
        size,
        seed,
        format: FORMAT,
        source,
        strokes: layered.strokes.len(),
        colours,
    };
    (layered, info)
}

/// Folder name of sample `index`.
#[must_use]
pub fn sample_dir_name(index: usize) -> String {
    format!("sample_{index:04}")
}

/// Folder of `set` at `size` under the sets root.
#[must_use]
pub fn set_dir(root: &Path, set: SetKind, size: usize) -> PathBuf {
    root.join(format!("{}_{size}", set.name()))
}

/// File names inside a sample folder.
pub const PAINTING_FILE: &str = "painting.png";
/// The true strokes' folder.
pub const TRUTH_DIR: &str = "truth";
/// The background alone.
pub const BACKGROUND_FILE: &str = "background.png";
/// What the sample is; written last, so its presence (with the right content) marks a
/// complete sample.
pub const INFO_FILE: &str = "sample.json";

/// Why a sample could not be written.
#[derive(Debug, thiserror::Error)]
pub enum SetError {
    /// A file or folder cannot be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The path.
        path: PathBuf,
        /// The error.
        #[source]
        source: std::io::Error,
    },
    /// A PNG cannot be encoded.
    #[error(transparent)]
    Image(#[from] relievo_nodes_image::io::ImageIoError),
    /// The truth cannot be encoded.
    #[error(transparent)]
    Strokes(#[from] relievo_nodes_strokeset::folder::StrokesIoError),
}

fn info_json(info: &SampleInfo) -> Vec<u8> {
    let mut v = serde_json::to_vec_pretty(info).expect("sample info serialises");
    v.push(b'\n');
    v
}

/// Whether sample `index` of `set` is on disk under `root`, complete, for this size, seed and
/// format (its `sample.json` says so).
#[must_use]
pub fn is_built(root: &Path, set: SetKind, index: usize, size: usize, seed: u64) -> bool {
    let dir = set_dir(root, set, size).join(sample_dir_name(index));
    let Ok(bytes) = std::fs::read(dir.join(INFO_FILE)) else {
        return false;
    };
    let Ok(v) = serde_json::from_slice::<serde_json::Value>(&bytes) else {
        return false;
    };
    v["format"] == FORMAT && v["seed"] == seed && v["size"] == size && v["index"] == index
}

/// The files of a sample folder: `(name, bytes)`, `sample.json` last.
///
/// # Errors
/// When a PNG or the truth cannot be encoded.
pub fn encode_sample(
    layered: &Layered,
    info: &SampleInfo,
) -> Result<Vec<(String, Vec<u8>)>, SetError> {
    let truth = layered.truth();
    let mut files: Vec<(String, Vec<u8>)> = encode_folder(&truth)?
        .into_iter()
        .map(|(n, b)| (format!("{TRUTH_DIR}/{n}"), b))
        .collect();
    files.push((
        PAINTING_FILE.to_string(),
        encode_png(&truth.painting, &EncodeOptions::default())?,
    ));
    files.push((
        BACKGROUND_FILE.to_string(),
        encode_png(
            &layered.background,
            &EncodeOptions {
                bit_depth: BitDepth::Sixteen,
                transfer: Transfer::Srgb,
            },
        )?,
    ));
    files.push((INFO_FILE.to_string(), info_json(info)));
    Ok(files)
}

/// Writes sample `index` of `set` under `root` unless it is already there
/// ([`is_built`]); returns whether it was written. The sample is rendered and written into
/// a temporary folder beside its place, which is then renamed into place, so a killed run
/// leaves no half sample.
///
/// # Errors
/// When a file cannot be encoded or written.
pub fn build_sample(
    root: &Path,
    set: SetKind,
    index: usize,
    size: usize,
    seed: u64,
) -> Result<bool, SetError> {
    if is_built(root, set, index, size, seed) {
        return Ok(false);
    }
    let parent = set_dir(root, set, size);
    let dir = parent.join(sample_dir_name(index));
    let tmp = parent.join(format!(
        ".tmp-{}-{}",
        sample_dir_name(index),
        std::process::id()
    ));
    let werr = |path: &Path| {
        let path = path.to_owned();
        move |source| SetError::Write { path, source }
    };
    let (layered, info) = sample(set, index, size, seed);
    let files = encode_sample(&layered, &info)?;
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(tmp.join(TRUTH_DIR)).map_err(werr(&tmp))?;
    for (name, bytes) in files {
        let p = tmp.join(name);
        std::fs::write(&p, bytes).map_err(werr(&p))?;
    }
    if dir.exists() {
        std::fs::remove_dir_all(&dir).map_err(werr(&dir))?;
    }
    std::fs::rename(&tmp, &dir).map_err(werr(&dir))?;
    Ok(true)
}
