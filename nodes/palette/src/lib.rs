//! Palette extraction for relievo: the convex hull of a painting's colours in RGB space,
//! progressively simplified to a few vertices, which become the colours of single-colour
//! paint layers (thesis §4.1.1, after Tan, Lien & Gingold 2016, "Decomposing images into
//! layers via RGB-space geometry", §3.1).
//!
//! # Method ([`hull_palette`])
//!
//! 1. **Colours** ([`ColorSet`]): every pixel is quantised to its 8-bit sRGB code and the
//!    distinct codes are kept with their pixel counts (a 256 px painting has ~10⁴ of them).
//! 2. **Hull** ([`Hull`]): their convex hull, by quickhull, in **sRGB-encoded `[0, 1]³`** —
//!    the space Tan et al. work in and that their reference palettes are given in (the input
//!    [`Image`] is linear light; it is encoded with the exact sRGB curve first).
//! 3. **Simplification** ([`simplify`]): edge collapses, each placing the new vertex where a
//!    small LP says (on or outside every face plane around the edge, which keeps every colour
//!    inside) and choosing the edge that adds the least volume; the hull is recomputed after
//!    each collapse. It stops at `n` vertices ([`PaletteSize::Fixed`]) or, in
//!    [`PaletteSize::Auto`] mode, before the first collapse that would leave the colours
//!    more than a threshold outside the *clipped* palette.
//! 4. **Clipping**: the vertices are clamped to the RGB cube (as Tan et al. do); the RMS
//!    distance of the pixels left outside the hull of the clamped palette is reported as
//!    [`Palette::rms_outside`].
//! 5. **Layer order** ([`LayerOrder`]): by default the background (layer 0, opaque) is the
//!    palette colour nearest the image's most common colour, and the other layers follow by
//!    decreasing luminance.
//!
//! The geometry is in sRGB-encoded space; [`Palette::colors`] gives the colours sRGB-encoded
//! in layer order (background first), [`Palette::linear`] in linear light.

#![deny(missing_docs)]

mod colors;
mod flat;
mod geom;
mod hull;
mod modes;
pub mod nodes;
mod palette;
mod simplify;

pub use colors::{ColorSet, srgb_code};
pub use flat::flat_candidates;
pub use hull::Hull;
pub use modes::colour_modes;
pub use nodes::register;
pub use nodes::swatch;
pub use palette::Palette;
pub use simplify::{Objective, min_vertices, simplify};

use relievo_types::Image;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::ops::ControlFlow;
use thiserror::Error;

/// How many colours the palette has.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub enum PaletteSize {
    /// `Fixed(n)`: simplify the hull to `n` vertices (at least 4 for a colour set that spans
    /// 3-D; fewer are returned only when the colours' own hull has fewer vertices, or when no
    /// further collapse is possible or one collapse swallowed two vertices).
    Fixed(u32),
    /// `Auto(rms)`: simplify while the pixels stay within an RMS distance `rms` (sRGB `[0, 1]`
    /// units; `0.00784` ≈ 2/255) of the hull of the palette clipped to the RGB cube, and stop
    /// before the first collapse that exceeds it. Never more than `auto_max` colours.
    Auto(f64),
}

impl Default for PaletteSize {
    /// `Auto(0.01)`: the painting decides how many colours it has (thesis §4.1.1 leaves n to
    /// the user; a fixed n is wrong for ink on paper and for most paintings).
    fn default() -> Self {
        PaletteSize::Auto(0.01)
    }
}

/// The order of the layers (the first is the opaque background).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
pub enum LayerOrder {
    /// Background: the palette colour nearest the image's most common colour (the
    /// pixel-weighted mean of the fullest cell of a 16³ grid over the sRGB cube); then the
    /// other colours by decreasing luminance (Rec. 709 `Y` of linear RGB).
    #[default]
    Auto,
    /// By decreasing luminance: the lightest colour is the background.
    LightFirst,
    /// By increasing luminance: the darkest colour is the background.
    DarkFirst,
    /// Given colours (sRGB, 0–255), in layer order: each picks the nearest palette colour
    /// not yet picked; colours left over follow by decreasing luminance.
    Given(Vec<[f32; 3]>),
}

