//! The graph nodes of this crate: thin adapters over [`crate::build_mesh`], the exporters and
//! [`crate::preview::render_preview`].

use crate::glb::write_glb;
use crate::obj::write_obj;
use crate::preview::{PreviewOptions, encode_apng, render_preview, render_turntable};
use crate::stl::write_stl;
use crate::{BuildOptions, Mesh, build_mesh};
use relievo_node::{Io, Node, NodeError, Ports, Registry};
use relievo_types::{Image, Relief, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Registers `mesh.build`, `mesh.save_obj`, `mesh.save_glb`, `mesh.save_stl` and
/// `render.preview`.
pub fn register(r: &mut Registry) {
    r.add::<Build>()
        .add::<SaveObj>()
        .add::<SaveGlb>()
        .add::<SaveStl>()
        .add::<Preview>();
}

relievo_node::inputs! {
    /// The inputs of `mesh.build`.
    pub struct BuildIn {
        /// heights (mm) and the owning stroke per pixel
        relief: Relief,
        /// the strokes the relief was made from
        strokes: StrokeSet,
        /// the painting at full resolution to texture from (default: the strokes' own)
        painting: Option<Image>,
    }
}
relievo_node::outputs! {
    /// The outputs of `mesh.build`.
    pub struct BuildOut {
        /// per-stroke textured meshes
        mesh: Mesh,
    }
}

/// `mesh.build`.
pub struct Build;
impl Node for Build {
    const KIND: &'static str = "mesh.build";
    const VERSION: u32 = 2;
    const DOC: &'static str = "Builds the texture-mapped high-relief mesh (thesis 6.2): one \
        continuous surface over the painting, cut into one piece per stroke and the background \
        plate along smooth outlines (the strokes' masks upsampled to the painting and guided by \
        it), each stroke coming down to what lies beneath it; creased vertex normals; a texture \
        atlas with one tile per piece holding the painting where that piece is seen from the \
        front, at the full-resolution painting's size. Millimetres, y up.";
    type Params = BuildOptions;
    fn ports(p: &mut Ports) {
        BuildIn::declare(p);
        BuildOut::declare(p);
    }
    fn run(params: &BuildOptions, io: &mut Io<'_>) -> Result<(), NodeError> {
        let i = BuildIn::read(io)?;
        BuildOut {
            mesh: build_mesh(i.relief, i.strokes, i.painting, params)?,
        }
        .write(io);
        Ok(())
    }
}

/// Parameters of the mesh save nodes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SavePathParams {
    /// Output file, relative to the graph file.
    #[schemars(length(min = 1), extend("x-relievo-output" = "file"))]
    pub path: String,
}

relievo_node::inputs! {
    /// The inputs of `mesh.save_obj` and `mesh.save_glb`.
    pub struct SaveMeshIn {
        /// the mesh to save
        mesh: Mesh,
    }
}

/// `mesh.save_obj`.
pub struct SaveObj;
impl Node for SaveObj {
    const KIND: &'static str = "mesh.save_obj";
    const VERSION: u32 = 2;
    const DOC: &'static str = "Saves a mesh as Wavefront OBJ (millimetres, one object per stroke, \
        vertex normals) with its MTL and PNG atlas beside it (same stem, relative references, \
        V up).";
    type Params = SavePathParams;
    fn ports(p: &mut Ports) {
        SaveMeshIn::declare(p);
    }
    fn run(params: &SavePathParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let path = io.resolve(&params.path);
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .ok_or_else(|| NodeError::msg(format!("bad OBJ path {}", params.path)))?
            .to_owned();
        let files = write_obj(SaveMeshIn::read(io)?.mesh, &stem)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        io.write_file(&path, files.obj.as_bytes())?;
        io.write_file(&dir.join(format!("{stem}.mtl")), files.mtl.as_bytes())?;
        io.write_file(&dir.join(format!("{stem}.png")), &files.png)?;
        Ok(())
    }
}

/// `mesh.save_glb`.
pub struct SaveGlb;
impl Node for SaveGlb {
    const KIND: &'static str = "mesh.save_glb";
    const VERSION: u32 = 2;
    const DOC: &'static str = "Saves a mesh as glTF 2.0 binary (.glb): metres, one node and mesh \
        per stroke with normals, the atlas embedded as PNG, one opaque matte material.";
    type Params = SavePathParams;
    fn ports(p: &mut Ports) {
        SaveMeshIn::declare(p);
    }
    fn run(params: &SavePathParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let path = io.resolve(&params.path);
        let glb = write_glb(SaveMeshIn::read(io)?.mesh)?;
        io.write_file(&path, &glb)
    }
}

/// Parameters of `mesh.save_stl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SaveStlParams {
    /// Output file, relative to the graph file.
    #[schemars(length(min = 1), extend("x-relievo-output" = "file"))]
    pub path: String,
    /// Thickness of the base plate under the background plane, millimetres (> 0).
    #[schemars(extend("exclusiveMinimum" = 0), range(max = 1000))]
    pub base_mm: f32,
}

impl Default for SaveStlParams {
    fn default() -> Self {
        SaveStlParams {
            path: String::new(),
            base_mm: 2.0,
        }
    }
}

relievo_node::inputs! {
    /// The inputs of `mesh.save_stl`.
    pub struct SaveStlIn {
        /// the relief mesh (mesh.build) to print
        mesh: Mesh,
    }
}

