//! [`Mesh`] and [`build_mesh`]: one textured triangle mesh per stroke, plus the background
//! plate, from a [`Relief`] and the [`StrokeSet`] it was made from (thesis 6.2).
//!
//! # Geometry
//! Coordinates are millimetres, right-handed: `x` to the right, `y` **up** (painting row 0 is
//! at `y = height · mm_per_px`), `z` out of the painting towards the viewer (the relief height).
//! Triangles are counter-clockwise seen from `+z`, so their normals point towards the viewer.
//!
//! A stroke's surface is the pixel-corner grid of its hard mask (the relief pixels labelled
//! with its id): every mask pixel is a square cell split into two triangles, so the outline
//! follows the mask at pixel resolution. A corner's height is the mean height of the adjacent
//! (up to four) pixels of the same stroke, so neighbouring cells of one stroke share corners and
//! the surface has no cracks. With `step > 1`, every `step × step` block of pixels lying wholly
//! inside the mask becomes one quad (two triangles), or a fan around its centre where a finer
//! neighbour shares corners along its side (no T-junctions, so still no cracks).
//!
//! The background plate is a rectangle over the whole painting at `z = 0` (two triangles),
//! under the strokes.
//!
//! # Texture
//! Thesis 6.2 maps the *extracted strokes* onto their reliefs, not the raw painting. The atlas is
//! an RGBA image (linear light, straight alpha) with one tile per stroke covering its mask's
//! bounding box plus a one-texel border: RGB is the stroke's paint colour, A its soft opacity
//! at that painting pixel. The plate maps to a small solid tile of the mean painting colour over
//! background (label 0) pixels. UVs are in `[0, 1]`, `u` to the right and `v` **down** (image
//! convention, as glTF); OBJ export flips `v`. A pixel corner maps exactly onto a texel edge.

use crate::MeshError;
use relievo_nodes_image::srgb::eotf;
use relievo_types::{Image, Relief, StrokeSet};
use relievo_value::{DecodeError, Reader, Value, Writer};
use std::collections::HashMap;

/// A named part of a [`Mesh`]: the background plate or one stroke. Its vertices and triangles
/// are contiguous ranges; triangle indices are global (into [`Mesh::positions`]) and stay
/// inside the group's vertex range.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MeshGroup {
    /// `background` or `stroke_<id>`.
    pub name: String,
    /// The stroke id (0 for the plate).
    pub stroke_id: u32,
    /// First vertex.
    pub vertex_start: u32,
    /// Number of vertices.
    pub vertex_count: u32,
    /// First triangle.
    pub triangle_start: u32,
    /// Number of triangles.
    pub triangle_count: u32,
}

/// One group's positions, uvs and triangles with group-local indices.
pub type GroupParts<'a> = (&'a [[f32; 3]], &'a [[f32; 2]], Vec<[u32; 3]>);

/// A textured triangle mesh in millimetres, grouped per stroke (see the module docs for the
/// conventions).
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// Vertex positions, millimetres.
    pub positions: Vec<[f32; 3]>,
    /// Texture coordinates into [`Mesh::atlas`], one per vertex, `v` down.
    pub uvs: Vec<[f32; 2]>,
    /// Triangles, counter-clockwise seen from `+z`.
    pub triangles: Vec<[u32; 3]>,
    /// The plate first, then the strokes in paint order.
    pub groups: Vec<MeshGroup>,
    /// RGBA texture atlas, linear light, straight alpha.
    pub atlas: Image,
}

