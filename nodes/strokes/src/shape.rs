//! Splitting a large stroke of one layer by its shape: where several strokes of one colour
//! touch or overlap, their union is one region of the layer's extent with no opacity valley
//! between them, but its outline still shows the strokes as bulges joined by necks.
//!
//! The split is the classic distance-map watershed, with markers chosen at the region's own
//! scale:
//!
//! 1. `d(q)`: the exact Euclidean distance from each pixel of the region to the nearest pixel
//!    outside it (the local half width; [`relievo_nodes_image::raster::distance_transform`]).
//! 2. **Markers**: the h-maxima of `d` with `h` *relative to the maximum's own height*: a
//!    maximum of height `p` that meets a higher one at a saddle of height `s` is a marker when
//!    `p − s ≥ depth · p` (its dynamic is at least `depth` of its half width). A disc joined to
//!    another by a neck of half width `r` has dynamic `R − r`; a wiggle or a crossing of one
//!    stroke of half width `r` has a dynamic of a fraction of `r`, so it is not a marker.
//!    Relative depths are absolute depths of `ln d`, so this is [`persistence_seeds`] on
//!    `ln d` (normalised into `[0, 1]`); a bulge smaller than half of `min_part` pixels above
//!    its saddle is no marker.
//! 3. **Watershed** on `−d` from the markers ([`grow_to_extent`]): pixels are taken in order
//!    of decreasing `d`, so part boundaries lie on the necks.
//! 4. The split is kept only if every part is stroke-like: at least `min_part` pixels, and
//!    a half width at least `min_width_ratio` of the widest part's. Otherwise the region
//!    stays whole.
//!
//! 5. **Optionally, each cut is judged** ([`ShapeParams::judge`]): inside a mass of one paint
//!    the boundary between two strokes is invisible in colour, but a stroke's bristle streaks
//!    run along it. For every pair of adjacent parts the judge reads the parts' shapes (areas,
//!    half widths, elongations, major axes), the cut's length, the streak direction of each
//!    part near the cut (the structure tensor of the grey painting's Sobel gradient summed over
//!    the part, colour edges excluded, [`Texture`]) and the parts' colours ([`Cut`]), and
//!    scores them with a logistic model fitted on a training seed of the stroke benchmark
//!    ([`cut_score`]). Parts joined by a cut scoring at most the threshold are one stroke
//!    again. A brush that turns carries its streaks through the turn (they cross the cut);
//!    two dabs laid one over the other keep their own streaks (they run along the cut or
//!    turn at it).
//!
//! 6. **Optionally, fragments are merged** ([`merge_fragments`], after every split of
//!    `strokes.collect`): every pair of adjacent final strokes of one layer is read as a cut
//!    between two parts ([`fragment_pairs`]: the same features, plus the parts' areas and the
//!    elongation of their union) and scored by a second logistic model ([`merge_score`]);
//!    pairs are joined in order of decreasing score while it exceeds a threshold.
//!
//! The caller gives every size in pixels of the painting it scaled (`strokes.collect` takes
//! fractions of the painting).

use crate::crossing::Crop;
use crate::extent::{ExtentParams, SeedParams, grow_to_extent, persistence_seeds};
use relievo_nodes_image::gradient::grey_samples;
use relievo_nodes_image::raster::{Grid, distance_transform, find_root, sobel};
use relievo_types::Image;

/// Parameters of [`split_by_shape`], in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeParams {
    /// Regions with at most this many pixels are left whole.
    pub min_region: usize,
    /// Least dynamic of a marker, as a fraction of its own half width (`0 < depth < 1`).
    pub depth: f32,
    /// Least size of every part of a kept split, in pixels.
    pub min_part: usize,
    /// Least half width of every part of a kept split, as a fraction of the widest part's
    /// (`0`: any). Strokes of one brush have about one width; a stroke pressed harder at its
    /// head is one stroke.
    pub min_width_ratio: f32,
    /// Judge every cut of the watershed by the painting's bristle texture ([`cut_score`]):
    /// a cut is kept when its score exceeds this threshold, and the parts joined by rejected
    /// cuts are one stroke again. `None`: every cut of a kept split is kept.
    pub judge: Option<f32>,
}

/// The painting's bristle texture, for judging cuts ([`cut_score`]): per pixel the
/// structure tensor `(g_x², g_x g_y, g_y²)` of the grey painting's Sobel gradient, zero where
/// `|g|` reaches [`TEXTURE_EDGE`] (a colour edge, not a bristle streak), and the painting's
/// colour.
#[derive(Clone, Debug)]
pub struct Texture {
    width: usize,
    tensor: Vec<[f32; 3]>,
    colour: Vec<[f32; 3]>,
}

/// Largest Sobel magnitude of the sRGB-encoded grey painting (`[0, 1]`) that counts as bristle
/// texture: streaks inside a stroke of one paint vary the grey by a few hundredths; the
/// outline of a stroke against another colour varies it by more.
pub const TEXTURE_EDGE: f32 = 0.02;

