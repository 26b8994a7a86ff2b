//! The modified MSER of the thesis (§4.2.2): maximally stable extremal regions of one layer's
//! *opacity*, bounded by the coherent lines.
//!
//! # The three modifications, and how each symbol maps to code
//!
//! 1. **Opacity, not intensity.** The input is one layer's opacity `α ∈ [0, 1]` (clamped; NaN
//!    reads as 0). Strokes are bright on a near-zero background, so only bright extremal regions
//!    are searched: `S` = a connected set with `α ≥ g` inside.
//! 2. **Coherent lines at the layer's minimum (Eq. 4.10).** Every coherent-line pixel gets the
//!    smallest opacity of the layer, `α'(p) = min_q α(q)` for `lines[p]`, so a line is a valley
//!    `q ∈ ∂S` with `I(p) ≥ I(q) ≤ I(z)` between a stroke `p ∈ S` and its neighbours `z ∈ S̄`: a
//!    region can only cross a line at the very last (background) level. `α'` is then quantised
//!    to 256 levels, `g = round(255 α')`, and flooded with the component tree of
//!    [`crate::mser`] (4-connectivity; the image is padded by a 1-pixel frame so that, unlike
//!    OpenCV, regions may touch the image border).
//! 3. **Stability with the coherent-line term (Eq. 4.11).** For a tree node `S_i^g` (region
//!    `S_i` at threshold `g`):
//!
//!    ```text
//!    γ(S_i^g) = |S_j^{g−Δ} − S_k^{g+Δ}| / |S_i^g|            (A: area change)
//!             + |Q_j^{g−Δ} − Q_k^{g+Δ}| / max(|Q_i^g|, 1)      (B: change of line boundary)
//!             + C                                             (boundary coverage penalty)
//!    ```
//!
//!    * `S_j^{g−Δ}`, `S_k^{g+Δ}`: the regions Δ levels away along the tree, exactly the `h0` /
//!      `h1` nodes of OpenCV's variation ([`crate::mser`]); in opacity terms `S_j` is the larger
//!      region (lower opacity threshold) and `S_k` the smaller one. `|·|` = pixel count.
//!    * `Q` = the coherent-line pixels on the outer boundary of the region,
//!      `Q = {q : lines[q], q ∉ S, q 4-adjacent to S}` (so `Q ⊂ ∂S`), `|Q|` its count;
//!      `∂S` = all pixels outside `S` 4-adjacent to it (frame pixels included), `|∂S|` its count.
//!      `Q_i = 0` would make the printed ratio undefined; the denominator is `max(|Q_i|, 1)`.
//!    * `C`: the printed equation has `− |1 − Q_i / S_i|`, but the text says the third term
//!      "penalizes that a small portion of the boundary ∂S is occupied by coherent lines"; the
//!      printed form does the opposite (it *lowers* γ when the line coverage is small) and
//!      divides a boundary count by an area. [`CoverageTerm::AsDescribed`] (default) uses the
//!      described penalty `C = 1 − |Q_i| / |∂S_i|` (0 for a region fully bounded by lines, 1 for
//!      one that touches none); [`CoverageTerm::AsPrinted`] uses `C = −|1 − |Q_i| / |S_i||`.
//!
//! **Selection** (as in [`crate::mser`], with γ in place of the variation): a node is kept when
//! `min_area ≤ |S| ≤ max_area`, `γ ≤ max_variation`, no kept child has a smaller γ and its
//! parent has a larger one (strictly), and its threshold is above the background,
//! `g / 255 > background` (Fig. 4.10: "no region is selected from the background").

use crate::mser::{Flood, MserError, NONE, Region, Tree, check_delta_and_areas, check_len};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The third term of Eq. 4.11 (see the module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum CoverageTerm {
    /// `+ (1 − |Q| / |∂S|)`: penalises regions whose boundary is little covered by lines, as the
    /// thesis text describes.
    #[default]
    AsDescribed,
    /// `− |1 − |Q| / |S||`, literally as printed in Eq. 4.11.
    AsPrinted,
}

/// Which extremal regions of a layer's opacity `strokes.mser_coherent` keeps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum Select {
    /// Split the layer where its strokes meet: flood the opacity from its maxima down to
    /// `extent` and keep two components apart wherever both are at least `seed_area` large
    /// and rise at least `persistence` above the valley between them (their dynamics); each
    /// kept component is a seed for `strokes.collect` to grow to the stroke's extent
    /// ([`crate::extent::persistence_seeds`]). Not in the thesis: its stable regions are
    /// stroke cores and slivers (see the crate docs).
    #[default]
    Valleys,
    /// The thesis's selection (§4.2.2): the maximally stable regions by Eq. 4.11's γ
    /// ([`mser_coherent`]), with `delta`, `min_area`, `max_area`, `max_variation`,
    /// `background` and `coverage`.
    Stable,
}

