//! glTF 2.0 binary (`.glb`) export, written by hand with `serde_json`.
//!
//! - **Units**: glTF uses metres, so positions are the mesh's millimetres × 0.001. Axes already
//!   agree with glTF (`+y` up, `+z` towards the viewer, right-handed), so there is no rotation.
//! - **Structure**: one scene; one node and one mesh per [`crate::MeshGroup`] (named
//!   `background`, `stroke_<id>`), each with one indexed triangle primitive with `POSITION`
//!   (with the `min`/`max` glTF requires), `NORMAL` (the mesh's creased vertex normals) and
//!   `TEXCOORD_0` (glTF's `v` runs down, like the mesh's: no flip), `u32` indices. Groups
//!   without triangles are left out.
//! - **Material**: one, matte PBR (metallic 0, roughness 1), `baseColorTexture` = the atlas
//!   (the painting's colours, see [`crate::mesh`]) embedded as PNG in the binary buffer,
//!   opaque, double-sided.
//! - **Layout** (glTF 2.0 §4.4): 12-byte header (`glTF`, version 2, total length), a JSON
//!   chunk padded with spaces to 4 bytes, a BIN chunk padded with zeros to 4 bytes. Each
//!   buffer view starts at a multiple of 4 (all attribute and index data are 4-byte types).

use crate::{Mesh, MeshError};
use relievo_nodes_image::io::{EncodeOptions, encode_png};
use serde_json::{Value as Json, json};

const MAGIC: u32 = 0x4654_6C67; // "glTF"
const CHUNK_JSON: u32 = 0x4E4F_534A; // "JSON"
const CHUNK_BIN: u32 = 0x004E_4942; // "BIN\0"
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;

/// The binary chunk being written, with its buffer views.
pub struct Bin {
    data: Vec<u8>,
    views: Vec<Json>,
}

impl Bin {
    /// Appends bytes as a new buffer view (4-byte aligned) and returns its index.
    pub fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        let mut v = json!({
            "buffer": 0,
            "byteOffset": self.data.len(),
            "byteLength": bytes.len(),
        });
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.data.extend_from_slice(bytes);
        self.views.push(v);
        self.views.len() - 1
    }
}

fn f32_bytes(v: impl IntoIterator<Item = f32>) -> Vec<u8> {
    v.into_iter().flat_map(f32::to_le_bytes).collect()
}

/// Encodes `mesh` as a GLB file (see the module docs).
///
/// # Errors
/// [`MeshError::Invalid`] for an invalid mesh; [`MeshError::Encode`] when the atlas PNG cannot
/// be encoded; [`MeshError::TooLarge`] past the format's 4 GiB.
pub fn write_glb(mesh: &Mesh) -> Result<Vec<u8>, MeshError> {
    write_glb_extended(mesh, |_, _| Ok(()))
}

