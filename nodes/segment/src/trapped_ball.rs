//! Trapped-ball segmentation of a stroke edge map (thesis §5.3, after Zhang et al. 2009,
//! "Vectorizing cartoon animations", IEEE TVCG 15(4)).
//!
//! A ball of radius `r` rolled over the free (non-edge) pixels cannot pass a gap in the edges
//! narrower than about `2r`: the pixels it reaches from one place are one region, even when
//! the edges around the region are not closed. With `O` the pixels that are not free and
//! `D_r` the disc `{(dx, dy) : dx² + dy² ≤ r²}`:
//!
//! 1. **Erosion** — the ball centres `E = {p free : d(p, O)² > r²}` (the disc around `p` holds
//!    no pixel of `O`), from one exact distance transform (the raster toolkit's [`feature_transform`]).
//! 2. **Trapping** — the 4-connected components of `E`.
//! 3. **Dilation** — each component back by `D_r`: a free pixel joins the component of its
//!    nearest ball centre when that centre is within `r` (one feature transform for all
//!    components, so the cost does not grow with their number). Components of at least
//!    `min_area` pixels become regions; the others are released for smaller balls.
//!
//! The three steps run for each radius of the list (largest first), the labelled pixels
//! joining `O`. Then the free pixels no ball reached are flood-filled (4-connected), edge
//! pixels are given to the region that reaches them first by a breadth-first growth
//! (4-connected) from all regions at once, and regions with fewer than `min_area` non-edge
//! pixels are merged, smallest first, into the neighbour with which they share the longest
//! border. Every step is `O(N)` (the merge `O(N log N)`), whatever the number of regions.

use relievo_nodes_image::raster::{
    Connectivity, Grid, NO_SITE, distance_transform, feature_transform, find_root, label_components,
};
use relievo_nodes_strokeset::{NO_LAYER, RegionEntry, Regions};
use relievo_types::Image;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap, VecDeque};

/// Why a segmentation cannot be made.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SegmentError {
    /// Inputs whose sizes do not fit together, or that are too large.
    #[error("segment: {0}")]
    Shape(String),
    /// A parameter out of range.
    #[error("segment: invalid parameter: {0}")]
    Params(String),
}

/// Parameters of `segment.trapped_ball` and of `trapped_ball` (the node first makes the
/// edge mask with `edge_mask` at `threshold`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct TrappedBallParams {
    /// A pixel is an edge when its value (channel 0 of a grey image, linear luminance of a
    /// colour one) is above this. (Used where the edge mask is made from an edge map, as the
    /// node does with `edge_mask`; `trapped_ball` takes the mask.)
    pub threshold: f32,
    /// Ball radii in pixels, largest first: a ball of radius r does not pass edge gaps
    /// narrower than about 2r (used in this order; 0 is skipped). Default `[2, 1]`: on
    /// 256-pixel synthetic paintings (`tests/synthetic.rs`) it scored a higher mean IoU than
    /// `[5, 3, 2, 1]` and `[3, 2, 1]`, both on the true edge maps and on edge maps with
    /// 3-pixel gaps.
    #[schemars(length(min = 1, max = 64), inner(range(min = 1, max = 1024)))]
    pub radii: Vec<u32>,
    /// Smallest region in non-edge pixels: smaller ball components wait for the next radius,
    /// smaller final regions are merged into the neighbour sharing the longest border.
    pub min_area: u32,
    /// After each radius, regions grow (breadth-first, 4-connected, all at once) through the
    /// free pixels by at most this many steps (default: unlimited, until they meet edges or
    /// each other), so that stroke parts too thin for the ball join their stroke instead of
    /// becoming regions of their own.
    pub grow: u32,
    /// Colour steps of the painting as edges too (beyond the thesis; 0 = off, the thesis's
    /// segmentation of the edge map alone). With the painting wired to the node's `painting`
    /// input, a pixel whose two neighbours on either side (left and right, or above and
    /// below) differ by more than this in some sRGB channel (values in [0, 1]: 0.02 ≈ 5
    /// levels of 255) is an edge as well (`fuse_color_edges`). Neighbouring strokes of
    /// near paints (a narrow palette ramp) meet at a colour step the edge net often misses.
    #[schemars(range(min = 0, max = 1))]
    pub color_step: f32,
    /// Hysteresis on the edge map (beyond the thesis; 0 = off): pixels above this weaker
    /// level that are 8-connected, through such pixels, to a pixel above `threshold` are
    /// edges too (as Canny's edge linking), so a boundary the net marks faintly between two
    /// strong stretches closes. Used by the node (`edge_mask_hysteresis`) when below
    /// `threshold`.
    #[schemars(range(min = 0, max = 1))]
    pub weak: f32,
    /// Reference side in pixels of the pixel sizes above (beyond the thesis; 0 = off, the
    /// thesis's sizes in pixels of any painting): `radii`, `min_area` and a limited `grow`
    /// are sizes on a painting whose longer side is this, and scale with the painting
    /// (radii and steps by `longer side / reference`, rounded, at least 1; the area by its
    /// square), so a stroke is cut into the same parts at 512 px as at 256 px
    /// ([`TrappedBallParams::at_size`]).
    pub reference: u32,
}