impl Texture {
    /// The texture of `painting` (linear RGB or grey; its grey is sRGB-encoded first, as a
    /// painting file's).
    ///
    /// # Errors
    /// [`relievo_nodes_image::gradient::GreyError`] for NaN, infinite or huge samples.
    pub fn new(painting: &Image) -> Result<Texture, relievo_nodes_image::gradient::GreyError> {
        let (w, h) = (painting.width(), painting.height());
        let grey = grey_samples(painting, true, 1.0)?;
        let (grad, mag) = sobel(Grid::new(&grey, w, h).expect("grey samples are w x h"));
        let tensor = grad
            .iter()
            .zip(&mag)
            .map(|(&[gx, gy], &m)| {
                if m < TEXTURE_EDGE {
                    [gx * gx, gx * gy, gy * gy]
                } else {
                    [0.0; 3]
                }
            })
            .collect();
        let c = painting.channels();
        let colour = painting
            .as_slice()
            .chunks_exact(c.max(1))
            .map(|p| {
                let at = |i: usize| p[i.min(c - 1)];
                [at(0), at(1), at(2)]
            })
            .collect();
        Ok(Texture {
            width: w,
            tensor,
            colour,
        })
    }
}

/// What is known about one cut of the watershed between two adjacent parts `a` and `b`
/// (indices into the parts): the features [`cut_score`] reads. Angles are in degrees,
/// `[0, 90]` between two line directions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cut {
    /// The parts, `a < b`.
    pub a: usize,
    /// See `a`.
    pub b: usize,
    /// The smaller part's pixels over the larger's.
    pub area_ratio: f32,
    /// The narrower part's half width over the wider's.
    pub width_ratio: f32,
    /// The cut's length over the narrower part's full width (`2 r`).
    pub cut_ratio: f32,
    /// The parts' elongations (`√(λ₁/λ₂)` of their second moments), smaller and larger.
    pub elong_min: f32,
    /// See `elong_min`.
    pub elong_max: f32,
    /// Between the parts' geometric major axes.
    pub axis_turn: f32,
    /// Between the parts' streak directions (their texture near the cut).
    pub streak_turn: f32,
    /// Between each part's streaks and its own major axis, the larger of the two.
    pub streak_off_axis: f32,
    /// Between each part's streaks and the cut's line, the smaller of the two (90: the
    /// streaks run across the cut, as a stroke's bristles do through a turn).
    pub streak_cross: f32,
    /// The parts' texture coherence (`(λ₁ − λ₂) / (λ₁ + λ₂)`), the smaller.
    pub coherence: f32,
    /// Between the parts' mean colours (linear RGB distance).
    pub colour: f32,
    /// The smaller part's pixels, as a fraction of the painting's.
    pub area_min: f32,
    /// The larger part's pixels, as a fraction of the painting's.
    pub area_max: f32,
    /// The elongation of the two parts' union (`√(λ₁/λ₂)` of its second moments): one
    /// stroke cut in two is as long as before, two strokes side by side are not.
    pub union_elong: f32,
}