impl Mesh {
    /// Checks lengths, ranges and indices.
    ///
    /// # Errors
    /// [`MeshError::Invalid`] naming the first problem.
    pub fn validate(&self) -> Result<(), MeshError> {
        let bad = |m: String| Err(MeshError::Invalid(m));
        let nv = self.positions.len();
        if self.uvs.len() != nv {
            return bad(format!("{nv} positions but {} uvs", self.uvs.len()));
        }
        if self.atlas.channels() != 4 {
            return bad(format!(
                "atlas has {} channels, not 4",
                self.atlas.channels()
            ));
        }
        if self.positions.iter().flatten().any(|c| !c.is_finite()) {
            return bad("non-finite position".into());
        }
        let (mut v_next, mut t_next) = (0u64, 0u64);
        for g in &self.groups {
            if u64::from(g.vertex_start) != v_next || u64::from(g.triangle_start) != t_next {
                return bad(format!("group {} is not contiguous", g.name));
            }
            v_next += u64::from(g.vertex_count);
            t_next += u64::from(g.triangle_count);
            let (v0, v1) = (g.vertex_start, g.vertex_start + g.vertex_count);
            let ts = g.triangle_start as usize..(g.triangle_start + g.triangle_count) as usize;
            let Some(tris) = self.triangles.get(ts) else {
                return bad(format!("group {} triangles out of range", g.name));
            };
            if tris.iter().flatten().any(|&i| i < v0 || i >= v1) {
                return bad(format!("group {} indexes outside its vertices", g.name));
            }
        }
        if v_next != nv as u64 || t_next != self.triangles.len() as u64 {
            return bad("groups do not cover the mesh".into());
        }
        Ok(())
    }

    /// Vertex positions, uvs and triangles of one group, with indices local to the group.
    ///
    /// # Panics
    /// When `g` is not a group of this (validated) mesh.
    #[must_use]
    pub fn group_parts(&self, g: &MeshGroup) -> GroupParts<'_> {
        let vr = g.vertex_start as usize..(g.vertex_start + g.vertex_count) as usize;
        let tr = g.triangle_start as usize..(g.triangle_start + g.triangle_count) as usize;
        let tris = self.triangles[tr]
            .iter()
            .map(|t| t.map(|i| i - g.vertex_start))
            .collect();
        (&self.positions[vr.clone()], &self.uvs[vr], tris)
    }
}

impl Value for Mesh {
    const TYPE_NAME: &'static str = "Mesh";
    const ENCODING_VERSION: u32 = 1;
    fn encode(&self, w: &mut Writer) {
        let p: Vec<f32> = self.positions.iter().flatten().copied().collect();
        let uv: Vec<f32> = self.uvs.iter().flatten().copied().collect();
        let t: Vec<u32> = self.triangles.iter().flatten().copied().collect();
        w.f32s(&p);
        w.f32s(&uv);
        w.u32s(&t);
        w.len(self.groups.len());
        for g in &self.groups {
            w.str(&g.name);
            w.u32(g.stroke_id);
            w.u32(g.vertex_start);
            w.u32(g.vertex_count);
            w.u32(g.triangle_start);
            w.u32(g.triangle_count);
        }
        self.atlas.encode(w);
    }
    fn decode(r: &mut Reader<'_>) -> Result<Self, DecodeError> {
        let p = r.f32s()?;
        let uv = r.f32s()?;
        let t = r.u32s()?;
        if p.len() % 3 != 0 || uv.len() % 2 != 0 || t.len() % 3 != 0 {
            return Err(DecodeError::new("mesh arrays have partial elements"));
        }
        let n = r.len(4 * 6)?;
        let mut groups = Vec::with_capacity(n);
        for _ in 0..n {
            groups.push(MeshGroup {
                name: r.str()?.to_owned(),
                stroke_id: r.u32()?,
                vertex_start: r.u32()?,
                vertex_count: r.u32()?,
                triangle_start: r.u32()?,
                triangle_count: r.u32()?,
            });
        }
        let mesh = Mesh {
            positions: p.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
            uvs: uv.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
            triangles: t.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
            groups,
            atlas: Image::decode(r)?,
        };
        mesh.validate()
            .map_err(|e| DecodeError::new(e.to_string()))?;
        Ok(mesh)
    }
}

