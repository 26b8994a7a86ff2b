//! [`Mesh`] and [`build_mesh`]: the texture-mapped high relief (thesis 6.2) as one textured
//! triangle mesh per stroke plus the background plate, from a [`Relief`], the [`StrokeSet`]
//! it was made from and, optionally, the painting at its full resolution.
//!
//! # Geometry
//! Coordinates are millimetres, right-handed: `x` to the right, `y` **up** (painting row 0 is
//! at `y = height · mm_per_px`), `z` out of the painting towards the viewer (the relief height).
//! Triangles are counter-clockwise seen from `+z`, so their normals point towards the viewer.
//!
//! The pieces are those of [`crate::surface`]: one continuous height field over the painting,
//! cut by owner along outlines that run between pixel centres, placed where the owners' soft
//! masks — upsampled to the full-resolution painting and guided by it
//! ([`crate::outline::GuidedOutline`]) — cross. Each stroke piece comes down to the surface
//! beneath it (plate or lower stroke) at its outline, which it shares with its neighbours: no
//! holes, no cracks, no floating edges, and the STL export ([`crate::stl`]) is the same surface
//! closed into a solid.
//!
//! Normals are per vertex, averaged over the triangles around it whose normals are within
//! `crease_deg` of each other; a vertex where the surface folds more sharply (the top of a
//! stroke's skirt) is split, so the skirts shade as creases, not smeared over the tops.
//!
//! # Texture
//! Seen from the front, the relief must look like the painting, whatever the strokes are
//! (LStroke layers, DStroke regions, soft or overlapping, covering the painting or not). Each
//! piece, the plate included, has its own tile in the atlas, at `texel_density` texels per
//! pixel of the full-resolution painting: where the piece is the front-most surface (its
//! footprint, rasterised at the tile's texel centres), the tile holds the painting itself;
//! around it the piece's own colours are carried outwards (nearest footprint texel), so a skirt
//! and any filtering show the stroke's colours, not its neighbour's. The strokes' own RGBA
//! (colour and soft opacity, thesis 6.2) stays the content of the stroke set; the exported
//! texture is opaque. With the default density of 1 and the painting of the strokes' own size,
//! a texel centre is a pixel centre: the front view reproduces the painting exactly at pixel
//! centres.
//!
//! The atlas is RGB, linear light. UVs are in `[0, 1]`, `u` to the right and `v` **down**
//! (image convention, as glTF); OBJ export flips `v`.

use crate::MeshError;
use crate::outline::GuidedOutline;
use crate::surface::{Surface, build_surface};
use rayon::prelude::*;
use relievo_nodes_image::raster::find_root;
use relievo_types::{Image, Relief, StrokeSet};
use relievo_value::{DecodeError, Reader, Value, Writer};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, VecDeque};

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

/// One group's positions, normals, uvs and triangles with group-local indices.
pub struct GroupParts<'a> {
    /// Positions, millimetres.
    pub positions: &'a [[f32; 3]],
    /// Unit normals.
    pub normals: &'a [[f32; 3]],
    /// Texture coordinates, `v` down.
    pub uvs: &'a [[f32; 2]],
    /// Triangles, local indices.
    pub triangles: Vec<[u32; 3]>,
}

/// A textured triangle mesh in millimetres, grouped per stroke (see the module docs for the
/// conventions).
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// Vertex positions, millimetres.
    pub positions: Vec<[f32; 3]>,
    /// Unit vertex normals.
    pub normals: Vec<[f32; 3]>,
    /// Texture coordinates into [`Mesh::atlas`], one per vertex, `v` down.
    pub uvs: Vec<[f32; 2]>,
    /// Triangles, counter-clockwise seen from `+z`.
    pub triangles: Vec<[u32; 3]>,
    /// The plate first, then the strokes in paint order.
    pub groups: Vec<MeshGroup>,
    /// RGB texture atlas, linear light.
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
        if self.uvs.len() != nv || self.normals.len() != nv {
            return bad(format!(
                "{nv} positions but {} uvs and {} normals",
                self.uvs.len(),
                self.normals.len()
            ));
        }
        if !matches!(self.atlas.channels(), 3 | 4) {
            return bad(format!(
                "atlas has {} channels, not 3 or 4",
                self.atlas.channels()
            ));
        }
        if self
            .positions
            .iter()
            .chain(&self.normals)
            .flatten()
            .any(|c| !c.is_finite())
        {
            return bad("non-finite position or normal".into());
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

    /// Positions, normals, uvs and triangles of one group, with indices local to the group.
    ///
    /// # Panics
    /// When `g` is not a group of this (validated) mesh.
    #[must_use]
    pub fn group_parts(&self, g: &MeshGroup) -> GroupParts<'_> {
        let vr = g.vertex_start as usize..(g.vertex_start + g.vertex_count) as usize;
        let tr = g.triangle_start as usize..(g.triangle_start + g.triangle_count) as usize;
        let triangles = self.triangles[tr]
            .iter()
            .map(|t| t.map(|i| i - g.vertex_start))
            .collect();
        GroupParts {
            positions: &self.positions[vr.clone()],
            normals: &self.normals[vr.clone()],
            uvs: &self.uvs[vr],
            triangles,
        }
    }

    /// The painting rectangle the mesh covers, `[x0, y0, x1, y1]` millimetres (the bounds of
    /// its positions in `x` and `y`; `[0; 4]` when empty).
    #[must_use]
    pub fn frame(&self) -> [f32; 4] {
        if self.positions.is_empty() {
            return [0.0; 4];
        }
        let mut f = [
            f32::INFINITY,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NEG_INFINITY,
        ];
        for p in &self.positions {
            f[0] = f[0].min(p[0]);
            f[1] = f[1].min(p[1]);
            f[2] = f[2].max(p[0]);
            f[3] = f[3].max(p[1]);
        }
        f
    }
}