/// `mesh.save_stl`.
pub struct SaveStl;
impl Node for SaveStl {
    const KIND: &'static str = "mesh.save_stl";
    const VERSION: u32 = 2;
    const DOC: &'static str = "Saves the relief mesh's surface as a watertight binary STL \
        (millimetres): the same surface as the textured OBJ/GLB on top (what you print is what \
        you see), side walls, and a base plate `base_mm` thick.";
    type Params = SaveStlParams;
    fn ports(p: &mut Ports) {
        SaveStlIn::declare(p);
    }
    fn run(params: &SaveStlParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let path = io.resolve(&params.path);
        let stl = write_stl(SaveStlIn::read(io)?.mesh, params.base_mm)?;
        io.write_file(&path, &stl)
    }
}

relievo_node::inputs! {
    /// The inputs of `render.preview`.
    pub struct PreviewIn {
        /// the textured relief mesh (mesh.build)
        mesh: Mesh,
    }
}
relievo_node::outputs! {
    /// The outputs of `render.preview`.
    pub struct PreviewOut {
        /// the three views side by side (linear RGB)
        image: Image,
    }
}

/// `render.preview`.
pub struct Preview;
impl Node for Preview {
    const KIND: &'static str = "render.preview";
    const VERSION: u32 = 2;
    const DOC: &'static str = "Renders the textured relief as a user sees it in a viewer: a \
        contact sheet of three orthographic views (−angle, front, +angle about the vertical \
        axis, tilted), the mesh's texture (the painting's colours) lit by Lambert shading with \
        ambient; optionally a turntable as an animated PNG. CPU only.";
    type Params = PreviewOptions;
    fn ports(p: &mut Ports) {
        PreviewIn::declare(p);
        PreviewOut::declare(p);
    }
    fn run(params: &PreviewOptions, io: &mut Io<'_>) -> Result<(), NodeError> {
        let mesh = PreviewIn::read(io)?.mesh;
        let img = render_preview(mesh, params)?;
        if !params.turntable.is_empty() {
            let frames = render_turntable(mesh, &params.turntable_options())?;
            let apng = encode_apng(&frames, params.turntable_delay_ms)?;
            let path = io.resolve(&params.turntable);
            io.write_file(&path, &apng)?;
        }
        PreviewOut { image: img }.write(io);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tests::discs;
    use relievo_node::{AnyValue, MemoryEnv};
    use std::collections::BTreeMap;
    use std::path::PathBuf;

    /// Resolves under `out/` and records what is written.
    #[test]
    fn registers_and_runs_all_nodes() {
        let mut r = Registry::new();
        register(&mut r);
        assert_eq!(
            r.names(),
            [
                "mesh.build",
                "mesh.save_glb",
                "mesh.save_obj",
                "mesh.save_stl",
                "render.preview"
            ]
        );
        let (relief, set) = discs(16);
        let env = MemoryEnv::with_base("out");
        let mut inputs = BTreeMap::new();
        inputs.insert("relief", AnyValue::new(relief));
        inputs.insert("strokes", AnyValue::new(set));
        let kind = r.get("mesh.build").unwrap();
        let mut io = Io::new("b", &inputs, &kind.outputs, &env);
        Build::run(&BuildOptions::default(), &mut io).unwrap();
        let mesh = io.into_outputs()["mesh"].clone();
        assert!(mesh.downcast_ref::<Mesh>().is_some());
        let mut minputs = BTreeMap::new();
        minputs.insert("mesh", mesh);
        let kind = r.get("render.preview").unwrap();
        let mut io = Io::new("p", &minputs, &kind.outputs, &env);
        let pp = PreviewOptions {
            size: 64,
            turntable: "turntable.png".into(),
            turntable_frames: 4,
            turntable_size: 32,
            ..Default::default()
        };
        Preview::run(&pp, &mut io).unwrap();
        assert!(io.into_outputs()["image"].downcast_ref::<Image>().is_some());

        let p = |s: &str| SavePathParams { path: s.into() };
        let mut io = Io::new("o", &minputs, &[], &env);
        SaveObj::run(&p("m/relief.obj"), &mut io).unwrap();
        let mut io = Io::new("g", &minputs, &[], &env);
        SaveGlb::run(&p("relief.glb"), &mut io).unwrap();
        // A save without a path is refused when the graph loads (the schema's `length`).
        let e = r
            .get("mesh.save_glb")
            .unwrap()
            .parse_params(None)
            .unwrap_err();
        assert!(e.message.contains("`path` is required"), "{}", e.message);
        let mut io = Io::new("s", &minputs, &[], &env);
        let stl = SaveStlParams {
            path: "relief.stl".into(),
            ..Default::default()
        };
        SaveStl::run(&stl, &mut io).unwrap();
        let mut io = Io::new("s", &minputs, &[], &env);
        let bad = SaveStlParams {
            base_mm: -1.0,
            ..stl
        };
        assert!(SaveStl::run(&bad, &mut io).is_err());
        let written: Vec<PathBuf> = env.files().into_iter().map(|w| w.0).collect();
        let names = [
            "out/turntable.png",
            "out/m/relief.obj",
            "out/m/relief.mtl",
            "out/m/relief.png",
            "out/relief.glb",
            "out/relief.stl",
        ];
        assert_eq!(written, names.map(PathBuf::from));
    }
}
