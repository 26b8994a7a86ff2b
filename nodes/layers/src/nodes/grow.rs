//! `layers.grow_palette`: a thin adapter over [`crate::grow_palette`] (thesis §4.1.4,
//! Algorithm 1).

use super::inputs::{SolveInputs, ordered};
use crate::grow::{GrowParams, grow_palette};
use crate::solve::SolveInput;
use crate::stack::LayerStack;
use relievo_node::{Io, Node, NodeError, Ports};
use relievo_nodes_flow::FlowField;
use relievo_nodes_palette::{ColorSet, Hull, Palette};
use relievo_types::Image;

relievo_node::inputs! {
    /// The inputs of `layers.grow_palette`.
    pub struct GrowPaletteIn {
        /// the painting (linear light; grey or colour)
        image: Image,
        /// layer colours to start from, background first (palette.hull)
        palette: Palette,
        /// edge tangent flow for E_flow (flow.etf)
        flow: Option<FlowField>,
        /// coherent lines for E_edge (flow.coherent_lines)
        lines: Option<Image>,
    }
}
relievo_node::outputs! {
    /// The outputs of `layers.grow_palette`.
    pub struct GrowPaletteOut {
        /// the final layers, grown palette in compositing order
        layers: LayerStack,
        /// the grown palette, in compositing order
        palette: Palette,
        /// JSON: every iteration's colour, region, position and RMSE before/after
        report: String,
    }
}

/// `layers.grow_palette`.
pub struct GrowPalette;
impl Node for GrowPalette {
    const KIND: &'static str = "layers.grow_palette";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Grows the palette by the iterative scheme of thesis §4.1.4 \
        (Algorithm 1): solve the layers (Eq. 4.9, as layers.solve), binarise them by opacity, \
        find the shared regions (visible in two or more layers) and among them the isolated ones \
        (merged into no layer's larger foreground), add the mean painting colour of the largest \
        isolated region as a new layer colour and re-solve; repeat until no isolated region is \
        left or `max_new` colours were added. The new colour's place in the layer order is \
        chosen by preview solves (`insert`). Outputs the final layers, the grown palette and a \
        JSON report of every iteration (colour, region area, RMSE before and after).";
    type Params = GrowParams;
    fn ports(p: &mut Ports) {
        GrowPaletteIn::declare(p);
        GrowPaletteOut::declare(p);
    }
    fn run(params: &GrowParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let i = GrowPaletteIn::read(io)?;
        let (img, palette) = (i.image, i.palette);
        let sp = &params.solve;
        let inputs = SolveInputs::gather(img, i.flow, i.lines, sp, "solve.")?;
        let given = inputs.input(palette.colors());
        let order = ordered(&given, sp)?;
        let colors: Vec<[f32; 3]> = order.iter().map(|&i| palette.colors()[i]).collect();
        let input = SolveInput {
            palette: &colors,
            ..given
        };
        let out = grow_palette(&input, sp, params)?;
        let grown = out.stack.palette.clone();
        // The containment figures of the grown palette, as palette.hull reports them.
        let pts: Vec<[f64; 3]> = grown.iter().map(|c| c.map(f64::from)).collect();
        let (rms, volume) = match (ColorSet::from_image(img), Hull::from_points(&pts)) {
            (Ok(cs), Ok(hull)) => (cs.rms_outside(&hull), hull.volume()),
            _ => (f64::NAN, f64::NAN),
        };
        let new_palette = Palette {
            colors: grown.clone(),
            rms_outside: rms as f32,
            hull_volume: volume as f32,
        };
        let report = serde_json::json!({
            "initial_order": order,
            "initial_layers": palette.len(),
            "layers": grown.len(),
            "added": out.steps.len(),
            "stop": out.stop,
            "rmse_0_255": out.solve.rmse_255,
            "palette_srgb_0_255": new_palette.to_u8(),
            "iterations": out.steps,
        });
        GrowPaletteOut {
            report: serde_json::to_string_pretty(&report)?,
            palette: new_palette,
            layers: out.stack,
        }
        .write(io);
        Ok(())
    }
}
