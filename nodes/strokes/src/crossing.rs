//! Splitting strokes of one layer that cross: the medial axis of a region, cut at its
//! junctions and joined again by good continuation.
//!
//! Strokes of one colour that cross (a character written in one ink) form one region of their
//! layer, and no opacity valley separates them: the crossing is, if anything, more opaque than
//! either stroke. What does separate them is their direction: a brush stroke goes straight on
//! through a crossing, so the arms of a crossing pair up by continuation. For one region:
//!
//! 1. its **medial axis**: the Zhang–Suen thinning of the region, with the Euclidean distance
//!    to the region's outside as the local half width `r`;
//! 2. its **graph**: junctions (axis pixels with three or more axis neighbours, grouped when
//!    they touch), ends, and the branches between them; branches that end free and are
//!    shorter than `spur × r` at their junction (ragged edges, stroke corners) are pruned, and
//!    the pruning repeats until no such spur is left;
//! 3. at every junction, the **directions** of its branches (from the junction to the branch
//!    point `reach × r` away along it), and the branches **paired** greedily, straightest
//!    first, while two go on within `max_bend` of a straight line;
//! 4. **strokes**: the chains of paired branches. Each is painted back from its axis (a disc of
//!    radius `r + 0.5` at every axis pixel, the junction pixels of a chain included), so two
//!    crossing strokes both keep their crossing (the true strokes are amodal), and region
//!    pixels no disc covers go to the nearest stroke.
//!
//! A region whose chains are all one is returned unchanged.

use relievo_nodes_image::raster::{Grid, distance_transform, find_root};
use std::collections::VecDeque;

/// Parameters of [`split_crossings`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossingParams {
    /// A free branch shorter than this many local half widths is a spur and is pruned.
    pub spur: f32,
    /// Branch directions are measured this many local half widths from the junction.
    pub reach: f32,
    /// Two branches go on through a junction when they bend by at most this (degrees).
    pub max_bend: f32,
    /// A chain shorter than this many half widths does not become a stroke of its own (it
    /// stays with the stroke next to it).
    pub min_length: f32,
    /// Nor does a chain shorter than this many pixels (the node sets it from the painting's
    /// size: brush fibres at a stroke's end are short, strokes are not).
    pub min_pixels: f32,
}

impl Default for CrossingParams {
    fn default() -> Self {
        CrossingParams {
            spur: 1.5,
            reach: 2.5,
            max_bend: 40.0,
            min_length: 3.0,
            min_pixels: 0.0,
        }
    }
}

/// A binary region cropped to its bounding box plus a 1-pixel frame (also the shape split's
/// working frame, [`crate::shape`]).
pub(crate) struct Crop {
    x0: usize,
    y0: usize,
    /// Width of the crop, frame included.
    pub(crate) w: usize,
    /// Height of the crop, frame included.
    pub(crate) h: usize,
    /// The region's pixels in the crop.
    pub(crate) mask: Vec<bool>,
}

