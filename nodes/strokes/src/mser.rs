//! Maximally Stable Extremal Regions (Matas et al. 2002) on an 8-bit grey image, computed with
//! the linear-time component tree of Nistér & Stewénius (2008), with the parameters and the exact
//! region semantics of OpenCV's grey-image `MSER` (`cv::MSER::create()`, OpenCV 4.x / ≥ 5.1).
//!
//! # Algorithm
//!
//! **Flooding** (Nistér & Stewénius): one pass per polarity. The dark pass thresholds
//! `I(p) ≤ g` (dark regions on a bright surround, OpenCV's "MSER+"); the bright pass runs the
//! same flood on `255 − I` (bright regions on a dark surround, "MSER−"). Starting at pixel
//! (1, 1), the flood keeps a boundary "heap" of 256 LIFO stacks (one per grey level), a stack
//! of partial components, and visits 4-neighbours in the order right, down, left, up. A
//! neighbour darker than the current pixel interrupts it (the current pixel goes back on the
//! heap and a new component is pushed); when the current level's stack runs empty the flood
//! moves to the next non-empty level `g'` and either *raises* the top component to `g'` or, when
//! the component below it sits at `g'`, *merges* the two. Every raise and merge closes a
//! *history node* `(level, size, pixels)`; the nodes form the component tree. Each pixel is
//! pushed and popped at most twice, so the flood is linear in the pixel count.
//!
//! As in OpenCV, the outermost 1-pixel frame of the image is never flooded (so no region touches
//! the image border and images smaller than 3×3 have no regions), and a merge keeps a child
//! history only if it has at least `min_area` pixels; the first child is the largest one.
//!
//! **Stability** of a node `R` at level `g` (OpenCV's definition, not Matas' one-sided one):
//! `h0` = the deepest node on the first-child chain below `R` whose level is `≥ g − Δ`, `h1` =
//! the highest ancestor of `R` whose level is `≤ g + Δ`, and
//!
//! ```text
//!   variation(R) = (|h1| − |h0|) / |R|          (f32, exactly as OpenCV computes it)
//! ```
//!
//! **Selection**: `R` is reported when `min_area ≤ |R| ≤ max_area`, `variation(R) ≤
//! max_variation`, `variation(R) ≤ variation(c)` for every kept child `c` with at least
//! `min_area` pixels, and not (`variation(R) > 0` and `variation(R) ≥ variation(parent)`).
//!
//! `min_diversity` is accepted and validated but — exactly like OpenCV's grey path (4.x, and
//! 5.x since opencv/opencv#29653; 5.0.0 compared it with the variation and found nothing) — it
//! does not prune grey-image regions; OpenCV uses it only for colour (MSCR) images.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// "No node / no pixel".
pub(crate) const NONE: u32 = u32::MAX;

/// Which extremal regions to look for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum Polarity {
    /// Dark-on-bright and bright-on-dark, dark regions first (OpenCV's default on grey
    /// images).
    #[default]
    Both,
    /// Only dark-on-bright regions (`I ≤ level` inside).
    Dark,
    /// Only bright-on-dark regions (`I ≥ level` inside; OpenCV's `pass2Only`).
    Bright,
}

/// Parameters of `strokes.mser` and of [`mser`]; the defaults are OpenCV's `MSER::create()`
/// defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct MserParams {
    /// Δ: grey levels over which stability is measured (OpenCV `delta`, 5).
    #[schemars(range(min = 1, max = 255))]
    pub delta: u32,
    /// Smallest region, pixels (OpenCV `min_area`, 60).
    #[schemars(range(min = 1))]
    pub min_area: u32,
    /// Largest region, pixels (OpenCV `max_area`, 14400).
    pub max_area: u32,
    /// Largest accepted area variation (OpenCV `max_variation`, 0.25).
    #[schemars(range(min = 0))]
    pub max_variation: f64,
    /// OpenCV's `min_diversity` (0.2; accepted in [0, 1]; OpenCV ignores it on grey images,
    /// see the module documentation).
    #[schemars(range(min = 0, max = 1))]
    pub min_diversity: f64,
    /// Which regions.
    pub polarity: Polarity,
}

