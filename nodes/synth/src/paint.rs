//! Algorithm 2, lines 1–20: painting a scene stroke by stroke.
//!
//! The canvas starts white. Each try takes the ROI, the pixel where the squared RGB distance
//! between scene and canvas is largest (`dis1`), picks a random stroke from the library,
//! colours it with the mean scene colour of the ROI's 3×3 neighbourhood, turns it
//! perpendicular to the scene's Sobel gradient at the ROI (along the isophote), puts its
//! anchor on the ROI and composites it over the canvas; the stroke is kept only if the squared
//! error over its footprint goes down (`dis2 < dis1`). Painting stops when a random share of
//! the canvas (by default in `[0.7, 1]`, line 3) is covered.
//!
//! # Speed
//! The error map is updated only inside each kept stroke's box, and the ROI is found from a
//! grid of 16×16 tiles holding each tile's best pixel, of which only the tiles under the new
//! stroke are recomputed; one try therefore costs the stroke's area plus one pass over the
//! tiles, not a scan of the whole image.
//!
//! # Ties and retries
//! Equal errors are broken in favour of uncovered pixels, then of the lower row-major index, so
//! the choice is deterministic. A ROI whose stroke was rejected — or kept without lowering the
//! ROI's own error — is marked tried and never chosen again, so a pixel that no stroke helps
//! cannot stall the loop; the stroke and try caps bound it in any case.

use std::f32::consts::{FRAC_PI_2, PI};
use std::sync::OnceLock;

use relievo_nodes_image::gray::luminance;
use relievo_nodes_image::srgb;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::SynthError;
use crate::augment::AugmentParams;
use crate::library::{StrokeLibrary, StrokeTemplate, bilinear};
use crate::rng::Rng;
use crate::stroke::{RawStroke, crop, quantise_alpha};
use crate::texture::{StrokeTexture, TextureParams};
use relievo_nodes_strokeset::folder::MAX_STROKE_ID;

/// Parameters of [`crate::paint`]: the painting loop (Algorithm 2), the lighting (line 21,
/// rendering) and the augmentation (line 21, data augmentation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PaintParams {
    /// Stop when this share of the canvas is covered: a random number in `[min, max]` per
    /// painting (Algorithm 2 line 3: `rand(0.7, 1)`).
    #[schemars(inner(range(min = 0, max = 1)))]
    pub coverage: [f32; 2],
    /// A pixel counts as covered once the accumulated opacity of the strokes on it exceeds
    /// this.
    pub covered_alpha: f32,
    /// Length of a placed stroke along its axis, as a share of the painting's longer side:
    /// log-uniform in `[min, max]`. (The thesis does not resize its strokes; a library of
    /// 64-pixel strokes needs scaling to paint images of any size.)
    #[schemars(inner(range(min = 0.001, max = 1)))]
    pub stroke_size: [f32; 2],
    /// At most this many strokes are kept; 0 = one per 8 pixels, at least 64 and at most
    /// 65535 (the most a stroke-set folder's 16-bit `labels.png` can name).
    #[schemars(range(max = 65535))]
    pub max_strokes: usize,
    /// At most this many strokes are tried; 0 = four times `max_strokes`.
    pub max_tries: usize,
    /// A stroke is also kept when it raises the footprint error by at most this much per
    /// painted pixel (squared linear RGB distance). 0 is Algorithm 2's strict `dis2 < dis1`;
    /// the small default lets near-white strokes cover near-white scene areas, which a white
    /// canvas already matches, so that the coverage target can be met.
    pub tolerance: f32,
    /// Direction towards the light `[x, y, z]` (x right, y down, z towards the viewer; z > 0;
    /// normalised). `null`: a random direction per painting, elevation 30–65°.
    pub light: Option<[f32; 3]>,
    /// Relief strength: surface slope per unit of height gradient, where one stroke adds
    /// its alpha (Algorithm 2 line 14: `ST = SA`) in units of one pixel.
    #[schemars(range(min = 0))]
    pub relief: f32,
    /// Ambient share of the light: `shade = ambient + (1 − ambient) · max(0, n·l) / l_z`, so
    /// that flat canvas keeps its colour.
    pub ambient: f32,
    /// Data augmentation.
    pub augment: AugmentParams,
    /// Brush texture inside strokes (bristle streaks, dry-brush gaps, opacity along the
    /// stroke), composited but not in the truth or the edge map. `null` (the default): the
    /// library's alpha maps as they are, as in Algorithm 2.
    pub texture: Option<TextureParams>,
    /// Strokes less visible than this share of their own hard region are left out of the
    /// truth and the edge map (still painted): what a person marking strokes would mark.
    /// 0 (the default): every stroke is in the truth, as in Algorithm 2.
    pub min_visible: f32,
    /// Large strokes first: the upper end of `stroke_size` falls towards the lower end as
    /// the canvas gets covered (log-linearly in the covered share), as a painter blocks in
    /// masses before details. `false` (the default): every stroke log-uniform in
    /// `stroke_size`.
    pub coarse_to_fine: bool,
    /// Each stroke is stretched along its axis by a factor log-uniform in `[min, max]`
    /// (long, calligraphy-like strokes); `[1, 1]` (the default) keeps the library's shapes.
    pub stretch: [f32; 2],
    /// After a kept stroke, with this probability a second stroke of the same colour is
    /// painted across it at the same place (turned by 40–140°): overlapping, crossing
    /// strokes of one colour. 0 (the default): none.
    pub cross_share: f32,
}

