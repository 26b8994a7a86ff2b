//! The layered painter of the painted sets, after Hertzmann's "Painterly rendering with curved
//! brush strokes of multiple sizes" (SIGGRAPH 1998) — not the thesis's Algorithm 2.
//!
//! Strokes are planned on a [`PLAN`]-pixel reference ([`crate::scenes::Reference`]), coarse
//! brush first: for each radius `R` (largest first), the canvas is compared with the
//! reference on a grid of spacing `R`; in every cell whose mean error exceeds the threshold
//! `T`, a stroke starts at the cell's worst pixel, takes the reference's (palette) colour
//! there, and grows in steps of `R` along the normal of the blurred reference luminance's
//! gradient (along the isophote; the sign keeps the previous direction, a curvature filter
//! `f_c` smooths turns; where the gradient vanishes a smooth orientation field steers) until it
//! leaves its colour's band, reaches the painting's edge, or `max_len` steps. A layer's
//! strokes are painted in random order, then the next, finer radius fixes what is left.
//!
//! A stroke is rendered by stamping a real brush-tip image ([`Tips`]: the bundled oil and
//! scanned-ink brushes of `data/brushes/`) along a Catmull–Rom curve through its points, the
//! tip's long axis along the path, opacity the maximum over the stamps times the stroke's
//! opacity. Rendering at any size scales the planned geometry, so a painting at 512 pixels has
//! the strokes of the one at 256.
//!
//! The threshold and the radii are searched (a few deterministic tries) so that a painting
//! has [`PainterParams::count`] strokes once those less than [`PainterParams::min_visible`]
//! visible are dropped.

use ndarray::Array2;
use relievo_nodes_image::srgb;
use relievo_nodes_synth::{StrokeLibrary, srgb_to_linear};

use crate::brush::AlphaPatch;
use crate::compose::{Layered, composite, crop_stroke};
use crate::noise::Noise;
use crate::paper::{Ground, background};
use crate::rng::Rng;
use crate::scenes::{PLAN, Reference, blur};

/// Parameters of the painter.
#[derive(Clone, Debug, PartialEq)]
pub struct PainterParams {
    /// Largest brush radius, in [`PLAN`] pixels: a range to draw from per painting.
    pub radius: [f32; 2],
    /// Each finer radius is this share of the previous one.
    pub radius_ratio: f32,
    /// Number of brush sizes (layers).
    pub layers: usize,
    /// Mean error (RGB distance, 8-bit sRGB units) above which a grid cell gets a stroke.
    pub threshold: f32,
    /// Steps a stroke takes before it may stop at a colour change.
    pub min_len: usize,
    /// Most steps of a stroke.
    pub max_len: usize,
    /// Curvature filter `f_c`: 1 follows the isophote at once, 0 goes straight.
    pub curvature: f32,
    /// The luminance is blurred by this times the radius before its gradient is taken.
    pub blur: f32,
    /// Stroke opacity: a range to draw from per stroke.
    pub opacity: [f32; 2],
    /// Wanted strokes per painting (inclusive), after hidden ones are dropped.
    pub count: [usize; 2],
    /// Strokes less visible than this share of their region are dropped.
    pub min_visible: f64,
}

impl Default for PainterParams {
    fn default() -> Self {
        PainterParams {
            radius: [14.0, 22.0],
            radius_ratio: 0.55,
            layers: 3,
            threshold: 40.0,
            min_len: 2,
            max_len: 7,
            curvature: 0.8,
            blur: 0.5,
            opacity: [0.9, 1.0],
            count: [58, 341],
            min_visible: 0.3,
        }
    }
}

/// One planned stroke, in [`PLAN`] pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedStroke {
    /// The path's control points (at least one).
    pub points: Vec<[f32; 2]>,
    /// Direction at the first point (unit), for one-point strokes.
    pub start_dir: [f32; 2],
    /// Brush radius (half the stroke's width).
    pub radius: f32,
    /// Palette index of its colour.
    pub band: u8,
    /// Colour, 8-bit sRGB.
    pub colour: [u8; 3],
    /// Index of its brush tip in [`Tips`].
    pub tip: usize,
    /// Opacity.
    pub opacity: f32,
    /// Its layer (0 = coarsest brush).
    pub layer: u32,
}

/// A brush tip: an alpha map with its principal axis and the half extents of its solid part
/// along and across it.
#[derive(Clone, Debug)]
struct Tip {
    alpha: Array2<f32>,
    centre: [f32; 2],
    axis: [f32; 2],
    half_len: f32,
    half_wid: f32,
}

