//! Binary STL of the whole relief as one watertight solid, for printing or milling.
//!
//! The top is the union height field [`Relief::z_mm`] on the pixel-corner grid (a corner's
//! height is the mean of its up to four adjacent pixels; two triangles per pixel). Four side
//! walls drop from the border corners to `z = −base_mm`, and a flat bottom closes the solid as
//! a fan around its centre (so the wall and bottom share every border vertex: no T-junctions).
//! Every edge is shared by exactly two triangles with opposite directions and every facet
//! normal points out of the solid. Units are millimetres; `x` right, `y` up, `z` out.
//!
//! Binary STL: an 80-byte header, a little-endian `u32` triangle count, then per triangle 12
//! `f32` (normal, three vertices) and a zero `u16` attribute.

use crate::MeshError;
use relievo_types::Relief;

/// An indexed closed triangle mesh (millimetres).
#[derive(Clone, Debug, PartialEq)]
pub struct Solid {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// Builds the closed solid: top height field, side walls and a base plate `base_mm` thick.
///
/// # Errors
/// [`MeshError::Invalid`] for an invalid relief or a base that is not positive and finite;
/// [`MeshError::TooLarge`] past `u32` indices.
pub fn relief_solid(relief: &Relief, base_mm: f32) -> Result<Solid, MeshError> {
    relief
        .validate()
        .map_err(|e| MeshError::Invalid(e.to_string()))?;
    if !(base_mm.is_finite() && base_mm > 0.0) {
        return Err(MeshError::Invalid(format!(
            "base thickness must be positive, got {base_mm}"
        )));
    }
    let (w, h) = (relief.width as usize, relief.height as usize);
    if w == 0 || h == 0 {
        return Err(MeshError::Invalid("empty relief".into()));
    }
    let (cw, ch) = (w + 1, h + 1);
    let n_top = cw * ch;
    let n_border = 2 * (w + h);
    if n_top + n_border + 1 > u32::MAX as usize {
        return Err(MeshError::TooLarge(
            "relief too large for STL indices".into(),
        ));
    }
    let mm = relief.mm_per_px;
    let mut positions = Vec::with_capacity(n_top + n_border + 1);
    for cy in 0..ch {
        for cx in 0..cw {
            let (mut s, mut n) = (0.0f32, 0u32);
            for (px, py) in [
                (cx.wrapping_sub(1), cy.wrapping_sub(1)),
                (cx, cy.wrapping_sub(1)),
                (cx.wrapping_sub(1), cy),
                (cx, cy),
            ] {
                if px < w && py < h {
                    s += relief.z_mm[py * w + px];
                    n += 1;
                }
            }
            positions.push([cx as f32 * mm, (h - cy) as f32 * mm, s / n as f32]);
        }
    }
    let top = |cx: usize, cy: usize| (cy * cw + cx) as u32;
    let mut triangles = Vec::with_capacity(2 * w * h + 3 * n_border);
    for y in 0..h {
        for x in 0..w {
            let (tl, tr, bl, br) = (top(x, y), top(x + 1, y), top(x, y + 1), top(x + 1, y + 1));
            triangles.push([bl, br, tr]);
            triangles.push([bl, tr, tl]);
        }
    }
    // The border loop, counter-clockwise seen from +z (as the top surface runs its boundary):
    // bottom row left → right, right column bottom → top, top row right → left, left column
    // top → bottom.
    let mut ring: Vec<(usize, usize)> = Vec::with_capacity(n_border);
    ring.extend((0..w).map(|x| (x, h)));
    ring.extend((1..=h).rev().map(|y| (w, y)));
    ring.extend((1..=w).rev().map(|x| (x, 0)));
    ring.extend((0..h).map(|y| (0, y)));
    let bottom0 = positions.len() as u32;
    for &(cx, cy) in &ring {
        positions.push([cx as f32 * mm, (h - cy) as f32 * mm, -base_mm]);
    }
    let centre = positions.len() as u32;
    positions.push([w as f32 * mm / 2.0, h as f32 * mm / 2.0, -base_mm]);
    let n = ring.len();
    for k in 0..n {
        let (a, b) = (
            top(ring[k].0, ring[k].1),
            top(ring[(k + 1) % n].0, ring[(k + 1) % n].1),
        );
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
    let mut out = Vec::with_capacity(84 + 50 * solid.triangles.len());
    let mut header = [b' '; 80];
    let text = b"relievo high relief, binary STL, millimetres";
    header[..text.len()].copy_from_slice(text);
    out.extend_from_slice(&header);
    out.extend_from_slice(&n.to_le_bytes());
    for t in &solid.triangles {
        let [a, b, c] = t.map(|i| solid.positions[i as usize]);
        let nrm = normal(a, b, c);
        for v in [nrm, a, b, c] {
            for x in v {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    Ok(out)
}

/// [`relief_solid`] then [`encode_stl`].
///
/// # Errors
/// As those.
pub fn write_stl(relief: &Relief, base_mm: f32) -> Result<Vec<u8>, MeshError> {
    encode_stl(&relief_solid(relief, base_mm)?)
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
    use crate::mesh::tests::discs;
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
        let (relief, _) = discs(20);
        let s = relief_solid(&relief, 2.0).unwrap();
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
        // Volume = plate + the heights (corner-averaged heights integrate like the pixels up
        // to the border rows), and positive means outward normals.
        let v = signed_volume(&s);
        let plate = 20.0 * 20.0 * 0.25 * 2.0;
        let heights: f64 = relief.z_mm.iter().map(|&z| f64::from(z) * 0.25).sum();
        assert!(
            v > plate && (v - plate - heights).abs() < 0.05 * heights,
            "{v}"
        );
        let bytes = encode_stl(&s).unwrap();
        assert_eq!(bytes.len(), 84 + 50 * s.triangles.len());
        assert_eq!(
            u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize,
            s.triangles.len()
        );
        assert!(write_stl(&relief, 0.0).is_err());
        assert!(write_stl(&relief, f32::NAN).is_err());
    }
}
