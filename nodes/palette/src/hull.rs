//! [`Hull`]: the convex hull of a colour set, with its face planes and point distances.

use crate::PaletteError;
use crate::geom::{
    V3, cross, dot, norm, point_segment_distance, point_triangle_distance, scale, sub, tri_normal,
};
use glam::Vec3A;
use quickhull::ConvexTriangleMesh;
use std::collections::HashMap;

/// Extent below which a point set counts as a single point.
const EPS_POINT: f64 = 1e-7;
/// Distance below which a point set counts as lying on a line, or on a plane.
const EPS_FLAT: f64 = 1e-6;
/// Twice a face's area below which its plane is not trusted (a sliver).
const EPS_AREA: f64 = 1e-14;

/// The convex hull of a point set in RGB space (in this crate: sRGB-encoded `[0, 1]³`).
///
/// Vertices are kept as `f64` values that are exactly representable as `f32` (the hull is
/// computed in `f32` by [`quickhull`]). The hull of a *d*-dimensional point set is:
///
/// - `dimension() == 3`: a polytope; [`Hull::faces`] are its triangles, wound counter-clockwise
///   seen from outside (outward normals);
/// - `dimension() == 2`: a convex polygon; the vertices are in cyclic order, there are no faces;
/// - `dimension() == 1`: a segment (two vertices); `0`: a single point.
#[derive(Clone, Debug, PartialEq)]
pub struct Hull {
    vertices: Vec<V3>,
    faces: Vec<[usize; 3]>,
    /// Unit outward normal and offset of each face (`n · x = d` on the plane); `None` for a
    /// sliver face.
    planes: Vec<Option<(V3, f64)>>,
    /// The defined planes as `[n_x, n_y, n_z, d]`, packed for the inside test.
    packed: Vec<[f64; 4]>,
    dim: usize,
    /// Polygon plane normal (unit), for `dim == 2`.
    normal: V3,
}

/// Rounds to the nearest `f32` (the precision [`quickhull`] works in).
pub(crate) fn round_f32(p: V3) -> V3 {
    p.map(|c| f64::from(c as f32))
}

fn bits(p: V3) -> [u32; 3] {
    p.map(|c| (c as f32).to_bits())
}

impl Hull {
    /// The convex hull of `points`.
    ///
    /// Points are rounded to `f32`. Flat sets (all points within 1e-6 of a plane, a line, or a
    /// point) give a polygon, a segment or a point rather than a degenerate polytope.
    ///
    /// # Errors
    /// [`PaletteError::NoColours`] for an empty set, [`PaletteError::NonFinite`] when a
    /// coordinate is NaN or infinite, [`PaletteError::Hull`] when the hull construction fails.
    pub fn from_points(points: &[[f64; 3]]) -> Result<Hull, PaletteError> {
        if points.is_empty() {
            return Err(PaletteError::NoColours);
        }
        if points.iter().flatten().any(|c| !c.is_finite()) {
            return Err(PaletteError::NonFinite);
        }
        let pts: Vec<V3> = points.iter().map(|p| round_f32(*p)).collect();
        // Affine dimension, by farthest points.
        let far = |from: V3| {
            pts.iter()
                .copied()
                .map(|p| (crate::geom::dist(p, from), p))
                .fold((-1.0, from), |a, b| if b.0 > a.0 { b } else { a })
        };
        let (d0, b) = far(pts[0]);
        if d0 < EPS_POINT {
            return Ok(Hull::point(pts[0]));
        }
        let (_, a) = far(b);
        let u = scale(sub(a, b), 1.0 / crate::geom::dist(a, b));
        let (dl, c) = pts
            .iter()
            .map(|&p| (norm(cross(sub(p, b), u)), p))
            .fold((-1.0, b), |x, y| if y.0 > x.0 { y } else { x });
        if dl < EPS_FLAT {
            return Ok(Hull::segment(&pts, u));
        }
        let n = tri_normal(b, a, c);
        let n = scale(n, 1.0 / norm(n));
        let off = pts
            .iter()
            .map(|&p| dot(n, sub(p, b)).abs())
            .fold(0.0, f64::max);
        if off < EPS_FLAT {
            return Ok(Hull::polygon(&pts, b, u, n));
        }
        match Hull::polytope(&pts)? {
            Some(h) => Ok(h),
            // quickhull found the set flat at its own tolerance.
            None => Ok(Hull::polygon(&pts, b, u, n)),
        }
    }