impl Default for MserParams {
    fn default() -> Self {
        MserParams {
            delta: 5,
            min_area: 60,
            max_area: 14400,
            max_variation: 0.25,
            min_diversity: 0.2,
            polarity: Polarity::Both,
        }
    }
}

/// Invalid input to [`mser`] or [`crate::mser_coherent::mser_coherent`].
#[derive(Debug, Clone, Error, PartialEq)]
pub enum MserError {
    /// A buffer's length is not `width * height`.
    #[error("{what} has {got} values, expected {expected} for {width}x{height}")]
    Length {
        /// Which buffer.
        what: &'static str,
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
        /// `width * height`.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// The image has more pixels than a `u32` index can address.
    #[error("image of {width}x{height} is too large (at most 2^32 - 1 pixels)")]
    TooLarge {
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
    },
    /// A parameter is out of range.
    #[error("invalid parameter {name}: {why}")]
    Param {
        /// The parameter.
        name: &'static str,
        /// What is wrong with it.
        why: String,
    },
}

/// One extremal region (the type lives with [`Regions`](crate::Regions) in the stroke-set
/// format crate, so that other node families read regions without this crate).
pub use relievo_nodes_strokeset::Region;

/// The checks [`MserParams`] and the modified MSER's parameters share: `delta ≤ 255`,
/// `1 ≤ min_area ≤ max_area`.
pub(crate) fn check_delta_and_areas(
    delta: u32,
    min_area: u32,
    max_area: u32,
) -> Result<(), MserError> {
    let bad = |name, why: String| Err(MserError::Param { name, why });
    if delta > 255 {
        return bad("delta", format!("{delta} is above 255"));
    }
    if min_area == 0 {
        return bad("min_area", "must be at least 1".into());
    }
    if min_area > max_area {
        return bad(
            "min_area",
            format!("{min_area} exceeds max_area {max_area}"),
        );
    }
    Ok(())
}

impl MserParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`MserError::Param`] when `delta > 255`, `min_area == 0`, `min_area > max_area`,
    /// `max_variation` is negative or not finite, or `min_diversity` is outside `[0, 1]`.
    pub fn validate(&self) -> Result<(), MserError> {
        let bad = |name, why: String| Err(MserError::Param { name, why });
        check_delta_and_areas(self.delta, self.min_area, self.max_area)?;
        if !(self.max_variation.is_finite() && self.max_variation >= 0.0) {
            return bad(
                "max_variation",
                format!("{} is not a finite value >= 0", self.max_variation),
            );
        }
        if !(0.0..=1.0).contains(&self.min_diversity) {
            return bad(
                "min_diversity",
                format!("{} is not in [0, 1]", self.min_diversity),
            );
        }
        Ok(())
    }
}

/// Checks `len == width * height` and that indices fit a `u32`.
pub(crate) fn check_len(
    what: &'static str,
    len: usize,
    width: usize,
    height: usize,
) -> Result<usize, MserError> {
    let n = width
        .checked_mul(height)
        .filter(|&n| n < NONE as usize)
        .ok_or(MserError::TooLarge { width, height })?;
    if len != n {
        return Err(MserError::Length {
            what,
            width,
            height,
            expected: n,
            got: len,
        });
    }
    Ok(n)
}

/// Maximally stable extremal regions of an 8-bit grey image (row-major, `width * height`
/// bytes), with OpenCV's semantics (see the module documentation). Dark regions come first, in
/// the order their history nodes were created (not OpenCV's capture order), then bright ones.
///
/// # Errors
/// [`MserError`] when the buffer length does not match the size or a parameter is invalid.
/// Empty, tiny (< 3×3) and constant images give no regions.
pub fn mser(
    gray: &[u8],
    width: usize,
    height: usize,
    p: &MserParams,
) -> Result<Vec<Region>, MserError> {
    p.validate()?;
    check_len("gray", gray.len(), width, height)?;
    let mut out = Vec::new();
    if width < 3 || height < 3 {
        return Ok(out);
    }
    let mut flood = Flood::new(width, height);
    if p.polarity != Polarity::Bright {
        let tree = flood.run(gray, p.min_area);
        select_opencv(&tree, p, false, &mut out);
    }
    if p.polarity != Polarity::Dark {
        let inv: Vec<u8> = gray.iter().map(|&g| 255 - g).collect();
        let tree = flood.run(&inv, p.min_area);
        select_opencv(&tree, p, true, &mut out);
    }
    Ok(out)
}