impl Value for Mesh {
    const TYPE_NAME: &'static str = "Mesh";
    const ENCODING_VERSION: u32 = 2;
    fn encode(&self, w: &mut Writer) {
        let p: Vec<f32> = self.positions.iter().flatten().copied().collect();
        let n: Vec<f32> = self.normals.iter().flatten().copied().collect();
        let uv: Vec<f32> = self.uvs.iter().flatten().copied().collect();
        let t: Vec<u32> = self.triangles.iter().flatten().copied().collect();
        w.f32s(&p);
        w.f32s(&n);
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
        let n = r.f32s()?;
        let uv = r.f32s()?;
        let t = r.u32s()?;
        if p.len() % 3 != 0 || n.len() % 3 != 0 || uv.len() % 2 != 0 || t.len() % 3 != 0 {
            return Err(DecodeError::new("mesh arrays have partial elements"));
        }
        let ng = r.len(4 * 6)?;
        let mut groups = Vec::with_capacity(ng);
        for _ in 0..ng {
            groups.push(MeshGroup {
                name: r.str()?.to_owned(),
                stroke_id: r.u32()?,
                vertex_start: r.u32()?,
                vertex_count: r.u32()?,
                triangle_start: r.u32()?,
                triangle_count: r.u32()?,
            });
        }
        let v3 = |v: &[f32]| -> Vec<[f32; 3]> {
            v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
        };
        let mesh = Mesh {
            positions: v3(&p),
            normals: v3(&n),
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

/// Parameters of `mesh.build`: how the relief becomes a textured mesh (also the options of
/// `build_mesh`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct BuildOptions {
    /// Decimation: blocks of `step × step` cells wholly inside one stroke (or the plate) become
    /// one quad (1 = one cell per pixel). The outlines are never decimated.
    #[schemars(range(min = 1, max = 4096))]
    pub step: u32,
    /// Texels of the texture atlas per pixel of the full-resolution painting (0.25–8). At 1 the
    /// front view reproduces the painting pixel for pixel.
    #[schemars(range(min = 0.25, max = 8))]
    pub texel_density: f32,
    /// Window radius, in stroke (working) pixels, of the guided filter that upsamples the
    /// strokes' masks to the painting and places their outlines between pixel centres (0–64;
    /// larger: smoother outlines, less tied to the painting's edges).
    #[schemars(range(min = 0, max = 64))]
    pub outline_radius: f32,
    /// Regulariser of that guided filter, on sRGB values squared (> 0; smaller: outlines keep
    /// closer to the painting's colour edges).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub outline_eps: f32,
    /// Triangles meeting at a vertex share a smooth normal when they turn by less than this,
    /// degrees (0–180); sharper folds, such as the top of a stroke's skirt, stay creased.
    #[schemars(range(min = 0, max = 180))]
    pub crease_deg: f32,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            step: 1,
            texel_density: 1.0,
            outline_radius: 2.0,
            outline_eps: 1e-3,
            crease_deg: 60.0,
        }
    }
}

