//! Seen from the front, the textured relief is the painting: relievo's own renderer draws the
//! mesh — as built, and as read back from the exported OBJ (tobj) and GLB (parsed here) — with
//! an orthographic unlit view of the painting's rectangle, and the result is compared with the
//! painting (PSNR on sRGB values).
//!
//! The strokes are the fixture of `common` (irregular, overlapping soft strokes on van Gogh's
//! *Sunflowers* that leave a quarter of it as background). Once at the painting's size, and
//! once extracted at half size and textured from the full-size painting.

mod common;

use common::{painting, relief_of};
use relievo_nodes_image::io::{DecodeOptions, decode, load};
use relievo_nodes_image::resize::{Filter, resize};
use relievo_nodes_mesh::render::{psnr_srgb, render_front};
use relievo_nodes_mesh::{BuildOptions, Mesh, MeshGroup, build_mesh, glb, obj};
use relievo_types::Image;

/// The mesh back from the OBJ files, through tobj (positions, normals, uvs with `v` flipped
/// back, one group per object) and the atlas PNG.
fn obj_back(mesh: &Mesh) -> Mesh {
    let files = obj::write_obj(mesh, "relief").unwrap();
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
    let tex = mats.unwrap()[0].diffuse_texture.clone().unwrap();
    let atlas = load(&dir.path().join(tex), &DecodeOptions::default()).unwrap();
    let mut m = Mesh {
        positions: vec![],
        normals: vec![],
        uvs: vec![],
        triangles: vec![],
        groups: vec![],
        atlas,
    };
    for model in &models {
        let v0 = m.positions.len() as u32;
        let t0 = m.triangles.len() as u32;
        let me = &model.mesh;
        for k in 0..me.positions.len() / 3 {
            m.positions.push([
                me.positions[3 * k],
                me.positions[3 * k + 1],
                me.positions[3 * k + 2],
            ]);
            m.normals.push([
                me.normals[3 * k],
                me.normals[3 * k + 1],
                me.normals[3 * k + 2],
            ]);
            m.uvs
                .push([me.texcoords[2 * k], 1.0 - me.texcoords[2 * k + 1]]);
        }
        for t in me.indices.chunks_exact(3) {
            m.triangles.push([t[0] + v0, t[1] + v0, t[2] + v0]);
        }
        m.groups.push(MeshGroup {
            name: model.name.clone(),
            stroke_id: 0,
            vertex_start: v0,
            vertex_count: m.positions.len() as u32 - v0,
            triangle_start: t0,
            triangle_count: m.triangles.len() as u32 - t0,
        });
    }
    m.validate().unwrap();
    m
}