/// A history node of the component tree: the component containing some pixel at threshold
/// `val` (pixels `≤ val` in the flooded level image).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Node {
    /// Threshold level (in the flooded image, i.e. inverted for the bright pass).
    pub val: u8,
    /// Pixel count.
    pub size: u32,
    /// First pixel of the node's list in [`Tree::next`]; the node's pixels are the `size`
    /// first ones from here.
    pub head: u32,
    /// Parent node or [`NONE`].
    pub parent: u32,
    /// First (largest) kept child or [`NONE`].
    pub child: u32,
    /// Next kept sibling or [`NONE`].
    pub sibling: u32,
}

/// The component tree of one flood.
pub(crate) struct Tree<'a> {
    /// Width of the flooded image.
    pub width: usize,
    pub nodes: &'a [Node],
    /// Pixel list links (row-major indices); a node's list is its `size` first entries.
    pub next: &'a [u32],
}

impl Tree<'_> {
    /// Children of node `i` (kept ones only).
    pub fn children(&self, i: u32) -> impl Iterator<Item = u32> + '_ {
        let mut c = self.nodes[i as usize].child;
        std::iter::from_fn(move || {
            (c != NONE).then(|| {
                let r = c;
                c = self.nodes[c as usize].sibling;
                r
            })
        })
    }

    /// The pixels of node `i`, sorted.
    pub fn pixels(&self, i: u32) -> Vec<u32> {
        let n = self.nodes[i as usize];
        let mut v = Vec::with_capacity(n.size as usize);
        let mut p = n.head;
        for _ in 0..n.size {
            v.push(p);
            p = self.next[p as usize];
        }
        v.sort_unstable();
        v
    }

    /// Calls `f` on every pixel of node `i` (list order).
    pub fn for_each_pixel(&self, i: u32, mut f: impl FnMut(u32)) {
        let n = self.nodes[i as usize];
        let mut p = n.head;
        for _ in 0..n.size {
            f(p);
            p = self.next[p as usize];
        }
    }

    /// `(h0, h1)` of node `i` for range `delta`: the deepest first-child descendant with level
    /// `≥ val − Δ` and the highest ancestor with level `≤ val + Δ`.
    pub fn delta_nodes(&self, i: u32, delta: u32) -> (u32, u32) {
        let val = i32::from(self.nodes[i as usize].val);
        let d = delta as i32;
        let mut h0 = i;
        loop {
            let c = self.nodes[h0 as usize].child;
            if c == NONE || i32::from(self.nodes[c as usize].val) < val - d {
                break;
            }
            h0 = c;
        }
        let mut h1 = i;
        loop {
            let q = self.nodes[h1 as usize].parent;
            if q == NONE || i32::from(self.nodes[q as usize].val) > val + d {
                break;
            }
            h1 = q;
        }
        (h0, h1)
    }
}

/// A partial component on the flood's stack.
#[derive(Clone, Copy)]
struct Comp {
    level: u16,
    size: u32,
    head: u32,
    tail: u32,
    node: u32,
}

impl Comp {
    fn new(level: u16) -> Self {
        Comp {
            level,
            size: 0,
            head: NONE,
            tail: NONE,
            node: NONE,
        }
    }
}

/// Reusable buffers of the flood.
pub(crate) struct Flood {
    width: usize,
    height: usize,
    /// 0 = not reached; 1..=4 = next direction to try; 5 = done or frame.
    state: Vec<u8>,
    next: Vec<u32>,
    heap: Vec<u32>,
    nodes: Vec<Node>,
}

