//! Whole strokes from one layer's opacity: seeds that split the strokes of a layer where they
//! touch, grown to the stroke's boundary.
//!
//! The thesis takes each maximally stable region of a layer's opacity as a stroke (§4.2.2). A
//! stable region is a stroke's *core*: measured on layered paintings with known strokes, the
//! most stable level of a soft stroke sits well inside it (a region covers 10–30 % of its true
//! stroke), and nested or side-by-side stable regions cut one stroke into slivers. Here the
//! component tree of the opacity is used for what it is good at — telling where two strokes of
//! one layer meet — and the stroke's extent comes from the opacity itself:
//!
//! 1. **Seeds** ([`persistence_seeds`]). The opacity `α'` (Eq. 4.10's: coherent-line pixels at
//!    the layer's minimum when lines are given) is flooded from its maxima downwards to the
//!    extent level `τ` (the union–find form of the component tree, 4-connected). When two
//!    components meet at level `g` and *both* are significant — at least `seed_area` pixels and
//!    a peak at least `persistence` above `g` (their *dynamics*, the depth of the opacity valley
//!    between them) — they are two strokes, and each becomes a seed as it is at that moment.
//!    A component that is never split off is one seed (if at least `isolated_area` large).
//!    Shallow valleys (bristle streaks, the opacity ripple along a stroke) do not split; the
//!    valley where two soft strokes meet, or a coherent line closing off a region, does.
//! 2. **Extent** ([`grow_to_extent`]). Every pixel of the layer with `α > τ` (the stroke's
//!    pixel set, default τ = 0.5) goes to a seed by a marker-controlled watershed: pixels are
//!    taken in order of decreasing `α'` and join the seed that reaches them first, so the
//!    boundary between two strokes lies in the valley (or on the coherent line) between them.
//!    Pixels of the extent that no seed reaches (a component without a seed) form strokes of
//!    their own. Then the soft rim (`soft < α ≤ τ`, at most `rim` away) joins the stroke next
//!    to it, so the stroke's soft alpha reaches its full soft extent.
//!
//! Everything is measured in opacity or in fractions of the image, never in pixels, so that the
//! same painting at 256 and 512 px gives the same strokes.

use relievo_nodes_image::raster::find_root;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, VecDeque};

/// A priority-queue entry: higher opacity first, then first pushed first (deterministic).
#[derive(Clone, Copy, PartialEq, Eq)]
struct Entry {
    key: u32,
    seq: u64,
    pixel: u32,
    label: u32,
}

impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        self.key.cmp(&o.key).then(o.seq.cmp(&self.seq))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// An opacity as a totally ordered key (NaN and negatives → 0, above 1 → 1).
fn key(a: f32) -> u32 {
    let a = if a.is_nan() { 0.0 } else { a.clamp(0.0, 1.0) };
    (f64::from(a) * f64::from(1u32 << 24)).round() as u32
}

fn neighbours4(p: usize, w: usize, h: usize) -> impl Iterator<Item = usize> {
    let (x, y) = (p % w, p / w);
    [
        (x > 0).then(|| p - 1),
        (x + 1 < w).then(|| p + 1),
        (y > 0).then(|| p - w),
        (y + 1 < h).then(|| p + w),
    ]
    .into_iter()
    .flatten()
}

fn neighbours8(p: usize, w: usize, h: usize) -> impl Iterator<Item = usize> {
    let (x, y) = ((p % w) as isize, (p / w) as isize);
    (-1..=1isize)
        .flat_map(move |dy| (-1..=1isize).map(move |dx| (dx, dy)))
        .filter(|&d| d != (0, 0))
        .filter_map(move |(dx, dy)| {
            let (nx, ny) = (x + dx, y + dy);
            (nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h)
                .then(|| ny as usize * w + nx as usize)
        })
}

