//! Writing a [`StrokeSet`] to a folder and reading it back.
//!
//! # Layout
//!
//! | file | content |
//! |---|---|
//! | `manifest.json` | `{"width": W, "height": H, "strokes": [{"id", "layer", "color": [r, g, b], "bbox": [x0, y0, x1, y1], "area"}, …]}` |
//! | `stroke_00001.png` … | one per stroke, named by its id on 5 digits ([`stroke_file_name`]) |
//! | `labels.png` | the hard label map |
//! | `painting.png` | the painting |
//! | `overlay.png` | the strokes in distinct colours over the painting, for people ([`crate::overlay`]) |
//!
//! - **`manifest.json`** lists the strokes in paint order (the order of
//!   [`StrokeSet::strokes`]), keys in the order above, written by `serde_json`'s pretty printer
//!   with a final newline. `bbox` is `[x0, y0, x1, y1]` with `x1`, `y1` exclusive; `area` is
//!   the stroke's hard-mask pixel count (`labels == id`, see [`StrokeSet::areas`]); `color` is
//!   sRGB 0–255. The manifest is authoritative for every stroke attribute except the alpha.
//! - **`stroke_NNNNN.png`**: the stroke's bounding box as a **16-bit RGBA** PNG written with a
//!   **linear** transfer: R, G, B hold the stroke colour as `code × 257` (so an 8-bit viewer
//!   sees the colour itself) and A holds the soft opacity `round(α · 65535)`. On loading, only
//!   the alpha channel is read (the colour comes from the manifest); 8- and 16-bit files,
//!   grey + alpha or RGBA, are accepted, the opacity becoming `k / 255` or `k / 65535`.
//! - **`labels.png`**: **16-bit grey**, one sample per pixel: 0 where no stroke owns the
//!   pixel, else the owning stroke's id. Ids above [`MAX_STROKE_ID`] (65535) cannot be saved.
//!   8-bit grey is accepted on loading.
//! - **`painting.png`**: **16-bit, sRGB-encoded**, with the painting's own channels (grey,
//!   grey + alpha, RGB or RGBA). 16 bits keep paintings that came from 8-bit sRGB files
//!   exactly (code `k` is stored as `257 k`, which decodes to the same linear value) and keep
//!   synthetic linear paintings to within half a 16-bit sRGB step.
//! - **`overlay.png`**: 8-bit sRGB RGB ([`crate::overlay::overlay`] over the saved painting);
//!   never read back.
//!
//! # Precision and round trips
//!
//! [`load_folder`]`(`[`save_folder`]`(x)) == x` exactly when `x`'s opacities are already
//! multiples of `1/65535` (as `(k as f64 / 65535.0) as f32`) and its painting holds values
//! that 16-bit sRGB decoding produces; in general, loading quantises opacities to 16 bits and
//! the painting to 16-bit sRGB. Saving is deterministic, and saving what was loaded from a
//! saved folder writes the same bytes as the first save (the overlay is drawn over the
//! painting as saved, so it too sees only quantised values).
//!
//! Saving never deletes anything: stroke files left in the folder by an earlier, larger set
//! are not listed in the new manifest and are ignored by [`load_folder`].

use std::collections::{HashMap, HashSet};
use std::io::{self, Cursor};
use std::path::{Path, PathBuf};

use image::ImageDecoder;
use rayon::prelude::*;
use relievo_nodes_image::io::{
    BitDepth, ChannelMode, DecodeOptions, EncodeOptions, ImageIoError, Transfer, decode, encode_png,
};
use relievo_types::{Image, Stroke, StrokeSet, StrokeSetError};
use serde::{Deserialize, Serialize};

/// Name of the manifest file.
pub const MANIFEST_FILE: &str = "manifest.json";
/// Name of the label map file.
pub const LABELS_FILE: &str = "labels.png";
/// Name of the painting file.
pub const PAINTING_FILE: &str = "painting.png";
/// Name of the overlay file (written, never read).
pub const OVERLAY_FILE: &str = "overlay.png";
/// Largest stroke id a folder can hold (`labels.png` is 16-bit).
pub const MAX_STROKE_ID: u32 = 65535;

