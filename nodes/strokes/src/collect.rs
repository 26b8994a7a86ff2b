//! From per-layer regions to the stroke set (thesis §4.2: each MSER region of a layer's opacity
//! is a brush stroke of that layer's colour).

use crate::crossed::{JoinParams, STEP_REACH, join_crossed, srgb_colours};
use crate::crossing::{CrossingParams, split_crossings};
use crate::extent::{ExtentParams, LayerStroke, grow_to_extent, with_lines};
use crate::regions::{NO_LAYER, Regions};
use crate::shape::{ShapeParams, Texture, merge_fragments, split_by_shape};
use relievo_types::{Image, Stroke, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Why regions could not become strokes.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CollectError {
    /// Sizes or layer indices that do not fit.
    #[error("strokes.collect: {0}")]
    Shape(String),
}

/// How `strokes.collect` turns regions into strokes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum CollectMode {
    /// Each region is a seed grown over its layer's extent (`α > level`) by a watershed; parts
    /// of the extent no seed reaches are strokes too; each stroke takes its soft rim. A
    /// stroke's pixel set reaches its boundary ([`collect_grown`]).
    #[default]
    Grow,
    /// The thesis's: each region as found is a stroke, nested regions of a layer resolved by
    /// `max_overlap` (most stable first), `min_area` pixels at least ([`collect`]).
    AsFound,
}