/// Texels of border around each atlas tile (against bleeding under bilinear filtering).
const PAD: i64 = 2;
/// The largest atlas side (what common viewers and GPUs take).
pub const MAX_ATLAS: u32 = 16384;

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
    if relief.width == 0 || relief.height == 0 {
        return Err(MeshError::Invalid("empty relief".into()));
    }
    let ids: std::collections::HashSet<u32> = strokes.strokes.iter().map(|s| s.id).collect();
    if let Some(&l) = relief.labels.iter().find(|&&l| l != 0 && !ids.contains(&l)) {
        return Err(MeshError::Invalid(format!(
            "relief labels name stroke {l}, which is not in the stroke set"
        )));
    }
    Ok(())
}

fn check_options(o: &BuildOptions) -> Result<(), MeshError> {
    let bad = |m: String| Err(MeshError::Invalid(m));
    if o.step == 0 {
        return bad("step must be at least 1".into());
    }
    if !(0.25..=8.0).contains(&o.texel_density) {
        return bad(format!(
            "texel_density must be in [0.25, 8], got {}",
            o.texel_density
        ));
    }
    if !(o.outline_radius.is_finite() && (0.0..=64.0).contains(&o.outline_radius)) {
        return bad(format!(
            "outline_radius must be in [0, 64], got {}",
            o.outline_radius
        ));
    }
    if !(o.outline_eps.is_finite() && o.outline_eps > 0.0) {
        return bad(format!("outline_eps must be > 0, got {}", o.outline_eps));
    }
    if !(0.0..=180.0).contains(&o.crease_deg) {
        return bad(format!(
            "crease_deg must be in [0, 180], got {}",
            o.crease_deg
        ));
    }
    Ok(())
}

/// Checks that `full` is the strokes' painting at another size (same aspect within a pixel).
fn check_full(full: &Image, w: u32, h: u32) -> Result<(), MeshError> {
    let (fw, fh) = (full.width() as f64, full.height() as f64);
    let (w, h) = (f64::from(w), f64::from(h));
    let (sx, sy) = (fw / w, fh / h);
    // Each side is rounded to a whole pixel at either size.
    let tol = sx.max(sy) / w.min(h) + 1.0 / fw.min(fh);
    if fw < 1.0 || fh < 1.0 || (sx - sy).abs() / sx.max(sy) > tol + 1e-9 {
        return Err(MeshError::Invalid(format!(
            "the painting is {}x{} but the strokes are {w}x{h}: not the same picture at another size",
            full.width(),
            full.height()
        )));
    }
    if full.channels() == 0 {
        return Err(MeshError::Invalid("the painting has no channels".into()));
    }
    Ok(())
}

/// Builds the per-stroke meshes, the plate and the texture atlas (see the module docs).
///
/// `painting` is the full-resolution painting to texture from (the strokes may have been
/// extracted at a smaller working size); `None` uses the stroke set's own painting. Strokes
/// that own no pixel of the relief get no group. Vertex order, triangle order and the atlas
/// are deterministic, at any thread count.
///
/// # Errors
/// [`MeshError::Invalid`] when the relief, stroke set or painting are malformed or do not
/// match, or an option is out of range; [`MeshError::TooLarge`] when indices would not fit
/// `u32` or the atlas would be wider or taller than [`MAX_ATLAS`].
pub fn build_mesh(
    relief: &Relief,
    strokes: &StrokeSet,
    painting: Option<&Image>,
    opts: &BuildOptions,
) -> Result<Mesh, MeshError> {
    check_inputs(relief, strokes)?;
    check_options(opts)?;
    let full = painting.unwrap_or(&strokes.painting);
    check_full(full, relief.width, relief.height)?;
    let (w, h) = (relief.width as usize, relief.height as usize);
    let outline = GuidedOutline::new(
        &relief.labels,
        w,
        h,
        full,
        opts.outline_radius,
        opts.outline_eps,
    );
    let surface = build_surface(relief, &outline, opts.step)?;
    build_from_surface(&surface, relief, strokes, full, opts)
}

/// One group before it is laid into the mesh.
struct Piece {
    id: u32,
    /// Surface vertex of every local vertex (after crease splits).
    source: Vec<u32>,
    normals: Vec<[f32; 3]>,
    triangles: Vec<[u32; 3]>,
    /// Texel box `[gx0, gy0, gx1, gy1]` on the global texel grid.
    texels: [i64; 4],
}

/// Texels per working pixel, x and y.
fn texel_scale(full: &Image, w: usize, h: usize, density: f32) -> [f64; 2] {
    let d = f64::from(density);
    [
        full.width() as f64 / w as f64 * d,
        full.height() as f64 / h as f64 * d,
    ]
}