/// The brush tips: the bundled real brushes (4 oil textures, 40 scanned flat-brush ink
/// strokes; see `data/brushes/README.md`).
#[derive(Clone, Debug)]
pub struct Tips {
    tips: Vec<Tip>,
}

impl Tips {
    /// The bundled brushes of `relievo-nodes-synth` ([`StrokeLibrary::bundled`]).
    #[must_use]
    pub fn bundled() -> Self {
        let lib = StrokeLibrary::bundled();
        let tips = lib
            .templates()
            .iter()
            .map(|t| {
                let a = t.alpha().clone();
                let (ux, uy) = (t.axis().cos(), t.axis().sin());
                let (mut m, mut cx, mut cy) = (0.0f32, 0.0f32, 0.0f32);
                for ((y, x), &v) in a.indexed_iter() {
                    m += v;
                    cx += v * (x as f32 + 0.5);
                    cy += v * (y as f32 + 0.5);
                }
                let (cx, cy) = (cx / m.max(1e-6), cy / m.max(1e-6));
                let (mut hl, mut hw) = (0.5f32, 0.5f32);
                for ((y, x), &v) in a.indexed_iter() {
                    if v > 0.5 {
                        let (dx, dy) = (x as f32 + 0.5 - cx, y as f32 + 0.5 - cy);
                        hl = hl.max((dx * ux + dy * uy).abs());
                        hw = hw.max((-dx * uy + dy * ux).abs());
                    }
                }
                Tip {
                    alpha: a,
                    centre: [cx, cy],
                    axis: [ux, uy],
                    half_len: hl,
                    half_wid: hw,
                }
            })
            .collect();
        Tips { tips }
    }

    /// Number of tips.
    #[must_use]
    pub fn len(&self) -> usize {
        self.tips.len()
    }

    /// Whether there is none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.tips.is_empty()
    }
}

fn bilinear(a: &Array2<f32>, x: f32, y: f32) -> f32 {
    let (h, w) = a.dim();
    let (fx, fy) = (x - 0.5, y - 0.5);
    if !(fx > -1.0 && fy > -1.0 && fx < w as f32 && fy < h as f32) {
        return 0.0;
    }
    let (x0, y0) = (fx.floor(), fy.floor());
    let (tx, ty) = (fx - x0, fy - y0);
    let at = |xx: isize, yy: isize| {
        if xx < 0 || yy < 0 || xx >= w as isize || yy >= h as isize {
            0.0
        } else {
            a[[yy as usize, xx as usize]]
        }
    };
    let (x0, y0) = (x0 as isize, y0 as isize);
    let top = at(x0, y0) * (1.0 - tx) + at(x0 + 1, y0) * tx;
    let bottom = at(x0, y0 + 1) * (1.0 - tx) + at(x0 + 1, y0 + 1) * tx;
    top * (1.0 - ty) + bottom * ty
}

/// Points along a Catmull–Rom curve through `pts`, about `step` apart, with unit tangents.
fn curve(pts: &[[f32; 2]], start_dir: [f32; 2], step: f32) -> Vec<([f32; 2], [f32; 2])> {
    if pts.len() == 1 {
        return vec![(pts[0], start_dir)];
    }
    let n = pts.len();
    let at = |i: isize| pts[i.clamp(0, n as isize - 1) as usize];
    let mut out = Vec::new();
    for i in 0..n - 1 {
        let (p0, p1, p2, p3) = (
            at(i as isize - 1),
            at(i as isize),
            at(i as isize + 1),
            at(i as isize + 2),
        );
        let len = ((p2[0] - p1[0]).powi(2) + (p2[1] - p1[1]).powi(2)).sqrt();
        let k = (len / step).ceil().max(1.0) as usize;
        for j in 0..k {
            let t = j as f32 / k as f32;
            let (t2, t3) = (t * t, t * t * t);
            let pos = [0, 1].map(|c| {
                0.5 * (2.0 * p1[c]
                    + (p2[c] - p0[c]) * t
                    + (2.0 * p0[c] - 5.0 * p1[c] + 4.0 * p2[c] - p3[c]) * t2
                    + (3.0 * p1[c] - p0[c] - 3.0 * p2[c] + p3[c]) * t3)
            });
            let d = [0, 1].map(|c| {
                0.5 * ((p2[c] - p0[c])
                    + 2.0 * (2.0 * p0[c] - 5.0 * p1[c] + 4.0 * p2[c] - p3[c]) * t
                    + 3.0 * (3.0 * p1[c] - p0[c] - 3.0 * p2[c] + p3[c]) * t2)
            });
            let dl = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-6);
            out.push((pos, [d[0] / dl, d[1] / dl]));
        }
    }
    let (a, b) = (pts[n - 2], pts[n - 1]);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let dl = (dx * dx + dy * dy).sqrt().max(1e-6);
    out.push((b, [dx / dl, dy / dl]));
    out
}