/// Parameters of [`persistence_seeds`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeedParams {
    /// The extent level τ: only pixels with `α' > τ` take part.
    pub extent: f32,
    /// Least depth of the opacity valley between two strokes of one layer, in opacity.
    pub persistence: f32,
    /// Least size of a seed, in pixels.
    pub seed_area: usize,
    /// Least size, in pixels, of a component that is never split off (one that neither valley
    /// nor line ever joins to another) to be a seed of its own; smaller ones are left to the
    /// watershed, which gives them to the stroke next to them. 0: every such component is a
    /// seed. An edge map's lines at the layer's minimum close off small pockets (bristle marks,
    /// the part of a stroke under a crossing one) that are no strokes.
    pub isolated_area: usize,
}

/// Opacity with the coherent lines at the layer's minimum (Eq. 4.10), or the opacity itself.
#[must_use]
pub fn with_lines(alpha: &[f32], lines: Option<&[bool]>) -> Vec<f32> {
    let clean = |a: f32| if a.is_nan() { 0.0 } else { a.clamp(0.0, 1.0) };
    let Some(lines) = lines else {
        return alpha.iter().map(|&a| clean(a)).collect();
    };
    let min = alpha.iter().map(|&a| clean(a)).fold(1.0f32, f32::min);
    alpha
        .iter()
        .zip(lines)
        .map(|(&a, &l)| if l { min } else { clean(a) })
        .collect()
}

/// What shows of the bottom layer (0) at each pixel: `∏_{j≥1} (1 − α_j)` over the layers above
/// it (Eq. 4.2's weight of the bottom colour). `alphas` holds the `m` upper layers' opacities
/// per pixel, pixel-major (`LayerStack::alphas`).
#[must_use]
pub fn bottom_visible(alphas: &[f32], m: usize) -> Vec<f32> {
    if m == 0 {
        return vec![1.0; alphas.len()];
    }
    alphas
        .chunks_exact(m)
        .map(|a| a.iter().map(|&v| 1.0 - v.clamp(0.0, 1.0)).product())
        .collect()
}

/// Whether the bottom layer is the ground (paper or canvas, never a stroke): it shows above
/// `level` on at least `share` of the pixels. Paper shows around the strokes written on it; a
/// bottom layer that shows on less was painted over, and what shows of it are brush strokes
/// (a Hertzmann-style painting's first layer covers the canvas: its colour becomes the
/// bottom layer). `share` 0: always the ground (the thesis).
#[must_use]
pub fn bottom_is_ground(visible: &[f32], level: f32, share: f64) -> bool {
    let shown = visible.iter().filter(|&&v| v > level).count();
    shown as f64 >= share * visible.len() as f64
}

