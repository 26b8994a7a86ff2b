//! LStroke's stroke nodes (thesis §4.2): `strokes.mser`, `strokes.mser_coherent` and
//! `strokes.collect`. Thin adapters over [`crate::mser`], [`crate::mser_coherent`] and
//! [`crate::collect`].

use crate::collect::{CollectParams, collect};
use crate::mser::{MserParams, Polarity, mser};
use crate::mser_coherent::{CoherentMserParams, CoverageTerm, mser_coherent};
use crate::overlay::overlay_color;
use crate::regions::{NO_LAYER, Regions};
use relievo_node::{Io, Node, NodeError, Ports, Registry};
use relievo_nodes_image::srgb::oetf;
use relievo_nodes_layers::LayerStack;
use relievo_types::{Image, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Registers `strokes.mser`, `strokes.mser_coherent` and `strokes.collect`.
pub fn register_lstroke(r: &mut Registry) {
    r.add::<Mser>().add::<MserCoherent>().add::<Collect>();
}

fn code(v: f32) -> u32 {
    (oetf(v).clamp(0.0, 1.0) * 255.0).round() as u32
}

/// 8-bit grey as OpenCV's `cvtColor(BGR2GRAY)` computes it from the sRGB codes, so that
/// `strokes.mser` sees what OpenCV's MSER sees.
fn opencv_gray(img: &Image) -> Result<Vec<u8>, NodeError> {
    let c = img.channels();
    let s = img.as_slice();
    match c {
        1 | 2 => Ok(s.chunks_exact(c).map(|p| code(p[0]) as u8).collect()),
        3 | 4 => Ok(s
            .chunks_exact(c)
            .map(|p| {
                ((9798 * code(p[0]) + 19235 * code(p[1]) + 3735 * code(p[2]) + (1 << 14)) >> 15)
                    as u8
            })
            .collect()),
        _ => Err(NodeError::msg(format!(
            "images with {c} channels are not supported"
        ))),
    }
}

/// Regions in their overlay colours over a grey image (linear RGB).
fn regions_preview(regions: &Regions, gray: &[f32]) -> Image {
    let (w, h) = (regions.width as usize, regions.height as usize);
    let mut data: Vec<f32> = gray.iter().flat_map(|&g| [g * 0.6 + 0.2; 3]).collect();
    for (k, r) in regions.regions.iter().enumerate() {
        let c = overlay_color(k as u32 + 1);
        for &q in &r.pixels {
            let o = q as usize * 3;
            for ch in 0..3 {
                data[o + ch] = 0.35 * data[o + ch] + 0.65 * c[ch];
            }
        }
    }
    Image::from_vec(w, h, 3, data).expect("sizes agree")
}

/// Which extremal regions `strokes.mser` looks for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum MserPolarity {
    /// Dark-on-bright and bright-on-dark (OpenCV's default on grey images).
    #[default]
    Both,
    /// Dark regions only.
    Dark,
    /// Bright regions only.
    Bright,
}

/// Parameters of `strokes.mser` (OpenCV's `MSER_create()` defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct MserNodeParams {
    /// Δ: grey levels over which stability is measured.
    #[schemars(range(min = 1, max = 255))]
    pub delta: u32,
    /// Smallest region, pixels.
    #[schemars(range(min = 1))]
    pub min_area: u32,
    /// Largest region, pixels.
    pub max_area: u32,
    /// Largest accepted area variation.
    #[schemars(range(min = 0))]
    pub max_variation: f64,
    /// OpenCV's min_diversity (accepted in [0, 1]; OpenCV ignores it on grey images).
    #[schemars(range(min = 0, max = 1))]
    pub min_diversity: f64,
    /// Which regions.
    pub polarity: MserPolarity,
}

impl Default for MserNodeParams {
    fn default() -> Self {
        let p = MserParams::default();
        MserNodeParams {
            delta: p.delta,
            min_area: p.min_area,
            max_area: p.max_area,
            max_variation: p.max_variation,
            min_diversity: p.min_diversity,
            polarity: MserPolarity::Both,
        }
    }
}