/// Parameters of `strokes.mser_coherent`: the modified MSER reads the `Stable` fields
/// (`delta` … `coverage`), the valley seeds the `Valleys` ones. The thesis gives no values;
/// Δ and the areas default to OpenCV's MSER defaults (the thesis builds on that
/// implementation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct CoherentMserParams {
    /// Which regions are kept: `Valleys` (seeds split at opacity valleys and coherent lines,
    /// the default) or `Stable` (the thesis's Eq. 4.11 maximally stable regions).
    pub select: Select,
    /// `Valleys`: the least depth, in opacity, of the valley between two strokes of one layer.
    pub persistence: f32,
    /// `Valleys`: the least size of a seed, as a fraction of the painting's pixels.
    pub seed_area: f64,
    /// `Valleys`: the least size, as a fraction of the painting's pixels, of a part of a layer
    /// that no valley or line ever joins to another to be a seed of its own; smaller ones go
    /// to the stroke next to them when strokes.collect grows the seeds. 0 (the default): every
    /// such part is a seed. With an edge map's lines at the layer's minimum
    /// (`graphs/lstroke.ron`: 10⁻³, 65 px at 256 px) the lines close off small pockets
    /// (bristle marks, the part of a stroke under a crossing one) that are no strokes: on
    /// `relievo bench-strokes` (256 px, 8 per set) the distinct-palette painted set has
    /// 536 strokes for 232 with 0 (mIoU / F1@0.5 0.445 / 0.198), 368 with 10⁻³
    /// (0.466 / 0.287).
    #[schemars(range(min = 0, max = 1))]
    pub isolated_area: f64,
    /// `Valleys`: the extent level τ: only opacities above it take part (a stroke's pixel set
    /// is `α > τ`).
    pub extent: f32,
    /// `Valleys`: set the coherent-line pixels to the layer's smallest opacity first (Eq. 4.10),
    /// so a line closing off part of a layer splits it.
    pub lines_at_minimum: bool,
    /// `Valleys`: the bottom layer is the ground (paper or canvas, never a stroke) when what
    /// shows of it (`∏ (1 − α_j)` of the layers above) exceeds `extent` on at least this share
    /// of the painting; otherwise it was painted over and its visible parts are seeded like any
    /// layer's. 0: always the ground (the thesis). Measured on the painted stroke benchmark,
    /// where the first, canvas-covering layer's colour becomes the bottom layer (README).
    #[schemars(range(min = 0, max = 1))]
    pub ground_share: f64,
    /// `Stable`: Δ in opacity levels of 1/255 (5).
    #[schemars(range(min = 1, max = 255))]
    pub delta: u32,
    /// `Stable`: smallest region, pixels (60).
    #[schemars(range(min = 1))]
    pub min_area: u32,
    /// `Stable`: largest region, pixels (14400).
    pub max_area: u32,
    /// `Stable`: largest accepted γ of Eq. 4.11 (0.75: with `AsDescribed` coverage, a region
    /// that is stable in area needs at least a quarter of its boundary on coherent lines).
    #[schemars(range(min = 0))]
    pub max_variation: f64,
    /// `Stable`: regions whose threshold opacity is at most this are background and dropped.
    #[schemars(range(min = 0, max = 1))]
    pub background: f32,
    /// `Stable`: form of Eq. 4.11's coverage term.
    pub coverage: CoverageTerm,
}

impl Default for CoherentMserParams {
    fn default() -> Self {
        CoherentMserParams {
            select: Select::Valleys,
            persistence: 0.3,
            seed_area: 2e-4,
            isolated_area: 0.0,
            extent: 0.5,
            lines_at_minimum: false,
            ground_share: 0.5,
            delta: 5,
            min_area: 60,
            max_area: 14400,
            max_variation: 0.75,
            background: 0.05,
            coverage: CoverageTerm::AsDescribed,
        }
    }
}