/// A size of `v` pixels on a painting whose longer side is `reference`, on a painting whose
/// longer side is `long`: `v · long / reference`, rounded, at least 1 (0 stays 0). `reference`
/// of 0 (no reference: sizes in pixels of any painting) or equal to `long` returns `v`.
#[must_use]
pub fn px_at_size(v: u32, long: usize, reference: u32) -> u32 {
    if reference == 0 || v == 0 || long == reference as usize || long == 0 {
        return v;
    }
    ((f64::from(v) * long as f64 / f64::from(reference)).round() as u32).max(1)
}

impl TrappedBallParams {
    /// These parameters with the pixel sizes (`radii`, `min_area`, a limited `grow`) for a
    /// `width × height` painting: scaled by `s = max(width, height) / reference` (radii and
    /// steps rounded, at least 1; `min_area` by `s²`, rounded), unchanged when `reference`
    /// is 0 or the painting's longer side is `reference`.
    #[must_use]
    pub fn at_size(&self, width: usize, height: usize) -> TrappedBallParams {
        let long = width.max(height);
        if self.reference == 0 || long == self.reference as usize || long == 0 {
            return self.clone();
        }
        let s = long as f64 / f64::from(self.reference);
        let px = |v: u32| px_at_size(v, long, self.reference);
        let mut radii: Vec<u32> = self
            .radii
            .iter()
            .filter(|&&r| r > 0)
            .map(|&r| px(r))
            .collect();
        // Two radii that round to one size roll the same ball twice.
        radii.dedup();
        TrappedBallParams {
            radii,
            min_area: ((f64::from(self.min_area) * s * s).round() as u32).max(1),
            grow: if self.grow == u32::MAX {
                u32::MAX
            } else {
                px(self.grow)
            },
            ..self.clone()
        }
    }
}

impl Default for TrappedBallParams {
    fn default() -> Self {
        TrappedBallParams {
            threshold: 0.5,
            radii: vec![2, 1],
            min_area: 16,
            grow: u32::MAX,
            color_step: 0.0,
            weak: 0.0,
            reference: 0,
        }
    }
}

/// [`edge_mask`] with hysteresis: the pixels above `threshold`, and the pixels above `weak`
/// 8-connected to them through pixels above `weak`. `weak` of 0 or less, at or above
/// `threshold`, or NaN gives the plain mask.
#[must_use]
pub fn edge_mask_hysteresis(edges: &Image, threshold: f32, weak: f32) -> Vec<bool> {
    let strong = edge_mask(edges, threshold);
    if weak.is_nan() || weak <= 0.0 || weak >= threshold {
        return strong;
    }
    let candidate = edge_mask(edges, weak);
    let (w, h) = (edges.width(), edges.height());
    let mut out = strong.clone();
    let mut stack: Vec<usize> = (0..w * h).filter(|&i| strong[i]).collect();
    while let Some(i) = stack.pop() {
        let (x, y) = ((i % w) as isize, (i / w) as isize);
        for dy in -1..=1isize {
            for dx in -1..=1isize {
                let (qx, qy) = (x + dx, y + dy);
                if qx < 0 || qy < 0 || qx as usize >= w || qy as usize >= h {
                    continue;
                }
                let j = qy as usize * w + qx as usize;
                if candidate[j] && !out[j] {
                    out[j] = true;
                    stack.push(j);
                }
            }
        }
    }
    out
}

