//! Progressive hull simplification by edge collapse (Sander et al. 2000, "Silhouette
//! clipping", as used by Tan, Lien & Gingold 2016 §3.1).

use crate::geom::{V3, add, cross, dot, norm, scale, sub, tri_normal};
use crate::hull::{Hull, Ids, round_f32};
use microlp::{ComparisonOp, OptimizationDirection, Problem};
use rayon::prelude::*;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::ops::ControlFlow;

/// What the per-edge linear program minimises over the new vertex `p`.
///
/// Both keep `p` on or outside the planes of every face around the collapsed edge (so the
/// simplified hull still contains the old one); the candidate edges are then *ranked* by the
/// volume the collapse adds either way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum Objective {
    /// Σ of the distances from `p` to the face planes (unit normals), as in Tan et al.'s
    /// published code ("without this line, test_fourcolors results are not good").
    #[default]
    Distance,
    /// Σ of the volumes of the tetrahedra (face, `p`) (area-weighted normals): the added
    /// volume itself, as in Sander et al.
    Volume,
}

/// A collapse candidate: the new vertex and the volume the collapse adds.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    p: V3,
    added_volume: f64,
}

/// An edge whose LP must be solved: its vertex-id key, its star's face keys, and the star
/// (face indices into the current hull).
type Job = ((u32, u32), Vec<[u32; 3]>, Vec<usize>);

struct CacheEntry {
    star: Vec<[u32; 3]>,
    candidate: Option<Candidate>,
}

/// Smallest number of vertices a hull of dimension `dim` can be simplified to.
#[must_use]
pub fn min_vertices(dim: usize) -> usize {
    dim + 1
}

/// Simplifies `hull` by repeated edge collapse until it has at most `target` vertices, no
/// collapse is possible any more, or `on_step` breaks.
///
/// # Method
/// For every edge `(u, v)` of the current triangulated hull, a linear program finds the new
/// vertex `p` that minimises the [`Objective`] subject to `p` lying on or outside the plane of
/// every face adjacent to `u` or `v`. That constraint keeps every old vertex inside the new
/// hull (an old vertex's normal cone is spanned by the normals of its faces), so the hull only
/// grows and keeps containing every colour. Edges whose LP is infeasible (for example every
/// edge of a tetrahedron) are skipped. The edge whose collapse adds the least volume (the sum
/// of the tetrahedra (face, `p`)) is collapsed: `u` and `v` are replaced by `p` and the hull
/// of the resulting vertices is recomputed with quickhull (vertices that fall inside are
/// dropped, so a collapse can remove more than one vertex). LP results are cached per edge
/// and reused while the faces around the edge are unchanged, so after the first step only
/// the edges near the new vertex are solved again.
///
/// Among the candidates the cheapest one that leaves at least `target` vertices is taken.
/// When no edge passes the LP (a cube; some 5-vertex hulls), two fallbacks follow so that
/// `target` is still reached: the exact containment LP of `exact_fallback` (still no colour
/// leaves the hull), for a target of 4 the smallest tetrahedron of four face planes
/// (`tetrahedron_fallback`, also containing), and only if these fail, the slack LP of `relaxed_fallback`, which
/// lets the fewest colours out (they show in the reported outside RMS).
///
/// Polygons (flat colour sets) are simplified the same way in 2-D: the edge `(u, v)` is
/// replaced by the intersection of the lines of its neighbouring edges, at the smallest
/// added area. Segments and points are returned unchanged.
///
/// `on_step` sees each new hull after its collapse; returning [`ControlFlow::Break`] stops
/// with that hull. The new vertices are **not** clipped to the RGB cube here.
pub fn simplify(
    hull: &Hull,
    target: usize,
    objective: Objective,
    mut on_step: impl FnMut(&Hull) -> ControlFlow<()>,
) -> Hull {
    match hull.dimension() {
        3 => simplify3(hull, target, objective, &mut on_step),
        2 => simplify2(hull, target, &mut on_step),
        _ => hull.clone(),
    }
}