impl CoherentMserParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`MserError::Param`] for `delta > 255`, `min_area == 0`, `min_area > max_area`, a
    /// non-finite `max_variation` or a `background` outside `[0, 1)`.
    pub fn validate(&self) -> Result<(), MserError> {
        let bad = |name, why: String| Err(MserError::Param { name, why });
        check_delta_and_areas(self.delta, self.min_area, self.max_area)?;
        if !self.max_variation.is_finite() {
            return bad(
                "max_variation",
                format!("{} is not finite", self.max_variation),
            );
        }
        if !(0.0..1.0).contains(&self.background) {
            return bad(
                "background",
                format!("{} is not in [0, 1)", self.background),
            );
        }
        Ok(())
    }
}

/// Quantises an opacity to 256 levels (clamped, NaN → 0).
fn quantise(a: f32) -> u8 {
    let a = if a.is_nan() { 0.0 } else { a.clamp(0.0, 1.0) };
    (a * 255.0).round() as u8
}

/// The modified MSER (module documentation) on one layer: `opacity` and `lines` are row-major
/// `width * height`. Returns bright regions (`bright = true`, `level` = threshold opacity
/// level, `variation` = γ) in tree order, pixels as sorted indices into the unpadded image.
///
/// # Errors
/// [`MserError`] on a length mismatch or invalid parameters. Empty or constant layers give no
/// regions.
pub fn mser_coherent(
    opacity: &[f32],
    lines: &[bool],
    width: usize,
    height: usize,
    p: &CoherentMserParams,
) -> Result<Vec<Region>, MserError> {
    p.validate()?;
    check_len("opacity", opacity.len(), width, height)?;
    check_len("lines", lines.len(), width, height)?;
    if opacity.is_empty() {
        return Ok(Vec::new());
    }
    let (pw, ph) = (width + 2, height + 2);
    check_len("padded opacity", pw * ph, pw, ph)?;
    // Eq. 4.10: lines at the layer's minimum opacity, then 256 levels, inverted for the flood
    // (which thresholds `≤`). The frame is never flooded; its value is irrelevant.
    // Levels within Δ of the top are merged into one: a solved layer's stroke interior sits at
    // α ≈ 1 with sub-level ripples, and a Δ window reaching past the top level would compare the
    // whole stroke with the few pixels that round to exactly 1 (γ ≈ 1, never stable).
    let top = 255u8.saturating_sub(p.delta.min(255) as u8);
    let level = |a: f32| quantise(a).min(top);
    let min = opacity.iter().map(|&a| level(a)).min().unwrap_or(0);
    let mut lv = vec![255u8; pw * ph];
    let mut line_pad = vec![false; pw * ph];
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            let q = if lines[i] { min } else { level(opacity[i]) };
            let j = (y + 1) * pw + x + 1;
            lv[j] = 255 - q;
            line_pad[j] = lines[i];
        }
    }
    let mut flood = Flood::new(pw, ph);
    let tree = flood.run(&lv, p.min_area);
    let n = tree.nodes.len();

    // |Q| and |∂S| per node, on demand (each costs O(|S|)).
    let mut stats: Vec<Option<(u32, u32)>> = vec![None; n];
    let mut in_s = vec![0u32; pw * ph];
    let mut seen = vec![0u32; pw * ph];
    let mut stamp = 0u32;
    let mut boundary = |i: u32, stats: &mut Vec<Option<(u32, u32)>>| -> (u32, u32) {
        if let Some(s) = stats[i as usize] {
            return s;
        }
        stamp += 1;
        tree.for_each_pixel(i, |px| in_s[px as usize] = stamp);
        let (mut q, mut b) = (0u32, 0u32);
        tree.for_each_pixel(i, |px| {
            let px = px as usize;
            for nb in [px + 1, px - 1, px + pw, px - pw] {
                if in_s[nb] != stamp && seen[nb] != stamp {
                    seen[nb] = stamp;
                    b += 1;
                    q += u32::from(line_pad[nb]);
                }
            }
        });
        stats[i as usize] = Some((q, b));
        (q, b)
    };

    // γ for every node that can be a candidate or its parent (size ≥ min_area).
    let mut gamma = vec![f32::MAX; n];
    for i in 0..n as u32 {
        let node = tree.nodes[i as usize];
        if node.size < p.min_area {
            continue;
        }
        let (h0, h1) = tree.delta_nodes(i, p.delta);
        let s_i = f64::from(node.size);
        let a = (f64::from(tree.nodes[h1 as usize].size) - f64::from(tree.nodes[h0 as usize].size))
            .abs()
            / s_i;
        let (q_i, b_i) = boundary(i, &mut stats);
        let (q_j, _) = boundary(h1, &mut stats);
        let (q_k, _) = boundary(h0, &mut stats);
        let b = (f64::from(q_j) - f64::from(q_k)).abs() / f64::from(q_i.max(1));
        let c = match p.coverage {
            CoverageTerm::AsDescribed => 1.0 - f64::from(q_i) / f64::from(b_i.max(1)),
            CoverageTerm::AsPrinted => -(1.0 - f64::from(q_i) / s_i).abs(),
        };
        gamma[i as usize] = (a + b + c) as f32;
    }

    let mut out = Vec::new();
    for (i, node) in tree.nodes.iter().enumerate() {
        let g = gamma[i];
        let level = 255 - node.val;
        if node.size < p.min_area
            || node.size > p.max_area
            || f64::from(g) > p.max_variation
            || f32::from(level) / 255.0 <= p.background
        {
            continue;
        }
        if tree.children(i as u32).any(|c| g > gamma[c as usize])
            || (node.parent != NONE && g >= gamma[node.parent as usize])
        {
            continue;
        }
        out.push(Region {
            pixels: unpad(&tree, i as u32, pw, width),
            level,
            variation: g,
            bright: true,
        });
    }
    Ok(out)
}