/// The edge mask with the painting's thin colour steps added: pixel `(x, y)` becomes an edge
/// when `max_c |C(x+1, y) − C(x−1, y)|` or `max_c |C(x, y+1) − C(x, y−1)|` (sRGB-encoded
/// channels in [0, 1]; neighbours clamped at the frame) is above `step`, and the steps
/// around it are thin: at most half of a window of radius `3 s` are steps, `s` one pixel
/// per 256 of the painting's longer side (brush texture steps everywhere, a boundary along
/// a line). A sharp step between two paints is marked two pixels wide, as the edge net
/// marks edges; a soft (anti-aliased) one over two or three pixels still reaches the full
/// difference. `step <= 0` (or NaN) returns the mask unchanged. A grey painting is
/// compared in its one channel.
///
/// # Panics
/// When `mask` does not have the painting's pixel count.
#[must_use]
pub fn fuse_color_edges(mask: &[bool], painting: &Image, step: f32) -> Vec<bool> {
    let (w, h) = (painting.width(), painting.height());
    assert_eq!(mask.len(), w * h, "mask and painting sizes differ");
    if step.is_nan() || step <= 0.0 {
        return mask.to_vec();
    }
    let c = painting.channels();
    let enc: Vec<f32> = painting
        .as_slice()
        .chunks_exact(c)
        .flat_map(|p| {
            (0..3).map(move |j| {
                let v = if c >= 3 { p[j] } else { p[0] };
                relievo_nodes_image::srgb::oetf(if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) })
            })
        })
        .collect();
    let differ =
        |a: usize, b: usize| (0..3).any(|j| (enc[3 * a + j] - enc[3 * b + j]).abs() > step);
    let step_at: Vec<bool> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let (l, r) = (y * w + x.saturating_sub(1), y * w + (x + 1).min(w - 1));
            let (u, d) = (y.saturating_sub(1) * w + x, (y + 1).min(h - 1) * w + x);
            differ(l, r) || differ(u, d)
        })
        .collect();
    // The texture test's window scales with the painting (radius 3 at 256 px, 6 at 512):
    // brush texture is as fine as the painting is large. The step itself is between
    // neighbouring pixels at any size (a paint boundary is as sharp at 512 as at 256 px; with
    // neighbours two pixels apart at 512 px the similar-palette paintings lost a third of
    // their score).
    let rs = ((w.max(h) as f32 / 256.0).round() as usize).max(1);
    // Only thin steps are boundaries: in the (2·THIN_RADIUS + 1)² window around a step
    // pixel (radius in pixels at 256 px, scaled) at most THIN_SHARE of the pixels
    // are steps. A line two pixels wide fills 2/7 of a 7×7 window, a junction about 2/5;
    // brush texture (bristle streaks, dry brush, paint blended over another colour) steps
    // everywhere and fills most of it.
    const THIN_RADIUS: usize = 3;
    const THIN_SHARE: f32 = 0.5;
    let radius = THIN_RADIUS * rs;
    let ones: Vec<f32> = step_at.iter().map(|&s| f32::from(u8::from(s))).collect();
    let mut counts = vec![0.0f32; w * h];
    crate::guided::box_sum(&ones, w, h, radius, &mut counts);
    let window = |i: usize| {
        let (x, y) = (i % w, i / w);
        let span = |v: usize, n: usize| (v + radius).min(n - 1) - v.saturating_sub(radius) + 1;
        (span(x, w) * span(y, h)) as f32
    };
    (0..w * h)
        .map(|i| mask[i] || (step_at[i] && counts[i] <= THIN_SHARE * window(i)))
        .collect()
}

/// The edge mask of an edge-map image: `value > threshold`, where the value is channel 0 of
/// a grey (or grey + alpha) image and the linear luminance `0.2126 R + 0.7152 G + 0.0722 B`
/// of a colour one. NaN is not an edge.
#[must_use]
pub fn edge_mask(edges: &Image, threshold: f32) -> Vec<bool> {
    let c = edges.channels();
    edges
        .as_slice()
        .chunks_exact(c)
        .map(|p| {
            let v = if c >= 3 {
                relievo_nodes_image::gray::luminance(p[0], p[1], p[2])
            } else {
                p[0]
            };
            v > threshold
        })
        .collect()
}

/// The thinnest exact edge map of a label map: a pixel is an edge when its label differs from
/// its right or lower neighbour's, so each boundary is marked on one side only, one pixel
/// wide (true strokes' boundaries in place of an edge net's, for ceilings).
///
/// # Panics
/// When `labels` does not hold `width · height` values.
#[must_use]
pub fn one_sided_boundaries(labels: &[u32], w: usize, h: usize) -> Vec<bool> {
    assert_eq!(labels.len(), w * h, "labels are not {w}x{h}");
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            (x + 1 < w && labels[i + 1] != labels[i]) || (y + 1 < h && labels[i + w] != labels[i])
        })
        .collect()
}