const DONE: u8 = 5;

impl Flood {
    pub fn new(width: usize, height: usize) -> Self {
        let n = width * height;
        Flood {
            width,
            height,
            state: vec![0; n],
            next: vec![0; n],
            heap: vec![0; n],
            nodes: Vec::new(),
        }
    }

    /// Floods `lv` (thresholds `≤ level`) and returns its component tree. Needs `width, height
    /// ≥ 3`.
    pub fn run(&mut self, lv: &[u8], min_area: u32) -> Tree<'_> {
        let (w, h) = (self.width, self.height);
        debug_assert!(w >= 3 && h >= 3 && lv.len() == w * h);
        // Frame pixels are "done"; interior ones unvisited. Histogram of the interior.
        let mut count = [0u32; 256];
        for y in 0..h {
            let row = &mut self.state[y * w..(y + 1) * w];
            if y == 0 || y == h - 1 {
                row.fill(DONE);
                continue;
            }
            row.fill(0);
            row[0] = DONE;
            row[w - 1] = DONE;
            for &g in &lv[y * w + 1..(y + 1) * w - 1] {
                count[g as usize] += 1;
            }
        }
        // Stack `l` occupies heap[base[l]..base[l] + count[l]]; `top[l]` is its length end.
        let mut base = [0u32; 256];
        let mut acc = 0u32;
        for l in 0..256 {
            base[l] = acc;
            acc += count[l];
        }
        let mut top = base;
        let mut nonempty = [0u64; 4];
        self.nodes.clear();
        let nodes = &mut self.nodes;
        let state = &mut self.state[..];
        let next = &mut self.next[..];
        let heap = &mut self.heap[..];

        let off: [isize; 5] = [0, 1, w as isize, -1, -(w as isize)];
        let mut comps: Vec<Comp> = Vec::with_capacity(258);
        comps.push(Comp::new(256));
        let mut cur = w + 1;
        let mut g = lv[cur];
        state[cur] = 1;
        comps.push(Comp::new(u16::from(g)));

        macro_rules! push {
            ($l:expr, $p:expr) => {{
                let l = $l as usize;
                heap[top[l] as usize] = $p as u32;
                top[l] += 1;
                nonempty[l >> 6] |= 1u64 << (l & 63);
            }};
        }

        loop {
            let mut d = state[cur];
            while d <= 4 {
                let nb = cur.wrapping_add_signed(off[d as usize]);
                if state[nb] == 0 {
                    state[nb] = 1;
                    let ng = lv[nb];
                    if ng < g {
                        push!(g, cur);
                        state[cur] = d + 1;
                        cur = nb;
                        g = ng;
                        comps.push(Comp::new(u16::from(g)));
                        d = 1;
                        continue;
                    }
                    push!(ng, nb);
                }
                d += 1;
            }
            state[cur] = DONE;
            // Append `cur` to the top component's pixel list.
            let c = comps.last_mut().expect("component stack");
            if c.tail == NONE {
                c.head = cur as u32;
            } else {
                next[c.tail as usize] = cur as u32;
            }
            c.tail = cur as u32;
            c.size += 1;

            let gl = g as usize;
            if top[gl] > base[gl] {
                top[gl] -= 1;
                cur = heap[top[gl] as usize] as usize;
                if top[gl] == base[gl] {
                    nonempty[gl >> 6] &= !(1u64 << (gl & 63));
                }
                continue;
            }
            nonempty[gl >> 6] &= !(1u64 << (gl & 63));
            let Some(ng) = next_level(&nonempty, gl + 1) else {
                break;
            };
            top[ng] -= 1;
            cur = heap[top[ng] as usize] as usize;
            if top[ng] == base[ng] {
                nonempty[ng >> 6] &= !(1u64 << (ng & 63));
            }
            g = ng as u8;
            let k = comps.len();
            if (ng as u16) < comps[k - 2].level {
                // Raise the top component to the new level.
                close(nodes, &mut comps[k - 1]);
                comps[k - 1].level = ng as u16;
            } else {
                // The component below sits at `ng`: merge the top one into it.
                let mut c2 = comps.pop().expect("top component");
                let c1 = comps.last_mut().expect("lower component");
                debug_assert_eq!(c1.level as usize, ng);
                close(nodes, c1);
                close(nodes, &mut c2);
                if c1.size == 0 {
                    c1.head = c2.head;
                } else {
                    next[c1.tail as usize] = c2.head;
                }
                c1.tail = c2.tail;
                c1.size += c2.size;
                let hn = c1.node;
                let h1 = nodes[hn as usize].child;
                let h2 = c2.node;
                if h1 != NONE && nodes[h1 as usize].size > nodes[h2 as usize].size {
                    if nodes[h2 as usize].size >= min_area {
                        nodes[h2 as usize].sibling = nodes[h1 as usize].sibling;
                        nodes[h1 as usize].sibling = h2;
                        nodes[h2 as usize].parent = hn;
                    }
                } else {
                    nodes[hn as usize].child = h2;
                    nodes[h2 as usize].parent = hn;
                    if h1 != NONE && nodes[h1 as usize].size >= min_area {
                        nodes[h2 as usize].sibling = h1;
                    }
                }
            }
        }
        while comps.len() > 1 {
            let mut c = comps.pop().expect("component");
            close(nodes, &mut c);
        }
        Tree {
            width: self.width,
            nodes: &self.nodes,
            next: &self.next,
        }
    }
}