/// Parameters of [`hull_palette`] and of the `palette.hull` node.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct HullParams {
    /// Palette size: `Fixed(n)` (n ≥ 4 for a colourful image) or `Auto(rms)` (stop before the
    /// clipped palette leaves the pixels more than `rms` outside, RMS in sRGB [0, 1] units).
    pub size: PaletteSize,
    /// `Auto` mode only: the most colours it may return.
    #[schemars(range(min = 1, max = 256))]
    pub auto_max: u32,
    /// `Auto` mode only: stop before a collapse puts a palette colour farther than this (sRGB
    /// `[0, 1]` units) from every colour of the painting. Hull simplification keeps every
    /// colour inside, so the outside RMS alone never stops it before a tetrahedron: two inks
    /// then merge into one colour that was never painted. 0 turns the test off.
    pub auto_reach: f64,
    /// `Auto` mode only: also try palettes of one colour, two (the extremes along the colours'
    /// principal axis) and flat polygons (the colours projected on their principal plane), and
    /// take the smallest within `rms`: a painting in one ink on paper has two colours although
    /// its noisy pixels span 3-D (Tan et al. stop at a tetrahedron).
    pub flat: bool,
    /// `Auto` mode only: the painting's colour modes carrying at least this share of the
    /// pixels each become palette colours too ([`colour_modes`]); 0 turns them off (the
    /// thesis: hull vertices only). A colour inside the hull (the middle of a narrow ramp of
    /// paints) is otherwise only a blend of the hull's corners, and its strokes are in no
    /// layer.
    pub modes: f64,
    /// The neighbourhood (L∞, sRGB `[0, 1]`; 8-bit steps) whose pixels make up a mode.
    pub mode_radius: f64,
    /// Two modes are at least this far apart (sRGB `[0, 1]`): denser ones first.
    pub mode_separation: f64,
    /// A hull vertex within this distance (sRGB `[0, 1]`) of a mode is the mode's colour and is
    /// dropped (the hull's corner lies just outside the noisy pixels of a paint).
    pub mode_cover: f64,
    /// Layer order: `Auto` (background nearest the most common colour, then by decreasing
    /// luminance), `LightFirst`, `DarkFirst` or `Given([(r, g, b), ..])` (sRGB 0–255).
    pub order: LayerOrder,
    /// What the per-edge LP minimises: `Distance` (Σ distances to the face planes, Tan et
    /// al.'s code) or `Volume` (the added volume). Edges are ranked by added volume either way.
    pub objective: Objective,
    /// Clamp the palette colours to the RGB cube `[0, 1]³` (as Tan et al. do; the colours a
    /// hull vertex outside the cube would stand for cannot be painted). Off, the palette is
    /// the simplified hull itself and contains every colour, but may leave the cube.
    pub clip: bool,
    /// `palette.hull` node only: also write the swatch as an 8-bit sRGB PNG to this path
    /// (relative to the graph file); empty (the default) writes nothing.
    #[schemars(extend("x-relievo-output" = "file"))]
    pub swatch_png: String,
}

impl Default for HullParams {
    fn default() -> Self {
        HullParams {
            size: PaletteSize::default(),
            auto_max: 12,
            auto_reach: 0.08,
            flat: true,
            modes: 0.02,
            mode_radius: 2.0 / 255.0,
            mode_separation: 0.024,
            mode_cover: 0.08,
            order: LayerOrder::Auto,
            objective: Objective::Distance,
            clip: true,
            swatch_png: String::new(),
        }
    }
}

/// Why a palette could not be made.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum PaletteError {
    /// No colours: every pixel is transparent (or the point set is empty).
    #[error("the image has no opaque pixels, so no colours to build a palette from")]
    NoColours,
    /// A colour coordinate is NaN or infinite.
    #[error("a colour coordinate is NaN or infinite")]
    NonFinite,
    /// The requested size cannot enclose the colours.
    #[error(
        "a palette of {n} colours cannot enclose colours that span {dim}-D; use at least {min} \
         (the colours' own hull has {hull} vertices)"
    )]
    TooSmall {
        /// Requested size.
        n: u32,
        /// Affine dimension of the colour set.
        dim: usize,
        /// Smallest size possible.
        min: usize,
        /// Vertices of the unsimplified hull.
        hull: usize,
    },
    /// A bad parameter.
    #[error("{0}")]
    Param(String),
    /// The hull construction failed.
    #[error("convex hull: {0}")]
    Hull(String),
}

