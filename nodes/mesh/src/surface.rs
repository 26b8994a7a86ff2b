//! The relief surface: one continuous triangulated height field over the whole painting, cut
//! into pieces by owner (the background plate, label 0, and one piece per stroke), with
//! outlines placed between pixel centres rather than along pixel edges.
//!
//! # Construction (dual grid, multi-label marching squares)
//! The vertices of the grid are the pixel centres, plus a ring on the painting's border (a
//! border vertex copies the label and height of the pixel beside it), so the cells tile the
//! painting rectangle exactly (the outer ring of cells is half a pixel wide). A cell whose
//! four corners belong to one owner is a quad of that owner. Elsewhere, every cell edge whose
//! two ends belong to different owners `a` and `b` is crossed by the outline at the fraction
//! `t` of the edge given by the [`Outline`] (the crossing of the two owners' soft masks, so
//! outlines follow the painting at sub-pixel precision and are not pixel-stepped). The walk
//! round the cell is cut at its crossings into arcs of one owner each, and
//! - two arcs: a chord across the cell splits it;
//! - a saddle (`a b a b` round the cell): the owner the [`Outline`] prefers at the cell centre
//!   is joined across the cell, the other keeps two corner triangles;
//! - a diagonal pair and two others (`a b a c`): `a` is joined, `b` and `c` keep corners;
//! - otherwise (three or four owners): every arc closes at its own copy of a centre point
//!   (the centroid of the crossings), and the copies' small polygon fills the middle.
//!
//! # Heights, walls and closure
//! A pixel-centre vertex has its pixel's relief height. Every crossing is two points [`WALL`]
//! apart along the edge, one on each side, each at the height of its own side's pixel, so a
//! stroke keeps its height right up to its smooth outline. Between the chords of neighbouring
//! pieces lies a thin wall (a band [`WALL`] wide) from one piece's rim to the other's: it
//! belongs to the higher piece, which thus comes down to the surface beneath it (the plate or
//! a lower stroke) along its whole outline. All vertices are shared between the pieces that
//! meet there, so the whole is one single-valued height field: no holes, no cracks, no
//! floating edges; its only open boundary is the painting's border, which the STL export
//! closes.
//!
//! Every piece, wall and middle polygon is strictly convex, so a fan triangulates it with no
//! degenerate triangle. Pixel centres always stay inside their own owner's piece (`t` is kept
//! in `[T_MIN, 1 − T_MIN]`), so the piece seen from the front at a pixel centre is the owner
//! of that pixel.
//!
//! With `step > 1`, every `step × step` block of cells that belongs wholly to one owner
//! becomes one quad, or a fan around its centre where a finer neighbour shares vertices along
//! its side (no T-junctions).

use crate::MeshError;
use relievo_types::Relief;

/// Outline points are kept this far (as a fraction of the cell edge) from the pixel centres.
pub const T_MIN: f32 = 0.1;
/// Width of the walls along the outlines, painting pixels: the two sides of a crossing are
/// this far apart, each at its own height.
pub const WALL: f32 = 0.04;

/// Where the outline between two owners crosses a cell edge.
pub trait Outline: Sync {
    /// The fraction `t ∈ [0, 1]` along the segment `p → q` (painting pixel coordinates,
    /// `p` owned by `a`, `q` by `b`) where the outline between `a` and `b` lies.
    fn crossing(&self, a: u32, b: u32, p: [f32; 2], q: [f32; 2]) -> f32;
    /// In a saddle cell (owners `a b a b` round it), whether `a` rather than `b` is joined
    /// across the cell centre `c`.
    fn joins(&self, a: u32, b: u32, c: [f32; 2]) -> bool;
}

/// Outline points at the middle of each edge (a 45° chamfer of the pixel outline); saddles
/// join the lower owner id.
#[derive(Clone, Copy, Debug, Default)]
pub struct MidOutline;

