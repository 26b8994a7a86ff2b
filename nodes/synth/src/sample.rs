//! One training sample: Algorithm 2 end to end, and writing its images.

use std::io;
use std::path::Path;

use relievo_nodes_image::io::{BitDepth, EncodeOptions, Transfer, encode_png};
use relievo_nodes_strokeset::folder::encode_folder;
use relievo_types::{Image, Stroke, StrokeSet};
use serde::{Deserialize, Serialize};

use crate::SynthError;
use crate::augment::{Warp, photometric};
use crate::library::StrokeLibrary;
use crate::paint::{PaintParams, PaintStats, paint_strokes};
use crate::render::{normalise, random_light, render};
use crate::rng::{Rng, derive_seed, stream};
use crate::scenes::{Scenes, to_rgb};
use crate::truth::{edges, marked_strokes, replay_marked};

/// Where a data-set sample came from: everything its bytes depend on. Recorded in its
/// `sample.json`; a re-run skips a folder whose origin is the one it would write.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Origin {
    /// [`crate::dataset::FORMAT`].
    pub format: u32,
    /// Seed of the data set.
    pub seed: u64,
    /// Index of the sample in the data set.
    pub index: u64,
    /// Side of the (square) scene, pixels.
    pub size: usize,
    /// [`StrokeLibrary::fingerprint`], hexadecimal.
    pub library: String,
    /// [`Scenes::fingerprint`], hexadecimal.
    pub scenes: String,
    /// The painting parameters.
    pub params: PaintParams,
}

/// A synthetic painting with its exact ground truth (the outputs of Algorithm 2, after line 21).
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The painting a network sees: the canvas lit from its height map, then photometrically
    /// augmented (noise, salt and pepper, hue). Linear RGB.
    pub painting: Image,
    /// The canvas `C`: the strokes composited over white, before lighting and photometric
    /// augmentation (after geometric augmentation). Linear RGB.
    pub canvas: Image,
    /// The edge map `E`: 1 on the visible boundaries of the strokes' hard masks, else 0.
    /// One channel.
    pub edges: Image,
    /// The height map `H`, in stroke thicknesses (one stroke adds its alpha). One channel.
    pub height: Image,
    /// The strokes in paint order, with their full alphas (before later strokes covered
    /// them), colours and the hard label map; `truth.painting` is [`Self::painting`].
    /// A stroke's id is its paint order from 1 and `layer` is its paint order from 0.
    /// Strokes fully hidden by later ones are kept (they are needed to reproduce the
    /// canvas); their label area is 0. With [`PaintParams::min_visible`] the strokes less
    /// visible than that are left out (ids then count the strokes kept, `layer` is still the
    /// paint order), and with [`PaintParams::texture`] a stroke's alpha is its shape, without
    /// the texture the canvas was painted with.
    pub truth: StrokeSet,
    /// What the painting loop did.
    pub stats: PaintStats,
    /// Direction towards the light used for rendering.
    pub light: [f32; 3],
    /// Where the scene came from (`"input"` for [`paint`]).
    pub scene: String,
}

/// Clean linear RGB samples of a scene: NaN → 0, clamped to `[0, 1]`.
fn scene_samples(scene: &Image) -> Vec<f32> {
    to_rgb(scene)
        .as_slice()
        .iter()
        .map(|&v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) })
        .collect()
}

fn image(w: usize, h: usize, c: usize, data: Vec<f32>) -> Image {
    Image::from_vec(w, h, c, data).expect("sizes are consistent by construction")
}