/// Closes the component's history at its current level: updates its open node (same level) or
/// opens a new one above the previous node.
fn close(nodes: &mut Vec<Node>, c: &mut Comp) {
    if c.node != NONE && u16::from(nodes[c.node as usize].val) == c.level {
        let n = &mut nodes[c.node as usize];
        n.size = c.size;
        n.head = c.head;
        return;
    }
    let id = nodes.len() as u32;
    nodes.push(Node {
        val: c.level as u8,
        size: c.size,
        head: c.head,
        parent: NONE,
        child: c.node,
        sibling: NONE,
    });
    if c.node != NONE {
        nodes[c.node as usize].parent = id;
    }
    c.node = id;
}

/// The lowest level `≥ from` whose stack is non-empty.
fn next_level(bits: &[u64; 4], from: usize) -> Option<usize> {
    if from >= 256 {
        return None;
    }
    let mut word = from >> 6;
    let mut b = bits[word] & (!0u64 << (from & 63));
    loop {
        if b != 0 {
            return Some((word << 6) | b.trailing_zeros() as usize);
        }
        word += 1;
        if word == 4 {
            return None;
        }
        b = bits[word];
    }
}

/// OpenCV's variation of every node with at least `min_area` pixels (`f32::MAX` for smaller
/// ones, as OpenCV marks them).
fn variations(tree: &Tree<'_>, delta: u32, min_area: u32) -> Vec<f32> {
    (0..tree.nodes.len() as u32)
        .map(|i| {
            let n = tree.nodes[i as usize];
            if n.size < min_area {
                return f32::MAX;
            }
            let (h0, h1) = tree.delta_nodes(i, delta);
            let diff = tree.nodes[h1 as usize].size as i64 - tree.nodes[h0 as usize].size as i64;
            diff as f32 / n.size as f32
        })
        .collect()
}

/// Whether node `i` is a local minimum of `var` in OpenCV's sense: no kept child is more stable
/// and (unless `var == 0`) the parent is less stable.
pub(crate) fn is_local_min(tree: &Tree<'_>, var: &[f32], i: u32) -> bool {
    let v = var[i as usize];
    if tree.children(i).any(|c| v > var[c as usize]) {
        return false;
    }
    let p = tree.nodes[i as usize].parent;
    !(v > 0.0 && p != NONE && v >= var[p as usize])
}

