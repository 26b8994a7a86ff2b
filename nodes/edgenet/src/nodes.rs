//! The `edges.predict` node, and the trained CPU weights shipped with it.

use std::sync::OnceLock;

use relievo_node::{Io, Node, NodeError, Ports, Registry};
use relievo_types::Image;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::predict::{EdgeNet, WeightsInfo};

/// The shipped CPU edge net (`relievo train-edges --net cpu`; how it was trained is in
/// `weights/edges_cpu.json` and `weights/README.md`).
pub const BUNDLED_WEIGHTS: &[u8] = include_bytes!("../weights/edges_cpu.bpk");
/// The sidecar of [`BUNDLED_WEIGHTS`].
pub const BUNDLED_INFO: &str = include_str!("../weights/edges_cpu.json");
/// blake3 of [`BUNDLED_WEIGHTS`]. The cache key of `edges.predict` with the bundled weights is
/// its `VERSION`, so a test pins this hash: new weights must come with a new `VERSION`.
pub const BUNDLED_BLAKE3: &str = "c037fbb3e3936a9dd2e68ff552ada52886c987950e65cdfd4516e11c2df10718";

/// The shipped edge net fine-tuned on paintings like the stroke benchmark's (brush-textured
/// calligraphy, layered painting with real brush tips; `weights/edges_realistic.json` and
/// `weights/README.md` say how), [`ShippedNet::Realistic`].
pub const REALISTIC_WEIGHTS: &[u8] = include_bytes!("../weights/edges_realistic.bpk");
/// The sidecar of [`REALISTIC_WEIGHTS`].
pub const REALISTIC_INFO: &str = include_str!("../weights/edges_realistic.json");
/// blake3 of [`REALISTIC_WEIGHTS`], pinned like [`BUNDLED_BLAKE3`].
pub const REALISTIC_BLAKE3: &str =
    "0b388dd4b58cfec401ca9971f49418e87de9efd9e26faa78c0a0e507e2fd2c17";

/// Which shipped net `edges.predict` runs when its `weights` is empty.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum ShippedNet {
    /// Trained on Algorithm 2's paintings (thesis §5.1), as the thesis trains it
    /// (`weights/edges_cpu.bpk`).
    #[default]
    Algorithm2,
    /// `Algorithm2` fine-tuned on paintings like the stroke benchmark's
    /// (`weights/edges_realistic.bpk`): on `relievo bench-strokes` (256 px, 8 per set) mIoU
    /// 0.823 → 0.844, 0.797 → 0.803, 0.429 → 0.448, 0.382 → 0.407 through
    /// `graphs/dstroke.ron`; on Algorithm 2's own paintings it is worse (0.287 → 0.266).
    Realistic,
}

/// Registers `edges.predict`.
pub fn register(r: &mut Registry) {
    r.add::<Predict>();
}

/// The bundled edge net, loaded once per process.
///
/// # Errors
/// When the bundled files are corrupt (a build problem).
pub fn bundled() -> Result<&'static EdgeNet, String> {
    shipped(ShippedNet::Algorithm2)
}

/// A shipped edge net, loaded once per process.
///
/// # Errors
/// When the bundled files are corrupt (a build problem).
pub fn shipped(which: ShippedNet) -> Result<&'static EdgeNet, String> {
    static ALGORITHM2: OnceLock<Result<EdgeNet, String>> = OnceLock::new();
    static REALISTIC: OnceLock<Result<EdgeNet, String>> = OnceLock::new();
    let (cell, info, bytes) = match which {
        ShippedNet::Algorithm2 => (&ALGORITHM2, BUNDLED_INFO, BUNDLED_WEIGHTS),
        ShippedNet::Realistic => (&REALISTIC, REALISTIC_INFO, REALISTIC_WEIGHTS),
    };
    cell.get_or_init(|| {
        let info: WeightsInfo = serde_json::from_str(info).map_err(|e| e.to_string())?;
        EdgeNet::from_bytes(info.net, bytes).map_err(|e| e.to_string())
    })
    .as_ref()
    .map_err(Clone::clone)
}