/// Paints `scene` (Algorithm 2): the painting loop (lines 1–20), geometric augmentation, the
/// replay of the kept strokes into canvas, labels, edges and heights, rendering under a light
/// (line 21), photometric augmentation. Every random choice derives from `seed`.
///
/// The scene may have any channel count: grey is replicated to RGB, alpha is dropped; values
/// are clamped to `[0, 1]`.
///
/// # Errors
/// [`SynthError::EmptyLibrary`] and [`SynthError::Params`].
pub fn paint(
    scene: &Image,
    lib: &StrokeLibrary,
    params: &PaintParams,
    seed: u64,
) -> Result<Sample, SynthError> {
    params.validate()?;
    if lib.is_empty() {
        return Err(SynthError::EmptyLibrary);
    }
    let (w, h) = (scene.width(), scene.height());
    if u32::try_from(w).is_err() || u32::try_from(h).is_err() {
        return Err(SynthError::Params(format!("scene of {w}x{h} is too large")));
    }
    let samples = scene_samples(scene);
    let mut rng = Rng::derived(&[seed, stream::PAINT]);
    let (strokes, stats) = paint_strokes(&samples, w, h, lib, params, &mut rng);

    let aug = &params.augment;
    let (strokes, w, h) = if aug.enabled {
        let warp = Warp::draw(aug, &mut Rng::derived(&[seed, stream::GEOMETRY]), w, h);
        let (dw, dh) = warp.size();
        (warp.apply(&strokes), dw, dh)
    } else {
        (strokes, w, h)
    };
    if u32::try_from(strokes.len()).is_err() {
        return Err(SynthError::Params("too many strokes for u32 ids".into()));
    }
    let marked = marked_strokes(&strokes, w, h, params.min_visible);
    let mut r = replay_marked(&strokes, w, h, &marked);
    // Truth ids: the marked strokes numbered from 1 in paint order.
    let mut new_id = vec![0u32; strokes.len() + 1];
    let mut next = 0u32;
    for (k, &m) in marked.iter().enumerate() {
        if m {
            next += 1;
            new_id[k + 1] = next;
        }
    }
    for l in &mut r.labels {
        *l = new_id[*l as usize];
    }
    let e = edges(&r.labels, w, h);
    let light = match params.light {
        Some(l) => normalise(l),
        None => random_light(&mut Rng::derived(&[seed, stream::LIGHT])),
    };
    let mut lit = render(
        &r.canvas,
        &r.height,
        w,
        h,
        light,
        params.relief,
        params.ambient,
    );
    if aug.enabled {
        photometric(&mut lit, aug, &mut Rng::derived(&[seed, stream::PHOTO]));
    }

    let painting = image(w, h, 3, lit);
    let truth = StrokeSet {
        width: w as u32,
        height: h as u32,
        strokes: strokes
            .into_iter()
            .enumerate()
            .filter(|(k, _)| marked[*k])
            .map(|(k, s)| Stroke {
                id: new_id[k + 1],
                layer: k as u32,
                color: s.color,
                bbox: s.bbox.map(|v| v as u32),
                alpha: s.alpha,
            })
            .collect(),
        labels: r.labels,
        painting: painting.clone(),
    };
    debug_assert!(truth.validate().is_ok(), "{:?}", truth.validate());
    Ok(Sample {
        painting,
        canvas: image(w, h, 3, r.canvas),
        edges: image(w, h, 1, e),
        height: image(w, h, 1, r.height),
        truth,
        stats,
        light,
        scene: "input".to_owned(),
    })
}

/// Sample `index` of the data set `seed`, `size × size` pixels, with default
/// [`PaintParams`]: see [`sample_with`].
///
/// # Errors
/// Those of [`sample_with`].
pub fn sample(
    index: u64,
    seed: u64,
    size: usize,
    lib: &StrokeLibrary,
    scenes: &Scenes,
) -> Result<Sample, SynthError> {
    sample_with(index, seed, size, lib, scenes, &PaintParams::default())
}

/// Sample `index` of the data set `seed`: a scene drawn from `scenes` (a random crop of an
/// image, or a procedural scene), resampled to `size × size`, then [`paint`]ed. Everything
/// derives from `(seed, index)` only, so a batch is the same bytes whatever the order or the
/// number of threads that make it.
///
/// # Errors
/// [`SynthError::Size`] when `size` is 0, and those of [`paint`].
pub fn sample_with(
    index: u64,
    seed: u64,
    size: usize,
    lib: &StrokeLibrary,
    scenes: &Scenes,
    params: &PaintParams,
) -> Result<Sample, SynthError> {
    if size == 0 {
        return Err(SynthError::Size(size));
    }
    params.validate()?;
    if lib.is_empty() {
        return Err(SynthError::EmptyLibrary);
    }
    let (name, scene) = scenes.draw(&mut Rng::derived(&[seed, index, stream::SCENE]), size)?;
    let mut s = paint(&scene, lib, params, derive_seed(&[seed, index]))?;
    s.scene = name;
    Ok(s)
}

