//! The graph nodes of this crate: `edit.recolor`, `edit.insert` and `edit.animate`, thin
//! adapters over [`crate::recolor`], [`crate::insert`] and [`crate::animate`].

use crate::animate::{
    FrameOptions, Motion, MotionSpec, Pivot, Timing, contact_sheet, plan, render_frames,
    write_animated_glb,
};
use crate::insert::{Placement, insert_object};
use crate::recolor::{Recolor as RecolorEdit, recolor_layers, recolor_strokes};
use crate::select::{Selector, select};
use relievo_node::{Context, Io, Node, NodeError, Ports, Registry};
use relievo_nodes_image::io::{EncodeOptions, encode_png};
use relievo_nodes_layers::LayerStack;
use relievo_nodes_mesh::Mesh;
use relievo_nodes_mesh::preview::encode_apng;
use relievo_nodes_mesh::render::View;
use relievo_types::{Image, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Registers `edit.recolor`, `edit.insert` and `edit.animate`.
pub fn register(r: &mut Registry) {
    r.add::<Recolor>().add::<Insert>().add::<Animate>();
}

/// Parameters of `edit.recolor`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct RecolorParams {
    /// The strokes to recolour: `Ids([..])`, `Layer(n)`, `Color(rgb: (r, g, b), max_distance:
    /// d)`, `Pixels([(x, y), ..])`, `Mask` (the `mask` input) or `All`. Required.
    pub select: Selector,
    /// Their new paint colour, sRGB 0–255.
    pub color: [u8; 3],
    /// Keep what the strokes (or layers) do not explain of the painting: the edited painting is
    /// the painting plus the change of the recomposite. Off: the recomposite itself where it
    /// changed.
    pub keep_residual: bool,
}

impl Default for RecolorParams {
    fn default() -> Self {
        RecolorParams {
            select: Selector::default(),
            color: [255, 255, 255],
            keep_residual: true,
        }
    }
}

relievo_node::inputs! {
    /// The inputs of `edit.recolor`.
    pub struct RecolorIn {
        /// the strokes (and their painting) to edit
        strokes: StrokeSet,
        /// the LStroke layers the strokes came from
        layers: Option<LayerStack>,
        /// for `select: Mask`: where strokes are selected
        mask: Option<Image>,
    }
}
relievo_node::outputs! {
    /// The outputs of `edit.recolor`.
    pub struct RecolorOut {
        /// the edited painting (linear RGB)
        painting: Image,
        /// the strokes with their new colours and painting
        strokes: StrokeSet,
    }
}

/// `edit.recolor`.
pub struct Recolor;
impl Node for Recolor {
    const KIND: &'static str = "edit.recolor";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Recolours the selected strokes (thesis 7.1): their RGB becomes \
        `color`, their opacity stays, and the painting is recomposited with Eq. 4.1 in layer \
        order. With `layers` (LStroke) the stroke's pixels of its layer take the colour and \
        the layers are recomposited; without, the strokes themselves are (DStroke). Pixels \
        change only where a selected stroke's alpha is above 0. Outputs the edited painting \
        and the stroke set carrying it and the new colours.";
    type Params = RecolorParams;
    fn ports(p: &mut Ports) {
        RecolorIn::declare(p);
        RecolorOut::declare(p);
    }
    fn run(params: &RecolorParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let i = RecolorIn::read(io)?;
        let set = i.strokes;
        let picked = select(set, &params.select, i.mask)?;
        let edits = [RecolorEdit {
            strokes: picked,
            color: params.color,
        }];
        let e = match i.layers {
            Some(l) => recolor_layers(set, l, &edits, params.keep_residual)?,
            None => recolor_strokes(set, &edits, params.keep_residual)?,
        };
        RecolorOut {
            painting: e.painting,
            strokes: e.strokes,
        }
        .write(io);
        Ok(())
    }
}

/// Where in the paint order an object goes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
pub enum Below {
    /// Over every stroke (a paste, Fig. 7.2 (c)).
    #[default]
    Top,
    /// After the first `n` strokes of the paint order (0: under all of them).
    Order(u32),
    /// Just under the lowest (earliest painted) of the strokes a selector selects, e.g.
    /// `Under(Ids([12]))`, `Under(Color(rgb: (129, 106, 2), max_distance: 30))`.
    Under(Selector),
    /// Under every stroke of this layer and of the layers above (before the first stroke of
    /// the paint order whose layer is at least this).
    Layer(u32),
}