/// Options of [`build_mesh`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BuildOptions {
    /// Decimation block size in pixels (1 = one cell per pixel).
    pub step: u32,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions { step: 1 }
    }
}

/// Texels of border around each atlas tile (against bleeding under bilinear filtering).
const PAD: u32 = 1;
/// Side of the plate's solid tile.
const PLATE_TILE: u32 = 4;

/// Checks that a relief and a stroke set belong together.
pub(crate) fn check_inputs(relief: &Relief, strokes: &StrokeSet) -> Result<(), MeshError> {
    relief
        .validate()
        .map_err(|e| MeshError::Invalid(e.to_string()))?;
    strokes
        .validate()
        .map_err(|e| MeshError::Invalid(e.to_string()))?;
    if (relief.width, relief.height) != (strokes.width, strokes.height) {
        return Err(MeshError::Invalid(format!(
            "relief is {}x{}, strokes are {}x{}",
            relief.width, relief.height, strokes.width, strokes.height
        )));
    }
    let ids: std::collections::HashSet<u32> = strokes.strokes.iter().map(|s| s.id).collect();
    if let Some(&l) = relief.labels.iter().find(|&&l| l != 0 && !ids.contains(&l)) {
        return Err(MeshError::Invalid(format!(
            "relief labels name stroke {l}, which is not in the stroke set"
        )));
    }
    Ok(())
}

/// A tile of the atlas: where it sits and which painting pixels it covers.
struct Tile {
    x: u32,
    y: u32,
    w: u32,
    h: u32,
}

/// Shelf-packs tiles (sizes in texels) in the given order; returns positions and atlas size.
fn pack(sizes: &[(u32, u32)]) -> (Vec<(u32, u32)>, u32, u32) {
    let area: u64 = sizes
        .iter()
        .map(|&(w, h)| u64::from(w) * u64::from(h))
        .sum();
    let widest = sizes.iter().map(|s| s.0).max().unwrap_or(1);
    let target = ((area as f64).sqrt() * 1.15).ceil() as u32;
    let width = target.max(widest).max(1);
    let mut order: Vec<usize> = (0..sizes.len()).collect();
    order.sort_by_key(|&i| (std::cmp::Reverse(sizes[i].1), i));
    let mut pos = vec![(0, 0); sizes.len()];
    let (mut x, mut y, mut shelf) = (0u32, 0u32, 0u32);
    for i in order {
        let (w, h) = sizes[i];
        if x + w > width {
            x = 0;
            y += shelf;
            shelf = 0;
        }
        pos[i] = (x, y);
        x += w;
        shelf = shelf.max(h);
    }
    (pos, width, (y + shelf).max(1))
}