/// Name of the file that describes a sample folder (height scale, light, statistics, scene
/// and, for a data-set sample, its [`Origin`]).
pub const SAMPLE_FILE: &str = "sample.json";
/// Name of the canvas file (the strokes composited over white, before lighting).
pub const CANVAS_FILE: &str = "canvas.png";
/// Name of the edge map file.
pub const EDGES_FILE: &str = "edges.png";
/// Name of the height map file.
pub const HEIGHT_FILE: &str = "height.png";

/// Contents of `sample.json`.
#[derive(Serialize)]
struct SampleInfo<'a> {
    /// `height = png_code / 65535 · height_scale`.
    height_scale: f32,
    height_unit: &'static str,
    light: [f32; 3],
    stats: PaintStats,
    scene: &'a str,
    origin: Option<&'a Origin>,
}

/// The files of a sample folder, `(name, bytes)`, in writing order:
///
/// | file | content |
/// |---|---|
/// | `canvas.png` | the canvas `C` before lighting (8-bit sRGB) |
/// | `edges.png` | the edge map `E` (8-bit grey, linear: 0 or 255) |
/// | `height.png` | the height map `H` divided by its maximum (16-bit grey, linear) |
/// | `stroke_00001.png` …, `labels.png`, `painting.png`, `overlay.png`, `manifest.json` | the ground-truth stroke set in the stroke-set folder format of `relievo-nodes-strokes` (`painting.png` is the lit, augmented painting, 16-bit sRGB) |
/// | `sample.json` | `height_scale` (multiply the normalised height by it to get stroke thicknesses), the light, the painting statistics, the scene and `origin` |
///
/// So a sample folder is a stroke-set folder (`strokes.load`, `relievo eval` read it) with
/// the other maps of Algorithm 2 beside it. Deterministic: the same sample gives the same
/// bytes.
///
/// # Errors
/// [`SynthError::Image`] when encoding fails, [`SynthError::Strokes`] when the stroke set
/// cannot be written (more than 65535 strokes).
pub fn encode_sample(
    sample: &Sample,
    origin: Option<&Origin>,
) -> Result<Vec<(String, Vec<u8>)>, SynthError> {
    let srgb8 = EncodeOptions::default();
    let lin8 = EncodeOptions {
        bit_depth: BitDepth::Eight,
        transfer: Transfer::Linear,
    };
    let lin16 = EncodeOptions {
        bit_depth: BitDepth::Sixteen,
        transfer: Transfer::Linear,
    };
    let hmax = sample
        .height
        .as_slice()
        .iter()
        .copied()
        .fold(0.0f32, f32::max);
    let scale = if hmax > 0.0 { hmax } else { 1.0 };
    let normalised = image(
        sample.height.width(),
        sample.height.height(),
        1,
        sample.height.as_slice().iter().map(|v| v / scale).collect(),
    );
    let mut files = vec![
        (CANVAS_FILE.to_owned(), encode_png(&sample.canvas, &srgb8)?),
        (EDGES_FILE.to_owned(), encode_png(&sample.edges, &lin8)?),
        (HEIGHT_FILE.to_owned(), encode_png(&normalised, &lin16)?),
    ];
    files.extend(encode_folder(&sample.truth)?);
    let info = SampleInfo {
        height_scale: scale,
        height_unit: "stroke thickness (one stroke adds its alpha)",
        light: sample.light,
        stats: sample.stats,
        scene: &sample.scene,
        origin,
    };
    let mut json = serde_json::to_vec_pretty(&info).expect("plain data serialises");
    json.push(b'\n');
    files.push((SAMPLE_FILE.to_owned(), json));
    Ok(files)
}