fn simplify3(
    hull: &Hull,
    target: usize,
    objective: Objective,
    on_step: &mut dyn FnMut(&Hull) -> ControlFlow<()>,
) -> Hull {
    let mut cur = hull.clone();
    let mut ids = Ids::default();
    let mut cache: HashMap<(u32, u32), CacheEntry> = HashMap::new();
    let target = target.max(min_vertices(3));
    while cur.dimension() == 3 && cur.vertices().len() > target {
        let vid: Vec<u32> = cur.vertex_keys().into_iter().map(|k| ids.id(k)).collect();
        let faces = cur.faces();
        let mut vfaces: Vec<Vec<usize>> = vec![Vec::new(); cur.vertices().len()];
        for (fi, f) in faces.iter().enumerate() {
            for &v in f {
                vfaces[v].push(fi);
            }
        }
        // A face's key: its vertex ids, rotated to start at the smallest (keeps the winding).
        let fkey: Vec<[u32; 3]> = faces
            .iter()
            .map(|f| {
                let k = f.map(|v| vid[v]);
                let r = (0..3).min_by_key(|&i| k[i]).unwrap_or(0);
                [k[r], k[(r + 1) % 3], k[(r + 2) % 3]]
            })
            .collect();
        let mut edges: Vec<(usize, usize)> = faces
            .iter()
            .flat_map(|f| [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])])
            .map(|(a, b)| if vid[a] < vid[b] { (a, b) } else { (b, a) })
            .collect();
        edges.sort_unstable_by_key(|&(a, b)| (vid[a], vid[b]));
        edges.dedup();

        let mut next_cache: HashMap<(u32, u32), CacheEntry> = HashMap::with_capacity(edges.len());
        let mut jobs: Vec<Job> = Vec::new();
        for &(u, v) in &edges {
            let mut star: Vec<usize> = vfaces[u].iter().chain(&vfaces[v]).copied().collect();
            star.sort_unstable();
            star.dedup();
            let mut skey: Vec<[u32; 3]> = star.iter().map(|&f| fkey[f]).collect();
            skey.sort_unstable();
            let key = (vid[u], vid[v]);
            match cache.remove(&key) {
                Some(e) if e.star == skey => {
                    next_cache.insert(key, e);
                }
                _ => jobs.push((key, skey, star)),
            }
        }
        let solved: Vec<Option<Candidate>> = jobs
            .par_iter()
            .map(|(_, _, star)| solve_collapse(&cur, star, objective))
            .collect();
        for ((key, star, _), candidate) in jobs.into_iter().zip(solved) {
            next_cache.insert(key, CacheEntry { star, candidate });
        }
        cache = next_cache;

        let mut cands: Vec<(f64, (u32, u32), V3)> = cache
            .iter()
            .filter_map(|(k, e)| e.candidate.map(|c| (c.added_volume, *k, c.p)))
            .collect();
        cands.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        // The cheapest collapse that keeps at least `target` vertices (a collapse can swallow
        // further vertices); failing that, the cheapest one at all.
        let mut next = None;
        let mut short = None;
        for (_, (iu, iv), p) in cands {
            let mut pts: Vec<V3> = cur
                .vertices()
                .iter()
                .zip(&vid)
                .filter(|(_, id)| **id != iu && **id != iv)
                .map(|(x, _)| *x)
                .collect();
            pts.push(p);
            if let Ok(h) = Hull::from_points(&pts)
                && h.dimension() == 3
            {
                if h.vertices().len() >= target {
                    next = Some(h);
                    break;
                }
                short.get_or_insert(h);
            }
        }
        let next = next
            .or_else(|| exact_fallback(&cur, &edges, target, objective))
            .or_else(|| (target <= 4).then(|| tetrahedron_fallback(&cur)).flatten())
            .or(short)
            .or_else(|| relaxed_fallback(&cur, &edges, &vfaces, target, objective))
            .filter(|h| h.vertices().len() < cur.vertices().len());
        let Some(h) = next else { break };
        cur = h;
        if on_step(&cur).is_break() {
            break;
        }
    }
    cur
}

/// The vertices of `hull` without `u` and `v`.
fn others(hull: &Hull, u: usize, v: usize) -> Vec<V3> {
    hull.vertices()
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != u && i != v)
        .map(|(_, x)| *x)
        .collect()
}