/// The file name of stroke `id`: `stroke_` then the id on 5 digits, then `.png`
/// (`stroke_00001.png`). Every id up to [`MAX_STROKE_ID`] fits 5 digits.
#[must_use]
pub fn stroke_file_name(id: u32) -> String {
    format!("stroke_{id:05}.png")
}

/// Why a stroke-set folder could not be written or read. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum StrokesIoError {
    /// A file could not be read (missing, unreadable).
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: io::Error,
    },
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: io::Error,
    },
    /// `manifest.json` is not valid JSON of the expected shape.
    #[error("{}: bad manifest: {source}", path.display())]
    Manifest {
        /// The manifest file.
        path: PathBuf,
        /// The parser's error.
        #[source]
        source: serde_json::Error,
    },
    /// A PNG could not be decoded or encoded (the error names the file).
    #[error(transparent)]
    Image(#[from] ImageIoError),
    /// The files do not fit together: wrong image sizes or channels, ids or areas that differ
    /// between the manifest and `labels.png`, bounding boxes outside the painting, …
    #[error("{}: {message}", path.display())]
    Mismatch {
        /// The file at fault.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The set to save is not valid ([`StrokeSet::validate`]).
    #[error("cannot save stroke set: {0}")]
    Invalid(#[from] StrokeSetError),
    /// A stroke id does not fit the 16-bit `labels.png`.
    #[error(
        "stroke id {id} does not fit the 16-bit {LABELS_FILE} (ids must be at most {MAX_STROKE_ID})"
    )]
    IdTooLarge {
        /// The id.
        id: u32,
    },
}

fn mismatch(path: PathBuf, message: impl Into<String>) -> StrokesIoError {
    StrokesIoError::Mismatch {
        path,
        message: message.into(),
    }
}

/// `manifest.json`; field order is the file's key order.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    width: u32,
    height: u32,
    strokes: Vec<ManifestStroke>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestStroke {
    id: u32,
    layer: u32,
    color: [u8; 3],
    bbox: [u32; 4],
    area: u64,
}

/// Encodes every file of the folder form of `set`, in the order [`save_folder`] writes them:
/// the stroke PNGs in stroke order, then `labels.png`, `painting.png`, `overlay.png` and last
/// `manifest.json`. Names are relative to the folder. Deterministic: the same set always
/// gives the same bytes.
///
/// # Errors
/// [`StrokesIoError::Invalid`] when the set fails [`StrokeSet::validate`],
/// [`StrokesIoError::IdTooLarge`] for an id above [`MAX_STROKE_ID`], and
/// [`StrokesIoError::Image`] when PNG encoding fails.
pub fn encode_folder(set: &StrokeSet) -> Result<Vec<(String, Vec<u8>)>, StrokesIoError> {
    set.validate()?;
    if let Some(s) = set.strokes.iter().find(|s| s.id > MAX_STROKE_ID) {
        return Err(StrokesIoError::IdTooLarge { id: s.id });
    }
    let data16 = EncodeOptions {
        bit_depth: BitDepth::Sixteen,
        transfer: Transfer::Linear,
    };
    let named = |name: &str, r: Result<Vec<u8>, ImageIoError>| {
        r.map(|b| (name.to_owned(), b))
            .map_err(|e| StrokesIoError::Image(e.with_path(Path::new(name))))
    };

    let mut files: Vec<(String, Vec<u8>)> = set
        .strokes
        .par_iter()
        .map(|s| {
            named(
                &stroke_file_name(s.id),
                encode_png(&stroke_image(s), &data16),
            )
        })
        .collect::<Result<_, _>>()?;

    let (w, h) = (set.width as usize, set.height as usize);
    let labels = Image::from_vec(
        w,
        h,
        1,
        set.labels
            .iter()
            .map(|&l| (f64::from(l) / 65535.0) as f32)
            .collect(),
    )
    .expect("validated sizes");
    files.push(named(LABELS_FILE, encode_png(&labels, &data16))?);
    let painting = named(
        PAINTING_FILE,
        encode_png(
            &set.painting,
            &EncodeOptions {
                bit_depth: BitDepth::Sixteen,
                transfer: Transfer::Srgb,
            },
        ),
    )?;
    // The overlay is drawn over the painting as saved (quantised), so that saving a loaded
    // set gives the same overlay bytes.
    let saved = decode_at(&painting.1, Path::new(PAINTING_FILE), true)?;
    let overlay = crate::overlay::overlay_on(set, &saved);
    files.push(painting);
    files.push(named(
        OVERLAY_FILE,
        encode_png(&overlay, &EncodeOptions::default()),
    )?);

    let areas = set.areas();
    let manifest = Manifest {
        width: set.width,
        height: set.height,
        strokes: set
            .strokes
            .iter()
            .zip(areas)
            .map(|(s, area)| ManifestStroke {
                id: s.id,
                layer: s.layer,
                color: s.color,
                bbox: s.bbox,
                area,
            })
            .collect(),
    };
    let mut json = serde_json::to_vec_pretty(&manifest).expect("manifest serialises");
    json.push(b'\n');
    files.push((MANIFEST_FILE.to_owned(), json));
    Ok(files)
}

