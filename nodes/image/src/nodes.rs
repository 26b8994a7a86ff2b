//! The graph nodes of this crate: thin adapters over [`crate::io`], [`crate::resize`] and
//! [`crate::gray`].

use crate::io::{self, BitDepth, ChannelMode, DecodeOptions, EncodeOptions, Transfer};
use crate::resize::{self, Filter};
use relievo_node::{Io, MAX_PIXELS, NoParams, Node, NodeError, Ports, Registry, check_pixels};
use relievo_types::Image;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Registers `image.load`, `image.save`, `image.resize` and `image.gray`.
pub fn register(r: &mut Registry) {
    r.add::<Load>().add::<Save>().add::<Resize>().add::<Gray>();
}

/// Channel layout after loading.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, JsonSchema, PartialEq, Eq)]
pub enum Channels {
    /// Whatever the file has (grey, grey+alpha, RGB or RGBA).
    #[default]
    Keep,
    /// RGB; alpha dropped, grey expanded.
    Rgb,
    /// RGBA; opaque alpha added when the file has none.
    Rgba,
    /// Luminance of linear RGB (Rec. 709 weights); alpha dropped.
    Gray,
}

/// Parameters of `image.load`.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct LoadParams {
    /// Image file (PNG, JPEG or TIFF; 8- or 16-bit), relative to the graph file.
    #[schemars(length(min = 1))]
    pub path: String,
    /// Decode sRGB-encoded samples to linear light (turn off for data maps such as masks).
    pub linearize: bool,
    /// Channel layout of the result.
    pub channels: Channels,
}

impl Default for LoadParams {
    fn default() -> Self {
        LoadParams {
            path: String::new(),
            linearize: true,
            channels: Channels::Keep,
        }
    }
}

relievo_node::outputs! {
    /// The outputs of `image.load`.
    pub struct LoadOut {
        /// the image, linear light, straight alpha
        image: Image,
    }
}

/// `image.load`.
pub struct Load;
impl Node for Load {
    const KIND: &'static str = "image.load";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Loads an image file as linear-light f32 samples.\n\
        PNG, JPEG or TIFF, 8- or 16-bit; sRGB samples are decoded with the exact sRGB curve, \
        alpha is kept straight. The cache key covers the file's content, not its mtime.";
    type Params = LoadParams;
    fn ports(p: &mut Ports) {
        LoadOut::declare(p);
    }
    fn reads(params: &LoadParams) -> Vec<String> {
        if params.path.is_empty() {
            Vec::new()
        } else {
            vec![params.path.clone()]
        }
    }
    fn run(params: &LoadParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let opts = DecodeOptions {
            linearize: params.linearize,
            channels: match params.channels {
                Channels::Keep => ChannelMode::Keep,
                Channels::Rgb => ChannelMode::Rgb,
                Channels::Rgba => ChannelMode::Rgba,
                Channels::Gray => ChannelMode::Gray,
            },
            ..DecodeOptions::default()
        };
        LoadOut {
            image: io::load(&io.resolve(&params.path), &opts)?,
        }
        .write(io);
        Ok(())
    }
}

/// Transfer curve for saving.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, JsonSchema, PartialEq, Eq)]
pub enum SaveTransfer {
    /// Encode colour with the sRGB curve (for pictures).
    #[default]
    Srgb,
    /// Write samples as they are (for data: masks, opacities, height maps).
    Linear,
}

/// Parameters of `image.save`.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SaveParams {
    /// Output PNG file, relative to the graph file; parent directories are created.
    #[schemars(length(min = 1), extend("x-relievo-output" = "file"))]
    pub path: String,
    /// Bits per sample: 8 or 16.
    #[schemars(extend("enum" = [8, 16]))]
    pub bit_depth: u8,
    /// How samples are encoded.
    pub transfer: SaveTransfer,
}

impl Default for SaveParams {
    fn default() -> Self {
        SaveParams {
            path: String::new(),
            bit_depth: 8,
            transfer: SaveTransfer::Srgb,
        }
    }
}

relievo_node::inputs! {
    /// The inputs of `image.save`.
    pub struct SaveIn {
        /// the image to save
        image: Image,
    }
}

/// `image.save`.
pub struct Save;
impl Node for Save {
    const KIND: &'static str = "image.save";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Saves an image as an 8- or 16-bit PNG.\n\
        Samples are clamped to [0, 1] and rounded; the file is written atomically (temp file + \
        rename). Re-runs when the file on disk no longer holds what it wrote.";
    type Params = SaveParams;
    fn ports(p: &mut Ports) {
        SaveIn::declare(p);
    }
    fn run(params: &SaveParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let bit_depth = match params.bit_depth {
            8 => BitDepth::Eight,
            16 => BitDepth::Sixteen,
            b => {
                return Err(NodeError::msg(format!(
                    "bit_depth must be 8 or 16, not {b}"
                )));
            }
        };
        let transfer = match params.transfer {
            SaveTransfer::Srgb => Transfer::Srgb,
            SaveTransfer::Linear => Transfer::Linear,
        };
        let bytes = io::encode_png(
            SaveIn::read(io)?.image,
            &EncodeOptions {
                bit_depth,
                transfer,
            },
        )?;
        io.write_file(&io.resolve(&params.path), &bytes)
    }
}