    fn point(p: V3) -> Hull {
        Hull {
            vertices: vec![p],
            faces: Vec::new(),
            planes: Vec::new(),
            packed: Vec::new(),
            dim: 0,
            normal: [0.0; 3],
        }
    }

    fn segment(pts: &[V3], u: V3) -> Hull {
        let (mut lo, mut hi) = ((f64::INFINITY, pts[0]), (f64::NEG_INFINITY, pts[0]));
        for &p in pts {
            let t = dot(p, u);
            if t < lo.0 {
                lo = (t, p);
            }
            if t > hi.0 {
                hi = (t, p);
            }
        }
        Hull {
            vertices: vec![lo.1, hi.1],
            faces: Vec::new(),
            planes: Vec::new(),
            packed: Vec::new(),
            dim: 1,
            normal: [0.0; 3],
        }
    }

    /// 2-D hull (Andrew's monotone chain) of the points projected on the plane through `o`
    /// spanned by `u` and `n × u`; the vertices keep their 3-D positions.
    fn polygon(pts: &[V3], o: V3, u: V3, n: V3) -> Hull {
        let v = cross(n, u);
        let mut p2: Vec<(f64, f64, usize)> = pts
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                let d = sub(p, o);
                (dot(d, u), dot(d, v), i)
            })
            .collect();
        p2.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        p2.dedup_by(|a, b| a.0 == b.0 && a.1 == b.1);
        let turn = |o: (f64, f64, usize), a: (f64, f64, usize), b: (f64, f64, usize)| {
            (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
        };
        let mut chain: Vec<(f64, f64, usize)> = Vec::with_capacity(p2.len() + 1);
        for pass in 0..2 {
            let start = chain.len();
            let iter: Box<dyn Iterator<Item = &(f64, f64, usize)>> = if pass == 0 {
                Box::new(p2.iter())
            } else {
                Box::new(p2.iter().rev())
            };
            for &q in iter {
                while chain.len() >= start + 2
                    && turn(chain[chain.len() - 2], chain[chain.len() - 1], q) <= 1e-15
                {
                    chain.pop();
                }
                chain.push(q);
            }
            chain.pop();
        }
        if chain.len() < 3 {
            return Hull::segment(pts, u);
        }
        Hull {
            vertices: chain.iter().map(|q| pts[q.2]).collect(),
            faces: Vec::new(),
            planes: Vec::new(),
            packed: Vec::new(),
            dim: 2,
            normal: n,
        }
    }

    /// A polygon from vertices already in convex cyclic order (used by the 2-D simplifier).
    pub(crate) fn polygon_from_cycle(vertices: Vec<V3>, normal: V3) -> Hull {
        Hull {
            vertices,
            faces: Vec::new(),
            planes: Vec::new(),
            packed: Vec::new(),
            dim: 2,
            normal,
        }
    }

    /// 3-D hull by quickhull; `None` when quickhull finds the set flat.
    fn polytope(pts: &[V3]) -> Result<Option<Hull>, PaletteError> {
        let pf: Vec<Vec3A> = pts
            .iter()
            .map(|p| Vec3A::new(p[0] as f32, p[1] as f32, p[2] as f32))
            .collect();
        // quickhull reports failures as errors; its debug-build self-checks may panic on
        // pathological input, which must not bring down the caller.
        let mesh = std::panic::catch_unwind(|| ConvexTriangleMesh::try_from_points(&pf, None))
            .map_err(|_| PaletteError::Hull("quickhull panicked".into()))?
            .map_err(|e| PaletteError::Hull(e.to_string()))?;
        let (verts, tris) = mesh.into_parts();
        if verts.len() < 4 {
            return Ok(None);
        }
        let vertices: Vec<V3> = verts
            .iter()
            .map(|v| [f64::from(v.x), f64::from(v.y), f64::from(v.z)])
            .collect();
        let mut faces: Vec<[usize; 3]> = tris
            .iter()
            .map(|t| t.map(|i| i as usize))
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect();
        let centroid = scale(
            vertices
                .iter()
                .fold([0.0; 3], |a, &v| crate::geom::add(a, v)),
            1.0 / vertices.len() as f64,
        );
        for f in &mut faces {
            let (a, b, c) = (vertices[f[0]], vertices[f[1]], vertices[f[2]]);
            if dot(tri_normal(a, b, c), sub(a, centroid)) < 0.0 {
                f.swap(1, 2);
            }
        }
        let h = Hull::with_faces(vertices, faces);
        if h.volume() <= 1e-15 {
            return Ok(None);
        }
        Ok(Some(h))
    }

    fn with_faces(vertices: Vec<V3>, faces: Vec<[usize; 3]>) -> Hull {
        let planes = faces
            .iter()
            .map(|f| {
                let a = vertices[f[0]];
                let n = tri_normal(a, vertices[f[1]], vertices[f[2]]);
                let l = norm(n);
                (l > EPS_AREA).then(|| {
                    let n = scale(n, 1.0 / l);
                    (n, dot(n, a))
                })
            })
            .collect::<Vec<_>>();
        let packed = planes
            .iter()
            .flatten()
            .map(|(n, d): &(V3, f64)| [n[0], n[1], n[2], *d])
            .collect();
        Hull {
            vertices,
            faces,
            planes,
            packed,
            dim: 3,
            normal: [0.0; 3],
        }
    }

    /// The vertices (the palette colours, for a simplified hull).
    #[must_use]
    pub fn vertices(&self) -> &[[f64; 3]] {
        &self.vertices
    }

    /// The triangles (indices into [`Hull::vertices`], outward winding); empty below 3-D.
    #[must_use]
    pub fn faces(&self) -> &[[usize; 3]] {
        &self.faces
    }

    /// Affine dimension of the hull: 0 (point), 1 (segment), 2 (polygon) or 3 (polytope).
    #[must_use]
    pub fn dimension(&self) -> usize {
        self.dim
    }

    /// Volume enclosed (0 below 3-D).
    #[must_use]
    pub fn volume(&self) -> f64 {
        if self.dim < 3 {
            return 0.0;
        }
        let o = self.vertices[0];
        self.faces
            .iter()
            .map(|f| {
                let (a, b, c) = (
                    sub(self.vertices[f[0]], o),
                    sub(self.vertices[f[1]], o),
                    sub(self.vertices[f[2]], o),
                );
                dot(a, cross(b, c))
            })
            .sum::<f64>()
            / 6.0
    }

    /// Unit outward normal and offset `d` (`n · x = d`) of each face plane; `None` for a
    /// sliver face whose plane is not defined.
    #[must_use]
    pub fn planes(&self) -> &[Option<([f64; 3], f64)>] {
        &self.planes
    }

    /// Largest signed distance of `p` to the face planes: ≤ 0 inside the polytope, > 0
    /// outside (a lower bound of the distance to the hull). Only meaningful in 3-D
    /// (`-inf` below).
    #[must_use]
    pub fn max_plane_distance(&self, p: [f64; 3]) -> f64 {
        self.planes
            .iter()
            .flatten()
            .map(|(n, d)| dot(*n, p) - d)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The face planes (packed `[n_x, n_y, n_z, d]`) that the axis-aligned box `[lo, hi]`
    /// does not lie inside by at least `margin` (each plane tested at the box's corner
    /// farthest along its normal); `None` below 3-D. With a margin far above rounding, a
    /// point of the box passes every other plane of [`Hull::outside_distance`]'s inside test,
    /// so it is inside (distance exactly 0) iff it passes the planes returned.
    pub(crate) fn planes_cut_by_box(&self, lo: V3, hi: V3, margin: f64) -> Option<Vec<[f64; 4]>> {
        (self.dim == 3).then(|| {
            self.packed
                .iter()
                .filter(|q| {
                    let far: f64 = (0..3).map(|k| (q[k] * lo[k]).max(q[k] * hi[k])).sum();
                    far - q[3] > -margin
                })
                .copied()
                .collect()
        })
    }

    /// Euclidean distance from `p` to the hull (0 inside).
    #[must_use]
    pub fn outside_distance(&self, p: [f64; 3]) -> f64 {
        let v = &self.vertices;
        match self.dim {
            0 => crate::geom::dist(p, v[0]),
            1 => point_segment_distance(p, v[0], v[1]),
            2 => {
                let n = self.normal;
                let m = v.len();
                let inside = (0..m).all(|i| {
                    let (a, b) = (v[i], v[(i + 1) % m]);
                    dot(cross(sub(b, a), sub(p, a)), n) >= 0.0
                });
                if inside {
                    dot(n, sub(p, v[0])).abs()
                } else {
                    (0..m)
                        .map(|i| point_segment_distance(p, v[i], v[(i + 1) % m]))
                        .fold(f64::INFINITY, f64::min)
                }
            }
            _ => {
                // Every plane is tested (no early exit: the packed loop is branch free).
                let outside = self
                    .packed
                    .iter()
                    .fold(false, |o, q| o | (dot([q[0], q[1], q[2]], p) - q[3] > 0.0));
                if !outside {
                    return 0.0;
                }
                // The nearest boundary point lies on a face whose plane has `p` on its outer
                // side, so those go first; a face is never nearer than its plane, so the others
                // are measured only when their plane is nearer than the best so far (with a
                // margin far above rounding: the minimum is the one over all faces).
                let tri = |f: &[usize; 3]| point_triangle_distance(p, v[f[0]], v[f[1]], v[f[2]]);
                let mut best = f64::INFINITY;
                for (f, pl) in self.faces.iter().zip(&self.planes) {
                    if (*pl).is_some_and(|(n, d)| dot(n, p) - d > 0.0) {
                        best = best.min(tri(f));
                    }
                }
                for (f, pl) in self.faces.iter().zip(&self.planes) {
                    let skip = (*pl).is_some_and(|(n, d)| {
                        let s = dot(n, p) - d;
                        s > 0.0 || -s * (1.0 - 1e-9) >= best
                    });
                    if !skip {
                        best = best.min(tri(f));
                    }
                }
                best
            }
        }
    }

    /// Whether every vertex lies in the RGB cube `[0, 1]³`.
    #[must_use]
    pub fn in_unit_cube(&self) -> bool {
        self.vertices
            .iter()
            .flatten()
            .all(|c| (0.0..=1.0).contains(c))
    }

    /// The hull of the vertices clamped to the RGB cube `[0, 1]³`.
    ///
    /// # Errors
    /// As [`Hull::from_points`].
    pub fn clipped(&self) -> Result<Hull, PaletteError> {
        if self.in_unit_cube() {
            return Ok(self.clone());
        }
        let pts: Vec<V3> = self
            .vertices
            .iter()
            .map(|p| p.map(|c| c.clamp(0.0, 1.0)))
            .collect();
        Hull::from_points(&pts)
    }

    /// Stable identifiers for vertex positions (their `f32` bit patterns).
    pub(crate) fn vertex_keys(&self) -> Vec<[u32; 3]> {
        self.vertices.iter().map(|&p| bits(p)).collect()
    }

    /// Polygon plane normal (unit) for a 2-D hull.
    pub(crate) fn polygon_normal(&self) -> V3 {
        self.normal
    }
}

