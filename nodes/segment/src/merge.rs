//! Region merging after trapped ball, and the background (DStroke beyond the thesis).
//!
//! Trapped-ball segmentation (§5.3) cuts wherever the edge map has an edge. On real brush
//! work the edge net also fires on the texture inside a stroke (bristle streaks, dry-brush
//! gaps, opacity changing along the stroke), so a stroke comes out in pieces, and the paper
//! or canvas comes out as a "stroke" of its own. This module puts the pieces back together
//! on the region adjacency graph (RAG) and finds the background:
//!
//! 1. **Statistics**, in one pass over the pixels, all of them sums so that the statistics
//!    of a union are the sums of its parts: per region its area, the mean and variance of
//!    its CIELAB colour, the flow of its texture (the structure tensor `Σ ĝ² t tᵀ` of the
//!    painting's edge tangent flow `t⁰`, Eq. 4.4's initial field), its shape moments and how
//!    much of the image frame it touches; per pair of 4-adjacent regions the length of their
//!    shared boundary, the edge net's probability along it, and the mean colour of a band of
//!    `band` pixels on either side of it.
//! 2. **Affinity**: a logistic model `P(same stroke) = σ(b + w · f)` of the pair's features
//!    `f` ([`PAIR_FEATURES`]), fitted on synthetic paintings with known strokes
//!    ([`fit_logistic`]).
//! 3. **Merging**: the pair of highest affinity is merged while it is at least `threshold`,
//!    the features of the merged region's pairs recomputed from the summed statistics
//!    (greedy hierarchical merging, as in region-merging segmentation since Beaulieu and
//!    Goldberg 1989). Regions smaller than `min_share` of the image are then merged into
//!    their most affine neighbour whatever the affinity.
//! 4. **Background**: a second logistic model `P(background) = σ(b + w · g)` of each final
//!    region's features `g` ([`REGION_FEATURES`]: lightness, chroma, texture, edge
//!    probability inside, how much of the frame it holds, its colour against the frame's
//!    median colour); regions above `background_threshold` get label 0 (no stroke).
//! 5. **Paper gaps**: where the paper shows through a stroke (dry brush, faint bristle
//!    streaks), the pixels less than halfway from the paper's colour to the stroke's leave
//!    the stroke ([`paper_gaps`]), as a stroke's region is where its opacity exceeds one half.
//!
//! Every step is deterministic (fixed visiting order, ties broken by region ids).

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

use relievo_types::Image;

use crate::trapped_ball::SegmentError;

/// Names of the pair features `f` of the merge affinity, in order.
pub const PAIR_FEATURES: [&str; 13] = [
    "edge_mean",
    "edge_strong",
    "band_dl",
    "band_dab",
    "mean_de",
    "texture_diff",
    "texture_max",
    "flow_agree",
    "flow_coherence",
    "enclosure",
    "small_size",
    "size_ratio",
    "continuation",
];

/// Names of the region features `g` of the background model, in order.
pub const REGION_FEATURES: [&str; 9] = [
    "lightness",
    "chroma",
    "texture",
    "edge_inside",
    "frame_share",
    "area_share",
    "frame_de",
    "light_rank",
    "lightness_sq",
];

/// A logistic model `σ(bias + weights · features)`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Logistic {
    /// The intercept.
    pub bias: f32,
    /// One weight per feature, in the order of the feature names.
    pub weights: Vec<f32>,
}

impl Logistic {
    /// `σ(bias + weights · f)`.
    #[must_use]
    pub fn prob(&self, f: &[f32]) -> f32 {
        let z = self.bias + self.weights.iter().zip(f).map(|(w, x)| w * x).sum::<f32>();
        1.0 / (1.0 + (-z).exp())
    }

    fn check(&self, what: &str, n: usize) -> Result<(), SegmentError> {
        if self.weights.len() != n {
            return Err(SegmentError::Params(format!(
                "{what} needs {n} weights, got {}",
                self.weights.len()
            )));
        }
        if !self.bias.is_finite() || self.weights.iter().any(|w| !w.is_finite()) {
            return Err(SegmentError::Params(format!(
                "{what} has a non-finite weight"
            )));
        }
        Ok(())
    }
}

/// Parameters of `segment.merge` and of `merge_regions`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct MergeParams {
    /// Merge regions at all. `false` passes the regions through as they are, and with
    /// `background: false` too the graph is the thesis's segmentation (§5.3) unchanged.
    pub merge: bool,
    /// Adjacent regions are merged, most affine pair first, while their affinity (the
    /// probability that they are parts of one stroke) is at least this (above 1: no merging).
    pub threshold: f32,
    /// Width in pixels of the colour bands compared on either side of a boundary (on a
    /// painting whose longer side is `reference`, when that is above 0).
    pub band: u32,
    /// Regions smaller than this share of the image (0.0003 = 0.03 %) are merged into their
    /// most affine neighbour at the end, so that specks do not become strokes (0: none).
    pub min_share: f32,
    /// The affinity model: `bias` and one weight per pair feature (`edge_mean`,
    /// `edge_strong`, `band_dl`, `band_dab`, `mean_de`, `texture_diff`, `texture_max`,
    /// `flow_agree`, `flow_coherence`, `enclosure`, `small_size`, `size_ratio`,
    /// `continuation`: `PAIR_FEATURES`; see the crate docs). The default was fitted on
    /// synthetic paintings (`nodes/segment/README.md`).
    pub affinity: Logistic,
    /// Remove the background (paper, canvas): regions the background model rates above
    /// `background_threshold` get no stroke.
    pub background: bool,
    /// The background model: `bias` and one weight per region feature (`lightness`,
    /// `chroma`, `texture`, `edge_inside`, `frame_share`, `area_share`, `frame_de`,
    /// `light_rank`, `lightness_sq`: `REGION_FEATURES`).
    pub background_model: Logistic,
    /// A region whose background probability is above this is background (label 0).
    pub background_threshold: f32,
    /// Take out of each stroke the pixels where the paper shows through it (dry-brush gaps,
    /// faint bristle streaks): with the paper's colour `B` estimated from the background
    /// around and the stroke's colour `K`, pixels less than halfway from `B` to `K` (opacity
    /// under 0.5 in `C = α K + (1 − α) B`) are no longer the stroke's (`paper_gaps`).
    /// Needs `background`.
    pub gaps: bool,
    /// Never merge across a clean colour step (beyond the thesis and the fitted affinity;
    /// 0 = off): adjacent regions whose boundary's colour contrast (`Rag::contrast`: the
    /// CIELAB distance of the bands either side over their pooled spread + 1) is above this
    /// stay apart whatever the affinity says. Strokes of near paints (a narrow palette ramp)
    /// meet at steps of a few ΔE that the affinity, fitted on distinct colours, reads as
    /// "same stroke". Specks under `min_share` still join their most affine neighbour.
    #[schemars(range(min = 0))]
    pub contrast: f32,
    /// Never merge across the painting's colour steps (beyond the thesis; 0 = off): with
    /// the thin colour steps of this size found as `segment.trapped_ball`'s `color_step`
    /// finds them (sRGB, [0, 1]), adjacent regions whose shared boundary runs along such
    /// steps for at least `step_share` of its length stay apart whatever the affinity says.
    /// The affinity was fitted on the edge net's boundaries and reads a boundary the net
    /// does not mark between near paints as "same stroke". Specks still join a neighbour.
    #[schemars(range(min = 0, max = 1))]
    pub color_step: f32,
    /// See `color_step`.
    #[schemars(range(min = 0, max = 1))]
    pub step_share: f32,
    /// Split regions by their paints before merging (beyond the thesis; 0 = off): a region
    /// whose colours (CIELAB, smoothed over a box of one pixel per 256 px of the painting)
    /// fall into two groups whose means are at least this ΔE apart, and apart by at least
    /// four times their spread (two flat paints, not a gradient or brush texture), is cut
    /// in two along them, the parts again (three levels at most), pieces under `min_share`
    /// joining a neighbour. The cuts count as colour steps for `step_share`: they are not
    /// merged back by affinity. Neighbouring strokes of near paints the edge net does not
    /// separate come apart this way (`split_by_paint`).
    #[schemars(range(min = 0))]
    pub split: f32,
    /// Groups further apart than this ΔE are not split (see `split`): a strong colour step
    /// the edge net does not mark is rarely a boundary between strokes (ink over ink where
    /// calligraphy strokes cross).
    #[schemars(range(min = 0))]
    pub split_max: f32,
    /// Reference side in pixels of `band` (beyond the thesis; 0 = off: `band` in pixels of
    /// any painting): the band is `band · longer side / reference` pixels wide (rounded, at
    /// least 1), the same share of a stroke at 512 px as at 256 px.
    pub reference: u32,
    /// Colour differences relative to the painting's own palette (beyond the thesis; 0 =
    /// off): the affinity's colour features are read as if the painting's median boundary
    /// step ([`Rag::boundary_spread`]) were this ΔE, when it is smaller (gain `spread /
    /// median`, at most `MAX_COLOUR_GAIN`). The affinity was fitted on paintings whose
    /// strokes differ by tens of ΔE; in a narrow palette every step between strokes is a few
    /// ΔE and reads as "same stroke". `graphs/dstroke.ron` sets 24: on the stroke benchmark
    /// the similar-palette paintings' median step is 2–4 ΔE (gain 6–8), the distinct-palette
    /// ones' 4–45, the calligraphy's 43–62 (gain 1: unchanged); see `nodes/segment/README.md`.
    #[schemars(range(min = 0))]
    pub spread: f32,
}