/// The bounding-box crop of a stroke as RGBA: colour `code / 255` (written as `code × 257`
/// at 16 bits), alpha as it is.
fn stroke_image(s: &Stroke) -> Image {
    let rgb = s.color.map(|c| (f64::from(c) / 255.0) as f32);
    let data = s
        .alpha
        .iter()
        .flat_map(|&a| [rgb[0], rgb[1], rgb[2], a])
        .collect();
    Image::from_vec(s.width(), s.height(), 4, data).expect("validated bbox")
}

/// Writes the folder form of `set` into `dir` through `write`, called once per file with the
/// file's full path (`dir` joined with its name) and bytes, in the order of
/// [`encode_folder`] (`manifest.json` last). The callback lets a node route writes through
/// the engine's atomic writer; [`save_folder_fs`] writes with `std::fs`. See the
/// [module documentation](self) for the format.
///
/// # Errors
/// Those of [`encode_folder`] (nothing is written then), and [`StrokesIoError::Write`] naming
/// the file when `write` fails (files before it have been written).
pub fn save_folder(
    set: &StrokeSet,
    dir: &Path,
    write: &mut dyn FnMut(&Path, &[u8]) -> io::Result<()>,
) -> Result<(), StrokesIoError> {
    for (name, bytes) in encode_folder(set)? {
        let path = dir.join(name);
        write(&path, &bytes).map_err(|source| StrokesIoError::Write { path, source })?;
    }
    Ok(())
}

/// [`save_folder`] with `std::fs`: creates `dir` (and its parents) and writes each file with
/// [`std::fs::write`], replacing files already there.
///
/// # Errors
/// Those of [`save_folder`]; [`StrokesIoError::Write`] naming `dir` when it cannot be created.
pub fn save_folder_fs(set: &StrokeSet, dir: &Path) -> Result<(), StrokesIoError> {
    // Encode first so that an invalid set does not leave an empty folder behind.
    let files = encode_folder(set)?;
    std::fs::create_dir_all(dir).map_err(|source| StrokesIoError::Write {
        path: dir.to_owned(),
        source,
    })?;
    for (name, bytes) in files {
        let path = dir.join(name);
        std::fs::write(&path, &bytes).map_err(|source| StrokesIoError::Write { path, source })?;
    }
    Ok(())
}

fn read(path: PathBuf) -> Result<(PathBuf, Vec<u8>), StrokesIoError> {
    match std::fs::read(&path) {
        Ok(bytes) => Ok((path, bytes)),
        Err(source) => Err(StrokesIoError::Read { path, source }),
    }
}

fn read_manifest(dir: &Path) -> Result<(PathBuf, Manifest), StrokesIoError> {
    let (path, bytes) = read(dir.join(MANIFEST_FILE))?;
    match serde_json::from_slice(&bytes) {
        Ok(m) => Ok((path, m)),
        Err(source) => Err(StrokesIoError::Manifest { path, source }),
    }
}

/// The files [`load_folder`] reads from `dir`: `manifest.json`, `labels.png`,
/// `painting.png` and the PNG of every stroke the manifest lists, in that order.
///
/// # Errors
/// [`StrokesIoError::Read`] or [`StrokesIoError::Manifest`] when the manifest cannot be read
/// or parsed.
pub fn folder_files(dir: &Path) -> Result<Vec<PathBuf>, StrokesIoError> {
    let (_, m) = read_manifest(dir)?;
    let mut files = vec![
        dir.join(MANIFEST_FILE),
        dir.join(LABELS_FILE),
        dir.join(PAINTING_FILE),
    ];
    files.extend(m.strokes.iter().map(|s| dir.join(stroke_file_name(s.id))));
    Ok(files)
}