impl Default for PaintParams {
    fn default() -> Self {
        PaintParams {
            coverage: [0.7, 1.0],
            covered_alpha: 0.1,
            stroke_size: [0.06, 0.25],
            max_strokes: 0,
            max_tries: 0,
            tolerance: 1e-3,
            light: None,
            relief: 1.0,
            ambient: 0.2,
            augment: AugmentParams::default(),
            texture: None,
            min_visible: 0.0,
            coarse_to_fine: false,
            stretch: [1.0, 1.0],
            cross_share: 0.0,
        }
    }
}

impl PaintParams {
    /// The options of this module beyond Algorithm 2 at the settings that make paintings
    /// closer to hand brush work (used by `relievo synth --realistic`): textured strokes,
    /// strokes under 30 % visible pruned, coarse to fine sizes from 8 % to 40 % of the side,
    /// at most 300 strokes (hand paintings of this size hold about 60–350), strokes
    /// stretched up to 2.5×, one stroke in seven crossed by one of its colour, coverage
    /// 0.6–0.9 (paper shows).
    #[must_use]
    pub fn realistic() -> Self {
        PaintParams {
            coverage: [0.6, 0.9],
            stroke_size: [0.08, 0.4],
            max_strokes: 300,
            texture: Some(TextureParams::default()),
            min_visible: 0.3,
            coarse_to_fine: true,
            stretch: [1.0, 2.5],
            cross_share: 0.15,
            ..PaintParams::default()
        }
    }
}

impl PaintParams {
    /// Checks ranges.
    ///
    /// # Errors
    /// [`SynthError::Params`] naming the first bad field.
    pub fn validate(&self) -> Result<(), SynthError> {
        let bad = |m: String| Err(SynthError::Params(m));
        let [c0, c1] = self.coverage;
        if !(0.0..=1.0).contains(&c0) || !(0.0..=1.0).contains(&c1) || c0 > c1 {
            return bad(format!(
                "coverage must be [min, max] within [0, 1], not {:?}",
                self.coverage
            ));
        }
        if !(0.0..1.0).contains(&self.covered_alpha) {
            return bad(format!(
                "covered_alpha must be in [0, 1), not {}",
                self.covered_alpha
            ));
        }
        let [s0, s1] = self.stroke_size;
        if !(s0 > 0.0 && s1 >= s0 && s1.is_finite()) {
            return bad(format!(
                "stroke_size must be [min, max] with 0 < min <= max, not {:?}",
                self.stroke_size
            ));
        }
        if !(self.tolerance >= 0.0 && self.tolerance.is_finite()) {
            return bad(format!("tolerance must be >= 0, not {}", self.tolerance));
        }
        if let Some(l) = self.light
            && !(l.iter().all(|v| v.is_finite()) && l[2] > 0.0)
        {
            return bad(format!("light must be finite with z > 0, not {l:?}"));
        }
        if !(self.relief >= 0.0 && self.relief.is_finite()) {
            return bad(format!("relief must be >= 0, not {}", self.relief));
        }
        if !(0.0..=1.0).contains(&self.ambient) {
            return bad(format!("ambient must be in [0, 1], not {}", self.ambient));
        }
        if let Some(t) = &self.texture {
            t.validate()?;
        }
        if !(0.0..=1.0).contains(&self.min_visible) {
            return bad(format!(
                "min_visible must be in [0, 1], not {}",
                self.min_visible
            ));
        }
        let [e0, e1] = self.stretch;
        if !(e0 >= 1.0 && e1 >= e0 && e1 <= 20.0) {
            return bad(format!(
                "stretch must be [min, max] with 1 <= min <= max <= 20, not {:?}",
                self.stretch
            ));
        }
        if !(0.0..=1.0).contains(&self.cross_share) {
            return bad(format!(
                "cross_share must be in [0, 1], not {}",
                self.cross_share
            ));
        }
        self.augment.validate()
    }
}

/// Why painting stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The coverage target was reached (Algorithm 2 line 4).
    Covered,
    /// `max_strokes` strokes were kept.
    MaxStrokes,
    /// `max_tries` strokes were tried.
    MaxTries,
    /// Every pixel was tried.
    Exhausted,
}