impl Outline for MidOutline {
    fn crossing(&self, _: u32, _: u32, _: [f32; 2], _: [f32; 2]) -> f32 {
        0.5
    }
    fn joins(&self, a: u32, b: u32, _: [f32; 2]) -> bool {
        a < b
    }
}

/// The triangulated surface. Coordinates are painting pixels (`x` right, `y` **down**) and
/// heights millimetres; triangles are counter-clockwise seen from `+z` once `y` is flipped
/// (i.e. clockwise in these `y`-down coordinates).
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// Width of the painting in pixels.
    pub width: u32,
    /// Height of the painting in pixels.
    pub height: u32,
    /// Vertex positions, painting pixels.
    pub xy: Vec<[f32; 2]>,
    /// Vertex heights, millimetres.
    pub z: Vec<f32>,
    /// Triangles (vertex indices).
    pub triangles: Vec<[u32; 3]>,
    /// Owner (relief label) of every triangle.
    pub owner: Vec<u32>,
}

impl Surface {
    /// Signed area of a triangle in painting pixels, positive for the surface's orientation.
    #[must_use]
    pub fn area(&self, t: [u32; 3]) -> f32 {
        let [a, b, c] = t.map(|i| self.xy[i as usize]);
        // Flip y so that counter-clockwise (seen from +z) is positive.
        -((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])) / 2.0
    }
}

struct Grid<'a> {
    relief: &'a Relief,
    w: usize,
    h: usize,
    /// Grid vertices per row (`w + 2`).
    nx: usize,
}

impl Grid<'_> {
    fn coord(i: usize, n: usize) -> f32 {
        (i as f32 - 0.5).clamp(0.0, n as f32)
    }
    fn xy(&self, i: usize, j: usize) -> [f32; 2] {
        [Self::coord(i, self.w), Self::coord(j, self.h)]
    }
    fn pixel(&self, i: usize, j: usize) -> usize {
        j.saturating_sub(1).min(self.h - 1) * self.w + i.saturating_sub(1).min(self.w - 1)
    }
    fn label(&self, i: usize, j: usize) -> u32 {
        self.relief.labels[self.pixel(i, j)]
    }
    fn z(&self, i: usize, j: usize) -> f32 {
        self.relief.z_mm[self.pixel(i, j)]
    }
}

struct Builder<'a> {
    g: Grid<'a>,
    outline: &'a dyn Outline,
    xy: Vec<[f32; 2]>,
    z: Vec<f32>,
    triangles: Vec<[u32; 3]>,
    owner: Vec<u32>,
    grid_id: Vec<u32>,
    /// Outline point on the edge (i, j)–(i + 1, j), per grid vertex (i, j).
    h_id: Vec<u32>,
    /// Outline point on the edge (i, j)–(i, j + 1).
    v_id: Vec<u32>,
}

const NONE: u32 = u32::MAX;

