//! Connected-component labelling: the one implementation every node crate uses (LStroke's
//! coherent lines and shared regions, trapped-ball regions, the k-means floor's strokes), and
//! the one `find` of the union–find passes over other elements ([`find_root`]).
//!
//! A depth-first fill from each unlabelled pixel in raster order, so components are numbered
//! `1, 2, …` in raster order of their first pixel: the numbering is a pure function of the
//! image, whatever the order pixels are visited in within a component.

use super::Grid;

/// Which neighbours touch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Connectivity {
    /// Left, right, up, down.
    Four,
    /// The four and the diagonals.
    Eight,
}

/// Offsets `(dx, dy)` of the neighbours.
const N4: [(isize, isize); 4] = [(0, -1), (-1, 0), (1, 0), (0, 1)];
const N8: [(isize, isize); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// A labelled raster: `labels[i]` is pixel `i`'s component in `1..=count`, 0 for pixels in
/// no component; components are numbered in raster order of their first pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Components {
    /// Per pixel (row-major), its component, 0 outside every component.
    pub labels: Vec<u32>,
    /// Number of components.
    pub count: u32,
}

impl Components {
    /// Each component's pixel indices in scan order, components in label order (so ordered by
    /// their first pixel).
    #[must_use]
    pub fn pixel_lists(&self) -> Vec<Vec<usize>> {
        let mut out = vec![Vec::new(); self.count as usize];
        for (i, &l) in self.labels.iter().enumerate() {
            if l > 0 {
                out[l as usize - 1].push(i);
            }
        }
        out
    }

    /// Each component's size in pixels, index `k` for label `k + 1`.
    #[must_use]
    pub fn sizes(&self) -> Vec<usize> {
        let mut out = vec![0usize; self.count as usize];
        for &l in &self.labels {
            if l > 0 {
                out[l as usize - 1] += 1;
            }
        }
        out
    }
}

/// The connected components of the `true` pixels of `mask`.
///
/// # Panics
/// When the raster has `2³²` pixels or more.
#[must_use]
pub fn label_components(mask: Grid<'_, bool>, connectivity: Connectivity) -> Components {
    label_components_by(mask, connectivity, |&m| m, |_, _| true)
}

/// The connected components of the pixels `v` with `inside(v)`, where two touching inside
/// pixels `a`, `b` are in one component when `joins(a, b)` (a symmetric relation, e.g.
/// equality for the regions of a label image).
///
/// # Panics
/// When the raster has `2³²` pixels or more.
#[must_use]
pub fn label_components_by<T>(
    img: Grid<'_, T>,
    connectivity: Connectivity,
    inside: impl Fn(&T) -> bool,
    joins: impl Fn(&T, &T) -> bool,
) -> Components {
    let (w, h) = (img.width(), img.height());
    let data = img.as_slice();
    assert!(
        u32::try_from(data.len()).is_ok(),
        "label_components: raster too large"
    );
    let offsets: &[(isize, isize)] = match connectivity {
        Connectivity::Four => &N4,
        Connectivity::Eight => &N8,
    };
    let mut labels = vec![0u32; data.len()];
    let mut count = 0u32;
    let mut stack = Vec::new();
    for start in 0..data.len() {
        if labels[start] != 0 || !inside(&data[start]) {
            continue;
        }
        count += 1;
        labels[start] = count;
        stack.push(start);
        while let Some(p) = stack.pop() {
            let (x, y) = ((p % w) as isize, (p / w) as isize);
            for &(dx, dy) in offsets {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx as usize >= w || ny as usize >= h {
                    continue;
                }
                let q = ny as usize * w + nx as usize;
                if labels[q] == 0 && inside(&data[q]) && joins(&data[p], &data[q]) {
                    labels[q] = count;
                    stack.push(q);
                }
            }
        }
    }
    Components { labels, count }
}

/// An index type of a disjoint-set forest ([`find_root`]): `u32` or `usize`.
pub trait ForestIndex: Copy + PartialEq {
    /// As a slice index.
    fn index(self) -> usize;
}