/// Loads weights from `path` (a `.bpk` written by `relievo train-edges`) with the `.json`
/// sidecar beside it.
///
/// # Errors
/// When either file is missing or does not describe a generator.
pub fn load_weights(path: &std::path::Path) -> Result<EdgeNet, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let side = path.with_extension("json");
    let text = std::fs::read_to_string(&side).map_err(|e| format!("{}: {e}", side.display()))?;
    let info: WeightsInfo =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", side.display()))?;
    EdgeNet::from_bytes(info.net, &bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Parameters of `edges.predict`.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PredictParams {
    /// Weights file (`edges.bpk` from `relievo train-edges`, with its `edges.json` beside
    /// it), relative to the graph file. Empty: the shipped net named by `net`.
    pub weights: String,
    /// The shipped net when `weights` is empty: `Algorithm2` (the default: trained on the
    /// thesis's Algorithm 2 paintings) or `Realistic` (fine-tuned on brush-textured
    /// calligraphy and layered brush-tip paintings; what `graphs/dstroke.ron` uses).
    pub net: ShippedNet,
    /// Working side in pixels: a painting whose longer side is above it is seen by the net
    /// reduced to it (aspect kept) and the edge map enlarged back (`EdgeNet::predict_image`),
    /// so the net sees brush work at the scale it was trained on (256-pixel paintings).
    /// 0: the net runs at the painting's own size (the thesis's §5.2, and this node before
    /// the parameter). Default 256: on the stroke benchmark's scenes rendered at 512 px, the
    /// net at 512 px marked brush texture as edges (2 to 3 times the trapped-ball regions
    /// of 256 px) and the one-ink calligraphy set fell from mIoU 0.80 to 0.71 with the
    /// other pixel sizes scaled; seen at 256 px, every set stays within 0.04 of its 256-px figures.
    #[schemars(range(max = 16384))]
    pub side: u32,
}

impl Default for PredictParams {
    fn default() -> Self {
        PredictParams {
            weights: String::new(),
            net: ShippedNet::Algorithm2,
            side: 256,
        }
    }
}

relievo_node::inputs! {
    /// The inputs of `edges.predict`.
    pub struct PredictIn {
        /// the painting, linear RGB (alpha, if any, is ignored)
        painting: Image,
    }
}
relievo_node::outputs! {
    /// The outputs of `edges.predict`.
    pub struct PredictOut {
        /// 1 channel: stroke edge probability in [0, 1]
        edges: Image,
        /// 1 channel: white edges on black, for viewing
        preview: Image,
    }
}

/// `edges.predict`.
pub struct Predict;
impl Node for Predict {
    const KIND: &'static str = "edges.predict";
    const VERSION: u32 = 2;
    const DOC: &'static str = "Stroke edges of a painting by the DStroke edge net (thesis §5.2, pix2pix U-Net).\n\
        The painting (linear RGB) is sRGB-encoded, padded by reflection to the net's multiple \
        and passed through the generator; `edges` is the edge probability (G(x) + 1) / 2 per \
        pixel, cropped back to the painting's size. Feed it to `segment.trapped_ball`.";
    type Params = PredictParams;
    fn ports(p: &mut Ports) {
        PredictIn::declare(p);
        PredictOut::declare(p);
    }
    fn reads(params: &PredictParams) -> Vec<String> {
        // The sizes of the net are in the `.json` beside the weights: a change to either file
        // makes the node stale.
        if params.weights.is_empty() {
            Vec::new()
        } else {
            let side = std::path::Path::new(&params.weights).with_extension("json");
            vec![params.weights.clone(), side.to_string_lossy().into_owned()]
        }
    }
    fn run(params: &PredictParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let painting = PredictIn::read(io)?.painting;
        if painting.channels() < 3 {
            return Err(NodeError::msg(format!(
                "edges.predict needs an RGB painting, got {} channel(s)",
                painting.channels()
            )));
        }
        let loaded;
        let net = if params.weights.is_empty() {
            shipped(params.net).map_err(NodeError::msg)?
        } else {
            loaded = load_weights(&io.resolve(&params.weights)).map_err(NodeError::msg)?;
            &loaded
        };
        let edges = net.predict_image(painting, params.side)?;
        PredictOut {
            preview: edges.clone(),
            edges,
        }
        .write(io);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use relievo_node::{AnyValue, MemoryEnv};
    use std::collections::BTreeMap;

    #[test]
    fn bundled_weights_are_pinned_to_the_node_version() {
        let hash = blake3::hash(BUNDLED_WEIGHTS).to_hex().to_string();
        assert_eq!(
            hash, BUNDLED_BLAKE3,
            "weights/edges_cpu.bpk changed: set BUNDLED_BLAKE3 and bump Predict::VERSION"
        );
        assert!(bundled().is_ok());
        let hash = blake3::hash(REALISTIC_WEIGHTS).to_hex().to_string();
        assert_eq!(
            hash, REALISTIC_BLAKE3,
            "weights/edges_realistic.bpk changed: set REALISTIC_BLAKE3 and bump Predict::VERSION"
        );
        assert!(shipped(ShippedNet::Realistic).is_ok());
    }

    #[test]
    fn node_predicts_a_probability_map_of_the_painting_size() {
        let mut r = Registry::new();
        register(&mut r);
        let entry = r.get("edges.predict").unwrap();
        let (w, h) = (70, 45);
        let data = (0..w * h * 3)
            .map(|i| ((i * 7919) % 255) as f32 / 255.0)
            .collect();
        let img = Image::from_vec(w, h, 3, data).unwrap();
        let mut inputs = BTreeMap::new();
        inputs.insert("painting", AnyValue::new(img));
        let env = MemoryEnv::default();
        let mut io = Io::new("edges", &inputs, &entry.outputs, &env);
        Predict::run(&PredictParams::default(), &mut io).unwrap();
        let out = io.into_outputs();
        let edges = out["edges"].downcast_ref::<Image>().unwrap();
        assert_eq!((edges.width(), edges.height(), edges.channels()), (w, h, 1));
        assert!(edges.as_slice().iter().all(|v| (0.0..=1.0).contains(v)));
    }

    #[test]
    fn grey_painting_is_an_error_not_a_panic() {
        let mut r = Registry::new();
        register(&mut r);
        let entry = r.get("edges.predict").unwrap();
        let img = Image::from_vec(8, 8, 1, vec![0.5; 64]).unwrap();
        let mut inputs = BTreeMap::new();
        inputs.insert("painting", AnyValue::new(img));
        let env = MemoryEnv::default();
        let mut io = Io::new("edges", &inputs, &entry.outputs, &env);
        let err = Predict::run(&PredictParams::default(), &mut io).unwrap_err();
        assert!(err.message().contains("RGB"), "{}", err.message());
    }

    #[test]
    fn missing_weights_file_names_the_file() {
        let err = load_weights(std::path::Path::new("/nonexistent/edges.bpk")).unwrap_err();
        assert!(err.contains("/nonexistent/edges.bpk"), "{err}");
    }
}