/// Picks among `(rank, hull)` candidates (in edge order) the best-ranked one keeping at
/// least `target` vertices, else the best-ranked one.
fn pick(mut cands: Vec<((f64, f64), Hull)>, target: usize) -> Option<Hull> {
    cands.sort_by(|a, b| a.0.0.total_cmp(&b.0.0).then(a.0.1.total_cmp(&b.0.1)));
    let i = cands
        .iter()
        .position(|(_, h)| h.vertices().len() >= target)
        .unwrap_or(0);
    (i < cands.len()).then(|| cands.swap_remove(i).1)
}

/// Objective vector of the LP over the given faces: the sum of their unit normals
/// ([`Objective::Distance`]) or of their area-weighted normals ([`Objective::Volume`]),
/// normalised.
fn objective_vector(normals: &[(V3, V3)], objective: Objective) -> Option<V3> {
    let c = normals.iter().fold([0.0; 3], |acc, (unit, area)| {
        add(
            acc,
            match objective {
                Objective::Distance => *unit,
                Objective::Volume => *area,
            },
        )
    });
    let l = norm(c);
    (l > 0.0).then(|| scale(c, 1.0 / l))
}

/// First fallback, when no edge passes the star-plane LP of [`solve_collapse`]: the exact
/// containment condition.
///
/// With `R` the other vertices, `hull(R ∪ {p})` contains the current hull iff it contains
/// `u` and `v`, and it contains `u` iff `p` lies in the cone `u + cone(u − hull(R))`: on or
/// outside the plane of every face of `hull(R ∪ {u})` incident to `u` (no constraint when
/// `u` is inside `hull(R)`). Both cones are convex, so one LP over the union of their planes
/// (same [`Objective`]) finds `p`; this region contains the star-plane region of Sander et al.
/// Edges are ranked by the added volume.
fn exact_fallback(
    cur: &Hull,
    edges: &[(usize, usize)],
    target: usize,
    objective: Objective,
) -> Option<Hull> {
    let base = cur.volume();
    let cands: Vec<((f64, f64), Hull)> = edges
        .par_iter()
        .filter_map(|&(u, v)| {
            let rest = others(cur, u, v);
            let mut planes = Vec::new();
            let mut normals = Vec::new();
            for w in [u, v] {
                let x = cur.vertices()[w];
                let mut pts = rest.clone();
                pts.push(x);
                let h = Hull::from_points(&pts).ok()?;
                if h.dimension() != 3 {
                    return None;
                }
                let Some(iw) = h.vertices().iter().position(|y| *y == x) else {
                    continue;
                };
                for (f, pl) in h.faces().iter().zip(h.planes()) {
                    if let (true, Some((n, d))) = (f.contains(&iw), pl) {
                        let hv = h.vertices();
                        planes.push((*n, *d));
                        normals.push((*n, tri_normal(hv[f[0]], hv[f[1]], hv[f[2]])));
                    }
                }
            }
            let c = objective_vector(&normals, objective)?;
            let p = lp_min(&planes, c)?;
            if planes.iter().any(|(n, d)| dot(*n, p) - d < -1e-6) || p.iter().any(|x| x.abs() > 1e3)
            {
                return None;
            }
            let mut pts = rest;
            pts.push(round_f32(p));
            let h = Hull::from_points(&pts).ok()?;
            let [xu, xv] = [u, v].map(|w| cur.vertices()[w]);
            (h.dimension() == 3
                && h.max_plane_distance(xu) <= 1e-6
                && h.max_plane_distance(xv) <= 1e-6)
                .then(|| ((h.volume() - base, 0.0), h))
        })
        .collect();
    pick(cands, target)
}