impl ForestIndex for u32 {
    #[inline]
    fn index(self) -> usize {
        self as usize
    }
}

impl ForestIndex for usize {
    #[inline]
    fn index(self) -> usize {
        self
    }
}

/// The root of `x` in the disjoint-set (union–find) forest `parent`, where a root is its own
/// parent, with full path compression: every node on the way then points at the root. The
/// one `find` of relievo's union–find passes (component trees, branch pairing, crease
/// groups, region merging); each caller keeps its own union rule.
#[inline]
pub fn find_root<T: ForestIndex>(parent: &mut [T], x: T) -> T {
    let mut r = x;
    while parent[r.index()] != r {
        r = parent[r.index()];
    }
    let mut x = x;
    while parent[x.index()] != r {
        let next = parent[x.index()];
        parent[x.index()] = r;
        x = next;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A naive reference: breadth-first fill, then renumbering by first pixel.
    fn naive(mask: &[bool], w: usize, h: usize, eight: bool) -> Vec<u32> {
        let mut lab = vec![0u32; mask.len()];
        let mut next = 0;
        for s in 0..mask.len() {
            if !mask[s] || lab[s] != 0 {
                continue;
            }
            next += 1;
            lab[s] = next;
            let mut queue = std::collections::VecDeque::from([s]);
            while let Some(p) = queue.pop_front() {
                for q in 0..mask.len() {
                    let (dx, dy) = ((p % w).abs_diff(q % w), (p / w).abs_diff(q / w));
                    let touch = if eight { dx.max(dy) == 1 } else { dx + dy == 1 };
                    if touch && mask[q] && lab[q] == 0 {
                        lab[q] = next;
                        queue.push_back(q);
                    }
                }
            }
        }
        let _ = h;
        lab
    }

    #[test]
    fn diagonal_pixels_touch_only_eight_connected() {
        let m = [true, false, false, true];
        let g = Grid::new(&m, 2, 2).unwrap();
        assert_eq!(label_components(g, Connectivity::Four).count, 2);
        let c = label_components(g, Connectivity::Eight);
        assert_eq!(c.labels, [1, 0, 0, 1]);
        assert_eq!(c.pixel_lists(), [vec![0, 3]]);
        assert_eq!(c.sizes(), [2]);
    }

    #[test]
    fn equal_labels_form_regions() {
        // Two regions of value 5 apart, one of 7 between them.
        let v = [5u8, 7, 5, 5, 7, 5];
        let g = Grid::new(&v, 3, 2).unwrap();
        let c = label_components_by(g, Connectivity::Four, |_| true, |a, b| a == b);
        assert_eq!(c.labels, [1, 2, 3, 1, 2, 3]);
    }

    #[test]
    fn find_root_compresses_paths_and_finds_the_same_root() {
        // 0 <- 1 <- 2 <- 3, and 4 alone.
        let mut p: Vec<u32> = vec![0, 0, 1, 2, 4];
        assert_eq!(find_root(&mut p, 3), 0);
        assert_eq!(p, [0, 0, 0, 0, 4]);
        assert_eq!(find_root(&mut p, 4u32), 4);
        let mut q: Vec<usize> = vec![1, 2, 2];
        assert_eq!(find_root(&mut q, 0usize), 2);
    }

    proptest! {
        #[test]
        fn matches_a_naive_flood_fill(
            (w, h, bits) in (1usize..12, 1usize..12)
                .prop_flat_map(|(w, h)| (Just(w), Just(h), proptest::collection::vec(any::<bool>(), w * h)))
        ) {
            for (conn, eight) in [(Connectivity::Four, false), (Connectivity::Eight, true)] {
                let c = label_components(Grid::new(&bits, w, h).unwrap(), conn);
                let want = naive(&bits, w, h, eight);
                prop_assert_eq!(&c.labels, &want);
                prop_assert_eq!(c.count, want.iter().copied().max().unwrap_or(0));
            }
        }
    }
}