impl Builder<'_> {
    fn push(&mut self, p: [f32; 2], z: f32) -> u32 {
        self.xy.push(p);
        self.z.push(z);
        (self.xy.len() - 1) as u32
    }
    fn grid(&mut self, i: usize, j: usize) -> u32 {
        let k = j * self.g.nx + i;
        if self.grid_id[k] == NONE {
            self.grid_id[k] = self.push(self.g.xy(i, j), self.g.z(i, j));
        }
        self.grid_id[k]
    }
    /// The pair of outline points on the edge from grid vertex (i, j) to (i + 1, j)
    /// (`horizontal`) or (i, j + 1): the one on the side of (i, j) at its height, the other at
    /// the far end's height, `WALL` apart across the crossing.
    fn edge(&mut self, i: usize, j: usize, horizontal: bool) -> [u32; 2] {
        let k = j * self.g.nx + i;
        let have = if horizontal {
            self.h_id[k]
        } else {
            self.v_id[k]
        };
        if have != NONE {
            return [have, have + 1];
        }
        let (i2, j2) = if horizontal { (i + 1, j) } else { (i, j + 1) };
        let (p, q) = (self.g.xy(i, j), self.g.xy(i2, j2));
        let (a, b) = (self.g.label(i, j), self.g.label(i2, j2));
        let t = self.outline.crossing(a, b, p, q);
        let t = if t.is_finite() { t } else { 0.5 };
        let t = t.clamp(T_MIN, 1.0 - T_MIN);
        let len = (q[0] - p[0]).hypot(q[1] - p[1]);
        let half = WALL / 2.0 / len;
        let at = |t: f32| [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])];
        let id = self.push(at(t - half), self.g.z(i, j));
        self.push(at(t + half), self.g.z(i2, j2));
        if horizontal {
            self.h_id[k] = id;
        } else {
            self.v_id[k] = id;
        }
        [id, id + 1]
    }
    /// Fans a strictly convex polygon (in walk order) into triangles of `owner`.
    fn polygon(&mut self, owner: u32, v: &[u32]) {
        for k in 1..v.len() - 1 {
            self.triangles.push([v[0], v[k], v[k + 1]]);
            self.owner.push(owner);
        }
    }
    /// The wall between two pieces: `x` runs `x_from → x_to` and `y` runs `y_from → y_to`
    /// along their sides facing each other, with `x_to` beside `y_from` and `y_to` beside
    /// `x_from`. It belongs to the higher side (it is that stroke's side, down to the other).
    fn wall(&mut self, x: (u32, u32, u32), y: (u32, u32, u32)) {
        let (xo, x_from, x_to) = x;
        let (yo, y_from, y_to) = y;
        let zx = self.z[x_from as usize] + self.z[x_to as usize];
        let zy = self.z[y_from as usize] + self.z[y_to as usize];
        let owner = if zx > zy || (zx == zy && xo < yo) {
            xo
        } else {
            yo
        };
        self.polygon(owner, &[x_to, x_from, y_to, y_from]);
    }

    /// Emits the cell whose top-left grid vertex is (i, j).
    fn cell(&mut self, i: usize, j: usize) {
        // Corners in the walk order (counter-clockwise seen from +z): bottom-left,
        // bottom-right, top-right, top-left; edge k joins corner k and k + 1.
        let corners = [(i, j + 1), (i + 1, j + 1), (i + 1, j), (i, j)];
        let lab = corners.map(|(a, b)| self.g.label(a, b));
        if lab.iter().all(|&l| l == lab[0]) {
            let v = corners.map(|(a, b)| self.grid(a, b));
            self.polygon(lab[0], &v);
            return;
        }
        // Edge k as (grid vertex, horizontal?, is that vertex corner k?): bottom (i, j+1) h
        // from K0, right (i+1, j) v from K2, top (i, j) h from K3, left (i, j) v from K3.
        let edges = [
            (i, j + 1, true, true),
            (i + 1, j, false, false),
            (i, j, true, false),
            (i, j, false, true),
        ];
        // Per edge: the outline point beside corner k and the one beside corner k + 1.
        let mut ep = [[NONE; 2]; 4];
        for k in 0..4 {
            if lab[k] != lab[(k + 1) % 4] {
                let (a, b, hz, from_k) = edges[k];
                let [near_base, far] = self.edge(a, b, hz);
                ep[k] = if from_k {
                    [near_base, far]
                } else {
                    [far, near_base]
                };
            }
        }
        let first = (0..4).find(|&k| ep[k][0] != NONE).expect("two owners");
        // Arcs: from an outline point through the corners of one owner to the next point,
        // each point on the arc's own side of its crossing.
        let mut arcs: Vec<(u32, Vec<u32>, Vec<usize>)> = Vec::with_capacity(4);
        let mut k = first;
        loop {
            let mut verts = vec![ep[k][1]];
            let mut cs = Vec::with_capacity(4);
            let mut c = (k + 1) % 4;
            let owner = lab[c];
            loop {
                verts.push(self.grid(corners[c].0, corners[c].1));
                cs.push(c);
                if ep[c][0] != NONE {
                    verts.push(ep[c][0]);
                    break;
                }
                c = (c + 1) % 4;
            }
            arcs.push((owner, verts, cs));
            k = c;
            if k == first {
                break;
            }
        }
        let m = arcs.len();
        let ends = |a: &(u32, Vec<u32>, Vec<usize>)| (a.0, a.1[0], *a.1.last().expect("arc"));
        if m == 2 {
            for (o, v, _) in &arcs {
                self.polygon(*o, v);
            }
            let ((xo, xs, xe), (yo, ys, ye)) = (ends(&arcs[0]), ends(&arcs[1]));
            self.wall((xo, xe, xs), (yo, ye, ys));
            return;
        }
        if m == 4 && (arcs[0].0 == arcs[2].0 || arcs[1].0 == arcs[3].0) {
            let conn = if arcs[0].0 == arcs[2].0 && arcs[1].0 == arcs[3].0 {
                let c = self.g.xy(i, j);
                let centre = {
                    let d = self.g.xy(i + 1, j + 1);
                    [(c[0] + d[0]) / 2.0, (c[1] + d[1]) / 2.0]
                };
                let (a, b) = (arcs[0].0, arcs[1].0);
                usize::from(!self.outline.joins(a, b, centre))
            } else if arcs[0].0 == arcs[2].0 {
                0
            } else {
                1
            };
            let mut joined = arcs[conn].1.clone();
            joined.extend_from_slice(&arcs[conn + 2].1);
            self.polygon(arcs[conn].0, &joined);
            let (xo, x0s, x0e) = ends(&arcs[conn]);
            let (_, x2s, x2e) = ends(&arcs[conn + 2]);
            for (r, (from, to)) in [(conn + 1, (x0e, x2s)), ((conn + 3) % 4, (x2e, x0s))] {
                let (o, v, _) = arcs[r].clone();
                self.polygon(o, &v);
                let (yo, ys, ye) = ends(&arcs[r]);
                self.wall((xo, from, to), (yo, ye, ys));
            }
            return;
        }
        // Three or four owners: every arc closes at its own copy of the centre (the centroid
        // of the crossings, moved `WALL / 2` towards the arc's corners, at the arc's mean
        // corner height); walls run between neighbouring arcs, and the copies' small polygon
        // fills the middle.
        let crossings: Vec<[f32; 2]> = (0..4)
            .filter(|&k| ep[k][0] != NONE)
            .map(|k| {
                let (p, q) = (self.xy[ep[k][0] as usize], self.xy[ep[k][1] as usize]);
                [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0]
            })
            .collect();
        let n = crossings.len() as f32;
        let c = [
            crossings.iter().map(|p| p[0]).sum::<f32>() / n,
            crossings.iter().map(|p| p[1]).sum::<f32>() / n,
        ];
        let mut centres = Vec::with_capacity(m);
        for (_, _, cs) in &arcs {
            let (mut mx, mut my, mut mz) = (0.0f32, 0.0f32, 0.0f32);
            for &k in cs {
                let p = self.g.xy(corners[k].0, corners[k].1);
                mx += p[0];
                my += p[1];
                mz += self.g.z(corners[k].0, corners[k].1);
            }
            let nk = cs.len() as f32;
            let d = [mx / nk - c[0], my / nk - c[1]];
            let l = d[0].hypot(d[1]).max(1e-12);
            let at = [c[0] + WALL / 2.0 * d[0] / l, c[1] + WALL / 2.0 * d[1] / l];
            centres.push(self.push(at, mz / nk));
        }
        for (r, (o, v, _)) in arcs.iter().enumerate() {
            let mut poly = v.clone();
            poly.push(centres[r]);
            self.polygon(*o, &poly);
        }
        for r in 0..m {
            let s = (r + 1) % m;
            let (xo, _, xe) = ends(&arcs[r]);
            let (yo, ys, _) = ends(&arcs[s]);
            self.wall((xo, xe, centres[r]), (yo, centres[s], ys));
        }
        let low = (0..m)
            .min_by(|&a, &b| {
                self.z[centres[a] as usize]
                    .total_cmp(&self.z[centres[b] as usize])
                    .then(arcs[a].0.cmp(&arcs[b].0))
            })
            .expect("arcs");
        self.polygon(arcs[low].0, &centres);
    }
}

