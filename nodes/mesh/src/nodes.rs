//! The graph nodes of this crate: thin adapters over [`crate::build_mesh`], the exporters and
//! [`crate::preview::render_preview`].

use crate::glb::write_glb;
use crate::obj::write_obj;
use crate::preview::{PreviewOptions, render_preview};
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

/// Parameters of `mesh.build`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct BuildParams {
    /// Decimation: blocks of `step × step` pixels wholly inside a stroke become one quad
    /// (1 = one cell per pixel).
    #[schemars(range(min = 1, max = 4096))]
    pub step: u32,
}

impl Default for BuildParams {
    fn default() -> Self {
        BuildParams { step: 1 }
    }
}

/// `mesh.build`.
pub struct Build;
impl Node for Build {
    const KIND: &'static str = "mesh.build";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Builds the texture-mapped high-relief mesh (thesis 6.2): one \
        triangle mesh per stroke on the pixel-corner grid of its mask, the background plate at \
        z = 0, and a texture atlas of the strokes' own colour and soft opacity. Millimetres, y up.";
    type Params = BuildParams;
    fn ports(p: &mut Ports) {
        p.input::<Relief>("relief", "heights (mm) and the owning stroke per pixel")
            .input::<StrokeSet>("strokes", "the strokes the relief was made from")
            .output::<Mesh>("mesh", "per-stroke textured meshes");
    }
    fn run(params: &BuildParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let relief = io.input::<Relief>("relief")?;
        let strokes = io.input::<StrokeSet>("strokes")?;
        let mesh = build_mesh(relief, strokes, &BuildOptions { step: params.step })?;
        io.set("mesh", mesh);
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

fn out_path(io: &Io<'_>, path: &str, kind: &str) -> Result<std::path::PathBuf, NodeError> {
    if path.is_empty() {
        return Err(NodeError::msg(format!("{kind} needs `path`")));
    }
    Ok(io.resolve(path))
}

/// `mesh.save_obj`.
pub struct SaveObj;
impl Node for SaveObj {
    const KIND: &'static str = "mesh.save_obj";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Saves a mesh as Wavefront OBJ (millimetres, one object per stroke) \
        with its MTL and PNG atlas beside it (same stem, relative references, V up).";
    type Params = SavePathParams;
    fn ports(p: &mut Ports) {
        p.input::<Mesh>("mesh", "the mesh to save");
    }
    fn run(params: &SavePathParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let path = out_path(io, &params.path, Self::KIND)?;
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .ok_or_else(|| NodeError::msg(format!("bad OBJ path {}", params.path)))?
            .to_owned();
        let files = write_obj(io.input::<Mesh>("mesh")?, &stem)?;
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
    const VERSION: u32 = 1;
    const DOC: &'static str = "Saves a mesh as glTF 2.0 binary (.glb): metres, one node and mesh \
        per stroke, the atlas embedded as PNG, alpha-blended material.";
    type Params = SavePathParams;
    fn ports(p: &mut Ports) {
        p.input::<Mesh>("mesh", "the mesh to save");
    }
    fn run(params: &SavePathParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let path = out_path(io, &params.path, Self::KIND)?;
        let glb = write_glb(io.input::<Mesh>("mesh")?)?;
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

/// `mesh.save_stl`.
pub struct SaveStl;
impl Node for SaveStl {
    const KIND: &'static str = "mesh.save_stl";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Saves the relief's union height field as a watertight binary STL \
        (millimetres): the height field on top, side walls, and a base plate `base_mm` thick.";
    type Params = SaveStlParams;
    fn ports(p: &mut Ports) {
        p.input::<Relief>("relief", "the relief to print");
    }
    fn run(params: &SaveStlParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let path = out_path(io, &params.path, Self::KIND)?;
        let stl = write_stl(io.input::<Relief>("relief")?, params.base_mm)?;
        io.write_file(&path, &stl)
    }
}

/// Parameters of `render.preview`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PreviewParams {
    /// Longer side of each view, pixels (at most 4096: three views of that side take about
    /// 1.2 GB and a dozen seconds).
    #[schemars(range(min = 1, max = 4096))]
    pub size: u32,
    /// Rotation of the two side views about the vertical axis, degrees (0–80).
    #[schemars(range(min = 0, max = 80))]
    pub angle_deg: f32,
    /// Ambient light fraction in [0, 1].
    #[schemars(range(min = 0, max = 1))]
    pub ambient: f32,
    /// Gap between the views, pixels.
    #[schemars(range(max = 1024))]
    pub gap: u32,
}

impl Default for PreviewParams {
    fn default() -> Self {
        let o = PreviewOptions::default();
        PreviewParams {
            size: o.size,
            angle_deg: o.angle_deg,
            ambient: o.ambient,
            gap: o.gap,
        }
    }
}

/// `render.preview`.
pub struct Preview;
impl Node for Preview {
    const KIND: &'static str = "render.preview";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Renders a shaded preview of a relief: a contact sheet of three \
        orthographic views (−angle, front, +angle about the vertical axis), Lambert shading \
        with ambient, coloured by the strokes' RGBA over neutral grey. CPU only.";
    type Params = PreviewParams;
    fn ports(p: &mut Ports) {
        p.input::<Relief>("relief", "the relief to render")
            .input::<StrokeSet>("strokes", "the strokes that colour it")
            .output::<Image>("image", "the three views side by side (linear RGB)");
    }
    fn run(params: &PreviewParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let relief = io.input::<Relief>("relief")?;
        let strokes = io.input::<StrokeSet>("strokes")?;
        let opts = PreviewOptions {
            size: params.size,
            angle_deg: params.angle_deg,
            ambient: params.ambient,
            gap: params.gap,
        };
        let img = render_preview(relief, strokes, &opts)?;
        io.set("image", img);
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
        Build::run(&BuildParams::default(), &mut io).unwrap();
        let mesh = io.into_outputs()["mesh"].clone();
        assert!(mesh.downcast_ref::<Mesh>().is_some());
        let kind = r.get("render.preview").unwrap();
        let mut io = Io::new("p", &inputs, &kind.outputs, &env);
        Preview::run(&PreviewParams::default(), &mut io).unwrap();
        assert!(io.into_outputs()["image"].downcast_ref::<Image>().is_some());

        let mut minputs = BTreeMap::new();
        minputs.insert("mesh", mesh);
        let p = |s: &str| SavePathParams { path: s.into() };
        let mut io = Io::new("o", &minputs, &[], &env);
        SaveObj::run(&p("m/relief.obj"), &mut io).unwrap();
        let mut io = Io::new("g", &minputs, &[], &env);
        SaveGlb::run(&p("relief.glb"), &mut io).unwrap();
        let mut io = Io::new("g", &minputs, &[], &env);
        assert!(SaveGlb::run(&p(""), &mut io).is_err());
        let mut io = Io::new("s", &inputs, &[], &env);
        let stl = SaveStlParams {
            path: "relief.stl".into(),
            ..Default::default()
        };
        SaveStl::run(&stl, &mut io).unwrap();
        let mut io = Io::new("s", &inputs, &[], &env);
        let bad = SaveStlParams {
            base_mm: -1.0,
            ..stl
        };
        assert!(SaveStl::run(&bad, &mut io).is_err());
        let written: Vec<PathBuf> = env.files().into_iter().map(|w| w.0).collect();
        let names = [
            "out/m/relief.obj",
            "out/m/relief.mtl",
            "out/m/relief.png",
            "out/relief.glb",
            "out/relief.stl",
        ];
        assert_eq!(written, names.map(PathBuf::from));
    }
}