/// The palette of `img`: the simplified RGB convex hull of its colours (see the
/// [crate documentation](crate) for the method).
///
/// An image of a single colour gives a one-colour palette; grey images give palettes on the
/// grey axis (a segment: black-most and white-most grey); flat colour sets give polygons.
///
/// # Errors
/// [`PaletteError::NoColours`] for an image without opaque pixels,
/// [`PaletteError::TooSmall`] for `Fixed(n)` below what the colours' dimension allows
/// (n < 4 for colours spanning 3-D), [`PaletteError::Param`] for a bad parameter,
/// [`PaletteError::Hull`] if the hull construction fails.
pub fn hull_palette(img: &Image, params: &HullParams) -> Result<Palette, PaletteError> {
    let colors = ColorSet::from_image(img)?;
    palette_of_colors(&colors, params)
}

/// As [`hull_palette`], from an already collected [`ColorSet`].
///
/// # Errors
/// As [`hull_palette`].
pub fn palette_of_colors(colors: &ColorSet, params: &HullParams) -> Result<Palette, PaletteError> {
    let full = Hull::from_points(&colors.colors)?;
    let simplified = simplified_hull(colors, &full, params)?;
    Ok(finish(colors, &simplified, params))
}

/// The simplified (not yet clipped) hull for `params.size`.
///
/// # Errors
/// As [`hull_palette`].
pub fn simplified_hull(
    colors: &ColorSet,
    full: &Hull,
    params: &HullParams,
) -> Result<Hull, PaletteError> {
    let min = min_vertices(full.dimension());
    match params.size {
        PaletteSize::Fixed(n) => {
            if n == 0 {
                return Err(PaletteError::Param(
                    "palette size must be at least 1".into(),
                ));
            }
            if (n as usize) < min && full.vertices().len() > n as usize {
                return Err(PaletteError::TooSmall {
                    n,
                    dim: full.dimension(),
                    min,
                    hull: full.vertices().len(),
                });
            }
            Ok(simplify(full, n as usize, params.objective, |_| {
                ControlFlow::Continue(())
            }))
        }
        PaletteSize::Auto(rms) => {
            if !(rms.is_finite() && rms >= 0.0) {
                return Err(PaletteError::Param(format!(
                    "Auto(rms): rms must be a finite number ≥ 0, not {rms}"
                )));
            }
            if (params.auto_max as usize) < min {
                return Err(PaletteError::Param(format!(
                    "auto_max must be at least {min} for colours that span {}-D, not {}",
                    full.dimension(),
                    params.auto_max
                )));
            }
            let mut best = full.clone();
            let reach = params.auto_reach;
            // A collapse replaces two vertices by one and keeps the others: each vertex's
            // nearest-colour distance is measured once (by its exact coordinates).
            let mut nearest: HashMap<[u64; 3], f64> = HashMap::new();
            let index = colors.nearest_index();
            let mut farthest_vertex = |h: &Hull| {
                h.vertices()
                    .iter()
                    .map(|v| {
                        *nearest
                            .entry(v.map(f64::to_bits))
                            .or_insert_with(|| index.nearest_distance(*v))
                    })
                    .fold(0.0, f64::max)
            };
            let last = simplify(full, min, params.objective, |h| {
                let err = match h.clipped() {
                    Ok(c) if c == *h => 0.0,
                    Ok(c) => colors.rms_outside(&c),
                    Err(_) => f64::INFINITY,
                };
                if err > rms {
                    return ControlFlow::Break(());
                }
                if reach > 0.0 && farthest_vertex(h) > reach {
                    return ControlFlow::Break(());
                }
                best = h.clone();
                ControlFlow::Continue(())
            });
            let _ = last;
            if best.vertices().len() > params.auto_max as usize {
                best = simplify(&best, params.auto_max as usize, params.objective, |_| {
                    ControlFlow::Continue(())
                });
            }
            // Nearly flat colour sets (ink on paper): fewer colours than the hull's dimension
            // allows, when they leave the pixels within `rms` too.
            if params.flat {
                for cand in flat::flat_candidates(colors) {
                    if cand.vertices().len() >= best.vertices().len() {
                        break;
                    }
                    // The RMS is dominated by the paper; a rare colour the flat palette leaves
                    // far outside (an ink of one stroke) shows in the high quantile.
                    let (err, far) = cand.clipped().map_or((f64::INFINITY, f64::INFINITY), |c| {
                        (colors.rms_outside(&c), colors.outside_quantile(&c, 0.999))
                    });
                    if err <= rms && (reach <= 0.0 || far <= reach) {
                        best = cand;
                        break;
                    }
                }
            }
            Ok(best)
        }
    }
}