/// The parts of the region `pixels` (sorted row-major indices of a `width`-wide image): the
/// region itself when it is small, has one marker, or a part would not be stroke-like
/// (module documentation). With `p.judge` and a `texture`, parts whose cut scores at most the
/// threshold ([`cut_score`]) are joined again. Parts are sorted pixel lists, in order of their
/// first pixel.
#[must_use]
pub fn split_by_shape(
    pixels: &[u32],
    width: usize,
    p: &ShapeParams,
    texture: Option<&Texture>,
) -> Vec<Vec<u32>> {
    let Some(split) = watershed(pixels, width, p) else {
        return vec![pixels.to_vec()];
    };
    let mut group: Vec<usize> = (0..split.parts.len()).collect();
    if let (Some(threshold), Some(tex)) = (p.judge, texture) {
        for c in split.cuts(tex) {
            if cut_score(&c) <= threshold {
                let (ra, rb) = (find_root(&mut group, c.a), find_root(&mut group, c.b));
                group[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    let mut joined: Vec<Vec<u32>> = vec![Vec::new(); split.parts.len()];
    for (i, part) in split.parts.iter().enumerate() {
        let r = find_root(&mut group, i);
        joined[r].extend(part.iter().map(|&l| split.crop.to_image(l as usize, width)));
    }
    let mut parts: Vec<Vec<u32>> = joined.into_iter().filter(|v| !v.is_empty()).collect();
    for v in &mut parts {
        v.sort_unstable();
    }
    parts.sort_by(|a, b| a.first().cmp(&b.first()));
    parts
}

/// The watershed parts of `pixels` and every cut between two of them with its features
/// ([`Cut`]); `None` when the region stays whole by its shape alone. Parts are image indices,
/// sorted, in the watershed's order (`Cut::a`, `Cut::b` index them).
#[must_use]
pub fn cut_candidates(
    pixels: &[u32],
    width: usize,
    p: &ShapeParams,
    texture: &Texture,
) -> Option<(Vec<Vec<u32>>, Vec<Cut>)> {
    let split = watershed(pixels, width, p)?;
    let cuts = split.cuts(texture);
    let parts = split
        .parts
        .iter()
        .map(|part| {
            let mut v: Vec<u32> = part
                .iter()
                .map(|&l| split.crop.to_image(l as usize, width))
                .collect();
            v.sort_unstable();
            v
        })
        .collect();
    Some((parts, cuts))
}

/// The logistic score (log-odds) of a cut being a boundary between two strokes: positive
/// when that is more likely than not. Angles enter as fractions of 90°.
///
/// The weights were fitted once, by L2-regularised logistic regression (λ = 1 on standardised
/// features, each set weighted equally), on the 1176 candidate cuts that
/// `split_depth 0.2, split_above 4·10⁻³, split_min_part 10⁻³` makes on
/// `relievo bench-strokes --seed 11` (256 px, 8 paintings per set, all four sets); a cut was
/// labelled true when its two parts hold most of their visible pixels in different true
/// strokes (calligraphy distinct colours 0 of 30 true, one ink 32 of 62, painted distinct
/// 602 of 664, painted similar 307 of 420). Seeds 2019 and 7 were not used. The strongest
/// terms: streaks crossing the cut (one stroke turning) and a long cut against the parts'
/// widths argue against a boundary; streaks off their part's axis and a colour difference
/// argue for one.
#[must_use]
pub fn cut_score(c: &Cut) -> f32 {
    CUT_BIAS
        + cut_features(c)
            .iter()
            .zip(CUT_WEIGHTS)
            .map(|(x, w)| x * w)
            .sum::<f32>()
}

/// The features [`cut_score`] weighs, and the first eleven of [`merge_score`]'s, in the order
/// of their weights (angles in quarter turns).
fn cut_features(c: &Cut) -> [f32; 11] {
    [
        c.area_ratio,
        c.width_ratio,
        c.cut_ratio,
        c.elong_min,
        c.elong_max,
        c.axis_turn / 90.0,
        c.streak_turn / 90.0,
        c.streak_off_axis / 90.0,
        c.streak_cross / 90.0,
        c.coherence,
        c.colour,
    ]
}

/// [`cut_score`]'s weights, in the order of its features.
const CUT_WEIGHTS: [f32; 11] = [
    -0.8907, 1.1842, -1.8283, -0.5354, -0.4729, -0.0577, 0.901, 1.4204, -2.4301, -0.9512, 3.9163,
];
/// [`cut_score`]'s bias.
const CUT_BIAS: f32 = 3.9035;

/// Every pair of 4-adjacent parts among `parts` (disjoint sorted pixel lists of a
/// `width`-wide image, not empty: the final strokes of one layer) with the features of the
/// boundary between them ([`Cut`]), read as for a cut of the watershed: half widths are those
/// of the parts' union (the distance to its outside), so a stroke cut through the middle
/// meets its other half along a cut as long as its width.
#[must_use]
pub fn fragment_pairs(parts: &[Vec<u32>], width: usize, texture: &Texture) -> Vec<Cut> {
    if parts.len() < 2 || width == 0 {
        return Vec::new();
    }
    let mut union: Vec<u32> = parts.concat();
    union.sort_unstable();
    let crop = Crop::new(&union, width);
    let outside: Vec<bool> = crop.mask.iter().map(|&i| !i).collect();
    let d2 = distance_transform(Grid::new(&outside, crop.w, crop.h).expect("sizes agree"));
    let local = parts
        .iter()
        .map(|v| v.iter().map(|&q| crop.to_local(q, width) as u32).collect())
        .collect();
    Split {
        crop,
        d2,
        parts: local,
    }
    .cuts(texture)
}

/// The logistic score (log-odds) that two adjacent final strokes of one layer are fragments
/// of one true stroke ([`fragment_pairs`]): positive when that is more likely than not.
/// Angles enter as fractions of 90°, areas as `ln` of their fraction of the painting.
///
/// Fitted once (L2-regularised logistic regression, λ = 1 on standardised features, the four
/// sets weighted equally) on the adjacent pairs that `graphs/lstroke.ron` with
/// `shape_split, split_depth 0.2, split_above 4·10⁻³, split_min_part 10⁻³, split_texture,
/// split_judge 0` leaves on `relievo bench-strokes --seed 11` (256 px, 8 paintings per set);
/// a pair was labelled true when both strokes hold most of their pixels in the same true
/// stroke (2823 pairs: calligraphy distinct colours 16 of 16 true, one ink 39 of 89,
/// painted distinct 416 of 1731, painted similar 371 of 987). Seeds 2019 and 7 were not
/// used. The strongest terms: a small fragment beside a large one, parts of one width and
/// area, a long boundary and a long union argue for one stroke; a colour difference,
/// streaks off their part's axis or turning at the boundary argue against.
#[must_use]
pub fn merge_score(c: &Cut) -> f32 {
    let extra = [
        c.area_min.max(1e-9).ln(),
        c.area_max.max(1e-9).ln(),
        c.union_elong,
    ];
    let f = cut_features(c).into_iter().chain(extra);
    MERGE_BIAS + f.zip(MERGE_WEIGHTS).map(|(x, w)| x * w).sum::<f32>()
}

/// [`merge_score`]'s weights, in the order of its features (fitted on seed 11).
const MERGE_WEIGHTS: [f32; 14] = [
    2.2226, 1.8471, 0.9731, 0.2593, -0.1778, -0.1018, -1.3528, -1.8862, 0.7574, -1.2815, -6.6847,
    -1.2649, 1.0658, 0.3256,
];
/// [`merge_score`]'s bias (seed 11).
const MERGE_BIAS: f32 = -4.4579;

/// The groups of `parts` (the final strokes of one layer) after merging fragments: pairs of
/// adjacent parts ([`fragment_pairs`]) are joined in order of decreasing [`merge_score`]
/// while it exceeds `threshold` (Kruskal's order: scores are those of the original pairs).
/// Returns each part's group, the least index of its members.
#[must_use]
pub fn merge_fragments(
    parts: &[Vec<u32>],
    width: usize,
    texture: &Texture,
    threshold: f32,
) -> Vec<usize> {
    let mut scored: Vec<(f32, usize, usize)> = fragment_pairs(parts, width, texture)
        .iter()
        .map(|c| (merge_score(c), c.a, c.b))
        .filter(|&(s, _, _)| s > threshold)
        .collect();
    scored.sort_by(|x, y| y.0.total_cmp(&x.0).then((x.1, x.2).cmp(&(y.1, y.2))));
    let mut group: Vec<usize> = (0..parts.len()).collect();
    for (_, a, b) in scored {
        let (ra, rb) = (find_root(&mut group, a), find_root(&mut group, b));
        group[ra.max(rb)] = ra.min(rb);
    }
    (0..parts.len()).map(|i| find_root(&mut group, i)).collect()
}

/// A watershed split of a region in its crop.
struct Split {
    crop: Crop,
    /// Squared distance of every crop pixel to the outside.
    d2: Vec<u64>,
    /// The parts, as crop indices.
    parts: Vec<Vec<u32>>,
}

fn watershed(pixels: &[u32], width: usize, p: &ShapeParams) -> Option<Split> {
    if pixels.len() <= p.min_region.max(1) || width == 0 || !(p.depth > 0.0 && p.depth < 1.0) {
        return None;
    }
    // The region in its bounding box, with a one-pixel margin of outside around it.
    let crop = Crop::new(pixels, width);
    let (bw, bh) = (crop.w, crop.h);
    let local = |q: u32| crop.to_local(q, width);
    let inside = &crop.mask;
    let outside: Vec<bool> = inside.iter().map(|&i| !i).collect();
    let d2 = distance_transform(Grid::new(&outside, bw, bh).expect("sizes agree"));
    // ln d normalised into (0, 1]: inside pixels have d ≥ 1, so ln d ≥ 0; a small offset
    // keeps the rim (d = 1) inside the flooding's extent.
    let max_d2 = pixels
        .iter()
        .map(|&q| d2[local(q)])
        .max()
        .unwrap_or(1)
        .max(1);
    let span = 0.5 * (max_d2 as f64).ln() + 1.0;
    let field: Vec<f32> = (0..bw * bh)
        .map(|i| {
            if inside[i] {
                ((0.5 * (d2[i].max(1) as f64).ln() + 0.5) / span) as f32
            } else {
                0.0
            }
        })
        .collect();
    // p − s ≥ depth·p ⟺ ln p − ln s ≥ −ln(1 − depth).
    let persistence = (-(1.0 - f64::from(p.depth)).ln() / span) as f32;
    let seeds = persistence_seeds(
        &field,
        bw,
        bh,
        &SeedParams {
            extent: 0.0,
            persistence,
            // A bulge smaller than half a part is no stroke of its own (and would veto the
            // split below): not a marker.
            seed_area: (p.min_part / 2).max(1),
            isolated_area: 0,
        },
    );
    if seeds.len() < 2 {
        return None;
    }
    let mask: Vec<f32> = inside.iter().map(|&i| f32::from(u8::from(i))).collect();
    let grown = grow_to_extent(
        &mask,
        &field,
        &seeds,
        bw,
        bh,
        &ExtentParams {
            extent: 0.5,
            soft: 1.0,
            rim: 0,
        },
    );
    if grown.len() < 2 || grown.iter().any(|s| s.hard.len() < p.min_part.max(1)) {
        return None;
    }
    let half_width = |s: &crate::extent::LayerStroke| {
        (s.hard.iter().map(|&l| d2[l as usize]).max().unwrap_or(0) as f64).sqrt()
    };
    let widths: Vec<f64> = grown.iter().map(half_width).collect();
    let widest = widths.iter().copied().fold(0.0, f64::max);
    if widths
        .iter()
        .any(|&r| r < f64::from(p.min_width_ratio) * widest)
    {
        return None;
    }
    let parts = grown.into_iter().map(|s| s.hard).collect();
    Some(Split { crop, d2, parts })
}

/// Second moments of a point set: its centroid and its `(μxx, μxy, μyy)`.
#[derive(Clone, Copy, Default)]
pub(crate) struct Moments {
    pub(crate) n: f64,
    pub(crate) sx: f64,
    pub(crate) sy: f64,
    sxx: f64,
    sxy: f64,
    syy: f64,
}

impl Moments {
    pub(crate) fn add(&mut self, x: f64, y: f64) {
        self.n += 1.0;
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.sxy += x * y;
        self.syy += y * y;
    }

    /// The moments of the union of two disjoint point sets.
    fn joined(&self, o: &Moments) -> Moments {
        Moments {
            n: self.n + o.n,
            sx: self.sx + o.sx,
            sy: self.sy + o.sy,
            sxx: self.sxx + o.sxx,
            sxy: self.sxy + o.sxy,
            syy: self.syy + o.syy,
        }
    }

    /// `(μxx, μxy, μyy)`, central.
    pub(crate) fn central(&self) -> [f64; 3] {
        let n = self.n.max(1.0);
        let (mx, my) = (self.sx / n, self.sy / n);
        [
            self.sxx / n - mx * mx,
            self.sxy / n - mx * my,
            self.syy / n - my * my,
        ]
    }
}

/// The major axis of a symmetric 2×2 tensor `(a, b, c)` = `[[a, b], [b, c]]`, in degrees
/// `[0, 180)`, with its eigenvalues `λ₁ ≥ λ₂`.
pub(crate) fn major_axis([a, b, c]: [f64; 3]) -> (f64, f64, f64) {
    let angle = (0.5 * (2.0 * b).atan2(a - c))
        .to_degrees()
        .rem_euclid(180.0);
    let root = ((a - c).powi(2) + 4.0 * b * b).sqrt();
    let (l1, l2) = (0.5 * (a + c + root), 0.5 * (a + c - root));
    (angle, l1, l2.max(0.0))
}

/// The angle between two line directions (degrees), in `[0, 90]`.
fn line_angle(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(180.0);
    d.min(180.0 - d)
}

impl Split {
    /// Every cut between two adjacent parts, with its features, in order of `(a, b)`.
    fn cuts(&self, tex: &Texture) -> Vec<Cut> {
        let (bw, bh) = (self.crop.w, self.crop.h);
        let k = self.parts.len();
        let mut label = vec![usize::MAX; bw * bh];
        for (i, part) in self.parts.iter().enumerate() {
            for &l in part {
                label[l as usize] = i;
            }
        }
        // Each part: its shape moments, half width and mean colour.
        let image = |l: usize| self.crop.to_image(l, tex.width) as usize;
        let mut shape = vec![Moments::default(); k];
        let mut half = vec![0.0f64; k];
        let mut colour = vec![[0.0f64; 3]; k];
        for (i, part) in self.parts.iter().enumerate() {
            for &l in part {
                let l = l as usize;
                shape[i].add((l % bw) as f64, (l / bw) as f64);
                half[i] = half[i].max((self.d2[l] as f64).sqrt());
                for (s, v) in colour[i].iter_mut().zip(tex.colour[image(l)]) {
                    *s += f64::from(v);
                }
            }
            let n = part.len().max(1) as f64;
            colour[i] = colour[i].map(|s| s / n);
        }
        // The pixels on either side of each cut (4-adjacent to the other part).
        let mut sides: std::collections::BTreeMap<(usize, usize), Vec<usize>> =
            std::collections::BTreeMap::new();
        for l in 0..bw * bh {
            let i = label[l];
            if i == usize::MAX {
                continue;
            }
            // The frame keeps every neighbour of a region pixel inside the crop.
            let mut seen = [usize::MAX; 4];
            for (s, nb) in [l - 1, l + 1, l - bw, l + bw].into_iter().enumerate() {
                let j = label[nb];
                if j != usize::MAX && j != i && !seen.contains(&j) {
                    seen[s] = j;
                    sides.entry((i.min(j), i.max(j))).or_default().push(l);
                }
            }
        }
        let total = tex.tensor.len().max(1) as f64;
        let mut out = Vec::with_capacity(sides.len());
        for ((a, b), cut) in sides {
            // The distance to the cut is read only within three half widths of it: the
            // transform runs in that window of the crop (exact there, as every cut pixel is
            // inside it).
            let reach_px = (3.0 * half[a].max(half[b])).ceil() as usize + 1;
            let (mut wx0, mut wy0, mut wx1, mut wy1) = (usize::MAX, usize::MAX, 0, 0);
            let mut line = Moments::default();
            for &l in &cut {
                let (x, y) = (l % bw, l / bw);
                (wx0, wy0, wx1, wy1) = (wx0.min(x), wy0.min(y), wx1.max(x), wy1.max(y));
                line.add(x as f64, y as f64);
            }
            let (wx0, wy0) = (wx0.saturating_sub(reach_px), wy0.saturating_sub(reach_px));
            let (wx1, wy1) = ((wx1 + reach_px + 1).min(bw), (wy1 + reach_px + 1).min(bh));
            let ww = wx1 - wx0;
            let mut site = vec![false; ww * (wy1 - wy0)];
            for &l in &cut {
                site[(l / bw - wy0) * ww + (l % bw - wx0)] = true;
            }
            let window = distance_transform(Grid::new(&site, ww, wy1 - wy0).expect("sizes agree"));
            let to_cut = |l: usize| {
                let (x, y) = (l % bw, l / bw);
                if (wx0..wx1).contains(&x) && (wy0..wy1).contains(&y) {
                    window[(y - wy0) * ww + (x - wx0)]
                } else {
                    u64::MAX
                }
            };
            let (cut_dir, _, _) = major_axis(line.central());
            // Each part's streaks near the cut: the tensor summed over its pixels at least
            // 2 px inside its outline (Sobel's support stays off the outline) and within
            // three of its half widths of the cut.
            let streak = |i: usize| {
                let reach = (3.0 * half[i]).powi(2);
                let mut j = [0.0f64; 3];
                for &l in &self.parts[i] {
                    let l = l as usize;
                    if self.d2[l] >= 4 && (to_cut(l) as f64) <= reach {
                        for (s, v) in j.iter_mut().zip(tex.tensor[image(l)]) {
                            *s += f64::from(v);
                        }
                    }
                }
                let (g, l1, l2) = major_axis(j);
                let coherence = if l1 + l2 > 0.0 {
                    (l1 - l2) / (l1 + l2)
                } else {
                    0.0
                };
                ((g + 90.0).rem_euclid(180.0), coherence)
            };
            let axis = |i: usize| {
                let (t, l1, l2) = major_axis(shape[i].central());
                (t, (l1 / l2.max(1e-3)).sqrt())
            };
            let ((sa, ca), (sb, cb)) = (streak(a), streak(b));
            let ((ta, ea), (tb, eb)) = (axis(a), axis(b));
            let (na, nb) = (self.parts[a].len() as f64, self.parts[b].len() as f64);
            let (ra, rb) = (half[a], half[b]);
            // Pixels on both sides were counted: half of them is the cut's length.
            let length = 0.5 * cut.len() as f64;
            let dc: f64 = colour[a]
                .iter()
                .zip(&colour[b])
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f64>()
                .sqrt();
            out.push(Cut {
                a,
                b,
                area_ratio: (na.min(nb) / na.max(nb)) as f32,
                width_ratio: (ra.min(rb) / ra.max(rb).max(1e-9)) as f32,
                cut_ratio: (length / (2.0 * ra.min(rb)).max(1.0)) as f32,
                elong_min: ea.min(eb) as f32,
                elong_max: ea.max(eb) as f32,
                axis_turn: line_angle(ta, tb) as f32,
                streak_turn: line_angle(sa, sb) as f32,
                streak_off_axis: line_angle(sa, ta).max(line_angle(sb, tb)) as f32,
                streak_cross: line_angle(sa, cut_dir).min(line_angle(sb, cut_dir)) as f32,
                coherence: ca.min(cb) as f32,
                colour: dc as f32,
                area_min: (na.min(nb) / total) as f32,
                area_max: (na.max(nb) / total) as f32,
                union_elong: {
                    let u = shape[a].joined(&shape[b]);
                    let (_, l1, l2) = major_axis(u.central());
                    (l1 / l2.max(1e-3)).sqrt() as f32
                },
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raster(w: usize, h: usize, f: impl Fn(f64, f64) -> bool) -> Vec<u32> {
        (0..w * h)
            .filter(|&q| f((q % w) as f64 + 0.5, (q / w) as f64 + 0.5))
            .map(|q| q as u32)
            .collect()
    }

    fn params(n: usize) -> ShapeParams {
        ShapeParams {
            min_region: n / 200,
            depth: 0.4,
            min_part: n / 500,
            min_width_ratio: 0.0,
            judge: None,
        }
    }

    #[test]
    fn two_discs_joined_by_a_thin_neck_are_two_parts() {
        for side in [64usize, 128, 256] {
            let s = side as f64;
            let (r, neck) = (0.18 * s, 0.03 * s);
            let pixels = raster(side, side, |x, y| {
                let d1 = ((x - 0.28 * s).powi(2) + (y - 0.5 * s).powi(2)).sqrt();
                let d2 = ((x - 0.72 * s).powi(2) + (y - 0.5 * s).powi(2)).sqrt();
                d1 < r || d2 < r || ((y - 0.5 * s).abs() < neck && x > 0.28 * s && x < 0.72 * s)
            });
            let parts = split_by_shape(&pixels, side, &params(side * side), None);
            assert_eq!(parts.len(), 2, "{side} px");
            // Each part holds one disc's centre, and the parts cover the region exactly.
            let centre = |cx: f64| ((0.5 * s) as usize * side + (cx * s) as usize) as u32;
            assert!(parts[0].binary_search(&centre(0.28)).is_ok());
            assert!(parts[1].binary_search(&centre(0.72)).is_ok());
            let mut all: Vec<u32> = parts.concat();
            all.sort_unstable();
            assert_eq!(all, pixels);
            // The cut is on the neck: the parts are about equal.
            let (a, b) = (parts[0].len() as f64, parts[1].len() as f64);
            assert!((a - b).abs() < 0.1 * (a + b), "{a} vs {b}");
        }
    }

    #[test]
    fn a_thin_tail_off_a_wide_head_is_kept_whole_by_the_width_ratio() {
        let side = 128usize;
        let s = side as f64;
        // A disc of radius 0.2·side with a bar of half width 0.05·side: widths 1 : 4.
        let pixels = raster(side, side, |x, y| {
            ((x - 0.3 * s).powi(2) + (y - 0.5 * s).powi(2)).sqrt() < 0.2 * s
                || ((y - 0.5 * s).abs() < 0.05 * s && x > 0.3 * s && x < 0.95 * s)
                || ((x - 0.85 * s).powi(2) + (y - 0.5 * s).powi(2)).sqrt() < 0.1 * s
        });
        let mut p = params(side * side);
        assert_eq!(split_by_shape(&pixels, side, &p, None).len(), 2);
        p.min_width_ratio = 0.6;
        assert_eq!(split_by_shape(&pixels, side, &p, None).len(), 1);
    }

    #[test]
    fn one_curved_elongated_stroke_is_not_split() {
        for side in [64usize, 128, 256] {
            let s = side as f64;
            // A ring arc of half width 0.05·side with a wiggling centre radius, over 270°.
            let pixels = raster(side, side, |x, y| {
                let (dx, dy) = (x - 0.5 * s, y - 0.5 * s);
                let t = dy.atan2(dx);
                let rad = (dx * dx + dy * dy).sqrt();
                let centre = 0.32 * s * (1.0 + 0.06 * (5.0 * t).sin());
                t < 0.75 * std::f64::consts::PI && (rad - centre).abs() < 0.05 * s
            });
            assert!(pixels.len() > side * side / 50);
            let parts = split_by_shape(&pixels, side, &params(side * side), None);
            assert_eq!(
                parts.len(),
                1,
                "{side} px: {:?}",
                parts.iter().map(Vec::len).collect::<Vec<_>>()
            );
            assert_eq!(parts[0], pixels);
        }
    }

    #[test]
    fn a_crossing_of_two_bars_is_not_shattered_into_its_arms() {
        // Two bars of equal half width crossing: the centre's half width is larger, but by
        // less than the depth; the split must leave one region (the crossing split handles it).
        let side = 128usize;
        let s = side as f64;
        let pixels = raster(side, side, |x, y| {
            ((y - 0.5 * s).abs() < 0.05 * s && (x - 0.5 * s).abs() < 0.4 * s)
                || ((x - 0.5 * s).abs() < 0.05 * s && (y - 0.5 * s).abs() < 0.4 * s)
        });
        assert_eq!(
            split_by_shape(&pixels, side, &params(side * side), None).len(),
            1
        );
    }

    #[test]
    fn small_regions_and_tiny_parts_stay_whole() {
        let side = 64usize;
        let s = side as f64;
        let pixels = raster(side, side, |x, y| {
            let d1 = ((x - 0.3 * s).powi(2) + (y - 0.5 * s).powi(2)).sqrt();
            let d2 = ((x - 0.7 * s).powi(2) + (y - 0.5 * s).powi(2)).sqrt();
            d1 < 0.15 * s
                || d2 < 0.15 * s
                || ((y - 0.5 * s).abs() < 1.0 && x > 0.3 * s && x < 0.7 * s)
        });
        let mut p = params(side * side);
        p.min_region = pixels.len();
        assert_eq!(split_by_shape(&pixels, side, &p, None).len(), 1);
        p.min_region = 0;
        assert_eq!(split_by_shape(&pixels, side, &p, None).len(), 2);
        p.min_part = pixels.len() / 2 + 1;
        assert_eq!(split_by_shape(&pixels, side, &p, None).len(), 1);
    }

    /// A grey painting of `side` px: paper (0.9) outside `inside`, paint (0.2, linear) with
    /// faint bristle streaks inside: the grey varies along `across(x, y)` (pixels), so the
    /// streaks run along its level lines, with a slope far under [`TEXTURE_EDGE`].
    fn streaked(
        side: usize,
        inside: &impl Fn(f64, f64) -> bool,
        across: impl Fn(f64, f64) -> f64,
    ) -> Image {
        let data = (0..side * side)
            .map(|q| {
                let (x, y) = ((q % side) as f64 + 0.5, (q / side) as f64 + 0.5);
                if inside(x, y) {
                    (0.2 + 0.002 * (std::f64::consts::TAU * across(x, y) / 5.0).sin()) as f32
                } else {
                    0.9
                }
            })
            .collect();
        Image::from_vec(side, side, 1, data).unwrap()
    }

    fn judged(n: usize) -> ShapeParams {
        ShapeParams {
            min_region: n / 250,
            depth: 0.2,
            min_part: n / 1000,
            min_width_ratio: 0.0,
            judge: Some(0.0),
        }
    }

    #[test]
    fn two_overlapping_dabs_with_crossing_streaks_are_split() {
        for side in [128usize, 256] {
            let s = side as f64;
            // A horizontal dab and a vertical one overlapping at its end; each dab's
            // streaks run along its own length.
            let a = move |x: f64, y: f64| {
                ((x - 0.33 * s) / (0.2 * s)).powi(2) + ((y - 0.5 * s) / (0.09 * s)).powi(2) < 1.0
            };
            let b = move |x: f64, y: f64| {
                ((x - 0.62 * s) / (0.09 * s)).powi(2) + ((y - 0.5 * s) / (0.2 * s)).powi(2) < 1.0
            };
            let inside = move |x: f64, y: f64| a(x, y) || b(x, y);
            let painting = streaked(side, &inside, move |x, y| if b(x, y) { x } else { y });
            let pixels = raster(side, side, inside);
            let tex = Texture::new(&painting).unwrap();
            let p = judged(side * side);
            let parts = split_by_shape(&pixels, side, &p, Some(&tex));
            assert_eq!(parts.len(), 2, "{side} px");
            // The vertical dab's centre and the horizontal dab's centre are in different parts.
            let at = |x: f64, y: f64| ((y * s) as usize * side + (x * s) as usize) as u32;
            let holds = |q: u32| parts.iter().position(|v| v.binary_search(&q).is_ok());
            assert_ne!(holds(at(0.25, 0.5)), holds(at(0.62, 0.35)));
        }
    }

    #[test]
    fn an_l_shaped_stroke_whose_streaks_turn_with_it_is_not_split() {
        for side in [128usize, 256] {
            let s = side as f64;
            // A pressed head, a horizontal arm, a pause bulge at the turn, a vertical arm
            // down from it.
            let (cx, cy, r) = (0.62 * s, 0.35 * s, 0.055 * s);
            let inside = move |x: f64, y: f64| {
                (x - 0.18 * s).hypot(y - cy) < 1.5 * r
                    || ((y - cy).abs() < r && x > 0.18 * s && x < cx)
                    || ((x - cx).abs() < r && y > cy && y < 0.9 * s)
                    || (x - cx).hypot(y - cy) < 1.6 * r
            };
            // The streaks follow the stroke: along the arms, and round the turn on circles
            // about a pivot inside the bend.
            let (px, py) = (cx - 2.0 * r, cy + 2.0 * r);
            let across = move |x: f64, y: f64| {
                if x < px {
                    py - y
                } else if y > py {
                    x - px
                } else {
                    (x - px).hypot(y - py)
                }
            };
            let painting = streaked(side, &inside, across);
            let pixels = raster(side, side, inside);
            let tex = Texture::new(&painting).unwrap();
            let mut p = judged(side * side);
            p.judge = None;
            // The shape alone cuts the bulge off the arms...
            let cut = split_by_shape(&pixels, side, &p, Some(&tex));
            assert!(cut.len() >= 2, "{side} px: {}", cut.len());
            // ...the streaks running on through the cuts keep it one stroke.
            p.judge = Some(0.0);
            let parts = split_by_shape(&pixels, side, &p, Some(&tex));
            assert_eq!(parts.len(), 1, "{side} px");
            assert_eq!(parts[0], pixels);
            // With the streaks of the horizontal arm running across it instead, the texture
            // no longer ties the parts: the cut is kept.
            let across = streaked(side, &inside, |x, y| if x < px { x } else { y });
            let tex = Texture::new(&across).unwrap();
            assert!(split_by_shape(&pixels, side, &p, Some(&tex)).len() >= 2);
        }
    }

    #[test]
    fn two_halves_of_one_straight_stroke_are_merged() {
        for side in [128usize, 256] {
            let s = side as f64;
            // A horizontal bar with streaks along it, cut through the middle.
            let inside = move |x: f64, y: f64| {
                (y - 0.5 * s).abs() < 0.05 * s && (x - 0.5 * s).abs() < 0.3 * s
            };
            let painting = streaked(side, &inside, |_, y| y);
            let tex = Texture::new(&painting).unwrap();
            let left = raster(side, side, move |x, y| inside(x, y) && x < 0.5 * s);
            let right = raster(side, side, move |x, y| inside(x, y) && x >= 0.5 * s);
            let parts = [left, right];
            let pairs = fragment_pairs(&parts, side, &tex);
            assert_eq!(pairs.len(), 1, "{side} px");
            assert!(
                merge_score(&pairs[0]) > 0.0,
                "{side} px: {:?} {}",
                pairs[0],
                merge_score(&pairs[0])
            );
            assert_eq!(merge_fragments(&parts, side, &tex, 0.0), vec![0, 0]);
            // A threshold above the score keeps them apart.
            let t = merge_score(&pairs[0]);
            assert_eq!(merge_fragments(&parts, side, &tex, t), vec![0, 1]);
        }
    }

    #[test]
    fn two_crossing_strokes_with_their_own_streaks_are_not_merged() {
        for side in [128usize, 256] {
            let s = side as f64;
            // A horizontal bar over a vertical one: the vertical stroke shows above and below
            // the horizontal one; each runs its streaks along its own length.
            let h = move |x: f64, y: f64| {
                (y - 0.5 * s).abs() < 0.05 * s && (x - 0.5 * s).abs() < 0.3 * s
            };
            let v = move |x: f64, y: f64| {
                (x - 0.5 * s).abs() < 0.05 * s && (y - 0.5 * s).abs() < 0.3 * s
            };
            let inside = move |x: f64, y: f64| h(x, y) || v(x, y);
            let painting = streaked(side, &inside, move |x, y| if h(x, y) { y } else { x });
            let tex = Texture::new(&painting).unwrap();
            let parts = [
                raster(side, side, h),
                raster(side, side, move |x, y| v(x, y) && !h(x, y)),
            ];
            let pairs = fragment_pairs(&parts, side, &tex);
            assert_eq!(pairs.len(), 1, "{side} px");
            assert!(
                merge_score(&pairs[0]) <= 0.0,
                "{side} px: {:?} {}",
                pairs[0],
                merge_score(&pairs[0])
            );
            assert_eq!(merge_fragments(&parts, side, &tex, 0.0), vec![0, 1]);
        }
    }

    #[test]
    fn without_a_judge_or_texture_the_cuts_are_the_watersheds() {
        let side = 128usize;
        let s = side as f64;
        let pixels = raster(side, side, |x, y| {
            let d1 = ((x - 0.28 * s).powi(2) + (y - 0.5 * s).powi(2)).sqrt();
            let d2 = ((x - 0.72 * s).powi(2) + (y - 0.5 * s).powi(2)).sqrt();
            d1 < 0.18 * s || d2 < 0.18 * s || ((y - 0.5 * s).abs() < 0.03 * s && x > 0.28 * s)
        });
        let mut p = params(side * side);
        let plain = split_by_shape(&pixels, side, &p, None);
        p.judge = Some(0.0);
        // A judge without a texture judges nothing.
        assert_eq!(split_by_shape(&pixels, side, &p, None), plain);
        let (parts, cuts) = cut_candidates(
            &pixels,
            side,
            &p,
            &Texture::new(&Image::filled(side, side, 3, 0.5)).unwrap(),
        )
        .unwrap();
        assert_eq!((parts.len(), cuts.len()), (2, 1));
        assert_eq!((cuts[0].a, cuts[0].b), (0, 1));
        // The neck is narrow against the discs.
        assert!(cuts[0].cut_ratio < 0.3, "{:?}", cuts[0]);
    }
}