/// Parameters of `edit.insert`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct InsertParams {
    /// Painting pixel of the object's top-left corner, x (may be negative: clipped).
    pub x: i64,
    /// Painting pixel of the object's top-left corner, y.
    pub y: i64,
    /// Painting pixels per object pixel (0–64, exclusive of 0).
    #[schemars(extend("exclusiveMinimum" = 0), range(max = 64))]
    pub scale: f32,
    /// Where in the paint order the object goes: `Top`, `Order(n)`, `Under(selector)` or
    /// `Layer(n)`.
    pub below: Below,
}

impl Default for InsertParams {
    fn default() -> Self {
        InsertParams {
            x: 0,
            y: 0,
            scale: 1.0,
            below: Below::Top,
        }
    }
}

relievo_node::inputs! {
    /// The inputs of `edit.insert`.
    pub struct InsertIn {
        /// the strokes (and their painting)
        strokes: StrokeSet,
        /// the object, RGBA (image.load with channels: Rgba)
        object: Image,
    }
}
relievo_node::outputs! {
    /// The outputs of `edit.insert`.
    pub struct InsertOut {
        /// the painting with the object (linear RGB)
        painting: Image,
        /// the strokes with the object among them
        strokes: StrokeSet,
    }
}

/// `edit.insert`.
pub struct Insert;
impl Node for Insert {
    const KIND: &'static str = "edit.insert";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Inserts an RGBA object between the strokes (thesis 7.2): \
        composited at the chosen place of the paint order, so the strokes painted later lie \
        over it with their own opacity — hidden where they are opaque, showing through by \
        1 − α where they are translucent (Fig. 7.2 (d); `below: Top` is the paste of (c)). \
        Outputs the painting with the object and the stroke set with the object as a stroke \
        at that order (its mean colour, its alpha), for `relief.compose`.";
    type Params = InsertParams;
    fn ports(p: &mut Ports) {
        InsertIn::declare(p);
        InsertOut::declare(p);
    }
    fn run(params: &InsertParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let InsertIn {
            strokes: set,
            object,
        } = InsertIn::read(io)?;
        let order = match &params.below {
            Below::Top => set.strokes.len(),
            Below::Order(n) => *n as usize,
            Below::Under(sel) => select(set, sel, None).context("below: Under")?[0],
            &Below::Layer(l) => set
                .strokes
                .iter()
                .position(|s| s.layer >= l)
                .ok_or_else(|| {
                    NodeError::msg(format!(
                        "below: Layer({l}): no stroke is on layer {l} or above"
                    ))
                })?,
        };
        let at = Placement {
            x: params.x,
            y: params.y,
            scale: params.scale,
        };
        let ins = insert_object(set, object, at, order)?;
        InsertOut {
            painting: ins.painting,
            strokes: ins.strokes,
        }
        .write(io);
        Ok(())
    }
}

/// One motion of `edit.animate`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MotionParams {
    /// The strokes it moves (see `edit.recolor`'s `select`).
    pub select: Selector,
    /// `Rotate(degrees: d)`, `Translate(mm: (x, y, z))`, `Sway(degrees: d, phase_deg: p)` or
    /// `PaintIt`.
    pub motion: Motion,
    /// What they turn about: `Attachment` (default), `Centroid` or `Pixel((x, y))`.
    #[serde(default)]
    pub pivot: Pivot,
}

/// Parameters of `edit.animate`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct AnimateParams {
    /// The motions (at least one).
    pub motions: Vec<MotionParams>,
    /// Period of the animation, seconds (0–600, exclusive of 0); it loops.
    #[schemars(extend("exclusiveMinimum" = 0), range(max = 600))]
    pub seconds: f32,
    /// Keyframes per second in the glTF file (1–120).
    #[schemars(range(min = 1, max = 120))]
    pub fps: f32,
    /// The animated glTF binary, relative to the graph file. Required.
    #[schemars(length(min = 1), extend("x-relievo-output" = "file"))]
    pub glb: String,
    /// The rendered frames as an animated PNG (looping), relative to the graph file; empty for
    /// none.
    #[schemars(extend("x-relievo-output" = "file"))]
    pub apng: String,
    /// A folder for the rendered frames as PNGs (`frame_000.png`, …); empty for none.
    #[schemars(extend("x-relievo-output" = "folder"))]
    pub frames_dir: String,
    /// Rendered frames over one period (2–600).
    #[schemars(range(min = 2, max = 600))]
    pub frames: u32,
    /// Longer side of a rendered frame, pixels (16–2048).
    #[schemars(range(min = 16, max = 2048))]
    pub size: u32,
    /// Turn of the rendered view about the vertical axis, degrees (−80–80).
    #[schemars(range(min = -80, max = 80))]
    pub yaw_deg: f32,
    /// Tilt of the rendered view, degrees (−80–80; positive: seen from above).
    #[schemars(range(min = -80, max = 80))]
    pub pitch_deg: f32,
    /// Ambient light fraction (0–1).
    #[schemars(range(min = 0, max = 1))]
    pub ambient: f32,
}

