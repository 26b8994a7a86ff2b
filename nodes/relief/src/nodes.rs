//! The graph nodes of this crate: thin adapters over [`crate::displacement()`] and
//! [`crate::inflation()`].

use crate::{
    ComposeParams, Cues, DisplacementParams, InflateParams, compose, displacement, inflation,
    inflation_with_cues,
};
use relievo_node::{Context, Io, Node, NodeError, Ports, Registry};
use relievo_types::{Image, Relief, StrokeSet};

/// Registers `relief.displacement`, `relief.inflate`, `relief.compose` and
/// `relief.save_heightmap`.
pub fn register(r: &mut Registry) {
    r.add::<Displacement>()
        .add::<Inflate>()
        .add::<Compose>()
        .add::<SaveHeightmap>();
}

/// Parameters of `relief.save_heightmap`.
#[derive(
    Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(default, deny_unknown_fields)]
pub struct SaveHeightmapParams {
    /// Output PNG, relative to the graph file; the sidecar is the same path with `.json`.
    #[schemars(length(min = 1), extend("x-relievo-output" = "file"))]
    pub path: String,
}

relievo_node::inputs! {
    /// The inputs of `relief.save_heightmap`.
    pub struct SaveHeightmapIn {
        /// the relief to save
        relief: Relief,
    }
}

/// `relief.save_heightmap`.
pub struct SaveHeightmap;
impl Node for SaveHeightmap {
    const KIND: &'static str = "relief.save_heightmap";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Saves the relief's heights as a 16-bit grey PNG normalised to the full \
        range (white = high) and a JSON sidecar with mm per pixel and the z range in mm, so that \
        z = z_min_mm + code / 65535 · (z_max_mm − z_min_mm).";
    type Params = SaveHeightmapParams;
    fn ports(p: &mut Ports) {
        SaveHeightmapIn::declare(p);
    }
    fn run(params: &SaveHeightmapParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let relief = SaveHeightmapIn::read(io)?.relief;
        let (img, lo, hi) = crate::heightmap::normalised(relief);
        let opts = relievo_nodes_image::io::EncodeOptions {
            bit_depth: relievo_nodes_image::io::BitDepth::Sixteen,
            transfer: relievo_nodes_image::io::Transfer::Linear,
        };
        let png = relievo_nodes_image::io::encode_png(&img, &opts)?;
        let path = io.resolve(&params.path);
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut json =
            serde_json::to_string_pretty(&crate::heightmap::sidecar(relief, lo, hi, &name))
                .expect("sidecar serialises");
        json.push('\n');
        io.write_file(&path, &png)?;
        io.write_file(&path.with_extension("json"), json.as_bytes())?;
        Ok(())
    }
}

relievo_node::inputs! {
    /// The inputs of `relief.displacement`.
    pub struct DisplacementIn {
        /// the strokes (hard labels and soft opacities)
        strokes: StrokeSet,
    }
}
relievo_node::outputs! {
    /// The outputs of `relief.displacement`.
    pub struct DisplacementOut {
        /// 1 channel, heights in pixels
        displacement: Image,
    }
}

/// `relief.displacement`.
pub struct Displacement;
impl Node for Displacement {
    const KIND: &'static str = "relief.displacement";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Per-stroke displacement map of thesis Eq. 6.3.\n\
        On each stroke's hard mask, |∇h| = √(1/α² − 1 + Δ) with h = 0 on the mask boundary, \
        solved by fast marching (α clamped to [alpha_min, 1]); the stroke maps are merged by \
        the label map. Heights in pixels, 0 on the background.";
    type Params = DisplacementParams;
    fn ports(p: &mut Ports) {
        DisplacementIn::declare(p);
        DisplacementOut::declare(p);
    }
    fn run(params: &DisplacementParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        DisplacementOut {
            displacement: displacement(DisplacementIn::read(io)?.strokes, params)?,
        }
        .write(io);
        Ok(())
    }
}

relievo_node::inputs! {
    /// The inputs of `relief.inflate`.
    pub struct InflateIn {
        /// the strokes (hard labels)
        strokes: StrokeSet,
    }
}
relievo_node::outputs! {
    /// The outputs of `relief.inflate`.
    pub struct InflateOut {
        /// 1 channel, heights in pixels
        inflation: Image,
    }
}