/// Second fallback, for a target of 4 vertices: the smallest tetrahedron bounded by four of
/// the hull's own face planes.
///
/// The intersection of any supporting half-spaces `n_i · x ≤ d_i` of the hull contains it;
/// four of them bound a tetrahedron iff each of the four triple-intersection points lies
/// strictly inside the remaining plane. Every 4-subset of the (distinct) face planes is
/// tried and the tetrahedron of least volume kept, so no colour leaves the hull (skipping
/// tetrahedra two of whose corners clamp to the same colour of the RGB cube).
fn tetrahedron_fallback(cur: &Hull) -> Option<Hull> {
    let mut planes: Vec<(V3, f64)> = cur.planes().iter().flatten().copied().collect();
    planes.sort_by(|a, b| {
        (0..3)
            .map(|k| a.0[k].total_cmp(&b.0[k]))
            .fold(std::cmp::Ordering::Equal, std::cmp::Ordering::then)
            .then(a.1.total_cmp(&b.1))
    });
    planes.dedup_by(|a, b| norm(sub(a.0, b.0)) < 1e-9 && (a.1 - b.1).abs() < 1e-9);
    let k = planes.len();
    let meet = |i: usize, j: usize, l: usize| -> Option<V3> {
        // Cramer's rule for n_i · x = d_i, n_j · x = d_j, n_l · x = d_l.
        let (a, b, c) = (planes[i], planes[j], planes[l]);
        let det = dot(a.0, cross(b.0, c.0));
        if det.abs() < 1e-12 {
            return None;
        }
        let x = add(
            add(scale(cross(b.0, c.0), a.1), scale(cross(c.0, a.0), b.1)),
            scale(cross(a.0, b.0), c.1),
        );
        Some(scale(x, 1.0 / det))
    };
    let mut best: Option<(f64, [V3; 4])> = None;
    for a in 0..k {
        for b in a + 1..k {
            for c in b + 1..k {
                for d in c + 1..k {
                    let idx = [a, b, c, d];
                    let mut verts = [[0.0; 3]; 4];
                    let mut ok = true;
                    for skip in 0..4 {
                        let t: Vec<usize> = (0..4).filter(|&q| q != skip).map(|q| idx[q]).collect();
                        let Some(x) = meet(t[0], t[1], t[2]) else {
                            ok = false;
                            break;
                        };
                        let (n, off) = planes[idx[skip]];
                        if dot(n, x) - off >= -1e-9 || x.iter().any(|c| c.abs() > 1e3) {
                            ok = false;
                            break;
                        }
                        verts[skip] = x;
                    }
                    // A tetrahedron with two corners that clamp to one colour of the RGB cube
                    // would give a 3-colour palette; skip it.
                    let clamped = verts.map(|v| v.map(|c| c.clamp(0.0, 1.0)));
                    let merges = (0..4).any(|i| {
                        (i + 1..4).any(|j| norm(sub(clamped[i], clamped[j])) < 0.5 / 255.0)
                    });
                    if !ok || merges {
                        continue;
                    }
                    let vol = dot(
                        sub(verts[1], verts[0]),
                        cross(sub(verts[2], verts[0]), sub(verts[3], verts[0])),
                    )
                    .abs()
                        / 6.0;
                    if best.is_none_or(|(bv, _)| vol < bv) {
                        best = Some((vol, verts));
                    }
                }
            }
        }
    }
    let (_, verts) = best?;
    // Rounding to f32 could move a vertex inwards; push each out by a hair (1e-6 of the
    // distance from the centroid) so the rounded tetrahedron still contains the hull.
    let c = scale(verts.iter().fold([0.0; 3], |s, v| add(s, *v)), 0.25);
    let pts: Vec<V3> = verts
        .iter()
        .map(|v| round_f32(add(*v, scale(sub(*v, c), 1e-6))))
        .collect();
    Hull::from_points(&pts).ok().filter(|h| h.dimension() == 3)
}