/// The largest gain of `MergeParams::spread` on the colour features.
pub const MAX_COLOUR_GAIN: f64 = 8.0;

impl Default for MergeParams {
    fn default() -> Self {
        MergeParams {
            merge: true,
            threshold: 0.2,
            band: 3,
            min_share: 0.0003,
            affinity: default_affinity(),
            background: true,
            background_model: default_background(),
            background_threshold: 0.5,
            gaps: true,
            contrast: 0.0,
            color_step: 0.01,
            step_share: 0.5,
            split: 0.0,
            split_max: 10.0,
            reference: 0,
            spread: 0.0,
        }
    }
}

/// The hand-set merge affinity over [`PAIR_FEATURES`] that `relievo train-merge` starts
/// from (its first round of samples follows this model's merge order): merge across weak
/// edges between regions of near colour.
#[must_use]
pub fn initial_affinity() -> Logistic {
    Logistic {
        bias: 3.0,
        weights: vec![
            -12.0, 0.0, 0.0, 0.0, -8.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ],
    }
}

/// The shipped merge affinity over [`PAIR_FEATURES`]: fitted by `relievo train-merge` on
/// training paintings that are not the stroke benchmark's (`bench/dstroke_train_data.sh`:
/// calligraphy of other characters, painted scenes and Algorithm 2 samples of other seeds;
/// recipe and figures in `nodes/segment/README.md`).
#[must_use]
pub fn default_affinity() -> Logistic {
    Logistic {
        bias: -5.0054,
        weights: vec![
            -2.4951, 0.4992, -0.3030, -0.7646, -0.7124, 0.1527, -0.7898, 0.4327, 0.6606, 2.0293,
            -9.7622, -7.1250, 1.7072,
        ],
    }
}

/// The shipped background model over [`REGION_FEATURES`], fitted with [`default_affinity`]
/// by `relievo train-merge` (see there).
#[must_use]
pub fn default_background() -> Logistic {
    Logistic {
        bias: 18.1669,
        weights: vec![
            -47.1754, -18.7893, 3.1010, -0.6833, 4.4463, -0.3814, 0.5756, 5.4304, 33.6268,
        ],
    }
}

/// The hand-set background model `relievo train-merge`'s first round started from (kept
/// for reference and tests: light, unsaturated regions holding much of the frame).
#[must_use]
pub fn initial_background() -> Logistic {
    Logistic {
        bias: -8.0,
        weights: vec![4.0, -10.0, 0.0, -5.0, 8.0, 0.0, -2.0, 0.0, 0.0],
    }
}

/// CIELAB (D65) of a linear-light sRGB colour.
#[must_use]
pub fn lab(rgb: [f32; 3]) -> [f32; 3] {
    let [r, g, b] = rgb.map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) });
    let x = (0.412_456_4 * r + 0.357_576_1 * g + 0.180_437_5 * b) / 0.950_47;
    let y = 0.212_672_9 * r + 0.715_152_2 * g + 0.072_175 * b;
    let z = (0.019_333_9 * r + 0.119_192 * g + 0.950_304_1 * b) / 1.088_83;
    let f = |t: f32| {
        const D: f32 = 6.0 / 29.0;
        if t > D * D * D {
            t.cbrt()
        } else {
            t / (3.0 * D * D) + 4.0 / 29.0
        }
    };
    let (fx, fy, fz) = (f(x), f(y), f(z));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// Summed statistics of a region.
#[derive(Clone, Copy, Debug, Default)]
struct Reg {
    n: f64,
    lab: [f64; 3],
    lab2: [f64; 3],
    /// Structure tensor sums `Σ ĝ² t tᵀ`: xx, xy, yy.
    tensor: [f64; 3],
    /// Shape moments: Σx, Σy, Σx², Σxy, Σy².
    moments: [f64; 5],
    /// Pixels on the image frame.
    frame: f64,
    /// 4-adjacent pixel pairs across its boundary (to other regions and the frame).
    perimeter: f64,
    /// Σ edge probability over its pixels.
    edge: f64,
}

impl Reg {
    fn add(&mut self, o: &Reg) {
        self.n += o.n;
        for k in 0..3 {
            self.lab[k] += o.lab[k];
            self.lab2[k] += o.lab2[k];
            self.tensor[k] += o.tensor[k];
        }
        for k in 0..5 {
            self.moments[k] += o.moments[k];
        }
        self.frame += o.frame;
        self.perimeter += o.perimeter;
        self.edge += o.edge;
    }
    fn mean(&self) -> [f64; 3] {
        let n = self.n.max(1.0);
        self.lab.map(|v| v / n)
    }
    /// RMS standard deviation of the three Lab channels.
    fn texture(&self) -> f64 {
        let n = self.n.max(1.0);
        let m = self.mean();
        let var: f64 = (0..3)
            .map(|k| (self.lab2[k] / n - m[k] * m[k]).max(0.0))
            .sum::<f64>()
            / 3.0;
        var.sqrt()
    }
    /// Orientation (doubled angle as a unit vector) and coherence of the texture flow.
    fn flow(&self) -> ([f64; 2], f64) {
        let [xx, xy, yy] = self.tensor;
        let tr = xx + yy;
        if tr <= 1e-12 {
            return ([0.0, 0.0], 0.0);
        }
        let (c, s) = (xx - yy, 2.0 * xy);
        let r = c.hypot(s);
        if r <= 1e-12 {
            return ([0.0, 0.0], 0.0);
        }
        ([c / r, s / r], r / tr)
    }
    fn centroid(&self) -> [f64; 2] {
        let n = self.n.max(1.0);
        [self.moments[0] / n, self.moments[1] / n]
    }
    /// Principal axis of the shape (doubled angle, unit) and elongation `1 − λ₂/λ₁`.
    fn shape(&self) -> ([f64; 2], f64) {
        let n = self.n.max(1.0);
        let [cx, cy] = self.centroid();
        let sxx = self.moments[2] / n - cx * cx + 1.0 / 12.0;
        let sxy = self.moments[3] / n - cx * cy;
        let syy = self.moments[4] / n - cy * cy + 1.0 / 12.0;
        let (c, s) = (sxx - syy, 2.0 * sxy);
        let r = c.hypot(s);
        let tr = sxx + syy;
        let (l1, l2) = ((tr + r) / 2.0, (tr - r) / 2.0);
        if r <= 1e-12 || l1 <= 0.0 {
            return ([1.0, 0.0], 0.0);
        }
        ([c / r, s / r], (1.0 - l2.max(0.0) / l1).clamp(0.0, 1.0))
    }
}

/// Summed statistics of the boundary between two regions `lo < hi`.
#[derive(Clone, Copy, Debug, Default)]
struct Link {
    /// Adjacent pixel pairs across it.
    len: f64,
    /// Σ of the larger edge probability of each pair.
    edge: f64,
    /// Pairs whose larger edge probability is above 0.5.
    strong: f64,
    /// Band colour sums (L, a, b, count) on the `lo` side and on the `hi` side.
    band: [[f64; 4]; 2],
    /// Band sums of squares (L², a², b²), sides as in `band`.
    band2: [[f64; 3]; 2],
    /// Pairs across it where the painting has a thin colour step ([`Rag::count_steps`]).
    steps: f64,
}

impl Link {
    fn add(&mut self, o: &Link, flip: bool) {
        self.len += o.len;
        self.edge += o.edge;
        self.strong += o.strong;
        self.steps += o.steps;
        for s in 0..2 {
            let from = if flip { 1 - s } else { s };
            for k in 0..4 {
                self.band[s][k] += o.band[from][k];
            }
            for k in 0..3 {
                self.band2[s][k] += o.band2[from][k];
            }
        }
    }
}

fn key(a: u32, b: u32) -> (u32, u32) {
    if a < b { (a, b) } else { (b, a) }
}

fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The region adjacency graph of a label map with the statistics of the [module
/// documentation](self); regions can be merged and their features read.
#[derive(Clone, Debug)]
pub struct Rag {
    w: usize,
    h: usize,
    regs: Vec<Reg>,
    links: HashMap<(u32, u32), Link>,
    nbrs: Vec<Vec<u32>>,
    /// Union-find parent of every original label.
    parent: Vec<u32>,
    /// Whether a label is still a region (a root with pixels).
    alive: Vec<bool>,
    frame_total: f64,
    frame_lab: [f64; 3],
    light_p95: f64,
    /// Boundaries along colour steps for at least this share are not merged by affinity
    /// (above 1: no gate; set with the counts by [`Rag::count_steps`]'s caller).
    pub step_gate: f64,
    /// The colour features of a pair (`band_dl`, `band_dab`, `mean_de`) are multiplied by
    /// this (1: as fitted; set by [`prepare_rag`] from `spread` and
    /// [`Rag::boundary_spread`]).
    pub colour_gain: f64,
}

impl Rag {
    /// Builds the graph of `labels` (row-major, `1..=n`; 0 = no region, left out) over the
    /// linear-RGB `painting` and the 1-channel edge probabilities `edges` (a colour edge
    /// image is reduced to its luminance).
    ///
    /// # Errors
    /// [`SegmentError::Shape`] when the sizes differ.
    pub fn new(
        painting: &Image,
        edges: &Image,
        labels: &[u32],
        band: u32,
    ) -> Result<Self, SegmentError> {
        let (w, h) = (painting.width(), painting.height());
        if labels.len() != w * h || (edges.width(), edges.height()) != (w, h) {
            return Err(SegmentError::Shape(format!(
                "painting {w}x{h}, edges {}x{}, labels {} pixels",
                edges.width(),
                edges.height(),
                labels.len()
            )));
        }
        let n = w * h;
        let c = painting.channels();
        let px = painting.as_slice();
        let labs: Vec<[f32; 3]> = (0..n)
            .map(|i| {
                let p = &px[i * c..];
                if c >= 3 {
                    lab([p[0], p[1], p[2]])
                } else {
                    lab([p[0]; 3])
                }
            })
            .collect();
        let prob = edge_values(edges);
        let flow = relievo_nodes_image::gradient::initial_tangents(painting, true)
            .map_err(|e| SegmentError::Shape(e.to_string()))?;
        let (tang, mag) = (flow.tangents(), flow.magnitudes());

        let max = labels.iter().copied().max().unwrap_or(0) as usize;
        let mut regs = vec![Reg::default(); max + 1];
        let mut frame_total = 0.0f64;
        let mut frame_labs: [Vec<f32>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        let mut lights: Vec<f32> = Vec::with_capacity(n);
        for (i, &l) in labels.iter().enumerate() {
            let (x, y) = (i % w, i / w);
            let on_frame = x == 0 || y == 0 || x + 1 == w || y + 1 == h;
            let q = labs[i];
            lights.push(q[0]);
            if on_frame {
                frame_total += 1.0;
                for k in 0..3 {
                    frame_labs[k].push(q[k]);
                }
            }
            if l == 0 {
                continue;
            }
            let r = &mut regs[l as usize];
            r.n += 1.0;
            for (k, &v) in q.iter().enumerate() {
                r.lab[k] += f64::from(v);
                r.lab2[k] += f64::from(v) * f64::from(v);
            }
            let [tx, ty] = tang[i].map(f64::from);
            let m2 = f64::from(mag[i]).powi(2);
            r.tensor[0] += m2 * tx * tx;
            r.tensor[1] += m2 * tx * ty;
            r.tensor[2] += m2 * ty * ty;
            let (fx, fy) = (x as f64, y as f64);
            r.moments[0] += fx;
            r.moments[1] += fy;
            r.moments[2] += fx * fx;
            r.moments[3] += fx * fy;
            r.moments[4] += fy * fy;
            r.edge += f64::from(prob[i]);
            if on_frame {
                r.frame += 1.0;
                // Frame edges count as perimeter (corners twice).
                r.perimeter += f64::from(u8::from(x == 0) + u8::from(x + 1 == w))
                    + f64::from(u8::from(y == 0) + u8::from(y + 1 == h));
            }
        }
        let median = |v: &mut Vec<f32>| -> f64 {
            if v.is_empty() {
                return 0.0;
            }
            v.sort_by(f32::total_cmp);
            f64::from(v[v.len() / 2])
        };
        let frame_lab = [
            median(&mut frame_labs[0]),
            median(&mut frame_labs[1]),
            median(&mut frame_labs[2]),
        ];
        lights.sort_by(f32::total_cmp);
        let light_p95 = lights
            .get((lights.len() * 95) / 100)
            .map_or(100.0, |&v| f64::from(v));

        // Boundaries: each 4-adjacent pair of differing labels, with bands walked inwards
        // from both pixels along the pair's direction.
        let mut links: HashMap<(u32, u32), Link> = HashMap::new();
        let band = band as isize;
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                let a = labels[i];
                for (dx, dy) in [(1isize, 0isize), (0, 1)] {
                    let (x2, y2) = (x as isize + dx, y as isize + dy);
                    if x2 as usize >= w || y2 as usize >= h {
                        continue;
                    }
                    let j = y2 as usize * w + x2 as usize;
                    let b = labels[j];
                    if a == b {
                        continue;
                    }
                    if a != 0 {
                        regs[a as usize].perimeter += 1.0;
                    }
                    if b != 0 {
                        regs[b as usize].perimeter += 1.0;
                    }
                    if a == 0 || b == 0 {
                        continue;
                    }
                    let e = prob[i].max(prob[j]);
                    let link = links.entry(key(a, b)).or_default();
                    link.len += 1.0;
                    link.edge += f64::from(e);
                    link.strong += f64::from(u8::from(e > 0.5));
                    // Side of `a` walks back from i, side of `b` forward from j.
                    for (side_label, sx, sy, sdir) in
                        [(a, x as isize, y as isize, -1isize), (b, x2, y2, 1)]
                    {
                        let slot = usize::from(side_label != key(a, b).0);
                        for s in 1..=band {
                            let (qx, qy) = (sx + sdir * s * dx, sy + sdir * s * dy);
                            if qx < 0 || qy < 0 || qx as usize >= w || qy as usize >= h {
                                break;
                            }
                            let q = qy as usize * w + qx as usize;
                            if labels[q] != side_label {
                                break;
                            }
                            let c = labs[q];
                            for (acc, &v) in link.band[slot].iter_mut().zip(c.iter()) {
                                *acc += f64::from(v);
                            }
                            for (acc, &v) in link.band2[slot].iter_mut().zip(c.iter()) {
                                *acc += f64::from(v) * f64::from(v);
                            }
                            link.band[slot][3] += 1.0;
                        }
                    }
                }
            }
        }
        let mut nbrs = vec![Vec::new(); max + 1];
        let mut keys: Vec<(u32, u32)> = links.keys().copied().collect();
        keys.sort_unstable();
        for (a, b) in keys {
            nbrs[a as usize].push(b);
            nbrs[b as usize].push(a);
        }
        let alive = regs.iter().map(|r| r.n > 0.0).collect();
        Ok(Rag {
            w,
            h,
            regs,
            links,
            nbrs,
            parent: (0..=max as u32).collect(),
            alive,
            frame_total: frame_total.max(1.0),
            frame_lab,
            light_p95,
            step_gate: f64::INFINITY,
            colour_gain: 1.0,
        })
    }

    /// The painting's own colour spread across its boundaries: the median, over the
    /// boundaries between the graph's regions weighted by their length, of the CIELAB
    /// distance between the mean colours of the bands on either side (0 without
    /// boundaries). A painting in distinct paints (or ink on paper) has boundaries of tens of
    /// ΔE; one in a narrow palette ramp has boundaries of a few ΔE everywhere, its brush
    /// texture steps included.
    #[must_use]
    pub fn boundary_spread(&self) -> f64 {
        let mut de: Vec<(f64, f64)> = self
            .links
            .values()
            .filter(|l| l.band[0][3] > 0.0 && l.band[1][3] > 0.0)
            .map(|l| {
                let m = |s: usize| [0, 1, 2].map(|k| l.band[s][k] / l.band[s][3]);
                (dist3(m(0), m(1)), l.len)
            })
            .collect();
        if de.is_empty() {
            return 0.0;
        }
        de.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let half = de.iter().map(|d| d.1).sum::<f64>() / 2.0;
        let mut acc = 0.0;
        for (d, len) in &de {
            acc += len;
            if acc >= half {
                return *d;
            }
        }
        de[de.len() - 1].0
    }

    /// The region (root label) an original label now belongs to.
    #[must_use]
    pub fn find(&self, mut l: u32) -> u32 {
        while self.parent[l as usize] != l {
            l = self.parent[l as usize];
        }
        l
    }

    /// The live regions, in label order.
    #[must_use]
    pub fn regions(&self) -> Vec<u32> {
        (1..self.regs.len() as u32)
            .filter(|&l| self.alive[l as usize])
            .collect()
    }

    /// Area of region `r` in pixels.
    #[must_use]
    pub fn area(&self, r: u32) -> f64 {
        self.regs[r as usize].n
    }

    /// The neighbours of region `r`, ascending.
    #[must_use]
    pub fn neighbours(&self, r: u32) -> &[u32] {
        &self.nbrs[r as usize]
    }

    /// The pair features [`PAIR_FEATURES`] of adjacent regions `a` and `b`.
    ///
    /// # Panics
    /// When `a` and `b` are not adjacent live regions.
    #[must_use]
    pub fn pair_features(&self, a: u32, b: u32) -> Vec<f32> {
        let k = key(a, b);
        let link = &self.links[&k];
        let (ra, rb) = (&self.regs[a as usize], &self.regs[b as usize]);
        let len = link.len.max(1.0);
        let side = |label: u32, r: &Reg| {
            let s = link.band[usize::from(label != k.0)];
            if s[3] > 0.0 {
                [s[0] / s[3], s[1] / s[3], s[2] / s[3]]
            } else {
                r.mean()
            }
        };
        let (ba, bb) = (side(a, ra), side(b, rb));
        let g = self.colour_gain;
        let band_dl = g * (ba[0] - bb[0]).abs();
        let band_dab = g * (ba[1] - bb[1]).hypot(ba[2] - bb[2]);
        let mean_de = g * dist3(ra.mean(), rb.mean());
        let (ta, tb) = (ra.texture(), rb.texture());
        let ((oa, ca), (ob, cb)) = (ra.flow(), rb.flow());
        let agree = ca * cb * (oa[0] * ob[0] + oa[1] * ob[1]);
        let total = (self.w * self.h) as f64;
        let (small, big) = if ra.n < rb.n { (ra, rb) } else { (rb, ra) };
        let enclosure = len / ra.perimeter.min(rb.perimeter).max(1.0);
        // Continuation: both shapes elongated along the line joining their centroids.
        let (pa, pb) = (ra.centroid(), rb.centroid());
        let (dx, dy) = (pb[0] - pa[0], pb[1] - pa[1]);
        let d = dx.hypot(dy);
        let continuation = if d > 1e-9 {
            let join = [(dx * dx - dy * dy) / (d * d), 2.0 * dx * dy / (d * d)];
            let ((sa, ea), (sb, eb)) = (ra.shape(), rb.shape());
            let al = |s: [f64; 2]| (1.0 + s[0] * join[0] + s[1] * join[1]) / 2.0;
            ea * eb * al(sa) * al(sb)
        } else {
            0.0
        };
        [
            link.edge / len,
            link.strong / len,
            band_dl / 25.0,
            band_dab / 25.0,
            mean_de / 25.0,
            (ta - tb).abs() / 10.0,
            ta.max(tb) / 10.0,
            agree,
            ca.min(cb),
            enclosure,
            (small.n / total).max(1e-9).ln() / 10.0,
            (big.n / small.n.max(1.0)).ln() / 10.0,
            continuation,
        ]
        .map(|v| v as f32)
        .to_vec()
    }

    /// The colour contrast across the boundary of adjacent regions `a` and `b`: the CIELAB
    /// distance between the mean colours of the bands on either side, over their pooled
    /// standard deviation (RMS over the three channels) plus 1 (a ΔE of 1 is about the
    /// smallest visible step). Two paints of near colour meeting at a clean step give a
    /// high contrast even when the step is a few ΔE; a step inside a textured stroke
    /// (bristle streaks, dry brush) is low against the texture's spread.
    ///
    /// # Panics
    /// When `a` and `b` are not adjacent live regions.
    #[must_use]
    pub fn contrast(&self, a: u32, b: u32) -> f64 {
        let link = &self.links[&key(a, b)];
        let stats = |s: usize| -> Option<([f64; 3], f64)> {
            let n = link.band[s][3];
            if n < 1.0 {
                return None;
            }
            let m = [0, 1, 2].map(|k| link.band[s][k] / n);
            let var = (0..3)
                .map(|k| (link.band2[s][k] / n - m[k] * m[k]).max(0.0))
                .sum::<f64>()
                / 3.0;
            Some((m, var))
        };
        let (Some((ma, va)), Some((mb, vb))) = (stats(0), stats(1)) else {
            return 0.0;
        };
        dist3(ma, mb) / (((va + vb) / 2.0).sqrt() + 1.0)
    }

    /// Counts, for every boundary of the map `labels` the graph was built on (before any
    /// merge), the 4-adjacent pixel pairs across it where `step` (a mask of the painting's
    /// thin colour steps, e.g. [`crate::fuse_color_edges`] of an empty mask) holds at
    /// either pixel; [`Rag::step_share`] reads them.
    ///
    /// # Panics
    /// When `labels` or `step` does not have the painting's pixel count.
    pub fn count_steps(&mut self, labels: &[u32], step: &[bool]) {
        let (w, h) = (self.w, self.h);
        assert!(labels.len() == w * h && step.len() == w * h, "sizes differ");
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                for j in [(x + 1 < w).then(|| i + 1), (y + 1 < h).then(|| i + w)]
                    .into_iter()
                    .flatten()
                {
                    let (a, b) = (labels[i], labels[j]);
                    if a != b
                        && a != 0
                        && b != 0
                        && (step[i] || step[j])
                        && let Some(l) = self.links.get_mut(&key(a, b))
                    {
                        l.steps += 1.0;
                    }
                }
            }
        }
    }

    /// The share of the boundary between adjacent regions `a` and `b` that runs along a
    /// thin colour step of the painting (0 before [`Rag::count_steps`]).
    ///
    /// # Panics
    /// When `a` and `b` are not adjacent live regions.
    #[must_use]
    pub fn step_share(&self, a: u32, b: u32) -> f64 {
        let l = &self.links[&key(a, b)];
        l.steps / l.len.max(1.0)
    }

    /// Whether adjacent regions `a` and `b` are kept apart whatever their affinity: their
    /// boundary's contrast ([`Rag::contrast`]) is above `contrast` (0: no such gate), or it
    /// runs along colour steps for at least [`Rag::step_gate`] of its length.
    ///
    /// # Panics
    /// When `a` and `b` are not adjacent live regions.
    #[must_use]
    pub fn gated(&self, a: u32, b: u32, contrast: f32) -> bool {
        let gate = f64::from(contrast);
        (gate > 0.0 && self.contrast(a, b) > gate)
            || (self.step_gate <= 1.0 && self.step_share(a, b) >= self.step_gate)
    }

    /// The region features [`REGION_FEATURES`] of region `r`.
    #[must_use]
    pub fn region_features(&self, r: u32) -> Vec<f32> {
        let g = &self.regs[r as usize];
        let m = g.mean();
        let total = (self.w * self.h) as f64;
        let l = m[0] / 100.0;
        [
            l,
            m[1].hypot(m[2]) / 100.0,
            g.texture() / 10.0,
            g.edge / g.n.max(1.0),
            g.frame / self.frame_total,
            g.n / total,
            dist3(m, self.frame_lab) / 25.0,
            (m[0] - self.light_p95) / 25.0,
            l * l,
        ]
        .map(|v| v as f32)
        .to_vec()
    }

    /// Merges region `b` into region `a` (both live and distinct); returns the merged
    /// region's label (`a`).
    ///
    /// # Panics
    /// When either is not a live region or they are the same.
    pub fn merge(&mut self, a: u32, b: u32) -> u32 {
        assert!(a != b && self.alive[a as usize] && self.alive[b as usize]);
        let rb = self.regs[b as usize];
        self.regs[a as usize].add(&rb);
        if let Some(l) = self.links.remove(&key(a, b)) {
            // The shared boundary is inside the union now.
            self.regs[a as usize].perimeter -= 2.0 * l.len;
        }
        let bn = std::mem::take(&mut self.nbrs[b as usize]);
        for c in bn {
            if c == a {
                continue;
            }
            let l = self.links.remove(&key(b, c)).expect("links are symmetric");
            // Orientation: `l` has b's side first when b < c.
            let b_first = b < c;
            let a_first = a < c;
            let entry = self.links.entry(key(a, c)).or_default();
            entry.add(&l, b_first != a_first);
            let nc = &mut self.nbrs[c as usize];
            nc.retain(|&x| x != b);
            if let Err(pos) = nc.binary_search(&a) {
                nc.insert(pos, a);
            }
            let na = &mut self.nbrs[a as usize];
            if let Err(pos) = na.binary_search(&c) {
                na.insert(pos, c);
            }
        }
        self.nbrs[a as usize].retain(|&x| x != b);
        self.alive[b as usize] = false;
        self.parent[b as usize] = a;
        a
    }

    /// The label map of the current regions: each pixel of `labels` (the map the graph was
    /// built on) carries its region's label, or 0 where `drop` says so.
    #[must_use]
    pub fn relabel(&self, labels: &[u32], drop: &dyn Fn(u32) -> bool) -> Vec<u32> {
        let roots: Vec<u32> = (0..self.parent.len() as u32)
            .map(|l| {
                let r = self.find(l);
                if r == 0 || drop(r) { 0 } else { r }
            })
            .collect();
        labels.iter().map(|&l| roots[l as usize]).collect()
    }
}