/// Parameters of `strokes.collect`: `AsFound` reads `max_overlap` and `min_area`; the
/// `Grow` fields are fractions of the painting (`CollectParams::grown` turns them into
/// pixels).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct CollectParams {
    /// `Grow` (default: seeds grown to the stroke's extent) or `AsFound` (regions as they are).
    pub mode: CollectMode,
    /// `Grow`: the extent level τ; a stroke's pixels are where its layer's opacity exceeds it.
    pub level: f32,
    /// `Grow`: the soft rim reaches down to this opacity (`≥ level`: no rim).
    pub soft: f32,
    /// `Grow`: how far the soft rim reaches beyond the extent, as a fraction of the painting's
    /// longer side.
    pub rim: f64,
    /// `Grow`: strokes smaller than this fraction of the painting's pixels are dropped (6·10⁻⁴:
    /// 39 px at 256 px; on the stroke benchmark a true stroke shows at least ~10⁻³ of the
    /// painting in 95 % of cases, and the smaller regions are slivers of soft edges and
    /// crossings: F1@0.5 rises on every set against 3·10⁻⁴, mIoU stays).
    pub min_stroke: f64,
    /// `Grow`: strokes larger than this fraction of the painting's pixels are dropped (a layer
    /// of ground or paper, not a brush stroke).
    pub max_stroke: f64,
    /// `Grow`: split strokes of one layer that cross, where their medial axis goes straight on
    /// through a junction (a character in one ink).
    pub crossings: bool,
    /// `Grow` with `crossings`: two branches of a junction are one stroke when they bend by at
    /// most this many degrees.
    pub max_bend: f32,
    /// `Grow` with `crossings`: a branch chain shorter than this fraction of the painting's
    /// longer side is no stroke of its own (brush fibres at a stroke's end are short).
    pub min_chain: f64,
    /// `Grow`: split large strokes by their shape ([`crate::shape`]): where strokes of one
    /// layer touch or overlap with no opacity valley between them, the distance-map
    /// watershed cuts their union at its necks. Off by default: measured on
    /// `relievo bench-strokes` (256 px, 8 per set, seeds 2019 and 7) with the `split_*`
    /// defaults, it raises the painted sets by about 0.02 mIoU and F1@0.5 (distinct palette
    /// 0.407 / 0.236 → 0.426 / 0.257 and 0.381 / 0.224 → 0.399 / 0.239; 7 % more strokes),
    /// but costs the calligraphy up to 0.01 (one ink F1@0.5 0.757 → 0.745 at seed 7): a
    /// brush that pauses at a turn leaves a bulge there, and the split cuts the stroke at
    /// the turn. Lower `split_depth` / `split_above` / `split_min_part` split more (depth
    /// 0.2, above 4·10⁻³, parts 10⁻³: distinct palette 0.461 / 0.278, 353 strokes for 232)
    /// and cost the calligraphy far more (distinct colours 0.875 / 0.805 → 0.808 / 0.716).
    pub shape_split: bool,
    /// `Grow` with `shape_split`: only strokes larger than this fraction of the painting's
    /// pixels are split.
    pub split_above: f64,
    /// `Grow` with `shape_split`: a bulge is a stroke of its own when its half width rises at
    /// least this fraction of itself above the neck joining it to the rest (`0 < · < 1`).
    pub split_depth: f32,
    /// `Grow` with `shape_split`: a split is kept only if every part has at least this
    /// fraction of the painting's pixels.
    pub split_min_part: f64,
    /// `Grow` with `shape_split`: a split is kept only if every part's half width is at least
    /// this fraction of the widest part's (a stroke pressed harder at its head is one stroke;
    /// `0`: any). Measured: 0.6 and 0.75 cost the painted sets more than they spare the
    /// calligraphy.
    #[schemars(range(min = 0, max = 1))]
    pub split_width_ratio: f32,
    /// `Grow` with `shape_split`: judge each cut of the shape split by the painting's bristle
    /// texture and the parts' shapes ([`crate::shape::cut_score`], a logistic score fitted on
    /// the stroke benchmark's seed 11); cuts scoring at most `split_judge` are undone. Off:
    /// every cut of a kept split is kept. Off by default: measured on `relievo bench-strokes`
    /// (256 px, 8 per set) with `split_depth: 0.2, split_above: 4e-3, split_min_part: 1e-3`
    /// and the default `split_judge` 2, at seed 2019 it keeps the distinct-colour calligraphy
    /// where it was (0.875 / 0.805) and raises the distinct palette 0.407 / 0.236 →
    /// 0.431 / 0.252, but one ink's F1@0.5 falls 0.789 → 0.731 (touching strokes of one ink
    /// are cut into pieces that match no stroke better). `split_judge: 0` raises the distinct
    /// palette to 0.453 / 0.272 and costs the calligraphy more (distinct colours
    /// 0.869 / 0.792, one ink F1@0.5 0.693). At 512 px (seed 2019) the same settings cost one
    /// ink little (F1@0.5 0.823 → 0.816; distinct palette 0.417 / 0.251 → 0.435 / 0.257).
    /// With the `split_*` defaults and the judge, the painted sets gain only about 0.01
    /// (distinct palette 0.418 / 0.247 at seed 2019) and one ink's F1@0.5 still falls
    /// 0.757 → 0.742 at seed 7.
    pub split_texture: bool,
    /// `Grow` with `split_texture`: the least score of a kept cut (log-odds; `0`: more likely
    /// than not a boundary between two strokes). 2 is where the training seed's
    /// distinct-colour calligraphy lost nothing.
    pub split_judge: f32,
    /// `Grow`: merge fragments: after the crossing and shape splits, adjacent final strokes of
    /// one layer are joined when [`crate::shape::merge_score`] (a logistic score of the
    /// boundary between them, fitted on the stroke benchmark's seed 11) exceeds
    /// `merge_above`, best pairs first ([`crate::shape::merge_fragments`]). Off: the strokes
    /// stay as the splits left them. Off by default: measured on `relievo bench-strokes`
    /// (256 px, 8 per set) on top of `shape_split, split_depth: 0.2, split_above: 4e-3,
    /// split_min_part: 1e-3, split_texture, split_judge: 0`, `merge_above: 1` (picked on
    /// seed 11) wins back the calligraphy's fragments (seed 7: distinct colours F1@0.5
    /// 0.803 → 0.857, one ink 0.746 → 0.780; seed 2019: 0.792 → 0.795, one ink
    /// 0.693 → 0.743) but not the painted sets' (distinct palette 0.453 / 0.272 →
    /// 0.448 / 0.274 at seed 2019, 0.433 / 0.266 → 0.424 / 0.260 at seed 7): there the score
    /// tells fragments of one stroke from touching strokes of one paint little better than
    /// chance (seed 11, distinct palette, score > 1: 54 true merges for 58 false). `merge_above: 0` merges
    /// more and costs the painted sets and one ink more. At 512 px (seed 2019) one ink's
    /// F1@0.5 with the merge is 0.861 against 0.743 at 256 px. The merge adds about 5 % to
    /// the graph's time at 512 px (a distinct-palette painting, 227 strokes).
    pub merge: bool,
    /// `Grow` with `merge`: the least score of a merged pair (log-odds; `0`: more likely than
    /// not one stroke).
    pub merge_above: f32,
    /// `Grow`: join the pieces of a stroke that a stroke of another paint, crossing over it,
    /// cut apart ([`crate::crossed`]): where the lines (an edge map's outlines) cut a layer's
    /// stroke along a colour edge, and the pieces on either side show one paint and continue
    /// each other through the cut, they are one stroke again (and not split at crossings
    /// later). Off (the default): no join. Measured on `relievo bench-strokes` (256 px, 40
    /// per set) with the edge net's lines (`graphs/lstroke.ron`): distinct-colour calligraphy
    /// 0.839 / 0.750 without the join, 0.870 / 0.808 with it; one ink 0.776 / 0.765 →
    /// 0.780 / 0.793; the painted sets within 0.004.
    pub join_crossed: bool,
    /// `Grow` with `join_crossed`: a boundary pixel is on a colour edge when the painting's
    /// sRGB colours (0–1 per channel) two pixels (at 256 px; 0.8 % of the longer side) to
    /// either side of it differ by more than this (Euclidean).
    #[schemars(range(min = 0, max = 2))]
    pub join_step: f32,
    /// `Grow` with `join_crossed`: the pieces show one paint when their mean sRGB colours
    /// differ by at most this (a stroke's opacity varies along it, so its two sides differ a
    /// little; measured against 0.1: distinct-colour calligraphy F1@0.5 0.801 → 0.808 with
    /// 40 samples, 0.817 → 0.841 at seed 7, the painted sets within 0.002).
    #[schemars(range(min = 0, max = 2))]
    pub join_colour: f32,
    /// `Grow` with `join_crossed`: the most, in degrees, that each piece's axis near the cut
    /// and the line between the pieces may turn from each other.
    #[schemars(range(min = 0, max = 90))]
    pub join_angle: f32,
    /// `Grow` with `join_crossed`: the radius of the neighbourhood of the cut where the
    /// pieces' axes are read, as a fraction of the painting's longer side (0.1: 26 px at
    /// 256 px, past a stroke's width).
    #[schemars(range(min = 0, max = 1))]
    pub join_radius: f64,
    /// `AsFound`: a region is dropped when more than this fraction of it already belongs to a
    /// kept stroke of its layer (nested MSER regions: the most stable is kept).
    #[schemars(range(min = 0, max = 1))]
    pub max_overlap: f64,
    /// `AsFound`: strokes smaller than this many pixels (after overlaps are removed) are
    /// dropped.
    pub min_area: usize,
}