/// Builds the surface of `relief` (see the module docs).
///
/// # Errors
/// [`MeshError::Invalid`] for an invalid or empty relief or `step` 0;
/// [`MeshError::TooLarge`] when vertex indices would not fit `u32`.
pub fn build_surface(
    relief: &Relief,
    outline: &dyn Outline,
    step: u32,
) -> Result<Surface, MeshError> {
    relief
        .validate()
        .map_err(|e| MeshError::Invalid(e.to_string()))?;
    if step == 0 {
        return Err(MeshError::Invalid("step must be at least 1".into()));
    }
    let (w, h) = (relief.width as usize, relief.height as usize);
    if w == 0 || h == 0 {
        return Err(MeshError::Invalid("empty relief".into()));
    }
    let (nx, ny) = (w + 2, h + 2);
    // At most one vertex per grid vertex, per edge and per cell.
    if 4 * nx * ny >= u32::MAX as usize {
        return Err(MeshError::TooLarge(format!(
            "{w}x{h} is too large for u32 vertex indices"
        )));
    }
    let mut b = Builder {
        g: Grid { relief, w, h, nx },
        outline,
        xy: Vec::with_capacity(nx * ny),
        z: Vec::with_capacity(nx * ny),
        triangles: Vec::with_capacity(2 * nx * ny),
        owner: Vec::with_capacity(2 * nx * ny),
        grid_id: vec![NONE; nx * ny],
        h_id: vec![NONE; nx * ny],
        v_id: vec![NONE; nx * ny],
    };
    let (cw, ch) = (nx - 1, ny - 1); // cells
    // Uniform cells (one owner at all four corners).
    let uniform: Vec<Option<u32>> = (0..ch)
        .flat_map(|j| (0..cw).map(move |i| (i, j)))
        .map(|(i, j)| {
            let l = b.g.label(i, j);
            (b.g.label(i + 1, j) == l && b.g.label(i, j + 1) == l && b.g.label(i + 1, j + 1) == l)
                .then_some(l)
        })
        .collect();
    let s = step as usize;
    let (nbx, nby) = (cw / s, ch / s);
    let coarse: Vec<bool> = (0..nby)
        .flat_map(|bj| (0..nbx).map(move |bi| (bi, bj)))
        .map(|(bi, bj)| {
            s > 1 && {
                let first = uniform[bj * s * cw + bi * s];
                first.is_some()
                    && (bj * s..(bj + 1) * s)
                        .all(|j| (bi * s..(bi + 1) * s).all(|i| uniform[j * cw + i] == first))
            }
        })
        .collect();
    let is_coarse = |bi: isize, bj: isize| {
        bi >= 0
            && bj >= 0
            && (bi as usize) < nbx
            && (bj as usize) < nby
            && coarse[bj as usize * nbx + bi as usize]
    };
    for j in 0..ch {
        for i in 0..cw {
            let (bi, bj) = ((i / s) as isize, (j / s) as isize);
            if !is_coarse(bi, bj) {
                b.cell(i, j);
                continue;
            }
            if i % s != 0 || j % s != 0 {
                continue;
            }
            let owner = uniform[j * cw + i].expect("coarse blocks are uniform");
            let (i0, j0, i1, j1) = (i, j, i + s, j + s);
            // A side keeps its inner vertices where the block beside it is fine (and exists).
            let exists = |bi: isize, bj: isize| {
                bi >= 0 && bj >= 0 && (bi as usize) <= (cw - 1) / s && (bj as usize) <= (ch - 1) / s
            };
            let split = |dbi: isize, dbj: isize| {
                exists(bi + dbi, bj + dbj) && !is_coarse(bi + dbi, bj + dbj)
            };
            // Walk order: bottom left → right, right bottom → top, top right → left, left top
            // → bottom (counter-clockwise seen from +z).
            let mut ring: Vec<(usize, usize)> = Vec::with_capacity(4 * s);
            let sides: [(Vec<(usize, usize)>, bool); 4] = [
                ((i0..i1).map(|x| (x, j1)).collect(), split(0, 1)),
                ((j0 + 1..=j1).rev().map(|y| (i1, y)).collect(), split(1, 0)),
                ((i0 + 1..=i1).rev().map(|x| (x, j0)).collect(), split(0, -1)),
                ((j0..j1).map(|y| (i0, y)).collect(), split(-1, 0)),
            ];
            for (pts, keep) in &sides {
                ring.push(pts[0]);
                if *keep {
                    ring.extend_from_slice(&pts[1..]);
                }
            }
            let ids: Vec<u32> = ring.iter().map(|&(x, y)| b.grid(x, y)).collect();
            if ids.len() == 4 {
                b.polygon(owner, &ids);
            } else {
                // The fan's centre: the middle grid vertex (its own height) for an even step,
                // else the block's centre at the mean height of its grid vertices.
                let c = if s.is_multiple_of(2) {
                    b.grid(i0 + s / 2, j0 + s / 2)
                } else {
                    let (mut zs, mut n) = (0.0f32, 0.0f32);
                    for y in j0..=j1 {
                        for x in i0..=i1 {
                            zs += b.g.z(x, y);
                            n += 1.0;
                        }
                    }
                    let (p0, p1) = (b.g.xy(i0, j0), b.g.xy(i1, j1));
                    b.push([(p0[0] + p1[0]) / 2.0, (p0[1] + p1[1]) / 2.0], zs / n)
                };
                for k in 0..ids.len() {
                    b.triangles.push([c, ids[k], ids[(k + 1) % ids.len()]]);
                    b.owner.push(owner);
                }
            }
        }
    }
    Ok(Surface {
        width: relief.width,
        height: relief.height,
        xy: b.xy,
        z: b.z,
        triangles: b.triangles,
        owner: b.owner,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn relief(w: u32, h: u32, labels: Vec<u32>, z: Vec<f32>) -> Relief {
        Relief {
            width: w,
            height: h,
            mm_per_px: 1.0,
            z_mm: z,
            labels,
        }
    }

    /// Random-ish labels (several owners, saddles, three- and four-owner cells).
    fn patchwork(w: u32, h: u32, owners: u32) -> Relief {
        let mut labels = Vec::new();
        let mut z = Vec::new();
        let mut s = 12345u32;
        for y in 0..h {
            for x in 0..w {
                s = s.wrapping_mul(1_103_515_245).wrapping_add(12345);
                let l = if (x / 3 + y / 2) % 4 == 0 {
                    (s >> 16) % owners
                } else {
                    ((x / 4) * 7 + (y / 5) * 3) % owners
                };
                labels.push(l);
                z.push(if l == 0 {
                    0.0
                } else {
                    l as f32 + 0.1 * (x % 3) as f32
                });
            }
        }
        relief(w, h, labels, z)
    }

    /// The surface covers the painting rectangle exactly once, has no degenerate or flipped
    /// triangle, is edge-manifold with the painting border as its only boundary, and every
    /// pixel centre lies in a triangle of its own owner.
    fn check(r: &Relief, s: &Surface) {
        let area: f64 = s.triangles.iter().map(|&t| f64::from(s.area(t))).sum();
        assert!(
            (area - f64::from(r.width * r.height)).abs() < 1e-3,
            "area {area}"
        );
        assert!(s.triangles.iter().all(|&t| s.area(t) > 1e-6), "degenerate");
        let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &s.triangles {
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        assert!(directed.values().all(|&n| n == 1), "repeated directed edge");
        for &(a, b) in directed.keys() {
            if !directed.contains_key(&(b, a)) {
                let (p, q) = (s.xy[a as usize], s.xy[b as usize]);
                let on = |p: [f32; 2]| {
                    p[0] == 0.0 || p[1] == 0.0 || p[0] == r.width as f32 || p[1] == r.height as f32
                };
                assert!(on(p) && on(q), "open edge inside: {p:?} {q:?}");
            }
        }
        // Pixel centres: the triangle containing it belongs to the pixel's owner and the
        // height there is the pixel's.
        for (i, t) in s.triangles.iter().enumerate() {
            for &v in t {
                let p = s.xy[v as usize];
                if p[0].fract() == 0.5 && p[1].fract() == 0.5 {
                    let k = p[1] as usize * r.width as usize + p[0] as usize;
                    assert_eq!(s.owner[i], r.labels[k], "pixel centre {p:?}");
                    assert_eq!(s.z[v as usize], r.z_mm[k]);
                }
            }
        }
    }

    #[test]
    fn patchwork_is_a_closed_partition_at_any_step() {
        for (w, h) in [(1, 1), (2, 3), (17, 11), (40, 33)] {
            for owners in [1, 2, 5] {
                let r = patchwork(w, h, owners);
                for step in [1, 2, 3, 4] {
                    let s = build_surface(&r, &MidOutline, step).unwrap();
                    check(&r, &s);
                }
            }
        }
        let r = patchwork(5, 5, 2);
        assert!(build_surface(&r, &MidOutline, 0).is_err());
    }

    #[test]
    fn strokes_keep_their_height_to_the_outline_and_drop_in_a_wall() {
        // A 4x4 stroke 3 mm high on an 8x8 plate.
        let mut labels = vec![0u32; 64];
        let mut z = vec![0.0f32; 64];
        for y in 2..6 {
            for x in 2..6 {
                labels[y * 8 + x] = 1;
                z[y * 8 + x] = 3.0;
            }
        }
        let r = relief(8, 8, labels, z);
        let s = build_surface(&r, &MidOutline, 1).unwrap();
        check(&r, &s);
        // Every vertex is at one of the two heights; the stroke's outline is at the pixel
        // edges except the chamfered corners, with its rim at 3 mm and the plate's at 0 mm
        // `WALL` outside it.
        assert!(s.z.iter().all(|&z| z == 0.0 || z == 3.0));
        let rim = |z: f32| {
            s.xy.iter()
                .zip(&s.z)
                .filter(|(p, zz)| **zz == z && p[1] == 4.5 && p[0] > 5.5)
                .map(|(p, _)| p[0])
                .fold(f32::MAX, f32::min)
        };
        assert!((rim(3.0) - (6.0 - WALL / 2.0)).abs() < 1e-5);
        assert!((rim(0.0) - (6.0 + WALL / 2.0)).abs() < 1e-5);
        // The stroke's piece (with its walls) covers 4x4 pixels less its chamfered corners
        // (16 - 4 / 8), grown by half the wall width along the edges: 12 straight pixel
        // edges, and 4 corner triangles with legs of 1/2 + WALL/2.
        let a: f32 = s
            .triangles
            .iter()
            .zip(&s.owner)
            .filter(|(_, o)| **o == 1)
            .map(|(t, _)| s.area(*t))
            .sum();
        let leg = 0.5 + WALL / 2.0;
        let want = 15.5 + 12.0 * WALL / 2.0 + 4.0 * (leg * leg / 2.0 - 0.125);
        assert!((a - want).abs() < 1e-4, "{a} vs {want}");
        // The wall's triangles span both heights.
        assert!(
            s.triangles
                .iter()
                .zip(&s.owner)
                .any(|(t, &o)| { o == 1 && t.iter().any(|&v| s.z[v as usize] == 0.0) })
        );
    }
}