/// Resampling filter.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, JsonSchema, PartialEq, Eq)]
pub enum ResizeFilter {
    /// Nearest neighbour.
    Nearest,
    /// Linear (tent).
    Triangle,
    /// Catmull-Rom cubic.
    CatmullRom,
    /// Gaussian.
    Gaussian,
    /// Lanczos, 3 lobes.
    #[default]
    Lanczos3,
}

/// Parameters of `image.resize`. Give `max_side`, or `scale`, or `width` and/or `height` (one
/// of the two keeps the aspect ratio).
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ResizeParams {
    /// Target width in pixels.
    #[schemars(range(min = 1, max = MAX_PIXELS))]
    pub width: Option<usize>,
    /// Target height in pixels.
    #[schemars(range(min = 1, max = MAX_PIXELS))]
    pub height: Option<usize>,
    /// Scale so that the longer side has this many pixels.
    #[schemars(range(min = 1, max = MAX_PIXELS))]
    pub max_side: Option<usize>,
    /// Scale factor for both sides.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub scale: Option<f64>,
    /// Resampling filter (in linear light, alpha premultiplied).
    pub filter: ResizeFilter,
}

relievo_node::inputs! {
    /// The inputs of `image.resize`.
    pub struct ImageIn {
        /// the image
        image: Image,
    }
}
relievo_node::outputs! {
    /// The outputs of `image.resize`.
    pub struct ResizeOut {
        /// the resized image
        image: Image,
    }
}

/// `image.resize`.
pub struct Resize;
impl Node for Resize {
    const KIND: &'static str = "image.resize";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Resamples an image in linear light.\n\
        Alpha is premultiplied while filtering, so transparent pixels do not darken edges.";
    type Params = ResizeParams;
    fn ports(p: &mut Ports) {
        ImageIn::declare(p);
        ResizeOut::declare(p);
    }
    fn run(params: &ResizeParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let img = ImageIn::read(io)?.image;
        let (w, h) = target_size(params, img.width(), img.height())?;
        let asked = asked_for(params);
        check_pixels(&asked, w as u64, h as u64)?;
        // The resampler's vertical pass makes a (source width) × (target height) image first.
        check_pixels(
            &format!(
                "{asked} (resampling the {} × {} input first to its intermediate {} × {h})",
                img.width(),
                img.height(),
                img.width()
            ),
            img.width() as u64,
            h as u64,
        )?;
        let filter = match params.filter {
            ResizeFilter::Nearest => Filter::Nearest,
            ResizeFilter::Triangle => Filter::Triangle,
            ResizeFilter::CatmullRom => Filter::CatmullRom,
            ResizeFilter::Gaussian => Filter::Gaussian,
            ResizeFilter::Lanczos3 => Filter::Lanczos3,
        };
        ResizeOut {
            image: resize::resize(img, w, h, filter)?,
        }
        .write(io);
        Ok(())
    }
}

/// The parameters that set the size, as written, e.g. `width: 100000, height: 100000`.
fn asked_for(p: &ResizeParams) -> String {
    let mut parts = Vec::new();
    if let Some(v) = p.width {
        parts.push(format!("width: {v}"));
    }
    if let Some(v) = p.height {
        parts.push(format!("height: {v}"));
    }
    if let Some(v) = p.max_side {
        parts.push(format!("max_side: {v}"));
    }
    if let Some(v) = p.scale {
        parts.push(format!("scale: {v}"));
    }
    format!("`{}`", parts.join(", "))
}

fn target_size(p: &ResizeParams, w: usize, h: usize) -> Result<(usize, usize), NodeError> {
    let given = [
        p.max_side.is_some(),
        p.scale.is_some(),
        p.width.is_some() || p.height.is_some(),
    ]
    .iter()
    .filter(|x| **x)
    .count();
    if given != 1 {
        return Err(NodeError::msg(
            "image.resize: give exactly one of `max_side`, `scale`, or `width`/`height`",
        ));
    }
    let aspect = |num: usize, den: usize, x: usize| {
        ((x as f64) * (num as f64) / (den.max(1) as f64))
            .round()
            .max(1.0) as usize
    };
    Ok(match (p.max_side, p.scale, p.width, p.height) {
        (Some(m), ..) => resize::fit_size(w, h, m),
        (_, Some(s), ..) => {
            if !(s.is_finite() && s > 0.0) {
                return Err(NodeError::msg(format!(
                    "image.resize: scale must be > 0, not {s}"
                )));
            }
            (
                ((w as f64) * s).round().max(1.0) as usize,
                ((h as f64) * s).round().max(1.0) as usize,
            )
        }
        (_, _, Some(tw), Some(th)) => (tw, th),
        (_, _, Some(tw), None) => (tw, aspect(h, w, tw)),
        (_, _, None, Some(th)) => (aspect(w, h, th), th),
        _ => unreachable!("one mode given"),
    })
}

