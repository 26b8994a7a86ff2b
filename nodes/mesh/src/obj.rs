//! Wavefront OBJ export: `<stem>.obj`, `<stem>.mtl` and `<stem>.png` side by side.
//!
//! - Units are millimetres (OBJ has none; the comment header says so), `y` up, `z` towards the
//!   viewer, faces counter-clockwise seen from the front.
//! - One `o` object (and `g` group of the same name) per [`crate::MeshGroup`]: `background`,
//!   `stroke_<id>`, all using the one material `relief`.
//! - `vt` coordinates have `v` **up** (OBJ convention), so `v = 1 − v_mesh`.
//! - Each face corner is `i/i`: a vertex and its texture coordinate share the index.
//! - The MTL refers to the atlas by its bare file name (a relative path), as `map_Kd` for colour
//!   and `map_d` for opacity (the atlas's alpha).

use crate::{Mesh, MeshError};
use relievo_nodes_image::io::{EncodeOptions, encode_png};
use std::fmt::Write as _;

/// The three files of an OBJ export.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ObjFiles {
    /// `<stem>.obj` text.
    pub obj: String,
    /// `<stem>.mtl` text.
    pub mtl: String,
    /// `<stem>.png`: the atlas, sRGB, 8-bit RGBA.
    pub png: Vec<u8>,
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
    let mut obj = String::with_capacity(mesh.positions.len() * 60 + mesh.triangles.len() * 30);
    let _ = writeln!(
        obj,
        "# relievo high relief: units millimetres, y up, z out of the painting"
    );
    let _ = writeln!(obj, "mtllib {stem}.mtl");
    for p in &mesh.positions {
        let _ = writeln!(obj, "v {} {} {}", p[0], p[1], p[2]);
    }
    for t in &mesh.uvs {
        let _ = writeln!(obj, "vt {} {}", t[0], 1.0 - t[1]);
    }
    for g in &mesh.groups {
        let _ = writeln!(obj, "o {}\ng {}\nusemtl relief", g.name, g.name);
        let tr = g.triangle_start as usize..(g.triangle_start + g.triangle_count) as usize;
        for t in &mesh.triangles[tr] {
            let [a, b, c] = t.map(|i| i + 1);
            let _ = writeln!(obj, "f {a}/{a} {b}/{b} {c}/{c}");
        }
    }
    let mtl = format!(
        "# relievo high relief material: the strokes' colour and opacity (thesis 6.2)\n\
         newmtl relief\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nd 1\nillum 1\n\
         map_Kd {stem}.png\nmap_d {stem}.png\n"
    );
    let png = encode_png(&mesh.atlas, &EncodeOptions::default())
        .map_err(|e| MeshError::Encode(e.to_string()))?;
    Ok(ObjFiles { obj, mtl, png })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tests::discs;
    use crate::{BuildOptions, build_mesh};

    #[test]
    fn reads_back_with_tobj() {
        let (relief, set) = discs(24);
        let mesh = build_mesh(&relief, &set, &BuildOptions::default()).unwrap();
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
            // V flipped back gives the mesh's uvs.
            let (pos, uvs, _) = mesh.group_parts(g);
            let first = m.mesh.indices[0] as usize;
            let p = &m.mesh.positions[3 * first..3 * first + 3];
            let k = pos
                .iter()
                .position(|q| q[0] == p[0] && q[1] == p[1] && q[2] == p[2])
                .unwrap();
            let t = &m.mesh.texcoords[2 * first..2 * first + 2];
            assert!((t[0] - uvs[k][0]).abs() < 1e-6 && (1.0 - t[1] - uvs[k][1]).abs() < 1e-6);
        }
        assert_eq!(nv, mesh.positions.len());
        assert_eq!(nf, mesh.triangles.len());
        assert!(write_obj(&mesh, "a/b").is_err());
    }
}
