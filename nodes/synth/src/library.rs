//! The stroke library of Algorithm 2 (`SA`: stroke alpha maps): real scanned strokes and oil
//! textures (bundled from `data/brushes/`, or loaded from any folder) plus procedural strokes.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ndarray::Array2;
use relievo_nodes_image::io::{self, ChannelMode, DecodeOptions};
use relievo_types::Image;

use crate::SynthError;
use crate::rng::Fnv;

/// One stroke of the library: a rectangle of opacity (thesis Fig. 5.6), with what placing it
/// needs — its principal axis (to turn it along the scene's isophotes), its length along that
/// axis (to size it) and an anchor (the point put on the ROI).
#[derive(Clone, Debug)]
pub struct StrokeTemplate {
    name: String,
    /// Level 0 is the alpha map; level `k + 1` halves level `k` (2×2 box filter).
    levels: Vec<Array2<f32>>,
    axis: f32,
    length: f32,
    thickness: f32,
    anchor: [f32; 2],
}

impl StrokeTemplate {
    /// A template from an alpha map of shape `(height, width)`, white (1) = paint.
    ///
    /// Values are clamped to `[0, 1]` (NaN becomes 0) and the map is cropped to its painted
    /// pixels. The principal axis is that of the alpha-weighted second moments; the length is
    /// the extent of the solid part (alpha > 0.5) along it; the anchor is the centre of the
    /// rectangle when that pixel is solid, else the solid pixel nearest to it (so that the ROI
    /// is painted even by a C-shaped stroke, whose centre is empty).
    ///
    /// # Errors
    /// [`SynthError::EmptyStroke`] when no pixel is above 0.
    pub fn new(name: impl Into<String>, alpha: Array2<f32>) -> Result<Self, SynthError> {
        let name = name.into();
        let alpha = alpha.mapv(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) });
        let (h, w) = alpha.dim();
        let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
        for ((y, x), &v) in alpha.indexed_iter() {
            if v > 0.0 {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
            }
        }
        if x0 >= x1 {
            return Err(SynthError::EmptyStroke(name));
        }
        let a = alpha.slice(ndarray::s![y0..y1, x0..x1]).to_owned();
        let (h, w) = a.dim();

        // Alpha-weighted moments about the centroid (pixel centres at +0.5).
        let (mut m, mut mx, mut my) = (0.0f64, 0.0f64, 0.0f64);
        for ((y, x), &v) in a.indexed_iter() {
            let v = f64::from(v);
            m += v;
            mx += v * (x as f64 + 0.5);
            my += v * (y as f64 + 0.5);
        }
        let (cx, cy) = (mx / m, my / m);
        let (mut sxx, mut syy, mut sxy) = (0.0f64, 0.0f64, 0.0f64);
        for ((y, x), &v) in a.indexed_iter() {
            let v = f64::from(v);
            let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
            sxx += v * dx * dx;
            syy += v * dy * dy;
            sxy += v * dx * dy;
        }
        let axis = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let (ux, uy) = (axis.cos(), axis.sin());

        let peak = a.iter().copied().fold(0.0f32, f32::max);
        let solid = 0.5f32.min(peak);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for ((y, x), &v) in a.indexed_iter() {
            if v >= solid {
                let t = (x as f64 + 0.5) * ux + (y as f64 + 0.5) * uy;
                lo = lo.min(t);
                hi = hi.max(t);
            }
        }
        let length = (hi - lo + 1.0) as f32;
        let thickness = (m as f32 / length).max(1.0);

        let (rcx, rcy) = (w as f64 / 2.0, h as f64 / 2.0);
        let mut best = (f64::INFINITY, [rcx as f32, rcy as f32]);
        for ((y, x), &v) in a.indexed_iter() {
            if v >= solid {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let d = (px - rcx).powi(2) + (py - rcy).powi(2);
                if d < best.0 {
                    best = (d, [px as f32, py as f32]);
                }
            }
        }
        let centre = a[[(rcy as usize).min(h - 1), (rcx as usize).min(w - 1)]];
        let anchor = if centre >= solid {
            [rcx as f32, rcy as f32]
        } else {
            best.1
        };

        let mut levels = vec![a];
        while let Some(last) = levels.last() {
            let (lh, lw) = last.dim();
            if lh.max(lw) <= 4 {
                break;
            }
            let (nh, nw) = (lh.div_ceil(2), lw.div_ceil(2));
            let mut next = Array2::<f32>::zeros((nh, nw));
            for ((y, x), v) in next.indexed_iter_mut() {
                let mut s = 0.0;
                for (yy, xx) in [
                    (2 * y, 2 * x),
                    (2 * y, 2 * x + 1),
                    (2 * y + 1, 2 * x),
                    (2 * y + 1, 2 * x + 1),
                ] {
                    if yy < lh && xx < lw {
                        s += last[[yy, xx]];
                    }
                }
                *v = s * 0.25;
            }
            levels.push(next);
        }

        Ok(StrokeTemplate {
            name,
            levels,
            axis: axis as f32,
            length,
            thickness,
            anchor,
        })
    }

    /// Where the template came from (`scanned-ink/sheet01_stroke01.png`, `procedural/c-003`…).
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The alpha map, shape `(height, width)`, values in `[0, 1]`.
    #[must_use]
    pub fn alpha(&self) -> &Array2<f32> {
        &self.levels[0]
    }
    /// Width of the alpha map.
    #[must_use]
    pub fn width(&self) -> usize {
        self.levels[0].dim().1
    }
    /// Height of the alpha map.
    #[must_use]
    pub fn height(&self) -> usize {
        self.levels[0].dim().0
    }
    /// Angle of the principal (long) axis, radians, in image coordinates (x right, y down).
    #[must_use]
    pub fn axis(&self) -> f32 {
        self.axis
    }
    /// Extent of the solid part along the principal axis, pixels.
    #[must_use]
    pub fn length(&self) -> f32 {
        self.length
    }
    /// Mean thickness across the principal axis, pixels: total opacity over [`Self::length`].
    #[must_use]
    pub fn thickness(&self) -> f32 {
        self.thickness
    }
    /// The point (x, y, pixel centres at +0.5) that is put on the ROI.
    #[must_use]
    pub fn anchor(&self) -> [f32; 2] {
        self.anchor
    }

    /// The reduced copies (level 0 = [`Self::alpha`]).
    pub(crate) fn levels(&self) -> &[Array2<f32>] {
        &self.levels
    }
}