impl Default for CollectParams {
    fn default() -> Self {
        CollectParams {
            mode: CollectMode::Grow,
            level: 0.5,
            soft: 0.1,
            rim: 0.01,
            min_stroke: 6e-4,
            max_stroke: 0.5,
            crossings: true,
            max_bend: 40.0,
            min_chain: 0.15,
            shape_split: false,
            split_above: 0.01,
            split_depth: 0.6,
            split_min_part: 2e-3,
            split_width_ratio: 0.0,
            split_texture: false,
            split_judge: 2.0,
            merge: false,
            merge_above: 0.0,
            join_crossed: false,
            join_step: 0.1,
            join_colour: 0.15,
            join_angle: 20.0,
            join_radius: 0.1,
            max_overlap: 0.2,
            min_area: 30,
        }
    }
}

impl CollectParams {
    /// The `Grow` parameters in pixels of a `width × height` painting.
    #[must_use]
    pub fn grown(&self, width: usize, height: usize) -> GrownParams {
        let side = width.max(height) as f64;
        GrownParams {
            extent: ExtentParams {
                extent: self.level,
                soft: self.soft,
                rim: (self.rim * side).round() as usize,
            },
            min_area: area_px(self.min_stroke, width * height),
            max_area: area_px(self.max_stroke, width * height),
            crossings: self.crossings.then(|| CrossingParams {
                max_bend: self.max_bend,
                min_pixels: (self.min_chain * side) as f32,
                ..CrossingParams::default()
            }),
            shape: self.shape_split.then(|| ShapeParams {
                min_region: area_px(self.split_above, width * height),
                depth: self.split_depth,
                min_part: area_px(self.split_min_part, width * height),
                min_width_ratio: self.split_width_ratio,
                judge: self.split_texture.then_some(self.split_judge),
            }),
            merge: self.merge.then_some(self.merge_above),
            join: self.join_crossed.then(|| JoinParams {
                step: self.join_step,
                colour: self.join_colour,
                angle: self.join_angle,
                radius: ((self.join_radius * side).round() as usize).max(1),
                reach: ((STEP_REACH * side).round() as usize).max(1),
            }),
        }
    }
}

/// A fraction of `total` pixels, rounded, at least 1.
pub(crate) fn area_px(fraction: f64, total: usize) -> usize {
    ((fraction * total as f64).round() as usize).max(1)
}