/// Renders a planned stroke at `scale` painting pixels per [`PLAN`] pixel, clipped to the
/// `w`×`h` painting: the tip stamped along the path (maximum), times the stroke's opacity.
/// `None` when nothing of it falls inside.
#[must_use]
pub fn render_stroke(
    s: &PlannedStroke,
    tips: &Tips,
    scale: f32,
    w: usize,
    h: usize,
) -> Option<AlphaPatch> {
    let tip = &tips.tips[s.tip % tips.tips.len()];
    let hw = s.radius * scale;
    let hl = hw * (tip.half_len / tip.half_wid).clamp(1.0, 1.5);
    let pts: Vec<[f32; 2]> = s
        .points
        .iter()
        .map(|p| [p[0] * scale, p[1] * scale])
        .collect();
    let stamps = curve(&pts, s.start_dir, (0.2 * hw).max(0.5));
    let reach = hl.max(hw) * 1.3 + 1.0;
    let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for (p, _) in &stamps {
        (x0, y0, x1, y1) = (x0.min(p[0]), y0.min(p[1]), x1.max(p[0]), y1.max(p[1]));
    }
    let bx0 = (x0 - reach).floor().max(0.0) as usize;
    let by0 = (y0 - reach).floor().max(0.0) as usize;
    let bx1 = ((x1 + reach).ceil().max(0.0) as usize).min(w);
    let by1 = ((y1 + reach).ceil().max(0.0) as usize).min(h);
    if bx0 >= bx1 || by0 >= by1 {
        return None;
    }
    let bw = bx1 - bx0;
    let mut alpha = vec![0.0f32; bw * (by1 - by0)];
    let [tux, tuy] = tip.axis;
    for (c, u) in &stamps {
        let sx0 = ((c[0] - reach).floor().max(bx0 as f32)) as usize;
        let sy0 = ((c[1] - reach).floor().max(by0 as f32)) as usize;
        let sx1 = ((c[0] + reach).ceil() as usize).min(bx1);
        let sy1 = ((c[1] + reach).ceil() as usize).min(by1);
        for y in sy0..sy1 {
            for x in sx0..sx1 {
                let (dx, dy) = (x as f32 + 0.5 - c[0], y as f32 + 0.5 - c[1]);
                let a = (dx * u[0] + dy * u[1]) / hl;
                let b = (-dx * u[1] + dy * u[0]) / hw;
                if a.abs() > 1.3 || b.abs() > 1.3 {
                    continue;
                }
                let qx = tip.centre[0] + a * tip.half_len * tux - b * tip.half_wid * tuy;
                let qy = tip.centre[1] + a * tip.half_len * tuy + b * tip.half_wid * tux;
                let v = bilinear(&tip.alpha, qx, qy);
                let o = &mut alpha[(y - by0) * bw + (x - bx0)];
                *o = o.max(v);
            }
        }
    }
    for a in &mut alpha {
        *a = (*a * s.opacity).clamp(0.0, 1.0);
    }
    Some(AlphaPatch {
        origin: [bx0, by0],
        width: bw,
        alpha,
    })
}

/// 8-bit sRGB codes of a linear RGB pixel.
fn codes(px: &[f32]) -> [f32; 3] {
    [0, 1, 2].map(|c| srgb::oetf(px[c].clamp(0.0, 1.0)) * 255.0)
}

