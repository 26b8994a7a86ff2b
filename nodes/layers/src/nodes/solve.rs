//! `layers.solve`: a thin adapter over [`crate::solve`].

use super::inputs::{SolveInputs, linear_image, ordered};
use crate::solve::{SolveInput, SolveParams, solve};
use crate::stack::LayerStack;
use relievo_node::{Io, Node, NodeError, Ports};
use relievo_nodes_flow::FlowField;
use relievo_nodes_palette::Palette;
use relievo_types::Image;

relievo_node::inputs! {
    /// The inputs of `layers.solve`.
    pub struct SolveIn {
        /// the painting (linear light; grey or colour)
        image: Image,
        /// layer colours, background first (palette.hull)
        palette: Palette,
        /// edge tangent flow for E_flow (flow.etf)
        flow: Option<FlowField>,
        /// coherent lines for E_edge (flow.coherent_lines)
        lines: Option<Image>,
    }
}
relievo_node::outputs! {
    /// The outputs of `layers.solve`.
    pub struct SolveOut {
        /// the palette in compositing order and every layer's opacity
        layers: LayerStack,
        /// the layers composited (Eq. 4.2), linear RGB
        recomposite: Image,
        /// per-pixel RMS reconstruction error, sRGB [0, 1] units, 1 channel
        error: Image,
        /// RMSE (0–255), palette and per-level solver figures as JSON
        report: String,
    }
}

/// `layers.solve`.
pub struct Solve;
impl Node for Solve {
    const KIND: &'static str = "layers.solve";
    const VERSION: u32 = 1;
    const DOC: &'static str = "Per-pixel opacities of single-colour layers (thesis §4.1.2–4.1.3).\n\
        Explains the painting as the palette's colours composited \"over\" an opaque background \
        (Eq. 4.1/4.2) and minimises E = ω_p E_polynomial + ω_o E_opaque + ω_s E_spatial + \
        ω_f E_flow + ω_e E_edge (Eq. 4.3 / 4.9) over α ∈ [0, 1] with a bounded quasi-Newton \
        method (projected L-BFGS, analytic gradients) on an image pyramid, each level starting \
        from the upsampled coarser solution. Defaults: Eq. 4.9. E_opaque carries Tan et al.'s \
        minus sign (it rewards transparent layers: sparse opacities). Colours are compared \
        sRGB-encoded, as the palette is built. The layers composite in the palette's order \
        unless `order: Search`. `preview` stops at a low resolution.";
    type Params = SolveParams;
    fn ports(p: &mut Ports) {
        SolveIn::declare(p);
        SolveOut::declare(p);
    }
    fn run(params: &SolveParams, io: &mut Io<'_>) -> Result<(), NodeError> {
        let i = SolveIn::read(io)?;
        let palette = i.palette;
        let inputs = SolveInputs::gather(i.image, i.flow, i.lines, params, "")?;
        let given = inputs.input(palette.colors());
        let order = ordered(&given, params)?;
        let colors: Vec<[f32; 3]> = order.iter().map(|&i| palette.colors()[i]).collect();
        let input = SolveInput {
            palette: &colors,
            ..given
        };
        let out = solve(&input, params)?;
        let report = serde_json::json!({
            "width": out.width,
            "height": out.height,
            "layers": palette.len(),
            "rmse_0_255": out.rmse_255,
            "palette_srgb_0_255": order.iter().map(|&i| palette.to_u8()[i]).collect::<Vec<_>>(),
            "order": order,
            "levels": out.levels,
        });
        let stack = LayerStack {
            width: out.width,
            height: out.height,
            palette: colors,
            alphas: out.alphas,
        };
        SolveOut {
            report: serde_json::to_string_pretty(&report).expect("report serialises"),
            recomposite: linear_image(out.width, out.height, &out.recomposite),
            error: Image::from_vec(out.width, out.height, 1, out.error).expect("sizes agree"),
            layers: stack,
        }
        .write(io);
        Ok(())
    }
}