fn build_from_surface(
    surface: &Surface,
    relief: &Relief,
    strokes: &StrokeSet,
    full: &Image,
    opts: &BuildOptions,
) -> Result<Mesh, MeshError> {
    let (w, h) = (relief.width as usize, relief.height as usize);
    let mm = relief.mm_per_px;
    let hh = h as f32;
    let pos_mm = |v: u32| {
        let p = surface.xy[v as usize];
        [p[0] * mm, (hh - p[1]) * mm, surface.z[v as usize]]
    };
    // Group order: the plate, then the strokes in paint order.
    let mut order: Vec<u32> = vec![0];
    order.extend(strokes.strokes.iter().map(|s| s.id));
    let index: HashMap<u32, usize> = order.iter().enumerate().map(|(k, &l)| (l, k)).collect();
    let mut buckets: Vec<Vec<[u32; 3]>> = vec![Vec::new(); order.len()];
    for (t, o) in surface.triangles.iter().zip(&surface.owner) {
        buckets[index[o]].push(*t);
    }
    let k = texel_scale(full, w, h, opts.texel_density);
    let cos_crease = opts.crease_deg.to_radians().cos();
    let pieces: Vec<Piece> = order
        .par_iter()
        .zip(buckets.into_par_iter())
        .filter(|(_, tris)| !tris.is_empty())
        .map(|(&id, tris)| {
            let mut verts: Vec<u32> = tris.iter().flatten().copied().collect();
            verts.sort_unstable();
            verts.dedup();
            let local = |v: u32| verts.binary_search(&v).expect("own vertex") as u32;
            let ltris: Vec<[u32; 3]> = tris.iter().map(|t| t.map(local)).collect();
            let pos: Vec<[f32; 3]> = verts.iter().map(|&v| pos_mm(v)).collect();
            let (split, normals, triangles) = crease_normals(&pos, &ltris, cos_crease);
            let source = split.iter().map(|&l| verts[l as usize]).collect();
            let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
            for &v in &verts {
                let p = surface.xy[v as usize];
                x0 = x0.min(p[0]);
                y0 = y0.min(p[1]);
                x1 = x1.max(p[0]);
                y1 = y1.max(p[1]);
            }
            let texels = [
                (f64::from(x0) * k[0]).floor() as i64 - PAD,
                (f64::from(y0) * k[1]).floor() as i64 - PAD,
                (f64::from(x1) * k[0]).ceil() as i64 + PAD,
                (f64::from(y1) * k[1]).ceil() as i64 + PAD,
            ];
            Piece {
                id,
                source,
                normals,
                triangles,
                texels,
            }
        })
        .collect();
    let sizes: Vec<(u32, u32)> = pieces
        .iter()
        .map(|p| {
            (
                (p.texels[2] - p.texels[0]) as u32,
                (p.texels[3] - p.texels[1]) as u32,
            )
        })
        .collect();
    let (pos, aw, ah) = pack(&sizes);
    if aw > MAX_ATLAS || ah > MAX_ATLAS {
        return Err(MeshError::TooLarge(format!(
            "the texture atlas would be {aw}x{ah} texels (at most {MAX_ATLAS} a side): lower \
             texel_density ({})",
            opts.texel_density
        )));
    }
    // Tiles, filled in parallel, then laid into the atlas.
    let tiles: Vec<Vec<f32>> = pieces
        .par_iter()
        .map(|p| fill_tile(p, surface, full, k, opts.texel_density))
        .collect();
    let mut atlas = vec![0f32; aw as usize * ah as usize * 3];
    for ((p, tile), &(tx, ty)) in pieces.iter().zip(&tiles).zip(&pos) {
        let tw = (p.texels[2] - p.texels[0]) as usize;
        for (r, row) in tile.chunks_exact(3 * tw).enumerate() {
            let o = ((ty as usize + r) * aw as usize + tx as usize) * 3;
            atlas[o..o + 3 * tw].copy_from_slice(row);
        }
    }
    let atlas = Image::from_vec(aw as usize, ah as usize, 3, atlas)
        .map_err(|e| MeshError::Invalid(e.to_string()))?;

    let too = || MeshError::TooLarge("more than 2^32 vertices or triangles".into());
    let nv: usize = pieces.iter().map(|p| p.source.len()).sum();
    let nt: usize = pieces.iter().map(|p| p.triangles.len()).sum();
    u32::try_from(nv).map_err(|_| too())?;
    u32::try_from(nt).map_err(|_| too())?;
    let mut mesh = Mesh {
        positions: Vec::with_capacity(nv),
        normals: Vec::with_capacity(nv),
        uvs: Vec::with_capacity(nv),
        triangles: Vec::with_capacity(nt),
        groups: Vec::with_capacity(pieces.len()),
        atlas,
    };
    let (awf, ahf) = (f64::from(aw), f64::from(ah));
    for (p, &(tx, ty)) in pieces.iter().zip(&pos) {
        let v0 = mesh.positions.len() as u32;
        let t0 = mesh.triangles.len() as u32;
        for (&s, n) in p.source.iter().zip(&p.normals) {
            let q = surface.xy[s as usize];
            mesh.positions.push(pos_mm(s));
            mesh.normals.push(*n);
            mesh.uvs.push([
                ((f64::from(tx) + f64::from(q[0]) * k[0] - p.texels[0] as f64) / awf) as f32,
                ((f64::from(ty) + f64::from(q[1]) * k[1] - p.texels[1] as f64) / ahf) as f32,
            ]);
        }
        mesh.triangles
            .extend(p.triangles.iter().map(|t| t.map(|i| i + v0)));
        mesh.groups.push(MeshGroup {
            name: if p.id == 0 {
                "background".into()
            } else {
                format!("stroke_{}", p.id)
            },
            stroke_id: p.id,
            vertex_start: v0,
            vertex_count: p.source.len() as u32,
            triangle_start: t0,
            triangle_count: p.triangles.len() as u32,
        });
    }
    debug_assert!(mesh.validate().is_ok());
    Ok(mesh)
}

