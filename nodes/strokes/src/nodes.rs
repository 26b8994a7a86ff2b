//! LStroke's stroke nodes (thesis §4.2): `strokes.mser`, `strokes.mser_coherent` and
//! `strokes.collect`. Thin adapters over [`crate::mser`], [`crate::mser_coherent`] and
//! [`crate::collect`].

pub use crate::collect::{CollectMode, CollectParams};
use crate::collect::{area_px, collect, collect_grown};
use crate::extent::{SeedParams, bottom_is_ground, bottom_visible, persistence_seeds, with_lines};
use crate::mser::{MserParams, Region, mser};
use crate::mser_coherent::mser_coherent;
pub use crate::mser_coherent::{CoherentMserParams, CoverageTerm, Select};
use crate::overlay::overlay_color;
use crate::regions::{NO_LAYER, Regions};
use relievo_node::{Context, Io, Node, NodeError, Ports, Registry};
use relievo_nodes_image::srgb::oetf;
use relievo_nodes_layers::LayerStack;
use relievo_types::{Image, StrokeSet};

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

relievo_node::inputs! {
    /// The inputs of `strokes.mser`.
    pub struct MserIn {
        /// grey or colour image (linear light)
        image: Image,
    }
}
relievo_node::outputs! {
    /// The outputs of `strokes.mser`.
    pub struct MserOut {
        /// the regions, pixels as sorted row-major indices
        regions: Regions,
        /// regions in random colours over the grey image
        preview: Image,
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
    type Params = MserParams;
    fn ports(p: &mut Ports) {
        MserIn::declare(p);
        MserOut::declare(p);
    }
    fn run(params: &MserParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let img = MserIn::read(io)?.image;
        let gray = opencv_gray(img)?;
        let found = mser(&gray, img.width(), img.height(), params)?;
        let regions =
            Regions::from_regions(img.width() as u32, img.height() as u32, NO_LAYER, found);
        let g: Vec<f32> = gray.iter().map(|&v| f32::from(v) / 255.0).collect();
        MserOut {
            preview: regions_preview(&regions, &g),
            regions,
        }
        .write(io);
        Ok(())
    }
}

relievo_node::inputs! {
    /// The inputs of `strokes.mser_coherent`.
    pub struct MserCoherentIn {
        /// the layers (layers.solve or layers.grow_palette)
        layers: LayerStack,
        /// coherent lines (flow.coherent_lines), the layers' size
        lines: Image,
    }
}
relievo_node::outputs! {
    /// The outputs of `strokes.mser_coherent`.
    pub struct MserCoherentOut {
        /// regions of every layer, each with its layer index
        regions: Regions,
        /// regions in random colours over the summed opacities
        preview: Image,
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
    type Params = CoherentMserParams;
    fn ports(p: &mut Ports) {
        MserCoherentIn::declare(p);
        MserCoherentOut::declare(p);
    }
    fn run(params: &CoherentMserParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let MserCoherentIn {
            layers: stack,
            lines,
        } = MserCoherentIn::read(io)?;
        let (w, h) = (stack.width, stack.height);
        if (lines.width(), lines.height()) != (w, h) {
            return Err(NodeError::msg(format!(
                "the lines are {}x{} but the layers are {w}x{h} (a preview solve is smaller)",
                lines.width(),
                lines.height()
            )));
        }
        let mask = relievo_nodes_flow::lines_mask(lines);
        if params.select == Select::Valleys {
            check_unit("persistence", f64::from(params.persistence))?;
            check_unit("seed_area", params.seed_area)?;
            check_unit("isolated_area", params.isolated_area)?;
            check_unit("extent", f64::from(params.extent))?;
            check_unit("ground_share", params.ground_share)?;
        }
        let seed = SeedParams {
            extent: params.extent,
            persistence: params.persistence,
            seed_area: area_px(params.seed_area, w * h),
            isolated_area: if params.isolated_area > 0.0 {
                area_px(params.isolated_area, w * h)
            } else {
                0
            },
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
                Select::Stable => mser_coherent(&opacity, &mask, w, h, params)
                    .context(format_args!("layer {layer}"))?,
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
        MserCoherentOut {
            preview: regions_preview(&all, &sum),
            regions: all,
        }
        .write(io);
        Ok(())
    }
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

relievo_node::inputs! {
    /// The inputs of `strokes.collect`.
    pub struct CollectIn {
        /// the layers the regions came from
        layers: LayerStack,
        /// regions with layer indices (strokes.mser_coherent)
        regions: Regions,
        /// the painting, the layers' size
        painting: Image,
        /// coherent lines (flow.coherent_lines): `Grow` settles boundaries on them
        lines: Option<Image>,
    }
}
relievo_node::outputs! {
    /// The outputs of `strokes.collect`.
    pub struct CollectOut {
        /// the stroke set
        strokes: StrokeSet,
    }
}

/// `strokes.collect`.
pub struct Collect;
impl Node for Collect {
    const KIND: &'static str = "strokes.collect";
    const VERSION: u32 = 4;
    const DOC: &'static str = "Turns the regions of every layer into the stroke set: per stroke an \
        id, its layer, the layer's palette colour, bounding box, soft alpha (the layer's opacity \
        on the stroke) and hard mask (the label map; upper layers over lower ones). `mode: Grow` \
        (default) grows each region over its layer's extent (opacity above `level`) by a \
        watershed in the order of the opacity (coherent lines, when given, at the layer's \
        minimum: boundaries settle on them), makes strokes of the parts no region reaches and \
        adds each stroke's soft rim; `AsFound` keeps the regions as they are (the thesis). Save \
        it with strokes.save.";
    type Params = CollectParams;
    fn ports(p: &mut Ports) {
        CollectIn::declare(p);
        CollectOut::declare(p);
    }
    fn run(params: &CollectParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let CollectIn {
            layers: stack,
            regions,
            painting,
            lines,
        } = CollectIn::read(io)?;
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
            CollectMode::AsFound => collect(regions, &stack.palette, alpha, painting, params),
            CollectMode::Grow => {
                for (name, v) in [
                    ("level", f64::from(params.level)),
                    ("soft", f64::from(params.soft)),
                    ("rim", params.rim),
                    ("min_stroke", params.min_stroke),
                    ("max_stroke", params.max_stroke),
                    ("min_chain", params.min_chain),
                    ("split_above", params.split_above),
                    ("split_min_part", params.split_min_part),
                    ("split_width_ratio", f64::from(params.split_width_ratio)),
                ] {
                    check_unit(name, v)?;
                }
                if !(params.max_bend.is_finite() && (0.0..=180.0).contains(&params.max_bend)) {
                    return Err(NodeError::msg(format!(
                        "`max_bend` must be in [0, 180] degrees, not {}",
                        params.max_bend
                    )));
                }
                if params.shape_split && !(params.split_depth > 0.0 && params.split_depth < 1.0) {
                    return Err(NodeError::msg(format!(
                        "`split_depth` must be in (0, 1), not {}",
                        params.split_depth
                    )));
                }
                if params.split_texture && !params.split_judge.is_finite() {
                    return Err(NodeError::msg(format!(
                        "`split_judge` must be a finite score, not {}",
                        params.split_judge
                    )));
                }
                if params.merge && !params.merge_above.is_finite() {
                    return Err(NodeError::msg(format!(
                        "`merge_above` must be a finite score, not {}",
                        params.merge_above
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
                collect_grown(
                    regions,
                    &stack.palette,
                    alpha,
                    mask.as_deref(),
                    painting,
                    &params.grown(w, h),
                )
            }
        }?;
        CollectOut { strokes: set }.write(io);
        Ok(())
    }
}
