//! LStroke's stroke nodes (thesis §4.2): `strokes.mser`, `strokes.mser_coherent` and
//! `strokes.collect`. Thin adapters over [`crate::mser`], [`crate::mser_coherent`] and
//! [`crate::collect`].

use crate::collect::{CollectParams, GrownParams, collect, collect_grown};
use crate::crossing::CrossingParams;
use crate::extent::{
    ExtentParams, SeedParams, bottom_is_ground, bottom_visible, persistence_seeds, with_lines,
};
use crate::mser::{MserParams, Region, mser};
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
pub fn register(r: &mut Registry) {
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

/// `strokes.mser`.
pub struct Mser;
impl Node for Mser {
    const KIND: &'static str = "strokes.mser";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Maximally stable extremal regions of a grey image (thesis §4.2.1; \
        Nistér & Stewénius' linear-time component tree), with OpenCV's parameters and results: \
        colour input is reduced to 8-bit grey as OpenCV's BGR2GRAY does. Regions carry no layer.";
    type Params = MserParams;
    fn ports(p: &mut Ports) {
        p.input::<Image>("image", "grey or colour image (linear light)")
            .output::<Regions>("regions", "the regions, pixels as sorted row-major indices")
            .output::<Image>("preview", "regions in random colours over the grey image");
    }
    fn run(params: &MserParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let img = io.input::<Image>("image")?;
        let gray = opencv_gray(img)?;
        let found = mser(&gray, img.width(), img.height(), params)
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

/// Which extremal regions of a layer's opacity `strokes.mser_coherent` keeps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum Select {
    /// Split the layer where its strokes meet: flood the opacity from its maxima down to
    /// `extent` and keep two components apart wherever both are at least `seed_area` large
    /// and rise at least `persistence` above the valley between them (their dynamics); each
    /// kept component is a seed for `strokes.collect` to grow to the stroke's extent. Not in
    /// the thesis: its stable regions are stroke cores and slivers (see the crate docs).
    #[default]
    Valleys,
    /// The thesis's selection (§4.2.2): the maximally stable regions by Eq. 4.11's γ, with
    /// `delta`, `min_area`, `max_area`, `max_variation`, `background` and `coverage`.
    Stable,
}

/// Parameters of `strokes.mser_coherent`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct MserCoherentParams {
    /// Which regions are kept: `Valleys` (seeds split at opacity valleys and coherent lines,
    /// the default) or `Stable` (the thesis's Eq. 4.11 maximally stable regions).
    pub select: Select,
    /// `Valleys`: the least depth, in opacity, of the valley between two strokes of one layer.
    pub persistence: f32,
    /// `Valleys`: the least size of a seed, as a fraction of the painting's pixels.
    pub seed_area: f64,
    /// `Valleys`: the extent level τ: only opacities above it take part (a stroke's pixel set
    /// is `α > τ`).
    pub extent: f32,
    /// `Valleys`: set the coherent-line pixels to the layer's smallest opacity first (Eq. 4.10),
    /// so a line closing off part of a layer splits it.
    pub lines_at_minimum: bool,
    /// `Valleys`: the bottom layer is the ground (paper or canvas, never a stroke) when what
    /// shows of it (`∏ (1 − α_j)` of the layers above) exceeds `extent` on at least this share
    /// of the painting; otherwise it was painted over and its visible parts are seeded like any
    /// layer's. 0: always the ground (the thesis). Measured on the painted stroke benchmark,
    /// where the first, canvas-covering layer's colour becomes the bottom layer (README).
    #[schemars(range(min = 0, max = 1))]
    pub ground_share: f64,
    /// `Stable`: Δ in opacity levels of 1/255.
    #[schemars(range(min = 1, max = 255))]
    pub delta: u32,
    /// `Stable`: smallest region, pixels.
    #[schemars(range(min = 1))]
    pub min_area: u32,
    /// `Stable`: largest region, pixels.
    pub max_area: u32,
    /// `Stable`: largest accepted γ of Eq. 4.11.
    #[schemars(range(min = 0))]
    pub max_variation: f64,
    /// `Stable`: regions whose threshold opacity is at most this are background and dropped.
    #[schemars(range(min = 0, max = 1))]
    pub background: f32,
    /// `Stable`: form of Eq. 4.11's coverage term.
    pub coverage: Coverage,
}

