//! Training paintings like the ones DStroke meets: calligraphy written with a brush model and
//! scenes painted by a layered painter — the renderers of the stroke benchmark
//! (`relievo-nodes-strokebench`), on other sources (characters the benchmark does not use,
//! procedural scenes) and other seeds — with stroke edge maps whose edges are stroke
//! boundaries only.
//!
//! # The target edge map
//! A benchmark stroke's opacity carries its brush texture: bristle streaks, dry-brush gaps,
//! opacity falling along the stroke. Its *shape* — what a person marks as the stroke — is
//! [`marked_shape`]: the pixels above [`SHAPE_ALPHA`] with gaps narrower than about
//! `2·radius` closed and holes filled. The label map of the shapes (each pixel to the topmost
//! stroke whose shape holds it) gives the edge map exactly as `relievo synth` does
//! ([`relievo_nodes_synth::edge_map`]): the texture inside a stroke is in the painting but
//! never an edge of the target.
//!
//! # Sample folders
//! Sample `i` goes to `OUT/{i:05}/`: a stroke-set folder of the true strokes (the full,
//! amodal, textured opacities, as the benchmark scores them: `manifest.json`,
//! `stroke_*.png`, `labels.png`, `painting.png`) with `edges.png` (8-bit, 0 or 255) and
//! `sample.json` beside it — what `relievo train-edges` reads. Every sample is a pure
//! function of (kind, index, size, seed, characters); folders are written atomically and a
//! re-run skips those already complete.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;
use relievo_nodes_image::io::{BitDepth, EncodeOptions, Transfer, encode_png};
use relievo_nodes_strokebench::Layered;
use relievo_nodes_strokebench::calligraphy::{Inks, calligraphy};
use relievo_nodes_strokebench::hanzi::{Glyph, GlyphStroke, parse_path};
use relievo_nodes_strokebench::painter::{PainterParams, paint};
use relievo_nodes_strokebench::rng::Rng;
use relievo_nodes_strokebench::scenes::{PaletteKind, palette, posterise, procedural};
use relievo_nodes_strokeset::folder::encode_folder;
use relievo_types::{Image, StrokeSet};
use serde::{Deserialize, Serialize};

use crate::EdgeNetError;

/// Opacity above which a pixel can be in a stroke's [`marked_shape`]: low enough that
/// bristle streaks and the faint end of a stroke are inside it.
pub const SHAPE_ALPHA: f32 = 0.2;

/// Version of the training sample format and renderers' use: a folder of another format is
/// rewritten by a re-run.
pub const FORMAT: u32 = 1;

/// Which painter makes a training sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrainKind {
    /// A character written stroke by stroke with the ink brush model on mottled paper, half
    /// of the samples in one ink, half in 3–5 distinct inks.
    Calligraphy,
    /// A procedural scene painted by the layered painter with real brush tips, half of the
    /// samples with a distinct palette, half with a narrow ramp.
    Painted,
}

/// What a training sample is, written beside it as `sample.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainInfo {
    /// [`FORMAT`].
    pub format: u32,
    /// The painter.
    pub kind: TrainKind,
    /// Index in the data set.
    pub index: u64,
    /// Seed of the data set.
    pub seed: u64,
    /// Side in pixels.
    pub size: usize,
    /// The character, or `procedural`.
    pub source: String,
    /// `one_ink`, `distinct`, `distinct_palette` or `ramp_palette`.
    pub colours: String,
    /// True strokes.
    pub strokes: usize,
    /// Closing radius of the marked shapes, pixels.
    pub shape_radius: usize,
}

#[derive(Deserialize)]
struct RawGlyph {
    #[serde(rename = "char")]
    ch: String,
    strokes: Vec<String>,
    medians: Vec<Vec<[f32; 2]>>,
}