/// `strokes.mser`.
pub struct Mser;
impl Node for Mser {
    const KIND: &'static str = "strokes.mser";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Maximally stable extremal regions of a grey image (thesis §4.2.1; \
        Nistér & Stewénius' linear-time component tree), with OpenCV's parameters and results: \
        colour input is reduced to 8-bit grey as OpenCV's BGR2GRAY does. Regions carry no layer.";
    type Params = MserNodeParams;
    fn ports(p: &mut Ports) {
        p.input::<Image>("image", "grey or colour image (linear light)")
            .output::<Regions>("regions", "the regions, pixels as sorted row-major indices")
            .output::<Image>("preview", "regions in random colours over the grey image");
    }
    fn run(params: &MserNodeParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let img = io.input::<Image>("image")?;
        let gray = opencv_gray(img)?;
        let p = MserParams {
            delta: params.delta,
            min_area: params.min_area,
            max_area: params.max_area,
            max_variation: params.max_variation,
            min_diversity: params.min_diversity,
            polarity: match params.polarity {
                MserPolarity::Both => Polarity::Both,
                MserPolarity::Dark => Polarity::Dark,
                MserPolarity::Bright => Polarity::Bright,
            },
        };
        let found = mser(&gray, img.width(), img.height(), &p)
            .map_err(|e| NodeError::msg(e.to_string()))?;
        let regions =
            Regions::from_regions(img.width() as u32, img.height() as u32, NO_LAYER, found);
        let g: Vec<f32> = gray.iter().map(|&v| f32::from(v) / 255.0).collect();
        io.set("preview", regions_preview(&regions, &g));
        io.set("regions", regions);
        Ok(())
    }
}

/// Form of Eq. 4.11's third term.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum Coverage {
    /// `+(1 − |Q|/|∂S|)`: penalises a boundary little covered by coherent lines, as the text says.
    #[default]
    AsDescribed,
    /// `−|1 − |Q|/|S||`, literally as Eq. 4.11 prints it.
    AsPrinted,
}

/// Parameters of `strokes.mser_coherent`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct MserCoherentParams {
    /// Δ in opacity levels of 1/255.
    #[schemars(range(min = 1, max = 255))]
    pub delta: u32,
    /// Smallest region, pixels.
    #[schemars(range(min = 1))]
    pub min_area: u32,
    /// Largest region, pixels.
    pub max_area: u32,
    /// Largest accepted γ of Eq. 4.11.
    #[schemars(range(min = 0))]
    pub max_variation: f64,
    /// Regions whose threshold opacity is at most this are background and dropped.
    #[schemars(range(min = 0, max = 1))]
    pub background: f32,
    /// Form of Eq. 4.11's coverage term.
    pub coverage: Coverage,
}

impl Default for MserCoherentParams {
    fn default() -> Self {
        let p = CoherentMserParams::default();
        MserCoherentParams {
            delta: p.delta,
            min_area: p.min_area,
            max_area: p.max_area,
            max_variation: p.max_variation,
            background: p.background,
            coverage: Coverage::AsDescribed,
        }
    }
}

