//! Wavefront OBJ export: `<stem>.obj`, `<stem>.mtl` and `<stem>.png` side by side.
//!
//! - Units are millimetres (OBJ has none; the comment header says so), `y` up, `z` towards the
//!   viewer, faces counter-clockwise seen from the front.
//! - One `o` object (and `g` group of the same name) per [`crate::MeshGroup`]: `background`,
//!   `stroke_<id>`, all using the one material `relief`.
//! - `vt` coordinates have `v` **up** (OBJ convention), so `v = 1 − v_mesh`.
//! - `vn` normals, one per vertex (smooth across a stroke's surface, split at the creases where
//!   it turns down into its skirt, see [`crate::mesh`]).
//! - Each face corner is `i/i/i`: a vertex, its texture coordinate and its normal share the
//!   index.
//! - The MTL refers to the atlas by its bare file name (a relative path), as `map_Kd`; the
//!   material is opaque (the atlas holds the painting's colours, see [`crate::mesh`]).
//! - Groups without triangles are left out.

use crate::{Mesh, MeshError};
use rayon::prelude::*;
use relievo_nodes_image::io::{EncodeOptions, encode_png};

/// The three files of an OBJ export.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ObjFiles {
    /// `<stem>.obj` text.
    pub obj: String,
    /// `<stem>.mtl` text.
    pub mtl: String,
    /// `<stem>.png`: the atlas, sRGB, 8-bit.
    pub png: Vec<u8>,
}

/// Decimals written: positions in millimetres to 0.1 µm, unit normals to 1e-5, texture
/// coordinates to 1e-7 (a hundredth of a texel even in a 16384-texel atlas).
const POS_DECIMALS: u32 = 4;
const NORMAL_DECIMALS: u32 = 5;
const UV_DECIMALS: u32 = 7;

/// Appends `v` rounded to `decimals` places, without trailing zeros (`-0` as `0`).
fn put_fixed(out: &mut Vec<u8>, v: f32, decimals: u32) {
    let scale = 10u64.pow(decimals);
    let x = if v.is_finite() { f64::from(v) } else { 0.0 };
    let n = (x.abs() * scale as f64).round() as u64;
    if x < 0.0 && n != 0 {
        out.push(b'-');
    }
    let mut buf = itoa::Buffer::new();
    out.extend_from_slice(buf.format(n / scale).as_bytes());
    let mut frac = n % scale;
    if frac != 0 {
        let mut digits = decimals;
        while frac.is_multiple_of(10) {
            frac /= 10;
            digits -= 1;
        }
        out.push(b'.');
        let f = buf.format(frac);
        out.extend(std::iter::repeat_n(b'0', digits as usize - f.len()));
        out.extend_from_slice(f.as_bytes());
    }
}

/// Formats `items` in parallel chunks (deterministic: chunks are joined in order).
fn lines<T: Sync>(items: &[T], line: impl Fn(&mut Vec<u8>, &T) + Sync) -> Vec<u8> {
    let parts: Vec<Vec<u8>> = items
        .par_chunks(8192)
        .map(|c| {
            let mut out = Vec::with_capacity(c.len() * 40);
            for it in c {
                line(&mut out, it);
            }
            out
        })
        .collect();
    parts.concat()
}

