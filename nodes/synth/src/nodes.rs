//! The graph node of this crate: `synth.paint`, a thin adapter over [`crate::paint`].

use relievo_node::{Io, Node, NodeError, Ports, Registry};
use relievo_types::{Image, StrokeSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::library::StrokeLibrary;
use crate::paint::PaintParams;

/// Registers `synth.paint`.
pub fn register(r: &mut Registry) {
    r.add::<Paint>();
}

/// Which strokes `synth.paint` paints with.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, JsonSchema, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Library {
    /// The bundled real strokes and the standard procedural ones.
    #[default]
    Standard,
    /// Only the bundled real strokes (scanned ink, oil).
    Bundled,
    /// Only the standard procedural strokes.
    Procedural,
}

/// Parameters of `synth.paint`: the arguments of [`crate::paint`] (the seed, the stroke
/// library and the painting parameters), so every option of the painting loop, the lighting
/// and the augmentation is a node parameter, with the library's defaults.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SynthPaintParams {
    /// Seed of every random choice (coverage target, strokes, light, augmentation).
    pub seed: u64,
    /// Which strokes to paint with.
    pub library: Library,
    /// How to paint, light and augment (Algorithm 2; [`PaintParams`]): augmentation (line 21)
    /// is on by default, as for training data; `augment: (enabled: false)` paints one
    /// painting as it is (the shipped relief graphs do).
    pub paint: PaintParams,
}

fn library(which: Library) -> &'static StrokeLibrary {
    use std::sync::OnceLock;
    static BUNDLED: OnceLock<StrokeLibrary> = OnceLock::new();
    static PROCEDURAL: OnceLock<StrokeLibrary> = OnceLock::new();
    match which {
        Library::Standard => StrokeLibrary::standard(),
        Library::Bundled => BUNDLED.get_or_init(StrokeLibrary::bundled),
        Library::Procedural => PROCEDURAL.get_or_init(|| {
            let (seed, n, range) = crate::library::STANDARD_PROCEDURAL;
            StrokeLibrary::procedural(seed, n, range)
        }),
    }
}

relievo_node::inputs! {
    /// The inputs of `synth.paint`.
    pub struct PaintIn {
        /// the image to paint (any channels; grey is replicated)
        scene: Image,
    }
}
relievo_node::outputs! {
    /// The outputs of `synth.paint`.
    pub struct PaintOut {
        /// the lit (and augmented) painting, linear RGB
        painting: Image,
        /// the strokes over white before lighting, linear RGB
        canvas: Image,
        /// 1 on visible stroke boundaries, else 0; one channel
        edges: Image,
        /// height map in stroke thicknesses; one channel
        height: Image,
        /// the strokes in paint order, full alphas, labels
        strokes: StrokeSet,
    }
}

/// `synth.paint`.
pub struct Paint;
impl Node for Paint {
    const KIND: &'static str = "synth.paint";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Paints a scene stroke by stroke into a synthetic brush painting with exact ground truth.\n\
        Thesis section 5.1, Algorithm 2: from a white canvas, each stroke goes where scene and \
        canvas differ most, in the mean colour of that 3x3 neighbourhood, turned along the \
        isophote (perpendicular to the Sobel gradient), and is kept only if it lowers the \
        error, until a random 70-100 % of the canvas is covered. The height map adds each \
        stroke's alpha after flattening the heights under it; the painting is lit from its \
        normals. Optional augmentation keeps the ground truth exact.";
    type Params = SynthPaintParams;
    fn ports(p: &mut Ports) {
        PaintIn::declare(p);
        PaintOut::declare(p);
    }
    fn run(params: &SynthPaintParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let s = crate::paint(
            PaintIn::read(io)?.scene,
            library(params.library),
            &params.paint,
            params.seed,
        )?;
        PaintOut {
            painting: s.painting,
            canvas: s.canvas,
            edges: s.edges,
            height: s.height,
            strokes: s.truth,
        }
        .write(io);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_node::{AnyValue, NodeEnv, Progress};
    use std::collections::BTreeMap;
    use std::path::{Path, PathBuf};

    struct Env;
    impl NodeEnv for Env {
        fn resolve(&self, path: &str) -> PathBuf {
            PathBuf::from(path)
        }
        fn write_file(&self, _: &Path, _: &[u8]) -> std::io::Result<()> {
            Err(std::io::Error::other("synth.paint writes no file"))
        }
        fn progress(&self, _: &str, _: u64) -> Progress {
            Progress::hidden()
        }
    }

    fn run(
        params: &SynthPaintParams,
        scene: Image,
    ) -> Result<BTreeMap<&'static str, AnyValue>, NodeError> {
        let mut r = Registry::new();
        register(&mut r);
        let kind = r.get("synth.paint").unwrap();
        let mut inputs = BTreeMap::new();
        inputs.insert("scene", AnyValue::new(scene));
        let mut io = Io::new("paint", &inputs, &kind.outputs, &Env);
        Paint::run(params, &mut io)?;
        Ok(io.into_outputs())
    }

    #[test]
    fn registers_with_its_ports() {
        let mut r = Registry::new();
        register(&mut r);
        assert_eq!(r.names(), ["synth.paint"]);
        let k = r.get("synth.paint").unwrap();
        assert!(k.input("scene").is_some());
        for o in ["painting", "canvas", "edges", "height", "strokes"] {
            assert!(k.output(o).is_some(), "{o}");
        }
    }

    #[test]
    fn defaults_are_valid_and_every_library_has_strokes() {
        SynthPaintParams::default().paint.validate().unwrap();
        for l in [Library::Standard, Library::Bundled, Library::Procedural] {
            assert!(!library(l).is_empty());
        }
    }

    #[test]
    fn the_node_paints_a_scene_with_consistent_outputs() {
        let scene = Image::from_vec(
            24,
            16,
            3,
            (0..24 * 16 * 3).map(|i| (i % 7) as f32 / 7.0).collect(),
        )
        .unwrap();
        // Augmentation off: a quarter turn would swap the painting's sides.
        let mut params = SynthPaintParams {
            library: Library::Procedural,
            ..SynthPaintParams::default()
        };
        params.paint.augment = crate::augment::AugmentParams::off();
        let out = run(&params, scene).unwrap();
        let set = out["strokes"].downcast_ref::<StrokeSet>().unwrap();
        set.validate().unwrap();
        assert!(!set.strokes.is_empty());
        let painting = out["painting"].downcast_ref::<Image>().unwrap();
        assert_eq!((painting.width(), painting.height()), (24, 16));
        assert_eq!(&set.painting, painting);
        let edges = out["edges"].downcast_ref::<Image>().unwrap();
        assert_eq!(edges.channels(), 1);
    }

    #[test]
    fn bad_parameters_fail_the_node_without_panicking() {
        let mut params = SynthPaintParams::default();
        params.paint.coverage = [0.9, 0.1];
        let e = run(&params, Image::filled(8, 8, 3, 0.5)).unwrap_err();
        assert!(e.to_string().contains("coverage"), "{e}");
    }
}