/// Row-major 4-neighbours of pixel `i`.
fn neighbours4(i: usize, w: usize, h: usize) -> impl Iterator<Item = usize> {
    let (x, y) = (i % w, i / w);
    [
        (y > 0).then(|| i - w),
        (x > 0).then(|| i - 1),
        (x + 1 < w).then(|| i + 1),
        (y + 1 < h).then(|| i + w),
    ]
    .into_iter()
    .flatten()
}

/// What `segment.trapped_ball` computes: the edge mask of the edge map `edges` at
/// `threshold` ([`edge_mask_hysteresis`] with `weak`), the colour steps of `painting` added
/// to it when `color_step` is above 0 ([`fuse_color_edges`]), and its [`trapped_ball`]
/// regions. Returns the label map and the edge mask.
///
/// # Errors
/// [`SegmentError::Params`] when `color_step` is above 0 without a painting,
/// [`SegmentError::Shape`] when the painting's size is not the edge map's, and
/// [`trapped_ball`]'s errors.
pub fn segment_edges(
    edges: &Image,
    painting: Option<&Image>,
    params: &TrappedBallParams,
) -> Result<(Vec<u32>, Vec<bool>), SegmentError> {
    let (w, h) = (edges.width(), edges.height());
    let mut mask = edge_mask_hysteresis(edges, params.threshold, params.weak);
    if params.color_step > 0.0 {
        let painting = painting
            .ok_or_else(|| SegmentError::Params("color_step needs the painting".to_string()))?;
        if (painting.width(), painting.height()) != (w, h) {
            return Err(SegmentError::Shape(format!(
                "the edges are {w}x{h} but the painting is {}x{}",
                painting.width(),
                painting.height()
            )));
        }
        mask = fuse_color_edges(&mask, painting, params.color_step);
    }
    let labels = trapped_ball(&mask, w, h, params)?;
    Ok((labels, mask))
}

/// 4-connected components of `mask`, numbered from 1 in raster order of their first pixel
/// (0 off the mask), by the raster toolkit's [`label_components`]. Returns the map and the
/// number of components.
fn components(mask: &[bool], w: usize, h: usize) -> (Vec<u32>, u32) {
    let c = label_components(
        Grid::new(mask, w, h).expect("mask is w x h"),
        Connectivity::Four,
    );
    (c.labels, c.count)
}

/// Segments an edge mask into regions by trapped balls (see the [module
/// documentation](self)).
///
/// Returns the label map, row-major `width · height`: every pixel, edge pixels included,
/// carries a region id in `1..=n`, numbered in raster order of each region's first pixel.
/// Regions are 4-connected. An image that is all edge is one region.
///
/// # Errors
/// [`SegmentError::Shape`] when `edge.len() != width · height` or the image has `2³²`
/// pixels or more.
pub fn trapped_ball(
    edge: &[bool],
    width: usize,
    height: usize,
    p: &TrappedBallParams,
) -> Result<Vec<u32>, SegmentError> {
    let n = width * height;
    if edge.len() != n {
        return Err(SegmentError::Shape(format!(
            "edge mask has {} pixels, expected {width}x{height}",
            edge.len()
        )));
    }
    if u32::try_from(n).is_err() {
        return Err(SegmentError::Shape(format!(
            "{width}x{height} is too large"
        )));
    }
    if n == 0 {
        return Ok(Vec::new());
    }
    let (w, h) = (width, height);
    let p = &p.at_size(w, h);
    let min_area = (p.min_area as usize).max(1);
    let mut labels = vec![0u32; n];
    let mut next = 1u32;

    for &r in &p.radii {
        if r == 0 {
            continue;
        }
        let r2 = u64::from(r) * u64::from(r);
        let free: Vec<bool> = (0..n).map(|i| !edge[i] && labels[i] == 0).collect();
        let obstacle: Vec<bool> = free.iter().map(|&f| !f).collect();
        // Step 1: ball centres (no obstacle at all: every free pixel is a centre).
        let d_obst = distance_transform(Grid::new(&obstacle, w, h).expect("n = w · h"));
        let centre: Vec<bool> = (0..n)
            .map(|i| free[i] && (d_obst[i] == NO_SITE || d_obst[i] > r2))
            .collect();
        // Step 2: trapped components.
        let (comp, count) = components(&centre, w, h);
        if count == 0 {
            continue;
        }
        // Step 3: dilation back by the ball, through the nearest centre.
        let (d_c, nearest) = feature_transform(Grid::new(&centre, w, h).expect("n = w · h"));
        let mut grown = vec![0u32; n];
        let mut area = vec![0usize; count as usize + 1];
        for i in 0..n {
            if free[i] && d_c[i] <= r2 {
                let c = comp[nearest[i] as usize];
                grown[i] = c;
                area[c as usize] += 1;
            }
        }
        let mut id_of = vec![0u32; count as usize + 1];
        for c in 1..=count as usize {
            if area[c] >= min_area {
                id_of[c] = next;
                next += 1;
            }
        }
        for i in 0..n {
            if grown[i] != 0 {
                labels[i] = id_of[grown[i] as usize];
            }
        }
        grow(&mut labels, |i| !edge[i], w, h, p.grow);
    }

    // Free pixels no ball reached: plain flood fill.
    let rest: Vec<bool> = (0..n).map(|i| !edge[i] && labels[i] == 0).collect();
    let (comp, count) = components(&rest, w, h);
    let base = next - 1;
    for i in 0..n {
        if comp[i] != 0 {
            labels[i] = base + comp[i];
        }
    }
    let regions = (base + count) as usize;
    if regions == 0 {
        return Ok(vec![1; n]);
    }
    let mut area = vec![0usize; regions + 1];
    for &l in &labels {
        area[l as usize] += 1;
    }
    area[0] = 0;

    grow(&mut labels, |_| true, w, h, u32::MAX);
    merge_small(&mut labels, &mut area, w, h, min_area);
    Ok(renumber(&labels))
}