/// Bilinear sample of `a` at continuous coordinates (pixel centres at +0.5), zero outside.
#[inline]
pub(crate) fn bilinear(a: &[f32], w: usize, h: usize, x: f32, y: f32) -> f32 {
    let fx = x - 0.5;
    let fy = y - 0.5;
    if !(fx > -1.0 && fy > -1.0 && fx < w as f32 && fy < h as f32) {
        return 0.0;
    }
    let x0 = fx.floor();
    let y0 = fy.floor();
    let (tx, ty) = (fx - x0, fy - y0);
    let (x0, y0) = (x0 as isize, y0 as isize);
    let at = |xx: isize, yy: isize| -> f32 {
        if xx < 0 || yy < 0 || xx >= w as isize || yy >= h as isize {
            0.0
        } else {
            a[yy as usize * w + xx as usize]
        }
    };
    let top = at(x0, y0) * (1.0 - tx) + at(x0 + 1, y0) * tx;
    let bottom = at(x0, y0 + 1) * (1.0 - tx) + at(x0 + 1, y0 + 1) * tx;
    top * (1.0 - ty) + bottom * ty
}

/// A set of [`StrokeTemplate`]s to paint with (Algorithm 2's `SA`; the thesis used the 520
/// strokes of *kylebrush*, picked at random for each stroke).
#[derive(Clone, Debug, Default)]
pub struct StrokeLibrary {
    pub(crate) templates: Vec<StrokeTemplate>,
}

/// The files of `data/brushes/`, compiled in (see [`StrokeLibrary::bundled`]).
macro_rules! bundled_brushes {
    ($($dir:literal / $file:literal),* $(,)?) => {
        &[$((
            concat!($dir, "/", $file),
            include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/brushes/", $dir, "/", $file)),
        )),*]
    };
}