/// Interns vertex positions as small integer ids.
#[derive(Default)]
pub(crate) struct Ids {
    map: HashMap<[u32; 3], u32>,
}

impl Ids {
    pub(crate) fn id(&mut self, key: [u32; 3]) -> u32 {
        let next = u32::try_from(self.map.len()).expect("fewer than 2^32 vertices");
        *self.map.entry(key).or_insert(next)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> Vec<V3> {
        let mut v = Vec::new();
        for i in 0..8 {
            v.push([
                f64::from(i & 1),
                f64::from((i >> 1) & 1),
                f64::from((i >> 2) & 1),
            ]);
        }
        v.push([0.5, 0.5, 0.5]);
        v.push([0.25, 0.5, 0.75]);
        v
    }

    #[test]
    fn outside_distance_is_the_nearest_face_of_all() {
        // The pruned search (faces seen from the point first, others only when their plane is
        // nearer) gives the minimum over every face, on a random hull and points around it.
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let pts: Vec<V3> = (0..60)
            .map(|_| [0.2 + 0.6 * rnd(), 0.2 + 0.6 * rnd(), 0.2 + 0.6 * rnd()])
            .collect();
        let h = Hull::from_points(&pts).unwrap();
        assert_eq!(h.dimension(), 3);
        let v = h.vertices();
        for _ in 0..2000 {
            let p = [1.4 * rnd() - 0.2, 1.4 * rnd() - 0.2, 1.4 * rnd() - 0.2];
            let d = h.outside_distance(p);
            if h.max_plane_distance(p) <= 0.0 {
                assert_eq!(d, 0.0);
                continue;
            }
            let all = h
                .faces()
                .iter()
                .map(|f| point_triangle_distance(p, v[f[0]], v[f[1]], v[f[2]]))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(d.to_bits(), all.to_bits(), "{p:?}");
        }
    }

    #[test]
    fn cube_hull_has_volume_one_and_contains_its_points() {
        let h = Hull::from_points(&cube()).unwrap();
        assert_eq!(h.dimension(), 3);
        assert_eq!(h.vertices().len(), 8);
        assert!((h.volume() - 1.0).abs() < 1e-9);
        for p in cube() {
            assert!(h.max_plane_distance(p) < 1e-9);
            assert_eq!(h.outside_distance(p), 0.0);
        }
        assert!((h.outside_distance([2.0, 0.5, 0.5]) - 1.0).abs() < 1e-9);
        assert!((h.outside_distance([2.0, 2.0, 0.5]) - 2f64.sqrt()).abs() < 1e-9);
        assert!((h.max_plane_distance([2.0, 2.0, 0.5]) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn flat_sets_give_lower_dimensional_hulls() {
        let p = Hull::from_points(&[[0.3, 0.3, 0.3]; 5]).unwrap();
        assert_eq!((p.dimension(), p.vertices().len()), (0, 1));
        let s = Hull::from_points(&[[0.0; 3], [0.5; 3], [0.2; 3], [1.0; 3]]).unwrap();
        assert_eq!((s.dimension(), s.vertices().len()), (1, 2));
        assert!((s.outside_distance([1.0, 1.0, 0.0]) - (2.0f64 / 3.0).sqrt()).abs() < 1e-6);
        // A square in the plane b = 0.5 with points inside.
        let sq = [
            [0.0, 0.0, 0.5],
            [1.0, 0.0, 0.5],
            [1.0, 1.0, 0.5],
            [0.0, 1.0, 0.5],
            [0.5, 0.5, 0.5],
            [0.5, 0.0, 0.5],
        ];
        let h = Hull::from_points(&sq).unwrap();
        assert_eq!((h.dimension(), h.vertices().len()), (2, 4));
        assert!((h.outside_distance([0.5, 0.5, 0.7]) - 0.2).abs() < 1e-6);
        assert!((h.outside_distance([1.5, 0.5, 0.5]) - 0.5).abs() < 1e-6);
        assert_eq!(h.volume(), 0.0);
    }

    #[test]
    fn bad_points_are_errors() {
        assert!(matches!(
            Hull::from_points(&[]),
            Err(PaletteError::NoColours)
        ));
        assert!(matches!(
            Hull::from_points(&[[f64::NAN, 0.0, 0.0]]),
            Err(PaletteError::NonFinite)
        ));
    }

    #[test]
    fn clipping_moves_vertices_into_the_cube() {
        let mut pts = cube();
        pts.push([1.5, 0.5, 0.5]);
        let h = Hull::from_points(&pts).unwrap();
        assert!(!h.in_unit_cube());
        let c = h.clipped().unwrap();
        assert!(c.in_unit_cube());
        assert!((c.volume() - 1.0).abs() < 1e-9);
    }
}