impl Default for AnimateParams {
    fn default() -> Self {
        AnimateParams {
            motions: Vec::new(),
            seconds: 2.0,
            fps: 24.0,
            glb: String::new(),
            apng: String::new(),
            frames_dir: String::new(),
            frames: 24,
            size: 320,
            yaw_deg: 20.0,
            pitch_deg: 20.0,
            ambient: 0.25,
        }
    }
}

relievo_node::inputs! {
    /// The inputs of `edit.animate`.
    pub struct AnimateIn {
        /// the relief mesh (mesh.build) of these strokes
        mesh: Mesh,
        /// the strokes the mesh was built from
        strokes: StrokeSet,
        /// for `select: Mask`: where strokes are selected
        mask: Option<Image>,
    }
}
relievo_node::outputs! {
    /// The outputs of `edit.animate`.
    pub struct AnimateOut {
        /// four frames side by side (linear RGB)
        sheet: Image,
    }
}

/// `edit.animate`.
pub struct Animate;
impl Node for Animate {
    const KIND: &'static str = "edit.animate";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Animates the selected strokes' relief pieces (thesis 7.3): \
        keyframed rigid motions — turns about each stroke's attachment point, translations, \
        sway with phase offsets, a paint-it build-up in paint order — written as a glTF 2.0 \
        binary (the mesh exporter's file, one node per stroke, one animation with rotation, \
        translation and scale channels per moved stroke) that plays in Blender and glTF \
        viewers, plus frames rendered by relievo's renderer (an animated PNG and/or a folder \
        of PNGs). Outputs the frames at 0, 1/4, 1/2 and 3/4 of the period side by side.";
    type Params = AnimateParams;
    fn ports(p: &mut Ports) {
        AnimateIn::declare(p);
        AnimateOut::declare(p);
    }
    fn run(params: &AnimateParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let AnimateIn {
            mesh,
            strokes: set,
            mask,
        } = AnimateIn::read(io)?;
        let mut specs = Vec::with_capacity(params.motions.len());
        for (k, m) in params.motions.iter().enumerate() {
            let strokes = select(set, &m.select, mask).context(format_args!("motions[{k}]"))?;
            specs.push(MotionSpec {
                strokes,
                motion: m.motion.clone(),
                pivot: m.pivot,
            });
        }
        let timing = Timing {
            seconds: params.seconds,
            fps: params.fps,
        };
        let anim = plan(mesh, set, &specs, timing)?;
        let glb = write_animated_glb(mesh, &anim)?;
        io.write_file(&io.resolve(&params.glb), &glb)?;
        let fo = FrameOptions {
            frames: params.frames,
            size: params.size,
            view: View {
                yaw_deg: params.yaw_deg,
                pitch_deg: params.pitch_deg,
            },
            ambient: params.ambient,
        };
        let bar = io.progress("frames", u64::from(params.frames));
        let frames = render_frames(mesh, &anim, &fo, &|| bar.inc(1))?;
        drop(bar);
        if !params.apng.is_empty() {
            let delay = (1000.0 * params.seconds / params.frames as f32)
                .round()
                .clamp(1.0, 65535.0);
            let apng = encode_apng(&frames, delay as u16)?;
            io.write_file(&io.resolve(&params.apng), &apng)?;
        }
        if !params.frames_dir.is_empty() {
            let mut files = Vec::with_capacity(frames.len());
            for (k, f) in frames.iter().enumerate() {
                files.push((
                    format!("frame_{k:03}.png"),
                    encode_png(f, &EncodeOptions::default())?,
                ));
            }
            io.write_folder(&io.resolve(&params.frames_dir), &files)?;
        }
        AnimateOut {
            sheet: contact_sheet(&frames),
        }
        .write(io);
        Ok(())
    }
}