/// `(name, PNG bytes)` of the bundled brushes.
pub(crate) const BUNDLED: &[(&str, &[u8])] = bundled_brushes![
    "oil" / "brush-0.png",
    "oil" / "brush-2.png",
    "oil" / "brush-3.png",
    "oil" / "brush-4.png",
    "scanned-ink" / "sheet01_stroke01.png",
    "scanned-ink" / "sheet01_stroke02.png",
    "scanned-ink" / "sheet01_stroke03.png",
    "scanned-ink" / "sheet01_stroke04.png",
    "scanned-ink" / "sheet01_stroke05.png",
    "scanned-ink" / "sheet01_stroke06.png",
    "scanned-ink" / "sheet01_stroke07.png",
    "scanned-ink" / "sheet01_stroke08.png",
    "scanned-ink" / "sheet01_stroke09.png",
    "scanned-ink" / "sheet01_stroke10.png",
    "scanned-ink" / "sheet01_stroke11.png",
    "scanned-ink" / "sheet01_stroke12.png",
    "scanned-ink" / "sheet01_stroke13.png",
    "scanned-ink" / "sheet01_stroke14.png",
    "scanned-ink" / "sheet01_stroke15.png",
    "scanned-ink" / "sheet01_stroke16.png",
    "scanned-ink" / "sheet01_stroke17.png",
    "scanned-ink" / "sheet01_stroke18.png",
    "scanned-ink" / "sheet01_stroke19.png",
    "scanned-ink" / "sheet01_stroke20.png",
    "scanned-ink" / "sheet02_stroke01.png",
    "scanned-ink" / "sheet02_stroke02.png",
    "scanned-ink" / "sheet02_stroke03.png",
    "scanned-ink" / "sheet02_stroke04.png",
    "scanned-ink" / "sheet02_stroke05.png",
    "scanned-ink" / "sheet02_stroke06.png",
    "scanned-ink" / "sheet02_stroke07.png",
    "scanned-ink" / "sheet02_stroke08.png",
    "scanned-ink" / "sheet02_stroke09.png",
    "scanned-ink" / "sheet02_stroke10.png",
    "scanned-ink" / "sheet02_stroke11.png",
    "scanned-ink" / "sheet02_stroke12.png",
    "scanned-ink" / "sheet02_stroke13.png",
    "scanned-ink" / "sheet02_stroke14.png",
    "scanned-ink" / "sheet02_stroke15.png",
    "scanned-ink" / "sheet02_stroke16.png",
    "scanned-ink" / "sheet02_stroke17.png",
    "scanned-ink" / "sheet02_stroke18.png",
    "scanned-ink" / "sheet02_stroke19.png",
    "scanned-ink" / "sheet02_stroke20.png",
];

/// Seed, count and size range of the procedural part of [`StrokeLibrary::standard`].
pub const STANDARD_PROCEDURAL: (u64, usize, (usize, usize)) = (0x5eed, 80, (24, 64));

/// The alpha map of a decoded brush image: grey value × alpha (white = paint).
fn alpha_of(img: &Image) -> Array2<f32> {
    let (w, h, c) = (img.width(), img.height(), img.channels());
    let s = img.as_slice();
    let data: Vec<f32> = s
        .chunks_exact(c)
        .map(|p| match *p {
            [g] => g,
            [g, a] => g * a,
            [r, g, b] => relievo_nodes_image::gray::luminance(r, g, b),
            [r, g, b, a] => relievo_nodes_image::gray::luminance(r, g, b) * a,
            _ => 0.0,
        })
        .collect();
    Array2::from_shape_vec((h, w), data).expect("sizes match the image")
}

fn decode_brush(name: &str, bytes: &[u8]) -> Result<StrokeTemplate, SynthError> {
    let img = io::decode(
        bytes,
        &DecodeOptions {
            linearize: false,
            channels: ChannelMode::Keep,
            ..DecodeOptions::default()
        },
    )?;
    StrokeTemplate::new(name, alpha_of(&img))
}

impl StrokeLibrary {
    /// An empty library.
    #[must_use]
    pub fn new() -> Self {
        StrokeLibrary::default()
    }

    /// A library of the given templates.
    #[must_use]
    pub fn from_templates(templates: Vec<StrokeTemplate>) -> Self {
        StrokeLibrary { templates }
    }