/// Grows the labelled pixels into the unlabelled pixels `open` allows, breadth-first
/// (4-connected) from all regions at once, seeded in raster order, by at most `steps` steps:
/// an unlabelled pixel takes the label of the region that reaches it first.
fn grow(labels: &mut [u32], open: impl Fn(usize) -> bool, w: usize, h: usize, steps: u32) {
    if steps == 0 {
        return;
    }
    let mut queue = VecDeque::new();
    for i in 0..labels.len() {
        if labels[i] != 0 && neighbours4(i, w, h).any(|j| labels[j] == 0 && open(j)) {
            queue.push_back((i, 0u32));
        }
    }
    while let Some((i, d)) = queue.pop_front() {
        if d >= steps {
            continue;
        }
        let l = labels[i];
        for j in neighbours4(i, w, h) {
            if labels[j] == 0 && open(j) {
                labels[j] = l;
                queue.push_back((j, d + 1));
            }
        }
    }
}

/// Merges regions of fewer than `min_area` pixels (by `area`, which counts non-edge pixels),
/// smallest first (ties: smaller id), into the neighbour sharing the most 4-adjacent pixel
/// pairs with them (ties: smaller id); repeated while the merged region is still small.
pub(crate) fn merge_small(
    labels: &mut [u32],
    area: &mut [usize],
    w: usize,
    h: usize,
    min_area: usize,
) {
    let m = area.len();
    let mut adj: Vec<HashMap<u32, u64>> = vec![HashMap::new(); m];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let a = labels[i];
            for j in [(x + 1 < w).then(|| i + 1), (y + 1 < h).then(|| i + w)]
                .into_iter()
                .flatten()
            {
                let b = labels[j];
                if a != b {
                    *adj[a as usize].entry(b).or_insert(0) += 1;
                    *adj[b as usize].entry(a).or_insert(0) += 1;
                }
            }
        }
    }
    let mut parent: Vec<u32> = (0..m as u32).collect();
    let mut heap: BinaryHeap<Reverse<(usize, u32)>> = (1..m)
        .filter(|&l| area[l] < min_area)
        .map(|l| Reverse((area[l], l as u32)))
        .collect();
    while let Some(Reverse((a, l))) = heap.pop() {
        if parent[l as usize] != l || area[l as usize] != a || a >= min_area {
            continue;
        }
        let mut border: HashMap<u32, u64> = HashMap::new();
        for (&nb, &c) in &adj[l as usize] {
            let r = find_root(&mut parent, nb);
            if r != l {
                *border.entry(r).or_insert(0) += c;
            }
        }
        let Some((&best, _)) = border.iter().max_by(|x, y| x.1.cmp(y.1).then(y.0.cmp(x.0))) else {
            continue;
        };
        parent[l as usize] = best;
        area[best as usize] += a;
        let mut mine = std::mem::take(&mut adj[l as usize]);
        let mut theirs = std::mem::take(&mut adj[best as usize]);
        if mine.len() > theirs.len() {
            std::mem::swap(&mut mine, &mut theirs);
        }
        for (k, c) in mine {
            *theirs.entry(k).or_insert(0) += c;
        }
        adj[best as usize] = theirs;
        if area[best as usize] < min_area {
            heap.push(Reverse((area[best as usize], best)));
        }
    }
    for l in labels.iter_mut() {
        *l = find_root(&mut parent, *l);
    }
}