/// `relief.inflate`.
pub struct Inflate;
impl Node for Inflate {
    const KIND: &'static str = "relief.inflate";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Per-stroke surfaces by Poisson inflation, or shaped by markup cues.\n\
        On each stroke's hard mask, −∇²f = 2 with f = 0 around it (sparse Cholesky), and \
        z = height_scale · √f: a strip of width w gets a semicircular cross-section of peak \
        w/2 · height_scale. With a cues file (thesis 6.2 after Yeh et al. 2017), a stroke with \
        slope cues (x, y, dz/dx, dz/dy) and curvature cues (x, y, mean curvature H) gets \
        instead the biharmonic surface with Δf = −2H at its curvature cues, f = 0 around it, \
        softly following the heights integrated from the curl-free gradient field fitted to \
        its slope cues; z = height_scale · f. Heights in pixels, 0 on the background.";
    type Params = InflateParams;
    fn ports(p: &mut Ports) {
        InflateIn::declare(p);
        InflateOut::declare(p);
    }
    fn reads(params: &InflateParams) -> Vec<String> {
        if params.cues.is_empty() {
            Vec::new()
        } else {
            vec![params.cues.clone()]
        }
    }
    fn run(params: &InflateParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let set = InflateIn::read(io)?.strokes;
        let z = if params.cues.is_empty() {
            inflation(set, params)?
        } else {
            let path = io.resolve(&params.cues);
            let text = std::fs::read_to_string(&path)
                .context(format_args!("cannot read cues file {}", path.display()))?;
            let cues = Cues::parse(&text, &path.display().to_string())?;
            inflation_with_cues(set, params, &cues)?
        };
        InflateOut { inflation: z }.write(io);
        Ok(())
    }
}

relievo_node::inputs! {
    /// The inputs of `relief.compose`.
    pub struct ComposeIn {
        /// the strokes
        strokes: StrokeSet,
        /// relief.inflate's map
        inflation: Image,
        /// relief.displacement's map
        displacement: Image,
    }
}
relievo_node::outputs! {
    /// The outputs of `relief.compose`.
    pub struct ComposeOut {
        /// heights in mm and the owning stroke per pixel
        relief: Relief,
    }
}

/// `relief.compose`.
pub struct Compose;
impl Node for Compose {
    const KIND: &'static str = "relief.compose";
    const VERSION: u32 = 2;
    const DOC: &'static str = "Stacks the stroke surfaces into one high relief (mm).\n\
        Surface = inflation_weight · inflation + displacement_weight · displacement on the \
        pixels each stroke owns. A stroke drawn over another (later in (layer, paint) order, \
        over its opacity) sits in front of it: stacking Front (default) lifts each stroke by \
        step · its overlap depth (the longest chain of strokes under it); Above puts it step \
        above all of every stroke under it. step = layer_step_mm, lowered so the offsets take \
        at most stack_fraction · depth_mm; the surfaces are scaled so the highest point is \
        depth_mm; the background stays at 0.";
    type Params = ComposeParams;
    fn ports(p: &mut Ports) {
        ComposeIn::declare(p);
        ComposeOut::declare(p);
    }
    fn run(params: &ComposeParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let i = ComposeIn::read(io)?;
        ComposeOut {
            relief: compose(i.strokes, i.inflation, i.displacement, params)?,
        }
        .write(io);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registers_with_defaults() {
        let mut r = Registry::new();
        register(&mut r);
        assert_eq!(
            r.names(),
            [
                "relief.compose",
                "relief.displacement",
                "relief.inflate",
                "relief.save_heightmap"
            ]
        );
        let d = r.get("relief.displacement").unwrap();
        let delta = d.params.iter().find(|p| p.name == "delta").unwrap();
        assert_eq!(delta.default, "0.2");
        assert!(d.input("strokes").is_some() && d.output("displacement").is_some());
        let i = r.get("relief.inflate").unwrap();
        assert!(i.input("strokes").is_some() && i.output("inflation").is_some());
    }
}