    /// Loads every `*.png` under `dir` (sub-folders included, in sorted path order) as a stroke
    /// alpha map: 8- or 16-bit, read as data (no sRGB curve); grey value × alpha, white = paint.
    /// Templates are named by their path relative to `dir`.
    ///
    /// # Errors
    /// [`SynthError::ReadDir`] when a folder cannot be listed, the decoding error of a bad
    /// file, [`SynthError::EmptyStroke`] for a black image and [`SynthError::NoImages`] when
    /// there is no PNG at all.
    pub fn load_dir(dir: &Path) -> Result<Self, SynthError> {
        let mut files = Vec::new();
        list_files(dir, &mut files, &|p| {
            p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"))
        })?;
        if files.is_empty() {
            return Err(SynthError::NoImages(dir.to_owned()));
        }
        let templates = files
            .iter()
            .map(|f| {
                let bytes = std::fs::read(f).map_err(|source| SynthError::ReadDir {
                    path: f.clone(),
                    source,
                })?;
                let name = f
                    .strip_prefix(dir)
                    .unwrap_or(f)
                    .to_string_lossy()
                    .replace('\\', "/");
                decode_brush(&name, &bytes).map_err(|e| e.in_file(f))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(StrokeLibrary { templates })
    }

    /// The real strokes bundled with the crate (compiled in from `data/brushes/`): 40 scanned
    /// flat-brush ink strokes (MIT, Ardavan Bidgoli) and 4 oil-brush textures (CC0), at most
    /// 64 pixels a side. See `data/brushes/README.md`.
    ///
    /// # Panics
    /// Never for the files shipped (a test decodes them all).
    #[must_use]
    pub fn bundled() -> Self {
        let templates = BUNDLED
            .iter()
            .map(|(name, bytes)| decode_brush(name, bytes).expect("bundled brushes decode"))
            .collect();
        StrokeLibrary { templates }
    }

    /// The default library, built once per process: [`Self::bundled`] plus
    /// [`Self::procedural`]`(`[`STANDARD_PROCEDURAL`]`)`.
    #[must_use]
    pub fn standard() -> &'static StrokeLibrary {
        static LIB: OnceLock<StrokeLibrary> = OnceLock::new();
        LIB.get_or_init(|| {
            let (seed, n, range) = STANDARD_PROCEDURAL;
            let mut lib = StrokeLibrary::bundled();
            lib.extend(StrokeLibrary::procedural(seed, n, range));
            lib
        })
    }

    /// Adds a template.
    pub fn push(&mut self, t: StrokeTemplate) {
        self.templates.push(t);
    }

    /// Adds all templates of `other`, after these.
    pub fn extend(&mut self, other: StrokeLibrary) {
        self.templates.extend(other.templates);
    }

    /// Number of templates.
    #[must_use]
    pub fn len(&self) -> usize {
        self.templates.len()
    }

    /// Whether there is no template.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.templates.is_empty()
    }

    /// The templates, in order.
    #[must_use]
    pub fn templates(&self) -> &[StrokeTemplate] {
        &self.templates
    }

    /// A 64-bit fingerprint of the templates (names and alpha maps, in order; FNV-1a):
    /// libraries that paint differently have different fingerprints (up to hash collisions).
    #[must_use]
    pub fn fingerprint(&self) -> u64 {
        let mut h = Fnv::new();
        h.u64(self.templates.len() as u64);
        for t in &self.templates {
            let a = t.alpha();
            h.str(&t.name)
                .u64(a.dim().0 as u64)
                .u64(a.dim().1 as u64)
                .f32s(a.as_slice().expect("standard layout"));
        }
        h.finish()
    }
}