/// What the painting loop did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PaintStats {
    /// The coverage target drawn for this painting (Algorithm 2 line 3).
    pub target: f32,
    /// Share of the canvas covered when painting stopped (before geometric augmentation).
    pub coverage: f32,
    /// Strokes kept.
    pub strokes: usize,
    /// Strokes tried.
    pub tries: usize,
    /// Why it stopped.
    pub stop: StopReason,
}

/// Linear value of each 8-bit sRGB code: what a stroke's [`relievo_types::Stroke::color`]
/// means when compositing (`srgb::eotf(code / 255)`).
#[must_use]
pub fn srgb_to_linear(code: u8) -> f32 {
    srgb_lut()[usize::from(code)]
}

fn srgb_lut() -> &'static [f32; 256] {
    static LUT: OnceLock<[f32; 256]> = OnceLock::new();
    LUT.get_or_init(|| std::array::from_fn(|k| srgb::eotf(k as f32 / 255.0)))
}

/// Porter–Duff "over" of one straight-alpha colour sample onto an opaque one, linear light.
#[inline]
pub(crate) fn over(dst: f32, src: f32, a: f32) -> f32 {
    a * src + (1.0 - a) * dst
}

#[inline]
fn dist2(a: &[f32], b: &[f32]) -> f32 {
    let (d0, d1, d2) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    d0 * d0 + d1 * d1 + d2 * d2
}

/// A stroke template placed on the canvas: alpha over a tight box (or nothing when nothing of
/// it lands on the canvas).
///
/// The template's anchor goes to `(cx, cy)` (continuous coordinates), turned by `rot`
/// radians, scaled by `scale` and, with `mirror`, reflected across its own x axis first.
/// Sampling is bilinear in the reduced copy of the template nearest to the scale (so that
/// small strokes do not alias); alpha is quantised to multiples of 1/255.
#[cfg(test)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn stamp(
    t: &StrokeTemplate,
    cx: f32,
    cy: f32,
    rot: f32,
    scale: f32,
    mirror: bool,
    w: usize,
    h: usize,
) -> Option<([usize; 4], Vec<f32>)> {
    let pl = Placement {
        cx,
        cy,
        rot,
        scale,
        mirror,
        stretch: 1.0,
    };
    stamp_with(t, &pl, None, w, h).map(|(b, a, _)| (b, a))
}

/// Where and how a template is placed: anchor at `(cx, cy)`, turned by `rot`, scaled by
/// `scale`, mirrored across its own x axis first with `mirror`, and stretched along its own
/// principal axis by `stretch` (1 = as it is).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Placement {
    pub cx: f32,
    pub cy: f32,
    pub rot: f32,
    pub scale: f32,
    pub mirror: bool,
    pub stretch: f32,
}

/// What [`stamp_with`] paints: the box, the shape's opacity in it and, for a textured
/// stroke, the opacity it paints with.
pub(crate) type Stamped = ([usize; 4], Vec<f32>, Option<Vec<f32>>);