/// Loads characters in the format of `data/hanzi/strokes.json` (hanzi-writer-data objects
/// `{"char", "strokes": [SVG path…], "medians": [[[x, y]…]…]}` in a 1024-unit em square,
/// y up): a JSON array, or one object per line.
///
/// # Errors
/// [`EdgeNetError::Io`] when the file cannot be read, [`EdgeNetError::Config`] naming the
/// line of a bad object, or when there is none.
pub fn load_glyphs(path: &Path) -> Result<Vec<Glyph>, EdgeNetError> {
    let text = std::fs::read_to_string(path).map_err(|e| EdgeNetError::io(path, e))?;
    let raws: Vec<(usize, RawGlyph)> = if text.trim_start().starts_with('[') {
        serde_json::from_str::<Vec<RawGlyph>>(&text)
            .map_err(|e| EdgeNetError::Config(format!("{}: {e}", path.display())))?
            .into_iter()
            .enumerate()
            .collect()
    } else {
        text.lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
            .map(|(i, l)| {
                serde_json::from_str::<RawGlyph>(l.trim().trim_end_matches(','))
                    .map(|g| (i, g))
                    .map_err(|e| EdgeNetError::Config(format!("{}:{}: {e}", path.display(), i + 1)))
            })
            .collect::<Result<_, _>>()?
    };
    // hanzi-writer's em box: 1024 units, y up, top at 900.
    let unit = |[x, y]: [f32; 2]| [x / 1024.0, (900.0 - y) / 1024.0];
    let glyphs: Vec<Glyph> = raws
        .into_iter()
        .map(|(i, r)| {
            let strokes = r
                .strokes
                .iter()
                .zip(&r.medians)
                .map(|(d, m)| {
                    Ok(GlyphStroke {
                        // `parse_path` maps to unit coordinates itself.
                        outline: parse_path(d)?,
                        median: m.iter().map(|&p| unit(p)).collect(),
                    })
                })
                .collect::<Result<Vec<_>, String>>()
                .map_err(|e| EdgeNetError::Config(format!("{}:{}: {e}", path.display(), i + 1)))?;
            Ok(Glyph {
                ch: r.ch.chars().next().unwrap_or('?'),
                strokes,
            })
        })
        .collect::<Result<_, EdgeNetError>>()?;
    if glyphs.is_empty() {
        return Err(EdgeNetError::Config(format!(
            "{}: no characters",
            path.display()
        )));
    }
    Ok(glyphs)
}

/// The shape a person would mark of a stroke opacity `alpha` (row-major, `w` wide): the
/// pixels above [`SHAPE_ALPHA`], closed by a disc of `radius` pixels (gaps up to about
/// `2·radius` wide bridged), holes filled. Returns the mask over the box grown by `radius` on
/// every side (`(w + 2r) × (h + 2r)`, the box's pixel `(0, 0)` at `(r, r)`).
#[must_use]
pub fn marked_shape(alpha: &[f32], w: usize, radius: usize) -> Vec<bool> {
    let h = alpha.len() / w.max(1);
    let r = radius;
    let (pw, ph) = (w + 2 * r, h + 2 * r);
    let mut m = vec![false; pw * ph];
    for y in 0..h {
        for x in 0..w {
            m[(y + r) * pw + x + r] = alpha[y * w + x] > SHAPE_ALPHA;
        }
    }
    if r > 0 {
        let disc: Vec<(isize, isize)> = (-(r as isize)..=r as isize)
            .flat_map(|dy| (-(r as isize)..=r as isize).map(move |dx| (dx, dy)))
            .filter(|&(dx, dy)| dx * dx + dy * dy <= (r * r) as isize)
            .collect();
        let morph = |src: &[bool], grow: bool| -> Vec<bool> {
            (0..pw * ph)
                .map(|i| {
                    let (x, y) = ((i % pw) as isize, (i / pw) as isize);
                    let hit = |&(dx, dy): &(isize, isize)| {
                        let (xx, yy) = (x + dx, y + dy);
                        xx >= 0
                            && yy >= 0
                            && (xx as usize) < pw
                            && (yy as usize) < ph
                            && src[yy as usize * pw + xx as usize]
                    };
                    if grow {
                        disc.iter().any(hit)
                    } else {
                        disc.iter().all(hit)
                    }
                })
                .collect()
        };
        let dilated = morph(&m, true);
        m = morph(&dilated, false);
    }
    // Fill holes: what the outside cannot reach (4-connected) is inside.
    let mut outside = vec![false; pw * ph];
    let mut stack: Vec<usize> = (0..pw * ph)
        .filter(|&i| {
            let (x, y) = (i % pw, i / pw);
            (x == 0 || y == 0 || x + 1 == pw || y + 1 == ph) && !m[i]
        })
        .collect();
    for &i in &stack {
        outside[i] = true;
    }
    while let Some(i) = stack.pop() {
        let (x, y) = (i % pw, i / pw);
        for j in [
            (x > 0).then(|| i - 1),
            (x + 1 < pw).then(|| i + 1),
            (y > 0).then(|| i - pw),
            (y + 1 < ph).then(|| i + pw),
        ]
        .into_iter()
        .flatten()
        {
            if !m[j] && !outside[j] {
                outside[j] = true;
                stack.push(j);
            }
        }
    }
    outside.iter().map(|&o| !o).collect()
}

