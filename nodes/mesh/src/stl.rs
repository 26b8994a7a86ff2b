//! Binary STL of the whole relief as one watertight solid, for printing or milling.
//!
//! The solid's top is the textured mesh's own surface ([`crate::surface`]: the strokes and the
//! plate, with their smooth outlines and the skirts down to what lies beneath), so what is
//! printed is what the textured model shows, raised area for raised area. The groups' vertices
//! are welded back where they coincide exactly (the mesh shares every outline vertex bit for
//! bit, and splits vertices only for normals). Side walls drop from the painting's border to
//! `z = −base_mm`, and a flat bottom closes the solid as a fan around its centre (the wall and
//! the bottom share every border vertex: no T-junctions). Every edge is shared by exactly two
//! triangles with opposite directions and every facet normal points out of the solid. Units
//! are millimetres; `x` right, `y` up, `z` out.
//!
//! Binary STL: an 80-byte header, a little-endian `u32` triangle count, then per triangle 12
//! `f32` (normal, three vertices) and a zero `u16` attribute.

use crate::{Mesh, MeshError};
use rayon::prelude::*;

/// An indexed closed triangle mesh (millimetres).
#[derive(Clone, Debug, PartialEq)]
pub struct Solid {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// Closes a relief mesh into a solid: its surface on top, side walls, and a base plate
/// `base_mm` thick.
///
/// # Errors
/// [`MeshError::Invalid`] for an invalid or empty mesh, a base that is not positive and
/// finite, or a mesh whose open boundary is not one loop round the painting's border (not a
/// relief surface); [`MeshError::TooLarge`] past `u32` indices.
pub fn relief_solid(mesh: &Mesh, base_mm: f32) -> Result<Solid, MeshError> {
    mesh.validate()?;
    if !(base_mm.is_finite() && base_mm > 0.0) {
        return Err(MeshError::Invalid(format!(
            "base thickness must be positive, got {base_mm}"
        )));
    }
    if mesh.triangles.is_empty() {
        return Err(MeshError::Invalid("empty mesh".into()));
    }
    // Weld coincident vertices: sort by position bits, one id per distinct position (ids in
    // sorted order, so deterministic).
    let key = |p: &[f32; 3]| p.map(f32::to_bits);
    let mut order: Vec<u32> = (0..mesh.positions.len() as u32).collect();
    order.par_sort_unstable_by_key(|&i| (key(&mesh.positions[i as usize]), i));
    let mut remap = vec![0u32; mesh.positions.len()];
    let mut positions: Vec<[f32; 3]> = Vec::with_capacity(mesh.positions.len());
    for (k, &i) in order.iter().enumerate() {
        let p = mesh.positions[i as usize];
        if k == 0 || key(&p) != key(&mesh.positions[order[k - 1] as usize]) {
            positions.push(p);
        }
        remap[i as usize] = (positions.len() - 1) as u32;
    }
    let mut triangles: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| remap[i as usize]))
        .collect();
    // Directed edges, sorted; the open boundary is the edges whose reverse no triangle has.
    let code = |a: u32, b: u32| (u64::from(a) << 32) | u64::from(b);
    let mut edges: Vec<u64> = triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| code(t[k], t[(k + 1) % 3])))
        .collect();
    edges.par_sort_unstable();
    if let Some(w) = edges.windows(2).find(|w| w[0] == w[1]) {
        let (a, b) = ((w[0] >> 32) as usize, (w[0] & 0xffff_ffff) as usize);
        return Err(MeshError::Invalid(format!(
            "not a relief surface: edge {:?}–{:?} is used twice in one direction",
            positions[a], positions[b]
        )));
    }
    // Boundary edges, sorted by their start (they come out of the sorted list in order).
    let boundary: Vec<(u32, u32)> = edges
        .par_iter()
        .filter(|&&e| {
            let (a, b) = ((e >> 32) as u32, e as u32);
            edges.binary_search(&code(b, a)).is_err()
        })
        .map(|&e| ((e >> 32) as u32, e as u32))
        .collect();
    if let Some(w) = boundary.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(MeshError::Invalid(format!(
            "not a relief surface: the boundary branches at {:?}",
            positions[w[0].0 as usize]
        )));
    }
    let next = |v: u32| {
        boundary
            .binary_search_by_key(&v, |e| e.0)
            .ok()
            .map(|k| boundary[k].1)
    };
    let [x0, y0, x1, y1] = mesh.frame();
    let tol = 1e-4 * (x1 - x0).max(y1 - y0).max(1.0);
    let on_border = |p: [f32; 3]| {
        (p[0] - x0).abs() <= tol
            || (p[0] - x1).abs() <= tol
            || (p[1] - y0).abs() <= tol
            || (p[1] - y1).abs() <= tol
    };
    // Walk the loop from its smallest vertex (deterministic).
    let Some(&(first, _)) = boundary.first() else {
        return Err(MeshError::Invalid(
            "not a relief surface: no open border".into(),
        ));
    };
    let mut ring = vec![first];
    let mut v = first;
    loop {
        let Some(n) = next(v) else {
            return Err(MeshError::Invalid(
                "not a relief surface: the border is not closed".into(),
            ));
        };
        if n == first {
            break;
        }
        ring.push(n);
        v = n;
        if ring.len() > boundary.len() {
            return Err(MeshError::Invalid(
                "not a relief surface: the border does not close".into(),
            ));
        }
    }
    if ring.len() != boundary.len() {
        return Err(MeshError::Invalid(format!(
            "not a relief surface: {} open edges, {} on the border loop (holes?)",
            boundary.len(),
            ring.len()
        )));
    }
    if let Some(&v) = ring.iter().find(|&&v| !on_border(positions[v as usize])) {
        return Err(MeshError::Invalid(format!(
            "not a relief surface: open edge inside the painting at {:?}",
            positions[v as usize]
        )));
    }
    let n = ring.len();
    if positions.len() + n + 1 > u32::MAX as usize {
        return Err(MeshError::TooLarge(
            "relief too large for STL indices".into(),
        ));
    }
    let bottom0 = positions.len() as u32;
    for &v in &ring {
        let p = positions[v as usize];
        positions.push([p[0], p[1], -base_mm]);
    }
    let centre = positions.len() as u32;
    positions.push([(x0 + x1) / 2.0, (y0 + y1) / 2.0, -base_mm]);
    for k in 0..n {
        let (a, b) = (ring[k], ring[(k + 1) % n]);
        let (a2, b2) = (bottom0 + k as u32, bottom0 + ((k + 1) % n) as u32);
        // The top runs a → b, so the wall runs b → a; the wall's bottom edge a2 → b2 is run
        // b2 → a2 by the bottom fan.
        triangles.push([b, a, a2]);
        triangles.push([b, a2, b2]);
        triangles.push([centre, b2, a2]);
    }
    Ok(Solid {
        positions,
        triangles,
    })
}