/// The seeds of one layer (module documentation, step 1): sorted pixel lists, disjoint, in a
/// deterministic order. `alpha` is `α'` (see [`with_lines`]), row-major `w × h`.
#[must_use]
pub fn persistence_seeds(alpha: &[f32], w: usize, h: usize, p: &SeedParams) -> Vec<Vec<u32>> {
    let n = w * h;
    debug_assert_eq!(alpha.len(), n);
    let tau = key(p.extent);
    let hk = key(p.persistence);
    let mut order: Vec<u32> = (0..n as u32)
        .filter(|&q| key(alpha[q as usize]) > tau)
        .collect();
    order.sort_by(|&a, &b| {
        key(alpha[b as usize])
            .cmp(&key(alpha[a as usize]))
            .then(a.cmp(&b))
    });
    // Union–find with per-root area, peak, "already split" flag and pixel list.
    const NIL: u32 = u32::MAX;
    let mut parent = vec![NIL; n];
    let mut area = vec![0u32; n];
    let mut peak = vec![0u32; n];
    let mut split = vec![false; n];
    let mut head = vec![NIL; n];
    let mut tail = vec![NIL; n];
    let mut next = vec![NIL; n];
    let collect_list = |head: &[u32], next: &[u32], r: u32| {
        let mut v = Vec::new();
        let mut q = head[r as usize];
        while q != NIL {
            v.push(q);
            q = next[q as usize];
        }
        v.sort_unstable();
        v
    };
    let mut seeds: Vec<Vec<u32>> = Vec::new();
    for &q in &order {
        let qi = q as usize;
        let g = key(alpha[qi]);
        parent[qi] = q;
        area[qi] = 1;
        peak[qi] = g;
        head[qi] = q;
        tail[qi] = q;
        for nb in neighbours4(qi, w, h) {
            if parent[nb] == NIL {
                continue;
            }
            let (a, b) = (find_root(&mut parent, nb as u32), find_root(&mut parent, q));
            if a == b {
                continue;
            }
            let sig = |r: u32| {
                let r = r as usize;
                split[r] || (area[r] as usize >= p.seed_area && peak[r].saturating_sub(g) >= hk)
            };
            let (sa, sb) = (sig(a), sig(b));
            if sa && sb {
                for r in [a, b] {
                    if !split[r as usize] {
                        seeds.push(collect_list(&head, &next, r));
                    }
                }
            }
            // Union by area (ties: the smaller index becomes the root), lists concatenated.
            let (big, small) = if (area[a as usize], b) > (area[b as usize], a) {
                (a, b)
            } else {
                (b, a)
            };
            let (bi, si) = (big as usize, small as usize);
            parent[si] = big;
            next[tail[bi] as usize] = head[si];
            tail[bi] = tail[si];
            area[bi] += area[si];
            peak[bi] = peak[bi].max(peak[si]);
            split[bi] = (sa && sb) || split[bi] || split[si];
        }
    }
    for &q in &order {
        let qi = q as usize;
        if parent[qi] == q && !split[qi] && area[qi] as usize >= p.isolated_area {
            seeds.push(collect_list(&head, &next, q));
        }
    }
    seeds.sort_by(|a, b| a.first().cmp(&b.first()));
    seeds
}

/// Parameters of [`grow_to_extent`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtentParams {
    /// The extent level τ: a stroke's pixel set is where its layer's opacity exceeds it.
    pub extent: f32,
    /// The soft rim goes down to this opacity (`soft < α ≤ τ`); `≥ extent` turns it off.
    pub soft: f32,
    /// The soft rim reaches at most this many pixels (4-connected steps) beyond the extent.
    pub rim: usize,
}

/// A stroke of one layer: its pixel set (`α > τ`) and its soft rim, both sorted.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LayerStroke {
    /// Pixels with opacity above the extent level.
    pub hard: Vec<u32>,
    /// Rim pixels (`soft < α ≤ τ`) next to it.
    pub rim: Vec<u32>,
}