/// Last fallback, when no collapse can keep the hull containing the colours (for example
/// a cube's, or some 5-vertex hulls on the way to 4): the star-plane LP of [`solve_collapse`]
/// with slack, `min c · p + M Σ s_i` subject to `n_i · p + s_i ≥ d_i`, `s_i ≥ 0`, `M = 10³`
/// (bounded for `M > 1` because `c = Σ n_i / ‖Σ n_i‖`). Edges are ranked by how far `u` or `v`
/// ends up outside the new hull, then by added volume. The colours left outside show in
/// [`crate::Palette::rms_outside`].
fn relaxed_fallback(
    cur: &Hull,
    edges: &[(usize, usize)],
    vfaces: &[Vec<usize>],
    target: usize,
    objective: Objective,
) -> Option<Hull> {
    let base = cur.volume();
    let v = cur.vertices();
    let cands: Vec<((f64, f64), Hull)> = edges
        .par_iter()
        .filter_map(|&(a, b)| {
            let mut star: Vec<usize> = vfaces[a].iter().chain(&vfaces[b]).copied().collect();
            star.sort_unstable();
            star.dedup();
            let mut planes = Vec::new();
            let mut normals = Vec::new();
            for &fi in &star {
                let f = cur.faces()[fi];
                if let Some((n, d)) = cur.planes()[fi] {
                    planes.push((n, d));
                    normals.push((n, tri_normal(v[f[0]], v[f[1]], v[f[2]])));
                }
            }
            let c = objective_vector(&normals, objective)?;
            let p = lp_min_slack(&planes, c, 1e3)?;
            if p.iter().any(|x| !x.is_finite() || x.abs() > 1e3) {
                return None;
            }
            let mut pts = others(cur, a, b);
            pts.push(round_f32(p));
            let h = Hull::from_points(&pts).ok()?;
            if h.dimension() != 3 {
                return None;
            }
            let out = h.outside_distance(v[a]).max(h.outside_distance(v[b]));
            Some(((out, h.volume() - base), h))
        })
        .collect();
    pick(cands, target)
}

/// The LP of one edge collapse over the faces `star` (indices into `hull.faces()`).
fn solve_collapse(hull: &Hull, star: &[usize], objective: Objective) -> Option<Candidate> {
    let v = hull.vertices();
    let mut planes: Vec<(V3, f64)> = Vec::with_capacity(star.len());
    let mut tris: Vec<(V3, V3)> = Vec::with_capacity(star.len());
    let mut c = [0.0; 3];
    for &fi in star {
        let f = hull.faces()[fi];
        let a = v[f[0]];
        let nrm = tri_normal(a, v[f[1]], v[f[2]]);
        tris.push((a, nrm));
        let Some((n, d)) = hull.planes()[fi] else {
            continue;
        };
        planes.push((n, d));
        c = add(
            c,
            match objective {
                Objective::Distance => n,
                Objective::Volume => nrm,
            },
        );
    }
    let cl = norm(c);
    if planes.len() < 3 || cl == 0.0 {
        return None;
    }
    let p = lp_min(&planes, scale(c, 1.0 / cl))?;
    // The LP answers within its tolerance; refuse anything that breaks containment more.
    if planes.iter().any(|(n, d)| dot(*n, p) - d < -1e-6) || p.iter().any(|x| x.abs() > 1e3) {
        return None;
    }
    let p = round_f32(p);
    let added_volume = tris
        .iter()
        .map(|(a, nrm)| dot(*nrm, sub(p, *a)))
        .sum::<f64>()
        / 6.0;
    Some(Candidate { p, added_volume })
}

/// `argmin c · p` subject to `n · p ≥ d` for every plane, `p` free (microlp's simplex).
fn lp_min(planes: &[(V3, f64)], c: V3) -> Option<V3> {
    // Tiny coefficients next to O(1) ones only hurt the solver's conditioning.
    let clean = |x: f64| if x.abs() < 1e-9 { 0.0 } else { x };
    let mut pb = Problem::new(OptimizationDirection::Minimize);
    let free = (f64::NEG_INFINITY, f64::INFINITY);
    let x = [
        pb.add_var(clean(c[0]), free),
        pb.add_var(clean(c[1]), free),
        pb.add_var(clean(c[2]), free),
    ];
    for (n, d) in planes {
        let terms: Vec<_> = (0..3)
            .filter(|&i| clean(n[i]) != 0.0)
            .map(|i| (x[i], n[i]))
            .collect();
        pb.add_constraint(terms.as_slice(), ComparisonOp::Ge, *d);
    }
    let sol = pb.solve().ok()?.into_solution().ok()?;
    Some([
        sol.var_value(x[0]),
        sol.var_value(x[1]),
        sol.var_value(x[2]),
    ])
}