/// Writes the files of [`encode_sample`] into `dir` through `write`, called once per file
/// with its full path and bytes (so that a caller can route writes through its own atomic
/// writer).
///
/// # Errors
/// Those of [`encode_sample`] (nothing is written then), and [`SynthError::Write`] naming the
/// file when `write` fails.
pub fn write_sample(
    sample: &Sample,
    origin: Option<&Origin>,
    dir: &Path,
    write: &mut dyn FnMut(&Path, &[u8]) -> io::Result<()>,
) -> Result<(), SynthError> {
    for (name, bytes) in encode_sample(sample, origin)? {
        let path = dir.join(name);
        write(&path, &bytes).map_err(|source| SynthError::Write { path, source })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lib() -> StrokeLibrary {
        StrokeLibrary::procedural(2, 6, (8, 16))
    }

    #[test]
    fn an_empty_library_is_an_error() {
        let scene = Image::filled(8, 8, 3, 0.5);
        let r = paint(&scene, &StrokeLibrary::new(), &PaintParams::default(), 0);
        assert!(matches!(r, Err(SynthError::EmptyLibrary)));
    }

    #[test]
    fn a_sample_of_size_zero_is_an_error() {
        let r = sample(0, 0, 0, &lib(), &Scenes::procedural_only());
        assert!(matches!(r, Err(SynthError::Size(0))));
    }

    #[test]
    fn bad_parameters_are_an_error_not_a_panic() {
        let p = PaintParams {
            ambient: -1.0,
            ..PaintParams::default()
        };
        let r = paint(&Image::filled(8, 8, 3, 0.5), &lib(), &p, 0);
        assert!(matches!(r, Err(SynthError::Params(_))));
    }

    #[test]
    fn a_sample_is_a_function_of_seed_and_index() {
        let scenes = Scenes::procedural_only();
        let a = sample(3, 1, 24, &lib(), &scenes).unwrap();
        assert_eq!(a, sample(3, 1, 24, &lib(), &scenes).unwrap());
        assert_ne!(
            a.painting,
            sample(4, 1, 24, &lib(), &scenes).unwrap().painting
        );
        assert_ne!(
            a.painting,
            sample(3, 2, 24, &lib(), &scenes).unwrap().painting
        );
    }

    #[test]
    fn without_augmentation_every_kept_stroke_is_in_the_truth() {
        let p = PaintParams {
            augment: crate::AugmentParams::off(),
            ..PaintParams::default()
        };
        let s = sample_with(0, 5, 32, &lib(), &Scenes::procedural_only(), &p).unwrap();
        assert_eq!(s.truth.strokes.len(), s.stats.strokes);
        let ids: Vec<u32> = s.truth.strokes.iter().map(|t| t.id).collect();
        assert_eq!(ids, (1..=s.stats.strokes as u32).collect::<Vec<_>>());
    }

    #[test]
    fn the_sample_files_are_a_stroke_set_folder_plus_the_maps() {
        let s = sample(0, 0, 24, &lib(), &Scenes::procedural_only()).unwrap();
        let files = encode_sample(&s, None).unwrap();
        let names: Vec<&str> = files.iter().map(|f| f.0.as_str()).collect();
        for n in [
            CANVAS_FILE,
            EDGES_FILE,
            HEIGHT_FILE,
            "manifest.json",
            "labels.png",
            "painting.png",
            "stroke_00001.png",
            SAMPLE_FILE,
        ] {
            assert!(names.contains(&n), "{n} missing from {names:?}");
        }
        assert_eq!(names.last(), Some(&SAMPLE_FILE));
    }

    #[test]
    fn the_height_png_is_16_bit() {
        let s = sample(0, 0, 24, &lib(), &Scenes::procedural_only()).unwrap();
        let files = encode_sample(&s, None).unwrap();
        let png = &files.iter().find(|f| f.0 == HEIGHT_FILE).unwrap().1;
        // IHDR bit depth is byte 24 of a PNG.
        assert_eq!(png[24], 16);
    }
}
