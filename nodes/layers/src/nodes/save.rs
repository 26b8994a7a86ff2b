//! `layers.save`: a layer stack as PNGs.

use crate::report::contact_sheet;
use crate::stack::LayerStack;
use relievo_node::{Io, Node, NodeError, Ports};
use relievo_nodes_image::io::{EncodeOptions, encode_png};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Parameters of `layers.save`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SaveParams {
    /// Output directory, relative to the graph file. Writes `layer_0.png` … (RGBA: the layer's
    /// colour with its opacity as alpha; layer 0 is the opaque background), `alpha_1.png` …
    /// (opacity as grey) and `layers.png`, a contact sheet of every layer over a checkerboard.
    #[schemars(length(min = 1), extend("x-relievo-output" = "folder"))]
    pub dir: String,
}

relievo_node::inputs! {
    /// The inputs of `layers.save`.
    pub struct SaveIn {
        /// the layers to save
        layers: LayerStack,
    }
}

/// `layers.save`.
pub struct Save;
impl Node for Save {
    const KIND: &'static str = "layers.save";
    // 2: the folder is written (and recorded in the cache) as a whole.
    const VERSION: u32 = 2;
    const DOC: &'static str = "Saves a layer stack as PNGs: one RGBA image per layer, each opacity \
        map as grey, and a contact sheet (every layer over a checkerboard, side by side).\n\
        The folder is replaced as a whole, so no file of an earlier, larger stack stays behind; \
        the node owns the folder (other outputs belong elsewhere).";
    type Params = SaveParams;
    fn ports(p: &mut Ports) {
        SaveIn::declare(p);
    }
    fn run(params: &SaveParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let stack = SaveIn::read(io)?.layers;
        let opts = EncodeOptions::default();
        let mut files = Vec::with_capacity(2 * stack.len());
        for i in 0..stack.len() {
            files.push((format!("layer_{i}.png"), encode_png(&stack.rgba(i), &opts)?));
            if i > 0 {
                let linear = EncodeOptions {
                    transfer: relievo_nodes_image::io::Transfer::Linear,
                    ..opts
                };
                files.push((
                    format!("alpha_{i}.png"),
                    encode_png(&stack.alpha_image(i), &linear)?,
                ));
            }
        }
        files.push((
            "layers.png".to_string(),
            encode_png(&contact_sheet(stack), &opts)?,
        ));
        // The folder is replaced whole: no layer file of an earlier, larger stack stays.
        io.write_folder(&io.resolve(&params.dir), &files)
    }
}