/// Turns regions into strokes.
///
/// - Per layer, regions are taken most stable first (lowest Eq. 4.11 γ, ties by size, then by
///   first pixel) and kept unless more than `max_overlap` of their pixels is already owned by a
///   kept stroke of that layer; a kept region owns its not-yet-owned pixels.
/// - The stroke's colour is its layer's palette colour (`palette[layer]`, sRGB 0–255), its soft
///   alpha the layer's opacity on the pixels it owns (0 elsewhere in its bounding box).
/// - Strokes are ordered by layer (the compositing order, background first), so later strokes
///   lie over earlier ones, and numbered from 1 in that order. The hard label of a pixel is
///   the topmost stroke owning it.
///
/// `palette` holds the layer colours (sRGB `[0, 1]`), `alpha(layer, pixel)` the layers'
/// opacities; `painting` is the input image.
///
/// # Errors
/// [`CollectError`] when the regions' size differs from the painting's or a region names a
/// layer that does not exist.
pub fn collect(
    regions: &Regions,
    palette: &[[f32; 3]],
    alpha: impl Fn(usize, usize) -> f32,
    painting: &Image,
    p: &CollectParams,
) -> Result<StrokeSet, CollectError> {
    let (w, h) = (regions.width as usize, regions.height as usize);
    let mut by_layer = check_regions(regions, palette.len(), painting)?;
    let n = w * h;
    let mut strokes = Vec::new();
    let mut labels = vec![0u32; n];
    let mut owner = vec![u32::MAX; n];
    for (layer, idx) in by_layer.iter_mut().enumerate() {
        idx.sort_by(|&a, &b| {
            let (ra, rb) = (&regions.regions[a], &regions.regions[b]);
            ra.stability
                .total_cmp(&rb.stability)
                .then(rb.pixels.len().cmp(&ra.pixels.len()))
                .then(ra.pixels.first().cmp(&rb.pixels.first()))
        });
        let stamp = layer as u32;
        for &i in idx.iter() {
            let r = &regions.regions[i];
            if r.pixels.is_empty() {
                continue;
            }
            let taken = r
                .pixels
                .iter()
                .filter(|&&q| owner[q as usize] == stamp)
                .count();
            if taken as f64 > p.max_overlap * r.pixels.len() as f64 {
                continue;
            }
            let own: Vec<usize> = r
                .pixels
                .iter()
                .map(|&q| q as usize)
                .filter(|&q| owner[q] != stamp)
                .collect();
            if own.len() < p.min_area.max(1) {
                continue;
            }
            let id = strokes.len() as u32 + 1;
            for &q in &own {
                owner[q] = stamp;
                labels[q] = id;
            }
            strokes.push(make_stroke(id, layer, palette[layer], &own, w, |q| {
                alpha(layer, q)
            }));
        }
    }
    let set = StrokeSet {
        width: w as u32,
        height: h as u32,
        strokes,
        labels,
        painting: painting.clone(),
    };
    set.validate()
        .map_err(|e| CollectError::Shape(e.to_string()))?;
    Ok(set)
}

/// A stroke of `layer` over `pixels` (any order), its soft alpha `alpha(q)` on them and 0
/// elsewhere in its bounding box.
fn make_stroke(
    id: u32,
    layer: usize,
    color: [f32; 3],
    pixels: &[usize],
    w: usize,
    alpha: impl Fn(usize) -> f32,
) -> Stroke {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for &q in pixels {
        let (x, y) = (q % w, q / w);
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x + 1);
        y1 = y1.max(y + 1);
    }
    let bw = x1 - x0;
    let mut a = vec![0.0f32; bw * (y1 - y0)];
    for &q in pixels {
        let (x, y) = (q % w, q / w);
        a[(y - y0) * bw + (x - x0)] = alpha(q).clamp(0.0, 1.0);
    }
    Stroke {
        id,
        layer: layer as u32,
        color: color.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8),
        bbox: [x0 as u32, y0 as u32, x1 as u32, y1 as u32],
        alpha: a,
    }
}

/// Parameters of [`collect_grown`], in pixels (the node scales them with the painting).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GrownParams {
    /// The extent: level τ, soft rim level and reach.
    pub extent: ExtentParams,
    /// Strokes with fewer pixels above τ are dropped.
    pub min_area: usize,
    /// Strokes with more pixels above τ than this are dropped: a "stroke" covering most of the
    /// painting is a layer of paper or ground, not a brush stroke.
    pub max_area: usize,
    /// Split strokes of one layer that cross ([`crate::crossing`]); `None`: no splitting.
    pub crossings: Option<CrossingParams>,
    /// Split large strokes by their shape ([`crate::shape`]), after the crossing split;
    /// `None`: no splitting.
    pub shape: Option<ShapeParams>,
    /// Merge adjacent final strokes of one layer whose [`crate::shape::merge_score`] exceeds
    /// this; `None`: no merging.
    pub merge: Option<f32>,
    /// Join the pieces of a stroke a crossing stroke of another paint cut apart
    /// ([`crate::crossed`]), before the crossing split; `None`: no join.
    pub join: Option<JoinParams>,
}