relievo_node::inputs! {
    /// The inputs of `image.gray`.
    pub struct GrayIn {
        /// a colour or grey image
        image: Image,
    }
}
relievo_node::outputs! {
    /// The outputs of `image.gray`.
    pub struct GrayOut {
        /// one-channel luminance
        image: Image,
    }
}

/// `image.gray`.
pub struct Gray;
impl Node for Gray {
    const KIND: &'static str = "image.gray";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Luminance of a linear RGB image: Y = 0.2126 R + 0.7152 G + 0.0722 B.\n\
        Rec. 709 / sRGB primaries; grey input passes through; alpha is dropped.";
    type Params = NoParams;
    fn ports(p: &mut Ports) {
        GrayIn::declare(p);
        GrayOut::declare(p);
    }
    fn run(_: &NoParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        GrayOut {
            image: crate::gray::gray(GrayIn::read(io)?.image),
        }
        .write(io);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(
        width: Option<usize>,
        height: Option<usize>,
        max_side: Option<usize>,
        scale: Option<f64>,
    ) -> ResizeParams {
        ResizeParams {
            width,
            height,
            max_side,
            scale,
            filter: ResizeFilter::Lanczos3,
        }
    }

    #[test]
    fn target_sizes() {
        assert_eq!(
            target_size(&p(None, None, Some(100), None), 400, 200).unwrap(),
            (100, 50)
        );
        assert_eq!(
            target_size(&p(Some(200), None, None, None), 400, 100).unwrap(),
            (200, 50)
        );
        assert_eq!(
            target_size(&p(None, Some(50), None, None), 400, 100).unwrap(),
            (200, 50)
        );
        assert_eq!(
            target_size(&p(Some(3), Some(4), None, None), 400, 100).unwrap(),
            (3, 4)
        );
        assert_eq!(
            target_size(&p(None, None, None, Some(0.5)), 400, 100).unwrap(),
            (200, 50)
        );
        assert!(target_size(&p(None, None, None, None), 4, 4).is_err());
        assert!(target_size(&p(Some(1), None, Some(2), None), 4, 4).is_err());
        assert!(target_size(&p(None, None, None, Some(-1.0)), 4, 4).is_err());
    }

    #[test]
    fn huge_sizes_are_errors_naming_the_parameters() {
        let mut r = Registry::new();
        register(&mut r);
        let kind = r.get("image.resize").unwrap();
        let img = Image::filled(4, 3, 3, 0.5);
        for (params, named) in [
            (
                "(width: 100000, height: 100000)",
                "width: 100000, height: 100000",
            ),
            ("(scale: 1000000.0)", "scale: 1000000"),
            ("(width: 268435456)", "width: 268435456"),
            ("(height: 100000000)", "height: 100000000"),
        ] {
            let p = kind
                .parse_params(Some(&relievo_ron::parse(params).unwrap()))
                .unwrap();
            let mut inputs = std::collections::BTreeMap::new();
            inputs.insert("image", relievo_node::AnyValue::new(img.clone()));
            let env = relievo_node::MemoryEnv::default();
            let mut io = Io::new("r", &inputs, &kind.outputs, &env);
            let e = kind.run(&p, &mut io).unwrap_err().to_string();
            assert!(e.contains(named) && e.contains("limit"), "{params}: {e}");
        }
    }

    #[test]
    fn sizes_are_checked_against_the_schema_when_parsed() {
        let mut r = Registry::new();
        register(&mut r);
        let kind = r.get("image.resize").unwrap();
        for bad in [
            "(max_side: 0)",
            "(width: 0)",
            "(max_side: 1000000000)",
            "(scale: 0.0)",
            "(scale: NaN)",
            "(scale: -1.0)",
        ] {
            let e = kind
                .parse_params(Some(&relievo_ron::parse(bad).unwrap()))
                .unwrap_err();
            assert!(e.span.is_some(), "{bad}: {e:?}");
        }
        let save = r.get("image.save").unwrap();
        let e = save
            .parse_params(Some(
                &relievo_ron::parse("(path: \"a.png\", bit_depth: 12)").unwrap(),
            ))
            .unwrap_err();
        assert!(e.message.contains("8 or 16"), "{}", e.message);
        let e = save.parse_params(None).unwrap_err();
        assert!(e.message.contains("`path` is required"), "{}", e.message);
    }

    #[test]
    fn registers_four_kinds() {
        let mut r = Registry::new();
        register(&mut r);
        assert_eq!(
            r.names(),
            ["image.gray", "image.load", "image.resize", "image.save"]
        );
        let load = r.get("image.load").unwrap();
        assert_eq!(load.params[1].default, "true");
    }
}