fn decode_at(bytes: &[u8], path: &Path, linearize: bool) -> Result<Image, StrokesIoError> {
    let opts = DecodeOptions {
        linearize,
        channels: ChannelMode::Keep,
        ..DecodeOptions::default()
    };
    decode(bytes, &opts).map_err(|e| StrokesIoError::Image(e.with_path(path)))
}

fn check_size(img: &Image, path: &Path, w: usize, h: usize) -> Result<(), StrokesIoError> {
    if (img.width(), img.height()) == (w, h) {
        Ok(())
    } else {
        Err(mismatch(
            path.to_owned(),
            format!(
                "image is {}x{}, expected {w}x{h}",
                img.width(),
                img.height()
            ),
        ))
    }
}

/// Largest integer code of the samples of an image file (255 or 65535), from its header.
fn max_code(bytes: &[u8], path: &Path) -> Result<f64, StrokesIoError> {
    let bits = image::ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .ok()
        .and_then(|r| r.into_decoder().ok())
        .map(|d| {
            let ct = d.color_type();
            8 * ct.bytes_per_pixel() / ct.channel_count().max(1)
        });
    match bits {
        Some(8) => Ok(255.0),
        Some(16) => Ok(65535.0),
        _ => Err(mismatch(
            path.to_owned(),
            "label maps must hold 8- or 16-bit integer samples",
        )),
    }
}