/// Writes `mesh` as OBJ + MTL + PNG; `stem` is the file name (no directory, no extension) the
/// OBJ refers to its MTL and the MTL to its PNG by.
///
/// # Errors
/// [`MeshError::Invalid`] for an invalid mesh or a stem with a path separator or newline;
/// [`MeshError::Encode`] when the PNG cannot be encoded.
pub fn write_obj(mesh: &Mesh, stem: &str) -> Result<ObjFiles, MeshError> {
    mesh.validate()?;
    if stem.is_empty() || stem.contains(['/', '\\', '\n', '\r']) {
        return Err(MeshError::Invalid(format!(
            "bad OBJ file stem {stem:?} (a bare file name is needed)"
        )));
    }
    let mut obj: Vec<u8> = format!(
        "# relievo high relief: units millimetres, y up, z out of the painting\nmtllib {stem}.mtl\n"
    )
    .into_bytes();
    obj.extend(lines(&mesh.positions, |o, p| {
        o.extend_from_slice(b"v");
        for &c in p {
            o.push(b' ');
            put_fixed(o, c, POS_DECIMALS);
        }
        o.push(b'\n');
    }));
    obj.extend(lines(&mesh.uvs, |o, t| {
        o.extend_from_slice(b"vt ");
        put_fixed(o, t[0], UV_DECIMALS);
        o.push(b' ');
        put_fixed(o, 1.0 - t[1], UV_DECIMALS);
        o.push(b'\n');
    }));
    obj.extend(lines(&mesh.normals, |o, n| {
        o.extend_from_slice(b"vn");
        for &c in n {
            o.push(b' ');
            put_fixed(o, c, NORMAL_DECIMALS);
        }
        o.push(b'\n');
    }));
    for g in mesh.groups.iter().filter(|g| g.triangle_count > 0) {
        obj.extend_from_slice(format!("o {0}\ng {0}\nusemtl relief\n", g.name).as_bytes());
        let tr = g.triangle_start as usize..(g.triangle_start + g.triangle_count) as usize;
        obj.extend(lines(&mesh.triangles[tr], |o, t| {
            let mut buf = itoa::Buffer::new();
            o.push(b'f');
            for &i in t {
                let s = buf.format(i + 1).as_bytes();
                o.push(b' ');
                o.extend_from_slice(s);
                o.push(b'/');
                o.extend_from_slice(s);
                o.push(b'/');
                o.extend_from_slice(s);
            }
            o.push(b'\n');
        }));
    }
    let obj = String::from_utf8(obj).expect("ASCII");
    let mtl = format!(
        "# relievo high relief material: the painting's colours on every stroke (thesis 6.2)\n\
         newmtl relief\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nd 1\nillum 1\nmap_Kd {stem}.png\n"
    );
    let png = encode_png(&mesh.atlas, &EncodeOptions::default())
        .map_err(|e| MeshError::Encode(e.to_string()))?;
    Ok(ObjFiles { obj, mtl, png })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tests::{build, discs};

    #[test]
    fn reads_back_with_tobj() {
        let (relief, set) = discs(24);
        let mesh = build(&relief, &set, 1);
        let files = write_obj(&mesh, "relief").unwrap();
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("relief.obj"), &files.obj).unwrap();
        std::fs::write(dir.path().join("relief.mtl"), &files.mtl).unwrap();
        std::fs::write(dir.path().join("relief.png"), &files.png).unwrap();
        let opts = tobj::LoadOptions {
            single_index: true,
            triangulate: true,
            ..Default::default()
        };
        let (models, mats) = tobj::load_obj(dir.path().join("relief.obj"), &opts).unwrap();
        let mats = mats.unwrap();
        assert_eq!(mats.len(), 1);
        assert_eq!(mats[0].diffuse_texture.as_deref(), Some("relief.png"));
        assert_eq!(models.len(), mesh.groups.len());
        let (mut nv, mut nf) = (0, 0);
        for (m, g) in models.iter().zip(&mesh.groups) {
            assert_eq!(m.name, g.name);
            assert_eq!(m.mesh.indices.len(), 3 * g.triangle_count as usize);
            assert_eq!(m.mesh.positions.len(), 3 * g.vertex_count as usize);
            nv += m.mesh.positions.len() / 3;
            nf += m.mesh.indices.len() / 3;
            // V flipped back gives the mesh's uvs; the normals come back too.
            let parts = mesh.group_parts(g);
            let first = m.mesh.indices[0] as usize;
            let t = &m.mesh.texcoords[2 * first..2 * first + 2];
            let n = &m.mesh.normals[3 * first..3 * first + 3];
            let local = parts.triangles[0][0] as usize;
            let uv = parts.uvs[local];
            assert!((t[0] - uv[0]).abs() < 1e-6 && (1.0 - t[1] - uv[1]).abs() < 1e-6);
            let nn = parts.normals[local];
            assert!((0..3).all(|k| (n[k] - nn[k]).abs() < 1e-5));
        }
        assert_eq!(nv, mesh.positions.len());
        assert_eq!(nf, mesh.triangles.len());
        assert!(write_obj(&mesh, "a/b").is_err());
    }

    #[test]
    fn fixed_point_numbers() {
        let f = |v: f32, d: u32| {
            let mut o = Vec::new();
            put_fixed(&mut o, v, d);
            String::from_utf8(o).unwrap()
        };
        assert_eq!(f(0.0, 4), "0");
        assert_eq!(f(-0.00001, 4), "0");
        assert_eq!(f(1.5, 4), "1.5");
        assert_eq!(f(-2.25, 4), "-2.25");
        assert_eq!(f(0.0625, 4), "0.0625");
        assert_eq!(f(0.00049, 4), "0.0005");
        assert_eq!(f(123.456_79, 4), "123.4568");
        assert_eq!(f(f32::NAN, 4), "0");
        assert_eq!(f(0.000_012_3, 7), "0.0000123");
    }
}