/// Files under `dir` (recursively) accepted by `keep`, sorted.
pub(crate) fn list_files(
    dir: &Path,
    out: &mut Vec<PathBuf>,
    keep: &dyn Fn(&Path) -> bool,
) -> Result<(), SynthError> {
    let rd = std::fs::read_dir(dir).map_err(|source| SynthError::ReadDir {
        path: dir.to_owned(),
        source,
    })?;
    let mut entries: Vec<PathBuf> = rd.filter_map(Result::ok).map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            list_files(&p, out, keep)?;
        } else if keep(&p) {
            out.push(p);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_list_matches_the_data_folder() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/brushes");
        let mut files = Vec::new();
        list_files(&dir, &mut files, &|p| {
            p.extension().is_some_and(|e| e == "png")
        })
        .unwrap();
        let names: Vec<String> = files
            .iter()
            .map(|f| {
                f.strip_prefix(&dir)
                    .unwrap()
                    .to_string_lossy()
                    .replace('\\', "/")
            })
            .collect();
        let bundled: Vec<&str> = BUNDLED.iter().map(|b| b.0).collect();
        assert_eq!(names, bundled);
        let total: usize = BUNDLED.iter().map(|b| b.1.len()).sum();
        assert!(total < 1 << 20, "bundled brushes take {total} bytes");
    }

    #[test]
    fn bundled_and_loaded_agree() {
        let lib = StrokeLibrary::bundled();
        assert_eq!(lib.len(), 44);
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/brushes");
        let loaded = StrokeLibrary::load_dir(&dir).unwrap();
        assert_eq!(loaded.len(), lib.len());
        for (a, b) in lib.templates().iter().zip(loaded.templates()) {
            assert_eq!(a.name(), b.name());
            assert_eq!(a.alpha(), b.alpha());
            assert!(a.width().max(a.height()) <= 64);
        }
    }

    /// A horizontal bar 20×4 in a 30×10 map.
    fn bar_map() -> Array2<f32> {
        let mut a = Array2::<f32>::zeros((10, 30));
        for y in 3..7 {
            for x in 5..25 {
                a[[y, x]] = 1.0;
            }
        }
        a
    }

    #[test]
    fn templates_are_cropped_to_their_paint() {
        let t = StrokeTemplate::new("bar", bar_map()).unwrap();
        assert_eq!((t.width(), t.height()), (20, 4));
    }

    #[test]
    fn axis_length_and_anchor_of_a_bar() {
        let t = StrokeTemplate::new("bar", bar_map()).unwrap();
        assert!(t.axis().abs() < 1e-3);
        assert!((t.length() - 20.0).abs() < 1e-3);
        assert_eq!(t.anchor(), [10.0, 2.0]);
    }

    #[test]
    fn a_vertical_bar_has_a_vertical_axis() {
        let v = StrokeTemplate::new("v", bar_map().t().to_owned()).unwrap();
        assert!((v.axis().abs() - std::f32::consts::FRAC_PI_2).abs() < 1e-3);
    }

    #[test]
    fn a_rings_anchor_lies_on_the_ring() {
        let mut ring = Array2::<f32>::zeros((21, 21));
        for ((y, x), v) in ring.indexed_iter_mut() {
            let r = ((x as f32 - 10.0).powi(2) + (y as f32 - 10.0).powi(2)).sqrt();
            *v = if (7.0..10.0).contains(&r) { 1.0 } else { 0.0 };
        }
        let r = StrokeTemplate::new("ring", ring).unwrap();
        let [ax, ay] = r.anchor();
        assert!(r.alpha()[[ay as usize, ax as usize]] >= 0.5);
    }

    #[test]
    fn an_empty_or_nan_map_is_an_error() {
        assert!(matches!(
            StrokeTemplate::new("none", Array2::zeros((3, 3))),
            Err(SynthError::EmptyStroke(_))
        ));
        let nan = StrokeTemplate::new("nan", Array2::from_elem((2, 2), f32::NAN));
        assert!(matches!(nan, Err(SynthError::EmptyStroke(_))));
    }

    #[test]
    fn load_dir_errors() {
        let d = tempfile::tempdir().unwrap();
        assert!(matches!(
            StrokeLibrary::load_dir(d.path()),
            Err(SynthError::NoImages(_))
        ));
        std::fs::write(d.path().join("x.png"), b"junk").unwrap();
        let e = StrokeLibrary::load_dir(d.path()).unwrap_err();
        assert!(e.to_string().contains("x.png"), "{e}");
        assert!(StrokeLibrary::load_dir(&d.path().join("missing")).is_err());
    }

    #[test]
    fn fingerprint_follows_the_content() {
        let a = StrokeLibrary::procedural(3, 4, (16, 24));
        assert_eq!(
            a.fingerprint(),
            StrokeLibrary::procedural(3, 4, (16, 24)).fingerprint()
        );
        assert_ne!(
            a.fingerprint(),
            StrokeLibrary::procedural(3, 5, (16, 24)).fingerprint()
        );
        assert_ne!(
            a.fingerprint(),
            StrokeLibrary::procedural(4, 4, (16, 24)).fingerprint()
        );
    }

    #[test]
    fn procedural_is_deterministic() {
        let a = StrokeLibrary::procedural(3, 10, (16, 40));
        let b = StrokeLibrary::procedural(3, 10, (16, 40));
        assert_eq!(a.len(), 10);
        for (x, y) in a.templates().iter().zip(b.templates()) {
            assert_eq!(x.alpha(), y.alpha());
            assert!(x.width().max(x.height()) <= 40);
            assert!(x.alpha().iter().all(|v| (0.0..=1.0).contains(v)));
        }
        let c = StrokeLibrary::procedural(4, 10, (16, 40));
        assert_ne!(a.templates()[0].alpha(), c.templates()[0].alpha());
    }
}