/// Shelf-packs tiles (sizes in texels) in the given order; returns positions and atlas size.
fn pack(sizes: &[(u32, u32)]) -> (Vec<(u32, u32)>, u32, u32) {
    let area: u64 = sizes
        .iter()
        .map(|&(w, h)| u64::from(w) * u64::from(h))
        .sum();
    let widest = sizes.iter().map(|s| s.0).max().unwrap_or(1);
    let target = ((area as f64).sqrt() * 1.1).ceil() as u32;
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

/// Per-vertex normals with creases: around each vertex, the triangles whose (area-weighted)
/// normals are within the crease angle of each other — transitively — share one averaged
/// normal; each such cluster becomes its own vertex. Returns, per new vertex, the old vertex
/// it copies, the normals, and the triangles re-indexed.
fn crease_normals(
    pos: &[[f32; 3]],
    tris: &[[u32; 3]],
    cos_crease: f32,
) -> (Vec<u32>, Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let face: Vec<[f64; 3]> = tris
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| pos[i as usize].map(f64::from));
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ]
        })
        .collect();
    let unit = |n: [f64; 3]| {
        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if l > 0.0 {
            n.map(|x| x / l)
        } else {
            [0.0, 0.0, 1.0]
        }
    };
    let fu: Vec<[f64; 3]> = face.iter().map(|&n| unit(n)).collect();
    // Corners around each vertex (CSR).
    let nv = pos.len();
    let mut start = vec![0usize; nv + 1];
    for t in tris {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for i in 0..nv {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut corners = vec![(0u32, 0u8); 3 * tris.len()];
    for (f, t) in tris.iter().enumerate() {
        for (c, &v) in t.iter().enumerate() {
            corners[fill[v as usize]] = (f as u32, c as u8);
            fill[v as usize] += 1;
        }
    }
    let mut source = Vec::with_capacity(nv);
    let mut normals = Vec::with_capacity(nv);
    let mut out = tris.to_vec();
    let cos = f64::from(cos_crease);
    let mut parent: Vec<usize> = Vec::new();
    for v in 0..nv {
        let cs = &corners[start[v]..start[v + 1]];
        let n = cs.len();
        parent.clear();
        parent.extend(0..n);
        for a in 0..n {
            for b in a + 1..n {
                let (fa, fb) = (fu[cs[a].0 as usize], fu[cs[b].0 as usize]);
                if fa[0] * fb[0] + fa[1] * fb[1] + fa[2] * fb[2] >= cos {
                    let (ra, rb) = (find_root(&mut parent, a), find_root(&mut parent, b));
                    if ra != rb {
                        parent[ra.max(rb)] = ra.min(rb);
                    }
                }
            }
        }
        // Clusters in order of their first corner.
        let mut id_of_root: Vec<(usize, u32)> = Vec::new();
        let mut sums: Vec<[f64; 3]> = Vec::new();
        for a in 0..n {
            let r = find_root(&mut parent, a);
            let k = match id_of_root.iter().position(|&(root, _)| root == r) {
                Some(k) => k,
                None => {
                    id_of_root.push((r, (source.len() + id_of_root.len()) as u32));
                    sums.push([0.0; 3]);
                    id_of_root.len() - 1
                }
            };
            let fnrm = face[cs[a].0 as usize];
            for d in 0..3 {
                sums[k][d] += fnrm[d];
            }
            let (f, c) = cs[a];
            out[f as usize][c as usize] = id_of_root[k].1;
        }
        for s in sums {
            source.push(v as u32);
            normals.push(unit(s).map(|x| x as f32));
        }
    }
    (source, normals, out)
}

/// Fills a piece's tile (RGB, linear, row-major over its texel box): the painting where the
/// piece is front-most, its own colours carried outwards elsewhere.
fn fill_tile(p: &Piece, surface: &Surface, full: &Image, k: [f64; 2], density: f32) -> Vec<f32> {
    let [gx0, gy0, gx1, gy1] = p.texels;
    let (tw, th) = ((gx1 - gx0) as usize, (gy1 - gy0) as usize);
    let mut inside = vec![false; tw * th];
    // Rasterise the footprint at texel centres (texel coordinates, centres at +0.5).
    for t in &p.triangles {
        let src = t.map(|i| p.source[i as usize]);
        let q = src.map(|v| {
            let a = surface.xy[v as usize];
            [
                f64::from(a[0]) * k[0] - gx0 as f64,
                f64::from(a[1]) * k[1] - gy0 as f64,
            ]
        });
        let lo_x = q.iter().map(|a| a[0]).fold(f64::MAX, f64::min);
        let hi_x = q.iter().map(|a| a[0]).fold(f64::MIN, f64::max);
        let lo_y = q.iter().map(|a| a[1]).fold(f64::MAX, f64::min);
        let hi_y = q.iter().map(|a| a[1]).fold(f64::MIN, f64::max);
        let cross = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
            (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        };
        let area = cross(q[0], q[1], q[2]);
        if area == 0.0 {
            continue;
        }
        let xa = ((lo_x - 0.5).ceil().max(0.0)) as usize;
        let xb = ((hi_x - 0.5).floor().min(tw as f64 - 1.0)) as i64;
        let ya = ((lo_y - 0.5).ceil().max(0.0)) as usize;
        let yb = ((hi_y - 0.5).floor().min(th as f64 - 1.0)) as i64;
        if xb < xa as i64 || yb < ya as i64 {
            continue;
        }
        let tol = -1e-9 * area.abs();
        for ty in ya..=yb as usize {
            for tx in xa..=xb as usize {
                let c = [tx as f64 + 0.5, ty as f64 + 0.5];
                let w0 = cross(q[1], q[2], c) * area.signum();
                let w1 = cross(q[2], q[0], c) * area.signum();
                let w2 = cross(q[0], q[1], c) * area.signum();
                if w0 >= tol && w1 >= tol && w2 >= tol {
                    inside[ty * tw + tx] = true;
                }
            }
        }
    }
    let (fw, fh, fc) = (full.width(), full.height(), full.channels());
    let src = full.as_slice();
    let px = |x: usize, y: usize| -> [f32; 3] {
        let o = (y * fw + x) * fc;
        if fc >= 3 {
            [src[o], src[o + 1], src[o + 2]]
        } else {
            [src[o]; 3]
        }
    };
    let d = f64::from(density);
    let sample = |gx: i64, gy: i64| -> [f32; 3] {
        if density == 1.0 {
            return px(
                gx.clamp(0, fw as i64 - 1) as usize,
                gy.clamp(0, fh as i64 - 1) as usize,
            );
        }
        // Bilinear at the texel centre, in full-resolution pixels.
        let x = ((gx as f64 + 0.5) / d - 0.5).clamp(0.0, (fw - 1) as f64);
        let y = ((gy as f64 + 0.5) / d - 0.5).clamp(0.0, (fh - 1) as f64);
        let (ix, iy) = (x.floor() as usize, y.floor() as usize);
        let (jx, jy) = ((ix + 1).min(fw - 1), (iy + 1).min(fh - 1));
        let (fx, fy) = ((x - ix as f64) as f32, (y - iy as f64) as f32);
        let (a, b, c, e) = (px(ix, iy), px(jx, iy), px(ix, jy), px(jx, jy));
        std::array::from_fn(|i| {
            (a[i] * (1.0 - fx) + b[i] * fx) * (1.0 - fy) + (c[i] * (1.0 - fx) + e[i] * fx) * fy
        })
    };
    let mut out = vec![0f32; tw * th * 3];
    let any = inside.iter().any(|&b| b);
    let mut queue = VecDeque::new();
    let mut done = vec![false; tw * th];
    for ty in 0..th {
        for tx in 0..tw {
            let i = ty * tw + tx;
            if inside[i] || !any {
                out[3 * i..3 * i + 3].copy_from_slice(&sample(gx0 + tx as i64, gy0 + ty as i64));
                done[i] = true;
                queue.push_back(i);
            }
        }
    }
    // Carry the footprint's colours outwards, breadth first (nearest texel, 4-neighbours).
    while let Some(i) = queue.pop_front() {
        let (x, y) = (i % tw, i / tw);
        let nbrs = [
            (x > 0).then(|| i - 1),
            (x + 1 < tw).then(|| i + 1),
            (y > 0).then(|| i - tw),
            (y + 1 < th).then(|| i + tw),
        ];
        for j in nbrs.into_iter().flatten() {
            if !done[j] {
                done[j] = true;
                out.copy_within(3 * i..3 * i + 3, 3 * j);
                queue.push_back(j);
            }
        }
    }
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use relievo_types::Stroke;

    /// Two overlapping disc strokes with dome heights on a `n × n` painting; the second is
    /// painted over the first. The painting is a colour ramp with the discs' colours painted
    /// in.
    pub(crate) fn discs(n: u32) -> (Relief, StrokeSet) {
        let f = n as f32;
        let discs = [
            (0.38 * f, 0.45 * f, 0.28 * f, 3.0),
            (0.62 * f, 0.55 * f, 0.25 * f, 4.0),
        ];
        let mut labels = vec![0u32; (n * n) as usize];
        let mut z = vec![0.0f32; (n * n) as usize];
        let mut strokes = Vec::new();
        let mut painting: Vec<f32> = (0..n * n)
            .flat_map(|i| {
                let (x, y) = ((i % n) as f32 / f, (i / n) as f32 / f);
                [0.2 + 0.6 * x, 0.5, 0.2 + 0.6 * y]
            })
            .collect();
        for (k, &(cx, cy, r, top)) in discs.iter().enumerate() {
            let id = k as u32 + 1;
            let x0 = (cx - r).floor().max(0.0) as u32;
            let y0 = (cy - r).floor().max(0.0) as u32;
            let x1 = ((cx + r).ceil() as u32 + 1).min(n);
            let y1 = ((cy + r).ceil() as u32 + 1).min(n);
            let color = [200, 40 + 100 * k as u8, 30];
            let lin = color.map(|c| relievo_nodes_image::srgb::eotf(f32::from(c) / 255.0));
            let mut alpha = Vec::new();
            for y in y0..y1 {
                for x in x0..x1 {
                    let d = ((x as f32 + 0.5 - cx).powi(2) + (y as f32 + 0.5 - cy).powi(2)).sqrt();
                    let inside = d < r;
                    let a = if inside {
                        (1.0 - d / r).mul_add(0.5, 0.5)
                    } else {
                        0.0
                    };
                    alpha.push(a);
                    let i = (y * n + x) as usize;
                    for c in 0..3 {
                        painting[3 * i + c] += (lin[c] - painting[3 * i + c]) * a;
                    }
                    if inside {
                        labels[i] = id;
                        z[i] = top * (1.0 - (d / r).powi(2)).sqrt();
                    }
                }
            }
            strokes.push(Stroke {
                id,
                layer: id,
                color,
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
            painting: Image::from_vec(n as usize, n as usize, 3, painting).unwrap(),
        };
        (relief, set)
    }

    pub(crate) fn build(relief: &Relief, set: &StrokeSet, step: u32) -> Mesh {
        let o = BuildOptions {
            step,
            ..Default::default()
        };
        build_mesh(relief, set, None, &o).unwrap()
    }

    #[test]
    fn groups_normals_uvs_and_round_trip() {
        let (relief, set) = discs(32);
        let m = build(&relief, &set, 1);
        m.validate().unwrap();
        assert_eq!(m.groups.len(), 3);
        assert_eq!(m.groups[0].name, "background");
        assert_eq!(m.groups[2].name, "stroke_2");
        // Every triangle faces +z with positive area (the skirts are steep, not vertical).
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            assert!(cross > 0.0);
        }
        assert!(m.uvs.iter().flatten().all(|u| (0.0..=1.0).contains(u)));
        assert!(m.normals.iter().all(|n| {
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            (l - 1.0).abs() < 1e-5 && n[2] > -1e-6
        }));
        // Heights follow the relief; the skirts' creases split vertices.
        let max = m.positions.iter().map(|p| p[2]).fold(0.0, f32::max);
        assert!(max > 3.0 && max <= relief.max_z());
        let mut by_pos = std::collections::HashMap::new();
        for (g, grp) in m.groups.iter().enumerate() {
            for v in grp.vertex_start..grp.vertex_start + grp.vertex_count {
                *by_pos
                    .entry((g, m.positions[v as usize].map(f32::to_bits)))
                    .or_insert(0) += 1;
            }
        }
        assert!(by_pos.values().any(|&n| n > 1), "no crease split");
        // Round trip through the value encoding.
        let v = relievo_value::AnyValue::new(m.clone());
        let back =
            relievo_value::decode_stream(&relievo_value::ValueType::of::<Mesh>(), &v.to_stream())
                .unwrap();
        assert_eq!(back.downcast_ref::<Mesh>(), Some(&m));
    }

    /// Every interior edge of a group is shared by exactly two triangles in opposite
    /// directions once the crease splits are welded back (no cracks, consistent orientation).
    fn check_manifold(m: &Mesh) {
        for g in &m.groups {
            let parts = m.group_parts(g);
            let key = |i: u32| parts.positions[i as usize].map(f32::to_bits);
            let mut directed = HashMap::new();
            for t in &parts.triangles {
                for k in 0..3 {
                    *directed
                        .entry((key(t[k]), key(t[(k + 1) % 3])))
                        .or_insert(0) += 1;
                }
            }
            assert!(
                directed.values().all(|&n| n == 1),
                "{}: repeated directed edge",
                g.name
            );
        }
    }

    fn projected_area(m: &Mesh, from: usize) -> f64 {
        let g0 = m.groups[from].triangle_start as usize;
        m.triangles[g0..]
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                f64::from((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])) / 2.0
            })
            .sum()
    }

    #[test]
    fn decimation_reduces_and_keeps_the_outlines() {
        let (relief, set) = discs(48);
        let fine = build(&relief, &set, 1);
        let coarse = build(&relief, &set, 4);
        coarse.validate().unwrap();
        check_manifold(&fine);
        check_manifold(&coarse);
        assert!(coarse.triangles.len() * 2 < fine.triangles.len());
        // The same footprint: the strokes' projected area is unchanged, and the whole mesh
        // covers the painting exactly.
        assert!((projected_area(&fine, 1) - projected_area(&coarse, 1)).abs() < 1e-3);
        let full = 48.0 * 48.0 * 0.25;
        assert!((projected_area(&fine, 0) - full).abs() < 1e-3);
        assert!((projected_area(&coarse, 0) - full).abs() < 1e-3);
    }

    #[test]
    fn texture_is_the_painting_over_each_footprint() {
        let (relief, set) = discs(32);
        let m = build(&relief, &set, 1);
        // At every pixel-centre vertex, the atlas texel under its uv is the painting's pixel.
        let (aw, ah) = (m.atlas.width(), m.atlas.height());
        let a = m.atlas.as_slice();
        let p = set.painting.as_slice();
        let mut checked = 0;
        for (q, uv) in m.positions.iter().zip(&m.uvs) {
            let (x, y) = (q[0] / 0.5, 32.0 - q[1] / 0.5);
            if x.fract() != 0.5 || y.fract() != 0.5 {
                continue;
            }
            let (tx, ty) = (uv[0] * aw as f32 - 0.5, uv[1] * ah as f32 - 0.5);
            assert!((tx - tx.round()).abs() < 1e-3 && (ty - ty.round()).abs() < 1e-3);
            let t = (ty.round() as usize * aw + tx.round() as usize) * 3;
            let s = (y as usize * 32 + x as usize) * 3;
            assert_eq!(&a[t..t + 3], &p[s..s + 3]);
            checked += 1;
        }
        assert!(checked > 32 * 32);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let (relief, set) = discs(16);
        let mut r = relief.clone();
        r.labels[0] = 99;
        assert!(build_mesh(&r, &set, None, &BuildOptions::default()).is_err());
        let mut r = relief.clone();
        r.z_mm.pop();
        assert!(build_mesh(&r, &set, None, &BuildOptions::default()).is_err());
        for o in [
            BuildOptions {
                step: 0,
                ..Default::default()
            },
            BuildOptions {
                texel_density: 0.0,
                ..Default::default()
            },
            BuildOptions {
                outline_eps: 0.0,
                ..Default::default()
            },
            BuildOptions {
                crease_deg: f32::NAN,
                ..Default::default()
            },
        ] {
            assert!(build_mesh(&relief, &set, None, &o).is_err(), "{o:?}");
        }
        let wrong = Image::filled(16, 40, 3, 0.5);
        let e = build_mesh(&relief, &set, Some(&wrong), &BuildOptions::default()).unwrap_err();
        assert!(e.to_string().contains("16x40"), "{e}");
        // Deterministic.
        let a = build(&relief, &set, 2);
        let b = build(&relief, &set, 2);
        assert_eq!(a, b);
    }
}