/// Grows `seeds` over the layer's extent (module documentation, step 2). `alpha` is the layer's
/// opacity, `flood` the order of the watershed (`α'` of [`with_lines`], or `alpha` itself).
/// Returns one stroke per seed that reached any pixel (in seed order), then one per component
/// of the extent that no seed reached (8-connected, in scan order).
#[must_use]
pub fn grow_to_extent(
    alpha: &[f32],
    flood: &[f32],
    seeds: &[Vec<u32>],
    w: usize,
    h: usize,
    p: &ExtentParams,
) -> Vec<LayerStroke> {
    let n = w * h;
    debug_assert!(alpha.len() == n && flood.len() == n);
    let in_extent = |q: usize| alpha[q] > p.extent;
    const NONE: u32 = u32::MAX;
    let mut label = vec![NONE; n];
    let mut heap = BinaryHeap::new();
    let mut seq = 0u64;
    for (k, s) in seeds.iter().enumerate() {
        for &q in s {
            let q = q as usize;
            if q < n && in_extent(q) && label[q] == NONE {
                heap.push(Entry {
                    key: key(flood[q]).saturating_add(1 << 25),
                    seq,
                    pixel: q as u32,
                    label: k as u32,
                });
                seq += 1;
            }
        }
    }
    while let Some(e) = heap.pop() {
        let q = e.pixel as usize;
        if label[q] != NONE {
            continue;
        }
        label[q] = e.label;
        for nb in neighbours4(q, w, h) {
            if label[nb] == NONE && in_extent(nb) {
                heap.push(Entry {
                    key: key(flood[nb]),
                    seq,
                    pixel: nb as u32,
                    label: e.label,
                });
                seq += 1;
            }
        }
    }
    // Components of the extent that no seed reached.
    let mut next_label = seeds.len() as u32;
    let mut stack = Vec::new();
    for start in 0..n {
        if !in_extent(start) || label[start] != NONE {
            continue;
        }
        label[start] = next_label;
        stack.push(start);
        while let Some(q) = stack.pop() {
            for nb in neighbours8(q, w, h) {
                if in_extent(nb) && label[nb] == NONE {
                    label[nb] = next_label;
                    stack.push(nb);
                }
            }
        }
        next_label += 1;
    }
    // The soft rim: breadth-first from the extent, at most `rim` steps, nearest stroke first.
    let mut rim_label = vec![NONE; n];
    if p.soft < p.extent && p.rim > 0 {
        let mut dist = vec![u32::MAX; n];
        let mut queue = VecDeque::new();
        for q in 0..n {
            if label[q] != NONE {
                dist[q] = 0;
                queue.push_back(q);
            }
        }
        while let Some(q) = queue.pop_front() {
            let d = dist[q];
            if d as usize >= p.rim {
                continue;
            }
            let l = if label[q] != NONE {
                label[q]
            } else {
                rim_label[q]
            };
            for nb in neighbours4(q, w, h) {
                if dist[nb] == u32::MAX && alpha[nb] > p.soft && !in_extent(nb) {
                    dist[nb] = d + 1;
                    rim_label[nb] = l;
                    queue.push_back(nb);
                }
            }
        }
    }
    let mut out = vec![
        LayerStroke {
            hard: Vec::new(),
            rim: Vec::new(),
        };
        next_label as usize
    ];
    for q in 0..n {
        if label[q] != NONE {
            out[label[q] as usize].hard.push(q as u32);
        } else if rim_label[q] != NONE {
            out[rim_label[q] as usize].rim.push(q as u32);
        }
    }
    out.retain(|s| !s.hard.is_empty());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two soft discs of one layer that touch: opacity 0.9 in the middle, falling to 0.55 where
    /// they meet (a valley of 0.35), on a 0.02 background.
    fn two_discs(side: usize) -> Vec<f32> {
        let s = side as f32;
        let mut a = vec![0.02f32; side * side];
        for y in 0..side {
            for x in 0..side {
                let (u, v) = ((x as f32 + 0.5) / s, (y as f32 + 0.5) / s);
                let r1 = ((u - 0.3).powi(2) + (v - 0.5).powi(2)).sqrt() / 0.2;
                let r2 = ((u - 0.7).powi(2) + (v - 0.5).powi(2)).sqrt() / 0.2;
                let r = r1.min(r2);
                if r < 1.1 {
                    a[y * side + x] = (0.9 - 0.35 * r * r).max(0.02);
                }
            }
        }
        a
    }

    fn params(side: usize) -> (SeedParams, ExtentParams) {
        (
            SeedParams {
                extent: 0.5,
                persistence: 0.15,
                seed_area: side * side / 2000,
                isolated_area: 0,
            },
            ExtentParams {
                extent: 0.5,
                soft: 0.1,
                rim: side / 50,
            },
        )
    }

    #[test]
    fn touching_strokes_of_one_layer_are_split_in_their_valley() {
        for side in [64, 128, 256] {
            let a = two_discs(side);
            let (sp, ep) = params(side);
            let seeds = persistence_seeds(&a, side, side, &sp);
            assert_eq!(seeds.len(), 2, "{side} px");
            let strokes = grow_to_extent(&a, &a, &seeds, side, side, &ep);
            assert_eq!(strokes.len(), 2);
            // Every extent pixel is in exactly one stroke, and the split is at x = side/2.
            let extent = a.iter().filter(|&&v| v > 0.5).count();
            assert_eq!(strokes[0].hard.len() + strokes[1].hard.len(), extent);
            for s in &strokes {
                let xs: Vec<usize> = s.hard.iter().map(|&q| q as usize % side).collect();
                let left = xs.iter().all(|&x| x < side / 2 + 1);
                let right = xs.iter().all(|&x| x + 1 >= side / 2);
                assert!(left || right, "{side} px: a stroke crosses the valley");
                assert!(!s.rim.is_empty());
            }
        }
    }

    #[test]
    fn a_shallow_ripple_does_not_split_a_stroke() {
        let side = 96;
        let mut a = vec![0.0f32; side * side];
        for y in 30..60 {
            for x in 10..86 {
                // Bristle streaks across: ±0.05 ripple on 0.85.
                a[y * side + x] = 0.85 + 0.05 * ((y as f32) * 1.3).sin();
            }
        }
        let (sp, ep) = params(side);
        let seeds = persistence_seeds(&a, side, side, &sp);
        assert_eq!(seeds.len(), 1);
        let strokes = grow_to_extent(&a, &a, &seeds, side, side, &ep);
        assert_eq!(strokes.len(), 1);
        assert_eq!(strokes[0].hard.len(), 30 * 76);
    }

    #[test]
    fn a_small_pocket_closed_off_by_lines_is_no_seed_of_its_own() {
        // A flat layer with a small square pocket closed off by a line ring: every component
        // is a seed by default; with `isolated_area` above the pocket it is none, and the
        // growth gives it to the stroke around it.
        let side = 64;
        let a: Vec<f32> = (0..side * side)
            .map(|q| {
                let (x, y) = (q % side, q / side);
                if (4..60).contains(&x) && (4..60).contains(&y) {
                    0.9
                } else {
                    0.0
                }
            })
            .collect();
        let ring = |x: usize, y: usize| {
            (20..=26).contains(&x)
                && (20..=26).contains(&y)
                && (x == 20 || x == 26 || y == 20 || y == 26)
        };
        let lines: Vec<bool> = (0..side * side).map(|q| ring(q % side, q / side)).collect();
        let flood = with_lines(&a, Some(&lines));
        let (mut sp, ep) = params(side);
        sp.seed_area = 4;
        let seeds = persistence_seeds(&flood, side, side, &sp);
        assert_eq!(seeds.len(), 2, "outside and the 5 x 5 pocket");
        sp.isolated_area = 26;
        let seeds = persistence_seeds(&flood, side, side, &sp);
        assert_eq!(seeds.len(), 1);
        let strokes = grow_to_extent(&a, &flood, &seeds, side, side, &ep);
        assert_eq!(strokes.len(), 1, "the pocket joined the stroke around it");
        assert_eq!(strokes[0].hard.len(), 56 * 56);
    }

    #[test]
    fn a_coherent_line_at_the_minimum_splits_a_flat_layer() {
        let side = 64;
        let mut a = vec![0.0f32; side * side];
        let mut lines = vec![false; side * side];
        for y in 10..50 {
            for x in 5..60 {
                a[y * side + x] = 0.9;
            }
            lines[y * side + 32] = true;
        }
        let (sp, ep) = params(side);
        let flood = with_lines(&a, Some(&lines));
        let seeds = persistence_seeds(&flood, side, side, &sp);
        assert_eq!(seeds.len(), 2);
        let strokes = grow_to_extent(&a, &flood, &seeds, side, side, &ep);
        // The line pixels themselves join one side; both halves are whole.
        assert_eq!(strokes.len(), 2);
        let total: usize = strokes.iter().map(|s| s.hard.len()).sum();
        assert_eq!(total, 40 * 55);
        // Without the line it is one stroke.
        let seeds = persistence_seeds(&a, side, side, &sp);
        assert_eq!(seeds.len(), 1);
    }

    #[test]
    fn components_without_a_seed_are_strokes_too() {
        let side = 32;
        let mut a = vec![0.0f32; side * side];
        for y in 4..8 {
            for x in 4..8 {
                a[y * side + x] = 0.8;
            }
        }
        let strokes = grow_to_extent(&a, &a, &[], side, side, &params(side).1);
        assert_eq!(strokes.len(), 1);
        assert_eq!(strokes[0].hard.len(), 16);
    }
}