/// [`stamp`] with a stretch along the template's axis and, for a textured stroke, the
/// opacity it paints with (shape × [`StrokeTexture::factor`], quantised; same box).
pub(crate) fn stamp_with(
    t: &StrokeTemplate,
    pl: &Placement,
    texture: Option<&StrokeTexture>,
    w: usize,
    h: usize,
) -> Option<Stamped> {
    let Placement {
        cx,
        cy,
        rot,
        scale,
        mirror,
        stretch,
    } = *pl;
    let levels = t.levels();
    let mut level = 0;
    let mut s_eff = scale;
    while s_eff < 0.75 && level + 1 < levels.len() {
        level += 1;
        s_eff *= 2.0;
    }
    let lvl = &levels[level];
    let (lh, lw) = lvl.dim();
    let la = lvl.as_slice().expect("standard layout");
    let k = (1u32 << level) as f32;
    let [ax, ay] = t.anchor();
    let m = if mirror { -1.0 } else { 1.0 };
    let (c, s) = (rot.cos(), rot.sin());
    // The template's own axis, for the stretch and the texture coordinates.
    let (ac, as_) = (t.axis().cos(), t.axis().sin());
    let stretch = stretch.max(1.0);

    let (tw, th) = (t.width() as f32, t.height() as f32);
    let (mut bx0, mut by0, mut bx1, mut by1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for (ux, uy) in [(0.0, 0.0), (tw, 0.0), (0.0, th), (tw, th)] {
        let (mut ox, mut oy) = (ux - ax, uy - ay);
        if stretch != 1.0 {
            let (al, acr) = ((ox * ac + oy * as_) * stretch, -ox * as_ + oy * ac);
            (ox, oy) = (al * ac - acr * as_, al * as_ + acr * ac);
        }
        let (dx, dy) = (ox, oy * m);
        let px = cx + scale * (c * dx - s * dy);
        let py = cy + scale * (s * dx + c * dy);
        bx0 = bx0.min(px);
        by0 = by0.min(py);
        bx1 = bx1.max(px);
        by1 = by1.max(py);
    }
    let clip = |v: f32, n: usize| -> usize { v.clamp(0.0, n as f32) as usize };
    let (x0, y0) = (clip(bx0.floor(), w), clip(by0.floor(), h));
    let (x1, y1) = (clip(bx1.ceil(), w), clip(by1.ceil(), h));
    if x0 >= x1 || y0 >= y1 {
        return None;
    }
    let bw = x1 - x0;
    let mut buf = vec![0.0f32; bw * (y1 - y0)];
    let mut pbuf = texture.map(|_| vec![0.0f32; bw * (y1 - y0)]);
    let inv = 1.0 / (scale * k);
    let (axk, ayk) = (ax / k, ay / k);
    let (len, thick) = (t.length().max(1.0), t.thickness().max(1.0));
    let (mut nx0, mut ny0, mut nx1, mut ny1) = (usize::MAX, usize::MAX, 0, 0);
    for y in y0..y1 {
        let dy = y as f32 + 0.5 - cy;
        for x in x0..x1 {
            let dx = x as f32 + 0.5 - cx;
            // Template coordinates (in the reduced level); a stretched stroke is unstretched
            // along the template's axis about the anchor.
            let mut ux = axk + (c * dx + s * dy) * inv;
            let mut uy = ayk + m * (-s * dx + c * dy) * inv;
            if stretch != 1.0 {
                let (ox, oy) = (ux - axk, uy - ayk);
                let (al, acr) = ((ox * ac + oy * as_) / stretch, -ox * as_ + oy * ac);
                ux = axk + al * ac - acr * as_;
                uy = ayk + al * as_ + acr * ac;
            }
            let a = quantise_alpha(bilinear(la, lw, lh, ux, uy));
            if a > 0.0 {
                let i = (y - y0) * bw + (x - x0);
                buf[i] = a;
                if let (Some(tex), Some(pb)) = (texture, pbuf.as_mut()) {
                    // Along and across the axis, level-0 template pixels from the anchor.
                    let (ox, oy) = ((ux - axk) * k, (uy - ayk) * k);
                    let (al, acr) = (ox * ac + oy * as_, -ox * as_ + oy * ac);
                    let along = al / len + 0.5;
                    pb[i] =
                        quantise_alpha(a * tex.factor(along, al * stretch / thick, acr / thick));
                }
                nx0 = nx0.min(x);
                ny0 = ny0.min(y);
                nx1 = nx1.max(x + 1);
                ny1 = ny1.max(y + 1);
            }
        }
    }
    if nx0 >= nx1 {
        return None;
    }
    let (bbox, alpha) = crop(&buf, [x0, y0, x1, y1], [nx0, ny0, nx1, ny1]);
    let paint = pbuf.map(|pb| crop(&pb, [x0, y0, x1, y1], [nx0, ny0, nx1, ny1]).1);
    Some((bbox, alpha, paint))
}

/// Sobel gradient `(gx, gy)` of the luminance of a linear RGB image, edges clamped: the
/// toolkit's [`relievo_nodes_image::raster::sobel`] times 8 (the kernels unnormalised, as the
/// painter's isophote test `|g| > 1e-6` was tuned on; exact, a power of two).
fn sobel(scene: &[f32], w: usize, h: usize) -> (Vec<f32>, Vec<f32>) {
    let grey: Vec<f32> = scene
        .chunks_exact(3)
        .map(|p| luminance(p[0], p[1], p[2]))
        .collect();
    let (g, _) = relievo_nodes_image::raster::sobel(
        relievo_nodes_image::raster::Grid::new(&grey, w, h).expect("the scene is w x h"),
    );
    g.iter().map(|v| (8.0 * v[0], 8.0 * v[1])).unzip()
}

/// A ROI candidate: error, whether uncovered, row-major index. `err < 0` = none.
#[derive(Clone, Copy, Debug)]
struct Cand {
    err: f32,
    uncovered: bool,
    idx: u32,
}

const NONE: Cand = Cand {
    err: -1.0,
    uncovered: false,
    idx: u32::MAX,
};

#[inline]
fn better(a: Cand, b: Cand) -> bool {
    a.err > b.err
        || (a.err == b.err
            && ((a.uncovered && !b.uncovered) || (a.uncovered == b.uncovered && a.idx < b.idx)))
}

/// Tile side of the argmax grid.
const TILE: usize = 16;

/// Best untried pixel of each tile.
struct Tiles {
    w: usize,
    h: usize,
    tx: usize,
    best: Vec<Cand>,
}

impl Tiles {
    fn new(w: usize, h: usize) -> Self {
        let (tx, ty) = (w.div_ceil(TILE), h.div_ceil(TILE));
        Tiles {
            w,
            h,
            tx,
            best: vec![NONE; tx * ty],
        }
    }

    fn rebuild(&mut self, t: usize, st: &State) {
        let (tx, ty) = (t % self.tx, t / self.tx);
        let mut b = NONE;
        for y in ty * TILE..((ty + 1) * TILE).min(self.h) {
            for x in tx * TILE..((tx + 1) * TILE).min(self.w) {
                let i = y * self.w + x;
                if !st.tried[i] {
                    let c = Cand {
                        err: st.err[i],
                        uncovered: st.acc[i] <= st.covered_alpha,
                        idx: i as u32,
                    };
                    if better(c, b) {
                        b = c;
                    }
                }
            }
        }
        self.best[t] = b;
    }

    fn rebuild_box(&mut self, bbox: [usize; 4], st: &State) {
        let [x0, y0, x1, y1] = bbox;
        for ty in y0 / TILE..=(y1 - 1) / TILE {
            for tx in x0 / TILE..=(x1 - 1) / TILE {
                self.rebuild(ty * self.tx + tx, st);
            }
        }
    }

    fn rebuild_pixel(&mut self, i: usize, st: &State) {
        let (x, y) = (i % self.w, i / self.w);
        self.rebuild((y / TILE) * self.tx + x / TILE, st);
    }

    fn argmax(&self) -> Cand {
        self.best
            .iter()
            .fold(NONE, |a, &b| if better(b, a) { b } else { a })
    }
}

/// Mutable per-pixel state of the loop.
struct State {
    canvas: Vec<f32>,
    err: Vec<f32>,
    acc: Vec<f32>,
    tried: Vec<bool>,
    covered_alpha: f32,
}

impl State {
    /// Composites a kept stroke (its painting opacity) onto the canvas and updates the error
    /// and the accumulated opacity; returns how many pixels became covered.
    fn put(&mut self, s: &RawStroke, col: [f32; 3], scene: &[f32], w: usize) -> usize {
        let [x0, y0, x1, y1] = s.bbox;
        let bw = x1 - x0;
        let pa = s.paint_alpha();
        let mut covered = 0;
        for y in y0..y1 {
            for x in x0..x1 {
                let a = pa[(y - y0) * bw + (x - x0)];
                if a > 0.0 {
                    let i = y * w + x;
                    for (c, &v) in self.canvas[i * 3..i * 3 + 3].iter_mut().zip(&col) {
                        *c = over(*c, v, a);
                    }
                    self.err[i] = dist2(&scene[i * 3..i * 3 + 3], &self.canvas[i * 3..i * 3 + 3]);
                    let was = self.acc[i] > self.covered_alpha;
                    self.acc[i] = over(self.acc[i], 1.0, a);
                    if !was && self.acc[i] > self.covered_alpha {
                        covered += 1;
                    }
                }
            }
        }
        covered
    }
}

/// Mean scene colour over the in-image part of the 3×3 neighbourhood of `(x, y)` (line 7).
fn mean3x3(scene: &[f32], w: usize, h: usize, x: usize, y: usize) -> [f32; 3] {
    let mut s = [0.0f32; 3];
    let mut n = 0.0f32;
    for yy in y.saturating_sub(1)..(y + 2).min(h) {
        for xx in x.saturating_sub(1)..(x + 2).min(w) {
            let p = &scene[(yy * w + xx) * 3..][..3];
            for c in 0..3 {
                s[c] += p[c];
            }
            n += 1.0;
        }
    }
    s.map(|v| v / n)
}

/// 8-bit sRGB code of a linear value.
fn to_code(v: f32) -> u8 {
    (srgb::oetf(v.clamp(0.0, 1.0)) * 255.0)
        .round()
        .clamp(0.0, 255.0) as u8
}

/// Algorithm 2, lines 1–20, on a linear RGB scene (`w·h·3` samples in `[0, 1]`): the kept
/// strokes in paint order, and what the loop did.
pub(crate) fn paint_strokes(
    scene: &[f32],
    w: usize,
    h: usize,
    lib: &StrokeLibrary,
    p: &PaintParams,
    rng: &mut Rng,
) -> (Vec<RawStroke>, PaintStats) {
    let n = w * h;
    let white = [1.0f32; 3];
    let mut st = State {
        canvas: vec![1.0; n * 3],
        err: scene.chunks_exact(3).map(|s| dist2(s, &white)).collect(),
        acc: vec![0.0; n],
        tried: vec![false; n],
        covered_alpha: p.covered_alpha,
    };
    let (gx, gy) = sobel(scene, w, h);
    let mut tiles = Tiles::new(w, h);
    for t in 0..tiles.best.len() {
        tiles.rebuild(t, &st);
    }
    let max_strokes = if p.max_strokes == 0 {
        (n / 8).clamp(64, MAX_STROKE_ID as usize)
    } else {
        p.max_strokes
    };
    let max_tries = if p.max_tries == 0 {
        max_strokes.saturating_mul(4)
    } else {
        p.max_tries
    };
    let target = rng.uniform(p.coverage[0], p.coverage[1]);
    let need = ((f64::from(target) * n as f64).ceil() as usize).min(n);
    let longer = w.max(h) as f32;
    let lut = srgb_lut();
    let templates = lib.templates();

    let mut strokes = Vec::new();
    let mut covered = 0usize;
    let mut tries = 0usize;
    let stop = loop {
        if covered >= need {
            break StopReason::Covered;
        }
        if strokes.len() >= max_strokes {
            break StopReason::MaxStrokes;
        }
        if tries >= max_tries {
            break StopReason::MaxTries;
        }
        let roi = tiles.argmax();
        if roi.err < 0.0 {
            break StopReason::Exhausted;
        }
        tries += 1;
        let ri = roi.idx as usize;
        let (rx, ry) = (ri % w, ri / w);

        // Line 7: colour; line 8: a random stroke, turned along the isophote, on the ROI.
        let code = mean3x3(scene, w, h, rx, ry).map(to_code);
        let col = code.map(|k| lut[usize::from(k)]);
        let t = &templates[rng.below(templates.len())];
        let random_dir = rng.angle();
        let flip = rng.chance(0.5);
        let mirror = rng.chance(0.5);
        let top = if p.coarse_to_fine {
            // The largest size falls log-linearly from max to min with the covered share.
            let progress = (covered as f32 / need.max(1) as f32).clamp(0.0, 1.0);
            p.stroke_size[1] * (p.stroke_size[0] / p.stroke_size[1]).powf(progress)
        } else {
            p.stroke_size[1]
        };
        let len = rng.log_uniform(p.stroke_size[0], top) * longer;
        // Options beyond Algorithm 2 draw only when they are on, so that the default
        // recipe's random sequence (and its samples) stay as they were.
        let stretch = if p.stretch == [1.0, 1.0] {
            1.0
        } else {
            rng.log_uniform(p.stretch[0], p.stretch[1])
        };
        let texture = p
            .texture
            .as_ref()
            .and_then(|tp| StrokeTexture::draw(tp, rng));
        let (g0, g1) = (gx[ri], gy[ri]);
        let dir = if g0.hypot(g1) > 1e-6 {
            g1.atan2(g0) + FRAC_PI_2
        } else {
            random_dir
        };
        let rot = dir - t.axis() + if flip { PI } else { 0.0 };
        let scale = (len.max(2.0) / t.length().max(1.0)).clamp(1e-3, 1e3);
        let placement = Placement {
            cx: rx as f32 + 0.5,
            cy: ry as f32 + 0.5,
            rot,
            scale,
            mirror,
            stretch,
        };
        let Some((bbox, alpha, paint)) = stamp_with(t, &placement, texture.as_ref(), w, h) else {
            st.tried[ri] = true;
            tiles.rebuild_pixel(ri, &st);
            continue;
        };
        let stroke = RawStroke {
            bbox,
            alpha,
            color: code,
            paint,
        };

        // Lines 9–10: keep the stroke only if the footprint error goes down.
        let [x0, y0, x1, y1] = bbox;
        let bw = x1 - x0;
        let pa = stroke.paint_alpha();
        let (mut before, mut after, mut painted) = (0.0f64, 0.0f64, 0usize);
        for y in y0..y1 {
            for x in x0..x1 {
                let a = pa[(y - y0) * bw + (x - x0)];
                if a > 0.0 {
                    let i = y * w + x;
                    let c = &st.canvas[i * 3..i * 3 + 3];
                    let nc = [
                        over(c[0], col[0], a),
                        over(c[1], col[1], a),
                        over(c[2], col[2], a),
                    ];
                    before += f64::from(st.err[i]);
                    after += f64::from(dist2(&scene[i * 3..i * 3 + 3], &nc));
                    painted += 1;
                }
            }
        }
        let keep = after < before + f64::from(p.tolerance) * painted as f64;
        if !keep {
            st.tried[ri] = true;
            tiles.rebuild_pixel(ri, &st);
            continue;
        }

        // Lines 11–16: keep it (edges and heights are derived from the kept strokes later).
        let roi_before = st.err[ri];
        covered += st.put(&stroke, col, scene, w);
        if st.err[ri] >= roi_before {
            st.tried[ri] = true;
        }
        tiles.rebuild_box(bbox, &st);
        tiles.rebuild_pixel(ri, &st);
        strokes.push(stroke);

        // An option beyond Algorithm 2: a stroke of the same colour across this one.
        if p.cross_share > 0.0 && rng.chance(p.cross_share) && strokes.len() < max_strokes {
            let t2 = &templates[rng.below(templates.len())];
            let turn = rng.uniform(40f32.to_radians(), 140f32.to_radians());
            let sign = if rng.chance(0.5) { 1.0 } else { -1.0 };
            let mirror2 = rng.chance(0.5);
            let texture2 = p
                .texture
                .as_ref()
                .and_then(|tp| StrokeTexture::draw(tp, rng));
            let crossing = Placement {
                rot: dir + sign * turn - t2.axis(),
                scale: (len.max(2.0) / t2.length().max(1.0)).clamp(1e-3, 1e3),
                mirror: mirror2,
                ..placement
            };
            if let Some((bbox2, alpha2, paint2)) =
                stamp_with(t2, &crossing, texture2.as_ref(), w, h)
            {
                let cross = RawStroke {
                    bbox: bbox2,
                    alpha: alpha2,
                    color: code,
                    paint: paint2,
                };
                covered += st.put(&cross, col, scene, w);
                tiles.rebuild_box(bbox2, &st);
                strokes.push(cross);
            }
        }
    };
    let stats = PaintStats {
        target,
        coverage: covered as f32 / n as f32,
        strokes: strokes.len(),
        tries,
        stop,
    };
    (strokes, stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;

    fn bar() -> StrokeTemplate {
        let mut a = Array2::<f32>::zeros((4, 12));
        a.fill(1.0);
        StrokeTemplate::new("bar", a).unwrap()
    }

    #[test]
    fn stamp_puts_the_anchor_on_the_point() {
        // Unrotated, unit scale, anchor (6, 2) on (10, 10): box x 4..16, y 8..12.
        let (bbox, a) = stamp(&bar(), 10.0, 10.0, 0.0, 1.0, false, 32, 32).unwrap();
        assert_eq!(bbox, [4, 8, 16, 12]);
        assert!(a.iter().all(|&v| v == 1.0), "{a:?}");
    }

    #[test]
    fn stamp_turns_by_the_rotation() {
        let (bbox, _) = stamp(&bar(), 10.0, 10.0, FRAC_PI_2, 1.0, false, 32, 32).unwrap();
        assert_eq!((bbox[2] - bbox[0], bbox[3] - bbox[1]), (4, 12));
    }

    #[test]
    fn stamp_off_the_canvas_is_nothing() {
        assert!(stamp(&bar(), -40.0, -40.0, 0.0, 1.0, false, 32, 32).is_none());
    }

    #[test]
    fn stamp_is_clipped_at_the_border() {
        let (bbox, _) = stamp(&bar(), 0.0, 0.0, 0.0, 1.0, false, 32, 32).unwrap();
        assert_eq!(bbox, [0, 0, 6, 2]);
    }

    #[test]
    fn small_stamps_still_paint() {
        let (_, a) = stamp(&bar(), 10.0, 10.0, 0.3, 0.2, true, 32, 32).unwrap();
        assert!(a.iter().any(|&v| v > 0.0));
    }

    fn bar_library() -> StrokeLibrary {
        let mut a = Array2::<f32>::zeros((3, 15));
        a.fill(1.0);
        StrokeLibrary::from_templates(vec![StrokeTemplate::new("bar", a).unwrap()])
    }

    /// Left half dark red, right half light blue, linear RGB.
    fn two_halves(w: usize, h: usize) -> Vec<f32> {
        (0..w * h)
            .flat_map(|i| {
                if i % w < w / 2 {
                    [0.3, 0.02, 0.02]
                } else {
                    [0.1, 0.3, 0.8]
                }
            })
            .collect()
    }

    #[test]
    fn bad_parameters_are_errors() {
        let d = PaintParams::default();
        let bad = [
            PaintParams {
                coverage: [0.5, 0.2],
                ..d.clone()
            },
            PaintParams {
                coverage: [0.5, 1.5],
                ..d.clone()
            },
            PaintParams {
                covered_alpha: 1.0,
                ..d.clone()
            },
            PaintParams {
                stroke_size: [0.0, 0.1],
                ..d.clone()
            },
            PaintParams {
                stroke_size: [0.1, f32::INFINITY],
                ..d.clone()
            },
            PaintParams {
                tolerance: f32::NAN,
                ..d.clone()
            },
            PaintParams {
                light: Some([0.0, 0.0, -1.0]),
                ..d.clone()
            },
            PaintParams {
                relief: -1.0,
                ..d.clone()
            },
            PaintParams {
                ambient: 2.0,
                ..d.clone()
            },
        ];
        for p in bad {
            assert!(matches!(p.validate(), Err(SynthError::Params(_))), "{p:?}");
        }
        d.validate().unwrap();
    }

    #[test]
    fn painting_stops_once_the_coverage_target_is_met() {
        let (w, h) = (48, 40);
        let p = PaintParams {
            coverage: [0.8, 0.8],
            ..PaintParams::default()
        };
        let (strokes, st) = paint_strokes(
            &two_halves(w, h),
            w,
            h,
            &bar_library(),
            &p,
            &mut Rng::new(1),
        );
        assert_eq!(st.stop, StopReason::Covered);
        assert!(st.coverage >= 0.8 && st.coverage < 0.95, "{st:?}");
        assert_eq!(st.strokes, strokes.len());
    }

    #[test]
    fn every_kept_stroke_lowers_the_error() {
        // Algorithm 2 lines 9–10 with tolerance 0: dis2 < dis1 for each kept stroke, so the
        // error of the replayed canvas falls with every stroke added.
        let (w, h) = (40, 32);
        let scene = two_halves(w, h);
        let p = PaintParams {
            tolerance: 0.0,
            ..PaintParams::default()
        };
        let (strokes, _) = paint_strokes(&scene, w, h, &bar_library(), &p, &mut Rng::new(2));
        assert!(strokes.len() > 10);
        let err = |n: usize| -> f64 {
            let r = crate::truth::replay(&strokes[..n], w, h);
            r.canvas
                .chunks_exact(3)
                .zip(scene.chunks_exact(3))
                .map(|(a, b)| f64::from(dist2(a, b)))
                .sum()
        };
        let errs: Vec<f64> = (0..=strokes.len()).map(err).collect();
        for (k, e) in errs.windows(2).enumerate() {
            assert!(
                e[1] < e[0],
                "stroke {} raised the error: {} -> {}",
                k + 1,
                e[0],
                e[1]
            );
        }
    }

    #[test]
    fn strokes_run_along_the_isophote() {
        // A vertical black stripe on white: the gradient at its edge is horizontal, so the
        // first stroke, started on the edge, runs vertically (its box is taller than wide).
        let (w, h) = (64, 64);
        let p = PaintParams {
            stroke_size: [0.3, 0.3],
            max_strokes: 1,
            ..PaintParams::default()
        };
        let mut scene = vec![1.0f32; w * h * 3];
        for y in 0..h {
            for x in 28..36 {
                scene[(y * w + x) * 3..][..3].copy_from_slice(&[0.0, 0.0, 0.0]);
            }
        }
        let (strokes, _) = paint_strokes(&scene, w, h, &bar_library(), &p, &mut Rng::new(3));
        let [x0, y0, x1, y1] = strokes[0].bbox;
        assert!(y1 - y0 > 2 * (x1 - x0), "{:?}", strokes[0].bbox);
    }

    #[test]
    fn the_stroke_colour_is_the_mean_of_the_3x3_neighbourhood() {
        let (w, h) = (3, 3);
        let scene: Vec<f32> = (0..9).flat_map(|i| [i as f32 / 8.0, 0.0, 1.0]).collect();
        let m = mean3x3(&scene, w, h, 1, 1);
        assert!(
            (m[0] - 0.5).abs() < 1e-6 && m[1] == 0.0 && m[2] == 1.0,
            "{m:?}"
        );
        let corner = mean3x3(&scene, w, h, 0, 0);
        assert!(
            (corner[0] - (0.0 + 1.0 + 3.0 + 4.0) / 32.0).abs() < 1e-6,
            "{corner:?}"
        );
    }

    #[test]
    fn painting_is_deterministic_for_a_seed() {
        let (w, h) = (32, 32);
        let scene = two_halves(w, h);
        let p = PaintParams::default();
        let a = paint_strokes(&scene, w, h, &bar_library(), &p, &mut Rng::new(9));
        let b = paint_strokes(&scene, w, h, &bar_library(), &p, &mut Rng::new(9));
        assert_eq!(a.0, b.0);
    }

    #[test]
    fn quantised_alpha_is_k_over_255() {
        for k in 0..=255u32 {
            let a = quantise_alpha(k as f32 / 255.0);
            assert_eq!(a, (f64::from(k) / 255.0) as f32);
        }
        assert_eq!(quantise_alpha(2.0), 1.0);
        assert_eq!(quantise_alpha(-1.0), 0.0);
    }

    #[test]
    fn ties_prefer_uncovered_then_lower_index() {
        let a = Cand {
            err: 1.0,
            uncovered: false,
            idx: 3,
        };
        let b = Cand {
            err: 1.0,
            uncovered: true,
            idx: 9,
        };
        let c = Cand {
            err: 1.0,
            uncovered: true,
            idx: 4,
        };
        assert!(better(b, a));
        assert!(better(c, b));
        assert!(!better(a, c));
        assert!(better(Cand { err: 2.0, ..a }, c));
        assert!(better(a, NONE));
    }

    #[test]
    fn sobel_of_a_ramp() {
        let (w, h) = (5, 4);
        let scene: Vec<f32> = (0..w * h)
            .flat_map(|i| [((i % w) as f32) * 0.1; 3])
            .collect();
        let (gx, gy) = sobel(&scene, w, h);
        assert!((gx[w + 2] - 0.8).abs() < 1e-5, "{}", gx[w + 2]);
        assert!(gy[w + 2].abs() < 1e-6);
    }
}