/// Turns the seed regions of every layer into whole strokes ([`crate::extent`]): per layer
/// `i ≥ 1`, its seeds are grown over the layer's extent (`α_i > τ`) by the watershed of
/// [`grow_to_extent`] (flooded in the order of `α_i` with the coherent `lines` at the layer's
/// minimum, Eq. 4.10, when given), extent components without a seed become strokes of their
/// own, and each stroke takes its soft rim. The bottom layer (0) is the ground and never a
/// stroke, unless `regions` hold seeds of it (then `alpha(0, q)` must be what shows of it,
/// [`crate::extent::bottom_visible`]).
///
/// A stroke's soft alpha is its layer's opacity on its pixels and rim; its hard mask (label) is
/// its pixels above τ, upper layers over lower ones. Strokes are ordered by layer, then by
/// seed order, and numbered from 1.
///
/// # Errors
/// [`CollectError`] when sizes disagree or a region names a layer that does not exist.
pub fn collect_grown(
    regions: &Regions,
    palette: &[[f32; 3]],
    alpha: impl Fn(usize, usize) -> f32,
    lines: Option<&[bool]>,
    painting: &Image,
    p: &GrownParams,
) -> Result<StrokeSet, CollectError> {
    let (w, h) = (regions.width as usize, regions.height as usize);
    let by_layer = check_regions(regions, palette.len(), painting)?;
    let n = w * h;
    if lines.is_some_and(|l| l.len() != n) {
        return Err(CollectError::Shape(format!(
            "the coherent lines do not have the {w}x{h} pixels of the regions"
        )));
    }
    // The bristle texture, for the shape split's judge or the merge of fragments.
    let judged = matches!(&p.shape, Some(ShapeParams { judge: Some(_), .. }));
    let texture = if judged || p.merge.is_some() {
        Some(
            Texture::new(painting)
                .map_err(|e| CollectError::Shape(format!("the painting: {e}")))?,
        )
    } else {
        None
    };
    let colours = p.join.is_some().then(|| srgb_colours(painting));
    let mut strokes = Vec::new();
    let mut labels = vec![0u32; n];
    for (layer, idx) in by_layer.iter().enumerate() {
        // The bottom layer has strokes only where its regions say so (it was painted over,
        // [`crate::extent::bottom_is_ground`]); otherwise it is the ground.
        if layer == 0 && idx.is_empty() {
            continue;
        }
        let a: Vec<f32> = (0..n).map(|q| alpha(layer, q)).collect();
        let flood = with_lines(&a, lines);
        let seeds: Vec<Vec<u32>> = idx
            .iter()
            .map(|&i| regions.regions[i].pixels.clone())
            .collect();
        let found: Vec<LayerStroke> = grow_to_extent(&a, &flood, &seeds, w, h, &p.extent);
        let found: Vec<(LayerStroke, bool)> = match (&p.join, colours.as_deref()) {
            (Some(j), Some(c)) => join_pieces(found, w, h, c, j),
            _ => found.into_iter().map(|s| (s, false)).collect(),
        };
        let mut pieces: Vec<(Vec<u32>, Vec<u32>)> = Vec::new();
        for (s, joined) in found {
            if s.hard.len() < p.min_area.max(1) || s.hard.len() > p.max_area {
                continue;
            }
            // A joined stroke is deliberately in pieces (the part under the crossing stroke
            // left out): its medial axis says nothing of strokes of one layer crossing.
            let mut parts = match &p.crossings {
                Some(c) if !joined => split_crossings(&s.hard, w, c),
                _ => vec![s.hard.clone()],
            };
            if let Some(sp) = &p.shape {
                parts = parts
                    .into_iter()
                    .flat_map(|part| split_by_shape(&part, w, sp, texture.as_ref()))
                    .collect();
            }
            let several = parts.len() > 1;
            for hard in parts {
                if hard.len() < p.min_area.max(1) {
                    continue;
                }
                // A split stroke's rim: the rim pixels next to its own pixels.
                let rim: Vec<u32> = if several {
                    rim_of(&hard, &s.rim, w, h)
                } else {
                    s.rim.clone()
                };
                pieces.push((hard, rim));
            }
        }
        // Fragments of one stroke joined ([`merge_fragments`]): a group is emitted where its
        // first piece was, its pixels and rims the union of its pieces'.
        let group: Vec<usize> = match (p.merge, texture.as_ref()) {
            (Some(t), Some(tex)) => {
                let hards: Vec<Vec<u32>> = pieces.iter().map(|(hard, _)| hard.clone()).collect();
                merge_fragments(&hards, w, tex, t)
            }
            _ => (0..pieces.len()).collect(),
        };
        let mut merged: Vec<Option<(Vec<u32>, Vec<u32>)>> = vec![None; pieces.len()];
        for (i, (hard, rim)) in pieces.into_iter().enumerate() {
            match &mut merged[group[i]] {
                Some((mh, mr)) => {
                    mh.extend(hard);
                    mr.extend(rim);
                }
                slot @ None => *slot = Some((hard, rim)),
            }
        }
        for (mut hard, rim) in merged.into_iter().flatten() {
            hard.sort_unstable();
            let id = strokes.len() as u32 + 1;
            for &q in &hard {
                labels[q as usize] = id;
            }
            let mut px: Vec<usize> = hard.iter().chain(&rim).map(|&q| q as usize).collect();
            px.sort_unstable();
            px.dedup();
            strokes.push(make_stroke(id, layer, palette[layer], &px, w, |q| a[q]));
        }
    }
    let set = StrokeSet {
        width: w as u32,
        height: h as u32,
        strokes,
        labels,
        painting: painting.clone(),
    };
    set.validate()
        .map_err(|e| CollectError::Shape(e.to_string()))?;
    Ok(set)
}