/// [`write_glb`] with a hook: `extend` receives the finished JSON document (nodes, meshes,
/// scene…) and the binary chunk, and may add to both (e.g. animations, parent nodes) before
/// the file is assembled. Buffer views it adds come after the embedded atlas.
///
/// # Errors
/// Those of [`write_glb`], and whatever `extend` returns.
pub fn write_glb_extended(
    mesh: &Mesh,
    extend: impl FnOnce(&mut Json, &mut Bin) -> Result<(), MeshError>,
) -> Result<Vec<u8>, MeshError> {
    mesh.validate()?;
    let mut bin = Bin {
        data: Vec::new(),
        views: Vec::new(),
    };
    let (mut accessors, mut meshes, mut nodes) = (Vec::new(), Vec::new(), Vec::new());
    for g in &mesh.groups {
        let parts = mesh.group_parts(g);
        let (pos, uvs, tris) = (parts.positions, parts.uvs, parts.triangles);
        if pos.is_empty() || tris.is_empty() {
            continue;
        }
        let m: Vec<[f32; 3]> = pos.iter().map(|p| p.map(|x| x * 0.001)).collect();
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for p in &m {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let vp = bin.view(&f32_bytes(m.iter().flatten().copied()), Some(ARRAY_BUFFER));
        let vn = bin.view(
            &f32_bytes(parts.normals.iter().flatten().copied()),
            Some(ARRAY_BUFFER),
        );
        let vt = bin.view(
            &f32_bytes(uvs.iter().flatten().copied()),
            Some(ARRAY_BUFFER),
        );
        let idx: Vec<u8> = tris
            .iter()
            .flatten()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        let vi = bin.view(&idx, Some(ELEMENT_ARRAY_BUFFER));
        let a0 = accessors.len();
        accessors.push(
            json!({"bufferView": vp, "componentType": FLOAT, "count": m.len(),
            "type": "VEC3", "min": lo, "max": hi}),
        );
        accessors.push(
            json!({"bufferView": vn, "componentType": FLOAT, "count": m.len(),
            "type": "VEC3"}),
        );
        accessors.push(
            json!({"bufferView": vt, "componentType": FLOAT, "count": m.len(),
            "type": "VEC2"}),
        );
        accessors.push(json!({"bufferView": vi, "componentType": UNSIGNED_INT,
            "count": 3 * tris.len(), "type": "SCALAR"}));
        meshes.push(json!({"name": g.name, "primitives": [{
            "attributes": {"POSITION": a0, "NORMAL": a0 + 1, "TEXCOORD_0": a0 + 2},
            "indices": a0 + 3, "material": 0, "mode": 4}]}));
        nodes.push(json!({"name": g.name, "mesh": meshes.len() - 1}));
    }
    let png = encode_png(&mesh.atlas, &EncodeOptions::default())
        .map_err(|e| MeshError::Encode(e.to_string()))?;
    let vimg = bin.view(&png, None);
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": "relievo mesh.save_glb"},
        "scene": 0,
        "scenes": [{"name": "relief", "nodes": (0..nodes.len()).collect::<Vec<_>>()}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": [{
            "name": "strokes",
            "pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                "metallicFactor": 0.0, "roughnessFactor": 1.0},
            "doubleSided": true,
        }],
        "textures": [{"sampler": 0, "source": 0}],
        "samplers": [{"magFilter": 9729, "minFilter": 9729, "wrapS": 33071, "wrapT": 33071}],
        "images": [{"bufferView": vimg, "mimeType": "image/png"}],
        "accessors": accessors,
    });
    extend(&mut doc, &mut bin)?;
    while !bin.data.len().is_multiple_of(4) {
        bin.data.push(0);
    }
    doc["bufferViews"] = json!(bin.views);
    doc["buffers"] = json!([{"byteLength": bin.data.len()}]);
    let mut js = serde_json::to_vec(&doc).map_err(|e| MeshError::Encode(e.to_string()))?;
    while !js.len().is_multiple_of(4) {
        js.push(b' ');
    }
    let total = 12 + 8 + js.len() + 8 + bin.data.len();
    let total32 = u32::try_from(total).map_err(|_| MeshError::TooLarge("GLB over 4 GiB".into()))?;
    let mut out = Vec::with_capacity(total);
    for v in [MAGIC, 2, total32, js.len() as u32, CHUNK_JSON] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&js);
    out.extend_from_slice(&(bin.data.len() as u32).to_le_bytes());
    out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
    out.extend_from_slice(&bin.data);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tests::{build, discs};

    fn u32_at(b: &[u8], i: usize) -> u32 {
        u32::from_le_bytes(b[i..i + 4].try_into().unwrap())
    }

    #[test]
    fn glb_structure_is_valid() {
        let (relief, set) = discs(24);
        let mesh = build(&relief, &set, 1);
        let glb = write_glb(&mesh).unwrap();
        assert_eq!(u32_at(&glb, 0), MAGIC);
        assert_eq!(u32_at(&glb, 4), 2);
        assert_eq!(u32_at(&glb, 8) as usize, glb.len());
        let jl = u32_at(&glb, 12) as usize;
        assert_eq!(u32_at(&glb, 16), CHUNK_JSON);
        assert_eq!(jl % 4, 0);
        let js: Json = serde_json::from_slice(&glb[20..20 + jl]).unwrap();
        let bo = 20 + jl;
        let bl = u32_at(&glb, bo) as usize;
        assert_eq!(u32_at(&glb, bo + 4), CHUNK_BIN);
        assert_eq!(bl % 4, 0);
        assert_eq!(bo + 8 + bl, glb.len());
        let bin = &glb[bo + 8..];
        assert_eq!(
            js["buffers"][0]["byteLength"].as_u64().unwrap() as usize,
            bl
        );
        let views = js["bufferViews"].as_array().unwrap();
        for v in views {
            let (o, l) = (
                v["byteOffset"].as_u64().unwrap(),
                v["byteLength"].as_u64().unwrap(),
            );
            assert_eq!(o % 4, 0);
            assert!(o + l <= bl as u64);
        }
        let size = |t: &str| match t {
            "SCALAR" => 1,
            "VEC2" => 2,
            _ => 3,
        };
        let mut tri_total = 0;
        for a in js["accessors"].as_array().unwrap() {
            let v = &views[a["bufferView"].as_u64().unwrap() as usize];
            let n = a["count"].as_u64().unwrap() * size(a["type"].as_str().unwrap()) * 4;
            assert!(n <= v["byteLength"].as_u64().unwrap());
        }
        let meshes = js["meshes"].as_array().unwrap();
        assert_eq!(meshes.len(), mesh.groups.len());
        for (m, g) in meshes.iter().zip(&mesh.groups) {
            assert_eq!(m["name"], g.name.as_str());
            let p = &m["primitives"][0];
            let pos = &js["accessors"][p["attributes"]["POSITION"].as_u64().unwrap() as usize];
            assert_eq!(pos["count"].as_u64().unwrap(), u64::from(g.vertex_count));
            // min/max are the true bounds of the stored positions.
            let v = &views[pos["bufferView"].as_u64().unwrap() as usize];
            let o = v["byteOffset"].as_u64().unwrap() as usize;
            let vals: Vec<f32> = bin[o..o + 12 * g.vertex_count as usize]
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                .collect();
            for k in 0..3 {
                let lo = vals
                    .iter()
                    .skip(k)
                    .step_by(3)
                    .copied()
                    .fold(f32::INFINITY, f32::min);
                let hi = vals
                    .iter()
                    .skip(k)
                    .step_by(3)
                    .copied()
                    .fold(f32::NEG_INFINITY, f32::max);
                assert_eq!(pos["min"][k].as_f64().unwrap() as f32, lo);
                assert_eq!(pos["max"][k].as_f64().unwrap() as f32, hi);
            }
            let ind = &js["accessors"][p["indices"].as_u64().unwrap() as usize];
            tri_total += ind["count"].as_u64().unwrap() / 3;
        }
        assert_eq!(tri_total as usize, mesh.triangles.len());
        // The embedded image is a PNG.
        let iv = &views[js["images"][0]["bufferView"].as_u64().unwrap() as usize];
        let o = iv["byteOffset"].as_u64().unwrap() as usize;
        assert_eq!(&bin[o..o + 8], b"\x89PNG\r\n\x1a\n");
        // Deterministic.
        assert_eq!(write_glb(&mesh).unwrap(), glb);

        // The Khronos validator runs in gltf_validator_tests.rs where it is installed.
    }
}