/// `strokes.mser_coherent`.
pub struct MserCoherent;
impl Node for MserCoherent {
    const KIND: &'static str = "strokes.mser_coherent";
    const VERSION: u32 = 1;
    const DOC: &'static str = "The thesis's modified MSER (§4.2.2) on every non-background layer's \
        opacity: coherent-line pixels set to the layer's smallest opacity (Eq. 4.10), stability γ \
        of Eq. 4.11 with the coherent-line change and boundary-coverage terms, near-zero-opacity \
        (background) regions dropped. Each region carries its layer index.";
    type Params = MserCoherentParams;
    fn ports(p: &mut Ports) {
        p.input::<LayerStack>("layers", "the layers (layers.solve or layers.grow_palette)")
            .input::<Image>(
                "lines",
                "coherent lines (flow.coherent_lines), the layers' size",
            )
            .output::<Regions>(
                "regions",
                "regions of every layer, each with its layer index",
            )
            .output::<Image>(
                "preview",
                "regions in random colours over the summed opacities",
            );
    }
    fn run(params: &MserCoherentParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let stack = io.input::<LayerStack>("layers")?;
        let lines = io.input::<Image>("lines")?;
        let (w, h) = (stack.width, stack.height);
        if (lines.width(), lines.height()) != (w, h) {
            return Err(NodeError::msg(format!(
                "the lines are {}x{} but the layers are {w}x{h} (a preview solve is smaller)",
                lines.width(),
                lines.height()
            )));
        }
        let mask = relievo_nodes_flow::lines_mask(lines);
        let p = CoherentMserParams {
            delta: params.delta,
            min_area: params.min_area,
            max_area: params.max_area,
            max_variation: params.max_variation,
            background: params.background,
            coverage: match params.coverage {
                Coverage::AsDescribed => CoverageTerm::AsDescribed,
                Coverage::AsPrinted => CoverageTerm::AsPrinted,
            },
        };
        let mut all = Regions {
            width: w as u32,
            height: h as u32,
            regions: Vec::new(),
        };
        for layer in 1..stack.len() {
            let opacity = stack.alpha(layer);
            let found = mser_coherent(&opacity, &mask, w, h, &p)
                .map_err(|e| NodeError::msg(format!("layer {layer}: {e}")))?;
            all.regions
                .extend(Regions::from_regions(w as u32, h as u32, layer as u32, found).regions);
        }
        let m = stack.len() - 1;
        let sum: Vec<f32> = (0..w * h)
            .map(|q| {
                (0..m)
                    .map(|i| stack.alphas[q * m + i])
                    .sum::<f32>()
                    .min(1.0)
            })
            .collect();
        io.set("preview", regions_preview(&all, &sum));
        io.set("regions", all);
        Ok(())
    }
}

/// Parameters of `strokes.collect`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct CollectNodeParams {
    /// A region is dropped when more than this fraction of it already belongs to a kept stroke
    /// of its layer (nested MSER regions: the most stable is kept).
    #[schemars(range(min = 0, max = 1))]
    pub max_overlap: f64,
    /// Strokes smaller than this many pixels are dropped.
    pub min_area: usize,
}

impl Default for CollectNodeParams {
    fn default() -> Self {
        let p = CollectParams::default();
        CollectNodeParams {
            max_overlap: p.max_overlap,
            min_area: p.min_area,
        }
    }
}

/// `strokes.collect`.
pub struct Collect;
impl Node for Collect {
    const KIND: &'static str = "strokes.collect";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Turns the regions of every layer into the stroke set: per stroke an \
        id, its layer, the layer's palette colour, bounding box, soft alpha (the layer's opacity \
        on the stroke) and hard mask (the label map; upper layers over lower ones). Save it with \
        strokes.save.";
    type Params = CollectNodeParams;
    fn ports(p: &mut Ports) {
        p.input::<LayerStack>("layers", "the layers the regions came from")
            .input::<Regions>(
                "regions",
                "regions with layer indices (strokes.mser_coherent)",
            )
            .input::<Image>("painting", "the painting, the layers' size")
            .output::<StrokeSet>("strokes", "the stroke set");
    }
    fn run(params: &CollectNodeParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let stack = io.input::<LayerStack>("layers")?;
        let regions = io.input::<Regions>("regions")?;
        let painting = io.input::<Image>("painting")?;
        if (regions.width as usize, regions.height as usize) != (stack.width, stack.height) {
            return Err(NodeError::msg(format!(
                "the regions are {}x{} but the layers are {}x{}",
                regions.width, regions.height, stack.width, stack.height
            )));
        }
        let m = stack.len() - 1;
        let alpha = |layer: usize, q: usize| {
            if layer == 0 {
                1.0
            } else {
                stack.alphas[q * m + layer - 1]
            }
        };
        let p = CollectParams {
            max_overlap: params.max_overlap,
            min_area: params.min_area,
        };
        let set = collect(regions, &stack.palette, alpha, painting, &p)
            .map_err(|e| NodeError::msg(e.to_string()))?;
        io.set("strokes", set);
        Ok(())
    }
}