/// Renumbers labels `1..=n` in raster order of first appearance.
fn renumber(labels: &[u32]) -> Vec<u32> {
    let mut map: HashMap<u32, u32> = HashMap::new();
    labels
        .iter()
        .map(|&l| {
            let k = map.len() as u32 + 1;
            *map.entry(l).or_insert(k)
        })
        .collect()
}

/// A label map (`0` = no region, else ids) as [`Regions`], one entry per id `1..=max` in id
/// order (empty entries for unused ids), pixels sorted, `layer` = [`NO_LAYER`], stability 0.
///
/// # Panics
/// When `labels.len() != width · height`.
#[must_use]
pub fn labels_to_regions(labels: &[u32], width: u32, height: u32) -> Regions {
    assert_eq!(labels.len(), width as usize * height as usize);
    let max = labels.iter().copied().max().unwrap_or(0) as usize;
    let mut regions = vec![
        RegionEntry {
            pixels: Vec::new(),
            layer: NO_LAYER,
            stability: 0.0,
        };
        max
    ];
    for (i, &l) in labels.iter().enumerate() {
        if l != 0 {
            regions[l as usize - 1].pixels.push(i as u32);
        }
    }
    Regions {
        width,
        height,
        regions,
    }
}

/// The label map of [`Regions`]: pixel `i` carries `k + 1` for the last region `k` that holds
/// it, 0 when none does.
///
/// # Errors
/// [`SegmentError::Shape`] when a region has a pixel outside the image or there are `2³²`
/// regions or more.
pub fn regions_to_labels(regions: &Regions) -> Result<Vec<u32>, SegmentError> {
    let n = regions.width as usize * regions.height as usize;
    if u32::try_from(regions.regions.len()).is_err() {
        return Err(SegmentError::Shape("too many regions".into()));
    }
    let mut labels = vec![0u32; n];
    for (k, r) in regions.regions.iter().enumerate() {
        for &q in &r.pixels {
            let slot = labels.get_mut(q as usize).ok_or_else(|| {
                SegmentError::Shape(format!("region {k} has pixel {q} outside the image"))
            })?;
            *slot = k as u32 + 1;
        }
    }
    Ok(labels)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two flat paints 5 levels of 255 apart (sRGB), left and right of x = 12.
    fn near_paints(w: usize, h: usize) -> Image {
        let lin = |v: f32| relievo_nodes_image::srgb::eotf(v / 255.0);
        Image::from_vec(
            w,
            h,
            3,
            (0..w * h)
                .flat_map(|i| {
                    let v = if i % w < 12 { 120.0 } else { 125.0 };
                    [lin(v), lin(v - 20.0), lin(v - 30.0)]
                })
                .collect(),
        )
        .unwrap()
    }

    #[test]
    fn a_small_colour_step_becomes_an_edge_two_pixels_wide() {
        let (w, h) = (24, 8);
        let painting = near_paints(w, h);
        let none = vec![false; w * h];
        let fused = fuse_color_edges(&none, &painting, 0.01);
        for y in 0..h {
            let row: Vec<usize> = (0..w).filter(|&x| fused[y * w + x]).collect();
            assert_eq!(row, [11, 12], "row {y}");
        }
        // A step above the difference, or 0 (off), leaves the mask as it is.
        assert_eq!(fuse_color_edges(&none, &painting, 0.03), none);
        let mut one = none.clone();
        one[5] = true;
        assert_eq!(fuse_color_edges(&one, &painting, 0.0), one);
        // Trapped ball then parts the two paints, which the empty edge map could not.
        let tb = TrappedBallParams::default();
        assert_eq!(
            assert_partition(&trapped_ball(&none, w, h, &tb).unwrap()),
            1
        );
        let labels = trapped_ball(&fused, w, h, &tb).unwrap();
        assert_eq!(assert_partition(&labels), 2);
        assert_ne!(labels[3 * w + 2], labels[3 * w + 20]);
    }

    #[test]
    fn hysteresis_links_weak_edges_to_strong_ones_only() {
        // Row 2: strong at x = 0, weak along x = 1..10; row 6: weak only.
        let (w, h) = (12, 9);
        let v: Vec<f32> = (0..w * h)
            .map(|i| match (i % w, i / w) {
                (0, 2) => 0.9,
                (1..=10, 2) | (1..=10, 6) => 0.3,
                _ => 0.0,
            })
            .collect();
        let edges = Image::from_vec(w, h, 1, v).unwrap();
        let plain = edge_mask(&edges, 0.5);
        assert_eq!(plain.iter().filter(|&&e| e).count(), 1);
        let linked = edge_mask_hysteresis(&edges, 0.5, 0.2);
        assert!((0..=10).all(|x| linked[2 * w + x]));
        assert!((0..w).all(|x| !linked[6 * w + x]));
        // weak at or above threshold: the plain mask.
        assert_eq!(edge_mask_hysteresis(&edges, 0.5, 0.5), plain);
        // weak 0: off.
        assert_eq!(edge_mask_hysteresis(&edges, 0.5, 0.0), plain);
    }

    fn assert_partition(labels: &[u32]) -> usize {
        assert!(labels.iter().all(|&l| l != 0), "unassigned pixels");
        let n = *labels.iter().max().unwrap() as usize;
        let mut seen = vec![false; n + 1];
        for &l in labels {
            seen[l as usize] = true;
        }
        assert!(seen[1..].iter().all(|&s| s), "ids are not 1..=n");
        n
    }

    #[test]
    fn a_one_pixel_gap_does_not_join_two_squares() {
        // 40x20: a vertical edge line at x = 20 with a 1-pixel gap at y = 10.
        let (w, h) = (41, 20);
        let mut edge = vec![false; w * h];
        for y in 0..h {
            if y != 10 {
                edge[y * w + 20] = true;
            }
        }
        for radii in [vec![5, 3, 2, 1], vec![2], vec![1]] {
            let p = TrappedBallParams {
                radii,
                ..TrappedBallParams::default()
            };
            let labels = trapped_ball(&edge, w, h, &p).unwrap();
            assert_eq!(assert_partition(&labels), 2, "{p:?}");
            assert_ne!(labels[10 * w + 5], labels[10 * w + 35]);
            // The gap pixel itself went to one side; each side is whole.
            for y in 0..h {
                assert_eq!(labels[y * w + 3], labels[5]);
                assert_eq!(labels[y * w + 38], labels[38]);
            }
        }
        // Without balls (plain flood fill) the gap joins them.
        let flood = TrappedBallParams {
            radii: vec![],
            ..TrappedBallParams::default()
        };
        let labels = trapped_ball(&edge, w, h, &flood).unwrap();
        assert_eq!(assert_partition(&labels), 1);
    }

    /// A `64k × 32k` edge scene drawn at `k` times its size: a vertical line (k pixels wide)
    /// with a gap of 3k pixels, and a ring (k wide) around a 3k × 3k speck.
    fn scene_at(k: usize) -> (Vec<bool>, usize, usize) {
        let (w, h) = (64 * k, 32 * k);
        let mut edge = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                let (u, v) = (x / k, y / k);
                let line = u == 32 && !(14..17).contains(&v);
                let ring = (8..13).contains(&u)
                    && (8..13).contains(&v)
                    && !((9..12).contains(&u) && (9..12).contains(&v));
                edge[y * w + x] = line || ring;
            }
        }
        (edge, w, h)
    }

    #[test]
    fn a_scene_at_twice_the_size_gives_the_same_parts_with_a_reference_side() {
        let base = TrappedBallParams {
            reference: 64,
            ..TrappedBallParams::default()
        };
        let (e1, w1, h1) = scene_at(1);
        let at_ref = trapped_ball(&e1, w1, h1, &base).unwrap();
        // At the reference size the sizes are the pixel sizes.
        assert_eq!(base.at_size(w1, h1), base);
        assert_eq!(
            at_ref,
            trapped_ball(&e1, w1, h1, &TrappedBallParams::default()).unwrap()
        );
        // The gap holds the ball back and the speck joins its ring's side: 2 parts.
        assert_eq!(assert_partition(&at_ref), 2);
        for k in [2, 3] {
            let (ek, wk, hk) = scene_at(k);
            let scaled = trapped_ball(&ek, wk, hk, &base).unwrap();
            assert_eq!(assert_partition(&scaled), 2, "at {k}x");
            // The same parts: pixel (x, y) at 1× and (kx, ky) at k× agree on which side.
            assert_ne!(
                scaled[(10 * k) * wk + 5 * k],
                scaled[(10 * k) * wk + 50 * k]
            );
            // In pixels, the ball of radius 2 passes the wider gap (one part) and the larger
            // speck is a region of its own.
            let pixels = trapped_ball(&ek, wk, hk, &TrappedBallParams::default()).unwrap();
            let (left, right, speck) = (
                (10 * k) * wk + 5 * k,
                (10 * k) * wk + 50 * k,
                (10 * k) * wk + 10 * k,
            );
            assert_eq!(pixels[left], pixels[right], "at {k}x in pixels");
            assert_ne!(pixels[speck], pixels[left], "at {k}x in pixels");
            assert_eq!(scaled[speck], scaled[left], "at {k}x");
        }
        assert_eq!(px_at_size(3, 512, 256), 6);
        assert_eq!(px_at_size(3, 384, 256), 5);
        assert_eq!(px_at_size(1, 64, 256), 1);
        assert_eq!(px_at_size(0, 512, 256), 0);
        assert_eq!(px_at_size(3, 512, 0), 3);
        let p = base.at_size(128, 64);
        assert_eq!((p.radii, p.min_area, p.grow), (vec![4, 2], 64, u32::MAX));
        let p = TrappedBallParams {
            radii: vec![3, 2, 1],
            grow: 3,
            ..base
        }
        .at_size(16, 8);
        assert_eq!((p.radii, p.min_area, p.grow), (vec![1], 1, 1));
    }

    #[test]
    fn every_pixel_is_assigned_even_thick_edges_and_all_edge_images() {
        let (w, h) = (30, 30);
        let mut edge = vec![false; w * h];
        for y in 0..h {
            for x in 12..18 {
                edge[y * w + x] = true;
            }
        }
        edge[0] = true; // an isolated edge pixel in a corner
        let labels = trapped_ball(&edge, w, h, &TrappedBallParams::default()).unwrap();
        assert_eq!(assert_partition(&labels), 2);
        assert_eq!(
            trapped_ball(&[true; 12], 4, 3, &TrappedBallParams::default()).unwrap(),
            vec![1; 12]
        );
        assert_eq!(
            trapped_ball(&[false; 12], 4, 3, &TrappedBallParams::default()).unwrap(),
            vec![1; 12]
        );
        assert!(trapped_ball(&[false; 3], 2, 2, &TrappedBallParams::default()).is_err());
    }

    #[test]
    fn small_specks_are_merged_into_the_longest_border() {
        // Left half and right half split by a line; a 2x2 speck inside the left half
        // ringed by edges (with room around the ring for the largest ball).
        let (w, h) = (80, 40);
        let mut edge = vec![false; w * h];
        for y in 0..h {
            edge[y * w + 40] = true;
        }
        for y in 16..22 {
            for x in 16..22 {
                if !(18..20).contains(&x) || !(18..20).contains(&y) {
                    edge[y * w + x] = true;
                }
            }
        }
        let labels = trapped_ball(&edge, w, h, &TrappedBallParams::default()).unwrap();
        assert_eq!(assert_partition(&labels), 2);
        assert_eq!(labels[18 * w + 18], labels[0]);
    }

    #[test]
    fn thousands_of_grid_cells_are_each_found_quickly() {
        // 1-pixel lines every 10 pixels: 60 x 60 = 3600 cells of 9 x 9.
        let (cells, step) = (60usize, 10usize);
        let (w, h) = (cells * step + 1, cells * step + 1);
        let edge: Vec<bool> = (0..w * h)
            .map(|i| (i % w) % step == 0 || (i / w) % step == 0)
            .collect();
        let t = std::time::Instant::now();
        let labels = trapped_ball(&edge, w, h, &TrappedBallParams::default()).unwrap();
        let secs = t.elapsed().as_secs_f64();
        let n = assert_partition(&labels);
        assert_eq!(n, cells * cells);
        for cy in 0..cells {
            for cx in 0..cells {
                let c = labels[(cy * step + 5) * w + cx * step + 5];
                for y in 1..step {
                    for x in 1..step {
                        assert_eq!(labels[(cy * step + y) * w + cx * step + x], c);
                    }
                }
            }
        }
        eprintln!("grid {w}x{h}: {n} regions in {:.1} ms", secs * 1e3);
        assert!(secs < 5.0, "{secs} s");
    }

    #[test]
    fn regions_round_trip_through_labels() {
        let labels = vec![1, 1, 2, 3, 3, 2];
        let r = labels_to_regions(&labels, 3, 2);
        assert_eq!(r.regions.len(), 3);
        assert_eq!(r.regions[1].pixels, vec![2, 5]);
        assert_eq!(regions_to_labels(&r).unwrap(), labels);
        let mut bad = r;
        bad.regions[0].pixels.push(6);
        assert!(regions_to_labels(&bad).is_err());
    }
}