impl Default for MserCoherentParams {
    fn default() -> Self {
        let p = CoherentMserParams::default();
        MserCoherentParams {
            select: Select::Valleys,
            persistence: 0.3,
            seed_area: 2e-4,
            extent: 0.5,
            lines_at_minimum: false,
            ground_share: 0.5,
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
    const VERSION: u32 = 3;
    const DOC: &'static str = "Extremal regions of every non-background layer's opacity, the \
        coherent-line pixels set to the layer's smallest opacity (Eq. 4.10). `select: Valleys` \
        (default): the component tree is cut wherever two parts of a layer rise `persistence` \
        above the valley between them, or a coherent line closes one off, giving one seed per \
        stroke for strokes.collect to grow to the stroke's extent. `select: Stable`: the \
        thesis's modified MSER (§4.2.2), stability γ of Eq. 4.11 with the coherent-line change \
        and boundary-coverage terms, near-zero-opacity regions dropped. Each region carries \
        its layer index.";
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
        if params.select == Select::Valleys {
            check_unit("persistence", f64::from(params.persistence))?;
            check_unit("seed_area", params.seed_area)?;
            check_unit("extent", f64::from(params.extent))?;
            check_unit("ground_share", params.ground_share)?;
        }
        let seed = SeedParams {
            extent: params.extent,
            persistence: params.persistence,
            seed_area: area_px(params.seed_area, w * h),
        };
        let mut all = Regions {
            width: w as u32,
            height: h as u32,
            regions: Vec::new(),
        };
        let bottom = bottom_visible(&stack.alphas, stack.len() - 1);
        let painted_over = params.select == Select::Valleys
            && stack.len() > 1
            && !bottom_is_ground(&bottom, params.extent, params.ground_share);
        let first = if painted_over { 0 } else { 1 };
        for layer in first..stack.len() {
            let opacity = if layer == 0 {
                bottom.clone()
            } else {
                stack.alpha(layer)
            };
            let found = match params.select {
                Select::Stable => mser_coherent(&opacity, &mask, w, h, &p)
                    .map_err(|e| NodeError::msg(format!("layer {layer}: {e}")))?,
                Select::Valleys => {
                    let lines = params.lines_at_minimum.then_some(&mask[..]);
                    let flood = with_lines(&opacity, lines);
                    persistence_seeds(&flood, w, h, &seed)
                        .into_iter()
                        .map(|pixels| Region {
                            pixels,
                            level: 0,
                            variation: 0.0,
                            bright: true,
                        })
                        .collect()
                }
            };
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

/// A fraction of `total` pixels, rounded, at least 1.
fn area_px(fraction: f64, total: usize) -> usize {
    ((fraction * total as f64).round() as usize).max(1)
}

fn check_unit(name: &str, v: f64) -> Result<(), NodeError> {
    if v.is_finite() && (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(NodeError::msg(format!(
            "`{name}` must be in [0, 1], not {v}"
        )))
    }
}

/// How `strokes.collect` turns regions into strokes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum CollectMode {
    /// Each region is a seed grown over its layer's extent (`α > level`) by a watershed; parts
    /// of the extent no seed reaches are strokes too; each stroke takes its soft rim. A
    /// stroke's pixel set reaches its boundary.
    #[default]
    Grow,
    /// The thesis's: each region as found is a stroke, nested regions of a layer resolved by
    /// `max_overlap` (most stable first), `min_area` pixels at least.
    AsFound,
}

/// Parameters of `strokes.collect`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct CollectNodeParams {
    /// `Grow` (default: seeds grown to the stroke's extent) or `AsFound` (regions as they are).
    pub mode: CollectMode,
    /// `Grow`: the extent level τ; a stroke's pixels are where its layer's opacity exceeds it.
    pub level: f32,
    /// `Grow`: the soft rim reaches down to this opacity (`≥ level`: no rim).
    pub soft: f32,
    /// `Grow`: how far the soft rim reaches beyond the extent, as a fraction of the painting's
    /// longer side.
    pub rim: f64,
    /// `Grow`: strokes smaller than this fraction of the painting's pixels are dropped (6·10⁻⁴:
    /// 39 px at 256 px; on the stroke benchmark a true stroke shows at least ~10⁻³ of the
    /// painting in 95 % of cases, and the smaller regions are slivers of soft edges and
    /// crossings: F1@0.5 rises on every set against 3·10⁻⁴, mIoU stays).
    pub min_stroke: f64,
    /// `Grow`: strokes larger than this fraction of the painting's pixels are dropped (a layer
    /// of ground or paper, not a brush stroke).
    pub max_stroke: f64,
    /// `Grow`: split strokes of one layer that cross, where their medial axis goes straight on
    /// through a junction (a character in one ink).
    pub crossings: bool,
    /// `Grow` with `crossings`: two branches of a junction are one stroke when they bend by at
    /// most this many degrees.
    pub max_bend: f32,
    /// `Grow` with `crossings`: a branch chain shorter than this fraction of the painting's
    /// longer side is no stroke of its own (brush fibres at a stroke's end are short).
    pub min_chain: f64,
    /// `AsFound`: a region is dropped when more than this fraction of it already belongs to a
    /// kept stroke of its layer (nested MSER regions: the most stable is kept).
    #[schemars(range(min = 0, max = 1))]
    pub max_overlap: f64,
    /// `AsFound`: strokes smaller than this many pixels are dropped.
    pub min_area: usize,
}

impl Default for CollectNodeParams {
    fn default() -> Self {
        let p = CollectParams::default();
        CollectNodeParams {
            mode: CollectMode::Grow,
            level: 0.5,
            soft: 0.1,
            rim: 0.01,
            min_stroke: 6e-4,
            max_stroke: 0.5,
            crossings: true,
            max_bend: 40.0,
            min_chain: 0.15,
            max_overlap: p.max_overlap,
            min_area: p.min_area,
        }
    }
}

/// `strokes.collect`.
pub struct Collect;
impl Node for Collect {
    const KIND: &'static str = "strokes.collect";
    const VERSION: u32 = 3;
    const DOC: &'static str = "Turns the regions of every layer into the stroke set: per stroke an \
        id, its layer, the layer's palette colour, bounding box, soft alpha (the layer's opacity \
        on the stroke) and hard mask (the label map; upper layers over lower ones). `mode: Grow` \
        (default) grows each region over its layer's extent (opacity above `level`) by a \
        watershed in the order of the opacity (coherent lines, when given, at the layer's \
        minimum: boundaries settle on them), makes strokes of the parts no region reaches and \
        adds each stroke's soft rim; `AsFound` keeps the regions as they are (the thesis). Save \
        it with strokes.save.";
    type Params = CollectNodeParams;
    fn ports(p: &mut Ports) {
        p.input::<LayerStack>("layers", "the layers the regions came from")
            .input::<Regions>(
                "regions",
                "regions with layer indices (strokes.mser_coherent)",
            )
            .input::<Image>("painting", "the painting, the layers' size")
            .optional_input::<Image>(
                "lines",
                "coherent lines (flow.coherent_lines): `Grow` settles boundaries on them",
            )
            .output::<StrokeSet>("strokes", "the stroke set");
    }
    fn run(params: &CollectNodeParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let stack = io.input::<LayerStack>("layers")?;
        let regions = io.input::<Regions>("regions")?;
        let painting = io.input::<Image>("painting")?;
        let lines = io.optional_input::<Image>("lines")?;
        if (regions.width as usize, regions.height as usize) != (stack.width, stack.height) {
            return Err(NodeError::msg(format!(
                "the regions are {}x{} but the layers are {}x{}",
                regions.width, regions.height, stack.width, stack.height
            )));
        }
        let m = stack.len() - 1;
        // What shows of the bottom layer: its opacity when strokes.mser_coherent seeded it.
        let bottom = if regions.regions.iter().any(|r| r.layer == 0) {
            bottom_visible(&stack.alphas, m)
        } else {
            Vec::new()
        };
        let alpha = |layer: usize, q: usize| {
            if layer == 0 {
                bottom.get(q).copied().unwrap_or(1.0)
            } else {
                stack.alphas[q * m + layer - 1]
            }
        };
        let set = match params.mode {
            CollectMode::AsFound => {
                let p = CollectParams {
                    max_overlap: params.max_overlap,
                    min_area: params.min_area,
                };
                collect(regions, &stack.palette, alpha, painting, &p)
            }
            CollectMode::Grow => {
                for (name, v) in [
                    ("level", f64::from(params.level)),
                    ("soft", f64::from(params.soft)),
                    ("rim", params.rim),
                    ("min_stroke", params.min_stroke),
                    ("max_stroke", params.max_stroke),
                    ("min_chain", params.min_chain),
                ] {
                    check_unit(name, v)?;
                }
                if !(params.max_bend.is_finite() && (0.0..=180.0).contains(&params.max_bend)) {
                    return Err(NodeError::msg(format!(
                        "`max_bend` must be in [0, 180] degrees, not {}",
                        params.max_bend
                    )));
                }
                let (w, h) = (stack.width, stack.height);
                let mask = match lines {
                    Some(l) if (l.width(), l.height()) != (w, h) => {
                        return Err(NodeError::msg(format!(
                            "the lines are {}x{} but the layers are {w}x{h}",
                            l.width(),
                            l.height()
                        )));
                    }
                    Some(l) => Some(relievo_nodes_flow::lines_mask(l)),
                    None => None,
                };
                let p = GrownParams {
                    extent: ExtentParams {
                        extent: params.level,
                        soft: params.soft,
                        rim: (params.rim * w.max(h) as f64).round() as usize,
                    },
                    min_area: area_px(params.min_stroke, w * h),
                    max_area: area_px(params.max_stroke, w * h),
                    crossings: params.crossings.then(|| CrossingParams {
                        max_bend: params.max_bend,
                        min_pixels: (params.min_chain * w.max(h) as f64) as f32,
                        ..CrossingParams::default()
                    }),
                };
                collect_grown(
                    regions,
                    &stack.palette,
                    alpha,
                    mask.as_deref(),
                    painting,
                    &p,
                )
            }
        }
        .map_err(|e| NodeError::msg(e.to_string()))?;
        io.set("strokes", set);
        Ok(())
    }
}