/// The label map of the strokes' [`marked_shape`]s: each pixel carries the id of the topmost
/// stroke (the last in `truth.strokes`) whose shape holds it, 0 where none does.
#[must_use]
pub fn shape_labels(truth: &StrokeSet, radius: usize) -> Vec<u32> {
    let (w, h) = (truth.width as usize, truth.height as usize);
    let mut labels = vec![0u32; w * h];
    for s in &truth.strokes {
        let [x0, y0, x1, _] = s.bbox.map(|v| v as usize);
        let bw = x1 - x0;
        if bw == 0 {
            continue;
        }
        let mask = marked_shape(&s.alpha, bw, radius);
        let pw = bw + 2 * radius;
        for (k, &inside) in mask.iter().enumerate() {
            if !inside {
                continue;
            }
            let (x, y) = (
                (x0 + k % pw) as isize - radius as isize,
                (y0 + k / pw) as isize - radius as isize,
            );
            if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
                labels[y as usize * w + x as usize] = s.id;
            }
        }
    }
    labels
}

/// Closing radius of the marked shapes at `size` pixels: 2 at 256, 3 at 512 (the textures
/// scale with the painting).
#[must_use]
pub fn shape_radius(size: usize) -> usize {
    size.div_ceil(200).max(1)
}

/// Training sample `index` of data set `seed`: the painting's parts and what it is.
/// Calligraphy draws a character from `glyphs` (required for that kind).
///
/// # Errors
/// [`EdgeNetError::Config`] for calligraphy without characters.
pub fn train_sample(
    kind: TrainKind,
    index: u64,
    seed: u64,
    size: usize,
    glyphs: &[Glyph],
) -> Result<(Layered, TrainInfo), EdgeNetError> {
    let mut rng = Rng::derived(&[seed, 0x7a1_0000 + kind as u64, index]);
    let (layered, source, colours) = match kind {
        TrainKind::Calligraphy => {
            if glyphs.is_empty() {
                return Err(EdgeNetError::Config(
                    "calligraphy training samples need characters (--hanzi FILE)".into(),
                ));
            }
            let g = &glyphs[rng.below(glyphs.len())];
            let one = rng.chance(0.5);
            let inks = if one { Inks::One } else { Inks::Distinct };
            let l = calligraphy(g, inks, rng.next_u64(), size);
            (
                l,
                g.ch.to_string(),
                if one { "one_ink" } else { "distinct" },
            )
        }
        TrainKind::Painted => {
            let src = procedural(&mut rng);
            let ramp = rng.chance(0.5);
            let pk = if ramp {
                PaletteKind::Ramp
            } else {
                PaletteKind::Distinct
            };
            let pal = palette(pk, &mut rng);
            let reference = posterise(&src, pal, "procedural".into());
            let l = paint(&reference, &PainterParams::default(), rng.next_u64(), size);
            (
                l,
                "procedural".to_string(),
                if ramp {
                    "ramp_palette"
                } else {
                    "distinct_palette"
                },
            )
        }
    };
    let info = TrainInfo {
        format: FORMAT,
        kind,
        index,
        seed,
        size,
        source,
        colours: colours.into(),
        strokes: layered.strokes.len(),
        shape_radius: shape_radius(size),
    };
    Ok((layered, info))
}

/// The files of a training sample folder, `(name, bytes)`, `sample.json` last (see the
/// [module documentation](self)).
///
/// # Errors
/// When a PNG or the stroke set cannot be encoded.
pub fn encode_train_sample(
    layered: &Layered,
    info: &TrainInfo,
) -> Result<Vec<(String, Vec<u8>)>, EdgeNetError> {
    let truth = layered.truth();
    let (w, h) = (truth.width as usize, truth.height as usize);
    let labels = shape_labels(&truth, info.shape_radius);
    let edges = Image::from_vec(w, h, 1, relievo_nodes_synth::edge_map(&labels, w, h))
        .map_err(|e| EdgeNetError::Image(e.to_string()))?;
    let mut files = encode_folder(&truth).map_err(|e| EdgeNetError::Image(e.to_string()))?;
    // The stroke folder's painting is 16-bit; the benchmark shows methods 8-bit paintings.
    let painting = encode_png(&truth.painting, &EncodeOptions::default())
        .map_err(|e| EdgeNetError::Image(e.to_string()))?;
    for f in &mut files {
        if f.0 == "painting.png" {
            f.1.clone_from(&painting);
        }
    }
    let lin8 = EncodeOptions {
        bit_depth: BitDepth::Eight,
        transfer: Transfer::Linear,
    };
    files.push((
        "edges.png".into(),
        encode_png(&edges, &lin8).map_err(|e| EdgeNetError::Image(e.to_string()))?,
    ));
    let mut json = serde_json::to_vec_pretty(info).expect("plain data serialises");
    json.push(b'\n');
    files.push(("sample.json".into(), json));
    Ok(files)
}