impl Crop {
    /// The region `pixels` (indices of a `width`-wide image, not empty) in its frame.
    pub(crate) fn new(pixels: &[u32], width: usize) -> Crop {
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        for &q in pixels {
            let (x, y) = (q as usize % width, q as usize / width);
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
        // One pixel of frame on every side: local (1, 1) is image (x0, y0).
        let (w, h) = (x1 - x0 + 3, y1 - y0 + 3);
        let mut mask = vec![false; w * h];
        for &q in pixels {
            let (x, y) = (q as usize % width, q as usize / width);
            mask[(y - y0 + 1) * w + (x - x0 + 1)] = true;
        }
        Crop { x0, y0, w, h, mask }
    }

    /// The image's index `q` (a pixel inside the crop) as an index of the crop.
    pub(crate) fn to_local(&self, q: u32, width: usize) -> usize {
        (q as usize / width - self.y0 + 1) * self.w + (q as usize % width - self.x0 + 1)
    }

    /// The crop's index `i` as an index of the `width`-wide image.
    pub(crate) fn to_image(&self, i: usize, width: usize) -> u32 {
        let (x, y) = (i % self.w, i / self.w);
        ((y - 1 + self.y0) * width + (x - 1 + self.x0)) as u32
    }
}

/// The 8 neighbours of an interior pixel, clockwise from north (Zhang–Suen's P2..P9).
fn ring(i: usize, w: usize) -> [usize; 8] {
    [
        i - w,
        i - w + 1,
        i + 1,
        i + w + 1,
        i + w,
        i + w - 1,
        i - 1,
        i - w - 1,
    ]
}

/// Zhang–Suen thinning (1984) of a mask with a false frame.
fn thin(mask: &[bool], w: usize, h: usize) -> Vec<bool> {
    let mut m = mask.to_vec();
    let mut del = Vec::new();
    loop {
        let mut changed = false;
        for pass in 0..2 {
            del.clear();
            for y in 1..h - 1 {
                for x in 1..w - 1 {
                    let i = y * w + x;
                    if !m[i] {
                        continue;
                    }
                    let p = ring(i, w).map(|j| m[j]);
                    let b = p.iter().filter(|&&v| v).count();
                    if !(2..=6).contains(&b) {
                        continue;
                    }
                    let a = (0..8).filter(|&k| !p[k] && p[(k + 1) % 8]).count();
                    if a != 1 {
                        continue;
                    }
                    let (p2, p4, p6, p8) = (p[0], p[2], p[4], p[6]);
                    // Zhang–Suen's conditions: P2·P4·P6 = 0 and P4·P6·P8 = 0 (first pass),
                    // P2·P4·P8 = 0 and P2·P6·P8 = 0 (second pass); P4 = 0 or P6 = 0 or
                    // P2 = P8 = 0 is the same, written out.
                    let ok = if pass == 0 {
                        !(p4 && p6) || (!p2 && !p8)
                    } else {
                        !(p2 && p8) || (!p4 && !p6)
                    };
                    if ok {
                        del.push(i);
                    }
                }
            }
            for &i in &del {
                m[i] = false;
            }
            changed |= !del.is_empty();
        }
        if !changed {
            return m;
        }
    }
}

/// Euclidean distance of every mask pixel to the nearest non-mask pixel (exact: the raster
/// toolkit's [`distance_transform`], Felzenszwalb & Huttenlocher). The crops have a false
/// frame, so there is always such a pixel.
fn distance(mask: &[bool], w: usize, h: usize) -> Vec<f32> {
    let outside: Vec<bool> = mask.iter().map(|&m| !m).collect();
    let outside = Grid::new(&outside, w, h).expect("mask is w x h");
    distance_transform(outside)
        .iter()
        .map(|&d| (d as f64).sqrt() as f32)
        .collect()
}

/// A branch of the axis: its pixels from one end to the other, and the nodes at its ends
/// (`None`: a free end).
#[derive(Clone, Debug)]
struct Branch {
    pixels: Vec<usize>,
    ends: [Option<usize>; 2],
}

/// The axis graph: junction nodes (their pixels) and branches.
struct Graph {
    nodes: Vec<Vec<usize>>,
    branches: Vec<Branch>,
}

fn axis_degree(axis: &[bool], i: usize, w: usize) -> usize {
    ring(i, w).iter().filter(|&&j| axis[j]).count()
}

/// Builds the graph of an axis (a thinned mask with a false frame).
fn graph(axis: &[bool], w: usize, h: usize) -> Graph {
    let n = w * h;
    let mut node_of = vec![usize::MAX; n];
    let mut nodes: Vec<Vec<usize>> = Vec::new();
    for i in 0..n {
        if !axis[i] || node_of[i] != usize::MAX || axis_degree(axis, i, w) < 3 {
            continue;
        }
        // A junction cluster: touching pixels of degree ≥ 3.
        let id = nodes.len();
        let mut c = vec![i];
        node_of[i] = id;
        let mut k = 0;
        while k < c.len() {
            let p = c[k];
            k += 1;
            for j in ring(p, w) {
                if axis[j] && node_of[j] == usize::MAX && axis_degree(axis, j, w) >= 3 {
                    node_of[j] = id;
                    c.push(j);
                }
            }
        }
        nodes.push(c);
    }
    let mut used = vec![false; n];
    let mut branches = Vec::new();
    // Walks from `start` (a non-node axis pixel next to `from`) until a node or a free end.
    let walk = |start: usize, from: Option<usize>, used: &mut Vec<bool>| -> Branch {
        let mut pixels = vec![start];
        used[start] = true;
        let mut prev = usize::MAX;
        let mut cur = start;
        loop {
            let mut next = None;
            let mut end_node = None;
            for j in ring(cur, w) {
                if !axis[j] || j == prev {
                    continue;
                }
                if node_of[j] != usize::MAX {
                    // Do not end at the node we came from on the first step.
                    if pixels.len() == 1 && Some(node_of[j]) == from {
                        continue;
                    }
                    end_node = Some(node_of[j]);
                } else if !used[j] && next.is_none() {
                    next = Some(j);
                }
            }
            if let Some(j) = next {
                used[j] = true;
                pixels.push(j);
                prev = cur;
                cur = j;
                continue;
            }
            return Branch {
                pixels,
                ends: [from, end_node],
            };
        }
    };
    for (id, c) in nodes.iter().enumerate() {
        for &p in c {
            for j in ring(p, w) {
                if axis[j] && node_of[j] == usize::MAX && !used[j] {
                    branches.push(walk(j, Some(id), &mut used));
                }
            }
        }
    }
    // Pieces without junctions: walk from a free end (or anywhere on a loop).
    for i in 0..n {
        if axis[i] && node_of[i] == usize::MAX && !used[i] && axis_degree(axis, i, w) <= 1 {
            branches.push(walk(i, None, &mut used));
        }
    }
    for i in 0..n {
        if axis[i] && node_of[i] == usize::MAX && !used[i] {
            branches.push(walk(i, None, &mut used));
        }
    }
    // Two nodes that touch each other directly leave no branch between them: fine, they are
    // one crossing to the pairing below only if merged, which the clustering already does.
    let _ = h;
    Graph { nodes, branches }
}

/// Splits one region (sorted pixel indices into a `width`-wide image) into the strokes that
/// cross in it (module documentation). Returns the strokes' pixel sets, sorted; they may
/// overlap at crossings. A region that does not split is returned as the only element.
#[must_use]
pub fn split_crossings(pixels: &[u32], width: usize, p: &CrossingParams) -> Vec<Vec<u32>> {
    if pixels.len() < 16 {
        return vec![pixels.to_vec()];
    }
    let crop = Crop::new(pixels, width);
    let (w, h) = (crop.w, crop.h);
    let dist = distance(&crop.mask, w, h);
    let mut axis = thin(&crop.mask, w, h);
    // Prune spurs until none is left.
    let mut g = graph(&axis, w, h);
    for _ in 0..32 {
        let mut pruned = false;
        for b in &g.branches {
            let free = b.ends.iter().filter(|e| e.is_none()).count();
            if free != 1 {
                continue;
            }
            let node = b.ends.iter().flatten().next().copied();
            let r = node.map_or(1.0, |k| {
                g.nodes[k].iter().map(|&q| dist[q]).fold(1.0f32, f32::max)
            });
            if (b.pixels.len() as f32) < p.spur * r {
                for &q in &b.pixels {
                    axis[q] = false;
                }
                pruned = true;
            }
        }
        if !pruned {
            break;
        }
        // Pruning can leave a junction pixel with a dangling neighbour; thin again.
        axis = thin(&axis, w, h);
        g = graph(&axis, w, h);
    }
    if g.nodes.is_empty() {
        return vec![pixels.to_vec()];
    }
    // Pair branches at every node by continuation.
    let nb = g.branches.len();
    let mut parent: Vec<usize> = (0..nb).collect();
    let cos_max = (180.0 - p.max_bend).to_radians().cos();
    for (k, node) in g.nodes.iter().enumerate() {
        let (cx, cy) = {
            let (sx, sy) = node.iter().fold((0.0f32, 0.0f32), |(a, b), &q| {
                (a + (q % w) as f32, b + (q / w) as f32)
            });
            (sx / node.len() as f32, sy / node.len() as f32)
        };
        let r = node.iter().map(|&q| dist[q]).fold(1.0f32, f32::max);
        let reach = (p.reach * r).max(2.0) as usize;
        // (branch, direction) for every branch end at this node.
        let mut dirs: Vec<(usize, [f32; 2])> = Vec::new();
        for (bi, b) in g.branches.iter().enumerate() {
            for side in 0..2 {
                if b.ends[side] != Some(k) {
                    continue;
                }
                let len = b.pixels.len();
                let at = if side == 0 {
                    b.pixels[reach.min(len - 1)]
                } else {
                    b.pixels[len - 1 - reach.min(len - 1)]
                };
                let (dx, dy) = ((at % w) as f32 - cx, (at / w) as f32 - cy);
                let l = (dx * dx + dy * dy).sqrt().max(1e-6);
                dirs.push((bi, [dx / l, dy / l]));
            }
        }
        let mut pairs: Vec<(f32, usize, usize)> = Vec::new();
        for i in 0..dirs.len() {
            for j in i + 1..dirs.len() {
                if dirs[i].0 == dirs[j].0 {
                    continue;
                }
                let c = dirs[i].1[0] * dirs[j].1[0] + dirs[i].1[1] * dirs[j].1[1];
                if c <= cos_max {
                    pairs.push((c, i, j));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut taken = vec![false; dirs.len()];
        for (_, i, j) in pairs {
            if taken[i] || taken[j] {
                continue;
            }
            taken[i] = true;
            taken[j] = true;
            let (a, b) = (
                find_root(&mut parent, dirs[i].0),
                find_root(&mut parent, dirs[j].0),
            );
            parent[a.max(b)] = a.min(b);
        }
    }
    // Chains: groups of branches with their axis pixels (junction pixels included).
    let mut group_of = vec![usize::MAX; nb];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for bi in 0..nb {
        let r = find_root(&mut parent, bi);
        if group_of[r] == usize::MAX {
            group_of[r] = groups.len();
            groups.push(Vec::new());
        }
        group_of[bi] = group_of[r];
        groups[group_of[r]].push(bi);
    }
    let mut chains: Vec<Vec<usize>> = groups
        .iter()
        .map(|bs| {
            let mut px: Vec<usize> = Vec::new();
            for &bi in bs {
                px.extend_from_slice(&g.branches[bi].pixels);
                for e in g.branches[bi].ends.iter().flatten() {
                    px.extend_from_slice(&g.nodes[*e]);
                }
            }
            px.sort_unstable();
            px.dedup();
            px
        })
        .collect();
    // Short chains (what pruning left of a blob's corners) are not strokes.
    let mean_r = |c: &[usize]| c.iter().map(|&q| dist[q]).sum::<f32>() / c.len().max(1) as f32;
    chains.retain(|c| {
        let len = c.len() as f32;
        len >= p.min_length * mean_r(c).max(1.0) && len >= p.min_pixels
    });
    if chains.len() < 2 {
        return vec![pixels.to_vec()];
    }
    // Paint each chain back from its axis.
    let n = w * h;
    let mut cover: Vec<Vec<bool>> = vec![vec![false; n]; chains.len()];
    for (ci, c) in chains.iter().enumerate() {
        for &q in c {
            let r = dist[q] + 0.5;
            let ri = r.ceil() as isize;
            let (qx, qy) = ((q % w) as isize, (q / w) as isize);
            for dy in -ri..=ri {
                for dx in -ri..=ri {
                    if (dx * dx + dy * dy) as f32 > r * r {
                        continue;
                    }
                    let (x, y) = (qx + dx, qy + dy);
                    if x < 0 || y < 0 || x as usize >= w || y as usize >= h {
                        continue;
                    }
                    let j = y as usize * w + x as usize;
                    if crop.mask[j] {
                        cover[ci][j] = true;
                    }
                }
            }
        }
    }
    // Pixels no disc covers: to the nearest chain, breadth-first inside the region.
    let mut owner = vec![usize::MAX; n];
    let mut queue = VecDeque::new();
    for j in 0..n {
        if let Some(ci) = (0..chains.len()).find(|&ci| cover[ci][j]) {
            owner[j] = ci;
            queue.push_back(j);
        }
    }
    while let Some(j) = queue.pop_front() {
        for k in [j - w, j + w, j - 1, j + 1] {
            if crop.mask[k] && owner[k] == usize::MAX {
                owner[k] = owner[j];
                cover[owner[j]][k] = true;
                queue.push_back(k);
            }
        }
    }
    let mut out: Vec<Vec<u32>> = cover
        .iter()
        .map(|c| {
            let mut v: Vec<u32> = (0..n)
                .filter(|&j| c[j])
                .map(|j| crop.to_image(j, width))
                .collect();
            v.sort_unstable();
            v
        })
        .filter(|v| !v.is_empty())
        .collect();
    out.sort_by(|a, b| a.first().cmp(&b.first()));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bar(
        side: usize,
        horizontal: bool,
        at: usize,
        half: usize,
        from: usize,
        to: usize,
    ) -> Vec<u32> {
        let mut v = Vec::new();
        for a in from..to {
            for b in at - half..=at + half {
                let (x, y) = if horizontal { (a, b) } else { (b, a) };
                v.push((y * side + x) as u32);
            }
        }
        v
    }

    fn union(a: &[u32], b: &[u32]) -> Vec<u32> {
        let mut v: Vec<u32> = a.iter().chain(b).copied().collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    fn iou(a: &[u32], b: &[u32]) -> f64 {
        let sa: std::collections::HashSet<u32> = a.iter().copied().collect();
        let inter = b.iter().filter(|q| sa.contains(q)).count();
        inter as f64 / (a.len() + b.len() - inter) as f64
    }

    #[test]
    fn a_cross_is_two_strokes_that_share_the_crossing() {
        let side = 128;
        let hbar = bar(side, true, 60, 5, 10, 118);
        let vbar = bar(side, false, 64, 5, 8, 120);
        let region = union(&hbar, &vbar);
        let s = split_crossings(&region, side, &CrossingParams::default());
        assert_eq!(
            s.len(),
            2,
            "{:?}",
            s.iter().map(Vec::len).collect::<Vec<_>>()
        );
        let best = |t: &[u32]| s.iter().map(|r| iou(r, t)).fold(0.0, f64::max);
        assert!(best(&hbar) > 0.9, "{}", best(&hbar));
        assert!(best(&vbar) > 0.9, "{}", best(&vbar));
    }

    #[test]
    fn a_t_junction_is_two_strokes() {
        let side = 128;
        let hbar = bar(side, true, 30, 5, 10, 118);
        let vbar = bar(side, false, 64, 5, 30, 120);
        let region = union(&hbar, &vbar);
        let s = split_crossings(&region, side, &CrossingParams::default());
        assert_eq!(s.len(), 2);
        let best = |t: &[u32]| s.iter().map(|r| iou(r, t)).fold(0.0, f64::max);
        assert!(best(&hbar) > 0.85, "{}", best(&hbar));
        assert!(best(&vbar) > 0.85, "{}", best(&vbar));
    }

    #[test]
    fn a_bar_and_a_blob_stay_whole() {
        let side = 96;
        let hbar = bar(side, true, 40, 6, 10, 86);
        assert_eq!(
            split_crossings(&hbar, side, &CrossingParams::default()).len(),
            1
        );
        let mut disc = Vec::new();
        for y in 0..side {
            for x in 0..side {
                let (dx, dy) = (x as f32 - 48.0, y as f32 - 48.0);
                if dx * dx + dy * dy < 30.0 * 30.0 {
                    disc.push((y * side + x) as u32);
                }
            }
        }
        assert_eq!(
            split_crossings(&disc, side, &CrossingParams::default()).len(),
            1
        );
    }

    #[test]
    fn an_l_shaped_stroke_is_one_stroke() {
        let side = 96;
        let h = bar(side, true, 20, 5, 10, 70);
        let v = bar(side, false, 65, 5, 15, 85);
        let s = split_crossings(&union(&h, &v), side, &CrossingParams::default());
        assert_eq!(s.len(), 1);
    }

    #[test]
    fn distance_transform_is_euclidean() {
        let (w, h) = (9, 7);
        let mut m = vec![false; w * h];
        for y in 1..6 {
            for x in 1..8 {
                m[y * w + x] = true;
            }
        }
        let d = distance(&m, w, h);
        assert_eq!(d[3 * w + 4], 3.0);
        assert_eq!(d[w + 1], 1.0);
        assert_eq!(d[0], 0.0);
    }
}