fn rgb_dist(a: [f32; 3], b: [f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The reference's palette colour at every pixel, 8-bit sRGB as reals.
fn target_of(reference: &Reference) -> Vec<[f32; 3]> {
    reference
        .index
        .iter()
        .map(|&i| reference.palette[usize::from(i)].map(f32::from))
        .collect()
}

/// One layer of Hertzmann's painter at brush radius `radius`: a stroke in every grid cell
/// whose mean error exceeds `t` (every cell when `cover_all`), painted into `canvas` in
/// random order.
#[allow(clippy::too_many_arguments)]
fn plan_layer(
    reference: &Reference,
    target: &[[f32; 3]],
    canvas: &mut relievo_types::Image,
    tips: &Tips,
    p: &PainterParams,
    t: f32,
    radius: f32,
    layer: u32,
    cover_all: bool,
    orient: &Noise,
    rng: &mut Rng,
) -> Vec<PlannedStroke> {
    let n = PLAN;
    let lum = blur(&reference.luminance, n, p.blur * radius);
    let grad = |x: usize, y: usize| {
        let at = |xx: isize, yy: isize| {
            lum[(yy.clamp(0, n as isize - 1) as usize) * n + xx.clamp(0, n as isize - 1) as usize]
        };
        let (x, y) = (x as isize, y as isize);
        (
            (at(x + 1, y) - at(x - 1, y)) * 0.5,
            (at(x, y + 1) - at(x, y - 1)) * 0.5,
        )
    };
    let err: Vec<f32> = canvas
        .as_slice()
        .chunks_exact(3)
        .zip(target)
        .map(|(c, r)| rgb_dist(codes(c), *r))
        .collect();
    let step = radius.max(1.0);
    let cells = (n as f32 / step).ceil() as usize;
    let mut layer_strokes = Vec::new();
    for gy in 0..cells {
        for gx in 0..cells {
            let (cx0, cy0) = ((gx as f32 * step) as usize, (gy as f32 * step) as usize);
            let cx1 = (((gx + 1) as f32 * step) as usize).min(n);
            let cy1 = (((gy + 1) as f32 * step) as usize).min(n);
            if cx0 >= cx1 || cy0 >= cy1 {
                continue;
            }
            let (mut sum, mut worst, mut at) = (0.0f32, -1.0f32, (cx0, cy0));
            for y in cy0..cy1 {
                for x in cx0..cx1 {
                    let e = err[y * n + x];
                    sum += e;
                    if e > worst {
                        (worst, at) = (e, (x, y));
                    }
                }
            }
            // The first layer covers the canvas (Hertzmann's canvas starts infinitely far
            // from the reference); finer ones fix only what is off by more than `t`.
            if !cover_all && sum / ((cx1 - cx0) * (cy1 - cy0)) as f32 <= t {
                continue;
            }
            let band = reference.index[at.1 * n + at.0];
            let colour = reference.palette[usize::from(band)];
            let mut pts = vec![[at.0 as f32 + 0.5, at.1 as f32 + 0.5]];
            let mut last = [0.0f32, 0.0];
            let mut start_dir = [1.0f32, 0.0];
            for i in 0..p.max_len {
                let [x, y] = *pts.last().expect("one point");
                let (xi, yi) = (x as usize, y as usize);
                let (gx_, gy_) = grad(xi, yi);
                let gm = (gx_ * gx_ + gy_ * gy_).sqrt();
                let mut d = if gm > 2e-4 {
                    [-gy_ / gm, gx_ / gm]
                } else {
                    let a = orient.fbm(x / n as f32 * 3.0, y / n as f32 * 3.0, 2)
                        * std::f32::consts::TAU
                        * 2.0;
                    [a.cos(), a.sin()]
                };
                if i == 0 {
                    start_dir = d;
                }
                if last[0] * d[0] + last[1] * d[1] < 0.0 {
                    d = [-d[0], -d[1]];
                }
                if i > 0 {
                    let f = p.curvature;
                    d = [
                        f * d[0] + (1.0 - f) * last[0],
                        f * d[1] + (1.0 - f) * last[1],
                    ];
                    let l = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-6);
                    d = [d[0] / l, d[1] / l];
                }
                let next = [x + radius * d[0], y + radius * d[1]];
                if next[0] < 0.0 || next[1] < 0.0 || next[0] >= n as f32 || next[1] >= n as f32 {
                    break;
                }
                let ni = (next[1] as usize) * n + next[0] as usize;
                if i + 1 > p.min_len && (reference.index[ni] != band || err[ni] < 1.0) {
                    break;
                }
                pts.push(next);
                last = d;
            }
            layer_strokes.push(PlannedStroke {
                points: pts,
                start_dir,
                radius,
                band,
                colour,
                tip: rng.below(tips.len()),
                opacity: rng.uniform(p.opacity[0], p.opacity[1]),
                layer,
            });
        }
    }
    rng.shuffle(&mut layer_strokes);
    let rendered: Vec<relievo_types::Stroke> = layer_strokes
        .iter()
        .filter_map(|s| {
            let patch = render_stroke(s, tips, 1.0, n, n)?;
            crop_stroke(
                1,
                s.layer,
                s.colour,
                patch.origin,
                patch.width,
                &patch.alpha,
            )
        })
        .collect();
    *canvas = composite(canvas, &rendered);
    layer_strokes
}

/// Plans the strokes of one painting over `ground` ([`PLAN`]², linear RGB) with threshold
/// `t` and largest radius `r1`: the first layer covers the canvas (Hertzmann's canvas starts
/// infinitely far from the reference), finer ones fix only what is off by more than `t`.
/// Strokes less than [`PainterParams::min_visible`] visible are then dropped, which
/// uncovers what they showed, so a fill layer at the finest radius (on top) repaints what is
/// left wrong; twice.
fn plan_with(
    reference: &Reference,
    ground: &relievo_types::Image,
    tips: &Tips,
    p: &PainterParams,
    t: f32,
    r1: f32,
    rng: &mut Rng,
) -> Vec<PlannedStroke> {
    let target = target_of(reference);
    let orient = Noise::new(rng.next_u64());
    let mut canvas = ground.clone();
    let mut all = Vec::new();
    let mut radius = r1;
    for layer in 0..p.layers {
        all.extend(plan_layer(
            reference,
            &target,
            &mut canvas,
            tips,
            p,
            t,
            radius,
            layer as u32,
            layer == 0,
            &orient,
            rng,
        ));
        radius *= p.radius_ratio;
    }
    let finest = radius / p.radius_ratio;
    for _ in 0..2 {
        let (layered, kept) = render_all(&all, tips, ground, PLAN, p.min_visible);
        all = kept.into_iter().map(|i| all[i].clone()).collect();
        let mut canvas = layered.render();
        let fill = plan_layer(
            reference,
            &target,
            &mut canvas,
            tips,
            p,
            t,
            finest,
            p.layers as u32,
            false,
            &orient,
            rng,
        );
        if fill.is_empty() {
            break;
        }
        all.extend(fill);
    }
    all
}

/// Renders planned strokes at `size`×`size` over `ground`, drops those less than
/// `min_visible` visible, and returns the painting's parts with the kept strokes' indices
/// into `strokes`.
fn render_all(
    strokes: &[PlannedStroke],
    tips: &Tips,
    ground: &relievo_types::Image,
    size: usize,
    min_visible: f64,
) -> (Layered, Vec<usize>) {
    let scale = size as f32 / PLAN as f32;
    let (index, rendered): (Vec<usize>, Vec<relievo_types::Stroke>) = strokes
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            let patch = render_stroke(s, tips, scale, size, size)?;
            let st = crop_stroke(
                i as u32 + 1,
                s.layer,
                s.colour,
                patch.origin,
                patch.width,
                &patch.alpha,
            )?;
            Some((i, st))
        })
        .unzip();
    let mut layered = Layered {
        background: ground.clone(),
        strokes: rendered,
    };
    let kept = layered
        .drop_hidden(min_visible)
        .into_iter()
        .map(|k| index[k])
        .collect();
    (layered, kept)
}