/// Builds the per-stroke meshes, the plate and the texture atlas.
///
/// Strokes with no pixel in the relief get no group. Vertex order, triangle order and the atlas
/// layout are deterministic.
///
/// # Errors
/// [`MeshError::Invalid`] when the relief and stroke set are malformed or do not match, or
/// `step` is 0; [`MeshError::TooLarge`] when indices would not fit `u32`.
pub fn build_mesh(
    relief: &Relief,
    strokes: &StrokeSet,
    opts: &BuildOptions,
) -> Result<Mesh, MeshError> {
    check_inputs(relief, strokes)?;
    if opts.step == 0 {
        return Err(MeshError::Invalid("step must be at least 1".into()));
    }
    let (w, h) = (relief.width, relief.height);
    // Mask bounding boxes per stroke id.
    let mut boxes: HashMap<u32, [u32; 4]> = HashMap::new();
    for y in 0..h {
        for x in 0..w {
            let l = relief.labels[(y * w + x) as usize];
            if l == 0 {
                continue;
            }
            let b = boxes.entry(l).or_insert([x, y, x + 1, y + 1]);
            b[0] = b[0].min(x);
            b[1] = b[1].min(y);
            b[2] = b[2].max(x + 1);
            b[3] = b[3].max(y + 1);
        }
    }
    let present: Vec<(usize, [u32; 4])> = strokes
        .strokes
        .iter()
        .enumerate()
        .filter_map(|(i, s)| boxes.get(&s.id).map(|b| (i, *b)))
        .collect();

    // Atlas layout: the plate tile, then one tile per stroke.
    let mut sizes = vec![(PLATE_TILE, PLATE_TILE)];
    sizes.extend(
        present
            .iter()
            .map(|(_, b)| (b[2] - b[0] + 2 * PAD, b[3] - b[1] + 2 * PAD)),
    );
    let (pos, aw, ah) = pack(&sizes);
    let tiles: Vec<Tile> = pos
        .iter()
        .zip(&sizes)
        .map(|(&(x, y), &(tw, th))| Tile { x, y, w: tw, h: th })
        .collect();
    let mut atlas = vec![0.0f32; aw as usize * ah as usize * 4];
    let put = |atlas: &mut [f32], x: u32, y: u32, rgba: [f32; 4]| {
        let i = (y as usize * aw as usize + x as usize) * 4;
        atlas[i..i + 4].copy_from_slice(&rgba);
    };
    // Plate colour: mean painting colour over background pixels (mid grey if none).
    let plate_rgb = plate_colour(relief, strokes);
    for ty in 0..PLATE_TILE {
        for tx in 0..PLATE_TILE {
            put(
                &mut atlas,
                tiles[0].x + tx,
                tiles[0].y + ty,
                [plate_rgb[0], plate_rgb[1], plate_rgb[2], 1.0],
            );
        }
    }
    for ((si, b), t) in present.iter().zip(&tiles[1..]) {
        let s = &strokes.strokes[*si];
        let rgb = s.color.map(|c| eotf(f32::from(c) / 255.0));
        for ty in 0..t.h {
            for tx in 0..t.w {
                let px =
                    (i64::from(b[0]) + i64::from(tx) - i64::from(PAD)).clamp(0, i64::from(w) - 1);
                let py =
                    (i64::from(b[1]) + i64::from(ty) - i64::from(PAD)).clamp(0, i64::from(h) - 1);
                let a = s.alpha_at(px as u32, py as u32);
                put(&mut atlas, t.x + tx, t.y + ty, [rgb[0], rgb[1], rgb[2], a]);
            }
        }
    }
    let atlas = Image::from_vec(aw as usize, ah as usize, 4, atlas)
        .map_err(|e| MeshError::Invalid(e.to_string()))?;

    let mut b = Builder::default();
    // The plate.
    let mm = relief.mm_per_px;
    let (fw, fh) = (w as f32 * mm, h as f32 * mm);
    let cu = (tiles[0].x as f32 + PLATE_TILE as f32 / 2.0) / aw as f32;
    let cv = (tiles[0].y as f32 + PLATE_TILE as f32 / 2.0) / ah as f32;
    b.begin("background".into(), 0);
    for p in [[0.0, 0.0], [fw, 0.0], [fw, fh], [0.0, fh]] {
        b.positions.push([p[0], p[1], 0.0]);
        b.uvs.push([cu, cv]);
    }
    b.triangles.push([0, 1, 2]);
    b.triangles.push([0, 2, 3]);
    b.end()?;

    for ((si, bx), t) in present.iter().zip(&tiles[1..]) {
        let id = strokes.strokes[*si].id;
        b.begin(format!("stroke_{id}"), id);
        let uv = |cx: u32, cy: u32| {
            [
                (t.x + PAD + cx - bx[0]) as f32 / aw as f32,
                (t.y + PAD + cy - bx[1]) as f32 / ah as f32,
            ]
        };
        stroke_surface(&mut b, relief, id, *bx, opts.step, &uv);
        b.end()?;
    }
    let mesh = Mesh {
        positions: b.positions,
        uvs: b.uvs,
        triangles: b.triangles,
        groups: b.groups,
        atlas,
    };
    debug_assert!(mesh.validate().is_ok());
    Ok(mesh)
}