/// Clips a simplified hull to the RGB cube and orders it into a [`Palette`].
///
/// Vertices are clamped to `[0, 1]³` (when `params.clip`); vertices that clamping brings within half an 8-bit
/// step of one another are merged (a colour twice is no use to a decomposition). The
/// reported [`Palette::rms_outside`] is measured against the hull of the clamped colours.
fn finish(colors: &ColorSet, hull: &Hull, params: &HullParams) -> Palette {
    let clamp = |c: f64| if params.clip { c.clamp(0.0, 1.0) } else { c };
    let mut pts: Vec<[f64; 3]> = hull.vertices().iter().map(|p| p.map(clamp)).collect();
    if matches!(params.size, PaletteSize::Auto(_)) && params.modes > 0.0 {
        pts = with_modes(colors, pts, params);
    }
    pts.sort_by(|a, b| {
        a[0].total_cmp(&b[0])
            .then(a[1].total_cmp(&b[1]))
            .then(a[2].total_cmp(&b[2]))
    });
    let mut uniq: Vec<[f64; 3]> = Vec::with_capacity(pts.len());
    for p in pts {
        if !uniq.iter().any(|q| geom::dist(*q, p) < 0.5 / 255.0) {
            uniq.push(p);
        }
    }
    let (rms, volume) = match Hull::from_points(&uniq) {
        Ok(h) => (colors.rms_outside(&h), h.volume()),
        Err(_) => (f64::NAN, f64::NAN),
    };
    let order = layer_order(&uniq, colors, &params.order);
    Palette {
        colors: order.iter().map(|&i| uniq[i].map(|c| c as f32)).collect(),
        rms_outside: rms as f32,
        hull_volume: volume as f32,
    }
}

/// The colour modes of `colors` (`params.modes`) and the hull vertices no mode stands for
/// (farther than `mode_cover` from every mode), at most `auto_max` in all: the weakest modes
/// go first.
fn with_modes(colors: &ColorSet, hull: Vec<[f64; 3]>, params: &HullParams) -> Vec<[f64; 3]> {
    let max = params.auto_max as usize;
    let mut modes = colour_modes(
        colors,
        params.mode_radius,
        params.modes,
        params.mode_separation,
        max,
    );
    loop {
        let kept: Vec<[f64; 3]> = hull
            .iter()
            .copied()
            .filter(|v| modes.iter().all(|m| geom::dist(*m, *v) > params.mode_cover))
            .collect();
        if modes.len() + kept.len() <= max || modes.is_empty() {
            let mut pts = modes;
            pts.extend(kept);
            pts.truncate(max);
            return pts;
        }
        modes.pop();
    }
}

/// Rec. 709 luminance of an sRGB-encoded colour.
fn luminance(p: [f64; 3]) -> f64 {
    let l = p.map(colors::srgb_to_linear);
    0.2126 * l[0] + 0.7152 * l[1] + 0.0722 * l[2]
}

fn layer_order(pal: &[[f64; 3]], colors: &ColorSet, order: &LayerOrder) -> Vec<usize> {
    let by_lum = |mut v: Vec<usize>, descending: bool| {
        v.sort_by(|&a, &b| {
            let o = luminance(pal[a]).total_cmp(&luminance(pal[b]));
            (if descending { o.reverse() } else { o }).then(a.cmp(&b))
        });
        v
    };
    let nearest = |t: [f64; 3], free: &[usize]| {
        free.iter().copied().min_by(|&a, &b| {
            geom::dist(pal[a], t)
                .total_cmp(&geom::dist(pal[b], t))
                .then(a.cmp(&b))
        })
    };
    let all: Vec<usize> = (0..pal.len()).collect();
    let pick_then_rest = |targets: &[[f64; 3]]| {
        let mut picked = Vec::new();
        let mut free = all.clone();
        for &t in targets {
            if let Some(i) = nearest(t, &free) {
                picked.push(i);
                free.retain(|&j| j != i);
            }
        }
        picked.extend(by_lum(free, true));
        picked
    };
    match order {
        LayerOrder::Auto => pick_then_rest(&[colors.dominant()]),
        LayerOrder::LightFirst => by_lum(all, true),
        LayerOrder::DarkFirst => by_lum(all, false),
        LayerOrder::Given(ts) => {
            let ts: Vec<[f64; 3]> = ts.iter().map(|t| t.map(|c| f64::from(c) / 255.0)).collect();
            pick_then_rest(&ts)
        }
    }
}