/// One layer's grown strokes with the pieces of crossed strokes joined ([`join_crossed`]): a
/// group takes the place of its first piece, its pixels and rims the union of its pieces'.
/// The flag says whether the stroke was joined from several pieces.
fn join_pieces(
    found: Vec<LayerStroke>,
    w: usize,
    h: usize,
    colours: &[[f32; 3]],
    p: &JoinParams,
) -> Vec<(LayerStroke, bool)> {
    let hards: Vec<&[u32]> = found.iter().map(|s| &s.hard[..]).collect();
    let group = join_crossed(&hards, w, h, colours, p);
    let mut out: Vec<Option<(LayerStroke, bool)>> = vec![None; found.len()];
    for (i, s) in found.into_iter().enumerate() {
        match &mut out[group[i]] {
            Some((j, joined)) => {
                j.hard.extend(s.hard);
                j.rim.extend(s.rim);
                *joined = true;
            }
            slot @ None => *slot = Some((s, false)),
        }
    }
    out.into_iter()
        .flatten()
        .map(|(mut s, joined)| {
            if joined {
                s.hard.sort_unstable();
                s.rim.sort_unstable();
                s.rim.dedup();
            }
            (s, joined)
        })
        .collect()
}

/// The pixels of `rim` (sorted) that the breadth-first growth from `hard` (sorted) reaches
/// through `rim` pixels alone.
fn rim_of(hard: &[u32], rim: &[u32], w: usize, h: usize) -> Vec<u32> {
    let mut out = Vec::new();
    let mut seen = std::collections::HashSet::new();
    let mut queue: std::collections::VecDeque<u32> = hard.iter().copied().collect();
    while let Some(q) = queue.pop_front() {
        let (x, y) = (q as usize % w, q as usize / w);
        let nbs = [
            (x > 0).then(|| q - 1),
            (x + 1 < w).then(|| q + 1),
            (y > 0).then(|| q - w as u32),
            (y + 1 < h).then(|| q + w as u32),
        ];
        for nb in nbs.into_iter().flatten() {
            if rim.binary_search(&nb).is_ok() && seen.insert(nb) {
                out.push(nb);
                queue.push_back(nb);
            }
        }
    }
    out.sort_unstable();
    out
}