/// Paints `reference` at `size`×`size` on primed canvas: plans the strokes at [`PLAN`]
/// pixels (searching threshold and radius so that the kept strokes number
/// [`PainterParams::count`]), renders them at `size`, and drops the strokes less than
/// [`PainterParams::min_visible`] visible there. A pure function of its arguments.
#[must_use]
pub fn paint(reference: &Reference, params: &PainterParams, seed: u64, size: usize) -> Layered {
    let tips = Tips::bundled();
    let mut rng = Rng::derived(&[seed, 0x9a17]);
    let ground_seed = rng.next_u64();
    let plan_ground = background(PLAN, PLAN, Ground::Canvas, ground_seed);
    let mut t = params.threshold;
    let mut r1 = rng.uniform(params.radius[0], params.radius[1]);
    let mut best: Option<(usize, Vec<PlannedStroke>)> = None;
    for attempt in 0..8u64 {
        let mut prng = Rng::derived(&[seed, 0x91a2, attempt]);
        let planned = plan_with(reference, &plan_ground, &tips, params, t, r1, &mut prng);
        let (_, kept) = render_all(&planned, &tips, &plan_ground, PLAN, params.min_visible);
        let count = kept.len();
        let strokes: Vec<PlannedStroke> = kept.iter().map(|&i| planned[i].clone()).collect();
        let miss = |c: usize| {
            if c < params.count[0] {
                params.count[0] - c
            } else {
                c.saturating_sub(params.count[1])
            }
        };
        if best.as_ref().is_none_or(|(c, _)| miss(count) < miss(*c)) {
            best = Some((count, strokes));
        }
        if miss(count) == 0 {
            break;
        }
        if count > params.count[1] {
            t *= 1.5;
            r1 *= 1.12;
        } else {
            t /= 1.5;
            r1 /= 1.12;
        }
    }
    let strokes = best.map(|(_, s)| s).unwrap_or_default();
    let ground = background(size, size, Ground::Canvas, ground_seed);
    render_all(&strokes, &tips, &ground, size, params.min_visible).0
}

/// Linear value of a palette colour (for tests and previews).
#[must_use]
pub fn linear(c: [u8; 3]) -> [f32; 3] {
    c.map(srgb_to_linear)
}
