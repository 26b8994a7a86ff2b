//! `layers.save`: a layer stack as PNGs.

use crate::report::contact_sheet;
use crate::stack::LayerStack;
use rayon::prelude::*;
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
        let linear = EncodeOptions {
            transfer: relievo_nodes_image::io::Transfer::Linear,
            ..opts
        };
        // `layer_i.png` for every layer, `alpha_i.png` above the background, then the sheet
        // (`None`); each file is encoded on its own, in parallel, and the list keeps this order.
        let mut jobs: Vec<(String, Option<(usize, bool)>)> = Vec::with_capacity(2 * stack.len());
        for i in 0..stack.len() {
            jobs.push((format!("layer_{i}.png"), Some((i, false))));
            if i > 0 {
                jobs.push((format!("alpha_{i}.png"), Some((i, true))));
            }
        }
        jobs.push(("layers.png".to_string(), None));
        let files: Vec<(String, Vec<u8>)> = jobs
            .into_par_iter()
            .map(|(name, job)| {
                let bytes = match job {
                    Some((i, false)) => encode_png(&stack.rgba(i), &opts),
                    Some((i, true)) => encode_png(&stack.alpha_image(i), &linear),
                    None => encode_png(&contact_sheet(stack), &opts),
                }?;
                Ok((name, bytes))
            })
            .collect::<Result<_, relievo_nodes_image::io::ImageIoError>>()?;
        // The folder is replaced whole: no layer file of an earlier, larger stack stays.
        io.write_folder(&io.resolve(&params.dir), &files)
    }
}