/// Checks sizes and layer indices; returns the region indices of each layer.
fn check_regions(
    regions: &Regions,
    layers: usize,
    painting: &Image,
) -> Result<Vec<Vec<usize>>, CollectError> {
    let (w, h) = (regions.width as usize, regions.height as usize);
    if (painting.width(), painting.height()) != (w, h) {
        return Err(CollectError::Shape(format!(
            "the regions are {w}x{h} but the painting is {}x{}",
            painting.width(),
            painting.height()
        )));
    }
    let n = w * h;
    let mut by_layer: Vec<Vec<usize>> = vec![Vec::new(); layers];
    for (i, r) in regions.regions.iter().enumerate() {
        if r.layer == NO_LAYER || r.layer as usize >= layers {
            return Err(CollectError::Shape(format!(
                "region {i} names layer {} but there are {layers} layers",
                r.layer,
            )));
        }
        if r.pixels.iter().any(|&q| q as usize >= n) {
            return Err(CollectError::Shape(format!(
                "region {i} has a pixel outside the image"
            )));
        }
        by_layer[r.layer as usize].push(i);
    }
    Ok(by_layer)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::regions::RegionEntry;

    fn regions(list: Vec<(u32, Vec<u32>, f32)>) -> Regions {
        Regions {
            width: 4,
            height: 2,
            regions: list
                .into_iter()
                .map(|(layer, pixels, stability)| RegionEntry {
                    pixels,
                    layer,
                    stability,
                })
                .collect(),
        }
    }

    #[test]
    fn nested_regions_of_a_layer_give_one_stroke_the_most_stable() {
        // Layer 1: a 2-pixel region inside a 4-pixel one; the bigger is more stable.
        let r = regions(vec![(1, vec![0, 1], 0.3), (1, vec![0, 1, 4, 5], 0.1)]);
        let pal = [[1.0, 1.0, 1.0], [1.0, 0.0, 0.0]];
        let set = collect(
            &r,
            &pal,
            |_, _| 0.8,
            &Image::filled(4, 2, 3, 0.5),
            &CollectParams {
                min_area: 1,
                ..CollectParams::default()
            },
        )
        .unwrap();
        assert_eq!(set.strokes.len(), 1);
        assert_eq!(set.strokes[0].bbox, [0, 0, 2, 2]);
        assert_eq!(set.strokes[0].color, [255, 0, 0]);
        assert_eq!(set.labels, vec![1, 1, 0, 0, 1, 1, 0, 0]);
    }

    #[test]
    fn upper_layers_own_the_labels_and_alpha_is_the_layer_opacity() {
        let r = regions(vec![(2, vec![1, 2], 0.1), (1, vec![0, 1], 0.1)]);
        let pal = [[1.0; 3], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
        let set = collect(
            &r,
            &pal,
            |l, q| 0.1 * l as f32 + 0.01 * q as f32,
            &Image::filled(4, 2, 3, 0.5),
            &CollectParams {
                min_area: 1,
                ..CollectParams::default()
            },
        )
        .unwrap();
        // Strokes in layer order: layer 1 first (id 1), layer 2 over it (id 2).
        assert_eq!(
            set.strokes.iter().map(|s| s.layer).collect::<Vec<_>>(),
            vec![1, 2]
        );
        assert_eq!(&set.labels[..3], &[1, 2, 2]);
        assert!((set.strokes[1].alpha[0] - 0.21).abs() < 1e-6);
    }

    #[test]
    fn two_seeds_of_one_straight_stroke_are_merged_into_one_stroke() {
        // A horizontal bar of one layer with a seed at each end: the growth gives two
        // strokes meeting in the middle; the bar's streaks run along it, so the merge joins
        // them. Off, the strokes are the growth's.
        let side = 128usize;
        let s = side as f64;
        let inside = |q: usize| {
            let (x, y) = ((q % side) as f64 + 0.5, (q / side) as f64 + 0.5);
            (y - 0.5 * s).abs() < 0.05 * s && (x - 0.5 * s).abs() < 0.3 * s
        };
        let seed = |x0: usize| -> Vec<u32> {
            (0..side * side)
                .filter(|&q| inside(q) && (q % side).abs_diff(x0) < 4)
                .map(|q| q as u32)
                .collect()
        };
        let r = Regions {
            width: side as u32,
            height: side as u32,
            regions: [seed(side / 4), seed(3 * side / 4)]
                .into_iter()
                .map(|pixels| RegionEntry {
                    pixels,
                    layer: 1,
                    stability: 0.1,
                })
                .collect(),
        };
        let data = (0..side * side)
            .map(|q| {
                let y = (q / side) as f64 + 0.5;
                if inside(q) {
                    (0.2 + 0.002 * (std::f64::consts::TAU * y / 5.0).sin()) as f32
                } else {
                    0.9
                }
            })
            .collect();
        let painting = Image::from_vec(side, side, 1, data).unwrap();
        let alpha = |l: usize, q: usize| if l == 1 && inside(q) { 0.9 } else { 0.0 };
        let pal = [[0.9; 3], [0.2; 3]];
        let mut p = CollectParams {
            crossings: false,
            ..CollectParams::default()
        };
        let off = collect_grown(&r, &pal, alpha, None, &painting, &p.grown(side, side)).unwrap();
        assert_eq!(off.strokes.len(), 2);
        p.merge = true;
        let on = collect_grown(&r, &pal, alpha, None, &painting, &p.grown(side, side)).unwrap();
        assert_eq!(on.strokes.len(), 1);
        // The merged stroke holds every pixel of the two.
        let count = |set: &StrokeSet| set.labels.iter().filter(|&&l| l != 0).count();
        assert_eq!(count(&on), count(&off));
        assert_eq!(
            on.strokes[0].bbox,
            [
                off.strokes[0].bbox[0],
                off.strokes[0].bbox[1],
                off.strokes[1].bbox[2],
                off.strokes[1].bbox[3]
            ]
        );
    }

    #[test]
    fn a_stroke_cut_by_the_outline_of_a_crossing_one_is_joined_again() {
        // A red horizontal bar (layer 1) crossed on top by a blue vertical bar (layer 2), as
        // transparent ink crosses ink: the red layer's opacity stays high under the blue bar.
        // An edge map outlines both bars, so the blue bar's outline cuts the red layer into
        // a piece on either side of it and one under it; each gets a seed. With
        // `join_crossed` the two sides are one stroke again.
        let side = 256usize;
        let red = |x: usize, y: usize| (32..224).contains(&x) && (124..132).contains(&y);
        let blue = |x: usize, y: usize| (124..132).contains(&x) && (32..224).contains(&y);
        let xy = |q: usize| (q % side, q / side);
        let outline = |f: &dyn Fn(usize, usize) -> bool, x: usize, y: usize| {
            f(x, y) && (!f(x - 1, y) || !f(x + 1, y) || !f(x, y - 1) || !f(x, y + 1))
        };
        let lines: Vec<bool> = (0..side * side)
            .map(|q| {
                let (x, y) = xy(q);
                x > 0
                    && y > 0
                    && x + 1 < side
                    && y + 1 < side
                    && (outline(&red, x, y) || outline(&blue, x, y))
            })
            .collect();
        let data: Vec<f32> = (0..side * side)
            .flat_map(|q| {
                let (x, y) = xy(q);
                if blue(x, y) {
                    [0.05, 0.05, 0.6]
                } else if red(x, y) {
                    [0.6, 0.05, 0.05]
                } else {
                    [0.9, 0.9, 0.9]
                }
            })
            .collect();
        let painting = Image::from_vec(side, side, 3, data).unwrap();
        let alpha = |l: usize, q: usize| {
            let (x, y) = xy(q);
            match l {
                1 if red(x, y) => 0.9,
                2 if blue(x, y) => 0.9,
                _ => 0.0,
            }
        };
        // Seeds: the red layer's parts between the lines (either side of the blue bar and under
        // it), the blue bar's inside.
        let seed = |l: usize, x0: usize, x1: usize, y0: usize, y1: usize| RegionEntry {
            pixels: (0..side * side)
                .filter(|&q| {
                    let (x, y) = xy(q);
                    alpha(l, q) > 0.5 && !lines[q] && (x0..x1).contains(&x) && (y0..y1).contains(&y)
                })
                .map(|q| q as u32)
                .collect(),
            layer: l as u32,
            stability: 0.1,
        };
        let r = Regions {
            width: side as u32,
            height: side as u32,
            regions: vec![
                seed(1, 0, 124, 0, side),
                seed(1, 125, 131, 0, side),
                seed(1, 132, side, 0, side),
                seed(2, 0, side, 0, side),
            ],
        };
        let pal = [[0.9; 3], [0.6, 0.05, 0.05], [0.05, 0.05, 0.6]];
        let mut p = CollectParams {
            min_stroke: 3e-4,
            ..CollectParams::default()
        };
        let red_strokes = |set: &StrokeSet| set.strokes.iter().filter(|s| s.layer == 1).count();
        let run = |p: &CollectParams| {
            collect_grown(
                &r,
                &pal,
                alpha,
                Some(&lines),
                &painting,
                &p.grown(side, side),
            )
            .unwrap()
        };
        let off = run(&p);
        assert_eq!(
            red_strokes(&off),
            3,
            "the red bar in three: either side and under"
        );
        p.join_crossed = true;
        let on = run(&p);
        assert_eq!(
            red_strokes(&on),
            2,
            "its two sides one stroke, the part under left alone"
        );
        assert!(
            on.strokes
                .iter()
                .any(|s| s.layer == 1 && s.bbox[0] == 32 && s.bbox[2] == 224),
            "one red stroke spans the bar"
        );
        // The blue bar is untouched.
        assert_eq!(on.strokes.iter().filter(|s| s.layer == 2).count(), 1);
    }

    #[test]
    fn a_region_on_a_missing_layer_is_an_error() {
        let r = regions(vec![(5, vec![0], 0.1)]);
        let e = collect(
            &r,
            &[[1.0; 3]],
            |_, _| 1.0,
            &Image::filled(4, 2, 3, 0.5),
            &CollectParams::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("layer 5"), "{e}");
    }
}