/// Reads a stroke-set folder written by [`save_folder`] (see the
/// [module documentation](self) for the format and its precision).
///
/// The manifest gives the size, the strokes and their order, ids, layers, colours and
/// bounding boxes; `labels.png` the hard labels; `painting.png` the painting (decoded from
/// sRGB to linear light); each stroke PNG's alpha channel its soft opacity. Files in the
/// folder that the manifest does not list are ignored.
///
/// # Errors
/// - [`StrokesIoError::Read`]: a file is missing or unreadable.
/// - [`StrokesIoError::Manifest`]: `manifest.json` is not JSON of the documented shape.
/// - [`StrokesIoError::Image`]: a PNG does not decode.
/// - [`StrokesIoError::Mismatch`], naming the file at fault: a zero size; an id that is 0,
///   repeated or above [`MAX_STROKE_ID`]; a bounding box outside the painting or empty;
///   `labels.png` or `painting.png` of another size than the manifest says, or `labels.png`
///   not grey; a label that is not a listed id; an `area` that differs from the label count;
///   a stroke PNG of another size than its bounding box, or without alpha.
pub fn load_folder(dir: &Path) -> Result<StrokeSet, StrokesIoError> {
    let (mpath, m) = read_manifest(dir)?;
    let (w, h) = (m.width, m.height);
    if w == 0 || h == 0 {
        return Err(mismatch(mpath, format!("painting size is {w}x{h}")));
    }
    let mut ids = HashSet::new();
    for s in &m.strokes {
        let [x0, y0, x1, y1] = s.bbox;
        if s.id == 0 || s.id > MAX_STROKE_ID || !ids.insert(s.id) {
            return Err(mismatch(
                mpath,
                format!("stroke id {} is 0, repeated or above {MAX_STROKE_ID}", s.id),
            ));
        }
        if x0 >= x1 || y0 >= y1 || x1 > w || y1 > h {
            return Err(mismatch(
                mpath,
                format!(
                    "stroke {} has bbox {:?}, empty or outside the {w}x{h} painting",
                    s.id, s.bbox
                ),
            ));
        }
    }
    let (uw, uh) = (w as usize, h as usize);

    // Labels.
    let (lpath, lbytes) = read(dir.join(LABELS_FILE))?;
    let limg = decode_at(&lbytes, &lpath, false)?;
    if limg.channels() != 1 {
        return Err(mismatch(
            lpath,
            format!("has {} channels, expected 1 (grey)", limg.channels()),
        ));
    }
    check_size(&limg, &lpath, uw, uh)?;
    let max = max_code(&lbytes, &lpath)?;
    // Samples are `k / max` rounded to f32, so this recovers `k` exactly.
    let labels: Vec<u32> = limg
        .as_slice()
        .iter()
        .map(|&v| (f64::from(v) * max).round() as u32)
        .collect();
    drop(limg);
    let mut counted: HashMap<u32, u64> = HashMap::new();
    for &l in &labels {
        if l != 0 {
            *counted.entry(l).or_default() += 1;
        }
    }
    if let Some(&l) = counted.keys().filter(|l| !ids.contains(l)).min() {
        return Err(mismatch(
            lpath,
            format!("labels name stroke {l}, which {MANIFEST_FILE} does not list"),
        ));
    }
    for s in &m.strokes {
        let n = counted.get(&s.id).copied().unwrap_or(0);
        if n != s.area {
            return Err(mismatch(
                mpath,
                format!(
                    "stroke {} has area {}, but {LABELS_FILE} gives it {n} pixels",
                    s.id, s.area
                ),
            ));
        }
    }

    // Painting.
    let (ppath, pbytes) = read(dir.join(PAINTING_FILE))?;
    let painting = decode_at(&pbytes, &ppath, true)?;
    check_size(&painting, &ppath, uw, uh)?;

    // Strokes.
    let strokes: Vec<Stroke> = m
        .strokes
        .par_iter()
        .map(|s| {
            let (path, bytes) = read(dir.join(stroke_file_name(s.id)))?;
            let img = decode_at(&bytes, &path, false)?;
            let [x0, y0, x1, y1] = s.bbox;
            check_size(&img, &path, (x1 - x0) as usize, (y1 - y0) as usize)?;
            let c = img.channels();
            if !img.has_alpha() {
                return Err(mismatch(
                    path,
                    format!("has {c} channels and no alpha, expected RGBA"),
                ));
            }
            let alpha = img
                .as_slice()
                .iter()
                .skip(c - 1)
                .step_by(c)
                .copied()
                .collect();
            Ok(Stroke {
                id: s.id,
                layer: s.layer,
                color: s.color,
                bbox: s.bbox,
                alpha,
            })
        })
        .collect::<Result<_, StrokesIoError>>()?;

    let set = StrokeSet {
        width: w,
        height: h,
        strokes,
        labels,
        painting,
    };
    set.validate()
        .map_err(|e| mismatch(dir.to_owned(), e.to_string()))?;
    Ok(set)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 7×5 set with three strokes (one fully hidden under another), opacities on the 16-bit
    /// grid and a painting on the 16-bit sRGB grid.
    fn sample() -> StrokeSet {
        let (w, h) = (7u32, 5u32);
        let q = |k: u32| (f64::from(k) / 65535.0) as f32;
        let mk = |id: u32, layer: u32, color: [u8; 3], bbox: [u32; 4], seed: u32| {
            let n = ((bbox[2] - bbox[0]) * (bbox[3] - bbox[1])) as usize;
            Stroke {
                id,
                layer,
                color,
                bbox,
                alpha: (0..n as u32)
                    .map(|i| q((i * 7919 + seed * 104_729) % 65536))
                    .collect(),
            }
        };
        let strokes = vec![
            mk(3, 0, [200, 10, 30], [0, 0, 4, 3], 1),
            mk(1, 1, [0, 255, 17], [2, 1, 7, 5], 2),
            mk(12, 2, [9, 9, 9], [5, 3, 6, 4], 3),
        ];
        let mut labels = vec![0u32; (w * h) as usize];
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                if x < 4 && y < 3 {
                    labels[i] = 3;
                }
                if x >= 2 && y >= 1 && (x + y) % 3 != 0 {
                    labels[i] = 1;
                }
            }
        }
        // Stroke 12 owns no pixel: area 0.
        let raw = Image::from_vec(
            w as usize,
            h as usize,
            3,
            (0..w * h * 3).map(|i| i as f32 / 104.0).collect(),
        )
        .unwrap();
        let png = encode_png(
            &raw,
            &EncodeOptions {
                bit_depth: BitDepth::Sixteen,
                transfer: Transfer::Srgb,
            },
        )
        .unwrap();
        let painting = decode(&png, &DecodeOptions::default()).unwrap();
        let set = StrokeSet {
            width: w,
            height: h,
            strokes,
            labels,
            painting,
        };
        set.validate().unwrap();
        set
    }

    fn dir_bytes(dir: &Path) -> Vec<(String, Vec<u8>)> {
        let mut v: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| {
                let e = e.unwrap();
                (
                    e.file_name().to_string_lossy().into_owned(),
                    std::fs::read(e.path()).unwrap(),
                )
            })
            .collect();
        v.sort();
        v
    }

    #[test]
    fn load_of_save_is_identity_on_quantised_sets() {
        let set = sample();
        let dir = tempfile::tempdir().unwrap();
        save_folder_fs(&set, dir.path()).unwrap();
        let back = load_folder(dir.path()).unwrap();
        assert_eq!(back, set);
    }

    #[test]
    fn save_of_load_of_save_is_byte_identical() {
        // A set that is not on the saved grid: loading quantises it, saving again changes
        // nothing.
        let mut set = sample();
        set.strokes[0].alpha[0] = 0.123_456_79;
        set.painting =
            Image::from_vec(7, 5, 3, (0..105).map(|i| i as f32 / 104.7).collect()).unwrap();
        let a = tempfile::tempdir().unwrap();
        let b = tempfile::tempdir().unwrap();
        save_folder_fs(&set, a.path()).unwrap();
        let loaded = load_folder(a.path()).unwrap();
        assert_ne!(loaded, set);
        save_folder_fs(&loaded, b.path()).unwrap();
        let (fa, fb) = (dir_bytes(a.path()), dir_bytes(b.path()));
        assert_eq!(fa.len(), 3 + 4);
        assert_eq!(fa, fb);
        assert_eq!(load_folder(b.path()).unwrap(), loaded);
    }

    #[test]
    fn manifest_has_the_documented_shape() {
        let set = sample();
        let files = encode_folder(&set).unwrap();
        let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "stroke_00003.png",
                "stroke_00001.png",
                "stroke_00012.png",
                "labels.png",
                "painting.png",
                "overlay.png",
                "manifest.json"
            ]
        );
        let text = std::str::from_utf8(&files[6].1).unwrap();
        assert!(text.starts_with("{\n  \"width\": 7,\n  \"height\": 5,\n  \"strokes\": ["));
        assert!(text.ends_with("}\n"));
        let v: serde_json::Value = serde_json::from_str(text).unwrap();
        let s0 = &v["strokes"][0];
        let keys: Vec<&str> = s0.as_object().unwrap().keys().map(String::as_str).collect();
        assert_eq!(keys, ["id", "layer", "color", "bbox", "area"]);
        assert_eq!(s0["color"], serde_json::json!([200, 10, 30]));
        assert_eq!(s0["bbox"], serde_json::json!([0, 0, 4, 3]));
        let areas = set.areas();
        for (i, a) in areas.iter().enumerate() {
            assert_eq!(v["strokes"][i]["area"], *a);
        }
        assert_eq!(areas[2], 0);
    }

    #[test]
    fn files_have_the_documented_layouts() {
        let set = sample();
        let files: HashMap<String, Vec<u8>> = encode_folder(&set).unwrap().into_iter().collect();
        let labels = image::load_from_memory(&files["labels.png"]).unwrap();
        let image::DynamicImage::ImageLuma16(l) = labels else {
            panic!("labels.png is {:?}", labels.color())
        };
        let raw: Vec<u32> = l.into_raw().into_iter().map(u32::from).collect();
        assert_eq!(raw, set.labels);

        let s = image::load_from_memory(&files["stroke_00003.png"]).unwrap();
        let image::DynamicImage::ImageRgba16(s) = s else {
            panic!("stroke png is {:?}", s.color())
        };
        assert_eq!(s.dimensions(), (4, 3));
        let px = s.get_pixel(1, 0).0;
        assert_eq!(&px[..3], &[200 * 257, 10 * 257, 30 * 257]);
        assert_eq!((f64::from(px[3]) / 65535.0) as f32, set.strokes[0].alpha[1]);

        let p = image::load_from_memory(&files["painting.png"]).unwrap();
        assert_eq!(p.color(), image::ColorType::Rgb16);
        let o = image::load_from_memory(&files["overlay.png"]).unwrap();
        assert_eq!(o.color(), image::ColorType::Rgb8);
    }

    #[test]
    fn save_goes_through_the_writer() {
        let set = sample();
        let mut seen = Vec::new();
        save_folder(&set, Path::new("out/x"), &mut |p, b| {
            seen.push((p.to_owned(), b.len()));
            Ok(())
        })
        .unwrap();
        assert_eq!(seen.len(), 7);
        assert_eq!(seen[6].0, Path::new("out/x/manifest.json"));

        let e = save_folder(&set, Path::new("d"), &mut |_, _| {
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert!(matches!(e, StrokesIoError::Write { .. }));
        assert!(e.to_string().contains("stroke_00003.png"), "{e}");
    }

    #[test]
    fn eight_bit_files_are_accepted() {
        let set = sample();
        let dir = tempfile::tempdir().unwrap();
        save_folder_fs(&set, dir.path()).unwrap();
        // Rewrite labels and one stroke at 8 bits.
        let labels = Image::from_vec(
            7,
            5,
            1,
            set.labels.iter().map(|&l| l as f32 / 255.0).collect(),
        )
        .unwrap();
        let eight = EncodeOptions {
            bit_depth: BitDepth::Eight,
            transfer: Transfer::Linear,
        };
        std::fs::write(
            dir.path().join(LABELS_FILE),
            encode_png(&labels, &eight).unwrap(),
        )
        .unwrap();
        let s = &set.strokes[1];
        let ga = Image::from_vec(
            s.width(),
            s.height(),
            2,
            (0..s.alpha.len())
                .flat_map(|i| [0.5, (i % 256) as f32 / 255.0])
                .collect(),
        )
        .unwrap();
        std::fs::write(
            dir.path().join("stroke_00001.png"),
            encode_png(&ga, &eight).unwrap(),
        )
        .unwrap();
        let back = load_folder(dir.path()).unwrap();
        assert_eq!(back.labels, set.labels);
        assert_eq!(back.strokes[1].alpha[3], 3.0 / 255.0);
        assert_eq!(back.strokes[1].color, s.color);
    }

    #[test]
    fn ids_above_16_bits_are_refused() {
        let mut set = sample();
        set.strokes[2].id = 70_000;
        let e = encode_folder(&set).unwrap_err();
        assert!(
            matches!(e, StrokesIoError::IdTooLarge { id: 70_000 }),
            "{e}"
        );
        let mut set = sample();
        set.strokes[0].bbox = [0, 0, 9, 9];
        assert!(matches!(
            encode_folder(&set),
            Err(StrokesIoError::Invalid(_))
        ));
    }

    fn saved() -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        save_folder_fs(&sample(), dir.path()).unwrap();
        dir
    }

    fn err_of(dir: &Path) -> String {
        load_folder(dir).unwrap_err().to_string()
    }

    #[test]
    fn missing_files_are_errors_naming_them() {
        for name in [
            MANIFEST_FILE,
            LABELS_FILE,
            PAINTING_FILE,
            "stroke_00012.png",
        ] {
            let dir = saved();
            std::fs::remove_file(dir.path().join(name)).unwrap();
            let e = load_folder(dir.path()).unwrap_err();
            assert!(matches!(e, StrokesIoError::Read { .. }), "{name}: {e}");
            assert!(e.to_string().contains(name), "{e}");
        }
        // The overlay is never read.
        let dir = saved();
        std::fs::remove_file(dir.path().join(OVERLAY_FILE)).unwrap();
        load_folder(dir.path()).unwrap();
    }

    fn edit_manifest(dir: &Path, f: impl FnOnce(&mut serde_json::Value)) {
        let p = dir.join(MANIFEST_FILE);
        let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
        f(&mut v);
        std::fs::write(&p, serde_json::to_vec(&v).unwrap()).unwrap();
    }

    #[test]
    fn bad_json_is_an_error_naming_the_manifest() {
        let dir = saved();
        std::fs::write(dir.path().join(MANIFEST_FILE), b"{\"width\": 7,").unwrap();
        let e = load_folder(dir.path()).unwrap_err();
        assert!(matches!(e, StrokesIoError::Manifest { .. }), "{e}");
        assert!(e.to_string().contains("manifest.json"), "{e}");

        let dir = saved();
        edit_manifest(dir.path(), |v| v["strokes"][0]["colour"] = 1.into());
        assert!(err_of(dir.path()).contains("manifest.json"));
        let dir = saved();
        edit_manifest(dir.path(), |v| {
            v["strokes"][0]["color"] = serde_json::json!([1, 2]);
        });
        assert!(err_of(dir.path()).contains("manifest.json"));
    }

    #[test]
    fn wrong_sizes_are_errors_naming_the_file() {
        let dir = saved();
        edit_manifest(dir.path(), |v| v["width"] = 8.into());
        let e = err_of(dir.path());
        assert!(
            e.contains("labels.png") && e.contains("expected 8x5"),
            "{e}"
        );

        let dir = saved();
        let small = Image::filled(3, 3, 3, 0.5);
        std::fs::write(
            dir.path().join(PAINTING_FILE),
            encode_png(&small, &EncodeOptions::default()).unwrap(),
        )
        .unwrap();
        let e = err_of(dir.path());
        assert!(e.contains("painting.png") && e.contains("3x3"), "{e}");

        let dir = saved();
        std::fs::write(
            dir.path().join("stroke_00001.png"),
            encode_png(&Image::filled(2, 2, 4, 0.5), &EncodeOptions::default()).unwrap(),
        )
        .unwrap();
        let e = err_of(dir.path());
        assert!(
            e.contains("stroke_00001.png") && e.contains("expected 5x4"),
            "{e}"
        );

        let dir = saved();
        std::fs::write(
            dir.path().join("stroke_00001.png"),
            encode_png(&Image::filled(5, 4, 3, 0.5), &EncodeOptions::default()).unwrap(),
        )
        .unwrap();
        let e = err_of(dir.path());
        assert!(
            e.contains("stroke_00001.png") && e.contains("no alpha"),
            "{e}"
        );

        let dir = saved();
        edit_manifest(dir.path(), |v| {
            v["strokes"][0]["bbox"] = serde_json::json!([0, 0, 8, 3]);
        });
        let e = err_of(dir.path());
        assert!(e.contains("manifest.json") && e.contains("bbox"), "{e}");

        let dir = saved();
        std::fs::write(dir.path().join(LABELS_FILE), b"not a png").unwrap();
        let e = load_folder(dir.path()).unwrap_err();
        assert!(matches!(e, StrokesIoError::Image(_)), "{e}");
        assert!(e.to_string().contains("labels.png"), "{e}");
    }

    #[test]
    fn id_mismatches_are_errors() {
        // A label the manifest does not list.
        let dir = saved();
        edit_manifest(dir.path(), |v| v["strokes"][0]["id"] = 4.into());
        std::fs::copy(
            dir.path().join("stroke_00003.png"),
            dir.path().join("stroke_00004.png"),
        )
        .unwrap();
        let e = err_of(dir.path());
        assert!(e.contains("labels.png") && e.contains("stroke 3"), "{e}");

        // Repeated id.
        let dir = saved();
        edit_manifest(dir.path(), |v| v["strokes"][1]["id"] = 3.into());
        let e = err_of(dir.path());
        assert!(e.contains("manifest.json") && e.contains("repeated"), "{e}");

        // Wrong area.
        let dir = saved();
        edit_manifest(dir.path(), |v| v["strokes"][1]["area"] = 1.into());
        let e = err_of(dir.path());
        assert!(e.contains("manifest.json") && e.contains("area"), "{e}");

        // Labels not grey.
        let dir = saved();
        std::fs::write(
            dir.path().join(LABELS_FILE),
            encode_png(&Image::filled(7, 5, 3, 0.0), &EncodeOptions::default()).unwrap(),
        )
        .unwrap();
        let e = err_of(dir.path());
        assert!(e.contains("labels.png") && e.contains("grey"), "{e}");
    }

    #[test]
    fn folder_files_lists_what_load_reads() {
        let dir = saved();
        let files = folder_files(dir.path()).unwrap();
        let names: Vec<String> = files
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                "manifest.json",
                "labels.png",
                "painting.png",
                "stroke_00003.png",
                "stroke_00001.png",
                "stroke_00012.png"
            ]
        );
        assert!(folder_files(&dir.path().join("nope")).is_err());
    }

    #[test]
    fn empty_set_round_trips() {
        let mut set = sample();
        set.strokes.clear();
        set.labels.iter_mut().for_each(|l| *l = 0);
        let dir = tempfile::tempdir().unwrap();
        save_folder_fs(&set, dir.path()).unwrap();
        assert_eq!(load_folder(dir.path()).unwrap(), set);
    }
}