static TEMP: AtomicU64 = AtomicU64::new(0);

/// Writes training samples `range` of `kind` into `out` (`OUT/{i:05}/`, in parallel; the
/// same bytes at any thread count), skipping folders whose `sample.json` already records
/// the same sample. `done` is called after each sample. Returns how many were written.
///
/// # Errors
/// The first failure, naming the file.
pub fn write_train_range(
    out: &Path,
    kind: TrainKind,
    range: std::ops::Range<u64>,
    seed: u64,
    size: usize,
    glyphs: &[Glyph],
    done: &(dyn Fn() + Sync),
) -> Result<usize, EdgeNetError> {
    std::fs::create_dir_all(out).map_err(|e| EdgeNetError::io(out, e))?;
    let written: Result<Vec<bool>, EdgeNetError> = range
        .into_par_iter()
        .map(|i| {
            let dir = out.join(format!("{i:05}"));
            let r = write_one(&dir, kind, i, seed, size, glyphs);
            done();
            r
        })
        .collect();
    Ok(written?.into_iter().filter(|&w| w).count())
}

fn write_one(
    dir: &Path,
    kind: TrainKind,
    index: u64,
    seed: u64,
    size: usize,
    glyphs: &[Glyph],
) -> Result<bool, EdgeNetError> {
    let info_path = dir.join("sample.json");
    if let Ok(bytes) = std::fs::read(&info_path)
        && let Ok(old) = serde_json::from_slice::<TrainInfo>(&bytes)
        && (old.format, old.kind, old.index, old.seed, old.size)
            == (FORMAT, kind, index, seed, size)
    {
        return Ok(false);
    }
    let (layered, info) = train_sample(kind, index, seed, size, glyphs)?;
    let files = encode_train_sample(&layered, &info)?;
    let parent = dir.parent().unwrap_or(Path::new("."));
    let tmp: PathBuf = parent.join(format!(
        ".tmp-train-{}-{}",
        std::process::id(),
        TEMP.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&tmp).map_err(|e| EdgeNetError::io(&tmp, e))?;
    for (name, bytes) in files {
        let p = tmp.join(name);
        std::fs::write(&p, bytes).map_err(|e| EdgeNetError::io(&p, e))?;
    }
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(|e| EdgeNetError::io(dir, e))?;
    }
    std::fs::rename(&tmp, dir).map_err(|e| EdgeNetError::io(dir, e))?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_marked_shape_closes_gaps_and_fills_holes() {
        // A 12x5 bar with a hole in the middle and a one-pixel streak gap across it.
        let (w, h) = (12, 5);
        let mut a = vec![0.9f32; w * h];
        a[2 * w + 3] = 0.0; // hole
        for y in 0..h {
            a[y * w + 8] = 0.1; // a gap across the whole bar
        }
        let m = marked_shape(&a, w, 1);
        let pw = w + 2;
        for y in 0..h {
            for x in 0..w {
                // The gap is closed inside the bar (its two end pixels are notches).
                let notch = x == 8 && (y == 0 || y + 1 == h);
                assert_eq!(m[(y + 1) * pw + x + 1], !notch, "({x},{y})");
            }
        }
        // Without closing the gap stays.
        let m0 = marked_shape(&a, w, 0);
        assert!(!m0[2 * w + 8]);
        assert!(m0[2 * w + 3], "holes are filled");
    }

    #[test]
    fn shape_labels_give_the_topmost_shape() {
        let mk = |id: u32, bbox: [u32; 4]| relievo_types::Stroke {
            id,
            layer: id - 1,
            color: [0, 0, 0],
            bbox,
            alpha: vec![1.0; ((bbox[2] - bbox[0]) * (bbox[3] - bbox[1])) as usize],
        };
        let set = StrokeSet {
            width: 8,
            height: 4,
            strokes: vec![mk(1, [0, 0, 5, 4]), mk(2, [3, 0, 8, 4])],
            labels: vec![0; 32],
            painting: Image::filled(8, 4, 3, 0.5),
        };
        let l = shape_labels(&set, 1);
        assert_eq!(&l[..8], &[1, 1, 1, 2, 2, 2, 2, 2]);
    }
}