/// `argmin c · p + m Σ s_i` subject to `n_i · p + s_i ≥ d_i`, `s_i ≥ 0`, `p` free.
fn lp_min_slack(planes: &[(V3, f64)], c: V3, m: f64) -> Option<V3> {
    let clean = |x: f64| if x.abs() < 1e-9 { 0.0 } else { x };
    let mut pb = Problem::new(OptimizationDirection::Minimize);
    let free = (f64::NEG_INFINITY, f64::INFINITY);
    let x = [
        pb.add_var(clean(c[0]), free),
        pb.add_var(clean(c[1]), free),
        pb.add_var(clean(c[2]), free),
    ];
    for (n, d) in planes {
        let s = pb.add_var(m, (0.0, f64::INFINITY));
        let mut terms: Vec<_> = (0..3)
            .filter(|&i| clean(n[i]) != 0.0)
            .map(|i| (x[i], n[i]))
            .collect();
        terms.push((s, 1.0));
        pb.add_constraint(terms.as_slice(), ComparisonOp::Ge, *d);
    }
    let sol = pb.solve().ok()?.into_solution().ok()?;
    Some([
        sol.var_value(x[0]),
        sol.var_value(x[1]),
        sol.var_value(x[2]),
    ])
}

fn simplify2(
    hull: &Hull,
    target: usize,
    on_step: &mut dyn FnMut(&Hull) -> ControlFlow<()>,
) -> Hull {
    let normal = hull.polygon_normal();
    let mut w: Vec<V3> = hull.vertices().to_vec();
    let mut cur = hull.clone();
    while w.len() > target.max(3) {
        let m = w.len();
        let mut best: Option<(f64, usize, V3)> = None;
        for i in 0..m {
            let (a, u, v, b) = (w[(i + m - 1) % m], w[i], w[(i + 1) % m], w[(i + 2) % m]);
            let (du, dv) = (sub(u, a), sub(v, b));
            // u + t du = v + s dv, least squares (the points are coplanar up to rounding).
            let r = sub(v, u);
            let (a11, a12, a22) = (dot(du, du), -dot(du, dv), dot(dv, dv));
            let (b1, b2) = (dot(du, r), -dot(dv, r));
            let det = a11 * a22 - a12 * a12;
            if det.abs() <= 1e-18 * a11 * a22 {
                continue;
            }
            let t = (b1 * a22 - a12 * b2) / det;
            let s = (a11 * b2 - a12 * b1) / det;
            if t < 0.0 || s < 0.0 {
                continue;
            }
            let p = add(u, scale(du, t));
            let area = norm(cross(sub(p, u), sub(v, u))) / 2.0;
            if best.is_none_or(|(ba, ..)| area < ba) {
                best = Some((area, i, p));
            }
        }
        let Some((_, i, p)) = best else { break };
        let j = (i + 1) % m;
        w[i] = p;
        w.remove(j);
        cur = Hull::polygon_from_cycle(w.clone(), normal);
        if on_step(&cur).is_break() {
            break;
        }
    }
    cur
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lp_finds_the_apex() {
        // p ≥ 0 componentwise, minimise x + y + z → the origin.
        let planes = [
            ([1.0, 0.0, 0.0], 0.0),
            ([0.0, 1.0, 0.0], 0.0),
            ([0.0, 0.0, 1.0], 0.0),
        ];
        let p = lp_min(&planes, [1.0, 1.0, 1.0]).unwrap();
        assert!(p.iter().all(|x| x.abs() < 1e-9), "{p:?}");
    }

    #[test]
    fn tetrahedron_cannot_be_simplified() {
        let t = Hull::from_points(&[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ])
        .unwrap();
        let s = simplify(&t, 1, Objective::Distance, |_| ControlFlow::Continue(()));
        assert_eq!(s, t);
    }

    #[test]
    fn polygon_simplifies_to_a_triangle_containing_it() {
        // A regular hexagon in the plane z = 0.5.
        let pts: Vec<V3> = (0..6)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::PI / 3.0;
                [0.5 + 0.2 * a.cos(), 0.5 + 0.2 * a.sin(), 0.5]
            })
            .collect();
        let h = Hull::from_points(&pts).unwrap();
        assert_eq!(h.dimension(), 2);
        let mut areas = Vec::new();
        let s = simplify(&h, 3, Objective::Distance, |h| {
            areas.push(h.vertices().len());
            ControlFlow::Continue(())
        });
        assert_eq!(s.vertices().len(), 3);
        assert_eq!(areas, [5, 4, 3]);
        for p in &pts {
            // The hull keeps `f32` vertices, so the `f64` points are inside up to rounding.
            assert!(s.outside_distance(*p) < 1e-6);
        }
    }
}