fn plate_colour(relief: &Relief, strokes: &StrokeSet) -> [f32; 3] {
    let img = &strokes.painting;
    let c = img.channels();
    let s = img.as_slice();
    let (mut sum, mut n) = ([0.0f64; 3], 0u64);
    for (i, &l) in relief.labels.iter().enumerate() {
        if l != 0 {
            continue;
        }
        let p = &s[i * c..i * c + c];
        let rgb = if c >= 3 {
            [p[0], p[1], p[2]]
        } else {
            [p[0]; 3]
        };
        for k in 0..3 {
            sum[k] += f64::from(rgb[k]);
        }
        n += 1;
    }
    if n == 0 {
        return [0.5; 3];
    }
    sum.map(|v| (v / n as f64) as f32)
}

#[derive(Default)]
struct Builder {
    positions: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    triangles: Vec<[u32; 3]>,
    groups: Vec<MeshGroup>,
    v0: usize,
    t0: usize,
}

impl Builder {
    fn begin(&mut self, name: String, stroke_id: u32) {
        self.v0 = self.positions.len();
        self.t0 = self.triangles.len();
        self.groups.push(MeshGroup {
            name,
            stroke_id,
            vertex_start: 0,
            vertex_count: 0,
            triangle_start: 0,
            triangle_count: 0,
        });
    }
    /// Closes the group; triangle indices pushed since `begin` are local and become global.
    fn end(&mut self) -> Result<(), MeshError> {
        let too = || MeshError::TooLarge("more than 2^32 vertices or triangles".into());
        let v0 = u32::try_from(self.v0).map_err(|_| too())?;
        let nv = u32::try_from(self.positions.len() - self.v0).map_err(|_| too())?;
        let t0 = u32::try_from(self.t0).map_err(|_| too())?;
        let nt = u32::try_from(self.triangles.len() - self.t0).map_err(|_| too())?;
        v0.checked_add(nv).ok_or_else(too)?;
        for t in &mut self.triangles[self.t0..] {
            *t = t.map(|i| i + v0);
        }
        let g = self.groups.last_mut().expect("begin was called");
        g.vertex_start = v0;
        g.vertex_count = nv;
        g.triangle_start = t0;
        g.triangle_count = nt;
        Ok(())
    }
}