/// The mesh back from the GLB: JSON chunk, accessors into the BIN chunk, the embedded PNG.
fn glb_back(mesh: &Mesh) -> Mesh {
    let b = glb::write_glb(mesh).unwrap();
    let u32_at = |i: usize| u32::from_le_bytes(b[i..i + 4].try_into().unwrap()) as usize;
    let jl = u32_at(12);
    let js: serde_json::Value = serde_json::from_slice(&b[20..20 + jl]).unwrap();
    let bin = &b[20 + jl + 8..];
    let view = |i: usize| {
        let v = &js["bufferViews"][i];
        let o = v["byteOffset"].as_u64().unwrap() as usize;
        &bin[o..o + v["byteLength"].as_u64().unwrap() as usize]
    };
    let floats = |acc: usize| -> Vec<f32> {
        let a = &js["accessors"][acc];
        let n = a["count"].as_u64().unwrap() as usize
            * match a["type"].as_str().unwrap() {
                "VEC2" => 2,
                "VEC3" => 3,
                _ => 1,
            };
        view(a["bufferView"].as_u64().unwrap() as usize)[..4 * n]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    let img = view(js["images"][0]["bufferView"].as_u64().unwrap() as usize);
    let atlas = decode(img, &DecodeOptions::default()).unwrap();
    let mut m = Mesh {
        positions: vec![],
        normals: vec![],
        uvs: vec![],
        triangles: vec![],
        groups: vec![],
        atlas,
    };
    for node in js["nodes"].as_array().unwrap() {
        let me = &js["meshes"][node["mesh"].as_u64().unwrap() as usize];
        let p = &me["primitives"][0];
        let attr = |k: &str| p["attributes"][k].as_u64().unwrap() as usize;
        let (pos, nrm, uv) = (
            floats(attr("POSITION")),
            floats(attr("NORMAL")),
            floats(attr("TEXCOORD_0")),
        );
        let ia = &js["accessors"][p["indices"].as_u64().unwrap() as usize];
        let ni = ia["count"].as_u64().unwrap() as usize;
        let idx: Vec<u32> = view(ia["bufferView"].as_u64().unwrap() as usize)[..4 * ni]
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let v0 = m.positions.len() as u32;
        let t0 = m.triangles.len() as u32;
        for k in 0..pos.len() / 3 {
            // Metres back to millimetres.
            m.positions
                .push([pos[3 * k] * 1e3, pos[3 * k + 1] * 1e3, pos[3 * k + 2] * 1e3]);
            m.normals.push([nrm[3 * k], nrm[3 * k + 1], nrm[3 * k + 2]]);
            m.uvs.push([uv[2 * k], uv[2 * k + 1]]);
        }
        for t in idx.chunks_exact(3) {
            m.triangles.push([t[0] + v0, t[1] + v0, t[2] + v0]);
        }
        m.groups.push(MeshGroup {
            name: node["name"].as_str().unwrap().into(),
            stroke_id: 0,
            vertex_start: v0,
            vertex_count: m.positions.len() as u32 - v0,
            triangle_start: t0,
            triangle_count: m.triangles.len() as u32 - t0,
        });
    }
    m.validate().unwrap();
    m
}

fn check(mesh: &Mesh, truth: &Image, bound: f64, what: &str) {
    let (w, h) = (truth.width() as u32, truth.height() as u32);
    for (name, m) in [
        ("mesh", mesh.clone()),
        ("obj", obj_back(mesh)),
        ("glb", glb_back(mesh)),
    ] {
        let front = render_front(&m, w, h).unwrap();
        let p = psnr_srgb(&front, truth);
        eprintln!("{what}, {name}: front view PSNR {p:.1} dB against the painting");
        assert!(p >= bound, "{what}, {name}: {p:.2} dB < {bound} dB");
        // Nothing red (the renderer's background) shows: the relief covers the painting.
        let red = front
            .as_slice()
            .chunks(3)
            .filter(|c| c == &[1.0, 0.0, 0.0])
            .count();
        assert_eq!(red, 0, "{what}, {name}: background shows at {red} pixels");
    }
}

#[test]
fn front_view_is_the_painting() {
    let full = painting(256);
    let (relief, set) = relief_of(&full, 12);
    assert!(set.strokes.len() > 150);
    for step in [1, 2] {
        let opts = BuildOptions {
            step,
            ..Default::default()
        };
        let mesh = build_mesh(&relief, &set, None, &opts).unwrap();
        // Pixel centres are texel centres of the painting: exact up to 8-bit sRGB codes.
        check(
            &mesh,
            &full,
            50.0,
            &format!("at the painting's size, step {step}"),
        );
    }
}

#[test]
fn front_view_is_the_full_resolution_painting_from_half_size_strokes() {
    let full = painting(256);
    let (w, h) = (full.width(), full.height());
    let small = resize(&full, w / 2, h / 2, Filter::Triangle).unwrap();
    let (relief, set) = relief_of(&small, 6);
    let mesh = build_mesh(&relief, &set, Some(&full), &BuildOptions::default()).unwrap();
    // One texel per full-resolution pixel: the atlas holds every painting pixel.
    let texels = mesh.atlas.width() * mesh.atlas.height();
    assert!(texels >= w * h, "{texels} texels for {w}x{h}");
    check(&mesh, &full, 50.0, "half-size strokes, full-size texture");
    // Rendered at the strokes' own size, it is close to the half-size painting too.
    let front = render_front(&mesh, (w / 2) as u32, (h / 2) as u32).unwrap();
    let p = psnr_srgb(&front, &small);
    eprintln!("half-size strokes, rendered at half size: PSNR {p:.1} dB");
    assert!(p >= 30.0, "{p}");
}