/// Encodes a solid as binary STL with facet normals from the triangle winding.
///
/// # Errors
/// [`MeshError::TooLarge`] past `u32::MAX` triangles.
pub fn encode_stl(solid: &Solid) -> Result<Vec<u8>, MeshError> {
    let n = u32::try_from(solid.triangles.len())
        .map_err(|_| MeshError::TooLarge("more than 2^32 triangles".into()))?;
    let mut out = vec![0u8; 84 + 50 * solid.triangles.len()];
    out[..80].fill(b' ');
    let text = b"relievo high relief, binary STL, millimetres";
    out[..text.len()].copy_from_slice(text);
    out[80..84].copy_from_slice(&n.to_le_bytes());
    out[84..]
        .par_chunks_mut(50)
        .zip(solid.triangles.par_iter())
        .for_each(|(rec, t)| {
            let [a, b, c] = t.map(|i| solid.positions[i as usize]);
            let nrm = normal(a, b, c);
            for (k, x) in [nrm, a, b, c].into_iter().flatten().enumerate() {
                rec[4 * k..4 * k + 4].copy_from_slice(&x.to_le_bytes());
            }
            // The attribute byte count (last two bytes) stays 0.
        });
    Ok(out)
}

/// [`relief_solid`] then [`encode_stl`].
///
/// # Errors
/// As those.
pub fn write_stl(mesh: &Mesh, base_mm: f32) -> Result<Vec<u8>, MeshError> {
    encode_stl(&relief_solid(mesh, base_mm)?)
}

fn normal(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> [f32; 3] {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if l > 0.0 { n.map(|x| x / l) } else { [0.0; 3] }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tests::{build, discs};
    use std::collections::HashMap;

    fn signed_volume(s: &Solid) -> f64 {
        s.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| s.positions[i as usize].map(f64::from));
                (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0]))
                    / 6.0
            })
            .sum()
    }

    #[test]
    fn watertight_oriented_positive_volume() {
        let (relief, set) = discs(20);
        for step in [1, 2] {
            let mesh = build(&relief, &set, step);
            let s = relief_solid(&mesh, 2.0).unwrap();
            let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
            let mut undirected: HashMap<(u32, u32), u32> = HashMap::new();
            for t in &s.triangles {
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    assert_ne!(a, b);
                    *directed.entry((a, b)).or_default() += 1;
                    *undirected.entry((a.min(b), a.max(b))).or_default() += 1;
                }
            }
            assert!(
                undirected.values().all(|&n| n == 2),
                "every edge on two triangles"
            );
            assert!(
                directed.values().all(|&n| n == 1),
                "each directed edge once"
            );
            // Volume = plate + the heights (the surface interpolates the pixel heights), and
            // positive means outward normals.
            let v = signed_volume(&s);
            let plate = 20.0 * 20.0 * 0.25 * 2.0;
            let heights: f64 = relief.z_mm.iter().map(|&z| f64::from(z) * 0.25).sum();
            assert!(
                v > plate && (v - plate - heights).abs() < 0.1 * heights,
                "{v} vs {}",
                plate + heights
            );
            let bytes = encode_stl(&s).unwrap();
            assert_eq!(bytes.len(), 84 + 50 * s.triangles.len());
            assert_eq!(
                u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize,
                s.triangles.len()
            );
        }
        let mesh = build(&relief, &set, 1);
        assert!(write_stl(&mesh, 0.0).is_err());
        assert!(write_stl(&mesh, f32::NAN).is_err());
        // A mesh with a hole is refused.
        let mut holed = mesh.clone();
        let g = holed.groups.last_mut().unwrap();
        g.triangle_count -= 1;
        holed.triangles.pop();
        let e = relief_solid(&holed, 2.0).unwrap_err().to_string();
        assert!(e.contains("not a relief surface"), "{e}");
    }
}