/// Edge probabilities of an edge image: channel 0 of a grey image, linear luminance of a
/// colour one; NaN becomes 0.
fn edge_values(edges: &Image) -> Vec<f32> {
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
            if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) }
        })
        .collect()
}

/// A heap entry: affinity (as ordered bits), then the smaller ids first.
#[derive(Clone, Copy, PartialEq, Eq)]
struct Cand {
    p: u32,
    a: u32,
    b: u32,
    stamp: (u32, u32),
}

impl Ord for Cand {
    fn cmp(&self, o: &Self) -> Ordering {
        self.p
            .cmp(&o.p)
            .then(o.a.cmp(&self.a))
            .then(o.b.cmp(&self.b))
    }
}
impl PartialOrd for Cand {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Greedy merging on `rag` while the best affinity is at least `threshold`, then of regions
/// under `min_area` pixels into their most affine neighbour. Returns how many merges were
/// made.
///
/// # Errors
/// [`SegmentError::Params`] for a model of the wrong size.
pub fn merge_greedy(
    rag: &mut Rag,
    affinity: &Logistic,
    threshold: f32,
    min_area: f64,
) -> Result<usize, SegmentError> {
    merge_greedy_gated(rag, affinity, threshold, min_area, 0.0)
}

/// [`merge_greedy`] where pairs whose boundary contrast ([`Rag::contrast`]) is above
/// `contrast` are never merged by affinity (`contrast <= 0`: no gate); the speck merging
/// at the end is not gated.
///
/// # Errors
/// [`SegmentError::Params`] for a model of the wrong size.
pub fn merge_greedy_gated(
    rag: &mut Rag,
    affinity: &Logistic,
    threshold: f32,
    min_area: f64,
    contrast: f32,
) -> Result<usize, SegmentError> {
    affinity.check("the merge affinity", PAIR_FEATURES.len())?;
    let mut version = vec![0u32; rag.regs.len()];
    let mut heap = BinaryHeap::new();
    let push = |heap: &mut BinaryHeap<Cand>, rag: &Rag, version: &[u32], a: u32, b: u32| {
        let (a, b) = key(a, b);
        let p = if rag.gated(a, b, contrast) {
            0.0
        } else {
            affinity.prob(&rag.pair_features(a, b))
        };
        heap.push(Cand {
            p: p.to_bits(),
            a,
            b,
            stamp: (version[a as usize], version[b as usize]),
        });
    };
    for a in rag.regions() {
        for &b in rag.neighbours(a) {
            if a < b {
                push(&mut heap, rag, &version, a, b);
            }
        }
    }
    let mut merges = 0;
    if threshold <= 1.0 {
        while let Some(c) = heap.pop() {
            if f32::from_bits(c.p) < threshold {
                break;
            }
            if !(rag.alive[c.a as usize] && rag.alive[c.b as usize])
                || c.stamp != (version[c.a as usize], version[c.b as usize])
            {
                continue;
            }
            let m = rag.merge(c.a, c.b);
            merges += 1;
            version[m as usize] += 1;
            let ns = rag.neighbours(m).to_vec();
            for n in ns {
                push(&mut heap, rag, &version, m, n);
            }
        }
    }
    if min_area > 0.0 {
        // Smallest first; each into its most affine neighbour.
        loop {
            let mut small: Vec<(u64, u32)> = rag
                .regions()
                .into_iter()
                .filter(|&r| rag.area(r) < min_area && !rag.neighbours(r).is_empty())
                .map(|r| (rag.area(r) as u64, r))
                .collect();
            if small.is_empty() {
                break;
            }
            small.sort_unstable();
            let mut changed = false;
            for (_, r) in small {
                if !rag.alive[r as usize] || rag.area(r) >= min_area {
                    continue;
                }
                let best = rag
                    .neighbours(r)
                    .iter()
                    .map(|&n| (affinity.prob(&rag.pair_features(r, n)), n))
                    .max_by(|x, y| x.0.total_cmp(&y.0).then(y.1.cmp(&x.1)));
                if let Some((_, n)) = best {
                    // Keep the larger region's label.
                    let (keep, gone) = if rag.area(n) >= rag.area(r) {
                        (n, r)
                    } else {
                        (r, n)
                    };
                    rag.merge(keep, gone);
                    merges += 1;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
    }
    Ok(merges)
}

/// Training samples for the merge affinity from one painting with known strokes: greedy
/// merging as [`merge_greedy`] does it (most affine pair first by `affinity`), except that a
/// pair is merged only when `truth` says its two regions are parts of one stroke (an oracle
/// on the current model's trajectory, so that the samples look like the pairs the model
/// meets, merged regions included). Every pair taken from the queue while its affinity is at
/// least `floor` is a sample `(features, same stroke)`. `truth(r)` names the true stroke of
/// original region `r` (0 = background; two background pieces count as one stroke). Pairs
/// [`merge_greedy_gated`] never merges by affinity ([`Rag::gated`] with `contrast` and the
/// graph's [`Rag::step_gate`]) are neither samples nor merged, as on the node's trajectory.
/// Leaves `rag` oracle-merged.
///
/// # Errors
/// [`SegmentError::Params`] for a model of the wrong size.
pub fn oracle_pairs(
    rag: &mut Rag,
    affinity: &Logistic,
    truth: &dyn Fn(u32) -> u32,
    floor: f32,
    contrast: f32,
) -> Result<Vec<(Vec<f32>, bool)>, SegmentError> {
    affinity.check("the merge affinity", PAIR_FEATURES.len())?;
    let mut version = vec![0u32; rag.regs.len()];
    let mut heap = BinaryHeap::new();
    let push = |heap: &mut BinaryHeap<Cand>, rag: &Rag, version: &[u32], a: u32, b: u32| {
        let (a, b) = key(a, b);
        if rag.gated(a, b, contrast) {
            return;
        }
        let p = affinity.prob(&rag.pair_features(a, b));
        heap.push(Cand {
            p: p.max(0.0).to_bits(),
            a,
            b,
            stamp: (version[a as usize], version[b as usize]),
        });
    };
    for a in rag.regions() {
        for &b in rag.neighbours(a) {
            if a < b {
                push(&mut heap, rag, &version, a, b);
            }
        }
    }
    let mut out = Vec::new();
    while let Some(c) = heap.pop() {
        if f32::from_bits(c.p) < floor {
            break;
        }
        if !(rag.alive[c.a as usize] && rag.alive[c.b as usize])
            || c.stamp != (version[c.a as usize], version[c.b as usize])
        {
            continue;
        }
        let same = truth(c.a) == truth(c.b);
        out.push((rag.pair_features(c.a, c.b), same));
        if same {
            let m = rag.merge(c.a, c.b);
            version[m as usize] += 1;
            let ns = rag.neighbours(m).to_vec();
            for n in ns {
                push(&mut heap, rag, &version, m, n);
            }
        }
    }
    Ok(out)
}

/// The checks of `p` that [`prepare_rag`] and [`merge_regions`] make before any work.
fn check_params(p: &MergeParams) -> Result<(), SegmentError> {
    let (threshold, min_share) = effective(p);
    if threshold.is_nan()
        || !(0.0..=1.0).contains(&p.background_threshold)
        || !(0.0..1.0).contains(&min_share)
    {
        return Err(SegmentError::Params(format!(
            "threshold {} must be a number (above 1: no merging), background_threshold {} and min_share {} in [0, 1]",
            threshold, p.background_threshold, min_share
        )));
    }
    if p.background {
        p.background_model
            .check("the background model", REGION_FEATURES.len())?;
    }
    Ok(())
}

/// The merge threshold and speck share `p` merges with: `merge: false` is a threshold no
/// affinity reaches and no speck merging.
fn effective(p: &MergeParams) -> (f32, f32) {
    if p.merge {
        (p.threshold, p.min_share)
    } else {
        (f32::INFINITY, 0.0)
    }
}

/// The region adjacency graph [`merge_regions`] merges on, built as it builds it: the
/// trapped-ball regions of `labels` first split by their paints (`split`, when `merge` is on;
/// [`crate::split_by_paint`]), the colour bands `band` wide at the painting's size
/// ([`crate::px_at_size`] with `reference`), the colour features' gain from `spread`
/// ([`Rag::colour_gain`] from [`Rag::boundary_spread`]), and the boundaries along the
/// painting's colour steps and the split's cuts counted ([`Rag::count_steps`], with
/// [`Rag::step_gate`] set to `step_share`) when `merge` is on. Returns the label map the graph
/// was built on (the split regions) and the graph, so that `relievo train-merge` fits the
/// affinity on the features the node computes.
///
/// # Errors
/// [`SegmentError::Shape`] when the sizes differ, [`SegmentError::Params`] for a background
/// model of the wrong size or thresholds out of range.
pub fn prepare_rag(
    painting: &Image,
    edges: &Image,
    labels: &[u32],
    p: &MergeParams,
) -> Result<(Vec<u32>, Rag), SegmentError> {
    check_params(p)?;
    let (_, min_share) = effective(p);
    let total = (painting.width() * painting.height()) as f64;
    let split = p.merge && p.split > 0.0;
    let (labels, cut) = if split {
        crate::split::split_by_paint(
            painting,
            labels,
            p.split,
            p.split_max,
            (f64::from(min_share) * total) as usize,
        )
    } else {
        (labels.to_vec(), Vec::new())
    };
    let long = painting.width().max(painting.height());
    let band = crate::trapped_ball::px_at_size(p.band, long, p.reference);
    let mut rag = Rag::new(painting, edges, &labels, band)?;
    if p.spread > 0.0 {
        let median = rag.boundary_spread();
        rag.colour_gain = if median > 0.0 {
            (f64::from(p.spread) / median).clamp(1.0, MAX_COLOUR_GAIN)
        } else {
            1.0
        };
        if std::env::var_os("RELIEVO_DEBUG_SPREAD").is_some() {
            eprintln!("SPREAD median {median:.2} gain {:.2}", rag.colour_gain);
        }
    }
    if p.merge && (p.color_step > 0.0 || split) {
        let mut steps = vec![false; labels.len()];
        if p.color_step > 0.0 {
            steps = crate::trapped_ball::fuse_color_edges(&steps, painting, p.color_step);
        }
        for (s, &c) in steps.iter_mut().zip(&cut) {
            *s |= c;
        }
        rag.count_steps(&labels, &steps);
        rag.step_gate = f64::from(p.step_share);
    }
    Ok((labels, rag))
}

/// Merges the trapped-ball regions of `labels` into strokes and removes the background (see
/// the [module documentation](self)) on the graph [`prepare_rag`] builds. Returns the new
/// label map: stroke regions numbered `1..=n` in raster order of their first pixel, 0 on the
/// background.
///
/// # Errors
/// [`SegmentError::Shape`] when the sizes differ, [`SegmentError::Params`] for models of
/// the wrong size or thresholds out of range.
pub fn merge_regions(
    painting: &Image,
    edges: &Image,
    labels: &[u32],
    p: &MergeParams,
) -> Result<Vec<u32>, SegmentError> {
    let (labels, mut rag) = prepare_rag(painting, edges, labels, p)?;
    let (threshold, min_share) = effective(p);
    let total = (painting.width() * painting.height()) as f64;
    merge_greedy_gated(
        &mut rag,
        &p.affinity,
        threshold,
        f64::from(min_share) * total,
        p.contrast,
    )?;
    let background: Vec<bool> = if p.background {
        (0..rag.regs.len() as u32)
            .map(|r| {
                rag.alive[r as usize]
                    && p.background_model.prob(&rag.region_features(r)) > p.background_threshold
            })
            .collect()
    } else {
        vec![false; rag.regs.len()]
    };
    let mut merged = rag.relabel(&labels, &|r| background[r as usize]);
    if p.gaps && p.background {
        paper_gaps(painting, &mut merged);
    }
    Ok(renumber_keep_zero(&merged))
}

/// Removes from the strokes of `labels` the pixels where the paper shows through them.
///
/// Over paper, a stroke of colour `K` and opacity `α` gives `C = α K + (1 − α) B` (linear
/// light), `B` the paper. With `B` estimated at every pixel as the mean colour of the
/// background (label 0) within an eighth of the painting's size, and `K − B` as a stroke's
/// most saturated offset (the mean of `C − B` over its 10 % of pixels farthest from the
/// paper), each stroke pixel's opacity is `t = (C − B)·(K − B) / |K − B|²`; pixels with
/// `t < 0.5` — dry-brush gaps, faint bristle streaks, the thin end of a stroke — get label 0.
/// Strokes whose colour is within 0.05 (linear RGB) of the paper's are left alone, as is
/// everything when there is no background.
pub fn paper_gaps(painting: &Image, labels: &mut [u32]) {
    let (w, h) = (painting.width(), painting.height());
    let c = painting.channels();
    let px = painting.as_slice();
    let rgb = |i: usize| -> [f64; 3] {
        let p = &px[i * c..];
        let g = |k: usize| f64::from(if c >= 3 { p[k] } else { p[0] }).clamp(0.0, 1.0);
        [g(0), g(1), g(2)]
    };
    let n = w * h;
    if labels.len() != n || !labels.contains(&0) {
        return;
    }
    // Integral images of the background's colour and count.
    let (iw, ih) = (w + 1, h + 1);
    let mut sum = vec![[0.0f64; 4]; iw * ih];
    for y in 0..h {
        let mut row = [0.0f64; 4];
        for x in 0..w {
            let i = y * w + x;
            if labels[i] == 0 {
                let v = rgb(i);
                row[0] += v[0];
                row[1] += v[1];
                row[2] += v[2];
                row[3] += 1.0;
            }
            let up = sum[y * iw + x + 1];
            sum[(y + 1) * iw + x + 1] = [
                up[0] + row[0],
                up[1] + row[1],
                up[2] + row[2],
                up[3] + row[3],
            ];
        }
    }
    let total = sum[h * iw + w];
    let global = [
        total[0] / total[3],
        total[1] / total[3],
        total[2] / total[3],
    ];
    let r = (w.max(h) / 8).max(4);
    let paper = |i: usize| -> [f64; 3] {
        let (x, y) = (i % w, i / w);
        let (x0, y0, x1, y1) = (
            x.saturating_sub(r),
            y.saturating_sub(r),
            (x + r + 1).min(w),
            (y + r + 1).min(h),
        );
        let at = |xx: usize, yy: usize| sum[yy * iw + xx];
        let (a, b, cc, d) = (at(x1, y1), at(x0, y1), at(x1, y0), at(x0, y0));
        let s: Vec<f64> = (0..4).map(|k| a[k] - b[k] - cc[k] + d[k]).collect();
        if s[3] < 1.0 {
            global
        } else {
            [s[0] / s[3], s[1] / s[3], s[2] / s[3]]
        }
    };
    let max = labels.iter().copied().max().unwrap_or(0) as usize;
    let mut members: Vec<Vec<(usize, [f64; 3])>> = vec![Vec::new(); max + 1];
    for (i, &l) in labels.iter().enumerate() {
        let l = l as usize;
        if l != 0 {
            let (v, b) = (rgb(i), paper(i));
            members[l].push((i, [v[0] - b[0], v[1] - b[1], v[2] - b[2]]));
        }
    }
    for m in members.iter().filter(|m| !m.is_empty()) {
        let mut d: Vec<f64> = m
            .iter()
            .map(|(_, o)| o[0] * o[0] + o[1] * o[1] + o[2] * o[2])
            .collect();
        d.sort_by(f64::total_cmp);
        let cut = d[(d.len() * 9) / 10];
        let far: Vec<&[f64; 3]> = m
            .iter()
            .map(|(_, o)| o)
            .filter(|o| o[0] * o[0] + o[1] * o[1] + o[2] * o[2] >= cut)
            .collect();
        let k = far.len().max(1) as f64;
        let v = [0, 1, 2].map(|j| far.iter().map(|o| o[j]).sum::<f64>() / k);
        let vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        if vv < 0.05 * 0.05 {
            continue;
        }
        for (i, o) in m {
            let t = (o[0] * v[0] + o[1] * v[1] + o[2] * v[2]) / vv;
            if t < 0.5 {
                labels[*i] = 0;
            }
        }
    }
}

/// Renumbers nonzero labels `1..=n` in raster order of first appearance; 0 stays 0.
pub(crate) fn renumber_keep_zero(labels: &[u32]) -> Vec<u32> {
    let mut map: HashMap<u32, u32> = HashMap::new();
    labels
        .iter()
        .map(|&l| {
            if l == 0 {
                return 0;
            }
            let k = map.len() as u32 + 1;
            *map.entry(l).or_insert(k)
        })
        .collect()
}

/// Fits a logistic model to weighted samples `(features, label, weight)` by Newton's method
/// (iteratively reweighted least squares) with an L2 penalty `l2 · |w|²` on the weights (not
/// the bias). Deterministic: plain sums in sample order.
///
/// # Errors
/// [`SegmentError::Params`] when there are no samples or their feature counts differ.
pub fn fit_logistic(
    samples: &[(Vec<f32>, bool, f32)],
    l2: f64,
    iterations: usize,
) -> Result<Logistic, SegmentError> {
    let Some(first) = samples.first() else {
        return Err(SegmentError::Params("no samples to fit".into()));
    };
    let d = first.0.len() + 1;
    if samples.iter().any(|s| s.0.len() + 1 != d) {
        return Err(SegmentError::Params("samples of different lengths".into()));
    }
    let mut beta = vec![0.0f64; d];
    for _ in 0..iterations {
        let mut grad = vec![0.0f64; d];
        let mut hess = vec![0.0f64; d * d];
        for (f, y, wgt) in samples {
            let x: Vec<f64> = std::iter::once(1.0)
                .chain(f.iter().map(|&v| f64::from(v)))
                .collect();
            let z: f64 = x.iter().zip(&beta).map(|(a, b)| a * b).sum();
            let p = 1.0 / (1.0 + (-z).exp());
            let wgt = f64::from(*wgt);
            let r = wgt * (p - f64::from(u8::from(*y)));
            let s = wgt * (p * (1.0 - p)).max(1e-9);
            for i in 0..d {
                grad[i] += r * x[i];
                for j in 0..=i {
                    hess[i * d + j] += s * x[i] * x[j];
                }
            }
        }
        for i in 0..d {
            for j in 0..i {
                hess[j * d + i] = hess[i * d + j];
            }
        }
        for i in 1..d {
            grad[i] += 2.0 * l2 * beta[i];
            hess[i * d + i] += 2.0 * l2;
        }
        hess[0] += 1e-9;
        let step = solve(&mut hess, &mut grad, d)
            .ok_or_else(|| SegmentError::Params("singular system in the fit".into()))?;
        let mut change = 0.0f64;
        for i in 0..d {
            beta[i] -= step[i];
            change = change.max(step[i].abs());
        }
        if change < 1e-7 {
            break;
        }
    }
    Ok(Logistic {
        bias: beta[0] as f32,
        weights: beta[1..].iter().map(|&v| v as f32).collect(),
    })
}

/// Solves `A x = b` (dense, `d × d`, row-major) by Gaussian elimination with partial
/// pivoting; `None` when singular.
fn solve(a: &mut [f64], b: &mut [f64], d: usize) -> Option<Vec<f64>> {
    for col in 0..d {
        let piv =
            (col..d).max_by(|&i, &j| a[i * d + col].abs().total_cmp(&a[j * d + col].abs()))?;
        if a[piv * d + col].abs() < 1e-14 {
            return None;
        }
        if piv != col {
            for k in 0..d {
                a.swap(piv * d + k, col * d + k);
            }
            b.swap(piv, col);
        }
        for r in col + 1..d {
            let f = a[r * d + col] / a[col * d + col];
            if f != 0.0 {
                for k in col..d {
                    a[r * d + k] -= f * a[col * d + k];
                }
                b[r] -= f * b[col];
            }
        }
    }
    let mut x = vec![0.0; d];
    for r in (0..d).rev() {
        let s: f64 = (r + 1..d).map(|k| a[r * d + k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r * d + r];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(w: usize, h: usize, f: impl Fn(usize, usize) -> [f32; 3]) -> Image {
        Image::from_vec(w, h, 3, (0..w * h).flat_map(|i| f(i % w, i / w)).collect()).unwrap()
    }

    #[test]
    fn lab_of_white_black_and_grey() {
        let wt = lab([1.0, 1.0, 1.0]);
        assert!((wt[0] - 100.0).abs() < 0.01 && wt[1].abs() < 0.01 && wt[2].abs() < 0.01);
        let bk = lab([0.0; 3]);
        assert!(bk[0].abs() < 1e-4);
        // 18 % grey is L* ≈ 49.5.
        assert!((lab([0.18; 3])[0] - 49.5).abs() < 0.1);
    }

    #[test]
    fn the_logistic_fit_separates_a_separable_feature() {
        let samples: Vec<(Vec<f32>, bool, f32)> = (0..200)
            .map(|i| {
                let x = i as f32 / 100.0 - 1.0;
                (vec![x, 0.3], x > 0.1, 1.0)
            })
            .collect();
        let m = fit_logistic(&samples, 1e-3, 50).unwrap();
        assert!(m.prob(&[0.5, 0.3]) > 0.9, "{m:?}");
        assert!(m.prob(&[-0.5, 0.3]) < 0.1, "{m:?}");
        assert!(fit_logistic(&[], 0.0, 5).is_err());
    }

    /// A painting of two flat colours split in halves, the left half cut in two by a weak
    /// edge, the halves separated by a strong one.
    fn three_regions() -> (Image, Image, Vec<u32>) {
        let (w, h) = (30, 12);
        let painting = flat(w, h, |x, _| {
            if x < 15 {
                [0.6, 0.1, 0.1]
            } else {
                [0.1, 0.1, 0.6]
            }
        });
        let edges = Image::from_vec(
            w,
            h,
            1,
            (0..w * h)
                .map(|i| match i % w {
                    7 | 8 => 0.1,
                    14 | 15 => 0.95,
                    _ => 0.0,
                })
                .collect(),
        )
        .unwrap();
        let labels = (0..w * h)
            .map(|i| match i % w {
                0..=7 => 1,
                8..=14 => 2,
                _ => 3,
            })
            .collect();
        (painting, edges, labels)
    }

    /// Merging by `simple_affinity` alone: no background, gap, contrast or colour-step test.
    fn plain() -> MergeParams {
        MergeParams {
            affinity: simple_affinity(),
            threshold: 0.5,
            min_share: 0.0,
            background: false,
            gaps: false,
            contrast: 0.0,
            color_step: 0.0,
            ..MergeParams::default()
        }
    }

    fn simple_affinity() -> Logistic {
        // Merge when the boundary is weak and the colours agree.
        let mut weights = vec![0.0; PAIR_FEATURES.len()];
        weights[0] = -12.0; // edge_mean
        weights[4] = -8.0; // mean_de
        Logistic { bias: 3.0, weights }
    }

    #[test]
    fn a_weak_boundary_between_like_colours_is_merged_a_strong_one_is_not() {
        let (painting, edges, labels) = three_regions();
        let p = plain();
        let out = merge_regions(&painting, &edges, &labels, &p).unwrap();
        assert_eq!(out[0], out[13]);
        assert_ne!(out[0], out[20]);
        assert_eq!(*out.iter().max().unwrap(), 2);
        // With a threshold above 1 nothing merges.
        let none = merge_regions(
            &painting,
            &edges,
            &labels,
            &MergeParams {
                threshold: 1.5,
                ..p
            },
        )
        .unwrap();
        assert_eq!(*none.iter().max().unwrap(), 3);
    }

    #[test]
    fn colour_differences_are_read_against_the_paintings_own_spread() {
        // Three vertical bands of grey 3 ΔE apart in lightness, no edges: the fitted-like
        // affinity reads 3 ΔE as "same stroke" and merges everything; read against the
        // painting's median boundary step of 3 ΔE as if it were 12 ΔE, nothing merges.
        let (w, h) = (30, 12);
        let grey = |l: f32| {
            let f = (l + 16.0) / 116.0;
            f * f * f
        };
        let painting = flat(w, h, |x, _| [grey(50.0 + 3.0 * (x / 10) as f32); 3]);
        let edges = Image::filled(w, h, 1, 0.0);
        let labels: Vec<u32> = (0..w * h).map(|i| 1 + (i % w / 10) as u32).collect();
        let rag = Rag::new(&painting, &edges, &labels, 3).unwrap();
        assert!(
            (rag.boundary_spread() - 3.0).abs() < 0.05,
            "{}",
            rag.boundary_spread()
        );
        let count = |p: &MergeParams| {
            *merge_regions(&painting, &edges, &labels, p)
                .unwrap()
                .iter()
                .max()
                .unwrap()
        };
        let p = plain();
        assert_eq!(count(&p), 1);
        assert_eq!(
            count(&MergeParams {
                spread: 12.0,
                ..p.clone()
            }),
            3
        );
        // A painting whose steps are already at or above `spread` is read as it is.
        let wide = flat(w, h, |x, _| [grey(30.0 + 20.0 * (x / 10) as f32); 3]);
        let rag = Rag::new(&wide, &edges, &labels, 3).unwrap();
        assert!(rag.boundary_spread() > 19.0);
        let at = |q: &MergeParams| merge_regions(&wide, &edges, &labels, q).unwrap();
        assert_eq!(
            at(&p),
            at(&MergeParams {
                spread: 12.0,
                ..p.clone()
            })
        );
        // No boundaries: no spread.
        let one = vec![1u32; w * h];
        assert_eq!(
            Rag::new(&painting, &edges, &one, 3)
                .unwrap()
                .boundary_spread(),
            0.0
        );
    }

    #[test]
    fn the_contrast_gate_keeps_near_paints_apart_but_not_texture() {
        // Left and right halves 3 ΔE apart in lightness, no edge between them: the affinity
        // merges them; with the gate they stay apart. A noisy (textured) pair with the same
        // mean step has a low contrast and is merged either way.
        let (w, h) = (30, 12);
        let grey = |l: f32| {
            // Linear grey of CIELAB lightness `l`.
            let f = (l + 16.0) / 116.0;
            f * f * f
        };
        let flat_pair = flat(w, h, |x, _| [grey(if x < 15 { 50.0 } else { 53.0 }); 3]);
        let noisy_pair = flat(w, h, |x, y| {
            let n = if (x * 7 + y * 13) % 2 == 0 { 6.0 } else { -6.0 };
            [grey(if x < 15 { 50.0 + n } else { 53.0 + n }); 3]
        });
        let edges = Image::filled(w, h, 1, 0.0);
        let labels: Vec<u32> = (0..w * h).map(|i| if i % w < 15 { 1 } else { 2 }).collect();
        let flat_rag = Rag::new(&flat_pair, &edges, &labels, 3).unwrap();
        let noisy_rag = Rag::new(&noisy_pair, &edges, &labels, 3).unwrap();
        let (cf, cn) = (flat_rag.contrast(1, 2), noisy_rag.contrast(1, 2));
        assert!(cf > 2.0 && cn < 1.0, "contrast flat {cf}, noisy {cn}");
        let p = plain();
        let count = |img: &Image, p: &MergeParams| {
            *merge_regions(img, &edges, &labels, p)
                .unwrap()
                .iter()
                .max()
                .unwrap()
        };
        assert_eq!(count(&flat_pair, &p), 1);
        let gated = MergeParams {
            contrast: 1.0,
            ..p.clone()
        };
        assert_eq!(count(&flat_pair, &gated), 2);
        assert_eq!(count(&noisy_pair, &gated), 1);
    }

    #[test]
    fn merged_statistics_are_the_sums_of_the_parts() {
        let (painting, edges, labels) = three_regions();
        let mut rag = Rag::new(&painting, &edges, &labels, 3).unwrap();
        assert_eq!(rag.regions(), vec![1, 2, 3]);
        assert_eq!(rag.neighbours(2), &[1, 3]);
        let before = rag.pair_features(2, 3);
        rag.merge(1, 2);
        assert_eq!(rag.regions(), vec![1, 3]);
        assert_eq!(rag.neighbours(1), &[3]);
        assert_eq!(rag.area(1), 15.0 * 12.0);
        // The boundary with region 3 was region 2's: same length and edge strength.
        let after = rag.pair_features(1, 3);
        assert_eq!(after[0], before[0]);
        // The perimeter lost the inner boundary twice: 2·(15 + 12) frame-and-boundary pairs.
        assert_eq!(rag.regs[1].perimeter, 2.0 * 15.0 + 2.0 * 12.0);
    }

    #[test]
    fn a_light_frame_region_is_background_a_dark_stroke_is_not() {
        // Dark stroke in the middle of light paper.
        let (w, h) = (24, 24);
        let painting = flat(w, h, |x, y| {
            if (8..16).contains(&x) && (4..20).contains(&y) {
                [0.02, 0.02, 0.02]
            } else {
                [0.85, 0.83, 0.78]
            }
        });
        let labels: Vec<u32> = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                if (8..16).contains(&x) && (4..20).contains(&y) {
                    2
                } else {
                    1
                }
            })
            .collect();
        let edges = Image::filled(w, h, 1, 0.0);
        let mut weights = vec![0.0; REGION_FEATURES.len()];
        weights[4] = 20.0; // frame_share
        let p = MergeParams {
            threshold: 2.0,
            band: 2,
            background: true,
            background_model: Logistic {
                bias: -5.0,
                weights,
            },
            ..plain()
        };
        let out = merge_regions(&painting, &edges, &labels, &p).unwrap();
        assert_eq!(out[0], 0);
        assert_eq!(out[10 * w + 10], 1);
    }

    #[test]
    fn small_regions_join_a_neighbour() {
        let (painting, edges, mut labels) = three_regions();
        labels[5 * 30 + 20] = 4; // a one-pixel speck inside region 3
        let p = MergeParams {
            threshold: 2.0,
            band: 2,
            min_share: 0.01,
            ..plain()
        };
        let out = merge_regions(&painting, &edges, &labels, &p).unwrap();
        assert_eq!(out[5 * 30 + 20], out[5 * 30 + 21]);
        assert_eq!(*out.iter().max().unwrap(), 3);
    }

    /// A region (x < 16) beside one region of two flat near paints (about 4 ΔE apart,
    /// meeting at x = 48, the first about 1 ΔE from the region beside), a strong edge
    /// between the two regions.
    fn one_and_two_near_paints() -> (Image, Image, Vec<u32>) {
        let (w, h) = (80, 16);
        let painting = flat(w, h, |x, _| match x {
            0..16 => [0.41, 0.305, 0.10],
            16..48 => [0.40, 0.30, 0.10],
            _ => [0.44, 0.33, 0.11],
        });
        let edges = Image::from_vec(
            w,
            h,
            1,
            (0..w * h)
                .map(|i| if matches!(i % w, 15 | 16) { 0.95 } else { 0.02 })
                .collect(),
        )
        .unwrap();
        let labels = (0..w * h).map(|i| 1 + u32::from(i % w >= 16)).collect();
        (painting, edges, labels)
    }

    #[test]
    fn merge_regions_merges_on_the_graph_prepare_rag_builds() {
        let (painting, edges, labels) = one_and_two_near_paints();
        // `graphs/dstroke.ron`'s configuration: split by paint, bands on a 256-px
        // painting, colour gain from the spread, colour steps counted.
        let graph = MergeParams {
            split: 2.0,
            reference: 256,
            spread: 24.0,
            background: false,
            gaps: false,
            ..MergeParams::default()
        };
        // No merging: the regions are the graph's, split by paint.
        let none = MergeParams {
            threshold: 2.0,
            min_share: 0.0,
            ..graph.clone()
        };
        let (split, rag) = prepare_rag(&painting, &edges, &labels, &none).unwrap();
        assert_eq!(
            split.iter().copied().max(),
            Some(3),
            "the near paints are split"
        );
        assert_eq!(
            renumber_keep_zero(&split),
            merge_regions(&painting, &edges, &labels, &none).unwrap()
        );
        assert_eq!(rag.regions().len(), 3);
        // The split's cut is a colour step the gate keeps, and the colour gain is the
        // spread over the graph's own median boundary step.
        let (a, b) = (split[30], split[70]);
        assert_ne!(a, b);
        assert!(rag.step_share(a, b) >= 0.5, "{}", rag.step_share(a, b));
        assert!((rag.step_gate - f64::from(graph.step_share)).abs() < 1e-12);
        let median = rag.boundary_spread();
        assert!(median > 0.0 && rag.colour_gain > 1.0, "median {median}");
        assert!(
            (rag.colour_gain - (24.0 / median).clamp(1.0, MAX_COLOUR_GAIN)).abs() < 1e-12,
            "gain {} median {median}",
            rag.colour_gain
        );
        // Merging: the node's result is greedy merging on that graph (with a weak edge
        // between the regions the simple affinity merges the first two, not across the cut).
        let weak = Image::filled(painting.width(), painting.height(), 1, 0.02);
        let mut counts = Vec::new();
        for (edges, p) in [
            (&edges, graph.clone()),
            (
                &weak,
                MergeParams {
                    affinity: simple_affinity(),
                    threshold: 0.5,
                    ..graph.clone()
                },
            ),
        ] {
            let (split, mut rag) = prepare_rag(&painting, edges, &labels, &p).unwrap();
            let total = (painting.width() * painting.height()) as f64;
            merge_greedy_gated(
                &mut rag,
                &p.affinity,
                p.threshold,
                f64::from(p.min_share) * total,
                p.contrast,
            )
            .unwrap();
            let merged = merge_regions(&painting, edges, &labels, &p).unwrap();
            assert_eq!(renumber_keep_zero(&rag.relabel(&split, &|_| false)), merged);
            counts.push(merged.iter().copied().max());
        }
        assert_eq!(counts[1], Some(2), "{counts:?}");
        // Without split, reference and spread, the graph is the plain one of the painting's
        // regions (what `relievo train-merge` fitted on before it read the graph's
        // configuration).
        let bare = MergeParams {
            color_step: 0.0,
            ..plain()
        };
        let (same, rag) = prepare_rag(&painting, &edges, &labels, &bare).unwrap();
        assert_eq!(same, labels);
        let plain_rag = Rag::new(&painting, &edges, &labels, bare.band).unwrap();
        assert_eq!(rag.pair_features(1, 2), plain_rag.pair_features(1, 2));
        assert_eq!(rag.region_features(2), plain_rag.region_features(2));
        assert!(rag.step_gate > 1.0 && (rag.colour_gain - 1.0).abs() < 1e-12);
    }

    #[test]
    fn oracle_samples_leave_out_the_pairs_the_gates_keep_apart() {
        let (painting, _, labels) = one_and_two_near_paints();
        let weak = Image::filled(painting.width(), painting.height(), 1, 0.02);
        let p = MergeParams {
            split: 2.0,
            min_share: 0.0,
            ..plain()
        };
        let (split, rag) = prepare_rag(&painting, &weak, &labels, &p).unwrap();
        let (a, b) = (split[30], split[70]);
        assert!(rag.gated(a, b, 0.0));
        // One truth for all: every pair the oracle takes is a merge.
        let all_one = |_: u32| 1;
        let mut free = rag.clone();
        free.step_gate = f64::INFINITY;
        let ungated = oracle_pairs(&mut free, &simple_affinity(), &all_one, 0.02, 0.0).unwrap();
        assert_eq!(ungated.len(), 2, "both boundaries sampled and merged");
        let mut gated = rag.clone();
        let samples = oracle_pairs(&mut gated, &simple_affinity(), &all_one, 0.02, 0.0).unwrap();
        assert_eq!(samples.len(), 1, "the cut is neither sampled nor merged");
        assert_ne!(gated.find(a), gated.find(b));
        // The contrast gate too.
        let mut c = free.clone();
        assert!(
            oracle_pairs(&mut c, &simple_affinity(), &all_one, 0.02, 1e-6)
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn bad_sizes_and_models_are_errors() {
        let (painting, edges, labels) = three_regions();
        let p = MergeParams {
            affinity: Logistic {
                bias: 0.0,
                weights: vec![1.0],
            },
            band: 2,
            ..plain()
        };
        assert!(merge_regions(&painting, &edges, &labels, &p).is_err());
        let p = MergeParams {
            merge: true,
            affinity: simple_affinity(),
            ..p
        };
        assert!(merge_regions(&painting, &edges, &labels[1..], &p).is_err());
    }
}