/// Emits the pixel-corner surface of the pixels labelled `id` inside `bx`.
fn stroke_surface(
    b: &mut Builder,
    relief: &Relief,
    id: u32,
    bx: [u32; 4],
    step: u32,
    uv: &dyn Fn(u32, u32) -> [f32; 2],
) {
    let (w, h) = (relief.width, relief.height);
    let mm = relief.mm_per_px;
    let in_mask = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && x < i64::from(w)
            && y < i64::from(h)
            && relief.labels[(y as u32 * w + x as u32) as usize] == id
    };
    let z_at = |x: u32, y: u32| relief.z_mm[(y * w + x) as usize];
    let [x0, y0, x1, y1] = bx;
    let cw = (x1 - x0 + 1) as usize;
    let mut corner = vec![u32::MAX; cw * (y1 - y0 + 1) as usize];
    let base = b.positions.len();
    // Local index of corner (cx, cy), created on first use.
    let mut vert = |b: &mut Builder, cx: u32, cy: u32| -> u32 {
        let k = (cy - y0) as usize * cw + (cx - x0) as usize;
        if corner[k] == u32::MAX {
            let (mut sum, mut n) = (0.0f32, 0u32);
            for (dx, dy) in [(-1i64, -1i64), (0, -1), (-1, 0), (0, 0)] {
                let (px, py) = (i64::from(cx) + dx, i64::from(cy) + dy);
                if in_mask(px, py) {
                    sum += z_at(px as u32, py as u32);
                    n += 1;
                }
            }
            let z = if n > 0 { sum / n as f32 } else { 0.0 };
            corner[k] = (b.positions.len() - base) as u32;
            b.positions.push([cx as f32 * mm, (h - cy) as f32 * mm, z]);
            b.uvs.push(uv(cx, cy));
        }
        corner[k]
    };
    // Blocks of step × step pixels, aligned to multiples of `step`, wholly in the mask.
    let s = step;
    let (bx0, by0) = (x0 / s, y0 / s);
    let (nbx, nby) = ((x1 - 1) / s - bx0 + 1, (y1 - 1) / s - by0 + 1);
    let coarse_flags: Vec<bool> = (0..nby)
        .flat_map(|j| (0..nbx).map(move |i| (i, j)))
        .map(|(i, j)| {
            s > 1 && {
                let (px, py) = ((bx0 + i) * s, (by0 + j) * s);
                (py..py + s).all(|y| (px..px + s).all(|x| in_mask(i64::from(x), i64::from(y))))
            }
        })
        .collect();
    let coarse = |bxi: i64, byi: i64| {
        let (i, j) = (bxi - i64::from(bx0), byi - i64::from(by0));
        i >= 0
            && j >= 0
            && i < i64::from(nbx)
            && j < i64::from(nby)
            && coarse_flags[(j * i64::from(nbx) + i) as usize]
    };
    for y in y0..y1 {
        for x in x0..x1 {
            if !in_mask(i64::from(x), i64::from(y)) {
                continue;
            }
            let (bi, bj) = (i64::from(x / s), i64::from(y / s));
            if !coarse(bi, bj) {
                let bl = vert(b, x, y + 1);
                let br = vert(b, x + 1, y + 1);
                let tr = vert(b, x + 1, y);
                let tl = vert(b, x, y);
                b.triangles.push([bl, br, tr]);
                b.triangles.push([bl, tr, tl]);
                continue;
            }
            // A coarse block is emitted once, at its top-left pixel.
            if x % s != 0 || y % s != 0 {
                continue;
            }
            let (px0, py0, px1, py1) = (x, y, x + s, y + s);
            // Perimeter counter-clockwise on screen (= seen from +z): bottom edge left → right,
            // right edge bottom → top, top edge right → left, left edge top → bottom. An edge
            // keeps its inner corners when a fine cell of this stroke lies across it.
            let needs = |side: usize| -> bool {
                let (nb, outside): ((i64, i64), Vec<(i64, i64)>) = match side {
                    0 => (
                        (bi, bj + 1),
                        (px0..px1).map(|x| (i64::from(x), i64::from(py1))).collect(),
                    ),
                    1 => (
                        (bi + 1, bj),
                        (py0..py1).map(|y| (i64::from(px1), i64::from(y))).collect(),
                    ),
                    2 => (
                        (bi, bj - 1),
                        (px0..px1)
                            .map(|x| (i64::from(x), i64::from(py0) - 1))
                            .collect(),
                    ),
                    _ => (
                        (bi - 1, bj),
                        (py0..py1)
                            .map(|y| (i64::from(px0) - 1, i64::from(y)))
                            .collect(),
                    ),
                };
                !coarse(nb.0, nb.1) && outside.iter().any(|&(x, y)| in_mask(x, y))
            };
            let mut ring: Vec<(u32, u32)> = Vec::with_capacity(4 * s as usize);
            let split: [bool; 4] = [needs(0), needs(1), needs(2), needs(3)];
            let push_edge = |ring: &mut Vec<(u32, u32)>, pts: Vec<(u32, u32)>, keep: bool| {
                // `pts` runs from the edge's first corner up to, not including, its last.
                ring.push(pts[0]);
                if keep {
                    ring.extend_from_slice(&pts[1..]);
                }
            };
            push_edge(&mut ring, (px0..px1).map(|x| (x, py1)).collect(), split[0]);
            push_edge(
                &mut ring,
                (py0 + 1..=py1).rev().map(|y| (px1, y)).collect(),
                split[1],
            );
            push_edge(
                &mut ring,
                (px0 + 1..=px1).rev().map(|x| (x, py0)).collect(),
                split[2],
            );
            push_edge(&mut ring, (py0..py1).map(|y| (px0, y)).collect(), split[3]);
            let ids: Vec<u32> = ring.iter().map(|&(cx, cy)| vert(b, cx, cy)).collect();
            if ids.len() == 4 {
                b.triangles.push([ids[0], ids[1], ids[2]]);
                b.triangles.push([ids[0], ids[2], ids[3]]);
            } else {
                let (mut sum, n) = (0.0f32, (s * s) as f32);
                for yy in py0..py1 {
                    for xx in px0..px1 {
                        sum += z_at(xx, yy);
                    }
                }
                let c = (b.positions.len() - base) as u32;
                let (cx, cy) = (px0 as f32 + s as f32 / 2.0, py0 as f32 + s as f32 / 2.0);
                b.positions.push([cx * mm, (h as f32 - cy) * mm, sum / n]);
                let (u0, v0) = (uv(px0, py0), uv(px1, py1));
                b.uvs.push([(u0[0] + v0[0]) / 2.0, (u0[1] + v0[1]) / 2.0]);
                for k in 0..ids.len() {
                    b.triangles.push([c, ids[k], ids[(k + 1) % ids.len()]]);
                }
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use relievo_types::Stroke;

    /// Two overlapping disc strokes with dome heights on a `n × n` painting; the second is
    /// painted over the first.
    pub(crate) fn discs(n: u32) -> (Relief, StrokeSet) {
        let f = n as f32;
        let discs = [
            (0.38 * f, 0.45 * f, 0.28 * f, 3.0),
            (0.62 * f, 0.55 * f, 0.25 * f, 4.0),
        ];
        let mut labels = vec![0u32; (n * n) as usize];
        let mut z = vec![0.0f32; (n * n) as usize];
        let mut strokes = Vec::new();
        for (k, &(cx, cy, r, top)) in discs.iter().enumerate() {
            let id = k as u32 + 1;
            let x0 = (cx - r).floor().max(0.0) as u32;
            let y0 = (cy - r).floor().max(0.0) as u32;
            let x1 = ((cx + r).ceil() as u32 + 1).min(n);
            let y1 = ((cy + r).ceil() as u32 + 1).min(n);
            let mut alpha = Vec::new();
            for y in y0..y1 {
                for x in x0..x1 {
                    let d = ((x as f32 + 0.5 - cx).powi(2) + (y as f32 + 0.5 - cy).powi(2)).sqrt();
                    let inside = d < r;
                    alpha.push(if inside {
                        (1.0 - d / r).mul_add(0.5, 0.5)
                    } else {
                        0.0
                    });
                    if inside {
                        let i = (y * n + x) as usize;
                        labels[i] = id;
                        z[i] = top * (1.0 - (d / r).powi(2)).sqrt();
                    }
                }
            }
            strokes.push(Stroke {
                id,
                layer: id,
                color: [200, 40 + 100 * k as u8, 30],
                bbox: [x0, y0, x1, y1],
                alpha,
            });
        }
        let relief = Relief {
            width: n,
            height: n,
            mm_per_px: 0.5,
            z_mm: z,
            labels: labels.clone(),
        };
        let set = StrokeSet {
            width: n,
            height: n,
            strokes,
            labels,
            painting: Image::filled(n as usize, n as usize, 3, 0.8),
        };
        (relief, set)
    }

    #[test]
    fn per_pixel_mesh_counts_and_groups() {
        let (relief, set) = discs(32);
        let m = build_mesh(&relief, &set, &BuildOptions::default()).unwrap();
        m.validate().unwrap();
        assert_eq!(m.groups.len(), 3);
        assert_eq!(m.groups[0].name, "background");
        let areas = set.areas();
        for (g, a) in m.groups[1..].iter().zip(areas) {
            assert_eq!(u64::from(g.triangle_count), 2 * a, "{}", g.name);
        }
        // Every triangle faces +z with positive area; uvs in range.
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            assert!(cross > 0.0);
        }
        assert!(m.uvs.iter().flatten().all(|u| (0.0..=1.0).contains(u)));
        // Heights follow the relief and the atlas carries the strokes' opacity.
        let max = m.positions.iter().map(|p| p[2]).fold(0.0, f32::max);
        assert!(max > 3.0 && max <= relief.max_z());
        assert!(m.atlas.as_slice().chunks(4).any(|p| p[3] > 0.9));
        assert!(m.atlas.as_slice().chunks(4).any(|p| p[3] == 0.0));
        // Round trip through the value encoding.
        let v = relievo_value::AnyValue::new(m.clone());
        let back =
            relievo_value::decode_stream(&relievo_value::ValueType::of::<Mesh>(), &v.to_stream())
                .unwrap();
        assert_eq!(back.downcast_ref::<Mesh>(), Some(&m));
    }

    /// Every interior edge of a stroke surface is shared by exactly two triangles in opposite
    /// directions (no cracks, consistent orientation), with or without decimation.
    fn check_stroke_manifold(m: &Mesh) {
        for g in &m.groups[1..] {
            let (_, _, tris) = m.group_parts(g);
            let mut directed = HashMap::new();
            for t in &tris {
                for k in 0..3 {
                    *directed.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
                }
            }
            assert!(
                directed.values().all(|&n| n == 1),
                "{}: repeated directed edge",
                g.name
            );
        }
    }

    #[test]
    fn decimation_reduces_and_stays_conforming() {
        let (relief, set) = discs(48);
        let fine = build_mesh(&relief, &set, &BuildOptions { step: 1 }).unwrap();
        let coarse = build_mesh(&relief, &set, &BuildOptions { step: 4 }).unwrap();
        coarse.validate().unwrap();
        check_stroke_manifold(&fine);
        check_stroke_manifold(&coarse);
        assert!(coarse.triangles.len() * 2 < fine.triangles.len());
        // Same outline: the boundary edges (used once undirected) have the same total length.
        let boundary_len = |m: &Mesh| {
            let mut und: HashMap<(u32, u32), u32> = HashMap::new();
            for t in &m.triangles[2..] {
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    *und.entry((a.min(b), a.max(b))).or_default() += 1;
                }
            }
            let mut len = 0.0f64;
            for (&(a, b), &n) in &und {
                if n == 1 {
                    let (p, q) = (m.positions[a as usize], m.positions[b as usize]);
                    len += f64::from(((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt());
                }
            }
            len
        };
        assert!((boundary_len(&fine) - boundary_len(&coarse)).abs() < 1e-3);
        // The projected area is the same too.
        let area = |m: &Mesh| -> f64 {
            m.triangles[2..]
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| m.positions[i as usize]);
                    f64::from((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])) / 2.0
                })
                .sum()
        };
        assert!((area(&fine) - area(&coarse)).abs() < 1e-3);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let (relief, set) = discs(16);
        let mut r = relief.clone();
        r.labels[0] = 99;
        assert!(build_mesh(&r, &set, &BuildOptions::default()).is_err());
        let mut r = relief.clone();
        r.z_mm.pop();
        assert!(build_mesh(&r, &set, &BuildOptions::default()).is_err());
        assert!(build_mesh(&relief, &set, &BuildOptions { step: 0 }).is_err());
        // Deterministic.
        let a = build_mesh(&relief, &set, &BuildOptions { step: 2 }).unwrap();
        let b = build_mesh(&relief, &set, &BuildOptions { step: 2 }).unwrap();
        assert_eq!(a, b);
    }
}
