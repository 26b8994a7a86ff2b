//! The graph node of this crate: `palette.hull`, a thin adapter over [`crate::hull_palette`].

use crate::{HullParams, Palette, hull_palette};
use relievo_node::{Context, Io, Node, NodeError, Ports, Registry};
use relievo_nodes_image::io::{EncodeOptions, encode_png};
use relievo_types::Image;

/// Side of one colour square of the swatch, in pixels.
pub const SWATCH_PX: usize = 32;

/// Registers `palette.hull`.
pub fn register(r: &mut Registry) {
    r.add::<PaletteHull>();
}

relievo_node::inputs! {
    /// The inputs of `palette.hull`.
    pub struct PaletteHullIn {
        /// the painting (linear light; alpha 0 pixels are ignored)
        image: Image,
    }
}
relievo_node::outputs! {
    /// The outputs of `palette.hull`.
    pub struct PaletteHullOut {
        /// palette colours (sRGB and linear) and layer order
        palette: Palette,
        /// the colours in layer order, for people to look at
        swatch: Image,
    }
}

/// `palette.hull`.
pub struct PaletteHull;
impl Node for PaletteHull {
    const KIND: &'static str = "palette.hull";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Extracts the layer palette: the RGB convex hull of the colours, simplified.\n\
        The hull of the distinct 8-bit sRGB colours (quickhull, in sRGB-encoded [0, 1]^3) is \
        simplified by edge collapse as in Tan, Lien & Gingold 2016: each collapse puts the new \
        vertex where a small LP says (on or outside the face planes around the edge, so every \
        colour stays inside) and the edge adding the least volume goes first, until `size` \
        colours remain (`Fixed(n)`) or, with `Auto(rms)`, before the clipped palette would leave \
        the pixels more than `rms` outside. Colours are clipped to the RGB cube; `order` picks \
        the background and the layer order. `swatch`: 32 px squares of the colours in layer \
        order, background on the left (also written as a PNG to `swatch_png` when set).";
    type Params = HullParams;
    fn ports(p: &mut Ports) {
        PaletteHullIn::declare(p);
        PaletteHullOut::declare(p);
    }
    fn run(params: &HullParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let palette = hull_palette(PaletteHullIn::read(io)?.image, params)?;
        let sw = swatch(&palette);
        if !params.swatch_png.is_empty() {
            let bytes = encode_png(&sw, &EncodeOptions::default()).context("swatch PNG")?;
            io.write_file(&io.resolve(&params.swatch_png), &bytes)?;
        }
        PaletteHullOut {
            palette,
            swatch: sw,
        }
        .write(io);
        Ok(())
    }
}

/// A strip of [`SWATCH_PX`]-pixel squares of the palette colours in layer order (background
/// on the left), linear RGB.
#[must_use]
pub fn swatch(p: &Palette) -> Image {
    let layers = p.linear();
    let n = layers.len().max(1);
    let (w, h) = (n * SWATCH_PX, SWATCH_PX);
    let mut data = Vec::with_capacity(w * h * 3);
    for _ in 0..h {
        for x in 0..w {
            data.extend_from_slice(&layers.get(x / SWATCH_PX).copied().unwrap_or([0.0; 3]));
        }
    }
    Image::from_vec(w, h, 3, data).expect("swatch dimensions are consistent")
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_node::{AnyValue, MemoryEnv};
    use std::collections::BTreeMap;
    use std::path::Path;

    #[test]
    fn swatch_png_is_written_only_when_asked() {
        let mut r = Registry::new();
        register(&mut r);
        let kind = r.get("palette.hull").unwrap();
        let mut inputs = BTreeMap::new();
        inputs.insert("image", AnyValue::new(corners_image()));
        for (path, files) in [("", 0), ("swatch.png", 1)] {
            let env = MemoryEnv::default();
            let params = HullParams {
                swatch_png: path.into(),
                ..HullParams::default()
            };
            let mut io = Io::new("p", &inputs, &kind.outputs, &env);
            PaletteHull::run(&params, &mut io).unwrap();
            let written = env.files();
            assert_eq!(written.len(), files);
            if let Some((p, bytes)) = written.first() {
                assert_eq!(p, Path::new("swatch.png"));
                assert_eq!(&bytes[1..4], b"PNG");
            }
        }
    }

    fn corners_image() -> Image {
        // All 8 corners of the RGB cube.
        let data: Vec<f32> = (0..8)
            .flat_map(|i| [i & 1, (i >> 1) & 1, (i >> 2) & 1].map(|b| b as f32))
            .collect();
        Image::from_vec(4, 2, 3, data).unwrap()
    }

    #[test]
    fn node_outputs_palette_and_swatch() {
        let mut r = Registry::new();
        register(&mut r);
        assert_eq!(r.names(), ["palette.hull"]);
        let kind = r.get("palette.hull").unwrap();
        let mut inputs = BTreeMap::new();
        inputs.insert("image", AnyValue::new(corners_image()));
        let params = HullParams::default();
        let env = MemoryEnv::default();
        let mut io = Io::new("p", &inputs, &kind.outputs, &env);
        PaletteHull::run(&params, &mut io).unwrap();
        let out = io.into_outputs();
        let pal = out["palette"].downcast_ref::<Palette>().unwrap();
        // Every corner is a paint (a colour mode of an eighth of the pixels); the hull alone
        // (`modes: 0`) simplifies the cube to 6.
        assert_eq!(pal.len(), 8);
        let sw = out["swatch"].downcast_ref::<Image>().unwrap();
        assert_eq!(
            (sw.width(), sw.height(), sw.channels()),
            (8 * SWATCH_PX, SWATCH_PX, 3)
        );
        let first = &sw.as_slice()[..3];
        assert_eq!(first, pal.linear()[0]);
    }

    #[test]
    fn params_parse_from_ron() {
        let mut r = Registry::new();
        register(&mut r);
        let kind = r.get("palette.hull").unwrap();
        let parse = |src: &str| kind.parse_params(Some(&relievo_ron::parse(src).unwrap()));
        let p = parse("(size: Auto(0.01), order: Given([(255, 255, 255), (0, 0, 0)]))").unwrap();
        let p = p.get::<HullParams>();
        assert_eq!(p.size, crate::PaletteSize::Auto(0.01));
        assert_eq!(
            p.order,
            crate::LayerOrder::Given(vec![[255.0; 3], [0.0; 3]])
        );
        let p = parse("(size: Fixed(4), order: DarkFirst, objective: Volume)").unwrap();
        assert_eq!(p.get::<HullParams>().size, crate::PaletteSize::Fixed(4));
        assert!(parse("(sise: Fixed(4))").is_err());
        let defaults = kind.default_params();
        let explicit = parse("(size: Auto(0.01))").unwrap();
        assert_eq!(defaults.canonical(), explicit.canonical());
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let mut r = Registry::new();
        register(&mut r);
        let kind = r.get("palette.hull").unwrap();
        let mut inputs = BTreeMap::new();
        inputs.insert("image", AnyValue::new(corners_image()));
        let params = HullParams {
            size: crate::PaletteSize::Fixed(3),
            ..HullParams::default()
        };
        let env = MemoryEnv::default();
        let mut io = Io::new("p", &inputs, &kind.outputs, &env);
        let e = PaletteHull::run(&params, &mut io).unwrap_err();
        assert!(e.message().contains("at least 4"), "{e}");
    }
}