/// Pixels of node `i` as sorted indices into the unpadded `width`-wide image.
fn unpad(tree: &Tree<'_>, i: u32, pw: usize, width: usize) -> Vec<u32> {
    let mut v: Vec<u32> = tree
        .pixels(i)
        .into_iter()
        .map(|j| {
            let (y, x) = (j as usize / pw - 1, j as usize % pw - 1);
            (y * width + x) as u32
        })
        .collect();
    v.sort_unstable();
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mser::{MserParams, Polarity, mser};

    /// A synthetic layer: soft strokes (opacity blobs, 0.95 in the middle falling to ~0.45 at
    /// their rims) that touch each other, on a 0.01 background; the coherent lines run along
    /// every stroke's outline (the pixels where the nearest stroke changes, or the stroke ends).
    struct Layer {
        w: usize,
        h: usize,
        opacity: Vec<f32>,
        lines: Vec<bool>,
        /// Ground-truth stroke pixels (line pixels excluded).
        strokes: Vec<Vec<u32>>,
    }

    fn layer() -> Layer {
        let (w, h) = (120, 80);
        // Ellipses (cx, cy, rx, ry) that overlap pairwise.
        let blobs = [
            (30.0f32, 40.0f32, 24.0f32, 14.0f32),
            (62.0, 36.0, 16.0, 20.0),
            (94.0, 42.0, 20.0, 13.0),
        ];
        let mut owner = vec![usize::MAX; w * h];
        let mut opacity = vec![0.01f32; w * h];
        for y in 0..h {
            for x in 0..w {
                // The stroke whose normalised radius is smallest owns the pixel.
                let mut best = (f32::MAX, usize::MAX);
                for (k, &(cx, cy, rx, ry)) in blobs.iter().enumerate() {
                    let (dx, dy) = ((x as f32 - cx) / rx, (y as f32 - cy) / ry);
                    let r = (dx * dx + dy * dy).sqrt();
                    if r < best.0 {
                        best = (r, k);
                    }
                }
                if best.0 <= 1.0 {
                    owner[y * w + x] = best.1;
                    // Soft profile with a small ripple that breaks plain MSER into rings.
                    let ripple = 0.02 * (best.0 * 10.0).sin();
                    opacity[y * w + x] = 0.95 - 0.5 * best.0 + ripple;
                }
            }
        }
        let mut lines = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                let o = owner[y * w + x];
                if o == usize::MAX {
                    continue;
                }
                let differs = |xx: usize, yy: usize| owner[yy * w + xx] != o;
                if (x + 1 < w && differs(x + 1, y)) || (y + 1 < h && differs(x, y + 1)) {
                    lines[y * w + x] = true;
                }
                if (x > 0 && owner[y * w + x - 1] == usize::MAX)
                    || (y > 0 && owner[(y - 1) * w + x] == usize::MAX)
                {
                    lines[y * w + x] = true;
                }
            }
        }
        let strokes = (0..blobs.len())
            .map(|k| {
                (0..w * h)
                    .filter(|&i| owner[i] == k && !lines[i])
                    .map(|i| i as u32)
                    .collect()
            })
            .collect();
        Layer {
            w,
            h,
            opacity,
            lines,
            strokes,
        }
    }

    fn iou(a: &[u32], b: &[u32]) -> f64 {
        let (mut i, mut j, mut inter) = (0, 0, 0usize);
        while i < a.len() && j < b.len() {
            match a[i].cmp(&b[j]) {
                std::cmp::Ordering::Less => i += 1,
                std::cmp::Ordering::Greater => j += 1,
                std::cmp::Ordering::Equal => {
                    inter += 1;
                    i += 1;
                    j += 1;
                }
            }
        }
        inter as f64 / (a.len() + b.len() - inter) as f64
    }

    /// Regions overlapping each stroke (by more than half of the region's own pixels).
    fn regions_per_stroke(l: &Layer, regions: &[Region]) -> Vec<usize> {
        l.strokes
            .iter()
            .map(|s| {
                regions
                    .iter()
                    .filter(|r| {
                        let inside = r
                            .pixels
                            .iter()
                            .filter(|p| s.binary_search(p).is_ok())
                            .count();
                        2 * inside > r.pixels.len()
                    })
                    .count()
            })
            .collect()
    }

    #[test]
    fn one_region_per_stroke() {
        let l = layer();
        let r = mser_coherent(
            &l.opacity,
            &l.lines,
            l.w,
            l.h,
            &CoherentMserParams::default(),
        )
        .unwrap();
        assert_eq!(
            r.len(),
            l.strokes.len(),
            "{:?}",
            r.iter().map(|r| r.pixels.len()).collect::<Vec<_>>()
        );
        for s in &l.strokes {
            let best = r.iter().map(|r| iou(&r.pixels, s)).fold(0.0, f64::max);
            assert!(best > 0.8, "best IoU {best}");
        }
        assert_eq!(regions_per_stroke(&l, &r), vec![1; l.strokes.len()]);

        // Plain MSER (OpenCV semantics) on the same opacity over-segments: several nested
        // regions per stroke, or regions spanning strokes.
        let g: Vec<u8> = l.opacity.iter().map(|&a| quantise(a)).collect();
        let plain = mser(
            &g,
            l.w,
            l.h,
            &MserParams {
                polarity: Polarity::Bright,
                ..MserParams::default()
            },
        )
        .unwrap();
        let per = regions_per_stroke(&l, &plain);
        let over = per.iter().filter(|&&k| k != 1).count();
        let spanning = plain
            .iter()
            .filter(|r| {
                l.strokes
                    .iter()
                    .filter(|s| r.pixels.iter().any(|p| s.binary_search(p).is_ok()))
                    .count()
                    > 1
            })
            .count();
        eprintln!("plain MSER: regions per stroke {per:?}, {spanning} spanning several strokes");
        // The modified MSER over-segments no stroke (one region each, checked above).
        assert!(
            over > 0 && spanning > 0,
            "plain MSER: per stroke {per:?}, {spanning} spanning regions"
        );
    }

    #[test]
    fn printed_coverage_form_runs() {
        let l = layer();
        let p = CoherentMserParams {
            coverage: CoverageTerm::AsPrinted,
            ..CoherentMserParams::default()
        };
        let r = mser_coherent(&l.opacity, &l.lines, l.w, l.h, &p).unwrap();
        assert!(r.iter().all(|r| r.level as f32 / 255.0 > p.background));
    }

    #[test]
    fn degenerate_inputs() {
        let p = CoherentMserParams::default();
        assert!(mser_coherent(&[], &[], 0, 0, &p).unwrap().is_empty());
        assert!(
            mser_coherent(&[0.5], &[false], 1, 1, &p)
                .unwrap()
                .is_empty()
        );
        assert!(
            mser_coherent(&[f32::NAN; 4], &[true; 4], 2, 2, &p)
                .unwrap()
                .is_empty()
        );
        // A constant layer is a single region at its own level: background when near zero.
        assert!(
            mser_coherent(&vec![0.0; 400], &vec![false; 400], 20, 20, &p)
                .unwrap()
                .is_empty()
        );
        assert!(matches!(
            mser_coherent(&[0.5; 4], &[false; 3], 2, 2, &p),
            Err(MserError::Length { what: "lines", .. })
        ));
        for bad in [
            CoherentMserParams {
                background: 1.5,
                ..p.clone()
            },
            CoherentMserParams {
                min_area: 0,
                ..p.clone()
            },
            CoherentMserParams {
                max_variation: f64::INFINITY,
                ..p.clone()
            },
        ] {
            assert!(matches!(
                mser_coherent(&[0.5; 4], &[false; 4], 2, 2, &bad),
                Err(MserError::Param { .. })
            ));
        }
    }
}