fn select_opencv(tree: &Tree<'_>, p: &MserParams, bright: bool, out: &mut Vec<Region>) {
    let var = variations(tree, p.delta, p.min_area);
    let mut sorter = PixelSorter::new(tree.next.len());
    for (i, n) in tree.nodes.iter().enumerate() {
        let v = var[i];
        if n.size < p.min_area || n.size > p.max_area || f64::from(v) > p.max_variation {
            continue;
        }
        if !is_local_min(tree, &var, i as u32) {
            continue;
        }
        out.push(Region {
            pixels: sorter.sorted_pixels(tree, i as u32, tree.width),
            level: if bright { 255 - n.val } else { n.val },
            variation: v,
            bright,
        });
    }
}

/// Sorted pixel lists of tree nodes: a scan of the marked bounding box when the region fills
/// enough of it (linear), a comparison sort otherwise.
pub(crate) struct PixelSorter {
    mark: Vec<u32>,
    stamp: u32,
}

impl PixelSorter {
    pub fn new(n: usize) -> Self {
        PixelSorter {
            mark: vec![0; n],
            stamp: 0,
        }
    }

    pub fn sorted_pixels(&mut self, tree: &Tree<'_>, i: u32, width: usize) -> Vec<u32> {
        let size = tree.nodes[i as usize].size as usize;
        self.stamp += 1;
        let stamp = self.stamp;
        let (mut lo, mut hi) = (u32::MAX, 0u32);
        let (mut x0, mut x1) = (usize::MAX, 0usize);
        tree.for_each_pixel(i, |px| {
            self.mark[px as usize] = stamp;
            lo = lo.min(px);
            hi = hi.max(px);
            let x = px as usize % width;
            x0 = x0.min(x);
            x1 = x1.max(x);
        });
        if size == 0 {
            return Vec::new();
        }
        let (y0, y1) = (lo as usize / width, hi as usize / width);
        let area = (y1 - y0 + 1) * (x1 - x0 + 1);
        if area > 8 * size {
            return tree.pixels(i);
        }
        let mut v = Vec::with_capacity(size);
        for y in y0..=y1 {
            let row = y * width;
            for x in x0..=x1 {
                if self.mark[row + x] == stamp {
                    v.push((row + x) as u32);
                }
            }
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dark square on a bright background, and the reverse.
    fn square(w: usize, h: usize, x0: usize, y0: usize, s: usize, fg: u8, bg: u8) -> Vec<u8> {
        let mut g = vec![bg; w * h];
        for y in y0..y0 + s {
            for x in x0..x0 + s {
                g[y * w + x] = fg;
            }
        }
        g
    }

    /// (bright, size) of each region, sorted (the order within a pass is not OpenCV's).
    fn sizes(r: &[Region]) -> Vec<(bool, usize)> {
        let mut v: Vec<_> = r.iter().map(|r| (r.bright, r.pixels.len())).collect();
        v.sort_unstable();
        v
    }

    // Expected region lists below are what OpenCV 5.1 `cv2.MSER_create().detectRegions` returns
    // on the same images.

    #[test]
    fn finds_a_dark_square_and_the_roots() {
        let (w, h) = (40, 30);
        let dark = square(w, h, 10, 8, 10, 20, 200);
        let r = mser(&dark, w, h, &MserParams::default()).unwrap();
        // The square; the whole interior (38 x 28, below max_area) as the dark root; the
        // interior minus the square and the whole interior as bright regions.
        assert_eq!(
            sizes(&r),
            [(false, 100), (false, 1064), (true, 964), (true, 1064)]
        );
        let sq = r.iter().find(|r| r.pixels.len() == 100).unwrap();
        assert_eq!(sq.pixels[0], (8 * w + 10) as u32);
        assert_eq!((sq.variation, sq.level, sq.bright), (0.0, 20, false));
        let ring = r.iter().find(|r| r.pixels.len() == 964).unwrap();
        assert_eq!(ring.level, 200);
    }

    #[test]
    fn polarity_selects_passes() {
        let (w, h) = (40, 30);
        let dark = square(w, h, 10, 8, 10, 20, 200);
        let p = MserParams {
            polarity: Polarity::Bright,
            ..MserParams::default()
        };
        assert_eq!(
            sizes(&mser(&dark, w, h, &p).unwrap()),
            [(true, 964), (true, 1064)]
        );
        let p = MserParams {
            polarity: Polarity::Dark,
            ..MserParams::default()
        };
        assert_eq!(
            sizes(&mser(&dark, w, h, &p).unwrap()),
            [(false, 100), (false, 1064)]
        );
    }

    #[test]
    fn degenerate_images_give_nothing() {
        let p = MserParams::default();
        assert!(mser(&[], 0, 0, &p).unwrap().is_empty());
        assert!(mser(&[7], 1, 1, &p).unwrap().is_empty());
        assert!(mser(&[7; 6], 3, 2, &p).unwrap().is_empty());
        assert!(mser(&[7; 9], 3, 3, &p).unwrap().is_empty());
        // A constant image is one component; its interior is above max_area here...
        assert!(
            mser(&vec![128; 130 * 130], 130, 130, &p)
                .unwrap()
                .is_empty()
        );
        // ...and below it here, where OpenCV returns it once per pass.
        assert_eq!(
            sizes(&mser(&vec![128; 100 * 80], 100, 80, &p).unwrap()),
            [(false, 98 * 78), (true, 98 * 78)]
        );
        let tiny = MserParams {
            min_area: 1,
            ..MserParams::default()
        };
        // A 3x3 image has one interior pixel: the whole interior is one region of size 1.
        let r = mser(&[9, 9, 9, 9, 1, 9, 9, 9, 9], 3, 3, &tiny).unwrap();
        assert_eq!(r.len(), 2);
        assert!(r.iter().all(|r| r.pixels == vec![4]));
    }

    #[test]
    fn bad_input_is_an_error() {
        let p = MserParams::default();
        assert!(matches!(
            mser(&[0; 5], 2, 2, &p),
            Err(MserError::Length { got: 5, .. })
        ));
        for bad in [
            MserParams {
                delta: 300,
                ..p.clone()
            },
            MserParams {
                min_area: 0,
                ..p.clone()
            },
            MserParams {
                min_area: 10,
                max_area: 5,
                ..p.clone()
            },
            MserParams {
                max_variation: f64::NAN,
                ..p.clone()
            },
            MserParams {
                min_diversity: -0.5,
                ..p.clone()
            },
        ] {
            assert!(matches!(
                mser(&[0; 16], 4, 4, &bad),
                Err(MserError::Param { .. })
            ));
        }
    }

    #[test]
    fn nested_regions_and_variation() {
        // A bright ring (level 150) around a brighter core (level 250) on black: both the core
        // and core+ring are stable; the variation of the core is 0 (nothing between 245 and 255).
        let (w, h) = (60, 60);
        let mut g = vec![0u8; w * h];
        for y in 10..50 {
            for x in 10..50 {
                g[y * w + x] = 150;
            }
        }
        for y in 20..40 {
            for x in 20..40 {
                g[y * w + x] = 250;
            }
        }
        let p = MserParams {
            max_area: 10_000,
            ..MserParams::default()
        };
        let r = mser(&g, w, h, &p).unwrap();
        assert_eq!(
            sizes(&r),
            [
                (false, 1764),
                (false, 2964),
                (false, 3364),
                (true, 400),
                (true, 1600),
                (true, 3364)
            ]
        );
        let core = r.iter().find(|r| r.pixels.len() == 400).unwrap();
        let ring = r.iter().find(|r| r.pixels.len() == 1600).unwrap();
        assert_eq!((core.level, ring.level), (250, 150));
    }

    #[test]
    fn deterministic() {
        let (w, h) = (64, 48);
        let g: Vec<u8> = (0..w * h)
            .map(|i| ((i * 2654435761usize) >> 7) as u8 / 4 + ((i % w) as u8))
            .collect();
        let p = MserParams {
            min_area: 5,
            ..MserParams::default()
        };
        assert_eq!(mser(&g, w, h, &p).unwrap(), mser(&g, w, h, &p).unwrap());
    }
}
